//! Convex polygons in the plane: the monotone-chain hull, area and centroid, the signed
//! distance to the boundary, the static tip-over angle over an edge, and a body's tip-over
//! angle rolled on its convex hull. Any length unit (the applications use mm, the simulation m).

use glam::{DVec2, DVec3};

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

/// The tilt (°) within which a body that rolls from upright onto another resting pose still
/// stands: the stand scenario's tilt limit, and the rest limit of the tip-over angle keel
/// reports ([`rolling_tip_angle`]).
pub const STAND_REST_LIMIT_DEG: f64 = 5.0;

/// Static tip-over angle (rad) of a rigid body on a plane turned about the horizontal
/// `direction` (a positive angle leans it towards `direction × z`): the first barrier (a local
/// maximum at a positive angle that no rest within `rest_limit` follows) of the height of its
/// centre of mass `com` above the lowest of its `points` (body frame),
/// h(θ) = max over points v of (c − v) · R(θ)ᵀ z. Turned by less, the
/// body released at rest rolls back; by more, it rolls on. Rolling on its convex hull, the
/// body pivots on whichever point is lowest: on a rounded rim that point moves outwards as it
/// tilts, which the support polygon (the points within a tolerance of the lowest, upright)
/// does not see; on a sharp edge the two agree (atan(d_edge / (c_z − z_min))).
///
/// In the plane normal to `direction` the height is the support function of the points'
/// convex hull, a sinusoid per hull vertex between the angles where its two edges lie flat;
/// its local maxima are where the centre of mass stands right above a vertex, so the walk
/// along the hull is exact. Past a maximum the body rolls on to the next hull edge (a
/// minimum): a rest within `rest_limit` (rad) of upright is standing, tilted, so a bump of
/// the base that it rolls over onto such a rest is no barrier, and the angle is the last
/// maximum before the first rest beyond the limit. A body that rolls on from upright to such
/// a rest falls: the result is then the angle of its lowest point, ≤ 0. Capped at π/2 (the
/// body lies on its side first).
pub fn rolling_tip_angle(points: &[DVec3], com: DVec3, direction: DVec3, rest_limit: f64) -> f64 {
    rolling_tip(points, com, direction, rest_limit).0
}

/// [`rolling_tip_angle`] and the rest that ends the roll: the angle (rad) of the first rest
/// beyond `rest_limit` that the body rolls on to past its barrier, `None` when it rolls
/// on to π/2 (still rising since a rest, or falling from upright).
pub fn rolling_tip(points: &[DVec3], com: DVec3, direction: DVec3, rest_limit: f64) -> (f64, Option<f64>) {
    use std::f64::consts::{FRAC_PI_2, TAU};
    let out = direction.cross(DVec3::Z).normalize_or_zero();
    let pts: Vec<DVec2> = points.iter().map(|&p| DVec2::new((p - com).dot(out), p.z - com.z)).collect();
    let hull = convex_hull(&pts);
    let m = hull.len();
    if m < 2 {
        return (f64::NAN, None);
    }
    // The lowest vertex (the furthest out among equals) supports the body turned by 0+.
    let mut k = 0;
    for (i, p) in hull.iter().enumerate() {
        if p.y < hull[k].y || (p.y == hull[k].y && p.x > hull[k].x) {
            k = i;
        }
    }
    // The angle at which the centre of mass stands above p, taken within π of `near`.
    let peak = |p: DVec2, near: f64| {
        let a = p.x.atan2(-p.y);
        a + TAU * ((near - a) / TAU).round()
    };
    // The angle at which the edge from p to q lies flat, taken at or after `theta`.
    let flat = |p: DVec2, q: DVec2, theta: f64| {
        let a = (q.y - p.y).atan2(q.x - p.x);
        a + TAU * ((theta - a) / TAU - 1e-9).ceil()
    };
    let first = peak(hull[k], 0.0);
    let (mut theta, mut barrier, mut rested) = (0.0f64, None, first > 0.0);
    for _ in 0..=m {
        let (p, q) = (hull[k], hull[(k + 1) % m]);
        let end = flat(p, q, theta);
        // On p's sinusoid from theta to end: a maximum where the centre of mass stands above p.
        let top = peak(p, theta);
        if top > theta && top <= end {
            barrier = Some(top.min(FRAC_PI_2));
        }
        if end >= FRAC_PI_2 {
            break;
        }
        // Falling on p and rising on q where the edge p-q lies flat: a rest on that edge.
        if peak(p, end) <= end && peak(q, end) > end {
            if end > rest_limit {
                return (barrier.unwrap_or(first), Some(end));
            }
            // Rolled over a bump onto an edge within the limit: it stands there.
            (barrier, rested) = (None, true);
        }
        theta = end;
        k = (k + 1) % m;
    }
    // Still rolling on from upright at π/2 it falls; rising since a rest, it does not tip.
    (barrier.unwrap_or(if rested { FRAC_PI_2 } else { first }), None)
}

