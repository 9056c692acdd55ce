//! `keel validate`: runs the scenarios of a result directory on the solid and the carved
//! body and writes `validation.json` and `scene.json` (DESIGN.md §6).
//!
//! `validation.json` (lengths mm, angles °, times s, as the file names of the keys say):
//! ```text
//! {"mass_check": {"source": "outer.obj − interior.obj" | "hollow.stl",
//!                 "rows": [{"body": "before"|"after", "quantity", "relative_difference", "tolerance", "agrees"}]},
//!  "scenarios": [{
//!    "name": "stand" | "spin" | "float",
//!    "solid":  {"passed": bool, "verdict": str, ...metrics},
//!    "carved": {"passed": bool, "verdict": str, ...metrics},
//!    "traces": {"solid": {"t_s": [..], <column>: [..], ...}, "carved": {...}},
//!    "wall_time_s": f}]}
//! ```
//! Metrics: [`StandMetrics`] (final_tilt_deg, max_tilt_deg, time_over_limit_s,
//! static_tip_angle_deg, report_tip_angle_deg, recoverable_tilt_deg,
//! recoverable_minus_static_deg, search[{point_mm, direction, static_tip_angle_deg,
//! recoverable_tilt_deg, trials}], wall_time_s), [`SpinMetrics`] (rate_rad_s,
//! min_spin_rate_rad_s, report_min_spin_rate_rad_s, max_tilt_deg, final_tilt_deg,
//! time_over_limit_s, mean_precession_rad_s, expected_precession_rad_s, final_spin_rad_s,
//! min/max_com_height_mm, wall_time_s), [`FloatMetrics`] (final_heel_deg, final_trim_deg,
//! final_tilt_deg, settled_tilt_deg, final_draft_mm, design_draft_mm, draft_error,
//! draft_spread, settle_time_s, sank, hydrostatic_heel_deg/trim_deg/draft_mm,
//! gz{points[{heel_deg, gz_sim_mm, gz_hydro_mm}], max_relative_error, tolerance, passed},
//! wall_time_s). Trace columns: stand `tilt_deg`, `com_height_mm`; spin `tilt_deg`,
//! `precession_deg`, `com_height_mm`, `spin_rad_s`; float `heel_deg`, `trim_deg`, `draft_mm`.
//! Every kind also carries `theory` (rows `{quantity, predicted, lower_bound?, measured,
//! tolerance, agrees, theory, not_applicable?}`: [`TheoryCheck`]; with `lower_bound` the theory
//! is the range from it to `predicted`) and `margin` (`{name, value, required,
//! passed}`): spin `threshold_rate_rad_s` (bisection at half the step against the Lagrange
//! top) and `mean_precession_rad_s`, margin `rate_over_min_spin_rate`; stand one
//! `recoverable_tilt_deg about ...` row per support edge, `edges_not_searched`, margin
//! `tip_over_angle_deg`; float `rest_after_x_release_{heel_deg,trim_deg,draft_mm}`,
//! `rest_after_weakest_axis_release_*`, `period_weakest_axis_s`, `period_across_weakest_axis_s`,
//! `weakest_axis_release`, margin `gm_min_mm`. A carved body passes when its scenario passes
//! at its margin and every theory row inside its assumptions agrees.
//! Traces are sampled at 100 Hz and rounded to 6 decimals.
//!
//! `scene.json`: see [`Scene`].

use super::body::{RigidMass, SimBody, MM};
use super::float::{
    damping_for, design_draft, ends_at_rest, equilibrium_waterline, rest_seconds, run_float, still_moving,
    FloatMetrics, FloatOptions, Fluid, MAX_FLOAT_SECONDS,
};
use super::printed::{check_report, printed_bodies, MassCheck, PrintedBodies};
use super::report::{self, App, Report};
use super::scene::*;
use super::spin::{check_theory, contact_point, run_spin, top_figures, SpinMetrics, SpinOptions};
use super::stand::{
    run_stand, StandMetrics, StandOptions, FALL_MARGIN_DEG, FALL_SIDE_DEG, REST_ANGULAR_SPEED_RAD_S, REST_TIME_S,
};
use super::theory::TheoryCheck;
use super::trace::{round_to, Trace};
use super::world::SimParams;
use crate::error::{KeelError, Result};
use glam::DVec3;
use serde::{Deserialize, Serialize};
use std::path::Path;

