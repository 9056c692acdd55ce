use super::*;
use crate::error::MeshDefect;
use crate::mesh::shapes;
use crate::mesh::topology::closed_components;

fn edge_stats(m: &TriMesh) -> (f64, f64, f64) {
    let mut lens = Vec::new();
    for t in &m.triangles {
        for k in 0..3 {
            let (a, b) = (t[k], t[(k + 1) % 3]);
            if a < b {
                lens.push(m.positions[a as usize].distance(m.positions[b as usize]));
            }
        }
    }
    let mean = lens.iter().sum::<f64>() / lens.len() as f64;
    let min = lens.iter().cloned().fold(f64::INFINITY, f64::min);
    let max = lens.iter().cloned().fold(0.0, f64::max);
    (min, mean, max)
}

fn min_quality(m: &TriMesh) -> f64 {
    (0..m.triangles.len())
        .map(|t| {
            let [a, b, c] = m.corners(t);
            triangle_quality(a, b, c)
        })
        .fold(1.0, f64::min)
}

/// Remeshing an icosphere of radius 20 to L = 1.5 keeps it closed, manifold and
/// genus 0, brings edge lengths into [4/5 L, 4/3 L] on average, keeps the volume
/// (relative change < 1e-3; the operations are designed to keep it exactly) and the
/// shape (every vertex within the input polyhedron's sagitta of the sphere).
#[test]
fn icosphere_remesh_keeps_volume_and_shape() {
    for level in [3, 4] {
        let s = shapes::icosphere(20.0, level);
        let l = 1.5;
        let (r, st) = remesh(&s, &RemeshOptions::new(l)).unwrap();
        let t = closed_components(&r).expect("valid closed mesh");
        assert_eq!(t.len(), 1);
        assert_eq!(t[0].euler, 2);
        let dv = (st.volume_after - st.volume_before).abs() / st.volume_before;
        let (emin, emean, emax) = edge_stats(&r);
        let dev = r.positions.iter().map(|p| (p.length() - 20.0).abs()).fold(0.0, f64::max);
        let q = min_quality(&r);
        eprintln!(
            "level {level}: {} -> {} vertices, dV/V = {dv:.2e}, edges [{emin:.3}, {emean:.3}, {emax:.3}], \
             max |r-20| = {dev:.4}, min quality {q:.3}, {st:?}",
            s.positions.len(),
            r.positions.len()
        );
        assert!(dv < 1e-3, "relative volume change {dv}");
        assert!(dv < 1e-9, "volume-preserving operations drifted: {dv}");
        assert!(emax <= 4.0 / 3.0 * l + 1e-9);
        assert!(emean > 0.8 * l && emean < 4.0 / 3.0 * l);
        assert!(emin > 0.25 * l);
        // Vertices stay near the input polyhedron: within its largest sagitta
        // (distance of a face centroid below the sphere) plus a small margin.
        let sag = (0..s.triangles.len())
            .map(|t| {
                let [a, b, c] = s.corners(t);
                20.0 - ((a + b + c) / 3.0).length()
            })
            .fold(0.0, f64::max);
        assert!(dev < 1.5 * sag + 0.01, "max radial deviation {dev}, sagitta {sag}");
        assert!(q > 0.3, "min triangle quality {q}");
    }
}

/// A pocket smaller than the volume threshold is removed and counted; an
/// inside-out shell is removed; the rest is kept.
#[test]
fn tiny_and_inverted_components_are_removed() {
    let mut m = shapes::icosphere(10.0, 3);
    let mut tiny = shapes::icosphere(0.4, 1);
    tiny.translate(DVec3::new(30.0, 0.0, 0.0));
    m.append(&tiny);
    let mut inv = shapes::icosphere(3.0, 2).reversed();
    inv.translate(DVec3::new(-30.0, 0.0, 0.0));
    m.append(&inv);
    let (r, st) = remesh(&m, &RemeshOptions::new(1.0)).unwrap();
    assert_eq!(st.components_removed, 2);
    let t = closed_components(&r).expect("valid closed mesh");
    assert_eq!(t.len(), 1);
    assert!((r.signed_volume() - shapes::icosphere(10.0, 3).signed_volume()).abs() < 1e-6);
}

