use super::*;
use crate::mesh::check::{check_topology, validate_model};
use crate::mesh::shapes;
use std::fmt::Write as _;

fn temp() -> tempfile::TempDir {
    tempfile::tempdir().unwrap()
}

fn invalid(r: Result<TriMesh>) -> MeshDefect {
    match r {
        Err(KeelError::InvalidMesh { defect, .. }) => defect,
        other => panic!("expected InvalidMesh, got {other:?}"),
    }
}

fn parse_reason(r: Result<TriMesh>) -> String {
    match r {
        Err(KeelError::Parse { reason, .. }) => reason,
        other => panic!("expected Parse, got {other:?}"),
    }
}

/// The corner positions of every triangle, for comparisons independent of
/// vertex numbering.
fn corners(m: &TriMesh) -> Vec<[DVec3; 3]> {
    (0..m.triangles.len()).map(|t| m.corners(t)).collect()
}

const CUBE_QUADS: &str = "\
# unit cube scaled to 1 x 2 x 3, six quads, outward
v 0 0 0\nv 1 0 0\nv 1 2 0\nv 0 2 0\nv 0 0 3\nv 1 0 3\nv 1 2 3\nv 0 2 3
f 1 4 3 2\nf 5 6 7 8\nf 1 2 6 5\nf 2 3 7 6\nf 3 4 8 7\nf 4 1 5 8
";

#[test]
fn obj_round_trip_is_exact() {
    let dir = temp();
    let path = dir.path().join("sphere.obj");
    let mut m = shapes::icosphere(12.345, 2);
    m.translate(DVec3::new(1e-7, -3.0, 1.0 / 3.0));
    write_obj(&path, &m).unwrap();
    let back = read_mesh(&path).unwrap();
    assert_eq!(back.positions.len(), m.positions.len());
    assert_eq!(corners(&back), corners(&m)); // bit-exact, triangle for triangle
}

#[test]
fn binary_stl_round_trip_keeps_f32_positions_and_connectivity() {
    let dir = temp();
    let path = dir.path().join("sphere.stl");
    let m = shapes::icosphere(20.0, 3);
    write_stl(&path, &m).unwrap();
    assert_eq!(std::fs::metadata(&path).unwrap().len(), 84 + 50 * m.triangles.len() as u64);
    let back = read_mesh(&path).unwrap();
    assert_eq!((back.positions.len(), back.triangles.len()), (m.positions.len(), m.triangles.len()));
    for (a, b) in corners(&back).iter().zip(corners(&m)) {
        for k in 0..3 {
            assert!((a[k] - b[k]).abs().max_element() <= 20.0 * f32::EPSILON as f64);
        }
    }
    let info = check_topology(&back).unwrap();
    assert_eq!(info.genus, vec![0]);
}

#[test]
fn ascii_stl_soup_is_welded_closed() {
    let m = shapes::cuboid(DVec3::ZERO, DVec3::new(1.0, 2.0, 3.0));
    let mut text = String::from("solid cube exported by hand\n");
    for t in 0..m.triangles.len() {
        let n = m.triangle_cross(t).normalize();
        writeln!(text, "  facet normal {} {} {}\n    outer loop", n.x, n.y, n.z).unwrap();
        for p in m.corners(t) {
            // -0 and 0 must weld together.
            let s = |c: f64| {
                if c == 0.0 && t % 2 == 1 {
                    "-0".to_string()
                } else {
                    format!("{c:e}")
                }
            };
            writeln!(text, "      vertex {} {} {}", s(p.x), s(p.y), s(p.z)).unwrap();
        }
        text.push_str("    endloop\n  endfacet\n");
    }
    text.push_str("endsolid cube\n");
    let dir = temp();
    let path = dir.path().join("cube.STL");
    std::fs::write(&path, text).unwrap();
    let back = read_mesh(&path).unwrap();
    assert_eq!((back.positions.len(), back.triangles.len()), (8, 12));
    let (_, info) = validate_model(back).unwrap();
    assert_eq!(info.volume_mm3, 6.0);
}

#[test]
fn binary_stl_beginning_with_solid_is_read_as_binary() {
    let dir = temp();
    let path = dir.path().join("tricky.stl");
    let m = shapes::icosphere(5.0, 1);
    write_stl(&path, &m).unwrap();
    let mut bytes = std::fs::read(&path).unwrap();
    bytes[..20].copy_from_slice(b"solid looks-textual ");
    std::fs::write(&path, &bytes).unwrap();
    let back = read_mesh(&path).unwrap();
    assert_eq!(back.triangles.len(), m.triangles.len());
    assert!(check_topology(&back).is_ok());
}

