//! report.json's types: what every application writes into a result directory, and what
//! the validation, the figures and the command line read back from it (lengths in mm,
//! masses in kg, inertia in kg·mm²). The applications fill them ([`crate::apps::report`]).
//!
//! JSON has no NaN or infinity: serde_json writes them as `null`. Every number that is not
//! an `Option` reads `null` back as NaN ([`nan`]), so that what was written reads back.

use crate::carve::StepSummary;
use serde::{Deserialize, Serialize};

/// The application that wrote a result directory.
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq, Hash, Serialize, Deserialize)]
#[serde(rename_all = "lowercase")]
pub enum App {
    #[default]
    Carve,
    Float,
    Spin,
    Stand,
}

impl App {
    /// Its name in report.json and on the command line.
    pub fn name(self) -> &'static str {
        match self {
            App::Carve => "carve",
            App::Float => "float",
            App::Spin => "spin",
            App::Stand => "stand",
        }
    }
}

impl std::fmt::Display for App {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        f.write_str(self.name())
    }
}

/// report.json: what every application writes (the contract of README's "report.json"), with
/// the parts that belong to one application present only for it.
#[derive(Clone, Debug, Default, PartialEq, Serialize, Deserialize)]
pub struct Report {
    pub app: App,
    pub outer_mesh: String,
    pub interior_mesh: String,
    pub printable_mesh: String,
    pub input: Input,
    /// The solid model and the carved one.
    pub before: BodyReport,
    pub after: BodyReport,
    /// One entry per optimization step, as the optimizer summarised it.
    pub steps: Vec<StepSummary>,
    /// Origin of the frame the steps' objectives are measured in (mm).
    #[serde(deserialize_with = "nan::vec3")]
    pub frame_origin_mm: [f64; 3],
    /// The wall as printed (mm; null for an empty void), where, and the area thinner than asked (mm²).
    #[serde(deserialize_with = "nan::f64")]
    pub min_wall_mm: f64,
    #[serde(deserialize_with = "nan::vec3")]
    pub min_wall_at_mm: [f64; 3],
    #[serde(deserialize_with = "nan::f64")]
    pub thin_wall_area_mm2: f64,
    #[serde(deserialize_with = "nan::f64")]
    pub wall_required_mm: f64,
    pub void: VoidReport,
    #[serde(deserialize_with = "nan::f64")]
    pub seconds_total: f64,
    /// float: the waterline and what must float at it.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub target: Option<FloatTargetReport>,
    /// spin, default contact: the tip's radius of curvature (mm).
    #[serde(default, skip_serializing_if = "Option::is_none", deserialize_with = "nan::some")]
    pub contact_radius_mm: Option<f64>,
    /// float and stand: the optimality bound.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub bound: Option<BoundReport>,
    /// float, spin and stand: the printing-tolerance table.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub tolerance: Option<ToleranceReport>,
    pub goal_met: bool,
    pub goal: GoalReport,
    /// The printing assumption, recorded by the `keel` commands (absent in the demo).
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub printing: Option<Printing>,
}

/// report.json's `input`: the model, how it was read, and the application's parameters.
#[derive(Clone, Debug, Default, PartialEq, Serialize, Deserialize)]
pub struct Input {
    /// The model file, or the name of a built-in model.
    pub model: String,
    /// How a model file was read (absent for built-in models).
    #[serde(flatten, default, skip_serializing_if = "Option::is_none", deserialize_with = "nan::flat")]
    pub reading: Option<Reading>,
    /// carve: where the centre of mass should go (mm).
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub target_com_mm: Option<[f64; 3]>,
    /// float: immersion depth from the lowest point (mm).
    #[serde(default, skip_serializing_if = "Option::is_none", deserialize_with = "nan::some")]
    pub draft_mm: Option<f64>,
    /// spin: the contact point (mm).
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub contact_mm: Option<[f64; 3]>,
    /// stand: vertices within this height of the lowest point touch the ground (mm).
    #[serde(default, skip_serializing_if = "Option::is_none", deserialize_with = "nan::some")]
    pub contact_tolerance_mm: Option<f64>,
    /// Minimum wall thickness (mm).
    #[serde(default, skip_serializing_if = "Option::is_none", deserialize_with = "nan::some")]
    pub thickness_mm: Option<f64>,
    /// Material density (kg/m³).
    #[serde(default, skip_serializing_if = "Option::is_none", deserialize_with = "nan::some")]
    pub density_kg_m3: Option<f64>,
    /// float: fluid density (kg/m³).
    #[serde(default, skip_serializing_if = "Option::is_none", deserialize_with = "nan::some")]
    pub fluid_density_kg_m3: Option<f64>,
    /// carve: weight of the smoothness energy.
    #[serde(default, skip_serializing_if = "Option::is_none", deserialize_with = "nan::some")]
    pub smooth: Option<f64>,
}

