//! Isosurface extraction on a regular grid: marching cubes ([`marching_cubes`], what the
//! tracker uses through [`extract`]) and marching tetrahedra ([`marching_tetrahedra`], its
//! fallback).
//!
//! Marching tetrahedra: each grid cube is split into the six tetrahedra of the Kuhn (Freudenthal)
//! triangulation: all share the cube's main diagonal, and every cube face is cut
//! by its diagonal from its lowest to its highest corner, so neighbouring cubes
//! agree and the tetrahedra form a conforming mesh of the whole grid. The zero set
//! of the piecewise-linear interpolant over such a mesh, with no sample exactly at
//! zero, is a closed 2-manifold (inside the grid); its vertices live on tetrahedron
//! edges and are welded by edge, so the output is a closed, 2-manifold,
//! consistently oriented triangle mesh whenever the field is negative on the grid's
//! boundary (the extractor forces that). Its vertices lie on the cube edges and on
//! the face and main diagonals: a raw extraction has about 15 times as many vertices as the
//! void re-meshed at L = 2h, and the remesher's first round spends most of a topology
//! change collapsing them. Marching cubes puts vertices on the cube edges (the same ones)
//! and, for the rare loop that needs a star, at its centroid: about a third as many, and
//! the first round costs a third as much. Its surface is checked for self-intersections,
//! which the tetrahedra's cannot have.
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

/// The samples as the extractors use them: on the grid's boundary and where not finite
/// negative, and pushed off zero by `ZERO_SNAP·h`.
/// Errors: `InvalidArgument` unless there is one sample per grid point.
fn checked_samples(grid: &Grid, values: &[f64]) -> crate::Result<Vec<f64>> {
    if values.len() != grid.len() || grid.n.iter().any(|&n| n < 2) {
        return Err(crate::KeelError::InvalidArgument(format!(
            "{} samples for a grid of {:?} points (need one per point, at least 2 along each axis)",
            values.len(),
            grid.n
        )));
    }
    let [nx, ny, nz] = grid.n;
    let snap = ZERO_SNAP * grid.h;
    use rayon::prelude::*;
    Ok((0..grid.len())
        .into_par_iter()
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
        .collect())
}

/// The grid's cubes in `layers` (the k of their lowest corners) in index order, each as the
/// indices of its eight corners (bit 0: +x, bit 1: +y, bit 2: +z).
fn cubes(grid: &Grid, layers: std::ops::Range<usize>) -> impl Iterator<Item = [usize; 8]> + '_ {
    let [nx, ny, _] = grid.n;
    let offsets: [usize; 8] = std::array::from_fn(|c| (c & 1) + nx * (((c >> 1) & 1) + ny * ((c >> 2) & 1)));
    layers.flat_map(move |k| {
        (0..ny - 1).flat_map(move |j| {
            (0..nx - 1).map(move |i| {
                let base = grid.index(i, j, k);
                std::array::from_fn(|c| base + offsets[c])
            })
        })
    })
}

/// The surface's vertices, one per grid edge it crosses (welded by the edge's two points).
struct EdgeVertices(FastMap<u64, u32>);

impl EdgeVertices {
    fn new() -> Self {
        EdgeVertices(fast_map(1024))
    }

    /// The vertex where the zero set of `f` crosses the edge between grid points `a` and `b`
    /// (linear interpolation), added to `mesh` the first time.
    /// The key of the edge between grid points `a` and `b`: (lower, higher) index.
    fn key(a: usize, b: usize) -> u64 {
        let (lo, hi) = if a < b { (a, b) } else { (b, a) };
        ((lo as u64) << 32) | hi as u64
    }

