//! Validity checks of an input model (DESIGN.md §1–§2): finite, sane coordinates;
//! a closed, 2-manifold, consistently and outward oriented triangle mesh without
//! degenerate triangles or self-intersections. Several components are allowed.
//!
//! Connectivity is built here, once for the crate ([`connectivity`], also behind the
//! half-edge mesh), from a sorted list of edge uses, one per triangle side (no edge map is
//! kept on [`TriMesh`]); fans around vertices come from a union–find over the
//! triangle corners, glued across manifold edges.

use super::unionfind::UnionFind;
use super::{intersect, TriMesh};
use crate::error::{At, MeshDefect};

/// Largest accepted coordinate magnitude (mm): 1 km. Beyond it the file is almost
/// certainly in other units (or garbage).
pub const COORDINATE_LIMIT_MM: f64 = 1e6;
/// The smallest model [`validate_model`] takes (mm across, the largest extent of its box): a
/// micrometre, below any printer's resolution. A model this small is in another unit or damaged,
/// and its mass properties underflow (a 1e-29 mm cube's volume is 1e-87 mm³).
pub const MIN_MODEL_SIZE_MM: f64 = 1e-3;

/// A triangle is degenerate when its area is at most this times `D²` (`D` the
/// diagonal of the bounding box of the used vertices). This is a few hundred
/// rounding errors of a cross product of vectors of size `D`: it catches zero area
/// (collinear corners), not slivers, which are valid geometry.
pub const DEGENERATE_AREA_TOLERANCE: f64 = 1e-14;

/// What the checks found out about a valid model.
#[derive(Clone, Debug, PartialEq, serde::Serialize)]
pub struct MeshInfo {
    /// Vertices used by triangles.
    pub vertices: usize,
    pub triangles: usize,
    /// Edge-connected components.
    pub components: usize,
    /// Genus of each component, from its Euler characteristic `V − E + F = 2 − 2g`,
    /// components in the order of their first triangle.
    pub genus: Vec<i64>,
    /// Whether [`validate_model`] reversed the orientation because the mesh was
    /// inside-out (negative signed volume).
    pub flipped: bool,
    /// Signed enclosed volume (mm³); positive after [`validate_model`].
    pub volume_mm3: f64,
    /// Vertices that no triangle uses ([`validate_model`] drops them).
    pub unused_vertices: usize,
}

/// Coordinates must be finite and within [`COORDINATE_LIMIT_MM`] of the origin.
/// `NonFiniteCoordinates` counts scalar coordinates (x, y or z) that are NaN or
/// infinite; `AbsurdCoordinates` reports the largest magnitude.
pub fn check_coordinates(mesh: &TriMesh) -> std::result::Result<(), MeshDefect> {
    let mut non_finite = 0;
    let mut largest = 0.0f64;
    for p in &mesh.positions {
        for c in p.to_array() {
            if c.is_finite() {
                largest = largest.max(c.abs());
            } else {
                non_finite += 1;
            }
        }
    }
    if non_finite > 0 {
        return Err(MeshDefect::NonFiniteCoordinates { count: non_finite });
    }
    if largest > COORDINATE_LIMIT_MM {
        return Err(MeshDefect::AbsurdCoordinates { value: largest, limit: COORDINATE_LIMIT_MM });
    }
    Ok(())
}

