//! Timings on realistic sizes (run with `cargo test --release --lib track::bench -- --ignored --nocapture`).

use super::*;
use crate::mesh::shapes;

/// A benchmark mesh, if present.
fn read_obj(path: &str) -> Option<TriMesh> {
    crate::mesh::io::read_mesh(std::path::Path::new(path)).ok()
}

fn run(name: &str, outer: &TriMesh, steps: usize) {
    let d = outer.bbox().diagonal();
    let params = TrackParams::for_model(d, 1.5);
    let t = Instant::now();
    let tr = Tracker::new(outer, params.clone()).unwrap();
    let build = ms(t);
    let (mut void, st) = tr.initial_void_with_stats().unwrap();
    let rep = tr.check_invariants(&void).unwrap();
    eprintln!(
        "{name}: D = {d:.1} mm, L = {:.3} mm, grid {:?} (h = {:.3}), tracker build {build:.0} ms; initial void {} vertices, {} components, \
         {:.0} ms (extract {:.0}, remesh {:.0}, wall {:.1}, collisions {:.1}, {} re-extractions)",
        params.target_edge,
        tr.grid.n,
        tr.h(),
        rep.vertices,
        rep.component_volumes.len(),
        st.total_ms,
        st.reextract_ms,
        st.remesh_ms,
        st.wall_ms,
        st.collision_ms,
        st.reextractions
    );
    let u = d / 500.0;
    let mut sum = AdvanceStats::default();
    for step in 0..steps {
        // Bang-bang pattern like an LP solution: ±u in slabs, clipped by Eq. 22.
        let walls = tr.outer().wall_all(&void.positions);
        let n = void.vertex_normals();
        let v: Vec<f64> = void
            .positions
            .iter()
            .zip(&walls)
            .zip(&n)
            .map(|((p, w), n)| {
                let want = if ((p.x + p.z) / 12.0 + step as f64 * 0.1).sin() > 0.0 { u } else { -u };
                super::stress::clip_to_wall(want, w.phi, w.grad.dot(*n), params.min_wall)
            })
            .collect();
        let (next, st) = tr.advance(&void, &v).unwrap();
        void = next;
        if let Err(e) = tr.check_invariants(&void) {
            panic!("{name} step {step}: {e}");
        }
        sum.remesh_ms += st.remesh_ms;
        sum.wall_ms += st.wall_ms;
        sum.collision_ms += st.collision_ms;
        sum.reextract_ms += st.reextract_ms;
        sum.total_ms += st.total_ms;
        sum.reextractions += st.reextractions;
        sum.vertices += st.vertices;
        if st.reextractions > 0 {
            eprintln!(
                "  step {step}: {} re-extraction(s), {} contacts, volume change {:+.2} mm³ ({:+.4} % of the void), {:.0} ms",
                st.reextractions,
                st.collisions,
                st.reextraction_volume_change,
                100.0 * st.reextraction_volume_change / void.signed_volume(),
                st.total_ms
            );
        }
    }
    let k = steps as f64;
    eprintln!(
        "{name}: advance mean over {steps} steps at {:.0} vertices: total {:.1} ms (remesh {:.1}, wall {:.1}, collisions {:.1}, \
         re-extraction {:.1}), {} re-extractions",
        sum.vertices as f64 / k,
        sum.total_ms / k,
        sum.remesh_ms / k,
        sum.wall_ms / k,
        sum.collision_ms / k,
        sum.reextract_ms / k,
        sum.reextractions
    );
    // One forced global re-extraction + remesh at this size.
    let t = Instant::now();
    let iso = tr.reextract(&void, &[]).unwrap();
    let t_ex = ms(t);
    let mut st = AdvanceStats::default();
    let t = Instant::now();
    let mut re = tr.remesh_full(&iso, &mut st).unwrap();
    let v_raw = re.signed_volume();
    tr.snap_away_from(&mut re, &void, &[], 3.0 * tr.h());
    let v_snap = re.signed_volume();
    tr.enforce_wall(&mut re, &mut st).unwrap();
    eprintln!(
        "  volume: raw {v_raw:.1}, snapped {v_snap:.1}, walled {:.1}, contacts after: {}",
        re.signed_volume(),
        tr.contacts(&re, &mut AdvanceStats::default()).unwrap().len()
    );
    eprintln!(
        "{name}: global re-extraction {t_ex:.0} ms ({} raw vertices), remesh {:.0} ms -> {} vertices, volume {:.1} -> {:.1} mm³",
        iso.positions.len(),
        ms(t),
        re.positions.len(),
        void.signed_volume(),
        re.signed_volume()
    );
}

