//! Small-angle stability in one pose (DESIGN.md §3): displaced volume, centre of buoyancy,
//! waterplane, metacentric radius `BM(α) = I(α)/V` and metacentric height
//! `GM(α) = z_B + BM(α) − z_G` for every horizontal axis direction α.

use super::immersed::{immersed, Waterplane};
use super::{validate_fluid, validate_mesh};
use crate::error::{KeelError, Result};
use crate::mass::KG_M3_TO_KG_MM3;
use crate::mesh::TriMesh;
use glam::DVec3;

/// Hydrostatic particulars of a body in a given pose and waterline.
///
/// Axis convention: "about x" is heeling about the horizontal axis along x (α = 0), whose
/// waterplane moment is `∫(y − c_y)² dA`; "about y" (α = 90°) uses `∫(x − c_x)² dA`.
/// For a hull lying along x, "about x" is transverse and "about y" longitudinal.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Hydrostatics {
    /// Waterline z (mm).
    pub waterline_z: f64,
    /// Draft (mm): waterline above the body's lowest point.
    pub draft: f64,
    /// Displaced volume (mm³).
    pub displaced_volume: f64,
    /// Displaced fluid mass (kg).
    pub displaced_mass: f64,
    /// Centre of buoyancy (mm).
    pub cob: DVec3,
    /// Centre of mass used for `GM` (mm).
    pub com: DVec3,
    /// Waterplane area, centroid and second moments.
    pub waterplane: Waterplane,
    /// `BM` about x (mm).
    pub bm_x: f64,
    /// `BM` about y (mm).
    pub bm_y: f64,
    /// `GM` about x (mm).
    pub gm_x: f64,
    /// `GM` about y (mm).
    pub gm_y: f64,
    /// Smallest `GM(α)` over all horizontal axes (mm): negative means unstable upright.
    pub gm_min: f64,
    /// Direction of that axis (degrees from +x toward +y, in [0, 180)).
    pub gm_min_axis_deg: f64,
}

impl Hydrostatics {
    /// `BM(α) = I(α)/V` (mm) about the horizontal axis through the waterplane centroid at
    /// `alpha_deg` degrees from +x.
    pub fn bm(&self, alpha_deg: f64) -> f64 {
        self.waterplane.second_about_axis(alpha_deg.to_radians()) / self.displaced_volume
    }

    /// `GM(α) = z_B + BM(α) − z_G` (mm) for heeling about the axis at `alpha_deg` from +x.
    pub fn gm(&self, alpha_deg: f64) -> f64 {
        self.cob.z + self.bm(alpha_deg) - self.com.z
    }
}

