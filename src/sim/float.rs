//! Float scenario (DESIGN.md §6): no floor; at every step a buoyancy force field from the
//! immersed part of the outer surface in its current pose (§2: `ρ_f g V` upward at the
//! centre of buoyancy) plus damping proportional to the velocities, which vanishes at
//! rest and so leaves the rest pose where the hydrostatics put it. Released from the
//! design pose with a heel, the body passes when it settles level at the design draft.
//! Quasi-static heel tests (rotation held, heave free) give GZ points to compare with the
//! hydrostatic GZ curve of §3; their buoyancy comes from a second, independent integration
//! of the immersed volume ([`super::clipped`]), so that the comparison is not the same
//! routine on both sides.

use super::body::{SimBody, MM};
use super::theory::{Margin, TheoryCheck};
use super::trace::{stride, Trace};
use super::world::{BodyPose, InitialState, SimParams, World};
use crate::error::{KeelError, Result};
use crate::hydro;
use crate::mesh::TriMesh;
use crate::units::KG_TO_G;
use glam::{DMat3, DQuat, DVec3};
use serde::{Deserialize, Serialize};

/// Options of the float scenario (angles in degrees).
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
pub struct FloatOptions {
    /// Initial heel about x through the centre of mass (°) (default: `10`).
    pub initial_heel_deg: f64,
    /// Duration (s) (default: `8`).
    pub seconds: f64,
    /// Time step of this contact-free scenario (s) (default: `1/500`): the only stiffness
    /// is hydrostatic (heave and roll at a few tens of rad/s for prints, `ω·dt < 0.1`), and
    /// the rest pose does not depend on the step; see the `sim` module docs.
    pub timestep_s: f64,
    /// Damping ratio of the heave and of the slowest roll mode of the carved body in its
    /// design pose; sets the damping coefficients of the fluid (default: `0.3`).
    pub damping_ratio: f64,
    /// Level when the tilt settles within this (°) (default: `2`).
    pub level_limit_deg: f64,
    /// Draft must settle within this fraction of the design draft (default: `0.03`).
    pub draft_tolerance: f64,
    /// Final window over which the limits must hold (s) (default: `1`); a release that still
    /// turns over it is not at rest, which its rest rows say.
    pub settle_window_s: f64,
    /// Heel angles of the quasi-static GZ test (°) (default: 0 to 60 by 10).
    pub gz_angles_deg: Vec<f64>,
    /// GZ points of the quasi-static test (buoyancy from clipped tetrahedra) must match the
    /// hydrostatic curve (clipped triangles, apex on the waterplane) within this fraction of its
    /// largest |GZ| over the tested angles (default: `1e-6`: two exact integrations, and a
    /// heave at rest to 1e-9 of the weight).
    pub gz_tolerance: f64,
    /// Trace sampling rate (Hz) (default: `100`).
    pub sample_hz: f64,
}

impl Default for FloatOptions {
    fn default() -> Self {
        FloatOptions {
            initial_heel_deg: 10.0,
            seconds: 8.0,
            timestep_s: 1.0 / 500.0,
            damping_ratio: 0.3,
            level_limit_deg: 2.0,
            draft_tolerance: 0.03,
            settle_window_s: 1.0,
            gz_angles_deg: (0..=6).map(|k| 10.0 * k as f64).collect(),
            gz_tolerance: 1e-6,
            sample_hz: 100.0,
        }
    }
}

/// The fluid: density, waterline and the damping that models its drag.
#[derive(Clone, Copy, Debug, PartialEq, Serialize, Deserialize)]
pub struct Fluid {
    /// Density (kg/m³).
    pub density: f64,
    /// Waterline z (m).
    pub waterline_z: f64,
    /// Linear damping: force `−linear_damping · v_com` (N·s/m).
    pub linear_damping: f64,
    /// Angular damping: torque `−angular_damping · ω` about the centre of mass (N·m·s).
    pub angular_damping: f64,
}

/// Buoyancy of one pose.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Buoyancy {
    /// Displaced volume (m³).
    pub volume: f64,
    /// Centre of buoyancy (m, world); undefined (NaN) when nothing is immersed.
    pub cob: DVec3,
    /// Upward force `ρ_f g V` (N).
    pub force: f64,
    /// Waterplane area (m²).
    pub waterplane_area: f64,
    /// Lowest and highest z of the posed surface (m).
    pub z_min: f64,
    pub z_max: f64,
}

/// The buoyancy field of a body: holds a scratch copy of the surface to pose it without
/// allocating at every step.
pub struct BuoyancyField<'a> {
    surface: &'a TriMesh,
    scratch: Vec<DVec3>,
    pub fluid: Fluid,
    pub gravity: f64,
}

