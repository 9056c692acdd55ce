//! Algorithm 1 of the paper: per iteration, the LP of Eq. 17 for a normal velocity,
//! an advance of the void's surface, and the step control of §3.4.

use super::lp::{self, LpBackend, Row, RowKind};
use super::objectives::{evaluate, Expr};
use super::weights::{smoothness_gradient, vertex_weights};
use crate::error::{KeelError, Result};
use crate::mass::Moments;
use crate::mesh::TriMesh;
use crate::track::{TrackParams, Tracker, WallState};
use glam::DVec3;
use serde::{Deserialize, Serialize};
use std::sync::Arc;
use std::time::Instant;

/// Relative margin over m that Eq. 22's bound aims at (7.5 µm at a 1.5 mm wall): more than the
/// second-order miss of a linearised step, so that the face pass has nothing to lift after
/// an ordinary iteration.
const LP_WALL_MARGIN: f64 = 5e-3;

/// Where the polish stops: every kept quantity within this of its target, relative to
/// `max(|target|, u0)` (a centre of mass within 3e-8 mm of the axis at u0 = 0.3 mm, some
/// 10⁵ times inside the goals' limits). Closer than that, each round's wall pass moves the
/// vertices by as much as the round corrects, and the rounds fail while the LP, relaxed
/// with so small a box, takes longest: at 16 000 void vertices the teapot's last five
/// rounds took 3.4 s to go from 8.5e-8 to 1.7e-8.
pub const POLISH_TOLERANCE: f64 = 1e-7;
/// The polish ends after this many dropped rounds in a row ([`Carver::polish`]), as a step
/// ends after as many halvings of its limit that fail.
pub const POLISH_DROPS: usize = 4;

/// Options of the optimizer loop; the CLI fills these, it does not redefine them.
#[derive(Clone, Debug)]
pub struct OptimizerOptions {
    /// Initial step limit `u0` (mm); `None` = D/500 with D the model's bbox diagonal (§3.4).
    pub initial_step: Option<f64>,
    /// Stop when the step limit falls below this fraction of `u0` (default 1/8, §3.4).
    pub min_step_fraction: f64,
    /// After an accepted iteration that gained at least half the decrease of J its LP
    /// predicted, double a halved step limit again, up to `u0` (default on). The paper's
    /// §3.4 only halves: one iteration a topology change spoils then slows, or ends, the
    /// rest of the step.
    pub step_recovery: bool,
    /// With `step_recovery`, the limit also grows past u0 after such an iteration, up to this
    /// multiple of u0 (default 4) but not past half the void's target edge length, and never
    /// below u0. 1 keeps the paper's cap at u0. Where a step crawls at its limit (a void's
    /// floor rising through the whole height of the model, a tilt turned a little at a time)
    /// it takes half the iterations at 2 u0; at the default 4, half an edge is the usual
    /// cap, and the elephant's and the teapot's spin took a third fewer iterations than at 2.
    pub max_step_growth: f64,
    /// Where an attempt's topology change raised J, hold the void back (no outward motion
    /// within three edge lengths of where the change was called for) for the rest of the
    /// step, and try the same step limit again (default on). Otherwise a change the
    /// objective does not want blocks the whole step: every longer step makes it again.
    pub hold_changes: bool,
    /// Before advancing, halve the step limit as a rejection would where J, evaluated exactly
    /// at the moments the LP's step gives to first order (Eq. 49), is above its value now
    /// (default on): near the minimum of a quadratic J (a centre of mass brought onto an axis)
    /// the LP's step crosses it, and §3.4 would advance, re-mesh and reject it. Only where
    /// the LP met the kept equalities (a relaxed LP is judged by them, not by J).
    pub screen_steps: bool,
    /// In a step with [`Step::reach`] quantities, aim each LP step straight at their targets,
    /// no farther than them, where that promises a J no higher than Eq. 17's step, and end the
    /// step once its first-order model cannot tell its progress from the re-meshing's noise
    /// ([`StopReason::AtNoise`]) (default on). The paper's steepest descent in the step box
    /// moves those quantities across the way to their targets as much as along it: near the
    /// targets the step then gains little, and the stand's Step 1 crawled to them at the
    /// smallest step limit.
    pub aim_steps: bool,
    /// Stop when the relative change of J falls below this (default 1e-5, §5).
    pub rel_tolerance: f64,
    /// End a step whose J has not gone below its best for this many iterations, on the void
    /// of that best (default 20; 0 = never). Only iterations whose LP met the kept
    /// equalities set a best. Near a step's optimum the kept equalities' drift can make J
    /// cycle: a run at full step limit lowers J and lets the kept quantities drift, the
    /// step limit halves to where the LP cannot correct the drift, and the relaxed LP's
    /// correction raises J again. Neither the change test nor the step limit ends that.
    pub stall_iterations: usize,
    /// Iteration cap per step (default 300).
    pub max_iterations: usize,
    /// Weight of the smoothness energy of Eqs. 23-24, relative to the objective: the gradient
    /// of |Lx|² is scaled to the largest entry of J's own before it is weighted (default 0).
    pub smooth_weight: f64,
    /// LP backend (default microlp).
    pub backend: LpBackend,
    /// Check the tracker's invariants after every accepted iteration
    /// (default: on in debug builds).
    pub check_invariants: bool,
    /// Told of every step's start, accepted iterations and end (default: none); the `keel`
    /// binary draws progress bars from it.
    pub progress: Option<Arc<dyn Progress>>,
}

/// An observer of the optimizer's progress, one step at a time.
pub trait Progress: Send + Sync + std::fmt::Debug {
    /// A step named `name` begins, with at most `max_iterations` iterations; the returned
    /// observer follows it to its end.
    fn start_step(&self, name: &str, max_iterations: usize) -> Box<dyn StepProgress>;
}

/// Follows one optimization step.
pub trait StepProgress {
    /// An iteration was accepted: `iterations` so far, the objective `objective` after it and
    /// the step limit `step_limit` (mm).
    fn iteration(&self, iterations: usize, objective: f64, step_limit: f64);
    /// The step ended with objective `objective`, for the reason `stop`.
    fn finish(self: Box<Self>, objective: f64, stop: StopReason);
}

impl Default for OptimizerOptions {
    fn default() -> Self {
        OptimizerOptions {
            initial_step: None,
            min_step_fraction: 1.0 / 8.0,
            step_recovery: true,
            max_step_growth: 4.0,
            hold_changes: true,
            screen_steps: true,
            aim_steps: true,
            rel_tolerance: 1e-5,
            stall_iterations: 20,
            max_iterations: 300,
            smooth_weight: 0.0,
            backend: LpBackend::default(),
            check_invariants: cfg!(debug_assertions),
            progress: None,
        }
    }
}

