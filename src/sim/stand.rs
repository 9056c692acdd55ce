//! Stand scenario (DESIGN.md §6): released from rest just above a plane with a small tilt,
//! the body stands when its tilt settles below a limit. A search on the initial tilt
//! finds the largest tilt it recovers from, to compare with the static tip-over angle
//! of §5.

use super::body::{SimBody, MM};
use super::support::{energy_floor, rests_in_3d, support, Support, TipAxis};
use super::theory::{Margin, TheoryCheck};
use super::trace::{stride, Trace};
use super::world::{BodyPose, InitialState, SimParams, World};
use crate::error::Result;
use crate::mesh::polygon::{com_height, rolling_tip, rolling_tip_angle};
use glam::{DQuat, DVec3};
use serde::{Deserialize, Serialize};

/// Options of the stand scenario (lengths in mm, angles in degrees).
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
pub struct StandOptions {
    /// Clearance of the lowest point above the plane at release (mm) (default: `1`).
    pub release_height_mm: f64,
    /// Initial tilt (°), about the weakest tip axis, toward it (default: `1`).
    pub initial_tilt_deg: f64,
    /// The body stands when its tilt settles below this (°) (default: `5`).
    pub tilt_limit_deg: f64,
    /// Duration of the run (s) (default: `3`).
    pub seconds: f64,
    /// The tilt must stay below the limit over this final window (s) (default: `0.5`).
    pub settle_window_s: f64,
    /// Points within this height of the lowest form the support (mm) (default: `0.5`, as `keel
    /// stand`; a result directory from `keel stand` supplies its own).
    pub support_tolerance_mm: f64,
    /// Number of weakest tip axes searched for the largest recoverable tilt, each compared
    /// with its static tip-over angle (default: `16`, which covers every edge of most support
    /// polygons; the searches run on two threads).
    pub search_axes: usize,
    /// Largest |recoverable − static tip-over angle| about an axis that counts as agreement
    /// (°) (default: `0.5`: ten times the search resolution; the contact's compliance moves the
    /// pivot by a fraction of a millimetre).
    pub tip_angle_tolerance_deg: f64,
    /// The body stands only if its smallest static tip-over angle is at least this (°)
    /// (default: `3`): the margin the verdict is given at.
    pub required_tip_angle_deg: f64,
    /// Resolution of the search (°) (default: `0.05`).
    pub search_resolution_deg: f64,
    /// Longest run of one search trial (s) (default: `2`).
    pub search_seconds: f64,
    /// Trace sampling rate (Hz) (default: `100`).
    pub sample_hz: f64,
}

impl Default for StandOptions {
    fn default() -> Self {
        StandOptions {
            release_height_mm: 1.0,
            initial_tilt_deg: 1.0,
            tilt_limit_deg: crate::mesh::polygon::STAND_REST_LIMIT_DEG,
            seconds: 3.0,
            settle_window_s: 0.5,
            support_tolerance_mm: 0.5,
            search_axes: 16,
            tip_angle_tolerance_deg: 0.5,
            required_tip_angle_deg: 3.0,
            search_resolution_deg: 0.05,
            search_seconds: 2.0,
            sample_hz: 100.0,
        }
    }
}

/// Largest recoverable tilt about one axis.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
pub struct AxisSearch {
    /// A point of the axis on the support plane (mm, body frame).
    #[serde(deserialize_with = "crate::report::nan::vec3")]
    pub point_mm: [f64; 3],
    /// Axis direction (unit, body frame).
    #[serde(deserialize_with = "crate::report::nan::vec3")]
    pub direction: [f64; 3],
    /// Static tip-over angle about the axis (°).
    #[serde(deserialize_with = "crate::report::nan::f64")]
    pub static_tip_angle_deg: f64,
    /// Largest initial tilt (°) from which the body returns upright (search resolution
    /// `search_resolution_deg`); 0 when it falls even from upright.
    #[serde(deserialize_with = "crate::report::nan::f64")]
    pub recoverable_tilt_deg: f64,
    /// Trials run.
    pub trials: usize,
}