/// A validation scenario.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Hash, Serialize, Deserialize)]
#[serde(rename_all = "lowercase")]
pub enum Scenario {
    Stand,
    Spin,
    Float,
}

impl Scenario {
    pub fn name(self) -> &'static str {
        match self {
            Scenario::Stand => "stand",
            Scenario::Spin => "spin",
            Scenario::Float => "float",
        }
    }

    /// The scenario that checks what an application designed (carve: standing).
    pub fn for_app(app: App) -> Scenario {
        match app {
            App::Float => Scenario::Float,
            App::Spin => Scenario::Spin,
            App::Stand | App::Carve => Scenario::Stand,
        }
    }
}

impl std::str::FromStr for Scenario {
    type Err = KeelError;
    fn from_str(s: &str) -> Result<Scenario> {
        match s {
            "stand" => Ok(Scenario::Stand),
            "spin" => Ok(Scenario::Spin),
            "float" => Ok(Scenario::Float),
            _ => Err(KeelError::InvalidArgument(format!("unknown scenario '{s}' (expected stand, spin or float)"))),
        }
    }
}

/// The float scenario's buoyancy force field, in words (scene.json's `buoyancy_rule`).
pub const BUOYANCY_RULE: &str = "each step: force rho_f*g*V up at the centre of buoyancy of the outer surface below z = waterline_z (exact clipped-triangle moments), plus force -linear_damping*v_com and torque -angular_damping*omega (world frame, about the centre of mass)";

/// Options of [`validate_dir`]; the CLI fills them.
#[derive(Clone, Debug, Default, PartialEq)]
pub struct ValidateOptions {
    /// Scenarios to run (default, when empty: the one matching the report's application).
    pub scenarios: Vec<Scenario>,
    /// Overrides the duration of every scenario's main run (s).
    pub seconds: Option<f64>,
    /// Overrides the spin rate (rad/s).
    pub spin_rate_rad_s: Option<f64>,
    pub params: SimParams,
    pub stand: StandOptions,
    pub spin: SpinOptions,
    pub float: FloatOptions,
}

/// Metrics of one body in one scenario; every kind carries `passed` and `verdict`.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
#[serde(untagged)]
pub enum Outcome {
    Stand(StandMetrics),
    Spin(SpinMetrics),
    Float(FloatMetrics),
}

impl Outcome {
    pub fn passed(&self) -> bool {
        match self {
            Outcome::Stand(m) => m.passed,
            Outcome::Spin(m) => m.passed,
            Outcome::Float(m) => m.passed,
        }
    }

    pub fn verdict(&self) -> &str {
        match self {
            Outcome::Stand(m) => &m.verdict,
            Outcome::Spin(m) => &m.verdict,
            Outcome::Float(m) => &m.verdict,
        }
    }

    /// Whether the simulation agrees with the theory wherever it is checked (every
    /// [`TheoryCheck`] of the scenario, and the float scenario's GZ test).
    pub fn consistent(&self) -> bool {
        self.theory().iter().all(|c| c.holds())
            && match self {
                Outcome::Float(m) => m.gz.as_ref().is_none_or(|g| g.passed),
                _ => true,
            }
    }

    /// The margin the scenario's verdict is given at, when it has one.
    pub fn margin(&self) -> Option<&super::theory::Margin> {
        match self {
            Outcome::Stand(m) => m.margin.as_ref(),
            Outcome::Spin(m) => m.margin.as_ref(),
            Outcome::Float(m) => m.margin.as_ref(),
        }
    }

    /// The scenario's theory checks.
    pub fn theory(&self) -> &[TheoryCheck] {
        match self {
            Outcome::Stand(m) => &m.theory,
            Outcome::Spin(m) => &m.theory,
            Outcome::Float(m) => &m.theory,
        }
    }
}

#[derive(Clone, Debug, Default, PartialEq, Serialize, Deserialize)]
pub struct Traces {
    pub solid: Trace,
    pub carved: Trace,
}

