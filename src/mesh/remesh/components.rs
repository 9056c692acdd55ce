//! Removal of tiny and inside-out components.

use super::*;

impl Remesher {
    /// Removes components with volume below `min_volume` (and, if asked, inside-out
    /// ones). Returns how many were removed.
    pub(crate) fn remove_components(&mut self, min_volume: f64, remove_inverted: bool) -> usize {
        let nf = self.mesh.fhe.len();
        let mut comp: IdVec<FaceId, FaceId> = IdVec::filled(FaceId::NONE, nf);
        let mut removed = 0;
        let mut stack = Vec::new();
        for f0 in FaceId::range(nf) {
            if self.mesh.fhe[f0] == HalfEdgeId::NONE || comp[f0] != FaceId::NONE {
                continue;
            }
            let mut faces = Vec::new();
            comp[f0] = f0;
            stack.push(f0);
            while let Some(f) = stack.pop() {
                faces.push(f);
                let h = self.mesh.fhe[f];
                for e in [h, self.mesh.next[h], self.mesh.prev(h)] {
                    let g = self.mesh.face[self.mesh.twin[e]];
                    if comp[g] == FaceId::NONE {
                        comp[g] = f0;
                        stack.push(g);
                    }
                }
            }
            let o = self.mesh.pos[self.mesh.to[self.mesh.fhe[f0]]];
            let vol: f64 = faces
                .iter()
                .map(|&f| {
                    let [a, b, c] = self.mesh.face_vertices(self.mesh.fhe[f]).map(|v| self.mesh.pos[v] - o);
                    a.dot(b.cross(c))
                })
                .sum::<f64>()
                / 6.0;
            let tiny = vol.abs() < min_volume;
            if tiny || (remove_inverted && vol < 0.0) {
                removed += 1;
                for &f in &faces {
                    let h = self.mesh.fhe[f];
                    let hs = [h, self.mesh.next[h], self.mesh.prev(h)];
                    for e in hs {
                        let v = self.mesh.to[e];
                        self.mesh.out[v] = HalfEdgeId::NONE;
                    }
                    for e in hs {
                        self.mesh.face[e] = FaceId::NONE;
                    }
                    self.mesh.fhe[f] = HalfEdgeId::NONE;
                }
            }
        }
        removed
    }
}
