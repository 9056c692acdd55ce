//! The shells of a closed mesh: its connected components, each with its signed volume. An
//! outward-facing shell (positive volume) is a solid part; an inward-facing one (negative
//! volume) is a cavity inside a part, as in keel's own `hollow.stl`.

use super::{Aabb, TriMesh};

/// What the shells of a valid model are.
#[derive(Clone, Debug, Default, PartialEq)]
pub struct Shells {
    /// Signed volume of each component (mm³), components in the order of their first triangle.
    pub volumes: Vec<f64>,
    /// Shells that do not bound one solid with the others: an outward-facing shell inside
    /// another part (two solids overlap, their volume counted twice), or an inward-facing
    /// one outside all material (a cavity in nothing). See [`shells`].
    pub misnested: usize,
    /// Whether the nesting was checked (not above [`MAX_NESTING_CHECK`] shells).
    pub nesting_checked: bool,
}

impl Shells {
    /// Outward-facing shells: solid parts.
    pub fn parts(&self) -> usize {
        self.volumes.iter().filter(|&&v| v > 0.0).count()
    }

    /// Inward-facing shells: cavities.
    pub fn cavities(&self) -> usize {
        self.volumes.iter().filter(|&&v| v < 0.0).count()
    }
}

/// The connected components of `mesh` ([`super::topology::components`]), their signed
/// volumes, and how many are misnested. `mesh` must have its indices in range and its shells
/// disjoint (a validated model). A shell is in place when the winding number of the others at
/// one of its vertices is 0 for an outward-facing shell (outside all material, or on an
/// island within a cavity) and 1 for an inward-facing one (inside one part's material). With
/// more than [`MAX_NESTING_CHECK`] shells the nesting is not checked.
pub fn shells(mesh: &TriMesh) -> Shells {
    let comps = super::topology::components(mesh);
    let volumes: Vec<f64> = comps.iter().map(|c| c.volume).collect();
    let mut misnested = 0;
    if comps.len() > 1 && comps.len() <= MAX_NESTING_CHECK {
        // A closed shell winds 0 times about a point outside its box: only shells whose box
        // holds the point are summed.
        let boxes: Vec<Aabb> = comps
            .iter()
            .map(|c| {
                let mut b = Aabb::empty();
                c.triangles.iter().flat_map(|&t| mesh.corners(t as usize)).for_each(|q| b.grow(q));
                b
            })
            .collect();
        for (i, c) in comps.iter().enumerate() {
            let p = mesh.positions[mesh.triangles[c.triangles[0] as usize][0] as usize];
            let w: f64 = comps
                .iter()
                .enumerate()
                .filter(|&(j, _)| j != i && boxes[j].contains(p))
                .flat_map(|(_, o)| &o.triangles)
                .map(|&t| solid_angle(mesh.corners(t as usize), p))
                .sum::<f64>()
                / (4.0 * std::f64::consts::PI);
            let expected = if volumes[i] > 0.0 { 0.0 } else { 1.0 };
            if (w - expected).abs() > 0.5 {
                misnested += 1;
            }
        }
    }
    Shells { nesting_checked: comps.len() <= MAX_NESTING_CHECK, volumes, misnested }
}

/// The most shells whose nesting [`shells`] checks (the check costs shells × triangles).
pub const MAX_NESTING_CHECK: usize = 1000;

/// The signed solid angle triangle `t` subtends at `p` (Van Oosterom and Strackee 1983):
/// positive when `p` sees the triangle's back, so that a closed outward shell sums to 4π at
/// points inside it and 0 outside.
fn solid_angle(t: [glam::DVec3; 3], p: glam::DVec3) -> f64 {
    let [a, b, c] = t.map(|q| q - p);
    let (la, lb, lc) = (a.length(), b.length(), c.length());
    let num = a.dot(b.cross(c));
    let den = la * lb * lc + a.dot(b) * lc + b.dot(c) * la + c.dot(a) * lb;
    2.0 * num.atan2(den)
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::mesh::shapes;
    use glam::DVec3;

    /// Two boxes side by side are two parts; a box with a reversed smaller box inside is one
    /// part and one cavity, with the volumes of the boxes.
    #[test]
    fn parts_and_cavities_are_told_apart() {
        let mut two = shapes::cuboid(DVec3::ZERO, DVec3::splat(10.0));
        two.append(&shapes::cuboid(DVec3::new(20.0, 0.0, 0.0), DVec3::new(30.0, 10.0, 10.0)));
        let s = shells(&two);
        assert_eq!((s.parts(), s.cavities()), (2, 0));
        let mut hollow = shapes::cuboid(DVec3::ZERO, DVec3::splat(10.0));
        hollow.append(&shapes::cuboid(DVec3::splat(2.0), DVec3::splat(8.0)).reversed());
        let s = shells(&hollow);
        assert_eq!((s.parts(), s.cavities()), (1, 1));
        assert!((s.volumes[0] - 1000.0).abs() < 1e-9 && (s.volumes[1] + 216.0).abs() < 1e-9, "{:?}", s.volumes);
        assert_eq!((shells(&two).misnested, s.misnested), (0, 0));
    }

    /// Shells that do not bound one solid: a box inside a box both facing out (two solids
    /// overlapping), a reversed box alone beside a part (a cavity in nothing). A ball on an
    /// island inside a cavity is in place.
    #[test]
    fn misnested_shells_are_counted() {
        let outer = shapes::cuboid(DVec3::ZERO, DVec3::splat(10.0));
        let mut nested = outer.clone();
        nested.append(&shapes::cuboid(DVec3::splat(2.0), DVec3::splat(8.0)));
        assert_eq!(shells(&nested).misnested, 1);
        let mut stray = outer.clone();
        stray.append(&shapes::cuboid(DVec3::new(20.0, 0.0, 0.0), DVec3::new(30.0, 10.0, 10.0)).reversed());
        assert_eq!(shells(&stray).misnested, 1);
        let mut island = outer.clone();
        island.append(&shapes::cuboid(DVec3::splat(1.0), DVec3::splat(9.0)).reversed());
        island.append(&shapes::cuboid(DVec3::splat(3.0), DVec3::splat(7.0)));
        let s = shells(&island);
        assert_eq!((s.parts(), s.cavities(), s.misnested), (2, 1, 0));
    }
}
