//! Large-angle stability: the GZ curve (DESIGN.md §3).
//!
//! The body is heeled by θ about a horizontal axis `u` through its centre of mass G (trim
//! fixed), the heave is solved at each angle, and the righting lever is the horizontal
//! distance between the centre of buoyancy B and G perpendicular to the heel axis,
//! `GZ = (B − G)·(u × ẑ)`, positive when the couple opposes the heel.
//!
//! With the heave solved, the body's potential energy is `m g (z_G − z_B)` up to a constant
//! and `d(z_G − z_B)/dθ = GZ`: the area under the curve from 0 to θ is exactly the rise of
//! `z_G − z_B` (the dynamical stability), which [`large_angle_stability`] uses.

use super::draft::{Posed, PosedState};
use super::{validate_angle, validate_fluid, validate_mass, validate_mesh};
use crate::error::Result;
use crate::mesh::TriMesh;
use glam::{DMat3, DVec3};

/// One point of a GZ curve.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct GzPoint {
    /// Heel angle (degrees).
    pub heel_deg: f64,
    /// Righting lever (mm), positive when righting.
    pub gz_mm: f64,
    /// Waterline z (mm) in the frame where the centre of mass stays fixed.
    pub waterline_z: f64,
    /// Draft (mm): waterline above the heeled body's lowest point.
    pub draft: f64,
    /// Centre of buoyancy (mm), same frame.
    pub cob: DVec3,
    /// `z_G − z_B` (mm): the potential energy per unit weight, up to a constant.
    pub zg_minus_zb: f64,
}

/// Numbers derived from a GZ curve. Areas are in mm·rad.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct GzSummary {
    /// Angle of vanishing stability (degrees): where GZ first turns from positive to
    /// negative after 0°. `None` if GZ stays non-negative over the whole curve (a body
    /// that rights itself from any heel). `Some(0.0)` when GZ is negative right after 0°.
    pub vanishing_deg: Option<f64>,
    /// Largest righting lever (mm) and its angle (degrees).
    pub max_gz_mm: f64,
    pub max_gz_deg: f64,
    /// Area under GZ from 0° to 30° and to 40° (mm·rad).
    pub area_to_30: f64,
    pub area_to_40: f64,
    /// Area under GZ from 0° to the angle of vanishing stability, or to the end of the
    /// curve when there is none (mm·rad).
    pub area_to_vanishing: f64,
}

/// GZ curve with its derived numbers, from [`large_angle_stability`].
#[derive(Clone, Debug, PartialEq)]
pub struct LargeAngleStability {
    /// Heel axis direction (degrees from +x toward +y).
    pub heel_axis_deg: f64,
    /// The curve at every degree from 0° to 180°.
    pub points: Vec<GzPoint>,
    /// Derived numbers; the vanishing angle and maximum are refined on the curve itself
    /// and the areas are exact (rise of `z_G − z_B`).
    pub summary: GzSummary,
}

/// Heel angles every 1° from 0° to 180° (degrees).
pub fn default_heel_angles() -> Vec<f64> {
    (0..=180).map(f64::from).collect()
}

/// Heel axis direction `u = (cos α, sin α, 0)` for `alpha_deg` degrees from +x.
fn heel_axis(alpha_deg: f64) -> DVec3 {
    let a = alpha_deg.to_radians();
    DVec3::new(a.cos(), a.sin(), 0.0)
}

/// Evaluates the GZ of one posed body, with a warm start from the previous angle.
struct GzEvaluator<'a> {
    posed: Posed<'a>,
    com: DVec3,
    axis: DVec3,
    last_waterline: Option<f64>,
}

impl GzEvaluator<'_> {
    fn at(&mut self, heel_deg: f64) -> Result<GzPoint> {
        let rotation = DMat3::from_axis_angle(self.axis, heel_deg.to_radians());
        let s: PosedState = self.posed.solve(rotation, self.last_waterline)?;
        self.last_waterline = Some(s.waterline_z);
        let cob = s.immersed.cob();
        let gz = (cob - self.com).dot(self.axis.cross(DVec3::Z));
        Ok(GzPoint {
            heel_deg,
            gz_mm: gz,
            waterline_z: s.waterline_z,
            draft: s.waterline_z - s.z_min,
            cob,
            zg_minus_zb: self.com.z - cob.z,
        })
    }
}

