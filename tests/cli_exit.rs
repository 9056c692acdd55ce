//! The exit-status table through the real binary (each status at least once), the goal
//! status of report.json, negative option values, materials, units and hollow.3mf.

use assert_cmd::Command;
use glam::DVec3;
use keel::mesh::{io, shapes, TriMesh};
use serde_json::{json, Value};
use std::path::{Path, PathBuf};

fn keel() -> Command {
    Command::cargo_bin("keel").expect("binary")
}

fn write(dir: &Path, name: &str, mesh: &TriMesh) -> PathBuf {
    let p = dir.join(name);
    io::write_mesh(&p, mesh).unwrap();
    p
}

/// `keel CMD MODEL ARGS... OUT`: ARGS end with the flag OUT belongs to (`--out`).
fn run(cmd: &str, model: &Path, args: &[&str], out: &Path) -> std::process::Output {
    keel().arg(cmd).arg(model).args(args).arg(out).output().unwrap()
}

fn text(b: &[u8]) -> String {
    String::from_utf8_lossy(b).into_owned()
}

fn report(out: &Path) -> Value {
    serde_json::from_str(&std::fs::read_to_string(out.join("report.json")).unwrap()).unwrap()
}

fn stand_box(dir: &Path) -> PathBuf {
    write(dir, "box.obj", &shapes::subdivided_cuboid(DVec3::ZERO, DVec3::new(60.0, 40.0, 30.0), 8))
}

/// Exit 0: a reachable stand target is met; report.json says so, with every criterion met.
#[test]
fn exit_0_when_the_goal_is_met() {
    let dir = tempfile::tempdir().unwrap();
    let model = stand_box(dir.path());
    let out = dir.path().join("out");
    let res = run("stand", &model, &["--target", "33,22", "--void-vertices", "800", "--quiet", "--out"], &out);
    assert_eq!(res.status.code(), Some(0), "{}", text(&res.stderr));
    let r = report(&out);
    assert_eq!(r["goal_met"], json!(true));
    assert_eq!(r["goal"]["met"], json!(true));
    let criteria = r["goal"]["criteria"].as_array().unwrap();
    assert!(criteria.iter().all(|c| c["met"] == json!(true)) && criteria.len() == 3, "{criteria:?}");
    assert!(criteria[0]["reached"].as_f64().unwrap() <= 1e-3);
    // The box's sharp edges: the tip-over angle is atan(d_edge / c_z), the nearest edge (y = 40) 18 mm off.
    let cz = r["after"]["com_mm"][2].as_f64().unwrap();
    let tip = criteria[2]["reached"].as_f64().unwrap();
    assert!(
        criteria[2]["quantity"] == json!("tip_over_angle_deg") && (tip - 18f64.atan2(cz).to_degrees()).abs() < 1e-3,
        "{tip}"
    );
    assert!(text(&res.stdout).contains("stands: centre of mass over the target"));
    assert!(!text(&res.stdout).contains("GOAL NOT MET"));
    // The optimality bound is below what the carving reached, and the summary says so.
    let (lo, cz) = (r["bound"]["c_z_min_mm"].as_f64().unwrap(), r["after"]["com_mm"][2].as_f64().unwrap());
    assert!(lo <= cz && lo > 0.0, "bound {lo} vs carved {cz}");
    assert!((r["bound"]["gap_mm"].as_f64().unwrap() - (cz - lo)).abs() < 1e-9);
    assert!(text(&res.stdout).contains("no carving can go below"), "{}", text(&res.stdout));
}

/// `keel bound`: the bound below the box barge's closed-form optimum, and its exit statuses.
#[test]
fn bound_command_statuses() {
    let dir = tempfile::tempdir().unwrap();
    let model = write(dir.path(), "barge.obj", &shapes::cuboid(DVec3::ZERO, DVec3::new(60.0, 40.0, 30.0)));
    let res = keel()
        .arg("bound")
        .arg(&model)
        .args([
            "--app",
            "float",
            "--draft",
            "12",
            "--thickness",
            "2",
            "--density",
            "1250",
            "--resolution",
            "1",
            "--json",
        ])
        .output()
        .unwrap();
    assert_eq!(res.status.code(), Some(0), "{}", text(&res.stderr));
    let b: Value = serde_json::from_str(&text(&res.stdout)).unwrap();
    // Closed form: the top slab of the inner box holds the removed material.
    let (v, vt, a) = (72000.0, 60.0 * 40.0 * 12.0 / 1.25, 56.0 * 36.0);
    let z0 = 28.0 - (v - vt) / a;
    let exact = (v * 15.0 - (v - vt) * (z0 + 28.0) / 2.0) / vt;
    let lo = b["c_z_min_mm"].as_f64().unwrap();
    assert!(lo <= exact && lo > exact - 3.0, "bound {lo} vs optimum {exact}");
    for (args, code, says) in [
        (vec!["--app", "swim"], 2, "float or stand"),
        (vec!["--app", "float"], 2, "--draft"),
        (vec!["--app", "float", "--draft", "1"], 3, "too heavy to float"),
        (vec!["--app", "stand", "--target", "500,0"], 3, "outside the support polygon"),
    ] {
        let res = keel().arg("bound").arg(&model).args(&args).output().unwrap();
        assert_eq!(res.status.code(), Some(code), "{args:?}: {}", text(&res.stderr));
        assert!(text(&res.stderr).contains(says), "{args:?}: {}", text(&res.stderr));
    }
}

/// Exit 1: an internal failure, here writing to a full device (a path that is fine, a disk
/// that is not); the message names the file and the cause.
#[cfg(target_os = "linux")]
#[test]
fn exit_1_when_writing_fails() {
    let dir = tempfile::tempdir().unwrap();
    let full = dir.path().join("full.stl");
    std::os::unix::fs::symlink("/dev/full", &full).unwrap();
    let res = keel().args(["shapes", "box", "--out"]).arg(&full).output().unwrap();
    assert_eq!(res.status.code(), Some(1), "{}", text(&res.stderr));
    let err = text(&res.stderr);
    assert!(err.contains("cannot write") && err.contains("full.stl") && err.contains("No space left"), "{err}");
}

