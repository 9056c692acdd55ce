//! Isosurface extraction by marching tetrahedra on a regular grid.
//!
//! Each grid cube is split into the six tetrahedra of the Kuhn (Freudenthal)
//! triangulation: all share the cube's main diagonal, and every cube face is cut
//! by its diagonal from its lowest to its highest corner, so neighbouring cubes
//! agree and the tetrahedra form a conforming mesh of the whole grid. The zero set
//! of the piecewise-linear interpolant over such a mesh, with no sample exactly at
//! zero, is a closed 2-manifold (inside the grid); its vertices live on tetrahedron
//! edges and are welded by edge, so the output is a closed, 2-manifold,
//! consistently oriented triangle mesh whenever the field is negative on the grid's
//! boundary (the extractor forces that).
//!
//! **Convention.** The region `{f > 0}` is *inside*; triangle normals point from
//! `f > 0` towards `f < 0`, so the mesh has positive signed volume around the
//! positive region. The tracker samples `f > 0` inside the void, which gives void
//! normals pointing out of the void, into the material (DESIGN.md §1).

use super::grid::Grid;
use super::hash::{fast_map, FastMap};
use crate::mesh::{Aabb, TriMesh};
use glam::DVec3;

/// Samples within this fraction of the grid spacing of zero are pushed to
/// ±`ZERO_SNAP·h` (zero goes negative), so no surface vertex sits on or extremely
/// close to a grid point: this keeps every output triangle non-degenerate.
const ZERO_SNAP: f64 = 1e-3;

/// Corner offsets of the six Kuhn tetrahedra (bit 0: +x, bit 1: +y, bit 2: +z), each
/// listed with positive orientation (det(v1−v0, v2−v0, v3−v0) > 0).
const TETS: [[u8; 4]; 6] = {
    // Path 0 → e_a → e_a+e_b → 7 for each permutation (a, b, c) of the axes; odd
    // permutations get their last two corners swapped to make them positive.
    const fn bit(a: u8) -> u8 {
        1 << a
    }
    const fn path(a: u8, b: u8, odd: bool) -> [u8; 4] {
        let v1 = bit(a);
        let v2 = bit(a) | bit(b);
        if odd {
            [0, v1, 7, v2]
        } else {
            [0, v1, v2, 7]
        }
    }
    [
        path(0, 1, false), // (x, y, z) even
        path(1, 2, false), // (y, z, x) even
        path(2, 0, false), // (z, x, y) even
        path(0, 2, true),  // (x, z, y) odd
        path(2, 1, true),  // (z, y, x) odd
        path(1, 0, true),  // (y, x, z) odd
    ]
};

/// Even permutations (i, j, k, l) of the tetrahedron's corners starting with i.
const EVEN_FROM: [[usize; 4]; 4] = [[0, 1, 2, 3], [1, 0, 3, 2], [2, 3, 0, 1], [3, 2, 1, 0]];

/// Even permutation (i, j, k, l) with {i, j} the given pair.
fn even_pair(i: usize, j: usize) -> [usize; 4] {
    match (i, j) {
        (0, 1) => [0, 1, 2, 3],
        (0, 2) => [0, 2, 3, 1],
        (0, 3) => [0, 3, 1, 2],
        (1, 2) => [1, 2, 0, 3],
        (1, 3) => [1, 3, 2, 0],
        (2, 3) => [2, 3, 0, 1],
        _ => unreachable!("pairs are ordered i < j"),
    }
}