#[test]
fn truncated_binary_stl_says_how_many_bytes() {
    let dir = temp();
    let path = dir.path().join("cut.stl");
    write_stl(&path, &shapes::icosphere(5.0, 1)).unwrap(); // 80 triangles
    let bytes = std::fs::read(&path).unwrap();
    std::fs::write(&path, &bytes[..bytes.len() - 37]).unwrap();
    let reason = parse_reason(read_mesh(&path));
    assert!(reason.contains("truncated"), "{reason}");
    assert!(reason.contains("80 triangles"), "{reason}");
    assert!(reason.contains(&format!("{} bytes", 84 + 50 * 80)), "{reason}");
    assert!(reason.contains(&format!("has {}", bytes.len() - 37)), "{reason}");
    // Shorter than the header.
    std::fs::write(&path, &bytes[..40]).unwrap();
    assert!(parse_reason(read_mesh(&path)).contains("84-byte header"));
}

#[test]
fn empty_files_and_files_without_triangles_are_empty() {
    let dir = temp();
    for (name, content) in [
        ("empty.obj", ""),
        ("blank.stl", "  \n"),
        ("points.obj", "v 0 0 0\nv 1 0 0\nv 0 1 0\n"),
        ("lines.obj", "v 0 0 0\nv 1 0 0\nl 1 2\n"),
        ("nofacets.stl", "solid nothing\nendsolid nothing\n"),
    ] {
        let path = dir.path().join(name);
        std::fs::write(&path, content).unwrap();
        assert_eq!(invalid(read_mesh(&path)), MeshDefect::Empty, "{name}");
    }
    let path = dir.path().join("zero.stl");
    write_stl(&path, &TriMesh::default()).unwrap();
    assert_eq!(invalid(read_mesh(&path)), MeshDefect::Empty);
}

#[test]
fn obj_index_out_of_range_is_counted() {
    let dir = temp();
    let path = dir.path().join("bad.obj");
    let text = CUBE_QUADS.replace("f 5 6 7 8", "f 5 6 99 8");
    std::fs::write(&path, text).unwrap();
    let r = read_mesh(&path);
    let Err(KeelError::InvalidMesh { what, .. }) = &r else { panic!("{r:?}") };
    assert!(what.contains("line 11"), "{what}");
    assert_eq!(invalid(r), MeshDefect::IndexOutOfRange { count: 1, max_index: 99, vertices: 8 });
    // Relative indices reaching before the first vertex, and index 0.
    let text = CUBE_QUADS.replace("f 1 4 3 2", "f -9 -1 -2 -3\nf 0 1 2");
    std::fs::write(&path, text).unwrap();
    assert_eq!(invalid(read_mesh(&path)), MeshDefect::IndexOutOfRange { count: 2, max_index: 9, vertices: 8 });
}

#[test]
fn obj_syntax_errors_name_the_line() {
    let dir = temp();
    let path = dir.path().join("bad.obj");
    std::fs::write(&path, "# x\nv 0 0 0\nv 1 zero 0\nv 0 1 0\nf 1 2 3\n").unwrap();
    let reason = parse_reason(read_mesh(&path));
    assert!(reason.starts_with("line 3:"), "{reason}");
    std::fs::write(&path, "v 0 0 0\nv 1 0 0\nv 0 1 0\nf 1 2 x\n").unwrap();
    assert!(parse_reason(read_mesh(&path)).starts_with("line 4:"));
    std::fs::write(&path, "v 0 0 0\nv 1 0 0 0.5 0.5\nv 0 1 0\nf 1 2 3\n").unwrap();
    assert!(parse_reason(read_mesh(&path)).starts_with("line 2:"));
}

/// A closed tetrahedron with one more face of two vertices (or of one): refused at that
/// line, where tobj alone drops it and reads a closed mesh.
#[test]
fn obj_faces_of_fewer_than_three_vertices_name_the_line() {
    let dir = temp();
    let path = dir.path().join("short.obj");
    let tetra = "v 0 0 0\nv 10 0 0\nv 0 10 0\nv 0 0 10\nf 1 3 2\nf 1 2 4\nf 1 4 3\nf 2 3 4\n";
    std::fs::write(&path, format!("{tetra}f 1 2\n")).unwrap();
    let reason = parse_reason(read_mesh(&path));
    assert!(
        reason.starts_with("line 9:") && reason.contains("three vertices") && reason.contains("`f 1 2`"),
        "{reason}"
    );
    std::fs::write(&path, format!("f 3\n{tetra}")).unwrap();
    assert!(parse_reason(read_mesh(&path)).starts_with("line 1:"));
    std::fs::write(&path, tetra).unwrap();
    assert_eq!(read_mesh(&path).unwrap().triangles.len(), 4);
}

