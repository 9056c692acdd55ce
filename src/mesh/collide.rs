//! Discrete collision detection on one closed mesh: vertex–triangle proximity
//! between non-adjacent elements and edges crossing triangles, with the bucket grid of
//! triangle boxes ([`SpatialGrid`]) as the broad phase.

use crate::mesh::distance::{closest_point_triangle, segment_crosses_triangle};
use crate::mesh::spatial::SpatialGrid;
use crate::mesh::TriMesh;
use glam::DVec3;

/// What kind of contact was found.
#[derive(Clone, Copy, Debug, PartialEq)]
pub enum CollisionKind {
    /// A vertex lies within the proximity distance of a triangle it is not part of.
    /// `through_material` is true when the triangle lies on the vertex's outer side
    /// (along its normal, i.e. across material: two parts of the void about to touch)
    /// and false when it lies behind it (across void: a void neck about to pinch).
    Proximity { vertex: u32, triangle: u32, distance: f64, through_material: bool },
    /// An edge passes through a triangle that shares no vertex with it.
    Crossing { edge: [u32; 2], triangle: u32 },
}

/// A contact and where it is (mm).
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Collision {
    pub kind: CollisionKind,
    pub point: DVec3,
}

/// Finds vertex–triangle pairs closer than `delta` (mm) whose triangle touches
/// neither the vertex nor its neighbours, and, if `crossings`, edges crossing triangles that share no
/// vertex with them (a fast floating-point test; the exact test of every kind of
/// intersection, folds of neighbours included, is
/// [`crate::mesh::intersect::self_intersections`]). `normals` are the vertex
/// normals (pointing out of the void). At most `limit` contacts are returned.
pub fn detect(mesh: &TriMesh, normals: &[DVec3], delta: f64, limit: usize, crossings: bool) -> Vec<Collision> {
    let mut out: Vec<Collision> = Vec::new();
    if mesh.triangles.is_empty() {
        return out;
    }
    let mean_edge = {
        let mut s = 0.0;
        for t in 0..mesh.triangles.len() {
            let [a, b, c] = mesh.corners(t);
            s += a.distance(b) + b.distance(c) + c.distance(a);
        }
        s / (3 * mesh.triangles.len()) as f64
    };
    let grid = SpatialGrid::of_triangles(mesh, mean_edge.max(delta), delta);
    // Per triangle: unit normal, plane offset and box, for cheap rejections.
    struct Tri {
        n: DVec3,
        d: f64,
        lo: DVec3,
        hi: DVec3,
    }
    let tris: Vec<Tri> = (0..mesh.triangles.len())
        .map(|t| {
            let [a, b, c] = mesh.corners(t);
            let n = (b - a).cross(c - a).normalize_or_zero();
            Tri { n, d: n.dot(a), lo: a.min(b).min(c), hi: a.max(b).max(c) }
        })
        .collect();
    let fans = crate::mesh::topology::VertexFaces::of(mesh);
    // Proximity: each vertex against the triangles of its cell, except those touching
    // its one-ring, the vertices of its faces (a sharp rim or crease brings those close by
    // construction). Vertices run in parallel, gathered in vertex order (the first `limit`
    // are those a scan finds).
    use rayon::prelude::*;
    let tris_ref = &tris;
    out = (0..mesh.positions.len())
        .into_par_iter()
        .flat_map_iter(|v| {
            let p = mesh.positions[v];
            let fan = fans.at(v);
            let neighbour = move |w: u32| fan.iter().any(|&f| mesh.triangles[f as usize].contains(&w));
            grid.at(p).iter().filter_map(move |&t| {
                let tr = &tris_ref[t as usize];
                if (tr.n.dot(p) - tr.d).abs() >= delta
                    || p.cmplt(tr.lo - DVec3::splat(delta)).any()
                    || p.cmpgt(tr.hi + DVec3::splat(delta)).any()
                {
                    return None;
                }
                let tri = mesh.triangles[t as usize];
                if tri.iter().any(|&w| neighbour(w)) {
                    return None;
                }
                let [a, b, cc] = mesh.corners(t as usize);
                let q = closest_point_triangle(p, a, b, cc);
                let d = q.distance(p);
                (d < delta).then(|| {
                    let through_material = (q - p).dot(normals.get(v).copied().unwrap_or(DVec3::ZERO)) > 0.0;
                    Collision {
                        kind: CollisionKind::Proximity { vertex: v as u32, triangle: t, distance: d, through_material },
                        point: 0.5 * (p + q),
                    }
                })
            })
        })
        .collect();
    if out.len() >= limit {
        out.truncate(limit);
        return out;
    }
    if !crossings {
        return out;
    }
    // Crossings: each edge once against the triangles of the cells its box overlaps.
    let mut cand = Vec::new();
    for tri in &mesh.triangles {
        for k in 0..3 {
            let (u, w) = (tri[k], tri[(k + 1) % 3]);
            if u > w {
                continue; // the other triangle at this edge visits it
            }
            let (p, q) = (mesh.positions[u as usize], mesh.positions[w as usize]);
            let (lo, hi) = (p.min(q), p.max(q));
            grid.query(lo, hi, &mut cand);
            for &t in &cand {
                let tr = &tris[t as usize];
                if hi.cmplt(tr.lo).any() || lo.cmpgt(tr.hi).any() {
                    continue;
                }
                let (sp, sq) = (tr.n.dot(p) - tr.d, tr.n.dot(q) - tr.d);
                if (sp > 0.0 && sq > 0.0) || (sp < 0.0 && sq < 0.0) {
                    continue;
                }
                let other = mesh.triangles[t as usize];
                if other.contains(&u) || other.contains(&w) {
                    continue;
                }
                let [a, b, cc] = mesh.corners(t as usize);
                if let Some(x) = segment_crosses_triangle(p, q, a, b, cc) {
                    out.push(Collision { kind: CollisionKind::Crossing { edge: [u, w], triangle: t }, point: x });
                    if out.len() >= limit {
                        return out;
                    }
                }
            }
        }
    }
    out
}

