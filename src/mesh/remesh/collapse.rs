//! Edge collapses: an edge shorter than 4/5·L is collapsed under the link condition, onto the point of its
//! midpoint plane that keeps the enclosed volume.

use super::*;

impl Remesher {
    /// Whether the collapse of `h` (from v0 into v1) keeps a closed 2-manifold with all
    /// valences ≥ 3: the link condition plus valence checks.
    pub(crate) fn collapse_topology_ok(&self, h: HalfEdgeId, buf: &mut Vec<HalfEdgeId>) -> bool {
        let v0 = self.mesh.from(h);
        let v1 = self.mesh.to[h];
        let vl = self.mesh.to[self.mesh.next[h]];
        let t = self.mesh.twin[h];
        let vr = self.mesh.to[self.mesh.next[t]];
        if vl == vr || v0 == v1 {
            return false;
        }
        if self.mesh.valence(vl) <= 3 || self.mesh.valence(vr) <= 3 {
            return false;
        }
        let (n0, n1) = (self.mesh.valence(v0), self.mesh.valence(v1));
        if n0 + n1 < 7 {
            return false;
        }
        // Link condition: the common neighbours of v0 and v1 are exactly vl and vr.
        self.mesh.ring(v0, buf);
        let mut common = 0;
        let start = self.mesh.out[v1];
        let mut h = start;
        for _ in 0..10_000 {
            let w = self.mesh.to[h];
            if buf.iter().any(|&o| self.mesh.to[o] == w) {
                if w != vl && w != vr {
                    return false;
                }
                common += 1;
            }
            h = self.mesh.twin[self.mesh.prev(h)];
            if h == start {
                break;
            }
        }
        common == 2
    }

    /// Tries to collapse edge `h` into a new vertex placed so that the enclosed volume
    /// is unchanged (see [`Self::collapse_position`]). Returns success.
    pub(crate) fn try_collapse(&mut self, h: HalfEdgeId, max_edge: f64, l: f64, buf: &mut Vec<HalfEdgeId>) -> bool {
        self.attempt_collapse(h, max_edge, l, buf) == Attempt::Collapsed
    }

    /// [`Self::try_collapse`], telling a refusal by the intersection guard (which depends on
    /// faces anywhere near) from one made on the edge's two fans alone.
    fn attempt_collapse(&mut self, h: HalfEdgeId, max_edge: f64, l: f64, buf: &mut Vec<HalfEdgeId>) -> Attempt {
        // A frozen end would move (or go): refused, and refused again however the rest changes.
        if self.is_frozen(self.mesh.from(h)) || self.is_frozen(self.mesh.to[h]) {
            return Attempt::Refused;
        }
        let Ok(x) = self.collapse_position(h, max_edge, l, buf) else { return Attempt::Refused };
        let v0 = self.mesh.from(h);
        let v1 = self.mesh.to[h];
        let vl = self.mesh.to[self.mesh.next[h]];
        let vr = self.mesh.to[self.mesh.next[self.mesh.twin[h]]];
        if self.guarded(&[v0, v1, vl, vr]) {
            // The faces after the collapse (v0 renamed v1, placed at x).
            let (f0, f1) = (self.mesh.face[h], self.mesh.face[self.mesh.twin[h]]);
            let mut tris = Vec::new();
            let mut skip = vec![f0, f1];
            for v in [v0, v1] {
                self.mesh.ring(v, buf);
                for &o in buf.iter() {
                    let f = self.mesh.face[o];
                    if skip.contains(&f) {
                        continue;
                    }
                    skip.push(f);
                    let ids = self.mesh.face_vertices(o).map(|w| if w == v0 { v1 } else { w });
                    tris.push((ids, ids.map(|w| if w == v1 { x } else { self.mesh.pos[w] })));
                }
            }
            let mut cand = Vec::new();
            if self.would_intersect(&tris, &skip, &mut cand) {
                return Attempt::Guarded;
            }
        }
        let t = self.thin[v0] || self.thin[v1];
        self.collapse(h);
        self.mesh.pos[v1] = x;
        self.thin[v1] = t;
        self.touch_vertex(v1, buf);
        // v1 moved; its ring (v0's old neighbours, vl and vr among them) changed.
        self.collapses += 1;
        if let Some(c) = self.changed.get_mut(v1) {
            *c = self.collapses;
        }
        self.mesh.ring(v1, buf);
        for &o in buf.iter() {
            let w = self.mesh.to[o];
            if let Some(c) = self.changed.get_mut(w) {
                *c = self.collapses;
            }
        }
        Attempt::Collapsed
    }