/// Exit 2: bad input, e.g. a comma-pair where a triple is needed, or two densities at once.
#[test]
fn exit_2_for_bad_options() {
    let dir = tempfile::tempdir().unwrap();
    let model = stand_box(dir.path());
    let out = dir.path().join("out");
    let res = keel().arg("carve").arg(&model).args(["--target-com", "-5,0", "--out"]).arg(&out).output().unwrap();
    assert_eq!(res.status.code(), Some(2));
    assert!(text(&res.stderr).contains("expected three finite numbers X,Y,Z, got '-5,0'"), "{}", text(&res.stderr));
    let res = keel().arg("inspect").arg(&model).args(["--material", "petg", "--density", "1000"]).output().unwrap();
    assert_eq!(res.status.code(), Some(2));
    assert!(text(&res.stderr).contains("cannot be used with"), "{}", text(&res.stderr));
    assert!(!out.exists());
}

/// Exit 3: infeasible before carving (no support polygon under a ball); nothing written.
#[test]
fn exit_3_when_infeasible_before_carving() {
    let dir = tempfile::tempdir().unwrap();
    let model = write(dir.path(), "ball.obj", &shapes::icosphere(20.0, 3));
    let out = dir.path().join("out");
    let res = run("stand", &model, &["--contact-tolerance", "0.01", "--quiet", "--out"], &out);
    assert_eq!(res.status.code(), Some(3));
    assert!(text(&res.stderr).contains("no support polygon"));
    assert!(!out.exists(), "nothing may be written");
    // A model no thicker than two walls, in any application: the sizes are named.
    for (app, extra) in [("stand", &[][..]), ("spin", &[][..]), ("float", &["--draft", "0.2"][..])] {
        let res = run(app, &model, &[extra, &["--scale", "0.01", "--quiet", "--out"]].concat(), &out);
        assert_eq!(res.status.code(), Some(3), "{app}: {}", text(&res.stderr));
        assert!(
            text(&res.stderr).contains("no room for a void: the model is 0.40 × 0.40 × 0.40 mm"),
            "{}",
            text(&res.stderr)
        );
        assert!(!out.exists(), "nothing may be written");
    }
}

/// Exit 2: a model less than a micrometre across is in another unit or damaged, in every
/// command that reads one; the size and the flags are named, nothing written.
#[test]
fn exit_2_for_a_model_under_a_micrometre() {
    let dir = tempfile::tempdir().unwrap();
    let model = write(dir.path(), "ball.obj", &shapes::icosphere(20.0, 3));
    let out = dir.path().join("out");
    for (app, extra) in [("stand", &[][..]), ("spin", &[][..]), ("float", &["--draft", "2e-29"][..])] {
        let res = run(app, &model, &[extra, &["--scale", "1e-30", "--quiet", "--out"]].concat(), &out);
        assert_eq!(res.status.code(), Some(2), "{app}: {}", text(&res.stderr));
        let err = text(&res.stderr);
        assert!(err.contains("only 4.000e-29 mm across") && err.contains("--units"), "{err}");
        assert!(!out.exists(), "nothing may be written");
    }
    let res = keel().arg("inspect").arg(&model).args(["--scale", "1e-30"]).output().unwrap();
    assert_eq!(res.status.code(), Some(2), "{}", text(&res.stderr));
    assert!(text(&res.stderr).contains("only 4.000e-29 mm across"), "{}", text(&res.stderr));
}

/// Exit 4: an egg carved to spin on its tip, validated at a fifth of its minimal spin rate,
/// falls over.
#[test]
fn exit_4_when_validation_fails() {
    let dir = tempfile::tempdir().unwrap();
    let model = write(dir.path(), "top.obj", &shapes::ellipsoid(DVec3::new(12.0, 12.0, 25.0), 3));
    let out = dir.path().join("out");
    let res =
        keel().arg("spin").arg(&model).args(["--void-vertices", "800", "--quiet", "--out"]).arg(&out).output().unwrap();
    assert!(matches!(res.status.code(), Some(0 | 5)), "{}", text(&res.stderr));
    let rate = report(&out)["after"]["min_spin_rate_rad_s"].as_f64().unwrap();
    let res = keel()
        .arg("validate")
        .arg(&out)
        .args(["--scenario", "spin", "--seconds", "1.5", "--rate", &format!("{}", 0.2 * rate)])
        .output()
        .unwrap();
    assert_eq!(res.status.code(), Some(4), "{}{}", text(&res.stdout), text(&res.stderr));
}

/// Exit 5: the centre of mass cannot reach a corner of the box (1 mm in from three faces);
/// the results are written, report.json says by how much the goal was missed, the summary
/// what to try. A point outside the box is infeasible before carving (exit 3, nothing written).
#[test]
fn exit_5_when_carved_but_the_goal_is_missed() {
    let dir = tempfile::tempdir().unwrap();
    let model = stand_box(dir.path());
    let out = dir.path().join("out");
    let res = run("carve", &model, &["--target-com", "-5,0,30", "--quiet", "--out"], &out);
    assert_eq!(res.status.code(), Some(3), "{}", text(&res.stderr));
    assert!(text(&res.stderr).contains("lies outside the model's bounding box") && !out.exists());
    let res = run("carve", &model, &["--target-com", "1,1,29", "--void-vertices", "800", "--quiet", "--out"], &out);
    assert_eq!(res.status.code(), Some(5), "{}", text(&res.stderr));
    let r = report(&out);
    assert_eq!(r["goal_met"], json!(false));
    assert_eq!(r["input"]["target_com_mm"], json!([1.0, 1.0, 29.0]));
    let c = &r["goal"]["criteria"][0];
    assert_eq!(c["quantity"], json!("distance_to_target_mm"));
    assert!(c["miss"].as_f64().unwrap() > 10.0, "{c}");
    assert_eq!(c["reached"], r["after"]["distance_to_target_mm"]);
    let stdout = text(&res.stdout);
    assert!(stdout.contains("GOAL NOT MET: distance_to_target_mm = ") && stdout.contains("Try: "), "{stdout}");
    for f in ["hollow.stl", "hollow.3mf", "interior.obj", "outer.obj", "report.json", "trace.json"] {
        assert!(out.join(f).exists(), "{f} missing");
    }
}

