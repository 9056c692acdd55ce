//! Physics smoke tests of the rapier validation (DESIGN.md §6) on procedural shapes,
//! each against a closed form or an independent computation.

mod sim_support;

use glam::{DMat3, DQuat, DVec3};
use keel::mesh::shapes;
use keel::sim::float::{damping_for, design_draft, gz_check, run_float, FloatOptions, Fluid};
use keel::sim::spin::{contact_point, run_spin, slow_precession, top_figures, SpinOptions};
use keel::sim::stand::{body_support, recovers, run_stand, StandOptions};
use keel::sim::*;
use keel::{MassProperties, Moments, TriMesh};
use sim_support::*;

fn body(outer: &TriMesh, voids: &[&TriMesh], density: f64) -> SimBody {
    SimBody::new(outer, RigidMass::from_properties(&props(outer, voids, density)).unwrap()).unwrap()
}

/// A solid cube released 1 mm above the plane with a 1° tilt lands flat and stays there.
#[test]
fn solid_box_stands() {
    let b = body(&shapes::cuboid(DVec3::ZERO, DVec3::splat(30.0)), &[], PLA);
    let r = run_stand(&b, &StandOptions { search_axes: 1, ..Default::default() }, &SimParams::default(), None).unwrap();
    assert!(r.metrics.passed, "{}", r.metrics.verdict);
    assert!(r.metrics.final_tilt_deg < 0.05, "{}", r.metrics.final_tilt_deg);
    // Landing from 1 mm: the centre of mass ends at half the height, less the static
    // deflection of rapier's soft contact with a fixed body, g / (2π f)², f = 60 Hz.
    let z = *r.trace.column("com_height_mm").last().unwrap();
    let sag = 9.81 / (2.0 * std::f64::consts::PI * 60.0f64).powi(2) * 1e3;
    assert!((z - (15.0 - sag)).abs() < 0.002, "{z} vs {}", 15.0 - sag);
}

/// Released at rest on an edge, a body tips over exactly when its centre of mass is past
/// the edge: a 20×20×60 mm box recovers from atan(10/30) − 1° and falls from + 1°, and
/// the search finds atan(10/30) = 18.435° to its resolution.
#[test]
fn tall_box_falls_beyond_its_tip_over_angle() {
    let b = body(&shapes::cuboid(DVec3::new(-10.0, -10.0, 0.0), DVec3::new(10.0, 10.0, 60.0)), &[], PLA);
    let opts = StandOptions::default();
    let params = SimParams::default();
    let sup = body_support(&b, &opts);
    let tip = (10.0f64 / 30.0).atan().to_degrees();
    assert_eq!(sup.axes.len(), 4);
    assert!((sup.axes[0].tip_angle.to_degrees() - tip).abs() < 1e-9);
    assert!(recovers(&b, &sup.axes[0], tip - 1.0, &opts, &params).unwrap());
    assert!(!recovers(&b, &sup.axes[0], tip + 1.0, &opts, &params).unwrap());
    let r = run_stand(&b, &opts, &params, Some(tip)).unwrap();
    // Sharp edges, corners between them: each edge's own barrier is its lowest pass, so the
    // theory is one value, not a range.
    assert!(r.metrics.theory.iter().all(|t| t.lower_bound.is_none()), "{:?}", r.metrics.theory);
    let err = r.metrics.recoverable_tilt_deg - tip;
    eprintln!(
        "tall box: recoverable {:.3}°, static {tip:.3}° ({err:+.3}°), wall {:.2} s",
        r.metrics.recoverable_tilt_deg, r.metrics.wall_time_s
    );
    assert!(err.abs() <= opts.search_resolution_deg + 0.02, "{err}");
}

/// The L shape: solid, its centre of mass lies beyond the base's +x edge and it falls from
/// upright; with the arm hollowed the centre of mass is over the base and it stands, and
/// its largest recoverable tilt is the static angle atan(d/h) of the exact moments.
#[test]
fn com_outside_support_falls_and_over_support_stands() {
    let outer = l_shape();
    let void = l_arm_void();
    let solid = body(&outer, &[], PLA);
    let carved = body(&outer, &[&void], PLA);
    assert!(solid.mass.com.x > 0.020, "solid centre of mass beyond the base: {}", solid.mass.com);
    assert!(carved.mass.com.x < 0.020, "carved centre of mass over the base: {}", carved.mass.com);
    let opts = StandOptions::default();
    let params = SimParams::default();
    let a = run_stand(&solid, &opts, &params, None).unwrap();
    let b = run_stand(&carved, &opts, &params, None).unwrap();
    assert!(!a.metrics.passed && a.metrics.max_tilt_deg > 30.0, "{}", a.metrics.verdict);
    assert_eq!(a.metrics.recoverable_tilt_deg, 0.0);
    assert!(b.metrics.passed, "{}", b.metrics.verdict);
    let c = props(&outer, &[&void], PLA).com;
    let want = ((20.0 - c.x) / c.z).atan().to_degrees();
    assert!((b.metrics.static_tip_angle_deg - want).abs() < 1e-9);
    let err = b.metrics.recoverable_tilt_deg - want;
    eprintln!(
        "L shape: solid {}; carved {}; recoverable {:.3}° vs static {want:.3}°",
        a.metrics.verdict, b.metrics.verdict, b.metrics.recoverable_tilt_deg
    );
    assert!(err.abs() <= opts.search_resolution_deg + 0.02, "{err}");
}

