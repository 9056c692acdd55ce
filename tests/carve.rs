//! The carving engine end to end through the real binary, on procedural shapes: the
//! result files are checked by recomputation independent of the optimizer.

use assert_cmd::Command;
use glam::DVec3;
use keel::mass::{MassProperties, Moments};
use keel::mesh::{check, intersect, io, shapes, TriMesh};
use keel::track::{TrackParams, Tracker};
use serde_json::Value;
use std::path::Path;

fn keel() -> Command {
    Command::cargo_bin("keel").expect("binary")
}

/// Distance from `p` to triangle `abc`, by the closest-point regions (Ericson §5.1.5),
/// written out here so that the wall check does not share code with the tracker.
fn point_triangle_distance(p: DVec3, a: DVec3, b: DVec3, c: DVec3) -> f64 {
    let (ab, ac, ap) = (b - a, c - a, p - a);
    let (d1, d2) = (ab.dot(ap), ac.dot(ap));
    if d1 <= 0.0 && d2 <= 0.0 {
        return ap.length();
    }
    let bp = p - b;
    let (d3, d4) = (ab.dot(bp), ac.dot(bp));
    if d3 >= 0.0 && d4 <= d3 {
        return bp.length();
    }
    let vc = d1 * d4 - d3 * d2;
    if vc <= 0.0 && d1 >= 0.0 && d3 <= 0.0 {
        return (p - (a + ab * (d1 / (d1 - d3)))).length();
    }
    let cp = p - c;
    let (d5, d6) = (ab.dot(cp), ac.dot(cp));
    if d6 >= 0.0 && d5 <= d6 {
        return cp.length();
    }
    let vb = d5 * d2 - d1 * d6;
    if vb <= 0.0 && d2 >= 0.0 && d6 <= 0.0 {
        return (p - (a + ac * (d2 / (d2 - d6)))).length();
    }
    let va = d3 * d6 - d5 * d4;
    if va <= 0.0 && (d4 - d3) >= 0.0 && (d5 - d6) >= 0.0 {
        return (p - (b + (c - b) * ((d4 - d3) / ((d4 - d3) + (d5 - d6))))).length();
    }
    let denom = 1.0 / (va + vb + vc);
    (p - (a + ab * (vb * denom) + ac * (vc * denom))).length()
}

/// Smallest distance from any void vertex to the outer surface, by brute force.
fn min_wall(outer: &TriMesh, void: &TriMesh) -> f64 {
    let corners: Vec<[DVec3; 3]> = (0..outer.triangle_count()).map(|t| outer.corners(t)).collect();
    void.positions
        .iter()
        .map(|&p| corners.iter().map(|[a, b, c]| point_triangle_distance(p, *a, *b, *c)).fold(f64::INFINITY, f64::min))
        .fold(f64::INFINITY, f64::min)
}

/// The wall on the void's faces by sampling, independent of keel's triangle–triangle
/// distance: every face sampled on a barycentric lattice of `n` steps per edge (vertices, edge
/// points and interior points), each sample's distance to the outer surface by parry's point
/// projection. Returns the smallest sampled distance and the longest void edge (a sample is
/// within edge/n of every point of its face, so the true minimum is at most that much lower).
fn sampled_face_wall(outer: &TriMesh, void: &TriMesh, n: usize) -> (f64, f64) {
    use parry3d_f64::query::PointQuery;
    let tree = parry3d_f64::shape::TriMesh::new(outer.positions.clone(), outer.triangles.clone()).unwrap();
    let (mut best, mut longest) = (f64::INFINITY, 0.0f64);
    for t in 0..void.triangle_count() {
        let [a, b, c] = void.corners(t);
        longest = longest.max(a.distance(b)).max(b.distance(c)).max(c.distance(a));
        for i in 0..=n {
            for j in 0..=(n - i) {
                let (u, v) = (i as f64 / n as f64, j as f64 / n as f64);
                let p = a + (b - a) * u + (c - a) * v;
                best = best.min(tree.project_local_point(p, false).point.distance(p));
            }
        }
    }
    (best, longest)
}

fn vec3(v: &Value) -> DVec3 {
    DVec3::new(v[0].as_f64().unwrap(), v[1].as_f64().unwrap(), v[2].as_f64().unwrap())
}