/// A plate thinner than the target edge, so that its two faces are within reach
/// of each other's operations, is remeshed without them passing through each
/// other; and a vertex is not moved through the opposite face.
#[test]
fn thin_plate_stays_intersection_free() {
    // A flat plate and a lens with a knife-edge rim (an ellipsoid 0.4 thick).
    let cases = [
        shapes::subdivided_cuboid(DVec3::ZERO, DVec3::new(12.0, 12.0, 0.15), 30),
        shapes::ellipsoid(DVec3::new(8.0, 6.0, 0.2), 4),
        shapes::ellipsoid(DVec3::new(8.0, 6.0, 0.1), 5),
    ];
    for (k, m) in cases.iter().enumerate() {
        let (r, st) = remesh(m, &RemeshOptions { min_component_volume: 0.0, ..RemeshOptions::new(1.0) }).unwrap();
        closed_components(&r).expect("valid closed mesh");
        let x = crate::mesh::intersect::self_intersections(&r).len();
        eprintln!("case {k}: {x} intersections, {st:?}");
        assert_eq!(x, 0, "case {k}: {st:?}");
    }
    let m = shapes::subdivided_cuboid(DVec3::ZERO, DVec3::new(4.0, 4.0, 0.2), 4);
    let top = m.positions.iter().position(|p| p.z == 0.2 && p.x == 2.0 && p.y == 2.0).unwrap();
    let mut targets = vec![None; m.positions.len()];
    targets[top] = Some(DVec3::new(2.0, 2.0, -0.1));
    let (moved, left) = guarded_moves(&m, &targets, 1.0, 0.0).unwrap();
    assert_eq!(left, vec![top as u32]);
    assert_eq!(moved.positions[top], m.positions[top]);
    targets[top] = Some(DVec3::new(2.0, 2.0, 0.15));
    let (moved, left) = guarded_moves(&m, &targets, 1.0, 0.0).unwrap();
    assert!(left.is_empty());
    assert_eq!(moved.positions[top].z, 0.15);
}

/// The moves as the remesher's guard over the whole mesh makes them (the half-edge mesh,
/// every vertex flagged, every face near another part filed): a reference for
/// [`guarded_moves`], which looks only where the moves are.
fn moves_guarded_over_the_whole_mesh(
    mesh: &TriMesh,
    targets: &[Option<DVec3>],
    l: f64,
    min_edge: f64,
) -> (TriMesh, Vec<u32>) {
    let mut m = Remesher::new(HalfEdgeMesh::from_trimesh(mesh).unwrap());
    m.mark_thin(mesh, THIN_DISTANCE * l);
    m.rebuild_hash();
    let (mut left, mut buf, mut cand) = (Vec::new(), Vec::new(), Vec::new());
    for (v, t) in targets.iter().enumerate() {
        let Some(x) = *t else { continue };
        let v = VertexId(v as u32);
        m.mesh.ring(v, &mut buf);
        let flips = buf.iter().any(|&o| {
            let vs = m.mesh.face_vertices(o);
            let old = vs.map(|w| m.mesh.pos[w]);
            let new = vs.map(|w| if w == v { x } else { m.mesh.pos[w] });
            let shortens = min_edge > 0.0
                && vs.iter().filter(|&&w| w != v).any(|&w| {
                    let p = m.mesh.pos[w];
                    x.distance(p) < min_edge && x.distance(p) < m.mesh.pos[v].distance(p)
                });
            shortens || (new[1] - new[0]).cross(new[2] - new[0]).dot((old[1] - old[0]).cross(old[2] - old[0])) <= 0.0
        });
        let crosses = !flips && m.guarded(&[v]) && {
            let (tris, faces) = m.fan_moved(v, x, &mut buf);
            m.would_intersect(&tris, &faces, &mut cand)
        };
        if flips || crosses {
            left.push(v.0);
        } else {
            m.mesh.pos[v] = x;
            m.touch_vertex(v, &mut buf);
        }
    }
    let positions = (0..mesh.positions.len()).map(|v| m.mesh.pos[VertexId(v as u32)]).collect();
    (TriMesh { positions, triangles: mesh.triangles.clone() }, left)
}

