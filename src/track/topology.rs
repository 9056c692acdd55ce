//! Combinatorial checks of a triangle mesh: closed, 2-manifold, consistently
//! oriented; connected components with their Euler characteristic and volume.

use crate::mesh::TriMesh;
use super::geom::{fast_map, FastMap};

/// A connected component (by shared vertices) of a mesh.
#[derive(Clone, Debug, PartialEq)]
pub struct Component {
    /// Triangle indices of the component.
    pub triangles: Vec<u32>,
    /// Number of distinct vertices used.
    pub vertices: usize,
    /// V − E + F (2 for a sphere, 0 for a torus; valid for closed manifold parts).
    pub euler: i64,
    /// Signed enclosed volume (mm³), positive for outward normals.
    pub volume: f64,
}

/// What [`analyze`] found.
#[derive(Clone, Debug, Default, PartialEq)]
pub struct TopologyReport {
    /// Undirected edges used by exactly one triangle.
    pub boundary_edges: usize,
    /// Undirected edges used by more than two triangles.
    pub nonmanifold_edges: usize,
    /// Directed edges used by more than one triangle (the two triangles at an edge
    /// must traverse it in opposite directions).
    pub inconsistent_edges: usize,
    /// Vertices whose triangles form more than one fan (or no closed fan).
    pub nonmanifold_vertices: usize,
    /// Triangles with a repeated vertex index or (numerically) zero area.
    pub degenerate: usize,
    /// Connected components.
    pub components: Vec<Component>,
}

impl TopologyReport {
    /// True if the mesh is closed, 2-manifold, consistently oriented and non-empty.
    pub fn is_closed_manifold_oriented(&self) -> bool {
        self.boundary_edges == 0
            && self.nonmanifold_edges == 0
            && self.inconsistent_edges == 0
            && self.nonmanifold_vertices == 0
            && !self.components.is_empty()
    }
}

/// Relative area below which a triangle counts as degenerate: area ≤ this × (longest
/// edge)². A needle with a 1e-8 rad angle is still counted as valid.
pub(crate) const DEGENERATE_RELATIVE_AREA: f64 = 1e-12;

