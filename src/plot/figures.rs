//! Every figure a result directory supports, drawn from its files: the cross-section,
//! the GZ curve (float), the simulated tilt or heel against time (solid against carved,
//! and rapier against MuJoCo when `mujoco_check.json` is there).

use super::{dot_chart, line_chart, section, Series, CARVED, OTHER, REFERENCE, SOLID};
use crate::error::{KeelError, Result};
use crate::mesh::{io, TriMesh};
use crate::report::{GzPointReport, Report};
use crate::sim::theory::TheoryCheck;
use crate::sim::trace::Trace;
use crate::sim::ValidationReport;
use glam::DVec3;
use plotters::style::RGBColor;
use serde::de::DeserializeOwned;
use serde_json::Value;
use std::path::{Path, PathBuf};

fn read_json<T: DeserializeOwned>(path: &Path) -> Result<T> {
    let text = std::fs::read_to_string(path).map_err(|source| KeelError::Io { path: path.to_path_buf(), source })?;
    serde_json::from_str(&text).map_err(|e| KeelError::Parse { path: path.to_path_buf(), reason: e.to_string() })
}

/// A point, when all three coordinates are numbers.
fn finite3(v: [f64; 3]) -> Option<DVec3> {
    Some(DVec3::from_array(v)).filter(|p| p.is_finite())
}

fn finite(v: f64) -> Option<f64> {
    Some(v).filter(|v| v.is_finite())
}

/// The points of a GZ curve whose heel and GZ are numbers.
fn gz_xy(curve: &[GzPointReport]) -> Vec<(f64, f64)> {
    curve.iter().filter_map(|q| Some((finite(q.heel_deg)?, finite(q.gz_mm)?))).collect()
}

/// A trace's column against time, where both are numbers.
fn trace_xy(trace: &Trace, y: &str) -> Vec<(f64, f64)> {
    trace.t_s.iter().zip(trace.column(y)).filter_map(|(&a, &b)| Some((finite(a)?, finite(b)?))).collect()
}

/// The same from a trace of `mujoco_check.json` (written by the MuJoCo script, read as it comes).
fn mujoco_xy(points: &Value, x: &str, y: &str) -> Vec<(f64, f64)> {
    let (Some(xs), Some(ys)) = (points[x].as_array(), points[y].as_array()) else {
        return Vec::new();
    };
    xs.iter().zip(ys).filter_map(|(a, b)| Some((a.as_f64()?, b.as_f64()?))).collect()
}

/// A theory row as its miss (measured − predicted, or the distance outside its range) over
/// its tolerance, clamped to ±5; none outside the theory.
fn scaled_row(
    not_applicable: bool,
    measured: Option<f64>,
    lower: Option<f64>,
    predicted: Option<f64>,
    tolerance: Option<f64>,
) -> Option<f64> {
    if not_applicable {
        return None;
    }
    let v = crate::sim::theory::miss(measured?, lower, predicted?) / tolerance?.max(f64::MIN_POSITIVE);
    Some(v.clamp(-5.0, 5.0))
}

fn scaled(row: &TheoryCheck) -> Option<f64> {
    scaled_row(
        row.not_applicable.is_some(),
        finite(row.measured),
        row.lower_bound,
        finite(row.predicted),
        finite(row.tolerance),
    )
}

fn scaled_mujoco(row: &Value) -> Option<f64> {
    scaled_row(
        !row["not_applicable"].is_null(),
        row["mujoco"].as_f64(),
        row["lower_bound"].as_f64(),
        row["predicted"].as_f64(),
        row["tolerance"].as_f64(),
    )
}

