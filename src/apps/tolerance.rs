//! The printing-tolerance table: the printed body evaluated again as a real print may come out.
//!
//! A print differs from its model. keel re-evaluates the carved result (the meshes it writes)
//! under each of these changes, one at a time, and says whether the goal still holds:
//! - the filament's density ×(1 ± [`DENSITY_REL`]) (mass changes, the centre of mass does not);
//! - the walls [`VOID_OFFSET_MM`] thicker or thinner: the void surface offset uniformly inward
//!   or outward ([`offset_void`]);
//! - the centre of mass [`COM_SHIFT_MM`] off in the worst horizontal direction (infill or
//!   density gradients): toward the weakest-GM heel for float, over the weakest support edge
//!   for stand, sideways for spin. The inertia about the centre of mass is kept.
//!
//! Each case is a direct re-evaluation, not a linearisation: float solves the free-floating
//! equilibrium and GM of the perturbed body, stand recomputes the tip-over angle, spin the
//! sleeping-top rate and the axis tilt.

use super::goal::{FLOAT_LEVEL_DEG, SPIN_TILT_DEG};
use super::report::{
    self, CaseReport, FloatCase, FloatPoseReport, LeverPointReport, Ranges, SpinCase, StandCase, ToleranceReport,
};
use super::support;
use crate::error::Result;
use crate::hydro::{Body, EquilibriumOptions};
use crate::mass::{MassProperties, Moments};
use crate::mesh::TriMesh;
use glam::{DVec2, DVec3};
use rayon::prelude::*;

/// Relative change of the filament density (±).
pub const DENSITY_REL: f64 = 0.03;
/// Uniform offset of the void surface (mm, ±).
pub const VOID_OFFSET_MM: f64 = 0.2;
/// Horizontal displacement of the centre of mass (mm).
pub const COM_SHIFT_MM: f64 = 0.5;

/// One way the print may differ from the model.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum Case {
    Nominal,
    DensityLow,
    DensityHigh,
    WallsThicker,
    WallsThinner,
    ComShift,
}

/// The cases of every table, nominal first.
pub const CASES: [Case; 6] =
    [Case::Nominal, Case::DensityLow, Case::DensityHigh, Case::WallsThicker, Case::WallsThinner, Case::ComShift];

impl Case {
    /// report.json's name of the case.
    pub fn key(self) -> &'static str {
        match self {
            Case::Nominal => "nominal",
            Case::DensityLow => "density_minus_3pct",
            Case::DensityHigh => "density_plus_3pct",
            Case::WallsThicker => "walls_0.2mm_thicker",
            Case::WallsThinner => "walls_0.2mm_thinner",
            Case::ComShift => "com_shifted_0.5mm",
        }
    }

    /// A maker's words for the case, as a subject: "a 3 % denser filament".
    pub fn words(self) -> &'static str {
        match self {
            Case::Nominal => "the model as carved",
            Case::DensityLow => "a 3 % lighter filament",
            Case::DensityHigh => "a 3 % denser filament",
            Case::WallsThicker => "walls 0.2 mm thicker",
            Case::WallsThinner => "walls 0.2 mm thinner",
            Case::ComShift => "a centre of mass 0.5 mm off",
        }
    }

    /// Density factor of the case.
    pub fn density_factor(self) -> f64 {
        match self {
            Case::DensityLow => 1.0 - DENSITY_REL,
            Case::DensityHigh => 1.0 + DENSITY_REL,
            _ => 1.0,
        }
    }

    /// Outward offset of the void surface (mm): positive makes the walls thinner.
    pub fn void_offset(self) -> f64 {
        match self {
            Case::WallsThicker => -VOID_OFFSET_MM,
            Case::WallsThinner => VOID_OFFSET_MM,
            _ => 0.0,
        }
    }
}

