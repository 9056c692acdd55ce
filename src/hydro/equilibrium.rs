//! Free-floating equilibrium: the heave, heel and trim a body takes (DESIGN.md §3).
//!
//! Three hydrostatic residuals vanish at equilibrium: displaced mass − body mass, and the
//! two horizontal offsets of the centre of buoyancy B from the centre of mass G (the
//! righting moments). The first is solved exactly at every pose by the heave solve; the
//! other two are, with the heave solved, the gradient of `E = z_G − z_B` (the potential
//! energy per unit weight) over heel φ and trim ψ. Newton on that gradient, with the
//! analytic Hessian (waterplane tensor and `V·GM` terms) and a backtracking line search on
//! `E`, converges quadratically, and, because it descends `E`, to a *stable* equilibrium:
//! from an unstable one (a top-heavy body started upright) it leaves along the direction of
//! negative curvature toward the heeled one.

use super::draft::{Posed, PosedState};
use super::{validate_angle, validate_fluid, validate_mass, validate_mesh};
use crate::error::{KeelError, Result};
use crate::mass::KG_M3_TO_KG_MM3;
use crate::mesh::TriMesh;
use glam::{DMat3, DVec2, DVec3};

/// Parameters of [`free_equilibrium`].
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct EquilibriumOptions {
    /// Starting heel about x (degrees, default 0: the design pose).
    pub start_heel_deg: f64,
    /// Starting trim about y (degrees, default 0).
    pub start_trim_deg: f64,
    /// Most Newton iterations (default 100).
    pub max_iterations: usize,
    /// Converged when both horizontal offsets of B from G are below this (mm, default 1e-9).
    pub offset_tolerance: f64,
    /// Largest rotation of one step (degrees, default 10).
    pub max_step_deg: f64,
}

impl Default for EquilibriumOptions {
    fn default() -> Self {
        EquilibriumOptions {
            start_heel_deg: 0.0,
            start_trim_deg: 0.0,
            max_iterations: 100,
            offset_tolerance: 1e-9,
            max_step_deg: 10.0,
        }
    }
}

/// Residuals of the three hydrostatic equations at the returned pose.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct EquilibriumResiduals {
    /// Displaced fluid mass − body mass (kg).
    pub mass_kg: f64,
    /// Horizontal offset of the centre of buoyancy from the centre of mass, x and y (mm).
    pub offset_x_mm: f64,
    pub offset_y_mm: f64,
}

/// A free-floating pose. The body is rotated about its centre of mass (which stays where
/// it is in the design pose) by `rotation = R_y(trim) · R_x(heel)`, and floats at
/// `z = waterline_z` of that frame.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Equilibrium {
    /// Heel about x (degrees): positive raises the +y side.
    pub heel_deg: f64,
    /// Trim about y (degrees): positive lowers the +x end.
    pub trim_deg: f64,
    /// The rotation taking the design pose to this one, about the centre of mass.
    pub rotation: DMat3,
    /// Waterline z (mm) in the frame where the centre of mass is fixed.
    pub waterline_z: f64,
    /// Draft (mm): waterline above the posed body's lowest point.
    pub draft: f64,
    /// Centre of buoyancy (mm).
    pub cob: DVec3,
    pub residuals: EquilibriumResiduals,
    /// Newton iterations taken.
    pub iterations: usize,
    /// Whether the offsets reached the tolerance.
    pub converged: bool,
    /// Eigenvalues (ascending, mm per rad) of the Hessian of `z_G − z_B` over (heel, trim):
    /// the principal metacentric heights of this pose. Both positive: stable.
    pub stiffness: [f64; 2],
    /// Both stiffnesses positive.
    pub stable: bool,
}

impl Equilibrium {
    /// The posed copy of `mesh` (design pose → this pose): rotated about `com`, which stays
    /// fixed, so the water surface is the plane `z = waterline_z`. Shift it by
    /// `−waterline_z` along z to put the water surface at z = 0.
    pub fn posed_mesh(&self, mesh: &TriMesh, com: DVec3) -> TriMesh {
        mesh.transformed(self.rotation, com - self.rotation * com)
    }
}