/// Exit 5 for spin: an egg standing on its tip (long axis vertical) cannot get its largest
/// principal axis vertical; the summary says so and suggests --up.
#[test]
fn spin_of_an_egg_on_its_tip_exits_5() {
    let dir = tempfile::tempdir().unwrap();
    let model = write(dir.path(), "egg.obj", &shapes::ellipsoid(DVec3::new(12.0, 12.0, 25.0), 3));
    let out = dir.path().join("out");
    let res =
        keel().arg("spin").arg(&model).args(["--void-vertices", "800", "--quiet", "--out"]).arg(&out).output().unwrap();
    assert_eq!(res.status.code(), Some(5), "{}", text(&res.stderr));
    let stdout = text(&res.stdout);
    assert!(
        stdout.contains("will NOT spin true") && stdout.contains("axis_tilt_deg") && stdout.contains("--up"),
        "{stdout}"
    );
    assert_eq!(report(&out)["goal_met"], json!(false));
}

/// Exit 3 before carving: a box on its flat base is no top. Its bottom's radius of curvature
/// (about its area over 2π·0.05 mm) is far above the box's height, which bounds the centre of
/// mass's: no carving meets R ≤ l, so nothing is carved and nothing written.
#[test]
fn spin_on_a_flat_bottom_is_refused_before_carving() {
    let dir = tempfile::tempdir().unwrap();
    let model = write(dir.path(), "box.obj", &shapes::subdivided_cuboid(DVec3::ZERO, DVec3::new(30.0, 15.0, 12.0), 4));
    let out = dir.path().join("out");
    let res = run("spin", &model, &["--quiet", "--out"], &out);
    assert_eq!(res.status.code(), Some(3), "{}", text(&res.stderr));
    let err = text(&res.stderr);
    assert!(err.contains("too flat to spin on") && err.contains("12.0 mm") && err.contains("--contact"), "{err}");
    assert!(!out.exists());
}

/// Exit 5 for float: a tall 20 × 20 × 80 mm box at a 30 mm draft is carved to the right
/// weight, but it is unstable upright and capsizes; the summary names GM and the heel.
#[test]
fn float_of_a_tall_box_capsizes_and_exits_5() {
    let dir = tempfile::tempdir().unwrap();
    let model = write(dir.path(), "tall.obj", &shapes::cuboid(DVec3::ZERO, DVec3::new(20.0, 20.0, 80.0)));
    let out = dir.path().join("out");
    let res = run("float", &model, &["--draft", "30", "--void-vertices", "800", "--quiet", "--out"], &out);
    assert_eq!(res.status.code(), Some(5), "{}", text(&res.stderr));
    let stdout = text(&res.stdout);
    assert!(stdout.contains("UNSTABLE") && stdout.contains("GOAL NOT MET: gm_min_mm = -"), "{stdout}");
    assert!(stdout.contains("--draft") && stdout.contains("--up"), "{stdout}");
    let r = report(&out);
    let gm = r["goal"]["criteria"].as_array().unwrap().iter().find(|c| c["quantity"] == json!("gm_min_mm")).unwrap();
    assert_eq!(gm["met"], json!(false));
    assert_eq!(gm["reached"], r["after"]["gm_mm"]["min"]);
}

/// A solid that already floats level at the draft needs no void: the result is written with
/// an empty interior.obj (the model prints solid), hollow.stl is the outer surface, exit 0,
/// and the result can be validated and drawn. A 30 × 15 × 12 mm box at 500 kg/m³ in water
/// floats at half its height, 6 mm, with GM = B²/(12 T) − (H − T)/2 = 225/72 − 3 = 0.125 mm.
#[test]
fn a_solid_that_already_floats_at_the_draft_prints_solid() {
    let dir = tempfile::tempdir().unwrap();
    let model = write(dir.path(), "box.obj", &shapes::subdivided_cuboid(DVec3::ZERO, DVec3::new(30.0, 15.0, 12.0), 6));
    let out = dir.path().join("out");
    let res =
        run("float", &model, &["--draft", "6", "--density", "500", "--void-vertices", "800", "--quiet", "--out"], &out);
    assert_eq!(res.status.code(), Some(0), "{}{}", text(&res.stdout), text(&res.stderr));
    assert!(text(&res.stdout).contains("no void left"), "{}", text(&res.stdout));
    assert!(io::read_void_mesh(&out.join("interior.obj")).unwrap().triangles.is_empty());
    let hollow = io::read_mesh(&out.join("hollow.stl")).unwrap();
    assert!((hollow.signed_volume() - 30.0 * 15.0 * 12.0).abs() < 1e-6, "{}", hollow.signed_volume());
    let gm = report(&out)["after"]["gm_mm"]["min"].as_f64().unwrap();
    assert!((gm - 0.125).abs() < 1e-6, "GM {gm} mm against the box's 0.125 mm");
    let plot = keel().arg("plot").arg(&out).output().unwrap();
    assert_eq!(plot.status.code(), Some(0), "{}", text(&plot.stderr));
    let validate = keel().args(["validate", "--seconds", "3"]).arg(&out).output().unwrap();
    assert_eq!(validate.status.code(), Some(0), "{}{}", text(&validate.stdout), text(&validate.stderr));
    let v: Value = serde_json::from_str(&std::fs::read_to_string(out.join("validation.json")).unwrap()).unwrap();
    assert_eq!(v["scenarios"][0]["carved"]["passed"], json!(true));
}

