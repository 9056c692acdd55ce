//! Procedural result directories for the simulation tests: outer surfaces from
//! `keel::mesh::shapes` or small extrusions, "carved" mass properties from the exact
//! moments of `outer − void` (keel::mass::Moments), written as keel's applications do.
#![allow(dead_code)]

use glam::{DMat3, DVec3};
use keel::mesh::{shapes, TriMesh};
use keel::report::{App, BodyReport, FloatTargetReport, Input, Report};
use keel::{MassProperties, Moments};
use std::path::Path;

/// PLA-like material (kg/m³).
pub const PLA: f64 = 1200.0;

/// Mass properties of `outer − voids` at `density` (kg/m³).
pub fn props(outer: &TriMesh, voids: &[&TriMesh], density: f64) -> MassProperties {
    let mut m = Moments::of_mesh(outer);
    for v in voids {
        m -= Moments::of_mesh(v);
    }
    MassProperties::from_moments(&m, density)
}

/// A prism: the polygon `profile` (x, z), counter-clockwise seen from −y, extruded from
/// y = `y0` to `y1`, with the caps triangulated by `cap` (index triples into `profile`,
/// counter-clockwise in the same view).
pub fn extrude_xz(profile: &[(f64, f64)], cap: &[[usize; 3]], y0: f64, y1: f64) -> TriMesh {
    let n = profile.len();
    let mut positions = Vec::with_capacity(2 * n);
    for &(x, z) in profile {
        positions.push(DVec3::new(x, y0, z));
    }
    for &(x, z) in profile {
        positions.push(DVec3::new(x, y1, z));
    }
    let mut triangles = Vec::new();
    for t in cap {
        // Seen from −y the profile is CCW in (x, z); the y0 cap faces −y.
        triangles.push([t[0] as u32, t[2] as u32, t[1] as u32]);
        triangles.push([(t[0] + n) as u32, (t[1] + n) as u32, (t[2] + n) as u32]);
    }
    for i in 0..n {
        let j = (i + 1) % n;
        let (a, b, c, d) = (i as u32, j as u32, (j + n) as u32, (i + n) as u32);
        triangles.push([a, b, c]);
        triangles.push([a, c, d]);
    }
    let mut m = TriMesh::new(positions, triangles);
    shapes::orient_outward(&mut m);
    m
}

/// An "L": a column 20×20×60 mm on the base [0,20]×[0,20] with an arm reaching out to
/// x = 70 at the top (z 40..60). Solid, its centre of mass is beyond the base's +x edge;
/// with the arm hollowed (`l_arm_void`) it is back over the base.
pub fn l_shape() -> TriMesh {
    let profile = [(0.0, 0.0), (20.0, 0.0), (20.0, 40.0), (70.0, 40.0), (70.0, 60.0), (0.0, 60.0), (0.0, 40.0)];
    let cap = [[0, 1, 2], [0, 2, 6], [6, 2, 5], [2, 4, 5], [2, 3, 4]];
    extrude_xz(&profile, &cap, 0.0, 20.0)
}

/// The void inside the arm of [`l_shape`] (1 mm walls).
pub fn l_arm_void() -> TriMesh {
    shapes::cuboid(DVec3::new(21.0, 1.0, 41.0), DVec3::new(69.0, 19.0, 59.0))
}

/// A top: a cone from the tip at the origin to a disc of radius 30 mm (z 12..16) with a
/// column of radius 12 mm up to z = 70. Solid, the column makes it top-heavy.
pub fn top_shape() -> TriMesh {
    shapes::revolve(&[(0.0, 0.0), (30.0, 12.0), (30.0, 16.0), (12.0, 16.0), (12.0, 70.0), (0.0, 70.0)], 48)
}

/// The column of [`top_shape`] hollowed to 1.5 mm walls.
pub fn top_void() -> TriMesh {
    shapes::revolve(&[(0.0, 18.0), (10.5, 18.0), (10.5, 68.5), (0.0, 68.5)], 48)
}