/// Metrics of one stand run.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
pub struct StandMetrics {
    pub passed: bool,
    pub verdict: String,
    /// Largest tilt over the final window, or the tilt it came to rest at when fallen (°).
    #[serde(deserialize_with = "crate::report::nan::f64")]
    pub final_tilt_deg: f64,
    /// Largest tilt over the run (°).
    #[serde(deserialize_with = "crate::report::nan::f64")]
    pub max_tilt_deg: f64,
    /// Time the tilt first exceeded the limit (s), if it did.
    pub time_over_limit_s: Option<f64>,
    /// Time the run stopped early, the body at rest beyond the limit (s), if it did.
    pub fallen_at_rest_s: Option<f64>,
    /// Static tip-over angle of the convex hull rolled about the weakest support edge (°).
    #[serde(deserialize_with = "crate::report::nan::f64")]
    pub static_tip_angle_deg: f64,
    /// The application's tip-over angle from report.json (°), if given.
    pub report_tip_angle_deg: Option<f64>,
    /// Largest recoverable initial tilt, minimum over the searched axes (°).
    #[serde(deserialize_with = "crate::report::nan::f64")]
    pub recoverable_tilt_deg: f64,
    /// `recoverable_tilt_deg − static_tip_angle_deg` (°).
    #[serde(deserialize_with = "crate::report::nan::f64")]
    pub recoverable_minus_static_deg: f64,
    /// `recoverable_tilt_deg − report_tip_angle_deg` (°), if the report gives one.
    pub recoverable_minus_report_deg: Option<f64>,
    pub search: Vec<AxisSearch>,
    /// Support edges not searched (beyond `search_axes`, the strongest ones).
    #[serde(default)]
    pub edges_not_searched: usize,
    /// Per searched axis: the recoverable tilt against the static tip-over angle.
    #[serde(default)]
    pub theory: Vec<TheoryCheck>,
    /// The smallest static tip-over angle against the required one.
    #[serde(default)]
    pub margin: Option<Margin>,
    /// Wall time of the run and the search (s).
    #[serde(deserialize_with = "crate::report::nan::f64")]
    pub wall_time_s: f64,
}

/// Result of the stand scenario on one body.
#[derive(Clone, Debug)]
pub struct StandRun {
    pub metrics: StandMetrics,
    /// The state the body was released in (main run).
    pub initial: InitialState,
    /// The weakest tip axis, about which the initial tilt is applied.
    pub weakest_axis: TipAxis,
    /// Columns `tilt_deg`, `com_height_mm`.
    pub trace: Trace,
}

/// The support of `body` in its file pose, each axis's tip-over angle the rolling one of the
/// body's convex hull about the axis's direction ([`rolling_tip_angle`], at rest within the
/// tilt limit): on a sharp edge it is the support polygon's atan(d_edge / (c_z − z_min)), on
/// a rounded rim the contact moves outwards as the body tilts and the angle is larger.
pub fn body_support(body: &SimBody, opts: &StandOptions) -> Support {
    // The edges of the support polygon of all surface vertices, as the stand application
    // does (a vertex within the tolerance of the lowest point touches the ground even when
    // it is not a vertex of the hull), give the directions.
    let mut sup = support(&body.surface.positions, body.mass.com, opts.support_tolerance_mm * MM, 8);
    let rest = opts.tilt_limit_deg.to_radians();
    for a in &mut sup.axes {
        // (A hull flat in the plane normal to the axis has no profile: the polygon's angle.)
        let rolled = rolling_tip_angle(&body.hull.positions, body.mass.com, a.direction, rest);
        if rolled.is_finite() {
            a.tip_angle = rolled;
        }
    }
    sup.axes.sort_by(|a, b| a.tip_angle.total_cmp(&b.tip_angle));
    sup
}

/// The pose that rests the body on z = 0 tilted by `angle` (rad) about `axis`
/// (body frame, on the support plane), lowest point raised by `clearance` (m).
pub fn tilted_pose(body: &SimBody, axis: &TipAxis, angle: f64, clearance: f64) -> BodyPose {
    let r = DQuat::from_axis_angle(axis.direction, angle);
    let pose = BodyPose::IDENTITY.rotated_about(r, axis.point);
    let low = body.lowest_z(pose.rotation, pose.translation);
    pose.translated(DVec3::new(0.0, 0.0, clearance - low))
}

