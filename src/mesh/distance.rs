//! Exact distances between points, segments and triangles (lengths in the mesh's units, mm).
//!
//! The distance between two triangles that do not intersect is attained at a vertex of one
//! and the other triangle, or at a pair of edges; [`triangle_triangle`] takes the least of
//! those 6 point–triangle and 9 segment–segment distances (closed forms from Ericson,
//! *Real-Time Collision Detection*, §5.1.5 and §5.1.9), and 0 when an edge of one crosses
//! the other. These are the building blocks of the wall measure: the smallest distance
//! between the void's surface and the outer surface over every point of every face.

use glam::DVec3;

/// Closest point to `p` on triangle `(a, b, c)` (Ericson, Real-Time Collision
/// Detection, §5.1.5); positions in mm. Works for degenerate triangles too.
pub fn closest_point_triangle(p: DVec3, a: DVec3, b: DVec3, c: DVec3) -> DVec3 {
    let ab = b - a;
    let ac = c - a;
    let ap = p - a;
    let d1 = ab.dot(ap);
    let d2 = ac.dot(ap);
    if d1 <= 0.0 && d2 <= 0.0 {
        return a;
    }
    let bp = p - b;
    let d3 = ab.dot(bp);
    let d4 = ac.dot(bp);
    if d3 >= 0.0 && d4 <= d3 {
        return b;
    }
    let vc = d1 * d4 - d3 * d2;
    if vc <= 0.0 && d1 >= 0.0 && d3 <= 0.0 {
        let v = d1 / (d1 - d3);
        return a + ab * v;
    }
    let cp = p - c;
    let d5 = ab.dot(cp);
    let d6 = ac.dot(cp);
    if d6 >= 0.0 && d5 <= d6 {
        return c;
    }
    let vb = d5 * d2 - d1 * d6;
    if vb <= 0.0 && d2 >= 0.0 && d6 <= 0.0 {
        let w = d2 / (d2 - d6);
        return a + ac * w;
    }
    let va = d3 * d6 - d5 * d4;
    if va <= 0.0 && (d4 - d3) >= 0.0 && (d5 - d6) >= 0.0 {
        let w = (d4 - d3) / ((d4 - d3) + (d5 - d6));
        return b + (c - b) * w;
    }
    let denom = va + vb + vc;
    if denom.abs() < f64::MIN_POSITIVE || !denom.is_finite() {
        // Collinear corners: the closest point lies on one of the three edges.
        let cands = [seg_closest(p, a, b), seg_closest(p, b, c), seg_closest(p, c, a)];
        let mut best = cands[0];
        for q in cands {
            if q.distance_squared(p) < best.distance_squared(p) {
                best = q;
            }
        }
        return best;
    }
    let v = vb / denom;
    let w = vc / denom;
    a + ab * v + ac * w
}

/// Closest point to `p` on segment `[a, b]` (positions in mm).
pub fn seg_closest(p: DVec3, a: DVec3, b: DVec3) -> DVec3 {
    let d = b - a;
    let l2 = d.length_squared();
    if l2 <= 0.0 {
        return a;
    }
    a + d * ((p - a).dot(d) / l2).clamp(0.0, 1.0)
}

/// Point (mm) where segment `[p, q]` crosses triangle `(a, b, c)` transversally, if it does.
/// Touching at the segment's ends or the triangle's border within a relative
/// tolerance counts as crossing too (a conservative test for collision detection);
/// segments (nearly) parallel to the triangle plane are not reported.
pub fn segment_crosses_triangle(p: DVec3, q: DVec3, a: DVec3, b: DVec3, c: DVec3) -> Option<DVec3> {
    let n = (b - a).cross(c - a);
    let dp = (p - a).dot(n);
    let dq = (q - a).dot(n);
    // Both ends strictly on one side: no crossing.
    if (dp > 0.0 && dq > 0.0) || (dp < 0.0 && dq < 0.0) {
        return None;
    }
    let denom = dp - dq;
    if denom.abs() <= 1e-14 * n.length() * (q - p).length() || denom == 0.0 {
        return None; // parallel (coplanar overlaps are left to proximity tests)
    }
    let t = dp / denom;
    let x = p + (q - p) * t;
    // Inside test with signed sub-areas against the normal.
    let e = 1e-12 * n.length_squared();
    let s0 = (b - a).cross(x - a).dot(n);
    let s1 = (c - b).cross(x - b).dot(n);
    let s2 = (a - c).cross(x - c).dot(n);
    if s0 >= -e && s1 >= -e && s2 >= -e {
        Some(x)
    } else {
        None
    }
}

