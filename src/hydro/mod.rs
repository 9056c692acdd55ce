//! Hydrostatics (DESIGN.md §3): what floats, how deep, and how stiffly it stays upright.
//!
//! - [`immersed()`]: exact moments and waterplane of the part of a mesh below a plane (§2).
//! - [`equilibrium_draft`]: the waterline at which a body floats, heave only.
//! - [`hydrostatics_at`]: displaced volume, centre of buoyancy, waterplane, `BM` and `GM(α)`.
//! - [`gz_curve`], [`large_angle_stability`]: righting lever against heel angle.
//! - [`free_equilibrium`]: the pose (heave, heel, trim) the body actually takes.
//!
//! Frame: z up, gravity along −z; lengths mm, masses kg, densities kg/m³. A body is
//! posed by rotating it about its centre of mass, which stays fixed; the waterline is then
//! the plane `z = waterline_z` of that frame.

pub mod draft;
pub mod equilibrium;
pub mod gz;
pub mod immersed;
pub mod stability;

pub use draft::equilibrium_draft;
pub use equilibrium::{free_equilibrium, Equilibrium, EquilibriumOptions, EquilibriumResiduals};
pub use gz::{
    default_heel_angles, gz_curve, gz_curve_free_trim, gz_summary, large_angle_stability, trapezoid_area, GzPoint,
    GzSummary, LargeAngleStability,
};
pub use immersed::{immersed, immersed_parts, Immersed, Waterplane};
pub use stability::{hydrostatics_at, Hydrostatics};

use crate::error::{KeelError, MeshDefect, Result};
use crate::mass::{MassProperties, Moments};
use crate::mesh::TriMesh;
use glam::DVec3;

pub use crate::units::WATER_DENSITY;

/// What floats: the outer surface in its design pose, and the mass and centre of mass of
/// the (possibly carved) body. Only the outer surface displaces fluid; a sealed void
/// changes the mass and centre of mass only.
#[derive(Clone, Debug, PartialEq)]
pub struct Body {
    /// Outer surface (mm), closed and outward-oriented, in the design pose.
    pub mesh: TriMesh,
    /// Mass (kg).
    pub mass: f64,
    /// Centre of mass (mm).
    pub com: DVec3,
}

impl Body {
    /// A body with an explicit mass (kg) and centre of mass (mm), e.g. a user override.
    pub fn new(mesh: TriMesh, mass: f64, com: DVec3) -> Result<Body> {
        validate_mesh(&mesh, "floating body")?;
        validate_mass(mass, com)?;
        Ok(Body { mesh, mass, com })
    }

    /// A body with the mass and centre of mass of `props` (e.g. of a carved result).
    pub fn from_mass_properties(mesh: TriMesh, props: &MassProperties) -> Result<Body> {
        Body::new(mesh, props.mass, props.com)
    }

    /// A homogeneous body of `density` (kg/m³): the solid `outer − void` (Eq. 19 of the
    /// paper with ρ_s = `density`). The void, if any, has its normals pointing out of the void.
    pub fn homogeneous(outer: TriMesh, void: Option<&TriMesh>, density: f64) -> Result<Body> {
        if !(density.is_finite() && density > 0.0) {
            return Err(KeelError::InvalidArgument(format!(
                "material density must be positive and finite, got {density} kg/m³"
            )));
        }
        validate_mesh(&outer, "outer surface")?;
        let mut m = Moments::of_mesh(&outer);
        if let Some(v) = void {
            validate_mesh(v, "void surface")?;
            m -= Moments::of_mesh(v);
        }
        if m.volume().is_nan() || m.volume() <= 0.0 {
            return Err(KeelError::InvalidArgument(format!(
                "the solid has no positive volume ({:e} mm³): check the orientations",
                m.volume()
            )));
        }
        let props = MassProperties::from_moments(&m, density);
        Body::new(outer, props.mass, props.com)
    }

    /// Waterline z (mm) at which the body floats in its design pose, heave only.
    pub fn equilibrium_draft(&self, fluid_density: f64) -> Result<f64> {
        equilibrium_draft(&self.mesh, self.mass, fluid_density)
    }

    /// Hydrostatics in the design pose at the equilibrium draft.
    pub fn hydrostatics(&self, fluid_density: f64) -> Result<Hydrostatics> {
        let h = self.equilibrium_draft(fluid_density)?;
        hydrostatics_at(&self.mesh, h, self.com, fluid_density)
    }

    /// GZ curve about the horizontal axis at `heel_axis_deg` from x, at the given heel angles.
    pub fn gz_curve(&self, fluid_density: f64, heel_axis_deg: f64, angles_deg: &[f64]) -> Result<Vec<GzPoint>> {
        gz_curve(&self.mesh, self.mass, self.com, fluid_density, heel_axis_deg, angles_deg)
    }

