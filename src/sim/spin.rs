//! Spin scenario (DESIGN.md §6): the body spun about its z axis on a plane with friction,
//! with a small initial tilt; it passes when the tilt stays below a limit. Compared with
//! the minimal spin rate of a sleeping top, `ω_min = sqrt(4 m g l I_⊥) / I_c` (§5).

use super::body::{SimBody, MM};
use super::theory::{Margin, TheoryCheck};
use super::trace::{stride, Trace};
use super::world::{BodyPose, InitialState, SimParams, World};
use crate::error::{KeelError, Result};
use glam::{DQuat, DVec3};
use serde::{Deserialize, Serialize};

/// Options of the spin scenario.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
pub struct SpinOptions {
    /// Spin rate (rad/s); `None`: `rate_factor` × the carved body's minimal rate.
    pub rate_rad_s: Option<f64>,
    /// Multiple of the minimal spin rate used by default (default: `1.5`).
    pub rate_factor: f64,
    /// Initial tilt of the spin axis (°), about the x axis through the contact (default: `2`).
    pub initial_tilt_deg: f64,
    /// Duration (s) (default: `4`).
    pub seconds: f64,
    /// Passed while the tilt stays below this (°) (default: `15`).
    pub tilt_limit_deg: f64,
    /// Trace sampling rate (Hz) (default: `100`).
    pub sample_hz: f64,
}

impl Default for SpinOptions {
    fn default() -> Self {
        SpinOptions {
            rate_rad_s: None,
            rate_factor: 1.5,
            initial_tilt_deg: 2.0,
            seconds: 4.0,
            tilt_limit_deg: 15.0,
            sample_hz: 100.0,
        }
    }
}

/// Top figures of a body spinning about the vertical through `contact` (body frame, m).
#[derive(Clone, Copy, Debug, PartialEq, Serialize, Deserialize)]
pub struct TopFigures {
    /// Height of the centre of mass above the contact (m).
    pub com_height_m: f64,
    /// Horizontal offset of the centre of mass from the spin axis (m).
    pub com_offset_m: f64,
    /// Moment of inertia about the vertical through the centre of mass (kg·m²).
    pub i_spin: f64,
    /// Larger horizontal principal moment about the contact point (kg·m²).
    pub i_perp_contact: f64,
    /// Minimal spin rate of a sleeping top, `sqrt(4 m g l I_⊥) / I_c` (rad/s); 0 when the
    /// centre of mass is at or below the contact.
    pub min_spin_rate_rad_s: f64,
}

/// Figures of the Lagrange top for `body` on `contact` under gravity `g` (m/s²). The
/// larger horizontal moment makes the rate conservative for an asymmetric body.
pub fn top_figures(body: &SimBody, contact: DVec3, g: f64) -> TopFigures {
    let m = &body.mass;
    let l = m.com.z - contact.z;
    let ic = m.inertia.z_axis.z;
    let ip = m.inertia_about(contact);
    let (a, b, c) = (ip.x_axis.x, ip.y_axis.y, ip.y_axis.x);
    let i_perp = 0.5 * (a + b) + (0.25 * (a - b) * (a - b) + c * c).sqrt();
    let rate = if l > 0.0 { (4.0 * m.mass * g * l * i_perp).sqrt() / ic } else { 0.0 };
    TopFigures {
        com_height_m: l,
        com_offset_m: (m.com - contact).truncate().length(),
        i_spin: ic,
        i_perp_contact: i_perp,
        min_spin_rate_rad_s: rate,
    }
}

