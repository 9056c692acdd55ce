//! keel's error kinds. Each names the defect and what to do about it.

use std::path::PathBuf;

/// Where a mesh defect is (the first one found), in the mesh's own coordinates (mm).
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct At(pub [f64; 3]);

impl std::fmt::Display for At {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        let [x, y, z] = self.0;
        write!(f, "({x:.3}, {y:.3}, {z:.3}) mm")
    }
}

/// What to do about a defect a mesh editor repairs: where to look.
const REPAIR: &str =
    "a mesh editor repairs it (MeshLab: Filters > Cleaning and Repairing; Blender: the 3D-Print Toolbox's Clean Up)";

/// A defect found in an input mesh.
#[derive(Debug, Clone, PartialEq, thiserror::Error)]
pub enum MeshDefect {
    #[error("the mesh is empty (no triangles): export the model as a surface of triangles (STL, or OBJ with faces)")]
    Empty,
    #[error("the mesh is not closed: {count} boundary edge(s) (edges used by one triangle only), the first at {at}; close the holes in a mesh editor")]
    NotClosed { count: usize, at: At },
    #[error("{count} non-manifold edge(s) (edges shared by more than two triangles: duplicated faces, or parts touching along an edge), the first at {at}; remove duplicate faces, and join or separate the touching parts: {REPAIR}")]
    NonManifoldEdges { count: usize, at: At },
    #[error("{count} non-manifold vertex/vertices (a vertex whose triangles form more than one fan: parts touching at a point), the first at {at}; join or separate the parts there: {REPAIR}")]
    NonManifoldVertices { count: usize, at: At },
    #[error("inconsistent orientation: {count} edge(s) traversed twice in the same direction, the first at {at}; re-orient the faces consistently ({REPAIR})")]
    InconsistentOrientation { count: usize, at: At },
    #[error("{count} degenerate triangle(s) (zero area or repeated vertices), the first at {at}; merge close vertices and remove zero-area faces: {REPAIR}")]
    DegenerateTriangles { count: usize, at: At },
    #[error("{count} non-finite coordinate(s) (NaN or infinity): the file is damaged or was exported wrongly; export the model again")]
    NonFiniteCoordinates { count: usize },
    #[error("absurd coordinates: |{value:e}| mm exceeds the limit of {limit:e} mm; check the units")]
    AbsurdCoordinates { value: f64, limit: f64 },
    #[error("the model is only {size:.3e} mm across, less than the {limit:e} mm that anything printed or simulated spans: its coordinates are in another unit, or damaged; check the file's units (--units, --scale)")]
    TooSmall { size: f64, limit: f64 },
    #[error("{count} out-of-range vertex index/indices (largest {max_index}, but only {vertices} vertices): the file is truncated or damaged; export the model again")]
    IndexOutOfRange { count: usize, max_index: u64, vertices: usize },
    #[error("{count} pair(s) of triangles intersect each other (the surface crosses itself), the first at {at}; make it one surface that does not cross itself (a boolean union of overlapping parts, or a remesh): {REPAIR}")]
    SelfIntersections { count: usize, at: At },
    #[error("{count} separate solid parts (closed shells, none inside another): they print as separate objects and cannot float, stand or spin as one body; carve each part on its own, or join them in a mesh editor")]
    SeparateParts { count: usize },
    #[error("{count} shell(s) out of place: a solid part inside another part (two solids overlap, and their volume would be counted twice: remove the inner part, or reverse it to make it a cavity), or an inward-facing shell outside all material (reverse it to face outward, or remove it)")]
    MisnestedShells { count: usize },
    #[error("{count} internal cavity/cavities (inward-facing shells inside the model): keel carves its own void and cannot keep one that is already there; give the outer surface alone (for a keel result, outer.obj), or use `keel inspect`, which counts the cavity as empty")]
    InternalCavity { count: usize },
}

/// Errors of keel's library.
#[derive(Debug, thiserror::Error)]
pub enum KeelError {
    #[error("cannot read {path}: {source}")]
    Io { path: PathBuf, source: std::io::Error },
    #[error("cannot write {path}: {reason}")]
    Output { path: PathBuf, reason: String },
    #[error("{path}: cannot parse: {reason}")]
    Parse { path: PathBuf, reason: String },
    #[error("{path}: unsupported format (expected .obj or .stl)")]
    UnsupportedFormat { path: PathBuf },
    #[error("{what}: {defect}")]
    InvalidMesh { what: String, defect: MeshDefect },
    #[error("invalid argument: {0}")]
    InvalidArgument(String),
    #[error("infeasible request: {0}")]
    Infeasible(String),
    #[error("solver failure: {0}")]
    Solver(String),
    #[error("surface tracking failure: {0}")]
    Topology(String),
    #[error("internal failure: {0}")]
    Internal(String),
}

pub type Result<T> = std::result::Result<T, KeelError>;

impl KeelError {
    /// Process exit status for this error: 2 for bad input, 3 for an infeasible
    /// design request, 1 for everything else.
    pub fn exit_code(&self) -> i32 {
        match self {
            KeelError::Io { .. }
            | KeelError::Parse { .. }
            | KeelError::UnsupportedFormat { .. }
            | KeelError::InvalidMesh { .. }
            | KeelError::InvalidArgument(_) => exit::BAD_INPUT as i32,
            KeelError::Infeasible(_) => exit::INFEASIBLE as i32,
            _ => exit::INTERNAL as i32,
        }
    }
}

/// keel's exit statuses (README, "Exit status"; `keel --help`).
pub mod exit {
    /// The goal is met; for inspect, shapes, plot and bench: the command did its job.
    pub const OK: u8 = 0;
    /// Internal failure (solver, surface tracking, writing the results).
    pub const INTERNAL: u8 = 1;
    /// Bad input: unreadable or invalid model, bad option; nothing written.
    pub const BAD_INPUT: u8 = 2;
    /// Infeasible request, detected before carving; nothing written.
    pub const INFEASIBLE: u8 = 3;
    /// `keel validate` / `keel demo`: the carved body failed its physics scenario.
    pub const VALIDATION_FAILED: u8 = 4;
    /// Carved and written, but the goal is not met (report.json `goal_met: false`).
    pub const GOAL_NOT_MET: u8 = 5;
    /// Interrupted by SIGINT (128 + 2); no result directory left behind.
    pub const INTERRUPTED: u8 = 130;
    /// Terminated by SIGTERM (128 + 15); no result directory left behind.
    pub const TERMINATED: u8 = 143;
}