/// Everything a result directory promises, recomputed from its files.
fn check_result(dir: &Path, input: &TriMesh, thickness: f64, density: f64) -> (Value, TriMesh) {
    let report: Value = serde_json::from_str(&std::fs::read_to_string(dir.join("report.json")).unwrap()).unwrap();
    // outer.obj is the input as printed: its coordinates rounded to f32, nothing else.
    let outer = &io::read_mesh(&dir.join("outer.obj")).unwrap();
    assert_eq!(outer.triangle_count(), input.triangle_count());
    let (a, b) = (Moments::of_mesh(outer), Moments::of_mesh(input));
    let size = input.bbox().diagonal();
    assert!((a.volume() - b.volume()).abs() < 1e-6 * b.volume(), "outer.obj's volume is not the input's");
    assert!(a.centroid().distance(b.centroid()) < 1e-6 * size, "outer.obj's centroid is not the input's");
    let void = io::read_mesh(&dir.join("interior.obj")).unwrap();
    // The void is a valid closed manifold, oriented out of the void, inside the model.
    let (void_checked, info) = check::validate_model(void.clone()).expect("the void is a valid closed mesh");
    assert!(!info.flipped, "the void's normals point out of the void");
    assert!(!intersect::meshes_intersect(outer, &void), "the void crosses the outer surface");
    // (Its grid, unused by the exact distances below, coarse enough for a large model.)
    let target_edge = (size / 140.0).max(2.0);
    let tracker =
        Tracker::new(outer, TrackParams { min_wall: thickness, target_edge, ..TrackParams::default() }).unwrap();
    let walls = tracker.outer().wall_all(&void.positions);
    assert!(walls.iter().all(|w| w.phi > 0.0), "every void vertex lies inside the model");
    // The wall holds on every face (1e-3 m tolerance), by an independent sampler; the
    // report's exact figure is a lower bound of it, within the sampling's resolution, and of
    // the vertices' brute-force minimum.
    let (sampled, longest) = sampled_face_wall(outer, &void, 6);
    assert!(sampled >= 0.999 * thickness, "face wall {sampled} mm < 0.999 × {thickness} mm (sampled)");
    let reported = report["min_wall_mm"].as_f64().unwrap();
    assert!(reported >= 0.999 * thickness, "reported wall {reported} mm");
    assert!(
        reported <= sampled + 1e-9 && sampled - reported <= longest / 6.0,
        "reported {reported} vs sampled {sampled}"
    );
    assert!(reported <= min_wall(outer, &void) + 1e-9, "the face minimum exceeds the vertex minimum");
    assert_eq!(report["thin_wall_area_mm2"].as_f64(), Some(0.0));
    // Mass properties of outer − void equal the report's "after".
    let m = Moments::of_mesh(outer) - Moments::of_mesh(&void_checked);
    let mp = MassProperties::from_moments(&m, density);
    let after = &report["after"];
    assert!((after["volume_mm3"].as_f64().unwrap() - m.volume()).abs() < 1e-9 * m.volume());
    assert!((after["mass_kg"].as_f64().unwrap() - mp.mass).abs() < 1e-9 * mp.mass);
    assert!((vec3(&after["com_mm"]) - mp.com).length() < 1e-9 * outer.bbox().diagonal());
    // The printable mesh is the outer surface plus the reversed void: same solid.
    let hollow = io::read_mesh(&dir.join("hollow.stl")).unwrap();
    let hv = Moments::of_mesh(&hollow).volume();
    assert!((hv - m.volume()).abs() < 1e-9 * m.volume(), "hollow.stl volume {hv} vs {}", m.volume());
    (report, void)
}

fn carve(model: &Path, target: DVec3, thickness: f64, out: &Path) -> std::process::Output {
    keel()
        .arg("carve")
        .arg(model)
        .args(["--target-com", &format!("{},{},{}", target.x, target.y, target.z)])
        .args(["--thickness", &thickness.to_string(), "--void-vertices", "1500", "--quiet", "--out"])
        .arg(out)
        .output()
        .unwrap()
}

/// A carving run exits 0 when report.json says the goal is met and 5 when it is not.
fn assert_status_matches_goal(res: &std::process::Output, out: &Path, name: &str) {
    let stderr = String::from_utf8_lossy(&res.stderr);
    let text = std::fs::read_to_string(out.join("report.json")).unwrap_or_else(|e| panic!("{name}: {e}: {stderr}"));
    let report: Value = serde_json::from_str(&text).unwrap();
    let expected = if report["goal_met"].as_bool() == Some(true) { 0 } else { 5 };
    assert_eq!(res.status.code(), Some(expected), "{name}: {stderr}");
}