/// Topological checks, in this order, each returning the first defect found:
/// empty; vertex indices in range; degenerate triangles (a repeated index, or area
/// ≤ [`DEGENERATE_AREA_TOLERANCE`]·D²); boundary edges (`NotClosed`); edges of
/// more than two triangles; vertices whose triangles form more than one fan;
/// edges traversed twice in the same direction (`InconsistentOrientation`).
///
/// On success returns the counts, components and genus; `volume_mm3` is the signed
/// volume as oriented (negative if inside-out) and `flipped` is false.
pub fn check_topology(mesh: &TriMesh) -> std::result::Result<MeshInfo, MeshDefect> {
    if mesh.triangles.is_empty() {
        return Err(MeshDefect::Empty);
    }
    let nv = mesh.positions.len();
    check_indices(mesh)?;

    let mut used = vec![false; nv];
    let mut bbox = super::Aabb::empty();
    for t in &mesh.triangles {
        for &v in t {
            if !used[v as usize] {
                used[v as usize] = true;
                bbox.grow(mesh.positions[v as usize]);
            }
        }
    }
    let diagonal = bbox.diagonal();
    let area_limit = DEGENERATE_AREA_TOLERANCE * diagonal * diagonal;
    let degenerate: Vec<usize> = (0..mesh.triangles.len())
        .filter(|&t| {
            let [a, b, c] = mesh.triangles[t];
            a == b || b == c || c == a || mesh.triangle_area(t) <= area_limit
        })
        .collect();
    if let Some(&first) = degenerate.first() {
        return Err(MeshDefect::DegenerateTriangles { count: degenerate.len(), at: centroid(mesh, first) });
    }

    let Connectivity { mut triangle_sets, .. } = connectivity(mesh)?;

    // Components in order of first triangle; V, E = 3F/2 (closed), F per component.
    let mut component_of_root = vec![usize::MAX; mesh.triangles.len()];
    let mut faces: Vec<i64> = Vec::new();
    let mut verts: Vec<i64> = Vec::new();
    let mut vertex_seen = vec![false; nv];
    for (t, tri) in mesh.triangles.iter().enumerate() {
        let root = triangle_sets.find(t as u32) as usize;
        if component_of_root[root] == usize::MAX {
            component_of_root[root] = faces.len();
            faces.push(0);
            verts.push(0);
        }
        let c = component_of_root[root];
        faces[c] += 1;
        for &v in tri {
            if !vertex_seen[v as usize] {
                vertex_seen[v as usize] = true;
                verts[c] += 1;
            }
        }
    }
    let genus = faces
        .iter()
        .zip(&verts)
        .map(|(&f, &v)| {
            let euler = v - 3 * f / 2 + f;
            (2 - euler) / 2
        })
        .collect();
    let used_count = used.iter().filter(|&&u| u).count();
    Ok(MeshInfo {
        vertices: used_count,
        triangles: mesh.triangles.len(),
        components: faces.len(),
        genus,
        flipped: false,
        volume_mm3: mesh.signed_volume(),
        unused_vertices: nv - used_count,
    })
}

/// Runs every check on an input model and returns it ready for use, with what was
/// found. Order: coordinates, indices, degenerate triangles, closedness, manifold
/// edges and vertices, orientation ([`check_topology`]); then unused vertices are
/// dropped (counted in `unused_vertices`), an inside-out mesh (negative signed
/// volume) is reversed (`flipped = true`), and last, the most expensive check,
/// self-intersections. Several components are accepted and reported.
///
/// Orientation is decided for the mesh as a whole, so a shell given as an outer
/// surface plus a reversed inner one keeps its inner surface reversed.
pub fn validate_model(mut mesh: TriMesh) -> std::result::Result<(TriMesh, MeshInfo), MeshDefect> {
    if mesh.triangles.is_empty() {
        return Err(MeshDefect::Empty);
    }
    check_coordinates(&mesh)?;
    // Before the topology, whose degenerate-triangle test is relative to the size: a model tiny
    // enough to underflow it is too small, not degenerate.
    let size = mesh.bbox().extent().max_element();
    if size < MIN_MODEL_SIZE_MM {
        return Err(MeshDefect::TooSmall { size, limit: MIN_MODEL_SIZE_MM });
    }
    let mut info = check_topology(&mesh)?;
    if info.unused_vertices > 0 {
        mesh.remove_unused_vertices();
    }
    if info.volume_mm3 < 0.0 {
        mesh.reverse_orientation();
        info.flipped = true;
        info.volume_mm3 = mesh.signed_volume();
    }
    let crossings = intersect::self_intersections(&mesh);
    if let Some(&(a, _)) = crossings.first() {
        return Err(MeshDefect::SelfIntersections { count: crossings.len(), at: centroid(&mesh, a as usize) });
    }
    Ok((mesh, info))
}