/// Random moves of the vertices of thin shapes (a plate thinner than L, a lens with a
/// knife-edge rim, a folded sheet) across their other side: [`guarded_moves`] moves and
/// refuses exactly what the guard over the whole mesh does, bit for bit, and leaves no two
/// faces intersecting (`intersect::self_intersections`, exact predicates) where there
/// were none.
#[test]
fn guarded_moves_look_only_near_the_moves_and_refuse_what_the_whole_guard_refuses() {
    let cases = [
        shapes::subdivided_cuboid(DVec3::ZERO, DVec3::new(12.0, 12.0, 0.3), 24),
        shapes::ellipsoid(DVec3::new(8.0, 6.0, 0.3), 4),
        shapes::torus(6.0, 0.6, 40, 8),
    ];
    let mut seed = 5u64;
    let mut rand = move || {
        seed = seed.wrapping_mul(6364136223846793005).wrapping_add(1442695040888963407);
        (seed >> 11) as f64 / (1u64 << 53) as f64
    };
    let (mut refused, mut made) = (0, 0);
    for (k, mesh) in cases.iter().enumerate() {
        assert!(crate::mesh::intersect::self_intersections(mesh).is_empty(), "case {k} starts crossed");
        let normals = mesh.vertex_normals();
        for (fraction, min_edge) in [(0.02, 0.0), (0.3, 0.0), (0.3, 0.2), (1.0, 0.0)] {
            let targets: Vec<Option<DVec3>> = (0..mesh.positions.len())
                .map(|v| {
                    (rand() < fraction).then(|| {
                        // Into the sheet by up to its thickness and more, and a little sideways.
                        let side = DVec3::new(rand() - 0.5, rand() - 0.5, rand() - 0.5) * 0.6;
                        mesh.positions[v] - normals[v] * (1.2 * rand()) + side
                    })
                })
                .collect();
            let (fast, fast_left) = guarded_moves(mesh, &targets, 1.0, min_edge).unwrap();
            let (whole, whole_left) = moves_guarded_over_the_whole_mesh(mesh, &targets, 1.0, min_edge);
            let differ =
                |a: &[u32], b: &[u32]| a.iter().zip(b).position(|(x, y)| x != y).unwrap_or(a.len().min(b.len()));
            assert!(
                fast_left == whole_left,
                "case {k}, {fraction} moved: {} refused against {} over the whole mesh, first difference at {}",
                fast_left.len(),
                whole_left.len(),
                differ(&fast_left, &whole_left)
            );
            assert!(fast.positions == whole.positions, "case {k}, {fraction} moved: moved differently");
            let crossed = crate::mesh::intersect::self_intersections(&fast);
            assert!(crossed.is_empty(), "case {k}, {fraction} moved: {} pairs of faces cross", crossed.len());
            refused += fast_left.len();
            made += targets.iter().filter(|t| t.is_some()).count() - fast_left.len();
        }
    }
    // Both outcomes occur often enough for the comparison to mean something.
    assert!(refused > 100 && made > 100, "refused {refused}, made {made}");
}

/// Non-manifold or open input is refused with a typed error, never a panic.
#[test]
fn bad_input_is_an_error() {
    let mut open = shapes::icosphere(1.0, 1);
    open.triangles.pop();
    assert!(matches!(
        remesh(&open, &RemeshOptions::new(0.3)),
        Err(KeelError::InvalidMesh { defect: MeshDefect::NotClosed { .. }, .. })
    ));
    let mut flipped = shapes::icosphere(1.0, 1);
    flipped.triangles[3].swap(0, 1);
    assert!(remesh(&flipped, &RemeshOptions::new(0.3)).is_err());
    assert!(remesh(&TriMesh::default(), &RemeshOptions::new(0.3)).is_err());
    assert!(remesh(&shapes::icosphere(1.0, 1), &RemeshOptions::new(0.0)).is_err());
    // Moves: an empty mesh, a non-finite target or vertex, an index out of range.
    let s = shapes::icosphere(1.0, 1);
    let mut targets = vec![None; s.positions.len()];
    assert!(guarded_moves(&TriMesh::default(), &targets, 0.3, 0.0).is_err());
    targets[0] = Some(DVec3::new(f64::NAN, 0.0, 0.0));
    assert!(matches!(
        guarded_moves(&s, &targets, 0.3, 0.0),
        Err(KeelError::InvalidMesh { defect: MeshDefect::NonFiniteCoordinates { count: 1 }, .. })
    ));
    targets[0] = Some(DVec3::ZERO);
    let mut far = s.clone();
    far.positions[1].x = f64::INFINITY;
    assert!(guarded_moves(&far, &targets, 0.3, 0.0).is_err());
    let mut out_of_range = s.clone();
    out_of_range.triangles[0][0] = 1000;
    assert!(matches!(
        guarded_moves(&out_of_range, &targets, 0.3, 0.0),
        Err(KeelError::InvalidMesh { defect: MeshDefect::IndexOutOfRange { .. }, .. })
    ));
}