/// A top spun at 1.5× its minimal rate `sqrt(4 m g l I_⊥)/I_c` stays up and precesses at the
/// slow root of `I_⊥ cos θ Ω² − I_c ω Ω + m g l = 0`; at half that rate it falls; the solid
/// (top-heavy) version falls at the carved body's rate.
#[test]
fn spinning_top_above_its_minimal_rate_stays_up() {
    let outer = top_shape();
    let carved = body(&outer, &[&top_void()], PLA);
    let solid = body(&outer, &[], PLA);
    let params = SimParams::default();
    let opts = SpinOptions::default();
    let c = contact_point(&carved, None, 1e-9);
    assert!(c.length() < 1e-12, "the tip is the lowest point");
    let f = top_figures(&carved, c, params.gravity);
    let fs = top_figures(&solid, c, params.gravity);
    assert!(fs.min_spin_rate_rad_s > 1.5 * f.min_spin_rate_rad_s);
    let rate = 1.5 * f.min_spin_rate_rad_s;
    let up = run_spin(&carved, c, rate, &opts, &params, None).unwrap();
    assert!(up.metrics.passed && up.metrics.max_tilt_deg < 15.0, "{}", up.metrics.verdict);
    let mgl = carved.mass.mass * params.gravity * f.com_height_m;
    let want = slow_precession(f.i_perp_contact, f.i_spin, rate, mgl, opts.initial_tilt_deg.to_radians()).unwrap();
    let got = up.metrics.mean_precession_rad_s;
    eprintln!(
        "top: ω_min {:.1} rad/s, at {rate:.1}: {}; precession {got:.3} vs {want:.3} rad/s",
        f.min_spin_rate_rad_s, up.metrics.verdict
    );
    assert!((got - want).abs() < 0.02 * want, "{got} vs {want}");
    // Friction at a point contact does not brake the spin (no twist friction).
    assert!((up.metrics.final_spin_rad_s - rate).abs() < 0.01 * rate);
    let slow = run_spin(&carved, c, 0.5 * f.min_spin_rate_rad_s, &opts, &params, None).unwrap();
    assert!(!slow.metrics.passed, "{}", slow.metrics.verdict);
    let heavy = run_spin(&solid, c, rate, &opts, &params, None).unwrap();
    assert!(!heavy.metrics.passed, "{}", heavy.metrics.verdict);
}

/// A box of density 500 in water floats at half its height: released with a 10° heel it
/// settles level (within 2°) at that draft (within 3 %), where the hydrostatics put it.
#[test]
fn half_density_box_floats_level_at_half_height() {
    let b = body(&shapes::cuboid(DVec3::new(-30.0, -20.0, 0.0), DVec3::new(30.0, 20.0, 20.0)), &[], 500.0);
    let params = SimParams::default();
    let wl = 0.010;
    let opts = FloatOptions::default();
    let (lin, ang) = damping_for(&b, 1000.0, wl, params.gravity, opts.damping_ratio).unwrap();
    let fluid = Fluid { density: 1000.0, waterline_z: wl, linear_damping: lin, angular_damping: ang };
    let r = run_float(&b, fluid, design_draft(&b, wl), &opts, &params).unwrap();
    let m = &r.metrics;
    eprintln!("box 500: {} (settle {:?} s, wall {:.3} s)", m.verdict, m.settle_time_s, m.wall_time_s);
    assert!(m.passed, "{}", m.verdict);
    assert!(m.final_tilt_deg < 2.0 && m.draft_error.unwrap().abs() < 0.03);
    // Much tighter in fact: the damping vanishes at rest, so the rest pose is hydrostatic.
    assert!(m.final_tilt_deg < 1e-3 && m.draft_error.unwrap().abs() < 1e-6, "{m:?}");
    assert!(r.trace.column("heel_deg")[0] > 9.99, "starts heeled 10°");
}

