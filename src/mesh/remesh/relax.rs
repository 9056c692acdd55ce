//! Tangential relaxation: one vertex at a time moves towards the area-weighted centroid of its one-ring,
//! orthogonally to its volume gradient (which leaves the volume unchanged).

use super::*;

impl Remesher {
    /// Tangential relaxation (Gauss–Seidel): each vertex moves `lambda` of the way to
    /// the area-weighted centroid of its neighbours, with the component along its
    /// volume gradient removed, which keeps the enclosed volume exactly.
    pub(crate) fn relax(&mut self, lambda: f64, l: f64) {
        let nv = self.mesh.pos.len();
        let mut area: IdVec<VertexId, f64> = IdVec::filled(0.0, nv);
        for &h in self.mesh.fhe.iter() {
            if h == HalfEdgeId::NONE {
                continue;
            }
            let a = self.mesh.face_cross(h).length() / 6.0;
            for v in self.mesh.face_vertices(h) {
                area[v] += a;
            }
        }
        let mut buf = Vec::new();
        let mut buf2 = Vec::new();
        for v in VertexId::range(nv) {
            if self.mesh.out[v] == HalfEdgeId::NONE || self.is_frozen(v) {
                continue;
            }
            self.mesh.ring(v, &mut buf);
            let mut c = DVec3::ZERO;
            let mut w = 0.0;
            let mut g = DVec3::ZERO;
            for &o in buf.iter() {
                let n = self.mesh.to[o];
                let wn = area[n].max(1e-30);
                c += self.mesh.pos[n] * wn;
                w += wn;
                g += self.mesh.face_cross(o);
            }
            if w <= 0.0 || g.length_squared() == 0.0 {
                continue;
            }
            let p = self.mesh.pos[v];
            let u = c / w - p;
            let mut d = lambda * (u - g * (u.dot(g) / g.length_squared()));
            if d.length() > 0.5 * l {
                d *= 0.5 * l / d.length();
            }
            let guarded = self.guarded(&[v]);
            for _ in 0..3 {
                let mut ok = self.move_keeps_faces(v, p + d, &mut buf2);
                if ok && guarded {
                    let (tris, faces) = self.fan_moved(v, p + d, &mut buf2);
                    let mut cand = Vec::new();
                    ok = !self.would_intersect(&tris, &faces, &mut cand);
                }
                if ok {
                    self.mesh.pos[v] = p + d;
                    self.touch_vertex(v, &mut buf2);
                    break;
                }
                d *= 0.5;
            }
        }
    }
}
