//! Triangle–triangle intersection: self-intersections of one mesh and crossings
//! between two meshes (DESIGN.md §4: the void must stay free of self-intersections
//! and must not cross the outer surface).
//!
//! Broad phase: a bounding-volume hierarchy over the triangles' boxes (median
//! split on the longest axis, four triangles a leaf), traversed against itself or
//! against the other mesh's tree. A tree adapts to the uneven triangle sizes of
//! scanned meshes, where a uniform grid needs one cell size for all of them and a
//! sort-and-sweep along one axis meets every triangle of a slab; what it yields is
//! essentially the neighbours sharing a vertex, about six pairs per triangle. It is
//! built here rather than taken from parry because parry's SAH builder costs more
//! (9 ms for 20k triangles) than all the rest of the query.
//!
//! Narrow phase: every decision is a sign of Shewchuk's adaptive-exact `orient3d` /
//! `orient2d` on the f64 input coordinates, so coplanar and touching
//! configurations (flat regions of CAD models, fans of coplanar triangles) are
//! classified exactly, not by a tolerance. Two closed triangles intersect iff an
//! edge of one meets the other: for non-coplanar triangles the ends of the segment
//! `T1 ∩ T2` lie on edges; for coplanar ones an edge crosses or a vertex lies inside.
//!
//! Legitimate contact of neighbours in a mesh is excluded by index:
//! - sharing an edge `uw`: non-coplanar triangles meet only along it; coplanar ones
//!   overlap iff their third vertices lie on the same side of `uw` (a fold);
//! - sharing one vertex `v`, `T1 = (v, a, b)`, `T2 = (v, c, d)`: they meet beyond `v`
//!   iff segment `ab` meets `T2` or segment `cd` meets `T1` (follow a ray from `v`
//!   through a common point until it leaves one triangle: it leaves through the
//!   edge opposite `v`, at a point still inside the other triangle).

use super::TriMesh;
use glam::DVec3;
use robust::{orient2d, orient3d, Coord, Coord3D};

/// Pairs `(i, j)`, `i < j`, of triangles of `mesh` that intersect other than by the
/// legitimate contact of mesh neighbours (a shared edge or a shared vertex), sorted.
///
/// Touching counts as intersecting (the triangles are closed sets). Degenerate
/// (zero-area) triangles are not classified; [`super::check::check_topology`]
/// rejects them first. Indices must be in range.
pub fn self_intersections(mesh: &TriMesh) -> Vec<(u32, u32)> {
    let tris = triangles_of(mesh);
    let tree = Tree::new(&tris);
    // The pairs of overlapping boxes, each tested exactly where it is found, subtrees in
    // parallel (sorted: the same result whatever the thread count or the order found).
    let test = |i: u32, j: u32, out: &mut Vec<(u32, u32)>| {
        if triangles_intersect_in_mesh(mesh, &tris, i as usize, j as usize) {
            out.push((i.min(j), i.max(j)));
        }
    };
    let mut pairs = if tree.nodes.is_empty() { Vec::new() } else { tree.par_within(0, PAR_DEPTH, &test) };
    pairs.sort_unstable();
    pairs
}

/// Levels of the tree below which [`Tree::par_within`] and [`Tree::par_across`] run on one
/// thread: enough tasks for two cores, few enough to cost nothing (on a 6 400-triangle void,
/// 3.5-3.9 ms a call at 2, 4, 6 or 8 levels against 4.9-6.1 ms on one thread).
const PAR_DEPTH: u32 = 4;

/// Whether any triangle of `a` intersects (or touches) any triangle of `b`. The
/// meshes are treated as unrelated: no contact is legitimate, shared positions
/// count as touching.
pub fn meshes_intersect(a: &TriMesh, b: &TriMesh) -> bool {
    let (tris_a, tris_b) = (triangles_of(a), triangles_of(b));
    let (tree_a, tree_b) = (Tree::new(&tris_a), Tree::new(&tris_b));
    let mut found = false;
    tree_a.pairs_with(&tree_b, &mut |i, j| {
        found = triangles_intersect(&tris_a[i as usize], &tris_b[j as usize]);
        !found
    });
    found
}

