//! report.json of a carving run as one set of types ([`Report`]), and the figures of each
//! application that go into it.

use super::support;
use super::CarveOutcome;
use crate::carve::objectives;
use crate::carve::StepSummary;
use crate::error::Result;
use crate::hydro::{self, Body, EquilibriumOptions};
use crate::mass::{MassProperties, Moments};
use crate::mesh::TriMesh;
use glam::{DMat3, DVec2, DVec3};
use serde::{Deserialize, Serialize};

pub use crate::units::G;
use crate::units::{KG_MM2_TO_KG_M2, MM_TO_M};

/// report.json: what every application writes (the contract of README's "report.json"), with
/// the parts that belong to one application present only for it.
#[derive(Clone, Debug, Default, PartialEq, Serialize, Deserialize)]
pub struct Report {
    /// carve, float, spin or stand.
    pub app: String,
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
    pub frame_origin_mm: [f64; 3],
    /// The wall as printed (mm; null for an empty void), where, and the area thinner than asked (mm²).
    pub min_wall_mm: f64,
    pub min_wall_at_mm: [f64; 3],
    pub thin_wall_area_mm2: f64,
    pub wall_required_mm: f64,
    pub void: VoidReport,
    pub seconds_total: f64,
    /// float: the waterline and what must float at it.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub target: Option<FloatTargetReport>,
    /// spin, default contact: the tip's radius of curvature (mm).
    #[serde(default, skip_serializing_if = "Option::is_none")]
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
    #[serde(flatten, default, skip_serializing_if = "Option::is_none")]
    pub reading: Option<Reading>,
    /// carve: where the centre of mass should go (mm).
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub target_com_mm: Option<[f64; 3]>,
    /// float: immersion depth from the lowest point (mm).
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub draft_mm: Option<f64>,
    /// spin: the contact point (mm).
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub contact_mm: Option<[f64; 3]>,
    /// stand: vertices within this height of the lowest point touch the ground (mm).
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub contact_tolerance_mm: Option<f64>,
    /// Minimum wall thickness (mm).
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub thickness_mm: Option<f64>,
    /// Material density (kg/m³).
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub density_kg_m3: Option<f64>,
    /// float: fluid density (kg/m³).
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub fluid_density_kg_m3: Option<f64>,
    /// carve: weight of the smoothness energy.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub smooth: Option<f64>,
}

/// How a model file was read: its up direction, material name and unit (null when not given).
#[derive(Clone, Debug, Default, PartialEq, Serialize, Deserialize)]
pub struct Reading {
    pub up: Option<[f64; 3]>,
    pub material: Option<String>,
    pub units_to_mm: Option<f64>,
}

/// One body of report.json (`before`: the solid model, `after`: the carved one): its mass
/// properties and the application's figures of it.
#[derive(Clone, Debug, Default, PartialEq, Serialize, Deserialize)]
pub struct BodyReport {
    pub volume_mm3: f64,
    pub mass_kg: f64,
    pub com_mm: [f64; 3],
    pub inertia_com_kg_mm2: [[f64; 3]; 3],
    /// carve: distance from the centre of mass to the target (mm).
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub distance_to_target_mm: Option<f64>,
    #[serde(flatten, default, skip_serializing_if = "Option::is_none")]
    pub balance: Option<FloatBalance>,
    /// float, after: hydrostatics at the target waterline.
    #[serde(flatten, default, skip_serializing_if = "Option::is_none")]
    pub hydrostatics: Option<FloatHydrostatics>,
    /// spin: the top's figures.
    #[serde(flatten, default, skip_serializing_if = "Option::is_none")]
    pub spin: Option<SpinMetrics>,
    /// stand: the standing figures.
    #[serde(flatten, default, skip_serializing_if = "Option::is_none")]
    pub stand: Option<StandMetrics>,
    /// stand, after: whether the centre of mass reached the target.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub target_reached: Option<bool>,
}

/// float: the body against the target volume and the centre of buoyancy.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
pub struct FloatBalance {
    /// (V − V_target) / V_target.
    pub volume_rel_error: f64,
    /// Horizontal distance from the centre of mass to the centre of buoyancy (mm).
    pub com_cob_offset_mm: f64,
    /// Height of the centre of mass over the centre of buoyancy (mm).
    pub com_above_cob_mm: f64,
}

/// The carved void's mesh and volume.
#[derive(Clone, Debug, Default, PartialEq, Serialize, Deserialize)]
pub struct VoidReport {
    pub initial_vertices: usize,
    pub final_vertices: usize,
    pub final_triangles: usize,
    pub volume_mm3: f64,
}

