//! `keel demo`: the whole pipeline on three built-in models, each chosen so that the solid
//! model fails and the carved one succeeds: a boat hull with an off-centre cabin (float), an
//! asymmetric top (spin) and a leaning figure (stand). Carve, validate, plot.

use super::{print_notes, write_result};
use glam::{DMat3, DVec3};
use keel::apps::report::{Input, Report};
use keel::apps::run::{plan_stand, run_float, run_spin, run_stand};
use keel::apps::CarveOptions;
use keel::error::Result;
use keel::mesh::implicit::{self, Field};
use keel::mesh::{Aabb, TriMesh};
use std::path::Path;

/// Meshes an implicit solid over `bbox` at grid spacing `h`, re-meshed to edge length `edge`.
pub fn mesh_field(field: &Field, bbox: Aabb, h: f64, edge: f64) -> Result<TriMesh> {
    let raw = keel::track::isosurface::isosurface(bbox, h, field)?;
    let (m, _) = keel::track::remesh::remesh(&raw, &keel::track::RemeshOptions::new(edge))?;
    Ok(m)
}

/// A boat hull 100 × 36 × 18 mm with a cabin aft of midships and to starboard: in PLA it
/// sinks, and even hollowed evenly it would trim and heel.
pub fn boat_with_cabin() -> Result<TriMesh> {
    let hull = implicit::hull(50.0, 18.0, 18.0);
    let cabin = implicit::rounded_box(DVec3::new(-32.0, -12.0, 14.0), DVec3::new(2.0, 4.0, 32.0), 2.0);
    let f = implicit::smooth_union(hull, cabin, 2.0);
    let bb = Aabb { min: DVec3::new(-52.0, -20.0, -2.0), max: DVec3::new(52.0, 20.0, 34.0) };
    let mut m = mesh_field(&f, bb, 0.7, 1.6)?;
    let z = m.bbox().min.z;
    m.translate(DVec3::new(0.0, 0.0, -z));
    Ok(m)
}

/// A top: a body of revolution on a point, with a lump on one side of its shoulder, so the
/// solid's centre of mass is off the axis and its principal axis tilted.
pub fn asymmetric_top() -> Result<TriMesh> {
    let body = implicit::revolution(0.0, 0.0, 0.0, 40.0, |z| {
        // A point at z = 0 widening to a 30 mm radius at z = 18, then a rounded crown.
        if z < 18.0 {
            30.0 * (z / 18.0).powf(0.8)
        } else {
            30.0 * (1.0 - ((z - 18.0) / 22.0).powi(2)).max(0.0).sqrt().max(0.05)
        }
    });
    let lump = implicit::ball(DVec3::new(19.0, 7.0, 25.0), 13.0);
    let f = implicit::smooth_union(body, lump, 3.0);
    let bb = Aabb { min: DVec3::new(-33.0, -33.0, -1.0), max: DVec3::new(35.0, 33.0, 42.0) };
    let mut m = mesh_field(&f, bb, 0.6, 1.5)?;
    let z = m.bbox().min.z;
    m.translate(DVec3::new(0.0, 0.0, -z));
    Ok(m)
}

/// The leaning figure's stand target (mm): 10 mm from the base's centre towards the lean,
/// half way to its rim, where a carving can bring the centre of mass.
pub const FIGURE_TARGET_MM: glam::DVec2 = glam::DVec2::new(10.0, 0.0);

/// A figure on a round base leaning 50° out over its edge, its head beyond the base: the
/// solid falls over.
///
/// Its stand target is [`FIGURE_TARGET_MM`]: the base's centre, the default target, is out of
/// reach (no carving brings the centre of mass nearer than 6.9 mm to it with a 1 mm wall).
pub fn leaning_figure() -> Result<TriMesh> {
    let base = implicit::cylinder(0.0, 0.0, 20.0, 0.0, 12.0);
    let tilt = DMat3::from_rotation_y(50f64.to_radians());
    let pivot = DVec3::new(0.0, 0.0, 10.0);
    let body =
        implicit::rotated(implicit::capsule(DVec3::new(0.0, 0.0, 10.0), DVec3::new(0.0, 0.0, 62.0), 8.0), tilt, pivot);
    let head = implicit::rotated(implicit::ball(DVec3::new(0.0, 0.0, 74.0), 14.0), tilt, pivot);
    let f = implicit::above(implicit::smooth_union(implicit::smooth_union(base, body, 3.0), head, 3.0), 0.0);
    let bb = Aabb { min: DVec3::new(-22.0, -22.0, -1.0), max: DVec3::new(72.0, 22.0, 68.0) };
    mesh_field(&f, bb, 0.7, 1.6)
}