/// A triangle's corners with its plane prepared for the filtered side test.
#[derive(Clone, Copy, Debug)]
struct Tri {
    p: [DVec3; 3],
    /// `(p1 − p0) × (p2 − p0)`, as computed in f64.
    n: DVec3,
    /// The matching magnitudes `|e1y e2z| + |e1z e2y|`, ... for the error bound.
    m: DVec3,
}

/// Relative error bound of `(q − p0)·n` against the sum of the magnitudes of its
/// terms: Shewchuk's orient3d bound `(7 + 56ε)ε` for the same operations, rounded
/// up generously (≈ 45ε); beyond it the sign is certain, within it exact arithmetic decides.
const SIDE_FILTER: f64 = 1e-14;

impl Tri {
    fn new(p: [DVec3; 3]) -> Tri {
        let (e1, e2) = (p[1] - p[0], p[2] - p[0]);
        let m = DVec3::new(
            (e1.y * e2.z).abs() + (e1.z * e2.y).abs(),
            (e1.z * e2.x).abs() + (e1.x * e2.z).abs(),
            (e1.x * e2.y).abs() + (e1.y * e2.x).abs(),
        );
        Tri { p, n: e1.cross(e2), m }
    }

    /// Exact sign of `orient3d(p0, p1, p2, q)` (which equals `−(q − p0)·n`): a
    /// floating-point filter first, Shewchuk's adaptive predicate when it cannot tell.
    #[inline]
    fn side(&self, q: DVec3) -> i8 {
        let d = q - self.p[0];
        let det = d.dot(self.n);
        let bound = SIDE_FILTER * d.abs().dot(self.m);
        if det > bound {
            -1
        } else if -det > bound {
            1
        } else {
            o3(self.p[0], self.p[1], self.p[2], q)
        }
    }

    fn min(&self) -> DVec3 {
        self.p[0].min(self.p[1]).min(self.p[2])
    }

    fn max(&self) -> DVec3 {
        self.p[0].max(self.p[1]).max(self.p[2])
    }
}

fn triangles_of(mesh: &TriMesh) -> Vec<Tri> {
    (0..mesh.triangles.len()).map(|t| Tri::new(mesh.corners(t))).collect()
}

/// Intersection of triangles `i` and `j` of one mesh, excluding neighbour contact.
fn triangles_intersect_in_mesh(mesh: &TriMesh, tris: &[Tri], i: usize, j: usize) -> bool {
    let (ti, tj) = (mesh.triangles[i], mesh.triangles[j]);
    // Corners of ti whose vertex also occurs in tj, and where in tj.
    let mut shared = [(0usize, 0usize); 3];
    let mut count = 0;
    for (ki, vi) in ti.iter().enumerate() {
        if let Some(kj) = tj.iter().position(|vj| vj == vi) {
            shared[count] = (ki, kj);
            count += 1;
        }
    }
    let (a, b) = (&tris[i], &tris[j]);
    match count {
        0 => triangles_intersect(a, b),
        1 => shared_vertex_pair_intersects(a, shared[0].0, b, shared[0].1),
        2 => shared_edge_pair_folds(a, 3 - shared[0].0 - shared[1].0, b, 3 - shared[0].1 - shared[1].1),
        // The same three vertices: the triangles coincide.
        _ => true,
    }
}

/// `t1` and `t2` share exactly one vertex, corner `k1` of `t1` and `k2` of `t2`: do
/// they meet anywhere else? Writing `t1 = (v, a, b)`, `t2 = (v, c, d)`: iff segment
/// `cd` meets `t1` or segment `ab` meets `t2`.
fn shared_vertex_pair_intersects(t1: &Tri, k1: usize, t2: &Tri, k2: usize) -> bool {
    let (a, b) = (t1.p[(k1 + 1) % 3], t1.p[(k1 + 2) % 3]);
    let (c, d) = (t2.p[(k2 + 1) % 3], t2.p[(k2 + 2) % 3]);
    segment_meets_triangle(c, d, t1.side(c), t1.side(d), &t1.p)
        || segment_meets_triangle(a, b, t2.side(a), t2.side(b), &t2.p)
}

