//! A regular sampling grid and the two fields the tracker samples on it: exact
//! winding numbers of a closed mesh (ray casting along z, one column per grid
//! line) and the unsigned distance to a mesh in a narrow band around it. (Points that
//! sample fields; the bucket grid that files triangles by cell for proximity queries is
//! [`super::spatial::SpatialGrid`].)

use crate::error::{KeelError, Result};
use crate::mesh::distance::closest_point_triangle;
use crate::mesh::{Aabb, TriMesh};
use glam::DVec3;
use rayon::prelude::*;

/// Grids larger than this many points are refused (memory and time).
pub const MAX_GRID_POINTS: usize = 40_000_000;

/// A regular sampling grid of `n[0]·n[1]·n[2]` points `origin + h·(i, j, k)` (mm).
#[derive(Clone, Debug, PartialEq)]
pub struct Grid {
    /// Position of point (0, 0, 0) (mm).
    pub origin: DVec3,
    /// Spacing (mm).
    pub h: f64,
    /// Number of points along x, y, z (each ≥ 2).
    pub n: [usize; 3],
}

impl Grid {
    /// A grid of spacing `h` covering `bbox` with at least `pad` spacings of margin on
    /// every side. The origin is shifted by a fixed non-round fraction of `h` so that
    /// axis-aligned model faces rarely fall exactly on grid planes.
    pub fn covering(bbox: Aabb, h: f64, pad: usize) -> Result<Grid> {
        if !(h > 0.0 && h.is_finite()) {
            return Err(KeelError::InvalidArgument(format!("grid spacing must be positive, got {h} mm")));
        }
        if !(bbox.min.is_finite() && bbox.max.is_finite()) || bbox.min.cmpgt(bbox.max).any() {
            return Err(KeelError::InvalidArgument("grid over an empty or non-finite box".into()));
        }
        let shift = DVec3::new(0.3713, 0.2917, 0.4139) * h;
        let origin = bbox.min - h * pad as f64 - shift;
        let ext = bbox.max + DVec3::splat(h * pad as f64) - origin;
        let n = [(ext.x / h).ceil() as usize + 1, (ext.y / h).ceil() as usize + 1, (ext.z / h).ceil() as usize + 1];
        let total = n[0].saturating_mul(n[1]).saturating_mul(n[2]);
        if total > MAX_GRID_POINTS {
            return Err(KeelError::InvalidArgument(format!(
                "a sampling grid of spacing {h:.4} mm over a {:.1}×{:.1}×{:.1} mm box needs {total} points \
                 (limit {MAX_GRID_POINTS}); ask for a coarser one (fewer --void-vertices when carving, a larger \
                 --resolution for `keel bound`)",
                bbox.extent().x,
                bbox.extent().y,
                bbox.extent().z
            )));
        }
        Ok(Grid { origin, h, n })
    }

    /// Number of points.
    pub fn len(&self) -> usize {
        self.n[0] * self.n[1] * self.n[2]
    }

    pub fn is_empty(&self) -> bool {
        self.len() == 0
    }

    /// Linear index of point (i, j, k).
    #[inline]
    pub fn index(&self, i: usize, j: usize, k: usize) -> usize {
        i + self.n[0] * (j + self.n[1] * k)
    }

    /// The grid point nearest `p`: its linear index and its distance from `p` (mm); `None`
    /// when `p` rounds to a point off the grid.
    pub fn nearest(&self, p: DVec3) -> Option<(usize, f64)> {
        let f = (p - self.origin) / self.h;
        let r = super::geom::round3(f);
        if r.cmplt(DVec3::ZERO).any() || (0..3).any(|a| r[a] >= self.n[a] as f64) {
            return None;
        }
        Some((self.index(r.x as usize, r.y as usize, r.z as usize), (f - r).length() * self.h))
    }