/// Metrics of one spin run.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
pub struct SpinMetrics {
    pub passed: bool,
    pub verdict: String,
    /// Spin rate at release (rad/s).
    #[serde(deserialize_with = "crate::report::nan::f64")]
    pub rate_rad_s: f64,
    /// This body's minimal spin rate from its mass properties (rad/s).
    #[serde(deserialize_with = "crate::report::nan::f64")]
    pub min_spin_rate_rad_s: f64,
    /// The application's minimal spin rate from report.json (rad/s), if given.
    pub report_min_spin_rate_rad_s: Option<f64>,
    /// Largest tilt over the run (°).
    #[serde(deserialize_with = "crate::report::nan::f64")]
    pub max_tilt_deg: f64,
    /// Tilt at the end (°).
    #[serde(deserialize_with = "crate::report::nan::f64")]
    pub final_tilt_deg: f64,
    /// Time the tilt first exceeded the limit (s), if it did.
    pub time_over_limit_s: Option<f64>,
    /// Mean precession rate of the axis, about +z (rad/s), over the run (which stops
    /// [`FALLEN_RUN_S`] after the tilt passes the limit).
    #[serde(deserialize_with = "crate::report::nan::f64")]
    pub mean_precession_rad_s: f64,
    /// Slow steady precession of a Lagrange top at the initial tilt θ: the smaller root of
    /// `I_⊥ cos θ Ω² − I_c ω Ω + m g l = 0` (rad/s); `None` below the minimal rate, where no
    /// steady precession exists. For a fast top it tends to `m g l / (I_c ω)`.
    pub expected_precession_rad_s: Option<f64>,
    /// Spin rate about the body axis at the end (rad/s).
    #[serde(deserialize_with = "crate::report::nan::f64")]
    pub final_spin_rad_s: f64,
    /// Theory against simulation: the threshold rate found by bisection against the Lagrange
    /// top's, and (when the top spins) the mean precession against the slow precession.
    #[serde(default)]
    pub theory: Vec<TheoryCheck>,
    /// `rate_rad_s / min_spin_rate_rad_s`; the top passes only when it spins and this is at
    /// least 1.
    #[serde(default)]
    pub margin: Option<Margin>,
    /// Lowest and highest centre-of-mass height (mm).
    #[serde(deserialize_with = "crate::report::nan::f64")]
    pub min_com_height_mm: f64,
    #[serde(deserialize_with = "crate::report::nan::f64")]
    pub max_com_height_mm: f64,
    #[serde(deserialize_with = "crate::report::nan::f64")]
    pub wall_time_s: f64,
}

/// How long a spin run goes on after the tilt passes the limit (s).
pub const FALLEN_RUN_S: f64 = 0.5;

/// Result of the spin scenario on one body.
#[derive(Clone, Debug)]
pub struct SpinRun {
    pub metrics: SpinMetrics,
    /// The state the body was released in.
    pub initial: InitialState,
    /// Columns `tilt_deg`, `precession_deg`, `com_height_mm`, `spin_rad_s`.
    pub trace: Trace,
}

/// Initial state of the spin scenario: contact point on z = 0, body z axis tilted by
/// `tilt` (rad) about x through the contact, spinning at `rate` (rad/s) about that axis
/// with the contact point at rest.
pub fn spin_state(body: &SimBody, contact: DVec3, tilt: f64, rate: f64) -> InitialState {
    let r = DQuat::from_axis_angle(DVec3::X, tilt);
    let pose = BodyPose::IDENTITY.rotated_about(r, contact);
    let low = body.lowest_z(pose.rotation, pose.translation);
    let pose = pose.translated(DVec3::new(0.0, 0.0, -low));
    let axis = pose.rotation * DVec3::Z;
    let omega = axis * rate;
    let lever = pose.apply(body.mass.com) - pose.apply(contact);
    InitialState { pose, linvel: omega.cross(lever), angvel: omega }
}