impl<'a> BuoyancyField<'a> {
    pub fn new(body: &'a SimBody, fluid: Fluid, gravity: f64) -> BuoyancyField<'a> {
        BuoyancyField {
            surface: &body.surface,
            scratch: Vec::with_capacity(body.surface.positions.len()),
            fluid,
            gravity,
        }
    }

    /// Buoyancy of the surface in `pose`, from the exact immersed moments
    /// (`keel::hydro::immersed`, unit-free: the surface is in metres here).
    pub fn at(&mut self, pose: BodyPose) -> Buoyancy {
        self.scratch.clear();
        let r = DMat3::from_quat(pose.rotation);
        let (mut z_min, mut z_max) = (f64::INFINITY, f64::NEG_INFINITY);
        for &p in &self.surface.positions {
            let q = r * p + pose.translation;
            z_min = z_min.min(q.z);
            z_max = z_max.max(q.z);
            self.scratch.push(q);
        }
        let imm = hydro::immersed_parts(&self.scratch, &self.surface.triangles, self.fluid.waterline_z);
        let volume = imm.volume().max(0.0);
        Buoyancy {
            volume,
            cob: imm.cob(),
            force: self.fluid.density * self.gravity * volume,
            waterplane_area: imm.waterplane.area,
            z_min,
            z_max,
        }
    }

    /// Replaces the body's user forces by the buoyancy and damping of its current state;
    /// returns the buoyancy.
    pub fn apply(&mut self, world: &mut World) -> Buoyancy {
        let pose = world.pose();
        let b = self.at(pose);
        let fluid = self.fluid;
        let body = world.body_mut();
        body.reset_forces(false);
        body.reset_torques(false);
        if b.volume > 0.0 {
            body.add_force_at_point(DVec3::Z * b.force, b.cob, false);
        }
        let (v, w) = (body.linvel(), body.angvel());
        body.add_force(-fluid.linear_damping * v, false);
        body.add_torque(-fluid.angular_damping * w, false);
        b
    }
}

/// Heel (about x, positive raises +y) and trim (about y, positive lowers +x) of a rotation,
/// in the convention of `keel::hydro` (`R = R_y(trim)·R_x(heel)`), radians, after taking
/// out the yaw: `R = R_z(yaw)·R_y(trim)·R_x(heel)`. A floating body is free to yaw, so heel
/// and trim are measured about its own horizontal axes.
pub fn heel_trim(r: DQuat) -> (f64, f64) {
    let x = r * DVec3::X;
    let yaw = x.y.atan2(x.x);
    let a = DQuat::from_rotation_z(-yaw) * (r * DVec3::Z);
    ((-a.y).atan2((a.x * a.x + a.z * a.z).sqrt()), a.x.atan2(a.z))
}

/// Damping coefficients giving `zeta` of critical damping to the heave and to the slowest
/// roll mode of `body` floating upright at `waterline_z` (m): `b = 2ζ sqrt(k m)` with heave
/// stiffness `k = ρ g A_wp`, and `b = 2ζ sqrt(k_θ I)` with roll stiffness `k_θ = m g GM_min`
/// and `I` the largest horizontal moment of inertia. A body with `GM_min ≤ 0` gets the
/// roll damping of its heave frequency.
pub fn damping_for(body: &SimBody, density: f64, waterline_z: f64, gravity: f64, zeta: f64) -> Result<(f64, f64)> {
    let mesh_mm = body.surface_mm();
    let h = hydro::hydrostatics_at(&mesh_mm, waterline_z / MM, body.mass.com / MM, density)?;
    let m = body.mass.mass;
    let k_heave = density * gravity * h.waterplane.area * MM * MM;
    let linear = 2.0 * zeta * (k_heave * m).sqrt();
    let i = body.mass.inertia.x_axis.x.max(body.mass.inertia.y_axis.y);
    let omega_heave = (k_heave / m).sqrt();
    let k_roll = m * gravity * h.gm_min * MM;
    let angular = if k_roll > 0.0 { 2.0 * zeta * (k_roll * i).sqrt() } else { 2.0 * zeta * omega_heave * i };
    Ok((linear, angular))
}

/// A quasi-static GZ point: simulated against hydrostatic.
#[derive(Clone, Copy, Debug, PartialEq, Serialize, Deserialize)]
pub struct GzCheckPoint {
    #[serde(deserialize_with = "crate::report::nan::f64")]
    pub heel_deg: f64,
    /// Restoring moment about the heel axis / (m g) at heave rest in the simulation (mm).
    #[serde(deserialize_with = "crate::report::nan::f64")]
    pub gz_sim_mm: f64,
    /// `keel::hydro::gz_curve` (mm).
    #[serde(deserialize_with = "crate::report::nan::f64")]
    pub gz_hydro_mm: f64,
}

/// The quasi-static GZ test of one body.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
pub struct GzCheck {
    pub points: Vec<GzCheckPoint>,
    /// Largest |GZ_sim − GZ_hydro| / max |GZ_hydro| over the points.
    #[serde(deserialize_with = "crate::report::nan::f64")]
    pub max_relative_error: f64,
    #[serde(deserialize_with = "crate::report::nan::f64")]
    pub tolerance: f64,
    pub passed: bool,
}

/// Metrics of one float run.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
pub struct FloatMetrics {
    pub passed: bool,
    pub verdict: String,
    /// Heel, trim and tilt (angle of the body z axis from vertical) at the end (°).
    #[serde(deserialize_with = "crate::report::nan::f64")]
    pub final_heel_deg: f64,
    #[serde(deserialize_with = "crate::report::nan::f64")]
    pub final_trim_deg: f64,
    #[serde(deserialize_with = "crate::report::nan::f64")]
    pub final_tilt_deg: f64,
    /// Largest tilt over the final window (°).
    #[serde(deserialize_with = "crate::report::nan::f64")]
    pub settled_tilt_deg: f64,
    /// Draft at the end: waterline above the lowest point (mm); `None` when sunk.
    pub final_draft_mm: Option<f64>,
    /// Design draft (mm).
    #[serde(deserialize_with = "crate::report::nan::f64")]
    pub design_draft_mm: f64,
    /// `(final − design) / design`.
    pub draft_error: Option<f64>,
    /// Largest |draft − final draft| / design draft over the final window.
    pub draft_spread: Option<f64>,
    /// Time after which the tilt stays within the limit and the draft within tolerance (s).
    pub settle_time_s: Option<f64>,
    /// Whether the body sank: it went fully under the waterline being at least as heavy as
    /// the fluid it displaces there, or it was still fully under at the end of the run.
    pub sank: bool,
    /// Time the body spent fully under the waterline (s): a body lighter than its full
    /// displacement that goes under rises again, and sinks only if it is still under at the end.
    #[serde(default)]
    pub submerged_s: f64,
    /// When the body last came up after being fully under the waterline (s): the first step
    /// after its last spell under; 0 when it never came up again (never under, or sank).
    #[serde(default)]
    pub surfaced_s: f64,
    /// The hydrostatic free-floating equilibrium from the same initial heel
    /// (`keel::hydro::free_equilibrium`): heel, trim (°), draft (mm).
    pub hydrostatic_heel_deg: Option<f64>,
    pub hydrostatic_trim_deg: Option<f64>,
    pub hydrostatic_draft_mm: Option<f64>,
    /// The quasi-static GZ test (absent when the body sinks).
    pub gz: Option<GzCheck>,
    /// Theory against simulation: the rest pose after each release (heel, trim, draft)
    /// against the hydrostatic free equilibrium, and the natural periods about the weakest-GM
    /// axis and the axis across it against `2π sqrt(I / (W · GM))`.
    #[serde(default)]
    pub theory: Vec<TheoryCheck>,
    /// The free oscillations that measured the natural periods, for another engine to repeat.
    #[serde(default)]
    pub period_runs: Vec<PeriodRun>,
    /// Second release, heeled about the weakest-GM axis: where it came to rest.
    #[serde(default)]
    pub weakest_axis_release: Option<WeakestRelease>,
    /// `GM_min` of the design pose against the required metacentric height (mm).
    #[serde(default)]
    pub margin: Option<Margin>,
    #[serde(deserialize_with = "crate::report::nan::f64")]
    pub wall_time_s: f64,
}

/// Result of the float scenario on one body.
#[derive(Clone, Debug)]
pub struct FloatRun {
    pub metrics: FloatMetrics,
    /// The state the body was released in.
    pub initial: InitialState,
    /// Columns `heel_deg`, `trim_deg`, `draft_mm`.
    pub trace: Trace,
}

/// A float release: `body` at rest, heeled by `heel` (rad) about the horizontal axis `axis`
/// through its centre of mass, in a world stepping at `opts.timestep_s` with no floor, and the
/// buoyancy field of `fluid` on it, applied once. The runs of the float scenario start so.
fn release<'a>(
    body: &'a SimBody,
    fluid: Fluid,
    axis: DVec3,
    heel: f64,
    opts: &FloatOptions,
    params: &SimParams,
) -> Result<(World, BuoyancyField<'a>, Buoyancy, InitialState)> {
    let params = SimParams { dt: opts.timestep_s, ..params.clone() };
    let pose = BodyPose::IDENTITY.rotated_about(DQuat::from_axis_angle(axis, heel), body.mass.com);
    let initial = InitialState::at_rest(pose);
    let mut world = World::new(body, initial, false, &params)?;
    let mut field = BuoyancyField::new(body, fluid, params.gravity);
    let b = field.apply(&mut world);
    Ok((world, field, b, initial))
}