/// Extracts the zero set of `values` (one per grid point, in [`Grid::index`] order)
/// as a closed, consistently oriented, 2-manifold mesh with normals pointing from
/// `f > 0` to `f < 0`. Samples on the grid's boundary are treated as negative, so
/// the result is closed even where the positive region touches the boundary.
/// Non-finite samples are treated as negative. Returns an empty mesh when the field
/// is negative everywhere (or positive nowhere inside the boundary).
/// Errors: `InvalidArgument` unless there is one sample per grid point.
pub fn marching_tetrahedra(grid: &Grid, values: &[f64]) -> crate::Result<TriMesh> {
    if values.len() != grid.len() || grid.n.iter().any(|&n| n < 2) {
        return Err(crate::KeelError::InvalidArgument(format!(
            "{} samples for a grid of {:?} points (need one per point, at least 2 along each axis)",
            values.len(),
            grid.n
        )));
    }
    let [nx, ny, nz] = grid.n;
    let snap = ZERO_SNAP * grid.h;
    let f: Vec<f64> = (0..grid.len())
        .map(|idx| {
            let i = idx % nx;
            let j = (idx / nx) % ny;
            let k = idx / (nx * ny);
            let on_boundary = i == 0 || j == 0 || k == 0 || i == nx - 1 || j == ny - 1 || k == nz - 1;
            let v = values[idx];
            if on_boundary || !v.is_finite() {
                -snap.max(v.abs().min(grid.h))
            } else if v.abs() < snap {
                if v > 0.0 {
                    snap
                } else {
                    -snap
                }
            } else {
                v
            }
        })
        .collect();

    let mut mesh = TriMesh::default();
    let mut edge_vertex: FastMap<u64, u32> = fast_map(1024);
    let corner_offset =
        |c: u8| -> usize { (c & 1) as usize + nx * (((c >> 1) & 1) as usize + ny * ((c >> 2) & 1) as usize) };
    let offsets: [usize; 8] = std::array::from_fn(|c| corner_offset(c as u8));

    let mut vertex_on = |a: usize, b: usize, mesh: &mut TriMesh| -> u32 {
        let (lo, hi) = if a < b { (a, b) } else { (b, a) };
        let key = ((lo as u64) << 32) | hi as u64;
        *edge_vertex.entry(key).or_insert_with(|| {
            let (fl, fh) = (f[lo], f[hi]);
            let t = fl / (fl - fh);
            let (pl, ph) = (grid.point_of(lo), grid.point_of(hi));
            mesh.positions.push(pl + (ph - pl) * t);
            (mesh.positions.len() - 1) as u32
        })
    };

    for k in 0..nz - 1 {
        for j in 0..ny - 1 {
            for i in 0..nx - 1 {
                let base = grid.index(i, j, k);
                let cube: [usize; 8] = std::array::from_fn(|c| base + offsets[c]);
                let pos = cube.iter().filter(|&&g| f[g] > 0.0).count();
                if pos == 0 || pos == 8 {
                    continue;
                }
                for tet in &TETS {
                    let g: [usize; 4] = tet.map(|c| cube[c as usize]);
                    let inside: [bool; 4] = g.map(|v| f[v] > 0.0);
                    let n_in = inside.iter().filter(|&&b| b).count();
                    match n_in {
                        1 | 3 => {
                            let lone = (0..4).find(|&q| inside[q] == (n_in == 1)).unwrap_or(0);
                            let [a, b, c, d] = EVEN_FROM[lone];
                            let e_ab = vertex_on(g[a], g[b], &mut mesh);
                            let e_ac = vertex_on(g[a], g[c], &mut mesh);
                            let e_ad = vertex_on(g[a], g[d], &mut mesh);
                            if n_in == 1 {
                                mesh.triangles.push([e_ab, e_ac, e_ad]);
                            } else {
                                mesh.triangles.push([e_ab, e_ad, e_ac]);
                            }
                        }
                        2 => {
                            let mut pair = [0usize; 2];
                            for (m, (q, _)) in inside.iter().enumerate().filter(|(_, &i)| i).enumerate() {
                                pair[m] = q;
                            }
                            let [a, b, c, d] = even_pair(pair[0], pair[1]);
                            // Quad (ac, ad, bd, bc), normal towards {c, d}.
                            let q0 = vertex_on(g[a], g[c], &mut mesh);
                            let q1 = vertex_on(g[a], g[d], &mut mesh);
                            let q2 = vertex_on(g[b], g[d], &mut mesh);
                            let q3 = vertex_on(g[b], g[c], &mut mesh);
                            let p = |v: u32| mesh.positions[v as usize];
                            if p(q0).distance_squared(p(q2)) <= p(q1).distance_squared(p(q3)) {
                                mesh.triangles.push([q0, q1, q2]);
                                mesh.triangles.push([q0, q2, q3]);
                            } else {
                                mesh.triangles.push([q0, q1, q3]);
                                mesh.triangles.push([q1, q2, q3]);
                            }
                        }
                        _ => {}
                    }
                }
            }
        }
    }
    Ok(mesh)
}