fn evaluator<'a>(
    mesh: &'a TriMesh,
    mass: f64,
    com: DVec3,
    fluid_density: f64,
    heel_axis_deg: f64,
) -> Result<GzEvaluator<'a>> {
    validate_mesh(mesh, "floating body")?;
    validate_mass(mass, com)?;
    validate_fluid(fluid_density)?;
    validate_angle(heel_axis_deg, "heel axis angle")?;
    Ok(GzEvaluator {
        posed: Posed::new(mesh, com, mass, fluid_density),
        com,
        axis: heel_axis(heel_axis_deg),
        last_waterline: None,
    })
}

/// GZ curve of a body (outer surface `mesh` in its design pose, `mass` kg, centre of mass
/// `com` mm) floating in a fluid of density `fluid_density` (kg/m³), heeled about the
/// horizontal axis at `heel_axis_deg` degrees from +x (through the centre of mass, trim
/// fixed) by each of `angles_deg` (degrees; any order). Positive heel about an axis `u`
/// follows the right-hand rule (about +x, the +y side rises).
pub fn gz_curve(
    mesh: &TriMesh,
    mass: f64,
    com: DVec3,
    fluid_density: f64,
    heel_axis_deg: f64,
    angles_deg: &[f64],
) -> Result<Vec<GzPoint>> {
    let mut eval = evaluator(mesh, mass, com, fluid_density, heel_axis_deg)?;
    angles_deg
        .iter()
        .map(|&a| {
            validate_angle(a, "heel angle")?;
            eval.at(a)
        })
        .collect()
}

/// GZ curve with free trim, as naval-architecture tools compute it: at each heel `θ` about
/// the horizontal axis `u` at `heel_axis_deg` (through the centre of mass), the body is also
/// turned by a trim `ψ` about the horizontal axis across it (`ẑ × u`), solved with the heave
/// so that the centre of buoyancy has no offset from the centre of mass along `u` (no
/// trimming moment), by the secant method to 1e-9 mm. Same arguments as [`gz_curve`]; the
/// points report the heel, the lever about `u` and the solved pose's waterline.
pub fn gz_curve_free_trim(
    mesh: &TriMesh,
    mass: f64,
    com: DVec3,
    fluid_density: f64,
    heel_axis_deg: f64,
    angles_deg: &[f64],
) -> Result<Vec<GzPoint>> {
    let mut eval = evaluator(mesh, mass, com, fluid_density, heel_axis_deg)?;
    let u = eval.axis;
    let across = DVec3::Z.cross(u);
    let mut trim = 0.0f64;
    let mut out = Vec::with_capacity(angles_deg.len());
    for &heel in angles_deg {
        validate_angle(heel, "heel angle")?;
        let heel_r = DMat3::from_axis_angle(u, heel.to_radians());
        let mut state_at = |psi: f64, warm: Option<f64>| -> Result<(f64, PosedState)> {
            let r = DMat3::from_axis_angle(across, psi) * heel_r;
            let st = eval.posed.solve(r, warm)?;
            Ok(((st.immersed.cob() - com).dot(u), st))
        };
        let mut a = trim;
        let (mut fa, mut sa) = state_at(a, eval.last_waterline)?;
        let mut b = a + 0.01;
        let (mut fb, mut sb) = state_at(b, Some(sa.waterline_z))?;
        for _ in 0..60 {
            if fa.abs() < 1e-9 || fb.abs() < 1e-9 || fb == fa {
                break;
            }
            let c = (b - fb * (b - a) / (fb - fa)).clamp(b - 0.2, b + 0.2);
            let (fc, sc) = state_at(c, Some(sb.waterline_z))?;
            (a, fa, sa) = (b, fb, sb);
            (b, fb, sb) = (c, fc, sc);
        }
        let (a, st) = if fb.abs() < fa.abs() { (b, sb) } else { (a, sa) };
        trim = a;
        eval.last_waterline = Some(st.waterline_z);
        let cob = st.immersed.cob();
        out.push(GzPoint {
            heel_deg: heel,
            gz_mm: (cob - com).dot(u.cross(DVec3::Z)),
            waterline_z: st.waterline_z,
            draft: st.waterline_z - st.z_min,
            cob,
            zg_minus_zb: com.z - cob.z,
        });
    }
    Ok(out)
}

