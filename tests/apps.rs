//! The float, spin and stand applications end to end on procedural shapes: the accuracy
//! their reports claim, checked against recomputation, and the infeasible requests.

use assert_cmd::Command;
use glam::{DMat3, DVec3};
use keel::hydro::{self, Body, EquilibriumOptions};
use keel::mass::{MassProperties, Moments};
use keel::mesh::{io, shapes, TriMesh};
use serde_json::Value;
use std::path::Path;

fn keel() -> Command {
    Command::cargo_bin("keel").expect("binary")
}

fn run(args: &[&str], model: &Path, out: &Path) -> (std::process::Output, Option<Value>) {
    let res = keel().arg(args[0]).arg(model).args(&args[1..]).args(["--quiet", "--out"]).arg(out).output().unwrap();
    let report: Option<Value> =
        std::fs::read_to_string(out.join("report.json")).ok().map(|t| serde_json::from_str(&t).unwrap());
    if let Some(v) = &report {
        // report.json reads back into keel's own type as what was written.
        let typed: keel::report::Report = serde_json::from_value(v.clone()).unwrap();
        assert_eq!(&serde_json::to_value(&typed).unwrap(), v, "report.json read back and written again");
    }
    (res, report)
}

fn f(v: &Value) -> f64 {
    v.as_f64().unwrap_or_else(|| panic!("not a number: {v}"))
}

/// The carved body as printed: outer.obj (the input, coordinates rounded to f32) less
/// interior.obj. `input` is the model given to keel, which outer.obj must match.
fn carved(out: &Path, input: &TriMesh, density: f64) -> (Moments, MassProperties) {
    let outer = io::read_mesh(&out.join("outer.obj")).unwrap();
    let (a, b) = (Moments::of_mesh(&outer), Moments::of_mesh(input));
    let d = input.bbox().diagonal();
    assert!((a.volume() - b.volume()).abs() < 1e-6 * b.volume() && a.centroid().distance(b.centroid()) < 1e-6 * d);
    let void = io::read_mesh(&out.join("interior.obj")).unwrap();
    let m = Moments::of_mesh(&outer) - Moments::of_mesh(&void);
    (m, MassProperties::from_moments(&m, density))
}

/// §4.2 on a boat hull: the material volume within 1e-5 of the target, the centre of mass
/// within 0.001 mm of the vertical through the centre of buoyancy, positive GM, and the free-
/// floating pose level at the design draft — all recomputed here from interior.obj.
#[test]
fn float_hull_meets_the_design_waterline() {
    let dir = tempfile::tempdir().unwrap();
    let hull = shapes::boat_hull(100.0, 36.0, 20.0, 48);
    let model = dir.path().join("hull.obj");
    io::write_mesh(&model, &hull).unwrap();
    let out = dir.path().join("out");
    let (res, rep) = run(&["float", "--draft", "9", "--void-vertices", "1500"], &model, &out);
    assert!(res.status.success(), "{}", String::from_utf8_lossy(&res.stderr));
    let rep = rep.unwrap();
    let waterline = f(&rep["target"]["waterline_z_mm"]);
    assert!((waterline - 9.0).abs() < 1e-12);
    let im = hydro::immersed(&hull, waterline);
    let target_volume = 1000.0 * im.volume() / 1200.0;
    let (m, mp) = carved(&out, &hull, 1200.0);
    let rel = (m.volume() - target_volume) / target_volume;
    assert!(rel.abs() < 1e-5, "material volume off by {rel:e}");
    assert!((f(&rep["after"]["volume_rel_error"]) - rel).abs() < 1e-9);
    // Step 1 starts where its flow (an inward offset) ends: the void offset to the depth
    // whose volume leaves the material the target, within 2 % of it; a step or two remain.
    let s1 = &rep["steps"][0];
    assert_eq!(s1["name"], "weight = buoyancy");
    let start_error = (2.0 * f(&s1["objective_start"])).sqrt() / target_volume;
    assert!(start_error < 0.02 && s1["iterations"].as_u64().unwrap() <= 3, "Step 1: {s1}, start {start_error:e} off");
    let b = im.cob();
    let off = (mp.com.x - b.x).hypot(mp.com.y - b.y);
    assert!(off < 1e-3, "centre of mass {off} mm off the vertical through the centre of buoyancy");
    let gm = f(&rep["after"]["gm_mm"]["min"]);
    assert!(gm > 0.0, "GM_min = {gm}");
    let h = hydro::hydrostatics_at(&hull, waterline, mp.com, 1000.0).unwrap();
    assert!((h.gm_min - gm).abs() < 1e-6);
    // The free-floating pose is the design pose: level, at the design draft.
    let eq = Body::new(hull.clone(), mp.mass, mp.com)
        .unwrap()
        .free_equilibrium(1000.0, &EquilibriumOptions::default())
        .unwrap();
    assert!(eq.converged && eq.stable);
    assert!(eq.heel_deg.abs() < 0.01 && eq.trim_deg.abs() < 0.01, "heel {} trim {}", eq.heel_deg, eq.trim_deg);
    assert!((eq.draft - 9.0).abs() < 0.01, "draft {}", eq.draft);
    let gz = rep["after"]["gz_curve"].as_array().unwrap();
    assert!(gz.iter().filter(|p| f(&p["heel_deg"]) > 0.0 && f(&p["heel_deg"]) <= 30.0).all(|p| f(&p["gz_mm"]) > 0.0));
    // GZ like the naval tools: about x and about the weakest-GM axis, fixed and free trim;
    // the fixed-trim curve about x is the one above, point for point.
    let naval = &rep["after"]["gz_naval"];
    assert!((f(&naval["about_weakest_axis"]["axis_deg"]) - f(&rep["after"]["gm_mm"]["min_axis_deg"])).abs() < 1e-12);
    for (key, trim) in [
        ("about_x", "fixed_trim"),
        ("about_x", "free_trim"),
        ("about_weakest_axis", "fixed_trim"),
        ("about_weakest_axis", "free_trim"),
    ] {
        let c = naval[key][trim].as_array().unwrap();
        assert_eq!(c.len(), 19, "{key} {trim}");
        assert!(f(&c[0]["gz_mm"]).abs() < 1e-3 && f(&c[2]["gz_mm"]) > 0.0, "{key} {trim}: {:?}", &c[..3]);
    }
    for p in naval["about_x"]["fixed_trim"].as_array().unwrap() {
        let q = gz.iter().find(|q| f(&q["heel_deg"]) == f(&p["heel_deg"])).unwrap();
        assert!((f(&p["gz_mm"]) - f(&q["gz_mm"])).abs() < 1e-6, "{p} vs {q}");
    }
    float_tolerance_against_first_order(&rep, &hull, &out, &mp, &h);
}