/// The void surface moved by `d` mm along its outward normals (positive grows the void). Each
/// vertex moves along its angle-weighted normal n by `d / mean(n · n_f)` over its faces, so that
/// the planes of its faces move by `d` on average: exact for boxes and convex polyhedral corners,
/// first order on a curved surface. Where `|d|` exceeds the local feature size the offset
/// surface may fold; the moments then still count the folded region with its sign.
pub fn offset_void(void: &TriMesh, d: f64) -> TriMesh {
    let n = void.vertex_count();
    let mut normal = vec![DVec3::ZERO; n];
    let mut faces: Vec<Vec<DVec3>> = vec![Vec::new(); n];
    for (t, tri) in void.triangles.iter().enumerate() {
        let nf = void.triangle_cross(t).normalize_or_zero();
        let c = void.corners(t);
        for k in 0..3 {
            let (a, b) = (c[(k + 1) % 3] - c[k], c[(k + 2) % 3] - c[k]);
            let angle = a.angle_between(b);
            if angle.is_finite() {
                normal[tri[k] as usize] += angle * nf;
            }
            faces[tri[k] as usize].push(nf);
        }
    }
    let mut out = void.clone();
    for (v, p) in out.positions.iter_mut().enumerate() {
        let nv = normal[v].normalize_or_zero();
        let fs = &faces[v];
        if fs.is_empty() || nv == DVec3::ZERO {
            continue;
        }
        let mean = fs.iter().map(|f| f.dot(nv)).sum::<f64>() / fs.len() as f64;
        *p += nv * (d / mean.max(0.2));
    }
    out
}

/// Mass properties of the printed body under `case`: `outer − void` with the void offset, the
/// density scaled, and the centre of mass moved by `shift` (mm) when the case is the shift.
pub fn perturbed(outer: &TriMesh, void: &TriMesh, density: f64, case: Case, shift: DVec3) -> MassProperties {
    let mut m = Moments::of_mesh(outer);
    let d = case.void_offset();
    m -= if d == 0.0 { Moments::of_mesh(void) } else { Moments::of_mesh(&offset_void(void, d)) };
    let mut mp = MassProperties::from_moments(&m, density * case.density_factor());
    if case == Case::ComShift {
        mp.com += shift;
    }
    mp
}

/// One row of the float table.
#[derive(Clone, Debug)]
pub struct FloatRow {
    pub case: Case,
    pub mass_kg: f64,
    pub com: DVec3,
    /// The free-floating pose, or why there is none (it sinks).
    pub pose: std::result::Result<FloatPose, String>,
    /// GZ about the nominal weakest-GM axis from the upright pose (heel °, GZ mm).
    pub gz: Vec<(f64, f64)>,
}

/// The free-floating pose of a float case.
#[derive(Clone, Copy, Debug)]
pub struct FloatPose {
    pub draft_mm: f64,
    pub heel_deg: f64,
    pub trim_deg: f64,
    /// GM_min at the upright waterline of the case's mass (mm).
    pub gm_min_mm: f64,
    pub converged: bool,
}

impl FloatPose {
    /// Level (within the goal's limit) and upright-stable.
    pub fn holds(&self) -> bool {
        self.heel_deg.abs().max(self.trim_deg.abs()) <= FLOAT_LEVEL_DEG && self.gm_min_mm > 0.0
    }
}

/// Heel angles of the tolerance GZ curves (°).
fn tolerance_angles() -> Vec<f64> {
    (0..=90).map(|k| 2.0 * k as f64).collect()
}