/// One pose, evaluated: energy, gradient and Hessian over (heel, trim).
struct Evaluation {
    x: DVec2,
    state: PosedState,
    energy: f64,
    offset: DVec2,
    gradient: DVec2,
    hessian: [[f64; 2]; 2],
}

fn rotation_of(x: DVec2) -> DMat3 {
    DMat3::from_rotation_y(x.y) * DMat3::from_rotation_x(x.x)
}

/// Energy `E = z_G − z_B` (mm), its gradient (mm/rad) and Hessian (mm/rad²) over
/// (φ, ψ) with the heave solved. For a rotation about a world axis ω through G, with
/// `Q = V(B − G)` and the waterplane tensor `I` about its centroid, the derivative of Q at
/// constant displacement is `ω × Q − (ω_x I_{·y} − ω_y I_{·x})`; `∂R/∂φ` rotates about
/// `ω_φ = R_y(ψ) x̂`, `∂R/∂ψ` about `ŷ`; and `∂E/∂θ_ω = (Q_x ω_y − Q_y ω_x)/V`.
fn evaluate(posed: &mut Posed<'_>, com: DVec3, x: DVec2, guess: Option<f64>) -> Result<Evaluation> {
    let state = posed.solve(rotation_of(x), guess)?;
    let imm = &state.immersed;
    let v = imm.volume();
    let q = imm.moments.first() - v * com;
    let i = imm.waterplane.second;
    let (ixx, ixy, iyy) = (i.x_axis.x, i.x_axis.y, i.y_axis.y);
    let (s, c) = x.y.sin_cos();
    let w_phi = DVec3::new(c, 0.0, -s);
    let w_psi = DVec3::Y;
    // Reduced derivatives of (Q_x, Q_y) along a rotation axis ω.
    let dq = |w: DVec3| {
        let r = w.cross(q);
        DVec2::new(r.x - (w.x * ixy - w.y * ixx), r.y - (w.x * iyy - w.y * ixy))
    };
    let (dq_phi, dq_psi) = (dq(w_phi), dq(w_psi));
    let gradient = DVec2::new(-q.y * c, q.x) / v;
    let h_pp = -c * dq_phi.y / v;
    let h_pq = (-c * dq_psi.y + s * q.y) / v;
    let h_qp = dq_phi.x / v;
    let h_qq = dq_psi.x / v;
    let off = 0.5 * (h_pq + h_qp);
    Ok(Evaluation {
        x,
        energy: com.z - imm.cob().z,
        offset: DVec2::new(q.x, q.y) / v,
        gradient,
        hessian: [[h_pp, off], [off, h_qq]],
        state,
    })
}

/// Eigenvalues (ascending) and unit eigenvectors of a symmetric 2×2 matrix.
fn eigen2(h: [[f64; 2]; 2]) -> ([f64; 2], [DVec2; 2]) {
    let (a, b, d) = (h[0][0], h[0][1], h[1][1]);
    let mean = 0.5 * (a + d);
    let r = (0.5 * (a - d)).hypot(b);
    let (l0, l1) = (mean - r, mean + r);
    // Eigenvector of l1: angle t with tan 2t = 2b/(a − d).
    let t = 0.5 * (2.0 * b).atan2(a - d);
    let v1 = DVec2::new(t.cos(), t.sin());
    let v0 = DVec2::new(-v1.y, v1.x);
    ([l0, l1], [v0, v1])
}

