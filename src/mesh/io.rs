//! Reading and writing meshes (DESIGN.md §1): OBJ through tobj, STL (ASCII and
//! binary) by hand; output as OBJ (exact) and binary STL (f32). Millimetres, z up.
//!
//! Reading only parses: [`super::check::validate_model`] decides whether the mesh
//! is a valid model. Vertices with bit-identical coordinates are welded (`-0.0`
//! counts as `0.0`): an STL is a triangle soup, and tobj splits an OBJ vertex per
//! distinct (position, texture, normal) triple and per object/group, so welding
//! is what restores the connectivity in both.

use super::TriMesh;
use crate::error::{KeelError, MeshDefect, Result};
use glam::DVec3;
use std::collections::HashMap;
use std::io::Write;
use std::path::Path;

#[derive(Clone, Copy, Debug, PartialEq, Eq)]
enum Format {
    Obj,
    Stl,
}

impl Format {
    fn of(path: &Path) -> Result<Format> {
        let ext = path.extension().and_then(|e| e.to_str()).map(str::to_ascii_lowercase);
        match ext.as_deref() {
            Some("obj") => Ok(Format::Obj),
            Some("stl") => Ok(Format::Stl),
            _ => Err(KeelError::UnsupportedFormat { path: path.to_path_buf() }),
        }
    }
}

/// Whether `path` names a format keel reads and writes (`.obj` or `.stl`, any case); else
/// [`KeelError::UnsupportedFormat`] naming it.
pub fn check_format(path: &Path) -> Result<()> {
    Format::of(path).map(|_| ())
}

/// Reads a triangle mesh from an `.obj` or `.stl` file (chosen by extension, any
/// case). Polygons are triangulated as fans; all objects and groups of an OBJ form
/// one mesh; an STL may be ASCII or binary (a binary file may begin with "solid":
/// the size `84 + 50·n` and the parse decide).
///
/// Errors: `Io` (unreadable), `UnsupportedFormat`, `InvalidMesh` with
/// `MeshDefect::Empty` (no triangles) or `IndexOutOfRange` (OBJ face indices
/// outside the vertex list; the count, the largest index as written, and the first
/// line), `Parse` (syntax, with the line; a truncated binary STL with the bytes
/// expected and present).
pub fn read_mesh(path: &Path) -> Result<TriMesh> {
    if path.is_dir() {
        return Err(KeelError::InvalidArgument(format!(
            "{} is a directory, not a mesh file: give the path of an .obj or .stl file",
            path.display()
        )));
    }
    Format::of(path)?;
    let bytes = std::fs::read(path).map_err(|source| KeelError::Io { path: path.to_path_buf(), source })?;
    parse_mesh_bytes(path, &bytes)
}

/// Reads a result's void mesh (interior.obj) as [`read_mesh`] does, but a file with no
/// triangles is the empty void of a model that needed no carving, not an error.
pub fn read_void_mesh(path: &Path) -> Result<TriMesh> {
    match read_mesh(path) {
        Err(KeelError::InvalidMesh { defect: MeshDefect::Empty, .. }) => Ok(TriMesh::default()),
        other => other,
    }
}

/// Parses the contents of a mesh file as [`read_mesh`] does; `path` chooses the format by
/// its extension and names the file in messages. A UTF-8 byte-order mark before OBJ or ASCII
/// STL text is skipped; CRLF line ends are accepted.
pub fn parse_mesh_bytes(path: &Path, bytes: &[u8]) -> Result<TriMesh> {
    let format = Format::of(path)?;
    let empty = || KeelError::InvalidMesh { what: path.display().to_string(), defect: MeshDefect::Empty };
    if bytes.iter().all(u8::is_ascii_whitespace) {
        return Err(empty());
    }
    let mesh = match format {
        Format::Obj => parse_obj(path, bytes)?,
        Format::Stl => parse_stl(path, bytes)?,
    };
    if mesh.triangles.is_empty() {
        return Err(empty());
    }
    Ok(mesh)
}

