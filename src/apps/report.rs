//! report.json of a carving run: its types ([`Report`], defined in [`crate::report`] and
//! re-exported here), and the figures of each application that go into it.

use super::support;
use super::CarveOutcome;
use crate::carve::objectives;
use crate::error::Result;
use crate::hydro::{self, Body, EquilibriumOptions};
use crate::mass::{MassProperties, Moments};
use crate::mesh::TriMesh;
use glam::{DMat3, DVec2, DVec3};

pub use crate::report::*;
pub use crate::units::G;
use crate::units::{KG_MM2_TO_KG_M2, MM_TO_M};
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
pub fn base(app: App, input: Input, out: &CarveOutcome) -> Report {
    let steps = out.steps.clone();
    Report {
        app,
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
pub fn stand_metrics(mp: &MassProperties, base: &support::Base, target: DVec2) -> StandMetrics {
    let (poly, z_min) = (&base.polygon, base.z_min);
    let c = DVec2::new(mp.com.x, mp.com.y);
    StandMetrics {
        support_polygon_mm: poly.iter().map(|p| [p.x, p.y]).collect(),
        target_mm: [target.x, target.y],
        com_offset_mm: (c - target).length(),
        com_inside_support: support::inside_distance(poly, c) > 0.0,
        com_height_mm: mp.com.z - z_min,
        tip_over_angle_deg: base.tip_over_angle_deg(mp.com),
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
    // The four curves are independent: computed side by side.
    let both = |axis: f64| rayon::join(|| curve(axis, false), || curve(axis, true));
    let ((x_fixed, x_free), (w_fixed, w_free)) = rayon::join(|| both(0.0), || both(weakest_deg));
    Ok(GzNaval {
        about_x: GzNavalCurves { axis_deg: 0.0, fixed_trim: x_fixed?, free_trim: x_free? },
        about_weakest_axis: GzNavalCurves { axis_deg: weakest_deg, fixed_trim: w_fixed?, free_trim: w_free? },
    })
}