/// Runs the stand scenario: release, then the recoverable-tilt search.
/// `report_tip_deg` is the application's tip-over angle, for comparison only.
pub fn run_stand(
    body: &SimBody,
    opts: &StandOptions,
    params: &SimParams,
    report_tip_deg: Option<f64>,
) -> Result<StandRun> {
    let start = std::time::Instant::now();
    let sup = body_support(body, opts);
    let weakest = sup.axes[0];
    let pose = tilted_pose(body, &weakest, opts.initial_tilt_deg.to_radians(), opts.release_height_mm * MM);
    let initial = InitialState::at_rest(pose);
    let mut world = World::new(body, initial, true, params)?;
    let steps = (opts.seconds / params.dt).round() as usize;
    let every = stride(params.dt, opts.sample_hz);
    let limit = opts.tilt_limit_deg;
    let window_start = opts.seconds - opts.settle_window_s;
    let mut trace = Trace::default();
    let (mut max_tilt, mut final_tilt, mut t_max) = (0.0f64, 0.0f64, 0.0);
    let mut over: Option<f64> = None;
    let record = |w: &World, trace: &mut Trace| {
        trace.push(w.time, &[("tilt_deg", w.tilt().to_degrees()), ("com_height_mm", w.com().z / MM)]);
    };
    record(&world, &mut trace);
    let (mut calm, mut stopped) = (0.0, None);
    for i in 1..=steps {
        world.step();
        let tilt = world.tilt().to_degrees();
        if tilt > max_tilt {
            max_tilt = tilt;
            t_max = world.time;
        }
        if world.time >= window_start {
            final_tilt = final_tilt.max(tilt);
        }
        if over.is_none() && tilt > limit {
            over = Some(world.time);
        }
        if i % every == 0 {
            record(&world, &mut trace);
        }
        // At rest beyond the limit: fallen for good (a resting body stays at rest). Stop,
        // since lying on its side is where the contact costs most and tells nothing.
        let b = world.body();
        if tilt > limit && b.angvel().length() < REST_ANGULAR_SPEED_RAD_S && b.linvel().length() < 1e-3 {
            calm += params.dt;
            if calm >= REST_TIME_S {
                if i % every != 0 {
                    record(&world, &mut trace);
                }
                final_tilt = tilt;
                stopped = Some(world.time);
                break;
            }
        } else {
            calm = 0.0;
        }
    }
    let settled = stopped.is_none() && final_tilt < limit && final_tilt.is_finite();
    let static_tip = weakest.tip_angle.to_degrees();
    let margin = Margin::new("tip_over_angle_deg", static_tip, opts.required_tip_angle_deg);
    let passed = settled && margin.passed;

    // Every axis (up to search_axes), split over two threads.
    let axes: Vec<TipAxis> = sup.axes.iter().take(opts.search_axes.max(1)).copied().collect();
    let half = axes.len().div_ceil(2);
    let (first, second) = axes.split_at(half);
    let search_all =
        |list: &[TipAxis]| list.iter().map(|a| search_axis(body, a, opts, params)).collect::<Result<Vec<_>>>();
    let (search, rest) = std::thread::scope(|scope| {
        let h = scope.spawn(|| search_all(second));
        let a = search_all(first);
        (a, h.join().unwrap_or_else(|_| Err(crate::error::KeelError::Solver("a tilt search panicked".into()))))
    });
    let mut search = search?;
    search.extend(rest?);
    // With the centre of mass outside the support polygon nothing holds the body on its base:
    // it falls from upright over its weakest edge (predicted 0), and tilted about another edge
    // it pivots on a corner, which no single-edge angle describes.
    let outside = weakest.tip_angle < 0.0;
    let floors = energy_floors(body, &axes, opts);
    let theory: Vec<TheoryCheck> = search
        .iter()
        .zip(&axes)
        .take(if outside { 1 } else { usize::MAX })
        .zip(&floors)
        .map(|((s, axis), floor)| {
            let d = s.direction;
            // A base flat only to the support tolerance pivots up to that spread higher or
            // lower than the polygon says: the angle moves by about spread / distance.
            let reach = (axis.inner_distance.powi(2) + (body.mass.com.z - sup.z_min).powi(2)).sqrt();
            let tolerance = opts.tip_angle_tolerance_deg + (sup.height_spread / reach).to_degrees();
            TheoryCheck::within(
                &format!("recoverable_tilt_deg about ({:.3}, {:.3}, {:.3}) through ({:.2}, {:.2}) mm", d[0], d[1], d[2], s.point_mm[0], s.point_mm[1]),
                floor.to_degrees(),
                s.static_tip_angle_deg.max(0.0),
                s.recoverable_tilt_deg,
                tolerance,
                format!(
                    "static tip-over angle of the convex hull rolled about this support edge's direction, the first barrier of the \
                     centre of mass's height (atan(d_edge / (c_z − z_min)) on a sharp edge; 0 when it falls from upright); \
                     from its energy floor when a direction within {FALL_SIDE_DEG}° of the edge's normal has a lower pass (released \
                     at rest lower than that pass, it cannot fall, and it may roll round to it before this barrier), \
                     tolerance {} ° plus the base's height spread {:.3} mm over the distance to the centre of mass; \
                     simulated: bisection on the tilt released at rest",
                    opts.tip_angle_tolerance_deg,
                    sup.height_spread / MM
                ),
            )
            .outside_theory(if !axis.foot_on_edge() && !outside {
                Some(format!(
                    "the centre of mass's foot lies {:.2} mm along an edge {:.2} mm long: tilted, the body turns about an end vertex",
                    axis.foot / MM,
                    axis.edge_length / MM
                ))
            } else {
                // The barrier counts as the tip only where the rest the roll reaches past it
                // is a rest of the body, or clearly fallen: from an edge or a vertex of a
                // rounded base within twice the tilt limit it rolls off sideways, as likely
                // back upright as on, which the roll about one axis does not describe.
                let hull = &body.hull.positions;
                let limit = opts.tilt_limit_deg.to_radians();
                let rolled = rolling_tip(hull, body.mass.com, axis.direction, limit);
                let near = |at: &f64| *at < 2.0 * limit;
                rolled.1.filter(near).filter(|&at| !rests_in_3d(hull, body.mass.com, axis.direction, at, 1e-9 * reach)).map(|at| {
                    format!(
                        "rolled past its barrier the body reaches, at {:.1}° (within twice the tilt limit), an edge or \
                         vertex of its hull and not a face holding its centre of mass: it rolls off it sideways, and no \
                         barrier about this axis alone decides the fall",
                        at.to_degrees()
                    )
                })
            })
        })
        .collect();
    let recoverable = search.iter().map(|s| s.recoverable_tilt_deg).fold(f64::INFINITY, f64::min);
    let recovery = if recoverable > 0.0 {
        format!("; recovers from tilts up to {recoverable:.1}° (static tip-over angle {static_tip:.1}°)")
    } else {
        format!(
            "; tipped the least bit about its weakest support edge it falls (static tip-over angle {static_tip:.1}°)"
        )
    };
    let verdict = if passed {
        format!("stands: tilt settles at {final_tilt:.1}° (limit {limit:.0}°){recovery}")
    } else if settled {
        format!(
            "stands, but too close to tipping: static tip-over angle {static_tip:.1}° is below the required {:.1}°{recovery}",
            opts.required_tip_angle_deg
        )
    } else {
        format!("falls over: tilt reaches {max_tilt:.0}° after {t_max:.1} s (limit {limit:.0}°){recovery}")
    };
    let metrics = StandMetrics {
        passed,
        verdict,
        final_tilt_deg: final_tilt,
        max_tilt_deg: max_tilt,
        time_over_limit_s: over,
        fallen_at_rest_s: stopped,
        static_tip_angle_deg: static_tip,
        report_tip_angle_deg: report_tip_deg,
        recoverable_tilt_deg: recoverable,
        recoverable_minus_static_deg: recoverable - static_tip.max(0.0),
        recoverable_minus_report_deg: report_tip_deg.map(|r| recoverable - r),
        edges_not_searched: sup.axes.len() - axes.len(),
        search,
        theory,
        margin: Some(margin),
        wall_time_s: start.elapsed().as_secs_f64(),
    };
    Ok(StandRun { metrics, initial, weakest_axis: weakest, trace })
}