/// A quantity kept at a target value by a compensated equality (Eqs. 30, 33, 37, 41-42):
/// each iteration asks for the change `target − value`, so drift is driven back to zero.
#[derive(Clone)]
pub struct Keep {
    pub name: String,
    pub quantity: Expr,
    pub target: f64,
}

/// One step of an application: an objective to minimise and quantities to keep.
#[derive(Clone)]
pub struct Step {
    pub name: String,
    pub objective: Expr,
    pub keep: Vec<Keep>,
    /// Stop the step once J is at or below this value (e.g. a volume error of zero).
    pub goal: Option<f64>,
    /// Magnitude below which J counts as zero in the relative-change test (|ΔJ| / max(|J|,
    /// scale) < ε): a height measured from the frame's origin can be near zero (0 = none).
    pub scale: f64,
    /// At most three quantities whose targets, all met, bring J to its minimum (J a squared
    /// distance to them, as in the applications' first steps), at which its steps are aimed
    /// ([`OptimizerOptions::aim_steps`]). Empty: none.
    pub reach: Vec<Keep>,
}

/// One line of trace.json.
#[derive(Clone, Debug, Serialize)]
pub struct IterationRecord {
    pub step: String,
    pub iteration: usize,
    pub objective: f64,
    pub delta_objective: f64,
    pub step_limit_mm: f64,
    pub accepted: bool,
    pub lp_relaxed: bool,
    /// The attempt's step was aimed at the step's targets ([`OptimizerOptions::aim_steps`]),
    /// not Eq. 17's.
    pub aimed: bool,
    /// The tracker could not resolve this attempt's contacts; it was rejected.
    pub tracking_failed: bool,
    pub void_vertices: usize,
    /// Connected components of the void after the advance.
    pub void_components: usize,
    /// Topology changes (re-extractions from the implicit function) during the advance.
    pub reextractions: usize,
    /// Of these, the ones made locally, and the local ones redone globally.
    pub local_reextractions: usize,
    pub local_fallbacks: usize,
    /// Void components the advance removed (vanished pockets).
    pub components_removed: usize,
    /// Vertex moves of the tracker's face-level wall projection during the advance.
    pub face_projections: usize,
    pub lp_seconds: f64,
    pub tracking_seconds: f64,
    pub distance_seconds: f64,
    pub wall_seconds: f64,
    /// Parts of `tracking_seconds` (the advance's own clocks, [`crate::track::AdvanceStats`]):
    /// re-meshing (after the move and after topology changes), the wall passes on vertices
    /// and faces, the contact search, and the topology changes' extraction and stitching.
    pub remesh_seconds: f64,
    pub wall_pass_seconds: f64,
    pub contacts_seconds: f64,
    pub reextract_seconds: f64,
}

/// Why a step ended.
#[derive(Clone, Copy, Debug, Serialize, Deserialize, PartialEq, Eq)]
#[serde(rename_all = "snake_case")]
pub enum StopReason {
    Converged,
    StepTooSmall,
    GoalReached,
    IterationCap,
    /// J did not go below its best for [`OptimizerOptions::stall_iterations`] iterations;
    /// the step ended on the void of that best.
    Stalled,
    /// An aimed step ([`OptimizerOptions::aim_steps`]) came as near its targets as its
    /// first-order model can tell: an advance without a topology change gained less than half
    /// the decrease of J the model promised (the re-meshing's and the wall's noise), or the
    /// model, aimed at the targets and reaching them, still promised less than half of J. The
    /// kept equalities of the steps after it, and the polish, go the rest of the way.
    AtNoise,
}

/// What a step did (report.json's `steps` entries).
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
pub struct StepSummary {
    pub name: String,
    pub iterations: usize,
    pub seconds: f64,
    pub objective_start: f64,
    pub objective_end: f64,
    pub stop: StopReason,
    /// Attempts whose step limit was halved before advancing, J rising at the moments their
    /// LP's step gives to first order ([`OptimizerOptions::screen_steps`]).
    #[serde(default)]
    pub screened: usize,
}

/// The carving state: the outer surface's moments, the tracker and the current void.
pub struct Carver {
    outer: Moments,
    tracker: Tracker,
    void: TriMesh,
    /// The wall at the current void, when the advance that made it measured it.
    wall: Option<WallState>,
    opts: OptimizerOptions,
    u0: f64,
    /// Every iteration so far, in order.
    pub trace: Vec<IterationRecord>,
    /// The LP's row multipliers at the end of the last step: the polish of that step
    /// solves the same rows and starts from them.
    multipliers: Option<Vec<f64>>,
    started: Instant,
    /// Time to build the tracker (distance structure) and the initial void (s).
    pub setup_seconds: f64,
}

/// A tracker for `outer` with `params` and the void `make` builds with it. A sampling grid can
/// fall so that the void keeps a contact its re-extractions cannot resolve; a slightly finer
/// grid samples it differently, so two finer ones are tried before the error stands.
fn tracker_and_void(
    outer: &TriMesh,
    params: &TrackParams,
    make: impl Fn(&Tracker) -> Result<TriMesh>,
) -> Result<(Tracker, TriMesh)> {
    let mut attempt = 0;
    loop {
        let mut p = params.clone();
        p.grid_spacing *= [1.0, 0.9, 0.8][attempt];
        let tracker = Tracker::new(outer, p)?;
        match make(&tracker) {
            Ok(void) => return Ok((tracker, void)),
            Err(KeelError::Topology(_)) if attempt < 2 => attempt += 1,
            Err(e) => return Err(e),
        }
    }
}

impl Carver {
    /// Builds the tracker and the initial void (the outer surface offset inward by the
    /// minimum wall, §4.1 of the paper).
    pub fn new(outer: &TriMesh, params: TrackParams, opts: OptimizerOptions) -> Result<Carver> {
        let started = Instant::now();
        let (tracker, void) = tracker_and_void(outer, &params, Tracker::initial_void)?;
        let setup_seconds = started.elapsed().as_secs_f64();
        let u0 = opts.initial_step.unwrap_or(outer.bbox().diagonal() / 500.0);
        Ok(Carver {
            outer: Moments::of_mesh(outer),
            tracker,
            void,
            wall: None,
            opts,
            u0,
            trace: Vec::new(),
            multipliers: None,
            started,
            setup_seconds,
        })
    }