/// Runs the float scenario on `body` (file pose = design pose) in `fluid`, the design
/// draft being `design_draft` (m).
/// The time step is `opts.timestep_s` (the other world parameters come from `params`).
pub fn run_float(
    body: &SimBody,
    fluid: Fluid,
    design_draft: f64,
    opts: &FloatOptions,
    params: &SimParams,
) -> Result<FloatRun> {
    let params = &SimParams { dt: opts.timestep_s, ..params.clone() };
    if !(design_draft.is_finite() && design_draft > 0.0) {
        return Err(KeelError::InvalidArgument(format!("design draft must be positive, got {} mm", design_draft / MM)));
    }
    let start = std::time::Instant::now();
    let (mut world, mut field, mut b, initial) =
        release(body, fluid, DVec3::X, opts.initial_heel_deg.to_radians(), opts, params)?;
    let steps = (opts.seconds / params.dt).round() as usize;
    let every = stride(params.dt, opts.sample_hz);
    let mut trace = Trace::default();
    let window_start = opts.seconds - opts.settle_window_s;
    let (mut settled_tilt, mut sank) = (0.0f64, false);
    let (mut dmin, mut dmax) = (f64::INFINITY, f64::NEG_INFINITY);
    let mut last_unsettled = 0.0;
    let level = opts.level_limit_deg.to_radians();
    let full = full_displacement(body, fluid);
    let heavy = body.mass.mass >= full;
    let (mut submerged_s, mut surfaced_s, mut was_under) = (0.0, 0.0, false);
    let sample = |w: &World, b: &Buoyancy, trace: &mut Trace| {
        let (heel, trim) = heel_trim(w.pose().rotation);
        trace.push(
            w.time,
            &[
                ("heel_deg", heel.to_degrees()),
                ("trim_deg", trim.to_degrees()),
                ("draft_mm", (fluid.waterline_z - b.z_min) / MM),
            ],
        );
    };
    sample(&world, &b, &mut trace);
    for i in 1..=steps {
        world.step();
        b = field.apply(&mut world);
        let under = b.z_max < fluid.waterline_z;
        if was_under && !under {
            surfaced_s = world.time;
        }
        was_under = under;
        if under {
            submerged_s += params.dt;
            if heavy {
                sank = true;
                sample(&world, &b, &mut trace);
                break;
            }
        }
        let tilt = world.tilt();
        let draft = fluid.waterline_z - b.z_min;
        if tilt > level || ((draft - design_draft) / design_draft).abs() > opts.draft_tolerance {
            last_unsettled = world.time;
        }
        if world.time >= window_start {
            settled_tilt = settled_tilt.max(tilt);
            dmin = dmin.min(draft);
            dmax = dmax.max(draft);
        }
        if i % every == 0 {
            sample(&world, &b, &mut trace);
        }
    }
    sank |= b.z_max < fluid.waterline_z;
    if sank {
        surfaced_s = 0.0;
    }
    let (heel, trim) = heel_trim(world.pose().rotation);
    let tilt = world.tilt();
    let draft = (!sank).then_some(fluid.waterline_z - b.z_min);
    let draft_error = draft.map(|d| (d - design_draft) / design_draft);
    let spread = (!sank).then_some((dmax - dmin).max(0.0) / design_draft);
    let level_ok = !sank && settled_tilt <= level;
    let draft_ok = !sank
        && draft_error.is_some_and(|e| e.abs() <= opts.draft_tolerance)
        && (dmin - design_draft).abs() <= opts.draft_tolerance * design_draft
        && (dmax - design_draft).abs() <= opts.draft_tolerance * design_draft;
    let passed = level_ok && draft_ok;
    let limit = opts.level_limit_deg;
    let tol = 100.0 * opts.draft_tolerance;
    let verdict = if sank && heavy {
        format!("sinks: {:.1} g but displaces at most {:.1} g of fluid", body.mass.mass * KG_TO_G, full * KG_TO_G)
    } else if sank {
        format!(
            "sinks: went fully under and was still under after {:.0} s ({:.4} g, {:.4} g of fluid displaced when fully under)",
            opts.seconds,
            body.mass.mass * KG_TO_G,
            full * KG_TO_G
        )
    } else {
        let e = 100.0 * draft_error.unwrap_or(f64::NAN);
        let d = draft.unwrap_or(f64::NAN) / MM;
        let under = if submerged_s > 0.0 {
            format!("; went fully under for {submerged_s:.2} s and was up again from {surfaced_s:.2} s")
        } else {
            String::new()
        };
        let v = match (level_ok, draft_ok) {
            (true, true) => format!(
                "floats level: heel settles at {:.1}°, trim {:.1}° (limit {limit:.0}°), draft {d:.1} mm ({e:+.1} % of design, limit {tol:.0} %)",
                heel.to_degrees(), trim.to_degrees()
            ),
            (false, _) => format!(
                "lists: settles at heel {:.1}°, trim {:.1}° (limit {limit:.0}°), draft {d:.1} mm ({e:+.1} % of design)",
                heel.to_degrees(), trim.to_degrees()
            ),
            (true, false) => format!(
                "floats level but at the wrong depth: draft {d:.1} mm is {e:+.1} % off the design {:.1} mm (limit {tol:.0} %)",
                design_draft / MM
            ),
        };
        v + &under
    };
    let mesh_mm = body.surface_mm();
    let com_mm = body.mass.com / MM;
    let eq = hydro::free_equilibrium(
        &mesh_mm,
        body.mass.mass,
        com_mm,
        fluid.density,
        &hydro::EquilibriumOptions { start_heel_deg: opts.initial_heel_deg, ..Default::default() },
    )
    .ok();
    let gz = if sank { None } else { Some(gz_check(body, fluid, opts, params)?) };
    let metrics = FloatMetrics {
        passed,
        verdict,
        final_heel_deg: heel.to_degrees(),
        final_trim_deg: trim.to_degrees(),
        final_tilt_deg: tilt.to_degrees(),
        settled_tilt_deg: settled_tilt.to_degrees(),
        final_draft_mm: draft.map(|d| d / MM),
        design_draft_mm: design_draft / MM,
        draft_error,
        draft_spread: spread,
        settle_time_s: passed.then_some(last_unsettled),
        sank,
        submerged_s,
        surfaced_s,
        hydrostatic_heel_deg: eq.map(|e| e.heel_deg),
        hydrostatic_trim_deg: eq.map(|e| e.trim_deg),
        hydrostatic_draft_mm: eq.map(|e| e.draft),
        gz,
        theory: Vec::new(),
        weakest_axis_release: None,
        period_runs: Vec::new(),
        margin: None,
        wall_time_s: start.elapsed().as_secs_f64(),
    };
    Ok(FloatRun { metrics, initial, trace })
}

