use super::*;
use crate::mesh::shapes;
use std::f64::consts::PI;

fn assert_valid(tr: &Tracker, void: &TriMesh, what: &str) -> InvariantReport {
    match tr.check_invariants(void) {
        Ok(r) => r,
        Err(e) => panic!("{what}: invariants violated: {e}"),
    }
}

/// φ outside the outer surface is exact only within [`outside_band`]: the extraction of the
/// initial void reads no farther out, so it comes out as from φ exact within the whole band on
/// both sides, to the bit. Clamped at zero outside instead (too narrow a band where, as here,
/// the wall is thinner than a cell's diagonal), the extraction moves.
#[test]
fn the_band_outside_holds_all_the_initial_void_reads() {
    let outer = shapes::icosphere(12.0, 4);
    let params = TrackParams { min_wall: 0.5, target_edge: 2.0, ..Default::default() };
    let tr = Tracker::new(&outer, params).unwrap();
    let (m, h) = (tr.params.min_wall, tr.h());
    assert!(m < 3f64.sqrt() * h, "cells cut by the extraction reach outside");
    let full = grid::clamped_signed_distance(&tr.grid, &outer, tr.phi_band);
    let differ = tr.phi.iter().zip(&full).filter(|(a, b)| a != b).count();
    assert!(differ > 1000, "{differ} samples clamped outside");
    let ours = tr.offset_surface(&tr.phi, m).unwrap();
    let exact = tr.offset_surface(&full, m).unwrap();
    assert!(!ours.is_empty());
    assert_eq!(ours.triangles, exact.triangles);
    assert_eq!(ours.positions.len(), exact.positions.len());
    assert!(ours
        .positions
        .iter()
        .zip(&exact.positions)
        .all(|(a, b)| a.to_array().map(f64::to_bits) == b.to_array().map(f64::to_bits)));
    let at_zero: Vec<f64> = full.iter().map(|&v| v.max(0.0)).collect();
    let narrow = tr.offset_surface(&at_zero, m).unwrap();
    assert!(narrow.positions != exact.positions, "φ outside read by the extraction");
}

/// Initial void of a 40×30×20 box with m = 2: the box shrunk by 2, volume
/// 36·26·16 within 1 %, every vertex with φ in [m(1 − tol), m + h].
#[test]
fn initial_void_of_a_box() {
    let outer = shapes::subdivided_cuboid(DVec3::ZERO, DVec3::new(40.0, 30.0, 20.0), 4);
    let params = TrackParams { min_wall: 2.0, target_edge: 1.5, ..Default::default() };
    let tr = Tracker::new(&outer, params).unwrap();
    let (void, st) = tr.initial_void_with_stats().unwrap();
    let rep = assert_valid(&tr, &void, "box void");
    let exact = 36.0 * 26.0 * 16.0;
    let v = void.signed_volume();
    eprintln!(
        "box void: {} vertices, volume {v:.1} vs {exact} ({:+.3} %), {rep:?}, {st:?}",
        void.positions.len(),
        100.0 * (v - exact) / exact
    );
    assert!((v - exact).abs() / exact < 0.01);
    assert_eq!(rep.component_volumes.len(), 1);
    let h = tr.h();
    for w in tr.outer().wall_all(&void.positions) {
        assert!(w.phi >= 2.0 * (1.0 - 0.01) && w.phi <= 2.0 + h, "φ = {}", w.phi);
    }
}

/// Initial void of a sphere of radius 20 with m = 2: a sphere of radius 18.
#[test]
fn initial_void_of_a_sphere() {
    let outer = shapes::icosphere(20.0, 4);
    let tr = Tracker::new(&outer, TrackParams { min_wall: 2.0, target_edge: 1.5, ..Default::default() }).unwrap();
    let void = tr.initial_void().unwrap();
    let rep = assert_valid(&tr, &void, "sphere void");
    // The outer icosphere is itself inscribed in the sphere: compare with its
    // exact inward offset volume to first order (V_outer − m·A_outer + m²·...).
    let exact = 4.0 / 3.0 * PI * 18f64.powi(3) * outer.signed_volume() / (4.0 / 3.0 * PI * 20f64.powi(3));
    let v = void.signed_volume();
    eprintln!(
        "sphere void: {} vertices, volume {v:.1} vs {exact:.1} ({:+.3} %)",
        void.positions.len(),
        100.0 * (v - exact) / exact
    );
    assert!((v - exact).abs() / exact < 0.01);
    assert_eq!(rep.component_volumes.len(), 1);
    for p in &void.positions {
        assert!((p.length() - 18.0).abs() < 0.15, "radius {}", p.length());
    }
}