#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
pub struct ScenarioReport {
    pub name: Scenario,
    pub solid: Outcome,
    pub carved: Outcome,
    /// Traces sampled at the scenario's rate; column names carry their units.
    pub traces: Traces,
    /// Wall time of the scenario, both bodies (s).
    #[serde(deserialize_with = "crate::report::nan::f64")]
    pub wall_time_s: f64,
}

/// Contents of `validation.json`.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
pub struct ValidationReport {
    /// How the simulated mass properties were obtained from the printed meshes and how
    /// they compare with report.json (absent when [`validate`] is called directly).
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub mass_check: Option<MassCheck>,
    pub scenarios: Vec<ScenarioReport>,
}

impl ValidationReport {
    /// Whether the carved body passes every scenario run, with the simulation consistent
    /// with the hydrostatics (exit status 0 of `keel validate`; 4 otherwise).
    pub fn carved_passed(&self) -> bool {
        !self.scenarios.is_empty() && self.scenarios.iter().all(|s| s.carved.passed() && s.carved.consistent())
    }

    /// One line per scenario and body, for the terminal.
    pub fn summary(&self) -> String {
        let mut out = String::new();
        for s in &self.scenarios {
            for (which, o) in [("solid", &s.solid), ("carved", &s.carved)] {
                out += &format!("{}: {which} {}\n", s.name.name(), o.verdict());
                if let Some(m) = o.margin() {
                    let note = m.note.as_ref().map_or(String::new(), |n| format!(" ({n})"));
                    out += &format!(
                        "  margin {}: {:.4} (required {:.4}): {}{note}\n",
                        m.name,
                        m.value,
                        m.required,
                        if m.passed { "met" } else { "MISSED" }
                    );
                }
                for c in o.theory() {
                    let range = c.lower_bound.map_or(String::new(), |l| format!(" (range from {l:.4})"));
                    out += &format!(
                        "  {}: predicted {:.4}{range}, measured {:.4}, tolerance {:.4}: {}\n",
                        c.quantity,
                        c.predicted,
                        c.measured,
                        c.tolerance,
                        match (&c.not_applicable, c.agrees) {
                            (Some(why), _) => format!("outside the theory ({why})"),
                            (None, true) => "agrees".into(),
                            (None, false) => "DISAGREES".into(),
                        }
                    );
                }
            }
        }
        out
    }
}

/// The float's promise against its simulation: a result of `keel float` was carved to float
/// level at its design waterline, so the carved body's simulated rest must be level within the
/// goal's limit (report.json's `free_floating_heel_or_trim_deg`) and at the design draft
/// within what the goal's volume limit allows (δT = δV / A_wp at the design waterplane), what
/// its measured tilt moves its lowest point by (its horizontal reach × sin tilt), and the rest
/// rows' own tolerance. The rest rows check the simulation against the free equilibrium of the
/// same body; these check it against what was asked.
fn design_rows(m: &mut FloatMetrics, carved: &SimBody, report: &Report, fluid: Fluid, draft: f64) {
    use super::float::{REST_ANGLE_TOLERANCE_DEG, REST_DRAFT_TOLERANCE_MM};
    if m.sank {
        return;
    }
    let limit =
        |q: &str| report.goal.criteria.iter().find(|c| c.quantity == q).map(|c| c.limit).filter(|l| l.is_finite());
    let level = limit("free_floating_heel_or_trim_deg").unwrap_or(0.0);
    let why = "the design pose of `keel float`: level, the waterline at the draft asked (the goal's limits)";
    for (q, measured) in [("design_heel_deg", m.final_heel_deg), ("design_trim_deg", m.final_trim_deg)] {
        m.theory.push(TheoryCheck::new(q, 0.0, measured, level + REST_ANGLE_TOLERANCE_DEG, why));
    }
    let Some(measured) = m.final_draft_mm else { return };
    let mesh = carved.surface_mm();
    let com = carved.mass.com / MM;
    let Ok(h) = crate::hydro::hydrostatics_at(&mesh, fluid.waterline_z / MM, com, fluid.density) else {
        m.theory.push(TheoryCheck::new(
            "design_draft_mm",
            f64::NAN,
            measured,
            0.0,
            "no hydrostatics at the design waterline",
        ));
        return;
    };
    let volume = limit("volume_rel_error").unwrap_or(0.0) * h.displaced_volume / h.waterplane.area.max(1e-300);
    let reach = mesh.positions.iter().map(|p| (p.truncate() - com.truncate()).length()).fold(0.0, f64::max);
    let tilt = m.final_heel_deg.abs().max(m.final_trim_deg.abs()).to_radians();
    let tolerance = REST_DRAFT_TOLERANCE_MM + volume + reach * tilt.sin();
    m.theory.push(TheoryCheck::new("design_draft_mm", draft / MM, measured, tolerance, why));
}