    /// `values` (one per point) interpolated trilinearly at `p`; `None` outside the grid's
    /// cells.
    pub fn interpolate(&self, values: &[f64], p: DVec3) -> Option<f64> {
        let f = (p - self.origin) / self.h;
        let i = super::geom::floor3(f);
        if i.cmplt(DVec3::ZERO).any() || (0..3).any(|a| i[a] as usize + 1 >= self.n[a]) {
            return None;
        }
        let (i0, j0, k0) = (i.x as usize, i.y as usize, i.z as usize);
        let t = f - i;
        let mut v = 0.0;
        for (dk, wz) in [(0, 1.0 - t.z), (1, t.z)] {
            for (dj, wy) in [(0, 1.0 - t.y), (1, t.y)] {
                for (di, wx) in [(0, 1.0 - t.x), (1, t.x)] {
                    v += wx * wy * wz * values[self.index(i0 + di, j0 + dj, k0 + dk)];
                }
            }
        }
        Some(v)
    }

    /// Position of point (i, j, k) (mm).
    #[inline]
    pub fn point(&self, i: usize, j: usize, k: usize) -> DVec3 {
        self.origin + DVec3::new(i as f64, j as f64, k as f64) * self.h
    }

    /// Position of the point with linear index `idx`.
    #[inline]
    pub fn point_of(&self, idx: usize) -> DVec3 {
        let i = idx % self.n[0];
        let j = (idx / self.n[0]) % self.n[1];
        let k = idx / (self.n[0] * self.n[1]);
        self.point(i, j, k)
    }

    /// Index range `lo..=hi` of grid coordinates along `axis` whose positions lie in
    /// `[a, b]`, clamped to the grid; `None` if empty.
    #[inline]
    pub(crate) fn range(&self, axis: usize, a: f64, b: f64) -> Option<(usize, usize)> {
        let o = self.origin[axis];
        let lo = ((a - o) / self.h).ceil().max(0.0);
        let hi = ((b - o) / self.h).floor().min((self.n[axis] - 1) as f64);
        if lo > hi || !lo.is_finite() || !hi.is_finite() {
            None
        } else {
            Some((lo as usize, hi as usize))
        }
    }

    /// A sub-grid of this one (same spacing and alignment) covering `bbox` plus `pad`
    /// spacings, clamped to this grid, with the offset of its point (0,0,0) here.
    pub fn sub_grid(&self, bbox: Aabb, pad: usize) -> Option<(Grid, [usize; 3])> {
        let mut lo = [0usize; 3];
        let mut n = [0usize; 3];
        for a in 0..3 {
            let p = pad as f64 * self.h;
            let (l, h) = self.range(a, bbox.min[a] - p, bbox.max[a] + p)?;
            let l = l.saturating_sub(1);
            let h = (h + 1).min(self.n[a] - 1);
            if h <= l {
                return None;
            }
            lo[a] = l;
            n[a] = h - l + 1;
        }
        let origin = self.point(lo[0], lo[1], lo[2]);
        Some((Grid { origin, h: self.h, n }, lo))
    }
}

/// Sign of the edge function of the directed edge `u → v` at `p` in the xy plane,
/// under the symbolic perturbation p → p + (ε, ε²). The value is computed with the
/// edge's endpoints in a canonical order so that the two triangles sharing an edge
/// see exactly opposite values: this is what makes ray casting watertight.
#[inline]
fn edge_sign(u: DVec3, v: DVec3, px: f64, py: f64) -> i32 {
    let swap = (u.x, u.y) > (v.x, v.y);
    let (a, b) = if swap { (v, u) } else { (u, v) };
    let e = (b.x - a.x) * (py - a.y) - (b.y - a.y) * (px - a.x);
    let s = if e > 0.0 {
        1
    } else if e < 0.0 {
        -1
    } else {
        // E(p + (ε, ε²)) = e + dx·ε² − dy·ε for the canonical direction (dx, dy).
        let (dx, dy) = (b.x - a.x, b.y - a.y);
        if dy != 0.0 {
            if dy < 0.0 {
                1
            } else {
                -1
            }
        } else if dx > 0.0 {
            1
        } else if dx < 0.0 {
            -1
        } else {
            0
        }
    };
    if swap {
        -s
    } else {
        s
    }
}