/// The point of triangle `t` closest to `p` ([`closest_point_triangle`]; positions in mm).
pub fn closest_point_on_triangle(p: DVec3, t: [DVec3; 3]) -> DVec3 {
    closest_point_triangle(p, t[0], t[1], t[2])
}

/// The closest points of segments `[p1, q1]` and `[p2, q2]` (on the first, on the second; mm).
pub fn segment_segment(p1: DVec3, q1: DVec3, p2: DVec3, q2: DVec3) -> (DVec3, DVec3) {
    let d1 = q1 - p1;
    let d2 = q2 - p2;
    let r = p1 - p2;
    let a = d1.length_squared();
    let e = d2.length_squared();
    let f = d2.dot(r);
    let tiny = f64::MIN_POSITIVE;
    if a <= tiny && e <= tiny {
        return (p1, p2);
    }
    let (s, t) = if a <= tiny {
        (0.0, (f / e).clamp(0.0, 1.0))
    } else {
        let c = d1.dot(r);
        if e <= tiny {
            ((-c / a).clamp(0.0, 1.0), 0.0)
        } else {
            let b = d1.dot(d2);
            let denom = a * e - b * b;
            let mut s = if denom > 1e-14 * a * e { ((b * f - c * e) / denom).clamp(0.0, 1.0) } else { 0.0 };
            let mut t = (b * s + f) / e;
            if t < 0.0 {
                t = 0.0;
                s = (-c / a).clamp(0.0, 1.0);
            } else if t > 1.0 {
                t = 1.0;
                s = ((b - c) / a).clamp(0.0, 1.0);
            }
            (s, t)
        }
    };
    (p1 + d1 * s, p2 + d2 * t)
}

/// Signed distances of `pts` to the plane of triangle `t` (0 for a degenerate triangle).
/// The unit normal of triangle `t` (zero when degenerate), as the plane tests use it.
pub fn unit_normal(t: &[DVec3; 3]) -> DVec3 {
    (t[1] - t[0]).cross(t[2] - t[0]).normalize_or_zero()
}

/// Signed distances of `pts` to the plane of `t`, whose unit normal is `n`.
fn plane_distances(t: &[DVec3; 3], n: DVec3, pts: &[DVec3; 3]) -> [f64; 3] {
    pts.map(|p| n.dot(p - t[0]))
}

/// Whether all three values are at least `bound` on one side of zero.
fn one_side(d: &[f64; 3], bound: f64) -> bool {
    d.iter().all(|&x| x >= bound) || d.iter().all(|&x| x <= -bound)
}

fn straddles(d: &[f64; 3]) -> bool {
    !(d.iter().all(|&x| x > 0.0) || d.iter().all(|&x| x < 0.0))
}

/// The distance between triangles `a` and `b` (mm), and a closest pair (on `a`, on `b`).
/// Exact up to rounding; 0 when they intersect (the pair is then a point of the crossing).
pub fn triangle_triangle(a: [DVec3; 3], b: [DVec3; 3]) -> (f64, DVec3, DVec3) {
    triangle_triangle_within(a, b, f64::INFINITY).unwrap_or((f64::INFINITY, a[0], b[0]))
}

/// [`triangle_triangle`] when the distance is below `bound`, else `None`. A triangle lying
/// wholly at least `bound` to one side of the other's plane is rejected at once (the
/// distance between the triangles is at least the distance to the plane), and the crossing
/// tests run only when each triangle straddles the other's plane.
pub fn triangle_triangle_within(a: [DVec3; 3], b: [DVec3; 3], bound: f64) -> Option<(f64, DVec3, DVec3)> {
    triangle_triangle_within_normals(a, unit_normal(&a), [f64::NEG_INFINITY; 3], b, unit_normal(&b), bound)
}