    fn get(&mut self, grid: &Grid, f: &[f64], a: usize, b: usize, mesh: &mut TriMesh) -> u32 {
        let (lo, hi) = if a < b { (a, b) } else { (b, a) };
        let key = Self::key(a, b);
        *self.0.entry(key).or_insert_with(|| {
            let (fl, fh) = (f[lo], f[hi]);
            let t = fl / (fl - fh);
            let (pl, ph) = (grid.point_of(lo), grid.point_of(hi));
            mesh.positions.push(pl + (ph - pl) * t);
            (mesh.positions.len() - 1) as u32
        })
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
    let f = checked_samples(grid, values)?;
    let mut mesh = TriMesh::default();
    let mut edges = EdgeVertices::new();
    let mut vertex_on = |a: usize, b: usize, mesh: &mut TriMesh| edges.get(grid, &f, a, b, mesh);

    for cube in cubes(grid, 0..grid.n[2] - 1) {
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
    Ok(mesh)
}

/// The six faces of a grid cube (corner bits as in `TETS`), each counter-clockwise seen
/// from outside the cube.
const FACES: [[u8; 4]; 6] = [[0, 4, 6, 2], [1, 3, 7, 5], [0, 1, 5, 4], [2, 6, 7, 3], [0, 2, 3, 1], [4, 5, 7, 6]];

/// Extracts the zero set of `values` like [`marching_tetrahedra`] (same conventions, same
/// vertices on the cube edges), with about a third of its vertices: cubes instead of
/// tetrahedra (Lorensen & Cline 1987), so only the cube edges carry vertices. Within each
/// cube the surface is the set of loops the cube's faces cut: a face with two crossings
/// has one segment between them; a face with four (the ambiguous case) separates its two
/// positive corners unless the mean of its four samples is positive, a rule that the cube
/// on the other side of the face applies to the same samples, so neighbouring cubes agree
/// and the loops close up into a 2-manifold. Each loop is triangulated as a fan from the
/// vertex whose fan has the best worst triangle, with no diagonal along a cube face (the
/// neighbouring cube's surface could share it), or, where every fan has one, as a star
/// around a vertex added at the loop's centroid.
///
/// The cubes run in slabs of layers on rayon, joined as one pass over them in index order
/// numbers the vertices ([`join_slabs`]): the result does not depend on the thread count.
///
/// Unlike the tetrahedra's, a fan is not guaranteed free of self-intersections, so
/// [`extract`] checks the result and falls back to [`marching_tetrahedra`].
/// Errors: as [`marching_tetrahedra`].
pub fn marching_cubes(grid: &Grid, values: &[f64]) -> crate::Result<TriMesh> {
    let f = checked_samples(grid, values)?;
    // Layers of cubes in slabs, in parallel, then joined in order (see [`join_slabs`]).
    let layers = grid.n[2] - 1;
    let slabs = (layers / SLAB_LAYERS).clamp(1, MAX_SLABS);
    use rayon::prelude::*;
    let parts: Vec<Slab> = (0..slabs)
        .into_par_iter()
        .map(|s| cubes_in_layers(grid, &f, s * layers / slabs..(s + 1) * layers / slabs))
        .collect::<crate::Result<_>>()?;
    Ok(join_slabs(grid, parts))
}

/// Layers of cubes per slab of [`marching_cubes`] at least, and slabs at most.
const SLAB_LAYERS: usize = 8;
const MAX_SLABS: usize = 16;

/// The surface in some layers of cubes: its vertices numbered in the order the layers'
/// cubes first ask for them, each with the grid edge it lies on (`None`: a star's centre).
struct Slab {
    mesh: TriMesh,
    edge: Vec<Option<u64>>,
    /// The layers (k of the cubes' lowest corners).
    layers: std::ops::Range<usize>,
}

/// The slabs as one mesh, exactly as one pass over all the cubes in index order numbers it:
/// a vertex is new at its first request, and only a vertex on the grid plane between two
/// slabs can have been asked for by the slab before.
fn join_slabs(grid: &Grid, parts: Vec<Slab>) -> TriMesh {
    let plane = grid.n[0] * grid.n[1];
    let in_plane = |key: u64, k: usize| (key >> 32) as usize / plane == k && (key & 0xffff_ffff) as usize / plane == k;
    let mut out = TriMesh::default();
    // The vertices on the plane the last slab ended at, by edge.
    let mut shared: FastMap<u64, u32> = fast_map(0);
    let mut id = Vec::new();
    for part in parts {
        let (k0, k1) = (part.layers.start, part.layers.end);
        let mut next: FastMap<u64, u32> = fast_map(0);
        id.clear();
        for (p, key) in part.mesh.positions.iter().zip(&part.edge) {
            let known = key.filter(|&e| in_plane(e, k0)).and_then(|e| shared.get(&e).copied());
            let v = known.unwrap_or_else(|| {
                out.positions.push(*p);
                (out.positions.len() - 1) as u32
            });
            if let Some(e) = key.filter(|&e| in_plane(e, k1)) {
                next.insert(e, v);
            }
            id.push(v);
        }
        out.triangles.extend(part.mesh.triangles.iter().map(|t| t.map(|v| id[v as usize])));
        shared = next;
    }
    out
}

/// [`marching_cubes`] over the cubes of `layers` (their lowest corners' k), on the checked
/// samples `f`.
fn cubes_in_layers(grid: &Grid, f: &[f64], layers: std::ops::Range<usize>) -> crate::Result<Slab> {
    let mut mesh = TriMesh::default();
    let mut edges = EdgeVertices::new();
    let mut edge: Vec<Option<u64>> = Vec::new();
    // The faces of the cube that contain each corner (bit mask over FACES).
    let corner_faces: [u8; 8] =
        std::array::from_fn(|c| (0..6).filter(|&q| FACES[q].contains(&(c as u8))).fold(0u8, |m, q| m | (1 << q)));
    let mut vertex_on = |a: usize, b: usize, mesh: &mut TriMesh, edge: &mut Vec<Option<u64>>| {
        let v = edges.get(grid, f, a, b, mesh);
        if v as usize == edge.len() {
            edge.push(Some(EdgeVertices::key(a, b)));
        }
        v
    };
    // Segments (from, to) as vertex ids with the faces of the cube their vertex lies on.
    let mut segs: Vec<((u32, u8), (u32, u8))> = Vec::with_capacity(12);
    let mut lp: Vec<(u32, u8)> = Vec::with_capacity(12);
    for cube in cubes(grid, layers.clone()) {
        let inside: [bool; 8] = cube.map(|g| f[g] > 0.0);
        let n_in = inside.iter().filter(|&&b| b).count();
        if n_in == 0 || n_in == 8 {
            continue;
        }
        segs.clear();
        for face in &FACES {
            let ins = face.map(|c| inside[c as usize]);
            let crossings = (0..4).filter(|&e| ins[e] != ins[(e + 1) % 4]).count();
            if crossings == 0 {
                continue;
            }
            let mut on_edge = |e: usize, mesh: &mut TriMesh, edge: &mut Vec<Option<u64>>| {
                let (a, b) = (face[e] as usize, face[(e + 1) % 4] as usize);
                (vertex_on(cube[a], cube[b], mesh, edge), corner_faces[a] & corner_faces[b])
            };
            // Edge e runs from corner e to corner e + 1; entering edges go from − to +.
            let connected = crossings == 4 && face.iter().map(|&c| f[cube[c as usize]]).sum::<f64>() > 0.0;
            for e in (0..4).filter(|&e| !ins[e] && ins[(e + 1) % 4]) {
                // Around the positive run that follows (or, positives connected across
                // an ambiguous face, the negative corner that precedes).
                let out = if connected {
                    (e + 3) % 4
                } else {
                    (1..4).map(|d| (e + d) % 4).find(|&x| ins[x] && !ins[(x + 1) % 4]).unwrap_or(e)
                };
                segs.push((on_edge(e, &mut mesh, &mut edge), on_edge(out, &mut mesh, &mut edge)));
            }
        }
        // Chain the segments into loops and triangulate each.
        while let Some(first) = segs.pop() {
            lp.clear();
            lp.push(first.0);
            let mut cur = first.1;
            while cur.0 != first.0 .0 {
                lp.push(cur);
                let Some(q) = segs.iter().position(|s| s.0 .0 == cur.0) else {
                    return Err(crate::KeelError::Topology(
                        "marching cubes: a cube's face segments do not close into loops".into(),
                    ));
                };
                cur = segs.swap_remove(q).1;
            }
            fan(&lp, &mut mesh);
            // A star's centre, if the fan added one.
            edge.resize(mesh.positions.len(), None);
        }
    }
    Ok(Slab { mesh, edge, layers })
}

/// Appends the best fan of the loop `lp` (vertex ids with the cube faces they lie on):
/// the apex whose worst triangle (quality times its alignment with the loop's vector area)
/// is best, among apexes whose diagonals do not join two vertices on the same cube face;
/// a star around the loop's centroid when there is none.
fn fan(lp: &[(u32, u8)], mesh: &mut TriMesh) {
    let n = lp.len();
    if n < 3 {
        return;
    }
    if n == 3 {
        mesh.triangles.push([lp[0].0, lp[1].0, lp[2].0]);
        return;
    }
    let p = |i: usize| mesh.positions[lp[i % n].0 as usize];
    let c = (0..n).map(p).sum::<DVec3>() / n as f64;
    let area = (0..n).map(|i| (p(i) - c).cross(p(i + 1) - c)).sum::<DVec3>().normalize_or_zero();
    let mut best: Option<(f64, usize)> = None;
    for a in 0..n {
        // Diagonals from the apex to every vertex but its two neighbours.
        let along_face = (2..n - 1).any(|d| lp[a].1 & lp[(a + d) % n].1 != 0);
        if along_face {
            continue;
        }
        let worst = (1..n - 1)
            .map(|k| {
                let (x, y, z) = (p(a), p(a + k), p(a + k + 1));
                let nrm = (y - x).cross(z - x).normalize_or_zero();
                crate::mesh::geom::triangle_quality(x, y, z) * nrm.dot(area).max(0.0)
            })
            .fold(f64::INFINITY, f64::min);
        if best.is_none_or(|(w, _)| worst > w) {
            best = Some((worst, a));
        }
    }
    // Every apex has a diagonal along a cube face, which the neighbouring cube's surface may
    // share: a star around the loop's centroid instead (no diagonals at all).
    let Some((_, a)) = best else {
        let centre = mesh.positions.len() as u32;
        mesh.positions.push(c);
        for k in 0..n {
            mesh.triangles.push([centre, lp[k].0, lp[(k + 1) % n].0]);
        }
        return;
    };
    for k in 1..n - 1 {
        mesh.triangles.push([lp[a].0, lp[(a + k) % n].0, lp[(a + k + 1) % n].0]);
    }
}

/// The zero set of `values` by [`marching_cubes`], checked: when it is not a closed,
/// consistently oriented 2-manifold free of self-intersections, [`marching_tetrahedra`]'s
/// (which always is) instead.
/// Errors: as [`marching_tetrahedra`].
pub fn extract(grid: &Grid, values: &[f64]) -> crate::Result<TriMesh> {
    // Segments that do not close into loops (which the face rule excludes) fall back too.
    if let Ok(mesh) = marching_cubes(grid, values) {
        let valid = mesh.is_empty()
            || (crate::mesh::check::check_topology(&mesh).is_ok()
                && crate::mesh::intersect::self_intersections(&mesh).is_empty());
        if valid {
            return Ok(mesh);
        }
    }
    marching_tetrahedra(grid, values)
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
        assert!(marching_cubes(&grid, &[1.0; 3]).is_err());
        assert!(extract(&grid, &[1.0; 3]).is_err());
        let t = closed_components(&m).expect("valid closed mesh");
        assert_eq!(t.len(), 1);
        assert!(m.signed_volume() > 0.0);
        let c = extract(&grid, &vec![1.0; grid.len()]).unwrap();
        assert_eq!(closed_components(&c).expect("valid closed mesh").len(), 1);
        assert!(c.signed_volume() > 0.0);
    }

    /// The cube faces are listed counter-clockwise seen from outside: each lies in a plane
    /// x, y or z = 0 or 1, and its winding's normal points away from the cube's centre.
    #[test]
    fn cube_faces_wind_outward() {
        let p = |c: u8| DVec3::new((c & 1) as f64, ((c >> 1) & 1) as f64, ((c >> 2) & 1) as f64);
        let mut seen = [0usize; 8];
        for face in &FACES {
            let q = face.map(p);
            let centre = (q[0] + q[1] + q[2] + q[3]) / 4.0;
            for k in 0..4 {
                let n = (q[(k + 1) % 4] - q[k]).cross(q[(k + 2) % 4] - q[(k + 1) % 4]);
                assert!(n.dot(centre - DVec3::splat(0.5)) > 0.0, "face {face:?} winds inward");
                assert_eq!((q[(k + 1) % 4] - q[k]).length(), 1.0, "face {face:?} skips a cube edge");
            }
            for &c in face {
                seen[c as usize] += 1;
            }
        }
        assert!(seen.iter().all(|&n| n == 3), "every corner on three faces: {seen:?}");
    }

    /// White-noise fields on a small grid make nearly every cube and face ambiguous: the
    /// cubes' loops must still close into a closed, consistently oriented 2-manifold free of
    /// self-intersections, with the same vertices as the tetrahedra's on the cube edges and
    /// well under two thirds as many in all (0.397 measured).
    #[test]
    fn marching_cubes_is_manifold_on_noise() {
        let mut seed = 7u64;
        let mut rnd = || {
            seed = seed.wrapping_mul(6364136223846793005).wrapping_add(1442695040888963407);
            (seed >> 11) as f64 / (1u64 << 53) as f64 * 2.0 - 1.0
        };
        let grid = Grid { origin: DVec3::ZERO, h: 1.0, n: [7, 7, 7] };
        let (mut cubes, mut tets) = (0, 0);
        for _ in 0..200 {
            let vals: Vec<f64> = (0..grid.len()).map(|_| rnd()).collect();
            let m = marching_cubes(&grid, &vals).unwrap();
            if m.is_empty() {
                continue;
            }
            crate::mesh::check::check_topology(&m).expect("closed oriented manifold");
            assert!(m.signed_volume() > 0.0);
            let t = marching_tetrahedra(&grid, &vals).unwrap();
            cubes += m.positions.len();
            tets += t.positions.len();
            // The cube-edge vertices of both are the same, exactly (the cubes' others are the
            // centres of stars).
            let on_axis = |p: DVec3| [p.x, p.y, p.z].iter().filter(|c| c.fract() == 0.0).count() >= 2;
            let ours: std::collections::HashSet<[u64; 3]> =
                m.positions.iter().filter(|p| on_axis(**p)).map(|p| p.to_array().map(f64::to_bits)).collect();
            let theirs: std::collections::HashSet<[u64; 3]> =
                t.positions.iter().filter(|p| on_axis(**p)).map(|p| p.to_array().map(f64::to_bits)).collect();
            assert_eq!(ours, theirs);
            assert!(crate::mesh::intersect::self_intersections(&m).is_empty());
        }
        let ratio = cubes as f64 / tets as f64;
        eprintln!("noise: cubes/tetrahedra vertices {ratio:.3}");
        assert!(ratio < 0.6, "{ratio}");
    }

    /// The extraction in slabs of layers, joined, is the one pass over all the cubes in index
    /// order, bit for bit (vertex numbering, positions, stars' centres, triangle order): noise
    /// with stars in it, and a torus crossing every slab, cut into slabs of 1 to 9 layers.
    #[test]
    fn slabs_joined_are_one_pass_over_the_cubes() {
        let mut seed = 11u64;
        let mut rnd = || {
            seed = seed.wrapping_mul(6364136223846793005).wrapping_add(1442695040888963407);
            let u = (seed >> 11) as f64 / (1u64 << 53) as f64;
            // Heavy-tailed, so that some loops need a star.
            if u < 0.5 {
                -(2.0 * u).max(1e-12).ln().powi(3)
            } else {
                (2.0 * (1.0 - u)).max(1e-12).ln().powi(3)
            }
        };
        let noise = Grid { origin: DVec3::ZERO, h: 1.0, n: [9, 8, 40] };
        let torus_grid = Grid { origin: DVec3::splat(-6.0), h: 0.37, n: [33, 33, 34] };
        let torus: Vec<f64> = (0..torus_grid.len())
            .map(|i| {
                let p = torus_grid.point_of(i);
                let q = DVec3::new(p.x, p.z, p.y);
                1.5 - (DVec3::new(q.x, q.y, 0.0).length() - 4.0).hypot(q.z)
            })
            .collect();
        let noisy: Vec<f64> = (0..noise.len()).map(|_| rnd()).collect();
        let mut stars = 0;
        for (grid, vals) in [(noise, noisy), (torus_grid, torus)] {
            let f = checked_samples(&grid, &vals).unwrap();
            let layers = grid.n[2] - 1;
            let one = cubes_in_layers(&grid, &f, 0..layers).unwrap();
            stars += one.edge.iter().filter(|e| e.is_none()).count();
            let whole = join_slabs(&grid, vec![one]);
            assert!(!whole.is_empty());
            for per in 1..=9 {
                let parts = (0..layers.div_ceil(per))
                    .map(|s| cubes_in_layers(&grid, &f, s * per..((s + 1) * per).min(layers)).unwrap())
                    .collect();
                let joined = join_slabs(&grid, parts);
                assert_eq!(joined.triangles, whole.triangles, "{per} layers a slab");
                assert_eq!(joined.positions, whole.positions, "{per} layers a slab");
            }
            assert_eq!(marching_cubes(&grid, &vals).unwrap().triangles, whole.triangles);
        }
        assert!(stars > 0, "no star's centre to number");
    }

    /// Heavy-tailed noise (random signs, magnitudes −ln u or its cube) puts crossings near
    /// cube corners and makes loops that hug the cube's faces, where a fan from any apex would
    /// run a diagonal along a face: those get a star around their centroid. All 2 000 fields
    /// give closed, oriented 2-manifolds free of self-intersections (with fans from apex 0
    /// instead of stars, 1 in 2 500 was not manifold and 1 in 1 200 intersected itself), and
    /// [`extract`] keeps every one.
    #[test]
    fn marching_cubes_holds_on_heavy_tailed_noise() {
        let mut seed = 11u64;
        let mut rnd = || {
            seed = seed.wrapping_mul(6364136223846793005).wrapping_add(1442695040888963407);
            (seed >> 11) as f64 / (1u64 << 53) as f64
        };
        let grid = Grid { origin: DVec3::ZERO, h: 1.0, n: [6, 6, 6] };
        for it in 0..2000 {
            let vals: Vec<f64> = (0..grid.len())
                .map(|_| {
                    let sign = if rnd() < 0.5 { -1.0 } else { 1.0 };
                    sign * (-(rnd().max(1e-12)).ln()).powi(if it % 2 == 0 { 3 } else { 1 })
                })
                .collect();
            let m = marching_cubes(&grid, &vals).unwrap();
            if m.is_empty() {
                continue;
            }
            crate::mesh::check::check_topology(&m).unwrap_or_else(|e| panic!("field {it}: {e:?}"));
            assert!(crate::mesh::intersect::self_intersections(&m).is_empty(), "field {it} intersects itself");
            assert_eq!(extract(&grid, &vals).unwrap().positions.len(), m.positions.len());
        }
    }

    /// On a smooth field the cubes' surface is what the tetrahedra's is, with a third of
    /// the vertices: a sphere is closed, of genus 0, free of self-intersections (so
    /// [`extract`] keeps it), and its volume converges to 4/3 π r³ at second order.
    #[test]
    fn marching_cubes_sphere_converges_with_a_third_of_the_vertices() {
        let r: f64 = 10.0;
        let exact = 4.0 / 3.0 * std::f64::consts::PI * r.powi(3);
        let f = ball(DVec3::new(0.1, -0.2, 0.3), r);
        let mut errs = Vec::new();
        for h in [2.0, 1.0, 0.5] {
            let grid = Grid::covering(aabb(-r, r), h, 2).unwrap();
            let vals: Vec<f64> = (0..grid.len()).map(|i| f(grid.point_of(i))).collect();
            let m = marching_cubes(&grid, &vals).unwrap();
            let t = closed_components(&m).expect("valid closed mesh");
            assert_eq!(t.len(), 1);
            assert_eq!(t[0].euler, 2);
            assert!(crate::mesh::intersect::self_intersections(&m).is_empty());
            let e = extract(&grid, &vals).unwrap();
            assert_eq!(e.positions.len(), m.positions.len(), "extract fell back");
            let k = marching_tetrahedra(&grid, &vals).unwrap().positions.len() as f64;
            let ratio = m.positions.len() as f64 / k;
            assert!(ratio < 0.4, "h = {h}: {} cube vertices against {k}", m.positions.len());
            errs.push(((m.signed_volume() - exact) / exact).abs());
        }
        assert!(errs[2] < 0.005, "relative volume error at h=0.5: {}", errs[2]);
        assert!(errs[0] / errs[2] > 8.0, "not second order: {errs:?}");
    }

    /// The torus through the cubes: one component of genus 1, its volume within 1 %.
    #[test]
    fn marching_cubes_torus_has_genus_one() {
        let (big, small) = (8.0, 3.0);
        let grid =
            Grid::covering(Aabb { min: DVec3::new(-11.0, -11.0, -3.0), max: DVec3::new(11.0, 11.0, 3.0) }, 0.6, 2)
                .unwrap();
        let vals: Vec<f64> = (0..grid.len())
            .map(|i| {
                let p = grid.point_of(i);
                let q = (p.x * p.x + p.y * p.y).sqrt() - big;
                small - (q * q + p.z * p.z).sqrt()
            })
            .collect();
        let m = extract(&grid, &vals).unwrap();
        let t = closed_components(&m).expect("valid closed mesh");
        assert_eq!(t.len(), 1);
        assert_eq!(t[0].euler, 0);
        let exact = 2.0 * std::f64::consts::PI.powi(2) * big * small * small;
        assert!((m.signed_volume() - exact).abs() / exact < 0.01);
    }
}