/// Each axis's energy floor (rad, [`energy_floor`]): the pass it must cross to fall over
/// that edge is the lowest barrier height over the directions within [`FALL_SIDE_DEG`] of its
/// outward normal (a fall leaning that way counts as over this edge), sampled every degree
/// round the body and including the edge's own; on a sharp polygon the neighbours' barriers,
/// over corners, are higher and the floor is the barrier itself.
fn energy_floors(body: &SimBody, axes: &[TipAxis], opts: &StandOptions) -> Vec<f64> {
    let (hull, com) = (&body.hull.positions, body.mass.com);
    let rest = opts.tilt_limit_deg.to_radians();
    let pass = |dir: DVec3, barrier: f64| com_height(hull, com, dir, barrier.max(0.0));
    // (outward normal, barrier height) every degree.
    let round: Vec<(DVec3, f64)> = (0..360)
        .map(|k| {
            let phi = (k as f64).to_radians();
            let normal = DVec3::new(phi.cos(), phi.sin(), 0.0);
            let dir = DVec3::Z.cross(normal);
            (normal, pass(dir, rolling_tip_angle(hull, com, dir, rest)))
        })
        .collect();
    let cone = FALL_SIDE_DEG.to_radians().cos();
    axes.iter()
        .map(|a| {
            let normal = a.direction.cross(DVec3::Z);
            let own = pass(a.direction, a.tip_angle);
            let lowest = round.iter().filter(|(n, _)| n.dot(normal) >= cone).map(|&(_, h)| h).fold(own, f64::min);
            energy_floor(hull, com, a.direction, a.tip_angle, lowest)
        })
        .collect()
}