    /// Starts from a void of about `volume` (mm³), smaller than the current one: the outer
    /// surface offset deeper inside ([`Tracker::deeper_void`]), its time counted in the
    /// set-up. Only before the first step (the offset is scaled by the initial void's volume):
    /// after one, unchanged and `false`. Unchanged (and `false`) too where there is no such
    /// void, where making it fails (it is a head start, not a step: the steps then start from
    /// the initial void, as without it), or where it is no nearer `volume` than the current void.
    pub fn start_deeper(&mut self, volume: f64) -> bool {
        if !self.trace.is_empty() {
            return false;
        }
        let t = Instant::now();
        let now = self.void.signed_volume();
        let deeper = self.tracker.deeper_void(volume, now).unwrap_or(None);
        let Some(void) = deeper.filter(|v| (v.signed_volume() - volume).abs() < (now - volume).abs()) else {
            return false;
        };
        self.void = void;
        self.wall = None;
        self.setup_seconds += t.elapsed().as_secs_f64();
        true
    }

    /// The initial step limit `u0` (mm).
    pub fn initial_step(&self) -> f64 {
        self.u0
    }

    /// Continues at target edge length `target_edge` (mm): a new tracker over the same model
    /// and the void re-meshed to it, its wall and contacts enforced ([`Tracker::adopt`]).
    /// The wall state is measured afresh at the next linearisation. As for the initial void,
    /// a grid that keeps a contact is tried again slightly finer ([`tracker_and_void`]).
    pub fn refine(&mut self, target_edge: f64) -> Result<()> {
        let params = TrackParams { target_edge, ..self.tracker.params().clone() };
        let (tracker, void) = tracker_and_void(self.tracker.outer().mesh(), &params, |t| t.adopt(&self.void))?;
        self.tracker = tracker;
        self.void = void;
        self.wall = None;
        Ok(())
    }

    /// The current void (normals out of the void).
    pub fn void(&self) -> &TriMesh {
        &self.void
    }

    pub fn tracker(&self) -> &Tracker {
        &self.tracker
    }

    /// Moments of the carved solid, outer − void.
    pub fn solid(&self) -> Moments {
        self.outer - Moments::of_mesh(&self.void)
    }

    /// Runs one step of Algorithm 1 until it converges.
    pub fn run_step(&mut self, step: &Step) -> Result<StepSummary> {
        let t_step = Instant::now();
        let mut u = self.u0;
        let u_min = self.u0 * self.opts.min_step_fraction;
        let mut j = evaluate(&step.objective, &self.solid().0).v;
        let j_start = j;
        let bar = self.opts.progress.as_ref().map(|p| p.start_step(&step.name, self.opts.max_iterations));
        let mut iterations = 0;
        let mut screened = 0;
        // The LP's row multipliers carry over between iterations of a step.
        let mut hint: Option<Vec<f64>> = None;
        // The multipliers of the aimed LPs, likewise.
        let mut aimed_hint: Option<Vec<f64>> = None;
        // Where a topology change raised J in this step: the void does not advance there.
        let mut blocked: Vec<DVec3> = Vec::new();
        let hold_radius = 3.0 * self.tracker.params().target_edge;
        let mut best: BestSoFar<(TriMesh, Option<WallState>)> = BestSoFar::new();
        let stop = loop {
            if let Some(goal) = step.goal {
                if j <= goal {
                    break StopReason::GoalReached;
                }
            }
            if iterations >= self.opts.max_iterations {
                break StopReason::IterationCap;
            }
            iterations += 1;
            let t_iter = Instant::now();
            let frame = self.linearise(step)?;
            let residual = keep_residual(step, &self.solid().0, self.u0);
            // Each attempt's wall time; the first one includes the linearisation.
            let mut t_attempt = t_iter;
            let mut distance_seconds = frame.distance_seconds;
            let mut held = held_vertices(&self.void, &blocked, hold_radius);
            // Retry with halved step limits until J does not rise (§3.4).
            let accepted = loop {
                let t_lp = Instant::now();
                let (lo, hi) = frame.bounds(u, &held);
                let rows = &frame.rows[..step.keep.len()];
                let plain = lp::solve(&frame.cost, &lo, &hi, rows, self.opts.backend, hint.as_deref())?;
                hint = Some(plain.multipliers.clone());
                // The step aimed at the targets of `step.reach`, where the LP can aim it and it
                // promises a J no higher than Eq. 17's step does (to first order): not where
                // the targets are out of reach, and the closest point reached lies off the
                // straight way to them.
                let aimed = match self.opts.aim_steps && !plain.relaxed {
                    true => {
                        let bounds = |x: f64| frame.bounds(x, &held);
                        aimed_step(&frame, step, j, u, &bounds, &plain, self.opts.backend, &mut aimed_hint)
                    }
                    false => None,
                };
                // J at the chosen step's first-order moments, found once for the choice, the
                // screening and the noise test.
                let j_plain = frame.predicted_j(&step.objective, &plain.v);
                let (sol, j_first, at_floor, is_aimed) = match aimed {
                    Some((a, floor)) => match frame.predicted_j(&step.objective, &a.v) {
                        j_aimed if j_aimed <= j_plain => (a, j_aimed, floor, true),
                        _ => (plain, j_plain, false, false),
                    },
                    None => (plain, j_plain, false, false),
                };
                let lp_seconds = t_lp.elapsed().as_secs_f64();
                // J at the moments the LP's step gives to first order: where it rises, the step
                // crosses J's minimum by more than it gains (a quadratic J near its minimum),
                // and the advance would be rejected; the limit halves without it.
                if self.opts.screen_steps && !sol.relaxed && j_first > j {
                    screened += 1;
                    u *= 0.5;
                    if u < u_min {
                        break None;
                    }
                    continue;
                }
                let t_track = Instant::now();
                // A step the tracker cannot resolve (contacts left after its re-extractions)
                // is rejected like one that raises J: a shorter step moves the surface less.
                let advanced = match self.tracker.advance_with_wall(&self.void, &sol.v, Some(self.sag_reach())) {
                    Ok(r) => Some(r),
                    Err(KeelError::Topology(_)) => None,
                    Err(e) => return Err(e),
                };
                let tracking_seconds = t_track.elapsed().as_secs_f64();
                let (next, stats, j_next) = match advanced {
                    Some((next, stats, wall)) => {
                        let j_next = evaluate(&step.objective, &(self.outer - Moments::of_mesh(&next)).0).v;
                        (Some((next, wall)), stats, j_next)
                    }
                    None => (None, Default::default(), f64::NAN),
                };
                // Step acceptance (§3.4): J must not rise. While the kept equalities cannot all
                // be met (the LP had to relax them), the LP's own exact-penalty priority holds:
                // the attempt is kept when it brings the kept quantities closer to their targets.
                let ok = match (next.as_ref().map(|(n, _)| n), sol.relaxed) {
                    (Some(n), true) => keep_residual(step, &(self.outer - Moments::of_mesh(n)).0, self.u0) < residual,
                    _ => j_next <= j,
                };
                let shown = next.as_ref().map_or(&self.void, |(n, _)| n);
                let record = IterationRecord {
                    step: step.name.clone(),
                    iteration: iterations,
                    objective: j_next,
                    delta_objective: j_next - j,
                    step_limit_mm: u,
                    accepted: ok,
                    lp_relaxed: sol.relaxed,
                    aimed: is_aimed,
                    tracking_failed: next.is_none(),
                    void_vertices: shown.vertex_count(),
                    void_components: crate::track::topology::component_count(shown),
                    reextractions: stats.reextractions,
                    local_reextractions: stats.local_reextractions,
                    local_fallbacks: stats.local_fallbacks,
                    components_removed: stats.components_removed,
                    face_projections: stats.face_projections,
                    lp_seconds,
                    tracking_seconds,
                    distance_seconds,
                    wall_seconds: t_attempt.elapsed().as_secs_f64(),
                    remesh_seconds: stats.remesh_ms * 1e-3,
                    wall_pass_seconds: stats.wall_ms * 1e-3,
                    contacts_seconds: stats.collision_ms * 1e-3,
                    reextract_seconds: stats.reextract_ms * 1e-3,
                };
                self.trace.push(record);
                t_attempt = Instant::now();
                distance_seconds = 0.0;
                // A topology change that raised J: the void is held back where it was called
                // for, and the same step limit tried again, when that holds anything new.
                if !ok && next.is_some() && self.opts.hold_changes {
                    let fresh: Vec<DVec3> = stats
                        .change_sites
                        .iter()
                        .copied()
                        .filter(|p| blocked.iter().all(|b| b.distance(*p) > 0.5 * hold_radius))
                        .collect();
                    if !fresh.is_empty() {
                        blocked.extend(fresh);
                        held = held_vertices(&self.void, &blocked, hold_radius);
                        continue;
                    }
                }
                if let (true, Some(next)) = (ok, next) {
                    let predicted: f64 = frame.gradient.iter().zip(&sol.v).map(|(g, v)| g * v).sum();
                    // An aimed step that gained less than half what its first-order moments
                    // promised: the re-meshing's and the wall's noise is as large as the progress
                    // left, which a further step cannot tell from it. (A topology change, or a
                    // component removed, is no noise: it moves the surface where the LP did not.)
                    let changed = stats.reextractions > 0 || stats.components_removed > 0;
                    let promised = j - j_first;
                    let noisy = is_aimed && !changed && j - j_next < 0.5 * promised;
                    break Some((next, j_next, sol.relaxed, predicted, at_floor || noisy));
                }
                u *= 0.5;
                if u < u_min {
                    break None;
                }
            };
            match accepted {
                None => break StopReason::StepTooSmall,
                Some(((next, wall), j_next, relaxed, predicted, at_noise)) => {
                    // Where the linear model held (J fell by at least half what the LP
                    // predicted), the step limit doubles, up to its cap (`max_step`).
                    if self.opts.step_recovery && !relaxed {
                        u = recovered_step(u, self.max_step(), predicted, j_next - j);
                    }
                    if self.opts.check_invariants {
                        self.tracker.check_invariants(&next).map_err(|e| {
                            KeelError::Topology(format!("after iteration {iterations} of {}: {e}", step.name))
                        })?;
                    }
                    best.step(!relaxed, j, j_next, || (self.void.clone(), self.wall.clone()));
                    self.void = next;
                    self.wall = wall;
                    let rel = (j - j_next).abs() / j.abs().max(step.scale).max(1e-300);
                    j = j_next;
                    if let Some(b) = &bar {
                        b.iteration(iterations, j, u);
                    }
                    // While the LP has to relax the kept equalities, a step is judged by how much
                    // closer it brings them, not by J: a still J then is no convergence.
                    if rel < self.opts.rel_tolerance && !relaxed {
                        break StopReason::Converged;
                    }
                    if at_noise && !relaxed && step.goal.is_none_or(|g| j > g) {
                        break StopReason::AtNoise;
                    }
                    if self.opts.stall_iterations > 0 && best.since >= self.opts.stall_iterations {
                        if let Some(((void, wall), jb)) = best.take() {
                            (self.void, self.wall, j) = (void, wall, jb);
                        }
                        break StopReason::Stalled;
                    }
                }
            }
        };
        if let Some(b) = bar {
            b.finish(j, stop);
        }
        self.multipliers = hint;
        Ok(StepSummary {
            name: step.name.clone(),
            iterations,
            seconds: t_step.elapsed().as_secs_f64(),
            objective_start: j_start,
            objective_end: j,
            stop,
            screened,
        })
    }