/// Procedural models of the physics cross-check that the demo does not use (written by
/// `keel shapes NAME`): a top with a rounded tip, a top with a sharp tip (both top-heavy with
/// a column on the crown, so that the solid needs a faster spin), a boat with a keel fin and
/// a superstructure aft and to port, and a figure on a narrow, asymmetric base.
pub const CROSSCHECK_MODELS: &[&str] = &["top-rounded", "top-sharp", "keel-boat", "narrow-figure"];

/// The cross-check model `name` (see [`CROSSCHECK_MODELS`]), or None.
pub fn crosscheck_model(name: &str) -> Option<Result<TriMesh>> {
    let top = |tip: Option<f64>| -> Result<TriMesh> {
        let z0 = tip.map_or(0.0, |r| 0.5 * r);
        let body = implicit::revolution(0.0, 0.0, z0, 28.0, move |z| {
            if z < 16.0 {
                26.0 * ((z - z0) / (16.0 - z0)).max(0.0).powf(0.8)
            } else {
                26.0 * (1.0 - ((z - 16.0) / 12.0).powi(2)).max(0.0).sqrt().max(0.05)
            }
        });
        let column = implicit::cylinder(0.0, 0.0, 7.0, 20.0, 46.0);
        let mut f = implicit::smooth_union(body, column, 2.0);
        if let Some(r) = tip {
            f = implicit::smooth_union(f, implicit::ball(DVec3::new(0.0, 0.0, r), r), 1.0);
        }
        let bb = Aabb { min: DVec3::new(-29.0, -29.0, -1.0), max: DVec3::new(29.0, 29.0, 48.0) };
        let mut m = mesh_field(&f, bb, 0.8, 2.0)?;
        let z = m.bbox().min.z;
        m.translate(DVec3::new(0.0, 0.0, -z));
        Ok(m)
    };
    Some(match name {
        "top-rounded" => top(Some(4.0)),
        "top-sharp" => top(None),
        "keel-boat" => keel_boat(),
        "narrow-figure" => narrow_figure(),
        _ => return None,
    })
}

/// A boat hull 100 × 36 × 18 mm with a keel fin 40 mm long and 10 mm deep, and a deckhouse
/// aft and to port.
fn keel_boat() -> Result<TriMesh> {
    let hull = implicit::hull(50.0, 18.0, 18.0);
    let fin = implicit::rounded_box(DVec3::new(-22.0, -1.5, -10.0), DVec3::new(18.0, 1.5, 4.0), 1.0);
    let house = implicit::rounded_box(DVec3::new(-34.0, -14.0, 14.0), DVec3::new(-6.0, 0.0, 28.0), 2.0);
    let f = implicit::smooth_union(implicit::smooth_union(hull, fin, 2.0), house, 2.0);
    let bb = Aabb { min: DVec3::new(-52.0, -20.0, -12.0), max: DVec3::new(52.0, 20.0, 30.0) };
    let mut m = mesh_field(&f, bb, 0.8, 2.0)?;
    let z = m.bbox().min.z;
    m.translate(DVec3::new(0.0, 0.0, -z));
    Ok(m)
}

/// A figure leaning 22° on a base 20 × 9 mm placed off its axis.
fn narrow_figure() -> Result<TriMesh> {
    let base = implicit::rounded_box(DVec3::new(-7.0, -5.0, 0.0), DVec3::new(13.0, 4.0, 8.0), 1.5);
    let tilt = DMat3::from_rotation_y(22f64.to_radians());
    let pivot = DVec3::new(0.0, 0.0, 6.0);
    let body =
        implicit::rotated(implicit::capsule(DVec3::new(0.0, 0.0, 6.0), DVec3::new(0.0, 0.0, 44.0), 6.0), tilt, pivot);
    let head = implicit::rotated(implicit::ball(DVec3::new(0.0, 0.0, 54.0), 9.0), tilt, pivot);
    let f = implicit::above(implicit::smooth_union(implicit::smooth_union(base, body, 2.0), head, 2.0), 0.0);
    let bb = Aabb { min: DVec3::new(-12.0, -12.0, -1.0), max: DVec3::new(36.0, 12.0, 62.0) };
    mesh_field(&f, bb, 0.7, 1.8)
}

