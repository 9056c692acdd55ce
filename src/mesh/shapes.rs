//! Procedural test shapes, closed and outward-oriented, in millimetres.
//! Tests and demos use these so that nothing depends on files.

use super::TriMesh;
use glam::{DVec2, DVec3};
use std::collections::HashMap;
use std::f64::consts::PI;

/// Axis-aligned box with corners `lo` and `hi` (mm; 8 vertices, 12 triangles).
pub fn cuboid(lo: DVec3, hi: DVec3) -> TriMesh {
    let p = |i: u32| {
        DVec3::new(
            if i & 1 == 0 { lo.x } else { hi.x },
            if i & 2 == 0 { lo.y } else { hi.y },
            if i & 4 == 0 { lo.z } else { hi.z },
        )
    };
    let positions = (0..8).map(p).collect();
    let triangles = vec![
        [0, 2, 1],
        [1, 2, 3], // z = lo
        [4, 5, 6],
        [5, 7, 6], // z = hi
        [0, 1, 4],
        [1, 5, 4], // y = lo
        [2, 6, 3],
        [3, 6, 7], // y = hi
        [0, 4, 2],
        [2, 4, 6], // x = lo
        [1, 3, 5],
        [3, 7, 5], // x = hi
    ];
    TriMesh::new(positions, triangles)
}

/// Box with corners `lo` and `hi` (mm) and `n` subdivisions along each edge (more, smaller
/// triangles; same solid).
pub fn subdivided_cuboid(lo: DVec3, hi: DVec3, n: usize) -> TriMesh {
    let n = n.max(1);
    let mut mesh = TriMesh::default();
    let mut index: HashMap<[i64; 3], u32> = HashMap::new();
    let mut vid = |g: [i64; 3], mesh: &mut TriMesh| -> u32 {
        *index.entry(g).or_insert_with(|| {
            let f = |k: usize| g[k] as f64 / n as f64;
            mesh.positions.push(lo + (hi - lo) * DVec3::new(f(0), f(1), f(2)));
            (mesh.positions.len() - 1) as u32
        })
    };
    let n = n as i64;
    // Each face: axis a fixed at 0 or n, (u, v) over the other two, oriented outward.
    for axis in 0..3 {
        for side in [0, n] {
            let (ua, va) = ((axis + 1) % 3, (axis + 2) % 3);
            for i in 0..n {
                for j in 0..n {
                    let g = |di: i64, dj: i64| {
                        let mut c = [0i64; 3];
                        c[axis] = side;
                        c[ua] = i + di;
                        c[va] = j + dj;
                        c
                    };
                    let q = [g(0, 0), g(1, 0), g(1, 1), g(0, 1)];
                    let q: Vec<u32> = q.iter().map(|&c| vid(c, &mut mesh)).collect();
                    if side == n {
                        mesh.triangles.push([q[0], q[1], q[2]]);
                        mesh.triangles.push([q[0], q[2], q[3]]);
                    } else {
                        mesh.triangles.push([q[0], q[2], q[1]]);
                        mesh.triangles.push([q[0], q[3], q[2]]);
                    }
                }
            }
        }
    }
    mesh
}