/// How a model file was read: its up direction, material name and unit (null when not given).
#[derive(Clone, Debug, Default, PartialEq, Serialize, Deserialize)]
pub struct Reading {
    #[serde(deserialize_with = "nan::present")]
    pub up: Option<[f64; 3]>,
    #[serde(deserialize_with = "nan::present")]
    pub material: Option<String>,
    #[serde(deserialize_with = "nan::present")]
    pub units_to_mm: Option<f64>,
}

/// One body of report.json (`before`: the solid model, `after`: the carved one): its mass
/// properties and the application's figures of it.
#[derive(Clone, Debug, Default, PartialEq, Serialize, Deserialize)]
pub struct BodyReport {
    #[serde(deserialize_with = "nan::f64")]
    pub volume_mm3: f64,
    #[serde(deserialize_with = "nan::f64")]
    pub mass_kg: f64,
    #[serde(deserialize_with = "nan::vec3")]
    pub com_mm: [f64; 3],
    #[serde(deserialize_with = "nan::mat3")]
    pub inertia_com_kg_mm2: [[f64; 3]; 3],
    /// carve: distance from the centre of mass to the target (mm).
    #[serde(default, skip_serializing_if = "Option::is_none", deserialize_with = "nan::some")]
    pub distance_to_target_mm: Option<f64>,
    #[serde(flatten, default, skip_serializing_if = "Option::is_none", deserialize_with = "nan::flat")]
    pub balance: Option<FloatBalance>,
    /// float, after: hydrostatics at the target waterline.
    #[serde(flatten, default, skip_serializing_if = "Option::is_none", deserialize_with = "nan::flat")]
    pub hydrostatics: Option<FloatHydrostatics>,
    /// spin: the top's figures.
    #[serde(flatten, default, skip_serializing_if = "Option::is_none", deserialize_with = "nan::flat")]
    pub spin: Option<SpinMetrics>,
    /// stand: the standing figures.
    #[serde(flatten, default, skip_serializing_if = "Option::is_none", deserialize_with = "nan::flat")]
    pub stand: Option<StandMetrics>,
    /// stand, after: whether the centre of mass reached the target.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub target_reached: Option<bool>,
}

/// float: the body against the target volume and the centre of buoyancy.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
pub struct FloatBalance {
    /// (V − V_target) / V_target.
    #[serde(deserialize_with = "nan::f64")]
    pub volume_rel_error: f64,
    /// Horizontal distance from the centre of mass to the centre of buoyancy (mm).
    #[serde(deserialize_with = "nan::f64")]
    pub com_cob_offset_mm: f64,
    /// Height of the centre of mass over the centre of buoyancy (mm).
    #[serde(deserialize_with = "nan::f64")]
    pub com_above_cob_mm: f64,
}

/// The carved void's mesh and volume.
#[derive(Clone, Debug, Default, PartialEq, Serialize, Deserialize)]
pub struct VoidReport {
    pub initial_vertices: usize,
    pub final_vertices: usize,
    pub final_triangles: usize,
    #[serde(deserialize_with = "nan::f64")]
    pub volume_mm3: f64,
}

/// float: the waterline and what must float at it.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
pub struct FloatTargetReport {
    #[serde(deserialize_with = "nan::f64")]
    pub displaced_volume_mm3: f64,
    #[serde(deserialize_with = "nan::f64")]
    pub target_volume_mm3: f64,
    #[serde(deserialize_with = "nan::vec3")]
    pub cob_mm: [f64; 3],
    #[serde(deserialize_with = "nan::f64")]
    pub waterline_z_mm: f64,
}

/// report.json's `bound`: the bound's figures, a note on why it does not apply, or both.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
pub struct BoundReport {
    #[serde(flatten, default, skip_serializing_if = "Option::is_none", deserialize_with = "nan::flat")]
    pub figures: Option<BoundFigures>,
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub note: Option<String>,
}