/// `t1` and `t2` share an edge; `k1`, `k2` are their corners off it. They meet beyond
/// the edge only when coplanar with the two off-edge corners on the same side of
/// the edge (folded onto each other).
fn shared_edge_pair_folds(t1: &Tri, k1: usize, t2: &Tri, k2: usize) -> bool {
    let (a, b) = (t1.p[k1], t2.p[k2]);
    if t1.side(b) != 0 {
        return false;
    }
    let (u, w) = (t1.p[(k1 + 1) % 3], t1.p[(k1 + 2) % 3]);
    match projection_axis(&t1.p) {
        Some(axis) => {
            let side_a = o2(proj(u, axis), proj(w, axis), proj(a, axis));
            let side_b = o2(proj(u, axis), proj(w, axis), proj(b, axis));
            side_a * side_b > 0
        }
        None => false,
    }
}

/// Whether the closed triangles intersect (touching included).
fn triangles_intersect(t1: &Tri, t2: &Tri) -> bool {
    // Sides of t1's corners relative to t2's plane, and vice versa.
    let d1 = t1.p.map(|q| t2.side(q));
    if strictly_one_side(d1) {
        return false;
    }
    let d2 = t2.p.map(|q| t1.side(q));
    if strictly_one_side(d2) {
        return false;
    }
    if d1 == [0, 0, 0] {
        return coplanar_triangles_intersect(&t1.p, &t2.p);
    }
    (0..3).any(|k| {
        let l = (k + 1) % 3;
        segment_meets_triangle(t1.p[k], t1.p[l], d1[k], d1[l], &t2.p)
    }) || (0..3).any(|k| {
        let l = (k + 1) % 3;
        segment_meets_triangle(t2.p[k], t2.p[l], d2[k], d2[l], &t1.p)
    })
}

/// Bounding-volume hierarchy over triangles. Nodes are stored depth first: an inner
/// node's left child follows it, `right` names the right child; a leaf holds
/// `order[start .. start + count]`.
struct Tree {
    nodes: Vec<Node>,
    order: Vec<u32>,
    lo: Vec<DVec3>,
    hi: Vec<DVec3>,
}

#[derive(Clone, Copy)]
struct Node {
    lo: DVec3,
    hi: DVec3,
    start: u32,
    count: u32,
    right: u32,
}

const LEAF_SIZE: usize = 4;

#[inline]
fn boxes_overlap(lo1: DVec3, hi1: DVec3, lo2: DVec3, hi2: DVec3) -> bool {
    // Closed boxes: touching counts, as touching triangles do.
    lo1.cmple(hi2).all() && lo2.cmple(hi1).all()
}

/// Nodes of a tree over `count` triangles: halves split until a leaf holds at most
/// [`LEAF_SIZE`].
fn node_count(count: usize) -> usize {
    if count <= LEAF_SIZE {
        1
    } else {
        1 + node_count(count / 2) + node_count(count - count / 2)
    }
}

/// Builds the subtree over `order` (the triangles from `start` on in the tree's order) into
/// `nodes` (its own, in preorder from id `id`): the node's box, then, past a leaf, the
/// triangles split at the median of their box centres (doubled) along the axis they spread
/// most on, the halves built `depth` levels deep in parallel (each into its own nodes, so
/// the tree is the same as one built in one pass).
#[allow(clippy::too_many_arguments)]
fn build(
    lo: &[DVec3],
    hi: &[DVec3],
    centre: &[DVec3],
    nodes: &mut [Node],
    order: &mut [u32],
    start: usize,
    id: u32,
    depth: u32,
) {
    let (mut blo, mut bhi) = (DVec3::INFINITY, DVec3::NEG_INFINITY);
    let (mut clo, mut chi) = (DVec3::INFINITY, DVec3::NEG_INFINITY);
    for &t in order.iter() {
        blo = blo.min(lo[t as usize]);
        bhi = bhi.max(hi[t as usize]);
        clo = clo.min(centre[t as usize]);
        chi = chi.max(centre[t as usize]);
    }
    let count = order.len();
    nodes[0] = Node { lo: blo, hi: bhi, start: start as u32, count: count as u32, right: 0 };
    if count <= LEAF_SIZE {
        return;
    }
    let spread = chi - clo;
    let axis = if spread.x >= spread.y && spread.x >= spread.z {
        0
    } else if spread.y >= spread.z {
        1
    } else {
        2
    };
    let mid = count / 2;
    order.select_nth_unstable_by(mid, |&a, &b| centre[a as usize][axis].total_cmp(&centre[b as usize][axis]));
    let left = node_count(mid);
    let right_id = id + 1 + left as u32;
    nodes[0].count = 0;
    nodes[0].right = right_id;
    let (left_nodes, right_nodes) = nodes[1..].split_at_mut(left);
    let (left_order, right_order) = order.split_at_mut(mid);
    if depth > 0 {
        rayon::join(
            || build(lo, hi, centre, left_nodes, left_order, start, id + 1, depth - 1),
            || build(lo, hi, centre, right_nodes, right_order, start + mid, right_id, depth - 1),
        );
    } else {
        build(lo, hi, centre, left_nodes, left_order, start, id + 1, 0);
        build(lo, hi, centre, right_nodes, right_order, start + mid, right_id, 0);
    }
}

