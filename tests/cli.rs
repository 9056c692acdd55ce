//! The real binary against small generated inputs: exit codes, messages, files.

mod sim_support;

use assert_cmd::Command;
use glam::DVec3;
use keel::mesh::{io, shapes, TriMesh};
use std::path::Path;

fn keel() -> Command {
    Command::cargo_bin("keel").expect("binary")
}

fn write(dir: &Path, name: &str, mesh: &TriMesh) -> std::path::PathBuf {
    let p = dir.join(name);
    io::write_mesh(&p, mesh).unwrap();
    p
}

fn stderr_of(out: &std::process::Output) -> String {
    String::from_utf8_lossy(&out.stderr).into_owned()
}

/// A missing file is bad input: exit 2 and a message naming the file.
#[test]
fn missing_model_exits_2() {
    let out = keel().args(["inspect", "/nonexistent/model.obj"]).output().unwrap();
    assert_eq!(out.status.code(), Some(2));
    assert!(stderr_of(&out).contains("/nonexistent/model.obj"));
}

/// A mesh with a hole is refused with the number of boundary edges, where the first is
/// (the middle of an edge of the missing triangle) and what to do.
#[test]
fn open_mesh_is_refused_with_its_defect() {
    let dir = tempfile::tempdir().unwrap();
    let mut m = shapes::cuboid(DVec3::ZERO, DVec3::splat(10.0));
    let [a, b, c] = m.corners(m.triangles.len() - 1);
    m.triangles.pop();
    let p = write(dir.path(), "open.obj", &m);
    let out = keel().arg("inspect").arg(&p).output().unwrap();
    assert_eq!(out.status.code(), Some(2));
    let err = stderr_of(&out);
    assert!(err.contains("not closed: 3 boundary edge(s)") && err.contains("close the holes"), "{err}");
    let at = err.split("the first at (").nth(1).and_then(|r| r.split(") mm").next()).expect("a location");
    let xyz: Vec<f64> = at.split(", ").map(|w| w.parse().unwrap()).collect();
    let at = DVec3::new(xyz[0], xyz[1], xyz[2]);
    assert!([(a, b), (b, c), (c, a)].iter().any(|&(p, q)| at.distance((p + q) * 0.5) < 1e-3), "{err}");
}

/// `keel inspect --json` on the box barge has the documented keys and the closed-form draft.
#[test]
fn inspect_json_box_barge() {
    let dir = tempfile::tempdir().unwrap();
    let p = write(dir.path(), "barge.stl", &shapes::cuboid(DVec3::ZERO, DVec3::new(120.0, 40.0, 30.0)));
    let out = keel().arg("inspect").arg(&p).args(["--density", "500", "--json"]).output().unwrap();
    assert!(out.status.success(), "{}", stderr_of(&out));
    let v: serde_json::Value = serde_json::from_slice(&out.stdout).unwrap();
    let h = &v["hydrostatics"];
    assert_eq!(h["floats"], serde_json::json!(true));
    assert!((h["draft_mm"].as_f64().unwrap() - 15.0).abs() < 1e-6);
    // GM about x = T/2 + B²/(12T) − KG with T = 15, B = 40, KG = 15.
    let gm = 7.5 + 1600.0 / 180.0 - 15.0;
    assert!((h["gm_mm"]["about_x"].as_f64().unwrap() - gm).abs() < 1e-6);
    for key in ["volume_mm3", "mass_kg", "com_mm", "inertia_com_kg_mm2"] {
        assert!(v.get(key).is_some(), "missing {key}");
    }
    for key in [
        "waterline_z_mm",
        "displaced_volume_mm3",
        "cob_mm",
        "waterplane_area_mm2",
        "gz_curve",
        "vanishing_angle_deg",
        "max_gz_mm",
        "max_gz_heel_deg",
        "equilibrium",
    ] {
        assert!(h.get(key).is_some(), "missing hydrostatics.{key}");
    }
    let curve = h["gz_curve"].as_array().unwrap();
    let angles: Vec<f64> = curve.iter().map(|p| p["heel_deg"].as_f64().unwrap()).collect();
    for a in (0..=90).step_by(5).chain((100..=180).step_by(10)) {
        assert!(angles.iter().any(|&x| (x - a as f64).abs() < 1e-9), "GZ curve lacks {a}°");
    }
}

