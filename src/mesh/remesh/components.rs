//! Removal of tiny and inside-out components.

use super::*;

impl HalfEdgeMesh {
    /// Removes components with volume below `min_volume` (and, if asked, inside-out
    /// ones). Returns how many were removed.
    pub(crate) fn remove_components(&mut self, min_volume: f64, remove_inverted: bool) -> usize {
        let nf = self.fhe.len();
        let mut comp = vec![NONE; nf];
        let mut removed = 0;
        let mut stack = Vec::new();
        for f0 in 0..nf {
            if self.fhe[f0] == NONE || comp[f0] != NONE {
                continue;
            }
            let mut faces = Vec::new();
            comp[f0] = f0 as u32;
            stack.push(f0 as u32);
            while let Some(f) = stack.pop() {
                faces.push(f);
                let h = self.fhe[f as usize];
                for e in [h, self.next[h as usize], self.prev(h)] {
                    let g = self.face[self.twin[e as usize] as usize];
                    if comp[g as usize] == NONE {
                        comp[g as usize] = f0 as u32;
                        stack.push(g);
                    }
                }
            }
            let o = self.pos[self.to[self.fhe[f0] as usize] as usize];
            let vol: f64 = faces
                .iter()
                .map(|&f| {
                    let [a, b, c] = self.face_vertices(self.fhe[f as usize]).map(|v| self.pos[v as usize] - o);
                    a.dot(b.cross(c))
                })
                .sum::<f64>()
                / 6.0;
            let tiny = vol.abs() < min_volume;
            if tiny || (remove_inverted && vol < 0.0) {
                removed += 1;
                for &f in &faces {
                    let h = self.fhe[f as usize];
                    let hs = [h, self.next[h as usize], self.prev(h)];
                    for e in hs {
                        let v = self.to[e as usize];
                        self.out[v as usize] = NONE;
                    }
                    for e in hs {
                        self.face[e as usize] = NONE;
                    }
                    self.fhe[f as usize] = NONE;
                }
            }
        }
        removed
    }
}