/// The default rate of the spin scenario (rad/s): between the carved and the solid top's
/// minimal rates (their geometric mean) when the solid's is higher, so that the carved top
/// spins and the solid one falls; otherwise `rate_factor` × the carved top's.
pub fn default_spin_rate(opts: &SpinOptions, carved_min: f64, solid_min: f64) -> f64 {
    if solid_min > carved_min && carved_min > 0.0 {
        (carved_min * solid_min).sqrt()
    } else {
        opts.rate_factor * carved_min
    }
}

/// The solid and the carved body as printed, on their outer surface.
pub fn bodies_of(printed: &PrintedBodies) -> Result<(SimBody, SimBody)> {
    let mass = |p: &crate::mass::MassProperties, which: &str| {
        RigidMass::from_properties(p)
            .map_err(|e| KeelError::InvalidArgument(format!("{which} body of {}: {e}", printed.source)))
    };
    Ok((
        SimBody::new(&printed.outer, mass(&printed.solid, "solid (before)")?)?,
        SimBody::new(&printed.outer, mass(&printed.carved, "carved (after)")?)?,
    ))
}

/// Runs the scenarios on the printed bodies of the result described by `report` (mass
/// properties from the meshes; the outer surface in mm, file pose). `mesh_path` is
/// recorded in the scene. Returns the report and the scene.
pub fn validate(
    report: &Report,
    printed: &PrintedBodies,
    mesh_path: &str,
    opts: &ValidateOptions,
) -> Result<(ValidationReport, Scene)> {
    let outer_mm = &printed.outer;
    if let Some(s) = opts.seconds {
        if !(s.is_finite() && s > 0.0) {
            return Err(KeelError::InvalidArgument(format!("--seconds must be positive, got {s}")));
        }
    }
    let (solid, carved) = bodies_of(printed)?;
    let params = &opts.params;
    let mut scenarios_to_run: Vec<Scenario> = Vec::new();
    let wanted = if opts.scenarios.is_empty() { vec![Scenario::for_app(report.app)] } else { opts.scenarios.clone() };
    for s in wanted {
        if !scenarios_to_run.contains(&s) {
            scenarios_to_run.push(s);
        }
    }
    let mut scenarios = Vec::new();
    let mut scene_scenarios = Vec::new();
    for sc in scenarios_to_run {
        let start = std::time::Instant::now();
        let (solid_out, carved_out, traces, scene) = match sc {
            Scenario::Stand => {
                let mut o = opts.stand.clone();
                // The support is the one the stand application carved for.
                if let Some(t) = report.input.contact_tolerance_mm {
                    o.support_tolerance_mm = t;
                }
                if let Some(s) = opts.seconds {
                    o.seconds = s;
                    o.settle_window_s = o.settle_window_s.min(0.5 * s);
                }
                let a = run_stand(&solid, &o, params, report::tip_over_angle_deg(&report.before))?;
                let b = run_stand(&carved, &o, params, report::tip_over_angle_deg(&report.after))?;
                let axis = |r: &super::stand::StandRun| SceneTipAxis {
                    direction: r.weakest_axis.direction.to_array(),
                    point_m: r.weakest_axis.point.to_array(),
                    static_tip_angle_deg: r.weakest_axis.tip_angle.to_degrees(),
                };
                let parameters = SceneParameters::Stand(StandParameters {
                    initial_tilt_deg: o.initial_tilt_deg,
                    release_height_m: o.release_height_mm * MM,
                    sample_hz: o.sample_hz,
                    search: StandSearch {
                        fall_margin_deg: FALL_MARGIN_DEG,
                        fall_side_deg: FALL_SIDE_DEG,
                        resolution_deg: o.search_resolution_deg,
                        rest_angular_speed_rad_s: REST_ANGULAR_SPEED_RAD_S,
                        rest_time_s: REST_TIME_S,
                        trial_seconds: o.search_seconds,
                    },
                    settle_window_s: o.settle_window_s,
                    tilt_limit_deg: o.tilt_limit_deg,
                    tip_axis: TipAxes { carved: axis(&b), solid: axis(&a) },
                });
                let scene = (o.seconds, params.dt, true, initial_pair(&a.initial, &b.initial), parameters);
                (
                    Outcome::Stand(a.metrics),
                    Outcome::Stand(b.metrics),
                    Traces { solid: a.trace, carved: b.trace },
                    scene,
                )
            }
            Scenario::Spin => {
                let mut o = opts.spin.clone();
                if let Some(s) = opts.seconds {
                    o.seconds = s;
                }
                let contact = contact_point(&carved, report.input.contact_mm.map(|c| DVec3::from_array(c) * MM), 1e-6);
                let carved_min = top_figures(&carved, contact, params.gravity).min_spin_rate_rad_s;
                let solid_min = top_figures(&solid, contact, params.gravity).min_spin_rate_rad_s;
                let given = opts.spin_rate_rad_s.or(o.rate_rad_s);
                let rate = given.unwrap_or_else(|| default_spin_rate(&o, carved_min, solid_min));
                if !(rate.is_finite() && rate > 0.0) {
                    return Err(KeelError::InvalidArgument(format!(
                        "no usable spin rate ({rate} rad/s): give one, or a carved body whose centre of mass is above its contact"
                    )));
                }
                // The two bodies' runs and threshold searches are independent: one thread each.
                let run_one = |body: &SimBody, report_min: Option<f64>| -> Result<super::spin::SpinRun> {
                    let mut r = run_spin(body, contact, rate, &o, params, report_min)?;
                    check_theory(&mut r, body, contact, &o, params)?;
                    Ok(r)
                };
                let (a, b) = std::thread::scope(|scope| {
                    let h = scope.spawn(|| run_one(&solid, report::min_spin_rate_rad_s(&report.before)));
                    let b = run_one(&carved, report::min_spin_rate_rad_s(&report.after));
                    (h.join().unwrap_or_else(|_| Err(KeelError::Solver("the solid top's run panicked".into()))), b)
                });
                let (mut a, mut b) = (a?, b?);
                if given.is_none() {
                    let note = format!(
                        "the rate {rate:.1} rad/s was chosen from the two bodies' minimal rates (solid {solid_min:.1}, \
                         carved {carved_min:.1} rad/s), so this margin holds, or fails, by construction; the simulated \
                         tilt and the threshold rate found by bisection are the checks"
                    );
                    for m in [&mut a.metrics.margin, &mut b.metrics.margin].into_iter().flatten() {
                        m.note = Some(note.clone());
                    }
                }
                let parameters = SceneParameters::Spin(SpinParameters {
                    contact_point_m: contact.to_array(),
                    initial_tilt_deg: o.initial_tilt_deg,
                    rate_rad_s: rate,
                    sample_hz: o.sample_hz,
                    tilt_limit_deg: o.tilt_limit_deg,
                });
                let scene = (o.seconds, params.dt, true, initial_pair(&a.initial, &b.initial), parameters);
                (Outcome::Spin(a.metrics), Outcome::Spin(b.metrics), Traces { solid: a.trace, carved: b.trace }, scene)
            }
            Scenario::Float => {
                let mut o = opts.float.clone();
                if let Some(s) = opts.seconds {
                    o.seconds = s;
                    o.settle_window_s = o.settle_window_s.min(0.5 * s);
                }
                let density = report::fluid_density(report);
                // Without a design waterline (a result of another application), the carved
                // body's own upright heave equilibrium; if even the carved body sinks, the
                // waterline over its top, and the run shows it sinking.
                let waterline = match report::waterline_z_mm(report) {
                    Some(z) => z * MM,
                    None => match equilibrium_waterline(&carved, density) {
                        Ok(z) => z,
                        Err(KeelError::Infeasible(_)) => {
                            carved.surface.positions.iter().map(|p| p.z).fold(f64::NEG_INFINITY, f64::max)
                        }
                        Err(e) => return Err(e),
                    },
                };
                let draft = design_draft(&carved, waterline);
                let (lin, ang) = damping_for(&carved, density, waterline, params.gravity, o.damping_ratio)?;
                let fluid = Fluid { density, waterline_z: waterline, linear_damping: lin, angular_damping: ang };
                let run_one = |body: &SimBody, o: &FloatOptions| -> Result<super::float::FloatRun> {
                    let mut r = run_float(body, fluid, draft, o, params)?;
                    super::float::check_theory(&mut r, body, fluid, o, params)?;
                    Ok(r)
                };
                let run_pair = |o: &FloatOptions| {
                    let (a, b) = std::thread::scope(|scope| {
                        let h = scope.spawn(|| run_one(&solid, o));
                        let b = run_one(&carved, o);
                        (
                            h.join().unwrap_or_else(|_| {
                                Err(KeelError::Solver("the solid body's float run panicked".into()))
                            }),
                            b,
                        )
                    });
                    Ok::<_, KeelError>((a?, b?))
                };
                let (mut a, mut b) = run_pair(&o)?;
                // A carved body still moving at the end (little freeboard: under at its release,
                // rising slowly; or a creeping roll) is run again, both bodies, for as long as it
                // takes to come to rest, unless the duration was given.
                if opts.seconds.is_none() && still_moving(&b, &carved, fluid, o.settle_window_s) {
                    let nominal = o.seconds;
                    let t = rest_seconds(&carved, fluid, &o, params, MAX_FLOAT_SECONDS)?;
                    if t > nominal {
                        o.seconds = t;
                        (a, b) = run_pair(&o)?;
                        let rested = if ends_at_rest(&b.trace, o.settle_window_s) {
                            "until at rest"
                        } else {
                            "the longest run, still not at rest"
                        };
                        b.metrics.verdict = format!(
                            "{}; run for {t:.0} s, {rested} (still moving at {nominal:.0} s)",
                            b.metrics.verdict
                        );
                    }
                }
                if report::waterline_z_mm(report).is_some() {
                    design_rows(&mut b.metrics, &carved, report, fluid, draft);
                }
                let parameters = SceneParameters::Float(FloatParameters {
                    buoyancy_rule: BUOYANCY_RULE.into(),
                    damping_ratio: o.damping_ratio,
                    design_draft_m: draft,
                    draft_tolerance: o.draft_tolerance,
                    fluid,
                    gz_angles_deg: o.gz_angles_deg.clone(),
                    gz_tolerance: o.gz_tolerance,
                    initial_heel_deg: o.initial_heel_deg,
                    level_limit_deg: o.level_limit_deg,
                    sample_hz: o.sample_hz,
                    settle_window_s: o.settle_window_s,
                });
                let scene = (o.seconds, o.timestep_s, false, initial_pair(&a.initial, &b.initial), parameters);
                (
                    Outcome::Float(a.metrics),
                    Outcome::Float(b.metrics),
                    Traces { solid: a.trace, carved: b.trace },
                    scene,
                )
            }
        };
        let (duration_s, timestep_s, ground, initial, parameters) = scene;
        scene_scenarios.push(SceneScenario {
            name: sc.name().into(),
            duration_s,
            timestep_s,
            ground,
            initial,
            parameters,
            rapier: SceneRapier { carved: carved_out.clone(), solid: solid_out.clone() },
        });
        scenarios.push(ScenarioReport {
            name: sc,
            solid: solid_out,
            carved: carved_out,
            traces: round_traces(traces),
            wall_time_s: start.elapsed().as_secs_f64(),
        });
    }
    let scene = Scene {
        format: "keel-scene".into(),
        version: SCENE_VERSION,
        units: Units::default(),
        gravity_m_s2: params.gravity,
        timestep_s: params.dt,
        engine: EngineInfo {
            name: "rapier3d-f64".into(),
            version: "0.36.1".into(),
            params: params.clone(),
            pose_convention: "world = R(quaternion) * body + position; body frame = mesh file frame scaled to metres"
                .into(),
        },
        mesh: SceneMesh {
            path: mesh_path.into(),
            scale_to_m: MM,
            vertices: outer_mm.vertex_count(),
            triangles: outer_mm.triangle_count(),
            volume_m3: solid.surface.signed_volume(),
            contact_shape: serde_json::to_value(params.contact)
                .ok()
                .and_then(|v| v.as_str().map(str::to_string))
                .unwrap_or_default(),
        },
        ground: Ground { plane_z_m: 0.0, friction: params.friction, restitution: params.restitution },
        bodies: SceneBodies { solid: (&solid.mass).into(), carved: (&carved.mass).into() },
        scenarios: scene_scenarios,
    };
    Ok((ValidationReport { mass_check: None, scenarios }, scene))
}