/// Sphere of radius `r` centred at the origin: an icosahedron subdivided `level`
/// times (20·4^level triangles), vertices on the sphere.
pub fn icosphere(r: f64, level: u32) -> TriMesh {
    let t = (1.0 + 5f64.sqrt()) / 2.0;
    let mut positions: Vec<DVec3> = [
        (-1.0, t, 0.0),
        (1.0, t, 0.0),
        (-1.0, -t, 0.0),
        (1.0, -t, 0.0),
        (0.0, -1.0, t),
        (0.0, 1.0, t),
        (0.0, -1.0, -t),
        (0.0, 1.0, -t),
        (t, 0.0, -1.0),
        (t, 0.0, 1.0),
        (-t, 0.0, -1.0),
        (-t, 0.0, 1.0),
    ]
    .iter()
    .map(|&(x, y, z)| DVec3::new(x, y, z).normalize())
    .collect();
    let mut triangles: Vec<[u32; 3]> = vec![
        [0, 11, 5],
        [0, 5, 1],
        [0, 1, 7],
        [0, 7, 10],
        [0, 10, 11],
        [1, 5, 9],
        [5, 11, 4],
        [11, 10, 2],
        [10, 7, 6],
        [7, 1, 8],
        [3, 9, 4],
        [3, 4, 2],
        [3, 2, 6],
        [3, 6, 8],
        [3, 8, 9],
        [4, 9, 5],
        [2, 4, 11],
        [6, 2, 10],
        [8, 6, 7],
        [9, 8, 1],
    ];
    for _ in 0..level {
        let mut mid: HashMap<(u32, u32), u32> = HashMap::new();
        let mut next = Vec::with_capacity(triangles.len() * 4);
        let mut midpoint = |a: u32, b: u32, positions: &mut Vec<DVec3>| -> u32 {
            let key = (a.min(b), a.max(b));
            *mid.entry(key).or_insert_with(|| {
                positions.push(((positions[a as usize] + positions[b as usize]) * 0.5).normalize());
                (positions.len() - 1) as u32
            })
        };
        for &[a, b, c] in &triangles {
            let ab = midpoint(a, b, &mut positions);
            let bc = midpoint(b, c, &mut positions);
            let ca = midpoint(c, a, &mut positions);
            next.extend_from_slice(&[[a, ab, ca], [b, bc, ab], [c, ca, bc], [ab, bc, ca]]);
        }
        triangles = next;
    }
    for p in &mut positions {
        *p *= r;
    }
    TriMesh::new(positions, triangles)
}

/// Ellipsoid with semi-axes `axes` (mm) centred at the origin (a scaled icosphere).
pub fn ellipsoid(axes: DVec3, level: u32) -> TriMesh {
    let mut m = icosphere(1.0, level);
    for p in &mut m.positions {
        *p *= axes;
    }
    m
}

/// Surface of revolution about z of a profile `(radius, z)` running from bottom to
/// top; profile points of radius 0 become poles. `segments` around the axis.
pub fn revolve(profile: &[(f64, f64)], segments: usize) -> TriMesh {
    let segments = segments.max(3);
    let mut mesh = TriMesh::default();
    // For each profile point, the vertex ids around the ring (one id for a pole).
    let mut rings: Vec<Vec<u32>> = Vec::new();
    for &(r, z) in profile {
        if r <= 0.0 {
            mesh.positions.push(DVec3::new(0.0, 0.0, z));
            rings.push(vec![(mesh.positions.len() - 1) as u32; segments]);
        } else {
            let start = mesh.positions.len() as u32;
            for j in 0..segments {
                let a = 2.0 * PI * j as f64 / segments as f64;
                mesh.positions.push(DVec3::new(r * a.cos(), r * a.sin(), z));
            }
            rings.push((start..start + segments as u32).collect());
        }
    }
    for i in 0..rings.len() - 1 {
        let (lo, hi) = (&rings[i], &rings[i + 1]);
        for j in 0..segments {
            let k = (j + 1) % segments;
            // Quad (lo j, lo k, hi k, hi j); normal = ∂φ × ∂s points outward.
            if lo[j] != lo[k] {
                mesh.triangles.push([lo[j], lo[k], hi[k]]);
            }
            if hi[j] != hi[k] {
                mesh.triangles.push([lo[j], hi[k], hi[j]]);
            }
        }
    }
    mesh
}

/// Upright cylinder of radius `r` and height `h`, base at z = 0.
pub fn cylinder(r: f64, h: f64, segments: usize) -> TriMesh {
    revolve(&[(0.0, 0.0), (r, 0.0), (r, h), (0.0, h)], segments)
}

/// Cone with base radius `r` at z = 0 and apex at z = `h`.
pub fn cone(r: f64, h: f64, segments: usize) -> TriMesh {
    revolve(&[(0.0, 0.0), (r, 0.0), (0.0, h)], segments)
}

