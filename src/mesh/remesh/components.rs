//! Removal of tiny and inside-out components.

use super::*;

impl Remesher {
    /// Removes components with volume below `min_volume` (and, if asked, inside-out
    /// ones). Returns how many were removed.
    pub(crate) fn remove_components(&mut self, min_volume: f64, remove_inverted: bool) -> usize {
        let nf = self.mesh.fhe.len();
        let mut comp = vec![NONE; nf];
        let mut removed = 0;
        let mut stack = Vec::new();
        for f0 in 0..nf {
            if self.mesh.fhe[f0] == NONE || comp[f0] != NONE {
                continue;
            }
            let mut faces = Vec::new();
            comp[f0] = f0 as u32;
            stack.push(f0 as u32);
            while let Some(f) = stack.pop() {
                faces.push(f);
                let h = self.mesh.fhe[f as usize];
                for e in [h, self.mesh.next[h as usize], self.mesh.prev(h)] {
                    let g = self.mesh.face[self.mesh.twin[e as usize] as usize];
                    if comp[g as usize] == NONE {
                        comp[g as usize] = f0 as u32;
                        stack.push(g);
                    }
                }
            }
            let o = self.mesh.pos[self.mesh.to[self.mesh.fhe[f0] as usize] as usize];
            let vol: f64 = faces
                .iter()
                .map(|&f| {
                    let [a, b, c] =
                        self.mesh.face_vertices(self.mesh.fhe[f as usize]).map(|v| self.mesh.pos[v as usize] - o);
                    a.dot(b.cross(c))
                })
                .sum::<f64>()
                / 6.0;
            let tiny = vol.abs() < min_volume;
            if tiny || (remove_inverted && vol < 0.0) {
                removed += 1;
                for &f in &faces {
                    let h = self.mesh.fhe[f as usize];
                    let hs = [h, self.mesh.next[h as usize], self.mesh.prev(h)];
                    for e in hs {
                        let v = self.mesh.to[e as usize];
                        self.mesh.out[v as usize] = NONE;
                    }
                    for e in hs {
                        self.mesh.face[e as usize] = NONE;
                    }
                    self.mesh.fhe[f as usize] = NONE;
                }
            }
        }
        removed
    }
}
