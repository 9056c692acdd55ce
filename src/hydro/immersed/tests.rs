use super::*;
use crate::hydro::testing::{cap_centroid_below_centre, cap_volume, inradius};
use crate::mass::moments::basis;
use crate::mesh::shapes;
use glam::DMat3;
use std::f64::consts::PI;

fn assert_moments_close(got: &Moments, want: &Moments, rel: f64, what: &str) {
    let scale = want.max_abs().max(got.max_abs()).max(1e-300);
    for k in 0..10 {
        let err = (got.0[k] - want.0[k]).abs();
        assert!(err <= rel * scale, "{what}: moment {k}: {} vs {} (err {err:e}, scale {scale:e})", got.0[k], want.0[k]);
    }
}

/// Area, centroid and central second moments of a simple polygon (counter-clockwise),
/// by a fan of triangles with ∫ x xᵀ dA = (A/12)(Σ v vᵀ + s sᵀ), s = a + b + c.
fn polygon_moments(pts: &[DVec2]) -> (f64, DVec2, DMat2) {
    let (mut area, mut first, mut second) = (0.0, DVec2::ZERO, DMat2::ZERO);
    let outer = |v: DVec2| DMat2::from_cols(v * v.x, v * v.y);
    for k in 1..pts.len() - 1 {
        let (a, b, c) = (pts[0], pts[k], pts[k + 1]);
        let at = 0.5 * (b - a).perp_dot(c - a);
        let s = a + b + c;
        area += at;
        first += at * s / 3.0;
        second += (outer(a) + outer(b) + outer(c) + outer(s)) * (at / 12.0);
    }
    let c = first / area;
    (area, c, second - outer(c) * area)
}

/// Sutherland–Hodgman clip of a polygon to {p.y ≤ h} (test-side, 2-D).
fn clip_below(poly: &[DVec2], h: f64) -> Vec<DVec2> {
    let mut out = Vec::new();
    for i in 0..poly.len() {
        let (p, q) = (poly[i], poly[(i + 1) % poly.len()]);
        if p.y <= h {
            out.push(p);
        }
        if (p.y - h) * (q.y - h) < 0.0 {
            out.push(p + (q - p) * ((h - p.y) / (q.y - p.y)));
        }
    }
    out
}

/// Moments of {p ∈ [0, size] : n·p ≤ d} by inclusion–exclusion over the box corners:
/// 1[0 ≤ p ≤ s] = Σ_ε (−1)^|ε| 1[p ≥ v_ε], and {p ≥ v, n·p ≤ d} is a corner simplex
/// (for n > 0; axes with n_i < 0 are reflected first). Needs every n_i ≠ 0. Each simplex
/// is mapped to the world by `p ↦ r p + t` before summing. Also returns the sum of the
/// simplices' largest moments: the simplices can be far larger than the box when some
/// n_i is small, and the sum cancels, so the reference is only good to ~1e-16 of that.
fn box_halfspace_moments(size: DVec3, n: DVec3, d: f64, r: DMat3, t: DVec3) -> (Moments, f64) {
    let flip = [n.x < 0.0, n.y < 0.0, n.z < 0.0];
    let np = n.abs();
    let dp = d - (0..3).filter(|&i| flip[i]).map(|i| n[i] * size[i]).sum::<f64>();
    let back = |q: DVec3| DVec3::from_array(std::array::from_fn(|i| if flip[i] { size[i] - q[i] } else { q[i] }));
    let (mut acc, mut cond) = (Moments::ZERO, 0.0);
    for eps in 0..8u32 {
        let v = DVec3::from_array(std::array::from_fn(|i| if eps >> i & 1 == 1 { size[i] } else { 0.0 }));
        let rr = dp - np.dot(v);
        if rr <= 0.0 {
            continue;
        }
        let legs = DVec3::splat(rr) / np;
        let world = |q: DVec3| r * back(q) + t;
        let mut m = Moments::tetrahedron(
            world(v),
            world(v + DVec3::X * legs.x),
            world(v + DVec3::Y * legs.y),
            world(v + DVec3::Z * legs.z),
        );
        if m.volume() < 0.0 {
            m = -m;
        }
        cond += m.max_abs();
        acc += if eps.count_ones() % 2 == 0 { m } else { -m };
    }
    (acc, cond)
}