/// Capsule: a cylinder of radius `r` and straight length `len` with hemispherical
/// ends, axis z, lowest point at z = 0.
pub fn capsule(r: f64, len: f64, segments: usize) -> TriMesh {
    let rings = (segments / 4).max(2);
    let mut profile = Vec::new();
    for i in 0..=rings {
        let a = -PI / 2.0 + PI / 2.0 * i as f64 / rings as f64;
        profile.push((r * a.cos(), r + r * a.sin()));
    }
    for i in 0..=rings {
        let a = PI / 2.0 * i as f64 / rings as f64;
        profile.push((r * a.cos(), r + len + r * a.sin()));
    }
    profile[0].0 = 0.0;
    profile.last_mut().unwrap().0 = 0.0;
    revolve(&profile, segments)
}

/// UV sphere of radius `r` centred at `(0, 0, r)` (lowest point at the origin).
pub fn uv_sphere(r: f64, rings: usize, segments: usize) -> TriMesh {
    let rings = rings.max(2);
    let profile: Vec<(f64, f64)> = (0..=rings)
        .map(|i| {
            let a = -PI / 2.0 + PI * i as f64 / rings as f64;
            let rr = if i == 0 || i == rings { 0.0 } else { r * a.cos() };
            (rr, r + r * a.sin())
        })
        .collect();
    revolve(&profile, segments)
}

/// Torus about z: tube radius `r` around a circle of radius `big_r`, centred at the origin.
pub fn torus(big_r: f64, r: f64, segments: usize, tube_segments: usize) -> TriMesh {
    let (n, m) = (segments.max(3), tube_segments.max(3));
    let mut positions = Vec::with_capacity(n * m);
    for i in 0..n {
        let phi = 2.0 * PI * i as f64 / n as f64;
        for j in 0..m {
            let psi = 2.0 * PI * j as f64 / m as f64;
            let rho = big_r + r * psi.cos();
            positions.push(DVec3::new(rho * phi.cos(), rho * phi.sin(), r * psi.sin()));
        }
    }
    let id = |i: usize, j: usize| ((i % n) * m + (j % m)) as u32;
    let mut triangles = Vec::with_capacity(2 * n * m);
    for i in 0..n {
        for j in 0..m {
            // ∂ψ × ∂φ points out of the tube.
            triangles.push([id(i, j), id(i, j + 1), id(i + 1, j + 1)]);
            triangles.push([id(i, j), id(i + 1, j + 1), id(i + 1, j)]);
        }
    }
    let mut mesh = TriMesh::new(positions, triangles);
    orient_outward(&mut mesh);
    mesh
}

/// Two spheres of radius `r` joined by a neck of radius `neck` along z; lowest point at z = 0.
/// A test shape whose void must pinch at the neck when the neck is thinner than the walls.
pub fn dumbbell(r: f64, neck: f64, gap: f64, segments: usize) -> TriMesh {
    let rings = (segments / 2).max(4);
    let neck = neck.min(0.95 * r);
    let a0 = (neck / r).asin(); // angle where the sphere meets the neck
    let mut profile = vec![(0.0, 0.0)];
    // Lower sphere, centre z = r, from the bottom pole up to the neck.
    for i in 1..=rings {
        let a = -PI / 2.0 + (PI - a0) * i as f64 / rings as f64; // up to π/2 - a0 from the top
        let a = a.min(PI / 2.0 - a0);
        profile.push((r * a.cos(), r + r * a.sin()));
    }
    let z_neck_lo = r + r * (PI / 2.0 - a0).sin();
    let z_neck_hi = z_neck_lo + gap;
    let c2 = z_neck_hi + r * (PI / 2.0 - a0).sin(); // upper sphere centre
    for i in 0..=rings {
        let a = -(PI / 2.0 - a0) + (PI - a0) * i as f64 / rings as f64;
        let a = a.min(PI / 2.0);
        let rr = if i == rings { 0.0 } else { r * a.cos() };
        profile.push((rr, c2 + r * a.sin()));
    }
    let _ = z_neck_hi;
    revolve(&profile, segments)
}