/// The pose a body (outer surface `mesh` in its design pose, `mass` kg, centre of mass
/// `com` mm) takes floating freely in a fluid of density `fluid_density` (kg/m³): heave,
/// heel about x and trim about y, from the start pose in `options` (the design pose by
/// default). A body may have several equilibria (upright and capsized); the solver descends
/// the potential energy from the start pose and so finds a stable one near it.
pub fn free_equilibrium(
    mesh: &TriMesh,
    mass: f64,
    com: DVec3,
    fluid_density: f64,
    options: &EquilibriumOptions,
) -> Result<Equilibrium> {
    validate_mesh(mesh, "floating body")?;
    validate_mass(mass, com)?;
    validate_fluid(fluid_density)?;
    validate_angle(options.start_heel_deg, "start heel")?;
    validate_angle(options.start_trim_deg, "start trim")?;
    if !(options.offset_tolerance > 0.0 && options.max_step_deg > 0.0) {
        return Err(KeelError::InvalidArgument("offset tolerance and step limit must be positive".to_string()));
    }
    let mut posed = Posed::new(mesh, com, mass, fluid_density);
    let size = mesh.bbox().diagonal();
    // Curvatures below this (mm/rad²) count as zero when modifying the Newton matrix.
    let flat = 1e-9 * size;
    let max_step = options.max_step_deg.to_radians();
    let x0 = DVec2::new(options.start_heel_deg.to_radians(), options.start_trim_deg.to_radians());
    let mut cur = evaluate(&mut posed, com, x0, None)?;
    let mut iterations = 0;
    let converged_at = |e: &Evaluation| e.offset.abs().max_element() <= options.offset_tolerance;
    let mut converged = false;
    while iterations < options.max_iterations {
        let (lambda, vecs) = eigen2(cur.hessian);
        if converged_at(&cur) {
            if lambda[0] > flat {
                converged = true;
                break;
            }
            // A stationary point that is not a minimum: leave along negative curvature.
            let step = vecs[0] * max_step.min(2f64.to_radians());
            iterations += 1;
            let mut moved = false;
            for dir in [step, -step] {
                let mut t = 1.0;
                for _ in 0..20 {
                    let trial = evaluate(&mut posed, com, cur.x + dir * t, Some(cur.state.waterline_z))?;
                    if trial.energy < cur.energy {
                        cur = trial;
                        moved = true;
                        break;
                    }
                    t *= 0.5;
                }
                if moved {
                    break;
                }
            }
            if !moved {
                // Flat in every direction: neutral equilibrium.
                converged = true;
                break;
            }
            continue;
        }
        // Newton direction with the Hessian made positive definite (|λ|, floored).
        let mut step = DVec2::ZERO;
        for k in 0..2 {
            let l = lambda[k].abs().max(flat);
            step -= vecs[k] * (vecs[k].dot(cur.gradient) / l);
        }
        if step.length() > max_step {
            step *= max_step / step.length();
        }
        iterations += 1;
        let slope = cur.gradient.dot(step);
        let convex = lambda[0] > flat;
        let mut t = 1.0;
        let mut accepted = None;
        for _ in 0..40 {
            let trial = evaluate(&mut posed, com, cur.x + step * t, Some(cur.state.waterline_z))?;
            // Armijo decrease, or (in a convex basin near its minimum, where E's change
            // drowns in rounding) a halved residual.
            if trial.energy <= cur.energy + 1e-4 * t * slope
                || (convex && trial.offset.length() < 0.5 * cur.offset.length())
            {
                accepted = Some(trial);
                break;
            }
            t *= 0.5;
        }
        match accepted {
            Some(next) => cur = next,
            None => break,
        }
    }
    let (lambda, _) = eigen2(cur.hessian);
    let imm = &cur.state.immersed;
    let rho = fluid_density * KG_M3_TO_KG_MM3;
    // Angles in (−180°, 180°]; the rotation itself is unaffected.
    let wrap = |a: f64| {
        let w = a.to_degrees().rem_euclid(360.0);
        if w > 180.0 {
            w - 360.0
        } else {
            w
        }
    };
    Ok(Equilibrium {
        heel_deg: wrap(cur.x.x),
        trim_deg: wrap(cur.x.y),
        rotation: cur.state.rotation,
        waterline_z: cur.state.waterline_z,
        draft: cur.state.waterline_z - cur.state.z_min,
        cob: imm.cob(),
        residuals: EquilibriumResiduals {
            mass_kg: imm.volume() * rho - mass,
            offset_x_mm: cur.offset.x,
            offset_y_mm: cur.offset.y,
        },
        iterations,
        converged: converged || converged_at(&cur),
        stiffness: lambda,
        stable: lambda[0] > flat,
    })
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::hydro::{gz_curve, Body};
    use crate::mesh::shapes;

    /// Box barge L × B × D, solid at 500 kg/m³ in water: T = D/2, KG = D/2.
    fn barge(l: f64, b: f64, d: f64) -> Body {
        Body::homogeneous(shapes::cuboid(DVec3::ZERO, DVec3::new(l, b, d)), None, 500.0).unwrap()
    }

    fn start(heel: f64, trim: f64) -> EquilibriumOptions {
        EquilibriumOptions { start_heel_deg: heel, start_trim_deg: trim, ..Default::default() }
    }

    /// The analytic gradient and Hessian of z_G − z_B over (heel, trim) agree with central
    /// differences of the energy and of the gradient, away from equilibrium.
    #[test]
    fn energy_gradient_and_hessian_match_finite_differences() {
        let mesh = shapes::boat_hull(100.0, 35.0, 20.0, 64);
        let com = DVec3::new(3.0, -2.0, 9.0);
        let mass = 0.4 * mesh.signed_volume() * 1e-6;
        let mut posed = Posed::new(&mesh, com, mass, 1000.0);
        for x in [DVec2::new(0.3, 0.1), DVec2::new(-0.2, -0.15), DVec2::new(1.2, 0.05)] {
            let e = evaluate(&mut posed, com, x, None).unwrap();
            let d = 1e-5;
            let mut at = |dx: DVec2| evaluate(&mut posed, com, x + dx, None).unwrap();
            for k in 0..2 {
                let u = if k == 0 { DVec2::X } else { DVec2::Y } * d;
                let (p, m) = (at(u), at(-u));
                let g_fd = (p.energy - m.energy) / (2.0 * d);
                assert!((g_fd - e.gradient[k]).abs() < 1e-6, "x={x} k={k}: gradient {} vs FD {g_fd}", e.gradient[k]);
                for j in 0..2 {
                    let h_fd = (p.gradient[j] - m.gradient[j]) / (2.0 * d);
                    assert!(
                        (h_fd - e.hessian[k][j]).abs() < 1e-5 * (1.0 + h_fd.abs()),
                        "x={x} H[{k}][{j}] = {} vs FD {h_fd}",
                        e.hessian[k][j]
                    );
                }
            }
        }
    }

    /// A box barge started heeled 5° and trimmed 2° comes back upright; its stiffnesses are
    /// the two metacentric heights T/2 + B²/12T − KG and T/2 + L²/12T − KG.
    #[test]
    fn box_barge_returns_upright() {
        let (l, b, d) = (120.0, 40.0, 30.0);
        let body = barge(l, b, d);
        let eq = body.free_equilibrium(1000.0, &start(5.0, 2.0)).unwrap();
        assert!(eq.converged && eq.stable, "{eq:?}");
        assert!(eq.heel_deg.abs() < 1e-7 && eq.trim_deg.abs() < 1e-7, "heel {} trim {}", eq.heel_deg, eq.trim_deg);
        assert!((eq.draft - 15.0).abs() < 1e-9);
        assert!(eq.residuals.mass_kg.abs() < 1e-12);
        let (gm_x, gm_y) = (7.5 + b * b / 180.0 - 15.0, 7.5 + l * l / 180.0 - 15.0);
        assert!((eq.stiffness[0] - gm_x).abs() < 1e-6 && (eq.stiffness[1] - gm_y).abs() < 1e-6, "{:?}", eq.stiffness);
        eprintln!(
            "box barge from (5°, 2°): {} iterations, heel {:.2e}°, trim {:.2e}°, offsets {:.1e} {:.1e} mm",
            eq.iterations, eq.heel_deg, eq.trim_deg, eq.residuals.offset_x_mm, eq.residuals.offset_y_mm
        );
    }

    /// Centre of mass moved sideways by e (and, separately, lengthwise): the barge settles
    /// where GZ(θ) = e cos θ, i.e. tan θ (GM + ½ BM tan²θ) = e by the wall-sided formula.
    #[test]
    fn offset_centre_of_mass_heels_as_wall_sided_formula_predicts() {
        let (l, b, d) = (120.0, 40.0, 30.0);
        let solid = barge(l, b, d);
        let t: f64 = 15.0;
        for (offset, beam, heel_axis) in [(DVec3::new(0.0, 0.5, 0.0), b, true), (DVec3::new(-2.0, 0.0, 0.0), l, false)]
        {
            let com = solid.com + offset;
            let body = Body::new(solid.mesh.clone(), solid.mass, com).unwrap();
            let bm = beam * beam / (12.0 * t);
            let gm = t / 2.0 + bm - com.z;
            let e = if heel_axis { offset.y } else { -offset.x };
            // Root of tan θ (GM + ½ BM tan²θ) = e, a monotone cubic in tan θ.
            let (mut lo, mut hi) = (-1.0, 1.0);
            for _ in 0..200 {
                let m = 0.5 * (lo + hi);
                if m * (gm + 0.5 * bm * m * m) < e {
                    lo = m
                } else {
                    hi = m
                }
            }
            let want = -(0.5 * (lo + hi)).atan().to_degrees();
            let eq = body.free_equilibrium(1000.0, &EquilibriumOptions::default()).unwrap();
            assert!(eq.converged && eq.stable, "{eq:?}");
            // Heel: GZ_sym(θ) = −e_y cos θ (the heavy +y side goes down, θ < 0). Trim about y:
            // GZ_sym(ψ) = e_x cos ψ (positive trim lowers the +x end), hence the sign of e.
            let (got, other) = if heel_axis { (eq.heel_deg, eq.trim_deg) } else { (eq.trim_deg, eq.heel_deg) };
            assert!((got - want).abs() < 1e-6, "heel {got}° vs wall-sided {want}°");
            assert!(other.abs() < 1e-7);
            // The same angle is where the GZ curve about that axis (rotation about G) vanishes.
            if heel_axis {
                let gz = gz_curve(&body.mesh, body.mass, com, 1000.0, 0.0, &[want]).unwrap();
                assert!(gz[0].gz_mm.abs() < 1e-8, "GZ at equilibrium {}", gz[0].gz_mm);
            }
            eprintln!(
                "offset {offset}: equilibrium angle {got:.9}° (wall-sided {want:.9}°), {} iterations",
                eq.iterations
            );
        }
    }

    /// A square log 100 × 20 × 20 at half density is unstable upright (GM = −1.67 mm) and
    /// floats corner down, heeled 45°: found from the upright start (where the offsets vanish
    /// and only the curvature says to leave) and from a small heel.
    #[test]
    fn top_heavy_log_finds_the_heeled_equilibrium() {
        let body = barge(100.0, 20.0, 20.0);
        for heel in [0.0, 3.0, -3.0] {
            let eq = body.free_equilibrium(1000.0, &start(heel, 0.0)).unwrap();
            assert!(eq.converged && eq.stable, "start {heel}: {eq:?}");
            assert!((eq.heel_deg.abs() - 45.0).abs() < 1e-6, "start {heel}: heel {}", eq.heel_deg);
            if heel != 0.0 {
                assert_eq!(eq.heel_deg.signum(), heel.signum(), "rolls to the side it started on");
            }
            assert!(eq.trim_deg.abs() < 1e-7);
            eprintln!("square log from {heel}°: heel {:.9}° after {} iterations", eq.heel_deg, eq.iterations);
        }
    }

    /// A sphere with its centre of mass below its centre returns upright from any heel.
    #[test]
    fn bottom_heavy_sphere_returns_upright() {
        let mesh = shapes::icosphere(30.0, 4);
        let mass = 0.3 * mesh.signed_volume() * 1e-6;
        let eq = free_equilibrium(&mesh, mass, DVec3::new(0.0, 0.0, -8.0), 1000.0, &start(35.0, -20.0)).unwrap();
        assert!(eq.converged && eq.stable, "{eq:?}");
        // The up vector of the body returns to +z (the polyhedron's faceting allows a tiny tilt).
        let up = eq.rotation * DVec3::Z;
        assert!(up.z > 1.0 - 1e-6, "{up}");
    }

    /// Bad input gives typed errors.
    #[test]
    fn invalid_input_is_rejected() {
        let body = barge(10.0, 10.0, 10.0);
        let bad = EquilibriumOptions { start_heel_deg: f64::NAN, ..Default::default() };
        assert!(body.free_equilibrium(1000.0, &bad).is_err());
        assert!(body.free_equilibrium(-1.0, &EquilibriumOptions::default()).is_err());
        assert!(free_equilibrium(&body.mesh, 1.0, body.com, 1000.0, &EquilibriumOptions::default()).is_err(), "sinks");
    }
}
