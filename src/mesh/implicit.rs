//! Solids described by implicit functions (positive inside, roughly a signed distance in
//! mm), combined by union, and meshed through the isosurface extractor ([`super::isosurface`]) and
//! re-mesher ([`super::remesh`]). The demo models are built this way so they are single closed manifolds.

use glam::{DMat3, DVec3};

/// An implicit solid: `f(p) > 0` inside.
pub type Field = Box<dyn Fn(DVec3) -> f64 + Send + Sync>;

/// Ball of radius `r` at `c`.
pub fn ball(c: DVec3, r: f64) -> Field {
    Box::new(move |p| r - (p - c).length())
}

/// Axis-aligned box with corners `lo`, `hi` (mm; exact signed distance), edges rounded by `round` (mm).
pub fn rounded_box(lo: DVec3, hi: DVec3, round: f64) -> Field {
    let c = 0.5 * (lo + hi);
    let h = 0.5 * (hi - lo) - DVec3::splat(round);
    Box::new(move |p| {
        let q = (p - c).abs() - h;
        -(q.max(DVec3::ZERO).length() + q.max_element().min(0.0) - round)
    })
}

/// Capsule of radius `r` around the segment `a`–`b`.
pub fn capsule(a: DVec3, b: DVec3, r: f64) -> Field {
    Box::new(move |p| {
        let ab = b - a;
        let t = ((p - a).dot(ab) / ab.length_squared()).clamp(0.0, 1.0);
        r - (p - (a + ab * t)).length()
    })
}

/// Upright cylinder (axis z) of radius `r` between heights `z0` and `z1`, centred at (cx, cy).
pub fn cylinder(cx: f64, cy: f64, r: f64, z0: f64, z1: f64) -> Field {
    Box::new(move |p| {
        let dr = (p.x - cx).hypot(p.y - cy) - r;
        let dz = (z0 - p.z).max(p.z - z1);
        let outside = DVec3::new(dr.max(0.0), dz.max(0.0), 0.0).length();
        -(outside + dr.max(dz).min(0.0))
    })
}

/// A solid of revolution about the vertical through (cx, cy): radius `radius(z)` for
/// z in [z0, z1] (an approximate distance, exact enough to mesh).
pub fn revolution(cx: f64, cy: f64, z0: f64, z1: f64, radius: impl Fn(f64) -> f64 + Send + Sync + 'static) -> Field {
    Box::new(move |p| {
        let dr = radius(p.z.clamp(z0, z1)) - (p.x - cx).hypot(p.y - cy);
        dr.min(p.z - z0).min(z1 - p.z)
    })
}

/// Lower half of an ellipsoid-like hull (semi-axes a, b along x, y; depth c; mm), keel at z = 0,
/// deck at z = c: the shape of a simple boat.
pub fn hull(a: f64, b: f64, c: f64) -> Field {
    Box::new(move |p| {
        let q = DVec3::new(p.x / a, p.y / b, (p.z - c) / c);
        let k = a.min(b).min(c);
        let body = k * (1.0 - q.length());
        body.min(c - p.z)
    })
}

/// `f` rotated by `r` about the point `pivot` (mm).
pub fn rotated(f: Field, r: DMat3, pivot: DVec3) -> Field {
    let inv = r.transpose();
    Box::new(move |p| f(pivot + inv * (p - pivot)))
}

/// Union of solids.
pub fn union(fields: Vec<Field>) -> Field {
    Box::new(move |p| fields.iter().map(|f| f(p)).fold(f64::NEG_INFINITY, f64::max))
}

/// Smooth union (polynomial smooth maximum with blend radius `k`), which fillets joints.
pub fn smooth_union(a: Field, b: Field, k: f64) -> Field {
    Box::new(move |p| {
        let (x, y) = (a(p), b(p));
        let h = (0.5 + 0.5 * (x - y) / k).clamp(0.0, 1.0);
        y + (x - y) * h + k * h * (1.0 - h)
    })
}

/// `f` cut flat at height `z0` (mm): the part above it (a flat base for a standing model).
pub fn above(f: Field, z0: f64) -> Field {
    Box::new(move |p| f(p).min(p.z - z0))
}
