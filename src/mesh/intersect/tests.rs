use super::*;
use crate::mesh::shapes;
use glam::{DMat3, DVec3};

/// All pairs by brute force with the same neighbour rules: checks the broad phase.
fn brute_force(mesh: &TriMesh) -> Vec<(u32, u32)> {
    let n = mesh.triangles.len();
    let tris = triangles_of(mesh);
    let mut pairs = Vec::new();
    for i in 0..n {
        for j in i + 1..n {
            if triangles_intersect_in_mesh(mesh, &tris, i, j) {
                pairs.push((i as u32, j as u32));
            }
        }
    }
    pairs
}

fn sv(v: DVec3, a: DVec3, b: DVec3, c: DVec3, d: DVec3) -> bool {
    shared_vertex_pair_intersects(&Tri::new([v, a, b]), 0, &Tri::new([v, c, d]), 0)
}

fn fold(u: DVec3, w: DVec3, a: DVec3, b: DVec3) -> bool {
    shared_edge_pair_folds(&Tri::new([u, w, a]), 2, &Tri::new([u, w, b]), 2)
}

fn tt(t1: [DVec3; 3], t2: [DVec3; 3]) -> bool {
    triangles_intersect(&Tri::new(t1), &Tri::new(t2))
}

/// A small deterministic generator (xorshift64*), so tests need no crate.
struct Rng(u64);
impl Rng {
    fn next(&mut self) -> f64 {
        self.0 ^= self.0 >> 12;
        self.0 ^= self.0 << 25;
        self.0 ^= self.0 >> 27;
        (self.0.wrapping_mul(0x2545_f491_4f6c_dd1d) >> 11) as f64 / (1u64 << 53) as f64
    }
    fn point(&mut self) -> DVec3 {
        DVec3::new(self.next(), self.next(), self.next())
    }
}

fn tilted() -> DMat3 {
    DMat3::from_axis_angle(DVec3::new(0.3, -0.7, 0.5).normalize(), 0.83)
}

#[test]
fn closed_shapes_have_no_self_intersections() {
    let meshes = [
        shapes::icosphere(10.0, 3),
        shapes::torus(20.0, 6.0, 48, 24),
        shapes::dumbbell(10.0, 2.0, 4.0, 32),
        shapes::subdivided_cuboid(DVec3::ZERO, DVec3::new(10.0, 7.0, 3.0), 6),
        // Coplanar fans whose coordinates are rounded off their planes.
        shapes::subdivided_cuboid(DVec3::ZERO, DVec3::new(10.0, 7.0, 3.0), 6)
            .transformed(tilted(), DVec3::new(0.1, 0.2, 0.3)),
        shapes::cylinder(5.0, 12.0, 40).transformed(tilted(), DVec3::ZERO),
    ];
    for (k, m) in meshes.iter().enumerate() {
        assert_eq!(self_intersections(m), vec![], "shape {k}");
    }
}

#[test]
fn vertex_pushed_through_the_opposite_side_is_detected() {
    let mut m = shapes::icosphere(10.0, 2);
    m.positions[0] *= -1.4; // through the far side of the sphere
    let pairs = self_intersections(&m);
    assert!(!pairs.is_empty());
    assert_eq!(pairs, brute_force(&m));
    // Every reported pair involves a triangle moved by the push.
    for &(i, j) in &pairs {
        let moved = |t: u32| m.triangles[t as usize].contains(&0);
        assert!(moved(i) || moved(j), "pair ({i}, {j})");
    }
}

#[test]
fn broad_phase_finds_every_pair_of_two_interpenetrating_boxes() {
    let mut m = shapes::subdivided_cuboid(DVec3::ZERO, DVec3::splat(2.0), 2);
    m.append(&shapes::subdivided_cuboid(DVec3::new(1.1, 0.7, 1.3), DVec3::new(3.3, 2.9, 3.1), 2));
    let pairs = self_intersections(&m);
    assert!(!pairs.is_empty());
    assert_eq!(pairs, brute_force(&m));
}