/// A solid PLA body sinks: floats = false and no hydrostatics.
#[test]
fn inspect_reports_a_sinking_body() {
    let dir = tempfile::tempdir().unwrap();
    let p = write(dir.path(), "ball.obj", &shapes::icosphere(20.0, 3));
    let out = keel().arg("inspect").arg(&p).arg("--json").output().unwrap();
    assert!(out.status.success());
    let v: serde_json::Value = serde_json::from_slice(&out.stdout).unwrap();
    assert_eq!(v["hydrostatics"]["floats"], serde_json::json!(false));
    assert!(v["hydrostatics"].get("gm_mm").is_none());
}

/// Floating a body deeper than its solid weight allows is infeasible: exit 3, the numbers in
/// the message, and no output directory contents.
#[test]
fn float_lighter_than_buoyancy_exits_3_without_files() {
    let dir = tempfile::tempdir().unwrap();
    let p = write(dir.path(), "box.obj", &shapes::cuboid(DVec3::ZERO, DVec3::new(60.0, 30.0, 20.0)));
    let out_dir = dir.path().join("out");
    // Density 500: the solid box floats at 10 mm; a 15 mm draft needs more mass than it has.
    let out = keel()
        .arg("float")
        .arg(&p)
        .args(["--draft", "15", "--density", "500", "--quiet", "--out"])
        .arg(&out_dir)
        .output()
        .unwrap();
    assert_eq!(out.status.code(), Some(3), "{}", stderr_of(&out));
    let err = stderr_of(&out);
    assert!(err.contains("lighter than the buoyancy") && err.contains(" g"), "{err}");
    let files: Vec<_> = std::fs::read_dir(&out_dir).map(|d| d.collect()).unwrap_or_default();
    assert!(files.is_empty(), "no files may be written: {files:?}");
}

/// Unknown shapes are bad input.
#[test]
fn unknown_shape_exits_2() {
    let dir = tempfile::tempdir().unwrap();
    let out = keel().args(["shapes", "teacup", "--out"]).arg(dir.path().join("x.obj")).output().unwrap();
    assert_eq!(out.status.code(), Some(2));
    assert!(stderr_of(&out).contains("box"));
}

/// `keel shapes` writes a closed mesh that `keel inspect` accepts.
#[test]
fn shapes_round_trip_through_inspect() {
    let dir = tempfile::tempdir().unwrap();
    for name in keel::mesh::shapes::NAMES {
        let p = dir.path().join(format!("{name}.stl"));
        keel().args(["shapes", name, "--size", "50", "--out"]).arg(&p).assert().success();
        keel().arg("inspect").arg(&p).assert().success();
    }
}

/// `--up` turns the model before carving: a 60 × 40 × 20 box with its x axis turned up is
/// carved, and written, standing 60 mm tall.
#[test]
fn up_turns_the_model() {
    let dir = tempfile::tempdir().unwrap();
    let p = write(dir.path(), "box.obj", &shapes::subdivided_cuboid(DVec3::ZERO, DVec3::new(60.0, 40.0, 20.0), 6));
    let out = dir.path().join("out");
    let res = keel()
        .arg("carve")
        .arg(&p)
        .args(["--target-com", "0,0,0", "--up", "1,0,0", "--void-vertices", "800", "--quiet", "--out"])
        .arg(&out)
        .output()
        .unwrap();
    // The target is a corner of the box: out of reach, so the goal is missed (exit 5), but
    // the results are written.
    assert_eq!(res.status.code(), Some(5), "{}", stderr_of(&res));
    let outer = io::read_mesh(&out.join("outer.obj")).unwrap();
    let e = outer.bbox().extent();
    assert!((e.z - 60.0).abs() < 1e-9 && (e.x - 20.0).abs() < 1e-9 && (e.y - 40.0).abs() < 1e-9, "{e}");
    let report: serde_json::Value =
        serde_json::from_str(&std::fs::read_to_string(out.join("report.json")).unwrap()).unwrap();
    assert_eq!(report["input"]["up"], serde_json::json!([1.0, 0.0, 0.0]));
}