/// A deeper void of a sphere of radius 20 (m = 2, initial void of radius 18) holding the
/// volume of a sphere of radius 12 is that sphere: its volume within 1 % and every vertex
/// within 0.2 mm of radius 12, a wall of 8 mm; of a dumbbell, the offset separates the bulbs
/// (joined by a neck of radius 4.5 at m = 1) when the volume asked for is 15 % of the initial.
/// Volumes above the initial void's, or none, give no deeper void.
#[test]
fn deeper_void_is_the_offset_of_its_volume() {
    let outer = shapes::icosphere(20.0, 4);
    let tr = Tracker::new(&outer, TrackParams { min_wall: 2.0, target_edge: 1.5, ..Default::default() }).unwrap();
    let initial = tr.initial_void().unwrap();
    let want = 4.0 / 3.0 * PI * 12f64.powi(3) * outer.signed_volume() / (4.0 / 3.0 * PI * 20f64.powi(3));
    let void = tr.deeper_void(want, initial.signed_volume()).unwrap().expect("a deeper void");
    assert_valid(&tr, &void, "deeper sphere void");
    let v = void.signed_volume();
    let radii = void.positions.iter().map(|p| p.length());
    let (lo, hi) = radii.fold((f64::INFINITY, 0.0f64), |(lo, hi), r| (lo.min(r), hi.max(r)));
    eprintln!(
        "deeper sphere void: volume {v:.1} vs {want:.1} ({:+.3} %), radii {lo:.3}..{hi:.3}",
        100.0 * (v / want - 1.0)
    );
    assert!((v - want).abs() / want < 0.01, "volume {v} vs {want}");
    assert!(lo > 11.8 && hi < 12.2, "radii {lo}..{hi}");
    assert!(tr.deeper_void(1.5 * initial.signed_volume(), initial.signed_volume()).unwrap().is_none());
    assert!(tr.deeper_void(0.0, initial.signed_volume()).unwrap().is_none());

    let outer = shapes::dumbbell(10.0, 4.5, 6.0, 48);
    let tr = Tracker::new(&outer, TrackParams { min_wall: 1.0, target_edge: 1.5, ..Default::default() }).unwrap();
    let initial = tr.initial_void().unwrap();
    assert_eq!(assert_valid(&tr, &initial, "dumbbell void").component_volumes.len(), 1);
    let v0 = initial.signed_volume();
    let void = tr.deeper_void(0.15 * v0, v0).unwrap().expect("a deeper void");
    let rep = assert_valid(&tr, &void, "deeper dumbbell void");
    eprintln!("deeper dumbbell void: {:?} of {:.1} asked", rep.component_volumes, 0.15 * v0);
    assert_eq!(rep.component_volumes.len(), 2, "{rep:?}");
    assert!(
        (void.signed_volume() / (0.15 * v0) - 1.0).abs() < 0.03,
        "volume {} vs {}",
        void.signed_volume(),
        0.15 * v0
    );
}

/// A dumbbell whose neck is thinner than 2m gets one void per bulb.
#[test]
fn dumbbell_gets_two_voids() {
    // Bulbs of radius 10, neck radius 1.5 < m = 2.
    let outer = shapes::dumbbell(10.0, 1.5, 6.0, 48);
    let tr = Tracker::new(&outer, TrackParams { min_wall: 2.0, target_edge: 1.5, ..Default::default() }).unwrap();
    let void = tr.initial_void().unwrap();
    let rep = assert_valid(&tr, &void, "dumbbell void");
    assert_eq!(rep.component_volumes.len(), 2, "{rep:?}");
    let bulb = 4.0 / 3.0 * PI * 8f64.powi(3);
    for v in &rep.component_volumes {
        assert!(*v > 0.9 * bulb && *v < 1.02 * bulb, "component volume {v} vs {bulb}");
    }
}