/// Quasi-static heel test: at each heel θ about x through the centre of mass, the body is
/// held with its rotation locked and its heave free, the heave critically damped for the
/// waterplane of the moment (`b = 2 sqrt(ρ g A_wp m)`), until it rests (weight and buoyancy
/// balance to 1e-9 and the heave speed is below 1 µm/s); then `GZ = −M_x / (m g)`, `M` the
/// buoyancy moment about the centre of mass. The buoyancy (volume and centre) is that of the
/// clipped tetrahedra of [`super::clipped`], not keel::hydro's. Compared with `keel::hydro::gz_curve` about
/// the same axis (trim fixed, heave solved).
pub fn gz_check(body: &SimBody, fluid: Fluid, opts: &FloatOptions, params: &SimParams) -> Result<GzCheck> {
    let params = &SimParams { dt: opts.timestep_s, ..params.clone() };
    let mesh_mm = body.surface_mm();
    let com_mm = body.mass.com / MM;
    let hydro_points = hydro::gz_curve(&mesh_mm, body.mass.mass, com_mm, fluid.density, 0.0, &opts.gz_angles_deg)?;
    let m = body.mass.mass;
    let weight = m * params.gravity;
    // At most this long per angle: many heave time constants of the smallest print.
    let max_steps = (30.0 / params.dt).round() as usize;
    let mut points = Vec::with_capacity(hydro_points.len());
    for hp in &hydro_points {
        let r = DQuat::from_axis_angle(DVec3::X, hp.heel_deg.to_radians());
        let pose = BodyPose::IDENTITY.rotated_about(r, body.mass.com);
        let mut world = World::new(body, InitialState::at_rest(pose), false, params)?;
        world.body_mut().lock_rotations(true, true);
        // keel::hydro's immersion only sets the heave damping (critical for the waterplane
        // of the moment); the buoyancy itself comes from the clipped tetrahedra.
        let mut field = BuoyancyField::new(body, Fluid { angular_damping: 0.0, ..fluid }, params.gravity);
        let mut posed = Vec::with_capacity(body.surface.positions.len());
        let mut independent = |pose: BodyPose| {
            posed.clear();
            posed.extend(body.surface.positions.iter().map(|&p| pose.apply(p)));
            super::clipped::immersed_by_tetrahedra(&posed, &body.surface.triangles, fluid.waterline_z)
        };
        let mut rested = false;
        let mut last = independent(world.pose());
        for _ in 0..max_steps {
            last = independent(world.pose());
            let force = fluid.density * params.gravity * last.volume.max(0.0);
            let area = field.at(world.pose()).waterplane_area;
            let damping = if area > 0.0 { 2.0 * (fluid.density * params.gravity * area * m).sqrt() } else { 0.0 };
            if ((force - weight) / weight).abs() < 1e-9 && world.body().linvel().length() < 1e-6 {
                rested = true;
                break;
            }
            let b = world.body_mut();
            b.reset_forces(false);
            b.reset_torques(false);
            if last.volume > 0.0 {
                b.add_force_at_point(DVec3::Z * force, last.centroid(), false);
            }
            let v = b.linvel();
            b.add_force(-damping * v, false);
            world.step();
        }
        if !rested {
            return Err(KeelError::Solver(format!(
                "quasi-static heel test at {}°: the heave did not come to rest in {} s",
                hp.heel_deg,
                max_steps as f64 * params.dt
            )));
        }
        let force = fluid.density * params.gravity * last.volume;
        let lever = last.centroid() - world.com();
        let moment = lever.cross(DVec3::Z * force);
        points.push(GzCheckPoint { heel_deg: hp.heel_deg, gz_sim_mm: -moment.x / weight / MM, gz_hydro_mm: hp.gz_mm });
    }
    let scale = points.iter().fold(0.0f64, |a, p| a.max(p.gz_hydro_mm.abs()));
    let err = points.iter().fold(0.0f64, |a, p| a.max((p.gz_sim_mm - p.gz_hydro_mm).abs()));
    let rel = if scale > 0.0 { err / scale } else { err };
    Ok(GzCheck { points, max_relative_error: rel, tolerance: opts.gz_tolerance, passed: rel <= opts.gz_tolerance })
}

