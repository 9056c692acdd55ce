//! The applications of the paper's §4 (float, spin, stand) and the generic "move the
//! centre of mass to a point" (Eq. 2), each a sequence of optimizer steps with the
//! error-compensated kept quantities of Eqs. 30-45, followed by a polish.
//!
//! Each application works in the paper's frame (the model translated so that the
//! centre of buoyancy, the contact point or the support centroid is the origin); all
//! meshes and numbers it returns are in the input model's own coordinates.

pub mod bound;
pub mod goal;
pub mod output;
pub mod printable;
pub mod report;
pub mod run;
pub mod support;
pub mod tolerance;

use crate::carve::objectives::{self, Expr};
use crate::carve::optimize::IterationRecord;
use crate::carve::{Carver, Keep, OptimizerOptions, Step, StepSummary};
use crate::error::{KeelError, Result};
use crate::mass::{MassProperties, Moments};
use crate::mesh::TriMesh;
use crate::track::TrackParams;
use crate::units::{KG_M3_TO_KG_MM3, KG_TO_G, MATERIAL_DENSITY};
use glam::DVec3;

/// Options shared by every application.
#[derive(Clone, Debug)]
pub struct CarveOptions {
    /// Minimum wall thickness m (mm).
    pub thickness: f64,
    /// Material density (kg/m³, default 1200: PLA-like).
    pub density: f64,
    /// Target number of void vertices; sets the tracker's edge length (default 4000).
    pub void_vertices: usize,
    /// The steps run at no more than this many void vertices first (default
    /// [`COARSE_VERTICES`]; 0 = every step at `void_vertices`): a finer void is carved coarse
    /// first, the last step included, then re-meshed to its own resolution, where the last
    /// step runs again and keeps what the earlier ones reached.
    pub coarse_vertices: usize,
    pub optimizer: OptimizerOptions,
}

/// The void resolution of the coarse steps ([`CarveOptions::coarse_vertices`]).
pub const COARSE_VERTICES: usize = 4000;

/// The range of void vertex counts a carving may ask for: below it the void is a few dozen
/// vertices whatever is asked (too coarse to carve anything), above it the tracker's grid
/// outgrows memory.
pub const MIN_VOID_VERTICES: usize = 50;
pub const MAX_VOID_VERTICES: usize = 200_000;

/// The thinnest wall a carving takes (mm): below what resin printers make.
pub const MIN_WALL_MM: f64 = 0.1;

impl Default for CarveOptions {
    fn default() -> Self {
        CarveOptions {
            thickness: 1.5,
            density: MATERIAL_DENSITY,
            void_vertices: 4000,
            coarse_vertices: COARSE_VERTICES,
            optimizer: OptimizerOptions::default(),
        }
    }
}

/// What any application produces.
pub struct CarveOutcome {
    /// The outer surface as printed ([`as_printed`]), in input coordinates.
    pub outer: TriMesh,
    /// The void as printed ([`as_printed`]), in input coordinates, normals out of the void.
    pub void: TriMesh,
    /// Moments of the solid model and of the carved one (input coordinates).
    pub solid_moments: Moments,
    pub carved_moments: Moments,
    pub before: MassProperties,
    pub after: MassProperties,
    pub steps: Vec<StepSummary>,
    pub trace: Vec<IterationRecord>,
    /// The wall as printed: the exact smallest distance between the void's faces and the
    /// outer surface, where, and the area thinner than asked (0 when the promise is kept).
    pub wall: crate::track::WallMeasure,
    /// Vertices of the void the first step starts from: the initial void, or for float the
    /// deeper one its Step 1 starts from ([`crate::carve::Carver::start_deeper`]) when made.
    pub initial_void_vertices: usize,
    /// Time to build the distance structure and the initial void (s).
    pub setup_seconds: f64,
    pub seconds: f64,
    /// Origin of the frame the steps' objectives are measured in (input coordinates, mm):
    /// the centre of buoyancy (float), the contact (spin), the target on the ground (stand).
    pub frame_origin: DVec3,
}