    /// Drives the kept quantities of `step` to their targets after the step has converged
    /// (the compensated equalities of Eqs. 30-42 alone, without the re-meshing noise of a
    /// full iteration): each round solves, within the step box shrunk to `u0/8` and the
    /// wall's bounds, for the least motion that meets the equalities to first order
    /// ([`least_motion`]: motions far below the edge length, and only where they correct),
    /// moves the vertices without re-meshing and lifts the faces that came closer than m
    /// ([`Tracker::settle_wall`]); a vertex the wall passes moved does not advance in the
    /// rounds after. A round is kept only if it shrinks the residuals
    /// and leaves the tracker's invariants intact; otherwise it is retried with half the box.
    /// A round whose LP is relaxed (the equalities out of the box's reach, which no smaller box
    /// mends) is tried again with the box doubled, up to u0, before any move.
    /// It ends when every residual is below [`POLISH_TOLERANCE`], after `rounds` rounds, or
    /// when [`POLISH_DROPS`] rounds in a row were dropped: the box is then a sixteenth of what
    /// it was, while the wall's forced moves, which the box does not shrink, stay as they were.
    /// Returns the number of rounds kept.
    pub fn polish(&mut self, step: &Step, rounds: usize) -> Result<usize> {
        if step.keep.is_empty() {
            return Ok(0);
        }
        let mut cap = self.u0 * self.opts.min_step_fraction;
        let residual = |c: &Carver| -> f64 { keep_residual(step, &c.solid().0, c.u0) };
        let mut kept = 0;
        let mut hint: Option<Vec<f64>> = self.multipliers.take();
        // Vertices the wall passes moved after a round (mostly the face pass lifting a face
        // the round's advance brought nearer than the wall, a sag the linearisation did not
        // see): the round's correction there was undone. They are held (no advance) for the
        // rounds after, which then make the correction elsewhere instead of losing it to the
        // wall again. A round dropped afterwards marks them too: its moves were made from the
        // same void, and what the wall did to them holds for the retry with a smaller box.
        let mut held = vec![false; self.void.vertex_count()];
        let mut drops = 0;
        let mut left = rounds;
        while left > 0 {
            left -= 1;
            if drops >= POLISH_DROPS {
                break;
            }
            let before = residual(self);
            if before < POLISH_TOLERANCE {
                break;
            }
            // The wall at this void, kept for the rounds that retry it with a smaller box.
            if self.wall.is_none() {
                self.wall = Some(self.tracker.wall_state(&self.void, self.sag_reach()));
            }
            let frame = self.linearise(step)?;
            let solve = |cap: f64, hint: Option<&[f64]>| {
                let (lo, hi) = frame.bounds_held(cap, &held, true);
                least_motion(&lo, &hi, &frame.rows[..step.keep.len()], self.opts.backend, hint)
            };
            let mut sol = solve(cap, hint.as_deref())?;
            // A relaxed LP lacks room, not accuracy: no smaller box meets the rows, a larger one
            // may. The box grows, up to u0, and the same linearisation is solved again, each
            // retry counted as a round.
            while sol.relaxed && cap < self.u0 && left > 0 {
                left -= 1;
                cap = (2.0 * cap).min(self.u0);
                sol = solve(cap, Some(&sol.multipliers))?;
            }
            if sol.relaxed && cap < self.u0 {
                break; // the rounds ran out while the box grew
            }
            hint = Some(sol.multipliers);
            let normals = self.void.vertex_normals();
            let mut next = self.void.clone();
            for (p, (n, v)) in next.positions.iter_mut().zip(normals.iter().zip(&sol.v)) {
                *p += *n * *v;
            }
            let moved = next.positions.clone();
            // The wall on faces, as after every advance. A round that cannot keep it, or that
            // does not shrink the residuals, is dropped and retried with half the box.
            let (settled, wall) = self.tracker.settle_wall(&mut next, self.sag_reach())?;
            if !settled {
                cap *= 0.5;
                drops += 1;
                continue;
            }
            // (The wall passes move vertices only: the same vertices, in the same order.)
            debug_assert_eq!(next.positions.len(), held.len());
            for ((h, p), q) in held.iter_mut().zip(&next.positions).zip(&moved) {
                *h |= p != q;
            }
            let previous = std::mem::replace(&mut self.void, next);
            let previous_wall = std::mem::replace(&mut self.wall, wall);
            if residual(self) >= before || self.tracker.check_invariants(&self.void).is_err() {
                self.void = previous;
                self.wall = previous_wall;
                cap *= 0.5;
                drops += 1;
                continue;
            }
            drops = 0;
            kept += 1;
        }
        Ok(kept)
    }

