//! The simulated body: the outer surface as its shape (in metres) and mass properties
//! set explicitly from the carved solid (DESIGN.md §6), never derived from a collider density.

use crate::error::{KeelError, Result};
use crate::mass::properties::symmetric_eigen;
use crate::mass::MassProperties;
use crate::mesh::TriMesh;
use glam::{DMat3, DVec3};
use parry3d_f64::transformation::try_convex_hull;
use rapier3d_f64::dynamics::MassProperties as RapierMass;

/// Millimetres to metres ([`crate::units::MM_TO_M`]).
pub const MM: f64 = crate::units::MM_TO_M;
/// kg·mm² to kg·m² ([`crate::units::KG_MM2_TO_KG_M2`]).
pub const KG_MM2: f64 = crate::units::KG_MM2_TO_KG_M2;

/// Mass properties in SI units, in the body frame (the frame of the mesh file).
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct RigidMass {
    /// Mass (kg).
    pub mass: f64,
    /// Centre of mass (m).
    pub com: DVec3,
    /// Inertia tensor about the centre of mass (kg·m²).
    pub inertia: DMat3,
}

impl RigidMass {
    /// From keel's file units: mass (kg), centre of mass (mm), inertia about the centre of
    /// mass (kg·mm², row-major, symmetric). Rejects a non-positive mass, a non-finite value,
    /// an asymmetric tensor, or one that no rigid body can have (a negative principal
    /// moment, or a principal moment larger than the sum of the other two).
    pub fn from_file_units(mass_kg: f64, com_mm: [f64; 3], inertia_kg_mm2: [[f64; 3]; 3]) -> Result<RigidMass> {
        let bad = |why: String| Err(KeelError::InvalidArgument(why));
        if !(mass_kg.is_finite() && mass_kg > 0.0) {
            return bad(format!("mass must be positive, got {mass_kg} kg"));
        }
        if com_mm.iter().chain(inertia_kg_mm2.iter().flatten()).any(|v| !v.is_finite()) {
            return bad("centre of mass or inertia has a non-finite entry".into());
        }
        let i = DMat3::from_cols_array_2d(&inertia_kg_mm2).transpose();
        let scale = i.x_axis.x.abs() + i.y_axis.y.abs() + i.z_axis.z.abs();
        let asym = (i - i.transpose()).to_cols_array().iter().fold(0.0f64, |a, b| a.max(b.abs()));
        if asym > 1e-6 * scale {
            return bad(format!("inertia tensor is not symmetric (asymmetry {asym:.3e} kg·mm²)"));
        }
        let i = (i + i.transpose()) * 0.5;
        let m = RigidMass { mass: mass_kg, com: DVec3::from_array(com_mm) * MM, inertia: i * KG_MM2 };
        let (p, _) = symmetric_eigen(m.inertia);
        let tol = 1e-9 * (p.x.abs() + p.y.abs() + p.z.abs());
        if p.x <= 0.0 || p.x + p.y < p.z - tol {
            return bad(format!(
                "inertia tensor is not that of a rigid body: principal moments {:.4e}, {:.4e}, {:.4e} kg·mm² \
                 (each must be positive and at most the sum of the other two)",
                p.x / KG_MM2,
                p.y / KG_MM2,
                p.z / KG_MM2
            ));
        }
        Ok(m)
    }

    /// From [`MassProperties`] (kg, mm, kg·mm²).
    pub fn from_properties(p: &MassProperties) -> Result<RigidMass> {
        Self::from_file_units(p.mass, p.com.to_array(), p.inertia_com.transpose().to_cols_array_2d())
    }

    /// Inertia tensor about the point `p` (m), by the parallel-axis theorem (kg·m²).
    pub fn inertia_about(&self, p: DVec3) -> DMat3 {
        let d = self.com - p;
        let dd = DMat3::from_cols(d * d.x, d * d.y, d * d.z);
        self.inertia + (DMat3::from_diagonal(DVec3::splat(d.length_squared())) - dd) * self.mass
    }