/// Winding number of the closed oriented mesh at every grid point, counting the
/// surface sheets above the point along +z (an upward-facing sheet counts +1, a
/// downward-facing one −1). Exact for grid points not on the surface, for any
/// closed mesh, self-intersecting or not: the xy inside test is watertight (edge
/// functions evaluated with canonically ordered endpoints, ties broken by a
/// symbolic perturbation of the ray). For an outward-oriented closed mesh the
/// result is 1 inside and 0 outside; overlapping parts add up, inverted parts
/// count negatively.
pub fn winding_numbers(grid: &Grid, mesh: &TriMesh) -> Vec<i32> {
    let (nx, ny, nz) = (grid.n[0], grid.n[1], grid.n[2]);
    // Crossings (column, z, sign).
    let mut crossings: Vec<(u32, f64, i8)> = Vec::new();
    for tri in &mesh.triangles {
        let [a, b, c] = tri.map(|i| mesh.positions[i as usize]);
        let (xmin, xmax) = (a.x.min(b.x).min(c.x), a.x.max(b.x).max(c.x));
        let (ymin, ymax) = (a.y.min(b.y).min(c.y), a.y.max(b.y).max(c.y));
        let Some((i0, i1)) = grid.range(0, xmin, xmax) else { continue };
        let Some((j0, j1)) = grid.range(1, ymin, ymax) else { continue };
        for j in j0..=j1 {
            let py = grid.origin.y + j as f64 * grid.h;
            for i in i0..=i1 {
                let px = grid.origin.x + i as f64 * grid.h;
                let s0 = edge_sign(b, c, px, py);
                let s1 = edge_sign(c, a, px, py);
                let s2 = edge_sign(a, b, px, py);
                if s0 == 0 || s0 != s1 || s1 != s2 {
                    continue;
                }
                // Barycentric weights from the (unsigned-consistent) sub-areas.
                let w0 = ((c.x - b.x) * (py - b.y) - (c.y - b.y) * (px - b.x)).abs();
                let w1 = ((a.x - c.x) * (py - c.y) - (a.y - c.y) * (px - c.x)).abs();
                let w2 = ((b.x - a.x) * (py - a.y) - (b.y - a.y) * (px - a.x)).abs();
                let ws = w0 + w1 + w2;
                let z = if ws > 0.0 { (w0 * a.z + w1 * b.z + w2 * c.z) / ws } else { (a.z + b.z + c.z) / 3.0 };
                crossings.push(((i + nx * j) as u32, z, s0 as i8));
            }
        }
    }
    crossings.sort_unstable_by(|p, q| p.0.cmp(&q.0).then(p.1.total_cmp(&q.1)));
    let mut w = vec![0i32; grid.len()];
    let mut start = 0;
    while start < crossings.len() {
        let col = crossings[start].0 as usize;
        let mut end = start;
        while end < crossings.len() && crossings[end].0 as usize == col {
            end += 1;
        }
        let (i, j) = (col % nx, col / nx);
        // Sweep down from the top: winding = sum of signs of crossings above.
        let mut acc = 0i32;
        let mut c = end;
        for k in (0..nz).rev() {
            let z = grid.origin.z + k as f64 * grid.h;
            while c > start && crossings[c - 1].1 > z {
                c -= 1;
                acc += crossings[c].2 as i32;
            }
            w[grid.index(i, j, k)] = acc;
        }
        start = end;
    }
    let _ = ny;
    w
}

/// Unsigned distance (mm) from every grid point to the mesh, exact where it is below
/// `band` and `band` elsewhere. Cost: one point–triangle distance per grid point in
/// each triangle's box grown by `band`.
pub fn narrow_band_distance(grid: &Grid, mesh: &TriMesh, band: f64) -> Vec<f64> {
    banded_distance(grid, mesh, band, vec![band * band; grid.len()])
}

