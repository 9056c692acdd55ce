//! Half-edge connectivity of a closed, 2-manifold, consistently oriented triangle mesh:
//! built from a [`TriMesh`] (which it validates: finite, no repeated corner, and the
//! closed, manifold and oriented checks of [`super::check::connectivity`]), navigated by
//! typed handles ([`VertexId`], [`HalfEdgeId`], [`FaceId`]), written back as a
//! [`TriMesh`]. The local operations on it (split, collapse, flip, relax) live in
//! [`super::remesh`].

use super::{check, TriMesh};
use crate::error::{KeelError, MeshDefect, Result};
use glam::DVec3;
use std::marker::PhantomData;
use std::ops::{Index, IndexMut};

macro_rules! handle {
    ($(#[$doc:meta])* $name:ident) => {
        $(#[$doc])*
        #[repr(transparent)]
        #[derive(Clone, Copy, Debug, PartialEq, Eq, Hash, PartialOrd, Ord)]
        pub(crate) struct $name(pub(crate) u32);

        impl $name {
            /// No element (deleted elements, unset links).
            pub(crate) const NONE: $name = $name(u32::MAX);

            /// The position of this element in the arrays of a [`HalfEdgeMesh`].
            #[inline]
            pub(crate) fn idx(self) -> usize {
                self.0 as usize
            }

            /// The handles `0..n`, in order.
            pub(crate) fn range(n: usize) -> impl Iterator<Item = $name> {
                (0..n as u32).map($name)
            }
        }
    };
}

handle!(
    /// A vertex of a [`HalfEdgeMesh`] (its index in the positions).
    VertexId
);
handle!(
    /// A half-edge of a [`HalfEdgeMesh`]; `3·f + k` for the sides of the input's
    /// triangle `f`, new ones appended by the operations.
    HalfEdgeId
);
handle!(
    /// A face of a [`HalfEdgeMesh`] (the input's triangle index, or appended by splits).
    FaceId
);

/// A vector indexed by the handle type `I`.
pub(crate) struct IdVec<I, T> {
    items: Vec<T>,
    id: PhantomData<I>,
}

impl<I, T> IdVec<I, T> {
    pub(crate) fn with_capacity(n: usize) -> Self {
        IdVec { items: Vec::with_capacity(n), id: PhantomData }
    }

    pub(crate) fn len(&self) -> usize {
        self.items.len()
    }

    pub(crate) fn push(&mut self, x: T) {
        self.items.push(x);
    }

    pub(crate) fn iter(&self) -> std::slice::Iter<'_, T> {
        self.items.iter()
    }
}

impl<I, T: Clone> IdVec<I, T> {
    /// `n` copies of `x`.
    pub(crate) fn filled(x: T, n: usize) -> Self {
        IdVec { items: vec![x; n], id: PhantomData }
    }
}

impl<I, T> From<Vec<T>> for IdVec<I, T> {
    fn from(items: Vec<T>) -> Self {
        IdVec { items, id: PhantomData }
    }
}

macro_rules! index_by {
    ($name:ident) => {
        impl<T> Index<$name> for IdVec<$name, T> {
            type Output = T;
            #[inline]
            fn index(&self, i: $name) -> &T {
                &self.items[i.idx()]
            }
        }
        impl<T> IndexMut<$name> for IdVec<$name, T> {
            #[inline]
            fn index_mut(&mut self, i: $name) -> &mut T {
                &mut self.items[i.idx()]
            }
        }
        #[allow(dead_code)]
        impl<T> IdVec<$name, T> {
            /// The item at `i`, `None` beyond the end.
            #[inline]
            pub(crate) fn get(&self, i: $name) -> Option<&T> {
                self.items.get(i.idx())
            }
            /// The item at `i` to change, `None` beyond the end.
            #[inline]
            pub(crate) fn get_mut(&mut self, i: $name) -> Option<&mut T> {
                self.items.get_mut(i.idx())
            }
        }
    };
}
index_by!(VertexId);
index_by!(HalfEdgeId);
index_by!(FaceId);

/// Half-edge connectivity of a closed triangle mesh. Half-edges of deleted faces are
/// marked with `face == FaceId::NONE`, deleted vertices with `out == HalfEdgeId::NONE`.
pub(crate) struct HalfEdgeMesh {
    /// Vertex positions (mm).
    pub(crate) pos: IdVec<VertexId, DVec3>,
    /// One outgoing half-edge per vertex.
    pub(crate) out: IdVec<VertexId, HalfEdgeId>,
    /// The vertex each half-edge points to.
    pub(crate) to: IdVec<HalfEdgeId, VertexId>,
    /// The next half-edge around the face.
    pub(crate) next: IdVec<HalfEdgeId, HalfEdgeId>,
    /// The opposite half-edge.
    pub(crate) twin: IdVec<HalfEdgeId, HalfEdgeId>,
    /// The face of each half-edge.
    pub(crate) face: IdVec<HalfEdgeId, FaceId>,
    /// One half-edge per face.
    pub(crate) fhe: IdVec<FaceId, HalfEdgeId>,
    /// Valence per vertex, kept up to date by the operations.
    pub(crate) val: IdVec<VertexId, u32>,
}

impl HalfEdgeMesh {
    /// The half-edge mesh of `mesh`, half-edge `3·t + k` running from corner `k` of
    /// triangle `t` to corner `k + 1`. Errors (`InvalidMesh`): empty, non-finite
    /// coordinates, indices out of range, a triangle repeating a vertex, then the
    /// connectivity checks of [`check::connectivity`] (the same as
    /// [`check::check_topology`]'s, in the same order).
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
        check::check_indices(mesh).map_err(bad)?;
        let repeats = |&[a, b, c]: &[u32; 3]| a == b || b == c || c == a;
        if let Some(first) = mesh.triangles.iter().position(repeats) {
            let count = mesh.triangles.iter().filter(|t| repeats(t)).count();
            let [a, b, c] = mesh.corners(first);
            let at = crate::error::At(((a + b + c) / 3.0).to_array());
            return Err(bad(MeshDefect::DegenerateTriangles { count, at }));
        }
        let connectivity = check::connectivity(mesh).map_err(bad)?;
        let nt = mesh.triangles.len();
        let mut m = HalfEdgeMesh {
            pos: mesh.positions.clone().into(),
            out: IdVec::filled(HalfEdgeId::NONE, nv),
            to: IdVec::with_capacity(3 * nt),
            next: IdVec::with_capacity(3 * nt),
            twin: IdVec::filled(HalfEdgeId::NONE, 3 * nt),
            face: IdVec::with_capacity(3 * nt),
            fhe: IdVec::with_capacity(nt),
            val: IdVec::filled(0, nv),
        };
        for (f, tri) in mesh.triangles.iter().enumerate() {
            let h0 = 3 * f as u32;
            m.fhe.push(HalfEdgeId(h0));
            for k in 0..3 {
                let (u, v) = (VertexId(tri[k]), VertexId(tri[(k + 1) % 3]));
                m.to.push(v);
                m.next.push(HalfEdgeId(h0 + ((k as u32 + 1) % 3)));
                m.face.push(FaceId(f as u32));
                m.out[u] = HalfEdgeId(h0 + k as u32);
                m.val[u] += 1;
            }
        }
        for (g, h) in connectivity.twins() {
            let (g, h) = (HalfEdgeId(g), HalfEdgeId(h));
            m.twin[g] = h;
            m.twin[h] = g;
        }
        Ok(m)
    }

    pub(crate) fn to_trimesh(&self) -> TriMesh {
        let mut map: IdVec<VertexId, u32> = IdVec::filled(u32::MAX, self.pos.len());
        let mut out = TriMesh::default();
        for v in VertexId::range(self.pos.len()) {
            if self.out[v] != HalfEdgeId::NONE {
                map[v] = out.positions.len() as u32;
                out.positions.push(self.pos[v]);
            }
        }
        for &h in self.fhe.iter() {
            if h == HalfEdgeId::NONE {
                continue;
            }
            out.triangles.push(self.face_vertices(h).map(|v| map[v]));
        }
        out
    }

    /// The two triangles around the interior edge `h0` (from `a` to `b`): face `f0` is
    /// a → b → c along `h0, h1, h2`, its twin's face `f1` is b → a → d along `t0, t1, t2`.
    pub(crate) fn diamond(&self, h0: HalfEdgeId) -> Diamond {
        let h1 = self.next[h0];
        let h2 = self.next[h1];
        let t0 = self.twin[h0];
        let t1 = self.next[t0];
        let t2 = self.next[t1];
        Diamond {
            h: [h0, h1, h2],
            t: [t0, t1, t2],
            a: self.from(h0),
            b: self.to[h0],
            c: self.to[h1],
            d: self.to[t1],
            f0: self.face[h0],
            f1: self.face[t0],
        }
    }

    #[inline]
    pub(crate) fn prev(&self, h: HalfEdgeId) -> HalfEdgeId {
        self.next[self.next[h]]
    }

    #[inline]
    pub(crate) fn from(&self, h: HalfEdgeId) -> VertexId {
        self.to[self.prev(h)]
    }

    /// Vertices of the face of `h`, starting with `from(h)`.
    #[inline]
    pub(crate) fn face_vertices(&self, h: HalfEdgeId) -> [VertexId; 3] {
        let n = self.next[h];
        [self.to[self.next[n]], self.to[h], self.to[n]]
    }

    /// Outgoing half-edges of `v`, appended to `buf` (cleared first).
    pub(crate) fn ring(&self, v: VertexId, buf: &mut Vec<HalfEdgeId>) {
        buf.clear();
        let start = self.out[v];
        if start == HalfEdgeId::NONE {
            return;
        }
        let mut h = start;
        loop {
            buf.push(h);
            h = self.twin[self.prev(h)];
            if h == start || buf.len() > 10_000 {
                break;
            }
        }
    }

    #[inline]
    pub(crate) fn valence(&self, v: VertexId) -> usize {
        self.val[v] as usize
    }

    pub(crate) fn has_edge(&self, a: VertexId, b: VertexId) -> bool {
        let start = self.out[a];
        let mut h = start;
        let mut n = 0;
        loop {
            if self.to[h] == b {
                return true;
            }
            h = self.twin[self.prev(h)];
            n += 1;
            if h == start || n > 10_000 {
                return false;
            }
        }
    }

    pub(crate) fn edge_len(&self, h: HalfEdgeId) -> f64 {
        self.pos[self.from(h)].distance(self.pos[self.to[h]])
    }

    pub(crate) fn live(&self, h: HalfEdgeId) -> bool {
        self.face[h] != FaceId::NONE
    }

    /// Twice the area vector of the face of `h`.
    pub(crate) fn face_cross(&self, h: HalfEdgeId) -> DVec3 {
        let [a, b, c] = self.face_vertices(h).map(|v| self.pos[v]);
        (b - a).cross(c - a)
    }

    /// Gradient of 6 × the enclosed volume with respect to vertex `v`: the sum of its
    /// faces' doubled area vectors (the direction of the area-weighted normal).
    pub(crate) fn volume_gradient(&self, v: VertexId, buf: &mut Vec<HalfEdgeId>) -> DVec3 {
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
    pub(crate) h: [HalfEdgeId; 3],
    pub(crate) t: [HalfEdgeId; 3],
    pub(crate) a: VertexId,
    pub(crate) b: VertexId,
    pub(crate) c: VertexId,
    pub(crate) d: VertexId,
    pub(crate) f0: FaceId,
    pub(crate) f1: FaceId,
}