/// The deferred-factor tetrahedron sums agree with `Moments::tetrahedron`.
#[test]
fn tet_sums_match_moments_tetrahedron() {
    let pts = [
        DVec3::new(1.0, 2.0, -3.0),
        DVec3::new(-2.0, 0.5, -1.0),
        DVec3::new(0.3, -1.7, -0.2),
        DVec3::new(4.0, 1.0, -2.0),
    ];
    let mut sums = TetSums::default();
    sums.add::<true>(pts[0], pts[1], pts[2]);
    sums.add::<true>(pts[1], pts[3], pts[2]);
    let want = Moments::tetrahedron(DVec3::ZERO, pts[0], pts[1], pts[2])
        + Moments::tetrahedron(DVec3::ZERO, pts[1], pts[3], pts[2]);
    assert_moments_close(&sums.moments(), &want, 1e-15, "tetrahedra");
}

/// An axis-aligned box cut at several depths: the immersed part is the box
/// [lo, (hi.x, hi.y, h)], the waterplane the full L×B rectangle.
#[test]
fn axis_aligned_box_is_exact_at_every_depth() {
    let (lo, hi) = (DVec3::new(-30.0, 5.0, -4.0), DVec3::new(90.0, 45.0, 26.0));
    let (l, b) = (hi.x - lo.x, hi.y - lo.y);
    for mesh in [shapes::cuboid(lo, hi), shapes::subdivided_cuboid(lo, hi, 4)] {
        for k in 1..4 {
            // Mid-depths, and (for the subdivided box) planes through rows of vertices.
            for h in [lo.z + (hi.z - lo.z) * (k as f64 / 4.0), lo.z + 0.3137 * k as f64 * 9.0] {
                let imm = immersed(&mesh, h);
                let want = crate::mass::moments::box_closed_form(lo, DVec3::new(hi.x, hi.y, h));
                assert_moments_close(&imm.moments, &want, 1e-14, "box");
                let wp = imm.waterplane;
                assert!((wp.area - l * b).abs() < 1e-12 * l * b, "area {}", wp.area);
                assert!((wp.centroid - DVec2::new(30.0, 25.0)).length() < 1e-12 * l);
                let (sxx, syy) = (b * l.powi(3) / 12.0, l * b.powi(3) / 12.0);
                assert!((wp.second.x_axis.x - sxx).abs() < 1e-12 * sxx);
                assert!((wp.second.y_axis.y - syy).abs() < 1e-12 * sxx);
                assert!(wp.second.x_axis.y.abs() < 1e-12 * sxx && wp.second.y_axis.x.abs() < 1e-12 * sxx);
            }
        }
        // Dry, touching at the bottom (zero volume, the bottom as waterplane), deck
        // exactly at the plane and above it (whole box, no waterplane).
        let dry = immersed(&mesh, lo.z - 1.0);
        assert_eq!(dry.moments, Moments::ZERO);
        assert_eq!(dry.waterplane.area, 0.0);
        let touching = immersed(&mesh, lo.z);
        assert!(touching.volume().abs() < 1e-9, "{}", touching.volume());
        assert!((touching.waterplane.area - l * b).abs() < 1e-9);
        for h in [hi.z, hi.z + 3.0] {
            let full = immersed(&mesh, h);
            assert_moments_close(&full.moments, &crate::mass::moments::box_closed_form(lo, hi), 1e-14, "submerged");
            assert_eq!(full.waterplane.area, 0.0);
        }
    }
}

