//! Half-edge connectivity of a closed, 2-manifold, consistently oriented triangle mesh:
//! built from a [`TriMesh`] (which it validates: closed, manifold, oriented, finite, no
//! degenerate triangles), navigated by half-edge ids (`u32`), written back as a
//! [`TriMesh`]. The local operations on it (split, collapse, flip, relax) live in
//! [`super::remesh`].

use super::TriMesh;
use crate::error::{KeelError, MeshDefect, Result};
use glam::DVec3;

/// The id of no half-edge, face or vertex (deleted elements, unset links).
pub(crate) const NONE: u32 = u32::MAX;

/// Half-edge connectivity of a closed triangle mesh. Half-edges of deleted faces are
/// marked with `face == NONE`, deleted vertices with `out == NONE`.
pub(crate) struct HalfEdgeMesh {
    pub(crate) pos: Vec<DVec3>,
    /// One outgoing half-edge per vertex.
    pub(crate) out: Vec<u32>,
    pub(crate) to: Vec<u32>,
    pub(crate) next: Vec<u32>,
    pub(crate) twin: Vec<u32>,
    pub(crate) face: Vec<u32>,
    /// One half-edge per face.
    pub(crate) fhe: Vec<u32>,
    /// Valence per vertex, kept up to date by the operations.
    pub(crate) val: Vec<u32>,
}

impl HalfEdgeMesh {
    pub(crate) fn from_trimesh(mesh: &TriMesh) -> Result<Self> {
        let nv = mesh.positions.len();
        let bad = |defect| KeelError::InvalidMesh { what: "mesh to remesh".into(), defect };
        if mesh.triangles.is_empty() {
            return Err(bad(MeshDefect::Empty));
        }
        let nonfinite = mesh.positions.iter().filter(|p| !p.is_finite()).count();
        if nonfinite > 0 {
            return Err(bad(MeshDefect::NonFiniteCoordinates { count: nonfinite }));
        }
        let nt = mesh.triangles.len();
        let mut m = HalfEdgeMesh {
            pos: mesh.positions.clone(),
            out: vec![NONE; nv],
            to: Vec::with_capacity(3 * nt),
            next: Vec::with_capacity(3 * nt),
            twin: vec![NONE; 3 * nt],
            face: Vec::with_capacity(3 * nt),
            fhe: Vec::with_capacity(nt),
            val: Vec::new(),
        };
        // Half-edges by origin vertex (CSR), to find twins and repeated directed
        // edges without hashing.
        let mut origin: Vec<u32> = Vec::with_capacity(3 * nt);
        let mut out_count = vec![0u32; nv];
        let (mut degenerate, mut inconsistent, mut out_of_range) = (0, 0, 0);
        let mut max_index = 0u64;
        for tri in &mesh.triangles {
            let [a, b, c] = *tri;
            if tri.iter().any(|&v| v as usize >= nv) {
                out_of_range += 1;
                max_index = max_index.max(a.max(b).max(c) as u64);
                continue;
            }
            if a == b || b == c || c == a {
                degenerate += 1;
                continue;
            }
            let f = m.fhe.len() as u32;
            let h0 = m.to.len() as u32;
            m.fhe.push(h0);
            for (k, (u, v)) in [(a, b), (b, c), (c, a)].into_iter().enumerate() {
                let h = h0 + k as u32;
                m.to.push(v);
                m.next.push(h0 + ((k as u32 + 1) % 3));
                m.face.push(f);
                origin.push(u);
                m.out[u as usize] = h;
                out_count[u as usize] += 1;
            }
        }
        if out_of_range > 0 {
            return Err(bad(MeshDefect::IndexOutOfRange { count: out_of_range, max_index, vertices: nv }));
        }
        if degenerate > 0 {
            return Err(bad(MeshDefect::DegenerateTriangles { count: degenerate }));
        }
        let mut first = vec![0u32; nv + 1];
        for &u in &origin {
            first[u as usize + 1] += 1;
        }
        for v in 0..nv {
            first[v + 1] += first[v];
        }
        let mut fill = first.clone();
        let mut by_origin = vec![0u32; origin.len()];
        for (h, &u) in origin.iter().enumerate() {
            by_origin[fill[u as usize] as usize] = h as u32;
            fill[u as usize] += 1;
        }
        let outgoing = |u: u32| &by_origin[first[u as usize] as usize..first[u as usize + 1] as usize];
        // A directed edge used twice: two faces on the same side of it.
        for u in 0..nv as u32 {
            let hs = outgoing(u);
            for (i, &h) in hs.iter().enumerate() {
                if hs[..i].iter().any(|&g| m.to[g as usize] == m.to[h as usize]) {
                    inconsistent += 1;
                }
            }
        }
        if inconsistent > 0 {
            return Err(bad(MeshDefect::InconsistentOrientation { count: inconsistent }));
        }
        m.twin.truncate(m.to.len());
        let mut boundary = 0;
        for (h, &u) in origin.iter().enumerate() {
            let v = m.to[h];
            match outgoing(v).iter().find(|&&t| m.to[t as usize] == u) {
                Some(&t) => m.twin[h] = t,
                None => boundary += 1,
            }
        }
        if boundary > 0 {
            return Err(bad(MeshDefect::NotClosed { count: boundary }));
        }
        let mut nonmanifold = 0;
        for v in 0..nv {
            if m.out[v] == NONE {
                continue;
            }
            let mut count = 0u32;
            let start = m.out[v];
            let mut h = start;
            loop {
                count += 1;
                h = m.twin[m.prev(h) as usize];
                if h == start || count > out_count[v] {
                    break;
                }
            }
            if count != out_count[v] {
                nonmanifold += 1;
            }
        }
        if nonmanifold > 0 {
            return Err(bad(MeshDefect::NonManifoldVertices { count: nonmanifold }));
        }
        m.val = out_count;
        Ok(m)
    }

