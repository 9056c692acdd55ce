//! The support polygon of a body resting on a plane and the tip-over angle about each
//! of its edges (`atan(d_edge / (c_z − z_min))`, DESIGN.md §5, which the stand scenario
//! replaces by the convex hull rolled about the edge's direction,
//! [`crate::mesh::polygon::rolling_tip_angle`]).

use crate::mesh::polygon::{com_height, convex_hull, tip_over_angle};
use glam::{DVec2, DVec3};

/// A line the body can tip about: a support edge, or a horizontal axis through a single
/// support point when the support is not a polygon.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct TipAxis {
    /// A point on the axis, on the support plane (body frame, m).
    pub point: DVec3,
    /// Unit horizontal direction; tilting by a positive angle about it moves the centre of
    /// mass toward (and past) the axis.
    pub direction: DVec3,
    /// Signed horizontal distance from the centre of mass to the axis (m): positive when
    /// the centre of mass is on the inner side.
    pub inner_distance: f64,
    /// Static tip-over angle about this axis (rad): negative when the centre of mass is
    /// already outside.
    pub tip_angle: f64,
    /// Where the foot of the perpendicular from the centre of mass to the axis falls, as a
    /// distance from `point` along `direction` (m), and the length of the support edge (m; 0
    /// for a line through a single point). With the foot outside `[0, edge_length]` a body
    /// tilted about the edge rests on its end vertex and turns about that, not the edge.
    pub foot: f64,
    pub edge_length: f64,
}

impl TipAxis {
    /// Whether a body tilted about this edge turns about the edge (the foot of its centre of
    /// mass lies on the edge, to 1e-9 m).
    pub fn foot_on_edge(&self) -> bool {
        self.foot >= -1e-9 && self.foot <= self.edge_length + 1e-9
    }
}

/// The support of a body: the hull of its lowest points and the axes it can tip about,
/// weakest first.
#[derive(Clone, Debug)]
pub struct Support {
    /// z of the support plane (body frame, m).
    pub z_min: f64,
    /// Height range of the points that form the support (m): the base is flat to this.
    pub height_spread: f64,
    /// Support polygon, counter-clockwise seen from above (m).
    pub polygon: Vec<DVec2>,
    /// Tip axes sorted by increasing tip angle.
    pub axes: Vec<TipAxis>,
}

/// Support of `positions` (body frame, m) resting on z = z_min with the centre of mass
/// `com`: the convex hull of the points within `tolerance` (m) of the lowest, and one tip
/// axis per hull edge. With fewer than three support points (a point or a line), the
/// axes are `directions` horizontal lines through the lowest point, evenly spread.
pub fn support(positions: &[DVec3], com: DVec3, tolerance: f64, directions: usize) -> Support {
    let z_min = positions.iter().map(|p| p.z).fold(f64::INFINITY, f64::min);
    let low: Vec<DVec2> = positions.iter().filter(|p| p.z <= z_min + tolerance).map(|p| p.truncate()).collect();
    let polygon = convex_hull(&low);
    let h = com.z - z_min;
    let c = com.truncate();
    let mut axes = Vec::new();
    let area2: f64 = (0..polygon.len()).map(|i| polygon[i].perp_dot(polygon[(i + 1) % polygon.len()])).sum();
    let extent = low.iter().map(|p| (*p - low[0]).length()).fold(0.0, f64::max).max(1e-12);
    if polygon.len() >= 3 && area2 > 1e-6 * extent * extent {
        for i in 0..polygon.len() {
            let (a, b) = (polygon[i], polygon[(i + 1) % polygon.len()]);
            let e = (b - a).normalize();
            // Counter-clockwise polygon: the interior is to the left of a→b.
            let d = e.perp_dot(c - a);
            axes.push(TipAxis {
                point: a.extend(z_min),
                direction: e.extend(0.0),
                inner_distance: d,
                tip_angle: tip_over_angle(d, h),
                foot: e.dot(c - a),
                edge_length: (b - a).length(),
            });
        }
    } else {
        // Point or line support: tilt about horizontal lines through the lowest point.
        let lowest = positions.iter().copied().fold(DVec3::splat(f64::INFINITY), |a, p| if p.z < a.z { p } else { a });
        let n = directions.max(1);
        for k in 0..n {
            let phi = 2.0 * std::f64::consts::PI * k as f64 / n as f64;
            let e = DVec2::new(phi.cos(), phi.sin());
            let d = e.perp_dot(c - lowest.truncate());
            axes.push(TipAxis {
                point: lowest.truncate().extend(z_min),
                direction: e.extend(0.0),
                inner_distance: d,
                tip_angle: tip_over_angle(d, h),
                foot: 0.0,
                edge_length: 0.0,
            });
        }
    }
    axes.sort_by(|a, b| a.tip_angle.total_cmp(&b.tip_angle));
    let z_top = positions.iter().map(|p| p.z).filter(|&z| z <= z_min + tolerance).fold(z_min, f64::max);
    Support { z_min, height_spread: z_top - z_min, polygon, axes }
}

