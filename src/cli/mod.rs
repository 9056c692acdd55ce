//! The commands behind the `keel` binary: each turns parsed flags into library calls,
//! writes its files through a staging folder, and prints what a maker needs to know.

pub mod bench;
pub mod demo;
pub mod inspect;
pub mod material;
pub mod progress;

pub use bench::bench;
pub use demo::demo;
pub use inspect::{inspect, InspectArgs};

use clap::Args;
use glam::{DVec2, DVec3};
use keel::apps::bound::{self, BoundProblem};
use keel::apps::goal::{finite, num};
use keel::apps::report::{Input, Printing, Reading, Report};
use keel::apps::{self, output::Staged, run, support, CarveOptions, CarveOutcome};
use keel::error::{KeelError, MeshDefect, Result};
use keel::mesh::{check, io, shapes, shells, TriMesh};
use material::{MaterialArgs, UnitArgs};
use std::path::{Path, PathBuf};

pub use keel::error::exit;

/// What a model is read for: inspection takes several parts and cavities as one rigid body;
/// carving needs a single solid part without a cavity of its own.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum Purpose {
    Inspect,
    Carve,
}

/// Reads and validates a model in millimetres, telling the user what was repaired.
pub fn load_model(path: &Path) -> Result<TriMesh> {
    load_model_as(path, &UnitArgs::default(), Purpose::Inspect)
}

/// Reads a model, scales it to millimetres (`--units`/`--scale`), validates it, and applies
/// the shell policy of `purpose`: for carving, several separate parts or an internal cavity
/// are refused ([`MeshDefect::SeparateParts`], [`MeshDefect::InternalCavity`]); for inspection
/// they are reported and taken as one rigid body with empty cavities. A model whose size
/// suggests another unit gets a warning naming it, unless a unit was given.
pub fn load_model_as(path: &Path, units: &UnitArgs, purpose: Purpose) -> Result<TriMesh> {
    let mesh = units.apply(io::read_mesh(path)?)?;
    let what = path.display().to_string();
    let invalid = |defect| KeelError::InvalidMesh { what: what.clone(), defect };
    let (mesh, info) = check::validate_model(mesh).map_err(invalid)?;
    if info.flipped {
        eprintln!("keel: note: {what} was inside-out (negative volume); its orientation was flipped");
    }
    let s = shells::shells(&mesh);
    if s.misnested > 0 {
        return Err(invalid(MeshDefect::MisnestedShells { count: s.misnested }));
    }
    match purpose {
        Purpose::Carve if s.cavities() > 0 => return Err(invalid(MeshDefect::InternalCavity { count: s.cavities() })),
        Purpose::Carve if s.parts() > 1 => return Err(invalid(MeshDefect::SeparateParts { count: s.parts() })),
        Purpose::Inspect if s.volumes.len() > 1 => eprintln!(
            "keel: note: {what} has {} shells: {} solid part(s) and {} internal cavity/cavities (inward-facing \
             shells); taken as one rigid body, cavities empty",
            s.volumes.len(),
            s.parts(),
            s.cavities()
        ),
        _ => {}
    }
    if !s.nesting_checked {
        eprintln!(
            "keel: note: {what} has {} shells, more than the {} whose nesting is checked: overlapping parts or a \
             cavity outside all material would go unnoticed (their volumes count as they are)",
            s.volumes.len(),
            shells::MAX_NESTING_CHECK
        );
    }
    if !units.given() {
        if let Some(w) = material::size_warning(&what, &mesh) {
            eprintln!("keel: warning: {w}");
        }
    }
    Ok(mesh)
}

/// Refuses an `--out` that cannot become a result directory, before any work is done: an
/// existing file, a path under a file, or a place where nothing can be written. Creates
/// nothing (a probe folder is made and removed).
pub fn check_out_dir(out: &Path) -> Result<()> {
    let bad = |why: String| KeelError::InvalidArgument(format!("--out {}: {why}", out.display()));
    if out.exists() && !out.is_dir() {
        return Err(bad("is an existing file, not a directory; give a directory (created if missing)".into()));
    }
    let mut base = out;
    while !base.exists() {
        base = match base.parent() {
            Some(p) if !p.as_os_str().is_empty() => p,
            _ => Path::new("."),
        };
    }
    if !base.is_dir() {
        return Err(bad(format!("{} is a file, so no directory can be made under it", base.display())));
    }
    let probe = base.join(format!(".keel-probe-{}", std::process::id()));
    std::fs::create_dir(&probe)
        .and_then(|()| std::fs::remove_dir(&probe))
        .map_err(|e| bad(format!("cannot write in {}: {e}; give a writable directory", base.display())))
}