/// The float table of the printed body (`outer`, `void`, material `density` kg/m³) in a fluid
/// of `fluid_density` kg/m³.
pub fn float_table(outer: &TriMesh, void: &TriMesh, density: f64, fluid_density: f64) -> Result<Vec<FloatRow>> {
    let nominal = perturbed(outer, void, density, Case::Nominal, DVec3::ZERO);
    let h = Body::new(outer.clone(), nominal.mass, nominal.com)?.hydrostatics(fluid_density)?;
    let axis_deg = h.gm_min_axis_deg;
    let a = axis_deg.to_radians();
    // Positive heel about u lowers the side along u × z: the centre of mass moved there heels it.
    let shift = DVec3::new(a.cos(), a.sin(), 0.0).cross(DVec3::Z) * COM_SHIFT_MM;
    let angles = tolerance_angles();
    CASES
        .par_iter()
        .map(|&case| {
            let mp = perturbed(outer, void, density, case, shift);
            let body = Body::new(outer.clone(), mp.mass, mp.com)?;
            let pose = (|| -> Result<FloatPose> {
                let eq = body.free_equilibrium(fluid_density, &EquilibriumOptions::default())?;
                let hs = body.hydrostatics(fluid_density)?;
                Ok(FloatPose {
                    draft_mm: eq.draft,
                    heel_deg: eq.heel_deg,
                    trim_deg: eq.trim_deg,
                    gm_min_mm: hs.gm_min,
                    converged: eq.converged,
                })
            })()
            .map_err(|e| e.to_string());
            let gz = match &pose {
                Ok(_) => {
                    body.gz_curve(fluid_density, axis_deg, &angles)?.iter().map(|p| (p.heel_deg, p.gz_mm)).collect()
                }
                Err(_) => Vec::new(),
            };
            Ok(FloatRow { case, mass_kg: mp.mass, com: mp.com, pose, gz })
        })
        .collect()
}

/// One row of the stand table.
#[derive(Clone, Debug)]
pub struct StandRow {
    pub case: Case,
    pub com: DVec3,
    /// Height of the centre of mass over the base (mm).
    pub com_height_mm: f64,
    /// Distance of the centre of mass inside the support polygon (mm; negative outside).
    pub edge_distance_mm: f64,
    pub tip_over_deg: f64,
    /// (tilt °, righting lever mm) about the weakest support edge, 0° to 90° every half degree.
    pub lever: Vec<(f64, f64)>,
}

impl StandRow {
    pub fn holds(&self) -> bool {
        self.tip_over_deg > 0.0
    }
}

/// The stand table on the support polygon `poly` at height `z_min`.
pub fn stand_table(outer: &TriMesh, void: &TriMesh, density: f64, base: &support::Base) -> Vec<StandRow> {
    let (poly, z_min) = (&base.polygon, base.z_min);
    let nominal = perturbed(outer, void, density, Case::Nominal, DVec3::ZERO);
    // The worst horizontal shift: over the weakest support edge (its outward normal, the way
    // a positive turn about it leans the body), which it brings nearest to tipping.
    let worst = base.weakest(nominal.com).map_or(DVec3::ZERO, |(_, dir)| dir.cross(DVec3::Z) * COM_SHIFT_MM);
    let tilts: Vec<f64> = (0..=180).map(|k| 0.5 * k as f64).collect();
    CASES
        .par_iter()
        .map(|&case| {
            let mp = perturbed(outer, void, density, case, worst);
            let weakest = base.weakest(mp.com);
            StandRow {
                case,
                com: mp.com,
                com_height_mm: mp.com.z - z_min,
                edge_distance_mm: support::inside_distance(poly, DVec2::new(mp.com.x, mp.com.y)),
                tip_over_deg: weakest.map_or(f64::NAN, |(angle, _)| angle.to_degrees()),
                lever: weakest.map_or(Vec::new(), |(_, dir)| base.lever_curve(mp.com, dir, &tilts)),
            }
        })
        .collect()
}

/// One row of the spin table.
#[derive(Clone, Copy, Debug)]
pub struct SpinRow {
    pub case: Case,
    pub com: DVec3,
    /// Horizontal distance of the centre of mass from the contact (mm).
    pub com_axis_offset_mm: f64,
    /// Angle between the vertical and the line from the contact to the centre of mass (°): how
    /// far the top leans when it spins about that line.
    pub lean_deg: f64,
    /// Angle of the largest principal axis from z (°).
    pub axis_tilt_deg: f64,
    pub min_spin_rate_rad_s: f64,
}