/// Every comma option takes negative numbers without `=`: --com, --up, --contact, --target.
#[test]
fn negative_numbers_are_accepted_everywhere() {
    let dir = tempfile::tempdir().unwrap();
    let model = write(dir.path(), "box.obj", &shapes::cuboid(DVec3::splat(-10.0), DVec3::splat(10.0)));
    let res = keel().arg("inspect").arg(&model).args(["--com", "-1,-2,-3", "--json"]).output().unwrap();
    assert!(res.status.success(), "{}", text(&res.stderr));
    let v: Value = serde_json::from_slice(&res.stdout).unwrap();
    assert_eq!(v["com_mm"], json!([-1.0, -2.0, -3.0]));
    let out = dir.path().join("s");
    let res = run(
        "stand",
        &model,
        &["--target", "-1,-1", "--up", "0,0,-1", "--void-vertices", "800", "--quiet", "--out"],
        &out,
    );
    assert!(matches!(res.status.code(), Some(0 | 5)), "{}", text(&res.stderr));
    assert_eq!(report(&out)["input"]["up"], json!([0.0, 0.0, -1.0]));
    let out = dir.path().join("t");
    let res = run("spin", &model, &["--contact", "-0.5,0,-10", "--void-vertices", "800", "--quiet", "--out"], &out);
    assert!(matches!(res.status.code(), Some(0 | 5)), "{}", text(&res.stderr));
    assert_eq!(report(&out)["input"]["contact_mm"], json!([-0.5, 0.0, -10.0]));
}

/// `inspect --com` outside the model (a wrong unit, a typo) is bad input that names the box
/// the centre of mass must lie in; on the box's face it is accepted, and outside it with
/// `--mass` (a loading) it is warned about.
#[test]
fn inspect_com_outside_the_model_is_refused() {
    let dir = tempfile::tempdir().unwrap();
    let model = write(dir.path(), "box.obj", &shapes::cuboid(DVec3::splat(-10.0), DVec3::splat(10.0)));
    let res = keel().arg("inspect").arg(&model).args(["--com", "500,0,0"]).output().unwrap();
    assert_eq!(res.status.code(), Some(2), "{}", text(&res.stdout));
    let err = text(&res.stderr);
    assert!(
        err.contains("--com (500.000, 0.000, 0.000) mm is outside the model's bounding box (-10.000 to 10.000"),
        "{err}"
    );
    assert!(res.stdout.is_empty());
    let res = keel().arg("inspect").arg(&model).args(["--com", "10,0,-10", "--json"]).output().unwrap();
    assert!(res.status.success(), "{}", text(&res.stderr));
    // A loading (--mass) may put it outside: a mast, a rider.
    let res = keel().arg("inspect").arg(&model).args(["--mass", "0.01", "--com", "0,0,30", "--json"]).output().unwrap();
    assert!(res.status.success(), "{}", text(&res.stderr));
    assert!(
        text(&res.stderr).contains("taken as the centre of mass of the body with its load"),
        "{}",
        text(&res.stderr)
    );
}

/// A model of more shells than keel checks the nesting of is inspected with a note saying so;
/// its volume is that of all of them.
#[test]
fn inspect_notes_shells_whose_nesting_is_not_checked() {
    let dir = tempfile::tempdir().unwrap();
    let mut many = TriMesh::default();
    for k in 0..1001 {
        let o = DVec3::new(3.0 * (k % 40) as f64, 3.0 * (k / 40) as f64, 0.0);
        many.append(&shapes::cuboid(o, o + DVec3::ONE));
    }
    let model = write(dir.path(), "beads.obj", &many);
    let res = keel().arg("inspect").arg(&model).arg("--json").output().unwrap();
    assert!(res.status.success(), "{}", text(&res.stderr));
    assert!(
        text(&res.stderr).contains("1001 shells, more than the 1000 whose nesting is checked"),
        "{}",
        text(&res.stderr)
    );
    let v: Value = serde_json::from_slice(&res.stdout).unwrap();
    assert!((v["volume_mm3"].as_f64().unwrap() - 1001.0).abs() < 1e-9, "{}", v["volume_mm3"]);
}

/// `inspect --draft` gives the hydrostatics at that waterline for a body heavier than its
/// displacement (exit 0, "floats": false), and the GZ curve of that displacement.
#[test]
fn inspect_draft_works_for_a_heavy_body() {
    let dir = tempfile::tempdir().unwrap();
    let model = write(dir.path(), "cyl.obj", &shapes::cylinder(10.0, 40.0, 32));
    let res = keel().arg("inspect").arg(&model).args(["--draft", "30", "--json"]).output().unwrap();
    assert_eq!(res.status.code(), Some(0), "{}", text(&res.stderr));
    let v: Value = serde_json::from_slice(&res.stdout).unwrap();
    let h = &v["hydrostatics"];
    assert_eq!(h["floats"], json!(false));
    assert!((h["draft_mm"].as_f64().unwrap() - 30.0).abs() < 1e-12);
    assert!((h["gz_displacement_kg"].as_f64().unwrap() - h["displaced_mass_kg"].as_f64().unwrap()).abs() < 1e-15);
    assert!(h["gz_curve"].as_array().unwrap().len() > 10);
    assert_eq!(h["equilibrium"], Value::Null);
    // Upright cylinder: BM = R²/(4T).
    let bm = h["bm_mm"]["about_x"].as_f64().unwrap();
    assert!((bm - 100.0 / 120.0).abs() < 0.02, "{bm}");
}

