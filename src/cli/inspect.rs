//! `keel inspect`: mass properties and hydrostatics of a model before printing.

use super::material::{MaterialArgs, UnitArgs};
use super::{load_model_as, parse_vec3, Purpose};
use clap::Args;
use glam::DVec3;
use keel::apps::report;
use keel::error::{KeelError, Result};
use keel::hydro::{self, Body, EquilibriumOptions};
use keel::mass::{MassProperties, Moments};
use keel::mesh::TriMesh;
use keel::units::KG_TO_G;
use serde_json::{json, Value};
use std::path::PathBuf;

#[derive(Args, Debug)]
pub struct InspectArgs {
    /// Model (.obj or .stl, mm, z up).
    pub model: PathBuf,
    /// A closed mesh of a void inside the model (normals out of the void), in the model's units
    /// (--units and --scale apply to it too).
    #[arg(long)]
    pub void: Option<PathBuf>,
    /// The wall the void should keep (mm): its area closer than this is reported.
    #[arg(long, default_value_t = 1.5)]
    pub thickness: f64,
    #[command(flatten)]
    pub material: MaterialArgs,
    #[command(flatten)]
    pub units: UnitArgs,
    /// Fluid density (kg/m³).
    #[arg(long, default_value_t = keel::units::WATER_DENSITY)]
    pub fluid_density: f64,
    /// Put the waterline at z_min + DRAFT (mm) in the given pose, whatever the weight.
    #[arg(long)]
    pub draft: Option<f64>,
    /// Override the body's mass (kg): a loading condition.
    #[arg(long)]
    pub mass: Option<f64>,
    /// Override the body's centre of mass (mm): X,Y,Z.
    #[arg(long, value_parser = parse_vec3, allow_hyphen_values = true)]
    pub com: Option<DVec3>,
    /// Direction of the GZ curve's heel axis in the xy plane, degrees from x.
    #[arg(long, default_value_t = 0.0)]
    pub heel_axis: f64,
    /// Print JSON instead of text.
    #[arg(long)]
    pub json: bool,
}

/// Everything `keel inspect` reports, as JSON (mm, kg).
pub fn inspect_json(outer: &TriMesh, void: Option<&TriMesh>, a: &InspectArgs) -> Result<Value> {
    let density = a.material.density()?;
    if !(a.fluid_density > 0.0 && a.fluid_density.is_finite()) {
        return Err(KeelError::InvalidArgument(format!(
            "--fluid-density must be positive, got {} kg/m³",
            a.fluid_density
        )));
    }
    // A bad option is bad input whether or not anything uses it (without --void the wall is
    // not measured).
    if !(a.thickness > 0.0 && a.thickness.is_finite()) {
        return Err(KeelError::InvalidArgument(format!("--thickness must be positive, got {} mm", a.thickness)));
    }
    let mut m = Moments::of_mesh(outer);
    if let Some(v) = void {
        m -= Moments::of_mesh(v);
        if !(m.volume() > 0.0) {
            return Err(KeelError::InvalidArgument(
                "the void is larger than the model: the solid has no volume left; is the void inside the model?".into(),
            ));
        }
    }
    let mut mp = MassProperties::from_moments(&m, density);
    if let Some(mass) = a.mass {
        if !(mass > 0.0 && mass.is_finite()) {
            return Err(KeelError::InvalidArgument(format!("--mass must be positive, got {mass} kg")));
        }
        mp.inertia_com *= mass / mp.mass;
        mp.mass = mass;
    }
    if let Some(c) = a.com {
        // The centre of mass of the body alone lies in its convex hull, so within its bounding
        // box: a point outside it is a typo or a wrong unit. With --mass the body may carry a
        // load (a mast, a rider) that puts it outside: then a warning.
        let b = outer.bbox();
        if c.cmplt(b.min).any() || c.cmpgt(b.max).any() {
            let what = format!(
                "--com ({:.3}, {:.3}, {:.3}) mm is outside the model's bounding box ({:.3} to {:.3}, {:.3} to {:.3}, \
                 {:.3} to {:.3} mm)",
                c.x, c.y, c.z, b.min.x, b.max.x, b.min.y, b.max.y, b.min.z, b.max.z
            );
            if a.mass.is_none() {
                return Err(KeelError::InvalidArgument(format!(
                    "{what}; the centre of mass of the body lies within it: give a point inside the model, in mm \
                     (or, for a body carrying a load, its --mass too)"
                )));
            }
            eprintln!("keel: warning: {what}: taken as the centre of mass of the body with its load");
        }
        mp.com = c;
    }
    let principal = {
        let (v, _) = mp.principal();
        json!([v.x, v.y, v.z])
    };
    let mut out = json!({
        "volume_mm3": m.volume(),
        "mass_kg": mp.mass,
        "com_mm": [mp.com.x, mp.com.y, mp.com.z],
        "inertia_com_kg_mm2": report::body_report(&m, &mp).inertia_com_kg_mm2,
        "bbox_mm": {"min": [outer.bbox().min.x, outer.bbox().min.y, outer.bbox().min.z],
                     "max": [outer.bbox().max.x, outer.bbox().max.y, outer.bbox().max.z]},
        "principal_moments_kg_mm2": principal,
    });
    if let Some(v) = void {
        let surface = keel::track::OuterSurface::new(outer)?;
        if let Some(p) = v.positions.iter().find(|&&p| surface.wall(p).phi <= 0.0) {
            return Err(KeelError::InvalidArgument(format!(
                "the void reaches outside the model, at ({:.3}, {:.3}, {:.3}) mm",
                p.x, p.y, p.z
            )));
        }
        let wall = keel::track::measure_wall(&surface, v, a.thickness);
        out["wall"] = serde_json::to_value(&wall).unwrap_or_default();
    }
    out["hydrostatics"] = hydrostatics_json(outer, &mp, a)?;
    Ok(out)
}