    fn linearise(&self, step: &Step) -> Result<Frame> {
        let normals: Vec<DVec3> = self.void.vertex_normals();
        // The wall at this void: as the advance that made it measured it, or measured now.
        let t_dist = Instant::now();
        let measured;
        let state = match &self.wall {
            Some(w) => w,
            None => {
                measured = self.tracker.wall_state(&self.void, self.sag_reach());
                &measured
            }
        };
        let distance_seconds = t_dist.elapsed().as_secs_f64();
        let samples = &state.samples;
        let w = vertex_weights(&self.void, &normals);
        let s = self.solid().0;
        let g = evaluate(&step.objective, &s);
        let gradient = row_coefficients(&g.d, &w);
        let mut cost = gradient.clone();
        if self.opts.smooth_weight != 0.0 {
            // Eq. 24, scaled to the objective's own gradient so that the weight means the same
            // in every step whatever J's units (mm⁶ for a volume error, mm for a height).
            let l = smoothness_gradient(&self.void, &normals);
            let norm = |v: &[f64]| v.iter().fold(0.0f64, |a, &b| a.max(b.abs()));
            let k = self.opts.smooth_weight * norm(&cost) / norm(&l).max(1e-300);
            for (c, li) in cost.iter_mut().zip(l) {
                *c += k * li;
            }
        }
        let rows = step
            .keep
            .iter()
            .chain(&step.reach)
            .map(|k| {
                let e = evaluate(&k.quantity, &s);
                Row { coeffs: row_coefficients(&e.d, &w), rhs: k.target - e.v, kind: RowKind::Equal }
            })
            .collect();
        let m = self.tracker.params().min_wall * (1.0 + LP_WALL_MARGIN);
        let margin = &state.sags;
        // Eq. 22 as a bound on v_i alone, with the vertex's sag margin s_i:
        // φ_i + (∇φ_i·n_i) v_i ≥ m + s_i.
        let wall: Vec<(f64, f64)> = samples
            .iter()
            .zip(&normals)
            .zip(margin)
            .map(|((smp, n), s)| {
                let m = m + s;
                let gd = smp.grad.dot(*n);
                if gd < -1e-9 {
                    (f64::NEG_INFINITY, (smp.phi - m) / -gd)
                } else if gd > 1e-9 {
                    ((m - smp.phi) / gd, f64::INFINITY)
                } else {
                    (f64::NEG_INFINITY, f64::INFINITY)
                }
            })
            .collect();
        Ok(Frame { cost, gradient, rows, wall, weights: w, solid: s, distance_seconds })
    }

    /// How near the wall a face must come for its sag to count: the LP's wall and the largest
    /// step limit. A face is measured when its lowest vertex, less the face's reach
    /// ([`crate::track::wall::reach_of_vertices`], which bounds its sag), is nearer than this;
    /// the vertices of a face farther away are above the LP's wall by more than a step plus
    /// the face's sag, so no step of the LP (|∇φ·n| ≤ 1) brings them to where the sag matters.
    fn sag_reach(&self) -> f64 {
        self.tracker.params().min_wall * (1.0 + LP_WALL_MARGIN) + self.max_step()
    }

    /// The largest step limit a step may grow to ([`OptimizerOptions::max_step_growth`]).
    fn max_step(&self) -> f64 {
        step_cap(self.u0, self.opts.max_step_growth, self.tracker.params().target_edge)
    }

    /// Seconds since this carver was created.
    pub fn elapsed(&self) -> f64 {
        self.started.elapsed().as_secs_f64()
    }
}

/// The step limit after an accepted iteration at limit `u` that changed J by `change` where
/// its LP predicted `predicted`: doubled, up to `u_max`, when J fell by at least half the
/// predicted decrease; unchanged otherwise.
fn recovered_step(u: f64, u_max: f64, predicted: f64, change: f64) -> f64 {
    if predicted < 0.0 && change <= 0.5 * predicted {
        (2.0 * u).min(u_max)
    } else {
        u
    }
}

/// The cap of the step limit: `growth·u0`, but not past half the target edge length `l`,
/// and never below `u0`.
fn step_cap(u0: f64, growth: f64, l: f64) -> f64 {
    u0.max((growth * u0).min(0.5 * l))
}