/// Refuses a model that writing the result into `out` would replace (say `--out d` for the
/// model `d/hollow.stl`), before any work is done.
pub fn check_model_outside_result(model: &Path, out: &Path) -> Result<()> {
    let (Ok(m), Ok(o)) = (model.canonicalize(), out.canonicalize()) else { return Ok(()) };
    // Lower case: on a file system that ignores case, Hollow.STL is hollow.stl.
    let name = m.file_name().map(|n| n.to_string_lossy().to_lowercase()).unwrap_or_default();
    if m.parent() == Some(o.as_path()) && apps::output::replaced_by_a_result(&name) {
        return Err(KeelError::InvalidArgument(format!(
            "the model {} is a result file of --out {}: writing the result would replace it; give another \
             --out, or copy the model elsewhere first",
            model.display(),
            out.display()
        )));
    }
    Ok(())
}

/// Parses a comma-triple or pair given as an option value that may start with '-'.
fn numbers(s: &str) -> std::result::Result<Vec<f64>, std::num::ParseFloatError> {
    s.split(',').map(|t| t.trim().parse::<f64>()).collect()
}

/// Parses "x,y,z" (mm).
pub fn parse_vec3(s: &str) -> std::result::Result<DVec3, String> {
    let v = numbers(s).map_err(|_| format!("expected three numbers X,Y,Z, got '{s}'"))?;
    match v[..] {
        [x, y, z] if v.iter().all(|c| c.is_finite()) => Ok(DVec3::new(x, y, z)),
        _ => Err(format!("expected three finite numbers X,Y,Z, got '{s}'")),
    }
}

/// Parses "x,y" (mm).
pub fn parse_vec2(s: &str) -> std::result::Result<DVec2, String> {
    let v = numbers(s).map_err(|_| format!("expected two numbers X,Y, got '{s}'"))?;
    match v[..] {
        [x, y] if v.iter().all(|c| c.is_finite()) => Ok(DVec2::new(x, y)),
        _ => Err(format!("expected two finite numbers X,Y, got '{s}'")),
    }
}

/// The model turned so that the direction `up` of its file points along +z (`--up`).
pub fn turn_up(mesh: &TriMesh, up: DVec3) -> Result<TriMesh> {
    // Scaled by its largest component first, so that a direction of any finite size has a length.
    let big = up.abs().max_element();
    if !(big > 0.0 && big.is_finite()) {
        return Err(KeelError::InvalidArgument(format!("--up must be a non-zero finite direction, got {up}")));
    }
    let r = glam::DQuat::from_rotation_arc((up / big).normalize(), DVec3::Z);
    Ok(mesh.transformed(glam::DMat3::from_quat(r), DVec3::ZERO))
}

/// Flags shared by the carving commands.
#[derive(Args, Clone, Debug)]
pub struct CommonArgs {
    #[command(flatten)]
    pub material: MaterialArgs,
    #[command(flatten)]
    pub units: UnitArgs,
    /// Weight of the smoothness energy of the void (Eqs. 23-24; 0 = off).
    #[arg(long = "smooth", default_value_t = 0.0)]
    pub smooth: f64,
    /// Target number of vertices of the void's mesh.
    #[arg(long, default_value_t = 4000)]
    pub void_vertices: usize,
    /// Every step is carved at no more than this many void vertices first; then the void is
    /// re-meshed to --void-vertices and the last step (which keeps what the others reached)
    /// runs again there; 0 carves every step at --void-vertices (the paper's schedule).
    #[arg(long, default_value_t = keel::apps::COARSE_VERTICES)]
    pub coarse_vertices: usize,
    /// Iteration cap per optimization step.
    #[arg(long, default_value_t = 300)]
    pub max_iterations: usize,
    /// No progress bars.
    #[arg(long)]
    pub quiet: bool,
    /// Turn the model so that this direction of its file points up (X,Y,Z); the outputs are
    /// in the turned pose. Default: the file's own z is up.
    #[arg(long, value_parser = parse_vec3, allow_hyphen_values = true)]
    pub up: Option<DVec3>,
    /// Output directory.
    #[arg(long)]
    pub out: PathBuf,
}

impl CommonArgs {
    /// Reads and validates the model, turned so that `--up` points along +z.
    fn load(&self, path: &Path) -> Result<TriMesh> {
        check_out_dir(&self.out)?;
        check_model_outside_result(path, &self.out)?;
        self.material.density()?;
        let mesh = load_model_as(path, &self.units, Purpose::Carve)?;
        match self.up {
            None => Ok(mesh),
            Some(up) => turn_up(&mesh, up),
        }
    }