/// [`triangle_triangle_within`] with the triangles' unit normals ([`unit_normal`]) given, for
/// callers that test one triangle against many, and with `floor_a`, a lower bound of the
/// distance from each vertex of `a` to `b` (−∞ where none is known): a vertex whose floor is
/// at or beyond `bound` cannot give a closer pair, and its closest point on `b` is not sought
/// (a caller that knows each vertex's distance to the whole surface `b` belongs to saves
/// three of the fifteen pair tests).
#[inline]
pub fn triangle_triangle_within_normals(
    a: [DVec3; 3],
    na: DVec3,
    floor_a: [f64; 3],
    b: [DVec3; 3],
    nb: DVec3,
    bound: f64,
) -> Option<(f64, DVec3, DVec3)> {
    // Most calls from a search over many triangles end at this first plane test: it is made
    // where the call is, and only a pair that passes it goes on to the rest.
    let da = plane_distances(&b, nb, &a);
    if bound.is_finite() && one_side(&da, bound) {
        return None;
    }
    pair_within(a, na, floor_a, b, bound, da)
}

/// [`triangle_triangle_within_normals`] past its first plane test (`da`, the signed distances
/// of `a`'s corners to `b`'s plane).
#[inline(never)]
fn pair_within(
    a: [DVec3; 3],
    na: DVec3,
    floor_a: [f64; 3],
    b: [DVec3; 3],
    bound: f64,
    da: [f64; 3],
) -> Option<(f64, DVec3, DVec3)> {
    let db = plane_distances(&a, na, &b);
    if bound.is_finite() && one_side(&db, bound) {
        return None;
    }
    if straddles(&da) && straddles(&db) {
        for i in 0..3 {
            if let Some(x) = segment_crosses_triangle(a[i], a[(i + 1) % 3], b[0], b[1], b[2]) {
                return Some((0.0, x, x));
            }
            if let Some(x) = segment_crosses_triangle(b[i], b[(i + 1) % 3], a[0], a[1], a[2]) {
                return Some((0.0, x, x));
            }
        }
    }
    // The closest pair is a vertex of one and its closest point on the other, or the closest
    // points of two edges. Only pairs closer than `bound` count. A pair is skipped when a
    // lower bound of its distance (the distance of the vertex, or of an edge lying wholly on
    // one side, to the other's plane) cannot beat the best so far; the margin keeps the
    // result bit for bit what testing it would give.
    let mut best = (if bound.is_finite() { bound * bound } else { f64::INFINITY }, a[0], b[0]);
    let can_beat = |lb: f64, best: f64| lb * lb <= best * (1.0 + 1e-9);
    let consider = |best: &mut (f64, DVec3, DVec3), p: DVec3, q: DVec3| {
        let d2 = p.distance_squared(q);
        if d2 < best.0 {
            *best = (d2, p, q);
        }
    };
    for (i, &p) in a.iter().enumerate() {
        if floor_a[i] < bound && can_beat(da[i].abs(), best.0) {
            consider(&mut best, p, closest_point_on_triangle(p, b));
        }
    }
    for (j, &q) in b.iter().enumerate() {
        if can_beat(db[j].abs(), best.0) {
            consider(&mut best, closest_point_on_triangle(q, a), q);
        }
    }
    let edge_lb = |d: &[f64; 3], i: usize| {
        let (x, y) = (d[i], d[(i + 1) % 3]);
        if (x > 0.0 && y > 0.0) || (x < 0.0 && y < 0.0) {
            x.abs().min(y.abs())
        } else {
            0.0
        }
    };
    for i in 0..3 {
        let la = edge_lb(&da, i);
        for j in 0..3 {
            if can_beat(la.max(edge_lb(&db, j)), best.0) {
                let (p, q) = segment_segment(a[i], a[(i + 1) % 3], b[j], b[(j + 1) % 3]);
                consider(&mut best, p, q);
            }
        }
    }
    let d = best.0.sqrt();
    (d < bound).then_some((d, best.1, best.2))
}

#[cfg(test)]
mod tests {
    use super::*;

    /// A deterministic pseudo-random stream in [0, 1).
    fn stream(seed: u64) -> impl FnMut() -> f64 {
        let mut s = seed;
        move || {
            s = s.wrapping_mul(6364136223846793005).wrapping_add(1442695040888963407);
            (s >> 11) as f64 / (1u64 << 53) as f64
        }
    }

    fn sample_triangle(t: [DVec3; 3], u: f64, v: f64) -> DVec3 {
        let (u, v) = if u + v > 1.0 { (1.0 - u, 1.0 - v) } else { (u, v) };
        t[0] + (t[1] - t[0]) * u + (t[2] - t[0]) * v
    }