    /// The same properties as rapier's type (principal moments and frame).
    pub fn to_rapier(&self) -> RapierMass {
        let (moments, axes) = symmetric_eigen(self.inertia);
        let frame = glam::DQuat::from_mat3(&axes).normalize();
        RapierMass::with_principal_inertia_frame(self.com, self.mass, moments, frame)
    }
}

/// The shape used for contact with the ground plane. A plane touches a body only on its
/// convex hull, so every variant but the last is the hull, represented differently.
#[derive(Clone, Copy, Debug, PartialEq, Eq, serde::Serialize, serde::Deserialize)]
#[serde(rename_all = "snake_case")]
pub enum ContactShape {
    /// The default: parry's convex polyhedron of the hull, and, as a triangle mesh, the
    /// hull faces with more than four vertices. The polyhedron's contact with a plane takes
    /// the face turned most toward the plane and keeps at most four of its vertices (the
    /// first four stored); whenever that face has more, the world swaps the polyhedron for
    /// the mesh, which supplies every vertex of such faces. Exact for a plane, and cheap:
    /// one support query for the polyhedron, few triangles in the mesh.
    Hull,
    /// The hull as one triangle mesh: exact too, but every hull triangle near the plane
    /// makes its own contact manifold (a cone's apex has one per triangle of its fan).
    HullMesh,
    /// The convex polyhedron alone: a base face with more than four vertices is not
    /// represented faithfully; kept for comparison.
    HullPolyhedron,
    /// The whole outer surface as a triangle mesh (exact, with every non-hull triangle).
    SurfaceMesh,
}

/// A body ready to simulate: outer surface and its convex hull in metres (body frame),
/// and explicit mass properties.
#[derive(Clone, Debug)]
pub struct SimBody {
    /// Outer surface (m), body frame.
    pub surface: TriMesh,
    /// Convex hull of the outer surface (m), body frame.
    pub hull: TriMesh,
    /// Mass properties (SI), body frame.
    pub mass: RigidMass,
    /// Contact shapes by [`ContactShape`], built on first use (a stand search builds many
    /// worlds on the same body).
    contact_cache: [std::sync::OnceLock<ContactParts>; 4],
}

impl SimBody {
    /// The outer surface back in millimetres (body frame), for keel's hydrostatics.
    pub fn surface_mm(&self) -> TriMesh {
        self.surface.transformed(DMat3::from_diagonal(DVec3::splat(1.0 / MM)), DVec3::ZERO)
    }

    /// Builds the body from an outer surface in millimetres and mass properties.
    pub fn new(outer_mm: &TriMesh, mass: RigidMass) -> Result<SimBody> {
        if outer_mm.is_empty() {
            return Err(KeelError::InvalidMesh { what: "outer surface".into(), defect: crate::MeshDefect::Empty });
        }
        let surface = outer_mm.transformed(DMat3::from_diagonal(DVec3::splat(MM)), DVec3::ZERO);
        let (points, triangles) = try_convex_hull(&surface.positions).map_err(|e| {
            KeelError::InvalidArgument(format!("the outer surface has no convex hull ({e:?}); is it flat?"))
        })?;
        let hull = TriMesh::new(points, triangles);
        Ok(SimBody { surface, hull, mass, contact_cache: Default::default() })
    }

    /// The shapes for contact, as rapier shapes: one, or for [`ContactShape::Hull`] with
    /// large faces the polyhedron and the mesh of large faces with the rule to choose.
    pub fn contact_parts(&self, kind: ContactShape) -> Result<ContactParts> {
        let slot = &self.contact_cache[kind as usize];
        if let Some(p) = slot.get() {
            return Ok(p.clone());
        }
        let parts = self.build_contact_parts(kind)?;
        Ok(slot.get_or_init(|| parts).clone())
    }