/// One input through the reader and, when it parses into a small enough mesh (at most
/// 5 000 triangles, to keep a fuzzing run fast), through the model checks and the shell count:
/// what the fuzz targets (`fuzz/`) and the corpus regression test run. Returns the triangle
/// count of a valid model, or the message of the error; it panics only on a bug in keel.
#[doc(hidden)]
pub fn fuzz_one(path: &Path, bytes: &[u8]) -> std::result::Result<usize, String> {
    let mesh = parse_mesh_bytes(path, bytes).map_err(|e| e.to_string())?;
    if mesh.triangles.len() > 5000 {
        return Ok(mesh.triangles.len());
    }
    let (mesh, _) = super::check::validate_model(mesh).map_err(|d| d.to_string())?;
    let shells = super::shells::shells(&mesh);
    assert_eq!(shells.volumes.len(), super::check::check_topology(&mesh).map(|i| i.components).unwrap_or(0));
    Ok(mesh.triangles.len())
}

/// Writes `mesh` as `.obj` or binary `.stl`, chosen by the extension of `path`.
pub fn write_mesh(path: &Path, mesh: &TriMesh) -> Result<()> {
    match Format::of(path)? {
        Format::Obj => write_obj(path, mesh),
        Format::Stl => write_stl(path, mesh),
    }
}

/// Writes `v` and `f` lines. Coordinates use Rust's shortest round-trip decimal
/// form of each f64, so [`read_mesh`] gets back exactly the same numbers.
pub fn write_obj(path: &Path, mesh: &TriMesh) -> Result<()> {
    let io_err = |source: std::io::Error| KeelError::Output { path: path.to_path_buf(), reason: source.to_string() };
    let file = std::fs::File::create(path).map_err(io_err)?;
    let mut w = std::io::BufWriter::new(file);
    let write = |w: &mut std::io::BufWriter<std::fs::File>| -> std::io::Result<()> {
        writeln!(w, "# {} vertices, {} triangles, millimetres", mesh.positions.len(), mesh.triangles.len())?;
        for p in &mesh.positions {
            writeln!(w, "v {} {} {}", p.x, p.y, p.z)?;
        }
        for [a, b, c] in &mesh.triangles {
            writeln!(w, "f {} {} {}", a + 1, b + 1, c + 1)?;
        }
        w.flush()
    };
    write(&mut w).map_err(io_err)
}

/// Writes a binary STL: an 80-byte header (not beginning with "solid"), the
/// triangle count, and per triangle the unit normal and corners as f32.
pub fn write_stl(path: &Path, mesh: &TriMesh) -> Result<()> {
    let count = u32::try_from(mesh.triangles.len()).map_err(|_| {
        KeelError::InvalidArgument(format!("{} triangles exceed binary STL's limit", mesh.triangles.len()))
    })?;
    let mut out = Vec::with_capacity(84 + 50 * mesh.triangles.len());
    let mut header = [b' '; 80];
    let title = b"binary STL written by keel, millimetres";
    header[..title.len()].copy_from_slice(title);
    out.extend_from_slice(&header);
    out.extend_from_slice(&count.to_le_bytes());
    let put = |v: DVec3, out: &mut Vec<u8>| {
        for c in v.to_array() {
            out.extend_from_slice(&(c as f32).to_le_bytes());
        }
    };
    for t in 0..mesh.triangles.len() {
        put(mesh.triangle_cross(t).normalize_or_zero(), &mut out);
        for p in mesh.corners(t) {
            put(p, &mut out);
        }
        out.extend_from_slice(&[0, 0]);
    }
    std::fs::write(path, out)
        .map_err(|source| KeelError::Output { path: path.to_path_buf(), reason: source.to_string() })
}

/// Merges vertices with bit-identical coordinates (after mapping -0.0 to 0.0),
/// keeping first occurrences in order.
fn welded(positions: &[DVec3], triangles: &[[u32; 3]]) -> TriMesh {
    let key = |p: DVec3| (p + DVec3::ZERO).to_array().map(f64::to_bits); // -0.0 + 0.0 = +0.0
    let mut index: HashMap<[u64; 3], u32> = HashMap::with_capacity(positions.len());
    let mut kept = Vec::with_capacity(positions.len());
    let map: Vec<u32> = positions
        .iter()
        .map(|&p| {
            *index.entry(key(p)).or_insert_with(|| {
                kept.push(p);
                (kept.len() - 1) as u32
            })
        })
        .collect();
    let triangles = triangles.iter().map(|t| t.map(|v| map[v as usize])).collect();
    TriMesh::new(kept, triangles)
}