/// Coarse and fine inputs of other shapes: a box (sharp edges), a torus (genus 1)
/// and a thin ellipsoid all stay valid with their volume.
#[test]
fn other_shapes_stay_valid() {
    let cases = [
        (shapes::subdivided_cuboid(DVec3::ZERO, DVec3::new(10.0, 6.0, 4.0), 2), 1.0, 2),
        (shapes::torus(10.0, 3.0, 48, 16), 1.2, 0),
        (shapes::ellipsoid(DVec3::new(15.0, 5.0, 2.0), 3), 0.8, 2),
    ];
    for (m, l, euler) in cases {
        let (r, st) = remesh(&m, &RemeshOptions::new(l)).unwrap();
        let t = closed_components(&r).expect("valid closed mesh");
        assert_eq!(t.len(), 1);
        assert_eq!(t[0].euler, euler);
        let dv = (st.volume_after - st.volume_before).abs() / st.volume_before;
        let (emin, emean, emax) = edge_stats(&r);
        eprintln!("dV/V {dv:.2e}, edges [{emin:.3} {emean:.3} {emax:.3}] L={l}, q {:.3}, {st:?}", min_quality(&r));
        assert!(dv < 1e-9);
        assert!(emax <= 4.0 / 3.0 * l + 1e-9);
    }
}

/// A collapse refused on its fans and met again in a later sweep, with nothing near it
/// changed since, is refused without being tried: the remesher makes the same mesh, bit for
/// bit, as when it tries every one again. Raw extractions, where most short edges are
/// refused at first: two balls a fraction of L apart (their facing sides guarded), and a lens
/// thinner than L.
#[test]
fn collapses_refused_with_nothing_changed_are_not_tried_again() {
    use crate::mesh::grid::Grid;
    use crate::mesh::isosurface::marching_cubes;
    use crate::mesh::Aabb;
    let l = 1.0;
    let balls = |p: DVec3| {
        let a = 3.0 - (p - DVec3::new(-3.15, 0.0, 0.0)).length();
        let b = 3.0 - (p - DVec3::new(3.15, 0.0, 0.0)).length();
        a.max(b)
    };
    let lens = |p: DVec3| 1.0 - (p / DVec3::new(5.0, 4.0, 0.35)).length();
    type Field<'a> = &'a dyn Fn(DVec3) -> f64;
    let cases: [(&str, Field, f64); 2] = [("balls", &balls, 6.5), ("lens", &lens, 5.5)];
    for (name, f, half) in cases {
        let grid = Grid::covering(Aabb { min: DVec3::splat(-half), max: DVec3::splat(half) }, 0.23, 2).unwrap();
        let vals: Vec<f64> = (0..grid.len()).map(|i| f(grid.point_of(i))).collect();
        let raw = marching_cubes(&grid, &vals).unwrap();
        let opts = RemeshOptions { iterations: 3, min_component_volume: 0.0, ..RemeshOptions::new(l) };
        let (skipping, st) = remesh(&raw, &opts).unwrap();
        let mut every = Remesher::new(HalfEdgeMesh::from_trimesh(&raw).unwrap());
        every.skip_refused = false;
        let (reference, st_every) = remesh_with(every, &raw, &opts).unwrap();
        eprintln!("{name}: {} raw vertices; {st:?}", raw.positions.len());
        assert!(st.refused_untried > 100, "{name}: too few refusals skipped to test anything: {st:?}");
        assert_eq!(st_every.refused_untried, 0);
        assert_eq!(RemeshStats { refused_untried: 0, ..st }, st_every, "{name}");
        assert_eq!(skipping.triangles, reference.triangles, "{name}");
        assert_eq!(skipping.positions, reference.positions, "{name}");
    }
}