fn case<'a>(rep: &'a Value, name: &str) -> &'a Value {
    rep["tolerance"]["cases"].as_array().unwrap().iter().find(|c| c["case"] == name).unwrap()
}

/// The float tolerance table against the first-order hydrostatics of the printed body: a mass
/// change δM sinks it δM / (ρ_f A_wp); walls 0.2 mm thicker add ρ 0.2 A_void of material; a
/// centre of mass δ off heels it atan(δ / GM) about the weakest axis. Recomputed here from
/// interior.obj, the waterplane and GM, not from the table's routine (an exact re-evaluation).
fn float_tolerance_against_first_order(
    rep: &Value,
    hull: &TriMesh,
    out: &Path,
    mp: &MassProperties,
    h: &hydro::Hydrostatics,
) {
    let nominal = case(rep, "nominal");
    assert!((f(&nominal["draft_mm"]) - f(&rep["after"]["equilibrium"]["draft_mm"])).abs() < 1e-9);
    assert!((f(&nominal["gm_min_mm"]) - h.gm_min).abs() < 1e-6);
    let awp = h.waterplane.area; // mm²
    let sink = |dm_kg: f64| dm_kg / (1000.0 * 1e-9 * awp);
    let void = io::read_mesh(&out.join("interior.obj")).unwrap();
    let d0 = f(&nominal["draft_mm"]);
    for (name, dm) in [
        ("density_plus_3pct", 0.03 * mp.mass),
        ("density_minus_3pct", -0.03 * mp.mass),
        ("walls_0.2mm_thicker", 1200.0 * 1e-9 * 0.2 * void.area()),
        ("walls_0.2mm_thinner", -1200.0 * 1e-9 * 0.2 * void.area()),
    ] {
        let c = case(rep, name);
        let (got, first) = (f(&c["draft_mm"]) - d0, sink(dm));
        println!("{name}: draft change {got:.4} mm, first order {first:.4} mm");
        assert!((got - first).abs() < 0.05 * first.abs(), "{name}: {got} vs {first}");
        assert!(f(&c["heel_deg"]).abs() < 0.5, "{name}: {c}");
    }
    let c = case(rep, "com_shifted_0.5mm");
    let heel = f(&c["heel_deg"]).hypot(f(&c["trim_deg"]));
    let first = (0.5 / h.gm_min).atan().to_degrees();
    println!("com shift: tilt {heel:.3}°, first order atan(δ/GM_min) {first:.3}°");
    assert!((heel - first).abs() < 0.05 * first, "{heel} vs {first}");
    assert_eq!(c["goal_holds"], serde_json::json!(heel <= 0.5));
    // The GZ curve of each case begins at −(shift across the axis), 0 for the others.
    let gz0 = f(&c["gz_curve"][0]["gz_mm"]) - f(&nominal["gz_curve"][0]["gz_mm"]);
    assert!((gz0 + 0.5).abs() < 1e-9, "GZ(0) of the shifted body less the nominal's: {gz0}");
    let _ = hull;
}