/// The optimality bound's figures (fields in the order `keel bound --json` prints them).
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
pub struct BoundFigures {
    /// The inner relaxation's optimum (mm).
    pub c_z_inner_mm: Option<f64>,
    /// No carving reaches a lower centre of mass (mm).
    #[serde(deserialize_with = "nan::f64")]
    pub c_z_min_mm: f64,
    pub cells_free: usize,
    pub cells_partial: usize,
    pub discretisation_error_mm: Option<f64>,
    /// Whether the bound's dual converged; short of it the bound holds but may be looser
    /// (absent in older files: true).
    #[serde(default = "yes")]
    pub dual_converged: bool,
    #[serde(deserialize_with = "nan::vec3")]
    pub frame_origin_mm: [f64; 3],
    /// The result's c_z above the bound (mm), when the bound applies to it.
    pub gap_mm: Option<f64>,
    pub gap_percent_of_height: Option<f64>,
    pub method: String,
    #[serde(deserialize_with = "nan::f64")]
    pub resolution_mm: f64,
    #[serde(deserialize_with = "nan::f64")]
    pub seconds: f64,
    #[serde(deserialize_with = "nan::vec3")]
    pub threshold_multipliers: [f64; 3],
}

fn yes() -> bool {
    true
}

/// The printing assumption (and for resin the trapped-resin warning).
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
pub struct Printing {
    pub assumption: String,
    pub warning: Option<String>,
}

/// report.json's `goal`: what was asked, each criterion, and what to try when one is missed.
#[derive(Clone, Debug, Default, PartialEq, Serialize, Deserialize)]
pub struct GoalReport {
    pub asked: String,
    pub met: bool,
    pub criteria: Vec<CriterionReport>,
    /// The missed criteria in words, null when the goal is met.
    pub missed: Option<String>,
    pub what_to_try: Vec<String>,
}

/// One criterion of report.json's `goal` (`reached` and `miss` null when not finite).
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
pub struct CriterionReport {
    pub quantity: String,
    /// `"<relation> <limit>"`.
    pub asked: String,
    #[serde(deserialize_with = "nan::f64")]
    pub limit: f64,
    pub reached: Option<f64>,
    pub miss: Option<f64>,
    pub met: bool,
}

impl GoalReport {
    /// "GOAL NOT MET: what was missed. Try: ..."
    pub fn not_met_text(&self) -> String {
        format!("GOAL NOT MET: {}. Try: {}", self.missed.as_deref().unwrap_or("unknown"), self.what_to_try.join("; "))
    }
}

/// report.json's `tolerance`: the ranges tried, one row per case, warnings and a summary.
#[derive(Clone, Debug, Default, PartialEq, Serialize, Deserialize)]
pub struct ToleranceReport {
    pub ranges: Ranges,
    pub cases: Vec<CaseReport>,
    pub warnings: Vec<String>,
    pub summary: String,
}

/// The printing deviations the table tries.
#[derive(Clone, Debug, Default, PartialEq, Serialize, Deserialize)]
pub struct Ranges {
    #[serde(deserialize_with = "nan::f64")]
    pub density_rel: f64,
    #[serde(deserialize_with = "nan::f64")]
    pub void_offset_mm: f64,
    #[serde(deserialize_with = "nan::f64")]
    pub com_shift_mm: f64,
}

/// One case of the table: the deviation, the printed body's centre of mass, whether the goal
/// still holds, and the application's figures.
#[derive(Clone, Debug, Default, PartialEq, Serialize, Deserialize)]
pub struct CaseReport {
    pub case: String,
    #[serde(deserialize_with = "nan::f64")]
    pub density_factor: f64,
    #[serde(deserialize_with = "nan::f64")]
    pub void_offset_mm: f64,
    #[serde(deserialize_with = "nan::vec3")]
    pub com_mm: [f64; 3],
    pub goal_holds: bool,
    #[serde(flatten, default, skip_serializing_if = "Option::is_none", deserialize_with = "nan::flat")]
    pub float: Option<FloatCase>,
    #[serde(flatten, default, skip_serializing_if = "Option::is_none", deserialize_with = "nan::flat")]
    pub stand: Option<StandCase>,
    #[serde(flatten, default, skip_serializing_if = "Option::is_none", deserialize_with = "nan::flat")]
    pub spin: Option<SpinCase>,
}