    /// The input section of report.json.
    fn input(&self, model: &Path) -> Input {
        Input {
            model: model.to_string_lossy().into(),
            reading: Some(Reading {
                up: self.up.map(|u| [u.x, u.y, u.z]),
                material: self.material.material.map(|m| m.name().to_string()),
                units_to_mm: self.units.factor().ok(),
            }),
            ..Default::default()
        }
    }

    fn options(&self, thickness: f64) -> Result<CarveOptions> {
        let density = self.material.density()?;
        let mut o = CarveOptions {
            thickness,
            density,
            void_vertices: self.void_vertices,
            coarse_vertices: self.coarse_vertices,
            ..Default::default()
        };
        o.optimizer.smooth_weight = self.smooth;
        o.optimizer.max_iterations = self.max_iterations;
        o.optimizer.progress = (!self.quiet).then(|| std::sync::Arc::new(progress::Bars) as _);
        Ok(o)
    }

    /// Records the printing assumption (and for resin the trapped-resin warning) in the report.
    fn printing(&self, rep: &mut Report, out: &CarveOutcome) -> Result<()> {
        let void = keel::mass::Moments::of_mesh(&out.void).volume();
        rep.printing = Some(Printing {
            assumption: self.material.assumption()?,
            warning: self.material.resin_warning(void, out.after.mass, out.before.mass),
        });
        Ok(())
    }

    /// Records the printing assumption, writes the result directory, and concludes with the
    /// summary.
    fn finish(&self, app: run::AppOutcome, summary: String) -> Result<u8> {
        let run::AppOutcome { report: mut rep, carve: out } = app;
        self.printing(&mut rep, &out)?;
        write_result(&self.out, &out, &rep)?;
        Ok(self.conclude(&rep, summary))
    }

    /// Prints the summary, the printing assumption, any warning and whether the goal was met;
    /// the exit status: 0 when the goal is met, 5 when not.
    fn conclude(&self, rep: &Report, summary: String) -> u8 {
        println!("{summary}");
        if let Some(p) = &rep.printing {
            println!("{}", p.assumption);
            if let Some(w) = &p.warning {
                eprintln!("keel: warning: {w}");
            }
        }
        goal_status(rep)
    }
}

/// The notes an application has for the maker, on standard error.
pub fn print_notes(notes: &[String]) {
    for n in notes {
        eprintln!("keel: note: {n}");
    }
}

/// The exit status a report's goal gives, printing why when it is missed.
pub fn goal_status(rep: &Report) -> u8 {
    if rep.goal_met {
        return exit::OK;
    }
    println!("{}", rep.goal.not_met_text());
    exit::GOAL_NOT_MET
}

#[derive(Args, Debug)]
pub struct CarveArgs {
    /// Model (.obj or .stl, mm, z up).
    pub model: PathBuf,
    /// Where the centre of mass should go (mm): X,Y,Z.
    #[arg(long, value_parser = parse_vec3, allow_hyphen_values = true)]
    pub target_com: DVec3,
    /// Minimum wall thickness (mm).
    #[arg(long, default_value_t = 1.5)]
    pub thickness: f64,
    #[command(flatten)]
    pub common: CommonArgs,
}

#[derive(Args, Debug)]
pub struct FloatArgs {
    pub model: PathBuf,
    /// Immersion depth below the waterline, from the model's lowest point (mm).
    #[arg(long)]
    pub draft: f64,
    #[arg(long, default_value_t = 1.0)]
    pub thickness: f64,
    /// Fluid density (kg/m³).
    #[arg(long, default_value_t = keel::units::WATER_DENSITY)]
    pub fluid_density: f64,
    #[command(flatten)]
    pub common: CommonArgs,
}

#[derive(Args, Debug)]
pub struct SpinArgs {
    pub model: PathBuf,
    #[arg(long, default_value_t = 1.0)]
    pub thickness: f64,
    /// Contact point with the ground (mm), on the surface at the bottom (within 1 % of the
    /// bounding box's diagonal); default: the lowest point.
    #[arg(long, value_parser = parse_vec3, allow_hyphen_values = true)]
    pub contact: Option<DVec3>,
    #[command(flatten)]
    pub common: CommonArgs,
}

#[derive(Args, Debug)]
pub struct StandArgs {
    pub model: PathBuf,
    #[arg(long, default_value_t = 1.5)]
    pub thickness: f64,
    /// Vertices within this height of the lowest point touch the ground (mm).
    #[arg(long, default_value_t = 0.5)]
    pub contact_tolerance: f64,
    /// Where the centre of mass should stand over (mm); default: the support polygon's centroid.
    #[arg(long, value_parser = parse_vec2, allow_hyphen_values = true)]
    pub target: Option<DVec2>,
    #[command(flatten)]
    pub common: CommonArgs,
}