#[test]
fn shared_vertex_neighbours_touch_only_at_the_vertex_unless_they_cross() {
    let v = DVec3::ZERO;
    let (a, b) = (DVec3::new(1.0, 0.0, 0.0), DVec3::new(0.0, 1.0, 0.0));
    // A fan neighbour in the same plane, on the other side: contact at v only.
    assert!(!sv(v, a, b, DVec3::new(-1.0, 0.0, 0.0), DVec3::new(0.0, -1.0, 0.0)));
    // Tilted out of the plane at v: contact at v only.
    assert!(!sv(v, a, b, DVec3::new(0.0, 0.0, 1.0), DVec3::new(-1.0, 0.0, 1.0)));
    // Coplanar and overlapping in angle: the interiors overlap.
    assert!(sv(v, a, b, DVec3::new(1.0, 1.0, 0.0), DVec3::new(-1.0, 1.0, 0.0)));
    // Crossing through t1's interior: an edge from v pierces nothing, but the
    // opposite edge cd passes through t1.
    assert!(sv(v, a, b, DVec3::new(0.3, 0.3, -1.0), DVec3::new(0.3, 0.3, 1.0)));
    // Piercing in the wedge between: t2 goes down through t1 from above.
    assert!(sv(v, a, b, DVec3::new(2.0, 2.0, -1.0), DVec3::new(-0.5, -0.5, 1.0)));
}

#[test]
fn shared_edge_neighbours_meet_beyond_the_edge_only_when_folded() {
    let (u, w) = (DVec3::ZERO, DVec3::new(1.0, 0.0, 0.0));
    let a = DVec3::new(0.3, 1.0, 0.0);
    assert!(!fold(u, w, a, DVec3::new(0.5, -1.0, 0.0))); // flat
    assert!(!fold(u, w, a, DVec3::new(0.5, 1.0, 1e-12))); // a thin dihedral
    assert!(fold(u, w, a, DVec3::new(0.8, 0.2, 0.0))); // folded over
}

#[test]
fn folded_neighbours_in_a_mesh_are_reported() {
    // A flat square of two triangles, then the second folded onto the first.
    let mut m = TriMesh::new(
        vec![DVec3::ZERO, DVec3::new(1.0, 0.0, 0.0), DVec3::new(1.0, 1.0, 0.0), DVec3::new(0.0, 1.0, 0.0)],
        vec![[0, 1, 2], [0, 2, 3]],
    );
    assert!(self_intersections(&m).is_empty());
    m.positions[3] = DVec3::new(0.7, 0.2, 0.0);
    assert_eq!(self_intersections(&m), vec![(0, 1)]);
}

/// Random triangle pairs against parry's GJK distance, away from tangency.
#[test]
fn triangle_test_agrees_with_gjk_distance() {
    use parry3d_f64::math::Pose;
    use parry3d_f64::query;
    use parry3d_f64::shape::Triangle;
    let mut rng = Rng(0x9e37_79b9_7f4a_7c15);
    let (mut hits, mut misses) = (0, 0);
    for _ in 0..4000 {
        let t1 = [rng.point(), rng.point(), rng.point()];
        let t2 = [rng.point(), rng.point(), rng.point()].map(|p| p * 0.8 + DVec3::splat(0.3));
        let d = query::distance(
            &Pose::IDENTITY,
            &Triangle::new(t1[0], t1[1], t1[2]),
            &Pose::IDENTITY,
            &Triangle::new(t2[0], t2[1], t2[2]),
        )
        .unwrap()
        .distance;
        if d > 1e-9 && d < 1e-6 {
            continue; // too close to tangency for GJK's tolerance
        }
        let expected = d <= 1e-9;
        assert_eq!(tt(t1, t2), expected, "{t1:?} {t2:?} d = {d}");
        assert_eq!(tt(t2, t1), expected);
        if expected {
            hits += 1
        } else {
            misses += 1
        }
    }
    assert!(hits > 200 && misses > 200, "{hits} {misses}");
}