// ---------------------------------------------------------------- OBJ

/// The UTF-8 byte-order mark some Windows tools write before text.
const BOM: &[u8] = b"\xEF\xBB\xBF";

fn parse_obj(path: &Path, bytes: &[u8]) -> Result<TriMesh> {
    let bytes = bytes.strip_prefix(BOM).unwrap_or(bytes);
    // The update covers options that tobj features elsewhere in a build may add.
    #[allow(clippy::needless_update)]
    let options = tobj::LoadOptions {
        // Polygons are cut into triangles here, by ears (`triangulate_polygon`): tobj's fans
        // cross themselves on a concave polygon.
        triangulate: false,
        single_index: true,
        ignore_points: true,
        ignore_lines: true,
        ..Default::default()
    };
    let mut reader = std::io::Cursor::new(bytes);
    // Materials are irrelevant to geometry: never open .mtl files.
    let loaded = tobj::load_obj_buf(&mut reader, &options, |_| Ok((Vec::new(), Default::default())));
    let models = match loaded {
        Ok((models, _materials)) => models,
        Err(e) => return Err(diagnose_obj(path, bytes).unwrap_or_else(|| parse_error(path, e.to_string()))),
    };
    if let Some((n, line, what)) = std::str::from_utf8(bytes).ok().and_then(ambiguous_obj_line) {
        return Err(parse_error(path, format!("line {n}: {what}: `{line}`")));
    }
    let mut positions = Vec::new();
    let mut triangles = Vec::new();
    for model in &models {
        let m = &model.mesh;
        let offset = positions.len() as u32;
        positions.extend(m.positions.chunks_exact(3).map(|c| DVec3::new(c[0], c[1], c[2])));
        if m.face_arities.is_empty() {
            triangles.extend(m.indices.chunks_exact(3).map(|c| [c[0] + offset, c[1] + offset, c[2] + offset]));
            continue;
        }
        let mut start = 0usize;
        for &n in &m.face_arities {
            let Some(face) = m.indices.get(start..start + n as usize) else { break };
            start += n as usize;
            let ids: Vec<u32> = face.iter().map(|&i| i + offset).collect();
            let corners: Vec<DVec3> = ids.iter().map(|&i| positions[i as usize]).collect();
            triangles.extend(triangulate_polygon(&corners).into_iter().map(|t| t.map(|k| ids[k])));
        }
    }
    Ok(welded(&positions, &triangles))
}

/// Triangles (indices into `corners`, in the polygon's winding) covering the polygon
/// `corners` without crossing: ears are cut off in the plane of its Newell normal, a corner
/// at a time, each convex and holding no other corner; a polygon with no ear left (one
/// that crosses itself, or degenerate) is finished as a fan. A convex polygon gives a fan
/// from some corner; a concave one, whose fan would fold over its outside, does not.
pub fn triangulate_polygon(corners: &[DVec3]) -> Vec<[usize; 3]> {
    let n = corners.len();
    if n < 3 {
        return Vec::new();
    }
    if n == 3 {
        return vec![[0, 1, 2]];
    }
    let normal = (0..n).fold(DVec3::ZERO, |acc, i| acc + corners[i].cross(corners[(i + 1) % n]));
    let Some(w) = normal.try_normalize() else { return (1..n - 1).map(|k| [0, k, k + 1]).collect() };
    let u = w.any_orthonormal_vector();
    let v = w.cross(u);
    let p: Vec<glam::DVec2> = corners.iter().map(|&c| glam::DVec2::new(c.dot(u), c.dot(v))).collect();
    // Counter-clockwise in (u, v), as the Newell normal follows the winding.
    let cross = |a: usize, b: usize, c: usize| (p[b] - p[a]).perp_dot(p[c] - p[a]);
    let mut left: Vec<usize> = (0..n).collect();
    let mut out = Vec::with_capacity(n - 2);
    while left.len() > 3 {
        let m = left.len();
        let ear = (0..m).find(|&i| {
            let (a, b, c) = (left[(i + m - 1) % m], left[i], left[(i + 1) % m]);
            cross(a, b, c) > 0.0
                && left.iter().all(|&q| {
                    q == a || q == b || q == c || p[q] == p[a] || p[q] == p[b] || p[q] == p[c] || {
                        // Strictly outside the ear: a corner on its new side would be left
                        // on an edge of the triangle, not a corner of it.
                        cross(a, b, q) < 0.0 || cross(b, c, q) < 0.0 || cross(c, a, q) < 0.0
                    }
                })
        });
        let Some(i) = ear else { break };
        out.push([left[(i + m - 1) % m], left[i], left[(i + 1) % m]]);
        left.remove(i);
    }
    out.extend((1..left.len() - 1).map(|k| [left[0], left[k], left[k + 1]]));
    out
}