/// Edge length giving about `n` vertices on a surface of `area` (an equilateral
/// mesh has about 2 triangles of area √3/4·L² per vertex).
pub fn edge_length_for(area: f64, n: usize) -> f64 {
    (area / (n.max(100) as f64 * 3f64.sqrt() / 2.0)).sqrt()
}

impl CarveOptions {
    /// Checks the options alone (thickness, density, smoothness weight, vertex counts): each
    /// application calls it before anything else, so that a bad option is bad input (exit 2)
    /// even where the request would also be infeasible.
    pub fn check(&self) -> Result<()> {
        if !(self.thickness > 0.0 && self.thickness.is_finite()) {
            return Err(KeelError::InvalidArgument(format!(
                "the wall thickness must be positive, got {} mm",
                self.thickness
            )));
        }
        if self.thickness < MIN_WALL_MM {
            return Err(KeelError::InvalidArgument(format!(
                "the wall thickness {} mm is thinner than any printer makes a wall: give at least {MIN_WALL_MM} mm",
                self.thickness
            )));
        }
        if !(self.density > 0.0 && self.density.is_finite()) {
            return Err(KeelError::InvalidArgument(format!(
                "the density must be positive, got {} kg/m³",
                self.density
            )));
        }
        let w = self.optimizer.smooth_weight;
        if !(w >= 0.0 && w.is_finite()) {
            return Err(KeelError::InvalidArgument(format!("--smooth must be a finite weight ≥ 0, got {w}")));
        }
        let range = MIN_VOID_VERTICES..=MAX_VOID_VERTICES;
        if !range.contains(&self.void_vertices) {
            return Err(KeelError::InvalidArgument(format!(
                "--void-vertices {} is out of range: give {MIN_VOID_VERTICES} to {MAX_VOID_VERTICES}",
                self.void_vertices
            )));
        }
        if self.coarse_vertices != 0 && !range.contains(&self.coarse_vertices) {
            return Err(KeelError::InvalidArgument(format!(
                "--coarse-vertices {} is out of range: give {MIN_VOID_VERTICES} to {MAX_VOID_VERTICES}, or 0 to carve \
             every step at --void-vertices",
                self.coarse_vertices
            )));
        }
        Ok(())
    }

    /// [`Self::check`], then whether `outer` has room for a void at all: no point of a body
    /// is farther from its surface than half its smallest extent (the vertical or horizontal
    /// ray through it meets the surface within the bounding box), so a model no thicker than
    /// two walls has none (a model in the wrong unit, most often).
    pub fn check_for(&self, outer: &TriMesh) -> Result<()> {
        self.check()?;
        self.check_room(outer)
    }

    /// The room test of [`Self::check_for`] alone (for a request that may need no void).
    pub fn check_room(&self, outer: &TriMesh) -> Result<()> {
        let b = outer.bbox();
        let size = b.max - b.min;
        let smallest = size.min_element();
        if smallest <= 2.0 * self.thickness {
            let f = |x: f64| if x >= 0.01 { format!("{x:.2}") } else { format!("{x:.3e}") };
            return Err(KeelError::Infeasible(format!(
                "no room for a void: the model is {} × {} × {} mm, and {} mm across is not more than two walls of \
                 {} mm ({} mm); give a thinner --thickness, or check --units/--scale",
                f(size.x),
                f(size.y),
                f(size.z),
                f(smallest),
                self.thickness,
                2.0 * self.thickness
            )));
        }
        Ok(())
    }

    /// The number of void vertices the coarse steps aim at (every step first, when below
    /// `void_vertices`).
    pub fn first_steps_vertices(&self) -> usize {
        match self.coarse_vertices {
            0 => self.void_vertices,
            c => self.void_vertices.min(c),
        }
    }

    /// The tracker's edge length for `outer` (mm): of the coarse steps (`first`) or of the last
    /// step's final pass.
    fn edge_length(&self, outer: &TriMesh, first: bool) -> f64 {
        edge_length_for(outer.area(), if first { self.first_steps_vertices() } else { self.void_vertices })
    }

    /// Whether the coarse steps run at a coarser edge length than the last step's final pass.
    fn starts_coarse(&self, outer: &TriMesh) -> bool {
        self.edge_length(outer, true) != self.edge_length(outer, false)
    }
}