/// float: the case's mass, GZ curve, and free-floating pose or why there is none.
#[derive(Clone, Debug, Default, PartialEq, Serialize, Deserialize)]
pub struct FloatCase {
    #[serde(deserialize_with = "nan::f64")]
    pub mass_kg: f64,
    pub gz_curve: Vec<GzPointReport>,
    #[serde(flatten, default, skip_serializing_if = "Option::is_none", deserialize_with = "nan::flat")]
    pub pose: Option<FloatPoseReport>,
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub failure: Option<String>,
}

/// float: the free-floating pose of a case.
#[derive(Clone, Debug, Default, PartialEq, Serialize, Deserialize)]
pub struct FloatPoseReport {
    #[serde(deserialize_with = "nan::f64")]
    pub draft_mm: f64,
    #[serde(deserialize_with = "nan::f64")]
    pub heel_deg: f64,
    #[serde(deserialize_with = "nan::f64")]
    pub trim_deg: f64,
    #[serde(deserialize_with = "nan::f64")]
    pub gm_min_mm: f64,
    pub equilibrium_converged: bool,
}

/// stand: the case's centre of mass over the support.
#[derive(Clone, Debug, Default, PartialEq, Serialize, Deserialize)]
pub struct StandCase {
    #[serde(deserialize_with = "nan::f64")]
    pub com_height_mm: f64,
    #[serde(deserialize_with = "nan::f64")]
    pub edge_distance_mm: f64,
    #[serde(deserialize_with = "nan::f64")]
    pub tip_over_angle_deg: f64,
    /// The righting lever turned about the case's weakest support edge, 0° to 90° every half
    /// degree: it falls through zero at the tip-over angle (the first barrier past any rest
    /// within the stand's tilt limit; a bump of the base it rolls over onto such a rest makes
    /// an earlier zero).
    #[serde(default)]
    pub lever_curve: Vec<LeverPointReport>,
}

/// A point of a stand case's righting-lever curve: the horizontal distance of the centre of
/// mass inside the point the body pivots on, turned by `tilt_deg`.
#[derive(Clone, Copy, Debug, PartialEq, Serialize, Deserialize)]
pub struct LeverPointReport {
    #[serde(deserialize_with = "nan::f64")]
    pub tilt_deg: f64,
    #[serde(deserialize_with = "nan::f64")]
    pub lever_mm: f64,
}

/// spin: the case's top figures.
#[derive(Clone, Debug, Default, PartialEq, Serialize, Deserialize)]
pub struct SpinCase {
    #[serde(deserialize_with = "nan::f64")]
    pub com_axis_offset_mm: f64,
    #[serde(deserialize_with = "nan::f64")]
    pub lean_deg: f64,
    #[serde(deserialize_with = "nan::f64")]
    pub axis_tilt_deg: f64,
    #[serde(deserialize_with = "nan::f64")]
    pub min_spin_rate_rad_s: f64,
}

/// Spinning-top quantities (§4.3, DESIGN.md §5) of a body about the vertical through the contact.
#[derive(Clone, Debug, Default, PartialEq, Serialize, Deserialize)]
pub struct SpinMetrics {
    /// Horizontal distance from the centre of mass to the spin axis (mm).
    #[serde(deserialize_with = "nan::f64")]
    pub com_axis_offset_mm: f64,
    /// Angle between the largest principal axis and z (°).
    #[serde(deserialize_with = "nan::f64")]
    pub axis_tilt_deg: f64,
    #[serde(deserialize_with = "nan::f64")]
    pub ia_over_ic: f64,
    #[serde(deserialize_with = "nan::f64")]
    pub ib_over_ic: f64,
    /// Eq. 38: ½ ((I_a/I_c)² + (I_b/I_c)²).
    #[serde(deserialize_with = "nan::f64")]
    pub spin_energy: f64,
    #[serde(deserialize_with = "nan::vec3")]
    pub principal_moments_kg_mm2: [f64; 3],
    /// Height of the centre of mass over the contact (mm).
    #[serde(deserialize_with = "nan::f64")]
    pub com_height_mm: f64,
    #[serde(deserialize_with = "nan::f64")]
    pub min_spin_rate_rad_s: f64,
}

