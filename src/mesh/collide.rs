//! Discrete collision detection on one closed mesh: vertex–triangle proximity
//! between non-adjacent elements and edges crossing triangles, with a uniform grid
//! of triangle boxes as the broad phase.

use crate::mesh::distance::{closest_point_triangle, segment_crosses_triangle};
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

/// Uniform grid over triangle boxes (CSR layout).
struct TriangleGrid {
    origin: DVec3,
    cell: f64,
    n: [usize; 3],
    start: Vec<u32>,
    items: Vec<u32>,
}

impl TriangleGrid {
    fn new(mesh: &TriMesh, cell: f64, grow: f64) -> TriangleGrid {
        let bb = mesh.bbox();
        let origin = bb.min - DVec3::splat(grow + cell);
        let ext = bb.max + DVec3::splat(grow + cell) - origin;
        let mut cell = cell;
        if !(cell > 0.0 && cell.is_finite()) {
            cell = (ext.max_element() / 64.0).max(1e-9);
        }
        // Keep the cell count bounded (a few per triangle at most).
        let budget = (32 * mesh.triangles.len()).max(64) as f64;
        while (ext.x / cell).ceil() * (ext.y / cell).ceil() * (ext.z / cell).ceil() > budget {
            cell *= 1.25;
        }
        let n = [
            (ext.x / cell).ceil() as usize + 1,
            (ext.y / cell).ceil() as usize + 1,
            (ext.z / cell).ceil() as usize + 1,
        ];
        let mut g = TriangleGrid { origin, cell, n, start: vec![0; n[0] * n[1] * n[2] + 1], items: Vec::new() };
        let ranges: Vec<[usize; 6]> = (0..mesh.triangles.len())
            .map(|t| {
                let [a, b, c] = mesh.corners(t);
                g.cell_range(a.min(b).min(c) - DVec3::splat(grow), a.max(b).max(c) + DVec3::splat(grow))
            })
            .collect();
        for r in &ranges {
            g.for_cells(r, |c, start: &mut Vec<u32>| start[c + 1] += 1);
        }
        for i in 0..g.start.len() - 1 {
            g.start[i + 1] += g.start[i];
        }
        let mut fill = g.start.clone();
        g.items = vec![0; *g.start.last().unwrap_or(&0) as usize];
        for (t, r) in ranges.iter().enumerate() {
            let (n0, n1) = (g.n[0], g.n[1]);
            for k in r[4]..=r[5] {
                for j in r[2]..=r[3] {
                    for i in r[0]..=r[1] {
                        let c = i + n0 * (j + n1 * k);
                        g.items[fill[c] as usize] = t as u32;
                        fill[c] += 1;
                    }
                }
            }
        }
        g
    }

    fn cell_range(&self, lo: DVec3, hi: DVec3) -> [usize; 6] {
        let f = |x: f64, a: usize| (((x - self.origin[a]) / self.cell).floor().max(0.0) as usize).min(self.n[a] - 1);
        [f(lo.x, 0), f(hi.x, 0), f(lo.y, 1), f(hi.y, 1), f(lo.z, 2), f(hi.z, 2)]
    }

    fn for_cells(&mut self, r: &[usize; 6], mut f: impl FnMut(usize, &mut Vec<u32>)) {
        let (n0, n1) = (self.n[0], self.n[1]);
        for k in r[4]..=r[5] {
            for j in r[2]..=r[3] {
                for i in r[0]..=r[1] {
                    f(i + n0 * (j + n1 * k), &mut self.start);
                }
            }
        }
    }

    fn cell_items(&self, c: usize) -> &[u32] {
        &self.items[self.start[c] as usize..self.start[c + 1] as usize]
    }
}