/// Before the last step: a carver started coarse ([`CarveOptions::coarse_vertices`])
/// continues at the resolution asked for.
fn to_last_step_resolution(carver: &mut Carver, outer: &TriMesh, opts: &CarveOptions) -> Result<()> {
    if opts.starts_coarse(outer) {
        carver.refine(opts.edge_length(outer, false))?;
    }
    Ok(())
}

/// The last step, run to convergence at the coarse resolution first when the carver started
/// coarse (as its own step, [`COARSE_SUFFIX`] to its name), then at the one asked for: the
/// fine void starts where the coarse one converged, so fewer of its (dearer) iterations are
/// spent crawling there.
fn run_last_step(
    carver: &mut Carver,
    outer: &TriMesh,
    opts: &CarveOptions,
    last: &Step,
    steps: &mut Vec<StepSummary>,
) -> Result<()> {
    if opts.starts_coarse(outer) {
        steps.push(carver.run_step(&Step { name: format!("{}{COARSE_SUFFIX}", last.name), ..last.clone() })?);
    }
    to_last_step_resolution(carver, outer, opts)?;
    steps.push(carver.run_step(last)?);
    Ok(())
}

/// Appended to the name of the last step's coarse pass ([`CarveOptions::coarse_vertices`]).
pub const COARSE_SUFFIX: &str = ", coarse";

/// Sets up a carver for `outer` translated by `-origin`, at the resolution of the first
/// steps ([`CarveOptions::first_steps_vertices`]).
fn start(outer: &TriMesh, origin: DVec3, opts: &CarveOptions) -> Result<Carver> {
    opts.check()?;
    let mut framed = outer.clone();
    framed.translate(-origin);
    // The void lies a wall inside the outer surface: size its edges from the offset area.
    let params =
        TrackParams { min_wall: opts.thickness, target_edge: opts.edge_length(outer, true), ..TrackParams::default() };
    Carver::new(&framed, params, opts.optimizer.clone())
}

/// A mesh as binary STL will store it: every coordinate rounded to `f32`. The result's
/// meshes are rounded once, before anything is measured or written, so that every number in
/// report.json is a property of the files (OBJ keeps these values exactly).
pub fn as_printed(mesh: &TriMesh) -> TriMesh {
    TriMesh {
        positions: mesh.positions.iter().map(|p| p.as_vec3().as_dvec3()).collect(),
        triangles: mesh.triangles.clone(),
    }
}

fn finish(
    carver: Carver,
    outer: &TriMesh,
    origin: DVec3,
    steps: Vec<StepSummary>,
    initial_void_vertices: usize,
    opts: &CarveOptions,
) -> Result<CarveOutcome> {
    let seconds = carver.elapsed();
    let setup_seconds = carver.setup_seconds;
    let mut void = carver.void().clone();
    void.translate(origin);
    let void = as_printed(&void);
    let outer = as_printed(outer);
    let wall = crate::track::measure_wall(&crate::track::OuterSurface::new(&outer)?, &void, opts.thickness);
    if !wall.holds() {
        let [x, y, z] = wall.min_wall_at_mm;
        return Err(KeelError::Topology(format!(
            "the carved void comes within {:.3} mm of the outer surface at ({x:.2}, {y:.2}, {z:.2}) mm, \
             less than the {:.3} mm wall asked for ({:.2} mm² of its surface); no result is written",
            wall.min_wall_mm, opts.thickness, wall.thin_wall_area_mm2
        )));
    }
    let solid_moments = Moments::of_mesh(&outer);
    let carved_moments = solid_moments - Moments::of_mesh(&void);
    Ok(CarveOutcome {
        before: MassProperties::from_moments(&solid_moments, opts.density),
        after: MassProperties::from_moments(&carved_moments, opts.density),
        solid_moments,
        carved_moments,
        outer,
        void,
        steps,
        trace: carver.trace,
        wall,
        initial_void_vertices,
        setup_seconds,
        seconds,
        frame_origin: origin,
    })
}

