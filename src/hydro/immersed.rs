//! The part of a closed mesh below a horizontal plane `z = h` (DESIGN.md §2, "Immersed part").
//!
//! Each triangle is clipped to the lower side of the plane and joined to an apex lying *on*
//! the plane. The cap that closes the cut lies in the plane too, so its tetrahedra are flat
//! and contribute nothing: the sum over the clipped triangles alone is the exact ten-moment
//! vector of the immersed solid. The cap's own area moments (the waterplane) follow from
//! Green's theorem over the cut segments. Both are exact to rounding for any pose.

use crate::mass::Moments;
use crate::mesh::TriMesh;
use glam::{DMat2, DVec2, DVec3};

/// Area moments of the waterplane: the section of the solid by the plane `z = h`.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Waterplane {
    /// Area (mm²).
    pub area: f64,
    /// Centroid (x, y) (mm). For an empty waterplane: the xy centre of the mesh's bounding box.
    pub centroid: DVec2,
    /// Second moments about the centroid (mm⁴): columns `[∫(x−cx)², ∫(x−cx)(y−cy)]`,
    /// `[∫(x−cx)(y−cy), ∫(y−cy)²]` over the section.
    pub second: DMat2,
}

impl Waterplane {
    /// Second moment (mm⁴) about the horizontal axis through the centroid with direction
    /// angle `alpha` (radians, from +x toward +y): `I(α) = nᵀ S n`, `n = (−sin α, cos α)` the
    /// in-plane normal of the axis. Heeling about x (α = 0) uses `∫(y−cy)²`.
    pub fn second_about_axis(&self, alpha: f64) -> f64 {
        let n = DVec2::new(-alpha.sin(), alpha.cos());
        n.dot(self.second * n)
    }

    /// Smallest second moment over all horizontal axes through the centroid (mm⁴) and the
    /// direction angle of that axis (radians in `(−π/2, π/2]`). Closed form from the 2×2 tensor:
    /// the smallest eigenvalue; the axis is perpendicular to its eigenvector.
    pub fn min_second(&self) -> (f64, f64) {
        let (sxx, sxy, syy) = (self.second.x_axis.x, self.second.x_axis.y, self.second.y_axis.y);
        let mean = 0.5 * (sxx + syy);
        let half = 0.5 * (sxx - syy);
        let radius = half.hypot(sxy);
        let smallest = mean - radius;
        // I(α) = mean − half·cos 2α − sxy·sin 2α is smallest where (cos 2α, sin 2α) ∥ (half, sxy).
        // An axis is a line: report its direction in (−90°, 90°].
        let alpha = 0.5 * sxy.atan2(half);
        let alpha = if alpha <= -std::f64::consts::FRAC_PI_2 { alpha + std::f64::consts::PI } else { alpha };
        (smallest, alpha)
    }
}

/// The immersed part of a body: the moments of the solid below the plane and its waterplane.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Immersed {
    /// The ten volume moments (mm³, mm⁴, mm⁵, about the world origin) of the part of the
    /// closed mesh below the plane.
    pub moments: Moments,
    /// The section of the solid by the plane.
    pub waterplane: Waterplane,
}

impl Immersed {
    /// Displaced volume (mm³).
    pub fn volume(&self) -> f64 {
        self.moments.volume()
    }

    /// Centre of buoyancy (mm): the centroid of the immersed part; NaN when nothing is immersed.
    pub fn cob(&self) -> DVec3 {
        self.moments.centroid()
    }
}

/// Moments and waterplane of the part of `mesh` (closed, outward-oriented, already in its
/// world pose, mm) below the plane `z = waterline_z` (mm).
///
/// Exact to rounding for any pose. A vertex exactly on the plane counts as immersed; a
/// triangle lying in the plane therefore belongs to the immersed surface and closes it, so
/// a box whose deck is exactly at the waterline is fully submerged with an empty waterplane,
/// and one whose bottom is exactly at the waterline has zero volume and the full bottom as
/// waterplane. Fully submerged: the moments of the whole mesh and an empty waterplane;
/// fully dry: zero. Allocation-free. Triangle indices must be in range (as `TriMesh`
/// validation guarantees); the public hydrostatics functions check this first.
pub fn immersed(mesh: &TriMesh, waterline_z: f64) -> Immersed {
    immersed_parts(&mesh.positions, &mesh.triangles, waterline_z)
}