/// The search's fall criterion (°): a trial has fallen once its tilt exceeds the initial
/// tilt by this much (scene.json `search.fall_margin_deg`).
pub const FALL_MARGIN_DEG: f64 = 10.0;
/// A fall leaning within this angle (°) of a searched edge's outward normal is a fall over
/// that edge (scene.json `search.fall_side_deg`): on a rounded base the edges next to it, a
/// few degrees round the rim, are as weak, and a body tipped over one rolls on over them,
/// while a weaker edge elsewhere (across a corner of a polygon, or on the far side) lies
/// farther round.
pub const FALL_SIDE_DEG: f64 = 45.0;
/// A body turning slower than this (rad/s) is still (scene.json `search.rest_angular_speed_rad_s`).
pub const REST_ANGULAR_SPEED_RAD_S: f64 = 0.05;
/// A body still for this long (s) is at rest (scene.json `search.rest_time_s`).
pub const REST_TIME_S: f64 = 0.1;

/// Largest tilt tried by the search (°): beyond it the body lies on its side.
const MAX_SEARCH_TILT_DEG: f64 = 89.0;

/// Bisection on the initial tilt about `axis` for the largest tilt the body recovers from.
pub fn search_axis(body: &SimBody, axis: &TipAxis, opts: &StandOptions, params: &SimParams) -> Result<AxisSearch> {
    let mut trials = 0;
    let mut test = |deg: f64| -> Result<bool> {
        trials += 1;
        // Beyond an edge already, the body falls from upright; over which edge (or corner)
        // is then no part of the prediction, so any fall counts.
        recovers_about(body, axis, deg, opts, params, axis.tip_angle >= 0.0)
    };
    let guess = axis.tip_angle.to_degrees().clamp(0.0, MAX_SEARCH_TILT_DEG);
    // Bracket around the static angle first: a released body at rest tips exactly when its
    // centre of mass is past the axis, so the bracket usually holds and saves trials.
    let (mut lo, mut hi) = ((guess - 2.0).max(0.0), (guess + 2.0).min(MAX_SEARCH_TILT_DEG));
    let result = if !test(lo)? {
        if lo > 0.0 && test(0.0)? {
            hi = lo;
            lo = 0.0;
            None
        } else {
            Some(0.0)
        }
    } else if test(hi)? {
        if hi < MAX_SEARCH_TILT_DEG && !test(MAX_SEARCH_TILT_DEG)? {
            lo = hi;
            hi = MAX_SEARCH_TILT_DEG;
            None
        } else {
            Some(MAX_SEARCH_TILT_DEG)
        }
    } else {
        None
    };
    let recoverable = match result {
        Some(v) => v,
        None => {
            while hi - lo > opts.search_resolution_deg {
                let mid = 0.5 * (lo + hi);
                if test(mid)? {
                    lo = mid;
                } else {
                    hi = mid;
                }
            }
            lo
        }
    };
    Ok(AxisSearch {
        point_mm: (axis.point / MM).to_array(),
        direction: axis.direction.to_array(),
        static_tip_angle_deg: axis.tip_angle.to_degrees(),
        recoverable_tilt_deg: recoverable,
        trials,
    })
}