/// The rest rows compare where a release comes to rest with the equilibrium: a run that ends
/// while the body still turns is no rest, and its rows say so. The half-density box released
/// at 10° and stopped after 0.5 s (still rolling back) has six rest rows that name the turn,
/// and disagree; over the default 8 s it rests, and they agree to 1e-3° and 1e-3 mm without it.
#[test]
fn rest_rows_say_when_the_body_is_not_at_rest() {
    let b = body(&shapes::cuboid(DVec3::new(-30.0, -20.0, 0.0), DVec3::new(30.0, 20.0, 20.0)), &[], 500.0);
    let params = SimParams::default();
    let wl = 0.010;
    let rows = |seconds: f64| {
        let opts = FloatOptions { seconds, settle_window_s: 0.2, ..FloatOptions::default() };
        let (lin, ang) = damping_for(&b, 1000.0, wl, params.gravity, opts.damping_ratio).unwrap();
        let fluid = Fluid { density: 1000.0, waterline_z: wl, linear_damping: lin, angular_damping: ang };
        let mut r = run_float(&b, fluid, design_draft(&b, wl), &opts, &params).unwrap();
        keel::sim::float::check_theory(&mut r, &b, fluid, &opts, &params).unwrap();
        r.metrics.theory.into_iter().filter(|t| t.quantity.starts_with("rest_after_")).collect::<Vec<_>>()
    };
    let short = rows(0.5);
    assert_eq!(short.len(), 6, "{short:?}");
    for t in &short {
        assert!(t.theory.contains("not at rest") && t.not_applicable.is_none(), "{t:?}");
    }
    assert!(short.iter().any(|t| !t.agrees), "cut short, the pose is off the equilibrium: {short:?}");
    let long = rows(8.0);
    for t in &long {
        assert!(t.not_applicable.is_none() && t.agrees && !t.theory.contains("not at rest"), "{t:?}");
    }
}

/// A box 60×40×20 mm of 997 kg/m³ floats with 0.06 mm of freeboard: released with a 10°
/// heel it goes fully under, being lighter than the water it then displaces rises again, and
/// rests at its hydrostatic draft; its period rows are outside their linear theory (at ±1° the
/// deck edge, 0.06 mm above the water, is under). Of 1001 kg/m³ it sinks at once.
#[test]
fn a_box_that_goes_under_lighter_than_its_displacement_rises_again() {
    let outer = shapes::cuboid(DVec3::new(-30.0, -20.0, 0.0), DVec3::new(30.0, 20.0, 20.0));
    let params = SimParams::default();
    let wl = 0.01994;
    let opts = FloatOptions::default();
    let run = |density: f64| {
        let b = body(&outer, &[], density);
        let (lin, ang) = damping_for(&b, 1000.0, wl, params.gravity, opts.damping_ratio).unwrap();
        let fluid = Fluid { density: 1000.0, waterline_z: wl, linear_damping: lin, angular_damping: ang };
        let mut r = run_float(&b, fluid, design_draft(&b, wl), &opts, &params).unwrap();
        keel::sim::float::check_theory(&mut r, &b, fluid, &opts, &params).unwrap();
        r.metrics
    };
    let m = run(997.0);
    eprintln!("box 997: {} (under {:.2} s)", m.verdict, m.submerged_s);
    assert!(!m.sank && m.submerged_s > 0.0, "{m:?}");
    assert!(m.passed, "{}", m.verdict);
    // Rests where 997 kg/m³ of box displaces its mass: 0.997 × 20 mm.
    assert!((m.final_draft_mm.unwrap() - 19.94).abs() < 1e-4, "{:?}", m.final_draft_mm);
    let periods: Vec<_> = m.theory.iter().filter(|t| t.quantity.starts_with("period_")).collect();
    assert_eq!(periods.len(), 2, "{:?}", m.theory);
    for t in periods {
        let why = t.not_applicable.as_deref().unwrap_or_default();
        assert!(why.contains("not linear"), "{t:?}");
    }
    let heavy = run(1001.0);
    assert!(heavy.sank && heavy.verdict.contains("displaces at most"), "{}", heavy.verdict);
}