/// A thin-walled large model: a 1 000 × 500 × 400 mm box at a 1.5 mm wall stands with its
/// centre of mass over its base's centre (within the goal's 1 µm), measured on the files. Its
/// centre of mass is so sensitive to the void that Step 1's linear steps all overshoot the
/// target; the least motion onto it closes the gap.
#[test]
fn a_thin_walled_metre_box_stands_over_its_centre() {
    let dir = tempfile::tempdir().unwrap();
    let input = shapes::cuboid(DVec3::ZERO, DVec3::new(1000.0, 500.0, 400.0));
    let model = dir.path().join("box.obj");
    io::write_obj(&model, &input).unwrap();
    let out = dir.path().join("out");
    let res = keel()
        .arg("stand")
        .arg(&model)
        .args(["--thickness", "1.5", "--void-vertices", "1500", "--quiet", "--out"])
        .arg(&out)
        .output()
        .unwrap();
    assert_eq!(res.status.code(), Some(0), "{}", String::from_utf8_lossy(&res.stderr));
    let (report, void) = check_result(&out, &input, 1.5, 1200.0);
    let outer = io::read_mesh(&out.join("outer.obj")).unwrap();
    let c = (Moments::of_mesh(&outer) - Moments::of_mesh(&void)).centroid();
    let offset = (c.x - 500.0).hypot(c.y - 250.0);
    assert!(offset <= 1e-3, "centre of mass {offset} mm off the base's centre");
    assert!(c.z < 100.0, "lowered: {c:?}");
    assert_eq!(report["goal_met"], serde_json::json!(true));
}

/// Volume of the closed, outward-oriented `mesh` below the plane z = `level` (mm³): each
/// triangle clipped to z ≤ level, its signed tetrahedra taken from a point on the plane, so
/// that the cap the plane cuts (which lies in it) adds nothing. Written out here so that the
/// check does not share code with keel's hydrostatics.
fn volume_below(mesh: &TriMesh, level: f64) -> f64 {
    let o = DVec3::new(0.0, 0.0, level);
    let mut six_v = 0.0;
    for t in 0..mesh.triangles.len() {
        let c = mesh.corners(t).map(|p| p - o);
        // Sutherland–Hodgman against z ≤ 0.
        let mut poly: Vec<DVec3> = Vec::with_capacity(4);
        for i in 0..3 {
            let (a, b) = (c[i], c[(i + 1) % 3]);
            if a.z <= 0.0 {
                poly.push(a);
            }
            if (a.z < 0.0) != (b.z < 0.0) && a.z != b.z {
                poly.push(a + (b - a) * (a.z / (a.z - b.z)));
            }
        }
        for k in 1..poly.len().saturating_sub(1) {
            six_v += poly[0].dot(poly[k].cross(poly[k + 1]));
        }
    }
    six_v / 6.0
}

/// The float's kept volume on a hull with a deep keel (the cross-check's keel boat) at a
/// 20 mm draft: the printed body weighs what the water it displaces weighs, within the goal's
/// 1e-6, measured on the files (outer.obj − interior.obj against the outer surface clipped at
/// the waterline). Vertices whose advance brings a face nearer than the wall are moved back by
/// the face pass; the polish that did not hold them lost most of each round's correction there
/// and ended 1.6e-5 off (exit 5).
#[test]
fn a_keel_boat_floats_to_its_displacement() {
    let dir = tempfile::tempdir().unwrap();
    let model = dir.path().join("keel-boat.obj");
    let made = keel().args(["shapes", "keel-boat", "--out"]).arg(&model).output().unwrap();
    assert!(made.status.success(), "{}", String::from_utf8_lossy(&made.stderr));
    let input = io::read_mesh(&model).unwrap();
    let out = dir.path().join("out");
    let res = keel()
        .arg("float")
        .arg(&model)
        .args(["--draft", "20", "--void-vertices", "1500", "--quiet", "--out"])
        .arg(&out)
        .output()
        .unwrap();
    assert_eq!(res.status.code(), Some(0), "{}", String::from_utf8_lossy(&res.stderr));
    let (report, void) = check_result(&out, &input, 1.0, 1200.0);
    let outer = io::read_mesh(&out.join("outer.obj")).unwrap();
    let solid = Moments::of_mesh(&outer).volume() - Moments::of_mesh(&void).volume();
    let displaced = volume_below(&outer, outer.bbox().min.z + 20.0);
    let error = (1200.0 * solid - 1000.0 * displaced) / (1000.0 * displaced);
    eprintln!("solid {solid:.3} mm³, displaced {displaced:.3} mm³, relative weight error {error:.2e}");
    assert!(error.abs() <= 1e-6, "weighs {error:.2e} (relative) off its displacement");
    assert_eq!(report["goal_met"], serde_json::json!(true));
}