/// Samples `field` on a grid of spacing `h` (mm) covering `bbox` (plus two spacings) and
/// extracts `{field > 0}` with [`marching_tetrahedra`].
pub fn isosurface(bbox: Aabb, h: f64, field: impl Fn(DVec3) -> f64) -> crate::Result<TriMesh> {
    let grid = Grid::covering(bbox, h, 2)?;
    let values: Vec<f64> = (0..grid.len()).map(|idx| field(grid.point_of(idx))).collect();
    marching_tetrahedra(&grid, &values)
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::mesh::topology::closed_components;

    fn ball(c: DVec3, r: f64) -> impl Fn(DVec3) -> f64 {
        move |p: DVec3| r - (p - c).length()
    }

    fn aabb(lo: f64, hi: f64) -> Aabb {
        Aabb { min: DVec3::splat(lo), max: DVec3::splat(hi) }
    }

    /// The Kuhn tetrahedra tile the unit cube with positive orientation.
    #[test]
    fn kuhn_tetrahedra_tile_the_cube() {
        let p = |c: u8| DVec3::new((c & 1) as f64, ((c >> 1) & 1) as f64, ((c >> 2) & 1) as f64);
        let mut total = 0.0;
        for t in &TETS {
            let [a, b, c, d] = t.map(p);
            let v = (b - a).dot((c - a).cross(d - a)) / 6.0;
            assert!((v - 1.0 / 6.0).abs() < 1e-15, "tet {t:?} has volume {v}");
            total += v;
        }
        assert!((total - 1.0).abs() < 1e-15);
    }

    /// Sphere SDF: closed, manifold, oriented outward (positive volume), Euler
    /// characteristic 2, and the volume converges to 4/3 π r³ as h → 0 (second order).
    #[test]
    fn sphere_is_closed_manifold_and_converges() {
        let r: f64 = 10.0;
        let exact = 4.0 / 3.0 * std::f64::consts::PI * r.powi(3);
        let mut errs = Vec::new();
        for h in [2.0, 1.0, 0.5] {
            let m = isosurface(aabb(-r, r), h, ball(DVec3::new(0.1, -0.2, 0.3), r)).unwrap();
            let t = closed_components(&m).expect("valid closed mesh");
            assert_eq!(t.len(), 1);
            assert_eq!(t[0].euler, 2);
            assert!(crate::mesh::intersect::self_intersections(&m).is_empty());
            let v = m.signed_volume();
            assert!(v > 0.0);
            errs.push(((v - exact) / exact).abs());
        }
        assert!(errs[2] < 0.005, "relative volume error at h=0.5: {}", errs[2]);
        assert!(errs[0] / errs[2] > 8.0, "not second order: {errs:?}");
    }

    /// A torus field gives one genus-1 component (Euler characteristic 0).
    #[test]
    fn torus_has_genus_one() {
        let (big, small) = (8.0, 3.0);
        let f = move |p: DVec3| {
            let q = (p.x * p.x + p.y * p.y).sqrt() - big;
            small - (q * q + p.z * p.z).sqrt()
        };
        let m =
            isosurface(Aabb { min: DVec3::new(-11.0, -11.0, -3.0), max: DVec3::new(11.0, 11.0, 3.0) }, 0.6, f).unwrap();
        let t = closed_components(&m).expect("valid closed mesh");
        assert_eq!(t.len(), 1);
        assert_eq!(t[0].euler, 0);
        let exact = 2.0 * std::f64::consts::PI.powi(2) * big * small * small;
        assert!((m.signed_volume() - exact).abs() / exact < 0.01);
    }

    /// Two separated blobs give two components, each a sphere; a field exactly zero on
    /// grid points (a box aligned with the grid) still gives a clean manifold.
    #[test]
    fn two_blobs_and_exact_zeros() {
        let a = ball(DVec3::new(-6.0, 0.0, 0.0), 4.0);
        let b = ball(DVec3::new(6.0, 0.0, 0.0), 4.0);
        let m = isosurface(Aabb { min: DVec3::new(-10.0, -4.0, -4.0), max: DVec3::new(10.0, 4.0, 4.0) }, 0.7, |p| {
            a(p).max(b(p))
        })
        .unwrap();
        let t = closed_components(&m).expect("valid closed mesh");
        assert_eq!(t.len(), 2);
        assert!(t.iter().all(|c| c.euler == 2 && c.volume > 0.0));

        // Field zero on whole grid planes: max-norm box of half-size 2 on a unit grid.
        let grid = Grid { origin: DVec3::splat(-4.0), h: 1.0, n: [9, 9, 9] };
        let vals: Vec<f64> = (0..grid.len()).map(|i| 2.0 - grid.point_of(i).abs().max_element()).collect();
        let m = marching_tetrahedra(&grid, &vals).unwrap();
        let t = closed_components(&m).expect("valid closed mesh");
        assert_eq!(t.len(), 1);
        assert_eq!(t[0].euler, 2);
        // Zero counts as outside, pushed by 1e-3 h: the box of half-size 2 − 1e-3 is
        // recovered, but the edges are chamfered by the grid, so the volume is lower.
        assert!(m.signed_volume() > 0.0 && m.signed_volume() <= 64.0);
    }

    /// A positive region touching the grid boundary is closed off there.
    #[test]
    fn positive_boundary_is_closed() {
        let grid = Grid { origin: DVec3::ZERO, h: 1.0, n: [5, 5, 5] };
        let m = marching_tetrahedra(&grid, &vec![1.0; grid.len()]).unwrap();
        assert!(marching_tetrahedra(&grid, &[1.0; 3]).is_err());
        let t = closed_components(&m).expect("valid closed mesh");
        assert_eq!(t.len(), 1);
        assert!(m.signed_volume() > 0.0);
    }
}