/// [`narrow_band_distance`] exact below each point's own band, given squared in `d2` (each
/// at most `band²`, `band` the widest): a point's value is the least of its band and its
/// distance. A narrower band spares the exact distances a point would not keep (the tests
/// below compare each triangle with the point's bound so far).
fn banded_distance(grid: &Grid, mesh: &TriMesh, band: f64, mut d2: Vec<f64>) -> Vec<f64> {
    use rayon::prelude::*;
    let layer = grid.n[0] * grid.n[1];
    // Slabs of layers along z, filled in parallel; each point's value is a minimum over the
    // triangles near it, the same whatever the slabs or their order.
    let slab = grid.n[2].div_ceil(16).max(1);
    d2.par_chunks_mut(slab * layer).enumerate().for_each(|(s, out)| {
        let (ks0, ks1) = (s * slab, (s * slab + out.len() / layer).saturating_sub(1));
        for tri in &mesh.triangles {
            let [a, b, c] = tri.map(|i| mesh.positions[i as usize]);
            let lo = a.min(b).min(c) - DVec3::splat(band);
            let hi = a.max(b).max(c) + DVec3::splat(band);
            let Some((k0, k1)) = grid.range(2, lo.z, hi.z) else { continue };
            let (k0, k1) = (k0.max(ks0), k1.min(ks1));
            if k0 > k1 {
                continue;
            }
            let Some((i0, i1)) = grid.range(0, lo.x, hi.x) else { continue };
            let Some((j0, j1)) = grid.range(1, lo.y, hi.y) else { continue };
            let n = (b - a).cross(c - a);
            let nl = n.length();
            let nu = if nl > 0.0 { n / nl } else { DVec3::ZERO };
            let (blo, bhi) = (a.min(b).min(c), a.max(b).max(c));
            // The closest point found may lie a few ulps outside the box: the gap is shrunk by
            // that much.
            let slack = DVec3::splat(8.0 * f64::EPSILON * blo.abs().max(bhi.abs()).max_element());
            for k in k0..=k1 {
                for j in j0..=j1 {
                    for i in i0..=i1 {
                        let p = grid.point(i, j, k);
                        let idx = grid.index(i, j, k) - ks0 * layer;
                        let cur = out[idx];
                        // Cheap rejections: by the distance to the plane, and to the triangle's
                        // box (with a margin over rounding, so that a point skipped is one the
                        // exact distance would not have lowered).
                        let dp = (p - a).dot(nu);
                        if dp * dp >= cur {
                            continue;
                        }
                        let gap = ((blo - p).max(p - bhi) - slack).max(DVec3::ZERO);
                        if gap.length_squared() > cur * (1.0 + 1e-9) {
                            continue;
                        }
                        let q = closest_point_triangle(p, a, b, c);
                        let dd = q.distance_squared(p);
                        if dd < cur {
                            out[idx] = dd;
                        }
                    }
                }
            }
        }
    });
    d2.into_par_iter().map(f64::sqrt).collect()
}

/// Signed distance (mm) to a closed mesh on the grid, clamped to `[-band, band]` (`band` in mm):
/// positive where the winding number is positive (inside), negative elsewhere.
pub fn clamped_signed_distance(grid: &Grid, mesh: &TriMesh, band: f64) -> Vec<f64> {
    clamped_signed_distance_outside(grid, mesh, band, band)
}

/// [`clamped_signed_distance`] clamped to `[-outside, band]` instead (`outside ≤ band`, mm):
/// exact within `band` inside and within `outside` outside. Inside, the values are the ones
/// [`clamped_signed_distance`] gives, to the bit.
pub fn clamped_signed_distance_outside(grid: &Grid, mesh: &TriMesh, band: f64, outside: f64) -> Vec<f64> {
    let w = winding_numbers(grid, mesh);
    let outside = outside.min(band);
    let bounds = w.iter().map(|&w| if w > 0 { band * band } else { outside * outside }).collect();
    let d = banded_distance(grid, mesh, band, bounds);
    w.iter().zip(d).map(|(&w, d)| if w > 0 { d } else { -d }).collect()
}