#[test]
fn coplanar_triangles() {
    let flat = |a: (f64, f64), b: (f64, f64), c: (f64, f64)| [a, b, c].map(|(x, y)| DVec3::new(x, y, 2.0));
    // Nested, overlapping, touching at a vertex, disjoint (in an exact plane z = 2).
    let big = flat((0.0, 0.0), (4.0, 0.0), (0.0, 4.0));
    assert!(tt(big, flat((0.5, 0.5), (1.0, 0.5), (0.5, 1.0))));
    assert!(tt(flat((0.5, 0.5), (1.0, 0.5), (0.5, 1.0)), big));
    assert!(tt(big, flat((3.0, -1.0), (3.0, 3.0), (5.0, 1.0))));
    assert!(tt(big, flat((4.0, 0.0), (5.0, 0.0), (5.0, 1.0))));
    assert!(!tt(big, flat((4.1, 0.0), (5.0, 0.0), (5.0, 1.0))));
    assert!(!tt(big, flat((2.1, 2.1), (5.0, 2.0), (2.0, 5.0))));
}

#[test]
fn meshes_intersect_tells_crossing_from_nested_and_disjoint() {
    let outer = shapes::icosphere(10.0, 3);
    let inner = shapes::icosphere(6.0, 2).reversed();
    assert!(!meshes_intersect(&outer, &inner)); // a void inside the body
    let off_centre = inner.transformed(DMat3::IDENTITY, DVec3::new(5.0, 0.0, 0.0));
    assert!(meshes_intersect(&outer, &off_centre)); // a void crossing the surface
    let far = inner.transformed(DMat3::IDENTITY, DVec3::new(30.0, 0.0, 0.0));
    assert!(!meshes_intersect(&outer, &far));
}

/// The filtered side test returns exactly the sign of the adaptive predicate,
/// also for points on or within rounding distance of the plane.
#[test]
fn filtered_side_test_is_exact() {
    let mut rng = Rng(12345);
    for _ in 0..2000 {
        let t = Tri::new([rng.point(), rng.point(), rng.point()].map(|p| p * 50.0));
        let (u, v) = (rng.next(), rng.next());
        let on_plane = t.p[0] + u * (t.p[1] - t.p[0]) + v * (t.p[2] - t.p[0]);
        let normal = t.n.normalize();
        for q in [
            rng.point() * 50.0,
            on_plane,
            on_plane + 1e-13 * normal,
            on_plane - 1e-15 * normal,
            t.p[1],
            (t.p[0] + t.p[2]) * 0.5,
        ] {
            assert_eq!(t.side(q), o3(t.p[0], t.p[1], t.p[2], q));
        }
    }
}

/// The tree reports exactly the pairs whose boxes overlap, each once.
#[test]
fn tree_pairs_are_the_overlapping_boxes() {
    let mut rng = Rng(777);
    let soup = |rng: &mut Rng, n: usize, scale: f64| -> Vec<Tri> {
        (0..n)
            .map(|_| {
                let c = rng.point() * 10.0;
                Tri::new([rng.point(), rng.point(), rng.point()].map(|p| c + p * scale))
            })
            .collect()
    };
    let a = soup(&mut rng, 300, 1.0);
    let b = soup(&mut rng, 200, 2.0);
    let overlap = |s: &Tri, t: &Tri| boxes_overlap(s.min(), s.max(), t.min(), t.max());
    let mut expected = Vec::new();
    for i in 0..a.len() {
        for j in i + 1..a.len() {
            if overlap(&a[i], &a[j]) {
                expected.push((i as u32, j as u32));
            }
        }
    }
    // On one thread and split over subtrees in parallel (down to every level of this tree).
    let tree = Tree::new(&a);
    for depth in [0, 3, PAR_DEPTH, 64] {
        let mut got = tree.par_within(0, depth, &|i, j, out: &mut Vec<(u32, u32)>| out.push((i.min(j), i.max(j))));
        got.sort_unstable();
        assert_eq!(got, expected, "split {depth} levels deep");
    }
    let mut expected = Vec::new();
    for (i, s) in a.iter().enumerate() {
        for (j, t) in b.iter().enumerate() {
            if overlap(s, t) {
                expected.push((i as u32, j as u32));
            }
        }
    }
    let mut got = Vec::new();
    Tree::new(&a).pairs_with(&Tree::new(&b), &mut |i, j| {
        got.push((i, j));
        true
    });
    got.sort_unstable();
    assert!(!expected.is_empty());
    assert_eq!(got, expected);
}
