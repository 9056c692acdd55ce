//! The natural-period check of the float scenario: a free, undamped oscillation about a
//! horizontal axis, released from the equilibrium pose, timed by its zero crossings.

use super::{BuoyancyField, FloatOptions, Fluid};
use crate::error::Result;
use crate::hydro;
use crate::sim::body::{SimBody, MM};
use crate::sim::world::{BodyPose, InitialState, SimParams, World};
use glam::{DQuat, DVec3};
use serde::{Deserialize, Serialize};

/// One free, undamped oscillation of the float scenario's period check: released at rest
/// from `initial` (the rest pose turned about `axis`), the period is twice the mean spacing
/// of the zero crossings of the rotation about `axis` away from the rest rotation.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
pub struct PeriodRun {
    /// The theory row it measures (`period_weakest_axis_s`, `period_across_weakest_axis_s`).
    #[serde(default)]
    pub quantity: String,
    /// Horizontal axis of the oscillation (world, unit).
    pub axis: [f64; 3],
    /// Rotation of the rest pose (w, x, y, z).
    pub rest_quaternion_wxyz: [f64; 4],
    /// Release state, as scene.json records states.
    pub initial: crate::sim::scene::SceneState,
    pub duration_s: f64,
    pub timestep_s: f64,
}

/// Amplitude of the free oscillations that measure the natural periods (°).
pub const PERIOD_HEEL_DEG: f64 = 1.0;
/// Tolerance of a natural period against `2π sqrt(I / (W · GM))` (relative): the formula
/// holds to linear order; at 1° the heave and the other rotation it couples to (inertia and
/// waterplane axes need not coincide) leave about a per cent.
pub const PERIOD_TOLERANCE: f64 = 0.03;

/// Natural period (s) of free, undamped oscillation of `body` released at rest from its
/// equilibrium pose `eq` (about its centre of mass; water at `eq.waterline_z` mm in that
/// frame) turned by [`PERIOD_HEEL_DEG`] about the horizontal axis `axis`; measured from the
/// zero crossings of the rotation about the axis over about three periods, `guess` (s) the
/// expected period. None when the motion does not cross zero (no restoring moment).
pub fn natural_period(
    body: &SimBody,
    fluid: Fluid,
    eq: &hydro::Equilibrium,
    axis: DVec3,
    guess: f64,
    opts: &FloatOptions,
    params: &SimParams,
) -> Result<(Option<f64>, PeriodRun)> {
    let params = &SimParams { dt: opts.timestep_s.min(guess / 200.0), ..params.clone() };
    let q_eq = DQuat::from_mat3(&eq.rotation).normalize();
    let rest = BodyPose::IDENTITY.rotated_about(q_eq, body.mass.com).translated(DVec3::new(
        0.0,
        0.0,
        fluid.waterline_z - eq.waterline_z * MM,
    ));
    let pose =
        rest.rotated_about(DQuat::from_axis_angle(axis, PERIOD_HEEL_DEG.to_radians()), rest.apply(body.mass.com));
    let mut world = World::new(body, InitialState::at_rest(pose), false, params)?;
    let still = Fluid { linear_damping: 0.0, angular_damping: 0.0, ..fluid };
    let mut field = BuoyancyField::new(body, still, params.gravity);
    field.apply(&mut world);
    let angle = |w: &World| {
        let (ax, ang) = (w.pose().rotation * q_eq.inverse()).to_axis_angle();
        (ax * ang).dot(axis)
    };
    let steps = (3.6 * guess / params.dt).round() as usize;
    let (mut prev, mut t_prev) = (angle(&world), 0.0);
    let mut crossings = Vec::new();
    for _ in 0..steps {
        world.step();
        field.apply(&mut world);
        let a = angle(&world);
        if (prev > 0.0) != (a > 0.0) {
            crossings.push(t_prev + (world.time - t_prev) * prev / (prev - a));
        }
        (prev, t_prev) = (a, world.time);
    }
    let run = PeriodRun {
        quantity: String::new(),
        axis: axis.to_array(),
        rest_quaternion_wxyz: [q_eq.w, q_eq.x, q_eq.y, q_eq.z],
        initial: (&InitialState::at_rest(pose)).into(),
        duration_s: steps as f64 * params.dt,
        timestep_s: params.dt,
    };
    if crossings.len() < 3 {
        return Ok((None, run));
    }
    // Successive crossings are half a period apart.
    let n = crossings.len() - 1;
    Ok((Some(2.0 * (crossings[n] - crossings[0]) / n as f64), run))
}
