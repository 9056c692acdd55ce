//! Connected components of a closed mesh with their Euler characteristic and
//! enclosed volume, and the faces around each vertex. Validity itself (closed, 2-manifold, oriented, no degenerate
//! triangles) is [`crate::mesh::check::check_topology`]'s job.

use crate::error::MeshDefect;
use crate::mesh::unionfind::UnionFind;
use crate::mesh::{check, TriMesh};

/// The faces around each vertex of a mesh, in triangle order, packed (a triangle naming a
/// vertex twice is listed twice).
pub(crate) struct VertexFaces {
    start: Vec<u32>,
    faces: Vec<u32>,
}

impl VertexFaces {
    pub(crate) fn of(mesh: &TriMesh) -> VertexFaces {
        let mut start = vec![0u32; mesh.positions.len() + 1];
        for t in &mesh.triangles {
            for &v in t {
                start[v as usize + 1] += 1;
            }
        }
        for i in 0..start.len() - 1 {
            start[i + 1] += start[i];
        }
        let mut fill = start.clone();
        let mut faces = vec![0u32; 3 * mesh.triangles.len()];
        for (f, t) in mesh.triangles.iter().enumerate() {
            for &v in t {
                faces[fill[v as usize] as usize] = f as u32;
                fill[v as usize] += 1;
            }
        }
        VertexFaces { start, faces }
    }

    /// The faces around vertex `v`.
    pub(crate) fn at(&self, v: usize) -> &[u32] {
        &self.faces[self.start[v] as usize..self.start[v + 1] as usize]
    }
}

/// A connected component (by shared vertices) of a mesh.
#[derive(Clone, Debug, PartialEq)]
pub struct Component {
    /// Triangle indices of the component.
    pub triangles: Vec<u32>,
    /// Number of distinct vertices used.
    pub vertices: usize,
    /// V − E + F (2 for a sphere, 0 for a torus).
    pub euler: i64,
    /// Signed enclosed volume (mm³), positive for outward normals.
    pub volume: f64,
}

/// How many components [`components`] finds in `mesh` (indices must be in range), without
/// measuring them.
pub fn component_count(mesh: &TriMesh) -> usize {
    let mut sets = UnionFind::new(mesh.positions.len());
    for tri in &mesh.triangles {
        for &v in &tri[1..] {
            sets.union(tri[0], v);
        }
    }
    let mut root = vec![false; mesh.positions.len()];
    let mut count = 0;
    for tri in &mesh.triangles {
        let r = sets.find(tri[0]) as usize;
        if !root[r] {
            root[r] = true;
            count += 1;
        }
    }
    count
}

/// Components of `mesh` (indices must be in range), in the order of their first
/// triangle.
pub fn components(mesh: &TriMesh) -> Vec<Component> {
    let nv = mesh.positions.len();
    let mut sets = UnionFind::new(nv);
    for tri in &mesh.triangles {
        for &v in &tri[1..] {
            sets.union(tri[0], v);
        }
    }
    let mut comp_of_root = vec![usize::MAX; nv];
    let mut comps: Vec<Component> = Vec::new();
    for (t, tri) in mesh.triangles.iter().enumerate() {
        let r = sets.find(tri[0]) as usize;
        if comp_of_root[r] == usize::MAX {
            comp_of_root[r] = comps.len();
            comps.push(Component { triangles: Vec::new(), vertices: 0, euler: 0, volume: 0.0 });
        }
        comps[comp_of_root[r]].triangles.push(t as u32);
    }
    for c in &mut comps {
        let mut verts: Vec<u32> = c.triangles.iter().flat_map(|&t| mesh.triangles[t as usize]).collect();
        verts.sort_unstable();
        verts.dedup();
        c.vertices = verts.len();
        let mut edges: Vec<(u32, u32)> = c
            .triangles
            .iter()
            .flat_map(|&t| {
                let [a, b, cc] = mesh.triangles[t as usize];
                [(a.min(b), a.max(b)), (b.min(cc), b.max(cc)), (cc.min(a), cc.max(a))]
            })
            .collect();
        edges.sort_unstable();
        edges.dedup();
        c.euler = c.vertices as i64 - edges.len() as i64 + c.triangles.len() as i64;
        // Relative to the component's first vertex: translation invariant for closed
        // parts, and better conditioned far from the origin.
        let o = mesh.positions[verts[0] as usize];
        c.volume = c
            .triangles
            .iter()
            .map(|&t| {
                let [a, b, cc] = mesh.corners(t as usize);
                (a - o).dot((b - o).cross(cc - o))
            })
            .sum::<f64>()
            / 6.0;
    }
    comps
}

/// The components of a valid closed mesh: [`check::check_topology`] first (closed,
/// 2-manifold, consistently oriented, no degenerate triangle), then [`components`].
pub fn closed_components(mesh: &TriMesh) -> Result<Vec<Component>, MeshDefect> {
    check::check_topology(mesh)?;
    Ok(components(mesh))
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::mesh::shapes;
    use glam::DVec3;

    #[test]
    fn components_of_shapes() {
        let c = closed_components(&shapes::icosphere(1.0, 2)).unwrap();
        assert_eq!(c.len(), 1);
        assert_eq!(c[0].euler, 2);
        assert!((c[0].volume - shapes::icosphere(1.0, 2).signed_volume()).abs() < 1e-12);
        let mut two = shapes::torus(3.0, 1.0, 16, 8);
        let mut s = shapes::icosphere(1.0, 1).reversed();
        s.translate(DVec3::new(10.0, 0.0, 0.0));
        two.append(&s);
        let c = closed_components(&two).unwrap();
        assert_eq!(c.len(), 2);
        assert_eq!((c[0].euler, c[1].euler), (0, 2));
        assert!(c[0].volume > 0.0 && c[1].volume < 0.0);
        // Counted without measuring; a vertex no triangle uses is no component.
        two.positions.push(DVec3::splat(50.0));
        assert_eq!((component_count(&two), components(&two).len()), (2, 2));
        assert_eq!(component_count(&shapes::icosphere(1.0, 2)), 1);
        assert_eq!(component_count(&TriMesh::default()), 0);
    }
}