/// A box heeled about its long axis (x) is a prism: the immersed cross-section is the
/// turned rectangle clipped to z ≤ h (a polygon computed independently), the volume is
/// L × its area, and the waterplane is the L × chord rectangle.
#[test]
fn box_heeled_about_its_axis_matches_the_prism() {
    let (l, b, d) = (120.0, 40.0, 30.0);
    let body = shapes::cuboid(DVec3::new(0.0, -b / 2.0, -d / 2.0), DVec3::new(l, b / 2.0, d / 2.0));
    for theta_deg in [10.0f64, 30.0, 45.0, 77.0] {
        let th = theta_deg.to_radians();
        let mesh = body.transformed(DMat3::from_rotation_x(th), DVec3::new(0.0, 3.0, 1.0));
        let (s, c) = th.sin_cos();
        // Cross-section corners (y, z), counter-clockwise seen from +x, turned and moved.
        let rect: Vec<DVec2> = [(-b / 2.0, -d / 2.0), (b / 2.0, -d / 2.0), (b / 2.0, d / 2.0), (-b / 2.0, d / 2.0)]
            .iter()
            .map(|&(y, z)| DVec2::new(c * y - s * z + 3.0, s * y + c * z + 1.0))
            .collect();
        let zmin = rect.iter().map(|p| p.y).fold(f64::INFINITY, f64::min);
        let zmax = rect.iter().map(|p| p.y).fold(f64::NEG_INFINITY, f64::max);
        // Generic depths, and planes exactly through the two middle rows of vertices,
        // where triangles of the end faces straddle the plane through one of their corners.
        let mut zs: Vec<f64> = mesh.positions.iter().map(|p| p.z).collect();
        zs.sort_by(f64::total_cmp);
        let planes =
            [zmin + 0.13 * (zmax - zmin), zmin + 0.5 * (zmax - zmin), zmin + 0.71 * (zmax - zmin), zs[2], zs[4]];
        for h in planes {
            let section = clip_below(&rect, h);
            let (a2, c2, _) = polygon_moments(&section);
            let imm = immersed(&mesh, h);
            assert!(
                (imm.volume() - l * a2).abs() < 1e-12 * l * b * d,
                "θ={theta_deg} V {} vs {}",
                imm.volume(),
                l * a2
            );
            let want_c = DVec3::new(l / 2.0, c2.x, c2.y);
            assert!((imm.cob() - want_c).length() < 1e-12 * l, "θ={theta_deg}: {} vs {want_c}", imm.cob());
            // Waterplane: chord of the section at z = h.
            let ys: Vec<f64> = section.iter().filter(|p| (p.y - h).abs() < 1e-9).map(|p| p.x).collect();
            let (y0, y1) = ys.iter().fold((f64::INFINITY, f64::NEG_INFINITY), |(a, b), &y| (a.min(y), b.max(y)));
            let w = y1 - y0;
            let wp = imm.waterplane;
            assert!((wp.area - l * w).abs() < 1e-12 * l * b, "area {} vs {}", wp.area, l * w);
            assert!((wp.centroid - DVec2::new(l / 2.0, 0.5 * (y0 + y1))).length() < 1e-12 * l);
            assert!((wp.second.y_axis.y - l * w.powi(3) / 12.0).abs() < 1e-11 * l * b.powi(3));
            assert!((wp.second.x_axis.x - w * l.powi(3) / 12.0).abs() < 1e-11 * b * l.powi(3));
            assert!(wp.second.x_axis.y.abs() < 1e-11 * b * l.powi(3));
        }
    }
}

