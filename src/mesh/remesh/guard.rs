//! The intersection guard of the remesher: near another part of the surface (vertices
//! marked thin), every operation is checked against the faces around it through a bucket
//! grid of face boxes ([`crate::mesh::spatial::SpatialGrid`]), and refused if it would make two faces intersect.

use super::*;
use crate::mesh::spatial::SpatialGrid;

/// A triangle as vertex ids and the positions they would have.
pub(crate) type Tri = ([VertexId; 3], [DVec3; 3]);

/// Whether two triangles intersect other than at their shared vertices (a shared
/// edge is not tested: folds along an edge are caught by the normal checks).
/// Conservative: touching counts.
pub(crate) fn triangles_cross(ia: [VertexId; 3], a: [DVec3; 3], ib: [VertexId; 3], b: [DVec3; 3]) -> bool {
    // The corners shared (the first, and how many), without allocating: this runs for every
    // pair of faces the guard tests.
    let (mut first, mut count) = ((0, 0), 0);
    for i in 0..3 {
        for j in 0..3 {
            if ia[i] == ib[j] {
                if count == 0 {
                    first = (i, j);
                }
                count += 1;
            }
        }
    }
    match count {
        0 => {
            (0..3).any(|k| segment_crosses_triangle(a[k], a[(k + 1) % 3], b[0], b[1], b[2]).is_some())
                || (0..3).any(|k| segment_crosses_triangle(b[k], b[(k + 1) % 3], a[0], a[1], a[2]).is_some())
        }
        1 => {
            // (v, a1, a2) and (v, b1, b2) meet beyond v iff a1a2 meets B or b1b2 meets A.
            let (i, j) = first;
            let (a1, a2) = (a[(i + 1) % 3], a[(i + 2) % 3]);
            let (b1, b2) = (b[(j + 1) % 3], b[(j + 2) % 3]);
            segment_crosses_triangle(a1, a2, b[0], b[1], b[2]).is_some()
                || segment_crosses_triangle(b1, b2, a[0], a[1], a[2]).is_some()
        }
        _ => false,
    }
}

/// The box of the triangles `tris` (their positions).
pub(crate) fn tris_box(tris: &[Tri]) -> (DVec3, DVec3) {
    tris.iter().fold((DVec3::INFINITY, DVec3::NEG_INFINITY), |(lo, hi), (_, p)| {
        (lo.min(p[0]).min(p[1]).min(p[2]), hi.max(p[0]).max(p[1]).max(p[2]))
    })
}

/// Whether one of `tris` (their box `bounds`) would cross one of the faces `cand` other
/// than those in `skip`; `face` gives a face's vertex ids and current positions (`None`:
/// removed).
pub(crate) fn crosses_any(
    tris: &[Tri],
    bounds: (DVec3, DVec3),
    cand: &[u32],
    skip: &[FaceId],
    face: impl Fn(FaceId) -> Option<([VertexId; 3], [DVec3; 3])>,
) -> bool {
    let (lo, hi) = bounds;
    for &f in cand {
        let f = FaceId(f);
        if skip.contains(&f) {
            continue;
        }
        let Some((fid, fp)) = face(f) else { continue };
        let (flo, fhi) = (fp[0].min(fp[1]).min(fp[2]), fp[0].max(fp[1]).max(fp[2]));
        if flo.cmpgt(hi).any() || fhi.cmplt(lo).any() {
            continue;
        }
        for (ids, p) in tris {
            let (tlo, thi) = (p[0].min(p[1]).min(p[2]), p[0].max(p[1]).max(p[2]));
            if flo.cmpgt(thi).any() || fhi.cmplt(tlo).any() {
                continue;
            }
            if triangles_cross(*ids, *p, fid, fp) {
                return true;
            }
        }
    }
    false
}

impl Remesher {
    /// Flags the vertices within `dist` of a part of the surface facing another way
    /// (see [`crate::mesh::collide::near_other_parts`]) and prepares the face hash, empty:
    /// [`Self::rebuild_hash`] fills it before anything asks it.
    pub(crate) fn mark_thin(&mut self, mesh: &TriMesh, dist: f64) {
        self.thin = crate::mesh::collide::near_other_parts(mesh, &mesh.vertex_normals(), dist).into();
        self.guard = self.thin.iter().any(|&t| t);
        // Cells of the guard distance: the checked fans span a few such cells, and
        // faces grown by collapses (a raw extraction shrinks ~5× in vertices) still
        // fall into few of them, where cells an input edge long would make every
        // query visit hundreds.
        self.hash = SpatialGrid::new(DVec3::ZERO, dist.max(1e-9));
    }