/// report.json's mass properties of a body (kg, mm, kg·mm², inertia as rows).
fn body_report(p: &MassProperties) -> BodyReport {
    BodyReport {
        mass_kg: p.mass,
        com_mm: p.com.to_array(),
        inertia_com_kg_mm2: p.inertia_com.transpose().to_cols_array_2d(),
        ..Default::default()
    }
}

/// report.json's `input` of a material and a fluid (kg/m³).
pub fn input(density: f64, fluid_density: f64) -> Input {
    Input { density_kg_m3: Some(density), fluid_density_kg_m3: Some(fluid_density), ..Default::default() }
}

/// Writes `dir/outer.obj`, `dir/interior.obj` (the voids as one mesh) and `dir/report.json`
/// as a carving application does, with the given `input` (its `density_kg_m3` is the
/// material) and, for a float result, the design waterline (mm): the report's `target`,
/// with the displaced volume and centre of buoyancy at it. The report's `before` and
/// `after` are computed from the meshes as written and read back, as `keel validate`
/// computes them.
pub fn write_result_dir(
    dir: &Path,
    app: App,
    outer: &TriMesh,
    voids: &[&TriMesh],
    input: Input,
    waterline_z_mm: Option<f64>,
) {
    std::fs::create_dir_all(dir).unwrap();
    let mut void = TriMesh::default();
    for v in voids {
        void.append(v);
    }
    keel::mesh::io::write_obj(&dir.join("outer.obj"), outer).unwrap();
    keel::mesh::io::write_obj(&dir.join("interior.obj"), &void).unwrap();
    let outer = keel::mesh::io::read_mesh(&dir.join("outer.obj")).unwrap();
    let void = keel::mesh::io::read_mesh(&dir.join("interior.obj")).unwrap();
    let density = input.density_kg_m3.unwrap();
    let fluid = input.fluid_density_kg_m3.unwrap_or(keel::units::WATER_DENSITY);
    let (before, after) = (props(&outer, &[], density), props(&outer, &[&void], density));
    let target = waterline_z_mm.map(|z| {
        let h = keel::hydro::hydrostatics_at(&outer, z, after.com, fluid).unwrap();
        FloatTargetReport {
            displaced_volume_mm3: h.displaced_volume,
            target_volume_mm3: after.mass / (fluid * keel::units::KG_M3_TO_KG_MM3),
            cob_mm: h.cob.to_array(),
            waterline_z_mm: z,
        }
    });
    let report = Report {
        app,
        outer_mesh: "outer.obj".into(),
        interior_mesh: "interior.obj".into(),
        printable_mesh: "hollow.stl".into(),
        input,
        before: body_report(&before),
        after: body_report(&after),
        target,
        ..Default::default()
    };
    std::fs::write(dir.join("report.json"), serde_json::to_vec_pretty(&report).unwrap()).unwrap();
}

/// The three procedural result directories: stand (L shape), spin (top), float (box barge).
pub fn write_stand_dir(dir: &Path) {
    write_result_dir(dir, App::Stand, &l_shape(), &[&l_arm_void()], input(PLA, 1000.0), None);
}

pub fn write_spin_dir(dir: &Path) {
    let input = Input { contact_mm: Some([0.0, 0.0, 0.0]), ..input(PLA, 1000.0) };
    write_result_dir(dir, App::Spin, &top_shape(), &[&top_void()], input, None);
}

/// A box barge 60×40×20 mm of PLA: solid it sinks; hollowed to 2 mm walls it floats at
/// the draft where it displaces its mass, which is the design waterline.
pub fn write_barge_dir(dir: &Path) {
    let outer = shapes::cuboid(DVec3::new(-30.0, -20.0, 0.0), DVec3::new(30.0, 20.0, 20.0));
    let void = shapes::cuboid(DVec3::new(-28.0, -18.0, 2.0), DVec3::new(28.0, 18.0, 18.0));
    let after = props(&outer, &[&void], PLA);
    let draft = after.mass / (1000.0 * 1e-9 * 60.0 * 40.0);
    let input = Input { draft_mm: Some(draft), ..input(PLA, 1000.0) };
    write_result_dir(dir, App::Float, &outer, &[&void], input, Some(draft));
}