/// For every vertex, whether a triangle not containing it lies within `dist` (mm)
/// and faces another way (its normal at more than 60° from the vertex normal):
/// the vertex is near another part of the surface (across a thin sheet, a rim or
/// a narrow gap), not merely near its own neighbourhood on a smooth sheet.
pub fn near_other_parts(mesh: &TriMesh, normals: &[DVec3], dist: f64) -> Vec<bool> {
    let mut out = vec![false; mesh.positions.len()];
    if mesh.triangles.is_empty() || !(dist > 0.0) {
        return out;
    }
    // Cells of 2·dist: a triangle grown by dist spans about two per axis instead of
    // four, which halves the time on a void at its target edge length; the larger
    // candidate lists cost less than the saved entries.
    let grid = SpatialGrid::of_triangles(mesh, 2.0 * dist, dist);
    // Unit normals, then boxes grown by `dist`: cheap rejections before the exact
    // distance (most candidates face the vertex's way; the normals alone stay in cache).
    use rayon::prelude::*;
    let units: Vec<DVec3> =
        (0..mesh.triangles.len()).into_par_iter().map(|t| mesh.triangle_cross(t).normalize_or_zero()).collect();
    let boxes: Vec<(DVec3, DVec3)> = (0..mesh.triangles.len())
        .into_par_iter()
        .map(|t| {
            let [a, b, c] = mesh.corners(t);
            (a.min(b).min(c) - DVec3::splat(dist), a.max(b).max(c) + DVec3::splat(dist))
        })
        .collect();
    // Each vertex on its own, in parallel.
    out.par_iter_mut().enumerate().for_each(|(v, flag)| {
        let nv = normals.get(v).copied().unwrap_or(DVec3::ZERO);
        *flag = faces_another_way(mesh, v as u32, nv, dist, grid.at(mesh.positions[v]), |t| units[t], |t| boxes[t]);
    });
    out
}

/// [`near_other_parts`] at the vertices `which` only (in that order), with its vertex
/// normals given by `normal`: each vertex against the triangles near it, found through a
/// grid of just those (`candidates` must hold every triangle within `dist` of each vertex,
/// and may hold more). The same flags, at a cost that follows the vertices asked for.
pub(crate) fn near_other_parts_of(
    mesh: &TriMesh,
    normal: impl Fn(u32) -> DVec3 + Sync,
    dist: f64,
    which: &[u32],
    candidates: &[u32],
) -> Vec<bool> {
    if which.is_empty() || candidates.is_empty() || !(dist > 0.0) {
        return vec![false; which.len()];
    }
    let grow = DVec3::splat(dist);
    let grid = SpatialGrid::of_triangles_among(mesh, candidates, 2.0 * dist, dist);
    let unit = |t: usize| mesh.triangle_cross(t).normalize_or_zero();
    let grown = |t: usize| {
        let [a, b, c] = mesh.corners(t);
        (a.min(b).min(c) - grow, a.max(b).max(c) + grow)
    };
    use rayon::prelude::*;
    which
        .par_iter()
        .map(|&v| faces_another_way(mesh, v, normal(v), dist, grid.at(mesh.positions[v as usize]), unit, grown))
        .collect()
}