/// A plate thinner than 2m has no room: Infeasible, with the numbers.
#[test]
fn thin_box_is_infeasible() {
    let outer = shapes::subdivided_cuboid(DVec3::ZERO, DVec3::new(40.0, 30.0, 3.5), 2);
    let tr = Tracker::new(&outer, TrackParams { min_wall: 2.0, target_edge: 1.5, ..Default::default() }).unwrap();
    match tr.initial_void() {
        Err(KeelError::Infeasible(msg)) => {
            eprintln!("{msg}");
            assert!(msg.contains("m + τ = 2.00 + "), "{msg}");
            assert!(msg.contains("3.5"), "{msg}");
        }
        other => panic!("expected Infeasible, got {other:?}"),
    }
}

/// Uniform inflation v = +0.2 mm of a sphere void of radius 15 inside a sphere of
/// radius 20 with m = 2: the radius grows by 0.2 per step until the wall at 18
/// stops it; invariants hold after every step.
#[test]
fn inflation_stops_at_the_wall() {
    let outer = shapes::icosphere(20.0, 4);
    let l = 1.5;
    let tr = Tracker::new(&outer, TrackParams { min_wall: 2.0, target_edge: l, ..Default::default() }).unwrap();
    let (mut void, _) = remesh(&shapes::icosphere(15.0, 3), &RemeshOptions::new(l)).unwrap();
    for step in 1..=20 {
        let v = vec![0.2; void.positions.len()];
        let (next, st) = tr.advance(&void, &v).unwrap();
        void = next;
        let rep = assert_valid(&tr, &void, &format!("inflation step {step}"));
        let r_mean = void.positions.iter().map(|p| p.length()).sum::<f64>() / void.positions.len() as f64;
        let expect = (15.0 + 0.2 * step as f64).min(18.0);
        assert!((r_mean - expect).abs() < 0.1, "step {step}: mean radius {r_mean} vs {expect}");
        if step == 20 {
            eprintln!("inflation: {rep:?} {st:?}");
            assert!(rep.min_phi >= 2.0 * 0.99);
        }
    }
}

/// Uniform shrink v = −0.2 mm keeps the invariants and the expected radius.
#[test]
fn shrink_keeps_invariants() {
    let outer = shapes::icosphere(20.0, 4);
    let l = 1.5;
    let tr = Tracker::new(&outer, TrackParams { min_wall: 2.0, target_edge: l, ..Default::default() }).unwrap();
    let mut void = tr.initial_void().unwrap();
    for step in 1..=15 {
        let v = vec![-0.2; void.positions.len()];
        void = tr.advance(&void, &v).unwrap().0;
        assert_valid(&tr, &void, &format!("shrink step {step}"));
        let r_mean = void.positions.iter().map(|p| p.length()).sum::<f64>() / void.positions.len() as f64;
        assert!((r_mean - (18.0 - 0.2 * step as f64)).abs() < 0.1, "step {step}: {r_mean}");
    }
}