/// The connectivity of a triangle list that passed the manifold, closed and orientation
/// checks: its edge uses sorted by undirected edge (two per edge, in opposite
/// directions) and its triangles' edge-connected components.
pub(crate) struct Connectivity {
    pub(crate) edges: Vec<EdgeUse>,
    pub(crate) triangle_sets: UnionFind,
}

impl Connectivity {
    /// The pairs of opposite half-edges, a half-edge being `3·triangle + k` for the side
    /// from corner `k` to corner `k + 1`, in the order of their undirected edges.
    pub(crate) fn twins(&self) -> impl Iterator<Item = (u32, u32)> + '_ {
        self.edges.chunks_exact(2).map(|run| (run[0].half_edge(), run[1].half_edge()))
    }
}

/// The one check of closedness, manifoldness and orientation, shared by [`check_topology`]
/// and the half-edge mesh ([`super::halfedge::HalfEdgeMesh::from_trimesh`]): boundary edges
/// (`NotClosed`), edges of more than two triangles, vertices whose triangles form more than
/// one fan, edges traversed twice in the same direction (`InconsistentOrientation`), in
/// this order. Indices must be in range and no triangle may repeat a vertex.
pub(crate) fn connectivity(mesh: &TriMesh) -> std::result::Result<Connectivity, MeshDefect> {
    let edges = sorted_edge_uses(mesh);
    let (mut boundary, mut non_manifold, mut misoriented) = (0, 0, 0);
    // The first edge of each kind of defect, for the message.
    let (mut first_boundary, mut first_non_manifold, mut first_misoriented) = (None, None, None);
    let mut triangle_sets = UnionFind::new(mesh.triangles.len());
    let mut corner_sets = UnionFind::new(3 * mesh.triangles.len());
    for run in edges.chunk_by(|x, y| (x.lo, x.hi) == (y.lo, y.hi)) {
        match run {
            [e] => {
                boundary += 1;
                first_boundary.get_or_insert((e.lo, e.hi));
            }
            [e, f] => {
                if e.forward == f.forward {
                    misoriented += 1;
                    first_misoriented.get_or_insert((e.lo, e.hi));
                }
                triangle_sets.union(e.corner_lo / 3, f.corner_lo / 3);
                corner_sets.union(e.corner_lo, f.corner_lo);
                corner_sets.union(e.corner_hi, f.corner_hi);
            }
            [e, ..] => {
                non_manifold += 1;
                first_non_manifold.get_or_insert((e.lo, e.hi));
            }
            [] => {} // chunk_by gives no empty runs
        }
    }
    let midpoint =
        |(a, b): (u32, u32)| At(((mesh.positions[a as usize] + mesh.positions[b as usize]) * 0.5).to_array());
    if let Some(e) = first_boundary {
        return Err(MeshDefect::NotClosed { count: boundary, at: midpoint(e) });
    }
    if let Some(e) = first_non_manifold {
        return Err(MeshDefect::NonManifoldEdges { count: non_manifold, at: midpoint(e) });
    }
    let pinched = non_manifold_vertices(mesh, &mut corner_sets);
    if let Some(&v) = pinched.first() {
        return Err(MeshDefect::NonManifoldVertices { count: pinched.len(), at: At(mesh.positions[v].to_array()) });
    }
    if let Some(e) = first_misoriented {
        return Err(MeshDefect::InconsistentOrientation { count: misoriented, at: midpoint(e) });
    }
    Ok(Connectivity { edges, triangle_sets })
}

/// `IndexOutOfRange` with the count of bad indices and the largest (0-based).
pub(crate) fn check_indices(mesh: &TriMesh) -> std::result::Result<(), MeshDefect> {
    let nv = mesh.positions.len();
    let bad = mesh.triangles.iter().flatten().filter(|&&v| v as usize >= nv);
    let (count, max_index) = bad.fold((0, 0u64), |(n, m), &v| (n + 1, m.max(v as u64)));
    if count > 0 {
        return Err(MeshDefect::IndexOutOfRange { count, max_index, vertices: nv });
    }
    Ok(())
}

