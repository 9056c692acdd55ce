//! `keel::sim::validate_dir` end to end on procedural result directories: the files it
//! writes, their schema, the verdicts, and what happens on bad input.

mod sim_support;

use keel::sim::scene::{Scene, SceneParameters};
use keel::sim::validate::Outcome;
use keel::sim::*;
use serde_json::Value;
use std::path::Path;

fn read_json(path: &Path) -> Value {
    serde_json::from_slice(&std::fs::read(path).unwrap()).unwrap()
}

/// Runs one directory and checks the files and the shared schema; returns the report.
fn run(dir: &Path, opts: &ValidateOptions) -> ValidationReport {
    let r = validate_dir(dir, opts).unwrap();
    let v = read_json(&dir.join("validation.json"));
    let scenarios = v["scenarios"].as_array().unwrap();
    assert_eq!(scenarios.len(), r.scenarios.len());
    for s in scenarios {
        for body in ["solid", "carved"] {
            assert!(s[body]["passed"].is_boolean(), "{body}.passed");
            assert!(!s[body]["verdict"].as_str().unwrap().is_empty(), "{body}.verdict");
            let t = &s["traces"][body];
            let n = t["t_s"].as_array().unwrap().len();
            assert!(n >= 2, "traces sampled");
            for (k, col) in t.as_object().unwrap() {
                assert_eq!(col.as_array().unwrap().len(), n, "column {k}");
            }
        }
    }
    let back: ValidationReport = serde_json::from_value(v.clone()).unwrap();
    assert_eq!(back.carved_passed(), r.carved_passed());
    assert_eq!(serde_json::to_value(&back).unwrap(), v, "validation.json reads back as written");
    // A NaN is written as null, in the metrics, the theory rows and the traces alike, and
    // reads back as NaN.
    let mut nulls = v.clone();
    for s in nulls["scenarios"].as_array_mut().unwrap() {
        s["carved"]["wall_time_s"] = Value::Null;
        if let Some(row) = s["carved"]["theory"].get_mut(0) {
            row["measured"] = Value::Null;
        }
        s["traces"]["carved"]["t_s"][0] = Value::Null;
    }
    let back: ValidationReport = serde_json::from_value(nulls.clone()).unwrap();
    assert_eq!(serde_json::to_value(&back).unwrap(), nulls);
    let scene: Scene = serde_json::from_value(read_json(&dir.join("scene.json"))).unwrap();
    assert_eq!(scene.format, "keel-scene");
    assert_eq!(scene.mesh.path, "outer.obj");
    assert!(dir.join(&scene.mesh.path).exists());
    assert_eq!(scene.units.length, "m");
    assert_eq!(scene.scenarios.len(), r.scenarios.len());
    for s in &scene.scenarios {
        assert_eq!(
            s.rapier.carved.passed(),
            r.scenarios.iter().find(|x| x.name.name() == s.name).unwrap().carved.passed()
        );
        let q = s.initial.carved.quaternion_wxyz;
        assert!(((q[0] * q[0] + q[1] * q[1] + q[2] * q[2] + q[3] * q[3]).sqrt() - 1.0).abs() < 1e-12);
    }
    for s in &r.scenarios {
        eprintln!("{}: {:.2} s wall\n{}", s.name.name(), s.wall_time_s, r.summary());
        assert!(s.wall_time_s < 5.0, "{} took {:.2} s", s.name.name(), s.wall_time_s);
    }
    assert!(!dir.join(".validation.json.tmp").exists() && !dir.join(".scene.json.tmp").exists());
    r
}

/// Stand: the solid L falls (its centre of mass is beyond its base), the carved one stands;
/// its recoverable tilt matches the report-free static angle, and the scene records the
/// weakest tip axis.
#[test]
fn stand_directory_solid_falls_carved_stands() {
    let tmp = tempfile::tempdir().unwrap();
    sim_support::write_stand_dir(tmp.path());
    let r = run(tmp.path(), &ValidateOptions::default());
    let s = &r.scenarios[0];
    assert_eq!(s.name, Scenario::Stand);
    assert!(!s.solid.passed() && s.carved.passed(), "{}", r.summary());
    assert!(r.carved_passed());
    let (Outcome::Stand(a), Outcome::Stand(m)) = (&s.solid, &s.carved) else { panic!("stand metrics") };
    assert!((m.recoverable_tilt_deg - m.static_tip_angle_deg).abs() < 0.1);
    // Every edge of the carved L's square base is searched and agrees with its static angle;
    // the solid L is checked only over the edge its centre of mass is beyond.
    assert_eq!((m.search.len(), m.theory.len(), m.edges_not_searched), (4, 4, 0));
    assert!(m.theory.iter().all(|c| c.agrees && c.tolerance == 0.5), "{:?}", m.theory);
    assert_eq!(a.theory.len(), 1);
    assert!(a.theory[0].agrees && a.theory[0].predicted == 0.0 && a.theory[0].measured == 0.0);
    assert!(m.margin.as_ref().unwrap().passed && !a.margin.as_ref().unwrap().passed);
    let scene: Scene = serde_json::from_value(read_json(&tmp.path().join("scene.json"))).unwrap();
    let SceneParameters::Stand(p) = &scene.scenarios[0].parameters else { panic!("stand parameters") };
    assert!((p.tip_axis.carved.static_tip_angle_deg - m.static_tip_angle_deg).abs() < 1e-12);
}