    /// Whether the collapse of `h` (from v0 into v1) was refused on its two fans alone after
    /// the `at`-th collapse, and nothing it was decided on has changed since: no vertex of
    /// {v0, v1} and their rings was moved, removed or re-linked by a later collapse. Its
    /// position, topology and valence tests ([`Self::collapse_position`]) read only
    /// those vertices (the valences of vl and vr included, which change only with their
    /// rings), so it would be refused again.
    fn refused_unchanged(&self, h: HalfEdgeId, at: u32, buf: &mut Vec<HalfEdgeId>) -> bool {
        let after = |v: VertexId| self.changed.get(v).is_none_or(|&c| c > at);
        for v in [self.mesh.from(h), self.mesh.to[h]] {
            if after(v) {
                return false;
            }
            self.mesh.ring(v, buf);
            if buf.iter().any(|&o| after(self.mesh.to[o])) {
                return false;
            }
        }
        true
    }

    /// Where the merged vertex of collapsing `h` goes, or why the collapse is refused.
    /// Candidates are the edge's midpoint and its two ends, each moved along the
    /// volume gradient onto the plane where the enclosed volume is unchanged (the
    /// volume is affine in the merged vertex); the midpoint unless its worst face is
    /// poor, else the candidate whose worst face is best. Refused if the topology would break, a face would flip or turn by more
    /// than 60°, a face would become a needle (quality below min(0.1, q_old/2); for
    /// edges under L/5, min(0.02, q_old/2)), an edge would grow beyond `max_edge`, or
    /// the volume fix would move the vertex by more than a quarter of the edge.
    pub(crate) fn collapse_position(
        &self,
        h: HalfEdgeId,
        max_edge: f64,
        l: f64,
        buf: &mut Vec<HalfEdgeId>,
    ) -> std::result::Result<DVec3, &'static str> {
        if !self.collapse_topology_ok(h, buf) {
            return Err("topology");
        }
        let v0 = self.mesh.from(h);
        let v1 = self.mesh.to[h];
        let t = self.mesh.twin[h];
        let (f0, f1) = (self.mesh.face[h], self.mesh.face[t]);
        let (p0, p1) = (self.mesh.pos[v0], self.mesh.pos[v1]);
        let mid = 0.5 * (p0 + p1);
        let elen = p0.distance(p1);
        let very_short = elen < 0.2 * l;
        // Faces of both fans except the two that disappear (under the link condition
        // the fans share only those two). Every candidate below lies within
        // `max_shift` of the edge; a neighbour farther than `max_edge + max_shift`
        // from it would make every candidate's edge too long.
        let max_shift = 0.25 * elen.max(0.05 * l);
        let reach = (max_edge + max_shift) * (1.0 + 1e-9);
        let seg = p1 - p0;
        let seg2 = seg.length_squared();
        let mut faces: Vec<HalfEdgeId> = Vec::with_capacity(16);
        for v in [v0, v1] {
            self.mesh.ring(v, buf);
            for &o in buf.iter() {
                let w = self.mesh.to[o];
                if w != v0 && w != v1 {
                    let q = self.mesh.pos[w];
                    let t = if seg2 > 0.0 { ((q - p0).dot(seg) / seg2).clamp(0.0, 1.0) } else { 0.0 };
                    if q.distance_squared(p0 + seg * t) > reach * reach {
                        return Err("long edge");
                    }
                }
                let f = self.mesh.face[o];
                if f != f0 && f != f1 {
                    faces.push(self.mesh.fhe[f]);
                }
            }
        }
        // 6 × local volume before, relative to the midpoint, and the gradient g of
        // 6 × the volume after in the merged vertex x: 6V(x) = (x − mid)·g.
        let rel = |p: DVec3| p - mid;
        let mut v_before = 0.0;
        for &fh in faces.iter().chain([self.mesh.fhe[f0], self.mesh.fhe[f1]].iter()) {
            let [a, b, c] = self.mesh.face_vertices(fh).map(|v| rel(self.mesh.pos[v]));
            v_before += a.dot(b.cross(c));
        }
        let mut g = DVec3::ZERO;
        let mut sum_area = 0.0;
        let mut ref_n = DVec3::ZERO;
        for &fh in &faces {
            let vs = self.mesh.face_vertices(fh);
            let k = vs.iter().position(|&v| v == v0 || v == v1).unwrap_or(0);
            let b = rel(self.mesh.pos[vs[(k + 1) % 3]]);
            let c = rel(self.mesh.pos[vs[(k + 2) % 3]]);
            g += b.cross(c);
            let cr = self.mesh.face_cross(fh);
            sum_area += cr.length();
            ref_n += cr;
        }
        let gl2 = g.length_squared();
        if gl2 <= 1e-24 * sum_area * sum_area || gl2 == 0.0 {
            return Err("no volume gradient");
        }
        let q_floor: f64 = if very_short { 0.02 } else { 0.1 };
        let mut best: Option<(f64, DVec3)> = None;
        let mut why = "volume fix too large";
        // What the candidates are tested against, the same for all three.
        let old_faces: Vec<([VertexId; 3], [DVec3; 3], DVec3, f64)> = faces
            .iter()
            .map(|&fh| {
                let vs = self.mesh.face_vertices(fh);
                let old = vs.map(|v| self.mesh.pos[v]);
                let n_old = (old[1] - old[0]).cross(old[2] - old[0]).normalize_or_zero();
                (vs, old, n_old, triangle_quality(old[0], old[1], old[2]))
            })
            .collect();
        'cand: for base in [mid, p0, p1] {
            let x = base + g * ((v_before - (base - mid).dot(g)) / gl2);
            if (x - base).length() > max_shift {
                continue;
            }
            let mut worst = f64::INFINITY;
            for &(vs, old, n_old, q_old) in &old_faces {
                let mut new = old;
                for (k, &v) in vs.iter().enumerate() {
                    if v == v0 || v == v1 {
                        new[k] = x;
                    } else if old[k].distance(x) > max_edge {
                        why = "long edge";
                        continue 'cand;
                    }
                }
                let n_new = (new[1] - new[0]).cross(new[2] - new[0]);
                if n_new.dot(ref_n) <= 0.0 {
                    why = "flip";
                    continue 'cand;
                }
                if q_old > 0.05 && n_new.normalize_or_zero().dot(n_old) < 0.5 {
                    why = "normal turn";
                    continue 'cand;
                }
                let q_new = triangle_quality(new[0], new[1], new[2]);
                if q_new < q_floor.min(0.5 * q_old) {
                    why = "needle";
                    continue 'cand;
                }
                worst = worst.min(q_new);
            }
            if best.is_none_or(|(q, _)| worst > q) {
                best = Some((worst, x));
            }
            // The midpoint is the usual choice; the ends are tried only if it fails or
            // leaves a poor triangle.
            if worst > 0.3 {
                break;
            }
        }
        best.map(|(_, x)| x).ok_or(why)
    }

    /// Collapses `h` (v0 → v1): v0 and the two faces at the edge disappear. The caller
    /// has checked [`Self::collapse_topology_ok`].
    pub(crate) fn collapse(&mut self, h: HalfEdgeId) {
        let v0 = self.mesh.from(h);
        let v1 = self.mesh.to[h];
        let h1 = self.mesh.next[h];
        let h2 = self.mesh.next[h1];
        let t = self.mesh.twin[h];
        let t1 = self.mesh.next[t];
        let t2 = self.mesh.next[t1];
        let (vl, vr) = (self.mesh.to[h1], self.mesh.to[t1]);
        let (f0, f1) = (self.mesh.face[h], self.mesh.face[t]);
        let mut ring = Vec::new();
        self.mesh.ring(v0, &mut ring);
        for &o in &ring {
            let tw = self.mesh.twin[o];
            self.mesh.to[tw] = v1;
        }
        let (x, y) = (self.mesh.twin[h1], self.mesh.twin[h2]);
        self.mesh.twin[x] = y;
        self.mesh.twin[y] = x;
        let (w, z) = (self.mesh.twin[t1], self.mesh.twin[t2]);
        self.mesh.twin[w] = z;
        self.mesh.twin[z] = w;
        self.mesh.out[v1] = y;
        self.mesh.out[vl] = x;
        self.mesh.out[vr] = w;
        for d in [h, h1, h2, t, t1, t2] {
            self.mesh.face[d] = FaceId::NONE;
        }
        self.mesh.fhe[f0] = HalfEdgeId::NONE;
        self.mesh.fhe[f1] = HalfEdgeId::NONE;
        self.mesh.out[v0] = HalfEdgeId::NONE;
        self.mesh.val[v1] = self.mesh.val[v0] + self.mesh.val[v1] - 4;
        self.mesh.val[vl] -= 1;
        self.mesh.val[vr] -= 1;
        self.mesh.val[v0] = 0;
    }

    /// Removes the valence-3 vertex `v` by collapsing one of its edges (the best
    /// acceptable one). Returns success.
    pub(crate) fn remove_valence3(&mut self, v: VertexId, max_edge: f64, l: f64, buf: &mut Vec<HalfEdgeId>) -> bool {
        let mut ring = Vec::new();
        self.mesh.ring(v, &mut ring);
        for &o in &ring {
            if self.try_collapse(o, max_edge, l, buf) {
                return true;
            }
        }
        false
    }

    /// Collapses the edges shorter than `lo`, shortest first, in sweeps until one collapses
    /// none (at most 10), no edge made longer than `hi` (target `l`). Returns the collapses
    /// made, the refusals of the last sweep, and the refusals of all sweeps made without
    /// trying again (see [`Self::refused_unchanged`]).
    pub(crate) fn collapse_short_edges(&mut self, lo: f64, hi: f64, l: f64) -> (usize, usize, usize) {
        let mut buf = Vec::new();
        let mut total = 0;
        let mut refused = 0;
        let mut untried = 0;
        // Per half-edge, the number of collapses made before it was last refused on its fans
        // alone, with no side effect (0 = not so refused).
        let mut refused_at: IdVec<HalfEdgeId, u32> = IdVec::filled(0, self.mesh.to.len());
        self.changed = IdVec::filled(0, self.mesh.pos.len());
        self.collapses = 0;
        for _sweep in 0..10 {
            let mut cand: Vec<(f64, HalfEdgeId)> = HalfEdgeId::range(self.mesh.to.len())
                .filter(|&h| self.mesh.live(h) && h < self.mesh.twin[h])
                .map(|h| (self.mesh.edge_len(h), h))
                .filter(|&(len, _)| len < lo)
                .collect();
            cand.sort_by(|a, b| a.0.total_cmp(&b.0));
            let mut done = 0;
            refused = 0;
            for (_, h) in cand {
                if !self.mesh.live(h) || self.mesh.edge_len(h) >= lo {
                    continue;
                }
                // Refused before, and nothing it was decided on has changed: refused again.
                let at = refused_at[h];
                if at > 0 && self.skip_refused && self.refused_unchanged(h, at - 1, &mut buf) {
                    refused += 1;
                    untried += 1;
                    continue;
                }
                // Very short edges may lengthen their neighbours more (cleanup of slivers).
                let max_edge = if self.mesh.edge_len(h) < 0.2 * l { 1.5 * hi } else { hi };
                let before = self.collapses;
                let attempt = self.attempt_collapse(h, max_edge, l, &mut buf);
                if attempt == Attempt::Collapsed {
                    done += 1;
                    continue;
                }
                // A valence-3 vertex opposite the edge blocks it (it would drop to
                // valence 2): remove that vertex first, then retry.
                let vl = self.mesh.to[self.mesh.next[h]];
                let vr = self.mesh.to[self.mesh.next[self.mesh.twin[h]]];
                let mut removed = false;
                let blocked = [vl, vr].map(|v| self.mesh.valence(v) == 3);
                for (v, b) in [vl, vr].into_iter().zip(blocked) {
                    if b && self.remove_valence3(v, 1.5 * hi, l, &mut buf) {
                        done += 1;
                        removed = true;
                    }
                }
                if removed
                    && self.mesh.live(h)
                    && self.mesh.edge_len(h) < lo
                    && self.try_collapse(h, max_edge, l, &mut buf)
                {
                    done += 1;
                    continue;
                }
                // Refused on the fans alone, with no valence-3 vertex tried (that would read
                // the 2-ring) and nothing changed: remembered, with the collapses made before.
                if attempt == Attempt::Refused && !blocked[0] && !blocked[1] && self.collapses == before {
                    refused_at[h] = before + 1;
                }
                refused += 1;
            }
            total += done;
            if done == 0 {
                break;
            }
        }
        (total, refused, untried)
    }
}

/// What an attempted collapse did.
#[derive(Clone, Copy, PartialEq, Eq, Debug)]
enum Attempt {
    Collapsed,
    /// Refused on the edge's two fans (topology, position, quality).
    Refused,
    /// Refused by the intersection guard.
    Guarded,
}