/// A simple boat hull: the lower half of a superellipsoid (length `length` along x,
/// beam `beam` along y, depth `depth`, in mm) with a flat deck; keel at z = 0, deck at z = depth.
pub fn boat_hull(length: f64, beam: f64, depth: f64, segments: usize) -> TriMesh {
    let (a, b, c) = (length / 2.0, beam / 2.0, depth);
    let (p_len, p_side) = (2.5f64, 4.0f64); // fuller sections than an ellipse, a finer bow
    let rings = (segments / 4).max(3);
    let n = segments.max(8);
    let spow = |v: f64, e: f64| v.signum() * v.abs().powf(e);
    let mut mesh = TriMesh::default();
    // Bottom pole (keel point), rings from the bottom up to the deck edge, deck centre.
    mesh.positions.push(DVec3::new(0.0, 0.0, 0.0));
    for i in 1..=rings {
        let theta = PI / 2.0 * i as f64 / rings as f64; // 0 at the keel, π/2 at the deck edge
        let (st, ct) = (theta.sin(), theta.cos());
        for j in 0..n {
            let phi = 2.0 * PI * j as f64 / n as f64;
            let horiz = spow(st, 2.0 / p_side);
            let x = a * horiz * spow(phi.cos(), 2.0 / p_len);
            let y = b * horiz * spow(phi.sin(), 2.0 / p_side);
            let z = c * (1.0 - spow(ct, 2.0 / p_side));
            mesh.positions.push(DVec3::new(x, y, z));
        }
    }
    mesh.positions.push(DVec3::new(0.0, 0.0, c));
    let ring = |i: usize, j: usize| (1 + (i - 1) * n + (j % n)) as u32;
    let top = (mesh.positions.len() - 1) as u32;
    for j in 0..n {
        mesh.triangles.push([0, ring(1, j + 1), ring(1, j)]);
        for i in 1..rings {
            mesh.triangles.push([ring(i, j), ring(i, j + 1), ring(i + 1, j + 1)]);
            mesh.triangles.push([ring(i, j), ring(i + 1, j + 1), ring(i + 1, j)]);
        }
        mesh.triangles.push([ring(rings, j), ring(rings, j + 1), top]);
    }
    orient_outward(&mut mesh);
    mesh
}

/// Triangles of a simple polygon (counter-clockwise, no repeated points) by ear clipping.
fn triangulate_polygon(poly: &[DVec2]) -> Vec<[u32; 3]> {
    let cross = |o: DVec2, a: DVec2, b: DVec2| (a - o).perp_dot(b - o);
    let mut idx: Vec<usize> = (0..poly.len()).collect();
    let mut out = Vec::new();
    while idx.len() > 3 {
        let n = idx.len();
        let ear = (0..n).find(|&i| {
            let (a, b, c) = (poly[idx[(i + n - 1) % n]], poly[idx[i]], poly[idx[(i + 1) % n]]);
            cross(a, b, c) > 0.0
                && idx.iter().all(|&j| {
                    let p = poly[j];
                    p == a || p == b || p == c || cross(a, b, p) < 0.0 || cross(b, c, p) < 0.0 || cross(c, a, p) < 0.0
                })
        });
        let Some(i) = ear else { break };
        out.push([idx[(i + n - 1) % n] as u32, idx[i] as u32, idx[(i + 1) % n] as u32]);
        idx.remove(i);
    }
    if idx.len() == 3 {
        out.push([idx[0] as u32, idx[1] as u32, idx[2] as u32]);
    }
    out
}

