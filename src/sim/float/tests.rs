//! Closed-form checks of the float scenario's buoyancy field and angle convention.

use super::*;
use crate::mesh::shapes;
use crate::sim::body::RigidMass;
use crate::{MassProperties, Moments};

/// heel_trim inverts keel::hydro's `R = R_y(trim)·R_x(heel)`.
#[test]
fn heel_and_trim_follow_the_hydro_convention() {
    for (h, t) in [(10.0f64, 0.0f64), (0.0, -7.0), (25.0, 12.0), (-40.0, 3.0)] {
        let r = DQuat::from_rotation_y(t.to_radians()) * DQuat::from_rotation_x(h.to_radians());
        let (hh, tt) = heel_trim(r);
        assert!((hh.to_degrees() - h).abs() < 1e-12 && (tt.to_degrees() - t).abs() < 1e-12, "{h} {t}: {hh} {tt}");
    }
}

/// A box 60×40×20 mm at a 15 mm deep waterline, heeled 10° about x: the field's volume and
/// centre of buoyancy are those of the wall-sided prism (closed form).
#[test]
fn buoyancy_of_a_heeled_box_matches_the_prism() {
    let m = shapes::cuboid(DVec3::new(-30.0, -20.0, -10.0), DVec3::new(30.0, 20.0, 10.0));
    let p = MassProperties::from_moments(&Moments::of_mesh(&m), 500.0);
    let b = SimBody::new(&m, RigidMass::from_properties(&p).unwrap()).unwrap();
    let fluid = Fluid { density: 1000.0, waterline_z: 0.0, linear_damping: 0.0, angular_damping: 0.0 };
    let mut f = BuoyancyField::new(&b, fluid, 9.81);
    let theta = 10f64.to_radians();
    let pose = BodyPose { rotation: DQuat::from_rotation_x(theta), translation: DVec3::ZERO };
    let got = f.at(pose);
    // Centre at the waterline: half the box is immersed whatever the (wall-sided) heel.
    let want_v = 0.5 * 60.0 * 40.0 * 20.0 * 1e-9;
    assert!((got.volume - want_v).abs() < 1e-12 * want_v);
    assert!((got.force - 1000.0 * 9.81 * want_v).abs() < 1e-12);
    // In the body frame the water line runs through the centre at slope tanθ: the immersed
    // section (beam B, depth D) is the lower half, with a wedge (legs B/2, (B/2) tanθ)
    // moved from one side to the other. Its first moments: B³ tanθ / 12 in y and
    // B³ tan²θ / 24 in z, over the area B D / 2.
    let (bb, dd) = (40.0f64, 20.0f64);
    let t = theta.tan();
    let area = bb * dd / 2.0;
    let y_b = (bb.powi(3) * t / 12.0) / area;
    let z_b = -(dd / 4.0) + (bb.powi(3) * t * t / 24.0) / area;
    let cob_body = pose.rotation.inverse() * (got.cob / MM);
    assert!((cob_body.y + y_b).abs() < 1e-9 && (cob_body.z - z_b).abs() < 1e-9, "{cob_body} vs y {} z {z_b}", -y_b);
}