/// `--material` sets the density from the table; the summary states the printing assumption;
/// resin warns about trapped liquid resin, in the summary and in report.json.
#[test]
fn materials_set_the_density_and_resin_warns() {
    let dir = tempfile::tempdir().unwrap();
    let model = stand_box(dir.path());
    let res = keel().arg("inspect").arg(&model).args(["--material", "petg", "--json"]).output().unwrap();
    let v: Value = serde_json::from_slice(&res.stdout).unwrap();
    let volume = v["volume_mm3"].as_f64().unwrap();
    assert!((v["mass_kg"].as_f64().unwrap() - 1270.0 * volume * 1e-9).abs() < 1e-12);
    let out = dir.path().join("out");
    let res = run("stand", &model, &["--material", "resin", "--void-vertices", "800", "--quiet", "--out"], &out);
    assert_eq!(res.status.code(), Some(0), "{}", text(&res.stderr));
    assert!(text(&res.stdout).contains("printing assumption: the solid region cured solid in resin (1150 kg/m³)"));
    let err = text(&res.stderr);
    assert!(err.contains("sealed void traps uncured liquid resin") && err.contains("drain holes"), "{err}");
    let r = report(&out);
    assert_eq!(r["input"]["material"], json!("resin"));
    assert_eq!(r["input"]["density_kg_m3"], json!(1150.0));
    assert!(r["printing"]["warning"].as_str().unwrap().contains("carving's effect is lost"));
    let res = keel().arg("inspect").arg(&model).args(["--material", "wood"]).output().unwrap();
    assert_eq!(res.status.code(), Some(2));
    assert!(text(&res.stderr).contains("pla, petg, abs, asa, nylon, resin"), "{}", text(&res.stderr));
}

/// A model in metres is flagged, naming the unit and the flag; `--units m` reads it as the
/// same model in millimetres (volume × 10⁹), and then no warning is given.
#[test]
fn units_warning_and_units_flag() {
    let dir = tempfile::tempdir().unwrap();
    let model = write(dir.path(), "m.stl", &shapes::cuboid(DVec3::ZERO, DVec3::new(0.05, 0.03, 0.02)));
    let res = keel().arg("inspect").arg(&model).arg("--json").output().unwrap();
    assert!(res.status.success());
    let err = text(&res.stderr);
    assert!(err.contains("probably in metres") && err.contains("--units m"), "{err}");
    let res = keel().arg("inspect").arg(&model).args(["--units", "m", "--json"]).output().unwrap();
    assert!(res.status.success() && text(&res.stderr).is_empty(), "{}", text(&res.stderr));
    let v: Value = serde_json::from_slice(&res.stdout).unwrap();
    assert!((v["volume_mm3"].as_f64().unwrap() - 30000.0).abs() < 1e-2, "{}", v["volume_mm3"]);
    let res = keel().arg("inspect").arg(&model).args(["--scale", "1000", "--json"]).output().unwrap();
    let w: Value = serde_json::from_slice(&res.stdout).unwrap();
    assert_eq!(v["volume_mm3"], w["volume_mm3"]);
}

/// hollow.3mf holds the printable mesh in millimetres with keel's metadata, and reads back
/// with hollow.stl's volume and report.json's carved volume.
#[test]
fn hollow_3mf_reads_back_with_the_carved_volume() {
    let dir = tempfile::tempdir().unwrap();
    let model = stand_box(dir.path());
    let out = dir.path().join("out");
    let res = run("stand", &model, &["--void-vertices", "800", "--quiet", "--out"], &out);
    assert_eq!(res.status.code(), Some(0), "{}", text(&res.stderr));
    let (mesh, meta) = keel::mesh::threemf::read_3mf(&out.join("hollow.3mf")).unwrap();
    let r = report(&out);
    let carved = r["after"]["volume_mm3"].as_f64().unwrap();
    let v = mesh.signed_volume();
    assert!(((v - carved) / carved).abs() < 1e-12, "3MF volume {v} against {carved}");
    let stl = io::read_mesh(&out.join("hollow.stl")).unwrap();
    assert_eq!(stl.triangle_count(), mesh.triangle_count());
    assert!(((stl.signed_volume() - v) / v).abs() < 1e-5);
    let get = |k: &str| meta.iter().find(|(n, _)| n == k).map(|(_, v)| v.clone()).unwrap_or_default();
    assert_eq!(get("Application"), format!("keel {}", env!("CARGO_PKG_VERSION")));
    assert!(get("Description").contains("wall thickness asked 1.5 mm"), "{meta:?}");
    let s = keel::mesh::shells::shells(&mesh);
    assert_eq!((s.parts(), s.cavities()), (1, 1));
}

/// trimesh, an independent 3MF reader, sees hollow.3mf with report.json's carved volume
/// (validate/threemf_check.py). Needs a Python with trimesh, lxml and networkx
/// (validate/requirements.txt): set KEEL_PYTHON to it and run with `--ignored`.
#[test]
#[ignore]
fn trimesh_reads_hollow_3mf_with_the_carved_volume() {
    let python = std::env::var("KEEL_PYTHON").expect("set KEEL_PYTHON to a python with trimesh");
    let dir = tempfile::tempdir().unwrap();
    let model = write(dir.path(), "egg.obj", &shapes::ellipsoid(DVec3::new(15.0, 20.0, 30.0), 3));
    let out = dir.path().join("out");
    let res =
        keel().arg("spin").arg(&model).args(["--void-vertices", "800", "--quiet", "--out"]).arg(&out).output().unwrap();
    assert!(matches!(res.status.code(), Some(0 | 5)), "{}", text(&res.stderr));
    let script = Path::new(env!("CARGO_MANIFEST_DIR")).join("validate/threemf_check.py");
    let res = std::process::Command::new(python).arg(script).arg(&out).output().unwrap();
    eprintln!("{}", text(&res.stdout));
    assert!(res.status.success(), "{}{}", text(&res.stdout), text(&res.stderr));
    assert!(text(&res.stdout).contains("agrees"));
}