/// A box 60×40×20 mm of 999.7 kg/m³ floats with 6 µm of freeboard. Released with a 10° heel
/// it goes fully under and rises again at the fraction of a millimetre a second its excess
/// buoyancy over the heave damping allows: at the end of the default 8 s it is still moving
/// (heeled, too deep) and fails. Run for as long as [`rest_seconds`] finds it needs, it ends at
/// rest where the closed form puts it, 0.9997 × 20 mm, and its rest rows agree. A body at rest
/// by the default duration keeps it.
#[test]
fn a_body_still_rising_at_the_end_is_run_until_at_rest() {
    const RHO: f64 = 999.7;
    use keel::sim::float::{check_theory, ends_at_rest, rest_seconds, still_moving, MAX_FLOAT_SECONDS};
    let b = body(&shapes::cuboid(DVec3::new(-30.0, -20.0, 0.0), DVec3::new(30.0, 20.0, 20.0)), &[], RHO);
    let params = SimParams::default();
    let wl = 0.020 * RHO / 1000.0;
    let opts = FloatOptions::default();
    let (lin, ang) = damping_for(&b, 1000.0, wl, params.gravity, opts.damping_ratio).unwrap();
    let fluid = Fluid { density: 1000.0, waterline_z: wl, linear_damping: lin, angular_damping: ang };
    let draft = design_draft(&b, wl);
    let run = |o: &FloatOptions| {
        let mut r = run_float(&b, fluid, draft, o, &params).unwrap();
        check_theory(&mut r, &b, fluid, o, &params).unwrap();
        r
    };
    let short = run(&opts);
    let m = &short.metrics;
    eprintln!("box {RHO}, 8 s: {} (under {:.2} s, draft {:?} mm)", m.verdict, m.submerged_s, m.final_draft_mm);
    assert!(m.submerged_s > 0.0 && !m.passed, "{m:?}");
    assert!(still_moving(&short, &b, fluid, opts.settle_window_s), "still rising at 8 s");
    let t = rest_seconds(&b, fluid, &opts, &params, MAX_FLOAT_SECONDS).unwrap();
    eprintln!("at rest after {t} s");
    assert!(t > opts.seconds && t < MAX_FLOAT_SECONDS, "{t}");
    let long = run(&FloatOptions { seconds: t, ..opts.clone() });
    let m = &long.metrics;
    assert!(ends_at_rest(&long.trace, opts.settle_window_s));
    assert!(m.passed, "{}", m.verdict);
    assert!((m.final_draft_mm.unwrap() - 20.0 * RHO / 1000.0).abs() < 1e-4, "{:?}", m.final_draft_mm);
    for row in m.theory.iter().filter(|r| r.quantity.starts_with("rest_after_")) {
        assert!(row.agrees && !row.theory.contains("not at rest"), "{row:?}");
    }
    let settled = body(&shapes::cuboid(DVec3::new(-30.0, -20.0, 0.0), DVec3::new(30.0, 20.0, 20.0)), &[], 500.0);
    let (lin, ang) = damping_for(&settled, 1000.0, 0.010, params.gravity, opts.damping_ratio).unwrap();
    let half = Fluid { density: 1000.0, waterline_z: 0.010, linear_damping: lin, angular_damping: ang };
    let t = rest_seconds(&settled, half, &opts, &params, MAX_FLOAT_SECONDS).unwrap();
    assert_eq!(t, opts.seconds);
}

/// Quasi-static GZ of a box barge 60×40×20 mm at half immersion: the simulated restoring
/// moment / (m g) matches the wall-sided closed form `GZ = sin θ (GM + ½ BM tan²θ)` up to the
/// deck-edge angle, and keel::hydro's GZ curve to 60° (a different integration of the
/// immersed volume) within 1e-6 of the maximum.
#[test]
fn box_barge_quasi_static_gz_matches_the_hydrostatic_curve() {
    let b = body(&shapes::cuboid(DVec3::new(-30.0, -20.0, 0.0), DVec3::new(30.0, 20.0, 20.0)), &[], 500.0);
    let params = SimParams::default();
    let fluid = Fluid { density: 1000.0, waterline_z: 0.010, linear_damping: 0.0, angular_damping: 0.0 };
    let opts = FloatOptions { gz_angles_deg: vec![0.0, 5.0, 10.0, 15.0, 20.0, 25.0, 40.0, 60.0], ..Default::default() };
    let g = gz_check(&b, fluid, &opts, &params).unwrap();
    let (t, bb, kg) = (10.0f64, 40.0f64, 10.0f64);
    let bm = bb * bb / (12.0 * t);
    let gm = t / 2.0 + bm - kg;
    let max = g.points.iter().fold(0.0f64, |a, p| a.max(p.gz_hydro_mm.abs()));
    for p in &g.points {
        let th = p.heel_deg.to_radians();
        if th.tan() < (20.0 - t) / (bb / 2.0) {
            let closed = th.sin() * (gm + 0.5 * bm * th.tan().powi(2));
            assert!((p.gz_sim_mm - closed).abs() < 0.02 * max, "{p:?} vs closed form {closed}");
            assert!((p.gz_sim_mm - closed).abs() < 1e-6, "heave settles to rest: {p:?} vs {closed}");
        }
    }
    eprintln!("box barge GZ: max relative error {:.2e} over {} points", g.max_relative_error, g.points.len());
    assert!(g.passed && g.max_relative_error < 1e-6, "two immersion codes agree to rounding: {g:?}");
}