/// Whether the body with hull `points` and centre of mass `com`, turned by `theta` (rad)
/// about the horizontal `direction` as in [`crate::mesh::polygon::rolling_tip_angle`], rests
/// there in three dimensions: the points lowest along the turned vertical (within
/// `tolerance`) must hold the centre of mass's foot strictly inside their hull. Rolling about
/// one axis, the height of a curved base has a minimum wherever an edge of its profile lies
/// flat; the body truly rests there only on a face of its hull that holds its centre of
/// mass, and from an edge or a vertex it rolls off sideways.
pub fn rests_in_3d(points: &[DVec3], com: DVec3, direction: DVec3, theta: f64, tolerance: f64) -> bool {
    let out = direction.cross(DVec3::Z).normalize_or_zero();
    let up = DVec3::Z * theta.cos() - out * theta.sin();
    let side = up.cross(direction).normalize_or_zero();
    let low = points.iter().map(|p| p.dot(up)).fold(f64::INFINITY, f64::min);
    let foot: Vec<DVec2> = points
        .iter()
        .filter(|p| p.dot(up) <= low + tolerance)
        .map(|&p| DVec2::new((p - com).dot(side), (p - com).dot(direction)))
        .collect();
    let hull = convex_hull(&foot);
    hull.len() >= 3 && crate::mesh::polygon::inside_distance(&hull, DVec2::ZERO) > tolerance
}

/// The energy floor of a tip-over about `direction`: the smallest tilt (rad, at most
/// `barrier`) at which the centre of mass, released at rest, is as high as `pass` (the
/// lowest height it must cross to fall; contacts only take energy away, so released lower
/// it cannot fall that way). `barrier` when the pass is this direction's own barrier.
pub fn energy_floor(points: &[DVec3], com: DVec3, direction: DVec3, barrier: f64, pass: f64) -> f64 {
    let h = |t: f64| com_height(points, com, direction, t);
    if barrier <= 0.0 || h(barrier) <= pass {
        return barrier.max(0.0);
    }
    if h(0.0) >= pass {
        return 0.0;
    }
    let (mut lo, mut hi) = (0.0, barrier);
    for _ in 0..60 {
        let mid = 0.5 * (lo + hi);
        if h(mid) >= pass {
            hi = mid;
        } else {
            lo = mid;
        }
    }
    hi
}

#[cfg(test)]
mod tests {
    use super::*;

    /// A box 20×20×60 mm (centre of mass at its middle) turned about its base edge's direction:
    /// by 90° it lies on its side face, which holds the centre of mass's foot (a rest); by 10°
    /// it stands on that edge alone (no rest: two points); by 90° about the direction of a box
    /// whose centre of mass is beyond that face's far end, the face does not hold it.
    #[test]
    fn rests_in_3d_on_a_face_that_holds_the_centre_of_mass_only() {
        let m = crate::mesh::shapes::subdivided_cuboid(DVec3::new(-10.0, -10.0, 0.0), DVec3::new(10.0, 10.0, 60.0), 2);
        let (com, x) = (DVec3::new(0.0, 0.0, 30.0), DVec3::X);
        let half_pi = std::f64::consts::FRAC_PI_2;
        assert!(rests_in_3d(&m.positions, com, x, half_pi, 1e-9));
        assert!(!rests_in_3d(&m.positions, com, x, 10f64.to_radians(), 1e-9));
        assert!(!rests_in_3d(&m.positions, DVec3::new(15.0, 0.0, 30.0), x, half_pi, 1e-9));
    }

    /// A box 20×20×60 mm on its base: the tip-over angle about every edge is atan(10/30).
    #[test]
    fn box_support_and_tip_angles() {
        let m = crate::mesh::shapes::subdivided_cuboid(DVec3::new(-10.0, -10.0, 0.0), DVec3::new(10.0, 10.0, 60.0), 3);
        let s = support(&m.positions, DVec3::new(0.0, 0.0, 30.0), 1e-9, 8);
        assert_eq!(s.polygon.len(), 4, "collinear edge points are dropped");
        assert_eq!(s.axes.len(), 4);
        for a in &s.axes {
            assert!((a.tip_angle - (10.0f64 / 30.0).atan()).abs() < 1e-12);
        }
        // Moving the centre of mass toward +x weakens the +x edge; its axis tilts +x down.
        let s = support(&m.positions, DVec3::new(4.0, 0.0, 30.0), 1e-9, 8);
        let w = s.axes[0];
        assert!((w.tip_angle - (6.0f64 / 30.0).atan()).abs() < 1e-12);
        let r = glam::DQuat::from_axis_angle(w.direction, 0.3);
        let moved = r * (DVec3::new(4.0, 0.0, 30.0) - w.point);
        assert!(moved.x > 4.0 - w.point.x, "a positive tilt about the axis moves the centre of mass outward");
    }

    #[test]
    fn hull_2d_is_ccw() {
        let pts = [
            DVec2::new(0.0, 0.0),
            DVec2::new(1.0, 0.0),
            DVec2::new(1.0, 1.0),
            DVec2::new(0.0, 1.0),
            DVec2::new(0.5, 0.5),
            DVec2::new(0.5, 0.0),
        ];
        let h = convex_hull(&pts);
        assert_eq!(h.len(), 4);
        let area2: f64 = (0..4).map(|i| h[i].perp_dot(h[(i + 1) % 4])).sum();
        assert!((area2 - 2.0).abs() < 1e-12);
    }
}