/// Spin: at the default rate, between the carved and the solid top's minimal rates, the
/// solid (top-heavy) top falls and the carved one spins; each top's threshold rate found by
/// bisection agrees with the Lagrange top's, and the carved top's precession with the slow
/// precession; the default rate is recorded in the scene.
#[test]
fn spin_directory_solid_falls_carved_spins() {
    let tmp = tempfile::tempdir().unwrap();
    sim_support::write_spin_dir(tmp.path());
    let r = run(tmp.path(), &ValidateOptions::default());
    let s = &r.scenarios[0];
    assert!(!s.solid.passed() && s.carved.passed(), "{}", r.summary());
    let (Outcome::Spin(a), Outcome::Spin(m)) = (&s.solid, &s.carved) else { panic!("spin metrics") };
    let between = (m.min_spin_rate_rad_s * a.min_spin_rate_rad_s).sqrt();
    assert!((m.rate_rad_s - between).abs() < 1e-9 * m.rate_rad_s, "{} vs {between}", m.rate_rad_s);
    assert!(m.margin.as_ref().unwrap().passed && !a.margin.as_ref().unwrap().passed);
    assert_eq!(a.theory.len(), 1, "a fallen top has no precession to compare: {:?}", a.theory);
    assert_eq!(m.theory.len(), 2);
    for c in a.theory.iter().chain(&m.theory) {
        assert!(c.agrees, "{c:?}");
    }
    let scene: Scene = serde_json::from_value(read_json(&tmp.path().join("scene.json"))).unwrap();
    let SceneParameters::Spin(p) = &scene.scenarios[0].parameters else { panic!("spin parameters") };
    assert!((p.rate_rad_s - m.rate_rad_s).abs() < 1e-12);
    // A duration override reaches the run; a rate override too: at half its minimal rate the
    // carved top falls, and the run stops half a second after the tilt passes the limit.
    let short = ValidateOptions { seconds: Some(1.0), ..Default::default() };
    let r = run(tmp.path(), &short);
    assert!((r.scenarios[0].traces.carved.t_s.last().unwrap() - 1.0).abs() < 1e-9);
    let slow = ValidateOptions { spin_rate_rad_s: Some(0.5 * m.min_spin_rate_rad_s), ..Default::default() };
    let r = run(tmp.path(), &slow);
    assert!(!r.scenarios[0].carved.passed() && !r.carved_passed(), "{}", r.summary());
    let Outcome::Spin(m) = &r.scenarios[0].carved else { panic!() };
    let end = m.time_over_limit_s.unwrap() + keel::sim::spin::FALLEN_RUN_S;
    assert!((r.scenarios[0].traces.carved.t_s.last().unwrap() - end).abs() < 2e-3);
}