/// A box in a general pose: all ten moments against the inclusion–exclusion closed form,
/// the waterplane against the polygon of the edges' crossings with the plane.
#[test]
fn box_in_general_pose_matches_inclusion_exclusion() {
    let size = DVec3::new(120.0, 40.0, 30.0);
    let body = shapes::cuboid(DVec3::ZERO, size);
    let poses = [
        (
            DMat3::from_euler(glam::EulerRot::XYZ, 10f64.to_radians(), 4f64.to_radians(), 0.3),
            DVec3::new(-60.0, -20.0, -15.0),
        ),
        (
            DMat3::from_euler(glam::EulerRot::XYZ, 30f64.to_radians(), -12f64.to_radians(), 1.1),
            DVec3::new(5.0, 2.0, -9.0),
        ),
        (DMat3::from_euler(glam::EulerRot::ZYX, 2.0, 0.7, -2.4), DVec3::new(100.0, -50.0, 20.0)),
    ];
    let mut worst_conditioned = 0.0f64;
    for (r, t) in poses {
        let mesh = body.transformed(r, t);
        // `shapes::cuboid` numbers its corners by bits (x, y, z), as the loops below do.
        let corners = mesh.positions.clone();
        let zmin = corners.iter().map(|p| p.z).fold(f64::INFINITY, f64::min);
        let zmax = corners.iter().map(|p| p.z).fold(f64::NEG_INFINITY, f64::max);
        let n = r.transpose() * DVec3::Z; // world z in the body frame
        let mut zs: Vec<f64> = mesh.positions.iter().map(|p| p.z).collect();
        zs.sort_by(f64::total_cmp);
        let planes = [0.05, 0.37, 0.5, 0.9].map(|f| zmin + f * (zmax - zmin));
        // Also planes exactly through a vertex (the mesh's own coordinates).
        for h in planes.into_iter().chain([zs[1], zs[3], zs[6]]) {
            let (want, cond) = box_halfspace_moments(size, n, h - t.z, r, t);
            let imm = immersed(&mesh, h);
            let tol = 1e-12 * want.max_abs() + 1e-14 * cond;
            if cond <= 20.0 * want.max_abs() {
                let err = (0..10).map(|k| (imm.moments.0[k] - want.0[k]).abs()).fold(0.0, f64::max);
                worst_conditioned = worst_conditioned.max(err / want.max_abs());
            }
            for k in 0..10 {
                let err = (imm.moments.0[k] - want.0[k]).abs();
                assert!(
                    err <= tol,
                    "h={h}: moment {k}: {} vs {} (err {err:e}, tol {tol:e})",
                    imm.moments.0[k],
                    want.0[k]
                );
            }
            // Waterplane: crossings of the 12 edges, sorted by angle about their mean.
            let mut pts: Vec<DVec2> =
                mesh.positions.iter().filter(|p| p.z == h).map(|p| DVec2::new(p.x, p.y)).collect();
            for i in 0..8usize {
                for bit in 0..3 {
                    let j = i | (1 << bit);
                    if j != i {
                        let (p, q) = (corners[i], corners[j]);
                        if (p.z - h) * (q.z - h) < 0.0 {
                            let x = p + (q - p) * ((h - p.z) / (q.z - p.z));
                            pts.push(DVec2::new(x.x, x.y));
                        }
                    }
                }
            }
            let mean = pts.iter().copied().sum::<DVec2>() / pts.len() as f64;
            pts.sort_by(|a, b| (*a - mean).to_angle().total_cmp(&(*b - mean).to_angle()));
            let (area, c, second) = polygon_moments(&pts);
            let wp = imm.waterplane;
            assert!((wp.area - area).abs() < 1e-12 * size.x * size.y, "area {} vs {area}", wp.area);
            assert!((wp.centroid - c).length() < 1e-12 * size.x);
            for (g, w) in [
                (wp.second.x_axis.x, second.x_axis.x),
                (wp.second.y_axis.x, second.y_axis.x),
                (wp.second.y_axis.y, second.y_axis.y),
            ] {
                assert!((g - w).abs() < 1e-11 * size.x.powi(3) * size.y, "second {g} vs {w}");
            }
        }
    }
    eprintln!("posed box: worst moment error {worst_conditioned:.1e} of the largest moment (where the reference is well conditioned)");
}