/// float: the waterline and what must float at it.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
pub struct FloatTargetReport {
    pub displaced_volume_mm3: f64,
    pub target_volume_mm3: f64,
    pub cob_mm: [f64; 3],
    pub waterline_z_mm: f64,
}

/// report.json's `bound`: the bound's figures, a note on why it does not apply, or both.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
pub struct BoundReport {
    #[serde(flatten, default, skip_serializing_if = "Option::is_none")]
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
    pub c_z_min_mm: f64,
    pub cells_free: usize,
    pub cells_partial: usize,
    pub discretisation_error_mm: Option<f64>,
    pub frame_origin_mm: [f64; 3],
    /// The result's c_z above the bound (mm), when the bound applies to it.
    pub gap_mm: Option<f64>,
    pub gap_percent_of_height: Option<f64>,
    pub method: String,
    pub resolution_mm: f64,
    pub seconds: f64,
    pub threshold_multipliers: [f64; 3],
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
    pub density_rel: f64,
    pub void_offset_mm: f64,
    pub com_shift_mm: f64,
}

/// One case of the table: the deviation, the printed body's centre of mass, whether the goal
/// still holds, and the application's figures.
#[derive(Clone, Debug, Default, PartialEq, Serialize, Deserialize)]
pub struct CaseReport {
    pub case: String,
    pub density_factor: f64,
    pub void_offset_mm: f64,
    pub com_mm: [f64; 3],
    pub goal_holds: bool,
    #[serde(flatten, default, skip_serializing_if = "Option::is_none")]
    pub float: Option<FloatCase>,
    #[serde(flatten, default, skip_serializing_if = "Option::is_none")]
    pub stand: Option<StandCase>,
    #[serde(flatten, default, skip_serializing_if = "Option::is_none")]
    pub spin: Option<SpinCase>,
}

/// float: the case's mass, GZ curve, and free-floating pose or why there is none.
#[derive(Clone, Debug, Default, PartialEq, Serialize, Deserialize)]
pub struct FloatCase {
    pub mass_kg: f64,
    pub gz_curve: Vec<GzPointReport>,
    #[serde(flatten, default, skip_serializing_if = "Option::is_none")]
    pub pose: Option<FloatPoseReport>,
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub failure: Option<String>,
}

/// float: the free-floating pose of a case.
#[derive(Clone, Debug, Default, PartialEq, Serialize, Deserialize)]
pub struct FloatPoseReport {
    pub draft_mm: f64,
    pub heel_deg: f64,
    pub trim_deg: f64,
    pub gm_min_mm: f64,
    pub equilibrium_converged: bool,
}

/// stand: the case's centre of mass over the support.
#[derive(Clone, Debug, Default, PartialEq, Serialize, Deserialize)]
pub struct StandCase {
    pub com_height_mm: f64,
    pub edge_distance_mm: f64,
    pub tip_over_angle_deg: f64,
}

/// spin: the case's top figures.
#[derive(Clone, Debug, Default, PartialEq, Serialize, Deserialize)]
pub struct SpinCase {
    pub com_axis_offset_mm: f64,
    pub lean_deg: f64,
    pub axis_tilt_deg: f64,
    pub min_spin_rate_rad_s: f64,
}

fn v3(v: DVec3) -> [f64; 3] {
    [v.x, v.y, v.z]
}

fn m3(m: DMat3) -> [[f64; 3]; 3] {
    [[m.x_axis.x, m.y_axis.x, m.z_axis.x], [m.x_axis.y, m.y_axis.y, m.z_axis.y], [m.x_axis.z, m.y_axis.z, m.z_axis.z]]
}

/// Volume, mass, centre of mass and inertia of a body.
pub fn body_report(m: &Moments, mp: &MassProperties) -> BodyReport {
    BodyReport {
        volume_mm3: m.volume(),
        mass_kg: mp.mass,
        com_mm: v3(mp.com),
        inertia_com_kg_mm2: m3(mp.inertia_com),
        distance_to_target_mm: None,
        balance: None,
        hydrostatics: None,
        spin: None,
        stand: None,
        target_reached: None,
    }
}

/// The keys every application writes; the application adds its own, then its goal.
pub fn base(app: &str, input: Input, out: &CarveOutcome) -> Report {
    let steps = out.steps.clone();
    Report {
        app: app.into(),
        outer_mesh: "outer.obj".into(),
        interior_mesh: "interior.obj".into(),
        printable_mesh: "hollow.stl".into(),
        input,
        before: body_report(&out.solid_moments, &out.before),
        after: body_report(&out.carved_moments, &out.after),
        steps,
        frame_origin_mm: v3(out.frame_origin),
        min_wall_mm: out.wall.min_wall_mm,
        min_wall_at_mm: out.wall.min_wall_at_mm,
        thin_wall_area_mm2: out.wall.thin_wall_area_mm2,
        wall_required_mm: out.wall.required_mm,
        void: VoidReport {
            initial_vertices: out.initial_void_vertices,
            final_vertices: out.void.vertex_count(),
            final_triangles: out.void.triangle_count(),
            volume_mm3: Moments::of_mesh(&out.void).volume(),
        },
        seconds_total: out.seconds,
        target: None,
        contact_radius_mm: None,
        bound: None,
        tolerance: None,
        goal_met: false,
        goal: GoalReport::default(),
        printing: None,
    }
}