/// Eq. 2 on an ellipsoid and a torus: the centre of mass moves at least half-way to a target
/// inside the model (all the way on the ellipsoid, where it is feasible), with valid walls.
#[test]
fn carve_moves_the_centre_of_mass_toward_the_target() {
    let dir = tempfile::tempdir().unwrap();
    let cases = [
        ("ellipsoid", shapes::ellipsoid(DVec3::new(35.0, 25.0, 20.0), 4), DVec3::new(4.0, -2.0, 1.5), true),
        ("torus", shapes::torus(30.0, 12.0, 64, 32), DVec3::new(10.0, 6.0, 2.0), false),
    ];
    for (name, mesh, target, reachable) in cases {
        let model = dir.path().join(format!("{name}.obj"));
        io::write_mesh(&model, &mesh).unwrap();
        let out = dir.path().join(name);
        let res = carve(&model, target, 1.5, &out);
        assert_status_matches_goal(&res, &out, name);
        let (report, _) = check_result(&out, &mesh, 1.5, 1200.0);
        let before = report["before"]["distance_to_target_mm"].as_f64().unwrap();
        let after = report["after"]["distance_to_target_mm"].as_f64().unwrap();
        assert!(after <= 0.5 * before, "{name}: moved from {before} to {after} mm of the target");
        if reachable {
            assert!(after < 1e-3, "{name}: a reachable target is reached, {after} mm left");
            assert_eq!(res.status.code(), Some(0), "{name}: a reached target is a met goal");
        }
    }
}

/// A dumbbell whose neck is thinner than two walls starts with two voids; moving the centre
/// of mass into the lower ball fills the lower void until it vanishes or splits — a topology
/// change — and every invariant holds at the end.
#[test]
fn topology_changes_keep_the_invariants() {
    let dir = tempfile::tempdir().unwrap();
    let mesh = shapes::dumbbell(18.0, 1.2, 6.0, 48);
    let model = dir.path().join("dumbbell.obj");
    io::write_mesh(&model, &mesh).unwrap();
    let out = dir.path().join("out");
    let z_top = mesh.bbox().max.z;
    let res = carve(&model, DVec3::new(0.0, 0.0, 0.8 * z_top), 1.5, &out);
    assert_status_matches_goal(&res, &out, "dumbbell");
    let (_, void) = check_result(&out, &mesh, 1.5, 1200.0);
    let trace: Vec<Value> = serde_json::from_str(&std::fs::read_to_string(out.join("trace.json")).unwrap()).unwrap();
    let first = trace.first().unwrap()["void_components"].as_u64().unwrap();
    assert_eq!(first, 2, "the neck separates two voids at the start");
    let changes: u64 = trace
        .iter()
        .filter(|r| r["accepted"].as_bool() == Some(true))
        .map(|r| r["reextractions"].as_u64().unwrap() + r["components_removed"].as_u64().unwrap())
        .sum();
    assert!(changes > 0, "the run changed the void's topology");
    assert!(intersect::self_intersections(&void).is_empty());
}

/// Sharp concave features, where a face between two vertices at the wall passes closer to
/// the outer surface than they do (the chord across the offset surface's cylinder around an
/// inward edge): an L-bracket, a block with a groove and a torus with a thin tube. The wall
/// holds on every face, by the independent sampler of `check_result`.
#[test]
fn wall_holds_on_faces_at_concave_features() {
    let dir = tempfile::tempdir().unwrap();
    let cases = [
        ("bracket", shapes::l_bracket(40.0), DVec3::new(6.0, 6.0, 8.0)),
        ("grooved", shapes::grooved_block(40.0), DVec3::new(20.0, 12.0, 5.0)),
        ("torus", shapes::torus(20.0, 6.0, 64, 24), DVec3::new(8.0, 4.0, -1.0)),
    ];
    for (name, mesh, target) in cases {
        let model = dir.path().join(format!("{name}.obj"));
        io::write_mesh(&model, &mesh).unwrap();
        let out = dir.path().join(name);
        let res = carve(&model, target, 1.5, &out);
        // Exit 0 or 5 (these targets may lie beyond reach): the result is written either way.
        assert!(matches!(res.status.code(), Some(0 | 5)), "{name}: {}", String::from_utf8_lossy(&res.stderr));
        let (report, _) = check_result(&out, &mesh, 1.5, 1200.0);
        let before = report["before"]["distance_to_target_mm"].as_f64().unwrap();
        let after = report["after"]["distance_to_target_mm"].as_f64().unwrap();
        assert!(after < before, "{name}: moved from {before} to {after} mm of the target");
    }
}