/// Design draft (m) of the carved body: the waterline above the lowest point of the
/// surface in its file pose.
pub fn design_draft(body: &SimBody, waterline_z: f64) -> f64 {
    let z_min = body.surface.positions.iter().map(|p| p.z).fold(f64::INFINITY, f64::min);
    waterline_z - z_min
}

/// Waterline (m) at which `body` floats upright in its file pose (heave equilibrium), for
/// results that carry no design waterline.
pub fn equilibrium_waterline(body: &SimBody, density: f64) -> Result<f64> {
    let mesh_mm = body.surface_mm();
    Ok(hydro::equilibrium_draft(&mesh_mm, body.mass.mass, density)? * MM)
}

#[cfg(test)]
mod tests;

mod period;
pub use period::{natural_period, PeriodRun, PERIOD_HEEL_DEG, PERIOD_TOLERANCE};

/// A release of the float scenario heeled about the weakest-GM axis (the one about x is the
/// main run).
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
pub struct WeakestRelease {
    /// Direction of the axis (° from +x toward +y).
    pub axis_deg: f64,
    pub initial_heel_deg: f64,
    pub final_heel_deg: f64,
    pub final_trim_deg: f64,
    /// None when the body sank.
    pub final_draft_mm: Option<f64>,
}

/// Where a body released at rest, heeled by `heel` (rad) about the horizontal axis at
/// `axis_deg` from +x through its centre of mass, comes to rest after `opts.seconds`, and
/// how far it still turned over the last settle window ([`ReleaseRest`]).
pub fn release_rest(
    body: &SimBody,
    fluid: Fluid,
    axis_deg: f64,
    heel: f64,
    opts: &FloatOptions,
    params: &SimParams,
) -> Result<ReleaseRest> {
    let dt = opts.timestep_s;
    let a = axis_deg.to_radians();
    let (mut world, mut field, mut b, _) = release(body, fluid, DVec3::new(a.cos(), a.sin(), 0.0), heel, opts, params)?;
    let steps = (opts.seconds / dt).round() as usize;
    let window_from = steps.saturating_sub((opts.settle_window_s / dt).round() as usize);
    let heavy = body.mass.mass >= full_displacement(body, fluid);
    let mut earlier = heel_trim(world.pose().rotation);
    for step in 0..steps {
        if step == window_from {
            earlier = heel_trim(world.pose().rotation);
        }
        world.step();
        b = field.apply(&mut world);
        if heavy && b.z_max < fluid.waterline_z {
            let (h, t) = heel_trim(world.pose().rotation);
            return Ok(ReleaseRest { heel: h, trim: t, draft: None, drift_deg: f64::NAN });
        }
    }
    let (h, t) = heel_trim(world.pose().rotation);
    let drift_deg = turn_deg((h.to_degrees(), t.to_degrees()), (earlier.0.to_degrees(), earlier.1.to_degrees()));
    let draft = (b.z_max >= fluid.waterline_z).then_some(fluid.waterline_z - b.z_min);
    Ok(ReleaseRest { heel: h, trim: t, draft, drift_deg })
}

/// Where a release ended ([`release_rest`]): heel and trim (rad), the draft (m; `None` when
/// it ended under the waterline), and the angle its vertical turned over the last
/// [`FloatOptions::settle_window_s`] of the run (°; NaN when it sank first).
#[derive(Clone, Copy, Debug)]
pub struct ReleaseRest {
    pub heel: f64,
    pub trim: f64,
    pub draft: Option<f64>,
    pub drift_deg: f64,
}

/// Heel and trim (°) of the pose `R_y(trim)·R_x(heel)` as [`heel_trim`] reads a simulated body
/// (yaw taken out by the body's x axis), which compares an equilibrium with a simulated rest
/// pose whatever its yaw. Within 90° of heel and trim that is the pair itself; past it the same
/// pose reads otherwise (heel within ±90°; e.g. 102.6° heel and 20.7° trim read 77.4° and
/// −159.3°).
pub fn canonical_heel_trim(heel_deg: f64, trim_deg: f64) -> (f64, f64) {
    if heel_deg.abs() < 90.0 && trim_deg.abs() < 90.0 {
        return (heel_deg, trim_deg);
    }
    let r = DQuat::from_rotation_y(trim_deg.to_radians()) * DQuat::from_rotation_x(heel_deg.to_radians());
    let (h, t) = heel_trim(r);
    (h.to_degrees(), t.to_degrees())
}

/// The angle (°) between the body's vertical in two poses given as (heel, trim) (°), yaw
/// aside: the axis is continuous where the angles are not (trim wrapping at ±180° when
/// capsized, undefined on the side at a heel of ±90°), so a body at rest there does not turn.
fn turn_deg(a: (f64, f64), b: (f64, f64)) -> f64 {
    // The body's z axis in the yaw-free frame, R_y(trim) R_x(heel) ẑ.
    let up = |(h, t): (f64, f64)| {
        let (h, t) = (h.to_radians(), t.to_radians());
        DVec3::new(h.cos() * t.sin(), -h.sin(), h.cos() * t.cos())
    };
    let (u, v) = (up(a), up(b));
    u.cross(v).length().atan2(u.dot(v)).to_degrees()
}