/// Float: the solid cabin boat floats trimmed by the stern, at the pose the hydrostatic
/// free equilibrium predicts; the carved one settles in the design pose (level, design
/// draft); the quasi-static GZ points (clipped tetrahedra) match the hydrostatic curve
/// (clipped triangles) within 1e-6 of its maximum.
#[test]
fn float_directory_rest_pose_is_the_design_pose() {
    let tmp = tempfile::tempdir().unwrap();
    sim_support::write_float_dir(tmp.path());
    let r = run(tmp.path(), &ValidateOptions::default());
    let s = &r.scenarios[0];
    let (Outcome::Float(a), Outcome::Float(b)) = (&s.solid, &s.carved) else { panic!("float metrics") };
    assert!(!a.passed && b.passed, "{}", r.summary());
    assert!(a.final_trim_deg < -5.0, "the stern goes down: {}", a.final_trim_deg);
    assert!((a.final_trim_deg - a.hydrostatic_trim_deg.unwrap()).abs() < 0.05);
    assert!((a.final_draft_mm.unwrap() - a.hydrostatic_draft_mm.unwrap()).abs() < 0.01);
    assert!(b.final_tilt_deg < 0.05 && b.draft_error.unwrap().abs() < 1e-3, "{b:?}");
    for m in [a, b] {
        let g = m.gz.as_ref().unwrap();
        assert!(g.passed && g.max_relative_error < 1e-6, "{g:?}");
        // Rest pose after both releases against the free equilibrium (1e-3° and 1e-3 mm), and
        // the natural periods about the weakest-GM axis and across it against 2π sqrt(I/(W GM)).
        // The carved body also against the design pose (level, the design draft).
        let names: Vec<&str> = m.theory.iter().map(|c| c.quantity.as_str()).collect();
        assert_eq!(m.theory.len(), if std::ptr::eq(m, b) { 11 } else { 8 }, "{names:?}");
        assert!(m.theory.iter().all(|c| c.holds()), "{:?}", m.theory);
        assert!(m.weakest_axis_release.is_some());
    }
    // The carved boat's periods are inside the theory and agree; the solid boat, trimmed by the
    // stern, has its centre of flotation off the pitch axis, where heave couples in.
    assert!(b.theory.iter().all(|c| c.agrees && c.not_applicable.is_none()), "{:?}", b.theory);
    let design = b.theory.iter().find(|c| c.quantity == "design_draft_mm").unwrap();
    assert!(design.tolerance < 0.01 && (design.measured - design.predicted).abs() < design.tolerance, "{design:?}");
    assert!(a.theory.iter().any(|c| c.not_applicable.is_some()));
    assert!(b.margin.as_ref().unwrap().passed);
    // The barge: solid PLA sinks.
    let tmp = tempfile::tempdir().unwrap();
    sim_support::write_barge_dir(tmp.path());
    let r = run(tmp.path(), &ValidateOptions::default());
    let Outcome::Float(a) = &r.scenarios[0].solid else { panic!() };
    assert!(a.sank && !a.passed && a.gz.is_none(), "{}", a.verdict);
    assert!(r.carved_passed());
}

/// A float result whose carved body floats 0.3 mm deeper than its design waterline (the
/// report's waterline set 0.3 mm above its equilibrium) fails the design draft row, and so
/// the validation, although it floats level and agrees with its own free equilibrium.
#[test]
fn float_off_its_design_draft_fails_the_design_row() {
    let tmp = tempfile::tempdir().unwrap();
    sim_support::write_float_dir_off(tmp.path(), 0.3);
    let r = run(tmp.path(), &ValidateOptions::default());
    let Outcome::Float(b) = &r.scenarios[0].carved else { panic!("float metrics") };
    let row = |q: &str| b.theory.iter().find(|c| c.quantity == q).unwrap();
    let draft = row("design_draft_mm");
    eprintln!(
        "design draft: predicted {}, measured {}, tolerance {}",
        draft.predicted, draft.measured, draft.tolerance
    );
    assert!(!draft.agrees && (draft.predicted - draft.measured - 0.3).abs() < 0.01, "{draft:?}");
    assert!(row("design_heel_deg").agrees && row("rest_after_x_release_draft_mm").agrees);
    assert!(!r.scenarios[0].carved.consistent());
}

/// Options: an explicit scenario list replaces the default one, `--seconds` sets every
/// duration; a carved body that fails makes `carved_passed` false.
#[test]
fn options_choose_scenarios_and_durations() {
    let tmp = tempfile::tempdir().unwrap();
    sim_support::write_stand_dir(tmp.path());
    let opts =
        ValidateOptions { scenarios: vec![Scenario::Stand, Scenario::Float], seconds: Some(1.5), ..Default::default() };
    let r = run(tmp.path(), &opts);
    assert_eq!(r.scenarios.iter().map(|s| s.name).collect::<Vec<_>>(), vec![Scenario::Stand, Scenario::Float]);
    for s in &r.scenarios {
        // The carved L floats; the solid one (PLA) sinks, and its trace stops there.
        assert!((s.traces.carved.t_s.last().unwrap() - 1.5).abs() < 1e-9);
    }
    let Outcome::Float(f) = &r.scenarios[1].solid else { panic!() };
    assert!(f.sank, "{}", f.verdict);
    // The L floats lying on its side whatever is carved: the float scenario fails it.
    assert!(!r.carved_passed(), "{}", r.summary());
}

