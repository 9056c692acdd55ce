//! One `Tracker::advance` and one LP solve (Eq. 17) at three void sizes (about 1 000, 4 000
//! and 16 000 vertices) on the built-in ellipsoid, so that a regression shows as a ratio
//! against an earlier run. Run with `cargo bench --bench track`.

use criterion::{criterion_group, criterion_main, BenchmarkId, Criterion, SamplingMode};
use keel::apps::edge_length_for;
use keel::carve::lp::{solve, LpBackend, Row, RowKind};
use keel::mesh::TriMesh;
use keel::track::{TrackParams, Tracker};
use std::hint::black_box;
use std::time::Duration;

const SIZES: [usize; 3] = [1000, 4000, 16000];
const WALL: f64 = 1.5;

/// The outer surface, a tracker whose edge length gives about `n` void vertices, and its
/// initial void (the outer surface offset inward by the wall).
fn setup(n: usize) -> (Tracker, TriMesh) {
    let outer = keel::mesh::shapes::by_name("ellipsoid", 100.0, 5).expect("built-in ellipsoid");
    let params =
        TrackParams { min_wall: WALL, target_edge: edge_length_for(outer.area(), n), ..TrackParams::default() };
    let tracker = Tracker::new(&outer, params).expect("tracker");
    let void = tracker.initial_void().expect("initial void");
    (tracker, void)
}

/// A smooth normal velocity (mm): the void shrinks by 0.05-0.15 mm, more at one end, as an
/// iteration moving the centre of mass would move it.
fn velocity(void: &TriMesh) -> Vec<f64> {
    void.positions.iter().map(|p| -0.1 - 0.05 * (p.x / 25.0).sin()).collect()
}

/// Deterministic pseudo-random numbers in [-0.5, 0.5).
fn noise(seed: u64, n: usize) -> Vec<f64> {
    let mut s = seed;
    (0..n)
        .map(|_| {
            s = s.wrapping_mul(6364136223846793005).wrapping_add(1442695040888963407);
            ((s >> 11) as f64) / ((1u64 << 53) as f64) - 0.5
        })
        .collect()
}

/// A group with few samples and a short measurement: each of its runs takes up to a second.
fn group<'a>(c: &'a mut Criterion, name: &str) -> criterion::BenchmarkGroup<'a, criterion::measurement::WallTime> {
    let mut g = c.benchmark_group(name);
    g.sample_size(10)
        .sampling_mode(SamplingMode::Flat)
        .warm_up_time(Duration::from_secs(1))
        .measurement_time(Duration::from_secs(4));
    g
}

fn bench_track(c: &mut Criterion) {
    let setups: Vec<(Tracker, TriMesh)> = SIZES.iter().map(|&n| setup(n)).collect();
    let mut g = group(c, "advance");
    for (tracker, void) in &setups {
        let v = velocity(void);
        g.bench_with_input(BenchmarkId::new("ellipsoid", void.vertex_count()), void, |b, void| {
            b.iter(|| tracker.advance(black_box(void), black_box(&v)).expect("advance"))
        });
    }
    g.finish();

    // The LP of one iteration with three kept equalities (as spin's and stand's last steps):
    // one variable per void vertex, a step box of ±0.2 mm.
    let mut g = group(c, "lp");
    for (_, void) in &setups {
        let m = void.vertex_count();
        let cost = noise(1, m);
        let (lo, hi) = (vec![-0.2; m], vec![0.2; m]);
        let rows: Vec<Row> = (0..3u64)
            .map(|k| Row {
                coeffs: noise(10 + k, m).iter().map(|x| 1.0 + x).collect(),
                rhs: 0.01 * (k as f64 - 1.0),
                kind: RowKind::Equal,
            })
            .collect();
        g.bench_with_input(BenchmarkId::new("microlp", m), &m, |b, _| {
            b.iter(|| solve(black_box(&cost), &lo, &hi, &rows, LpBackend::MicroLp, None).expect("solve"))
        });
    }
    g.finish();
}

criterion_group!(benches, bench_track);
criterion_main!(benches);