    #[test]
    fn parallel_triangles_at_a_known_height() {
        let a = [DVec3::ZERO, DVec3::X, DVec3::Y];
        let b = a.map(|p| p * 0.5 + DVec3::new(0.1, 0.1, 0.7));
        let (d, p, q) = triangle_triangle(a, b);
        assert!((d - 0.7).abs() < 1e-15, "{d}");
        assert!((p.z).abs() < 1e-15 && (q.z - 0.7).abs() < 1e-15);
    }

    #[test]
    fn crossed_edges_meet_at_their_common_perpendicular() {
        // Two triangles whose nearest features are skew edges 0.3 apart.
        let a = [DVec3::new(-1.0, 0.0, 0.0), DVec3::new(1.0, 0.0, 0.0), DVec3::new(0.0, 0.0, -1.0)];
        let b = [DVec3::new(0.0, -1.0, 0.3), DVec3::new(0.0, 1.0, 0.3), DVec3::new(0.0, 0.0, 1.3)];
        let (d, p, q) = triangle_triangle(a, b);
        assert!((d - 0.3).abs() < 1e-15, "{d}");
        assert!(p.distance(DVec3::ZERO) < 1e-15 && q.distance(DVec3::new(0.0, 0.0, 0.3)) < 1e-15);
    }

    #[test]
    fn intersecting_triangles_are_at_distance_zero() {
        let a = [DVec3::new(-1.0, -1.0, 0.0), DVec3::new(1.0, -1.0, 0.0), DVec3::new(0.0, 1.0, 0.0)];
        let b = [DVec3::new(0.0, 0.0, -1.0), DVec3::new(0.2, 0.0, 1.0), DVec3::new(-0.2, 0.1, 1.0)];
        assert_eq!(triangle_triangle(a, b).0, 0.0);
    }

    /// The exact distance is a lower bound of every sampled pair and is approached by dense
    /// sampling (the sampled minimum exceeds it by less than the sampling's resolution).
    #[test]
    fn exact_distance_bounds_dense_sampling_from_below() {
        let mut r = stream(7);
        for _ in 0..200 {
            let mut tri = |off: DVec3| [0; 3].map(|_| DVec3::new(r(), r(), r()) + off);
            let a = tri(DVec3::ZERO);
            let b = tri(DVec3::new(0.6, 0.2, 0.4));
            let (d, p, q) = triangle_triangle(a, b);
            assert!((p.distance(q) - d).abs() < 1e-12);
            let n = 40;
            let pts = |t: [DVec3; 3]| {
                let mut v = Vec::new();
                for i in 0..=n {
                    for j in 0..=(n - i) {
                        v.push(sample_triangle(t, i as f64 / n as f64, j as f64 / n as f64));
                    }
                }
                v
            };
            let (pa, pb) = (pts(a), pts(b));
            let mut sampled = f64::INFINITY;
            for x in &pa {
                sampled = sampled.min(x.distance(closest_point_on_triangle(*x, b)));
            }
            for y in &pb {
                sampled = sampled.min(y.distance(closest_point_on_triangle(*y, a)));
            }
            assert!(d <= sampled + 1e-12, "exact {d} above sampled {sampled}");
            // Each triangle is within about 1.8/n of its samples (edges ≤ √3).
            assert!(sampled - d < 2.0 / n as f64, "exact {d}, sampled {sampled}");
        }
    }

    #[test]
    fn the_bounded_query_agrees_with_the_unbounded_one() {
        let mut r = stream(3);
        for _ in 0..2000 {
            let mut tri = |off: DVec3| [0; 3].map(|_| DVec3::new(r(), r(), r()) + off);
            let a = tri(DVec3::ZERO);
            let b = tri(DVec3::new(0.5, 0.5, 0.9));
            let bound = 0.05 + 0.6 * r();
            let (d, _, _) = triangle_triangle(a, b);
            match triangle_triangle_within(a, b, bound) {
                Some((e, _, _)) => assert!(e == d && d < bound),
                None => assert!(d >= bound, "{d} < {bound} rejected"),
            }
        }
    }