/// Validates a result directory in rapier3d (unless `validate` is false) and draws its
/// figures. Returns the physics verdicts, one line, and whether the carved body passed.
fn check_and_plot(dir: &Path, validate: bool) -> Result<(String, bool)> {
    if !validate {
        return Ok((String::new(), true));
    }
    let rep = keel::sim::validate_dir(dir, &keel::sim::ValidateOptions::default())?;
    keel::plot::figures::result_figures(dir)?;
    Ok((format!("\n         physics: {}", rep.summary().trim_end().replace('\n', "; ")), rep.carved_passed()))
}

/// "; GOAL NOT MET: ..." when a demo model misses its carving goal (the demo's status is
/// still its physics check).
fn goal_suffix(rep: &Report) -> String {
    if rep.goal_met {
        String::new()
    } else {
        format!("\n         {}", rep.goal.not_met_text())
    }
}

pub fn demo(out: &Path, validate: bool) -> Result<u8> {
    super::check_out_dir(out)?;
    let mut rows = Vec::new();
    let mut all_passed = true;
    {
        let dir = out.join("float-boat");
        eprintln!("== float: boat hull with an off-centre cabin");
        let outer = boat_with_cabin()?;
        let opts = CarveOptions { thickness: 1.0, ..Default::default() };
        let app = run_float(
            &outer,
            12.0,
            keel::units::WATER_DENSITY,
            &opts,
            Input { model: "built-in boat with cabin".into(), ..Default::default() },
        )?;
        let (rep, res) = (app.report, app.carve);
        write_result(&dir, &res, &rep)?;
        let (physics, passed) = check_and_plot(&dir, validate)?;
        all_passed &= passed;
        let line = super::float_summary(&rep, &res) + &goal_suffix(&rep) + &physics;
        rows.push(("float", dir, line));
    }
    {
        let dir = out.join("spin-top");
        eprintln!("== spin: asymmetric top");
        let outer = asymmetric_top()?;
        let opts = CarveOptions { thickness: 1.0, ..Default::default() };
        let app =
            run_spin(&outer, None, &opts, Input { model: "built-in asymmetric top".into(), ..Default::default() })?;
        let (rep, res) = (app.report, app.carve);
        write_result(&dir, &res, &rep)?;
        let (physics, passed) = check_and_plot(&dir, validate)?;
        all_passed &= passed;
        let line = super::spin_summary(&rep, &res) + &goal_suffix(&rep) + &physics;
        rows.push(("spin", dir, line));
    }
    {
        let dir = out.join("stand-figure");
        eprintln!("== stand: leaning figure");
        let outer = leaning_figure()?;
        let opts = CarveOptions { thickness: 1.0, ..Default::default() };
        let plan = plan_stand(&outer, 0.5, Some(FIGURE_TARGET_MM), &opts)?;
        print_notes(&plan.notes);
        let app =
            run_stand(&outer, &plan, &opts, Input { model: "built-in leaning figure".into(), ..Default::default() })?;
        let (rep, res) = (app.report, app.carve);
        write_result(&dir, &res, &rep)?;
        let (physics, passed) = check_and_plot(&dir, validate)?;
        all_passed &= passed;
        let line = super::stand_summary(&rep, &res) + &goal_suffix(&rep) + &physics;
        rows.push(("stand", dir, line));
    }
    println!("keel demo: results in {}", out.display());
    for (app, dir, summary) in &rows {
        println!("  {app:<6} {}: {summary}", dir.display());
    }
    if !all_passed {
        eprintln!("keel: a carved demo model failed its physics check");
    }
    Ok(if all_passed { 0 } else { 4 })
}