/// A hull asked to float at a draft too shallow for even its thinnest shell: exit 3, the
/// numbers, no files.
#[test]
fn float_too_heavy_even_when_hollowed_exits_3() {
    let dir = tempfile::tempdir().unwrap();
    let model = dir.path().join("hull.obj");
    io::write_mesh(&model, &shapes::boat_hull(100.0, 36.0, 20.0, 32)).unwrap();
    let out = dir.path().join("out");
    let (res, rep) = run(&["float", "--draft", "1.5", "--thickness", "2.5", "--void-vertices", "800"], &model, &out);
    assert_eq!(res.status.code(), Some(3), "{}", String::from_utf8_lossy(&res.stderr));
    let err = String::from_utf8_lossy(&res.stderr);
    assert!(err.contains("too heavy") && err.contains("2.5 mm wall") && err.contains(" g"), "{err}");
    assert!(rep.is_none());
    assert!(std::fs::read_dir(&out).map(|d| d.count()).unwrap_or(0) == 0);
}

/// §4.3 on a tilted ellipsoid spun about the vertical through an off-centre contact point:
/// centre of mass within 0.001 mm of the axis, principal axis within 0.01° of z, and a lower
/// spin energy than the solid.
#[test]
fn spin_balances_a_tilted_ellipsoid() {
    let dir = tempfile::tempdir().unwrap();
    let r = DMat3::from_rotation_y(0.15);
    let e = shapes::ellipsoid(DVec3::new(30.0, 24.0, 16.0), 4).transformed(r, DVec3::ZERO);
    let model = dir.path().join("top.obj");
    io::write_mesh(&model, &e).unwrap();
    let out = dir.path().join("out");
    let low = e.bbox().min.z;
    let (res, rep) = run(&["spin", "--contact", &format!("2,1,{low}"), "--void-vertices", "1500"], &model, &out);
    assert!(res.status.success(), "{}", String::from_utf8_lossy(&res.stderr));
    let rep = rep.unwrap();
    let (_, mp) = carved(&out, &e, 1200.0);
    let off = (mp.com.x - 2.0).hypot(mp.com.y - 1.0);
    assert!(off < 1e-3, "centre of mass {off} mm off the spin axis");
    let (_, axes) = mp.principal();
    let tilt = axes.col(2).z.abs().min(1.0).acos().to_degrees();
    assert!(tilt < 0.01, "largest principal axis {tilt}° from z");
    assert!((f(&rep["after"]["axis_tilt_deg"]) - tilt).abs() < 1e-6);
    assert!(f(&rep["after"]["spin_energy"]) < f(&rep["before"]["spin_energy"]));
    assert!(f(&rep["after"]["min_spin_rate_rad_s"]) > 0.0);
    // Tolerance: ω_min = sqrt(4 m g l I⊥)/I_c does not depend on the density, and a centre of
    // mass 0.5 mm off leans the line from the contact atan(0.5 / l).
    let w0 = f(&case(&rep, "nominal")["min_spin_rate_rad_s"]);
    assert!((w0 - f(&rep["after"]["min_spin_rate_rad_s"])).abs() < 1e-9 * w0);
    for name in ["density_plus_3pct", "density_minus_3pct"] {
        assert!((f(&case(&rep, name)["min_spin_rate_rad_s"]) / w0 - 1.0).abs() < 1e-9, "{name}");
    }
    let lean = 0.5f64.atan2(mp.com.z - low).to_degrees();
    assert!((f(&case(&rep, "com_shifted_0.5mm")["lean_deg"]) - lean).abs() < 1e-3 * lean);
}

/// The 60 × 40 × 30 box the stand tests carve, and its file in `dir`.
fn stand_box(dir: &Path) -> (TriMesh, std::path::PathBuf) {
    let b = shapes::subdivided_cuboid(DVec3::ZERO, DVec3::new(60.0, 40.0, 30.0), 12);
    let model = dir.join("box.obj");
    io::write_mesh(&model, &b).unwrap();
    (b, model)
}