    /// The pruned search gives what testing all fifteen pairs gives, bit for bit (distance and
    /// closest pair), with and without a bound: near-parallel pairs (where the plane bounds
    /// prune most), tilted ones and ones farther apart; crossings are found before the pairs.
    #[test]
    fn pruning_gives_the_full_search_bit_for_bit() {
        let full = |a: [DVec3; 3], b: [DVec3; 3]| {
            let mut best = (f64::INFINITY, a[0], b[0]);
            let mut consider = |p: DVec3, q: DVec3| {
                let d2 = p.distance_squared(q);
                if d2 < best.0 {
                    best = (d2, p, q);
                }
            };
            for &p in &a {
                consider(p, closest_point_on_triangle(p, b));
            }
            for &q in &b {
                consider(closest_point_on_triangle(q, a), q);
            }
            for i in 0..3 {
                for j in 0..3 {
                    let (p, q) = segment_segment(a[i], a[(i + 1) % 3], b[j], b[(j + 1) % 3]);
                    consider(p, q);
                }
            }
            (best.0.sqrt(), best.1, best.2)
        };
        let mut r = stream(11);
        let mut pruned_cases = 0;
        for k in 0..6000 {
            let flat = k % 3 == 0;
            let mut tri = |off: DVec3| [0; 3].map(|_| DVec3::new(r(), r(), if flat { 0.05 * r() } else { r() }) + off);
            let a = tri(DVec3::ZERO);
            let shift = DVec3::new(0.3, 0.3, 0.0) * (k % 7) as f64 / 7.0;
            let b = tri(shift + DVec3::new(0.0, 0.0, [0.2, 0.7, 1.5][k % 3]));
            let (d, p, q) = full(a, b);
            // Crossings are found by the segment tests before the pairs (unchanged code).
            let got = triangle_triangle(a, b);
            let crossing = got.0 == 0.0;
            if !crossing {
                assert_eq!(got, (d, p, q), "unbounded, case {k}");
            }
            let bound = 0.05 + 1.5 * r();
            match triangle_triangle_within(a, b, bound) {
                Some(x) if !crossing => assert!(d < bound && x == (d, p, q), "case {k}: {x:?} vs {d}"),
                Some(x) => assert_eq!(x.0, 0.0),
                None => assert!(d >= bound, "case {k}: {d} < {bound} rejected"),
            }
            // Cases where some pair can be skipped: a vertex farther from the other's plane
            // than the triangles are apart.
            if !crossing && (0..3).any(|i| plane_distances(&b, unit_normal(&b), &a)[i].abs() > d * 1.01) {
                pruned_cases += 1;
            }
        }
        assert!(pruned_cases > 1000, "too few cases where the plane bounds prune: {pruned_cases}");
    }

    /// The closest point is never farther than any corner, and brute-force sampling
    /// of the triangle finds no closer point.
    #[test]
    fn closest_point_matches_sampling() {
        let (a, b, c) = (DVec3::new(0.0, 0.0, 0.0), DVec3::new(2.0, 0.1, 0.0), DVec3::new(0.3, 1.5, 0.4));
        let mut seed = 7u64;
        let mut rnd = || {
            seed = seed.wrapping_mul(6364136223846793005).wrapping_add(1442695040888963407);
            ((seed >> 11) as f64 / (1u64 << 53) as f64) * 6.0 - 3.0
        };
        for _ in 0..200 {
            let p = DVec3::new(rnd(), rnd(), rnd());
            let q = closest_point_triangle(p, a, b, c);
            let d = q.distance(p);
            let n = 60;
            let mut best = f64::INFINITY;
            for i in 0..=n {
                for j in 0..=(n - i) {
                    let (u, v) = (i as f64 / n as f64, j as f64 / n as f64);
                    let s = a + (b - a) * u + (c - a) * v;
                    best = best.min(s.distance(p));
                }
            }
            assert!(d <= best + 1e-12, "closest {d} vs sampled {best}");
            assert!(d >= best - 0.05, "closest {d} much below sampled {best}");
        }
    }

    #[test]
    fn segment_crossing() {
        let (a, b, c) = (DVec3::ZERO, DVec3::X, DVec3::Y);
        let x = segment_crosses_triangle(DVec3::new(0.2, 0.2, -1.0), DVec3::new(0.2, 0.2, 1.0), a, b, c);
        assert!((x.unwrap() - DVec3::new(0.2, 0.2, 0.0)).length() < 1e-14);
        assert!(segment_crosses_triangle(DVec3::new(0.8, 0.8, -1.0), DVec3::new(0.8, 0.8, 1.0), a, b, c).is_none());
        assert!(segment_crosses_triangle(DVec3::new(0.2, 0.2, 0.1), DVec3::new(0.2, 0.2, 1.0), a, b, c).is_none());
    }
}
