use super::*;
use crate::mesh::shapes;

/// A wanted normal velocity clipped by the linearised wall constraint φ + (∇φ·n) v ≥ m (Eq. 22).
pub(super) fn clip_to_wall(want: f64, phi: f64, gn: f64, m: f64) -> f64 {
    if gn < -1e-9 {
        want.min((phi - m) / -gn)
    } else {
        want
    }
}

/// Bang-bang normal velocities like an LP's (±u in sectors that drift, clipped by
/// the linearised wall constraint, Eq. 22) on the initial void of a non-convex
/// genus-1 model: the invariants hold after every step, whatever topology
/// changes the shrinking slabs force.
#[test]
fn bang_bang_on_a_torus() {
    // Tube radius 5: the void is a tube of radius 3.5 that the shrinking slabs
    // (0.35 mm per step) pinch through within the 15 steps.
    let outer = shapes::torus(30.0, 5.0, 120, 30);
    let params = TrackParams { min_wall: 1.5, target_edge: 1.5, ..Default::default() };
    let tr = Tracker::new(&outer, params.clone()).unwrap();
    let mut void = tr.initial_void().unwrap();
    tr.check_invariants(&void).unwrap();
    let u: f64 = 0.35;
    let mut reext = 0;
    for step in 0..15 {
        let walls = tr.outer().wall_all(&void.positions);
        let n = void.vertex_normals();
        let v: Vec<f64> = void
            .positions
            .iter()
            .zip(&walls)
            .zip(&n)
            .map(|((p, w), n)| {
                // Three sectors shrink, three grow (until the wall stops them), with a
                // slow drift and a ripple across the tube.
                let a = 3.0 * p.y.atan2(p.x) + 0.05 * step as f64 + 0.3 * (p.z / 2.0).sin();
                let want = if a.sin() > 0.2 { -u } else { u };
                clip_to_wall(want, w.phi, w.grad.dot(*n), params.min_wall)
            })
            .collect();
        let (next, st) = tr.advance(&void, &v).unwrap();
        void = next;
        reext += st.reextractions;
        if let Err(e) = tr.check_invariants(&void) {
            panic!("step {step}: {e}");
        }
    }
    let comps = topology::components(&void).len();
    eprintln!(
        "bang-bang torus: {} vertices, {comps} components at the end, {reext} re-extractions",
        void.positions.len()
    );
    assert!(reext > 0 && comps > 1, "the test should exercise topology changes");
}