/// The float scenario on a result without a design waterline (here a stand result) uses
/// the carved body's own heave equilibrium; a body too heavy to float at all is reported
/// as sinking, not as an error.
#[test]
fn float_scenario_without_a_waterline() {
    let tmp = tempfile::tempdir().unwrap();
    let heavy = 3000.0;
    sim_support::write_result_dir(
        tmp.path(),
        keel::report::App::Stand,
        &sim_support::l_shape(),
        &[&sim_support::l_arm_void()],
        sim_support::input(heavy, 1000.0),
        None,
    );
    let opts = ValidateOptions { scenarios: vec![Scenario::Float], seconds: Some(1.0), ..Default::default() };
    let r = run(tmp.path(), &opts);
    for o in [&r.scenarios[0].solid, &r.scenarios[0].carved] {
        let Outcome::Float(m) = o else { panic!() };
        assert!(m.sank && !m.passed && m.verdict.starts_with("sinks"), "{}", m.verdict);
    }
    assert!(!r.carved_passed());
}

/// Bad input is an error and leaves the directory untouched.
#[test]
fn errors_write_nothing() {
    let tmp = tempfile::tempdir().unwrap();
    let dir = tmp.path();
    assert!(validate_dir(dir, &ValidateOptions::default()).is_err(), "no report.json");
    sim_support::write_stand_dir(dir);
    std::fs::remove_file(dir.join("outer.obj")).unwrap();
    let e = validate_dir(dir, &ValidateOptions::default()).unwrap_err();
    assert!(matches!(e, keel::KeelError::Io { .. }), "{e}");
    sim_support::write_stand_dir(dir);
    let text = std::fs::read_to_string(dir.join("report.json")).unwrap();
    let mut v: Value = serde_json::from_str(&text).unwrap();
    v["after"]["inertia_com_kg_mm2"][2][2] = Value::from(-1.0);
    std::fs::write(dir.join("report.json"), serde_json::to_vec(&v).unwrap()).unwrap();
    let e = validate_dir(dir, &ValidateOptions::default()).unwrap_err();
    assert_eq!(e.exit_code(), 2, "{e}");
    assert!(e.to_string().contains("after"), "{e}");
    let bad_seconds = ValidateOptions { seconds: Some(-1.0), ..Default::default() };
    sim_support::write_stand_dir(dir);
    assert!(validate_dir(dir, &bad_seconds).is_err());
    for f in ["validation.json", "scene.json", ".validation.json.tmp", ".scene.json.tmp"] {
        assert!(!dir.join(f).exists(), "{f} written on error");
    }
}

/// The simulated bodies are the printed meshes: validation.json records that they agree with
/// report.json to 1e-9, and a report whose carved mass was edited by 1e-6 no longer
/// describes them and is refused (exit status 2), naming the quantity; so is a report whose
/// void mesh was swapped for another.
#[test]
fn report_that_is_not_the_print_is_refused() {
    let tmp = tempfile::tempdir().unwrap();
    let dir = tmp.path();
    sim_support::write_stand_dir(dir);
    let opts = ValidateOptions { seconds: Some(0.2), ..Default::default() };
    let r = validate_dir(dir, &opts).unwrap();
    let check = r.mass_check.as_ref().unwrap();
    assert_eq!(check.source, "outer.obj − interior.obj");
    assert_eq!(check.rows.len(), 6);
    assert!(check.rows.iter().all(|row| row.agrees && row.relative_difference <= 1e-9), "{check:?}");
    let v = read_json(&dir.join("validation.json"));
    assert_eq!(v["mass_check"]["rows"].as_array().unwrap().len(), 6);

    let text = std::fs::read_to_string(dir.join("report.json")).unwrap();
    let mut edited: Value = serde_json::from_str(&text).unwrap();
    let m = edited["after"]["mass_kg"].as_f64().unwrap();
    edited["after"]["mass_kg"] = Value::from(m * (1.0 + 1e-6));
    std::fs::write(dir.join("report.json"), serde_json::to_vec(&edited).unwrap()).unwrap();
    let e = validate_dir(dir, &opts).unwrap_err();
    assert_eq!(e.exit_code(), 2, "{e}");
    assert!(e.to_string().contains("after.mass_kg"), "{e}");
    assert!(!e.to_string().contains("before."), "only the edited body is named: {e}");

    std::fs::write(dir.join("report.json"), &text).unwrap();
    let other = keel::mesh::shapes::cuboid(glam::DVec3::new(21.0, 1.0, 41.0), glam::DVec3::new(60.0, 19.0, 59.0));
    keel::mesh::io::write_obj(&dir.join("interior.obj"), &other).unwrap();
    let e = validate_dir(dir, &opts).unwrap_err();
    assert_eq!(e.exit_code(), 2, "{e}");
    assert!(e.to_string().contains("after.com_mm") && e.to_string().contains("after.inertia"), "{e}");
}