/// Runs the spin scenario at `rate` (rad/s) about the vertical through `contact` (body frame, m).
pub fn run_spin(
    body: &SimBody,
    contact: DVec3,
    rate: f64,
    opts: &SpinOptions,
    params: &SimParams,
    report_min_rate: Option<f64>,
) -> Result<SpinRun> {
    if !(rate.is_finite() && rate > 0.0) {
        return Err(KeelError::InvalidArgument(format!("spin rate must be positive, got {rate} rad/s")));
    }
    let start = std::time::Instant::now();
    let fig = top_figures(body, contact, params.gravity);
    let state = spin_state(body, contact, opts.initial_tilt_deg.to_radians(), rate);
    let mut world = World::new(body, state, true, params)?;
    let initial = state;
    let steps = (opts.seconds / params.dt).round() as usize;
    let every = stride(params.dt, opts.sample_hz);
    let limit = opts.tilt_limit_deg;
    let mut trace = Trace::default();
    let (mut max_tilt, mut over) = (0.0f64, None);
    let (mut zmin, mut zmax) = (f64::INFINITY, f64::NEG_INFINITY);
    // Precession: azimuth of the tilted axis, unwrapped. Undefined at zero tilt, so the
    // azimuth only advances while the axis is visibly tilted.
    let azimuth = |w: &World| {
        let a = w.pose().rotation * DVec3::Z;
        (a.truncate().length() > 1e-6).then(|| a.y.atan2(a.x))
    };
    let mut last_az = azimuth(&world);
    let mut precession = 0.0;
    let spin_of = |w: &World| w.body().angvel().dot(w.pose().rotation * DVec3::Z);
    let record = |w: &World, precession: f64, trace: &mut Trace| {
        trace.push(
            w.time,
            &[
                ("tilt_deg", w.tilt().to_degrees()),
                ("precession_deg", precession.to_degrees()),
                ("com_height_mm", w.com().z / MM),
                ("spin_rad_s", spin_of(w)),
            ],
        );
    };
    record(&world, precession, &mut trace);
    for i in 1..=steps {
        world.step();
        let tilt = world.tilt().to_degrees();
        max_tilt = max_tilt.max(tilt);
        if over.is_none() && tilt > limit {
            over = Some(world.time);
        }
        let z = world.com().z;
        zmin = zmin.min(z);
        zmax = zmax.max(z);
        if let Some(az) = azimuth(&world) {
            if let Some(prev) = last_az {
                let mut d = az - prev;
                d -= (d / std::f64::consts::TAU).round() * std::f64::consts::TAU;
                precession += d;
            }
            last_az = Some(az);
        }
        if i % every == 0 {
            record(&world, precession, &mut trace);
        }
        // Half a second past the limit the verdict is settled; a fallen top rolling on its
        // side is where the contact costs most and tells nothing.
        if over.is_some_and(|t| world.time >= t + FALLEN_RUN_S) {
            if i % every != 0 {
                record(&world, precession, &mut trace);
            }
            break;
        }
    }
    let duration = world.time;
    let final_tilt = world.tilt().to_degrees();
    let passed = over.is_none() && max_tilt.is_finite();
    let verdict = match over {
        None => format!("spins: tilt stays below {max_tilt:.1}° for {:.0} s (limit {limit:.0}°)", opts.seconds),
        Some(t) => format!("falls: tilt passes {limit:.0}° after {t:.1} s (reaches {max_tilt:.0}°)"),
    };
    let mgl = body.mass.mass * params.gravity * fig.com_height_m;
    let metrics = SpinMetrics {
        passed,
        verdict,
        rate_rad_s: rate,
        min_spin_rate_rad_s: fig.min_spin_rate_rad_s,
        report_min_spin_rate_rad_s: report_min_rate,
        max_tilt_deg: max_tilt,
        final_tilt_deg: final_tilt,
        time_over_limit_s: over,
        mean_precession_rad_s: precession / duration,
        expected_precession_rad_s: slow_precession(
            fig.i_perp_contact,
            fig.i_spin,
            rate,
            mgl,
            opts.initial_tilt_deg.to_radians(),
        ),
        final_spin_rad_s: spin_of(&world),
        theory: Vec::new(),
        margin: None,
        min_com_height_mm: zmin / MM,
        max_com_height_mm: zmax / MM,
        wall_time_s: start.elapsed().as_secs_f64(),
    };
    Ok(SpinRun { metrics, initial, trace })
}

/// Smaller root of `i_perp cos θ Ω² − i_spin ω Ω + m g l = 0` (rad/s), the slow steady
/// precession of a top, by the cancellation-free form `2c / (b + sqrt(b² − 4ac))`.
pub fn slow_precession(i_perp: f64, i_spin: f64, rate: f64, mgl: f64, tilt: f64) -> Option<f64> {
    let (a, b, c) = (i_perp * tilt.cos(), i_spin * rate, mgl);
    let disc = b * b - 4.0 * a * c;
    (disc >= 0.0 && b > 0.0).then(|| 2.0 * c / (b + disc.sqrt()))
}