/// `keel bound`: what float or stand can achieve at best, before carving.
#[derive(Args, Debug)]
pub struct BoundArgs {
    pub model: PathBuf,
    /// float or stand.
    #[arg(long)]
    pub app: String,
    /// float: immersion depth from the lowest point (mm).
    #[arg(long)]
    pub draft: Option<f64>,
    /// Minimum wall thickness (mm; default 1.0 for float, 1.5 for stand, as those commands).
    #[arg(long)]
    pub thickness: Option<f64>,
    /// Fluid density (kg/m³).
    #[arg(long, default_value_t = keel::units::WATER_DENSITY)]
    pub fluid_density: f64,
    /// stand: vertices within this height of the lowest point touch the ground (mm).
    #[arg(long, default_value_t = 0.5)]
    pub contact_tolerance: f64,
    /// stand: the point the centre of mass must stand over (mm); default the support centroid.
    #[arg(long, value_parser = parse_vec2, allow_hyphen_values = true)]
    pub target: Option<DVec2>,
    /// Cell size of the bound's grid (mm); default: about 200 000 cells over the bounding box.
    #[arg(long)]
    pub resolution: Option<f64>,
    /// Print the bound as JSON.
    #[arg(long)]
    pub json: bool,
    #[command(flatten)]
    pub material: MaterialArgs,
    #[command(flatten)]
    pub units: UnitArgs,
}

pub fn bound_cmd(a: &BoundArgs) -> Result<u8> {
    // An option of the other application is a mistake, not something to ignore.
    let stray = match a.app.as_str() {
        "float" => {
            a.target.map(|_| "--target is for --app stand (float's centre of mass goes over its centre of buoyancy)")
        }
        "stand" => a.draft.map(|_| "--draft is for --app float (stand has no waterline)"),
        _ => None,
    };
    if let Some(why) = stray {
        return Err(KeelError::InvalidArgument(why.into()));
    }
    let density = a.material.density()?;
    let outer = load_model_as(&a.model, &a.units, Purpose::Carve)?;
    let height = outer.bbox().extent().z;
    let (problem, thickness, what) = match a.app.as_str() {
        "float" => {
            let draft = a.draft.ok_or_else(|| KeelError::InvalidArgument("--app float needs --draft MM".into()))?;
            let t = apps::float_target(&outer, draft, density, a.fluid_density)?;
            let what = format!("floating level at {draft} mm draft");
            (
                BoundProblem::Float { target_volume: t.target_volume, cob: t.cob, density },
                a.thickness.unwrap_or(1.0),
                what,
            )
        }
        "stand" => {
            support::check_contact_tolerance(a.contact_tolerance)?;
            let poly = support::support_polygon(&outer, a.contact_tolerance);
            let (area, centroid) = support::polygon_area_centroid(&poly);
            if poly.len() < 3 || area < 1e-6 {
                return Err(KeelError::Infeasible("no support polygon: the model cannot stand in this pose".into()));
            }
            let target = a.target.unwrap_or(centroid);
            if support::inside_distance(&poly, target) <= 0.0 {
                return Err(KeelError::Infeasible(format!(
                    "the target ({:.2}, {:.2}) mm lies outside the support polygon, so the model cannot stand \
                     over it; choose a point inside it (its centroid is ({:.2}, {:.2}) mm)",
                    target.x, target.y, centroid.x, centroid.y
                )));
            }
            let what = format!("standing over ({:.2}, {:.2}) mm", target.x, target.y);
            (BoundProblem::Stand { target }, a.thickness.unwrap_or(1.5), what)
        }
        other => return Err(KeelError::InvalidArgument(format!("--app must be float or stand, got '{other}'"))),
    };
    let b = bound::lower_bound(&outer, problem, thickness, a.resolution)?;
    if a.json {
        let text = serde_json::to_string_pretty(&b.figures(None, height))
            .map_err(|e| KeelError::Internal(format!("cannot serialise the bound: {e}")))?;
        println!("{text}");
    } else {
        println!(
            "{what} with a {thickness} mm wall: no carving can bring the centre of mass below {:.2} mm \
             ({:.2} mm above the base; bound on {:.2} mm cells{}; {:.2} s)",
            b.c_z_min,
            b.c_z_min - outer.bbox().min.z,
            b.resolution,
            error_text(b.discretisation_error, b.dual_converged),
            b.seconds
        );
    }
    Ok(exit::OK)
}