/// Exit 2 before any work, with nothing written, for options out of their range: the
/// smoothness weight, the void's resolution, the bound's contact tolerance and resolution,
/// the simulated duration, and `--out`s that `shapes` and `demo` cannot write to.
#[test]
fn exit_2_for_options_out_of_range_and_nothing_written() {
    let dir = tempfile::tempdir().unwrap();
    let model = stand_box(dir.path());
    let out = dir.path().join("out");
    let cases: [(&[&str], &str); 5] = [
        (&["--smooth", "NaN"], "--smooth must be a finite weight ≥ 0, got NaN"),
        (&["--smooth=-5"], "--smooth must be a finite weight ≥ 0, got -5"),
        (&["--void-vertices", "1"], "--void-vertices 1 is out of range"),
        (&["--coarse-vertices", "10000000"], "--coarse-vertices 10000000 is out of range"),
        (&["--thickness", "1e-9"], "thinner than any printer makes a wall: give at least 0.1 mm"),
    ];
    for (args, says) in cases {
        let res = keel().arg("stand").arg(&model).args(args).args(["--quiet", "--out"]).arg(&out).output().unwrap();
        assert_eq!(res.status.code(), Some(2), "{args:?}: {}", text(&res.stderr));
        assert!(text(&res.stderr).contains(says), "{args:?}: {}", text(&res.stderr));
        assert!(!out.exists(), "{args:?} wrote {}", out.display());
    }
    // A bad option is bad input even where the request is also infeasible (the box on its
    // corner has no base): the options are checked first.
    let res = run("stand", &model, &["--up", "1,1,1", "--thickness", "0", "--quiet", "--out"], &out);
    assert_eq!(res.status.code(), Some(2), "{}", text(&res.stderr));
    assert!(text(&res.stderr).contains("the wall thickness must be positive, got 0 mm"), "{}", text(&res.stderr));
    let res = run("carve", &model, &["--target-com", "1e4,0,0", "--void-vertices", "1", "--out"], &out);
    assert_eq!(res.status.code(), Some(2), "{}", text(&res.stderr));
    let res = keel().args(["shapes", "box", "--out"]).arg(dir.path().join("box.ply")).output().unwrap();
    assert_eq!(res.status.code(), Some(2));
    assert!(text(&res.stderr).contains("box.ply: unsupported format") && !text(&res.stderr).contains(".box"));
    let bound = |args: &[&str]| keel().arg("bound").arg(&model).args(args).output().unwrap();
    let res = bound(&["--app", "stand", "--contact-tolerance=-1"]);
    assert_eq!(res.status.code(), Some(2), "{}", text(&res.stderr));
    assert!(text(&res.stderr).contains("--contact-tolerance must be ≥ 0, got -1"));
    let res = bound(&["--app", "float", "--draft", "6", "--resolution", "1e6"]);
    assert_eq!(res.status.code(), Some(2), "{}", text(&res.stderr));
    assert!(text(&res.stderr).contains("too coarse for a model 30.0 mm across"), "{}", text(&res.stderr));
    // A flat plate, whose default cells are more than a quarter of its thickness, gets its bound.
    let plate =
        write(dir.path(), "plate.obj", &shapes::subdivided_cuboid(DVec3::ZERO, DVec3::new(200.0, 200.0, 3.5), 8));
    let res = keel()
        .arg("bound")
        .arg(&plate)
        .args(["--app", "float", "--draft", "1.5", "--thickness", "0.5"])
        .output()
        .unwrap();
    assert_eq!(res.status.code(), Some(0), "{}", text(&res.stderr));
    let res = keel().arg("validate").arg(&out).args(["--seconds", "1e9"]).output().unwrap();
    assert_eq!(res.status.code(), Some(2));
    assert!(text(&res.stderr).contains("--seconds 1000000000 is out of range"), "{}", text(&res.stderr));
    let shape =
        |args: &[&str], to: &Path| keel().args(["shapes", "box"]).args(args).arg("--out").arg(to).output().unwrap();
    let res = shape(&[], &dir.path().join("missing").join("x.obj"));
    assert_eq!(res.status.code(), Some(2));
    assert!(text(&res.stderr).contains("is not an existing directory"), "{}", text(&res.stderr));
    let big = dir.path().join("big.obj");
    let res = shape(&["--size", "2e6"], &big);
    assert_eq!(res.status.code(), Some(2));
    assert!(text(&res.stderr).contains("absurd coordinates") && !big.exists(), "{}", text(&res.stderr));
    let res = keel().arg("demo").arg("--out").arg(&model).output().unwrap();
    assert_eq!(res.status.code(), Some(2), "{}", text(&res.stderr));
    assert!(text(&res.stderr).contains("is an existing file, not a directory"));
}

/// A direction given with huge components is the same direction: the box on its corner
/// (`--up 1,1,1`) has no base to stand on (exit 3), at any scale of the vector.
#[test]
fn up_of_any_finite_size_is_a_direction() {
    let dir = tempfile::tempdir().unwrap();
    let model = stand_box(dir.path());
    for up in ["1,1,1", "1e308,1e308,1e308"] {
        let out = dir.path().join("out");
        let res = run("stand", &model, &["--up", up, "--quiet", "--out"], &out);
        assert_eq!(res.status.code(), Some(3), "--up {up}: {}", text(&res.stderr));
        assert!(text(&res.stderr).contains("no support polygon"), "--up {up}: {}", text(&res.stderr));
    }
}

/// A model that writing the result would replace (`--out d` for `d/hollow.stl`) is refused
/// before carving, and left as it was.
#[test]
fn a_model_among_the_result_files_is_refused() {
    let dir = tempfile::tempdir().unwrap();
    let out = dir.path().join("same");
    std::fs::create_dir(&out).unwrap();
    let model = write(&out, "hollow.stl", &shapes::subdivided_cuboid(DVec3::ZERO, DVec3::new(60.0, 40.0, 30.0), 8));
    let before = std::fs::read(&model).unwrap();
    let res = run("stand", &model, &["--quiet", "--out"], &out);
    assert_eq!(res.status.code(), Some(2), "{}", text(&res.stderr));
    assert!(text(&res.stderr).contains("writing the result would replace it"), "{}", text(&res.stderr));
    assert_eq!(std::fs::read(&model).unwrap(), before);
    assert_eq!(std::fs::read_dir(&out).unwrap().count(), 1);
}