impl SpinRow {
    /// The largest principal axis still within the goal's tilt of z, and a rate to spin at. The
    /// lean of a shifted centre of mass is reported, not judged: any real top has some.
    pub fn holds(&self) -> bool {
        self.axis_tilt_deg <= SPIN_TILT_DEG && self.min_spin_rate_rad_s > 0.0
    }
}

/// The spin table about the vertical through `contact`.
pub fn spin_table(outer: &TriMesh, void: &TriMesh, density: f64, contact: DVec3) -> Vec<SpinRow> {
    let nominal = perturbed(outer, void, density, Case::Nominal, DVec3::ZERO);
    // Sideways, along the horizontal direction that raises ω_min most (the largest horizontal
    // moment about the contact grows with the offset across its axis).
    let mut shift = DVec3::X * COM_SHIFT_MM;
    let mut best = f64::NEG_INFINITY;
    for k in 0..36 {
        let a = (k as f64 * 5.0).to_radians();
        let s = DVec3::new(a.cos(), a.sin(), 0.0) * COM_SHIFT_MM;
        let w = report::min_spin_rate(&MassProperties { com: nominal.com + s, ..nominal }, contact);
        if w > best {
            best = w;
            shift = s;
        }
    }
    CASES
        .par_iter()
        .map(|&case| {
            let mp = perturbed(outer, void, density, case, shift);
            let off = (mp.com.x - contact.x).hypot(mp.com.y - contact.y);
            SpinRow {
                case,
                com: mp.com,
                com_axis_offset_mm: off,
                lean_deg: off.atan2(mp.com.z - contact.z).to_degrees(),
                axis_tilt_deg: report::axis_tilt_deg(&mp),
                min_spin_rate_rad_s: report::min_spin_rate(&mp, contact),
            }
        })
        .collect()
}

fn ranges() -> Ranges {
    Ranges { density_rel: DENSITY_REL, void_offset_mm: VOID_OFFSET_MM, com_shift_mm: COM_SHIFT_MM }
}

fn case(c: Case, com: DVec3, goal_holds: bool) -> CaseReport {
    CaseReport {
        case: c.key().into(),
        density_factor: c.density_factor(),
        void_offset_mm: c.void_offset(),
        com_mm: [com.x, com.y, com.z],
        goal_holds,
        ..Default::default()
    }
}

/// report.json's `tolerance` for a float table.
pub fn float_report(rows: &[FloatRow]) -> ToleranceReport {
    let cases = rows
        .iter()
        .map(|r| {
            let mut f = FloatCase {
                mass_kg: r.mass_kg,
                gz_curve: r.gz.iter().map(|&(h, g)| report::GzPointReport { heel_deg: h, gz_mm: g }).collect(),
                pose: None,
                failure: None,
            };
            let holds = match &r.pose {
                Ok(p) => {
                    f.pose = Some(FloatPoseReport {
                        draft_mm: p.draft_mm,
                        heel_deg: p.heel_deg,
                        trim_deg: p.trim_deg,
                        gm_min_mm: p.gm_min_mm,
                        equilibrium_converged: p.converged,
                    });
                    p.holds()
                }
                Err(e) => {
                    f.failure = Some(e.clone());
                    false
                }
            };
            CaseReport { float: Some(f), ..case(r.case, r.com, holds) }
        })
        .collect();
    ToleranceReport { ranges: ranges(), cases, warnings: float_warnings(rows), summary: float_text(rows) }
}

