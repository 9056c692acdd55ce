//! Every figure a result directory supports, drawn from its files: the cross-section,
//! the GZ curve (float), the simulated tilt or heel against time (solid against carved,
//! and rapier against MuJoCo when `mujoco_check.json` is there).

use super::{line_chart, section, Series, CARVED, OTHER, REFERENCE, SOLID};
use crate::error::{KeelError, Result};
use crate::mesh::{io, TriMesh};
use glam::DVec3;
use plotters::style::RGBColor;
use serde_json::Value;
use std::path::{Path, PathBuf};

fn read_json(path: &Path) -> Result<Value> {
    let text = std::fs::read_to_string(path).map_err(|source| KeelError::Io { path: path.to_path_buf(), source })?;
    serde_json::from_str(&text).map_err(|e| KeelError::Parse { path: path.to_path_buf(), reason: e.to_string() })
}

fn vec3(v: &Value) -> Option<DVec3> {
    Some(DVec3::new(v[0].as_f64()?, v[1].as_f64()?, v[2].as_f64()?))
}

fn xy(points: &Value, x: &str, y: &str) -> Vec<(f64, f64)> {
    let (Some(xs), Some(ys)) = (points[x].as_array(), points[y].as_array()) else {
        return Vec::new();
    };
    xs.iter().zip(ys).filter_map(|(a, b)| Some((a.as_f64()?, b.as_f64()?))).collect()
}