/// Material of the cabin boat (kg/m³): light enough that the solid boat floats.
pub const BOAT_DENSITY: f64 = 700.0;

/// A boat with a cabin at the stern: hull 80×40×16 mm (x 0..80) with a cabin 30×40×20 mm
/// on top of its stern end (x 0..30). Solid, its centre of mass is aft of the hull's centre
/// of buoyancy and it floats trimmed by the stern.
pub fn cabin_boat() -> TriMesh {
    let profile = [(0.0, 0.0), (80.0, 0.0), (80.0, 16.0), (30.0, 16.0), (30.0, 36.0), (0.0, 36.0), (0.0, 16.0)];
    let cap = [[0, 1, 2], [0, 2, 3], [0, 3, 6], [6, 3, 4], [6, 4, 5]];
    extrude_xz(&profile, &cap, 0.0, 40.0)
}

/// Voids of the carved cabin boat: the cabin hollowed (1 mm walls) and the hull hollowed
/// from the stern (1 mm walls) up to the length that brings the centre of mass over the
/// upright centre of buoyancy (x = 40 mm: the hull is a box below the waterline), found by
/// bisection on the exact moments.
pub fn cabin_boat_voids() -> Vec<TriMesh> {
    let outer = cabin_boat();
    let cabin = shapes::cuboid(DVec3::new(1.0, 1.0, 17.0), DVec3::new(29.0, 39.0, 35.0));
    let hull = |x1: f64| shapes::cuboid(DVec3::new(1.0, 1.0, 1.0), DVec3::new(x1, 39.0, 15.0));
    let com_x = |x1: f64| props(&outer, &[&cabin, &hull(x1)], BOAT_DENSITY).com.x;
    let (mut lo, mut hi) = (1.5, 79.0);
    for _ in 0..200 {
        let mid = 0.5 * (lo + hi);
        if com_x(mid) < 40.0 {
            lo = mid
        } else {
            hi = mid
        }
    }
    vec![cabin, hull(0.5 * (lo + hi))]
}

/// The cabin boat as a float result: design waterline from the carved boat's heave
/// equilibrium upright (keel::hydro), where it floats level.
pub fn write_float_dir(dir: &Path) {
    write_float_dir_off(dir, 0.0);
}

/// [`write_float_dir`] with the design waterline `off` mm above where the carved boat floats:
/// a result whose carving missed its draft.
pub fn write_float_dir_off(dir: &Path, off: f64) {
    let outer = cabin_boat();
    let voids = cabin_boat_voids();
    let after = props(&outer, &[&voids[0], &voids[1]], BOAT_DENSITY);
    let waterline = keel::hydro::equilibrium_draft(&outer, after.mass, 1000.0).unwrap() + off;
    let input = Input { draft_mm: Some(waterline), ..input(BOAT_DENSITY, 1000.0) };
    write_result_dir(dir, App::Float, &outer, &[&voids[0], &voids[1]], input, Some(waterline));
}

/// A float result awash: a 60 × 40 × 20 mm box with a small cubic void, of the density that
/// floats it with 0.06 mm of freeboard. Released heeled 10° it goes fully under and rises
/// again (lighter than the water it then displaces).
pub fn write_float_awash_dir(dir: &Path) {
    let outer = shapes::cuboid(DVec3::new(-30.0, -20.0, 0.0), DVec3::new(30.0, 20.0, 20.0));
    let void = shapes::cuboid(DVec3::new(-2.0, -2.0, 8.0), DVec3::new(2.0, 2.0, 12.0));
    let draft = 19.94;
    let density = 1000.0 * (60.0 * 40.0 * draft) / (60.0 * 40.0 * 20.0 - 64.0);
    let input = Input { draft_mm: Some(draft), ..input(density, 1000.0) };
    write_result_dir(dir, App::Float, &outer, &[&void], input, Some(draft));
}

/// Rotation helper for tests.
pub fn rot_x(deg: f64) -> DMat3 {
    DMat3::from_rotation_x(deg.to_radians())
}