/// The contact point of a top: `contact` if given, otherwise the lowest hull vertex
/// (the centroid of the lowest ones, within `tolerance` m).
pub fn contact_point(body: &SimBody, contact: Option<DVec3>, tolerance: f64) -> DVec3 {
    if let Some(c) = contact {
        return c;
    }
    let z = body.hull.positions.iter().map(|p| p.z).fold(f64::INFINITY, f64::min);
    let low: Vec<DVec3> = body.hull.positions.iter().copied().filter(|p| p.z <= z + tolerance).collect();
    low.iter().copied().sum::<DVec3>() / low.len() as f64
}

/// Lowest spin rate (rad/s) at which a Lagrange top (symmetric, on a fixed point) released
/// at tilt `tilt0` (rad), spinning about its axis with no precession, keeps its tilt below
/// `limit` (rad). Released so, the tilt turns back where `β(1 − u²) = a²(u₀ − u)` (u = cos θ,
/// `a = I_c ω / I_⊥`, `β = 2 m g l / I_⊥`); the threshold puts that turning point at the
/// limit: `ω = sqrt(2 m g l I_⊥ (1 − u_L²) / (u₀ − u_L)) / I_c`, which tends to the sleeping
/// top's `ω_min = sqrt(4 m g l I_⊥) / I_c` as both angles go to 0 (1.0003 ω_min for 2° and
/// 15°). `I_⊥`: the larger horizontal moment about the contact. 0 when the centre of mass is
/// not above the contact.
pub fn criterion_threshold(body: &SimBody, fig: &TopFigures, g: f64, tilt0: f64, limit: f64) -> f64 {
    let (u0, ul) = (tilt0.cos(), limit.cos());
    if fig.com_height_m <= 0.0 || u0 <= ul {
        return 0.0;
    }
    let mgl = body.mass.mass * g * fig.com_height_m;
    (2.0 * mgl * fig.i_perp_contact * (1.0 - ul * ul) / (u0 - ul)).sqrt() / fig.i_spin
}

/// Whether the top released as in [`run_spin`] at `rate` keeps its tilt below the limit for
/// the whole run (stops at the first step beyond it).
pub fn spins_at(body: &SimBody, contact: DVec3, rate: f64, opts: &SpinOptions, params: &SimParams) -> Result<bool> {
    let state = spin_state(body, contact, opts.initial_tilt_deg.to_radians(), rate);
    let mut world = World::new(body, state, true, params)?;
    let steps = (opts.seconds / params.dt).round() as usize;
    let limit = opts.tilt_limit_deg.to_radians();
    for _ in 0..steps {
        world.step();
        let t = world.tilt();
        if t.is_nan() || t > limit {
            return Ok(false);
        }
    }
    Ok(true)
}

/// The simulated threshold rate: bracket `(falls, spins)` (rad/s) found by bisection on the
/// rate, each trial a full run of the scenario's length with its tilt limit, to a relative
/// width `resolution`; starts from `guess` (rad/s). Returns the bracket and the trials run.
pub fn threshold_search(
    body: &SimBody,
    contact: DVec3,
    guess: f64,
    resolution: f64,
    opts: &SpinOptions,
    params: &SimParams,
) -> Result<(f64, f64, usize)> {
    if !(guess.is_finite() && guess > 0.0) {
        return Err(KeelError::InvalidArgument(format!("no threshold rate to search from ({guess} rad/s)")));
    }
    let mut trials = 0;
    let mut test = |w: f64| {
        trials += 1;
        spins_at(body, contact, w, opts, params)
    };
    let (mut lo, mut hi) = (0.9 * guess, 1.1 * guess);
    while test(lo)? {
        hi = lo;
        lo *= 0.7;
        if lo < 1e-3 * guess {
            return Ok((0.0, hi, trials));
        }
    }
    while !test(hi)? {
        lo = hi;
        hi *= 1.4;
        if hi > 20.0 * guess {
            return Ok((lo, f64::INFINITY, trials));
        }
    }
    while hi - lo > resolution * hi {
        let mid = 0.5 * (lo + hi);
        if test(mid)? {
            hi = mid;
        } else {
            lo = mid;
        }
    }
    Ok((lo, hi, trials))
}

