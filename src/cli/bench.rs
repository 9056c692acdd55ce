//! `keel bench`: timings and accuracy of every application beside the paper's Tables 1-3,
//! at the commands' default void resolution and at the paper's vertex counts, and how the
//! time per iteration scales with the void's vertex count. On ../shared/meshes when present
//! (or a directory given), else on built-in shapes. Writes table.md/csv and scaling.md/csv/png/svg
//! into `--out` at the end of the run, and prints the tables.

use super::{load_model, print_notes, turn_up};
use clap::Args;
use glam::DVec3;
use keel::apps::goal::num;
use keel::apps::output::Staged;
use keel::apps::report::Report;
use keel::apps::{run, CarveOptions, CarveOutcome};
use keel::error::{KeelError, Result};
use keel::mesh::TriMesh;
use std::fmt::Write as _;
use std::path::{Path, PathBuf};

#[derive(Args, Debug)]
pub struct BenchArgs {
    /// Directory of OBJ meshes (default ../shared/meshes); built-in shapes when none of
    /// blub, elephant, teapot, bunny, spot is there.
    #[arg(long)]
    pub meshes: Option<PathBuf>,
    /// Run on the built-in shapes (hull float, ellipsoid spin, box stand) even where the
    /// mesh directory exists.
    #[arg(long, conflicts_with = "meshes")]
    pub builtin: bool,
    /// Void vertex target of the default-resolution rows (the carving commands' default).
    #[arg(long, default_value_t = 4000)]
    pub void_vertices: usize,
    /// Only the default resolution: no rows at the paper's vertex counts and no scaling table.
    #[arg(long, conflicts_with = "scaling")]
    pub quick: bool,
    /// Only the scaling table and plot (bunny stand, or the box when the meshes are absent,
    /// at 2 000, 4 000, 8 000 and 16 000 void vertices); a full run includes it.
    #[arg(long)]
    pub scaling: bool,
    /// Runs of each row (1-20). The tables give the fastest, the run least disturbed by other
    /// work on the machine, with the slowest beside it; every run must carve the same (same
    /// iterations, void and result, to the bit), or the row fails: the carving may not depend
    /// on timing.
    #[arg(long, default_value_t = 1, value_parser = clap::value_parser!(u32).range(1..=20))]
    pub repeat: u32,
    /// Output directory (created): table.md, table.csv, scaling.md, scaling.csv, scaling.png/.svg.
    #[arg(long, default_value = "results/bench")]
    pub out: PathBuf,
}

/// One row of the paper's Tables 1-3: Init (s), Shrink and the application's steps
/// (iterations, s), Total (s), Surf (% of the time in surface tracking), and the vertex count
/// of its initial interior surface.
struct Paper {
    model: &'static str,
    init: f64,
    shrink: (usize, f64),
    steps: &'static [(usize, f64)],
    total: f64,
    surf: f64,
    initial_surf: usize,
}

const FISH: Paper = Paper {
    model: "Fish",
    init: 7.2,
    shrink: (4, 4.0),
    steps: &[(6, 10.4), (20, 27.7), (29, 35.1)],
    total: 84.3,
    surf: 46.0,
    initial_surf: 7710,
};
const ELEPHANT: Paper = Paper {
    model: "Elephant",
    init: 2.2,
    shrink: (4, 2.7),
    steps: &[(8, 8.0), (7, 6.7), (42, 30.2)],
    total: 49.9,
    surf: 46.9,
    initial_surf: 5517,
};
const TEAPOT: Paper = Paper {
    model: "Teapot",
    init: 2.5,
    shrink: (6, 2.4),
    steps: &[(5, 2.6), (3, 1.5), (83, 29.3)],
    total: 38.4,
    surf: 65.8,
    initial_surf: 3900,
};
const DINOSAUR: Paper = Paper {
    model: "Dinosaur",
    init: 2.7,
    shrink: (6, 4.8),
    steps: &[(64, 54.0), (110, 73.7)],
    total: 135.2,
    surf: 47.9,
    initial_surf: 6629,
};

/// The elephant's file pose (trunk and legs along z) cannot be balanced as a top: its
/// largest principal axis lies horizontal. Turned so that its file's +y points up, it lies
/// on its side with the broad side horizontal.
const ELEPHANT_UP: DVec3 = DVec3::new(0.0, 1.0, 0.0);