/// The first line of `text` that tobj reads without a word but whose meaning is not the
/// file's surface: its number (1-based), text and what is wrong. A face of one or two
/// vertices is dropped (the surface then has a hole or loses a sliver the file meant); a
/// vertex weight w ≠ 1 (`v x y z w`) divides the coordinates, as homogeneous ones, where
/// the OBJ format gives w to rational curves and surfaces only and other readers ignore it.
fn ambiguous_obj_line(text: &str) -> Option<(usize, &str, &'static str)> {
    text.lines().enumerate().find_map(|(i, line)| {
        let mut words = line.split_whitespace();
        let what = match words.next() {
            Some("f") if words.clone().count() < 3 => {
                "a face needs at least three vertices; export the model as a surface of triangles or polygons"
            }
            Some("v") => {
                let w = (words.clone().count() == 4).then(|| words.nth(3)?.parse::<f64>().ok()).flatten();
                if w.is_none_or(|w| w == 1.0) {
                    return None;
                }
                "a vertex weight w other than 1, which readers take either to divide the coordinates or \
                 to mean nothing; remove the fourth number (or divide x, y and z by it first, if the \
                 file means homogeneous coordinates)"
            }
            _ => return None,
        };
        Some((i + 1, line.trim(), what))
    })
}

fn parse_error(path: &Path, reason: String) -> KeelError {
    KeelError::Parse { path: path.to_path_buf(), reason }
}

/// tobj reports what went wrong but not where: find the first offending line, and
/// gather out-of-range face indices into a typed defect.
fn diagnose_obj(path: &Path, bytes: &[u8]) -> Option<KeelError> {
    let text = match std::str::from_utf8(bytes) {
        Ok(t) => t,
        Err(e) => {
            let line = 1 + bytes[..e.valid_up_to()].iter().filter(|&&b| b == b'\n').count();
            return Some(parse_error(path, format!("line {line}: not UTF-8 text")));
        }
    };
    let count = |kw: &str| text.lines().filter(|l| l.split_whitespace().next() == Some(kw)).count();
    let (nv, nvt, nvn) = (count("v"), count("vt"), count("vn"));
    let (mut seen_v, mut seen_vt, mut seen_vn) = (0usize, 0usize, 0usize);
    let (mut bad, mut largest, mut first_bad_line) = (0usize, 0u64, 0usize);
    let numbers = |words: &mut std::str::SplitWhitespace, n: usize| {
        words.take(n).filter(|w| w.parse::<f64>().is_ok()).count() == n
    };
    // An OBJ index: 1-based, or negative = relative to the elements read so far.
    let in_range = |x: i64, seen: usize, total: usize| -> bool {
        if x > 0 {
            (x as usize) <= total
        } else {
            x < 0 && x.unsigned_abs() as usize <= seen
        }
    };
    for (i, line) in text.lines().enumerate() {
        let n = i + 1;
        let mut words = line.split_whitespace();
        let fail = |what: &str| Some(parse_error(path, format!("line {n}: {what}: `{}`", line.trim())));
        match words.next() {
            Some("v") => {
                if !numbers(&mut words, 3) {
                    return fail("a vertex needs three numbers");
                }
                // Then nothing, a weight w ≠ 0, or a colour r g b.
                let rest: Vec<&str> = words.collect();
                let fine = match rest.len() {
                    0 => true,
                    1 => rest[0].parse::<f64>().is_ok_and(|w| w != 0.0),
                    3 => rest.iter().all(|c| c.parse::<f64>().is_ok()),
                    _ => false,
                };
                if !fine {
                    return fail("a vertex is `x y z`, `x y z w` (w not 0) or `x y z r g b`");
                }
                seen_v += 1;
            }
            Some("vt") => {
                if !numbers(&mut words, 2) {
                    return fail("a texture coordinate needs two numbers");
                }
                seen_vt += 1;
            }
            Some("vn") => {
                if !numbers(&mut words, 3) {
                    return fail("a normal needs three numbers");
                }
                seen_vn += 1;
            }
            Some("usemtl") if words.next().is_none() => return fail("`usemtl` needs a material name"),
            Some("f") | Some("l") => {
                for corner in words {
                    let parts: Vec<&str> = corner.split('/').collect();
                    let parsed: Option<Vec<Option<i64>>> = parts
                        .iter()
                        .map(|p| if p.is_empty() { Some(None) } else { p.parse::<i64>().ok().map(Some) })
                        .collect();
                    let Some(parsed) = parsed.filter(|p| p.len() <= 3) else {
                        return fail("a face corner must be `v`, `v/vt`, `v//vn` or `v/vt/vn` with integers");
                    };
                    let Some(v) = parsed[0] else {
                        return fail("a face corner needs a vertex index");
                    };
                    if !in_range(v, seen_v, nv) {
                        bad += 1;
                        largest = largest.max(v.unsigned_abs());
                        if first_bad_line == 0 {
                            first_bad_line = n;
                        }
                    }
                    if let Some(Some(vt)) = parsed.get(1) {
                        if nvt > 0 && !in_range(*vt, seen_vt, nvt) {
                            return fail("texture coordinate index out of range");
                        }
                    }
                    if let Some(Some(vn)) = parsed.get(2) {
                        if nvn > 0 && !in_range(*vn, seen_vn, nvn) {
                            return fail("normal index out of range");
                        }
                    }
                }
            }
            _ => {}
        }
    }
    (bad > 0).then(|| KeelError::InvalidMesh {
        what: format!("{} (first at line {first_bad_line})", path.display()),
        defect: MeshDefect::IndexOutOfRange { count: bad, max_index: largest, vertices: nv },
    })
}

