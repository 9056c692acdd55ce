//! keel's error kinds. Each names the defect and what to do about it.

use std::path::PathBuf;

/// A defect found in an input mesh.
#[derive(Debug, Clone, PartialEq, thiserror::Error)]
pub enum MeshDefect {
    #[error("the mesh is empty (no triangles)")]
    Empty,
    #[error("the mesh is not closed: {count} boundary edge(s) (edges used by one triangle only); close the holes in a mesh editor")]
    NotClosed { count: usize },
    #[error("{count} non-manifold edge(s) (edges shared by more than two triangles)")]
    NonManifoldEdges { count: usize },
    #[error("{count} non-manifold vertex/vertices (a vertex whose triangles form more than one fan)")]
    NonManifoldVertices { count: usize },
    #[error("inconsistent orientation: {count} edge(s) traversed twice in the same direction; re-orient the faces consistently")]
    InconsistentOrientation { count: usize },
    #[error("{count} degenerate triangle(s) (zero area or repeated vertices)")]
    DegenerateTriangles { count: usize },
    #[error("{count} non-finite coordinate(s) (NaN or infinity)")]
    NonFiniteCoordinates { count: usize },
    #[error("absurd coordinates: |{value:e}| mm exceeds the limit of {limit:e} mm; check the units")]
    AbsurdCoordinates { value: f64, limit: f64 },
    #[error("{count} out-of-range vertex index/indices (largest {max_index}, but only {vertices} vertices)")]
    IndexOutOfRange { count: usize, max_index: u64, vertices: usize },
    #[error("{count} pair(s) of triangles intersect each other; the surface crosses itself")]
    SelfIntersections { count: usize },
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