/// Why `body` is not a Lagrange top about the vertical through its contact (a symmetric top
/// on its axis), if it is not: its centre of mass more than 2 % of its height off the axis,
/// its largest principal axis more than 2° from the vertical, or its two horizontal moments
/// about the contact more than 5 % apart. `None` for a top the theory describes.
pub fn lagrange_top_departure(body: &SimBody, fig: &TopFigures) -> Option<String> {
    if fig.com_height_m <= 0.0 {
        return Some("centre of mass not above the contact".into());
    }
    if fig.com_offset_m > 0.02 * fig.com_height_m {
        return Some(format!("centre of mass {:.2} mm off the spin axis", fig.com_offset_m / MM));
    }
    let (_, axes) = crate::mass::properties::symmetric_eigen(body.mass.inertia);
    let tilt = axes.col(2).z.abs().clamp(0.0, 1.0).acos().to_degrees();
    if tilt > 2.0 {
        return Some(format!("largest principal axis {tilt:.1}° from the spin axis"));
    }
    let ip = body.mass.inertia_about(DVec3::new(body.mass.com.x, body.mass.com.y, body.mass.com.z - fig.com_height_m));
    let (a, b, c) = (ip.x_axis.x, ip.y_axis.y, ip.y_axis.x);
    let spread = (0.25 * (a - b) * (a - b) + c * c).sqrt() * 2.0 / (a + b);
    if spread > 0.05 {
        return Some(format!("horizontal moments about the contact {:.1} % apart", 100.0 * spread));
    }
    None
}

/// Relative width of the threshold bisection.
pub const THRESHOLD_RESOLUTION: f64 = 0.005;
/// Tolerance of the threshold rate against the Lagrange top (relative): the bisection's
/// width, rapier's time-step error at 0.5 ms (up to 4 %), the contact's compliance and a top
/// slightly asymmetric (the larger horizontal moment is used).
pub const THRESHOLD_TOLERANCE: f64 = 0.05;
/// Tolerance of the mean precession against the Lagrange top's slow precession (relative):
/// the nutation left by a release at rest is averaged over the run.
pub const PRECESSION_TOLERANCE: f64 = 0.10;