// ---------------------------------------------------------------- STL

fn parse_stl(path: &Path, bytes: &[u8]) -> Result<TriMesh> {
    if let Some(text) = bytes.strip_prefix(BOM).filter(|t| t.trim_ascii_start().starts_with(b"solid")) {
        if !text.contains(&0) {
            if let Ok(mesh) = parse_ascii_stl(path, text) {
                return Ok(mesh);
            }
        }
    }
    let declared = bytes.get(80..84).map(|c| u32::from_le_bytes([c[0], c[1], c[2], c[3]]) as u64);
    let size_fits = declared.is_some_and(|n| 84 + 50 * n == bytes.len() as u64);
    // Text never holds NUL bytes; binary STL nearly always does (the high bytes of
    // the count, the attribute words), even when its header begins with "solid".
    let looks_ascii = bytes.trim_ascii_start().starts_with(b"solid") && !bytes.contains(&0);
    if looks_ascii {
        match parse_ascii_stl(path, bytes) {
            Ok(mesh) => return Ok(mesh),
            Err(e) if !size_fits => return Err(e),
            Err(_) => {} // a binary file whose header and data happen to be text
        }
    }
    parse_binary_stl(path, bytes)
}

fn parse_binary_stl(path: &Path, bytes: &[u8]) -> Result<TriMesh> {
    let len = bytes.len() as u64;
    if len < 84 {
        return Err(parse_error(
            path,
            format!("binary STL of {len} bytes is shorter than its 84-byte header and triangle count"),
        ));
    }
    let n = u32::from_le_bytes([bytes[80], bytes[81], bytes[82], bytes[83]]) as u64;
    let expected = 84 + 50 * n;
    if len < expected {
        return Err(parse_error(
            path,
            format!("truncated binary STL: {n} triangles declared need {expected} bytes, the file has {len}"),
        ));
    }
    if len > expected {
        return Err(parse_error(
            path,
            format!(
                "binary STL: {n} triangles declared need {expected} bytes, the file has {len} ({} bytes too many)",
                len - expected
            ),
        ));
    }
    let f = |b: &[u8], k: usize| f32::from_le_bytes([b[4 * k], b[4 * k + 1], b[4 * k + 2], b[4 * k + 3]]) as f64;
    let mut positions = Vec::with_capacity(3 * n as usize);
    for record in bytes[84..].chunks_exact(50) {
        // Skip the stored normal (first 3 floats): orientation comes from the corner order.
        for c in 0..3 {
            let k = 3 + 3 * c;
            positions.push(DVec3::new(f(record, k), f(record, k + 1), f(record, k + 2)));
        }
    }
    let triangles: Vec<[u32; 3]> = (0..n as u32).map(|t| [3 * t, 3 * t + 1, 3 * t + 2]).collect();
    Ok(welded(&positions, &triangles))
}