/// [`immersed`] over raw positions and triangles (for posed copies held in scratch buffers).
pub fn immersed_parts(positions: &[DVec3], triangles: &[[u32; 3]], waterline_z: f64) -> Immersed {
    immersed_impl::<true>(positions, triangles, waterline_z)
}

/// [`immersed_parts`] without the second volume moments (left zero): volume, first
/// moments and the full waterplane, which is all the heave and heel solves need.
pub(crate) fn immersed_first_parts(positions: &[DVec3], triangles: &[[u32; 3]], waterline_z: f64) -> Immersed {
    immersed_impl::<false>(positions, triangles, waterline_z)
}

fn immersed_impl<const SECOND: bool>(positions: &[DVec3], triangles: &[[u32; 3]], waterline_z: f64) -> Immersed {
    let h = waterline_z;
    // The apex sits on the plane above the middle of the mesh: the tetrahedra then stay
    // small and every cap tetrahedron is exactly flat (its points have local z = 0).
    let (lo, hi) = xy_bounds(positions);
    let o = DVec3::new(0.5 * (lo.x + hi.x), 0.5 * (lo.y + hi.y), h);
    let mut acc = TetSums::default();
    let mut green = GreenSums::default();
    for &[ia, ib, ic] in triangles {
        let p = [positions[ia as usize] - o, positions[ib as usize] - o, positions[ic as usize] - o];
        let (za, zb, zc) = (p[0].z, p[1].z, p[2].z);
        if za <= 0.0 && zb <= 0.0 && zc <= 0.0 {
            // Fully immersed (possibly touching or lying in the plane).
            acc.add::<SECOND>(p[0], p[1], p[2]);
            if za == 0.0 || zb == 0.0 || zc == 0.0 {
                let on = [za == 0.0, zb == 0.0, zc == 0.0];
                green.add_polygon_edges(&p, &on, 3);
            }
            continue;
        }
        if za >= 0.0 && zb >= 0.0 && zc >= 0.0 {
            // Dry, or touching the plane in an edge or a vertex only (no area below).
            continue;
        }
        // The triangle crosses the plane: clip it (Sutherland–Hodgman), at most 4 corners.
        let mut poly = [DVec3::ZERO; 4];
        let mut on = [false; 4];
        let mut n = 0;
        for i in 0..3 {
            let j = if i == 2 { 0 } else { i + 1 };
            let (pi, pj) = (p[i], p[j]);
            if pi.z <= 0.0 {
                poly[n] = pi;
                on[n] = pi.z == 0.0;
                n += 1;
            }
            if (pi.z < 0.0 && pj.z > 0.0) || (pi.z > 0.0 && pj.z < 0.0) {
                // Interpolate from the wet end so both triangles sharing the edge compute
                // the same point bit for bit and the cut curve closes exactly.
                let (w, d) = if pi.z < 0.0 { (pi, pj) } else { (pj, pi) };
                let t = w.z / (w.z - d.z);
                poly[n] = DVec3::new(w.x + (d.x - w.x) * t, w.y + (d.y - w.y) * t, 0.0);
                on[n] = true;
                n += 1;
            }
        }
        acc.add::<SECOND>(poly[0], poly[1], poly[2]);
        if n == 4 {
            acc.add::<SECOND>(poly[0], poly[2], poly[3]);
        }
        green.add_polygon_edges(&poly, &on, n);
    }
    Immersed { moments: acc.moments().translated(o), waterplane: green.waterplane(DVec2::new(o.x, o.y)) }
}

/// Running sum of the moments of tetrahedra with their apex at the local origin: the closed
/// form of [`Moments::tetrahedron`] with its constant factors (1/6, 1/24, 1/120) applied once
/// at the end rather than per tetrahedron, which keeps divisions out of the hot loop.
#[derive(Default)]
struct TetSums {
    det: f64,
    first: DVec3,
    square: DVec3,
    product: DVec3,
}