/// A vertex weight w ≠ 1 is refused at its line (tobj would halve that vertex for w = 2);
/// w = 1 reads as if absent.
#[test]
fn obj_vertex_weights_other_than_one_name_the_line() {
    let dir = temp();
    let path = dir.path().join("w.obj");
    let tetra = |w: &str| format!("v 0 0 0\nv 10 0 0 {w}\nv 0 10 0\nv 0 0 10\nf 1 3 2\nf 1 2 4\nf 1 4 3\nf 2 3 4\n");
    std::fs::write(&path, tetra("2")).unwrap();
    let reason = parse_reason(read_mesh(&path));
    assert!(reason.starts_with("line 2:") && reason.contains("weight") && reason.contains("`v 10 0 0 2`"), "{reason}");
    std::fs::write(&path, tetra("1.0")).unwrap();
    let m = read_mesh(&path).unwrap();
    assert!(m.positions.contains(&DVec3::new(10.0, 0.0, 0.0)));
}

#[test]
fn ascii_stl_syntax_errors_name_the_line() {
    let dir = temp();
    let path = dir.path().join("bad.stl");
    let text = "solid s\nfacet normal 0 0 1\nouter loop\nvertex 0 0 0\nvertex 1 0 zero\nvertex 0 1 0\nendloop\nendfacet\nendsolid\n";
    std::fs::write(&path, text).unwrap();
    let reason = parse_reason(read_mesh(&path));
    assert!(reason.contains("line 5") && reason.contains("zero"), "{reason}");
    let text = "solid s\nfacet normal 0 0 1\nouter loop\nvertex 0 0 0\nvertex 1 0 0\nendloop\n";
    std::fs::write(&path, text).unwrap();
    let reason = parse_reason(read_mesh(&path));
    assert!(reason.contains("line 6") && reason.contains("`vertex`"), "{reason}");
}

#[test]
fn quad_obj_is_triangulated() {
    let dir = temp();
    let path = dir.path().join("cube.obj");
    std::fs::write(&path, CUBE_QUADS).unwrap();
    let m = read_mesh(&path).unwrap();
    assert_eq!(m.triangles.len(), 12);
    let (_, info) = validate_model(m).unwrap();
    assert_eq!(info.volume_mm3, 6.0);
    assert!(!info.flipped);
}

/// An L-shaped prism whose caps are concave hexagons, written as polygons (and a cap with
/// the reflex corner first, where a fan from it would still hold, and one rotated so that
/// the fan starts at a convex corner and folds over the notch): read, it is a valid closed
/// surface with the prism's volume, 3 × 2 − 2 × 1 (the L) times the height 2, = 8.
#[test]
fn concave_polygon_faces_are_cut_by_ears_not_fans() {
    // The L in the xy plane, counter-clockwise: (0,0) (3,0) (3,1) (1,1) (1,2) (0,2).
    let l = [(0.0, 0.0), (3.0, 0.0), (3.0, 1.0), (1.0, 1.0), (1.0, 2.0), (0.0, 2.0)];
    for shift in 0..6 {
        let mut text = String::new();
        for z in [0.0, 2.0] {
            for &(x, y) in &l {
                writeln!(text, "v {x} {y} {z}").unwrap();
            }
        }
        // Caps: the bottom seen from below (clockwise from above), the top counter-clockwise,
        // each starting at corner `shift`.
        let top: Vec<String> = (0..6).map(|k| format!("{}", 7 + (k + shift) % 6)).collect();
        let bottom: Vec<String> = (0..6).rev().map(|k| format!("{}", 1 + (k + shift) % 6)).collect();
        writeln!(text, "f {}", bottom.join(" ")).unwrap();
        writeln!(text, "f {}", top.join(" ")).unwrap();
        for k in 0..6 {
            let (a, b) = (1 + k, 1 + (k + 1) % 6);
            writeln!(text, "f {a} {b} {} {}", b + 6, a + 6).unwrap();
        }
        let dir = temp();
        let path = dir.path().join("l.obj");
        std::fs::write(&path, &text).unwrap();
        let m = read_mesh(&path).unwrap();
        assert_eq!(m.triangles.len(), 2 * 4 + 6 * 2, "shift {shift}");
        let (_, info) = validate_model(m).unwrap_or_else(|d| panic!("shift {shift}: {d}"));
        assert!((info.volume_mm3 - 8.0).abs() < 1e-12, "shift {shift}: {}", info.volume_mm3);
    }
}