/// Standing quantities (§4.4) of a body on its support polygon.
#[derive(Clone, Debug, Default, PartialEq, Serialize, Deserialize)]
pub struct StandMetrics {
    pub support_polygon_mm: Vec<[f64; 2]>,
    pub target_mm: [f64; 2],
    /// Horizontal distance from the centre of mass to the target (mm).
    #[serde(deserialize_with = "nan::f64")]
    pub com_offset_mm: f64,
    pub com_inside_support: bool,
    /// Height of the centre of mass over the ground (mm).
    #[serde(deserialize_with = "nan::f64")]
    pub com_height_mm: f64,
    /// The smallest static tip-over angle (°) of the convex hull rolled about a support edge's
    /// direction (`apps::support::Base::tip_over_angle_deg`): ≤ 0 when the body cannot stand.
    #[serde(deserialize_with = "nan::f64")]
    pub tip_over_angle_deg: f64,
}

/// Hydrostatics of the carved body floating at the target waterline.
#[derive(Clone, Debug, Default, PartialEq, Serialize, Deserialize)]
pub struct FloatHydrostatics {
    pub gm_mm: GmReport,
    pub gz_curve: Vec<GzPointReport>,
    /// Null when GZ stays positive over the curve.
    pub vanishing_angle_deg: Option<f64>,
    #[serde(deserialize_with = "nan::f64")]
    pub max_gz_mm: f64,
    #[serde(deserialize_with = "nan::f64")]
    pub max_gz_heel_deg: f64,
    pub equilibrium: EquilibriumReport,
    pub gz_naval: GzNaval,
}

/// Metacentric heights (mm): the least, its axis (° from +x), and about x and y.
#[derive(Clone, Debug, Default, PartialEq, Serialize, Deserialize)]
pub struct GmReport {
    #[serde(deserialize_with = "nan::f64")]
    pub min: f64,
    #[serde(deserialize_with = "nan::f64")]
    pub min_axis_deg: f64,
    #[serde(deserialize_with = "nan::f64")]
    pub about_x: f64,
    #[serde(deserialize_with = "nan::f64")]
    pub about_y: f64,
}

/// A point of a GZ curve.
#[derive(Clone, Copy, Debug, PartialEq, Serialize, Deserialize)]
pub struct GzPointReport {
    #[serde(deserialize_with = "nan::f64")]
    pub heel_deg: f64,
    #[serde(deserialize_with = "nan::f64")]
    pub gz_mm: f64,
}

/// The free-floating equilibrium pose.
#[derive(Clone, Debug, Default, PartialEq, Serialize, Deserialize)]
pub struct EquilibriumReport {
    #[serde(deserialize_with = "nan::f64")]
    pub draft_mm: f64,
    #[serde(deserialize_with = "nan::f64")]
    pub heel_deg: f64,
    #[serde(deserialize_with = "nan::f64")]
    pub trim_deg: f64,
    pub converged: bool,
    pub stable: bool,
}

/// GZ as naval tools give it, about x and about the weakest-GM axis.
#[derive(Clone, Debug, Default, PartialEq, Serialize, Deserialize)]
pub struct GzNaval {
    pub about_x: GzNavalCurves,
    pub about_weakest_axis: GzNavalCurves,
}

/// GZ about one axis with fixed trim and with free trim.
#[derive(Clone, Debug, Default, PartialEq, Serialize, Deserialize)]
pub struct GzNavalCurves {
    #[serde(deserialize_with = "nan::f64")]
    pub axis_deg: f64,
    pub fixed_trim: Vec<GzPointReport>,
    pub free_trim: Vec<GzPointReport>,
}

/// Deserializers for numbers a JSON file may hold as `null` (NaN and infinities as
/// serde_json writes them), and for keys that are written as `null` rather than left out.
pub mod nan {
    use serde::{Deserialize, Deserializer};

    /// A number, `null` read as NaN.
    pub fn f64<'de, D: Deserializer<'de>>(d: D) -> Result<f64, D::Error> {
        Ok(Option::<f64>::deserialize(d)?.unwrap_or(f64::NAN))
    }

    /// Three numbers, each `null` read as NaN.
    pub fn vec3<'de, D: Deserializer<'de>>(d: D) -> Result<[f64; 3], D::Error> {
        Ok(<[Option<f64>; 3]>::deserialize(d)?.map(|v| v.unwrap_or(f64::NAN)))
    }

    /// A 3×3 matrix (rows), each `null` read as NaN.
    pub fn mat3<'de, D: Deserializer<'de>>(d: D) -> Result<[[f64; 3]; 3], D::Error> {
        Ok(<[[Option<f64>; 3]; 3]>::deserialize(d)?.map(|r| r.map(|v| v.unwrap_or(f64::NAN))))
    }