impl TetSums {
    /// Adds the tetrahedron (0, a, b, c).
    #[inline(always)]
    fn add<const SECOND: bool>(&mut self, a: DVec3, b: DVec3, c: DVec3) {
        let det = a.dot(b.cross(c));
        let s = a + b + c;
        self.det += det;
        self.first += s * det;
        if !SECOND {
            return;
        }
        self.square += (a * a + b * b + c * c + s * s) * det;
        let rot = |v: DVec3| DVec3::new(v.y, v.z, v.x);
        self.product += (a * rot(a) + b * rot(b) + c * rot(c) + s * rot(s)) * det;
    }

    /// The ten moments, in the order of [`crate::mass::moments::idx`].
    fn moments(&self) -> Moments {
        let (f, q, p) = (self.first / 24.0, self.square / 120.0, self.product / 120.0);
        Moments([self.det / 6.0, f.x, f.y, f.z, q.x, q.y, q.z, p.x, p.y, p.z])
    }
}

/// Smallest and largest x, y of the positions.
fn xy_bounds(positions: &[DVec3]) -> (DVec2, DVec2) {
    let mut lo = DVec2::splat(f64::INFINITY);
    let mut hi = DVec2::splat(f64::NEG_INFINITY);
    for p in positions {
        let q = DVec2::new(p.x, p.y);
        lo = lo.min(q);
        hi = hi.max(q);
    }
    if lo.x > hi.x {
        (DVec2::ZERO, DVec2::ZERO)
    } else {
        (lo, hi)
    }
}

/// Running Green's-theorem sums over the cap boundary, in the apex's local frame:
/// for an edge `u → v`, with `c = u.x v.y − v.x u.y`,
/// `2A = Σc`, `6∫x = Σ(u.x+v.x)c`, `12∫x² = Σ(u.x²+u.x v.x+v.x²)c`,
/// `24∫xy = Σ(u.x(2u.y+v.y) + v.x(u.y+2v.y))c`, and likewise for y.
#[derive(Default)]
struct GreenSums {
    a2: f64,
    a2_abs: f64,
    x6: f64,
    y6: f64,
    xx12: f64,
    yy12: f64,
    xy24: f64,
}

impl GreenSums {
    /// Adds the cap edges bounding a clipped polygon: its edges with both ends on the plane,
    /// reversed, since the cap (outward normal +z) runs along the shared boundary in the
    /// opposite sense to the immersed surface.
    #[inline]
    fn add_polygon_edges(&mut self, poly: &[DVec3], on: &[bool], n: usize) {
        for k in 0..n {
            let l = if k + 1 == n { 0 } else { k + 1 };
            if on[k] && on[l] {
                self.add_edge(poly[l], poly[k]);
            }
        }
    }

    #[inline]
    fn add_edge(&mut self, u: DVec3, v: DVec3) {
        let c = u.x * v.y - v.x * u.y;
        self.a2 += c;
        self.a2_abs += c.abs();
        self.x6 += (u.x + v.x) * c;
        self.y6 += (u.y + v.y) * c;
        self.xx12 += (u.x * u.x + u.x * v.x + v.x * v.x) * c;
        self.yy12 += (u.y * u.y + u.y * v.y + v.y * v.y) * c;
        self.xy24 += (u.x * (2.0 * u.y + v.y) + v.x * (u.y + 2.0 * v.y)) * c;
    }

    /// The waterplane, moved from the local frame to the world by `origin` (mm).
    fn waterplane(&self, origin: DVec2) -> Waterplane {
        let area = 0.5 * self.a2;
        // Edges that cancel exactly in theory (a deck lying in the plane) may leave a
        // rounding residue: that is an empty waterplane, not a tiny one.
        if area <= 1e-13 * self.a2_abs {
            return Waterplane { area: 0.0, centroid: origin, second: DMat2::ZERO };
        }
        let c = DVec2::new(self.x6 / 6.0, self.y6 / 6.0) / area;
        let sxx = self.xx12 / 12.0 - area * c.x * c.x;
        let syy = self.yy12 / 12.0 - area * c.y * c.y;
        let sxy = self.xy24 / 24.0 - area * c.x * c.y;
        Waterplane { area, centroid: origin + c, second: DMat2::from_cols(DVec2::new(sxx, sxy), DVec2::new(sxy, syy)) }
    }
}

#[cfg(test)]
mod tests;
