//! Vertices moved to given places, each move refused where it would flip one of its faces,
//! shorten one of its edges too much or, near another part of the surface, make its faces
//! intersect another: the tracker's wall passes, which move a few vertices of a large mesh.

use super::guard::{crosses_any, tris_box, Tri};
use super::THIN_DISTANCE;
use crate::error::{KeelError, MeshDefect, Result};
use crate::mesh::collide::near_other_parts_of;
use crate::mesh::halfedge::{FaceId, VertexId};
use crate::mesh::spatial::{CellMask, SpatialGrid};
use crate::mesh::topology::VertexFaces;
use crate::mesh::TriMesh;
use glam::DVec3;

/// Triangle `t`'s vertices from `v` round (the face as seen from `v`).
fn from_vertex(t: [u32; 3], v: u32) -> [VertexId; 3] {
    let k = t.iter().position(|&w| w == v).unwrap_or(0);
    [t[k], t[(k + 1) % 3], t[(k + 2) % 3]].map(VertexId)
}

/// Moves each vertex `v` of the closed manifold `mesh` with `targets[v] = Some(x)`
/// to `x`, in order, unless that would flip one of its faces or, near another part
/// of the surface, make one of its faces intersect another face. Returns the moved
/// mesh (same connectivity) and the vertices left in place. `l` is the target edge
/// length (mm), which sets what counts as near: vertices within 3/4·L of a face turned
/// more than 60° away ([`crate::mesh::collide::near_other_parts`]), as for the remesher.
/// A move that would shorten one of the vertex's edges below `min_edge` (mm; 0 = no
/// limit) is not made either.
///
/// Only what a move can meet is looked at. Whatever the order of the moves, a moved
/// vertex's faces lie in the box of its fan at the old and new places of its vertices; a
/// face whose box misses every such box never moves and never meets one. The faces whose
/// boxes touch one, which of their vertices are near another part, and the faces near
/// those vertices are found through masks of cells (`spatial::CellMask`), so the costly tests
/// (nearness, intersection) follow the moves, the mesh itself being only scanned a few times
/// in linear time, and the result is the one a guard over the whole mesh gives. Errors: `InvalidMesh` for
/// indices out of range; the mesh is otherwise taken as valid (closed, manifold, oriented).
pub fn guarded_moves(mesh: &TriMesh, targets: &[Option<DVec3>], l: f64, min_edge: f64) -> Result<(TriMesh, Vec<u32>)> {
    let bad = |defect| KeelError::InvalidMesh { what: "mesh to move".into(), defect };
    if mesh.triangles.is_empty() {
        return Err(bad(MeshDefect::Empty));
    }
    let nonfinite = mesh.positions.iter().chain(targets.iter().flatten()).filter(|p| !p.is_finite()).count();
    if nonfinite > 0 {
        return Err(bad(MeshDefect::NonFiniteCoordinates { count: nonfinite }));
    }
    crate::mesh::check::check_indices(mesh).map_err(bad)?;
    let fans = VertexFaces::of(mesh);
    let moved: Vec<(usize, DVec3)> = (0..targets.len().min(mesh.positions.len()))
        .filter_map(|v| targets[v].filter(|_| !fans.at(v).is_empty()).map(|x| (v, x)))
        .collect();
    if moved.is_empty() {
        return Ok((mesh.clone(), Vec::new()));
    }
    let mut pos = mesh.positions.clone();
    let mut left = Vec::new();
    let dist = THIN_DISTANCE * l;
    let guard = Guard::near_moves(mesh, &fans, targets, &moved, dist);
    let mut hash = guard.hash;
    let thin = |v: u32| guard.thin[v as usize];
    let mut cand = Vec::new();
    for (v, x) in moved {
        let vid = v as u32;
        let fan = fans.at(v);
        let flips = fan.iter().any(|&f| {
            let vs = from_vertex(mesh.triangles[f as usize], vid);
            let old = vs.map(|w| pos[w.0 as usize]);
            let new = vs.map(|w| if w.0 == vid { x } else { pos[w.0 as usize] });
            let shortens = min_edge > 0.0
                && vs.iter().filter(|&&w| w.0 != vid).any(|&w| {
                    let p = pos[w.0 as usize];
                    let d = x.distance(p);
                    d < min_edge && d < pos[v].distance(p)
                });
            shortens || (new[1] - new[0]).cross(new[2] - new[0]).dot((old[1] - old[0]).cross(old[2] - old[0])) <= 0.0
        });
        let crosses = !flips && thin(vid) && {
            let tris: Vec<Tri> = fan
                .iter()
                .map(|&f| {
                    let ids = from_vertex(mesh.triangles[f as usize], vid);
                    (ids, ids.map(|w| if w.0 == vid { x } else { pos[w.0 as usize] }))
                })
                .collect();
            let skip: Vec<FaceId> = fan.iter().map(|&f| FaceId(f)).collect();
            let (lo, hi) = tris_box(&tris);
            hash.query(lo, hi, &mut cand);
            crosses_any(&tris, (lo, hi), &cand, &skip, |f| {
                let ids = mesh.triangles[f.0 as usize].map(VertexId);
                Some((ids, ids.map(|w| pos[w.0 as usize])))
            })
        };
        if flips || crosses {
            left.push(vid);
        } else {
            pos[v] = x;
            // The faces moved, filed again where they are now (stale entries are filtered
            // by the box test).
            for &f in fan {
                let t = mesh.triangles[f as usize];
                if t.iter().any(|&w| thin(w)) {
                    let [a, b, c] = t.map(|w| pos[w as usize]);
                    hash.insert(f, a.min(b).min(c), a.max(b).max(c));
                }
            }
        }
    }
    Ok((TriMesh { positions: pos, triangles: mesh.triangles.clone() }, left))
}