/// The last step of float and stand (Eqs. 32, 44): the centre of mass as low as possible,
/// keeping `keeps`; then the polish, and the outcome.
fn finish_lowering(
    mut carver: Carver,
    outer: &TriMesh,
    origin: DVec3,
    mut steps: Vec<StepSummary>,
    keeps: Vec<Keep>,
    initial_void_vertices: usize,
    opts: &CarveOptions,
) -> Result<CarveOutcome> {
    let last = Step {
        name: "lower com".into(),
        objective: objectives::com_height(),
        keep: keeps,
        goal: None,
        scale: 0.01 * outer.bbox().diagonal(),
        reach: vec![],
    };
    run_last_step(&mut carver, outer, opts, &last, &mut steps)?;
    carver.polish(&last, 16)?;
    finish(carver, outer, origin, steps, initial_void_vertices, opts)
}

fn keep(name: &str, quantity: Expr, target: f64) -> Keep {
    Keep { name: name.into(), quantity, target }
}

/// The centre of mass on the frame's vertical axis (x = y = 0), as two kept quantities.
fn com_over_axis() -> Vec<Keep> {
    vec![keep("com x", objectives::com_component(0), 0.0), keep("com y", objectives::com_component(1), 0.0)]
}

/// Eq. 2: move the centre of mass toward `target` (input coordinates).
pub fn carve_to_point(outer: &TriMesh, target: DVec3, opts: &CarveOptions) -> Result<CarveOutcome> {
    let origin = outer.bbox().center();
    let mut carver = start(outer, origin, opts)?;
    let n0 = carver.void().vertex_count();
    let p = target - origin;
    let keeps: Vec<Keep> = ["com x", "com y", "com z"]
        .iter()
        .enumerate()
        .map(|(a, name)| keep(name, objectives::com_component(a), [p.x, p.y, p.z][a]))
        .collect();
    let step = Step {
        name: "move com".into(),
        objective: objectives::com_to_point([p.x, p.y, p.z]),
        keep: vec![],
        goal: Some(1e-12),
        scale: 0.0,
        reach: keeps.clone(),
    };
    // Its one step is the last: coarse first when the carver started coarse (which also sets
    // up faster than a fine initial void), then at the resolution asked for.
    let mut steps = Vec::new();
    run_last_step(&mut carver, outer, opts, &step, &mut steps)?;
    // Close the last gap when the target was reachable: the polish moves at most u0/8 per round.
    carver.polish(&Step { keep: keeps, reach: vec![], ..step }, 16)?;
    finish(carver, outer, origin, steps, n0, opts)
}

/// Inputs of the float application (§4.2).
#[derive(Clone, Debug)]
pub struct FloatTarget {
    /// Waterline height (mm, input coordinates) = z_min + draft.
    pub waterline_z: f64,
    /// Displaced volume of the outer surface below the waterline (mm³).
    pub displaced_volume: f64,
    /// Material volume that floats at that waterline: ρ_f V_f / ρ_s (mm³).
    pub target_volume: f64,
    /// Centre of buoyancy (mm, input coordinates).
    pub cob: DVec3,
}

/// The float target for a waterline at `z_min + draft`, and the early feasibility
/// check that needs no carving: the solid body must be at least as heavy as the
/// buoyancy, since carving only removes material.
pub fn float_target(outer: &TriMesh, draft: f64, density: f64, fluid_density: f64) -> Result<FloatTarget> {
    for (v, what) in [(density, "material density"), (fluid_density, "fluid density")] {
        if !(v > 0.0 && v.is_finite()) {
            return Err(KeelError::InvalidArgument(format!("the {what} must be positive and finite, got {v} kg/m³")));
        }
    }
    let bb = outer.bbox();
    let height = bb.extent().z;
    if !(draft > 0.0 && draft < height) {
        return Err(KeelError::InvalidArgument(format!(
            "the draft must lie between 0 and the model's height {} mm, got {draft} mm",
            crate::units::sig3(height)
        )));
    }
    let waterline_z = bb.min.z + draft;
    let im = crate::hydro::immersed(outer, waterline_z);
    let displaced_volume = im.volume();
    let target_volume = fluid_density * displaced_volume / density;
    let solid_volume = Moments::of_mesh(outer).volume();
    if target_volume > solid_volume {
        let solid_mass = density * solid_volume * KG_M3_TO_KG_MM3 * KG_TO_G;
        let needed = fluid_density * displaced_volume * KG_M3_TO_KG_MM3 * KG_TO_G;
        // As many decimals as tell the two apart (a model a hair too light), up to six.
        let d = (1..=6).find(|&d| format!("{solid_mass:.d$}") != format!("{needed:.d$}")).unwrap_or(6);
        let least = fluid_density * displaced_volume / solid_volume;
        let dd = (0..=6).find(|&k| format!("{least:.k$}").parse::<f64>().is_ok_and(|x| x >= least)).unwrap_or(6);
        return Err(KeelError::Infeasible(format!(
            "the model is lighter than the buoyancy at {draft} mm draft even when solid: it weighs {solid_mass:.d$} g \
             but must weigh {needed:.d$} g to sink that far (carving only removes material). \
             Choose a smaller draft, or a denser material (at least {least:.dd$} kg/m³)."
        )));
    }
    Ok(FloatTarget { waterline_z, displaced_volume, target_volume, cob: im.cob() })
}