    /// A list of numbers, each `null` read as NaN.
    pub fn vec<'de, D: Deserializer<'de>>(d: D) -> Result<Vec<f64>, D::Error> {
        Ok(Vec::<Option<f64>>::deserialize(d)?.into_iter().map(|v| v.unwrap_or(f64::NAN)).collect())
    }

    /// An optional number left out when `None`: its key with `null` is a NaN (use with `default`).
    pub fn some<'de, D: Deserializer<'de>>(d: D) -> Result<Option<f64>, D::Error> {
        Ok(Some(Option::<f64>::deserialize(d)?.unwrap_or(f64::NAN)))
    }

    /// A flattened optional part: `None` unless the keys left in the object make one. Unlike
    /// serde's own flattened `Option`, trying one part takes no key away from the next (a
    /// spin and a stand body share `com_height_mm`).
    pub fn flat<'de, D: Deserializer<'de>, T: serde::de::DeserializeOwned>(d: D) -> Result<Option<T>, D::Error> {
        let v = serde_json::Value::deserialize(d)?;
        Ok(serde_json::from_value(v).ok())
    }

    /// An optional value whose key must be there (written as `null` when `None`): with it, a
    /// flattened struct of such fields reads back as absent when its keys are.
    pub fn present<'de, D: Deserializer<'de>, T: Deserialize<'de>>(d: D) -> Result<Option<T>, D::Error> {
        Option::<T>::deserialize(d)
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::carve::optimize::StopReason;

    /// Written as JSON text and read back, `r` writes the same JSON again.
    fn round_trip(r: &Report) {
        let text = serde_json::to_string_pretty(r).unwrap();
        let back: Report = serde_json::from_str(&text).unwrap_or_else(|e| panic!("{e}\n{text}"));
        assert_eq!(serde_json::to_string_pretty(&back).unwrap(), text);
    }

    fn body(extra: impl FnOnce(&mut BodyReport)) -> BodyReport {
        let mut b = BodyReport {
            volume_mm3: 1000.0,
            mass_kg: 0.25,
            com_mm: [0.5, -1.5, 2.0],
            inertia_com_kg_mm2: [[1.0, 0.0, 0.0], [0.0, 2.0, 0.0], [0.0, 0.0, f64::NAN]],
            ..Default::default()
        };
        extra(&mut b);
        b
    }

    fn base(app: App) -> Report {
        Report {
            app,
            outer_mesh: "outer.obj".into(),
            interior_mesh: "interior.obj".into(),
            printable_mesh: "hollow.stl".into(),
            input: Input {
                model: "m.obj".into(),
                reading: Some(Reading { up: None, material: Some("pla".into()), units_to_mm: None }),
                thickness_mm: Some(1.5),
                density_kg_m3: Some(1200.0),
                ..Default::default()
            },
            steps: vec![StepSummary {
                name: "main".into(),
                iterations: 3,
                seconds: 0.5,
                objective_start: 2.0,
                objective_end: 1.0,
                stop: StopReason::Converged,
                screened: 0,
            }],
            // An empty void: no wall to measure.
            min_wall_mm: f64::INFINITY,
            min_wall_at_mm: [f64::NAN; 3],
            wall_required_mm: 1.5,
            goal: GoalReport {
                asked: "x".into(),
                met: false,
                criteria: vec![CriterionReport {
                    quantity: "q".into(),
                    asked: "≤ 1".into(),
                    limit: 1.0,
                    reached: None,
                    miss: None,
                    met: false,
                }],
                missed: Some("q".into()),
                what_to_try: vec!["more".into()],
            },
            printing: Some(Printing { assumption: "solid".into(), warning: None }),
            ..Default::default()
        }
    }