/// Whether one of the triangles `near` other than those of vertex `v` (normal `nv`) lies
/// within `dist` of it facing another way (see [`near_other_parts`]); `unit` gives a
/// triangle's unit normal and `grown` its box grown by `dist`.
fn faces_another_way(
    mesh: &TriMesh,
    v: u32,
    nv: DVec3,
    dist: f64,
    near: &[u32],
    unit: impl Fn(usize) -> DVec3,
    grown: impl Fn(usize) -> (DVec3, DVec3),
) -> bool {
    let p = mesh.positions[v as usize];
    for &t in near {
        let t = t as usize;
        if unit(t).dot(nv) >= 0.5 {
            continue;
        }
        let (lo, hi) = grown(t);
        if p.cmplt(lo).any() || p.cmpgt(hi).any() {
            continue;
        }
        if mesh.triangles[t].contains(&v) {
            continue;
        }
        let [a, b, cc] = mesh.corners(t);
        if closest_point_triangle(p, a, b, cc).distance_squared(p) < dist * dist {
            return true;
        }
    }
    false
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::mesh::shapes;

    /// A clean sphere has no contacts; two overlapping spheres cross; two spheres a
    /// hair apart are in proximity through material; a thin capsule-like neck is in
    /// proximity through void.
    #[test]
    fn contacts_are_found_and_classified() {
        let s = shapes::icosphere(5.0, 3);
        assert!(detect(&s, &s.vertex_normals(), 0.1, 100, true).is_empty());

        let mut two = s.clone();
        let mut b = s.clone();
        b.translate(DVec3::new(9.0, 0.0, 0.0));
        two.append(&b);
        let c = detect(&two, &two.vertex_normals(), 0.1, 1000, true);
        assert!(c.iter().any(|c| matches!(c.kind, CollisionKind::Crossing { .. })));

        let mut near = s.clone();
        let mut b = s.clone();
        b.translate(DVec3::new(10.05, 0.0, 0.0));
        near.append(&b);
        let c = detect(&near, &near.vertex_normals(), 0.1, 1000, true);
        assert!(!c.is_empty());
        assert!(c.iter().all(|c| matches!(c.kind, CollisionKind::Proximity { through_material: true, .. })));

        // A flat box 0.05 thick: its two big faces are in proximity through void.
        let thin = shapes::subdivided_cuboid(DVec3::ZERO, DVec3::new(5.0, 5.0, 0.05), 5);
        let c = detect(&thin, &thin.vertex_normals(), 0.1, 1000, true);
        assert!(c.iter().any(|c| matches!(c.kind, CollisionKind::Proximity { through_material: false, .. })));
    }
}

#[cfg(test)]
mod bench {
    use super::*;
    use crate::mesh::shapes;
    use std::time::Instant;

    #[test]
    #[ignore]
    fn detect_speed() {
        let s = shapes::icosphere(48.0, 5); // 10 242 vertices
        let n = s.vertex_normals();
        let t = Instant::now();
        for _ in 0..10 {
            assert!(detect(&s, &n, 0.25, 100, true).is_empty());
        }
        eprintln!("detect on {} vertices: {:.2} ms", s.positions.len(), t.elapsed().as_secs_f64() * 100.0);
        let t = Instant::now();
        for _ in 0..10 {
            assert!(crate::mesh::intersect::self_intersections(&s).is_empty());
        }
        eprintln!("mesh::intersect::self_intersections: {:.2} ms", t.elapsed().as_secs_f64() * 100.0);
        let t = Instant::now();
        for _ in 0..10 {
            assert!(detect(&s, &n, 0.25, 100, false).is_empty());
        }
        eprintln!("proximity only: {:.2} ms", t.elapsed().as_secs_f64() * 100.0);
    }
}
