//! Edge flips towards valence 6, their volume change cancelled by a tiny move of one vertex along its
//! volume gradient.

use super::*;

impl Remesher {
    /// Whether flipping `h0` keeps the mesh valid and the surface unfolded.
    pub(crate) fn flip_ok(&self, h0: HalfEdgeId) -> bool {
        let h1 = self.mesh.next[h0];
        let t0 = self.mesh.twin[h0];
        let t1 = self.mesh.next[t0];
        let (a, b) = (self.mesh.from(h0), self.mesh.to[h0]);
        let (c, d) = (self.mesh.to[h1], self.mesh.to[t1]);
        if c == d || self.mesh.valence(a) <= 3 || self.mesh.valence(b) <= 3 || self.mesh.has_edge(c, d) {
            return false;
        }
        let [pa, pb, pc, pd] = [a, b, c, d].map(|v| self.mesh.pos[v]);
        let n1 = (pb - pa).cross(pc - pa);
        let n2 = (pa - pb).cross(pd - pb);
        let m1 = (pd - pa).cross(pc - pa);
        let m2 = (pc - pb).cross(pd - pb);
        let r = n1 + n2;
        if m1.dot(r) <= 0.0 || m2.dot(r) <= 0.0 {
            return false;
        }
        let cos = |u: DVec3, v: DVec3| u.normalize_or_zero().dot(v.normalize_or_zero());
        let (q1, q2) = (triangle_quality(pa, pb, pc), triangle_quality(pb, pa, pd));
        // Crease guard: do not flip across a sharp edge of well-shaped faces.
        if q1 > 0.05 && q2 > 0.05 && cos(n1, n2) < 0.8 {
            return false;
        }
        // No fold in the new pair.
        if cos(m1, m2) < 0.8 {
            return false;
        }
        let (p1, p2) = (triangle_quality(pa, pd, pc), triangle_quality(pb, pc, pd));
        p1.min(p2) >= 0.5 * q1.min(q2) && max_angle_cos(pa, pd, pc).min(max_angle_cos(pb, pc, pd)) > COS_MAX_ANGLE
    }

    pub(crate) fn flip(&mut self, h0: HalfEdgeId) {
        let Diamond { h: [_, h1, h2], t: [t0, t1, t2], a, b, c, d, f0, f1 } = self.mesh.diamond(h0);
        // f0: a → d → c ; f1: b → c → d
        self.mesh.to[h0] = c;
        self.mesh.to[t0] = d;
        self.mesh.next[t1] = h0;
        self.mesh.next[h0] = h2;
        self.mesh.next[h2] = t1;
        self.mesh.face[t1] = f0;
        self.mesh.next[h1] = t0;
        self.mesh.next[t0] = t2;
        self.mesh.next[t2] = h1;
        self.mesh.face[h1] = f1;
        self.mesh.fhe[f0] = h0;
        self.mesh.fhe[f1] = t0;
        if self.mesh.out[a] == h0 {
            self.mesh.out[a] = t1;
        }
        if self.mesh.out[b] == t0 {
            self.mesh.out[b] = h1;
        }
        self.mesh.val[a] -= 1;
        self.mesh.val[b] -= 1;
        self.mesh.val[c] += 1;
        self.mesh.val[d] += 1;
    }

    /// Flips edges that bring the four vertices' valences closer to 6, and edges
    /// opposite a very obtuse angle (caps) when that improves the pair, under the
    /// fold and crease guards of [`Self::flip_ok`]. Each flip's volume change is
    /// cancelled by moving one of the new edge's ends along its volume gradient.
    pub(crate) fn flip_edges(&mut self, l: f64) -> usize {
        let mut buf = Vec::new();
        let mut total = 0;
        for _sweep in 0..3 {
            let mut done = 0;
            for h0 in HalfEdgeId::range(self.mesh.to.len()) {
                if !self.mesh.live(h0) || h0 > self.mesh.twin[h0] {
                    continue;
                }
                let h1 = self.mesh.next[h0];
                let t1 = self.mesh.next[self.mesh.twin[h0]];
                let (a, b) = (self.mesh.from(h0), self.mesh.to[h0]);
                let (c, d) = (self.mesh.to[h1], self.mesh.to[t1]);
                // A flip changes the surface of all four (and moves c or d to keep the volume).
                if [a, b, c, d].iter().any(|&v| self.is_frozen(v)) {
                    continue;
                }
                let val = |v: VertexId| self.mesh.valence(v) as i64;
                let (va, vb, vc, vd) = (val(a), val(b), val(c), val(d));
                let dev = |x: i64| (x - 6).abs();
                let before = dev(va) + dev(vb) + dev(vc) + dev(vd);
                let after = dev(va - 1) + dev(vb - 1) + dev(vc + 1) + dev(vd + 1);
                let [pa, pb, pc, pd] = [a, b, c, d].map(|v| self.mesh.pos[v]);
                // A cap (angle above 150°) is flipped when that improves the pair, even
                // against valence; caps have low quality, which is cheaper to test first.
                let cap = || {
                    let q_old = triangle_quality(pa, pb, pc).min(triangle_quality(pb, pa, pd));
                    q_old < 0.35
                        && after <= before + 2
                        && max_angle_cos(pa, pb, pc).min(max_angle_cos(pb, pa, pd)) < COS_CAP_ANGLE
                        && triangle_quality(pa, pd, pc).min(triangle_quality(pb, pc, pd)) > 1.5 * q_old
                };
                if !(after < before || cap()) || !self.flip_ok(h0) {
                    continue;
                }
                let (f0, f1) = (self.mesh.face[h0], self.mesh.face[self.mesh.twin[h0]]);
                let guarded = self.guarded(&[a, b, c, d]);
                if guarded {
                    let tris = [([a, d, c], [pa, pd, pc]), ([b, c, d], [pb, pc, pd])];
                    let mut cand = Vec::new();
                    if self.would_intersect(&tris, &[f0, f1], &mut cand) {
                        continue;
                    }
                }
                // Volume change of the flip: tetrahedron (a, b, c, d) signed.
                let o = pa;
                let vol = |p: DVec3, q: DVec3, r: DVec3| (p - o).dot((q - o).cross(r - o));
                let dv = vol(pa, pd, pc) + vol(pb, pc, pd) - vol(pa, pb, pc) - vol(pb, pa, pd);
                self.flip(h0);
                if dv != 0.0 {
                    // Move the new edge's end with the larger gradient to cancel dv.
                    let gc = self.mesh.volume_gradient(c, &mut buf);
                    let gd = self.mesh.volume_gradient(d, &mut buf);
                    let (v, g) = if gc.length_squared() >= gd.length_squared() { (c, gc) } else { (d, gd) };
                    // 6V is affine in one vertex with gradient g = Σ doubled area vectors,
                    // so dx = −dv·g/|g|² cancels dv (= 6ΔV).
                    let dx = -g * (dv / g.length_squared());
                    let x = self.mesh.pos[v] + dx;
                    let mut bad = dx.length() > 0.05 * l || !self.move_keeps_faces(v, x, &mut buf);
                    if !bad && guarded {
                        let (tris, faces) = self.fan_moved(v, x, &mut buf);
                        let mut cand = Vec::new();
                        bad = self.would_intersect(&tris, &faces, &mut cand);
                    }
                    if bad {
                        self.flip(h0); // undo: flipping back restores the original pair
                        continue;
                    }
                    self.mesh.pos[v] = x;
                    self.touch_vertex(v, &mut buf);
                }
                self.touch_face(f0);
                self.touch_face(f1);
                done += 1;
            }
            total += done;
            if done == 0 {
                break;
            }
        }
        total
    }
}