    pub(crate) fn to_trimesh(&self) -> TriMesh {
        let mut map = vec![NONE; self.pos.len()];
        let mut out = TriMesh::default();
        for (v, &o) in self.out.iter().enumerate() {
            if o != NONE {
                map[v] = out.positions.len() as u32;
                out.positions.push(self.pos[v]);
            }
        }
        for (f, &h) in self.fhe.iter().enumerate() {
            if h == NONE {
                continue;
            }
            let _ = f;
            let [a, b, c] = self.face_vertices(h);
            out.triangles.push([map[a as usize], map[b as usize], map[c as usize]]);
        }
        out
    }

    /// The two triangles around the interior edge `h0` (from `a` to `b`): face `f0` is
    /// a → b → c along `h0, h1, h2`, its twin's face `f1` is b → a → d along `t0, t1, t2`.
    pub(crate) fn diamond(&self, h0: u32) -> Diamond {
        let h1 = self.next[h0 as usize];
        let h2 = self.next[h1 as usize];
        let t0 = self.twin[h0 as usize];
        let t1 = self.next[t0 as usize];
        let t2 = self.next[t1 as usize];
        Diamond {
            h: [h0, h1, h2],
            t: [t0, t1, t2],
            a: self.from(h0),
            b: self.to[h0 as usize],
            c: self.to[h1 as usize],
            d: self.to[t1 as usize],
            f0: self.face[h0 as usize],
            f1: self.face[t0 as usize],
        }
    }

    #[inline]
    pub(crate) fn prev(&self, h: u32) -> u32 {
        self.next[self.next[h as usize] as usize]
    }

    #[inline]
    pub(crate) fn from(&self, h: u32) -> u32 {
        self.to[self.prev(h) as usize]
    }

    /// Vertices of the face of `h`, starting with `from(h)`.
    #[inline]
    pub(crate) fn face_vertices(&self, h: u32) -> [u32; 3] {
        let n = self.next[h as usize];
        [self.to[self.next[n as usize] as usize], self.to[h as usize], self.to[n as usize]]
    }

    /// Outgoing half-edges of `v`, appended to `buf` (cleared first).
    pub(crate) fn ring(&self, v: u32, buf: &mut Vec<u32>) {
        buf.clear();
        let start = self.out[v as usize];
        if start == NONE {
            return;
        }
        let mut h = start;
        loop {
            buf.push(h);
            h = self.twin[self.prev(h) as usize];
            if h == start || buf.len() > 10_000 {
                break;
            }
        }
    }

    #[inline]
    pub(crate) fn valence(&self, v: u32) -> usize {
        self.val[v as usize] as usize
    }

    pub(crate) fn has_edge(&self, a: u32, b: u32) -> bool {
        let start = self.out[a as usize];
        let mut h = start;
        let mut n = 0;
        loop {
            if self.to[h as usize] == b {
                return true;
            }
            h = self.twin[self.prev(h) as usize];
            n += 1;
            if h == start || n > 10_000 {
                return false;
            }
        }
    }

    pub(crate) fn edge_len(&self, h: u32) -> f64 {
        self.pos[self.from(h) as usize].distance(self.pos[self.to[h as usize] as usize])
    }

    pub(crate) fn live(&self, h: u32) -> bool {
        self.face[h as usize] != NONE
    }

    /// Twice the area vector of the face of `h`.
    pub(crate) fn face_cross(&self, h: u32) -> DVec3 {
        let [a, b, c] = self.face_vertices(h).map(|v| self.pos[v as usize]);
        (b - a).cross(c - a)
    }

    /// Gradient of 6 × the enclosed volume with respect to vertex `v`: the sum of its
    /// faces' doubled area vectors (the direction of the area-weighted normal).
    pub(crate) fn volume_gradient(&self, v: u32, buf: &mut Vec<u32>) -> DVec3 {
        self.ring(v, buf);
        let mut g = DVec3::ZERO;
        for &h in buf.iter() {
            g += self.face_cross(h);
        }
        g
    }
}

/// The half-edges, vertices and faces around one interior edge ([`HalfEdgeMesh::diamond`]).
pub(crate) struct Diamond {
    pub(crate) h: [u32; 3],
    pub(crate) t: [u32; 3],
    pub(crate) a: u32,
    pub(crate) b: u32,
    pub(crate) c: u32,
    pub(crate) d: u32,
    pub(crate) f0: u32,
    pub(crate) f1: u32,
}
