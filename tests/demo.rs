//! `keel demo` end to end without the physics (the cross-check script runs that): each
//! built-in model is one the solid fails and the carved one passes, by the hydrostatics
//! and statics of its report, and the report's carved body is the printed mesh's.

use assert_cmd::Command;
use serde_json::Value;

/// Volume (mm³) and centre of mass (mm) of the solid a binary STL bounds, read and
/// integrated here (the divergence theorem over tetrahedra from the origin), apart from
/// keel's reader and moments.
fn stl_volume_and_centroid(path: &std::path::Path) -> (f64, [f64; 3]) {
    let data = std::fs::read(path).unwrap();
    let n = u32::from_le_bytes(data[80..84].try_into().unwrap()) as usize;
    assert_eq!(data.len(), 84 + 50 * n, "{}", path.display());
    let (mut volume, mut first) = (0.0, [0.0; 3]);
    for t in 0..n {
        let at = |k: usize| -> [f64; 3] {
            let o = 84 + 50 * t + 12 + 12 * k;
            [0, 1, 2].map(|i| f32::from_le_bytes(data[o + 4 * i..o + 4 * i + 4].try_into().unwrap()) as f64)
        };
        let (a, b, c) = (at(0), at(1), at(2));
        let det = a[0] * (b[1] * c[2] - b[2] * c[1]) - a[1] * (b[0] * c[2] - b[2] * c[0])
            + a[2] * (b[0] * c[1] - b[1] * c[0]);
        volume += det / 6.0;
        for i in 0..3 {
            first[i] += det / 24.0 * (a[i] + b[i] + c[i]);
        }
    }
    (volume, first.map(|x| x / volume))
}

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
        // The carved body the report speaks of is the printed one.
        let r = read(d);
        let (volume, com) = stl_volume_and_centroid(&dir.path().join(d).join("hollow.stl"));
        let want = f(&r["after"]["volume_mm3"]);
        assert!((volume - want).abs() < 1e-9 * want, "{d}: hollow.stl holds {volume} mm³, the report says {want}");
        let mass = f(&r["after"]["mass_kg"]);
        assert!((mass - volume * 1e-9 * f(&r["input"]["density_kg_m3"])).abs() < 1e-9 * mass, "{d}: mass {mass} kg");
        for (i, c) in com.iter().enumerate() {
            let want = f(&r["after"]["com_mm"][i]);
            assert!((c - want).abs() < 1e-9 * (1.0 + want.abs()), "{d}: centre of mass {c} against {want}");
        }
    }
}