/// Frozen vertices stay: an icosphere of radius 20 (level 4, edges about 1.3) re-meshed to
/// L = 0.8 with its lower half frozen keeps every frozen vertex at its very position and every
/// face of three frozen vertices, and re-meshes the upper half (its edges split into the band,
/// its vertices more than doubled), closed, genus 0, the volume kept; without the flags the
/// lower half changes too, so the flags are what keeps it.
#[test]
fn frozen_vertices_and_their_faces_come_out_as_they_went_in() {
    let s = shapes::icosphere(20.0, 4);
    let l = 0.8;
    let frozen: Vec<bool> = s.positions.iter().map(|p| p.z < 0.0).collect();
    let opts = RemeshOptions { iterations: 3, frozen: Some(frozen.clone()), ..RemeshOptions::new(l) };
    let (r, st) = remesh(&s, &opts).unwrap();
    let t = closed_components(&r).expect("valid closed mesh");
    assert_eq!((t.len(), t[0].euler), (1, 2));
    assert!((st.volume_after - st.volume_before).abs() < 1e-9 * st.volume_before);
    let bits = crate::mesh::hash::position_bits;
    let faces = |m: &TriMesh| -> std::collections::HashSet<[[u64; 3]; 3]> {
        m.triangles
            .iter()
            .map(|t| {
                // Rotated to start at the smallest corner, so that the same face compares equal.
                let c = t.map(|v| bits(m.positions[v as usize]));
                let k = (0..3).min_by_key(|&k| c[k]).unwrap();
                [c[k], c[(k + 1) % 3], c[(k + 2) % 3]]
            })
            .collect()
    };
    let out_pos: std::collections::HashSet<[u64; 3]> = r.positions.iter().map(|&p| bits(p)).collect();
    let moved = s.positions.iter().zip(&frozen).filter(|(p, &f)| f && !out_pos.contains(&bits(**p))).count();
    assert_eq!(moved, 0, "{moved} frozen vertices moved");
    let out_faces = faces(&r);
    let all_frozen: Vec<[[u64; 3]; 3]> = faces(&TriMesh {
        positions: s.positions.clone(),
        triangles: s.triangles.iter().copied().filter(|t| t.iter().all(|&v| frozen[v as usize])).collect(),
    })
    .into_iter()
    .collect();
    assert!(all_frozen.len() > 1000);
    let lost = all_frozen.iter().filter(|f| !out_faces.contains(*f)).count();
    assert_eq!(lost, 0, "{lost} faces of frozen vertices changed");
    // The upper half is re-meshed: its edges (away from the frozen rim) are within the band.
    let (mut up_max, mut up_n) = (0.0f64, 0);
    for t in &r.triangles {
        let c = t.map(|v| r.positions[v as usize]);
        if c.iter().all(|p| p.z > 4.0) {
            up_n += 1;
            for k in 0..3 {
                up_max = up_max.max(c[k].distance(c[(k + 1) % 3]));
            }
        }
    }
    assert!(up_max <= 4.0 / 3.0 * l + 1e-9, "longest edge {up_max} of the upper half");
    let upper = |m: &TriMesh| m.positions.iter().filter(|p| p.z > 4.0).count();
    assert!(upper(&r) > 2 * upper(&s), "upper half: {} -> {} vertices", upper(&s), upper(&r));
    assert!(up_n > 1000);
    // Without the flags, the lower half is re-meshed as well.
    let (free, _) = remesh(&s, &RemeshOptions { iterations: 3, ..RemeshOptions::new(l) }).unwrap();
    let kept = faces(&free);
    assert!(all_frozen.iter().filter(|f| kept.contains(*f)).count() < all_frozen.len() / 10);
}

/// Frozen flags of the wrong length are refused.
#[test]
fn frozen_flags_of_the_wrong_length_are_refused() {
    let s = shapes::icosphere(20.0, 2);
    let opts = RemeshOptions { frozen: Some(vec![false; 3]), ..RemeshOptions::new(2.0) };
    assert!(matches!(remesh(&s, &opts), Err(KeelError::InvalidArgument(_))));
}