/// Spinning-top quantities (§4.3, DESIGN.md §5) of a body about the vertical through the contact.
#[derive(Clone, Debug, Default, PartialEq, Serialize, Deserialize)]
pub struct SpinMetrics {
    /// Horizontal distance from the centre of mass to the spin axis (mm).
    pub com_axis_offset_mm: f64,
    /// Angle between the largest principal axis and z (°).
    pub axis_tilt_deg: f64,
    pub ia_over_ic: f64,
    pub ib_over_ic: f64,
    /// Eq. 38: ½ ((I_a/I_c)² + (I_b/I_c)²).
    pub spin_energy: f64,
    pub principal_moments_kg_mm2: [f64; 3],
    /// Height of the centre of mass over the contact (mm).
    pub com_height_mm: f64,
    pub min_spin_rate_rad_s: f64,
}

/// Standing quantities (§4.4) of a body on its support polygon.
#[derive(Clone, Debug, Default, PartialEq, Serialize, Deserialize)]
pub struct StandMetrics {
    pub support_polygon_mm: Vec<[f64; 2]>,
    pub target_mm: [f64; 2],
    /// Horizontal distance from the centre of mass to the target (mm).
    pub com_offset_mm: f64,
    pub com_inside_support: bool,
    /// Height of the centre of mass over the ground (mm).
    pub com_height_mm: f64,
    pub tip_over_angle_deg: f64,
}

/// Hydrostatics of the carved body floating at the target waterline.
#[derive(Clone, Debug, Default, PartialEq, Serialize, Deserialize)]
pub struct FloatHydrostatics {
    pub gm_mm: GmReport,
    pub gz_curve: Vec<GzPointReport>,
    /// Null when GZ stays positive over the curve.
    pub vanishing_angle_deg: Option<f64>,
    pub max_gz_mm: f64,
    pub max_gz_heel_deg: f64,
    pub equilibrium: EquilibriumReport,
    pub gz_naval: GzNaval,
}

/// Metacentric heights (mm): the least, its axis (° from +x), and about x and y.
#[derive(Clone, Debug, Default, PartialEq, Serialize, Deserialize)]
pub struct GmReport {
    pub min: f64,
    pub min_axis_deg: f64,
    pub about_x: f64,
    pub about_y: f64,
}

/// A point of a GZ curve.
#[derive(Clone, Copy, Debug, PartialEq, Serialize, Deserialize)]
pub struct GzPointReport {
    pub heel_deg: f64,
    pub gz_mm: f64,
}

/// The free-floating equilibrium pose.
#[derive(Clone, Debug, Default, PartialEq, Serialize, Deserialize)]
pub struct EquilibriumReport {
    pub draft_mm: f64,
    pub heel_deg: f64,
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
    pub axis_deg: f64,
    pub fixed_trim: Vec<GzPointReport>,
    pub free_trim: Vec<GzPointReport>,
}

/// Spinning-top quantities of a body about the vertical through `contact`.
pub fn spin_metrics(m: &Moments, mp: &MassProperties, contact: DVec3) -> SpinMetrics {
    let (ia, ib) = objectives::spin_ratios(&m.0);
    let energy = 0.5 * (ia * ia + ib * ib);
    let (vals, _) = mp.principal();
    let l_mm = mp.com.z - contact.z;
    SpinMetrics {
        com_axis_offset_mm: (mp.com.x - contact.x).hypot(mp.com.y - contact.y),
        axis_tilt_deg: axis_tilt_deg(mp),
        ia_over_ic: ia,
        ib_over_ic: ib,
        spin_energy: energy,
        principal_moments_kg_mm2: v3(vals),
        com_height_mm: l_mm,
        min_spin_rate_rad_s: min_spin_rate(mp, contact),
    }
}

/// Angle (degrees) between the largest principal axis of inertia and z.
pub fn axis_tilt_deg(mp: &MassProperties) -> f64 {
    let (_, axes) = mp.principal();
    axes.col(2).z.abs().clamp(-1.0, 1.0).acos().to_degrees()
}