/// Torque-free rigid body (no gravity, no contact): Euler's equations for an axisymmetric
/// body `I₁ = I₂ ≠ I₃` give, in the body frame, `ω₁ + i ω₂ = ω⊥ e^{iΩt}` with
/// `Ω = (I₃ − I₁) ω₃ / I₁`, and the world angular momentum is conserved. Two explicit
/// inertias on the same outer shape (a cube, whose own inertia is isotropic) precess at
/// their own rates and in opposite senses: the explicit tensor is what rapier integrates.
/// rapier's integration of the gyroscopic term is first order: the errors halve with the step.
#[test]
fn explicit_inertia_drives_torque_free_precession() {
    let cube = shapes::cuboid(DVec3::splat(-10.0), DVec3::splat(10.0));
    let (w_perp, w3, i1) = (2.0, 20.0, 40.0);
    let mut rates = Vec::new();
    for i3_over_i1 in [1.6, 0.5] {
        let mass =
            RigidMass::from_file_units(0.1, [0.0; 3], [[i1, 0.0, 0.0], [0.0, i1, 0.0], [0.0, 0.0, i3_over_i1 * i1]])
                .unwrap();
        let b = SimBody::new(&cube, mass).unwrap();
        let omega = (i3_over_i1 - 1.0) * w3;
        let mut errors = Vec::new();
        for dt in [1e-3, 5e-4] {
            let params = SimParams { gravity: 0.0, dt, ..Default::default() };
            let state =
                InitialState { pose: BodyPose::IDENTITY, linvel: DVec3::ZERO, angvel: DVec3::new(w_perp, 0.0, w3) };
            let mut w = World::new(&b, state, false, &params).unwrap();
            assert!((w.body().mass() - 0.1).abs() < 1e-15, "the explicit mass, not a collider's");
            let l0 = b.mass.inertia * state.angvel;
            for _ in 0..(1.0 / dt).round() as usize {
                w.step();
            }
            let r = DMat3::from_quat(w.pose().rotation);
            let wb = r.transpose() * w.body().angvel();
            let mut dphase = wb.y.atan2(wb.x) - omega * w.time;
            dphase -= (dphase / std::f64::consts::TAU).round() * std::f64::consts::TAU;
            let damp = ((wb.x * wb.x + wb.y * wb.y).sqrt() - w_perp) / w_perp;
            let dl = (r * b.mass.inertia * wb - l0).length() / l0.length();
            eprintln!(
                "I3/I1 = {i3_over_i1}, dt {dt}: phase error {dphase:+.2e} rad, ω⊥ error {damp:+.2e}, |ΔL|/|L| {dl:.1e}"
            );
            assert!(dphase.abs() < 5e-4 * (omega * w.time).abs() && damp.abs() < 0.02 && dl < 1e-4);
            errors.push((dphase.abs(), damp.abs(), dl));
        }
        // First order: halving the step halves each error.
        for (a, b) in [(errors[0].0, errors[1].0), (errors[0].1, errors[1].1), (errors[0].2, errors[1].2)] {
            assert!((0.35..0.65).contains(&(b / a)), "{a} → {b}");
        }
        rates.push(omega);
    }
    assert!(rates[0] > 0.0 && rates[1] < 0.0);
}

/// The same run twice gives bit-identical traces (fixed step, one thread).
#[test]
fn runs_are_deterministic() {
    let b = body(&top_shape(), &[&top_void()], PLA);
    let params = SimParams::default();
    let f = top_figures(&b, DVec3::ZERO, params.gravity);
    let opts = SpinOptions { seconds: 1.0, ..Default::default() };
    let a = run_spin(&b, DVec3::ZERO, 1.5 * f.min_spin_rate_rad_s, &opts, &params, None).unwrap();
    let c = run_spin(&b, DVec3::ZERO, 1.5 * f.min_spin_rate_rad_s, &opts, &params, None).unwrap();
    assert_eq!(a.trace, c.trace);
}