/// Traces are for plots: six significant digits after the point are plenty.
fn round_traces(mut t: Traces) -> Traces {
    for tr in [&mut t.solid, &mut t.carved] {
        for v in tr.t_s.iter_mut() {
            *v = round_to(*v, 6);
        }
        for col in tr.series.values_mut() {
            for v in col.iter_mut() {
                *v = round_to(*v, 6);
            }
        }
    }
    t
}

/// Reads `dir/report.json` and the outer mesh, runs the scenarios, and writes
/// `dir/validation.json` and `dir/scene.json` (each to a temporary name, then renamed;
/// nothing is written when anything fails before). Returns the report.
/// The two bodies' initial states as scene.json records them.
fn initial_pair(solid: &super::world::InitialState, carved: &super::world::InitialState) -> SceneInitial {
    SceneInitial { solid: solid.into(), carved: carved.into() }
}

pub fn validate_dir(dir: &Path, opts: &ValidateOptions) -> Result<ValidationReport> {
    let report = report::read(&dir.join("report.json"))?;
    // The results go beside the report: a directory that cannot take them is found before
    // the simulations, not after.
    let probe = dir.join(format!(".keel-validate-{}.probe", std::process::id()));
    std::fs::write(&probe, b"").map_err(|e| KeelError::Output {
        path: dir.join("validation.json"),
        reason: format!("{e} (the result directory must be writable)"),
    })?;
    let _ = std::fs::remove_file(&probe);
    let printed = printed_bodies(dir, &report)?;
    let mass_check = check_report(&printed, &report)?;
    let (mut validation, scene) = validate(&report, &printed, &report.outer_mesh, opts)?;
    validation.mass_check = Some(mass_check);
    let encode = |v: &dyn erased::Json, name: &str| -> Result<Vec<u8>> {
        v.to_json().map_err(|e| KeelError::InvalidArgument(format!("cannot encode {name}: {e}")))
    };
    let files =
        [("validation.json", encode(&validation, "validation.json")?), ("scene.json", encode(&scene, "scene.json")?)];
    let mut temps = Vec::new();
    for (name, bytes) in &files {
        let tmp = dir.join(format!(".{name}.tmp"));
        if let Err(source) = std::fs::write(&tmp, bytes) {
            for t in &temps {
                let _ = std::fs::remove_file(t);
            }
            let _ = std::fs::remove_file(&tmp);
            return Err(KeelError::Output { path: dir.join(name), reason: source.to_string() });
        }
        temps.push(tmp);
    }
    for ((name, _), tmp) in files.iter().zip(&temps) {
        let path = dir.join(name);
        std::fs::rename(tmp, &path).map_err(|source| KeelError::Output { path, reason: source.to_string() })?;
    }
    Ok(validation)
}

mod erased {
    /// Pretty JSON of anything serialisable, behind a trait object.
    pub trait Json {
        fn to_json(&self) -> serde_json::Result<Vec<u8>>;
    }
    impl<T: serde::Serialize> Json for T {
        fn to_json(&self) -> serde_json::Result<Vec<u8>> {
            let mut v = serde_json::to_vec_pretty(self)?;
            v.push(b'\n');
            Ok(v)
        }
    }
}
