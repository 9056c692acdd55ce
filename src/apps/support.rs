//! The support polygon of a model resting on a plane, and the tip-over angle (§4.4).

use crate::mesh::polygon::tip_over_angle;
pub use crate::mesh::polygon::{convex_hull, inside_distance, polygon_area_centroid};
use crate::mesh::TriMesh;
use glam::{DVec2, DVec3};

/// Refuses a contact tolerance (mm) that is negative or not finite.
pub fn check_contact_tolerance(tolerance: f64) -> crate::error::Result<()> {
    if !(tolerance >= 0.0 && tolerance.is_finite()) {
        return Err(crate::error::KeelError::InvalidArgument(format!(
            "--contact-tolerance must be ≥ 0, got {tolerance}"
        )));
    }
    Ok(())
}

/// The support polygon of a mesh resting on z = z_min: the convex hull of the vertices
/// within `tolerance` (mm) of the lowest point.
pub fn support_polygon(mesh: &TriMesh, tolerance: f64) -> Vec<DVec2> {
    let z_min = mesh.bbox().min.z;
    let pts: Vec<DVec2> =
        mesh.positions.iter().filter(|p| p.z <= z_min + tolerance).map(|p| DVec2::new(p.x, p.y)).collect();
    convex_hull(&pts)
}

/// Tip-over angle (degrees) of a body with centre of mass `com` standing on the support
/// polygon at height `z_min`: the smallest tilt about a support edge that brings the centre
/// of mass over that edge, `atan(d_edge / (c_z − z_min))` (DESIGN.md §5). Negative when the
/// centre of mass is outside the polygon (it cannot stand).
pub fn tip_over_angle_deg(poly: &[DVec2], com: DVec3, z_min: f64) -> f64 {
    if poly.len() < 3 {
        return f64::NAN;
    }
    let d = inside_distance(poly, DVec2::new(com.x, com.y));
    let h = (com.z - z_min).max(1e-12);
    tip_over_angle(d, h).to_degrees()
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::mesh::shapes;

    /// A box's support polygon is its base; the tip-over angle of a 40 × 20 × 10 box about
    /// its long edge is atan(10 / 5).
    #[test]
    fn box_support_and_tip_over() {
        let b = shapes::subdivided_cuboid(DVec3::ZERO, DVec3::new(40.0, 20.0, 10.0), 4);
        let poly = support_polygon(&b, 0.5);
        assert_eq!(poly.len(), 4);
        let (a, c) = polygon_area_centroid(&poly);
        assert!((a - 800.0).abs() < 1e-9);
        assert!((c - DVec2::new(20.0, 10.0)).length() < 1e-12);
        let t = tip_over_angle_deg(&poly, DVec3::new(20.0, 10.0, 5.0), 0.0);
        assert!((t - (10.0f64 / 5.0).atan().to_degrees()).abs() < 1e-9);
        assert!(tip_over_angle_deg(&poly, DVec3::new(45.0, 10.0, 5.0), 0.0) < 0.0);
    }
}