    fn build_contact_parts(&self, kind: ContactShape) -> Result<ContactParts> {
        use rapier3d_f64::geometry::SharedShape;
        let fail = |e: String| KeelError::InvalidArgument(format!("cannot build the contact shape: {e}"));
        let mesh = |m: &TriMesh| {
            SharedShape::trimesh(m.positions.clone(), m.triangles.clone()).map_err(|e| fail(format!("{e:?}")))
        };
        let polyhedron = || {
            parry3d_f64::shape::ConvexPolyhedron::from_convex_hull(&self.hull.positions)
                .ok_or_else(|| fail("degenerate hull".into()))
        };
        // A compound of the one polyhedron: its bounding box is the polyhedron's local box
        // moved with the body, where the polyhedron's own is a loop over all its vertices,
        // recomputed several times a step.
        let boxed = |p: parry3d_f64::shape::ConvexPolyhedron| {
            SharedShape::compound(vec![(rapier3d_f64::math::Pose::IDENTITY, SharedShape::new(p))])
        };
        let one = |s, polyhedral| ContactParts { shapes: vec![(s, polyhedral)], switch: None };
        Ok(match kind {
            ContactShape::HullMesh => one(mesh(&self.hull)?, false),
            ContactShape::SurfaceMesh => one(mesh(&self.surface)?, false),
            ContactShape::HullPolyhedron => one(boxed(polyhedron()?), true),
            ContactShape::Hull => {
                let p = polyhedron()?;
                let (big, large) = large_faces(&p);
                if big.is_empty() {
                    one(boxed(p), true)
                } else {
                    let normals = p.faces().iter().map(|f| f.normal).collect();
                    ContactParts {
                        shapes: vec![(boxed(p), true), (mesh(&big)?, false)],
                        switch: Some(FaceSwitch { normals, large }),
                    }
                }
            }
        })
    }

    /// Lowest z of the hull in the pose `(rotation, translation)` (m).
    pub fn lowest_z(&self, rotation: glam::DQuat, translation: DVec3) -> f64 {
        self.hull.positions.iter().map(|&p| (rotation * p + translation).z).fold(f64::INFINITY, f64::min)
    }
}

/// Contact shapes of a body; see [`SimBody::contact_parts`].
#[derive(Clone)]
pub struct ContactParts {
    /// Shapes, each with whether it is a convex polyhedron or a triangle mesh (both meet
    /// the ground as a half-space; see [`super::world`]).
    pub shapes: Vec<(rapier3d_f64::geometry::SharedShape, bool)>,
    /// With two shapes (polyhedron, mesh of large faces): which one to use in a pose.
    pub switch: Option<FaceSwitch>,
}

/// Chooses between the hull polyhedron and the mesh of its large faces, by the rule parry
/// applies for a plane: the face whose outward normal is closest to the plane's inward
/// normal makes the contact.
#[derive(Clone, Debug)]
pub struct FaceSwitch {
    /// Outward unit normals of the polyhedron's faces (body frame).
    pub normals: Vec<DVec3>,
    /// Whether each face has more than four vertices.
    pub large: Vec<bool>,
}

impl std::fmt::Debug for ContactParts {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        f.debug_struct("ContactParts")
            .field("shapes", &self.shapes.len())
            .field("switch", &self.switch.is_some())
            .finish()
    }
}

impl FaceSwitch {
    /// Whether the mesh of large faces should make the contact with the plane z = 0 when
    /// the body has rotation `r`.
    pub fn use_mesh(&self, r: glam::DQuat) -> bool {
        let down = r.inverse() * DVec3::NEG_Z;
        let mut best = (f64::NEG_INFINITY, false);
        for (n, &large) in self.normals.iter().zip(&self.large) {
            let d = n.dot(down);
            if d > best.0 {
                best = (d, large);
            }
        }
        best.1
    }
}