/// Draws the figures of the result directory `dir` and returns their paths (PNG and SVG).
pub fn result_figures(dir: &Path) -> Result<Vec<PathBuf>> {
    let report = read_json(&dir.join("report.json"))?;
    let name = |k: &str, d: &str| report[k].as_str().unwrap_or(d).to_string();
    let outer: TriMesh = io::read_mesh(&dir.join(name("outer_mesh", "outer.obj")))?;
    let void: TriMesh = io::read_mesh(&dir.join(name("interior_mesh", "interior.obj")))?;
    let app = report["app"].as_str().unwrap_or("carve").to_string();
    let mut written = Vec::new();

    // Cross-section through the carved centre of mass.
    let (before, after) = (vec3(&report["before"]["com_mm"]), vec3(&report["after"]["com_mm"]));
    let mut markers = Vec::new();
    if let Some(b) = before {
        markers.push(section::Marker { label: "centre of mass, solid", at: b, color: SOLID });
    }
    if let Some(a) = after {
        markers.push(section::Marker { label: "centre of mass, carved", at: a, color: CARVED });
    }
    if let Some(t) = vec3(&report["input"]["target_com_mm"]) {
        markers.push(section::Marker { label: "target", at: t, color: REFERENCE });
    }
    if let Some(b) = vec3(&report["target"]["cob_mm"]) {
        markers.push(section::Marker { label: "centre of buoyancy", at: b, color: OTHER });
    }
    let p = dir.join("section.png");
    let y0 = after.map(|a| a.y).unwrap_or_else(|| outer.bbox().center().y);
    section::write_section(
        &p,
        &format!("{app}: section y = {y0:.1} mm"),
        &outer,
        &void,
        y0,
        &markers,
        report["target"]["waterline_z_mm"].as_f64(),
    )?;
    written.push(p);

    // GZ curve of the carved body, with the GM tangent at the origin (floating results).
    if let Some(curve) = report["after"]["gz_curve"].as_array() {
        let pts: Vec<(f64, f64)> =
            curve.iter().filter_map(|q| Some((q["heel_deg"].as_f64()?, q["gz_mm"].as_f64()?))).collect();
        let gm = report["after"]["gm_mm"]["about_x"].as_f64().unwrap_or(0.0);
        let p = dir.join("gz.png");
        // The naval curves: free trim about x, and about the weakest-GM axis.
        let naval = &report["after"]["gz_naval"];
        let weakest = naval["about_weakest_axis"]["axis_deg"].as_f64().unwrap_or(0.0);
        let mut extra = Vec::new();
        for (key, trim, name, color, dashed) in [
            ("about_x", "free_trim", "GZ, carved (about x, free trim)".to_string(), CARVED, true),
            (
                "about_weakest_axis",
                "fixed_trim",
                format!("GZ, carved (weakest axis {weakest:.0}°, fixed trim)"),
                OTHER,
                false,
            ),
            (
                "about_weakest_axis",
                "free_trim",
                format!("GZ, carved (weakest axis {weakest:.0}°, free trim)"),
                OTHER,
                true,
            ),
        ] {
            if let Some(c) = naval[key][trim].as_array() {
                let points: Vec<(f64, f64)> =
                    c.iter().filter_map(|q| Some((q["heel_deg"].as_f64()?, q["gz_mm"].as_f64()?))).collect();
                extra.push((name, points, color, dashed));
            }
        }
        let mut series = vec![
            Series { name: "GZ, carved (about x, fixed trim)", points: pts, color: CARVED, dashed: false },
            Series {
                name: "GM·θ (slope at 0°)",
                points: vec![(0.0, 0.0), (57.2958, gm)],
                color: REFERENCE,
                dashed: true,
            },
        ];
        for (name, points, color, dashed) in &extra {
            series.push(Series { name, points: points.clone(), color: *color, dashed: *dashed });
        }
        line_chart(&p, "Righting lever GZ of the carved body", "heel angle (°)", "GZ (mm)", &series, &[(0.0, "")])?;
        written.push(p);
    }

    // The printing-tolerance figure: the GZ curve (float) or the righting lever about the nearest
    // support edge (stand) at nominal and at each perturbation's extreme.
    if let Some(p) = tolerance_figure(dir, &report)? {
        written.push(p);
    }

    // Simulated traces.
    let validation = dir.join("validation.json");
    if !validation.exists() {
        let svgs: Vec<PathBuf> = written.iter().map(|p| p.with_extension("svg")).collect();
        written.extend(svgs);
        return Ok(written);
    }
    let val = read_json(&validation)?;
    let mj = read_json(&dir.join("mujoco_check.json")).ok();
    for sc in val["scenarios"].as_array().into_iter().flatten() {
        let scenario = sc["name"].as_str().unwrap_or("?");
        let (column, label, limit) = match scenario {
            "float" => ("heel_deg", "heel (°)", None),
            "spin" => ("tilt_deg", "tilt of the body axis (°)", Some((15.0, "limit 15°"))),
            _ => ("tilt_deg", "tilt (°)", Some((5.0, "limit 5°"))),
        };
        let mut series = vec![
            Series {
                name: "solid, rapier3d",
                points: xy(&sc["traces"]["solid"], "t_s", column),
                color: SOLID,
                dashed: false,
            },
            Series {
                name: "carved, rapier3d",
                points: xy(&sc["traces"]["carved"], "t_s", column),
                color: CARVED,
                dashed: false,
            },
        ];
        let other =
            mj.as_ref().and_then(|m| m["scenarios"].as_array()?.iter().find(|s| s["name"] == scenario).cloned());
        if let Some(o) = &other {
            series.push(Series {
                name: "solid, MuJoCo",
                points: xy(&o["solid"]["mujoco"]["trace"], "t_s", column),
                color: SOLID,
                dashed: true,
            });
            series.push(Series {
                name: "carved, MuJoCo",
                points: xy(&o["carved"]["mujoco"]["trace"], "t_s", column),
                color: CARVED,
                dashed: true,
            });
        }
        series.retain(|s| !s.points.is_empty());
        let engines = if other.is_some() { "rapier3d (solid lines) and MuJoCo (dashed)" } else { "rapier3d" };
        let p = dir.join(format!("sim-{scenario}.png"));
        let hl: Vec<(f64, &str)> = limit.into_iter().collect();
        line_chart(&p, &format!("{scenario}: solid against carved, {engines}"), "time (s)", label, &series, &hl)?;
        written.push(p);

        // The agreement table: each theory row inside its assumptions as
        // (measured − predicted) / tolerance, for both engines (|·| ≤ 1 agrees).
        let scaled = |row: &Value, key: &str| -> Option<f64> {
            if !row["not_applicable"].is_null() {
                return None;
            }
            let t = row["tolerance"].as_f64()?;
            let v = (row[key].as_f64()? - row["predicted"].as_f64()?) / t.max(f64::MIN_POSITIVE);
            Some(v.clamp(-5.0, 5.0))
        };
        let mut rows: Vec<Series> = Vec::new();
        for (which, color) in [("solid", SOLID), ("carved", CARVED)] {
            let theory = sc[which]["theory"].as_array().cloned().unwrap_or_default();
            let rapier: Vec<(f64, f64)> =
                theory.iter().enumerate().filter_map(|(i, r)| Some(((i + 1) as f64, scaled(r, "measured")?))).collect();
            rows.push(Series {
                name: if which == "solid" { "solid, rapier3d" } else { "carved, rapier3d" },
                points: rapier,
                color,
                dashed: false,
            });
            let mj_rows = other.as_ref().and_then(|o| o[which]["theory"].as_array().cloned()).unwrap_or_default();
            let mujoco: Vec<(f64, f64)> =
                mj_rows.iter().enumerate().filter_map(|(i, r)| Some(((i + 1) as f64, scaled(r, "mujoco")?))).collect();
            rows.push(Series {
                name: if which == "solid" { "solid, MuJoCo" } else { "carved, MuJoCo" },
                points: mujoco,
                color,
                dashed: true,
            });
        }
        rows.retain(|s| !s.points.is_empty());
        if !rows.is_empty() {
            let p = dir.join(format!("theory-{scenario}.png"));
            line_chart(
                &p,
                &format!("{scenario}: simulation against theory (rows of validation.json, clamped to ±5)"),
                "theory row",
                "(measured − predicted) / tolerance",
                &rows,
                &[(1.0, "agrees within ±1"), (-1.0, "")],
            )?;
            written.push(p);
        }
    }
    let svgs: Vec<PathBuf> = written.iter().map(|p| p.with_extension("svg")).collect();
    written.extend(svgs);
    Ok(written)
}