/// Draws the figures of the result directory `dir` and returns their paths (PNG and SVG).
pub fn result_figures(dir: &Path) -> Result<Vec<PathBuf>> {
    let report: Report = read_json(&dir.join("report.json"))?;
    let name = |k: &str, d: &str| if k.is_empty() { d.to_string() } else { k.to_string() };
    let outer: TriMesh = io::read_mesh(&dir.join(name(&report.outer_mesh, "outer.obj")))?;
    let void: TriMesh = io::read_void_mesh(&dir.join(name(&report.interior_mesh, "interior.obj")))?;
    let app = report.app.name();
    // Every input is read before the first figure is written: a bad one leaves no figures.
    let validation = dir.join("validation.json");
    let val: Option<ValidationReport> = if validation.exists() { Some(read_json(&validation)?) } else { None };
    let mut written = Vec::new();

    // Cross-section through the carved centre of mass.
    let (before, after) = (finite3(report.before.com_mm), finite3(report.after.com_mm));
    let mut markers = Vec::new();
    if let Some(b) = before {
        markers.push(section::Marker { label: "centre of mass, solid", at: b, color: SOLID });
    }
    if let Some(a) = after {
        markers.push(section::Marker { label: "centre of mass, carved", at: a, color: CARVED });
    }
    if let Some(t) = report.input.target_com_mm.and_then(finite3) {
        markers.push(section::Marker { label: "target", at: t, color: REFERENCE });
    }
    if let Some(b) = report.target.as_ref().and_then(|t| finite3(t.cob_mm)) {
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
        report.target.as_ref().and_then(|t| finite(t.waterline_z_mm)),
    )?;
    written.push(p);

    // GZ curve of the carved body, with the GM tangent at the origin (floating results).
    if let Some(h) = &report.after.hydrostatics {
        let pts = gz_xy(&h.gz_curve);
        let gm = finite(h.gm_mm.about_x).unwrap_or(0.0);
        let p = dir.join("gz.png");
        // The naval curves: free trim about x, and about the weakest-GM axis.
        let naval = &h.gz_naval;
        let weakest = finite(naval.about_weakest_axis.axis_deg).unwrap_or(0.0);
        let extra = [
            ("GZ, carved (about x, free trim)".to_string(), &naval.about_x.free_trim, CARVED, true),
            (
                format!("GZ, carved (weakest axis {weakest:.0}°, fixed trim)"),
                &naval.about_weakest_axis.fixed_trim,
                OTHER,
                false,
            ),
            (
                format!("GZ, carved (weakest axis {weakest:.0}°, free trim)"),
                &naval.about_weakest_axis.free_trim,
                OTHER,
                true,
            ),
        ]
        .map(|(name, curve, color, dashed)| (name, gz_xy(curve), color, dashed));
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
    let Some(val) = val else {
        let svgs: Vec<PathBuf> = written.iter().map(|p| p.with_extension("svg")).collect();
        written.extend(svgs);
        return Ok(written);
    };
    let mj: Option<Value> = read_json(&dir.join("mujoco_check.json")).ok();
    for sc in &val.scenarios {
        let scenario = sc.name.name();
        let (column, label, limit) = match scenario {
            "float" => ("heel_deg", "heel (°)", None),
            "spin" => ("tilt_deg", "tilt of the body axis (°)", Some((15.0, "limit 15°"))),
            _ => ("tilt_deg", "tilt (°)", Some((5.0, "limit 5°"))),
        };
        let mut series = vec![
            Series { name: "solid, rapier3d", points: trace_xy(&sc.traces.solid, column), color: SOLID, dashed: false },
            Series {
                name: "carved, rapier3d",
                points: trace_xy(&sc.traces.carved, column),
                color: CARVED,
                dashed: false,
            },
        ];
        let other =
            mj.as_ref().and_then(|m| m["scenarios"].as_array()?.iter().find(|s| s["name"] == scenario).cloned());
        if let Some(o) = &other {
            series.push(Series {
                name: "solid, MuJoCo",
                points: mujoco_xy(&o["solid"]["mujoco"]["trace"], "t_s", column),
                color: SOLID,
                dashed: true,
            });
            series.push(Series {
                name: "carved, MuJoCo",
                points: mujoco_xy(&o["carved"]["mujoco"]["trace"], "t_s", column),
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
        // (measured − predicted) / tolerance, for both engines (|·| ≤ 1 agrees); the rows
        // outside their assumptions in grey.
        let mut rows: Vec<Series> = Vec::new();
        for (which, outcome, color) in [("solid", &sc.solid, SOLID), ("carved", &sc.carved, CARVED)] {
            let rapier: Vec<(f64, f64)> =
                outcome.theory().iter().enumerate().filter_map(|(i, r)| Some(((i + 1) as f64, scaled(r)?))).collect();
            rows.push(Series {
                name: if which == "solid" { "solid, rapier3d" } else { "carved, rapier3d" },
                points: rapier,
                color,
                dashed: false,
            });
            // Rows outside their theory are drawn too, grey: not judged, but not hidden.
            let outside: Vec<(f64, f64)> = outcome
                .theory()
                .iter()
                .enumerate()
                .filter(|(_, r)| r.not_applicable.is_some())
                .filter_map(|(i, r)| {
                    let v =
                        scaled_row(false, finite(r.measured), r.lower_bound, finite(r.predicted), finite(r.tolerance));
                    Some(((i + 1) as f64, v?))
                })
                .collect();
            rows.push(Series {
                name: if which == "solid" {
                    "solid, outside its theory (not judged)"
                } else {
                    "carved, outside its theory (not judged)"
                },
                points: outside,
                color: REFERENCE,
                dashed: which == "solid",
            });
            let mj_rows = other.as_ref().and_then(|o| o[which]["theory"].as_array().cloned()).unwrap_or_default();
            let mujoco: Vec<(f64, f64)> =
                mj_rows.iter().enumerate().filter_map(|(i, r)| Some(((i + 1) as f64, scaled_mujoco(r)?))).collect();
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
            dot_chart(
                &p,
                &format!("{scenario}: simulation against theory (rows of validation.json, clamped to ±5)"),
                "theory row",
                "(measured − predicted) / tolerance (0 within a range)",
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
fn tolerance_figure(dir: &Path, report: &Report) -> Result<Option<PathBuf>> {
    let Some(tolerance) = &report.tolerance else {
        return Ok(None);
    };
    let cases = &tolerance.cases;
    let tip = |c: &crate::report::CaseReport| c.stand.as_ref().and_then(|s| finite(s.tip_over_angle_deg));
    let mut series = Vec::new();
    let (title, ylabel) = if cases.iter().any(|c| c.float.is_some()) {
        for c in cases {
            let pts = c.float.as_ref().map(|f| gz_xy(&f.gz_curve)).unwrap_or_default();
            series.push((c.case.clone(), pts));
        }
        ("Printing tolerance: GZ about the weakest-GM axis", "GZ (mm)")
    } else if cases.iter().any(|c| tip(c).is_some()) {
        // Up to 1.6 times the largest tip-over angle, so that the zero crossings stand apart.
        let top = cases.iter().filter_map(tip).fold(1.0, f64::max);
        let top = (1.6 * top).clamp(5.0, 90.0);
        for c in cases {
            let Some(s) = c.stand.as_ref() else { continue };
            let pts: Vec<(f64, f64)> = if !s.lever_curve.is_empty() {
                // The convex hull turned about the case's weakest support edge, as report.json has it.
                s.lever_curve.iter().filter(|p| p.tilt_deg <= top).map(|p| (p.tilt_deg, p.lever_mm)).collect()
            } else {
                // (A report without the curve: tilted by θ about the support edge nearest to it,
                // the centre of mass e inside the edge and h above the base is e cos θ − h sin θ
                // inside it.)
                let (Some(e), Some(h)) = (finite(s.edge_distance_mm), finite(s.com_height_mm)) else { continue };
                (0..=200)
                    .map(|k| {
                        let deg = top * k as f64 / 200.0;
                        let t = deg.to_radians();
                        (deg, e * t.cos() - h * t.sin())
                    })
                    .collect()
            };
            series.push((c.case.clone(), pts));
        }
        (
            "Printing tolerance: righting lever about the weakest support edge",
            "righting lever (mm; 0 at the tip-over angle)",
        )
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