/// Finds vertex–triangle pairs closer than `delta` (mm) whose triangle touches
/// neither the vertex nor its neighbours, and, if `crossings`, edges crossing triangles that share no
/// vertex with them (a fast floating-point test; the exact test of every kind of
/// intersection, folds of neighbours included, is
/// [`crate::mesh::intersect::self_intersections`]). `normals` are the vertex
/// normals (pointing out of the void). At most `limit` contacts are returned.
pub fn detect(mesh: &TriMesh, normals: &[DVec3], delta: f64, limit: usize, crossings: bool) -> Vec<Collision> {
    let mut out = Vec::new();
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
    let grid = TriangleGrid::new(mesh, mean_edge.max(delta), delta);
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
    let mut stamp = vec![u32::MAX; mesh.triangles.len()];
    let ring = one_rings(mesh);
    // Proximity: each vertex against the triangles of its cell, except those touching
    // its one-ring (a sharp rim or crease brings those close by construction).
    for (v, &p) in mesh.positions.iter().enumerate() {
        let r = grid.cell_range(p, p);
        let c = r[0] + grid.n[0] * (r[2] + grid.n[1] * r[4]);
        for &t in grid.cell_items(c) {
            let tr = &tris[t as usize];
            if (tr.n.dot(p) - tr.d).abs() >= delta
                || p.cmplt(tr.lo - DVec3::splat(delta)).any()
                || p.cmpgt(tr.hi + DVec3::splat(delta)).any()
            {
                continue;
            }
            let tri = mesh.triangles[t as usize];
            let near = &ring[v];
            if tri.iter().any(|&w| w == v as u32 || near.contains(&w)) {
                continue;
            }
            let [a, b, cc] = mesh.corners(t as usize);
            let q = closest_point_triangle(p, a, b, cc);
            let d = q.distance(p);
            if d < delta {
                let through_material = (q - p).dot(normals.get(v).copied().unwrap_or(DVec3::ZERO)) > 0.0;
                out.push(Collision {
                    kind: CollisionKind::Proximity { vertex: v as u32, triangle: t, distance: d, through_material },
                    point: 0.5 * (p + q),
                });
                if out.len() >= limit {
                    return out;
                }
            }
        }
    }
    if !crossings {
        return out;
    }
    // Crossings: each edge once against the triangles of the cells its box overlaps.
    let mut query = 0u32;
    for tri in &mesh.triangles {
        for k in 0..3 {
            let (u, w) = (tri[k], tri[(k + 1) % 3]);
            if u > w {
                continue; // the other triangle at this edge visits it
            }
            let (p, q) = (mesh.positions[u as usize], mesh.positions[w as usize]);
            let (lo, hi) = (p.min(q), p.max(q));
            let r = grid.cell_range(lo, hi);
            query = query.wrapping_add(1);
            for kk in r[4]..=r[5] {
                for j in r[2]..=r[3] {
                    for i in r[0]..=r[1] {
                        let c = i + grid.n[0] * (j + grid.n[1] * kk);
                        for &t in grid.cell_items(c) {
                            if stamp[t as usize] == query {
                                continue;
                            }
                            stamp[t as usize] = query;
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
                                out.push(Collision {
                                    kind: CollisionKind::Crossing { edge: [u, w], triangle: t },
                                    point: x,
                                });
                                if out.len() >= limit {
                                    return out;
                                }
                            }
                        }
                    }
                }
            }
        }
    }
    out
}

/// Neighbours of every vertex.
fn one_rings(mesh: &TriMesh) -> Vec<Vec<u32>> {
    let mut ring: Vec<Vec<u32>> = vec![Vec::new(); mesh.positions.len()];
    for t in &mesh.triangles {
        for k in 0..3 {
            let (a, b) = (t[k], t[(k + 1) % 3]);
            if !ring[a as usize].contains(&b) {
                ring[a as usize].push(b);
            }
            if !ring[b as usize].contains(&a) {
                ring[b as usize].push(a);
            }
        }
    }
    ring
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
    let grid = TriangleGrid::new(mesh, 2.0 * dist, dist);
    // Unit normals, then boxes grown by `dist`: cheap rejections before the exact
    // distance (most candidates face the vertex's way; the normals alone stay in cache).
    let units: Vec<DVec3> = (0..mesh.triangles.len()).map(|t| mesh.triangle_cross(t).normalize_or_zero()).collect();
    let boxes: Vec<(DVec3, DVec3)> = (0..mesh.triangles.len())
        .map(|t| {
            let [a, b, c] = mesh.corners(t);
            (a.min(b).min(c) - DVec3::splat(dist), a.max(b).max(c) + DVec3::splat(dist))
        })
        .collect();
    for (v, &p) in mesh.positions.iter().enumerate() {
        let nv = normals.get(v).copied().unwrap_or(DVec3::ZERO);
        let r = grid.cell_range(p, p);
        let c = r[0] + grid.n[0] * (r[2] + grid.n[1] * r[4]);
        for &t in grid.cell_items(c) {
            if units[t as usize].dot(nv) >= 0.5 {
                continue;
            }
            let (lo, hi) = boxes[t as usize];
            if p.cmplt(lo).any() || p.cmpgt(hi).any() {
                continue;
            }
            let tri = mesh.triangles[t as usize];
            if tri.contains(&(v as u32)) {
                continue;
            }
            let [a, b, cc] = mesh.corners(t as usize);
            if closest_point_triangle(p, a, b, cc).distance_squared(p) < dist * dist {
                out[v] = true;
                break;
            }
        }
    }
    out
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