/// Whitespace-separated words with their 1-based line numbers.
struct Words<'a> {
    lines: std::iter::Enumerate<std::str::Lines<'a>>,
    current: Option<(usize, std::str::SplitWhitespace<'a>)>,
    line: usize,
}

impl<'a> Words<'a> {
    fn new(text: &'a str) -> Self {
        Words { lines: text.lines().enumerate(), current: None, line: 0 }
    }
    fn next(&mut self) -> Option<&'a str> {
        loop {
            if let Some((n, words)) = &mut self.current {
                if let Some(w) = words.next() {
                    self.line = *n;
                    return Some(w);
                }
            }
            let (i, l) = self.lines.next()?;
            self.current = Some((i + 1, l.split_whitespace()));
        }
    }
    /// Drops the rest of the current line (a solid's name).
    fn skip_line(&mut self) {
        self.current = None;
    }
}

fn parse_ascii_stl(path: &Path, bytes: &[u8]) -> Result<TriMesh> {
    let text = std::str::from_utf8(bytes).map_err(|e| {
        let line = 1 + bytes[..e.valid_up_to()].iter().filter(|&&b| b == b'\n').count();
        parse_error(path, format!("ASCII STL, line {line}: not UTF-8 text"))
    })?;
    let mut words = Words::new(text);
    let fail = |line: usize, what: String| parse_error(path, format!("ASCII STL, line {line}: {what}"));
    let mut positions = Vec::new();
    // Each statement: the next word must be `kw`.
    fn expect<'a>(words: &mut Words<'a>, kw: &str) -> std::result::Result<(), (usize, String)> {
        let line = words.line;
        match words.next() {
            Some(w) if w.eq_ignore_ascii_case(kw) => Ok(()),
            Some(w) => Err((words.line, format!("expected `{kw}`, found `{w}`"))),
            None => Err((line, format!("file ends where `{kw}` was expected"))),
        }
    }
    fn number(words: &mut Words) -> std::result::Result<f64, (usize, String)> {
        let line = words.line;
        match words.next() {
            Some(w) => w.parse().map_err(|_| (words.line, format!("expected a number, found `{w}`"))),
            None => Err((line, "file ends where a number was expected".to_string())),
        }
    }
    let mut body = || -> std::result::Result<(), (usize, String)> {
        expect(&mut words, "solid")?;
        words.skip_line();
        loop {
            let Some(w) = words.next() else { return Ok(()) }; // tolerate a missing `endsolid`
            if w.eq_ignore_ascii_case("endsolid") {
                words.skip_line();
                match words.next() {
                    None => return Ok(()),
                    Some(s) if s.eq_ignore_ascii_case("solid") => {
                        words.skip_line(); // several solids in one file: one mesh
                        continue;
                    }
                    Some(s) => return Err((words.line, format!("expected `solid` or the end, found `{s}`"))),
                }
            }
            if !w.eq_ignore_ascii_case("facet") {
                return Err((words.line, format!("expected `facet` or `endsolid`, found `{w}`")));
            }
            expect(&mut words, "normal")?;
            for _ in 0..3 {
                number(&mut words)?;
            }
            expect(&mut words, "outer")?;
            expect(&mut words, "loop")?;
            for _ in 0..3 {
                expect(&mut words, "vertex")?;
                let (x, y, z) = (number(&mut words)?, number(&mut words)?, number(&mut words)?);
                positions.push(DVec3::new(x, y, z));
            }
            expect(&mut words, "endloop")?;
            expect(&mut words, "endfacet")?;
        }
    };
    body().map_err(|(line, what)| fail(line, what))?;
    let n = positions.len() as u32 / 3;
    let triangles: Vec<[u32; 3]> = (0..n).map(|t| [3 * t, 3 * t + 1, 3 * t + 2]).collect();
    Ok(welded(&positions, &triangles))
}

#[cfg(test)]
mod tests;