/// One benchmark case.
struct Case {
    name: String,
    app: &'static str,
    mesh: TriMesh,
    thickness: f64,
    draft: f64,
    /// The file's direction turned up (`--up`), if any.
    up: Option<DVec3>,
    paper: Option<&'static Paper>,
}

impl Case {
    fn pose(&self) -> String {
        match self.up {
            None => "file".into(),
            Some(u) => format!("up {},{},{}", u.x, u.y, u.z),
        }
    }
}

fn mesh_dir(dir: Option<&Path>) -> PathBuf {
    dir.map(Path::to_path_buf).unwrap_or_else(|| PathBuf::from("../shared/meshes"))
}

/// The bench's models, looked for as `NAME.obj` in the mesh directory: name, application,
/// wall (mm), draft (mm, float), the pose (`--up`) and the paper's closest model.
type Wanted = (&'static str, &'static str, f64, f64, Option<DVec3>, Option<&'static Paper>);
const BENCH_MODELS: [Wanted; 5] = [
    ("blub", "float", 1.0, 30.0, None, Some(&FISH)),
    ("elephant", "spin", 1.0, 0.0, Some(ELEPHANT_UP), Some(&ELEPHANT)),
    ("teapot", "spin", 1.5, 0.0, None, Some(&TEAPOT)),
    ("bunny", "stand", 1.5, 0.0, None, Some(&DINOSAUR)),
    ("spot", "stand", 1.5, 0.0, None, None),
];

fn cases(dir: Option<&Path>, builtin: bool) -> Result<Vec<Case>> {
    let dir = mesh_dir(dir);
    let mut out = Vec::new();
    for (name, app, thickness, draft, up, paper) in BENCH_MODELS {
        let p = dir.join(format!("{name}.obj"));
        if !builtin && p.exists() {
            let mesh = load_model(&p)?;
            let mesh = match up {
                Some(u) => turn_up(&mesh, u)?,
                None => mesh,
            };
            out.push(Case { name: name.into(), app, mesh, thickness, draft, up, paper });
        }
    }
    if out.is_empty() {
        for (name, app, draft) in [("hull", "float", 8.0), ("ellipsoid", "spin", 0.0), ("box", "stand", 0.0)] {
            if let Some(mesh) = keel::mesh::shapes::by_name(name, 100.0, 0) {
                out.push(Case { name: name.into(), app, mesh, thickness: 1.0, draft, up: None, paper: None });
            }
        }
    }
    Ok(out)
}

/// The same application runs as the commands (with their checks and report), files dropped;
/// every step at no more than `coarse_vertices` void vertices first, then the last at
/// `void_vertices` (0: every step at `void_vertices`, the paper's schedule).
fn run_case(case: &Case, void_vertices: usize, coarse_vertices: usize) -> Result<run::AppOutcome> {
    let opts = CarveOptions { thickness: case.thickness, void_vertices, coarse_vertices, ..Default::default() };
    let input = keel::apps::report::Input { model: case.name.clone(), ..Default::default() };
    match case.app {
        "float" => run::run_float(&case.mesh, case.draft, keel::units::WATER_DENSITY, &opts, input),
        "spin" => run::run_spin(&case.mesh, None, &opts, input),
        _ => {
            let plan = run::plan_stand(&case.mesh, 0.5, None, &opts)?;
            print_notes(&plan.notes);
            run::run_stand(&case.mesh, &plan, &opts, input)
        }
    }
}

/// What one run measured.
struct Measured {
    void_start: usize,
    void_end: usize,
    setup: f64,
    /// Iterations and seconds of each step.
    steps: Vec<(usize, f64)>,
    total: f64,
    /// Shares of the total time (%) in tracking, the LP and distance queries.
    tracking: f64,
    lp: f64,
    distance: f64,
    /// The kept quantity's name and error, when the application keeps one besides the
    /// centre of mass.
    kept: Option<(&'static str, f64)>,
    com_error: f64,
    goal_met: bool,
    /// The goal's criteria that were missed (report.json's `goal.criteria`).
    missed: Vec<String>,
    iterations: usize,
    /// Mean over iterations (all attempts of one iteration together) of its wall time (ms),
    /// of that time per void vertex (µs) and of the void's vertex count.
    ms_per_iteration: f64,
    us_per_vertex_iteration: f64,
    mean_void_vertices: f64,
    /// Height of the centre of mass above the base (mm).
    c_z: f64,
    /// Topology changes made locally and globally (re-extractions less the local ones).
    changes: (usize, usize),
    /// Shares (%) of the total time: in attempts with a topology change; in the tracker's
    /// re-meshing, wall passes, contact search and topology changes' extraction and stitching.
    in_changes: f64,
    remesh: f64,
    wall_pass: f64,
    contacts: f64,
    reextract: f64,
}

fn measure(app: &str, rep: &Report, out: &CarveOutcome) -> Measured {
    let (mut tr, mut lp, mut di) = (0.0, 0.0, 0.0);
    let (mut re, mut wa, mut co, mut ex, mut ch) = (0.0, 0.0, 0.0, 0.0, 0.0);
    let (mut local, mut all) = (0, 0);
    for r in &out.trace {
        tr += r.tracking_seconds;
        lp += r.lp_seconds;
        di += r.distance_seconds;
        re += r.remesh_seconds;
        wa += r.wall_pass_seconds;
        co += r.contacts_seconds;
        ex += r.reextract_seconds;
        if r.reextractions > 0 {
            ch += r.wall_seconds;
        }
        local += r.local_reextractions;
        all += r.reextractions;
    }
    let pct = |x: f64| 100.0 * x / out.seconds.max(1e-9);
    // Attempts of one iteration are consecutive records with the same step and iteration.
    let mut iters: Vec<(f64, usize)> = Vec::new();
    let mut last: Option<(&str, usize)> = None;
    for r in &out.trace {
        let key = (r.step.as_str(), r.iteration);
        match iters.last_mut() {
            Some(it) if last == Some(key) => {
                it.0 += r.wall_seconds;
                it.1 = r.void_vertices;
            }
            _ => iters.push((r.wall_seconds, r.void_vertices)),
        }
        last = Some(key);
    }
    let n = iters.len().max(1) as f64;
    let mean = |f: &dyn Fn(&(f64, usize)) -> f64| iters.iter().map(f).sum::<f64>() / n;
    let a = &rep.after;
    let (kept, com_error) = match app {
        "float" => {
            let b = a.balance.as_ref();
            (Some(("volume", num(b.map(|b| b.volume_rel_error)).abs())), num(b.map(|b| b.com_cob_offset_mm)))
        }
        "spin" => {
            let s = a.spin.as_ref();
            (Some(("tilt °", num(s.map(|s| s.axis_tilt_deg)))), num(s.map(|s| s.com_axis_offset_mm)))
        }
        _ => (None, num(a.stand.as_ref().map(|s| s.com_offset_mm))),
    };
    Measured {
        void_start: out.initial_void_vertices,
        void_end: out.void.vertex_count(),
        setup: out.setup_seconds,
        steps: step_cells(&out.steps),
        total: out.seconds,
        tracking: pct(tr),
        lp: pct(lp),
        distance: pct(di),
        kept,
        com_error,
        goal_met: rep.goal_met,
        missed: rep.goal.criteria.iter().filter(|c| !c.met).map(|c| c.quantity.clone()).collect(),
        iterations: out.steps.iter().map(|s| s.iterations).sum(),
        ms_per_iteration: mean(&|i| 1e3 * i.0),
        us_per_vertex_iteration: mean(&|i| 1e6 * i.0 / i.1.max(1) as f64),
        mean_void_vertices: mean(&|i| i.1 as f64),
        c_z: out.after.com.z - out.outer.bbox().min.z,
        changes: (local, all - local),
        in_changes: pct(ch),
        remesh: pct(re),
        wall_pass: pct(wa),
        contacts: pct(co),
        reextract: pct(ex),
    }
}

impl Measured {
    /// What of the carving (not of its timing) differs between two runs, if anything.
    fn differs(&self, o: &Measured) -> Option<String> {
        let same = |a: f64, b: f64| a.to_bits() == b.to_bits() || (a.is_nan() && b.is_nan());
        if self.iterations != o.iterations || self.steps.len() != o.steps.len() {
            return Some(format!("{} iterations against {}", o.iterations, self.iterations));
        }
        if (self.void_start, self.void_end, self.changes) != (o.void_start, o.void_end, o.changes) {
            return Some(format!(
                "void {}/{} vertices and {}/{} changes against {}/{} and {}/{}",
                o.void_start,
                o.void_end,
                o.changes.0,
                o.changes.1,
                self.void_start,
                self.void_end,
                self.changes.0,
                self.changes.1
            ));
        }
        let kept = |m: &Measured| m.kept.map_or(f64::NAN, |k| k.1);
        if !same(self.c_z, o.c_z) || !same(self.com_error, o.com_error) || !same(kept(self), kept(o)) {
            return Some(format!(
                "c_z {} mm, COM error {} mm against {} and {}",
                o.c_z, o.com_error, self.c_z, self.com_error
            ));
        }
        (self.goal_met != o.goal_met).then(|| format!("goal met {} against {}", o.goal_met, self.goal_met))
    }
}

/// One row of the table: a case at one void resolution.
struct Row {
    model: String,
    app: &'static str,
    pose: String,
    /// "default", "paper", "scaling" or [`COARSE_START`].
    resolution: &'static str,
    target: usize,
    input: (usize, usize),
    result: std::result::Result<Measured, String>,
    paper: Option<&'static Paper>,
    /// Runs made, and the slowest's total (s).
    runs: usize,
    slowest: f64,
}

/// The resolution of the one row that carves its first steps coarse, as the commands do.
const COARSE_START: &str = "coarse start";

/// A row: every step at `target` void vertices (the paper's schedule), except for the
/// [`COARSE_START`] row, whose steps before the last run at the commands' default.
fn bench_row(case: &Case, resolution: &'static str, target: usize, repeat: usize) -> Row {
    let coarse = if resolution == COARSE_START { keel::apps::COARSE_VERTICES } else { 0 };
    eprintln!("keel bench: {} {} ({}) at {target} void vertices ({resolution})", case.name, case.app, case.pose());
    let (mut result, mut slowest): (std::result::Result<Measured, String>, f64) = (Err(String::new()), 0.0);
    for run in 0..repeat {
        let this =
            run_case(case, target, coarse).map(|a| measure(case.app, &a.report, &a.carve)).map_err(|e| e.to_string());
        match &this {
            Ok(m) => {
                eprintln!("keel bench:   {:.1} s, {} iterations, goal {}", m.total, m.iterations, yes_no(m.goal_met))
            }
            Err(e) => eprintln!("keel bench:   failed: {e}"),
        }
        if run == 0 {
            slowest = this.as_ref().map_or(0.0, |m| m.total);
            result = this;
            // A row that fails is not run again.
            if result.is_err() {
                break;
            }
            continue;
        }
        let (Ok(first), Ok(m)) = (&result, &this) else {
            result = Err(format!("run {} of {repeat} failed where run 1 did not", run + 1));
            break;
        };
        if let Some(what) = first.differs(m) {
            result = Err(format!(
                "run {} of {repeat} carved differently from run 1 ({what}): the carving depends on timing",
                run + 1
            ));
            break;
        }
        slowest = slowest.max(m.total);
        if m.total < first.total {
            result = this;
        }
    }
    Row {
        model: case.name.clone(),
        app: case.app,
        pose: case.pose(),
        resolution,
        target,
        input: (case.mesh.vertex_count(), case.mesh.triangle_count()),
        result,
        paper: case.paper,
        runs: repeat,
        slowest,
    }
}

/// "yes", or "no: " and the criteria missed.
fn goal_text(m: &Measured) -> String {
    if m.goal_met {
        "yes".into()
    } else {
        format!("no: {}", m.missed.join(", "))
    }
}

fn yes_no(b: bool) -> &'static str {
    if b {
        "yes"
    } else {
        "no"
    }
}

/// A number for the tables: a relative or small error in scientific notation.
fn sci(x: f64) -> String {
    if x.is_finite() {
        format!("{x:.1e}")
    } else {
        "-".into()
    }
}

const TABLE_CAPTION: &str = "\
Columns: *init* is building the distance structure and the initial void (the outer surface \
offset inward by the wall; for float, also the deeper void its Step 1 starts from, the offset \
whose void leaves the target volume), which stands for the paper's Init and Shrink together (there are no \
shrink iterations here); steps 1-3 are, for float, weight = buoyancy, com over cob and lower com \
(the paper's Gravity, Align COM, Lower COM); for spin, com on axis, align axis and spin energy \
(Align COM, Align axis, Spinability); for stand, com over target and lower com (Align COM, Lower \
down COM). *total* includes the polish of the kept quantities after the last step. Tracking, LP \
and distance are shares of the total time (tracking is the paper's Surf %). *kept error*, from \
report.json: float, the relative error of the carved body's volume against the volume that \
weighs as much as the buoyancy at the draft (`after.balance.volume_rel_error`); spin, the angle \
of the largest principal axis from z (`after.spin.axis_tilt_deg`), kept in the last step; stand \
keeps only the centre of mass's horizontal position, which is the COM error. *COM error* (mm): \
the horizontal distance of the centre of mass from the vertical through the centre of buoyancy \
(float), from the spin axis through the contact (spin), from the target over the support's \
centroid (stand). *goal*: report.json's `goal_met`, with the criteria missed (a spin \
result with `contact_radius_over_com_height` missed is balanced, but rests on a bottom flatter \
than its centre of mass is high: it rolls rather than spins). Paper columns are from the closest model of \
its Tables 1-3 (blub float ~ Fish, elephant spin ~ Elephant, teapot spin ~ Teapot, bunny stand \
~ Dinosaur; spot has none); speed-up = paper total / our total. Rows marked *paper* run at the \
paper's initial interior vertex count of that model, *default* at the commands' default, \
*coarse start* as the commands carve a fine void: every step coarse first, then the last again at \
the resolution asked for, its two passes counted together in its column. Times \
are wall-clock seconds on this machine, which may be shared with other work: of the fastest of \
*runs* runs of the row (`--repeat`; every run carved the same, to the bit), *slowest s* the \
slowest's total.";

/// Each step's iterations and seconds, the last step's coarse pass
/// ([`keel::apps::COARSE_SUFFIX`]) counted in the step it precedes.
fn step_cells(steps: &[keel::carve::StepSummary]) -> Vec<(usize, f64)> {
    let mut out: Vec<(usize, f64)> = Vec::new();
    let mut carried = (0, 0.0);
    for s in steps {
        if s.name.ends_with(keel::apps::COARSE_SUFFIX) {
            carried = (carried.0 + s.iterations, carried.1 + s.seconds);
        } else {
            out.push((s.iterations + carried.0, s.seconds + carried.1));
            carried = (0, 0.0);
        }
    }
    out
}

fn it_s(step: Option<&(usize, f64)>) -> String {
    step.map_or("-".into(), |(i, s)| format!("{i}/{s:.1}"))
}

fn table_md(rows: &[Row]) -> String {
    let mut t = String::from(
        "| model | app | pose | void target | input V/T | void V start/end | init s | step 1 it/s | step 2 it/s | \
         step 3 it/s | total s | tracking % | LP % | distance % | kept error | COM error mm | goal | paper model | \
         paper init s | paper shrink it/s | paper step 1 | paper step 2 | paper step 3 | paper total s | \
         paper Surf % | speed-up | runs | slowest s |\n",
    );
    t += &format!("|{}\n", "---|".repeat(28));
    for r in rows {
        let head = format!(
            "| {} | {} | {} | {} ({}) | {}/{} |",
            r.model, r.app, r.pose, r.target, r.resolution, r.input.0, r.input.1
        );
        let paper = match r.paper {
            Some(p) => format!(
                " {} | {} | {} | {} | {} | {} | {} | {} |",
                p.model,
                p.init,
                it_s(Some(&p.shrink)),
                it_s(p.steps.first()),
                it_s(p.steps.get(1)),
                it_s(p.steps.get(2)),
                p.total,
                p.surf
            ),
            None => " - | - | - | - | - | - | - | - |".into(),
        };
        match &r.result {
            Ok(m) => {
                let kept = m.kept.map_or("= COM".into(), |(q, e)| format!("{q} {}", sci(e)));
                let speedup = r.paper.map_or("-".into(), |p| format!("{:.1}×", p.total / m.total));
                let _ = writeln!(
                    t,
                    "{head} {}/{} | {:.2} | {} | {} | {} | {:.1} | {:.0} | {:.0} | {:.0} | {kept} | {} | {} |{paper} {speedup} | {} | {:.1} |",
                    m.void_start,
                    m.void_end,
                    m.setup,
                    it_s(m.steps.first()),
                    it_s(m.steps.get(1)),
                    it_s(m.steps.get(2)),
                    m.total,
                    m.tracking,
                    m.lp,
                    m.distance,
                    sci(m.com_error),
                    goal_text(m),
                    r.runs,
                    r.slowest
                );
            }
            Err(e) => {
                let _ = writeln!(
                    t,
                    "{head} failed: {} |{}{paper} - | {} | - |",
                    e.replace('|', "/"),
                    " - |".repeat(11),
                    r.runs
                );
            }
        }
    }
    t
}

/// The CSV header of table.csv.
pub const TABLE_CSV_HEADER: &str = "model,app,pose,resolution,void_target,input_vertices,input_triangles,\
void_start,void_end,init_s,step1_iterations,step1_s,step2_iterations,step2_s,step3_iterations,step3_s,\
total_s,tracking_pct,lp_pct,distance_pct,kept_quantity,kept_error,com_error_mm,goal_met,goal_missed,paper_model,\
paper_init_s,paper_shrink_iterations,paper_shrink_s,paper_step1_iterations,paper_step1_s,\
paper_step2_iterations,paper_step2_s,paper_step3_iterations,paper_step3_s,paper_total_s,paper_surf_pct,\
speedup,runs,slowest_s,error";

fn csv_field(s: &str) -> String {
    if s.contains([',', '"', '\n']) {
        format!("\"{}\"", s.replace('"', "\"\""))
    } else {
        s.to_string()
    }
}

fn step_csv(step: Option<&(usize, f64)>) -> String {
    step.map_or(",".into(), |(i, s)| format!("{i},{s}"))
}

fn table_csv(rows: &[Row]) -> String {
    let mut t = format!("{TABLE_CSV_HEADER}\n");
    for r in rows {
        let mut f = vec![
            csv_field(&r.model),
            r.app.into(),
            csv_field(&r.pose),
            r.resolution.into(),
            r.target.to_string(),
            r.input.0.to_string(),
            r.input.1.to_string(),
        ];
        match &r.result {
            Ok(m) => {
                f.extend([m.void_start.to_string(), m.void_end.to_string(), m.setup.to_string()]);
                f.extend((0..3).map(|i| step_csv(m.steps.get(i))));
                f.extend([m.total, m.tracking, m.lp, m.distance].map(|x| x.to_string()));
                f.push(m.kept.map_or(String::new(), |k| csv_field(k.0)));
                f.push(m.kept.map_or(String::new(), |k| k.1.to_string()));
                f.extend([m.com_error.to_string(), m.goal_met.to_string(), csv_field(&m.missed.join(" "))]);
            }
            Err(_) => f.extend(std::iter::repeat_n(String::new(), 20)),
        }
        match r.paper {
            Some(p) => {
                f.extend([p.model.to_string(), p.init.to_string(), step_csv(Some(&p.shrink))]);
                f.extend((0..3).map(|i| step_csv(p.steps.get(i))));
                f.extend([p.total.to_string(), p.surf.to_string()]);
            }
            None => f.extend(std::iter::repeat_n(String::new(), 12)),
        }
        let speedup = match (&r.result, r.paper) {
            (Ok(m), Some(p)) => (p.total / m.total).to_string(),
            _ => String::new(),
        };
        f.push(speedup);
        f.push(r.runs.to_string());
        f.push(r.result.as_ref().map_or(String::new(), |_| r.slowest.to_string()));
        f.push(r.result.as_ref().err().map_or(String::new(), |e| csv_field(e)));
        t += &f.join(",");
        t.push('\n');
    }
    t
}

/// Void vertex targets of the scaling table.
const SCALING_TARGETS: [usize; 4] = [2000, 4000, 8000, 16000];

const SCALING_CAPTION: &str = "\
One stand carving per void vertex target. *iterations* counts the optimizer's iterations over \
all steps; *ms/iteration* is the mean wall time of an iteration (all its attempts, with the \
linearisation); *µs/vertex-iteration* is each iteration's time divided by the void's vertex \
count after it, averaged over iterations; *mean void V* is that vertex count averaged; *c_z* is \
the final height of the centre of mass above the base (mm), the last step's objective. *changes*: \
topology changes made locally and by a global re-extraction; *in changes %*: the share of the \
total time spent in attempts that changed the topology. The remaining shares are of the total \
time, by the tracker's own clocks: *re-mesh* (after each move and after each topology change), \
*wall* (the vertex and face wall passes), *contacts* (the search for crossings, near contacts \
and short edges), *extraction* (the topology changes' implicit function, isosurface, its own \
re-meshing and stitching), *LP* and *distance* (the linearisation's distance queries). With \
`--repeat`, each row is the fastest of its runs, which all carved the same.";

/// The scaling table's rows: (target, model, result).
fn scaling_md(rows: &[&Row]) -> String {
    let mut t = format!(
        "| model | target | final void V | mean void V | iterations | total s | ms/iteration | µs/vertex-iteration | \
         c_z mm | goal | changes local/global | in changes % | re-mesh % | wall % | contacts % | extraction % | \
         LP % | distance % |\n{}\n",
        format_args!("|{}", "---|".repeat(18))
    );
    for r in rows {
        match &r.result {
            Ok(m) => {
                let _ = writeln!(
                    t,
                    "| {} {} | {} | {} | {:.0} | {} | {:.1} | {:.0} | {:.1} | {:.2} | {} | {}/{} | {:.0} | {:.0} | \
                     {:.0} | {:.0} | {:.0} | {:.0} | {:.0} |",
                    r.model,
                    r.app,
                    r.target,
                    m.void_end,
                    m.mean_void_vertices,
                    m.iterations,
                    m.total,
                    m.ms_per_iteration,
                    m.us_per_vertex_iteration,
                    m.c_z,
                    goal_text(m),
                    m.changes.0,
                    m.changes.1,
                    m.in_changes,
                    m.remesh,
                    m.wall_pass,
                    m.contacts,
                    m.reextract,
                    m.lp,
                    m.distance
                );
            }
            Err(e) => {
                let _ = writeln!(
                    t,
                    "| {} {} | {} | failed: {} |{}",
                    r.model,
                    r.app,
                    r.target,
                    e.replace('|', "/"),
                    " - |".repeat(15)
                );
            }
        }
    }
    t
}

/// The CSV header of scaling.csv.
pub const SCALING_CSV_HEADER: &str = "model,app,void_target,void_end,mean_void_vertices,iterations,total_s,\
ms_per_iteration,us_per_vertex_iteration,c_z_mm,goal_met,local_changes,global_changes,in_changes_pct,\
remesh_pct,wall_pass_pct,contacts_pct,extraction_pct,lp_pct,distance_pct,error";

fn scaling_csv(rows: &[&Row]) -> String {
    let mut t = format!("{SCALING_CSV_HEADER}\n");
    for r in rows {
        let f = match &r.result {
            Ok(m) => format!(
                "{},{},{},{},{},{},{},{},{},{},{},{},{},{},{},{},{},{},{},{},",
                csv_field(&r.model),
                r.app,
                r.target,
                m.void_end,
                m.mean_void_vertices,
                m.iterations,
                m.total,
                m.ms_per_iteration,
                m.us_per_vertex_iteration,
                m.c_z,
                m.goal_met,
                m.changes.0,
                m.changes.1,
                m.in_changes,
                m.remesh,
                m.wall_pass,
                m.contacts,
                m.reextract,
                m.lp,
                m.distance
            ),
            Err(e) => format!("{},{},{},,,,,,,,,,,,,,,,,,{}", csv_field(&r.model), r.app, r.target, csv_field(e)),
        };
        t += &f;
        t.push('\n');
    }
    t
}

pub fn bench(a: &BenchArgs) -> Result<u8> {
    super::check_out_dir(&a.out)?;
    // The rows' options, checked before any row runs: a bad one fails every row alike.
    CarveOptions { void_vertices: a.void_vertices, ..Default::default() }.check()?;
    if let Some(dir) = &a.meshes {
        if !dir.is_dir() {
            return Err(KeelError::InvalidArgument(format!(
                "--meshes {}: no such directory (give the directory that holds blub.obj, elephant.obj, teapot.obj, \
                 bunny.obj or spot.obj, or leave --meshes out)",
                dir.display()
            )));
        }
        if !BENCH_MODELS.iter().any(|m| dir.join(format!("{}.obj", m.0)).exists()) {
            return Err(KeelError::InvalidArgument(format!(
                "--meshes {}: none of {} is there (without --meshes, the bench runs on built-in shapes when \
                 ../shared/meshes is absent)",
                dir.display(),
                BENCH_MODELS.map(|m| format!("{}.obj", m.0)).join(", ")
            )));
        }
    }
    let all = cases(a.meshes.as_deref(), a.builtin)?;
    let repeat = a.repeat as usize;
    let mut rows: Vec<Row> = Vec::new();
    if !a.scaling {
        for case in &all {
            rows.push(bench_row(case, "default", a.void_vertices, repeat));
        }
        if !a.quick {
            for case in &all {
                if let Some(p) = case.paper {
                    rows.push(bench_row(case, "paper", p.initial_surf, repeat));
                }
            }
        }
    }
    // The scaling runs: bunny stand, or the box stand on built-in shapes; a row of the table
    // at the same target is reused.
    let mut scaling: Vec<Row> = Vec::new();
    let scaled = all.iter().find(|c| c.name == "bunny").or_else(|| all.iter().find(|c| c.name == "box"));
    if !a.quick {
        if let Some(case) = scaled {
            for target in SCALING_TARGETS {
                if !rows.iter().any(|r| r.model == case.name && r.target == target) {
                    scaling.push(bench_row(case, "scaling", target, repeat));
                }
            }
        }
    }
    // The largest scaling target once more as the commands carve it: coarse first.
    let coarse_row = scaled.filter(|_| !a.quick).map(|case| {
        let mut r = bench_row(case, COARSE_START, SCALING_TARGETS[SCALING_TARGETS.len() - 1], repeat);
        r.model = format!("{} (coarse first, at ≤ {})", r.model, keel::apps::COARSE_VERTICES);
        r
    });
    let mut staged = Staged::new(&a.out)?;
    if !a.scaling {
        let md = format!("{}\n{TABLE_CAPTION}\n", table_md(&rows));
        print!("{md}");
        staged.bytes("table.md", md.as_bytes())?;
        staged.bytes("table.csv", table_csv(&rows).as_bytes())?;
    }
    if let Some(case) = scaled.filter(|_| !a.quick) {
        let mut s: Vec<&Row> = rows.iter().chain(&scaling).filter(|r| r.model == case.name).collect();
        s.retain(|r| SCALING_TARGETS.contains(&r.target));
        s.sort_by_key(|r| r.target);
        s.dedup_by_key(|r| r.target);
        let points: Vec<(f64, f64)> = s
            .iter()
            .filter_map(|r| r.result.as_ref().ok())
            .map(|m| (m.mean_void_vertices, m.ms_per_iteration))
            .collect();
        s.extend(coarse_row.as_ref());
        let md = format!("{}\n{SCALING_CAPTION}\n", scaling_md(&s));
        println!();
        print!("{md}");
        staged.bytes("scaling.md", md.as_bytes())?;
        staged.bytes("scaling.csv", scaling_csv(&s).as_bytes())?;
        let title = format!("Time per iteration against void size ({} {})", case.name, case.app);
        keel::plot::bench::write_scaling(&staged.staging_path("scaling.png"), &points, &title)?;
        staged.add_existing("scaling.png");
        staged.add_existing("scaling.svg");
    }
    for p in staged.commit()? {
        eprintln!("keel bench: wrote {}", p.display());
    }
    Ok(0)
}

#[cfg(test)]
mod tests {
    use super::*;

    fn measured(total: f64, c_z: f64, iterations: usize) -> Measured {
        Measured {
            void_start: 100,
            void_end: 90,
            setup: 0.1,
            steps: vec![(iterations, total)],
            total,
            tracking: 50.0,
            lp: 1.0,
            distance: 1.0,
            kept: Some(("volume", 1e-4)),
            com_error: 1e-3,
            goal_met: true,
            missed: Vec::new(),
            iterations,
            ms_per_iteration: 10.0,
            us_per_vertex_iteration: 5.0,
            mean_void_vertices: 95.0,
            c_z,
            changes: (2, 1),
            in_changes: 10.0,
            remesh: 10.0,
            wall_pass: 10.0,
            contacts: 10.0,
            reextract: 10.0,
        }
    }

    /// Runs that differ only in their times carve the same; a centre of mass one ulp higher,
    /// or one iteration more, is a different carving.
    #[test]
    fn repeated_runs_compare_the_carving_not_the_clock() {
        let a = measured(2.0, 30.0, 40);
        assert_eq!(a.differs(&measured(2.7, 30.0, 40)), None);
        let up = measured(2.0, f64::from_bits(30f64.to_bits() + 1), 40);
        assert!(a.differs(&up).is_some_and(|w| w.contains("c_z")));
        assert!(a.differs(&measured(2.0, 30.0, 41)).is_some_and(|w| w.contains("41 iterations")));
    }
}
