//! `scene.json`: everything another engine needs to rebuild the validation scenarios
//! (the MuJoCo cross-check in `validate/mujoco_check.py` reads it). SI units throughout;
//! angles in degrees where the name says `_deg`.
//!
//! ```text
//! {"format": "keel-scene", "version": 1,
//!  "units": {"length": "m", "mass": "kg", "time": "s", "angle": "rad unless the key ends in _deg"},
//!  "gravity_m_s2": 9.81, "timestep_s": 0.001,
//!  "engine": {"name": "rapier3d-f64", "version": "0.36.1", "params": SimParams, "pose_convention": str},
//!  "mesh": {"path": "outer.obj" (relative to DIR), "scale_to_m": 0.001, "vertices": n,
//!           "triangles": n, "volume_m3": f, "contact_shape": "hull"},
//!  "ground": {"plane_z_m": 0, "friction": 0.6, "restitution": 0},
//!  "bodies": {"solid"|"carved": {"mass_kg": f, "com_m": [3], "inertia_com_kg_m2": [[3],[3],[3]]}},
//!  "scenarios": [{"name": "stand"|"spin"|"float", "duration_s": f, "timestep_s": f, "ground": bool,
//!     "initial": {"solid"|"carved": {"position_m": [3], "quaternion_wxyz": [4],
//!                                   "linvel_m_s": [3] (centre of mass), "angvel_rad_s": [3] (world)}},
//!     "parameters": {...}, "rapier": {"solid": metrics, "carved": metrics}}]}
//! ```
//! The body frame is the mesh file's frame scaled to metres; a pose maps a body point `p`
//! to `R p + position`. Parameters by scenario:
//! - stand: `release_height_m`, `initial_tilt_deg`, `tilt_limit_deg`, `settle_window_s`,
//!   `sample_hz`, `tip_axis.{solid,carved}.{point_m, direction, static_tip_angle_deg}` (the
//!   weakest support edge: a positive rotation about it tips the body over it), `search.
//!   {resolution_deg, trial_seconds, fall_margin_deg, fall_side_deg, rest_angular_speed_rad_s, rest_time_s}`
//!   (the recoverable-tilt bisection of [`super::stand::search_axis`]);
//! - spin: `rate_rad_s`, `initial_tilt_deg`, `tilt_limit_deg`, `contact_point_m`, `sample_hz`;
//! - float: `fluid.{density, waterline_z, linear_damping, angular_damping}` (kg/m³, m,
//!   N·s/m, N·m·s), `design_draft_m`, `initial_heel_deg`, `level_limit_deg`,
//!   `draft_tolerance`, `settle_window_s`, `damping_ratio`, `gz_angles_deg`, `gz_tolerance`,
//!   `sample_hz`, `buoyancy_rule` (in words).

use super::body::RigidMass;
use super::float::Fluid;
use super::validate::Outcome;
use super::world::{InitialState, SimParams};
use serde::{Deserialize, Serialize, Serializer};

/// Version of the scene format.
pub const SCENE_VERSION: u32 = 1;

#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
pub struct Scene {
    pub format: String,
    pub version: u32,
    pub units: Units,
    /// Gravitational acceleration along −z (m/s²).
    pub gravity_m_s2: f64,
    /// Fixed time step of the contact scenarios (s); each scenario states its own too.
    pub timestep_s: f64,
    /// How rapier was set up.
    pub engine: EngineInfo,
    /// The outer surface shared by both bodies.
    pub mesh: SceneMesh,
    /// The ground plane of the stand and spin scenarios.
    pub ground: Ground,
    /// Mass properties in the body frame (the mesh frame scaled to metres).
    pub bodies: SceneBodies,
    pub scenarios: Vec<SceneScenario>,
}

#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
pub struct Units {
    pub length: String,
    pub mass: String,
    pub time: String,
    pub angle: String,
}

impl Default for Units {
    fn default() -> Self {
        Units {
            length: "m".into(),
            mass: "kg".into(),
            time: "s".into(),
            angle: "rad unless the key ends in _deg".into(),
        }
    }
}

#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
pub struct EngineInfo {
    pub name: String,
    pub version: String,
    pub params: SimParams,
    /// How the pose maps body points to the world.
    pub pose_convention: String,
}

#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
pub struct SceneMesh {
    /// Path of the outer surface, relative to the result directory.
    pub path: String,
    /// Multiply file coordinates by this to get metres.
    pub scale_to_m: f64,
    /// Vertex and triangle counts, to check the file read is the one simulated.
    pub vertices: usize,
    pub triangles: usize,
    /// Volume enclosed (m³).
    pub volume_m3: f64,
    /// How rapier represents the shape for contact.
    pub contact_shape: String,
}

#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
pub struct Ground {
    /// The plane z = `plane_z_m`, normal +z.
    pub plane_z_m: f64,
    /// Coulomb friction coefficient (sliding only: no torsional or rolling friction).
    pub friction: f64,
    pub restitution: f64,
}