/// Below plus above is the whole, for any closed mesh and any plane, also through rows
/// of vertices; both sides see the same waterplane. "Above" is computed as the part
/// below −h of the mesh mirrored in z.
#[test]
fn below_plus_above_is_the_whole() {
    let r = DMat3::from_euler(glam::EulerRot::XYZ, 0.4, -0.9, 2.2);
    let meshes = [
        (shapes::torus(30.0, 10.0, 48, 24), vec![0.0, 3.7, -9.99]),
        (shapes::dumbbell(20.0, 6.0, 10.0, 32), vec![20.0, 41.5, 50.3]),
        (shapes::boat_hull(100.0, 35.0, 20.0, 48), vec![0.0, 7.5, 20.0]),
        (shapes::icosphere(10.0, 2).transformed(r, DVec3::new(1.0, 2.0, 3.0)), vec![3.0, 5.5]),
        (shapes::torus(30.0, 10.0, 40, 20).transformed(r, DVec3::ZERO), vec![0.0, 12.0]),
    ];
    for (mesh, planes) in meshes {
        let whole = Moments::of_mesh(&mesh);
        let mut mirrored = mesh.transformed(DMat3::from_diagonal(DVec3::new(1.0, 1.0, -1.0)), DVec3::ZERO);
        mirrored.reverse_orientation();
        for h in planes {
            let below = immersed(&mesh, h);
            let above_m = immersed(&mirrored, -h);
            // Undo the mirror: z-odd moments change sign.
            let mut above = above_m.moments;
            for k in [3, 8, 9] {
                above.0[k] = -above.0[k];
            }
            assert_moments_close(&(below.moments + above), &whole, 1e-13, "below + above");
            let (a, b) = (below.waterplane, above_m.waterplane);
            assert!(
                (a.area - b.area).abs() <= 1e-12 * whole.volume().powf(2.0 / 3.0),
                "h={h}: {} vs {}",
                a.area,
                b.area
            );
            if a.area > 0.0 {
                assert!((a.centroid - b.centroid).length() < 1e-10 * (1.0 + a.centroid.length()));
                let s = a.second.x_axis.x.abs() + a.second.y_axis.y.abs();
                assert!((a.second.x_axis.x - b.second.x_axis.x).abs() < 1e-11 * s);
                assert!((a.second.y_axis.y - b.second.y_axis.y).abs() < 1e-11 * s);
                assert!((a.second.x_axis.y - b.second.x_axis.y).abs() < 1e-11 * s);
            }
        }
    }
}

/// The torus cut through its equator has an annular waterplane, a hole included:
/// area π((R+r)² − (R−r)²) for the exact torus; the faceted one lies within the
/// polygon radii (inscribed outer polygon, the inner ring's polygon).
#[test]
fn torus_waterplane_is_an_annulus() {
    let (big, r, n) = (30.0, 10.0, 256usize);
    let mesh = shapes::torus(big, r, n, 16);
    let wp = immersed(&mesh, 0.0).waterplane;
    // The section at z = 0 is exactly the ring between the n-gons of circumradius R ± r.
    let a = 2.0 * PI / n as f64;
    let ngon = |rad: f64| 0.5 * n as f64 * rad * rad * a.sin();
    let want = ngon(big + r) - ngon(big - r);
    assert!((wp.area - want).abs() < 1e-10 * want, "{} vs {want}", wp.area);
    assert!(wp.centroid.length() < 1e-10);
    let ngon_i = |rad: f64| n as f64 * rad.powi(4) / 24.0 * a.sin() * (2.0 + a.cos());
    let want_i = ngon_i(big + r) - ngon_i(big - r);
    assert!((wp.second.x_axis.x - want_i).abs() < 1e-10 * want_i);
    assert!((wp.second.y_axis.y - want_i).abs() < 1e-10 * want_i);
}