/// Two sphere voids in a box moved toward each other (a rigid translation as a
/// normal velocity, v = u·n·d̂) merge into one component; invariants hold at every
/// step and the merged volume lies between one and two spheres (plus the bridge).
#[test]
fn two_voids_merge() {
    let outer = shapes::subdivided_cuboid(DVec3::new(-30.0, -15.0, -15.0), DVec3::new(30.0, 15.0, 15.0), 4);
    let l = 1.5;
    let tr = Tracker::new(&outer, TrackParams { min_wall: 2.0, target_edge: l, ..Default::default() }).unwrap();
    let (ball, _) = remesh(&shapes::icosphere(8.0, 3), &RemeshOptions::new(l)).unwrap();
    let mut void = ball.clone();
    void.translate(DVec3::new(-10.0, 0.0, 0.0));
    let mut right = ball.clone();
    right.translate(DVec3::new(10.0, 0.0, 0.0));
    void.append(&right);
    let sphere = ball.signed_volume();
    let mut merged_at = None;
    for step in 1..=14 {
        let n = void.vertex_normals();
        let v: Vec<f64> =
            void.positions.iter().zip(&n).map(|(p, n)| 0.3 * n.dot(DVec3::new(-p.x.signum(), 0.0, 0.0))).collect();
        let (next, st) = tr.advance(&void, &v).unwrap();
        void = next;
        let rep = assert_valid(&tr, &void, &format!("merge step {step}"));
        // The topology change is local: re-extraction, snapped back to the old
        // surface away from the contacts, changes the volume only by the bridge.
        let total_now: f64 = rep.component_volumes.iter().sum();
        assert!(st.reextraction_volume_change.abs() < 0.02 * total_now, "step {step}: {st:?}");
        if rep.component_volumes.len() == 1 && merged_at.is_none() {
            merged_at = Some(step);
            eprintln!("merged at step {step}: {rep:?} {st:?}");
        }
        let total: f64 = rep.component_volumes.iter().sum();
        // Both balls, each moved rigidly 0.3 mm a step toward the other: their union is two
        // balls less the lens where they overlap, π (4R + d)(2R − d)² / 12 at centre distance
        // d < 2R. Before the merge each ball gains a little (moving points along the normal
        // by u·(n·d) grows a sphere by O(R u²) per step) and the re-meshing loses a little;
        // the bridge the merge forms adds a few percent. Losing either ball, or a part of
        // one, falls below the lower bound.
        let (r, d) = ((0.75 * sphere / std::f64::consts::PI).cbrt(), 20.0 - 0.6 * step as f64);
        let lens = if d < 2.0 * r { std::f64::consts::PI * (4.0 * r + d) * (2.0 * r - d).powi(2) / 12.0 } else { 0.0 };
        let union = 2.0 * sphere - lens;
        assert!(total > 0.985 * union && total < 2.1 * sphere, "step {step}: volume {total}, the balls' union {union}");
    }
    let at = merged_at.expect("the voids never merged");
    // Gap 4 mm closed at 0.6 mm per step: contact near step 7.
    assert!((5..=8).contains(&at), "merged at step {at}");
}

/// A dumbbell-shaped void whose neck shrinks pinches into two components. Where an advance
/// changed the topology, the wall state it hands back (found by the wall pass after the
/// change) is the one measured afresh on the void it returns.
#[test]
fn neck_pinches_off() {
    let outer = shapes::subdivided_cuboid(DVec3::new(-15.0, -15.0, -5.0), DVec3::new(15.0, 15.0, 40.0), 4);
    let l = 1.0;
    let tr = Tracker::new(&outer, TrackParams { min_wall: 2.0, target_edge: l, ..Default::default() }).unwrap();
    let db = shapes::dumbbell(6.0, 2.0, 6.0, 48);
    let (mut void, _) = remesh(&db, &RemeshOptions::new(l)).unwrap();
    let bb = db.bbox();
    let zc = 0.5 * (bb.min.z + bb.max.z);
    let mut split_at = None;
    let mut changed = 0;
    for step in 1..=14 {
        // Shrink the neck region only, with a smooth profile.
        let v: Vec<f64> = void
            .positions
            .iter()
            .map(|p| {
                let t = ((p.z - zc) / 5.0).abs();
                if t < 1.0 {
                    -0.3 * (1.0 - t * t)
                } else {
                    0.0
                }
            })
            .collect();
        let reach = 2.0 + 0.6;
        let (next, st, state) = tr.advance_with_wall(&void, &v, Some(reach)).unwrap();
        if st.reextractions > 0 {
            let state = state.expect("a changed void's wall state");
            let fresh = tr.wall_state(&next, reach);
            assert_eq!(state.samples, fresh.samples, "step {step}: samples");
            assert_eq!(state.sags, fresh.sags, "step {step}: sags");
            changed += 1;
        }
        void = next;
        let rep = assert_valid(&tr, &void, &format!("pinch step {step}"));
        // Count the bulbs (a droplet left in the neck may linger a step or two
        // until it shrinks below the smallest component volume).
        let bulbs = rep.component_volumes.iter().filter(|&&v| v > 400.0).count();
        assert!((1..=2).contains(&bulbs), "step {step}: {:?}", rep.component_volumes);
        if bulbs == 2 && split_at.is_none() {
            split_at = Some(step);
            eprintln!("split at step {step}: {rep:?} {st:?}");
        }
    }
    let at = split_at.expect("the neck never pinched off");
    assert!(changed > 0, "no advance changed the topology");
    assert_eq!(tr.check_invariants(&void).unwrap().component_volumes.len(), 2);
    // Neck radius 2 shrinking at 0.3 per step closes near step 7.
    assert!((4..=9).contains(&at), "split at step {at}");
}