/// One side of a triangle (a directed edge), keyed by its undirected vertex pair: a sort
/// record for the checks, not a mesh (the half-edge mesh is [`super::halfedge`]).
#[derive(Clone, Copy)]
pub(crate) struct EdgeUse {
    lo: u32,
    hi: u32,
    /// Whether the triangle runs lo → hi.
    forward: bool,
    /// Corner ids (3·triangle + k) of the triangle at `lo` and at `hi`.
    corner_lo: u32,
    corner_hi: u32,
}

impl EdgeUse {
    /// The half-edge (`3·triangle + k`, from corner `k` to `k + 1`) of this use: the
    /// side starts at `lo` if it runs forward, at `hi` otherwise.
    fn half_edge(&self) -> u32 {
        if self.forward {
            self.corner_lo
        } else {
            self.corner_hi
        }
    }
}

/// The edge uses sorted by (lo, hi): bucketed by `lo` (a counting sort), each bucket
/// (the few edges at one vertex) then sorted by `hi`.
fn sorted_edge_uses(mesh: &TriMesh) -> Vec<EdgeUse> {
    let nv = mesh.positions.len();
    let mut start = vec![0u32; nv + 1];
    for tri in &mesh.triangles {
        for k in 0..3 {
            start[tri[k].min(tri[(k + 1) % 3]) as usize + 1] += 1;
        }
    }
    for v in 0..nv {
        start[v + 1] += start[v];
    }
    let mut fill = start.clone();
    let blank = EdgeUse { lo: 0, hi: 0, forward: false, corner_lo: 0, corner_hi: 0 };
    let mut edges = vec![blank; 3 * mesh.triangles.len()];
    for (t, tri) in mesh.triangles.iter().enumerate() {
        for k in 0..3 {
            let (a, b) = (tri[k], tri[(k + 1) % 3]);
            let (ca, cb) = ((3 * t + k) as u32, (3 * t + (k + 1) % 3) as u32);
            let e = if a < b {
                EdgeUse { lo: a, hi: b, forward: true, corner_lo: ca, corner_hi: cb }
            } else {
                EdgeUse { lo: b, hi: a, forward: false, corner_lo: cb, corner_hi: ca }
            };
            edges[fill[e.lo as usize] as usize] = e;
            fill[e.lo as usize] += 1;
        }
    }
    for v in 0..nv {
        edges[start[v] as usize..start[v + 1] as usize].sort_unstable_by_key(|e| e.hi);
    }
    edges
}

/// The centroid of triangle `t`, where a defect of it is reported.
fn centroid(mesh: &TriMesh, t: usize) -> At {
    let [a, b, c] = mesh.corners(t);
    At(((a + b + c) / 3.0).to_array())
}