/// Step convergence behind the default 1/1000 s: halving the step moves the spin tilt
/// by well under a degree and the stand search result by under its resolution; the float
/// rest pose does not depend on the step at all.
#[test]
fn default_step_is_converged() {
    let top = body(&top_shape(), &[&top_void()], PLA);
    let fine = SimParams { dt: 1.0 / 2000.0, ..Default::default() };
    let coarse = SimParams::default();
    let f = top_figures(&top, DVec3::ZERO, coarse.gravity);
    let opts = SpinOptions::default();
    let rate = 1.5 * f.min_spin_rate_rad_s;
    let a = run_spin(&top, DVec3::ZERO, rate, &opts, &coarse, None).unwrap().metrics;
    let b = run_spin(&top, DVec3::ZERO, rate, &opts, &fine, None).unwrap().metrics;
    eprintln!(
        "spin max tilt: {:.3}° at 1 ms, {:.3}° at 0.5 ms; precession {:.4} / {:.4} rad/s",
        a.max_tilt_deg, b.max_tilt_deg, a.mean_precession_rad_s, b.mean_precession_rad_s
    );
    assert!((a.max_tilt_deg - b.max_tilt_deg).abs() < 0.3);
    assert!((a.mean_precession_rad_s - b.mean_precession_rad_s).abs() < 0.005 * b.mean_precession_rad_s);
    let l = body(&l_shape(), &[&l_arm_void()], PLA);
    let so = StandOptions { search_axes: 1, ..Default::default() };
    let a = run_stand(&l, &so, &coarse, None).unwrap().metrics;
    let b = run_stand(&l, &so, &fine, None).unwrap().metrics;
    eprintln!("stand recoverable: {:.3}° at 1 ms, {:.3}° at 0.5 ms", a.recoverable_tilt_deg, b.recoverable_tilt_deg);
    assert!((a.recoverable_tilt_deg - b.recoverable_tilt_deg).abs() <= so.search_resolution_deg);
    let bx = body(&shapes::cuboid(DVec3::new(-30.0, -20.0, 0.0), DVec3::new(30.0, 20.0, 20.0)), &[], 500.0);
    let (lin, ang) = damping_for(&bx, 1000.0, 0.010, 9.81, 0.3).unwrap();
    let fluid = Fluid { density: 1000.0, waterline_z: 0.010, linear_damping: lin, angular_damping: ang };
    let mut drafts = Vec::new();
    for dt in [1.0 / 250.0, 1.0 / 500.0, 1.0 / 1000.0] {
        let o = FloatOptions { timestep_s: dt, ..Default::default() };
        let m = run_float(&bx, fluid, 0.010, &o, &coarse).unwrap().metrics;
        drafts.push((m.final_draft_mm.unwrap(), m.final_tilt_deg));
    }
    eprintln!("float rest (draft mm, tilt °) at 4, 2, 1 ms: {drafts:?}");
    for d in &drafts {
        assert!((d.0 - 10.0).abs() < 1e-6 && d.1 < 1e-3);
    }
}

/// Why the contact shape is the hull with its large faces as a mesh: a 64-sided cylinder
/// rests flat on it and tips exactly at its static angle, as on the hull or the whole
/// surface as a triangle mesh; parry's convex polyhedron alone keeps only four vertices of
/// the base for contact, and the cylinder does not rest flat.
#[test]
fn hull_contact_is_faithful_where_the_convex_polyhedron_is_not() {
    let b = body(&shapes::cylinder(20.0, 20.0, 64), &[], PLA);
    let opts = StandOptions { search_axes: 1, ..Default::default() };
    for (kind, faithful) in [
        (ContactShape::Hull, true),
        (ContactShape::HullMesh, true),
        (ContactShape::SurfaceMesh, true),
        (ContactShape::HullPolyhedron, false),
    ] {
        let params = SimParams { contact: kind, ..Default::default() };
        let r = run_stand(&b, &opts, &params, None).unwrap();
        let m = &r.metrics;
        eprintln!(
            "{kind:?}: {} (recoverable {:.2}° vs static {:.2}°, wall {:.2} s)",
            m.verdict, m.recoverable_tilt_deg, m.static_tip_angle_deg, m.wall_time_s
        );
        let exact = m.final_tilt_deg < 0.1
            && (m.recoverable_tilt_deg - m.static_tip_angle_deg).abs() <= opts.search_resolution_deg + 0.02;
        assert_eq!(exact, faithful, "{kind:?}: {}", m.verdict);
    }
}