fn hydrostatics_json(outer: &TriMesh, mp: &MassProperties, a: &InspectArgs) -> Result<Value> {
    let fluid = a.fluid_density;
    let full = Moments::of_mesh(outer).volume();
    let buoyant_mass = fluid * full * keel::units::KG_M3_TO_KG_MM3;
    let z_min = outer.bbox().min.z;
    let waterline = match a.draft {
        Some(d) => {
            if !(d >= 0.0 && d.is_finite()) {
                return Err(KeelError::InvalidArgument(format!("--draft must be ≥ 0, got {d} mm")));
            }
            z_min + d
        }
        None => {
            if mp.mass > buoyant_mass {
                return Ok(json!({"floats": false, "reason": format!(
                    "heavier than its full displacement: {:.1} g against {:.1} g of {} kg/m³ fluid",
                    mp.mass * KG_TO_G, buoyant_mass * KG_TO_G, fluid)}));
            }
            hydro::equilibrium_draft(outer, mp.mass, fluid)?
        }
    };
    let h = hydro::hydrostatics_at(outer, waterline, mp.com, fluid)?;
    // With --draft the GZ curve is that of the displacement at the requested waterline, as
    // GM is, whatever the weight (a heavy body held, or loaded, to that draft).
    let gz_mass = if a.draft.is_some() { h.displaced_mass } else { mp.mass };
    let stab = if gz_mass > 0.0 {
        Some(Body::new(outer.clone(), gz_mass, mp.com)?.large_angle_stability(fluid, a.heel_axis)?)
    } else {
        None
    };
    let eq = if mp.mass <= buoyant_mass {
        Body::new(outer.clone(), mp.mass, mp.com)?.free_equilibrium(fluid, &EquilibriumOptions::default()).ok()
    } else {
        None
    };
    let summary = stab.as_ref().map(|s| s.summary);
    let points = stab.as_ref().map(|s| s.points.clone()).unwrap_or_default();
    Ok(json!({
        "floats": mp.mass <= buoyant_mass,
        "draft_mm": waterline - z_min,
        "waterline_z_mm": waterline,
        "displaced_volume_mm3": h.displaced_volume,
        "displaced_mass_kg": h.displaced_mass,
        "cob_mm": [h.cob.x, h.cob.y, h.cob.z],
        "waterplane_area_mm2": h.waterplane.area,
        "waterplane_centroid_mm": [h.waterplane.centroid.x, h.waterplane.centroid.y],
        "bm_mm": {"about_x": h.bm_x, "about_y": h.bm_y},
        "gm_mm": {"min": h.gm_min, "min_axis_deg": h.gm_min_axis_deg, "about_x": h.gm_x, "about_y": h.gm_y},
        "heel_axis_deg": a.heel_axis,
        "gz_displacement_kg": gz_mass,
        "gz_curve": points.iter().map(|p| json!({"heel_deg": p.heel_deg, "gz_mm": p.gz_mm})).collect::<Vec<_>>(),
        "vanishing_angle_deg": summary.as_ref().and_then(|s| s.vanishing_deg),
        "max_gz_mm": summary.as_ref().map(|s| s.max_gz_mm),
        "max_gz_heel_deg": summary.as_ref().map(|s| s.max_gz_deg),
        "area_gz_30_mm_rad": summary.as_ref().map(|s| s.area_to_30),
        "area_gz_40_mm_rad": summary.as_ref().map(|s| s.area_to_40),
        "area_gz_to_vanishing_mm_rad": summary.as_ref().map(|s| s.area_to_vanishing),
        "equilibrium": eq.map(|e| json!({"draft_mm": e.draft, "heel_deg": e.heel_deg, "trim_deg": e.trim_deg, "converged": e.converged, "stable": e.stable})),
    }))
}