/// The lowest J of a step's iterations whose LP met the kept equalities, how many accepted
/// iterations have gone by since, and the state of that best once the step has left it.
struct BestSoFar<T> {
    j: f64,
    since: usize,
    left: Option<T>,
}

impl<T> BestSoFar<T> {
    fn new() -> Self {
        BestSoFar { j: f64::INFINITY, since: 0, left: None }
    }

    /// An accepted iteration from the current state (objective `j`) to one with `j_next`;
    /// `met`: its LP met the kept equalities. `current` gives the current state, called only
    /// when the step leaves a best state.
    fn step(&mut self, met: bool, j: f64, j_next: f64, current: impl FnOnce() -> T) {
        if met && j_next < self.j {
            (self.j, self.since, self.left) = (j_next, 0, None);
        } else if self.j.is_finite() {
            // With no best left behind yet, the current state is the best one.
            if self.left.is_none() {
                debug_assert!(j >= self.j);
                self.left = Some(current());
            }
            self.since += 1;
        }
    }

    /// The best state and its J, when the step has left it.
    fn take(&mut self) -> Option<(T, f64)> {
        self.left.take().map(|s| (s, self.j))
    }
}

/// The least motion (Σ|v_i|) within `lo ≤ v ≤ hi` that meets `rows`: the polish's LP. It
/// corrects the kept quantities alone, so that its moves, and their second-order error,
/// are no larger than the correction asks: with the step's objective as its cost, every
/// vertex would go to its bound and the error of the linearisation could exceed the
/// residual it corrects. Solved as an LP in v = p − q, p, q ≥ 0, of unit cost.
fn least_motion(
    lo: &[f64],
    hi: &[f64],
    rows: &[Row],
    backend: LpBackend,
    hint: Option<&[f64]>,
) -> Result<lp::LpSolution> {
    let n = lo.len();
    let pos = |x: f64| x.max(0.0);
    let (mut lo2, mut hi2) = (Vec::with_capacity(2 * n), Vec::with_capacity(2 * n));
    lo2.extend(lo.iter().map(|&l| pos(l)));
    hi2.extend(hi.iter().map(|&h| pos(h)));
    lo2.extend(hi.iter().map(|&h| pos(-h)));
    hi2.extend(lo.iter().map(|&l| pos(-l)));
    let rows2: Vec<Row> = rows
        .iter()
        .map(|r| Row {
            coeffs: r.coeffs.iter().copied().chain(r.coeffs.iter().map(|c| -c)).collect(),
            rhs: r.rhs,
            kind: r.kind,
        })
        .collect();
    let mut sol = lp::solve(&vec![1.0; 2 * n], &lo2, &hi2, &rows2, backend, hint)?;
    sol.v = (0..n).map(|i| sol.v[i] - sol.v[n + i]).collect();
    Ok(sol)
}

/// The LP step of Eq. 17 aimed at the targets of `step.reach` ([`aimed_rows`]), with the kept
/// rows met; where it would pass the targets to first order, solved again in the step box
/// shrunk in proportion, so that it reaches them (what the wall's forced moves, which the box
/// does not shrink in proportion, still carry past them is scaled back). With it, whether it
/// then still promises more than half of J (`j`) to first order. `bounds(u)`: the step's
/// bounds at step limit u; `plain`: Eq. 17's step at `u`, which is the aimed one where there
/// is no direction across the targets to hold (a single quantity). `None` where the step has
/// no such quantities, is on them, or where the LP cannot meet the aiming rows with the kept
/// ones (or fails): the step is then Eq. 17's. `hint`: the aimed LP's multipliers, replaced.
#[allow(clippy::too_many_arguments)]
fn aimed_step(
    frame: &Frame,
    step: &Step,
    j: f64,
    u: f64,
    bounds: &dyn Fn(f64) -> (Vec<f64>, Vec<f64>),
    plain: &lp::LpSolution,
    backend: LpBackend,
    hint: &mut Option<Vec<f64>>,
) -> Option<(lp::LpSolution, bool)> {
    let kept = step.keep.len();
    let (across, along, dist) = aimed_rows(&frame.rows[kept..])?;
    let single = across.is_empty();
    let rows: Vec<Row> = frame.rows[..kept].iter().cloned().chain(across).collect();
    let mut solve = |(lo, hi): (Vec<f64>, Vec<f64>)| {
        let sol = lp::solve(&frame.cost, &lo, &hi, &rows, backend, hint.as_deref()).ok().filter(|s| !s.relaxed)?;
        *hint = Some(sol.multipliers.clone());
        Some((sol, lo, hi))
    };
    let progress = |v: &[f64]| along.iter().zip(v).map(|(a, v)| a * v).sum::<f64>();
    // (The caller asks only where Eq. 17's step met the kept rows; `solve` keeps only steps
    // that meet them.)
    let mut sol = if single { plain.clone() } else { solve(bounds(u))?.0 };
    let p = progress(&sol.v);
    if !(p > dist) {
        return Some((sol, false));
    }
    let Some((shrunk, lo, hi)) = solve(bounds(u * dist / p)) else { return Some((sol, false)) };
    sol = shrunk;
    let p = progress(&sol.v);
    if p > dist {
        let a = dist / p;
        for ((v, l), h) in sol.v.iter_mut().zip(&lo).zip(&hi) {
            *v = (*v * a).clamp(*l, *h);
        }
    }
    let floor = frame.predicted_j(&step.objective, &sol.v) > 0.5 * j;
    Some((sol, floor))
}

/// The rows that aim a step at the targets of a step's `reach` quantities, from their rows
/// `reach` (`coeffs·v` the first-order change Δq_j, `rhs` the change d_j = target − q_j that
/// meets it): Δq parallel to d (`e·Δq = 0` for a basis e of the directions across d); with
/// them the coefficients of the progress along d, `d̂·Δq`, and |d|. The cost then buys progress
/// straight towards the targets: for J = |q − t|² the box's steepest descent moves q across as
/// much as towards, which near the target costs more J than the step gains. `None` without
/// such quantities (at most three), or on them already.
fn aimed_rows(reach: &[Row]) -> Option<(Vec<Row>, Vec<f64>, f64)> {
    let k = reach.len();
    if k == 0 || k > 3 {
        return None;
    }
    let d: Vec<f64> = reach.iter().map(|r| r.rhs).collect();
    let norm = d.iter().map(|x| x * x).sum::<f64>().sqrt();
    if !(norm > 0.0) {
        return None;
    }
    let dir = DVec3::new(d[0], *d.get(1).unwrap_or(&0.0), *d.get(2).unwrap_or(&0.0)) / norm;
    // Directions across d within the k quantities' space.
    let across: Vec<DVec3> = match k {
        1 => vec![],
        2 => vec![DVec3::new(-dir.y, dir.x, 0.0)],
        _ => {
            let a = dir.any_orthonormal_vector();
            vec![a, dir.cross(a)]
        }
    };
    let combine = |e: DVec3| -> Vec<f64> {
        let w = [e.x, e.y, e.z];
        (0..reach[0].coeffs.len()).map(|i| (0..k).map(|j| w[j] * reach[j].coeffs[i]).sum()).collect()
    };
    let rows: Vec<Row> =
        across.into_iter().map(|e| Row { coeffs: combine(e), rhs: 0.0, kind: RowKind::Equal }).collect();
    Some((rows, combine(dir), norm))
}