/// The simulated time `keel validate --seconds` may ask for (s): a hundred steps at least
/// (the scenarios step at 1 ms or less), and short enough to finish.
const MIN_SIM_SECONDS: f64 = 0.1;
const MAX_SIM_SECONDS: f64 = 600.0;

#[derive(Args, Debug)]
pub struct ValidateArgs {
    /// A result directory written by keel float/spin/stand/carve.
    pub dir: PathBuf,
    /// Run only this scenario (stand, spin or float).
    #[arg(long)]
    pub scenario: Option<String>,
    /// Simulated duration (s) of each run.
    #[arg(long)]
    pub seconds: Option<f64>,
    /// Spin rate (rad/s) for the spin scenario.
    #[arg(long)]
    pub rate: Option<f64>,
    /// Print validation.json to standard output.
    #[arg(long)]
    pub json: bool,
}

/// Writes a carving result: interior.obj, hollow.stl, outer.obj, report.json, trace.json and
/// convergence.png together, then the figures that follow from them (section.png, gz.png).
/// hollow.stl is read back and checked against the report before anything is committed
/// ([`apps::printable::check_printable`]).
pub fn write_result(dir: &Path, out: &CarveOutcome, report: &Report) -> Result<()> {
    let mut staged = Staged::new(dir)?;
    staged.mesh("interior.obj", &out.void)?;
    let mut hollow = out.outer.clone();
    hollow.append(&out.void.reversed());
    staged.mesh("hollow.stl", &hollow)?;
    write_hollow_3mf(&staged.staging_path("hollow.3mf"), &hollow, report)?;
    staged.add_existing("hollow.3mf");
    staged.mesh("outer.obj", &out.outer)?;
    let promise = apps::printable::Promise {
        outer_triangles: out.outer.triangle_count(),
        density: num(report.input.density_kg_m3),
        volume_mm3: num(Some(report.after.volume_mm3)),
        after: &out.after,
        min_wall_mm: num(Some(report.min_wall_mm)),
        thickness_mm: out.wall.required_mm,
    };
    apps::printable::check_printable(&staged.staging_path("hollow.stl"), &promise)?;
    staged.json("report.json", report)?;
    staged.json("trace.json", &out.trace)?;
    keel::plot::write_convergence(&staged.staging_path("convergence.png"), &out.trace, &out.steps)?;
    staged.add_existing("convergence.png");
    staged.add_existing("convergence.svg");
    for p in keel::plot::figures::result_figures(&staged.staging_path(""))? {
        if let Some(name) = p.file_name() {
            staged.add_existing(&name.to_string_lossy());
        }
    }
    staged.commit()?;
    for s in &out.steps {
        if s.stop == keel::carve::optimize::StopReason::IterationCap {
            eprintln!(
                "keel: note: step '{}' stopped at the iteration cap ({} iterations) before converging; \
                 raise --max-iterations to let it finish",
                s.name, s.iterations
            );
        }
    }
    Ok(())
}

/// hollow.3mf: the printable mesh as one 3MF object in millimetres, with keel's version, the
/// application and the wall in the metadata.
fn write_hollow_3mf(path: &Path, hollow: &TriMesh, report: &Report) -> Result<()> {
    let app = &report.app;
    let wall = num(Some(report.min_wall_mm));
    let asked = num(report.input.thickness_mm);
    let version = env!("CARGO_PKG_VERSION");
    let meta = [
        ("Title", format!("keel {app} result")),
        ("Application", format!("keel {version}")),
        (
            "Description",
            format!(
                "Carved by keel {version} (keel {app}): the outer surface and the reversed void in one object; \
             wall thickness asked {asked} mm, smallest wall {wall:.3} mm. Print the solid region solid (100 % infill)."
            ),
        ),
        ("Designer", "keel".to_string()),
    ];
    keel::mesh::threemf::write_3mf(path, hollow, &format!("keel {app} (hollow)"), &meta)
}

fn wall_text(out: &CarveOutcome) -> String {
    if out.void.triangles.is_empty() {
        return format!("no void left (the model prints solid), {:.0} s", out.seconds);
    }
    format!("walls ≥ {:.2} mm on every face (exact), {:.0} s", out.wall.min_wall_mm, out.seconds)
}