/// Derived numbers of a curve given as points sorted by heel angle from 0°: vanishing
/// angle by linear interpolation of the first sign change, maximum over the points,
/// areas by the trapezoid rule (mm·rad) with the end angles interpolated linearly.
pub fn gz_summary(points: &[GzPoint]) -> GzSummary {
    let tol = sign_tolerance(points);
    let vanishing = vanishing_bracket(points, tol).map(|i| {
        let (a, b) = (&points[i - 1], &points[i]);
        zero_of_chord(a, b)
    });
    let (max_gz_mm, max_gz_deg) =
        points.iter().fold((f64::NEG_INFINITY, f64::NAN), |m, p| if p.gz_mm > m.0 { (p.gz_mm, p.heel_deg) } else { m });
    let end = points.last().map_or(0.0, |p| p.heel_deg);
    GzSummary {
        vanishing_deg: vanishing,
        max_gz_mm,
        max_gz_deg,
        area_to_30: trapezoid_area(points, 30.0),
        area_to_40: trapezoid_area(points, 40.0),
        area_to_vanishing: trapezoid_area(points, vanishing.unwrap_or(end)),
    }
}

/// Area (mm·rad) under the curve from its first point to `to_deg`, by the trapezoid rule,
/// the last panel cut at `to_deg` by linear interpolation.
pub fn trapezoid_area(points: &[GzPoint], to_deg: f64) -> f64 {
    let mut area = 0.0;
    for w in points.windows(2) {
        let (a, b) = (&w[0], &w[1]);
        if a.heel_deg >= to_deg {
            break;
        }
        let (x1, g1) = if b.heel_deg > to_deg {
            let t = (to_deg - a.heel_deg) / (b.heel_deg - a.heel_deg);
            (to_deg, a.gz_mm + t * (b.gz_mm - a.gz_mm))
        } else {
            (b.heel_deg, b.gz_mm)
        };
        area += 0.5 * (a.gz_mm + g1) * (x1 - a.heel_deg).to_radians();
    }
    area
}

/// Levers below this (mm) count as zero when looking for sign changes: rounding of the
/// centre of buoyancy is about 1e-15 of the body's size.
fn sign_tolerance(points: &[GzPoint]) -> f64 {
    let scale = points.iter().fold(0.0f64, |m, p| m.max(p.cob.abs().max_element()).max(p.gz_mm.abs()));
    1e-10 * scale.max(1.0)
}

/// Index `i` of the first point where GZ is negative (beyond `tol`) after being
/// non-negative since 0°: the zero lies in `[points[i−1], points[i]]`.
fn vanishing_bracket(points: &[GzPoint], tol: f64) -> Option<usize> {
    (1..points.len()).find(|&i| points[i].gz_mm < -tol && points[i - 1].gz_mm >= -tol)
}

fn zero_of_chord(a: &GzPoint, b: &GzPoint) -> f64 {
    if a.gz_mm <= 0.0 {
        return a.heel_deg;
    }
    a.heel_deg + (b.heel_deg - a.heel_deg) * a.gz_mm / (a.gz_mm - b.gz_mm)
}

