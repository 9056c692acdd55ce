//! Edge splits: an edge longer than 4/3·L is split at its midpoint (coplanar, so the volume is unchanged).

use super::*;

impl HalfEdgeMesh {
    pub(crate) fn split(&mut self, h0: u32) -> u32 {
        let h1 = self.next[h0 as usize];
        let h2 = self.next[h1 as usize];
        let t0 = self.twin[h0 as usize];
        let t1 = self.next[t0 as usize];
        let t2 = self.next[t1 as usize];
        let (a, b) = (self.from(h0), self.to[h0 as usize]);
        let (c, d) = (self.to[h1 as usize], self.to[t1 as usize]);
        let (f0, f1) = (self.face[h0 as usize], self.face[t0 as usize]);
        let m = self.pos.len() as u32;
        self.pos.push(0.5 * (self.pos[a as usize] + self.pos[b as usize]));
        self.out.push(NONE);
        let f2 = self.fhe.len() as u32;
        let f3 = f2 + 1;
        self.fhe.push(NONE);
        self.fhe.push(NONE);
        let base = self.to.len() as u32;
        let (e_mc, e_cm, e_mb, e_md, e_dm, e_ma) = (base, base + 1, base + 2, base + 3, base + 4, base + 5);
        for _ in 0..6 {
            self.to.push(NONE);
            self.next.push(NONE);
            self.twin.push(NONE);
            self.face.push(NONE);
        }
        let mut set = |h: u32, to: u32, next: u32, face: u32| {
            self.to[h as usize] = to;
            self.next[h as usize] = next;
            self.face[h as usize] = face;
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
            self.twin[x as usize] = y;
            self.twin[y as usize] = x;
        }
        self.fhe[f0 as usize] = h0;
        self.fhe[f1 as usize] = t0;
        self.fhe[f2 as usize] = e_mb;
        self.fhe[f3 as usize] = e_ma;
        self.out[m as usize] = e_mb;
        self.val.push(4);
        self.val[c as usize] += 1;
        self.val[d as usize] += 1;
        let t = self.thin[a as usize] || self.thin[b as usize];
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
            let count = self.to.len() as u32;
            for h in 0..count {
                if !self.live(h) || h > self.twin[h as usize] {
                    continue;
                }
                if self.edge_len(h) > hi {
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