/// The real meshes when ../shared/meshes is present (skipped otherwise): spot (genus 0) and
/// fertility (genus 4), a target inside each; at least half-way, walls ≥ 0.99 m, the report's
/// mass properties equal to an independent recomputation.
#[test]
fn carve_real_meshes_when_present() {
    let shared = Path::new(env!("CARGO_MANIFEST_DIR")).join("../shared/meshes");
    if !shared.exists() {
        eprintln!("skipped: {} is absent", shared.display());
        return;
    }
    let dir = tempfile::tempdir().unwrap();
    for (name, target) in [("spot", DVec3::new(0.0, 10.0, 35.0)), ("fertility", DVec3::new(0.0, 0.0, 18.0))] {
        let model = shared.join(format!("{name}.obj"));
        let mesh = io::read_mesh(&model).unwrap();
        let out = dir.path().join(name);
        let res = carve(&model, target, 1.5, &out);
        assert_status_matches_goal(&res, &out, name);
        let (report, _) = check_result(&out, &mesh, 1.5, 1200.0);
        let before = report["before"]["distance_to_target_mm"].as_f64().unwrap();
        let after = report["after"]["distance_to_target_mm"].as_f64().unwrap();
        eprintln!(
            "{name}: {before:.3} mm → {after:.4} mm from the target, {:.1} s",
            report["seconds_total"].as_f64().unwrap()
        );
        assert!(after <= 0.5 * before, "{name}: moved from {before} to {after} mm of the target");
    }
}

/// The wall on the shared meshes when ../shared/meshes is present (skipped otherwise), for
/// each application at the default resolution: float, stand and spin results keep the wall
/// on every face by the independent sampler, and their report equals the files.
#[test]
fn applications_keep_the_wall_on_real_meshes_when_present() {
    let shared = Path::new(env!("CARGO_MANIFEST_DIR")).join("../shared/meshes");
    if !shared.exists() {
        eprintln!("skipped: {} is absent", shared.display());
        return;
    }
    let dir = tempfile::tempdir().unwrap();
    let cases: [(&str, &[&str], f64); 5] = [
        ("blub", &["float", "--draft", "30"], 1.0),
        ("bunny", &["stand"], 1.5),
        ("armadillo", &["stand"], 1.5),
        ("teapot", &["stand"], 1.0),
        ("elephant", &["spin", "--up=0,1,0"], 1.0),
    ];
    for (name, args, thickness) in cases {
        let model = shared.join(format!("{name}.obj"));
        let out = dir.path().join(name);
        let res = keel()
            .args(&args[..1])
            .arg(&model)
            .args(&args[1..])
            .args(["--thickness", &thickness.to_string(), "--quiet", "--out"])
            .arg(&out)
            .output()
            .unwrap();
        // Exit 0, or 5 when the goal is missed (the elephant's tip, the armadillo's target;
        // the teapot's flat base is no top, and `keel spin` refuses it before carving):
        // the wall is promised either way.
        assert!(matches!(res.status.code(), Some(0 | 5)), "{name}: {}", String::from_utf8_lossy(&res.stderr));
        // --up turns the model: compare with the outer surface as written.
        let input = if args.iter().any(|a| a.starts_with("--up")) {
            io::read_mesh(&out.join("outer.obj")).unwrap()
        } else {
            io::read_mesh(&model).unwrap()
        };
        let (report, _) = check_result(&out, &input, thickness, 1200.0);
        eprintln!(
            "{name} {}: wall {:.5} mm (m = {thickness}), {:.1} s",
            args[0],
            report["min_wall_mm"].as_f64().unwrap(),
            report["seconds_total"].as_f64().unwrap()
        );
    }
}

