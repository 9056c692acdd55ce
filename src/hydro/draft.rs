//! Heave equilibrium: the waterline at which displaced mass equals body mass (DESIGN.md §3).
//!
//! The displaced volume `V(h)` is continuous and non-decreasing in the waterline `h`, with
//! derivative the waterplane area `A(h)`: a safeguarded Newton (steps that leave the
//! bracket fall back to bisection) converges in a few steps from any start.

use super::immersed::{immersed_first_parts, Immersed};
use super::{validate_fluid, validate_mesh};
use crate::error::{KeelError, Result};
use crate::mass::{Moments, KG_M3_TO_KG_MM3};
use crate::mesh::TriMesh;
use glam::{DMat3, DVec3};

/// Waterline tolerance of the heave solve (mm).
pub const WATERLINE_TOLERANCE: f64 = 1e-10;

/// Most iterations of the heave solve; bisection alone would reach 2⁻¹⁰⁰ of the height.
const MAX_HEAVE_ITERATIONS: usize = 100;

/// Waterline z (mm) at which `mesh` (closed, outward-oriented, in its world pose) displaces
/// `mass_kg` of a fluid of density `fluid_density` (kg/m³): `ρ_f V(h) = m`, heave only.
/// Accurate to 1e-10 mm. Errors: `Infeasible` when the body is heavier than its full
/// displacement (it sinks), `InvalidArgument`/`InvalidMesh` for bad input.
pub fn equilibrium_draft(mesh: &TriMesh, mass_kg: f64, fluid_density: f64) -> Result<f64> {
    validate_mesh(mesh, "floating body")?;
    validate_fluid(fluid_density)?;
    if !(mass_kg.is_finite() && mass_kg > 0.0) {
        return Err(KeelError::InvalidArgument(format!("body mass must be positive and finite, got {mass_kg} kg")));
    }
    let mut posed = Posed::new(mesh, DVec3::ZERO, mass_kg, fluid_density);
    Ok(posed.solve(DMat3::IDENTITY, None)?.waterline_z)
}

/// A body posed by rotations about a fixed pivot (its centre of mass), with the scratch
/// space to hold the rotated vertices: the repeated heave solves of a GZ curve or of the
/// free-floating equilibrium allocate nothing after construction.
pub(crate) struct Posed<'a> {
    base: &'a [DVec3],
    triangles: &'a [[u32; 3]],
    pivot: DVec3,
    scratch: Vec<DVec3>,
    /// Volume to displace (mm³).
    pub target_volume: f64,
    /// Volume of the whole mesh (mm³).
    pub full_volume: f64,
    /// Fluid density (kg/m³).
    pub fluid_density: f64,
}

/// The body in one pose, floating at heave equilibrium.
#[derive(Clone, Copy, Debug)]
pub(crate) struct PosedState {
    pub rotation: DMat3,
    pub waterline_z: f64,
    pub z_min: f64,
    /// Volume, first moments and waterplane; the second volume moments are not computed (zero).
    pub immersed: Immersed,
}