/// Vertices whose corners fall into more than one fan (corner set glued across
/// the manifold edges at that vertex), in index order.
fn non_manifold_vertices(mesh: &TriMesh, corner_sets: &mut UnionFind) -> Vec<usize> {
    let mut fan = vec![u32::MAX; mesh.positions.len()];
    let mut pinched = vec![false; mesh.positions.len()];
    for c in 0..3 * mesh.triangles.len() as u32 {
        let v = mesh.triangles[c as usize / 3][c as usize % 3] as usize;
        let root = corner_sets.find(c);
        if fan[v] == u32::MAX {
            fan[v] = root;
        } else if fan[v] != root {
            pinched[v] = true;
        }
    }
    (0..pinched.len()).filter(|&v| pinched[v]).collect()
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::mesh::shapes;
    use glam::{DMat3, DVec3};

    fn unit_box() -> TriMesh {
        shapes::cuboid(DVec3::ZERO, DVec3::new(1.0, 2.0, 3.0))
    }

    fn tetrahedron(offset: DVec3) -> TriMesh {
        let p = [DVec3::ZERO, DVec3::X, DVec3::Y, DVec3::Z].map(|v| v + offset);
        TriMesh::new(p.to_vec(), vec![[0, 2, 1], [0, 1, 3], [0, 3, 2], [1, 2, 3]])
    }

    #[test]
    fn closed_box_passes_with_its_volume_and_genus_zero() {
        let (m, info) = validate_model(unit_box()).unwrap();
        assert_eq!(m, unit_box());
        assert_eq!(info.vertices, 8);
        assert_eq!(info.triangles, 12);
        assert_eq!(info.components, 1);
        assert_eq!(info.genus, vec![0]);
        assert!(!info.flipped);
        assert!((info.volume_mm3 - 6.0).abs() < 1e-12);
        assert_eq!(info.unused_vertices, 0);
    }

    #[test]
    fn box_with_a_missing_triangle_is_not_closed() {
        let mut m = unit_box();
        let [a, b, c] = m.corners(5);
        m.triangles.remove(5);
        // Reported at the middle of one of the hole's three edges.
        let Err(MeshDefect::NotClosed { count: 3, at: At(at) }) = validate_model(m) else { panic!("not NotClosed") };
        let at = DVec3::from_array(at);
        assert!([(a, b), (b, c), (c, a)].iter().any(|&(p, q)| at.distance((p + q) * 0.5) < 1e-12), "{at}");
    }

    #[test]
    fn two_boxes_sharing_an_edge_have_a_non_manifold_edge() {
        // Box B touches box A along A's edge x = 1, y = 2 (z from 0 to 3).
        let mut m = unit_box();
        let b = shapes::cuboid(DVec3::new(1.0, 2.0, 0.0), DVec3::new(2.0, 3.0, 3.0));
        m.append(&b);
        // Weld B's corners (1, 2, z) to A's: B's vertices 0 (lo) and 4 (z = hi).
        let (a0, a1) = (3u32, 7u32); // A's (1, 2, 0) and (1, 2, 3)
        for t in m.triangles.iter_mut().skip(12) {
            for v in t.iter_mut() {
                *v = match *v - 8 {
                    0 => a0,
                    4 => a1,
                    _ => *v,
                };
            }
        }
        assert_eq!(m.positions[3], m.positions[8]);
        // Reported at the middle of the shared edge.
        let defect = MeshDefect::NonManifoldEdges { count: 1, at: At([1.0, 2.0, 1.5]) };
        assert_eq!(check_topology(&m).map(|_| ()), Err(defect.clone()));
        assert_eq!(validate_model(m), Err(defect));
    }

    #[test]
    fn two_tetrahedra_touching_at_a_vertex_have_a_non_manifold_vertex() {
        let mut m = tetrahedron(DVec3::ZERO);
        // Second tetrahedron mirrored through the origin, sharing vertex 0.
        let mut t = tetrahedron(DVec3::ZERO).transformed(-DMat3::IDENTITY, DVec3::ZERO);
        t.reverse_orientation(); // the mirror reversed it
        m.append(&t);
        for tri in m.triangles.iter_mut().skip(4) {
            for v in tri.iter_mut() {
                if *v == 4 {
                    *v = 0;
                }
            }
        }
        assert_eq!(validate_model(m), Err(MeshDefect::NonManifoldVertices { count: 1, at: At([0.0; 3]) }));
    }

    #[test]
    fn one_flipped_triangle_is_inconsistent_orientation() {
        let mut m = unit_box();
        m.triangles[7].swap(0, 1);
        let [a, b, c] = m.corners(7);
        let Err(MeshDefect::InconsistentOrientation { count: 3, at: At(at) }) = validate_model(m) else {
            panic!("not InconsistentOrientation")
        };
        // Reported at the middle of one of the flipped triangle's edges.
        let at = DVec3::from_array(at);
        assert!([(a, b), (b, c), (c, a)].iter().any(|&(p, q)| at.distance((p + q) * 0.5) < 1e-12), "{at}");
    }

    #[test]
    fn inside_out_mesh_is_accepted_and_flipped() {
        let sphere = shapes::icosphere(5.0, 2);
        let expected = sphere.signed_volume();
        let (m, info) = validate_model(sphere.reversed()).unwrap();
        assert!(info.flipped);
        assert!(info.volume_mm3 > 0.0);
        assert!((info.volume_mm3 - expected).abs() < 1e-9 * expected);
        assert_eq!(m.signed_volume(), info.volume_mm3);
        // Below the sphere's volume 4/3 π r³, as an inscribed polyhedron must be.
        assert!(info.volume_mm3 < 4.0 / 3.0 * std::f64::consts::PI * 125.0);
    }

    #[test]
    fn non_finite_coordinates_are_counted() {
        let mut m = unit_box();
        m.positions[2].y = f64::NAN;
        m.positions[5] = DVec3::new(f64::INFINITY, 0.0, f64::NEG_INFINITY);
        assert_eq!(validate_model(m), Err(MeshDefect::NonFiniteCoordinates { count: 3 }));
    }

    #[test]
    fn absurd_coordinates_are_rejected() {
        let mut m = unit_box();
        m.positions[6].z = -1e9;
        assert_eq!(validate_model(m), Err(MeshDefect::AbsurdCoordinates { value: 1e9, limit: COORDINATE_LIMIT_MM }));
    }

    /// A model under a micrometre across is refused, one just above it taken.
    #[test]
    fn models_smaller_than_a_micrometre_are_rejected() {
        let scaled = |f: f64| {
            let mut m = unit_box();
            m.positions.iter_mut().for_each(|p| *p *= f);
            m
        };
        let size = unit_box().bbox().extent().max_element();
        assert!(matches!(validate_model(scaled(1e-200 / size)), Err(MeshDefect::TooSmall { .. })));
        let f = 3e-29 / size;
        match validate_model(scaled(f)) {
            Err(MeshDefect::TooSmall { size, limit }) => {
                assert!((size - 3e-29).abs() < 1e-40 && limit == MIN_MODEL_SIZE_MM, "{size} {limit}")
            }
            other => panic!("{other:?}"),
        }
        assert!(matches!(validate_model(scaled(0.99 * MIN_MODEL_SIZE_MM / size)), Err(MeshDefect::TooSmall { .. })));
        assert!(validate_model(scaled(1.01 * MIN_MODEL_SIZE_MM / size)).is_ok());
    }

    #[test]
    fn out_of_range_indices_are_counted() {
        let mut m = unit_box();
        m.triangles[0][1] = 8;
        m.triangles[3][2] = 99;
        assert_eq!(validate_model(m), Err(MeshDefect::IndexOutOfRange { count: 2, max_index: 99, vertices: 8 }));
    }

    /// The box's z = 0 face with triangle (1, 2, 3) split at a point `m` near the
    /// middle of edge 1–2, `offset` mm towards vertex 3: the triangle (1, 2, m) is a
    /// needle of height `offset`.
    fn box_with_needle(offset: f64) -> TriMesh {
        let mut b = shapes::cuboid(DVec3::ZERO, DVec3::new(10.0, 10.0, 10.0));
        let (p1, p2, p3) = (b.positions[1], b.positions[2], b.positions[3]);
        let mid = 0.5 * (p1 + p2);
        let towards_3 = (p3 - mid).normalize();
        b.positions.push(mid + offset * towards_3);
        let k = b.triangles.iter().position(|t| *t == [1, 2, 3]).unwrap();
        b.triangles[k] = [1, 8, 3];
        b.triangles.push([8, 2, 3]);
        b.triangles.push([1, 2, 8]);
        b
    }

    #[test]
    fn zero_area_and_repeated_index_triangles_are_degenerate() {
        // m exactly on edge 1–2: collinear corners, zero area.
        // Reported at the centroid of the first: the needle (1, 2, m), m the middle of 1–2,
        // has its centroid at the middle of edge 1–2.
        let b = box_with_needle(0.0);
        let mid = ((b.positions[1] + b.positions[2]) * 0.5).to_array();
        assert_eq!(validate_model(b), Err(MeshDefect::DegenerateTriangles { count: 1, at: At(mid) }));
        let mut m = unit_box();
        m.triangles.push([0, 0, 1]);
        m.triangles.push([2, 3, 2]);
        let first = ((m.positions[0] * 2.0 + m.positions[1]) / 3.0).to_array();
        assert_eq!(check_topology(&m).map(|_| ()), Err(MeshDefect::DegenerateTriangles { count: 2, at: At(first) }));
    }

    #[test]
    fn sliver_triangles_are_accepted() {
        // A needle 1e-6 mm high on a 10 mm box, far thinner than the teapot's slivers.
        let m = box_with_needle(1e-6);
        let needle = m.triangles.len() - 1;
        assert!(m.triangle_area(needle) < 1e-5);
        let (_, info) = validate_model(m).unwrap();
        assert_eq!(info.triangles, 14);
        assert!((info.volume_mm3 - 1000.0).abs() < 1e-9);
    }

    #[test]
    fn unused_vertices_are_dropped_and_counted() {
        let mut m = unit_box();
        m.positions.insert(0, DVec3::splat(50.0));
        m.positions.push(DVec3::splat(-50.0));
        for t in &mut m.triangles {
            for v in t.iter_mut() {
                *v += 1;
            }
        }
        let (out, info) = validate_model(m).unwrap();
        assert_eq!(info.unused_vertices, 2);
        assert_eq!(info.vertices, 8);
        assert_eq!(out.positions.len(), 8);
        assert!((out.signed_volume() - 6.0).abs() < 1e-12);
    }

    #[test]
    fn empty_mesh_is_rejected() {
        assert_eq!(validate_model(TriMesh::default()), Err(MeshDefect::Empty));
        let only_points = TriMesh::new(vec![DVec3::ZERO; 3], vec![]);
        assert_eq!(check_topology(&only_points), Err(MeshDefect::Empty));
    }

    #[test]
    fn interpenetrating_boxes_are_self_intersecting() {
        let mut m = unit_box();
        m.append(&shapes::cuboid(DVec3::new(0.5, 0.7, 1.1), DVec3::new(1.7, 2.9, 4.3)));
        let expected = intersect::self_intersections(&m).len();
        assert!(expected > 0);
        let centroids: Vec<DVec3> = (0..m.triangles.len()).map(|t| m.corners(t).iter().sum::<DVec3>() / 3.0).collect();
        let Err(MeshDefect::SelfIntersections { count, at: At(at) }) = validate_model(m) else {
            panic!("not SelfIntersections")
        };
        assert_eq!(count, expected);
        // Reported at the centroid of a triangle of one box that reaches into the other: its
        // centroid is a face centre of one box, on a face that crosses the overlap
        // [0.5, 1] × [0.7, 2] × [1.1, 3].
        let at = DVec3::from_array(at);
        assert!(centroids.iter().any(|c| c.distance(at) < 1e-12), "{at}");
        let on_face = |lo: DVec3, hi: DVec3| {
            (0..3).any(|k| (at[k] - lo[k]).abs() < 1e-12 || (at[k] - hi[k]).abs() < 1e-12)
                && (0..3).all(|k| at[k] >= lo[k] - 1e-12 && at[k] <= hi[k] + 1e-12)
        };
        assert!(
            on_face(DVec3::ZERO, DVec3::new(1.0, 2.0, 3.0))
                || on_face(DVec3::new(0.5, 0.7, 1.1), DVec3::new(1.7, 2.9, 4.3)),
            "{at}"
        );
    }

    #[test]
    fn genus_comes_from_the_euler_characteristic_per_component() {
        let mut m = shapes::torus(20.0, 5.0, 32, 16);
        m.append(&shapes::icosphere(4.0, 2).transformed(DMat3::IDENTITY, DVec3::new(0.0, 0.0, 40.0)));
        let (_, info) = validate_model(m).unwrap();
        assert_eq!(info.components, 2);
        assert_eq!(info.genus, vec![1, 0]);
    }

    #[test]
    fn two_disjoint_spheres_are_two_components() {
        let mut m = shapes::icosphere(5.0, 2);
        m.append(&shapes::icosphere(3.0, 1).transformed(DMat3::IDENTITY, DVec3::new(20.0, 0.0, 0.0)));
        let expected = m.signed_volume();
        let (_, info) = validate_model(m).unwrap();
        assert_eq!(info.components, 2);
        assert_eq!(info.genus, vec![0, 0]);
        assert!((info.volume_mm3 - expected).abs() < 1e-9 * expected);
    }

    #[test]
    fn a_shell_with_a_reversed_inner_surface_keeps_it_reversed() {
        let mut m = shapes::icosphere(10.0, 2);
        let inner = shapes::icosphere(6.0, 2).reversed();
        let expected = m.signed_volume() + inner.signed_volume();
        m.append(&inner);
        let (out, info) = validate_model(m.clone()).unwrap();
        assert!(!info.flipped);
        assert_eq!(out, m);
        assert!((info.volume_mm3 - expected).abs() < 1e-9 * expected);
    }

    #[test]
    fn dumbbell_is_valid() {
        let (_, info) = validate_model(shapes::dumbbell(10.0, 2.0, 4.0, 32)).unwrap();
        assert_eq!((info.components, info.genus.clone()), (1, vec![0]));
    }

    /// Every mesh of the shared test set, when present, is accepted with one
    /// component, the vertex/face counts and genus its README states.
    #[test]
    fn shared_meshes_are_accepted() {
        let dir = std::path::PathBuf::from(concat!(env!("CARGO_MANIFEST_DIR"), "/../shared/meshes"));
        if !dir.is_dir() {
            eprintln!("skipped: {} is absent", dir.display());
            return;
        }
        let readme = std::fs::read_to_string(dir.join("README.md")).unwrap_or_default();
        // | file | vertices | faces | genus | ...
        let stated = |name: &str| -> Option<(usize, usize, i64)> {
            readme.lines().find_map(|l| {
                let cols: Vec<&str> = l.split('|').map(str::trim).collect();
                if cols.len() > 4 && cols[1] == name {
                    Some((cols[2].parse().ok()?, cols[3].parse().ok()?, cols[4].parse().ok()?))
                } else {
                    None
                }
            })
        };
        let mut paths: Vec<_> = std::fs::read_dir(dir)
            .unwrap()
            .filter_map(|e| e.ok().map(|e| e.path()))
            .filter(|p| p.extension().is_some_and(|e| e.eq_ignore_ascii_case("obj")))
            .collect();
        paths.sort();
        for path in paths {
            let name = path.file_name().unwrap().to_string_lossy().to_string();
            let start = std::time::Instant::now();
            let mesh = crate::mesh::io::read_mesh(&path).unwrap();
            let read = start.elapsed();
            let (mesh, info) = validate_model(mesh).unwrap_or_else(|e| panic!("{name}: {e}"));
            let total = start.elapsed();
            let t = std::time::Instant::now();
            let pairs = intersect::self_intersections(&mesh).len();
            let si = t.elapsed();
            eprintln!(
                "{name}: {} v, {} t, genus {:?}, volume {:.1} mm³: read {:.1} ms, read+validate {:.1} ms (self-intersection {:.1} ms)",
                info.vertices,
                info.triangles,
                info.genus,
                info.volume_mm3,
                read.as_secs_f64() * 1e3,
                total.as_secs_f64() * 1e3,
                si.as_secs_f64() * 1e3
            );
            assert_eq!(pairs, 0);
            assert_eq!(info.components, 1, "{name}");
            assert!(info.volume_mm3 > 0.0);
            if let Some((v, f, g)) = stated(&name) {
                assert_eq!((info.vertices, info.triangles, info.genus[0]), (v, f, g), "{name}");
            }
        }
    }
}