/// Extends inward a signed distance (positive inside) that is exact only below `band` (mm):
/// every sample at `band` or above, clamped there, gets the first-order upwind solution of
/// |∇f| = 1 from the exact samples below it (Godunov's update, Gauss-Seidel sweeps in the
/// eight axis orders; Zhao, "A fast sweeping method for eikonal equations", 2005), never
/// below `band`. Samples below `band` are kept. Its error grows with the depth: 0.22 mm
/// inside a box and 0.66 mm inside a sphere of radius 20, 40 grid steps of 0.5 mm across
/// (the tests). A start for a deeper offset, not a wall.
pub fn extend_inward(grid: &Grid, f: &mut [f64], band: f64) {
    let [nx, ny, nz] = grid.n;
    let h = grid.h;
    let free: Vec<bool> = f.iter().map(|&v| v >= band).collect();
    if !free.iter().any(|&b| b) {
        return;
    }
    for (v, &b) in f.iter_mut().zip(&free) {
        if b {
            *v = f64::INFINITY;
        }
    }
    let strides = [1, nx, nx * ny];
    // The smaller neighbour along an axis (infinite beyond the grid).
    let along = |f: &[f64], idx: usize, i: usize, n: usize, st: usize| {
        let lo = if i > 0 { f[idx - st] } else { f64::INFINITY };
        let hi = if i + 1 < n { f[idx + st] } else { f64::INFINITY };
        lo.min(hi)
    };
    let update = |f: &[f64], i: usize, j: usize, k: usize, idx: usize| -> f64 {
        let mut a =
            [along(f, idx, i, nx, strides[0]), along(f, idx, j, ny, strides[1]), along(f, idx, k, nz, strides[2])];
        a.sort_by(f64::total_cmp);
        let x = a[0] + h;
        if x <= a[1] {
            return x;
        }
        let x = 0.5 * (a[0] + a[1] + (2.0 * h * h - (a[0] - a[1]).powi(2)).sqrt());
        if x <= a[2] {
            return x;
        }
        let s = a[0] + a[1] + a[2];
        let q = a[0] * a[0] + a[1] * a[1] + a[2] * a[2] - h * h;
        (s + (s * s - 3.0 * q).max(0.0).sqrt()) / 3.0
    };
    // The t-th index of 0..n in the sweep's direction.
    let at = |t: usize, n: usize, up: bool| if up { t } else { n - 1 - t };
    // Sweeps until a round of eight changes nothing (two or three rounds on models).
    for _ in 0..8 {
        let mut changed = false;
        for dir in 0..8 {
            for tk in 0..nz {
                let k = at(tk, nz, dir & 4 == 0);
                for tj in 0..ny {
                    let j = at(tj, ny, dir & 2 == 0);
                    for ti in 0..nx {
                        let i = at(ti, nx, dir & 1 == 0);
                        let idx = i + nx * (j + ny * k);
                        if !free[idx] {
                            continue;
                        }
                        let x = update(f, i, j, k, idx).max(band);
                        if x < f[idx] {
                            // Changes below a millionth of a step do not count as progress.
                            changed |= f[idx] - x > 1e-6 * h;
                            f[idx] = x;
                        }
                    }
                }
            }
        }
        if !changed {
            break;
        }
    }
}

/// The largest value within `k` grid steps along each axis (a max filter over a
/// cube of (2k+1)³ points; three separable passes).
pub fn max_filter(grid: &Grid, values: &[f64], k: usize) -> Vec<f64> {
    let mut cur = values.to_vec();
    let mut next = vec![0.0; values.len()];
    let strides = [1, grid.n[0], grid.n[0] * grid.n[1]];
    for axis in 0..3 {
        let (n, st) = (grid.n[axis], strides[axis]);
        // Each output from the input alone: in parallel, the same values.
        let from = &cur;
        next.par_iter_mut().enumerate().for_each(|(idx, out)| {
            let i = (idx / st) % n;
            let lo = i.saturating_sub(k);
            let hi = (i + k).min(n - 1);
            let base = idx - i * st;
            let mut m = f64::NEG_INFINITY;
            for j in lo..=hi {
                m = m.max(from[base + j * st]);
            }
            *out = m;
        });
        std::mem::swap(&mut cur, &mut next);
    }
    cur
}