/// Writes `mesh` to `path` through a file beside it, renamed into place when complete: an
/// error (a full disk, a size limit) leaves no partial file. A path that is a link or a
/// device is written through, as given.
fn write_whole(path: &Path, mesh: &TriMesh) -> Result<()> {
    if std::fs::symlink_metadata(path).is_ok_and(|m| !m.is_file()) {
        return io::write_mesh(path, mesh);
    }
    let name = path.file_name().map(|n| n.to_string_lossy().into_owned()).unwrap_or_default();
    let ext = path.extension().map(|e| e.to_string_lossy().into_owned()).unwrap_or_default();
    // The temporary keeps the extension, which says the format.
    let tmp = path.with_file_name(format!(".{name}.keel-{}.{ext}", std::process::id()));
    let result = io::write_mesh(&tmp, mesh).and_then(|()| {
        std::fs::rename(&tmp, path).map_err(|e| KeelError::Output { path: path.to_path_buf(), reason: e.to_string() })
    });
    if result.is_err() {
        let _ = std::fs::remove_file(&tmp);
    }
    result
}

pub fn shapes(name: &str, size: f64, resolution: u32, out: &Path) -> Result<u8> {
    if !(size > 0.0 && size.is_finite()) {
        return Err(KeelError::InvalidArgument(format!("--size must be positive, got {size}")));
    }
    io::check_format(out)?;
    if out.is_dir() {
        return Err(KeelError::InvalidArgument(format!("--out {} is a directory; give a file name", out.display())));
    }
    let parent = out.parent().filter(|p| !p.as_os_str().is_empty()).unwrap_or(Path::new("."));
    if !parent.is_dir() {
        return Err(KeelError::InvalidArgument(format!(
            "--out {}: {} is not an existing directory; make it first",
            out.display(),
            parent.display()
        )));
    }
    // Spheres and ellipsoids subdivide an icosahedron `resolution` times (20·4^n triangles).
    let max = if matches!(name, "sphere" | "ellipsoid") { 7 } else { 4096 };
    if resolution > max {
        return Err(KeelError::InvalidArgument(format!(
            "--resolution {resolution} is too fine for '{name}' (at most {max}{})",
            if max == 7 { " subdivisions: 327 680 triangles" } else { " segments" }
        )));
    }
    let mesh = match demo::crosscheck_model(name) {
        // The cross-check models have their own fixed size (mm).
        Some(m) => m?,
        None => shapes::by_name(name, size, resolution).ok_or_else(|| {
            KeelError::InvalidArgument(format!(
                "unknown shape '{name}'; choose one of: {}, {}",
                shapes::NAMES.join(", "),
                demo::CROSSCHECK_MODELS.join(", ")
            ))
        })?,
    };
    check::validate_model(mesh.clone()).map_err(|defect| {
        KeelError::InvalidArgument(format!(
            "--size {size} mm gives no valid model ({defect}); give a size a printer can make"
        ))
    })?;
    write_whole(out, &mesh)?;
    println!("wrote {} ({} vertices, {} triangles)", out.display(), mesh.vertex_count(), mesh.triangle_count());
    Ok(0)
}

pub fn carve(a: &CarveArgs) -> Result<u8> {
    let outer = a.common.load(&a.model)?;
    let opts = a.common.options(a.thickness)?;
    let app = run::run_carve(&outer, a.target_com, &opts, a.common.smooth, a.common.input(&a.model))?;
    let summary = format!(
        "centre of mass moved from {:.2} mm to {:.2} mm from the target, {}",
        num(app.report.before.distance_to_target_mm),
        num(app.report.after.distance_to_target_mm),
        wall_text(&app.carve)
    );
    a.common.finish(app, summary)
}

pub fn float(a: &FloatArgs) -> Result<u8> {
    let outer = a.common.load(&a.model)?;
    let opts = a.common.options(a.thickness)?;
    let app = run::run_float(&outer, a.draft, a.fluid_density, &opts, a.common.input(&a.model))?;
    let summary = float_summary(&app.report, &app.carve);
    a.common.finish(app, summary)
}

pub(crate) fn float_summary(rep: &Report, out: &CarveOutcome) -> String {
    let h = rep.after.hydrostatics.as_ref();
    let eq = h.map(|h| &h.equilibrium);
    let (heel, trim) = (num(eq.map(|e| e.heel_deg)), num(eq.map(|e| e.trim_deg)));
    let level = heel.abs().max(trim.abs());
    let gm = num(h.map(|h| h.gm_mm.min));
    format!(
        "{} at {:.1} mm draft (free-floating pose: heel {:.2}°, trim {:.2}°), GM {:.2} mm ({}), {}",
        if level < 0.5 { "floats level" } else { "floats, but not level," },
        num(eq.map(|e| e.draft_mm)),
        heel,
        trim,
        gm,
        if gm > 0.0 { "stable" } else { "UNSTABLE: it will capsize" },
        wall_text(out)
    ) + &bound_text(rep)
        + &tolerance_text(rep)
}