impl Tree {
    fn new(tris: &[Tri]) -> Tree {
        let lo: Vec<DVec3> = tris.iter().map(Tri::min).collect();
        let hi: Vec<DVec3> = tris.iter().map(Tri::max).collect();
        let mut order: Vec<u32> = (0..tris.len() as u32).collect();
        let mut nodes = Vec::new();
        if !tris.is_empty() {
            let centre: Vec<DVec3> = lo.iter().zip(&hi).map(|(a, b)| *a + *b).collect();
            let blank = Node { lo: DVec3::ZERO, hi: DVec3::ZERO, start: 0, count: 0, right: 0 };
            nodes = vec![blank; node_count(tris.len())];
            build(&lo, &hi, &centre, &mut nodes, &mut order, 0, 0, PAR_DEPTH);
        }
        Tree { nodes, order, lo, hi }
    }

    fn leaf(&self, node: &Node) -> &[u32] {
        &self.order[node.start as usize..(node.start + node.count) as usize]
    }

    /// Calls `f(i, j)` once for each unordered pair of distinct triangles of the subtree `id`
    /// whose boxes overlap, until `f` returns false.
    fn within(&self, id: u32, f: &mut impl FnMut(u32, u32) -> bool) -> bool {
        let node = self.nodes[id as usize];
        if node.count > 0 {
            let leaf = self.leaf(&node);
            for (k, &i) in leaf.iter().enumerate() {
                for &j in &leaf[k + 1..] {
                    let (i_, j_) = (i as usize, j as usize);
                    if boxes_overlap(self.lo[i_], self.hi[i_], self.lo[j_], self.hi[j_]) && !f(i, j) {
                        return false;
                    }
                }
            }
            return true;
        }
        self.within(id + 1, f) && self.within(node.right, f) && self.across(self, id + 1, node.right, f)
    }

    /// What `test(i, j, out)` pushes for every unordered pair of distinct triangles of the
    /// subtree `id` whose boxes overlap ([`Self::within`]), its two halves and the pairs
    /// across them in parallel down to `depth` levels.
    fn par_within<F>(&self, id: u32, depth: u32, test: &F) -> Vec<(u32, u32)>
    where
        F: Fn(u32, u32, &mut Vec<(u32, u32)>) + Sync,
    {
        let node = self.nodes[id as usize];
        if depth == 0 || node.count > 0 {
            let mut out = Vec::new();
            self.within(id, &mut |i, j| {
                test(i, j, &mut out);
                true
            });
            return out;
        }
        let (left, (right, across)) = rayon::join(
            || self.par_within(id + 1, depth - 1, test),
            || {
                rayon::join(
                    || self.par_within(node.right, depth - 1, test),
                    || self.par_across(id + 1, node.right, depth - 1, test),
                )
            },
        );
        [left, right, across].concat()
    }