fn float_warnings(rows: &[FloatRow]) -> Vec<String> {
    rows.iter()
        .skip(1)
        .filter_map(|r| match &r.pose {
            Err(e) => Some(format!("{}: {e}", r.case.words())),
            Ok(p) if p.gm_min_mm <= 0.0 => Some(format!(
                "{} makes it unstable upright (GM_min {:.2} mm): it capsizes",
                r.case.words(),
                p.gm_min_mm
            )),
            Ok(p) if !p.holds() => Some(format!(
                "{} tilts it to heel {:.2}°, trim {:.2}° (level means within {FLOAT_LEVEL_DEG}°)",
                r.case.words(),
                p.heel_deg,
                p.trim_deg
            )),
            Ok(_) => None,
        })
        .collect()
}

/// "a 3 % denser filament sinks it 0.9 mm deeper, still level; …"
pub fn float_text(rows: &[FloatRow]) -> String {
    let Some(Ok(nom)) = rows.first().map(|r| &r.pose) else {
        return String::new();
    };
    let parts: Vec<String> = rows
        .iter()
        .skip(1)
        .map(|r| match &r.pose {
            Err(_) => format!("{} leaves it with NO floating pose (see the warnings)", r.case.words()),
            Ok(p) => {
                let dd = p.draft_mm - nom.draft_mm;
                let tilt = p.heel_deg.abs().max(p.trim_deg.abs());
                let sink = format!(
                    "{} {:.2} mm {}",
                    if dd >= 0.0 { "sinks it" } else { "lifts it" },
                    dd.abs(),
                    if dd >= 0.0 { "deeper" } else { "higher" }
                );
                if p.gm_min_mm <= 0.0 {
                    format!("{} makes it UNSTABLE (GM_min {:.2} mm)", r.case.words(), p.gm_min_mm)
                } else if tilt <= FLOAT_LEVEL_DEG {
                    format!("{} {sink}, still level", r.case.words())
                } else if r.case == Case::ComShift {
                    // Heeled, the draft from the lowest point is not the level draft: say the heel.
                    format!("{} heels it {tilt:.1}° (NOT level)", r.case.words())
                } else {
                    format!("{} {sink}, NOT level ({tilt:.1}°)", r.case.words())
                }
            }
        })
        .collect();
    parts.join("; ")
}

/// report.json's `tolerance` for a stand table.
pub fn stand_report(rows: &[StandRow]) -> ToleranceReport {
    let cases = rows
        .iter()
        .map(|r| {
            let stand = StandCase {
                com_height_mm: r.com_height_mm,
                edge_distance_mm: r.edge_distance_mm,
                tip_over_angle_deg: r.tip_over_deg,
                lever_curve: r
                    .lever
                    .iter()
                    .map(|&(tilt_deg, lever_mm)| LeverPointReport { tilt_deg, lever_mm })
                    .collect(),
            };
            CaseReport { stand: Some(stand), ..case(r.case, r.com, r.holds()) }
        })
        .collect();
    let warnings: Vec<String> = rows
        .iter()
        .skip(1)
        .filter(|r| !r.holds())
        .map(|r| {
            format!(
                "{} leaves no tip-over margin (tip-over angle {:.1}°): it falls over",
                r.case.words(),
                r.tip_over_deg
            )
        })
        .collect();
    ToleranceReport { ranges: ranges(), cases, warnings, summary: stand_text(rows) }
}

/// "tip-over angle 22.2° to 23.7° (least with walls 0.2 mm thicker)", or which case makes it fall.
pub fn stand_text(rows: &[StandRow]) -> String {
    let (lo, hi) = rows
        .iter()
        .fold((f64::INFINITY, f64::NEG_INFINITY), |(a, b), r| (a.min(r.tip_over_deg), b.max(r.tip_over_deg)));
    let worst = rows.iter().min_by(|a, b| a.tip_over_deg.total_cmp(&b.tip_over_deg));
    match worst {
        Some(w) if lo <= 0.0 => {
            format!("{} makes it FALL OVER (tip-over angle {:.1}°)", w.case.words(), w.tip_over_deg)
        }
        Some(w) => format!("tip-over angle {lo:.1}° to {hi:.1}° (least with {})", w.case.words()),
        None => String::new(),
    }
}