/// "; printing tolerance: …" from report.json's `tolerance`.
pub(crate) fn tolerance_text(rep: &Report) -> String {
    match rep.tolerance.as_ref().map(|t| t.summary.as_str()) {
        Some(s) if !s.is_empty() => format!("; printing tolerance: {s}"),
        _ => String::new(),
    }
}

fn error_text(e: Option<f64>, dual_converged: bool) -> String {
    let error = match e.and_then(finite) {
        Some(e) => format!(", within about {e:.2} mm of the relaxation's optimum"),
        None => ", discretisation error unknown at this resolution".into(),
    };
    if dual_converged {
        error
    } else {
        format!("{error}; its dual stopped short of convergence, so the bound holds but may be looser")
    }
}

/// "; c_z 12.70 mm; no carving can go below 12.62 mm" from report.json's `bound`, when the
/// bound applies to the result (it has a gap); else its note on why not.
pub(crate) fn bound_text(rep: &Report) -> String {
    let Some(b) = &rep.bound else { return String::new() };
    let f = b.figures.as_ref();
    let gap = f.and_then(|f| f.gap_mm).and_then(finite);
    match (f.and_then(|f| finite(f.c_z_min_mm)), finite(rep.after.com_mm[2]), gap) {
        (Some(lo), Some(cz), Some(gap)) => format!(
            "; c_z {cz:.2} mm; no carving can go below {lo:.2} mm (gap {gap:.2} mm, {:.1} % of the height; \
             bound on {:.2} mm cells{})",
            num(f.and_then(|f| f.gap_percent_of_height)),
            num(f.map(|f| f.resolution_mm)),
            error_text(f.and_then(|f| f.discretisation_error_mm), f.is_none_or(|f| f.dual_converged))
        ),
        _ => match &b.note {
            Some(n) => format!("; no optimality bound: {n}"),
            None => String::new(),
        },
    }
}

pub fn spin(a: &SpinArgs) -> Result<u8> {
    let outer = a.common.load(&a.model)?;
    let opts = a.common.options(a.thickness)?;
    opts.check()?;
    run::check_spin_bottom(&outer, a.contact)?;
    let app = run::run_spin(&outer, a.contact, &opts, a.common.input(&a.model))?;
    let summary = spin_summary(&app.report, &app.carve);
    a.common.finish(app, summary)
}

pub(crate) fn spin_summary(rep: &Report, out: &CarveOutcome) -> String {
    let a = rep.after.spin.as_ref();
    let get = |f: fn(&keel::apps::report::SpinMetrics) -> f64| num(a.map(f));
    let (off, tilt, rate) = (get(|s| s.com_axis_offset_mm), get(|s| s.axis_tilt_deg), get(|s| s.min_spin_rate_rad_s));
    let head = if off < 0.01 && tilt < 0.1 {
        "balanced as a top about z".to_string()
    } else {
        let b = rep.before.spin.as_ref();
        format!(
            "will NOT spin true: carving could bring the centre of mass only to {off:.3} mm from the axis \
             through the contact and the largest principal axis to {tilt:.2}° from z (solid: {:.3} mm, {:.2}°); \
             choose another contact point (--contact) or turn the model (--up) so that it rests on a tip \
             under its centre of mass with its broad side horizontal",
            num(b.map(|s| s.com_axis_offset_mm)),
            num(b.map(|s| s.axis_tilt_deg))
        )
    };
    let radius = rep.contact_radius_mm.and_then(finite).unwrap_or(0.0);
    let height = get(|s| s.com_height_mm);
    let head = if radius > height {
        format!(
            "{head} (but it rests on a nearly flat bottom, radius of curvature about {radius:.0} mm, more than \
             its centre of mass is high, {height:.0} mm: tilted, it rolls on its rim rather than spinning on a \
             tip; give it a tip or --contact a point under a rounded part)"
        )
    } else {
        head
    };
    format!(
        "{head}; centre of mass {off:.4} mm off the axis, principal axis {tilt:.4}° from z, I_a/I_c = {:.3}, \
         I_b/I_c = {:.3}; spin it faster than {rate:.1} rad/s ({:.0} rpm); {}",
        get(|s| s.ia_over_ic),
        get(|s| s.ib_over_ic),
        rate * 60.0 / (2.0 * std::f64::consts::PI),
        wall_text(out)
    ) + &tolerance_text(rep)
}