    /// [`Self::across`] of the subtrees `a` and `b` of this tree, through `test` as
    /// [`Self::par_within`], the larger inner node's halves in parallel down to `depth` levels.
    fn par_across<F>(&self, a: u32, b: u32, depth: u32, test: &F) -> Vec<(u32, u32)>
    where
        F: Fn(u32, u32, &mut Vec<(u32, u32)>) + Sync,
    {
        let (na, nb) = (self.nodes[a as usize], self.nodes[b as usize]);
        if !boxes_overlap(na.lo, na.hi, nb.lo, nb.hi) {
            return Vec::new();
        }
        if depth == 0 || (na.count > 0 && nb.count > 0) {
            let mut out = Vec::new();
            self.across(self, a, b, &mut |i, j| {
                test(i, j, &mut out);
                true
            });
            return out;
        }
        let split_a = nb.count > 0 || (na.count == 0 && (na.hi - na.lo).element_sum() >= (nb.hi - nb.lo).element_sum());
        let (x, y) = if split_a {
            rayon::join(|| self.par_across(a + 1, b, depth - 1, test), || self.par_across(na.right, b, depth - 1, test))
        } else {
            rayon::join(|| self.par_across(a, b + 1, depth - 1, test), || self.par_across(a, nb.right, depth - 1, test))
        };
        [x, y].concat()
    }

    /// Pairs (triangle of `self`, triangle of `other`) with overlapping boxes.
    fn pairs_with(&self, other: &Tree, f: &mut impl FnMut(u32, u32) -> bool) {
        if !self.nodes.is_empty() && !other.nodes.is_empty() {
            self.across(other, 0, 0, f);
        }
    }

    /// Pairs between the subtree `a` of `self` and the subtree `b` of `other`.
    fn across(&self, other: &Tree, a: u32, b: u32, f: &mut impl FnMut(u32, u32) -> bool) -> bool {
        let (na, nb) = (self.nodes[a as usize], other.nodes[b as usize]);
        if !boxes_overlap(na.lo, na.hi, nb.lo, nb.hi) {
            return true;
        }
        match (na.count > 0, nb.count > 0) {
            (true, true) => {
                for &i in self.leaf(&na) {
                    let (lo, hi) = (self.lo[i as usize], self.hi[i as usize]);
                    for &j in other.leaf(&nb) {
                        if boxes_overlap(lo, hi, other.lo[j as usize], other.hi[j as usize]) && !f(i, j) {
                            return false;
                        }
                    }
                }
                true
            }
            // Descend the larger box (or the only inner node).
            (false, true) => self.across(other, a + 1, b, f) && self.across(other, na.right, b, f),
            (true, false) => self.across(other, a, b + 1, f) && self.across(other, a, nb.right, f),
            (false, false) => {
                let (sa, sb) = ((na.hi - na.lo).element_sum(), (nb.hi - nb.lo).element_sum());
                if sa >= sb {
                    self.across(other, a + 1, b, f) && self.across(other, na.right, b, f)
                } else {
                    self.across(other, a, b + 1, f) && self.across(other, a, nb.right, f)
                }
            }
        }
    }
}

/// Segment `pq` against the closed triangle `t`, given the sides `sp`, `sq` of `p`
/// and `q` relative to the triangle's plane (signs of `orient3d(t0, t1, t2, ·)`).
fn segment_meets_triangle(p: DVec3, q: DVec3, sp: i8, sq: i8, t: &[DVec3; 3]) -> bool {
    if sp * sq > 0 {
        return false;
    }
    if sp == 0 && sq == 0 {
        let Some(axis) = projection_axis(t) else {
            return false;
        };
        let (p2, q2) = (proj(p, axis), proj(q, axis));
        return coplanar_segment_meets_triangle(p2, q2, t.map(|v| proj(v, axis)));
    }
    // The segment meets the plane in one point; the line pq passes through the
    // closed triangle iff the three tetrahedra (p, q, edge) do not disagree in sign.
    let s = [o3(p, q, t[0], t[1]), o3(p, q, t[1], t[2]), o3(p, q, t[2], t[0])];
    !(s.contains(&1) && s.contains(&-1))
}

fn coplanar_triangles_intersect(t1: &[DVec3; 3], t2: &[DVec3; 3]) -> bool {
    let Some(axis) = projection_axis(t2).or_else(|| projection_axis(t1)) else {
        return false;
    };
    let a = t1.map(|v| proj(v, axis));
    let b = t2.map(|v| proj(v, axis));
    if o2(b[0], b[1], b[2]) == 0 || o2(a[0], a[1], a[2]) == 0 {
        return false; // a degenerate triangle: not classified
    }
    // An edge of t1 meeting t2 covers crossings and t1's vertices inside t2;
    // what is left is t2 lying wholly inside t1.
    (0..3).any(|k| coplanar_segment_meets_triangle(a[k], a[(k + 1) % 3], b)) || point_in_triangle_2d(b[0], a)
}