/// The ears of a polygon cover it: the triangles' areas (each counter-clockwise about the
/// polygon's normal) sum to the polygon's own (shoelace) area, for convex polygons, a star
/// and a comb with many reflex corners, in a tilted plane.
#[test]
fn polygon_ears_cover_the_polygon() {
    let star: Vec<(f64, f64)> = (0..10)
        .map(|k| {
            let (a, r) = (std::f64::consts::PI * k as f64 / 5.0, if k % 2 == 0 { 5.0 } else { 2.0 });
            (r * a.cos(), r * a.sin())
        })
        .collect();
    let mut comb = vec![(0.0, 0.0), (9.0, 0.0)];
    for k in (0..4).rev() {
        let x = 2.0 * k as f64;
        comb.extend([(x + 1.0, 5.0), (x + 1.0, 1.0), (x + 0.5, 1.0), (x, 5.0)]);
    }
    comb[2] = (9.0, 5.0);
    let square = vec![(0.0, 0.0), (2.0, 0.0), (2.0, 2.0), (0.0, 2.0)];
    let (u, v) = (DVec3::new(1.0, 0.0, 1.0).normalize(), DVec3::Y);
    for poly in [square, star, comb] {
        let shoelace: f64 = (0..poly.len())
            .map(|i| poly[i].0 * poly[(i + 1) % poly.len()].1 - poly[(i + 1) % poly.len()].0 * poly[i].1)
            .sum::<f64>()
            / 2.0;
        let corners: Vec<DVec3> = poly.iter().map(|&(x, y)| u * x + v * y + DVec3::new(0.0, 0.0, 3.0)).collect();
        let tris = triangulate_polygon(&corners);
        assert_eq!(tris.len(), poly.len() - 2);
        let n = u.cross(v);
        let mut area = 0.0;
        for [a, b, c] in tris {
            let t = 0.5 * (corners[b] - corners[a]).cross(corners[c] - corners[a]).dot(n);
            assert!(t > 0.0, "a triangle turns against the polygon: {t}");
            area += t;
        }
        assert!((area - shoelace).abs() < 1e-9 * shoelace, "{area} against {shoelace}");
    }
}

#[test]
fn obj_objects_groups_and_normals_merge_into_one_mesh() {
    // Two objects sharing the cube's vertices, with per-face normals: tobj
    // splits vertices per (v, vn) and per object; welding restores the cube.
    let mut text = String::from("v 0 0 0\nv 1 0 0\nv 1 2 0\nv 0 2 0\nv 0 0 3\nv 1 0 3\nv 1 2 3\nv 0 2 3\n");
    text.push_str("vn 0 0 -1\nvn 0 0 1\nvn 0 -1 0\nvn 1 0 0\nvn 0 1 0\nvn -1 0 0\n");
    let faces = ["1 4 3 2", "5 6 7 8", "1 2 6 5", "2 3 7 6", "3 4 8 7", "4 1 5 8"];
    for (k, f) in faces.iter().enumerate() {
        if k == 0 {
            text.push_str("o bottom_half\n");
        } else if k == 3 {
            text.push_str("o top_half\ng side\n");
        }
        let corners: Vec<String> = f.split(' ').map(|v| format!("{v}//{}", k + 1)).collect();
        writeln!(text, "f {}", corners.join(" ")).unwrap();
    }
    let dir = temp();
    let path = dir.path().join("parts.obj");
    std::fs::write(&path, text).unwrap();
    let m = read_mesh(&path).unwrap();
    assert_eq!((m.positions.len(), m.triangles.len()), (8, 12));
    assert_eq!(validate_model(m).unwrap().1.volume_mm3, 6.0);
}

#[test]
fn unknown_extension_and_unreadable_file() {
    let dir = temp();
    let ply = dir.path().join("model.ply");
    std::fs::write(&ply, "ply\n").unwrap();
    assert!(matches!(read_mesh(&ply), Err(KeelError::UnsupportedFormat { .. })));
    assert!(matches!(read_mesh(Path::new("no-extension")), Err(KeelError::UnsupportedFormat { .. })));
    let missing = dir.path().join("missing.obj");
    assert!(matches!(read_mesh(&missing), Err(KeelError::Io { .. })));
    let m = shapes::cuboid(DVec3::ZERO, DVec3::ONE);
    assert!(matches!(write_mesh(&ply, &m), Err(KeelError::UnsupportedFormat { .. })));
}

#[test]
fn write_mesh_dispatches_on_extension() {
    let dir = temp();
    let m = shapes::cuboid(DVec3::ZERO, DVec3::new(1.5, 2.5, 0.5));
    for name in ["a.obj", "b.stl", "c.OBJ"] {
        let path = dir.path().join(name);
        write_mesh(&path, &m).unwrap();
        let back = read_mesh(&path).unwrap();
        assert_eq!(corners(&back), corners(&m), "{name}"); // these values are exact in f32
    }
    let text = std::fs::read_to_string(dir.path().join("a.obj")).unwrap();
    assert!(text.lines().any(|l| l == "v 1.5 2.5 0.5"));
    let bytes = std::fs::read(dir.path().join("b.stl")).unwrap();
    assert!(!bytes.starts_with(b"solid"));
}