    #[test]
    fn reports_with_nan_and_null_read_back_as_written() {
        let gz = vec![GzPointReport { heel_deg: 0.0, gz_mm: 0.0 }, GzPointReport { heel_deg: 10.0, gz_mm: f64::NAN }];
        let hydro = FloatHydrostatics {
            gm_mm: GmReport { min: f64::NAN, min_axis_deg: 90.0, about_x: 1.0, about_y: 2.0 },
            gz_curve: gz.clone(),
            vanishing_angle_deg: None,
            max_gz_mm: f64::NEG_INFINITY,
            max_gz_heel_deg: f64::NAN,
            equilibrium: EquilibriumReport { draft_mm: f64::NAN, ..Default::default() },
            gz_naval: GzNaval {
                about_x: GzNavalCurves { axis_deg: 0.0, fixed_trim: gz.clone(), free_trim: gz.clone() },
                about_weakest_axis: GzNavalCurves { axis_deg: f64::NAN, fixed_trim: vec![], free_trim: gz.clone() },
            },
        };
        let balance = FloatBalance { volume_rel_error: f64::NAN, com_cob_offset_mm: 0.5, com_above_cob_mm: 1.0 };
        let mut float = base(App::Float);
        float.before = body(|b| b.balance = Some(balance.clone()));
        float.after = body(|b| {
            b.balance = Some(balance.clone());
            b.hydrostatics = Some(hydro);
        });
        float.target = Some(FloatTargetReport {
            displaced_volume_mm3: 1.0,
            target_volume_mm3: f64::NAN,
            cob_mm: [f64::NAN, 0.0, 1.0],
            waterline_z_mm: 3.0,
        });
        float.bound = Some(BoundReport { figures: None, note: Some("not closed".into()) });
        let case = |name: &str| CaseReport {
            case: name.into(),
            density_factor: 1.0,
            com_mm: [0.0, f64::NAN, 0.0],
            float: Some(FloatCase { mass_kg: 0.25, gz_curve: gz.clone(), pose: None, failure: Some("sinks".into()) }),
            ..Default::default()
        };
        float.tolerance = Some(ToleranceReport {
            cases: vec![case("nominal"), case("density_plus_3pct")],
            warnings: vec!["w".into()],
            summary: "s".into(),
            ..Default::default()
        });
        round_trip(&float);

        let mut stand = base(App::Stand);
        let metrics = StandMetrics {
            support_polygon_mm: vec![[0.0, 0.0], [1.0, 0.0], [0.0, 1.0]],
            tip_over_angle_deg: f64::NAN,
            com_height_mm: 4.0,
            ..Default::default()
        };
        stand.before = body(|b| b.stand = Some(metrics.clone()));
        stand.after = body(|b| {
            b.stand = Some(metrics.clone());
            b.target_reached = Some(true);
        });
        stand.bound = Some(BoundReport {
            figures: Some(BoundFigures {
                c_z_inner_mm: None,
                c_z_min_mm: f64::NAN,
                cells_free: 2,
                cells_partial: 3,
                discretisation_error_mm: Some(0.5),
                dual_converged: true,
                frame_origin_mm: [0.0; 3],
                gap_mm: None,
                gap_percent_of_height: None,
                method: "m".into(),
                resolution_mm: 1.0,
                seconds: 0.25,
                threshold_multipliers: [1.0, f64::NAN, 2.0],
            }),
            note: None,
        });
        let stand_case = StandCase {
            com_height_mm: f64::NAN,
            edge_distance_mm: 1.0,
            tip_over_angle_deg: 2.0,
            lever_curve: vec![LeverPointReport { tilt_deg: 0.0, lever_mm: 1.5 }],
        };
        stand.tolerance = Some(ToleranceReport {
            cases: vec![CaseReport { case: "nominal".into(), stand: Some(stand_case), ..Default::default() }],
            ..Default::default()
        });
        round_trip(&stand);

        let mut spin = base(App::Spin);
        let top = SpinMetrics { ia_over_ic: f64::NAN, min_spin_rate_rad_s: f64::INFINITY, ..Default::default() };
        spin.before = body(|b| b.spin = Some(top.clone()));
        spin.after = body(|b| b.spin = Some(top.clone()));
        spin.contact_radius_mm = Some(0.5);
        spin.input.contact_mm = Some([0.0, 0.0, 0.0]);
        round_trip(&spin);

        // A built-in model: no reading keys at all, which must not come back as nulls.
        let mut carve = base(App::Carve);
        carve.input.reading = None;
        carve.input.target_com_mm = Some([1.0, 2.0, 3.0]);
        carve.after.distance_to_target_mm = Some(f64::NAN);
        carve.printing = None;
        round_trip(&carve);
        let text = serde_json::to_string(&carve).unwrap();
        assert!(!text.contains("\"up\""), "{text}");
        assert_eq!(serde_json::from_str::<Report>(&text).unwrap().input.reading, None);
    }
}