/// A sphere of radius R cut at signed height s above its centre, in several poses.
/// The icosphere contains the ball of its inradius r_in and lies in the ball of R, so its
/// immersed volume lies between the caps of depth r_in + s and R + s, and its waterplane
/// area between π(r_in² − s²) and π(R² − s²): rigorous brackets, whatever the pose.
/// The centre of buoyancy has no closed-form bracket; it is checked against the exact
/// cap centroid within the faceting depth ε = R − r_in.
#[test]
fn sphere_cap_within_faceting_brackets() {
    let radius = 50.0;
    let base = shapes::icosphere(radius, 5);
    let r_in = inradius(&base);
    let eps = radius - r_in;
    let v_poly = base.signed_volume();
    let v_ball = 4.0 / 3.0 * PI * radius.powi(3);
    eprintln!(
        "icosphere level 5, R = {radius}: faceting depth ε = R − r_in = {eps:.5} mm; full volume ratio {:.7}",
        v_poly / v_ball
    );
    let centre = DVec3::new(3.0, -4.0, 7.0);
    let rotations = [
        DMat3::IDENTITY,
        DMat3::from_euler(glam::EulerRot::XYZ, 0.3, 0.2, 0.1),
        DMat3::from_euler(glam::EulerRot::ZYX, 1.7, -0.6, 2.9),
    ];
    let (mut worst_v, mut worst_c, mut worst_a) = (0.0f64, 0.0f64, 0.0f64);
    for rot in rotations {
        let mesh = base.transformed(rot, centre);
        for s in [-45.0, -33.3, -10.0, 0.0, 12.5, 41.0] {
            let imm = immersed(&mesh, centre.z + s);
            let (v_lo, v_hi) = (cap_volume(r_in, r_in + s), cap_volume(radius, radius + s));
            assert!(imm.volume() >= v_lo && imm.volume() <= v_hi, "s={s}: {v_lo} ≤ {} ≤ {v_hi}", imm.volume());
            let a = imm.waterplane.area;
            let (a_lo, a_hi) = (PI * (r_in * r_in - s * s), PI * (radius * radius - s * s));
            assert!(a >= a_lo && a <= a_hi, "s={s}: {a_lo} ≤ {a} ≤ {a_hi}");
            let exact_c = centre - DVec3::Z * cap_centroid_below_centre(radius, radius + s);
            let dc = (imm.cob() - exact_c).length();
            assert!(dc < eps, "s={s}: centroid off by {dc}");
            let wc = (imm.waterplane.centroid - DVec2::new(centre.x, centre.y)).length();
            assert!(wc < eps, "s={s}: waterplane centroid off by {wc}");
            worst_v = worst_v.max((imm.volume() - v_hi).abs() / v_hi);
            worst_c = worst_c.max(dc);
            worst_a = worst_a.max((a_hi - a) / a_hi);
        }
    }
    eprintln!("sphere caps: worst relative volume deficit {worst_v:.2e}, area deficit {worst_a:.2e}, COB error {worst_c:.2e} mm");
}

/// Moving the body horizontally or turning it about z moves its immersed part the same way.
#[test]
fn immersed_moments_follow_horizontal_motion_and_yaw() {
    let base = shapes::boat_hull(100.0, 35.0, 20.0, 40);
    let h = 8.25;
    let before = immersed(&base, h);
    let (r, t) = (DMat3::from_rotation_z(0.8), DVec3::new(13.0, -7.0, 0.0));
    let after = immersed(&base.transformed(r, t), h);
    assert_moments_close(&after.moments, &before.moments.rotated(r).translated(t), 1e-12, "moved");
    let (wa, wb) = (after.waterplane, before.waterplane);
    assert!((wa.area - wb.area).abs() < 1e-12 * wb.area);
    let c = r * DVec3::new(wb.centroid.x, wb.centroid.y, 0.0) + t;
    assert!((wa.centroid - DVec2::new(c.x, c.y)).length() < 1e-10);
    let r2 = glam::DMat2::from_angle(0.8);
    let s = r2 * wb.second * r2.transpose();
    assert!((wa.second - s).abs().to_cols_array().iter().all(|&e| e < 1e-9 * wb.second.x_axis.x));
}