/// §4.4 on a box whose centre of mass must move 6 mm over its base: within 0.001 mm of the
/// target, lower than the solid's, and a positive tip-over angle.
#[test]
fn stand_reaches_a_reachable_target() {
    let dir = tempfile::tempdir().unwrap();
    let (b, model) = stand_box(dir.path());
    let out = dir.path().join("out");
    let (res, rep) = run(&["stand", "--target", "36,24", "--void-vertices", "1500"], &model, &out);
    assert!(res.status.success(), "{}", String::from_utf8_lossy(&res.stderr));
    let rep = rep.unwrap();
    let (_, mp) = carved(&out, &b, 1200.0);
    let off = (mp.com.x - 36.0).hypot(mp.com.y - 24.0);
    assert!(off < 1e-3, "centre of mass {off} mm from the target");
    assert_eq!(rep["after"]["target_reached"], serde_json::json!(true));
    assert!(mp.com.z < 15.0, "lowered below the solid's 15 mm: {}", mp.com.z);
    assert!(f(&rep["after"]["tip_over_angle_deg"]) > 0.0);
    assert_eq!(rep["after"]["support_polygon_mm"].as_array().unwrap().len(), 4);
    // Tolerance: the 60 × 40 base, the carved centre of mass; shifted 0.5 mm toward the
    // nearest edge, the tip-over angle is atan((d − 0.5) / h).
    let d = mp.com.x.min(60.0 - mp.com.x).min(mp.com.y).min(40.0 - mp.com.y);
    for (name, shift) in [("nominal", 0.0), ("density_plus_3pct", 0.0), ("com_shifted_0.5mm", 0.5)] {
        let tip = (d - shift).atan2(mp.com.z).to_degrees();
        let got = f(&case(&rep, name)["tip_over_angle_deg"]);
        assert!((got - tip).abs() < 1e-6, "{name}: {got} vs {tip}");
    }
    // Walls 0.2 mm thicker or thinner move the centre of mass by about 0.2 × the void's area
    // moment over the mass: the height changes by less than a millimetre, and in opposite ways.
    let (up, down) = (
        f(&case(&rep, "walls_0.2mm_thinner")["com_height_mm"]),
        f(&case(&rep, "walls_0.2mm_thicker")["com_height_mm"]),
    );
    assert!((up - mp.com.z) * (down - mp.com.z) < 0.0 && (up - down).abs() < 1.0, "{up} {down} {}", mp.com.z);
}

/// Every step carved coarse first (--coarse-vertices 400), then the last again at
/// --void-vertices 1500: the trace shows the switch (the last step's coarse pass, named
/// "lower com, coarse", at the coarse resolution), the target reached by the first step is
/// still kept to 0.001 mm at the fine resolution (recomputed from interior.obj), and the
/// centre of mass ends within 0.05 mm of the height the same carving reaches with every step
/// at 1500 vertices (--coarse-vertices 0). A void of 100 vertices cannot bring the centre of
/// mass within a step of the target: that carving starts over at 1500 and gives the
/// one-resolution result exactly.
#[test]
fn stand_carved_coarse_first_keeps_its_target_at_the_fine_resolution() {
    let dir = tempfile::tempdir().unwrap();
    let (b, model) = stand_box(dir.path());
    let mut com = std::collections::HashMap::new();
    for coarse in ["0", "400", "100"] {
        let out = dir.path().join(format!("out{coarse}"));
        let args = ["stand", "--target", "36,24", "--void-vertices", "1500", "--coarse-vertices", coarse];
        let (res, rep) = run(&args, &model, &out);
        assert!(res.status.success(), "{}", String::from_utf8_lossy(&res.stderr));
        let rep = rep.unwrap();
        let (_, mp) = carved(&out, &b, 1200.0);
        let off = (mp.com.x - 36.0).hypot(mp.com.y - 24.0);
        assert!(off < 1e-3, "coarse {coarse}: centre of mass {off} mm from the target");
        let trace: Value = serde_json::from_str(&std::fs::read_to_string(out.join("trace.json")).unwrap()).unwrap();
        let sizes = |step: &str| -> Vec<f64> {
            trace.as_array().unwrap().iter().filter(|r| r["step"] == step).map(|r| f(&r["void_vertices"])).collect()
        };
        let (first, last) = (sizes("com over target"), sizes("lower com"));
        let first_max = first.iter().copied().fold(0.0, f64::max);
        let last_min = last.iter().copied().fold(f64::INFINITY, f64::min);
        eprintln!("coarse {coarse}: first step ≤ {first_max} vertices, last ≥ {last_min}, c_z {:.3} mm", mp.com.z);
        let pass = sizes("lower com, coarse");
        if coarse == "400" {
            assert!(first_max < 0.5 * last_min, "the last step at the finer resolution: {first_max} vs {last_min}");
            let pass_max = pass.iter().copied().fold(0.0, f64::max);
            assert!(!pass.is_empty() && pass_max < 0.5 * last_min, "the coarse pass: {pass_max} vs {last_min}");
            assert!(f(&rep["void"]["initial_vertices"]) < 0.5 * f(&rep["void"]["final_vertices"]));
        } else {
            assert!(first_max > 0.6 * last_min, "one resolution throughout: {first_max} vs {last_min}");
            assert!(pass.is_empty(), "no coarse pass at one resolution");
        }
        com.insert(coarse, mp.com);
    }
    let (one, coarse, over) = (com["0"], com["400"], com["100"]);
    assert!((coarse.z - one.z).abs() < 0.05, "c_z coarse first {} vs one resolution {}", coarse.z, one.z);
    assert_eq!(over, one, "started over at 1500 vertices: the one-resolution carving");
}