/// Without interior.obj the carved body comes from hollow.stl (f32 coordinates): its moments
/// differ from the f64 meshes by about 1e-7, so a report computed from the OBJ meshes is
/// refused, and one computed from hollow.stl as written is accepted.
#[test]
fn hollow_stl_is_the_carved_body_when_there_is_no_void_mesh() {
    let tmp = tempfile::tempdir().unwrap();
    let dir = tmp.path();
    sim_support::write_spin_dir(dir);
    let outer = keel::mesh::io::read_mesh(&dir.join("outer.obj")).unwrap();
    let void = keel::mesh::io::read_mesh(&dir.join("interior.obj")).unwrap();
    let mut hollow = outer.clone();
    hollow.append(&void.reversed());
    keel::mesh::io::write_stl(&dir.join("hollow.stl"), &hollow).unwrap();
    std::fs::remove_file(dir.join("interior.obj")).unwrap();
    let opts = ValidateOptions { seconds: Some(0.2), ..Default::default() };
    let e = validate_dir(dir, &opts).unwrap_err();
    assert_eq!(e.exit_code(), 2, "{e}");
    assert!(e.to_string().contains("hollow.stl") && e.to_string().contains("after."), "{e}");
    let written = keel::mesh::io::read_mesh(&dir.join("hollow.stl")).unwrap();
    let after = sim_support::props(&written, &[], sim_support::PLA);
    let text = std::fs::read_to_string(dir.join("report.json")).unwrap();
    let mut v: Value = serde_json::from_str(&text).unwrap();
    v["after"]["mass_kg"] = Value::from(after.mass);
    v["after"]["com_mm"] = serde_json::json!(after.com.to_array());
    v["after"]["inertia_com_kg_mm2"] = serde_json::json!(after.inertia_com.transpose().to_cols_array_2d());
    std::fs::write(dir.join("report.json"), serde_json::to_vec(&v).unwrap()).unwrap();
    let r = validate_dir(dir, &opts).unwrap();
    assert_eq!(r.mass_check.unwrap().source, "hollow.stl");
    std::fs::remove_file(dir.join("hollow.stl")).unwrap();
    let e = validate_dir(dir, &opts).unwrap_err();
    assert!(e.exit_code() == 2 && e.to_string().contains("no void mesh"), "{e}");
}

/// The MuJoCo cross-check (validate/mujoco_check.py) agrees with rapier on the four
/// directories (the last a float awash, which goes under in both engines and rises again). Needs a Python with mujoco and numpy: set KEEL_PYTHON to it and run with
/// `--ignored`.
#[test]
#[ignore]
fn mujoco_agrees() {
    let python = std::env::var("KEEL_PYTHON").expect("set KEEL_PYTHON to a python with mujoco and numpy");
    let script = Path::new(env!("CARGO_MANIFEST_DIR")).join("validate/mujoco_check.py");
    for (k, write) in [
        sim_support::write_stand_dir as fn(&Path),
        sim_support::write_spin_dir,
        sim_support::write_float_dir,
        sim_support::write_float_awash_dir,
    ]
    .into_iter()
    .enumerate()
    {
        let tmp = tempfile::tempdir().unwrap();
        write(tmp.path());
        validate_dir(tmp.path(), &ValidateOptions::default()).unwrap();
        let out = std::process::Command::new(&python).arg(&script).arg(tmp.path()).output().unwrap();
        eprintln!("{}", String::from_utf8_lossy(&out.stdout));
        assert!(out.status.success(), "{}", String::from_utf8_lossy(&out.stderr));
        let v = read_json(&tmp.path().join("mujoco_check.json"));
        assert_eq!(v["agree"], Value::Bool(true));
        if k == 3 {
            // Both engines took the body under and let it rise again.
            let r = read_json(&tmp.path().join("validation.json"));
            let under = |x: &Value| x.as_f64().unwrap_or(0.0);
            assert!(
                under(&r["scenarios"][0]["carved"]["submerged_s"]) > 0.0,
                "rapier: {}",
                r["scenarios"][0]["carved"]
            );
            assert!(
                under(&v["scenarios"][0]["carved"]["mujoco"]["submerged_s"]) > 0.0,
                "mujoco: {}",
                v["scenarios"][0]
            );
        }
    }
}