/// A model large against its wall (a box of 1000×500×400 mm, walls of 1.5 mm), whose bound's
/// cells, split twice at the wall, would hold more than the model, is carved with its optimality
/// bound all the same (the cells split further): below the closed-form optimum of the
/// relaxation, the top slab of the inner box, c_z = 46.587 mm.
#[test]
fn a_large_model_stands_with_its_bound() {
    let dir = tempfile::tempdir().unwrap();
    let model =
        write(dir.path(), "big.obj", &shapes::subdivided_cuboid(DVec3::ZERO, DVec3::new(1000.0, 500.0, 400.0), 8));
    let out = dir.path().join("out");
    let res = run("stand", &model, &["--max-iterations", "2", "--void-vertices", "800", "--quiet", "--out"], &out);
    assert!(matches!(res.status.code(), Some(0 | 5)), "{}", text(&res.stderr));
    assert!(!text(&res.stderr).contains("no optimality bound"), "{}", text(&res.stderr));
    let bound = &report(&out)["bound"];
    assert!(bound["note"].is_null(), "{bound}");
    // The slab [t, H − m] of the inner box at the fixed point t = c_z(t).
    let (l, b, hgt, m) = (1000.0f64, 500.0f64, 400.0f64, 1.5f64);
    let a = (l - 2.0 * m) * (b - 2.0 * m);
    let v = l * b * hgt;
    let mut t = hgt / 2.0;
    for _ in 0..500 {
        t = (v * hgt / 2.0 - a * (hgt - m - t) * (hgt - m + t) / 2.0) / (v - a * (hgt - m - t));
    }
    assert!((t - 46.587).abs() < 1e-3, "{t}");
    let c_z_min = bound["c_z_min_mm"].as_f64().unwrap();
    assert!(c_z_min <= t && c_z_min > 0.0, "bound {c_z_min} against the optimum {t}");
}

/// validate checks hollow.stl, what will be printed, against the body it simulates (outer.obj
/// less interior.obj): a hollow.stl from elsewhere is bad input (exit 2), not a pass. And plot
/// on a copy of the result with a corrupt validation.json exits 2 without drawing anything.
#[test]
fn validate_refuses_a_hollow_stl_that_is_not_the_result() {
    let dir = tempfile::tempdir().unwrap();
    let model = stand_box(dir.path());
    let out = dir.path().join("out");
    let res = run("stand", &model, &["--void-vertices", "800", "--quiet", "--out"], &out);
    assert!(matches!(res.status.code(), Some(0 | 5)), "{}", text(&res.stderr));
    let res = keel().arg("validate").arg(&out).args(["--scenario", "stand", "--seconds", "1"]).output().unwrap();
    assert!(matches!(res.status.code(), Some(0 | 4)), "{}", text(&res.stderr));
    // plot reads every input before it draws: a corrupt validation.json leaves no figure.
    let figures = |d: &Path| {
        std::fs::read_dir(d).unwrap().flatten().filter(|e| e.path().extension().is_some_and(|x| x == "png")).count()
    };
    let broken = dir.path().join("broken");
    std::fs::create_dir(&broken).unwrap();
    for e in std::fs::read_dir(&out).unwrap().flatten() {
        if e.path().extension().is_none_or(|x| x != "png" && x != "svg") {
            std::fs::copy(e.path(), broken.join(e.file_name())).unwrap();
        }
    }
    std::fs::write(broken.join("validation.json"), "garbage").unwrap();
    let res = keel().arg("plot").arg(&broken).output().unwrap();
    assert_eq!(res.status.code(), Some(2), "{}", text(&res.stderr));
    assert_eq!(figures(&broken), 0);
    io::write_mesh(&out.join("hollow.stl"), &shapes::subdivided_cuboid(DVec3::ZERO, DVec3::new(60.0, 40.0, 30.0), 8))
        .unwrap();
    let res = keel().arg("validate").arg(&out).args(["--scenario", "stand", "--seconds", "1"]).output().unwrap();
    assert_eq!(res.status.code(), Some(2), "{}", text(&res.stderr));
    assert!(text(&res.stderr).contains("hollow.stl (what will be printed) is not the body"), "{}", text(&res.stderr));
}

/// A top rests on its contact: a `--contact` off the surface (the ball's centre, a point far
/// away) or above the bottom (on the ball's equator) is refused with exit 2 and the lowest
/// point named; the lowest point itself is taken.
#[test]
fn spin_contact_must_be_at_the_bottom_of_the_surface() {
    let dir = tempfile::tempdir().unwrap();
    let ball = shapes::icosphere(10.0, 3);
    let model = write(dir.path(), "ball.obj", &ball);
    let low = ball.bbox().min.z;
    let out = dir.path().join("out");
    for (c, says) in [
        ("0,0,0", "from the model's surface"),
        ("0,0,1e9", "from the model's surface"),
        ("10,0,0", "above the model's lowest point"),
    ] {
        let res = run("spin", &model, &["--contact", c, "--quiet", "--out"], &out);
        assert_eq!(res.status.code(), Some(2), "--contact {c}: {}", text(&res.stderr));
        let err = text(&res.stderr);
        assert!(err.contains(says) && err.contains(&format!("(0.00, 0.00, {low:.2}) mm")), "--contact {c}: {err}");
        assert!(!out.exists());
    }
    let res =
        run("spin", &model, &["--contact", &format!("0,0,{low}"), "--max-iterations", "1", "--quiet", "--out"], &out);
    assert!(matches!(res.status.code(), Some(0 | 5)), "{}", text(&res.stderr));
}

