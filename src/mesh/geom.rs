//! Small geometric predicates on triangles (quality, angles, barycentric coordinates, Phong
//! points), and the rounding the grids' cell lookups use.

use glam::DVec3;

/// `x.floor()` for |x| < 2⁶³ (and 0 for NaN), without a call: the baseline x86-64 target
/// has no rounding instruction, and `f64::floor` goes to libm, a large share of a cell
/// lookup. Exact: the truncation and the difference are exact in f64.
#[inline]
pub(crate) fn floor(x: f64) -> f64 {
    let t = x as i64 as f64;
    if x < t {
        t - 1.0
    } else {
        t
    }
}

/// `x.round()` (halves away from zero) for |x| < 2⁶³, without a call (see [`floor`]).
#[inline]
pub(crate) fn round(x: f64) -> f64 {
    let t = x as i64 as f64;
    let d = x - t;
    if d >= 0.5 {
        t + 1.0
    } else if d <= -0.5 {
        t - 1.0
    } else {
        t
    }
}

/// [`floor`] of each coordinate.
#[inline]
pub(crate) fn floor3(v: DVec3) -> DVec3 {
    DVec3::new(floor(v.x), floor(v.y), floor(v.z))
}

/// [`round`] of each coordinate.
#[inline]
pub(crate) fn round3(v: DVec3) -> DVec3 {
    DVec3::new(round(v.x), round(v.y), round(v.z))
}

/// Barycentric coordinates of `p` (assumed in the plane) in triangle `(a, b, c)`;
/// the centroid's for a degenerate triangle.
pub(crate) fn barycentric(p: DVec3, a: DVec3, b: DVec3, c: DVec3) -> [f64; 3] {
    let n = (b - a).cross(c - a);
    let n2 = n.length_squared();
    if n2 <= 0.0 || !n2.is_finite() {
        return [1.0 / 3.0; 3];
    }
    let u = (c - b).cross(p - b).dot(n) / n2;
    let v = (a - c).cross(p - c).dot(n) / n2;
    [u, v, 1.0 - u - v]
}

/// Phong tessellation (Boubekeur & Alexa 2008, shape factor 3/4) of the point `q` on
/// the triangle with corners `x` and unit vertex normals `n`: `q` projected onto
/// the three tangent planes, blended barycentrically. Interpolates the corners and
/// follows a smooth surface between them.
pub(crate) fn phong_point(q: DVec3, x: [DVec3; 3], n: [DVec3; 3]) -> DVec3 {
    let w = barycentric(q, x[0], x[1], x[2]).map(|w| w.clamp(0.0, 1.0));
    let ws = w[0] + w[1] + w[2];
    let mut star = DVec3::ZERO;
    for k in 0..3 {
        star += (q - n[k] * (q - x[k]).dot(n[k])) * (w[k] / ws);
    }
    0.25 * q + 0.75 * star
}

/// Quality of a triangle in [0, 1]: 4√3·area / (sum of squared edge lengths);
/// 1 for an equilateral triangle, 0 for a degenerate one.
pub(crate) fn triangle_quality(a: DVec3, b: DVec3, c: DVec3) -> f64 {
    let s = (b - a).length_squared() + (c - b).length_squared() + (a - c).length_squared();
    if s <= 0.0 {
        return 0.0;
    }
    2.0 * 3f64.sqrt() * (b - a).cross(c - a).length() / s
}

/// Smallest interior angle of a triangle (radians); 0 for a degenerate one.
pub(crate) fn min_angle(a: DVec3, b: DVec3, c: DVec3) -> f64 {
    let ang = |p: DVec3, q: DVec3, r: DVec3| -> f64 {
        let u = q - p;
        let v = r - p;
        let cr = u.cross(v).length();
        cr.atan2(u.dot(v))
    };
    ang(a, b, c).min(ang(b, c, a)).min(ang(c, a, b))
}

/// Cosine of the largest interior angle of a triangle (the smallest of the three
/// cosines); 1 for a degenerate triangle with a zero-length edge.
pub(crate) fn max_angle_cos(a: DVec3, b: DVec3, c: DVec3) -> f64 {
    let cos = |p: DVec3, q: DVec3, r: DVec3| -> f64 {
        let (u, v) = (q - p, r - p);
        let d = (u.length_squared() * v.length_squared()).sqrt();
        if d > 0.0 {
            u.dot(v) / d
        } else {
            1.0
        }
    };
    cos(a, b, c).min(cos(b, c, a)).min(cos(c, a, b))
}

#[cfg(test)]
mod tests {
    use super::*;

    /// The call-free rounding agrees with the library's on halves, integers, signed zeros,
    /// the largest values below a half, and random values over many magnitudes.
    #[test]
    fn floor_and_round_are_the_librarys() {
        let mut xs = vec![
            0.0,
            -0.0,
            0.5,
            -0.5,
            1.5,
            -1.5,
            2.5,
            -2.5,
            0.49999999999999994,
            -0.49999999999999994,
            1e15 + 0.5,
            -3.0,
            7.0,
        ];
        let mut s = 9u64;
        for _ in 0..100_000 {
            s = s.wrapping_mul(6364136223846793005).wrapping_add(1442695040888963407);
            let u = (s >> 11) as f64 / (1u64 << 53) as f64;
            let e = ((s >> 3) % 60) as i32 - 20;
            let x = (u - 0.5) * 2f64.powi(e);
            xs.extend([x, x.round() + 0.5, x.round() - 0.5]);
        }
        for x in xs {
            assert_eq!(floor(x), x.floor(), "floor({x:e})");
            assert_eq!(round(x), x.round(), "round({x:e})");
        }
    }
}