/// Adds to `run` the theory checks of the spin scenario (threshold rate by bisection, mean
/// precession) and its margin.
pub fn check_theory(
    run: &mut SpinRun,
    body: &SimBody,
    contact: DVec3,
    opts: &SpinOptions,
    params: &SimParams,
) -> Result<()> {
    let fig = top_figures(body, contact, params.gravity);
    let (tilt0, limit) = (opts.initial_tilt_deg.to_radians(), opts.tilt_limit_deg.to_radians());
    let predicted = criterion_threshold(body, &fig, params.gravity, tilt0, limit);
    let outside = lagrange_top_departure(body, &fig);
    let m = &mut run.metrics;
    if predicted > 0.0 {
        // rapier's threshold carries a time-step error that creeps the tilt up (a sharp top
        // whose Lagrange threshold is 64.6 rad/s: 69.9, 67.1, 65.7 rad/s at 1, 0.5, 0.25 ms;
        // the demo's top: 49.4, 51.2, 50.6 against 50.4): the search runs at half the step.
        let half = SimParams { dt: 0.5 * params.dt, ..params.clone() };
        let (lo, hi, trials) = threshold_search(body, contact, predicted, THRESHOLD_RESOLUTION, opts, &half)?;
        let measured = if hi.is_finite() { 0.5 * (lo + hi) } else { f64::INFINITY };
        m.theory.push(TheoryCheck::relative(
            "threshold_rate_rad_s",
            predicted,
            measured,
            THRESHOLD_TOLERANCE,
            format!(
                "Lagrange top released at {:.0}° keeps its tilt below {:.0}° for ω ≥ sqrt(2 m g l I_⊥ (1 − cos²θ_L) / (cos θ₀ − cos θ_L)) / I_c \
                 (sleeping top ω_min = {:.3} rad/s); simulated: bisection on ω, {trials} runs of {:.0} s at dt = {} s, falls at {lo:.3}, spins at {hi:.3}",
                opts.initial_tilt_deg, opts.tilt_limit_deg, fig.min_spin_rate_rad_s, opts.seconds, half.dt
            ),
        ).outside_theory(outside.clone()));
    }
    if m.passed {
        if let Some(expected) = m.expected_precession_rad_s {
            let mgl = body.mass.mass * params.gravity * fig.com_height_m;
            m.theory.push(
                TheoryCheck::relative(
                    "mean_precession_rad_s",
                    expected,
                    m.mean_precession_rad_s,
                    PRECESSION_TOLERANCE,
                    format!(
                        "slow precession of a Lagrange top, smaller root of I_⊥ cos θ Ω² − I_c ω Ω + m g l = 0 \
                     (fast-top limit m g l / (I_c ω) = {:.4} rad/s)",
                        mgl / (fig.i_spin * m.rate_rad_s)
                    ),
                )
                .outside_theory(outside),
            );
        }
    }
    if fig.min_spin_rate_rad_s > 0.0 {
        let margin = Margin::new("rate_over_min_spin_rate", m.rate_rad_s / fig.min_spin_rate_rad_s, 1.0);
        if !margin.passed && m.passed {
            m.passed = false;
            m.verdict = format!(
                "{}, but at {:.2} × its minimal rate {:.1} rad/s a sleeping top is not stable",
                m.verdict, margin.value, fig.min_spin_rate_rad_s
            );
        }
        m.margin = Some(margin);
    }
    Ok(())
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::mass::{MassProperties, Moments};
    use crate::mesh::shapes;
    use crate::sim::body::RigidMass;
    use glam::DMat3;

    /// ω_min of a top on its apex against the closed form of the pyramid the mesh is: a cone
    /// of n segments is a pyramid on a regular n-gon (circumradius R, θ = 2π/n) of area
    /// A = n R² sin θ / 2 and polar moment J = n R⁴ sin θ (2 + cos θ) / 12, so that with the
    /// apex at the origin and the base at height H (each section scaled by z/H):
    /// m = ρ A H / 3, l = 3H/4, I_c = ρ J H / 5, I_⊥(apex) = ρ (J H / 10 + A H³ / 5), and
    /// ω_min = √(4 m g l I_⊥) / I_c. Both routines that give it (the report's, in kg·mm², and
    /// the simulation's, in SI) must match it: a units slip in either is off by powers of ten.
    #[test]
    fn min_spin_rate_of_a_cone_on_its_apex_is_the_closed_form() {
        let (r, h, n, rho) = (20.0, 30.0, 64usize, 1200.0);
        let cone =
            shapes::cone(r, h, n).transformed(DMat3::from_rotation_x(std::f64::consts::PI), DVec3::new(0.0, 0.0, h));
        let p = MassProperties::from_moments(&Moments::of_mesh(&cone), rho);
        // The closed form, in SI.
        let (rm, hm) = (r * 1e-3, h * 1e-3);
        let th = 2.0 * std::f64::consts::PI / n as f64;
        let area = 0.5 * n as f64 * rm * rm * th.sin();
        let polar = n as f64 * rm.powi(4) * th.sin() * (2.0 + th.cos()) / 12.0;
        let mass = rho * area * hm / 3.0;
        let (l, i_c, i_perp) = (0.75 * hm, rho * polar * hm / 5.0, rho * (polar * hm / 10.0 + area * hm.powi(3) / 5.0));
        let g = crate::units::G;
        let omega = (4.0 * mass * g * l * i_perp).sqrt() / i_c;
        assert!((p.mass - mass).abs() < 1e-12 * mass, "mass {} against {mass}", p.mass);
        let reported = crate::apps::report::min_spin_rate(&p, DVec3::ZERO);
        let body = SimBody::new(&cone, RigidMass::from_properties(&p).unwrap()).unwrap();
        let fig = top_figures(&body, DVec3::ZERO, g);
        eprintln!(
            "ω_min: closed form {omega:.9} rad/s, report {reported:.9}, simulation {:.9}",
            fig.min_spin_rate_rad_s
        );
        for (what, got) in [("report", reported), ("simulation", fig.min_spin_rate_rad_s)] {
            assert!((got - omega).abs() < 1e-9 * omega, "{what}: {got} rad/s against the closed form {omega}");
        }
        assert!((fig.com_height_m - l).abs() < 1e-12 && (fig.i_spin - i_c).abs() < 1e-9 * i_c);
        assert!((fig.i_perp_contact - i_perp).abs() < 1e-9 * i_perp);
    }
}