#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
pub struct SceneMass {
    pub mass_kg: f64,
    pub com_m: [f64; 3],
    /// About the centre of mass, body frame, rows.
    pub inertia_com_kg_m2: [[f64; 3]; 3],
}

impl From<&RigidMass> for SceneMass {
    fn from(m: &RigidMass) -> Self {
        SceneMass {
            mass_kg: m.mass,
            com_m: m.com.to_array(),
            inertia_com_kg_m2: m.inertia.transpose().to_cols_array_2d(),
        }
    }
}

#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
pub struct SceneBodies {
    pub solid: SceneMass,
    pub carved: SceneMass,
}

/// A body's state at release.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
pub struct SceneState {
    /// Translation of the body frame (m).
    pub position_m: [f64; 3],
    /// Rotation of the body frame, unit quaternion (w, x, y, z).
    pub quaternion_wxyz: [f64; 4],
    /// Velocity of the centre of mass (m/s).
    pub linvel_m_s: [f64; 3],
    /// Angular velocity, world frame (rad/s).
    pub angvel_rad_s: [f64; 3],
}

impl From<&InitialState> for SceneState {
    fn from(s: &InitialState) -> Self {
        let q = s.pose.rotation;
        SceneState {
            position_m: s.pose.translation.to_array(),
            quaternion_wxyz: [q.w, q.x, q.y, q.z],
            linvel_m_s: s.linvel.to_array(),
            angvel_rad_s: s.angvel.to_array(),
        }
    }
}

#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
pub struct SceneInitial {
    pub solid: SceneState,
    pub carved: SceneState,
}

/// One scenario: its parameters (per scenario kind), the initial states, and rapier's
/// metrics to compare against.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
pub struct SceneScenario {
    pub name: String,
    /// Duration of the main run (s).
    pub duration_s: f64,
    /// Fixed time step of this scenario (s).
    pub timestep_s: f64,
    /// Whether the ground plane is present.
    pub ground: bool,
    pub initial: SceneInitial,
    /// Scenario parameters and pass thresholds.
    pub parameters: SceneParameters,
    /// rapier's metrics for the solid and the carved body (as in validation.json).
    pub rapier: SceneRapier,
}

// The objects below keep their keys in alphabetical order, the order scene.json has always
// listed them in (and values that are structs of their own are written with sorted keys).

/// Writes `v` with the keys of every object in it sorted.
fn sorted<T: Serialize, S: Serializer>(v: &T, s: S) -> Result<S::Ok, S::Error> {
    serde_json::to_value(v).map_err(serde::ser::Error::custom)?.serialize(s)
}

/// rapier's metrics of both bodies, as validation.json has them.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
pub struct SceneRapier {
    #[serde(serialize_with = "sorted")]
    pub carved: Outcome,
    #[serde(serialize_with = "sorted")]
    pub solid: Outcome,
}

/// A scenario's parameters, by kind.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
#[serde(untagged)]
pub enum SceneParameters {
    Stand(StandParameters),
    Spin(SpinParameters),
    Float(FloatParameters),
}

/// stand: the release, the limits and the recoverable-tilt search.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
pub struct StandParameters {
    pub initial_tilt_deg: f64,
    pub release_height_m: f64,
    pub sample_hz: f64,
    pub search: StandSearch,
    pub settle_window_s: f64,
    pub tilt_limit_deg: f64,
    pub tip_axis: TipAxes,
}

/// stand: the recoverable-tilt bisection of [`super::stand::search_axis`].
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
pub struct StandSearch {
    pub fall_margin_deg: f64,
    pub fall_side_deg: f64,
    pub resolution_deg: f64,
    pub rest_angular_speed_rad_s: f64,
    pub rest_time_s: f64,
    pub trial_seconds: f64,
}

/// stand: each body's weakest support edge.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
pub struct TipAxes {
    pub carved: SceneTipAxis,
    pub solid: SceneTipAxis,
}

/// A support edge as an axis: a positive rotation about it tips the body over it.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
pub struct SceneTipAxis {
    pub direction: [f64; 3],
    pub point_m: [f64; 3],
    pub static_tip_angle_deg: f64,
}

/// spin: the rate, the release, the limit and the contact point.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
pub struct SpinParameters {
    pub contact_point_m: [f64; 3],
    pub initial_tilt_deg: f64,
    pub rate_rad_s: f64,
    pub sample_hz: f64,
    pub tilt_limit_deg: f64,
}

/// float: the fluid, the design draft, the release, the limits and the GZ test.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
pub struct FloatParameters {
    /// The buoyancy force field, in words.
    pub buoyancy_rule: String,
    pub damping_ratio: f64,
    pub design_draft_m: f64,
    pub draft_tolerance: f64,
    #[serde(serialize_with = "sorted")]
    pub fluid: Fluid,
    pub gz_angles_deg: Vec<f64>,
    pub gz_tolerance: f64,
    pub initial_heel_deg: f64,
    pub level_limit_deg: f64,
    pub sample_hz: f64,
    pub settle_window_s: f64,
}