/// §4.2: carve so that the model floats level at the target waterline: Step 1 weight
/// equals buoyancy (Eq. 27), Step 2 centre of mass over the centre of buoyancy (Eq. 28,
/// keeping the mass, Eq. 31), Step 3 centre of mass as low as possible (Eq. 32, keeping
/// the mass and Eq. 33).
pub fn float(outer: &TriMesh, target: &FloatTarget, opts: &CarveOptions) -> Result<CarveOutcome> {
    let origin = target.cob;
    let mut carver = start(outer, origin, opts)?;
    let n0 = carver.void().vertex_count();
    let vt = target.target_volume;
    let hollowed = carver.solid().volume();
    if hollowed > vt * (1.0 + 1e-9) {
        let shell_mass = opts.density * hollowed * KG_M3_TO_KG_MM3;
        return Err(KeelError::Infeasible(format!(
            "the model is too heavy to float at this draft even when hollowed to a {m} mm wall: \
             the shell alone ({:.0} mm³: the model less the largest void whose every face keeps the \
             wall) weighs {:.1} g, the buoyancy carries {:.1} g. \
             Try a deeper draft, a thinner wall, or a lighter material (at most {} kg/m³).",
            hollowed,
            shell_mass * KG_TO_G,
            opts.density * vt * KG_M3_TO_KG_MM3 * KG_TO_G,
            crate::units::sig3(opts.density * vt / hollowed),
            m = opts.thickness
        )));
    }
    // Step 1's J depends on the volume alone: its LP (without smoothing) moves every vertex
    // inward at the step limit, an inward offset, through every topology change the offset
    // makes. Start where that offset ends, the outer surface offset to the depth whose void
    // leaves the solid vt.
    let n0 = if hollowed < vt * (1.0 - 1e-6) && carver.start_deeper(carver.void().signed_volume() + hollowed - vt) {
        carver.void().vertex_count()
    } else {
        n0
    };
    let mut steps = Vec::new();
    steps.push(carver.run_step(&Step {
        name: "weight = buoyancy".into(),
        objective: objectives::volume_to(vt),
        keep: vec![],
        goal: Some(0.5 * (1e-9 * vt).powi(2)),
        scale: 0.0,
        reach: vec![keep("volume", objectives::volume(), vt)],
    })?);
    let kv = keep("volume", objectives::volume(), vt);
    steps.push(carver.run_step(&Step {
        name: "com over cob".into(),
        objective: objectives::com_to_vertical(0.0, 0.0),
        keep: vec![kv.clone()],
        goal: Some(0.5 * 1e-8),
        scale: 0.0,
        reach: com_over_axis(),
    })?);
    let mut keeps = vec![kv];
    keeps.extend(com_over_axis());
    finish_lowering(carver, outer, origin, steps, keeps, n0, opts)
}