/// The intersection guard of a pass of moves: which vertices that matter are near another
/// part, and the faces a move can meet that touch one, filed by their boxes.
struct Guard {
    /// Near another part (false for the vertices the moves cannot involve).
    thin: Vec<bool>,
    hash: SpatialGrid,
}

impl Guard {
    fn near_moves(
        mesh: &TriMesh,
        fans: &VertexFaces,
        targets: &[Option<DVec3>],
        moved: &[(usize, DVec3)],
        dist: f64,
    ) -> Guard {
        let bb = mesh.bbox();
        let margin = DVec3::splat(2.0 * dist);
        let budget = (8 * mesh.triangles.len()).max(64);
        let here = |w: u32| mesh.positions[w as usize];
        // The box of each moved vertex's fan, its vertices at their old and new places.
        let empty = CellMask::new(bb.min - margin, bb.max + margin, 2.0 * dist, budget);
        let mut fan_mask = empty.clone();
        for &(v, _) in moved {
            let (mut lo, mut hi) = (DVec3::INFINITY, DVec3::NEG_INFINITY);
            for &f in fans.at(v) {
                for &w in &mesh.triangles[f as usize] {
                    for p in [Some(here(w)), targets.get(w as usize).copied().flatten()].into_iter().flatten() {
                        lo = lo.min(p);
                        hi = hi.max(p);
                    }
                }
            }
            fan_mask.mark(lo, hi);
        }
        // A triangle's box's cells, from its vertices' (both masks are copies of one).
        let cell: Vec<[u32; 3]> = mesh.positions.iter().map(|&p| fan_mask.cell(p)).collect();
        let span = |t: &[u32; 3], cell: &[[u32; 3]]| {
            let (a, b, c) = (cell[t[0] as usize], cell[t[1] as usize], cell[t[2] as usize]);
            let low = [a[0].min(b[0]).min(c[0]), a[1].min(b[1]).min(c[1]), a[2].min(b[2]).min(c[2])];
            let high = [a[0].max(b[0]).max(c[0]), a[1].max(b[1]).max(c[1]), a[2].max(b[2]).max(c[2])];
            (low, high)
        };
        // The faces a move can meet, and their vertices.
        let met: Vec<u32> = (0..mesh.triangles.len() as u32)
            .filter(|&t| {
                let (lo, hi) = span(&mesh.triangles[t as usize], &cell);
                fan_mask.touches(lo, hi)
            })
            .collect();
        let mut which: Vec<u32> = met.iter().flat_map(|&t| mesh.triangles[t as usize]).collect();
        which.sort_unstable();
        which.dedup();
        // The faces within `dist` of those vertices, and whether each is near another part.
        let grow = DVec3::splat(dist);
        let mut vertex_mask = empty;
        for &w in &which {
            vertex_mask.mark(here(w) - grow, here(w) + grow);
        }
        let near: Vec<u32> = (0..mesh.triangles.len() as u32)
            .filter(|&t| {
                let (lo, hi) = span(&mesh.triangles[t as usize], &cell);
                vertex_mask.touches(lo, hi)
            })
            .collect();
        // Vertex normals as `TriMesh::vertex_normals` sums them: the faces in triangle order.
        let normal = |w: u32| {
            let mut n = DVec3::ZERO;
            for &f in fans.at(w as usize) {
                n += mesh.triangle_cross(f as usize);
            }
            n.normalize_or_zero()
        };
        let flags = near_other_parts_of(mesh, normal, dist, &which, &near);
        let mut thin = vec![false; mesh.positions.len()];
        for (&w, &f) in which.iter().zip(&flags) {
            thin[w as usize] = f;
        }
        // The faces a move can meet that touch a vertex near another part (only those can
        // meet a checked move's faces: the relation holds on both sides of a thin gap).
        let mut hash = SpatialGrid::new(DVec3::ZERO, dist.max(1e-9));
        for &t in &met {
            let tri = mesh.triangles[t as usize];
            if tri.iter().any(|&w| thin[w as usize]) {
                let [a, b, c] = mesh.corners(t as usize);
                hash.insert(t, a.min(b).min(c), a.max(b).max(c));
            }
        }
        Guard { thin, hash }
    }
}