/// report.json's `tolerance` for a spin table.
pub fn spin_report(rows: &[SpinRow]) -> ToleranceReport {
    let cases = rows
        .iter()
        .map(|r| {
            let spin = SpinCase {
                com_axis_offset_mm: r.com_axis_offset_mm,
                lean_deg: r.lean_deg,
                axis_tilt_deg: r.axis_tilt_deg,
                min_spin_rate_rad_s: r.min_spin_rate_rad_s,
            };
            CaseReport { spin: Some(spin), ..case(r.case, r.com, r.holds()) }
        })
        .collect();
    let warnings: Vec<String> = rows
        .iter()
        .skip(1)
        .filter(|r| !r.holds())
        .map(|r| {
            format!(
                "{} tilts the largest principal axis {:.2}° from z (true means within {SPIN_TILT_DEG}°): it wobbles",
                r.case.words(),
                r.axis_tilt_deg
            )
        })
        .collect();
    ToleranceReport { ranges: ranges(), cases, warnings, summary: spin_text(rows) }
}

/// "ω_min 41.3 to 42.4 rad/s; a centre of mass 0.5 mm off leans the spin axis 1.47°; principal
/// axis within 0.071° of z (worst with walls 0.2 mm thinner)".
pub fn spin_text(rows: &[SpinRow]) -> String {
    let (lo, hi) = rows.iter().fold((f64::INFINITY, f64::NEG_INFINITY), |(a, b), r| {
        (a.min(r.min_spin_rate_rad_s), b.max(r.min_spin_rate_rad_s))
    });
    let lean = rows.iter().map(|r| r.lean_deg).fold(0.0, f64::max);
    let tilt = rows.iter().skip(1).max_by(|a, b| a.axis_tilt_deg.total_cmp(&b.axis_tilt_deg));
    match tilt {
        Some(w) => format!(
            "ω_min {lo:.1} to {hi:.1} rad/s; a centre of mass 0.5 mm off leans the spin axis {lean:.2}°; \
             principal axis within {:.3}° of z (worst with {}){}",
            w.axis_tilt_deg,
            w.case.words(),
            if w.holds() { "" } else { ": it WOBBLES" }
        ),
        None => String::new(),
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::mesh::shapes;

    fn cuboid(lo: [f64; 3], hi: [f64; 3]) -> TriMesh {
        shapes::subdivided_cuboid(DVec3::from(lo), DVec3::from(hi), 4)
    }

    fn row(rows: &[FloatRow], case: Case) -> FloatPose {
        rows.iter().find(|r| r.case == case).unwrap().pose.clone().unwrap()
    }

    /// Offsetting a box void by d gives the box with sides 2d longer, exactly; a sphere's gives
    /// the sphere of radius r + d to the polyhedron's first order.
    #[test]
    fn void_offsets_match_the_closed_forms() {
        let b = cuboid([3.0, 4.0, 5.0], [23.0, 14.0, 35.0]);
        for d in [0.2, -0.2, 1.0] {
            let v = Moments::of_mesh(&offset_void(&b, d)).volume();
            let exact = (20.0 + 2.0 * d) * (10.0 + 2.0 * d) * (30.0 + 2.0 * d);
            assert!((v - exact).abs() < 1e-9 * exact, "d {d}: {v} vs {exact}");
        }
        let s = shapes::icosphere(10.0, 4);
        let v0 = Moments::of_mesh(&s).volume();
        for d in [0.2, -0.2] {
            let v = Moments::of_mesh(&offset_void(&s, d)).volume();
            let exact = v0 * (1.0 + d / 10.0f64).powi(3);
            assert!((v - exact).abs() < 2e-3 * (v - v0).abs(), "d {d}: {v} vs {exact}");
        }
    }

    /// A box barge 60 × 40 × 30 mm with a box void (3 mm walls), 1200 kg/m³ in water: the draft,
    /// GM and heel of every case against the wall-sided closed forms.
    #[test]
    fn float_table_of_a_box_barge_matches_the_closed_forms() {
        let (l, b, hgt, m) = (60.0, 40.0, 30.0, 3.0);
        let outer = cuboid([0.0; 3], [l, b, hgt]);
        let void = cuboid([m; 3], [l - m, b - m, hgt - m]);
        let rows = float_table(&outer, &void, 1200.0, 1000.0).unwrap();
        let solid = |d: f64| l * b * hgt - (l - 2.0 * (m - d)) * (b - 2.0 * (m - d)) * (hgt - 2.0 * (m - d));
        // Draft T = V_s ρ / (ρ_f L B); KB = T/2, BM = B²/(12T) about the long axis, KG = H/2.
        let draft = |v: f64, rho: f64| v * rho / (1000.0 * l * b);
        let gm = |t: f64| t / 2.0 + b * b / (12.0 * t) - hgt / 2.0;
        for (case, v, rho) in [
            (Case::Nominal, solid(0.0), 1200.0),
            (Case::DensityLow, solid(0.0), 1164.0),
            (Case::DensityHigh, solid(0.0), 1236.0),
            (Case::WallsThicker, solid(-0.2), 1200.0),
            (Case::WallsThinner, solid(0.2), 1200.0),
        ] {
            let p = row(&rows, case);
            let t = draft(v, rho);
            println!(
                "{}: draft {:.6} (exact {t:.6}), GM {:.6} (exact {:.6})",
                case.key(),
                p.draft_mm,
                p.gm_min_mm,
                gm(t)
            );
            assert!((p.draft_mm - t).abs() < 1e-6, "{case:?}: draft {} vs {t}", p.draft_mm);
            assert!((p.gm_min_mm - gm(t)).abs() < 1e-6, "{case:?}: GM {} vs {}", p.gm_min_mm, gm(t));
            assert!(p.heel_deg.abs() < 1e-3 && p.trim_deg.abs() < 1e-3, "{case:?}: {p:?}");
        }
        // The shifted centre of mass heels it about the long axis: tan θ (GM + BM/2 tan² θ) = δ.
        let t = draft(solid(0.0), 1200.0);
        let (g, bm) = (gm(t), b * b / (12.0 * t));
        let mut x: f64 = 0.0;
        for _ in 0..50 {
            x -= (x * (g + 0.5 * bm * x * x) - COM_SHIFT_MM) / (g + 1.5 * bm * x * x);
        }
        let theta = x.atan().to_degrees();
        let p = row(&rows, Case::ComShift);
        println!("com shift: heel {:.4}° trim {:.4}° (wall-sided {theta:.4}°)", p.heel_deg, p.trim_deg);
        assert!((p.heel_deg.abs() - theta).abs() < 0.01, "heel {} vs {theta}", p.heel_deg);
        assert!(p.trim_deg.abs() < 0.01);
        assert!(!p.holds());
        // Its GZ curve starts at −δ and crosses zero at that heel.
        let gz = &rows.iter().find(|r| r.case == Case::ComShift).unwrap().gz;
        assert!((gz[0].1 + COM_SHIFT_MM).abs() < 1e-9, "GZ(0) = {}", gz[0].1);
        let k = gz.iter().position(|q| q.1 > 0.0).unwrap();
        let cross = gz[k - 1].0 + (gz[k].0 - gz[k - 1].0) * -gz[k - 1].1 / (gz[k].1 - gz[k - 1].1);
        assert!((cross - theta).abs() < 0.1, "GZ crosses zero at {cross}°, closed form {theta}°");
    }

    /// A box standing on its base: the tip-over angle atan(d / h) of every case, with the
    /// centre of mass moved by the offset of an off-centre void and by the worst shift.
    #[test]
    fn stand_table_of_a_box_matches_the_closed_forms() {
        let (l, b, hgt) = (50.0, 40.0, 30.0);
        let outer = cuboid([0.0; 3], [l, b, hgt]);
        // An off-centre void: x from 3 to 30.
        let (lo, hi) = (DVec3::splat(3.0), DVec3::new(30.0, 37.0, 27.0));
        let void = cuboid(lo.into(), hi.into());
        let poly = support::support_polygon(&outer, 0.5);
        let rows = stand_table(&outer, &void, 1200.0, &support::Base::new(&outer, poly));
        let com = |d: f64| {
            let (vl, vh) = (lo - DVec3::splat(d), hi + DVec3::splat(d));
            let vv = (vh - vl).x * (vh - vl).y * (vh - vl).z;
            let vo = l * b * hgt;
            (DVec3::new(l, b, hgt) * 0.5 * vo - (vl + vh) * 0.5 * vv) / (vo - vv)
        };
        let tip = |c: DVec3, shift: f64| {
            let d = (c.x.min(l - c.x).min(c.y).min(b - c.y)) - shift;
            d.atan2(c.z).to_degrees()
        };
        for r in &rows {
            let (c, shift) = match r.case {
                Case::WallsThicker => (com(-0.2), 0.0),
                Case::WallsThinner => (com(0.2), 0.0),
                Case::ComShift => (com(0.0), COM_SHIFT_MM),
                _ => (com(0.0), 0.0),
            };
            let expect = tip(c, shift);
            println!("{}: tip-over {:.6}° (closed form {expect:.6}°)", r.case.key(), r.tip_over_deg);
            assert!((r.tip_over_deg - expect).abs() < 1e-9, "{:?}: {} vs {expect}", r.case, r.tip_over_deg);
            if r.case != Case::ComShift {
                assert!((r.com - c).length() < 1e-9, "{:?}: {} vs {c}", r.case, r.com);
            }
            assert!(r.holds());
        }
    }

    /// A solid of revolution on its tip: ω_min does not depend on the density (mass and
    /// moments scale alike), the shifted centre of mass leans the axis atan(δ / l), and the
    /// principal axis stays on z.
    #[test]
    fn spin_table_of_a_cone_top_matches_the_closed_forms() {
        let outer = shapes::revolve(&[(0.0, 0.0), (20.0, 15.0), (20.0, 20.0), (0.0, 20.0)], 64);
        let void = shapes::revolve(&[(0.0, 6.0), (12.0, 14.0), (12.0, 17.0), (0.0, 17.0)], 64);
        let contact = DVec3::ZERO;
        let rows = spin_table(&outer, &void, 1200.0, contact);
        let nominal = rows[0];
        for r in &rows {
            println!(
                "{}: ω_min {:.6} rad/s, lean {:.5}°, tilt {:.2e}°, offset {:.2e} mm",
                r.case.key(),
                r.min_spin_rate_rad_s,
                r.lean_deg,
                r.axis_tilt_deg,
                r.com_axis_offset_mm
            );
            assert!(r.axis_tilt_deg < 1e-3 || r.axis_tilt_deg > 89.999, "{:?}: tilt {}", r.case, r.axis_tilt_deg);
            match r.case {
                Case::DensityLow | Case::DensityHigh => {
                    assert!((r.min_spin_rate_rad_s / nominal.min_spin_rate_rad_s - 1.0).abs() < 1e-12)
                }
                Case::ComShift => {
                    let lean = COM_SHIFT_MM.atan2(nominal.com.z).to_degrees();
                    assert!((r.lean_deg - lean).abs() < 1e-9, "lean {} vs {lean}", r.lean_deg);
                    assert!(r.min_spin_rate_rad_s >= nominal.min_spin_rate_rad_s);
                }
                _ => assert!(r.com_axis_offset_mm < 1e-9),
            }
        }
    }
}
