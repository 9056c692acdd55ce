//! Edge splits: an edge longer than 4/3·L is split at its midpoint (coplanar, so the volume is unchanged).

use super::*;

impl Remesher {
    pub(crate) fn split(&mut self, h0: u32) -> u32 {
        let Diamond { h: [_, h1, h2], t: [t0, t1, t2], a, b, c, d, f0, f1 } = self.mesh.diamond(h0);
        let m = self.mesh.pos.len() as u32;
        self.mesh.pos.push(0.5 * (self.mesh.pos[a as usize] + self.mesh.pos[b as usize]));
        self.mesh.out.push(NONE);
        let f2 = self.mesh.fhe.len() as u32;
        let f3 = f2 + 1;
        self.mesh.fhe.push(NONE);
        self.mesh.fhe.push(NONE);
        let base = self.mesh.to.len() as u32;
        let (e_mc, e_cm, e_mb, e_md, e_dm, e_ma) = (base, base + 1, base + 2, base + 3, base + 4, base + 5);
        for _ in 0..6 {
            self.mesh.to.push(NONE);
            self.mesh.next.push(NONE);
            self.mesh.twin.push(NONE);
            self.mesh.face.push(NONE);
        }
        let mut set = |h: u32, to: u32, next: u32, face: u32| {
            self.mesh.to[h as usize] = to;
            self.mesh.next[h as usize] = next;
            self.mesh.face[h as usize] = face;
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
            self.mesh.twin[x as usize] = y;
            self.mesh.twin[y as usize] = x;
        }
        self.mesh.fhe[f0 as usize] = h0;
        self.mesh.fhe[f1 as usize] = t0;
        self.mesh.fhe[f2 as usize] = e_mb;
        self.mesh.fhe[f3 as usize] = e_ma;
        self.mesh.out[m as usize] = e_mb;
        self.mesh.val.push(4);
        self.mesh.val[c as usize] += 1;
        self.mesh.val[d as usize] += 1;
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
            let count = self.mesh.to.len() as u32;
            for h in 0..count {
                if !self.mesh.live(h) || h > self.mesh.twin[h as usize] {
                    continue;
                }
                if self.mesh.edge_len(h) > hi {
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