fn coplanar_segment_meets_triangle(p: Coord<f64>, q: Coord<f64>, t: [Coord<f64>; 3]) -> bool {
    point_in_triangle_2d(p, t)
        || point_in_triangle_2d(q, t)
        || (0..3).any(|k| segments_meet_2d(p, q, t[k], t[(k + 1) % 3]))
}

/// Closed-triangle containment, either orientation of `t`.
fn point_in_triangle_2d(p: Coord<f64>, t: [Coord<f64>; 3]) -> bool {
    let orientation = o2(t[0], t[1], t[2]);
    if orientation == 0 {
        return false;
    }
    (0..3).all(|k| o2(t[k], t[(k + 1) % 3], p) * orientation >= 0)
}

/// Whether the closed segments `pq` and `ab` share a point.
fn segments_meet_2d(p: Coord<f64>, q: Coord<f64>, a: Coord<f64>, b: Coord<f64>) -> bool {
    let (d1, d2) = (o2(a, b, p), o2(a, b, q));
    let (d3, d4) = (o2(p, q, a), o2(p, q, b));
    if d1 * d2 < 0 && d3 * d4 < 0 {
        return true;
    }
    (d1 == 0 && within_box(a, b, p))
        || (d2 == 0 && within_box(a, b, q))
        || (d3 == 0 && within_box(p, q, a))
        || (d4 == 0 && within_box(p, q, b))
}

/// For `r` collinear with `ab`: whether it lies on the closed segment.
fn within_box(a: Coord<f64>, b: Coord<f64>, r: Coord<f64>) -> bool {
    r.x >= a.x.min(b.x) && r.x <= a.x.max(b.x) && r.y >= a.y.min(b.y) && r.y <= a.y.max(b.y)
}

fn strictly_one_side(s: [i8; 3]) -> bool {
    (s[0] > 0 && s[1] > 0 && s[2] > 0) || (s[0] < 0 && s[1] < 0 && s[2] < 0)
}

/// A coordinate axis to drop so that the projected triangle keeps a non-zero
/// (exactly computed) area: for points exactly in the triangle's plane the
/// projection then preserves incidence and orientation (up to one global sign).
fn projection_axis(t: &[DVec3; 3]) -> Option<usize> {
    let n = (t[1] - t[0]).cross(t[2] - t[0]).abs();
    let first = if n.x >= n.y && n.x >= n.z {
        0
    } else if n.y >= n.z {
        1
    } else {
        2
    };
    [first, (first + 1) % 3, (first + 2) % 3]
        .into_iter()
        .find(|&axis| o2(proj(t[0], axis), proj(t[1], axis), proj(t[2], axis)) != 0)
}

#[inline]
fn proj(v: DVec3, drop_axis: usize) -> Coord<f64> {
    match drop_axis {
        0 => Coord { x: v.y, y: v.z },
        1 => Coord { x: v.z, y: v.x },
        _ => Coord { x: v.x, y: v.y },
    }
}

#[inline]
fn c3(v: DVec3) -> Coord3D<f64> {
    Coord3D { x: v.x, y: v.y, z: v.z }
}

/// Exact sign of `orient3d(a, b, c, d)` (positive when `d` lies below the plane of
/// `a, b, c` seen counter-clockwise from above).
#[inline]
fn o3(a: DVec3, b: DVec3, c: DVec3, d: DVec3) -> i8 {
    sign(orient3d(c3(a), c3(b), c3(c), c3(d)))
}

/// Exact sign of `orient2d(a, b, c)` (positive when counter-clockwise).
#[inline]
fn o2(a: Coord<f64>, b: Coord<f64>, c: Coord<f64>) -> i8 {
    sign(orient2d(a, b, c))
}

#[inline]
fn sign(x: f64) -> i8 {
    if x > 0.0 {
        1
    } else if x < 0.0 {
        -1
    } else {
        0
    }
}

#[cfg(test)]
mod tests;