/// Analyses the connectivity of `mesh`. Cost O(n) with hashing.
pub fn analyze(mesh: &TriMesh) -> TopologyReport {
    let mut rep = TopologyReport::default();
    let nv = mesh.positions.len();
    let mut directed: FastMap<(u32, u32), u32> = fast_map(mesh.triangles.len() * 3);
    let mut undirected: FastMap<(u32, u32), u32> = fast_map(mesh.triangles.len() * 3 / 2);
    for (t, tri) in mesh.triangles.iter().enumerate() {
        let [a, b, c] = *tri;
        if a == b || b == c || c == a || tri.iter().any(|&v| v as usize >= nv) {
            rep.degenerate += 1;
            continue;
        }
        let [pa, pb, pc] = mesh.corners(t);
        let l2 = (pb - pa).length_squared().max((pc - pb).length_squared()).max((pa - pc).length_squared());
        if 0.5 * (pb - pa).cross(pc - pa).length() <= DEGENERATE_RELATIVE_AREA * l2 {
            rep.degenerate += 1;
        }
        for (u, v) in [(a, b), (b, c), (c, a)] {
            *directed.entry((u, v)).or_insert(0) += 1;
            *undirected.entry((u.min(v), u.max(v))).or_insert(0) += 1;
        }
    }
    rep.inconsistent_edges = directed.values().filter(|&&c| c > 1).count();
    rep.boundary_edges = undirected.values().filter(|&&c| c == 1).count();
    rep.nonmanifold_edges = undirected.values().filter(|&&c| c > 2).count();

    // Fans: the link of a vertex v is the set of edges (a → b) of its triangles
    // (v, a, b); for a manifold vertex they form one cycle.
    let mut link: Vec<Vec<(u32, u32)>> = vec![Vec::new(); nv];
    for tri in &mesh.triangles {
        let [a, b, c] = *tri;
        if a == b || b == c || c == a || tri.iter().any(|&v| v as usize >= nv) {
            continue;
        }
        link[a as usize].push((b, c));
        link[b as usize].push((c, a));
        link[c as usize].push((a, b));
    }
    for l in &link {
        if l.is_empty() {
            continue;
        }
        let mut next: FastMap<u32, u32> = fast_map(l.len());
        next.extend(l.iter().copied());
        if next.len() != l.len() {
            rep.nonmanifold_vertices += 1;
            continue;
        }
        let start = l[0].0;
        let mut cur = start;
        let mut steps = 0;
        loop {
            match next.get(&cur) {
                Some(&n) => {
                    cur = n;
                    steps += 1;
                    if cur == start || steps > l.len() {
                        break;
                    }
                }
                None => {
                    steps = usize::MAX;
                    break;
                }
            }
        }
        if cur != start || steps != l.len() {
            rep.nonmanifold_vertices += 1;
        }
    }

    // Components by union-find over vertices.
    let mut parent: Vec<u32> = (0..nv as u32).collect();
    fn find(p: &mut [u32], mut x: u32) -> u32 {
        while p[x as usize] != x {
            p[x as usize] = p[p[x as usize] as usize];
            x = p[x as usize];
        }
        x
    }
    for tri in &mesh.triangles {
        if tri.iter().any(|&v| v as usize >= nv) {
            continue;
        }
        let r0 = find(&mut parent, tri[0]);
        for &v in &tri[1..] {
            let r = find(&mut parent, v);
            if r != r0 {
                parent[r as usize] = r0;
            }
        }
    }
    let mut comp_of_root: FastMap<u32, usize> = fast_map(16);
    for (t, tri) in mesh.triangles.iter().enumerate() {
        if tri.iter().any(|&v| v as usize >= nv) {
            continue;
        }
        let r = find(&mut parent, tri[0]);
        let id = *comp_of_root.entry(r).or_insert_with(|| {
            rep.components.push(Component { triangles: Vec::new(), vertices: 0, euler: 0, volume: 0.0 });
            rep.components.len() - 1
        });
        rep.components[id].triangles.push(t as u32);
    }
    for c in &mut rep.components {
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
        // Volume relative to the component's first vertex (translation invariant for
        // closed parts, better conditioned far from the origin).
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
    rep
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::mesh::shapes;
    use glam::DVec3;

    #[test]
    fn closed_shapes_pass_and_defects_are_counted() {
        let s = shapes::icosphere(1.0, 2);
        let r = analyze(&s);
        assert!(r.is_closed_manifold_oriented());
        assert_eq!(r.components.len(), 1);
        assert_eq!(r.components[0].euler, 2);
        let t = analyze(&shapes::torus(3.0, 1.0, 16, 8));
        assert!(t.is_closed_manifold_oriented());
        assert_eq!(t.components[0].euler, 0);

        let mut open = s.clone();
        open.triangles.pop();
        assert_eq!(analyze(&open).boundary_edges, 3);
        let mut flipped = s.clone();
        flipped.triangles[0].swap(1, 2);
        assert!(analyze(&flipped).inconsistent_edges > 0);
        // Two spheres sharing one vertex: a non-manifold vertex.
        let mut a = shapes::icosphere(1.0, 1);
        let mut b = shapes::icosphere(1.0, 1);
        let shift = a.positions[0] - (-b.positions[0]);
        b.translate(DVec3::ZERO);
        for p in &mut b.positions {
            *p = -*p + shift;
        }
        b.reverse_orientation();
        let off = a.positions.len() as u32;
        a.append(&b);
        for t in &mut a.triangles {
            for v in t.iter_mut() {
                if *v == off {
                    *v = 0;
                }
            }
        }
        let r = analyze(&a);
        assert_eq!(r.nonmanifold_vertices, 1);
        assert_eq!(r.boundary_edges, 0);
    }
}