/// The smoothness energy of Eqs. 23-24: with a positive weight the carved void is smoother
/// (lower |Lx|² per vertex) than without, and the centre of mass still moves most of the way.
#[test]
fn smoothness_weight_smooths_the_void() {
    let dir = tempfile::tempdir().unwrap();
    let mesh = shapes::ellipsoid(DVec3::new(35.0, 25.0, 20.0), 4);
    let model = dir.path().join("e.obj");
    io::write_mesh(&model, &mesh).unwrap();
    let target = "5,-3,2";
    let mut energy = Vec::new();
    for w in ["0", "0.05"] {
        let out = dir.path().join(format!("w{w}"));
        let res = keel()
            .arg("carve")
            .arg(&model)
            .args(["--target-com", target, "--smooth", w, "--void-vertices", "1500", "--quiet", "--out"])
            .arg(&out)
            .output()
            .unwrap();
        assert_status_matches_goal(&res, &out, w);
        let void = io::read_mesh(&out.join("interior.obj")).unwrap();
        let e = keel::carve::weights::smoothness_energy(&void) / void.vertex_count() as f64;
        let report: Value = serde_json::from_str(&std::fs::read_to_string(out.join("report.json")).unwrap()).unwrap();
        let (b, a) = (
            report["before"]["distance_to_target_mm"].as_f64().unwrap(),
            report["after"]["distance_to_target_mm"].as_f64().unwrap(),
        );
        eprintln!("w = {w}: |Lx|²/n = {e:.5} mm², target {b:.3} → {a:.4} mm");
        assert!(a < 0.5 * b);
        energy.push(e);
    }
    assert!(energy[1] < 0.9 * energy[0], "smoothing lowered |Lx|² per vertex: {energy:?}");
}

/// The parallel parts (distance queries, wall passes, sag margins, narrow-band distances)
/// gather their results in a fixed order: a carving with topology changes comes out
/// bit for bit the same on one thread and on two.
#[test]
fn results_do_not_depend_on_the_thread_count() {
    let mesh = shapes::dumbbell(18.0, 1.2, 6.0, 48);
    let target = DVec3::new(0.0, 0.0, 0.8 * mesh.bbox().max.z);
    let opts = keel::apps::CarveOptions { void_vertices: 1500, ..Default::default() };
    let run = |threads: usize| {
        let pool = rayon::ThreadPoolBuilder::new().num_threads(threads).build().unwrap();
        pool.install(|| keel::apps::carve_to_point(&mesh, target, &opts).unwrap())
    };
    let (one, two) = (run(1), run(2));
    let iterations = |o: &keel::apps::CarveOutcome| o.steps.iter().map(|s| s.iterations).collect::<Vec<_>>();
    assert_eq!(iterations(&one), iterations(&two));
    let changes: usize = one.trace.iter().map(|r| r.reextractions).sum();
    eprintln!("1 and 2 threads: iterations {:?}, {changes} re-extractions", iterations(&one));
    assert!(changes > 0, "the run should change the void's topology");
    assert_eq!(one.void.triangles, two.void.triangles);
    assert!(one.void.positions.iter().zip(&two.void.positions).all(|(a, b)| a.to_array() == b.to_array()));
    assert_eq!(one.void.positions.len(), two.void.positions.len());
}

/// An attempt refused before its advance (J rising at the moments its LP's step gives to
/// first order) is one the advance would have rejected: with and without the screen, the
/// same iterations are accepted with the same J and the same void, and each screened attempt
/// stands for one rejected advance. The centre of mass is driven onto a point, a quadratic
/// J whose minimum the LP's full steps cross. Holds are off: they come from rejected
/// advances' topology changes, which the screen does not make.
#[test]
fn screened_attempts_are_the_ones_the_advance_would_reject() {
    let mesh = shapes::dumbbell(18.0, 1.2, 6.0, 48);
    let target = DVec3::new(0.0, 0.0, 0.8 * mesh.bbox().max.z);
    let run = |screen: bool| {
        let mut opts = keel::apps::CarveOptions { void_vertices: 1200, ..Default::default() };
        opts.optimizer.screen_steps = screen;
        opts.optimizer.hold_changes = false;
        keel::apps::carve_to_point(&mesh, target, &opts).unwrap()
    };
    let (on, off) = (run(true), run(false));
    let accepted = |o: &keel::apps::CarveOutcome| {
        o.trace.iter().filter(|r| r.accepted).map(|r| (r.step.clone(), r.objective)).collect::<Vec<_>>()
    };
    let rejected = |o: &keel::apps::CarveOutcome| o.trace.iter().filter(|r| !r.accepted).count();
    let screened: usize = on.steps.iter().map(|s| s.screened).sum();
    eprintln!(
        "screened {screened}; rejected advances {} with the screen, {} without; {} accepted",
        rejected(&on),
        rejected(&off),
        accepted(&on).len()
    );
    assert!(screened >= 2, "the run should cross J's minimum: {screened} screened");
    assert_eq!(off.steps.iter().map(|s| s.screened).sum::<usize>(), 0);
    assert_eq!(accepted(&on), accepted(&off));
    assert_eq!(rejected(&on) + screened, rejected(&off));
    assert_eq!(on.void.triangles, off.void.triangles);
    assert!(on.void.positions.iter().zip(&off.void.positions).all(|(a, b)| a.to_array() == b.to_array()));
}

