use super::*;
use crate::mesh::Aabb;
use std::time::Instant;

/// Timing of the remesher on a raw marching-tetrahedra sphere of radius 48.5 at
/// h = 1.24 (about 80 000 vertices) down to L = 2.47 (about 5 000), then of one
/// more round on the result (what an advance costs).
#[test]
#[ignore]
fn remesh_speed() {
    let r = 48.5;
    let iso = crate::mesh::isosurface::isosurface(Aabb { min: DVec3::splat(-r), max: DVec3::splat(r) }, 1.237, |p| {
        r - p.length()
    })
    .unwrap();
    let l = 2.474;
    let t = Instant::now();
    let (m, st) = remesh(&iso, &RemeshOptions { iterations: 6, ..RemeshOptions::new(l) }).unwrap();
    eprintln!(
        "full: {} -> {} vertices in {:.1} ms, {st:?}",
        iso.positions.len(),
        m.positions.len(),
        t.elapsed().as_secs_f64() * 1e3
    );
    let t = Instant::now();
    let reps = 20;
    for _ in 0..reps {
        let _ = remesh(&m, &RemeshOptions { iterations: 1, ..RemeshOptions::new(l) }).unwrap();
    }
    eprintln!("one round at {} vertices: {:.2} ms", m.positions.len(), t.elapsed().as_secs_f64() * 1e3 / reps as f64);
}