    /// GZ curve on the default angles with its derived numbers.
    pub fn large_angle_stability(&self, fluid_density: f64, heel_axis_deg: f64) -> Result<LargeAngleStability> {
        large_angle_stability(&self.mesh, self.mass, self.com, fluid_density, heel_axis_deg)
    }

    /// Free-floating equilibrium from the design pose.
    pub fn free_equilibrium(&self, fluid_density: f64, options: &EquilibriumOptions) -> Result<Equilibrium> {
        free_equilibrium(&self.mesh, self.mass, self.com, fluid_density, options)
    }
}

/// Checks what the hydrostatic routines rely on: triangles present, indices in range,
/// finite coordinates, positive enclosed volume.
pub(crate) fn validate_mesh(mesh: &TriMesh, what: &str) -> Result<()> {
    let invalid = |defect| KeelError::InvalidMesh { what: what.to_string(), defect };
    if mesh.triangles.is_empty() {
        return Err(invalid(MeshDefect::Empty));
    }
    let n = mesh.positions.len();
    let bad: Vec<u32> = mesh.triangles.iter().flatten().copied().filter(|&i| i as usize >= n).collect();
    if !bad.is_empty() {
        return Err(invalid(MeshDefect::IndexOutOfRange {
            count: bad.len(),
            max_index: bad.iter().copied().max().unwrap_or(0) as u64,
            vertices: n,
        }));
    }
    let non_finite = mesh.positions.iter().filter(|p| !p.is_finite()).count();
    if non_finite > 0 {
        return Err(invalid(MeshDefect::NonFiniteCoordinates { count: non_finite }));
    }
    let v = mesh.signed_volume();
    if v.is_nan() || v <= 0.0 {
        return Err(KeelError::InvalidArgument(format!(
            "{what}: encloses no positive volume ({v:e} mm³); is it closed and oriented outward?"
        )));
    }
    Ok(())
}

pub(crate) fn validate_mass(mass: f64, com: DVec3) -> Result<()> {
    if !(mass.is_finite() && mass > 0.0) {
        return Err(KeelError::InvalidArgument(format!("body mass must be positive and finite, got {mass} kg")));
    }
    if !com.is_finite() {
        return Err(KeelError::InvalidArgument(format!("centre of mass must be finite, got {com} mm")));
    }
    Ok(())
}

pub(crate) fn validate_fluid(fluid_density: f64) -> Result<()> {
    if !(fluid_density.is_finite() && fluid_density > 0.0) {
        return Err(KeelError::InvalidArgument(format!(
            "fluid density must be positive and finite, got {fluid_density} kg/m³"
        )));
    }
    Ok(())
}

pub(crate) fn validate_angle(value: f64, what: &str) -> Result<()> {
    if !value.is_finite() {
        return Err(KeelError::InvalidArgument(format!("{what} must be finite, got {value}")));
    }
    Ok(())
}

/// Closed forms and faceting bounds shared by the hydrostatics tests.
#[cfg(test)]
pub(crate) mod testing {
    use crate::mesh::TriMesh;
    use std::f64::consts::PI;

    /// Smallest distance from the origin to the plane of any triangle (mm): a polyhedron
    /// inscribed in a sphere centred at the origin contains the ball of this radius.
    pub fn inradius(mesh: &TriMesh) -> f64 {
        (0..mesh.triangle_count())
            .map(|t| {
                let [a, _, _] = mesh.corners(t);
                mesh.triangle_cross(t).normalize().dot(a).abs()
            })
            .fold(f64::INFINITY, f64::min)
    }

    /// Volume (mm³) of the cap of depth `d` (0 ≤ d ≤ 2r) of a ball of radius `r`.
    pub fn cap_volume(r: f64, d: f64) -> f64 {
        let d = d.clamp(0.0, 2.0 * r);
        PI * d * d * (3.0 * r - d) / 3.0
    }

    /// Distance (mm) from the ball's centre down to the centroid of its cap of depth `d`:
    /// 3(2r − d)² / (4(3r − d)).
    pub fn cap_centroid_below_centre(r: f64, d: f64) -> f64 {
        3.0 * (2.0 * r - d).powi(2) / (4.0 * (3.0 * r - d))
    }

    /// Depth of the cap of a ball of radius `r` holding `volume`, by bisection.
    pub fn cap_depth_for_volume(r: f64, volume: f64) -> f64 {
        let (mut a, mut b) = (0.0, 2.0 * r);
        for _ in 0..200 {
            let m = 0.5 * (a + b);
            if cap_volume(r, m) < volume {
                a = m
            } else {
                b = m
            }
        }
        0.5 * (a + b)
    }
}