/// Tipped over one edge of a rounded base, a body rolls on along the rim towards its weakest
/// edge; that is a fall over the edge tipped (`FALL_SIDE_DEG`), not a recovery. A 64-sided
/// cylinder (radius 20, height 30 mm) with a dense insert that puts its centre of mass at
/// (10, 0, 15) mm, searched about the edge whose normal is 19.7° round the rim from +x
/// (three edges from the weakest, at ±2.81°). With d(φ) the distance of the centre of mass to
/// the line of the edge whose normal is at φ (the apothem 20 cos(π/64) less 10 cos φ), the
/// body released at rest at tilt θ about this edge has its centre of mass at
/// h(θ) = d sin θ + c_z cos θ, and to fall over any edge it must reach the lowest pass,
/// √(d_w² + c_z²) over the weakest edge: below the tilt where h reaches it (24.4°) no fall is
/// possible (contacts only take energy), and beyond this edge's static angle atan(d / c_z)
/// (35.1°) it falls over it at once. Judged by its tilt about the edge alone, the body
/// rolling off towards +x looked recovered from 50°.
#[test]
fn tipped_over_a_rounded_rim_it_falls_as_the_edge_says() {
    let outer = shapes::cylinder(20.0, 30.0, 64);
    let mut p = props(&outer, &[], PLA);
    p.com = DVec3::new(10.0, 0.0, 15.0);
    let b = SimBody::new(&outer, RigidMass::from_properties(&p).unwrap()).unwrap();
    let opts = StandOptions::default();
    let params = SimParams::default();
    let sup = body_support(&b, &opts);
    // The 64-gon's vertices lie at multiples of 5.625°, its edges' normals halfway between.
    let normal_deg = 3.5 * 5.625;
    let axis = *sup
        .axes
        .iter()
        .find(|a| {
            let n = a.direction.cross(DVec3::Z);
            (n.y.atan2(n.x).to_degrees() - normal_deg).abs() < 0.5
        })
        .expect("the edge 19.7° round the rim");
    let apothem = 20.0 * (std::f64::consts::PI / 64.0).cos();
    let tip = |normal: f64| ((apothem - 10.0 * normal.to_radians().cos()) / 15.0).atan().to_degrees();
    let (weakest, want) = (tip(0.5 * 5.625), tip(normal_deg));
    assert!((sup.axes[0].tip_angle.to_degrees() - weakest).abs() < 1e-6, "{}", sup.axes[0].tip_angle.to_degrees());
    assert!((axis.tip_angle.to_degrees() - want).abs() < 1e-6, "{} vs {want}", axis.tip_angle.to_degrees());
    // Lowest tilt that can reach the pass: d sin θ + c_z cos θ = R cos(θ − α) = √(d_w² + c_z²).
    let (d, d_w) =
        (apothem - 10.0 * normal_deg.to_radians().cos(), apothem - 10.0 * (0.5f64 * 5.625).to_radians().cos());
    let (r_h, alpha) = (d.hypot(15.0), d.atan2(15.0));
    let energy = (alpha - (d_w.hypot(15.0) / r_h).acos()).to_degrees();
    let s = keel::sim::stand::search_axis(&b, &axis, &opts, &params).unwrap();
    let r = s.recoverable_tilt_deg;
    eprintln!(
        "rim edge {normal_deg}° round: recoverable {r:.3}°; energy bound {energy:.3}°, static {want:.3}°, weakest edge's {weakest:.3}°"
    );
    let res = opts.search_resolution_deg;
    assert!(r >= energy - res && r <= want + res, "{r} outside [{energy}, {want}]");
    // The scenario's theory row for this edge is that range, its lower end found from the
    // barrier heights sampled every degree round the rim (the weakest edge's normal lies 0.19°
    // from a sample, whose pass is a few µm higher), and the row agrees.
    let run = run_stand(&b, &opts, &params, None).unwrap();
    let row = run
        .metrics
        .theory
        .iter()
        .find(|t| {
            t.quantity
                .starts_with(&format!("recoverable_tilt_deg about ({:.3}, {:.3}", axis.direction.x, axis.direction.y))
        })
        .expect("a theory row for the edge");
    let lower = row.lower_bound.expect("a range");
    eprintln!("theory row: {lower:.3}° to {:.3}°, measured {:.3}°", row.predicted, row.measured);
    assert!((lower - energy).abs() < 0.1, "energy floor {lower} vs closed form {energy}");
    assert!((row.predicted - want).abs() < 1e-6 && row.agrees);
}

/// On a rounded rim the body rolls on the fillet and tips later than its support polygon
/// says. A cylinder of radius 20 and height 30 mm (64 sides) whose bottom edge is rounded
/// to a quarter circle of radius 8 mm (128 segments), its centre of mass put at (5, 0, 20)
/// mm: tilted about its weakest support edge (normal 2.81° round from +x, where the hull's
/// rings reach ρ cos 2.81°), it tips once the centre of mass stands above the fillet's
/// contact, the point of the profile x(t) = (12 + 8 sin t) cos 2.81°, z(t) = 8 (1 − cos t)
/// whose tangent is normal to the line to the centre of mass (solved here by bisection):
/// 30.2°. The support polygon's edge (the points within 0.5 mm of the ground, out to
/// ρ = 14.8 mm) says 26.0°.
#[test]
fn on_a_rounded_rim_it_tips_where_the_fillet_says() {
    let (fillet, n) = (8.0, 128);
    let mut profile = vec![(0.0, 0.0)];
    for i in 0..=n {
        let t = std::f64::consts::FRAC_PI_2 * i as f64 / n as f64;
        profile.push((12.0 + fillet * t.sin(), fillet * (1.0 - t.cos())));
    }
    profile.extend([(20.0, 30.0), (0.0, 30.0)]);
    let outer = shapes::revolve(&profile, 64);
    let mut p = props(&outer, &[], PLA);
    p.com = DVec3::new(5.0, 0.0, 20.0);
    let b = SimBody::new(&outer, RigidMass::from_properties(&p).unwrap()).unwrap();
    let (opts, params) = (StandOptions::default(), SimParams::default());
    let sup = body_support(&b, &opts);
    let axis = sup.axes[0];
    let n_out = axis.direction.cross(DVec3::Z);
    let alpha = n_out.y.atan2(n_out.x).abs();
    assert!((alpha.to_degrees() - 2.8125).abs() < 1e-6, "{}", alpha.to_degrees());
    // The contact: tangent (cos α cos t, sin t) normal to P(t) − C, C = (5 cos α, 20).
    let pt = |t: f64| (alpha.cos() * (12.0 + fillet * t.sin()), fillet * (1.0 - t.cos()));
    let f = |t: f64| {
        let (x, z) = pt(t);
        alpha.cos() * t.cos() * (x - 5.0 * alpha.cos()) + t.sin() * (z - 20.0)
    };
    let (mut lo, mut hi) = (0.0, std::f64::consts::FRAC_PI_2);
    for _ in 0..100 {
        let mid = 0.5 * (lo + hi);
        if f(mid) > 0.0 {
            lo = mid;
        } else {
            hi = mid;
        }
    }
    let (x, z) = pt(lo);
    let want = (x - 5.0 * alpha.cos()).atan2(20.0 - z).to_degrees();
    let polygon = ((14.79 * alpha.cos() - 5.0 * alpha.cos()) / 20.0).atan().to_degrees();
    let predicted = axis.tip_angle.to_degrees();
    // The profile is a polygon: its contact vertex is within half a segment (0.1 mm) of the
    // smooth curve's, 0.3° seen from the centre of mass 19 mm away.
    assert!((predicted - want).abs() < 0.3, "rolling tip angle {predicted} vs closed form {want}");
    let s = keel::sim::stand::search_axis(&b, &axis, &opts, &params).unwrap();
    let r = s.recoverable_tilt_deg;
    eprintln!("rounded rim: recoverable {r:.3}°; fillet {want:.3}°, keel's rolling {predicted:.3}°, support polygon {polygon:.2}°");
    assert!((r - want).abs() <= opts.tip_angle_tolerance_deg, "{r} vs {want}");
}

