//! Edge splits: an edge longer than 4/3·L is split at its midpoint (coplanar, so the volume is unchanged).

use super::*;

impl Remesher {
    pub(crate) fn split(&mut self, h0: HalfEdgeId) -> VertexId {
        let Diamond { h: [_, h1, h2], t: [t0, t1, t2], a, b, c, d, f0, f1 } = self.mesh.diamond(h0);
        let m = VertexId(self.mesh.pos.len() as u32);
        self.mesh.pos.push(0.5 * (self.mesh.pos[a] + self.mesh.pos[b]));
        self.mesh.out.push(HalfEdgeId::NONE);
        let f2 = FaceId(self.mesh.fhe.len() as u32);
        let f3 = FaceId(f2.0 + 1);
        self.mesh.fhe.push(HalfEdgeId::NONE);
        self.mesh.fhe.push(HalfEdgeId::NONE);
        let base = self.mesh.to.len() as u32;
        let [e_mc, e_cm, e_mb, e_md, e_dm, e_ma] = [0, 1, 2, 3, 4, 5].map(|k| HalfEdgeId(base + k));
        for _ in 0..6 {
            self.mesh.to.push(VertexId::NONE);
            self.mesh.next.push(HalfEdgeId::NONE);
            self.mesh.twin.push(HalfEdgeId::NONE);
            self.mesh.face.push(FaceId::NONE);
        }
        let mut set = |h: HalfEdgeId, to: VertexId, next: HalfEdgeId, face: FaceId| {
            self.mesh.to[h] = to;
            self.mesh.next[h] = next;
            self.mesh.face[h] = face;
        };
        // f0: a → m → c
        set(h0, m, e_mc, f0);
        set(e_mc, c, h2, f0);
        set(h2, a, h0, f0);
        // f2: m → b → c
        set(e_mb, b, h1, f2);
        set(h1, c, e_cm, f2);
        set(e_cm, m, e_mb, f2);
        // f1: b → m → d
        set(t0, m, e_md, f1);
        set(e_md, d, t2, f1);
        set(t2, b, t0, f1);
        // f3: m → a → d
        set(e_ma, a, t1, f3);
        set(t1, d, e_dm, f3);
        set(e_dm, m, e_ma, f3);
        for (x, y) in [(h0, e_ma), (t0, e_mb), (e_mc, e_cm), (e_md, e_dm)] {
            self.mesh.twin[x] = y;
            self.mesh.twin[y] = x;
        }
        self.mesh.fhe[f0] = h0;
        self.mesh.fhe[f1] = t0;
        self.mesh.fhe[f2] = e_mb;
        self.mesh.fhe[f3] = e_ma;
        self.mesh.out[m] = e_mb;
        self.mesh.val.push(4);
        self.mesh.val[c] += 1;
        self.mesh.val[d] += 1;
        let t = self.thin[a] || self.thin[b];
        self.thin.push(t);
        for f in [f0, f1, f2, f3] {
            self.touch_face(f);
        }
        m
    }

    pub(crate) fn split_long_edges(&mut self, hi: f64) -> usize {
        let mut n = 0;
        for _sweep in 0..20 {
            let mut done = 0;
            for h in HalfEdgeId::range(self.mesh.to.len()) {
                if !self.mesh.live(h) || h > self.mesh.twin[h] {
                    continue;
                }
                if self.mesh.edge_len(h) > hi && !(self.is_frozen(self.mesh.from(h)) && self.is_frozen(self.mesh.to[h]))
                {
                    self.split(h);
                    done += 1;
                }
            }
            n += done;
            if done == 0 {
                break;
            }
        }
        n
    }
}