/// A sphere touches the ground at one point: no support polygon, exit 3.
#[test]
fn stand_without_a_support_polygon_exits_3() {
    let dir = tempfile::tempdir().unwrap();
    let model = dir.path().join("ball.obj");
    io::write_mesh(&model, &shapes::icosphere(20.0, 3)).unwrap();
    let out = dir.path().join("out");
    let (res, rep) = run(&["stand", "--contact-tolerance", "0.01"], &model, &out);
    assert_eq!(res.status.code(), Some(3));
    assert!(String::from_utf8_lossy(&res.stderr).contains("no support polygon"));
    assert!(rep.is_none());
}

/// Re-carving for a 3 % denser filament gives a nearby result: the same goal met, the centre of
/// mass within 2.5 % of the height of the nominal one, and a void that moved by about the
/// uniform offset the extra volume needs (ΔV / A_void), not reshaped, which is the first-order
/// picture the tolerance table evaluates.
#[test]
fn recarving_a_denser_filament_gives_a_nearby_result() {
    let dir = tempfile::tempdir().unwrap();
    let hull = shapes::boat_hull(100.0, 36.0, 20.0, 48);
    let model = dir.path().join("hull.obj");
    io::write_mesh(&model, &hull).unwrap();
    let carve = |density: &str| {
        let out = dir.path().join(format!("out{density}"));
        let (res, rep) = run(&["float", "--draft", "9", "--density", density, "--void-vertices", "1500"], &model, &out);
        assert!(res.status.success(), "{}", String::from_utf8_lossy(&res.stderr));
        (rep.unwrap(), io::read_mesh(&out.join("interior.obj")).unwrap())
    };
    let (nominal, void0) = carve("1200");
    let (denser, void1) = carve("1236");
    let cz = |r: &Value| f(&r["after"]["com_mm"][2]);
    let moved = cz(&denser) - cz(&nominal);
    println!("c_z {:.4} → {:.4} mm ({moved:+.4} mm)", cz(&nominal), cz(&denser));
    assert!(moved.abs() < 0.025 * 20.0, "c_z moved {moved} mm");
    // The nominal carving printed 3 % denser sinks (the table); the re-carving floats at 9 mm.
    let sinks = f(&case(&nominal, "density_plus_3pct")["draft_mm"]) - f(&case(&nominal, "nominal")["draft_mm"]);
    assert!(sinks > 0.1, "the table's density +3 % case sinks {sinks} mm");
    assert!((f(&denser["after"]["equilibrium"]["draft_mm"]) - 9.0).abs() < 0.01);
    // The void grows by ΔV = V_s (1 − 1/1.03); a uniform offset would move it by ΔV / A.
    let (v0, v1) = (Moments::of_mesh(&void0).volume(), Moments::of_mesh(&void1).volume());
    let offset = (v1 - v0) / void0.area();
    let surface = keel::track::OuterSurface::new(&void0).unwrap();
    let mean = void1.positions.iter().map(|&p| surface.wall(p).phi.abs()).sum::<f64>() / void1.vertex_count() as f64;
    println!("void volume {v0:.1} → {v1:.1} mm³, uniform offset {offset:.4} mm, mean vertex distance {mean:.4} mm");
    assert!(offset > 0.0 && mean < 2.0 * offset, "mean distance {mean} mm against the offset {offset} mm");
}