/// d/dh of each immersed volume moment is the integral of the same function over the
/// waterplane (at z = h): checks all ten moments against the waterplane by central
/// differences, on a sphere and a hull in oblique poses.
#[test]
fn waterline_derivative_of_moments_is_the_waterplane() {
    let rot = DMat3::from_euler(glam::EulerRot::XYZ, 0.25, -0.4, 0.9);
    for (mesh, h) in [
        (shapes::icosphere(20.0, 3).transformed(rot, DVec3::new(2.0, 1.0, 0.0)), 4.321),
        (shapes::boat_hull(100.0, 35.0, 20.0, 40).transformed(rot, DVec3::ZERO), 1.234),
    ] {
        let dh = 1e-4;
        let (up, dn) = (immersed(&mesh, h + dh), immersed(&mesh, h - dh));
        let wp = immersed(&mesh, h).waterplane;
        let (a, c, s) = (wp.area, wp.centroid, wp.second);
        let want = [
            a,
            a * c.x,
            a * c.y,
            a * h,
            s.x_axis.x + a * c.x * c.x,
            s.y_axis.y + a * c.y * c.y,
            a * h * h,
            s.x_axis.y + a * c.x * c.y,
            a * c.y * h,
            a * c.x * h,
        ];
        // Each derivative is at most A·max|f| over the section: size it by the mesh's extent.
        let size = mesh.bbox().diagonal();
        let f_max = basis(DVec3::new(c.x, c.y, h)).iter().fold(0.0f64, |m, v| m.max(v.abs())).max(size * size);
        for (k, want_k) in want.iter().enumerate() {
            let fd = (up.moments.0[k] - dn.moments.0[k]) / (2.0 * dh);
            assert!((fd - want_k).abs() < 1e-7 * a * f_max, "k={k}: FD {fd} vs waterplane {want_k}");
        }
    }
}

/// Heeling by dθ about x through a point G changes the immersed volume by
/// −A (c_y − G_y) dθ (the two wedges of the waterplane), and about y by +A (c_x − G_x) dθ.
#[test]
fn heel_derivative_of_volume_is_the_waterplane_first_moment() {
    let mesh =
        shapes::boat_hull(100.0, 35.0, 20.0, 48).transformed(DMat3::from_rotation_x(0.3), DVec3::new(0.0, 0.0, -3.0));
    let g = DVec3::new(4.0, 1.5, 8.0);
    let h = 5.0;
    let wp = immersed(&mesh, h).waterplane;
    let d = 1e-6;
    for (axis, want) in [(DVec3::X, -wp.area * (wp.centroid.y - g.y)), (DVec3::Y, wp.area * (wp.centroid.x - g.x))] {
        let turned = |a: f64| {
            let r = DMat3::from_axis_angle(axis, a);
            immersed(&mesh.transformed(r, g - r * g), h).volume()
        };
        let fd = (turned(d) - turned(-d)) / (2.0 * d);
        assert!((fd - want).abs() < 1e-5 * wp.area * 50.0, "{axis}: FD {fd} vs {want}");
    }
}

/// Timing of one immersed-part evaluation on a level-6 icosphere (81 920 triangles) and a
/// 10 240-triangle one, for the record; prints, asserts only correctness.
#[test]
#[ignore = "a timing, not a check (`keel bench` times whole carvings); run with --ignored --nocapture"]
fn immersed_timing() {
    for level in [5u32, 6] {
        let mesh = shapes::icosphere(50.0, level);
        let reps = if level == 6 { 50 } else { 200 };
        let start = std::time::Instant::now();
        let mut v = 0.0;
        for i in 0..reps {
            v += immersed(&mesh, -10.0 + 1e-3 * i as f64).volume();
        }
        let per = start.elapsed().as_secs_f64() / reps as f64;
        let start = std::time::Instant::now();
        for i in 0..reps {
            v -= immersed_first_parts(&mesh.positions, &mesh.triangles, -10.0 + 1e-3 * i as f64).volume();
        }
        let first = start.elapsed().as_secs_f64() / reps as f64;
        eprintln!(
            "immersed: {} triangles: {:.1} µs per call ({:.1} µs without second moments)",
            mesh.triangle_count(),
            per * 1e6,
            first * 1e6
        );
        assert!(v.abs() < 1e-6);
    }
    let mesh = shapes::icosphere(50.0, 4); // 5 120 triangles
    let mut m2 = mesh.clone();
    m2.append(&shapes::icosphere(50.0, 4).transformed(DMat3::IDENTITY, DVec3::new(200.0, 0.0, 0.0)));
    let start = std::time::Instant::now();
    for i in 0..1000 {
        std::hint::black_box(immersed(&m2, 1e-3 * i as f64));
    }
    eprintln!("immersed: {} triangles: {:.1} µs per call", m2.triangle_count(), start.elapsed().as_secs_f64() * 1e3);
}