/// Step 1 of the stand (the centre of mass over a target) aimed at its target
/// (`OptimizerOptions::aim_steps`) against the paper's steepest descent in the step box, on a
/// 60 × 40 × 30 mm box whose target is 2.2 mm off its centre: aimed, the step ends nearer the
/// target in fewer iterations (when written: the paper's step 8 iterations and 0.058 mm off,
/// the aimed one 5 and 0.0033 mm), and it ends because its model can no longer tell progress
/// from the re-meshing's noise. The distance is measured on the carved solid's moments.
#[test]
fn an_aimed_step_ends_nearer_its_target_in_fewer_iterations() {
    use keel::carve::{objectives, Carver, Keep, OptimizerOptions, Step};
    let outer = shapes::cuboid(DVec3::new(-32.0, -21.0, 0.0), DVec3::new(28.0, 19.0, 30.0));
    let keep = |name: &str, a: usize| Keep { name: name.into(), quantity: objectives::com_component(a), target: 0.0 };
    let step = Step {
        name: "com over target".into(),
        objective: objectives::com_to_vertical(0.0, 0.0),
        keep: vec![],
        goal: Some(0.5e-8),
        scale: 0.0,
        reach: vec![keep("com x", 0), keep("com y", 1)],
    };
    let run = |aim_steps: bool| {
        let params = TrackParams { min_wall: 1.5, target_edge: 2.5, ..TrackParams::default() };
        let opts = OptimizerOptions { aim_steps, ..OptimizerOptions::default() };
        let mut carver = Carver::new(&outer, params, opts).unwrap();
        let summary = carver.run_step(&step).unwrap();
        let c = carver.solid().centroid();
        (summary, c.x.hypot(c.y))
    };
    let (plain, plain_off) = run(false);
    let (aimed, aimed_off) = run(true);
    eprintln!(
        "plain: {} iterations, {plain_off:.3e} mm off ({:?}); aimed: {} iterations, {aimed_off:.3e} mm off ({:?})",
        plain.iterations, plain.stop, aimed.iterations, aimed.stop
    );
    assert!(aimed.iterations < plain.iterations, "aimed {} against {} iterations", aimed.iterations, plain.iterations);
    assert!(aimed_off <= plain_off, "aimed {aimed_off} mm against {plain_off} mm off the target");
    assert_eq!(aimed.stop, keel::carve::optimize::StopReason::AtNoise);
}