/// The simulated body carries exactly the explicit mass properties.
#[test]
fn world_body_has_the_explicit_mass_properties() {
    let outer = l_shape();
    let p: MassProperties = props(&outer, &[&l_arm_void()], PLA);
    let b = SimBody::new(&outer, RigidMass::from_properties(&p).unwrap()).unwrap();
    for ground in [true, false] {
        let w = World::new(&b, InitialState::at_rest(BodyPose::IDENTITY), ground, &SimParams::default()).unwrap();
        let mp = w.body().mass_properties().local_mprops;
        assert!((mp.mass() - p.mass).abs() < 1e-15);
        assert!((mp.local_com - p.com * 1e-3).length() < 1e-15);
        let i = mp.reconstruct_inertia_matrix();
        for c in 0..3 {
            assert!(
                (i.col(c) - p.inertia_com.col(c) * 1e-6).length() < 1e-9 * p.inertia_com.col(c).length() * 1e-6 + 1e-18
            );
        }
        let _ = Moments::ZERO;
        let _ = DQuat::IDENTITY;
    }
}

/// A weeble: a ball of 20 mm hollowed above its centre (a ball of 12 mm, 6 mm up) has its
/// centre of mass below the centre, so it stands on its bottom. Rolled about one axis past
/// its first facets, the height of a faceted ball has minima wherever an edge of its profile
/// lies flat; in three dimensions those are edges and vertices of the hull, which the body
/// rolls off sideways (about some axes back upright, measured up to 89°; about others onto a
/// facet just past the 5° rest limit). The theory of a barrier about one axis is then outside
/// its assumptions, and says so, rather than disagreeing: the carved body is consistent with
/// its theory, and a flat-based body (the boxes above) keeps its rows.
#[test]
fn a_weeble_stands_and_is_consistent_with_its_theory() {
    // `keel shapes sphere --size 40`.
    let outer = shapes::by_name("sphere", 40.0, 0).unwrap();
    let centre = outer.bbox().center();
    let mut void = shapes::icosphere(12.0, 3);
    void.translate(centre + DVec3::new(0.0, 0.0, 6.0));
    let b = body(&outer, &[&void], PLA);
    assert!(b.mass.com.z < centre.z * 1e-3 - 0.001, "centre of mass {} m not below the centre", b.mass.com.z);
    let opts = StandOptions { search_axes: 4, ..Default::default() };
    let r = run_stand(&b, &opts, &SimParams::default(), None).unwrap();
    let m = &r.metrics;
    eprintln!("weeble: {}", m.verdict);
    for row in &m.theory {
        eprintln!(
            "  {}: predicted {:.2}, measured {:.2}, outside: {}",
            row.quantity,
            row.predicted,
            row.measured,
            row.not_applicable.is_some()
        );
    }
    assert!(m.passed, "{}", m.verdict);
    assert!(m.recoverable_tilt_deg >= opts.tilt_limit_deg, "recovers only to {}°", m.recoverable_tilt_deg);
    assert!(m.theory.iter().all(|row| row.holds()), "a theory row disagrees");
    let rolled_off = m
        .theory
        .iter()
        .filter(|row| row.not_applicable.as_deref().is_some_and(|w| w.contains("rolls off it sideways")));
    assert!(rolled_off.count() >= 2, "the faceted ball's rests should be found to be edges");
    assert!(m.theory.iter().any(|row| row.measured > 80.0), "some axis should roll back from far");
}