fn f(v: &Value) -> f64 {
    v.as_f64().unwrap_or(f64::NAN)
}

/// Human-readable form of [`inspect_json`].
pub fn inspect_text(name: &str, r: &Value) -> String {
    let mut s = String::new();
    let c = &r["com_mm"];
    s += &format!("{name}\n");
    s += &format!(
        "  volume        {:.1} mm³\n  mass          {:.2} g\n",
        f(&r["volume_mm3"]),
        f(&r["mass_kg"]) * KG_TO_G
    );
    s += &format!("  centre of mass ({:.3}, {:.3}, {:.3}) mm\n", f(&c[0]), f(&c[1]), f(&c[2]));
    if let Some(w) = r.get("wall") {
        let at = &w["min_wall_at_mm"];
        s += &format!(
            "  wall          {:.4} mm at its thinnest, at ({:.2}, {:.2}, {:.2}) mm (exact, face to face); \
             {:.2} mm² of the void closer than {:.2} mm\n",
            f(&w["min_wall_mm"]),
            f(&at[0]),
            f(&at[1]),
            f(&at[2]),
            f(&w["thin_wall_area_mm2"]),
            f(&w["required_mm"])
        );
    }
    let h = &r["hydrostatics"];
    if h["floats"] == json!(false) && h.get("draft_mm").is_none() {
        s += &format!("  sinks: {}\n", h["reason"].as_str().unwrap_or(""));
        return s;
    }
    if h["floats"] == json!(false) {
        s += "  (heavier than its full displacement: values are for the requested waterline)\n";
    }
    s += &format!("  draft         {:.3} mm (waterline z = {:.3} mm)\n", f(&h["draft_mm"]), f(&h["waterline_z_mm"]));
    s += &format!("  displaced     {:.1} mm³\n", f(&h["displaced_volume_mm3"]));
    let b = &h["cob_mm"];
    s += &format!("  buoyancy at   ({:.3}, {:.3}, {:.3}) mm\n", f(&b[0]), f(&b[1]), f(&b[2]));
    s += &format!("  waterplane    {:.1} mm²\n", f(&h["waterplane_area_mm2"]));
    let gm = &h["gm_mm"];
    s += &format!(
        "  GM            {:.3} mm about x, {:.3} mm about y, minimum {:.3} mm about the axis at {:.1}° ({})\n",
        f(&gm["about_x"]),
        f(&gm["about_y"]),
        f(&gm["min"]),
        f(&gm["min_axis_deg"]),
        if f(&gm["min"]) > 0.0 { "stable upright" } else { "unstable upright" }
    );
    s += &format!(
        "  GZ            max {:.3} mm at {:.0}°, vanishes at {}\n",
        f(&h["max_gz_mm"]),
        f(&h["max_gz_heel_deg"]),
        h["vanishing_angle_deg"].as_f64().map(|v| format!("{v:.1}°")).unwrap_or_else(|| "no angle up to 180°".into())
    );
    if let Some(e) = h["equilibrium"].as_object() {
        s += &format!(
            "  floats freely at draft {:.3} mm, heel {:.2}°, trim {:.2}°\n",
            f(&e["draft_mm"]),
            f(&e["heel_deg"]),
            f(&e["trim_deg"])
        );
    }
    s
}

pub fn inspect(a: &InspectArgs) -> Result<u8> {
    let outer = load_model_as(&a.model, &a.units, Purpose::Inspect)?;
    let void = a.void.as_ref().map(|p| load_model_as(p, &a.units, Purpose::Inspect)).transpose()?;
    let r = inspect_json(&outer, void.as_ref(), a)?;
    if a.json {
        println!("{}", serde_json::to_string_pretty(&r).unwrap_or_default());
    } else {
        print!("{}", inspect_text(&a.model.display().to_string(), &r));
    }
    Ok(0)
}