/// The sleeping-top criterion `ω_min = sqrt(4 m g l I_⊥) / I_c` (rad/s), with `l` the height
/// of the centre of mass over the contact, `I_⊥` the largest horizontal moment about the
/// contact point (the larger eigenvalue of the horizontal block of the inertia tensor there)
/// and `I_c` the moment about the spin axis (SI units inside).
pub fn min_spin_rate(mp: &MassProperties, contact: DVec3) -> f64 {
    let ip = mp.inertia_about(contact);
    let (a, b, c) = (ip.x_axis.x, ip.y_axis.y, ip.y_axis.x);
    let i_perp = (0.5 * (a + b) + (0.25 * (a - b) * (a - b) + c * c).sqrt()) * KG_MM2_TO_KG_M2;
    let i_c = mp.inertia_com.z_axis.z * KG_MM2_TO_KG_M2;
    let l = (mp.com.z - contact.z) * MM_TO_M;
    if l <= 0.0 {
        return 0.0;
    }
    (4.0 * mp.mass * G * l * i_perp).sqrt() / i_c
}

/// Standing quantities (§4.4) of a body on its support polygon.
pub fn stand_metrics(mp: &MassProperties, poly: &[DVec2], target: DVec2, z_min: f64) -> StandMetrics {
    let c = DVec2::new(mp.com.x, mp.com.y);
    StandMetrics {
        support_polygon_mm: poly.iter().map(|p| [p.x, p.y]).collect(),
        target_mm: [target.x, target.y],
        com_offset_mm: (c - target).length(),
        com_inside_support: support::inside_distance(poly, c) > 0.0,
        com_height_mm: mp.com.z - z_min,
        tip_over_angle_deg: support::tip_over_angle_deg(poly, mp.com, z_min),
    }
}

fn gz_points(points: &[hydro::GzPoint]) -> Vec<GzPointReport> {
    points.iter().map(|p| GzPointReport { heel_deg: p.heel_deg, gz_mm: p.gz_mm }).collect()
}

/// Hydrostatics of a body floating with its outer surface `outer` at a fixed waterline:
/// GM in every direction, the GZ curve and the free-floating equilibrium pose.
pub fn float_metrics(
    outer: &TriMesh,
    mp: &MassProperties,
    waterline_z: f64,
    fluid_density: f64,
) -> Result<FloatHydrostatics> {
    let body = Body::new(outer.clone(), mp.mass, mp.com)?;
    let h = hydro::hydrostatics_at(outer, waterline_z, mp.com, fluid_density)?;
    let stab = body.large_angle_stability(fluid_density, 0.0)?;
    let eq = body.free_equilibrium(fluid_density, &EquilibriumOptions::default())?;
    Ok(FloatHydrostatics {
        gm_mm: GmReport { min: h.gm_min, min_axis_deg: h.gm_min_axis_deg, about_x: h.gm_x, about_y: h.gm_y },
        gz_curve: stab.points.iter().map(|p| GzPointReport { heel_deg: p.heel_deg, gz_mm: p.gz_mm }).collect(),
        vanishing_angle_deg: stab.summary.vanishing_deg,
        max_gz_mm: stab.summary.max_gz_mm,
        max_gz_heel_deg: stab.summary.max_gz_deg,
        equilibrium: EquilibriumReport {
            draft_mm: eq.draft,
            heel_deg: eq.heel_deg,
            trim_deg: eq.trim_deg,
            converged: eq.converged,
            stable: eq.stable,
        },
        gz_naval: gz_naval(outer, mp, fluid_density, h.gm_min_axis_deg)?,
    })
}

/// GZ as naval tools give it: about x and about the weakest-GM axis, each with fixed trim
/// and with free trim (trim solved at each heel), every 5° from 0° to 90°.
fn gz_naval(outer: &TriMesh, mp: &MassProperties, fluid_density: f64, weakest_deg: f64) -> Result<GzNaval> {
    let angles: Vec<f64> = (0..=18).map(|k| 5.0 * k as f64).collect();
    let curve = |axis: f64, free: bool| -> Result<Vec<GzPointReport>> {
        let pts = if free {
            hydro::gz_curve_free_trim(outer, mp.mass, mp.com, fluid_density, axis, &angles)?
        } else {
            hydro::gz_curve(outer, mp.mass, mp.com, fluid_density, axis, &angles)?
        };
        Ok(gz_points(&pts))
    };
    Ok(GzNaval {
        about_x: GzNavalCurves { axis_deg: 0.0, fixed_trim: curve(0.0, false)?, free_trim: curve(0.0, true)? },
        about_weakest_axis: GzNavalCurves {
            axis_deg: weakest_deg,
            fixed_trim: curve(weakest_deg, false)?,
            free_trim: curve(weakest_deg, true)?,
        },
    })
}