    /// Keeps the thin flags of the vertices within `r` of one of `points` only (see
    /// [`RemeshOptions::guard_within`]); the face hash is left to [`Self::rebuild_hash`].
    pub(crate) fn guard_only_near(&mut self, points: &[DVec3], r: f64) {
        let near = crate::mesh::spatial::NearSites::new(points, r.max(1e-9));
        let mut cand = Vec::new();
        for v in VertexId::range(self.thin.len()) {
            if self.thin[v] {
                self.thin[v] = near.contains(self.mesh.pos[v], &mut cand);
            }
        }
        self.guard = self.thin.iter().any(|&t| t);
    }

    pub(crate) fn rebuild_hash(&mut self) {
        self.hash.clear();
        if !self.guard {
            return;
        }
        for f in FaceId::range(self.mesh.fhe.len()) {
            self.touch_face(f);
        }
    }

    /// Records face `f` in the hash if it touches a thin vertex: only those can meet
    /// the faces of a checked operation (the relation "near a part facing another
    /// way" holds on both sides of a thin gap).
    pub(crate) fn touch_face(&mut self, f: FaceId) {
        let h = self.mesh.fhe[f];
        if h == HalfEdgeId::NONE || !self.guard {
            return;
        }
        let vs = self.mesh.face_vertices(h);
        if !vs.iter().any(|&v| self.thin[v]) {
            return;
        }
        let [a, b, c] = vs.map(|v| self.mesh.pos[v]);
        self.hash.insert(f.0, a.min(b).min(c), a.max(b).max(c));
    }

    /// Whether an operation on these vertices needs the intersection check.
    pub(crate) fn guarded(&self, vs: &[VertexId]) -> bool {
        self.guard && vs.iter().any(|&v| self.thin[v])
    }

    pub(crate) fn touch_vertex(&mut self, v: VertexId, buf: &mut Vec<HalfEdgeId>) {
        if !self.guard {
            return;
        }
        self.mesh.ring(v, buf);
        let faces: Vec<FaceId> = buf.iter().map(|&o| self.mesh.face[o]).collect();
        for f in faces {
            self.touch_face(f);
        }
    }

    /// Whether the triangles `tris` (vertex ids and the positions they would have)
    /// would intersect a current face other than those in `skip`.
    pub(crate) fn would_intersect(&self, tris: &[Tri], skip: &[FaceId], cand: &mut Vec<u32>) -> bool {
        if tris.is_empty() {
            return false;
        }
        let (lo, hi) = tris_box(tris);
        self.hash.query(lo, hi, cand);
        crosses_any(tris, (lo, hi), cand, skip, |f| {
            let h = self.mesh.fhe[f];
            (h != HalfEdgeId::NONE).then(|| {
                let fid = self.mesh.face_vertices(h);
                (fid, fid.map(|v| self.mesh.pos[v]))
            })
        })
    }

    /// The faces around `v` as (ids, positions) with `v` moved to `x`, and their ids.
    pub(crate) fn fan_moved(&self, v: VertexId, x: DVec3, buf: &mut Vec<HalfEdgeId>) -> (Vec<Tri>, Vec<FaceId>) {
        self.mesh.ring(v, buf);
        let mut tris = Vec::with_capacity(buf.len());
        let mut faces = Vec::with_capacity(buf.len());
        for &o in buf.iter() {
            let ids = self.mesh.face_vertices(o);
            tris.push((ids, ids.map(|w| if w == v { x } else { self.mesh.pos[w] })));
            faces.push(self.mesh.face[o]);
        }
        (tris, faces)
    }

    /// Whether moving `v` to `x` keeps each of its faces unflipped and not much worse.
    pub(crate) fn move_keeps_faces(&self, v: VertexId, x: DVec3, buf: &mut Vec<HalfEdgeId>) -> bool {
        self.mesh.ring(v, buf);
        for &o in buf.iter() {
            let vs = self.mesh.face_vertices(o);
            let old = vs.map(|w| self.mesh.pos[w]);
            let new = vs.map(|w| if w == v { x } else { self.mesh.pos[w] });
            let n_old = (old[1] - old[0]).cross(old[2] - old[0]);
            let n_new = (new[1] - new[0]).cross(new[2] - new[0]);
            if n_new.normalize_or_zero().dot(n_old.normalize_or_zero()) < 0.5 {
                return false;
            }
            let q_old = triangle_quality(old[0], old[1], old[2]);
            let q_new = triangle_quality(new[0], new[1], new[2]);
            if q_new < 0.1f64.min(q_old) {
                return false;
            }
        }
        true
    }
}