/// Why a release's end may be no rest pose: between the start and the end of the last
/// `window_s` its vertical turned by more than the rest rows' tolerance (a roll mode so slow,
/// or so overdamped, that the run ended while the body was still creeping). The rows still
/// compare the end pose with the equilibrium, and disagree if it is off: a run that did not
/// settle does not validate; the reason says why.
fn not_at_rest(drift_deg: f64, window_s: f64) -> Option<String> {
    (drift_deg > REST_ANGLE_TOLERANCE_DEG).then(|| {
        format!(
            "the release was not at rest: its vertical turned {drift_deg:.3}° over the last {window_s} s of the \
             run (a slow or overdamped roll mode), more than the {REST_ANGLE_TOLERANCE_DEG}° the rows allow"
        )
    })
}

/// Largest departure of the righting lever at the period check's amplitude from the linear
/// `GM sin θ` the formula assumes (relative): more than this and the row is outside its theory.
/// A stiffness that departs so by the amplitude shifts the period by ⅜ to ½ of it (the period
/// goes as the stiffness to the power −½, averaged over the swing): 1.1 to 1.5 %, half the
/// tolerance. (A wall-sided body departs by ½ (BM/GM) tan²θ, 1.5e-4 BM/GM at 1°: beyond this
/// only where BM is some 200 times GM.)
pub const PERIOD_LINEARITY: f64 = 0.03;

/// The relative departure of the righting lever at ±[`PERIOD_HEEL_DEG`] about the horizontal
/// axis at `deg` (trim fixed, heave solved: `keel::hydro::gz_curve`) from `GM sin θ` (`gm` mm)
/// of the body `posed` at rest, the larger of the two sides; None when it cannot be computed.
fn lever_bend(posed: &TriMesh, mass: f64, com: DVec3, density: f64, deg: f64, gm: f64) -> Option<f64> {
    let lin = gm * PERIOD_HEEL_DEG.to_radians().sin();
    [deg, deg + 180.0]
        .iter()
        .map(|&d| {
            let p = hydro::gz_curve(posed, mass, com, density, d.rem_euclid(360.0), &[PERIOD_HEEL_DEG]).ok()?;
            Some(p[0].gz_mm / lin - 1.0)
        })
        .try_fold(0.0f64, |worst, b| b.map(|b| if b.abs() > worst.abs() { b } else { worst }))
}

/// The mass of fluid `body` displaces fully under the waterline (kg): a body at least this
/// heavy sinks once under; a lighter one rises again, however slowly.
fn full_displacement(body: &SimBody, fluid: Fluid) -> f64 {
    body.surface.signed_volume() * fluid.density
}

/// The longest a float run is made (s) when its carved body is still moving at the end of the
/// default duration ([`rest_seconds`]).
pub const MAX_FLOAT_SECONDS: f64 = 64.0;

/// Whether a float run's `trace` ends at rest: over its last `window_s` the draft moved less
/// than a tenth of the rest rows' draft tolerance and the body's vertical stayed within a tenth
/// of their angle tolerance of where it ended (so what the motion still has to go is well
/// inside them).
pub fn ends_at_rest(trace: &Trace, window_s: f64) -> bool {
    let end = trace.t_s.last().copied().unwrap_or(0.0);
    at_rest_over(trace, end - window_s, end)
}

/// Whether a float run of `body` might end otherwise if it lasted longer: it did not end at rest
/// ([`ends_at_rest`]), or it ended fully under though lighter than the fluid it then displaces
/// (it rises again).
pub fn still_moving(run: &FloatRun, body: &SimBody, fluid: Fluid, window_s: f64) -> bool {
    if run.metrics.sank {
        body.mass.mass < full_displacement(body, fluid)
    } else {
        !ends_at_rest(&run.trace, window_s)
    }
}

/// [`ends_at_rest`] over the samples of `trace` from `t0` to `t1` (s).
fn at_rest_over(trace: &Trace, t0: f64, t1: f64) -> bool {
    let (t, d, h, r) = (&trace.t_s, trace.column("draft_mm"), trace.column("heel_deg"), trace.column("trim_deg"));
    let slack = 1e-9 * (1.0 + t1.abs());
    let idx: Vec<usize> = (0..t.len()).filter(|&k| t[k] >= t0 - slack && t[k] <= t1 + slack).collect();
    let (Some(&first), Some(&last)) = (idx.first(), idx.last()) else { return false };
    if first == last || last >= d.len() || last >= h.len() || last >= r.len() {
        return false;
    }
    let (lo, hi) = idx.iter().fold((f64::INFINITY, f64::NEG_INFINITY), |(lo, hi), &k| (lo.min(d[k]), hi.max(d[k])));
    let turn = idx.iter().map(|&k| turn_deg((h[last], r[last]), (h[k], r[k]))).fold(0.0, f64::max);
    rests(hi - lo, turn)
}

/// The rest criterion over a window: the draft's range (mm) within a tenth of the rest rows'
/// draft tolerance, the vertical's largest turn from where it ended (°) within a tenth of their
/// angle tolerance.
fn rests(draft_range_mm: f64, turn_deg: f64) -> bool {
    draft_range_mm <= 0.1 * REST_DRAFT_TOLERANCE_MM && turn_deg <= 0.1 * REST_ANGLE_TOLERANCE_DEG
}