/// Which vertices of `void` lie within `radius` of a site in `sites`.
fn held_vertices(void: &TriMesh, sites: &[DVec3], radius: f64) -> Vec<bool> {
    if sites.is_empty() {
        return vec![false; void.vertex_count()];
    }
    let near = crate::mesh::spatial::NearSites::new(sites, radius);
    let mut buf = Vec::new();
    void.positions.iter().map(|p| near.contains(*p, &mut buf)).collect()
}

/// The largest relative error of the quantities `step` keeps, for moments `s`: each as
/// `|target − value| / max(|target|, u0)`.
fn keep_residual(step: &Step, s: &[f64; 10], u0: f64) -> f64 {
    step.keep.iter().map(|k| (k.target - evaluate(&k.quantity, s).v).abs() / k.target.abs().max(u0)).fold(0.0, f64::max)
}

/// `dq = Σ_k ∂q/∂s_k ds_k` with `ds_k = −Σ_i v_i W_ik` (Eq. 49): coefficient of `v_i`.
fn row_coefficients(grad: &[f64; 10], w: &[[f64; 10]]) -> Vec<f64> {
    w.iter().map(|wi| -(0..10).map(|k| grad[k] * wi[k]).sum::<f64>()).collect()
}

/// The linearised problem of one iteration; only the step box changes on a retry.
struct Frame {
    cost: Vec<f64>,
    /// dJ/dv_i of the objective alone (the cost less the smoothness term).
    gradient: Vec<f64>,
    rows: Vec<Row>,
    /// Bounds on v_i from the wall constraint (Eq. 22).
    wall: Vec<(f64, f64)>,
    /// W_i of Eq. 49 at each vertex, and the solid's moments s they linearise.
    weights: Vec<[f64; 10]>,
    solid: [f64; 10],
    distance_seconds: f64,
}

impl Frame {
    /// J at `s + ds`, `ds_k = −Σ_i v_i W_ik` (Eq. 49): the solid's moments after the step
    /// `v`, to first order.
    fn predicted_j(&self, objective: &Expr, v: &[f64]) -> f64 {
        let mut s = self.solid;
        for (wi, &vi) in self.weights.iter().zip(v) {
            for k in 0..10 {
                s[k] -= vi * wi[k];
            }
        }
        evaluate(objective, &s).v
    }

    /// Eq. 18 intersected with Eq. 22. Where the wall already forbids staying put
    /// (a vertex closer than m), the vertex retreats as far as the box allows. A `held`
    /// vertex does not advance (v ≤ 0) unless its wall bound asks it to.
    fn bounds(&self, u: f64, held: &[bool]) -> (Vec<f64>, Vec<f64>) {
        self.bounds_held(u, held, false)
    }