/// Height of the centre of mass `com` above the plane the body rests on, turned by `theta`
/// (rad) about the horizontal `direction` as in [`rolling_tip_angle`] (units of `points`).
pub fn com_height(points: &[DVec3], com: DVec3, direction: DVec3, theta: f64) -> f64 {
    let out = direction.cross(DVec3::Z).normalize_or_zero();
    let up = DVec3::Z * theta.cos() - out * theta.sin();
    points.iter().map(|&v| (com - v).dot(up)).fold(f64::NEG_INFINITY, f64::max)
}

/// The righting lever (units of `points`) of the body turned by `theta` (rad) about the
/// horizontal `direction` as in [`rolling_tip_angle`]: how far inside the point it pivots on
/// its centre of mass lies, horizontally, which is d[`com_height`]/dθ (the right derivative
/// where the body rests on an edge). Positive while turning further raises the centre of
/// mass (the body rights itself), zero at a barrier; on a sharp edge `e` inside and `h` below
/// the centre of mass, `e cos θ − h sin θ`.
pub fn righting_lever(points: &[DVec3], com: DVec3, direction: DVec3, theta: f64) -> f64 {
    let out = direction.cross(DVec3::Z).normalize_or_zero();
    let up = DVec3::Z * theta.cos() - out * theta.sin();
    let rate = -DVec3::Z * theta.sin() - out * theta.cos();
    let h = com_height(points, com, direction, theta);
    let scale = points.iter().map(|&v| (com - v).length()).fold(0.0, f64::max);
    // Of the points the body rests on (to rounding), the one it pivots on as it turns on.
    points
        .iter()
        .filter(|&&v| (com - v).dot(up) >= h - 1e-12 * scale)
        .map(|&v| (com - v).dot(rate))
        .fold(f64::NEG_INFINITY, f64::max)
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

    /// Points of the profile `xz` (x, z) extruded 20 mm along y.
    fn extruded(xz: &[(f64, f64)]) -> Vec<DVec3> {
        xz.iter().flat_map(|&(x, z)| [DVec3::new(x, -10.0, z), DVec3::new(x, 10.0, z)]).collect()
    }

    /// On sharp edges the rolling angle is the support polygon's, atan(d / h); from outside
    /// the base it is negative, atan of how far outside.
    #[test]
    fn rolling_tip_angle_of_a_box_is_the_edge_formula() {
        let pts = extruded(&[(-10.0, 0.0), (10.0, 0.0), (10.0, 60.0), (-10.0, 60.0)]);
        let y = DVec3::Y;
        let a = rolling_tip_angle(&pts, DVec3::new(4.0, 0.0, 30.0), y, 0.1);
        assert!((a - (6.0f64 / 30.0).atan()).abs() < 1e-12, "{a}");
        // Turned the other way (about −y, towards −x) the far edge is 14 mm off.
        let a = rolling_tip_angle(&pts, DVec3::new(4.0, 0.0, 30.0), -y, 0.1);
        assert!((a - (14.0f64 / 30.0).atan()).abs() < 1e-12, "{a}");
        let a = rolling_tip_angle(&pts, DVec3::new(12.0, 0.0, 30.0), y, 0.1);
        assert!((a + (2.0f64 / 30.0).atan()).abs() < 1e-12, "{a}");
    }

    /// A body 20 × 60 mm (extruded 20 mm) whose bottom edges are rounded to radius `r` (quarter
    /// circles of `n` segments, centres at x = ±7, z = r).
    fn filleted(r: f64, n: usize) -> Vec<DVec3> {
        let mut xz = vec![(-10.0, 60.0), (10.0, 60.0)];
        for i in 0..=n {
            let t = std::f64::consts::FRAC_PI_2 * i as f64 / n as f64;
            xz.push((7.0 + r * t.sin(), r - r * t.cos()));
            xz.push((-7.0 - r * t.sin(), r - r * t.cos()));
        }
        extruded(&xz)
    }

    /// A base 20 mm wide whose bottom edges are rounded to r = 3 mm (a quarter circle of 256
    /// segments): the body rolls on the fillet and tips when its centre of mass (2, 20) mm
    /// stands above the fillet's contact, on the line from the fillet's centre (7, 3) through
    /// it: atan(5 / 17) = 16.39°, where the support polygon (the flat, out to x = 7) says
    /// atan(5 / 20) = 14.04°.
    #[test]
    fn rolling_tip_angle_on_a_rounded_rim_is_the_fillet_s() {
        let (r, n) = (3.0, 256);
        let a = rolling_tip_angle(&filleted(r, n), DVec3::new(2.0, 0.0, 20.0), DVec3::Y, 0.1);
        let want = (5.0f64 / 17.0).atan();
        // The contact is a vertex of the polygonal fillet: within the angle one segment of the
        // fillet subtends from the centre of mass.
        assert!(
            (a - want).abs() < (r * std::f64::consts::FRAC_PI_2 / n as f64) / 17.0,
            "{} vs {}",
            a.to_degrees(),
            want.to_degrees()
        );
        assert!(a.to_degrees() - (5.0f64 / 20.0).atan().to_degrees() > 2.0);
    }

    /// A base whose lowest point is 0.05 mm below the rest, 3 mm behind the centre of mass:
    /// upright, the body rolls forward 0.22° onto the edge out to the rim and stands there, so
    /// the barrier is the rim's, atan(10 / 30); with a rest limit below 0.22° it falls, and
    /// the angle is that of the lowest point, negative. Past the rim, a far arm that the body
    /// would lie on later does not count: the first maximum is the barrier.
    #[test]
    fn rolling_tip_angle_rests_first_and_takes_the_first_barrier() {
        let pts = extruded(&[(-10.0, 0.0), (-3.0, -0.05), (10.0, 0.0), (10.0, 60.0), (-10.0, 60.0), (60.0, 40.0)]);
        let c = DVec3::new(0.0, 0.0, 30.0);
        let rest = (0.05f64 / 13.0).atan();
        let a = rolling_tip_angle(&pts, c, DVec3::Y, 2.0 * rest);
        assert!((a - (10.0f64 / 30.0).atan()).abs() < 1e-12, "{}", a.to_degrees());
        let a = rolling_tip_angle(&pts, c, DVec3::Y, 0.5 * rest);
        assert!((a - (-3.0f64).atan2(30.05)).abs() < 1e-12, "{}", a.to_degrees());
        // A low point 0.3 mm deep just 0.1 mm beyond the centre of mass: the body passes above
        // it at 0.19° and rolls on to rest on the edge out to the rim at 1.74°. Within a 5°
        // limit that bump is no barrier (the rim's is); within 1° it is.
        let pts = extruded(&[(-10.0, 0.0), (0.1, -0.3), (10.0, 0.0), (10.0, 60.0), (-10.0, 60.0)]);
        let a = rolling_tip_angle(&pts, c, DVec3::Y, 5f64.to_radians());
        assert!((a - (10.0f64 / 30.0).atan()).abs() < 1e-12, "{}", a.to_degrees());
        let a = rolling_tip_angle(&pts, c, DVec3::Y, 1f64.to_radians());
        assert!((a - 0.1f64.atan2(30.3)).abs() < 1e-12, "{}", a.to_degrees());
    }

    /// The righting lever against central differences of the centre of mass's height on the
    /// rounded-rim profile (away from the fillet's vertices, where the height has kinks), and
    /// e cos θ − h sin θ on a box's sharp edge; it changes sign at the rolled tip-over angle.
    #[test]
    fn righting_lever_is_the_derivative_of_the_height() {
        let (r, n) = (3.0, 256);
        let pts = filleted(r, n);
        let (c, y) = (DVec3::new(2.0, 0.0, 20.0), DVec3::Y);
        let seg = std::f64::consts::FRAC_PI_2 / n as f64;
        for k in 0..40 {
            // Midway between the angles at which consecutive fillet segments lie flat (the
            // chord from t to t + seg lies flat at t + seg/2).
            let theta = (k as f64 * 7.0 + 1.0) * seg;
            let d = 1e-3 * seg;
            let fd = (com_height(&pts, c, y, theta + d) - com_height(&pts, c, y, theta - d)) / (2.0 * d);
            let lever = righting_lever(&pts, c, y, theta);
            assert!((lever - fd).abs() < 1e-6, "θ = {theta}: {lever} vs {fd}");
        }
        let tip = rolling_tip_angle(&pts, c, y, 0.1);
        assert!(righting_lever(&pts, c, y, tip - 2.0 * seg) > 0.0 && righting_lever(&pts, c, y, tip + 2.0 * seg) < 0.0);
        let boxed = extruded(&[(-10.0, 0.0), (10.0, 0.0), (10.0, 60.0), (-10.0, 60.0)]);
        for theta in [0.0, 0.1, 0.3, 0.6] {
            let want = 6.0 * f64::cos(theta) - 30.0 * f64::sin(theta);
            let got = righting_lever(&boxed, DVec3::new(4.0, 0.0, 30.0), y, theta);
            assert!((got - want).abs() < 1e-12, "{got} vs {want}");
        }
    }

    /// Against the height sampled every 1e-4 rad (its local maxima and minima read off the
    /// samples, the same rule applied): random bodies, random directions, rest limits 1-6°.
    #[test]
    fn rolling_tip_angle_matches_the_sampled_height() {
        let mut seed = 0x2545_f491_4f6c_dd1du64;
        let mut rnd = move || {
            seed ^= seed << 13;
            seed ^= seed >> 7;
            seed ^= seed << 17;
            (seed >> 11) as f64 / (1u64 << 53) as f64
        };
        let (step, mut checked) = (1e-4, 0);
        for _ in 0..200 {
            // A base w wide, uneven by up to 0.5 mm, under a body that overhangs it.
            let w = 2.0 + 18.0 * rnd();
            let mut pts: Vec<DVec3> =
                (0..30).map(|_| DVec3::new(w * (2.0 * rnd() - 1.0), w * (2.0 * rnd() - 1.0), -0.5 * rnd())).collect();
            pts.extend((0..30).map(|_| DVec3::new(50.0 * rnd() - 25.0, 50.0 * rnd() - 25.0, 2.0 + 48.0 * rnd())));
            let com = DVec3::new(1.2 * w * (2.0 * rnd() - 1.0), 1.2 * w * (2.0 * rnd() - 1.0), 5.0 + 35.0 * rnd());
            let phi = std::f64::consts::TAU * rnd();
            let dir = DVec3::new(phi.cos(), phi.sin(), 0.0);
            let limit = (1.0 + 5.0 * rnd()).to_radians();
            let got = rolling_tip_angle(&pts, com, dir, limit);
            let out = dir.cross(DVec3::Z);
            let h = |t: f64| {
                let u = DVec3::Z * t.cos() - out * t.sin();
                pts.iter().map(|&v| (com - v).dot(u)).fold(f64::NEG_INFINITY, f64::max)
            };
            let n = (std::f64::consts::FRAC_PI_2 / step) as usize;
            let hs: Vec<f64> = (0..=n + 1).map(|i| h(i as f64 * step)).collect();
            let (mut barrier, mut rested, mut want) = (None, hs[1] > hs[0], None);
            for i in 1..n {
                let t = i as f64 * step;
                if hs[i] > hs[i - 1] && hs[i] >= hs[i + 1] {
                    barrier = Some(t);
                } else if hs[i] < hs[i - 1] && hs[i] <= hs[i + 1] {
                    if t > limit {
                        want = Some(barrier.unwrap_or(f64::NAN));
                        break;
                    }
                    (barrier, rested) = (None, true);
                }
            }
            let want = want.unwrap_or(barrier.unwrap_or(if rested { std::f64::consts::FRAC_PI_2 } else { f64::NAN }));
            // Falling from upright: the lowest point's angle, ≤ 0 (not sampled).
            if want.is_nan() {
                assert!(got <= 0.0, "{got}");
                continue;
            }
            // Rests and barriers within a sample of the limit are ambiguous to the samples.
            if (want - limit).abs() < 2.0 * step {
                continue;
            }
            assert!((got - want).abs() <= 2.0 * step, "{} vs sampled {}", got.to_degrees(), want.to_degrees());
            checked += 1;
        }
        assert!(checked >= 100, "{checked} of 200 checked");
    }
}