/// How long the float run of `body` ([`run_float`], released as it is) must last to end at
/// rest ([`ends_at_rest`]): `opts.seconds` when it does so by then; else the first whole
/// number of settle windows beyond that after which it does, at most `max_seconds`. A body
/// with little freeboard can go fully under at its release and rise again at a speed its
/// small excess buoyancy over the heave damping sets, longer than the default duration; a
/// roll mode overdamped or nearly neutral creeps as long.
pub fn rest_seconds(
    body: &SimBody,
    fluid: Fluid,
    opts: &FloatOptions,
    params: &SimParams,
    max_seconds: f64,
) -> Result<f64> {
    let window = opts.settle_window_s;
    // A body at least as heavy as its full displacement sinks once under, however long the run.
    if body.mass.mass >= full_displacement(body, fluid) || !(window > 0.0) || max_seconds <= opts.seconds {
        return Ok(opts.seconds);
    }
    // The release of [`run_float`], stepped alike, with no metrics: the draft, the vertical and
    // whether the body is under, at every step.
    let (mut world, mut field, _, _) =
        release(body, fluid, DVec3::X, opts.initial_heel_deg.to_radians(), opts, params)?;
    let dt = opts.timestep_s;
    let per_window = (window / dt).round().max(1.0) as usize;
    let first = (opts.seconds / dt).round() as usize;
    let last = (max_seconds / dt).round() as usize;
    // Over the current window: the drafts' range, the verticals (heel, trim in degrees), and
    // whether the body was ever fully under.
    let (mut lo, mut hi, mut ups, mut under) = (f64::INFINITY, f64::NEG_INFINITY, Vec::new(), false);
    for step in 1..=last {
        world.step();
        let b = field.apply(&mut world);
        let draft = (fluid.waterline_z - b.z_min) / MM;
        let (h, t) = heel_trim(world.pose().rotation);
        (lo, hi) = (lo.min(draft), hi.max(draft));
        ups.push((h.to_degrees(), t.to_degrees()));
        under |= b.z_max < fluid.waterline_z;
        // A window ends at the nominal duration and every window after it.
        if step >= first && (step - first).is_multiple_of(per_window) {
            let end = *ups.last().unwrap_or(&(0.0, 0.0));
            let turn = ups.iter().map(|&u| turn_deg(u, end)).fold(0.0, f64::max);
            if !under && rests(hi - lo, turn) {
                return Ok(opts.seconds + ((step - first) / per_window) as f64 * window);
            }
        }
        if step + per_window >= first && (step + per_window - first).is_multiple_of(per_window) {
            // The next window starts after this step.
            (lo, hi, under) = (f64::INFINITY, f64::NEG_INFINITY, false);
            ups.clear();
        }
    }
    Ok(max_seconds)
}

/// Tolerance of the rest pose against the free equilibrium: heel and trim (°). Both sides
/// balance the same buoyancy (the damping vanishes at rest), one by Newton's method on the
/// hydrostatic residuals, the other by damped motion, so they agree to what the motion
/// left at the end of the run.
pub const REST_ANGLE_TOLERANCE_DEG: f64 = 1e-3;
/// Tolerance of the rest draft against the free equilibrium (mm).
pub const REST_DRAFT_TOLERANCE_MM: f64 = 1e-3;
/// Metacentric height the verdict requires of the carved body (mm) (`GM_min` at least this).
pub const REQUIRED_GM_MM: f64 = 0.1;