/// Whether the body, released at rest resting on the plane tilted by `deg` about `axis`,
/// recovers: it has fallen once the tilt exceeds the initial tilt by 10° (released at
/// rest below its barrier it can never swing higher than it started, energy only
/// dissipates, on any side, since `axis` is among the weakest); it has recovered when it is
/// back below the tilt limit and still, or when it has been back below the limit and the
/// trial ends without a fall (a body rocking on a rounded base may take long to come to
/// rest; one that is going to fall leaves an unstable balance within a few tenths of a
/// second, unless started within a hair of it, and then the answer is within the search
/// resolution either way).
pub fn recovers(body: &SimBody, axis: &TipAxis, deg: f64, opts: &StandOptions, params: &SimParams) -> Result<bool> {
    recovers_about(body, axis, deg, opts, params, false)
}

/// [`recovers`], or with `over_axis_only`, whether the body does not tip over `axis` itself:
/// a body that rocks back and falls over another edge (one weaker than `axis`) has not
/// tipped over `axis`, which is what the static tip-over angle about `axis` predicts. The
/// fall is over `axis` when it leans, as it passes the fall tilt, within [`FALL_SIDE_DEG`] of
/// the edge's outward normal (the horizontal direction of the body's z axis against the
/// normal to the axis's current direction): tipped over one edge of a rounded base, a body
/// rolls on along the rim over its neighbours, and that is a fall over `axis` too.
pub fn recovers_about(
    body: &SimBody,
    axis: &TipAxis,
    deg: f64,
    opts: &StandOptions,
    params: &SimParams,
    over_axis_only: bool,
) -> Result<bool> {
    let pose = tilted_pose(body, axis, deg.to_radians(), 0.0);
    let mut world = World::new(body, InitialState::at_rest(pose), true, params)?;
    let steps = (opts.search_seconds / params.dt).round() as usize;
    let fall = (deg + FALL_MARGIN_DEG).to_radians();
    let limit = opts.tilt_limit_deg.to_radians();
    let mut calm = 0.0;
    let mut came_back = deg <= opts.tilt_limit_deg;
    for _ in 0..steps {
        world.step();
        let tilt = world.tilt();
        if !tilt.is_finite() {
            return Ok(false);
        }
        if tilt > fall {
            if !over_axis_only {
                return Ok(false);
            }
            let r = world.pose().rotation;
            let e = (r * axis.direction).truncate().extend(0.0).normalize_or_zero();
            // A positive rotation about e leans the body's z axis towards e × z.
            let lean = (r * DVec3::Z).truncate().extend(0.0).normalize_or_zero();
            return Ok(lean.dot(e.cross(DVec3::Z)) < FALL_SIDE_DEG.to_radians().cos());
        }
        came_back |= tilt < limit;
        // Back upright from a tilt above the limit and still for 0.1 s: it has recovered.
        // (Started below the limit, only the full run can tell a slow fall from rest.)
        if deg > opts.tilt_limit_deg && tilt < limit && world.body().angvel().length() < REST_ANGULAR_SPEED_RAD_S {
            calm += params.dt;
            if calm >= REST_TIME_S {
                return Ok(true);
            }
        } else {
            calm = 0.0;
        }
    }
    Ok(came_back)
}