/// `Carver::start_deeper` on a 60 × 40 × 30 mm box with a 1.5 mm wall. A target between the
/// initial void's volume and 0 gives a void within 1 % of it, as deep as its volume allows:
/// a void whose every point is farther than d from the box lies inside the box offset by d,
/// so with the volume it has its wall is at most the d whose offset box holds that volume
/// (closed form); the box offset being convex, the wall is its vertices' least distance to
/// the box's planes, exactly. The offset it is made from puts it deeper than
/// three quarters of the way from the initial wall to d (first-order fast sweeping rounds
/// the offset's edges, which moves its faces outward a little). A target at or above the
/// current volume, or 0, leaves the void as it was; after a step it is refused.
#[test]
fn a_deeper_start_is_nearer_its_volume_and_refused_where_it_cannot_help() {
    use keel::carve::{objectives, Carver, OptimizerOptions, Step};
    let (a, b, c, m) = (60.0, 40.0, 30.0, 1.5);
    let outer = shapes::cuboid(DVec3::ZERO, DVec3::new(a, b, c));
    let params = TrackParams { min_wall: m, target_edge: 2.5, ..TrackParams::default() };
    let mut carver = Carver::new(&outer, params, OptimizerOptions::default()).unwrap();
    let v0 = carver.void().signed_volume();
    let offset_box = |d: f64| (a - 2.0 * d) * (b - 2.0 * d) * (c - 2.0 * d);
    assert!((v0 - offset_box(m)).abs() < 0.02 * v0, "initial void {v0} against {}", offset_box(m));
    for refused in [v0, 2.0 * v0, 0.0] {
        assert!(!carver.start_deeper(refused), "target {refused}");
        assert_eq!(carver.void().signed_volume(), v0);
    }
    let want = 0.5 * v0;
    assert!(carver.start_deeper(want));
    let v = carver.void().signed_volume();
    assert!(((v - want) / want).abs() < 0.01, "deeper void {v} against {want}");
    // The depth whose offset box holds the volume the void has.
    let (mut lo, mut hi) = (0.0f64, 0.5 * c);
    for _ in 0..60 {
        let mid = 0.5 * (lo + hi);
        if offset_box(mid) > v {
            lo = mid
        } else {
            hi = mid
        }
    }
    let wall = carver
        .void()
        .positions
        .iter()
        .map(|p| p.x.min(a - p.x).min(p.y).min(b - p.y).min(p.z).min(c - p.z))
        .fold(f64::INFINITY, f64::min);
    eprintln!("deeper void: {v:.0} mm³ (target {want:.0}), wall {wall:.3} mm, its box offset {lo:.3} mm");
    assert!(wall <= lo, "wall {wall} mm deeper than the box offset {lo} mm that holds its volume");
    assert!(wall > m + 0.75 * (lo - m), "wall {wall} mm against the box offset's {lo} mm");
    // After a step the offset would be scaled by the wrong volume: refused.
    let solid = carver.solid().volume();
    let step = Step {
        name: "volume".into(),
        objective: objectives::volume_to(1.02 * solid),
        keep: vec![],
        goal: Some(0.5 * (1e-6 * solid).powi(2)),
        scale: 0.0,
        reach: vec![],
    };
    carver.run_step(&step).unwrap();
    let after = carver.void().signed_volume();
    assert!(!carver.start_deeper(0.5 * after));
    assert_eq!(carver.void().signed_volume(), after);
}

/// The polish grows its box where its LP is relaxed (the rows out of the box's reach): on a
/// 60 × 40 × 30 mm box with a 1.5 mm wall, the centre of mass asked 0.6 mm along x is far more
/// than moves of u0/8 (the polish's first box) bring it, to first order: the void's +x face,
/// 37 × 27 mm at 28.5 mm from the centre, moved in by t shifts it 999 · 28.5 t / V, about
/// 1.9 t, and its −x face lies at the wall. Grown to u0 the box holds most of the correction:
/// the polish meets the target, measured on the carved solid's moments, within 1e-6 mm in at
/// most 4 kept rounds (3 when written; a polish that halves its box instead kept 8, each a
/// relaxed LP's closest step).
#[test]
fn a_polish_too_short_for_its_rows_grows_its_box() {
    use keel::carve::{objectives, Carver, Keep, OptimizerOptions, Step};
    let outer = shapes::cuboid(DVec3::new(-30.0, -20.0, -15.0), DVec3::new(30.0, 20.0, 15.0));
    let params = TrackParams { min_wall: 1.5, target_edge: 2.5, ..TrackParams::default() };
    let mut carver = Carver::new(&outer, params, OptimizerOptions::default()).unwrap();
    let u0 = carver.initial_step();
    let c0 = carver.solid().centroid();
    let v = carver.solid().volume();
    let target = c0.x + 0.6;
    // The first-order reach of the +x face alone at u0/8 is well short of the 0.6 mm asked.
    assert!(999.0 * 28.5 * (u0 / 8.0) / v < 0.1, "u0 = {u0}, V = {v}");
    let keep =
        |name: &str, a: usize, t: f64| Keep { name: name.into(), quantity: objectives::com_component(a), target: t };
    let step = Step {
        name: "polish".into(),
        objective: objectives::com_height(),
        keep: vec![keep("com x", 0, target), keep("com y", 1, c0.y)],
        goal: None,
        scale: 0.0,
        reach: vec![],
    };
    let kept = carver.polish(&step, 16).unwrap();
    let c = carver.solid().centroid();
    eprintln!("polish: {kept} rounds kept, com x {:.3e} mm off, com y {:.3e} mm off", c.x - target, c.y - c0.y);
    assert!((c.x - target).abs() < 1e-6 && (c.y - c0.y).abs() < 1e-6, "com {c} against x = {target}");
    assert!(kept <= 4, "{kept} rounds");
}