/// Removes the parts of `{f > 0}` thinner than about `2·tau` (mm) from a field that
/// behaves like a signed distance (1-Lipschitz, positive inside): where no sample
/// within two grid steps reaches `tau`, the region is a sheet or strand too thin to
/// sample, and the field is lowered below zero there. Elsewhere the field is only
/// capped `tau` below its local maximum, which leaves it unchanged near the surface
/// of thick regions (moving two grid steps inward raises it by more than `tau`), so
/// their surface is extracted exactly as before.
pub fn remove_thin(grid: &Grid, f: &mut [f64], tau: f64) {
    let g = max_filter(grid, f, 2);
    for (v, m) in f.iter_mut().zip(g) {
        *v = v.min(m - tau);
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::mesh::shapes;

    /// The swept extension of a band of exact distances against the exact distance everywhere
    /// (the narrow band as wide as the model, point-triangle distances to every face): inside a
    /// sphere of radius 20 (a concave front, where upwind sweeping errs most) and a box (whose
    /// interior distance is the nearest face's), sampled every 0.5 mm from a band of 3.5 mm.
    #[test]
    fn extended_distance_follows_the_exact_one() {
        for (name, mesh, tol) in [
            ("sphere", shapes::icosphere(20.0, 4), 0.8),
            ("box", shapes::subdivided_cuboid(DVec3::ZERO, DVec3::new(40.0, 30.0, 20.0), 4), 0.25),
        ] {
            let g = Grid::covering(mesh.bbox(), 0.5, 2).unwrap();
            let band = 3.5;
            let mut f = clamped_signed_distance(&g, &mesh, band);
            let exact = clamped_signed_distance(&g, &mesh, 1e3);
            extend_inward(&g, &mut f, band);
            let (mut worst, mut deep) = (0.0f64, 0usize);
            for (a, e) in f.iter().zip(&exact) {
                if *e >= band {
                    deep += 1;
                    assert!(*a >= band, "{name}: {a} below the band");
                    worst = worst.max((a - e).abs());
                } else if *e > -band {
                    assert_eq!(a, e, "{name}: a sample within the band changed");
                }
            }
            eprintln!("{name}: {deep} samples beyond the band, largest error {worst:.3} mm (h 0.5 mm)");
            assert!(deep > 1000 && worst < tol, "{name}: largest error {worst} mm");
        }
    }

    /// The nearest grid point of a point a little off one is that point, at that little
    /// distance; points rounding off the grid have none.
    #[test]
    fn nearest_point_and_its_distance() {
        let g = Grid::covering(Aabb { min: DVec3::ZERO, max: DVec3::new(10.0, 6.0, 4.0) }, 0.5, 1).unwrap();
        let off = DVec3::new(0.1, -0.2, 0.05);
        let (idx, d) = g.nearest(g.point(3, 4, 2) + off).unwrap();
        assert_eq!(idx, g.index(3, 4, 2));
        assert!((d - off.length()).abs() < 1e-12, "{d}");
        let last = g.point(g.n[0] - 1, 0, 0);
        assert!(g.nearest(last + DVec3::new(0.2, 0.0, 0.0)).is_some());
        assert!(g.nearest(last + DVec3::new(0.3, 0.0, 0.0)).is_none());
        assert!(g.nearest(g.origin - DVec3::new(0.0, 0.3, 0.0)).is_none());
    }

    /// Trilinear interpolation reproduces trilinear functions (2x − 3y + z/2 + 1 and x·y·z,
    /// their closed forms) to rounding anywhere in the grid's cells, and gives nothing outside.
    #[test]
    fn interpolation_is_exact_for_trilinear_functions() {
        let g = Grid::covering(Aabb { min: DVec3::ZERO, max: DVec3::new(10.0, 6.0, 4.0) }, 0.7, 1).unwrap();
        let lin = |p: DVec3| 2.0 * p.x - 3.0 * p.y + 0.5 * p.z + 1.0;
        let tri = |p: DVec3| p.x * p.y * p.z;
        let a: Vec<f64> = (0..g.len()).map(|i| lin(g.point_of(i))).collect();
        let b: Vec<f64> = (0..g.len()).map(|i| tri(g.point_of(i))).collect();
        for k in 0..200 {
            let t = k as f64 / 200.0;
            let p = DVec3::new(10.0 * t, 6.0 * (1.0 - t) * t * 4.0 % 6.0, 4.0 * (0.5 + 0.5 * (7.0 * t).sin()));
            assert!((g.interpolate(&a, p).unwrap() - lin(p)).abs() < 1e-9, "{p}");
            assert!((g.interpolate(&b, p).unwrap() - tri(p)).abs() < 1e-9, "{p}");
        }
        assert_eq!(g.interpolate(&a, g.origin - DVec3::splat(0.1)), None);
        assert_eq!(g.interpolate(&a, g.point(g.n[0] - 1, 0, 0) + DVec3::X * 0.01), None);
    }

    /// Winding numbers of a box (aligned with grid planes on purpose) and a sphere
    /// agree with the exact point-in-solid test at every grid point.
    #[test]
    fn winding_matches_exact_inside_tests() {
        // A box whose faces lie exactly on grid planes and grid lines through its edges.
        let b = shapes::subdivided_cuboid(DVec3::new(-2.0, -1.0, -1.5), DVec3::new(2.0, 1.0, 1.5), 3);
        let grid = Grid { origin: DVec3::splat(-3.0), h: 0.5, n: [13, 13, 13] };
        let w = winding_numbers(&grid, &b);
        for k in 0..13 {
            for j in 0..13 {
                for i in 0..13 {
                    let p = grid.point(i, j, k);
                    let strictly_in = p.x.abs() < 2.0 && p.y.abs() < 1.0 && p.z.abs() < 1.5;
                    let strictly_out = p.x.abs() > 2.0 || p.y.abs() > 1.0 || p.z.abs() > 1.5;
                    let wv = w[grid.index(i, j, k)];
                    assert!(wv == 0 || wv == 1, "winding {wv} at {p}");
                    if strictly_in {
                        assert_eq!(wv, 1, "at {p}");
                    }
                    if strictly_out {
                        assert_eq!(wv, 0, "at {p}");
                    }
                }
            }
        }
        // Sphere: compare with |p| < r away from the surface (the mesh is inscribed).
        let s = shapes::icosphere(5.0, 3);
        let grid = Grid::covering(s.bbox(), 0.37, 2).unwrap();
        let w = winding_numbers(&grid, &s);
        for idx in 0..grid.len() {
            let r = grid.point_of(idx).length();
            if r < 4.8 {
                assert_eq!(w[idx], 1);
            } else if r > 5.0 {
                assert_eq!(w[idx], 0);
            }
        }
        // Two overlapping spheres count 2 in the overlap; a reversed one counts −1.
        let mut two = shapes::icosphere(3.0, 2);
        let mut other = shapes::icosphere(3.0, 2);
        other.translate(DVec3::new(2.0, 0.1, 0.05));
        two.append(&other);
        let grid = Grid { origin: DVec3::new(0.97, 0.05, 0.03), h: 1.0, n: [2, 2, 2] };
        assert_eq!(winding_numbers(&grid, &two)[0], 2);
        let rev = shapes::icosphere(3.0, 2).reversed();
        assert_eq!(winding_numbers(&grid, &rev)[0], -1);
    }

    /// The max filter agrees with brute force; a thin slab is removed, a thick one kept.
    #[test]
    fn max_filter_and_thin_removal() {
        let grid = Grid { origin: DVec3::ZERO, h: 1.0, n: [7, 5, 6] };
        let vals: Vec<f64> = (0..grid.len()).map(|i| ((i * 7919) % 101) as f64).collect();
        let m = max_filter(&grid, &vals, 1);
        for k in 0..6usize {
            for j in 0..5usize {
                for i in 0..7usize {
                    let mut b = f64::NEG_INFINITY;
                    for kk in k.saturating_sub(1)..=(k + 1).min(5) {
                        for jj in j.saturating_sub(1)..=(j + 1).min(4) {
                            for ii in i.saturating_sub(1)..=(i + 1).min(6) {
                                b = b.max(vals[grid.index(ii, jj, kk)]);
                            }
                        }
                    }
                    assert_eq!(m[grid.index(i, j, k)], b);
                }
            }
        }
        // Slabs |z − c| < t/2 as signed distances: t = 0.8 h goes, t = 4 h stays.
        let grid = Grid { origin: DVec3::new(0.0, 0.0, -5.0), h: 0.5, n: [9, 9, 41] };
        for (t, kept) in [(0.4, false), (2.0, true)] {
            let mut f: Vec<f64> = (0..grid.len()).map(|i| t / 2.0 - grid.point_of(i).z.abs()).collect();
            let before = f.clone();
            remove_thin(&grid, &mut f, 0.3);
            let any = f.iter().any(|&v| v > 0.0);
            assert_eq!(any, kept, "t = {t}");
            if kept {
                // Near the surface the field, hence the extracted surface, is unchanged.
                let changed = f.iter().zip(&before).filter(|(a, b)| b.abs() < 0.5 && a != b).count();
                assert_eq!(changed, 0, "t = {t}");
            }
        }
    }

    /// The narrow band against the brute-force distance (every point against every triangle,
    /// no box and no plane test): a cube (normals along the axes), a bumpy sphere (every
    /// direction) and a cube with a degenerate triangle (no plane), on grids not aligned
    /// with them. Within the band every value agrees to rounding; beyond it, each is `band`.
    #[test]
    fn narrow_band_matches_brute_force() {
        let mut bumpy = shapes::icosphere(4.0, 3);
        for p in &mut bumpy.positions {
            *p *= 1.0 + 0.08 * (3.0 * p.x).sin() * (2.0 * p.y).cos();
        }
        let mut degenerate = shapes::cuboid(DVec3::ZERO, DVec3::splat(3.0));
        let (a, b) = (degenerate.triangles[0][0], degenerate.triangles[0][1]);
        degenerate.triangles.push([a, b, a]);
        let cube = shapes::cuboid(DVec3::new(-2.0, -1.0, 0.5), DVec3::new(3.0, 2.0, 4.0));
        for (mesh, h, band) in [(cube, 0.37, 1.1), (bumpy, 0.29, 0.9), (degenerate, 0.41, 1.3)] {
            let grid = Grid::covering(mesh.bbox(), h, 4).unwrap();
            let d = narrow_band_distance(&grid, &mesh, band);
            let mut inside = 0;
            for (idx, &got) in d.iter().enumerate() {
                let p = grid.point_of(idx);
                let brute = mesh
                    .triangles
                    .iter()
                    .map(|t| {
                        let [a, b, c] = t.map(|i| mesh.positions[i as usize]);
                        closest_point_triangle(p, a, b, c).distance(p)
                    })
                    .fold(f64::INFINITY, f64::min);
                if brute < band {
                    inside += 1;
                    assert!((got - brute).abs() < 1e-12, "point {idx}: {got} against {brute}");
                } else {
                    assert_eq!(got, band, "point {idx}: {got}, brute force {brute}");
                }
            }
            assert!(inside > 100, "only {inside} points in the band");
        }
    }

    /// Clamped to [−outside, band], the signed distance keeps every value inside and every value
    /// outside nearer than `outside` to the bit, and clamps the others at −outside.
    #[test]
    fn a_narrower_band_outside_clamps_only_there() {
        let s = shapes::icosphere(5.0, 3);
        let grid = Grid::covering(s.bbox(), 0.5, 4).unwrap();
        let (band, outside) = (2.0, 0.7);
        let full = clamped_signed_distance(&grid, &s, band);
        let one = clamped_signed_distance_outside(&grid, &s, band, outside);
        let (mut kept, mut clamped) = (0, 0);
        for (a, b) in one.iter().zip(&full) {
            if *b > -outside {
                assert_eq!(a.to_bits(), b.to_bits(), "{a} for {b}");
                kept += 1;
            } else {
                assert_eq!(*a, -(outside * outside).sqrt(), "{a} for {b}");
                clamped += 1;
            }
        }
        assert!(kept > 1000 && clamped > 1000, "{kept} kept, {clamped} clamped");
    }

    /// The narrow-band distance equals |r − R| for a finely tessellated sphere up to
    /// the tessellation error, and is clamped outside the band.
    #[test]
    fn narrow_band_distance_sphere() {
        let s = shapes::icosphere(5.0, 4);
        let grid = Grid::covering(s.bbox(), 0.5, 3).unwrap();
        let band = 1.2;
        let d = narrow_band_distance(&grid, &s, band);
        // Sagitta of the level-4 icosphere bounds the tessellation error.
        let tol = 0.02;
        for idx in 0..grid.len() {
            let exact = (grid.point_of(idx).length() - 5.0).abs();
            if exact < band - tol {
                assert!((d[idx] - exact).abs() < tol, "{} vs {exact}", d[idx]);
            } else if exact > band + tol {
                assert_eq!(d[idx], band);
            }
        }
    }
}