/// The wall state an advance hands back (found in its wall pass, for the next linearisation)
/// is the one measured afresh on the void it returns: the same samples at every vertex and
/// the same sags, also after the face pass lifted faces. In a torus the void's faces on the
/// inner side sag towards the wall (the offset surface is concave there seen from the void),
/// and inflation (on the side x > 0) pushes vertices and faces into it. Deflation on the
/// other side takes vertices beyond the state's reach, where it keeps only the grid's bound
/// of φ: checked against the exact φ, which must be above the reach there, with every face
/// of such a vertex one the exact test would not measure (so no sag), and the exact sample
/// everywhere else.
#[test]
fn advance_hands_back_the_wall_state_a_fresh_measure_finds() {
    let outer = shapes::torus(20.0, 8.0, 64, 24);
    let m = 1.5;
    let tr = Tracker::new(&outer, TrackParams { min_wall: m, target_edge: 1.5, ..Default::default() }).unwrap();
    let mut void = tr.initial_void().unwrap();
    let reach = m + 0.6;
    let (mut handed, mut sagging, mut lifted, mut bounded) = (0, 0, 0, 0);
    for step in 0..4 {
        let v: Vec<f64> = void.positions.iter().map(|p| -0.25 + 0.55 * (p.x / 4.0).tanh()).collect();
        let (next, st, state) = tr.advance_with_wall(&void, &v, Some(reach)).unwrap();
        if let Some(state) = state {
            let fresh = tr.wall_state(&next, reach);
            assert_eq!(state.samples, fresh.samples, "step {step}: samples");
            assert_eq!(state.sags, fresh.sags, "step {step}: sags");
            let exact = tr.outer().wall_all(&next.positions);
            let screened: Vec<bool> = state.samples.iter().map(|s| s.grad == DVec3::ZERO).collect();
            for (i, (s, e)) in state.samples.iter().zip(&exact).enumerate() {
                if screened[i] {
                    assert!(
                        s.phi <= e.phi && e.phi >= reach + 1e-3,
                        "step {step}, vertex {i}: bound {} exact {}",
                        s.phi,
                        e.phi
                    );
                    assert_eq!(state.sags[i], 0.0);
                } else {
                    assert!((s.phi - e.phi).abs() < 1e-12 && s.grad.distance(e.grad) < 1e-9, "step {step}, vertex {i}");
                }
            }
            for (t, ids) in next.triangles.iter().enumerate() {
                if ids.iter().any(|&i| screened[i as usize]) {
                    let lo = ids.iter().map(|&i| exact[i as usize].phi).fold(f64::INFINITY, f64::min);
                    assert!(lo - wall::reach_of_vertices(&next.corners(t)) >= reach, "step {step}, face {t}");
                }
            }
            handed += 1;
            sagging += state.sags.iter().filter(|&&s| s > 1e-6).count();
            bounded += screened.iter().filter(|&&b| b).count();
            lifted += st.face_projections;
        }
        void = next;
    }
    eprintln!(
        "wall state: handed back {handed} of 4, {sagging} sagging vertices, {lifted} faces lifted, {bounded} vertices \
         beyond the reach"
    );
    assert!(handed >= 3 && sagging > 0 && lifted > 0 && bounded > 0, "{handed} {sagging} {lifted} {bounded}");
}