/// The remeshing of one raw extraction of the teapot's initial void and its
/// parts, best of five (run with `cargo test --release --lib track::bench::raw_remesh -- --ignored --nocapture`).
#[test]
#[ignore]
fn raw_remesh() {
    let Some(outer) = read_obj(concat!(env!("CARGO_MANIFEST_DIR"), "/../shared/meshes/teapot.obj")) else { return };
    let tr = Tracker::new(&outer, TrackParams::for_model(outer.bbox().diagonal(), 1.5)).unwrap();
    let void = tr.initial_void().unwrap();
    let iso = tr.reextract(&void, &[]).unwrap();
    let best = |f: &mut dyn FnMut()| {
        (0..5)
            .map(|_| {
                let t = Instant::now();
                f();
                ms(t)
            })
            .fold(f64::INFINITY, f64::min)
    };
    let l = tr.params.target_edge;
    let n = iso.vertex_normals();
    let t_thin = best(&mut || {
        collide::near_other_parts(&iso, &n, 0.75 * l);
    });
    let t_build = best(&mut || {
        remesh(&iso, &RemeshOptions { iterations: 0, ..RemeshOptions::new(l) }).unwrap();
    });
    let t_one = best(&mut || {
        remesh(&iso, &RemeshOptions { iterations: 1, ..RemeshOptions::new(l) }).unwrap();
    });
    let mut out = TriMesh::default();
    let t_full = best(&mut || {
        out = tr.remesh_full(&iso, &mut AdvanceStats::default()).unwrap();
    });
    let t_adv = best(&mut || {
        remesh(&void, &RemeshOptions { iterations: 1, ..RemeshOptions::new(l) }).unwrap();
    });
    let t_detect = best(&mut || {
        tr.contacts(&void, &mut AdvanceStats::default()).unwrap();
    });
    let t_wall = best(&mut || {
        let mut m = void.clone();
        tr.enforce_wall(&mut m, &mut AdvanceStats::default()).unwrap();
    });
    let t_ex = best(&mut || {
        tr.reextract(&void, &[]).unwrap();
    });
    let vn = void.vertex_normals();
    let t_vthin = best(&mut || {
        collide::near_other_parts(&void, &vn, 0.75 * l);
    });
    let t_vbuild = best(&mut || {
        remesh(&void, &RemeshOptions { iterations: 0, ..RemeshOptions::new(l) }).unwrap();
    });
    let t_det = best(&mut || {
        collide::detect(&void, &vn, 0.02 * l, 100_000, false);
    });
    let t_si = best(&mut || {
        intersect::self_intersections(&void);
    });
    let t_se = best(&mut || {
        remesh::short_edges(&void, 0.2 * l).unwrap();
    });
    let t_q = best(&mut || {
        tr.outer().wall_all(&void.positions);
    });
    let t_norm = best(&mut || {
        void.vertex_normals();
    });
    eprintln!(
        "at {} vertices: near_other_parts {t_vthin:.2}, build + split + components {t_vbuild:.2}, detect {t_det:.2}, \
         self_intersections {t_si:.2}, short_edges {t_se:.2}, wall queries (all) {t_q:.2}, normals {t_norm:.2} ms",
        void.positions.len()
    );
    eprintln!(
        "raw {} vertices -> {}: extraction {t_ex:.1} ms, remesh {t_full:.1} ms (near_other_parts {t_thin:.1}, \
         build + split + components {t_build:.1}, one round {t_one:.1}); at {} vertices: remesh round {t_adv:.1}, \
         contacts {t_detect:.1}, wall {t_wall:.1} ms",
        iso.positions.len(),
        out.positions.len(),
        void.positions.len()
    );
}

#[test]
#[ignore]
fn timings() {
    if std::env::var("KEEL_BENCH_ONLY").is_err() {
        run("sphere 100 mm", &shapes::icosphere(50.0, 5), 20);
    }
    let only = std::env::var("KEEL_BENCH_ONLY").ok();
    for name in ["spot", "bunny", "teapot", "fertility", "blub", "elephant", "armadillo"] {
        if only.as_deref().is_some_and(|o| o != name) {
            continue;
        }
        let path = format!("{}/../shared/meshes/{name}.obj", env!("CARGO_MANIFEST_DIR"));
        match read_obj(&path) {
            Some(m) => run(name, &m, 20),
            None => eprintln!("{path} absent: skipped"),
        }
    }
}