/// A prism: the simple polygon `poly` (counter-clockwise in the xy plane, mm) extruded from
/// z = `z0` to z = `z1`, with sharp edges (a reflex corner of the polygon is an inward
/// edge of the solid: the test case for walls in concave creases).
pub fn prism(poly: &[DVec2], z0: f64, z1: f64) -> TriMesh {
    let n = poly.len() as u32;
    let mut mesh = TriMesh::default();
    for &z in &[z0, z1] {
        mesh.positions.extend(poly.iter().map(|p| DVec3::new(p.x, p.y, z)));
    }
    for t in triangulate_polygon(poly) {
        mesh.triangles.push([t[0], t[2], t[1]]); // bottom, facing −z
        mesh.triangles.push([t[0] + n, t[1] + n, t[2] + n]);
    }
    for i in 0..n {
        let j = (i + 1) % n;
        mesh.triangles.push([i, j, j + n]);
        mesh.triangles.push([i, j + n, i + n]);
    }
    mesh
}

/// An L-shaped bracket of leg length `s` (mm), leg width `0.3 s` and thickness `0.4 s`.
pub fn l_bracket(s: f64) -> TriMesh {
    let w = 0.3 * s;
    let poly = [(0.0, 0.0), (s, 0.0), (s, w), (w, w), (w, s), (0.0, s)].map(|(x, y)| DVec2::new(x, y));
    prism(&poly, 0.0, 0.4 * s)
}

/// A block `s × 0.6 s × 0.5 s` (`s` in mm) with a rectangular groove along y on its top, `0.2 s` wide and
/// `0.25 s` deep.
pub fn grooved_block(s: f64) -> TriMesh {
    let (h, d, g) = (0.5 * s, 0.25 * s, 0.2 * s);
    let x0 = 0.5 * (s - g);
    let poly = [(0.0, 0.0), (s, 0.0), (s, h), (x0 + g, h), (x0 + g, h - d), (x0, h - d), (x0, h), (0.0, h)]
        .map(|(x, z)| DVec2::new(x, z));
    // Extrude the xz profile along y: build it in xy, then turn y into z.
    let m = prism(&poly, 0.0, 0.6 * s);
    let turn = glam::DMat3::from_cols(DVec3::X, DVec3::Z, -DVec3::Y);
    let mut m = m.transformed(turn, DVec3::new(0.0, 0.6 * s, 0.0));
    orient_outward(&mut m);
    m
}

/// Flips a closed mesh whose signed volume is negative.
pub fn orient_outward(mesh: &mut TriMesh) {
    if mesh.signed_volume() < 0.0 {
        mesh.reverse_orientation();
    }
}

/// Names accepted by [`by_name`].
pub const NAMES: &[&str] =
    &["box", "sphere", "ellipsoid", "cylinder", "cone", "capsule", "torus", "hull", "dumbbell", "bracket", "grooved"];

/// Builds a named shape from a size in mm (longest dimension about `size`) and a
/// resolution (`0` = default). Used by `keel shapes`.
pub fn by_name(name: &str, size: f64, resolution: u32) -> Option<TriMesh> {
    let s = size;
    let res = |d: u32| if resolution == 0 { d } else { resolution } as usize;
    Some(match name {
        "box" => cuboid(DVec3::ZERO, DVec3::new(s, 0.5 * s, 0.4 * s)),
        "sphere" => icosphere(s / 2.0, res(4) as u32),
        "ellipsoid" => ellipsoid(DVec3::new(s / 2.0, 0.3 * s, 0.2 * s), res(4) as u32),
        "cylinder" => cylinder(0.3 * s, s, res(64)),
        "cone" => cone(0.4 * s, s, res(64)),
        "capsule" => capsule(0.2 * s, 0.6 * s, res(48)),
        "torus" => torus(0.35 * s, 0.15 * s, res(64), res(64) / 2),
        "hull" => boat_hull(s, 0.35 * s, 0.2 * s, res(64)),
        "dumbbell" => dumbbell(0.25 * s, 0.06 * s, 0.1 * s, res(48)),
        "bracket" => l_bracket(s),
        "grooved" => grooved_block(s),
        _ => return None,
    })
}
