//! Convex polygons in the plane: the monotone-chain hull, area and centroid, the signed
//! distance to the boundary, and the static tip-over angle over an edge. Any length unit
//! (the applications use mm, the simulation m).

use glam::DVec2;

/// Convex hull (counter-clockwise, no collinear points) of 2-D points, by the monotone chain.
pub fn convex_hull(points: &[DVec2]) -> Vec<DVec2> {
    let mut p: Vec<DVec2> = points.to_vec();
    p.sort_by(|a, b| a.x.total_cmp(&b.x).then(a.y.total_cmp(&b.y)));
    p.dedup_by(|a, b| (*a - *b).length_squared() < 1e-24);
    if p.len() < 3 {
        return p;
    }
    let cross = |o: DVec2, a: DVec2, b: DVec2| (a - o).perp_dot(b - o);
    let mut hull: Vec<DVec2> = Vec::with_capacity(2 * p.len());
    for pass in 0..2 {
        let start = hull.len();
        let iter: Box<dyn Iterator<Item = &DVec2>> =
            if pass == 0 { Box::new(p.iter()) } else { Box::new(p.iter().rev()) };
        for &q in iter {
            while hull.len() >= start + 2 && cross(hull[hull.len() - 2], hull[hull.len() - 1], q) <= 0.0 {
                hull.pop();
            }
            hull.push(q);
        }
        hull.pop();
    }
    hull
}

/// Area and area centroid of a simple polygon (counter-clockwise).
pub fn polygon_area_centroid(poly: &[DVec2]) -> (f64, DVec2) {
    let mut a = 0.0;
    let mut c = DVec2::ZERO;
    for i in 0..poly.len() {
        let (p, q) = (poly[i], poly[(i + 1) % poly.len()]);
        let w = p.perp_dot(q);
        a += w;
        c += (p + q) * w;
    }
    a *= 0.5;
    if a.abs() < 1e-300 {
        return (0.0, poly.iter().copied().sum::<DVec2>() / poly.len().max(1) as f64);
    }
    (a, c / (6.0 * a))
}

/// Signed distance from `p` to the boundary of a convex counter-clockwise polygon:
/// positive inside (the smallest distance to an edge line), negative outside.
pub fn inside_distance(poly: &[DVec2], p: DVec2) -> f64 {
    let mut d = f64::INFINITY;
    for i in 0..poly.len() {
        let (a, b) = (poly[i], poly[(i + 1) % poly.len()]);
        let e = b - a;
        let len = e.length();
        if len <= 0.0 {
            continue;
        }
        d = d.min(e.perp_dot(p - a) / len);
    }
    d
}

/// Static tip-over angle (rad) of a body whose centre of mass lies `inner_distance`
/// horizontally inside a support edge and `height` above the support plane:
/// `atan(d_edge / (c_z − z_min))` (DESIGN.md §5), negative when it is outside. Both lengths
/// in the same unit.
pub fn tip_over_angle(inner_distance: f64, height: f64) -> f64 {
    inner_distance.atan2(height)
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn hull_drops_interior_and_collinear_points() {
        let pts = [(0.0, 0.0), (2.0, 0.0), (1.0, 0.0), (2.0, 2.0), (0.0, 2.0), (1.0, 1.0)];
        let h = convex_hull(&pts.map(|(x, y)| DVec2::new(x, y)));
        assert_eq!(h.len(), 4);
    }
}