/// A box inside a box, both facing out, is two overlapping solids, not two separate parts:
/// refused (exit 2) as shells out of place by inspect and by the carving commands alike.
#[test]
fn nested_solids_are_refused_as_shells_out_of_place() {
    let dir = tempfile::tempdir().unwrap();
    let mut nested = shapes::subdivided_cuboid(DVec3::ZERO, DVec3::new(60.0, 40.0, 30.0), 4);
    nested.append(&shapes::subdivided_cuboid(DVec3::splat(10.0), DVec3::new(50.0, 30.0, 20.0), 4));
    let model = write(dir.path(), "nested.obj", &nested);
    let res = keel().arg("inspect").arg(&model).output().unwrap();
    assert_eq!(res.status.code(), Some(2), "{}", text(&res.stdout));
    assert!(text(&res.stderr).contains("1 shell(s) out of place"), "{}", text(&res.stderr));
    let out = dir.path().join("out");
    let res = run("stand", &model, &["--quiet", "--out"], &out);
    assert_eq!(res.status.code(), Some(2));
    assert!(text(&res.stderr).contains("out of place") && !out.exists(), "{}", text(&res.stderr));
}

/// `keel bench` checks its options before any row runs: a void vertex target out of range,
/// or a mesh directory that is missing or holds none of the bench's models, is exit 2 with
/// nothing written (not a table of failed rows, nor a silent switch to built-in shapes).
#[test]
fn bench_refuses_bad_options_before_running() {
    let dir = tempfile::tempdir().unwrap();
    let out = dir.path().join("bench");
    let empty = dir.path().join("empty");
    std::fs::create_dir(&empty).unwrap();
    let cases: [(&[&str], &str); 3] = [
        (&["--void-vertices", "10"], "--void-vertices 10 is out of range"),
        (&["--meshes", "no-such-dir"], "no such directory"),
        (&["--meshes", empty.to_str().unwrap()], "none of blub.obj"),
    ];
    for (args, said) in cases {
        let res = keel().arg("bench").args(args).arg("--quick").arg("--out").arg(&out).output().unwrap();
        assert_eq!(res.status.code(), Some(2), "{args:?}: {}", text(&res.stderr));
        assert!(text(&res.stderr).contains(said), "{args:?}: {}", text(&res.stderr));
        assert!(!out.exists(), "{args:?} wrote {}", out.display());
    }
}

/// Mistakes named for what they are: a directory given as the model, a negative wall given
/// to `keel inspect` without a void, and an option of the other application given to `keel
/// bound`, are exit 2 with the reason, not "unsupported format" or an option silently ignored.
#[test]
fn mistakes_are_named_for_what_they_are() {
    let dir = tempfile::tempdir().unwrap();
    let res = keel().arg("inspect").arg(dir.path()).output().unwrap();
    assert_eq!(res.status.code(), Some(2));
    assert!(text(&res.stderr).contains("is a directory, not a mesh file"), "{}", text(&res.stderr));
    let model = stand_box(dir.path());
    // A bad value is bad input even where nothing reads it (no --void: no wall to measure).
    let res = keel().arg("inspect").arg(&model).args(["--thickness", "-5"]).output().unwrap();
    assert_eq!(res.status.code(), Some(2), "{}", text(&res.stderr));
    assert!(text(&res.stderr).contains("--thickness must be positive"), "{}", text(&res.stderr));
    for (args, said) in [
        (["--app", "stand", "--draft", "6"], "--draft is for --app float"),
        (["--app", "float", "--target", "1,1"], "--target is for --app stand"),
    ] {
        let res = keel().arg("bound").arg(&model).args(args).output().unwrap();
        assert_eq!(res.status.code(), Some(2), "{args:?}");
        assert!(text(&res.stderr).contains(said), "{args:?}: {}", text(&res.stderr));
    }
}

/// A box 100×50×40 mm carved to float at 39.99 mm (10 µm of freeboard) goes fully under at its
/// 10° release and rises again slowly: at the default 8 s it is still moving. `validate` runs
/// both bodies again until the carved one rests (10 s here), says so, passes, and scene.json
/// carries the duration for MuJoCo; with `--seconds` a little past the time it came up again
/// (the report says when), it runs that long, and the rest rows disagree (it has just come up).
#[test]
fn validate_runs_a_slow_float_until_it_rests() {
    let dir = tempfile::tempdir().unwrap();
    let model = write(dir.path(), "box.obj", &shapes::cuboid(DVec3::ZERO, DVec3::new(100.0, 50.0, 40.0)));
    let out = dir.path().join("out");
    let res = run("float", &model, &["--draft", "39.99", "--void-vertices", "400", "--quiet", "--out"], &out);
    assert_eq!(res.status.code(), Some(0), "{}", text(&res.stderr));
    let scene = |out: &Path| -> Value {
        serde_json::from_str(&std::fs::read_to_string(out.join("scene.json")).unwrap()).unwrap()
    };
    let res = keel().arg("validate").arg(&out).output().unwrap();
    let said = text(&res.stdout);
    assert_eq!(res.status.code(), Some(0), "{said}{}", text(&res.stderr));
    assert!(said.contains("until at rest (still moving at 8 s)"), "{said}");
    let seconds = scene(&out)["scenarios"][0]["duration_s"].as_f64().unwrap();
    assert!(seconds > 8.0 && seconds < 64.0, "{seconds}");
    assert!(said.contains(&format!("run for {seconds:.0} s")), "{said}");
    let up: f64 = said
        .split("and was up again from ")
        .nth(1)
        .and_then(|rest| rest.split(' ').next())
        .and_then(|t| t.parse().ok())
        .unwrap_or_else(|| panic!("no time it came up in {said}"));
    // Cut short just after it has come up: afloat, but not yet at rest.
    let short = format!("{:.1}", up + 0.2);
    let res = keel().arg("validate").arg(&out).args(["--seconds", &short]).output().unwrap();
    let said = text(&res.stdout);
    assert_eq!(res.status.code(), Some(4), "{said}");
    let row = said.lines().find(|l| l.contains("rest_after_x_release_draft_mm")).unwrap_or_default();
    assert!(!said.contains("until at rest") && row.ends_with("DISAGREES"), "{said}");
    assert_eq!(scene(&out)["scenarios"][0]["duration_s"].as_f64().unwrap(), short.parse::<f64>().unwrap());
}