/// §4.3: carve a spinning top about the vertical through `contact` (input coordinates):
/// Step 1 centre of mass onto the axis (Eq. 35), Step 2 the largest principal axis onto z
/// (Eq. 36, keeping Eq. 37), Step 3 minimise the spin energy (Eq. 38, keeping Eqs. 37, 41-42).
pub fn spin(outer: &TriMesh, contact: DVec3, opts: &CarveOptions) -> Result<CarveOutcome> {
    let origin = contact;
    let mut carver = start(outer, origin, opts)?;
    let n0 = carver.void().vertex_count();
    let mut steps = Vec::new();
    steps.push(carver.run_step(&Step {
        name: "com on axis".into(),
        objective: objectives::com_to_vertical(0.0, 0.0),
        keep: vec![],
        goal: Some(0.5 * 1e-8),
        scale: 0.0,
        reach: com_over_axis(),
    })?);
    let com_keeps = com_over_axis();
    let tilt_keeps = vec![
        keep("tilt x", objectives::axis_tilt_component(0), 0.0),
        keep("tilt y", objectives::axis_tilt_component(1), 0.0),
    ];
    steps.push(carver.run_step(&Step {
        name: "align axis".into(),
        objective: objectives::axis_tilt(),
        keep: com_keeps.clone(),
        goal: Some(0.5 * 1e-10),
        scale: 0.0,
        reach: tilt_keeps.clone(),
    })?);
    let mut keeps = com_keeps;
    keeps.extend(tilt_keeps);
    let last = Step {
        name: "spin energy".into(),
        objective: objectives::spin_energy(),
        keep: keeps,
        goal: None,
        scale: 0.0,
        reach: vec![],
    };
    run_last_step(&mut carver, outer, opts, &last, &mut steps)?;
    carver.polish(&last, 16)?;
    finish(carver, outer, origin, steps, n0, opts)
}

/// §4.4: carve so that the model stands on its support polygon: Step 1 the centre of mass
/// over `target` (Eq. 43), Step 2 as low as possible keeping its horizontal position
/// (Eqs. 44-45). When the target cannot be reached, Step 2 keeps the closest position reached.
pub fn stand(outer: &TriMesh, target: glam::DVec2, opts: &CarveOptions) -> Result<CarveOutcome> {
    let origin = DVec3::new(target.x, target.y, outer.bbox().min.z);
    let mut carver = start(outer, origin, opts)?;
    let n0 = carver.void().vertex_count();
    let first = Step {
        name: "com over target".into(),
        objective: objectives::com_to_vertical(0.0, 0.0),
        keep: vec![],
        goal: Some(0.5 * 1e-8),
        scale: 0.0,
        reach: com_over_axis(),
    };
    let steps = vec![carver.run_step(&first)?];
    // Near its minimum the LP's full step overshoots a quadratic J, and on a thin-walled model
    // (a 1 m box at a 1.5 mm wall) even an eighth of u0 moves the centre of mass past the
    // target, so Step 1 can stop short of it: the least motion that meets the target (the
    // polish) closes what is left within reach.
    let on_target = com_over_axis();
    // (A polish that fails, in the LP or the wall pass, leaves the void as Step 1 left it.)
    if let Err(e) = carver.polish(&Step { keep: on_target, reach: vec![], ..first.clone() }, 16) {
        eprintln!(
            "keel: note: the least motion onto the target after Step 1 failed ({e}); Step 2 goes on from Step 1's void"
        );
    }
    let reached = carver.solid().centroid();
    let within = reached.x.hypot(reached.y) < carver.initial_step();
    if !within && opts.starts_coarse(outer) {
        // Out of reach of the coarse void: the carving starts over with every step at the
        // resolution asked for, which reaches thinner places, before the target is given up.
        // Its time counts the coarse attempt too.
        let spent = carver.elapsed();
        let mut out = stand(outer, target, &CarveOptions { coarse_vertices: 0, ..opts.clone() })?;
        out.seconds += spent;
        return Ok(out);
    }
    // Keep the target itself when Step 1 came within one step limit of it (the compensated
    // equalities close such a gap); otherwise it is out of reach and Step 2 keeps the
    // closest position reached.
    let (kx, ky) = if within { (0.0, 0.0) } else { (reached.x, reached.y) };
    let keeps = vec![keep("com x", objectives::com_component(0), kx), keep("com y", objectives::com_component(1), ky)];
    finish_lowering(carver, outer, origin, steps, keeps, n0, opts)
}
