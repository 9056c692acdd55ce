use super::*;
use crate::mesh::grid::Grid;
use crate::mesh::isosurface::{marching_cubes, marching_tetrahedra};
use crate::mesh::Aabb;
use std::time::Instant;

/// Times the full remeshing of the raw extraction `iso` (6 rounds at target `l`), then of one
/// more round on the result, 20 times (what an advance costs); prints both.
fn time_full_then_one_round(name: &str, iso: &TriMesh, l: f64) {
    let t = Instant::now();
    let (m, st) = remesh(iso, &RemeshOptions { iterations: 6, ..RemeshOptions::new(l) }).unwrap();
    let full = t.elapsed().as_secs_f64() * 1e3;
    eprintln!("full, {name}: {} -> {} vertices in {full:.1} ms, {st:?}", iso.positions.len(), m.positions.len());
    let t = Instant::now();
    let reps = 20;
    for _ in 0..reps {
        let _ = remesh(&m, &RemeshOptions { iterations: 1, ..RemeshOptions::new(l) }).unwrap();
    }
    let round = t.elapsed().as_secs_f64() * 1e3 / reps as f64;
    eprintln!("one round at {} vertices: {round:.2} ms", m.positions.len());
}

/// Timing of the remesher on a raw extraction of a sphere of radius 48.5 at h = 1.24
/// (marching tetrahedra: about 80 000 vertices; marching cubes: about a third) down to
/// L = 2.47 (about 5 000), then of one more round on the result (what an advance costs);
/// then of the same on two balls of radius 24 a third of L apart, whose facing sides the
/// intersection guard checks.
#[test]
#[ignore]
fn remesh_speed() {
    let r = 48.5;
    let grid = Grid::covering(Aabb { min: DVec3::splat(-r), max: DVec3::splat(r) }, 1.237, 2).unwrap();
    let vals: Vec<f64> = (0..grid.len()).map(|i| r - grid.point_of(i).length()).collect();
    let l = 2.474;
    time_full_then_one_round("sphere from marching tetrahedra", &marching_tetrahedra(&grid, &vals).unwrap(), l);
    time_full_then_one_round("sphere from marching cubes", &marching_cubes(&grid, &vals).unwrap(), l);
    let gap = l / 3.0;
    let c = 24.0 + 0.5 * gap;
    let grid =
        Grid::covering(Aabb { min: DVec3::new(-2.0 * c, -c, -c), max: DVec3::new(2.0 * c, c, c) }, 1.237, 2).unwrap();
    let vals: Vec<f64> = (0..grid.len())
        .map(|i| {
            let p = grid.point_of(i);
            let d = |x: f64| 24.0 - (p - DVec3::new(x, 0.0, 0.0)).length();
            d(-c).max(d(c))
        })
        .collect();
    let name = format!("two balls {gap:.2} apart from marching cubes");
    time_full_then_one_round(&name, &marching_cubes(&grid, &vals).unwrap(), l);
}
