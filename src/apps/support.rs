//! The support polygon of a model resting on a plane, and the tip-over angle (§4.4) of its
//! convex hull rolled about each support edge.

pub use crate::mesh::polygon::{convex_hull, inside_distance, polygon_area_centroid};
use crate::mesh::polygon::{righting_lever, rolling_tip_angle, tip_over_angle, STAND_REST_LIMIT_DEG};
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

/// What a body stands on, for its tip-over angle: the support polygon, the height of the
/// plane it rests on, and the vertices of the body's convex hull.
#[derive(Clone, Debug)]
pub struct Base {
    pub polygon: Vec<DVec2>,
    pub z_min: f64,
    pub hull: Vec<DVec3>,
}

impl Base {
    /// The base of `mesh` on the support polygon `polygon` (mm) (from [`support_polygon`]).
    /// The hull is parry's; for a mesh it cannot take the hull of (flat), every vertex,
    /// which gives the same angles, more slowly.
    pub fn new(mesh: &TriMesh, polygon: Vec<DVec2>) -> Base {
        let hull = parry3d_f64::transformation::try_convex_hull(&mesh.positions)
            .map(|(points, _)| points)
            .unwrap_or_else(|_| mesh.positions.clone());
        Base { polygon, z_min: mesh.bbox().min.z, hull }
    }

    /// Tip-over angle (degrees) of the body with centre of mass `com` (mm): the smallest,
    /// over the support polygon's edges, of the static tip-over angle of its convex hull
    /// rolled about the edge's direction ([`rolling_tip_angle`]; a body that rolls from
    /// upright onto a rest within [`STAND_REST_LIMIT_DEG`] stands there). On a sharp edge this
    /// is DESIGN.md §5's `atan(d_edge / (c_z − z_min))`; on a rounded rim the contact moves
    /// outwards as the body tilts and the angle is larger; on a base it rolls off from upright
    /// it is ≤ 0. Negative when the centre of mass is outside the polygon (it cannot stand),
    /// NaN for a polygon of fewer than three points.
    pub fn tip_over_angle_deg(&self, com: DVec3) -> f64 {
        self.weakest(com).map_or(f64::NAN, |(angle, _)| angle.to_degrees())
    }

    /// The weakest way over for centre of mass `com`: the smallest tip-over angle (rad, as
    /// [`Self::tip_over_angle_deg`]) and the support edge's unit direction it turns about
    /// (a positive turn leans the body towards `direction × z`); `None` for a polygon of
    /// fewer than three points.
    pub fn weakest(&self, com: DVec3) -> Option<(f64, DVec3)> {
        let poly = &self.polygon;
        if poly.len() < 3 {
            return None;
        }
        let h = (com.z - self.z_min).max(1e-12);
        let c = DVec2::new(com.x, com.y);
        let rest = STAND_REST_LIMIT_DEG.to_radians();
        (0..poly.len())
            .map(|i| {
                let (a, b) = (poly[i], poly[(i + 1) % poly.len()]);
                let e = (b - a).normalize_or_zero().extend(0.0);
                let rolled = rolling_tip_angle(&self.hull, com, e, rest);
                // (A hull with no profile normal to the edge: the polygon's angle.)
                let angle = if rolled.is_finite() { rolled } else { tip_over_angle(e.truncate().perp_dot(c - a), h) };
                (angle, e)
            })
            .min_by(|x, y| x.0.total_cmp(&y.0))
    }

