//! `keel demo` end to end without the physics (the cross-check script runs that): each
//! built-in model is one the solid fails and the carved one passes, by the hydrostatics
//! and statics of its report.

use assert_cmd::Command;
use serde_json::Value;

fn f(v: &Value) -> f64 {
    v.as_f64().unwrap_or_else(|| panic!("not a number: {v}"))
}

#[test]
fn demo_models_fail_solid_and_pass_carved() {
    let dir = tempfile::tempdir().unwrap();
    let out =
        Command::cargo_bin("keel").unwrap().args(["demo", "--no-validate", "--out"]).arg(dir.path()).output().unwrap();
    assert!(out.status.success(), "{}", String::from_utf8_lossy(&out.stderr));
    let read = |d: &str| -> Value {
        serde_json::from_str(&std::fs::read_to_string(dir.path().join(d).join("report.json")).unwrap()).unwrap()
    };

    // Float: the solid is heavier than the buoyancy at the design draft; the carved boat
    // floats level there, with positive GM and a GZ curve positive to at least 30°.
    let r = read("float-boat");
    assert!(f(&r["before"]["volume_rel_error"]) > 0.1, "the solid is too heavy for the draft");
    assert!(f(&r["after"]["volume_rel_error"]).abs() < 1e-5);
    assert!(f(&r["after"]["com_cob_offset_mm"]) < 1e-3);
    assert!(f(&r["after"]["gm_mm"]["min"]) > 0.0);
    for p in r["after"]["gz_curve"].as_array().unwrap() {
        if f(&p["heel_deg"]) > 0.0 && f(&p["heel_deg"]) <= 30.0 {
            assert!(f(&p["gz_mm"]) > 0.0, "GZ at {}° is {}", p["heel_deg"], p["gz_mm"]);
        }
    }

    // Spin: the solid's centre of mass is off the axis and its principal axis tilted; the
    // carved top is balanced.
    let r = read("spin-top");
    assert!(f(&r["before"]["com_axis_offset_mm"]) > 0.3 && f(&r["before"]["axis_tilt_deg"]) > 1.0);
    assert!(f(&r["after"]["com_axis_offset_mm"]) < 1e-3 && f(&r["after"]["axis_tilt_deg"]) < 0.01);

    // Stand: the solid's centre of mass is outside its support polygon, the carved one's inside,
    // over its target.
    let r = read("stand-figure");
    assert!(f(&r["before"]["tip_over_angle_deg"]) < 0.0, "the solid falls over");
    assert!(f(&r["after"]["tip_over_angle_deg"]) > 10.0, "the carved figure stands with margin");
    assert!(f(&r["after"]["com_offset_mm"]) < 1e-3, "{}", r["after"]["com_offset_mm"]);
    for d in ["float-boat", "spin-top", "stand-figure"] {
        assert_eq!(read(d)["goal_met"], Value::Bool(true), "{d} meets its carving goal");
        for file in ["interior.obj", "hollow.stl", "trace.json", "convergence.png", "section.png"] {
            assert!(dir.path().join(d).join(file).exists(), "{d}/{file}");
        }
    }
}