/// The period rows' linearity measure against the wall-sided closed form: a box barge
/// 60 × 40 × 20 mm at half its height departs from `GM sin θ` at 1° by `½ (BM/GM) tan²1°`
/// (BM = B²/12T, GM = T/2 + BM − KG) about both axes; with 0.06 mm of freeboard the deck edge
/// is under at 1° and the lever falls far short.
#[test]
fn lever_bend_is_the_wall_sided_departure() {
    let m = shapes::cuboid(DVec3::new(-30.0, -20.0, 0.0), DVec3::new(30.0, 20.0, 20.0));
    let com = DVec3::new(0.0, 0.0, 10.0);
    let t1 = PERIOD_HEEL_DEG.to_radians().tan();
    for (deg, beam) in [(0.0, 40.0), (90.0, 60.0)] {
        let (t, mass) = (10.0, 0.024);
        let bm = beam * beam / (12.0 * t);
        let gm = t / 2.0 + bm - com.z;
        let want = 0.5 * bm / gm * t1 * t1;
        let got = lever_bend(&m, mass, com, 1000.0, deg, gm).unwrap();
        assert!((got - want).abs() < 1e-9, "axis {deg}°: {got} against {want}");
        assert!(got.abs() < PERIOD_LINEARITY);
    }
    // Draft 19.94 mm: the deck edge (20 mm beam half-width away) is under at 1°.
    let (t, mass) = (19.94, 0.024 * 19.94 / 10.0);
    let bm = 40.0f64 * 40.0 / (12.0 * t);
    let gm = t / 2.0 + bm - com.z;
    let got = lever_bend(&m, mass, com, 1000.0, 0.0, gm).unwrap();
    assert!(got < -PERIOD_LINEARITY, "{got}");
}

/// The turn between two poses is the angle between their verticals: across a trim of ±180°
/// (capsized) and at a heel of 90° (on its side, where trim is undefined) a body at rest does
/// not turn; 3.07° of heel alone is 3.07°. NaN stays NaN (a release that sank has no drift,
/// and is then not "not at rest").
#[test]
fn turn_is_the_angle_between_the_verticals() {
    assert!(turn_deg((0.0, 179.9), (0.0, -179.9)) < 0.2 + 1e-9);
    assert!(turn_deg((90.0, 30.0), (90.0, -150.0)) < 1e-6);
    assert!((turn_deg((13.07, 0.5), (10.0, 0.5)) - 3.07).abs() < 1e-9);
    assert!(turn_deg((5.0, 1.0), (5.0, 1.0)) < 1e-12);
    assert!(turn_deg((f64::NAN, 0.0), (1.0, 0.0)).is_nan());
    assert!(not_at_rest(f64::NAN, 1.0).is_none() && not_at_rest(0.0, 1.0).is_none());
    assert!(not_at_rest(0.27, 1.0).unwrap().contains("0.270°"));
}

/// The equilibrium's angles past 90° read as a simulated body's are: the pose and any yaw of it
/// read so, the body-frame vertical of the reading's pose is the pose's own where the reading
/// lies within 90° (a faithful pair), and angles within 90° are kept as they are. The bunny
/// carved to float at 25 mm rests, in the hydrostatics, at 102.6114° heel and 20.7371° trim;
/// rapier and MuJoCo both read 77.3886° and −159.2629°.
#[test]
fn canonical_angles_read_as_the_simulation_reads() {
    let pose = |h: f64, t: f64| DQuat::from_rotation_y(t.to_radians()) * DQuat::from_rotation_x(h.to_radians());
    for (h, t) in [(102.6114, 20.7371), (-135.0, -170.0), (95.0, 179.0), (10.0, 5.0), (-89.0, 30.0), (20.0, 120.0)] {
        let (ch, ct) = canonical_heel_trim(h, t);
        assert!(ch.abs() <= 90.0 && ct.abs() <= 180.0, "{h} {t}: {ch} {ct}");
        for yaw in [0.0, 0.7, -2.5] {
            let (rh, rt) = heel_trim(DQuat::from_rotation_z(yaw) * pose(h, t));
            assert!((rh.to_degrees() - ch).abs() < 1e-9 && (rt.to_degrees() - ct).abs() < 1e-9, "{h} {t}: {rh} {rt}");
        }
        if ct.abs() < 90.0 {
            let (a, b) = (pose(h, t).inverse() * DVec3::Z, pose(ch, ct).inverse() * DVec3::Z);
            assert!(a.distance(b) < 1e-12, "{h} {t}: {a} against {b}");
        }
    }
    let (ch, ct) = canonical_heel_trim(102.6114, 20.7371);
    assert!((ch - 77.3886).abs() < 1e-9 && (ct + 159.2629).abs() < 1e-9, "{ch} {ct}");
    assert_eq!(canonical_heel_trim(10.0, 5.0), (10.0, 5.0));
}