pub fn stand(a: &StandArgs) -> Result<u8> {
    let outer = a.common.load(&a.model)?;
    let opts = a.common.options(a.thickness)?;
    let plan = run::plan_stand(&outer, a.contact_tolerance, a.target, &opts)?;
    print_notes(&plan.notes);
    let app = run::run_stand(&outer, &plan, &opts, a.common.input(&a.model))?;
    let summary = stand_summary(&app.report, &app.carve);
    a.common.finish(app, summary)
}

pub(crate) fn stand_summary(rep: &Report, out: &CarveOutcome) -> String {
    let a = rep.after.stand.as_ref();
    let off = num(a.map(|s| s.com_offset_mm));
    let tip = num(a.map(|s| s.tip_over_angle_deg));
    let inside = a.is_some_and(|s| s.com_inside_support);
    let head = if !inside {
        format!("will NOT stand: the centre of mass stays {off:.2} mm from the target, outside the support polygon")
    } else if !(tip > 0.0) {
        format!(
            "will NOT stand: the centre of mass is {off:.2} mm from the target, inside the support polygon, but the \
             base rolls it off from upright"
        )
    } else if rep.after.target_reached == Some(true) {
        "stands: centre of mass over the target".to_string()
    } else {
        format!("stands, but the target was out of reach: centre of mass {off:.2} mm from it, inside the support")
    };
    format!(
        "{head}; tips over beyond {tip:.1}°, centre of mass {:.1} mm high; {}",
        num(a.map(|s| s.com_height_mm)),
        wall_text(out)
    ) + &bound_text(rep)
        + &tolerance_text(rep)
}

pub fn validate(a: &ValidateArgs) -> Result<u8> {
    if let Some(s) = a.seconds {
        if !(MIN_SIM_SECONDS..=MAX_SIM_SECONDS).contains(&s) {
            return Err(KeelError::InvalidArgument(format!(
                "--seconds {s} is out of range: give {MIN_SIM_SECONDS} to {MAX_SIM_SECONDS} s of simulated time"
            )));
        }
    }
    if let Some(r) = a.rate {
        if !(r > 0.0 && r.is_finite()) {
            return Err(KeelError::InvalidArgument(format!("--rate must be a positive spin rate (rad/s), got {r}")));
        }
    }
    let mut opts = keel::sim::ValidateOptions { seconds: a.seconds, spin_rate_rad_s: a.rate, ..Default::default() };
    if let Some(name) = &a.scenario {
        opts.scenarios = vec![name.parse::<keel::sim::Scenario>()?];
    }
    let rep = keel::sim::validate_dir(&a.dir, &opts)?;
    if a.json {
        let text = serde_json::to_string_pretty(&rep)
            .map_err(|e| KeelError::InvalidArgument(format!("cannot serialise the validation: {e}")))?;
        println!("{text}");
    } else {
        print!("{}", rep.summary());
    }
    Ok(if rep.carved_passed() { exit::OK } else { exit::VALIDATION_FAILED })
}

pub fn plot(dir: &Path) -> Result<u8> {
    for p in keel::plot::figures::result_figures(dir)? {
        println!("wrote {}", p.display());
    }
    Ok(0)
}

#[cfg(test)]
mod tests {
    use super::*;
    use keel::report::{BoundFigures, BoundReport};

    fn with_bound(gap: Option<f64>, note: Option<&str>) -> Report {
        let mut rep = Report::default();
        rep.after.com_mm = [0.0, 0.0, 31.0];
        rep.bound = Some(BoundReport {
            figures: Some(BoundFigures {
                c_z_inner_mm: None,
                c_z_min_mm: 30.0,
                cells_free: 2,
                cells_partial: 3,
                discretisation_error_mm: None,
                dual_converged: true,
                frame_origin_mm: [0.0; 3],
                gap_mm: gap,
                gap_percent_of_height: gap.map(|g| 100.0 * g / 50.0),
                method: "m".into(),
                resolution_mm: 1.5,
                seconds: 0.25,
                threshold_multipliers: [1.0, 0.0, 2.0],
            }),
            note: note.map(String::from),
        });
        rep
    }

    /// The gap is report.json's; a bound that does not apply to the result (no gap) is named
    /// by its note, not printed with a NaN share of the height.
    #[test]
    fn bound_text_prints_the_gap_only_where_the_bound_applies() {
        let applies = bound_text(&with_bound(Some(1.0), None));
        assert!(applies.contains("no carving can go below 30.00 mm (gap 1.00 mm, 2.0 % of the height"), "{applies}");
        let missed = bound_text(&with_bound(None, Some("the carving did not reach the target")));
        assert_eq!(missed, "; no optimality bound: the carving did not reach the target");
        assert!(!missed.contains("NaN"));
    }
}