/// GZ curve at every degree from 0° to 180° about the axis at `heel_axis_deg` (see
/// [`gz_curve`]), with the angle of vanishing stability refined to 1e-9° on the curve
/// itself (Illinois false position), the maximum refined by golden-section search, and
/// the areas exact from the rise of `z_G − z_B` (mm·rad).
pub fn large_angle_stability(
    mesh: &TriMesh,
    mass: f64,
    com: DVec3,
    fluid_density: f64,
    heel_axis_deg: f64,
) -> Result<LargeAngleStability> {
    let mut eval = evaluator(mesh, mass, com, fluid_density, heel_axis_deg)?;
    let points: Vec<GzPoint> = default_heel_angles().into_iter().map(|a| eval.at(a)).collect::<Result<_>>()?;
    let tol = sign_tolerance(&points);
    let e0 = points[0].zg_minus_zb;

    let vanishing_deg = match vanishing_bracket(&points, tol) {
        None => None,
        Some(i) if points[i - 1].gz_mm <= tol => Some(points[i - 1].heel_deg),
        Some(i) => Some(refine_zero(&mut eval, &points[i - 1], &points[i], tol)?),
    };

    // Maximum: golden section on the two panels around the largest grid value.
    let k = (0..points.len()).fold(0, |k, i| if points[i].gz_mm > points[k].gz_mm { i } else { k });
    let (mut max_gz_mm, mut max_gz_deg) = (points[k].gz_mm, points[k].heel_deg);
    if k > 0 && k + 1 < points.len() {
        let (mut a, mut b) = (points[k - 1].heel_deg, points[k + 1].heel_deg);
        let r = 0.5 * (5f64.sqrt() - 1.0);
        let (mut x1, mut x2) = (b - r * (b - a), a + r * (b - a));
        let (mut f1, mut f2) = (eval.at(x1)?.gz_mm, eval.at(x2)?.gz_mm);
        while b - a > 1e-6 {
            if f1 > f2 {
                b = x2;
                (x2, f2) = (x1, f1);
                x1 = b - r * (b - a);
                f1 = eval.at(x1)?.gz_mm;
            } else {
                a = x1;
                (x1, f1) = (x2, f2);
                x2 = a + r * (b - a);
                f2 = eval.at(x2)?.gz_mm;
            }
        }
        let (x, f) = if f1 > f2 { (x1, f1) } else { (x2, f2) };
        if f > max_gz_mm {
            (max_gz_mm, max_gz_deg) = (f, x);
        }
    }

    let mut area_to = |deg: f64| -> Result<f64> { Ok(eval.at(deg)?.zg_minus_zb - e0) };
    let summary = GzSummary {
        vanishing_deg,
        max_gz_mm,
        max_gz_deg,
        area_to_30: area_to(30.0)?,
        area_to_40: area_to(40.0)?,
        area_to_vanishing: area_to(vanishing_deg.unwrap_or(180.0))?,
    };
    Ok(LargeAngleStability { heel_axis_deg, points, summary })
}