/// Hydrostatics of `mesh` (closed, outward-oriented, world pose, mm) at the waterline
/// `z = waterline_z`, for a body with centre of mass `com` (mm) in a fluid of density
/// `fluid_density` (kg/m³). The waterline need not be the equilibrium one (use
/// [`super::equilibrium_draft`] for that). Error when nothing is immersed (BM is undefined).
pub fn hydrostatics_at(mesh: &TriMesh, waterline_z: f64, com: DVec3, fluid_density: f64) -> Result<Hydrostatics> {
    validate_mesh(mesh, "floating body")?;
    validate_fluid(fluid_density)?;
    if !waterline_z.is_finite() || !com.is_finite() {
        return Err(KeelError::InvalidArgument(format!(
            "waterline ({waterline_z} mm) and centre of mass ({com} mm) must be finite"
        )));
    }
    let imm = immersed(mesh, waterline_z);
    let v = imm.volume();
    if v.is_nan() || v <= 0.0 {
        return Err(KeelError::InvalidArgument(format!(
            "nothing is immersed at the waterline z = {waterline_z} mm (the body's lowest point is at {} mm)",
            mesh.bbox().min.z
        )));
    }
    let cob = imm.cob();
    let wp = imm.waterplane;
    let (i_min, alpha_min) = wp.min_second();
    let gm = |i: f64| cob.z + i / v - com.z;
    Ok(Hydrostatics {
        waterline_z,
        draft: waterline_z - mesh.bbox().min.z,
        displaced_volume: v,
        displaced_mass: v * fluid_density * KG_M3_TO_KG_MM3,
        cob,
        com,
        waterplane: wp,
        bm_x: wp.second.y_axis.y / v,
        bm_y: wp.second.x_axis.x / v,
        gm_x: gm(wp.second.y_axis.y),
        gm_y: gm(wp.second.x_axis.x),
        gm_min: gm(i_min),
        gm_min_axis_deg: alpha_min.to_degrees(),
    })
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::hydro::{equilibrium_draft, Body};
    use crate::mesh::shapes;
    use glam::DMat3;
    use std::f64::consts::PI;

    /// Box barge L×B×D, solid at half the fluid density: draft T = D/2 and
    /// GM = T/2 + B²/(12T) − KG about the long axis, L²/(12T) about the short one.
    #[test]
    fn box_barge_gm_matches_closed_form() {
        let (l, b, d) = (120.0, 40.0, 30.0);
        let body = Body::homogeneous(shapes::cuboid(DVec3::ZERO, DVec3::new(l, b, d)), None, 500.0).unwrap();
        let hs = body.hydrostatics(1000.0).unwrap();
        let t = 15.0;
        assert!((hs.draft - t).abs() < 1e-9, "draft {}", hs.draft);
        assert!((hs.displaced_mass - body.mass).abs() < 1e-12 * body.mass);
        let kg = body.com.z;
        let gm_x = t / 2.0 + b * b / (12.0 * t) - kg;
        let gm_y = t / 2.0 + l * l / (12.0 * t) - kg;
        assert!((hs.gm_x - gm_x).abs() < 1e-6, "GM_x {} vs {}", hs.gm_x, gm_x);
        assert!((hs.gm_y - gm_y).abs() < 1e-6, "GM_y {} vs {}", hs.gm_y, gm_y);
        assert!((hs.gm(0.0) - gm_x).abs() < 1e-6 && (hs.gm(90.0) - gm_y).abs() < 1e-6);
        // The smallest GM is about the long axis (α = 0 or, equivalently, 180°).
        assert!((hs.gm_min - gm_x).abs() < 1e-6);
        assert!(hs.gm_min_axis_deg.min(180.0 - hs.gm_min_axis_deg) < 1e-6, "{}", hs.gm_min_axis_deg);
        assert!((hs.cob - DVec3::new(l / 2.0, b / 2.0, t / 2.0)).length() < 1e-9);
        assert!((hs.waterplane.area - l * b).abs() < 1e-9);
    }

    /// GM(α) = z_B + I(α)/V − z_G with I(α) = I_x cos²α + I_y sin²α for a box turned by yaw
    /// ψ about z: the minimum follows the long axis to the angle ψ.
    #[test]
    fn gm_min_axis_follows_a_yawed_box() {
        let (l, b, d) = (120.0, 40.0, 30.0);
        let yaw = 35f64.to_radians();
        let mesh = shapes::cuboid(DVec3::new(-l / 2.0, -b / 2.0, 0.0), DVec3::new(l / 2.0, b / 2.0, d))
            .transformed(DMat3::from_rotation_z(yaw), DVec3::new(3.0, -7.0, 0.0));
        let body = Body::homogeneous(mesh, None, 500.0).unwrap();
        let hs = body.hydrostatics(1000.0).unwrap();
        let t = 15.0;
        let (ix, iy) = (l * b.powi(3) / 12.0, b * l.powi(3) / 12.0); // about the box's own axes
        let v = l * b * t;
        for alpha_deg in [0.0f64, 20.0, 35.0, 90.0, 125.0, 170.0] {
            let rel = alpha_deg.to_radians() - yaw;
            let i = ix * rel.cos().powi(2) + iy * rel.sin().powi(2);
            let want = t / 2.0 + i / v - body.com.z;
            assert!((hs.gm(alpha_deg) - want).abs() < 1e-6, "α={alpha_deg}: {} vs {want}", hs.gm(alpha_deg));
        }
        assert!((hs.gm_min_axis_deg - 35.0).abs() < 1e-6, "{}", hs.gm_min_axis_deg);
        assert!((hs.gm_min - (t / 2.0 + ix / v - body.com.z)).abs() < 1e-6);
    }

    /// An upright cylinder of radius R at draft T has BM = R²/(4T). The faceted cylinder is a
    /// prism on the regular n-gon of circumradius R, whose moments are exact:
    /// I = (nR⁴/24) sin(2π/n)(2 + cos(2π/n)), V = T (n/2) R² sin(2π/n), hence
    /// BM = R²(2 + cos(2π/n))/(12T), short of the circle's by the factor (1 − cos(2π/n))/3.
    #[test]
    fn cylinder_bm_matches_polygon_and_circle() {
        let (r, height) = (25.0, 60.0);
        for n in [64usize, 512] {
            let mesh = shapes::cylinder(r, height, n);
            let t = 20.0;
            let hs = hydrostatics_at(&mesh, t, DVec3::new(0.0, 0.0, 10.0), 1000.0).unwrap();
            let a = 2.0 * PI / n as f64;
            let i_poly = n as f64 * r.powi(4) / 24.0 * a.sin() * (2.0 + a.cos());
            let v_poly = t * 0.5 * n as f64 * r * r * a.sin();
            let bm_poly = i_poly / v_poly;
            for bm in [hs.bm_x, hs.bm_y, hs.bm(33.0)] {
                assert!((bm - bm_poly).abs() < 1e-9 * bm_poly, "n={n}: {bm} vs polygon {bm_poly}");
            }
            assert!((hs.displaced_volume - v_poly).abs() < 1e-9 * v_poly);
            // Circle: BM = R²/(4T); the polygon's relative deficit (1 − cos a)/3 ≈ a²/6.
            let bm_circle = r * r / (4.0 * t);
            let faceting = (1.0 - a.cos()) / 3.0;
            let rel = (bm_circle - hs.bm_x) / bm_circle;
            assert!((rel - faceting).abs() < 1e-12, "n={n}: deficit {rel} vs {faceting}");
            assert!(rel < 2e-3, "n={n}: {rel}");
        }
    }

    /// Nothing immersed: a typed error rather than an infinite BM.
    #[test]
    fn dry_body_is_an_error() {
        let mesh = shapes::cuboid(DVec3::ZERO, DVec3::splat(10.0));
        assert!(hydrostatics_at(&mesh, -1.0, DVec3::splat(5.0), 1000.0).is_err());
        assert!(hydrostatics_at(&mesh, 5.0, DVec3::splat(5.0), 1000.0).is_ok());
        let h = equilibrium_draft(&mesh, 0.5e-3, 1000.0).unwrap();
        assert!((h - 5.0).abs() < 1e-9);
    }
}