    /// [`Frame::bounds`]; with `strict`, a held vertex does not advance even where its
    /// linearised wall asks it to (the polish holds the vertices the wall passes moved: they
    /// put it where it is, and are the wall's judge there; the linearisation, at a tip between
    /// two walls, would push it out each round for the face pass to pull back in).
    fn bounds_held(&self, u: f64, held: &[bool], strict: bool) -> (Vec<f64>, Vec<f64>) {
        self.wall
            .iter()
            .zip(held)
            .map(|(&(wl, wh), &held)| {
                let wl = if held && strict { wl.min(0.0) } else { wl };
                let wh = if held { wh.min(0.0).max(wl) } else { wh };
                let (lo, hi) = (wl.max(-u), wh.min(u));
                if lo <= hi {
                    (lo, hi)
                } else if wh < -u {
                    (-u, -u)
                } else {
                    (u, u)
                }
            })
            .unzip()
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    /// The least motion meeting one row Σ a_i v_i = b within |v_i| ≤ 1 spends the motion on
    /// the largest |a_i| first (each unit of motion there buys the most): a = (1, 3, −2, 0.5),
    /// b = 4.5 takes v₁ = 1 (3 of it), then v₂ = −0.75 (the remaining 1.5), Σ|v| = 1.75. A
    /// vertex the wall forces out (lo > 0) moves by its bound, and the rest make up the row.
    #[test]
    fn least_motion_spends_on_the_largest_coefficients() {
        let row = |rhs: f64| Row { coeffs: vec![1.0, 3.0, -2.0, 0.5], rhs, kind: RowKind::Equal };
        let sol = least_motion(&[-1.0; 4], &[1.0; 4], &[row(4.5)], LpBackend::default(), None).unwrap();
        let want = [0.0, 1.0, -0.75, 0.0];
        for (got, want) in sol.v.iter().zip(want) {
            assert!((got - want).abs() < 1e-9, "{:?} against {want:?}", sol.v);
        }
        let sol = least_motion(&[0.5, -1.0, -1.0, -1.0], &[1.0; 4], &[row(4.5)], LpBackend::default(), None).unwrap();
        let want = [0.5, 1.0, -0.5, 0.0];
        for (got, want) in sol.v.iter().zip(want) {
            assert!((got - want).abs() < 1e-9, "{:?} against {want:?}", sol.v);
        }
    }

    /// The aiming rows hold the first-order change of the reach quantities parallel to the change
    /// that meets their targets: an LP with them moves q straight at the targets, where the plain
    /// LP (the box's steepest descent of J = |q − t|²) moves it across as much as along.
    #[test]
    fn aimed_rows_move_the_quantities_straight_at_their_targets() {
        // Two quantities over six vertices, Δq_j = Σ_i R_ji v_i, and the change d that meets them.
        let r = [[1.0, 0.5, -0.2, 0.8, 0.1, -0.6], [0.3, -0.9, 0.7, 0.2, 1.0, 0.4]];
        let d = [0.3, -0.4];
        let reach: Vec<Row> = (0..2).map(|j| Row { coeffs: r[j].to_vec(), rhs: d[j], kind: RowKind::Equal }).collect();
        let (across, along, dist) = aimed_rows(&reach).unwrap();
        assert_eq!(across.len(), 1);
        assert!((dist - 0.5).abs() < 1e-15);
        // ∂J/∂v_i of J = |d − Δq|² at v = 0.
        let cost: Vec<f64> = (0..6).map(|i| -2.0 * (d[0] * r[0][i] + d[1] * r[1][i])).collect();
        let (lo, hi) = (vec![-1.0; 6], vec![1.0; 6]);
        let dq = |v: &[f64]| [0, 1].map(|j| (0..6).map(|i| r[j][i] * v[i]).sum::<f64>());
        // Sine of the angle between Δq and d.
        let sine = |q: [f64; 2]| (q[0] * d[1] - q[1] * d[0]) / (q[0].hypot(q[1]) * dist);
        let plain = lp::solve(&cost, &lo, &hi, &[], LpBackend::default(), None).unwrap();
        let aimed = lp::solve(&cost, &lo, &hi, &across, LpBackend::default(), None).unwrap();
        let (p, a) = (dq(&plain.v), dq(&aimed.v));
        // By hand: the plain step takes every v_i to the bound against its cost, Δq = (3, −2.5).
        assert!((p[0] - 3.0).abs() < 1e-12 && (p[1] + 2.5).abs() < 1e-12, "{p:?}");
        assert!(sine(p).abs() > 0.2, "the plain step went along d: {p:?}");
        assert!(sine(a).abs() < 1e-9, "the aimed step went across d: {a:?}");
        // `along` measures the progress along d, and the aimed step makes some.
        let progress: f64 = along.iter().zip(&aimed.v).map(|(x, y)| x * y).sum();
        assert!((progress - (a[0] * d[0] + a[1] * d[1]) / dist).abs() < 1e-12 && progress > 0.0);
        // Nothing to aim at: no quantities, more than three, or on the targets already.
        assert!(aimed_rows(&[]).is_none());
        assert!(aimed_rows(&vec![reach[0].clone(); 4]).is_none());
        let on: Vec<Row> = reach.iter().map(|r| Row { rhs: 0.0, ..r.clone() }).collect();
        assert!(aimed_rows(&on).is_none());
    }

    /// A halved limit grows back only when the linear model held, and never past its cap.
    #[test]
    fn step_limit_recovers_only_where_the_lp_predicted_well() {
        let u0 = 0.4;
        assert_eq!(recovered_step(0.05, u0, -1.0, -0.6), 0.1);
        assert_eq!(recovered_step(0.3, u0, -1.0, -0.9), u0);
        assert_eq!(recovered_step(u0, u0, -1.0, -1.0), u0);
        // Less than half the predicted gain, a predicted rise, or no prediction: unchanged.
        assert_eq!(recovered_step(0.05, u0, -1.0, -0.4), 0.05);
        assert_eq!(recovered_step(0.05, u0, 0.2, -0.4), 0.05);
        assert_eq!(recovered_step(0.05, u0, 0.0, 0.0), 0.05);
    }

    /// The cap is `growth·u0` where half an edge allows it, half an edge where that is less,
    /// and u0 at the least.
    #[test]
    fn step_cap_grows_to_twice_u0_within_half_an_edge() {
        assert_eq!(step_cap(0.3, 2.0, 2.0), 0.6);
        assert_eq!(step_cap(0.3, 2.0, 1.0), 0.5);
        assert_eq!(step_cap(0.3, 2.0, 0.4), 0.3);
        assert_eq!(step_cap(0.3, 1.0, 2.0), 0.3);
    }

    /// The best is set only by iterations that met the kept equalities and lowered J below
    /// every earlier one; leaving it keeps it, and the iterations since are counted.
    #[test]
    fn best_so_far_keeps_the_state_it_left() {
        let mut b: BestSoFar<&str> = BestSoFar::new();
        // A relaxed iteration sets no best, and nothing counts before a best.
        b.step(false, 5.0, 4.0, || "start");
        assert_eq!((b.j, b.since), (f64::INFINITY, 0));
        assert!(b.take().is_none());
        b.step(true, 4.0, 3.0, || unreachable!());
        b.step(true, 3.0, 2.0, || unreachable!());
        assert_eq!((b.j, b.since), (2.0, 0));
        // A relaxed correction that raises J leaves the best: its state is kept once.
        b.step(false, 2.0, 2.5, || "best");
        b.step(true, 2.5, 2.1, || "later");
        // A relaxed iteration below the best does not replace it.
        b.step(false, 2.1, 1.9, || "relaxed");
        assert_eq!(b.since, 3);
        assert_eq!(b.take(), Some(("best", 2.0)));
        // A new best resets the count and drops the state left.
        let mut c: BestSoFar<&str> = BestSoFar::new();
        c.step(true, 3.0, 2.0, || unreachable!());
        c.step(false, 2.0, 2.5, || "best");
        c.step(true, 2.5, 1.5, || unreachable!());
        assert_eq!((c.j, c.since), (1.5, 0));
        assert!(c.take().is_none());
    }

    /// A held vertex keeps its retreat but loses its advance; where the wall forces it
    /// outward (a vertex closer than m) the wall still wins. Vertices near a site are held.
    #[test]
    fn held_vertices_do_not_advance() {
        let frame = Frame {
            cost: vec![0.0; 4],
            gradient: vec![0.0; 4],
            rows: Vec::new(),
            wall: vec![
                (f64::NEG_INFINITY, f64::INFINITY),
                (f64::NEG_INFINITY, 0.1),
                (0.05, f64::INFINITY),
                (f64::NEG_INFINITY, f64::INFINITY),
            ],
            weights: vec![[0.0; 10]; 4],
            solid: [0.0; 10],
            distance_seconds: 0.0,
        };
        let (lo, hi) = frame.bounds(0.3, &[true, true, true, false]);
        assert_eq!(lo, vec![-0.3, -0.3, 0.05, -0.3]);
        assert_eq!(hi, vec![0.0, 0.0, 0.05, 0.3]);
        let (lo, hi) = frame.bounds(0.3, &[false; 4]);
        assert_eq!((lo[0], hi[0], hi[1], hi[2]), (-0.3, 0.3, 0.1, 0.3));
        // The polish's hold is strict: no advance, the wall's push outward included.
        let (lo, hi) = frame.bounds_held(0.3, &[true, true, true, false], true);
        assert_eq!(lo, vec![-0.3, -0.3, 0.0, -0.3]);
        assert_eq!(hi, vec![0.0, 0.0, 0.0, 0.3]);
        let void = TriMesh {
            positions: vec![DVec3::ZERO, DVec3::new(2.9, 0.0, 0.0), DVec3::new(3.1, 0.0, 0.0)],
            triangles: vec![[0, 1, 2]],
        };
        assert_eq!(held_vertices(&void, &[DVec3::ZERO], 3.0), vec![true, true, false]);
        assert_eq!(held_vertices(&void, &[], 3.0), vec![false; 3]);
    }
}