    /// The righting lever (mm, [`righting_lever`]) of the body with centre of mass `com`
    /// turned about `direction` (its weakest edge's, [`Self::weakest`]) by each of
    /// `tilts_deg`: it falls through zero at the tip-over angle (and earlier at a bump the
    /// body rolls over onto a rest within [`STAND_REST_LIMIT_DEG`]).
    pub fn lever_curve(&self, com: DVec3, direction: DVec3, tilts_deg: &[f64]) -> Vec<(f64, f64)> {
        tilts_deg.iter().map(|&d| (d, righting_lever(&self.hull, com, direction, d.to_radians()))).collect()
    }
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
        let base = Base::new(&b, poly);
        assert_eq!(base.hull.len(), 8, "the box's hull is its corners");
        let t = base.tip_over_angle_deg(DVec3::new(20.0, 10.0, 5.0));
        assert!((t - (10.0f64 / 5.0).atan().to_degrees()).abs() < 1e-9);
        assert!(base.tip_over_angle_deg(DVec3::new(45.0, 10.0, 5.0)) < 0.0);
        // Off centre toward +x, the weakest edge is x = 40, 8 mm off: e cos θ − h sin θ about it.
        let com = DVec3::new(32.0, 10.0, 5.0);
        let (_, dir) = base.weakest(com).unwrap();
        for (deg, lever) in base.lever_curve(com, dir, &[0.0, 20.0, 58.0, 70.0]) {
            let t = f64::to_radians(deg);
            assert!((lever - (8.0 * t.cos() - 5.0 * t.sin())).abs() < 1e-9, "{deg}°: {lever}");
        }
    }

    /// A prism on the triangle (0, 0), (30, 0), (0, 20), 10 mm high, its centre of mass at
    /// (8, 5, 5): 5 mm inside the edge y = 0, 8 mm inside x = 0 and 8.04 mm inside the
    /// hypotenuse, so the weakest way over is across y = 0, at atan(5 / 5), turned about +x (a
    /// positive turn leans it towards −y). An edge taken the wrong way round would lean the
    /// body towards the far side (the least such angle is 60°, over the corner at the origin).
    #[test]
    fn the_weakest_edge_of_an_uneven_base_and_its_direction() {
        let poly = [DVec2::new(0.0, 0.0), DVec2::new(30.0, 0.0), DVec2::new(0.0, 20.0)];
        let prism = shapes::prism(&poly, 0.0, 10.0);
        let base = Base::new(&prism, support_polygon(&prism, 0.5));
        let com = DVec3::new(8.0, 5.0, 5.0);
        let (angle, dir) = base.weakest(com).unwrap();
        assert!((angle - 1f64.atan()).abs() < 1e-12, "{}°", angle.to_degrees());
        assert!((dir - DVec3::X).length() < 1e-12, "{dir}");
        let lever = base.lever_curve(com, dir, &[0.0, 30.0]);
        assert!(
            (lever[0].1 - 5.0).abs() < 1e-12 && (lever[1].1 - (5.0 * 0.75f64.sqrt() - 2.5)).abs() < 1e-12,
            "{lever:?}"
        );
    }

    /// A puck of revolution (S segments round) whose flat base, out to a = 7 mm, turns into
    /// its side by a fillet of r = 3 mm: its hull rolls on the fillet and tips when the centre
    /// of mass (on the axis, 20 mm up) stands above the contact, on the line from the
    /// fillet's centre through it: atan(a cos(π/S) / (20 − r)) about a rim edge. The support
    /// polygon's formula says more on the points within 0.5 mm of the lowest (1.66 mm out onto
    /// the fillet) and less on the flat alone. A sharp-edged cylinder keeps the polygon's
    /// atan(10 cos(π/S) / 20).
    #[test]
    fn a_rounded_rim_tips_where_its_hull_rolls_not_where_its_support_polygon_says() {
        use std::f64::consts::{FRAC_PI_2, PI};
        let (a, r, n, s) = (7.0, 3.0, 64usize, 48usize);
        let mut profile = vec![(0.0, 0.0)];
        for i in 0..=n {
            let t = FRAC_PI_2 * i as f64 / n as f64;
            profile.push((a + r * t.sin(), r - r * t.cos()));
        }
        profile.push((0.0, 30.0));
        let puck = shapes::revolve(&profile, s);
        let poly = support_polygon(&puck, 0.5);
        let com = DVec3::new(0.0, 0.0, 20.0);
        let got = Base::new(&puck, poly.clone()).tip_over_angle_deg(com);
        let half = (PI / s as f64).cos();
        let want = (a * half).atan2(20.0 - r).to_degrees();
        // The contact is a vertex of the polygonal fillet (within one segment's angle seen from
        // the centre of mass), and across a rim edge the fillet is r cos(π/S) wide, not r.
        let tol = ((r * FRAC_PI_2 / n as f64 + r * (1.0 - half)) / 17.0).to_degrees();
        assert!((got - want).abs() < tol, "{got}° vs {want}° ± {tol}°");
        // The polygon's formula over-claims on the points 0.5 mm up the fillet, which are no
        // pivot, and under-claims on the flat alone (the contact moves outwards as it rolls).
        let on = |poly: &[DVec2]| tip_over_angle(inside_distance(poly, DVec2::ZERO), 20.0).to_degrees();
        let (wide, flat) = (on(&poly), on(&support_polygon(&puck, 1e-9)));
        assert!(wide - got > 0.5 && got - flat > 2.0, "rolled {got}° against the polygons' {wide}° and {flat}°");
        let cylinder = shapes::cylinder(10.0, 30.0, s);
        let got = Base::new(&cylinder, support_polygon(&cylinder, 0.5)).tip_over_angle_deg(com);
        let want = (10.0 * half).atan2(20.0).to_degrees();
        assert!((got - want).abs() < 1e-9, "{got}° vs {want}°");
    }
}