/// Zero of GZ between `a` (GZ > 0) and `b` (GZ < 0), to 1e-9° or |GZ| ≤ `tol` mm, by the
/// Illinois variant of false position (superlinear, never leaves the bracket).
fn refine_zero(eval: &mut GzEvaluator<'_>, a: &GzPoint, b: &GzPoint, tol: f64) -> Result<f64> {
    let (mut xa, mut fa, mut xb, mut fb) = (a.heel_deg, a.gz_mm, b.heel_deg, b.gz_mm);
    let mut side = 0;
    for _ in 0..100 {
        if xb - xa <= 1e-9 {
            break;
        }
        let x = (xa * fb - xb * fa) / (fb - fa);
        let x = if x > xa && x < xb { x } else { 0.5 * (xa + xb) };
        let f = eval.at(x)?.gz_mm;
        if f.abs() <= tol {
            return Ok(x);
        }
        if f > 0.0 {
            (xa, fa) = (x, f);
            if side == 1 {
                fb *= 0.5;
            }
            side = 1;
        } else {
            (xb, fb) = (x, f);
            if side == -1 {
                fa *= 0.5;
            }
            side = -1;
        }
        if (xb - xa).abs() <= 1e-9 {
            break;
        }
    }
    Ok((xa * fb - xb * fa) / (fb - fa))
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::hydro::testing::{cap_depth_for_volume, inradius};
    use crate::hydro::{hydrostatics_at, Body};
    use crate::mass::KG_M3_TO_KG_MM3;
    use crate::mesh::shapes;
    use std::f64::consts::PI;

    /// Box barge L × B × D, solid at 500 kg/m³ in water: T = D/2, KG = D/2.
    fn barge(l: f64, b: f64, d: f64) -> Body {
        Body::homogeneous(shapes::cuboid(DVec3::ZERO, DVec3::new(l, b, d)), None, 500.0).unwrap()
    }

    /// Wall-sided formula GZ(θ) = sin θ (GM + ½ BM tan²θ) for a box barge, about its long
    /// axis up to 20° and about its short axis up to 14° (deck edge immersion at
    /// atan((D − T)/(half-width)) = 36.9° and 14.04°). At each angle the heeled box is checked
    /// to be wall-sided: deck corners dry, bottom corners wet.
    #[test]
    fn box_barge_gz_matches_wall_sided_formula() {
        let (l, b, d) = (120.0, 40.0, 30.0);
        let body = barge(l, b, d);
        let t = 15.0;
        for (axis_deg, beam, max_deg) in [(0.0, b, 20.0), (90.0, l, 14.0)] {
            let bm = beam * beam / (12.0 * t);
            let gm = t / 2.0 + bm - body.com.z;
            let angles: Vec<f64> = (0..=40).map(|i| max_deg * i as f64 / 40.0).collect();
            let curve = body.gz_curve(1000.0, axis_deg, &angles).unwrap();
            let mut worst = 0.0f64;
            for p in &curve {
                let th = p.heel_deg.to_radians();
                let want = th.sin() * (gm + 0.5 * bm * th.tan().powi(2));
                worst = worst.max((p.gz_mm - want).abs());
                assert!((p.gz_mm - want).abs() < 1e-4, "axis {axis_deg}, θ={}: {} vs {want}", p.heel_deg, p.gz_mm);
                let rot = DMat3::from_axis_angle(heel_axis(axis_deg), th);
                for i in 0..8u32 {
                    let c = DVec3::new(
                        if i & 1 == 1 { l } else { 0.0 },
                        if i & 2 == 2 { b } else { 0.0 },
                        if i & 4 == 4 { d } else { 0.0 },
                    );
                    let z = (rot * (c - body.com) + body.com).z;
                    if c.z == 0.0 {
                        assert!(z < p.waterline_z, "bilge corner dry at θ={}", p.heel_deg);
                    } else {
                        assert!(z > p.waterline_z, "deck corner wet at θ={}", p.heel_deg);
                    }
                }
            }
            eprintln!("box barge GZ, axis {axis_deg}°: worst error against the wall-sided formula {worst:.2e} mm");
            // Opposite heel, opposite lever.
            let neg: Vec<f64> = angles.iter().map(|a| -a).collect();
            for (p, q) in curve.iter().zip(body.gz_curve(1000.0, axis_deg, &neg).unwrap()) {
                assert!((p.gz_mm + q.gz_mm).abs() < 1e-9);
            }
        }
    }

    /// The area under the wall-sided curve has a closed form,
    /// ∫₀^θ GZ = GM(1 − cos θ) + ½ BM (sec θ + cos θ − 2); the exact area (rise of z_G − z_B)
    /// matches it, and the trapezoid rule on a fine grid matches the exact area.
    #[test]
    fn box_barge_areas_vanishing_angle_and_maximum() {
        let (l, b, d) = (120.0, 40.0, 30.0);
        let body = barge(l, b, d);
        let (t, bm) = (15.0, b * b / (12.0 * 15.0));
        let gm = t / 2.0 + bm - body.com.z;
        let las = body.large_angle_stability(1000.0, 0.0).unwrap();
        let s = las.summary;
        let th = 30f64.to_radians();
        let want30 = gm * (1.0 - th.cos()) + 0.5 * bm * (1.0 / th.cos() + th.cos() - 2.0);
        assert!((s.area_to_30 - want30).abs() < 1e-9, "area to 30°: {} vs {want30}", s.area_to_30);
        // Fine-grid trapezoid against the exact areas.
        let fine: Vec<f64> = (0..=3600).map(|i| 0.05 * i as f64).collect();
        let curve = body.gz_curve(1000.0, 0.0, &fine).unwrap();
        let v = s.vanishing_deg.expect("a box barge capsizes eventually");
        for (got, to) in [(s.area_to_30, 30.0), (s.area_to_40, 40.0), (s.area_to_vanishing, v)] {
            let trap = trapezoid_area(&curve, to);
            assert!((got - trap).abs() < 2e-6 * got.abs().max(1.0), "to {to}°: exact {got} vs trapezoid {trap}");
        }
        // The vanishing angle is a zero of GZ, with a sign change across it.
        let around = body.gz_curve(1000.0, 0.0, &[v - 0.01, v, v + 0.01]).unwrap();
        assert!(around[0].gz_mm > 0.0 && around[2].gz_mm < 0.0);
        assert!(around[1].gz_mm.abs() < 1e-8, "GZ at vanishing {}", around[1].gz_mm);
        let coarse = gz_summary(&curve);
        assert!((coarse.vanishing_deg.unwrap() - v).abs() < 1e-3, "{:?} vs {v}", coarse.vanishing_deg);
        // The refined maximum beats every point of the fine grid, and is close to the best.
        let best = curve.iter().fold(f64::NEG_INFINITY, |m, p| m.max(p.gz_mm));
        assert!(s.max_gz_mm >= best - 1e-12 && s.max_gz_mm - best < 1e-5, "{} vs {best}", s.max_gz_mm);
        assert!((s.max_gz_deg - coarse.max_gz_deg).abs() < 0.05);
        eprintln!(
            "box barge 120×40×30 about x: GM {gm:.6} mm, vanishing {v:.6}°, max GZ {:.6} mm at {:.4}°, areas {:.6} / {:.6} / {:.6} mm·rad",
            s.max_gz_mm, s.max_gz_deg, s.area_to_30, s.area_to_40, s.area_to_vanishing
        );
    }

    /// A sphere's buoyancy passes through its centre, so with the centre of mass a distance
    /// δ below the centre, GZ(θ) = δ sin θ at every heel and about every axis. The faceted
    /// sphere's centre of buoyancy is off the vertical through the centre by at most the
    /// first moment of the faceting layer (thickness ≤ ε = R − r_in over the wetted area
    /// 2πR·depth, lever ≤ R) over V: that is the tolerance.
    #[test]
    fn sphere_gz_is_offset_times_sine() {
        let r = 50.0;
        let mesh = shapes::icosphere(r, 5);
        let eps = r - inradius(&mesh);
        let fill = 0.4;
        let volume = fill * 4.0 / 3.0 * PI * r.powi(3);
        let mass = volume * 1000.0 * KG_M3_TO_KG_MM3;
        let depth = cap_depth_for_volume(r, volume);
        let tol = eps * 2.0 * PI * r * depth * r / volume;
        let delta = 10.0;
        let com = DVec3::new(0.0, 0.0, -delta);
        let angles: Vec<f64> = (0..=36).map(|i| 5.0 * i as f64).collect();
        let mut worst = 0.0f64;
        for axis in [0.0, 37.0, 90.0] {
            let curve = gz_curve(&mesh, mass, com, 1000.0, axis, &angles).unwrap();
            for p in &curve {
                let want = delta * p.heel_deg.to_radians().sin();
                worst = worst.max((p.gz_mm - want).abs());
                assert!(
                    (p.gz_mm - want).abs() < tol,
                    "axis {axis}, θ={}: {} vs {want} (tol {tol})",
                    p.heel_deg,
                    p.gz_mm
                );
            }
        }
        eprintln!("sphere GZ = δ sin θ: worst error {worst:.2e} mm, tolerance {tol:.2e} mm (ε = {eps:.2e} mm)");
        // Exactly: GZ = (B − C)·n + (C − G)·n, and the first term depends on the orientation
        // only, so two centres of mass on the same vertical differ by (δ₁ − δ₂) sin θ to rounding.
        let other = gz_curve(&mesh, mass, DVec3::new(0.0, 0.0, 3.0), 1000.0, 37.0, &angles).unwrap();
        let this = gz_curve(&mesh, mass, com, 1000.0, 37.0, &angles).unwrap();
        for (p, q) in this.iter().zip(&other) {
            let want = (delta + 3.0) * p.heel_deg.to_radians().sin();
            assert!((p.gz_mm - q.gz_mm - want).abs() < 1e-9, "θ={}: {}", p.heel_deg, p.gz_mm - q.gz_mm - want);
        }
        let las = large_angle_stability(&mesh, mass, com, 1000.0, 0.0).unwrap();
        assert_eq!(las.summary.vanishing_deg, None, "a bottom-heavy sphere rights itself from any heel");
        assert!((las.summary.area_to_vanishing - 2.0 * delta).abs() < 2.0 * tol, "∫₀^π δ sin = 2δ");
        assert!((las.summary.max_gz_mm - delta).abs() < tol);
    }

    /// The slope of GZ at 0° is GM about the heel axis, for a non-symmetric hull.
    #[test]
    fn gz_slope_at_upright_is_gm() {
        let mesh = shapes::boat_hull(100.0, 35.0, 20.0, 64);
        let body = Body::homogeneous(mesh, None, 450.0).unwrap();
        let h = body.equilibrium_draft(1000.0).unwrap();
        let hs = hydrostatics_at(&body.mesh, h, body.com, 1000.0).unwrap();
        let dt: f64 = 1e-3;
        for axis in [0.0, 30.0, 90.0] {
            let c = body.gz_curve(1000.0, axis, &[-dt, dt]).unwrap();
            let slope = (c[1].gz_mm - c[0].gz_mm) / (2.0 * dt.to_radians());
            assert!(
                (slope - hs.gm(axis)).abs() < 1e-5 * hs.gm(axis).abs().max(1.0),
                "axis {axis}: {slope} vs {}",
                hs.gm(axis)
            );
        }
    }

    /// A square log at half density is unstable upright (GM = T/2 + B²/12T − B/2 < 0): GZ is
    /// negative right after 0°, so the curve has no range of positive stability; it rights
    /// toward 45°, where GZ crosses zero upward (the log floats corner down).
    #[test]
    fn square_log_is_unstable_upright() {
        let body = barge(100.0, 20.0, 20.0);
        let gm = 5.0 + 400.0 / 120.0 - 10.0;
        let hs = body.hydrostatics(1000.0).unwrap();
        assert!((hs.gm_x - gm).abs() < 1e-9);
        let las = body.large_angle_stability(1000.0, 0.0).unwrap();
        assert_eq!(las.summary.vanishing_deg, Some(0.0));
        assert_eq!(las.summary.area_to_vanishing, 0.0);
        let c = body.gz_curve(1000.0, 0.0, &[10.0, 44.0, 45.0, 46.0]).unwrap();
        assert!(c[0].gz_mm < 0.0 && c[1].gz_mm < 0.0 && c[3].gz_mm > 0.0);
        assert!(c[2].gz_mm.abs() < 1e-9, "symmetric at 45°: {}", c[2].gz_mm);
    }

    /// Timing of a full GZ curve (181 angles, heave solved at each) and of the analysis with
    /// its refinements, on icospheres of 20 480 and 81 920 triangles; prints, for the record.
    #[test]
    #[ignore = "a timing, not a check (`keel bench` times whole carvings); run with --ignored --nocapture"]
    fn gz_timing() {
        for level in [5u32, 6] {
            let mesh = shapes::icosphere(50.0, level);
            let mass = 0.4 * mesh.signed_volume() * 1000.0 * KG_M3_TO_KG_MM3;
            let com = DVec3::new(0.0, 0.0, -5.0);
            let start = std::time::Instant::now();
            let pts = gz_curve(&mesh, mass, com, 1000.0, 0.0, &default_heel_angles()).unwrap();
            let curve = start.elapsed();
            let start = std::time::Instant::now();
            let las = large_angle_stability(&mesh, mass, com, 1000.0, 0.0).unwrap();
            eprintln!(
                "GZ: {} triangles: gz_curve over {} angles {:.1} ms, large_angle_stability {:.1} ms",
                mesh.triangle_count(),
                pts.len(),
                curve.as_secs_f64() * 1e3,
                start.elapsed().as_secs_f64() * 1e3
            );
            assert_eq!(las.points.len(), 181);
        }
    }

    /// Free-trim GZ of a box against a closed form. Box L × B × D (body frame, bottom at z = 0),
    /// centre of mass G off the middle along x, heeled by θ about x and trimmed by ψ about y
    /// (`R = R_y(ψ) R_x(θ)`). While the waterline crosses only the sides, the immersed part in
    /// the body frame lies below the plane `z = d + a x + b y` (`(a, b) = −(n_x, n_y)/n_z`,
    /// `n = Rᵀ ẑ`), so `d = V/(L B)` and its centroid is `(a L²/12d, b B²/12d,
    /// (d² + a² L²/12 + b² B²/12)/2d)`. Free trim solves `(R (B − G))·x̂ = 0` for ψ (bisection,
    /// here); then `GZ = (R (B − G))·(x̂ × ẑ)`. Each pose is checked to be wall-sided.
    #[test]
    fn free_trim_gz_of_a_box_matches_the_closed_form() {
        let (l, b, d) = (60.0, 40.0, 20.0);
        let m = crate::mesh::shapes::cuboid(DVec3::new(-30.0, -20.0, 0.0), DVec3::new(30.0, 20.0, 20.0));
        let com = DVec3::new(4.0, 0.0, 7.0);
        let mass = 0.024; // kg: 24 000 mm³ of water, d = 10 mm
        let draft = mass / (1000.0 * KG_M3_TO_KG_MM3) / (l * b);
        let pose = |theta: f64, psi: f64| {
            let r = DMat3::from_axis_angle(DVec3::Y, psi) * DMat3::from_axis_angle(DVec3::X, theta);
            let n = r.transpose() * DVec3::Z;
            let (sa, sb) = (-n.x / n.z, -n.y / n.z);
            let cob = DVec3::new(
                sa * l * l / (12.0 * draft),
                sb * b * b / (12.0 * draft),
                (draft * draft + sa * sa * l * l / 12.0 + sb * sb * b * b / 12.0) / (2.0 * draft),
            );
            // Waterline heights at the four vertical edges: strictly between bottom and deck.
            let sided = [(-0.5, -0.5), (-0.5, 0.5), (0.5, -0.5), (0.5, 0.5)].iter().all(|(x, y)| {
                let h = draft + sa * x * l + sb * y * b;
                h > 0.0 && h < d
            });
            (r * (cob - com), sided)
        };
        let angles = [0.0, 3.0, 6.0, 10.0, 14.0];
        let free = gz_curve_free_trim(&m, mass, com, 1000.0, 0.0, &angles).unwrap();
        for p in &free {
            let theta = p.heel_deg.to_radians();
            let (mut lo, mut hi) = (-0.4, 0.4);
            let f = |psi: f64| pose(theta, psi).0.x;
            assert!(f(lo) * f(hi) < 0.0);
            for _ in 0..100 {
                let mid = 0.5 * (lo + hi);
                if f(mid) * f(lo) > 0.0 {
                    lo = mid;
                } else {
                    hi = mid;
                }
            }
            let psi = 0.5 * (lo + hi);
            let (offset, sided) = pose(theta, psi);
            assert!(sided, "θ {}: the solved pose is not wall-sided", p.heel_deg);
            let want = offset.dot(DVec3::X.cross(DVec3::Z));
            eprintln!(
                "free trim θ = {}°: ψ = {:.4}°, GZ {:.9} mm, closed form {want:.9}",
                p.heel_deg,
                psi.to_degrees(),
                p.gz_mm
            );
            assert!((p.gz_mm - want).abs() < 1e-7, "θ {}: {} against {want}", p.heel_deg, p.gz_mm);
        }
        // Fixed trim differs (the trimming moment changes the lever): the comparison can fail.
        let fixed = gz_curve(&m, mass, com, 1000.0, 0.0, &angles).unwrap();
        assert!((fixed[4].gz_mm - free[4].gz_mm).abs() > 1e-3, "{} {}", fixed[4].gz_mm, free[4].gz_mm);
    }

    /// Free trim: a box whose centre of mass is off its middle along x, heeled about x. At
    /// fixed trim the centre of buoyancy is off the centre of mass along x (a trimming
    /// moment); with free trim that offset is solved to zero, and the box's GZ about x is
    /// unchanged at 0° and still positive.
    #[test]
    fn free_trim_removes_the_trimming_moment() {
        let m = crate::mesh::shapes::cuboid(DVec3::new(-30.0, -20.0, 0.0), DVec3::new(30.0, 20.0, 20.0));
        let com = DVec3::new(5.0, 0.0, 8.0);
        let mass = 0.024; // kg: 24 cm³ of water, draft 10 mm upright
        let angles = [0.0, 10.0, 20.0, 30.0];
        let fixed = gz_curve(&m, mass, com, 1000.0, 0.0, &angles).unwrap();
        let free = gz_curve_free_trim(&m, mass, com, 1000.0, 0.0, &angles).unwrap();
        assert!((fixed[1].cob - com).x.abs() > 1.0, "fixed trim leaves a trimming moment: {:?}", fixed[1].cob);
        for p in &free {
            assert!((p.cob - com).x.abs() < 1e-9, "{p:?}");
        }
        assert!(free[0].gz_mm.abs() < 1e-9 && free[1].gz_mm > 0.0 && free[3].gz_mm > free[1].gz_mm);
    }
}