impl<'a> Posed<'a> {
    /// `mesh` must have been validated.
    pub fn new(mesh: &'a TriMesh, pivot: DVec3, mass_kg: f64, fluid_density: f64) -> Posed<'a> {
        Posed {
            base: &mesh.positions,
            triangles: &mesh.triangles,
            pivot,
            scratch: Vec::with_capacity(mesh.positions.len()),
            target_volume: mass_kg / (fluid_density * KG_M3_TO_KG_MM3),
            // About the bounding-box centre: better conditioned than about the origin.
            full_volume: Moments::of_mesh(mesh).volume(),
            fluid_density,
        }
    }

    /// Rotates the body by `rotation` about the pivot and solves the heave, starting from
    /// `guess` (a waterline z, mm) when given.
    pub fn solve(&mut self, rotation: DMat3, guess: Option<f64>) -> Result<PosedState> {
        let (pivot, base) = (self.pivot, self.base);
        self.scratch.clear();
        self.scratch.extend(base.iter().map(|&p| rotation * (p - pivot) + pivot));
        let (mut z_min, mut z_max) = (f64::INFINITY, f64::NEG_INFINITY);
        for p in &self.scratch {
            z_min = z_min.min(p.z);
            z_max = z_max.max(p.z);
        }
        let (target, full) = (self.target_volume, self.full_volume);
        let sinks = || {
            KeelError::Infeasible(format!(
                "the body sinks: its mass {:.6} kg exceeds its full displacement {:.6} kg \
                 ({:.1} mm³ at {} kg/m³)",
                target * self.fluid_density * KG_M3_TO_KG_MM3,
                full * self.fluid_density * KG_M3_TO_KG_MM3,
                full,
                self.fluid_density
            ))
        };
        if target > full * (1.0 + 1e-12) {
            return Err(sinks());
        }
        let (points, triangles) = (&self.scratch[..], self.triangles);
        let at = |h: f64| immersed_first_parts(points, triangles, h);
        if target >= full {
            return Ok(PosedState { rotation, waterline_z: z_max, z_min, immersed: at(z_max) });
        }
        // Bracket: V(lo) < target ≤ V(hi).
        let (mut lo, mut hi) = (z_min, z_max);
        let mut h = match guess {
            Some(g) if g > lo && g < hi => g,
            _ => lo + (hi - lo) * (target / full),
        };
        for _ in 0..MAX_HEAVE_ITERATIONS {
            let imm = at(h);
            let f = imm.volume() - target;
            if f < 0.0 {
                lo = h;
            } else {
                hi = h;
            }
            let area = imm.waterplane.area;
            let newton = if area > 0.0 { h - f / area } else { f64::NAN };
            let done =
                f == 0.0 || (area > 0.0 && (f / area).abs() <= WATERLINE_TOLERANCE) || hi - lo <= WATERLINE_TOLERANCE;
            if done {
                return Ok(PosedState { rotation, waterline_z: h, z_min, immersed: imm });
            }
            h = if newton > lo && newton < hi { newton } else { 0.5 * (lo + hi) };
        }
        Err(KeelError::Solver(format!(
            "heave equilibrium did not converge in {MAX_HEAVE_ITERATIONS} iterations (bracket [{lo}, {hi}] mm)"
        )))
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::mesh::shapes;
    use std::f64::consts::PI;

    /// A box of density ρ_s in a fluid ρ_f floats at draft T = H ρ_s/ρ_f (Archimedes).
    #[test]
    fn box_draft_matches_archimedes() {
        let mesh = shapes::cuboid(DVec3::new(-60.0, -20.0, -3.0), DVec3::new(60.0, 20.0, 27.0));
        for rho_s in [100.0, 333.0, 500.0, 999.0] {
            let mass = rho_s * KG_M3_TO_KG_MM3 * 120.0 * 40.0 * 30.0;
            let h = equilibrium_draft(&mesh, mass, 1000.0).unwrap();
            let want = -3.0 + 30.0 * rho_s / 1000.0;
            assert!((h - want).abs() < 1e-9, "ρ={rho_s}: {h} vs {want}");
        }
    }

    /// A sphere of radius R floats at the depth d where the cap πd²(3R−d)/3 holds the
    /// displacement. The icosphere lies between the balls of its inradius r_in and of R
    /// (same centre), so its depth is bracketed, rigorously, by the depth of the R-sphere
    /// and that of the r_in-sphere (whose bottom is R − r_in higher).
    #[test]
    fn sphere_draft_is_bracketed_by_the_inscribed_and_circumscribed_spheres() {
        use crate::hydro::testing::{cap_depth_for_volume, inradius};
        let r = 40.0;
        let mesh = shapes::icosphere(r, 5);
        let r_in = inradius(&mesh);
        for fill in [0.1, 0.5, 0.8] {
            let target = fill * 4.0 / 3.0 * PI * r.powi(3);
            let h = equilibrium_draft(&mesh, target * 1000.0 * KG_M3_TO_KG_MM3, 1000.0).unwrap();
            let depth = h + r;
            let d_outer = cap_depth_for_volume(r, target);
            let d_inner = cap_depth_for_volume(r_in, target) + (r - r_in);
            assert!(depth >= d_outer - 1e-9 && depth <= d_inner + 1e-9, "fill {fill}: {d_outer} ≤ {depth} ≤ {d_inner}");
            eprintln!("sphere draft, fill {fill}: depth {depth:.6} in [{d_outer:.6}, {d_inner:.6}] mm");
            let imm = crate::hydro::immersed(&mesh, h);
            assert!((imm.volume() - target).abs() < 1e-9 * target, "mass balance");
        }
    }

    /// Heavier than the full displacement: the body sinks, a typed error says so.
    #[test]
    fn heavier_than_full_displacement_sinks() {
        let mesh = shapes::cuboid(DVec3::ZERO, DVec3::new(10.0, 10.0, 10.0));
        let full = 1000.0 * KG_M3_TO_KG_MM3 * 1000.0;
        assert!(matches!(equilibrium_draft(&mesh, full * 1.001, 1000.0), Err(KeelError::Infeasible(_))));
        let h = equilibrium_draft(&mesh, full, 1000.0).unwrap();
        assert!((h - 10.0).abs() < 1e-9);
        assert!(matches!(equilibrium_draft(&mesh, -1.0, 1000.0), Err(KeelError::InvalidArgument(_))));
        assert!(matches!(equilibrium_draft(&mesh, 0.5e-3, 0.0), Err(KeelError::InvalidArgument(_))));
        assert!(matches!(equilibrium_draft(&TriMesh::default(), 0.5e-3, 1000.0), Err(KeelError::InvalidMesh { .. })));
    }
}
