//! The triangle mesh type and the free functions over it.
//!
//! A [`TriMesh`] is positions plus index triples, nothing more: connectivity
//! structures (edge maps, one-rings) are built by the algorithms that need them.
//! Units are millimetres; z is up. A closed mesh is oriented with normals
//! pointing out of the volume it bounds.

pub mod check;
pub mod collide;
pub mod distance;
pub(crate) mod geom;
pub mod grid;
pub(crate) mod halfedge;
pub(crate) mod hash;
pub mod implicit;
pub mod intersect;
pub mod io;
pub mod isosurface;
pub mod polygon;
pub mod remesh;
pub mod shapes;
pub mod shells;
pub(crate) mod spatial;
pub mod threemf;
pub mod topology;
pub(crate) mod unionfind;

use glam::{DMat3, DVec3};

/// An indexed triangle mesh in millimetres.
#[derive(Clone, Debug, Default, PartialEq)]
pub struct TriMesh {
    /// Vertex positions (mm).
    pub positions: Vec<DVec3>,
    /// Triangles as counter-clockwise (seen from outside) vertex index triples.
    pub triangles: Vec<[u32; 3]>,
}

/// An axis-aligned bounding box (mm).
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Aabb {
    pub min: DVec3,
    pub max: DVec3,
}

impl Aabb {
    /// The empty box (inverted so that any point grows it).
    pub fn empty() -> Self {
        Aabb { min: DVec3::splat(f64::INFINITY), max: DVec3::splat(f64::NEG_INFINITY) }
    }
    /// Grows the box to contain `p`.
    pub fn grow(&mut self, p: DVec3) {
        self.min = self.min.min(p);
        self.max = self.max.max(p);
    }
    /// Side lengths.
    pub fn extent(&self) -> DVec3 {
        self.max - self.min
    }
    /// Length of the diagonal (the model's "diameter" D of the paper).
    pub fn diagonal(&self) -> f64 {
        self.extent().length()
    }
    pub fn center(&self) -> DVec3 {
        0.5 * (self.min + self.max)
    }
    /// Whether `p` lies in the box (its faces included).
    pub fn contains(&self, p: DVec3) -> bool {
        p.cmpge(self.min).all() && p.cmple(self.max).all()
    }
}

impl TriMesh {
    pub fn new(positions: Vec<DVec3>, triangles: Vec<[u32; 3]>) -> Self {
        TriMesh { positions, triangles }
    }

    pub fn vertex_count(&self) -> usize {
        self.positions.len()
    }

    pub fn triangle_count(&self) -> usize {
        self.triangles.len()
    }

    pub fn is_empty(&self) -> bool {
        self.triangles.is_empty()
    }

    /// The three corners of triangle `t`.
    #[inline]
    pub fn corners(&self, t: usize) -> [DVec3; 3] {
        let [a, b, c] = self.triangles[t];
        [self.positions[a as usize], self.positions[b as usize], self.positions[c as usize]]
    }

    /// Area-weighted normal of triangle `t` (length = 2 × area).
    #[inline]
    pub fn triangle_cross(&self, t: usize) -> DVec3 {
        let [a, b, c] = self.corners(t);
        (b - a).cross(c - a)
    }

    /// Area of triangle `t` (mm²).
    pub fn triangle_area(&self, t: usize) -> f64 {
        0.5 * self.triangle_cross(t).length()
    }

    /// Total surface area (mm²).
    pub fn area(&self) -> f64 {
        (0..self.triangles.len()).map(|t| self.triangle_area(t)).sum()
    }

    /// Bounding box of the vertices that triangles use (all vertices if none).
    pub fn bbox(&self) -> Aabb {
        let mut b = Aabb::empty();
        for p in &self.positions {
            b.grow(*p);
        }
        b
    }

    /// Signed enclosed volume (mm³): positive for an outward-oriented closed mesh.
    pub fn signed_volume(&self) -> f64 {
        self.triangles
            .iter()
            .map(|&[a, b, c]| {
                let (a, b, c) = (self.positions[a as usize], self.positions[b as usize], self.positions[c as usize]);
                a.dot(b.cross(c))
            })
            .sum::<f64>()
            / 6.0
    }

    /// Area-weighted vertex normals, normalised (zero for isolated vertices).
    pub fn vertex_normals(&self) -> Vec<DVec3> {
        let mut n = vec![DVec3::ZERO; self.positions.len()];
        for (t, tri) in self.triangles.iter().enumerate() {
            let c = self.triangle_cross(t);
            for &v in tri {
                n[v as usize] += c;
            }
        }
        for v in &mut n {
            *v = v.normalize_or_zero();
        }
        n
    }

    /// Moves every vertex by `d` (mm).
    pub fn translate(&mut self, d: DVec3) {
        for p in &mut self.positions {
            *p += d;
        }
    }

    /// Returns a copy with every vertex mapped by `p -> rotation * p + translation`.
    pub fn transformed(&self, rotation: DMat3, translation: DVec3) -> TriMesh {
        TriMesh {
            positions: self.positions.iter().map(|&p| rotation * p + translation).collect(),
            triangles: self.triangles.clone(),
        }
    }

    /// Flips the orientation of every triangle.
    pub fn reverse_orientation(&mut self) {
        for t in &mut self.triangles {
            t.swap(1, 2);
        }
    }

    /// A copy with the orientation of every triangle flipped.
    pub fn reversed(&self) -> TriMesh {
        let mut m = self.clone();
        m.reverse_orientation();
        m
    }

    /// Appends `other`'s vertices and triangles (a disjoint union).
    pub fn append(&mut self, other: &TriMesh) {
        let off = self.positions.len() as u32;
        self.positions.extend_from_slice(&other.positions);
        self.triangles.extend(other.triangles.iter().map(|t| [t[0] + off, t[1] + off, t[2] + off]));
    }

    /// Drops vertices that no triangle uses, renumbering the rest.
    pub fn remove_unused_vertices(&mut self) {
        let mut map = vec![u32::MAX; self.positions.len()];
        let mut kept = Vec::with_capacity(self.positions.len());
        for t in &mut self.triangles {
            for v in t.iter_mut() {
                let i = *v as usize;
                if map[i] == u32::MAX {
                    map[i] = kept.len() as u32;
                    kept.push(self.positions[i]);
                }
                *v = map[i];
            }
        }
        self.positions = kept;
    }
}