/// Style of each tolerance case in `tolerance.png`.
fn case_style(case: &str) -> (RGBColor, bool, &'static str) {
    match case {
        "nominal" => (CARVED, false, "as carved"),
        "density_minus_3pct" => (OTHER, true, "density −3 %"),
        "density_plus_3pct" => (OTHER, false, "density +3 %"),
        "walls_0.2mm_thicker" => (REFERENCE, false, "walls 0.2 mm thicker"),
        "walls_0.2mm_thinner" => (REFERENCE, true, "walls 0.2 mm thinner"),
        _ => (SOLID, false, "centre of mass 0.5 mm off"),
    }
}

/// `tolerance.png` from report.json's `tolerance`, when the application has a curve to show.
fn tolerance_figure(dir: &Path, report: &Value) -> Result<Option<PathBuf>> {
    let Some(cases) = report["tolerance"]["cases"].as_array() else {
        return Ok(None);
    };
    let mut series = Vec::new();
    let (title, ylabel) = if cases.iter().any(|c| c["gz_curve"].is_array()) {
        for c in cases {
            let pts: Vec<(f64, f64)> = c["gz_curve"]
                .as_array()
                .into_iter()
                .flatten()
                .filter_map(|q| Some((q["heel_deg"].as_f64()?, q["gz_mm"].as_f64()?)))
                .collect();
            series.push((c["case"].as_str().unwrap_or("?").to_string(), pts));
        }
        ("Printing tolerance: GZ about the weakest-GM axis", "GZ (mm)")
    } else if cases.iter().any(|c| c["tip_over_angle_deg"].is_number()) {
        // Tilted by θ about the support edge nearest to it, the centre of mass (e inside the
        // edge, h above the base) is e cos θ − h sin θ inside the edge: zero at the tip-over angle.
        // Up to 1.6 times the largest tip-over angle, so that the zero crossings stand apart.
        let top = cases.iter().filter_map(|c| c["tip_over_angle_deg"].as_f64()).fold(1.0, f64::max);
        let top = (1.6 * top).clamp(5.0, 90.0);
        for c in cases {
            let (Some(e), Some(h)) = (c["edge_distance_mm"].as_f64(), c["com_height_mm"].as_f64()) else {
                continue;
            };
            let pts = (0..=200).map(|k| {
                let deg = top * k as f64 / 200.0;
                let t = deg.to_radians();
                (deg, e * t.cos() - h * t.sin())
            });
            series.push((c["case"].as_str().unwrap_or("?").to_string(), pts.collect()));
        }
        ("Printing tolerance: lever about the nearest support edge", "e·cos θ − h·sin θ (mm; 0 at the tip-over angle)")
    } else {
        return Ok(None);
    };
    let names: Vec<(String, RGBColor, bool)> = series
        .iter()
        .map(|(case, _)| {
            let (color, dashed, name) = case_style(case);
            (name.to_string(), color, dashed)
        })
        .collect();
    let lines: Vec<Series> = series
        .iter()
        .zip(&names)
        .map(|((_, pts), (name, color, dashed))| Series { name, points: pts.clone(), color: *color, dashed: *dashed })
        .collect();
    let p = dir.join("tolerance.png");
    let xlabel = if title.contains("GZ") { "heel angle (°)" } else { "tilt angle (°)" };
    line_chart(&p, title, xlabel, ylabel, &lines, &[(0.0, "")])?;
    Ok(Some(p))
}