/// The faces of `p` with more than four vertices, as fans of triangles, and for each face
/// whether it is one.
fn large_faces(p: &parry3d_f64::shape::ConvexPolyhedron) -> (TriMesh, Vec<bool>) {
    let mut m = TriMesh::default();
    let adj = p.vertices_adj_to_face();
    let mut large = Vec::with_capacity(p.faces().len());
    for f in p.faces() {
        let n = f.num_vertices_or_edges as usize;
        large.push(n > 4);
        if n <= 4 {
            continue;
        }
        let first = f.first_vertex_or_edge as usize;
        let base = m.positions.len() as u32;
        m.positions.extend(adj[first..first + n].iter().map(|&v| p.points()[v as usize]));
        for k in 1..n as u32 - 1 {
            m.triangles.push([base, base + k, base + k + 1]);
        }
    }
    (m, large)
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::mesh::shapes;
    use crate::Moments;

    /// File units convert to SI: mm → m, kg·mm² → kg·m²; the rapier form keeps the tensor.
    #[test]
    fn rigid_mass_converts_units_and_keeps_the_tensor() {
        let i = [[300.0, 20.0, -10.0], [20.0, 250.0, 5.0], [-10.0, 5.0, 400.0]];
        let m = RigidMass::from_file_units(0.2, [1.0, 2.0, 3.0], i).unwrap();
        assert!((m.com - DVec3::new(1e-3, 2e-3, 3e-3)).length() < 1e-18);
        assert!((m.inertia.y_axis.x - 20e-6).abs() < 1e-18 && (m.inertia.z_axis.z - 400e-6).abs() < 1e-18);
        let back = m.to_rapier().reconstruct_inertia_matrix();
        for c in 0..3 {
            assert!((back.col(c) - m.inertia.col(c)).length() < 1e-15, "{back:?} vs {:?}", m.inertia);
        }
        assert!((m.to_rapier().mass() - 0.2).abs() < 1e-15);
    }

    /// Masses and tensors no rigid body can have are refused, with the reason.
    #[test]
    fn impossible_mass_properties_are_rejected() {
        let ok = [[1.0, 0.0, 0.0], [0.0, 1.0, 0.0], [0.0, 0.0, 1.0]];
        assert!(RigidMass::from_file_units(0.0, [0.0; 3], ok).is_err());
        assert!(RigidMass::from_file_units(f64::NAN, [0.0; 3], ok).is_err());
        assert!(RigidMass::from_file_units(1.0, [f64::INFINITY, 0.0, 0.0], ok).is_err());
        assert!(RigidMass::from_file_units(1.0, [0.0; 3], [[1.0, 0.5, 0.0], [0.0, 1.0, 0.0], [0.0, 0.0, 1.0]]).is_err());
        assert!(
            RigidMass::from_file_units(1.0, [0.0; 3], [[-1.0, 0.0, 0.0], [0.0, 1.0, 0.0], [0.0, 0.0, 1.0]]).is_err()
        );
        // Violates I_z ≤ I_x + I_y.
        let e =
            RigidMass::from_file_units(1.0, [0.0; 3], [[1.0, 0.0, 0.0], [0.0, 1.0, 0.0], [0.0, 0.0, 2.5]]).unwrap_err();
        assert!(e.to_string().contains("sum of the other two"), "{e}");
    }

    /// The hull of a subdivided box is the box: 8 corners, same volume.
    #[test]
    fn hull_of_a_box_is_the_box() {
        let m = shapes::subdivided_cuboid(DVec3::ZERO, DVec3::new(30.0, 20.0, 10.0), 4);
        let p = crate::MassProperties::from_moments(&Moments::of_mesh(&m), 1000.0);
        let b = SimBody::new(&m, RigidMass::from_properties(&p).unwrap()).unwrap();
        assert_eq!(b.hull.vertex_count(), 8);
        assert!((b.hull.signed_volume() - 6e-6).abs() < 1e-18);
        assert!((b.surface.signed_volume() - 6e-6).abs() < 1e-18);
    }
}