/// `keel validate` on a result whose report.json was edited (the carved mass 1 % off)
/// exits 2 and names the difference: the simulated bodies are the printed meshes.
#[test]
fn validate_refuses_an_edited_report() {
    let dir = tempfile::tempdir().unwrap();
    sim_support::write_stand_dir(dir.path());
    let path = dir.path().join("report.json");
    let mut v: serde_json::Value = serde_json::from_slice(&std::fs::read(&path).unwrap()).unwrap();
    v["after"]["mass_kg"] = serde_json::Value::from(v["after"]["mass_kg"].as_f64().unwrap() * 1.01);
    std::fs::write(&path, serde_json::to_vec(&v).unwrap()).unwrap();
    let out = keel().arg("validate").arg(dir.path()).args(["--seconds", "0.2"]).output().unwrap();
    assert_eq!(out.status.code(), Some(2));
    let err = stderr_of(&out);
    assert!(err.contains("after.mass_kg") && err.contains("report.json"), "{err}");
    assert!(!dir.path().join("validation.json").exists());
}

/// `keel bench --quick --builtin` runs the built-in shapes at the default resolution only
/// and writes table.md and table.csv with one row per case (float, spin, stand), and no
/// scaling table; with `--repeat 2`, each row twice, the fastest kept (every run carved the
/// same, or the row would say "failed"), the slowest's total beside it.
#[test]
fn bench_quick_writes_the_tables() {
    let dir = tempfile::tempdir().unwrap();
    let out = dir.path().join("bench");
    let res = keel()
        .arg("bench")
        .args(["--quick", "--void-vertices", "500", "--builtin", "--repeat", "2"])
        .arg("--out")
        .arg(&out)
        .output()
        .unwrap();
    assert_eq!(res.status.code(), Some(0), "{}", stderr_of(&res));
    let md = std::fs::read_to_string(out.join("table.md")).unwrap();
    let csv = std::fs::read_to_string(out.join("table.csv")).unwrap();
    assert!(md.starts_with("| model | app | pose | void target |"), "{md}");
    let rows: Vec<&str> = md.lines().filter(|l| l.starts_with("| ") && !l.starts_with("| model")).collect();
    assert_eq!(rows.len(), 3, "{md}");
    for (row, app) in rows.iter().zip(["float", "spin", "stand"]) {
        assert!(row.contains(&format!(" {app} | file | 500 (default) |")) && !row.contains("failed"), "{row}");
    }
    let lines: Vec<&str> = csv.lines().collect();
    assert!(lines[0].starts_with("model,app,pose,resolution,void_target,"), "{csv}");
    assert_eq!(lines.len(), 4, "{csv}");
    let columns = lines[0].split(',').count();
    assert!(lines.iter().all(|l| l.split(',').count() == columns), "{csv}");
    let header: Vec<&str> = lines[0].split(',').collect();
    let col = |name: &str| header.iter().position(|&h| h == name).unwrap();
    for l in &lines[1..] {
        let f: Vec<&str> = l.split(',').collect();
        assert_eq!(f[col("runs")], "2", "{l}");
        let (total, slowest): (f64, f64) = (f[col("total_s")].parse().unwrap(), f[col("slowest_s")].parse().unwrap());
        assert!(total > 0.0 && slowest >= total, "{l}");
    }
    assert!(!out.join("scaling.md").exists());
    let stdout = String::from_utf8_lossy(&res.stdout);
    assert!(stdout.contains("| hull | float |"), "{stdout}");
}
