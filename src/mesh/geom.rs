//! Small geometric predicates on triangles (quality, angles, barycentric coordinates, Phong points).

use glam::DVec3;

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