/// Adds to the float run of `body` the theory checks (rest pose after the release about x
/// and about the weakest-GM axis, natural periods about the weakest-GM axis and across it)
/// and the margin `GM_min`.
pub fn check_theory(
    run: &mut FloatRun,
    body: &SimBody,
    fluid: Fluid,
    opts: &FloatOptions,
    params: &SimParams,
) -> Result<()> {
    let m = &mut run.metrics;
    if m.sank {
        return Ok(());
    }
    let mesh_mm = body.surface_mm();
    let com_mm = body.mass.com / MM;
    let design = hydro::hydrostatics_at(&mesh_mm, fluid.waterline_z / MM, com_mm, fluid.density).ok();
    if let Some(h) = &design {
        let margin = Margin::new("gm_min_mm", h.gm_min, REQUIRED_GM_MM);
        if m.passed && !margin.passed {
            m.passed = false;
            m.verdict = format!(
                "{}, but GM_min {:.3} mm in the design pose is below the required {REQUIRED_GM_MM} mm",
                m.verdict, h.gm_min
            );
        }
        m.margin = Some(margin);
    }
    if design.is_none() {
        // No margin without the design pose's hydrostatics: the verdict cannot stand on the
        // simulation alone.
        m.passed = false;
        m.verdict = format!("{}, but the design pose's hydrostatics could not be computed", m.verdict);
    }
    let eq =
        hydro::free_equilibrium(&mesh_mm, body.mass.mass, com_mm, fluid.density, &hydro::EquilibriumOptions::default());
    let eq = match eq {
        Ok(eq) if eq.converged => eq,
        // A prediction that could not be made is a row that does not agree, not a missing
        // row: the run is then not consistent with its theory (exit 4), whatever it did.
        other => {
            let why = match other {
                Ok(eq) => format!(
                    "the free-floating equilibrium did not converge in {} iterations (offsets {:.3e}, {:.3e} mm)",
                    eq.iterations, eq.residuals.offset_x_mm, eq.residuals.offset_y_mm
                ),
                Err(e) => format!("no free-floating equilibrium: {e}"),
            };
            m.theory.push(TheoryCheck::new("rest_after_x_release_heel_deg", f64::NAN, m.final_heel_deg, 0.0, why));
            return Ok(());
        }
    };
    let rest_rows = |label: &str,
                     heel: f64,
                     trim: f64,
                     draft: Option<f64>,
                     eq: &hydro::Equilibrium,
                     start: &str,
                     moving: Option<String>,
                     rows: &mut Vec<TheoryCheck>| {
        let mut why = format!(
            "free-floating equilibrium of keel::hydro (Newton on heave, heel and trim residuals), started {start}"
        );
        if let Some(r) = &moving {
            why = format!("{why}; {r}");
        }
        let why = why.as_str();
        // The equilibrium's angles as the simulation's are read: past 90° of heel or trim the
        // same pose has another pair.
        let (eq_heel, eq_trim) = canonical_heel_trim(eq.heel_deg, eq.trim_deg);
        // Trim compared round the circle: the equilibrium's on the branch of the measured one
        // (a body at rest upside down reads ±180°, either side).
        let eq_trim = eq_trim + 360.0 * ((trim.to_degrees() - eq_trim) / 360.0).round();
        rows.push(TheoryCheck::new(
            &format!("{label}heel_deg"),
            eq_heel,
            heel.to_degrees(),
            REST_ANGLE_TOLERANCE_DEG,
            why,
        ));
        rows.push(TheoryCheck::new(
            &format!("{label}trim_deg"),
            eq_trim,
            trim.to_degrees(),
            REST_ANGLE_TOLERANCE_DEG,
            why,
        ));
        // A release that ended under the waterline has no draft: a row that does not agree.
        let (d, why) = match draft {
            Some(d) => (d / MM, why.to_string()),
            None => (f64::NAN, format!("{why}; this release ended with the body fully under the waterline")),
        };
        rows.push(TheoryCheck::new(&format!("{label}draft_mm"), eq.draft, d, REST_DRAFT_TOLERANCE_MM, why));
    };
    // The equilibrium the release about x descends to (the solver started from the same heel);
    // where that start does not converge, the default start's (which did).
    let from_release = hydro::free_equilibrium(
        &mesh_mm,
        body.mass.mass,
        com_mm,
        fluid.density,
        &hydro::EquilibriumOptions { start_heel_deg: opts.initial_heel_deg, ..Default::default() },
    )
    .ok()
    .filter(|e| e.converged);
    let (eq_x, start_x) = match from_release {
        Some(e) => (e, format!("from the release's {}° heel", opts.initial_heel_deg)),
        // A body with two stable poses may rest in the other: the row then disagrees.
        None => (eq, format!("upright (from the release's {}° heel it did not converge)", opts.initial_heel_deg)),
    };
    // How far the release about x still moved over the run's last settle window.
    let drift_x = {
        let (t, h, r) = (&run.trace.t_s, run.trace.column("heel_deg"), run.trace.column("trim_deg"));
        let end = t.last().copied().unwrap_or(0.0);
        let k = t.iter().position(|&x| x >= end - opts.settle_window_s).unwrap_or(0);
        match (h.last(), r.last(), h.get(k), r.get(k)) {
            (Some(&h1), Some(&r1), Some(&h0), Some(&r0)) => turn_deg((h1, r1), (h0, r0)),
            _ => f64::NAN,
        }
    };
    let mut rows = Vec::new();
    rest_rows(
        "rest_after_x_release_",
        m.final_heel_deg.to_radians(),
        m.final_trim_deg.to_radians(),
        m.final_draft_mm.map(|d| d * MM),
        &eq_x,
        &start_x,
        not_at_rest(drift_x, opts.settle_window_s),
        &mut rows,
    );
    // The weakest-GM axis of the rest pose, and the axis across it.
    let posed = eq.posed_mesh(&mesh_mm, com_mm);
    let h = hydro::hydrostatics_at(&posed, eq.waterline_z, com_mm, fluid.density)?;
    let alpha = h.gm_min_axis_deg;
    let rel = release_rest(body, fluid, alpha, opts.initial_heel_deg.to_radians(), opts, params)?;
    let (h_rel, t_rel, d_rel) = (rel.heel, rel.trim, rel.draft);
    m.weakest_axis_release = Some(WeakestRelease {
        axis_deg: alpha,
        initial_heel_deg: opts.initial_heel_deg,
        final_heel_deg: h_rel.to_degrees(),
        final_trim_deg: t_rel.to_degrees(),
        final_draft_mm: d_rel.map(|d| d / MM),
    });
    rest_rows(
        "rest_after_weakest_axis_release_",
        h_rel,
        t_rel,
        d_rel,
        &eq,
        "upright",
        not_at_rest(rel.drift_deg, opts.settle_window_s),
        &mut rows,
    );
    let inertia = eq.rotation * body.mass.inertia * eq.rotation.transpose();
    let weight = body.mass.mass * params.gravity;
    for (name, deg) in [("period_weakest_axis_s", alpha), ("period_across_weakest_axis_s", alpha + 90.0)] {
        let gm = h.gm(deg) * MM;
        if gm <= 0.0 {
            continue;
        }
        let a = deg.to_radians();
        let u = DVec3::new(a.cos(), a.sin(), 0.0);
        let i = u.dot(inertia * u);
        let predicted = std::f64::consts::TAU * (i / (weight * gm)).sqrt();
        let (period, mut run) = natural_period(body, fluid, &eq, u, predicted, opts, params)?;
        let measured = period.unwrap_or(f64::INFINITY);
        run.quantity = name.into();
        m.period_runs.push(run);
        // Heave couples to the rotation when the centre of flotation is not under the axis:
        // stiffnesses k_zz = ρ g A, k_zθ = ρ g A s, k_θθ = W GM + ρ g A s² (s the lever of the
        // waterplane centroid about the axis); the single-axis formula needs k_zθ² ≪ k_zz k_θθ.
        let c = h.waterplane.centroid - com_mm.truncate();
        let lever = (u.x * c.y - u.y * c.x) * MM;
        let k_zz = fluid.density * params.gravity * h.waterplane.area * MM * MM;
        let coupling = (k_zz * lever).powi(2) / (k_zz * (weight * gm + k_zz * lever * lever));
        let outside = if coupling > 0.01 {
            Some(format!(
                "the centre of flotation is {:.2} mm off the axis: heave and rotation couple (k_zθ²/(k_zz k_θθ) = {coupling:.3})",
                lever / MM
            ))
        } else {
            // (Measured only where the coupling has not already put the row outside.)
            let bend = lever_bend(&posed, body.mass.mass, com_mm, fluid.density, deg, gm / MM);
            bend.filter(|b| b.abs() > PERIOD_LINEARITY).map(|b| {
                let why = if b < 0.0 {
                    "an edge of the deck or the bottom crosses the waterline within it"
                } else {
                    "the waterplane widens as the body heels (GM small against BM)"
                };
                format!(
                    "the righting lever at ±{PERIOD_HEEL_DEG}° is {:+.1} % off GM sin θ: the restoring moment is not \
                     linear over the oscillation; {why}",
                    100.0 * b
                )
            })
        };
        rows.push(TheoryCheck::relative(
            name,
            predicted,
            measured,
            PERIOD_TOLERANCE,
            format!(
                "2π sqrt(I / (W · GM)) about the horizontal axis at {deg:.1}° through the centre of mass at rest \
                 (I = {:.4e} kg·m², GM = {:.3} mm; no added mass); simulated: undamped, released {PERIOD_HEEL_DEG}° off",
                i,
                gm / MM
            ),
        ).outside_theory(outside));
    }
    m.theory = rows;
    Ok(())
}
