//! The wall on the whole surface (DESIGN.md §4, "The wall is a promise about the printed
//! part, not about vertices").
//!
//! Eq. 22 at the vertices is necessary, not sufficient: where the offset surface is concave
//! seen from the void, a face whose three vertices sit at distance m from the outer surface
//! passes closer to it. Everything here measures faces, exactly: the smallest distance from
//! any point of a void triangle to the outer surface is the least of the exact
//! triangle–triangle distances to the outer triangles near it
//! ([`OuterSurface::face_wall`]).
//!
//! - [`measure_wall`]: the exact minimum over the whole void, where it is attained, and the
//!   area closer than the promised wall (report.json's `min_wall_mm`, `min_wall_at_mm`,
//!   `thin_wall_area_mm2`).

use super::outer::{FaceWall, OuterSurface};
use crate::mesh::TriMesh;
use glam::DVec3;
use serde::{Deserialize, Serialize};

/// The promise on the printed wall: every point of the void at least `m (1 − WALL_TOLERANCE)`
/// from the outer surface.
pub const WALL_TOLERANCE: f64 = 1e-3;

/// How far a point of triangle `t` can be from its nearest vertex (mm): the circumradius of
/// an acute triangle, at most `ℓ/√3` for the longest edge ℓ (the angle opposite ℓ is at least
/// 60°), at most `ℓ/2` for an obtuse one. So `min_v φ(v) − reach_of_vertices(t)` bounds φ over the
/// face from below (φ is 1-Lipschitz).
pub fn reach_of_vertices(t: &[DVec3; 3]) -> f64 {
    t[0].distance(t[1]).max(t[1].distance(t[2])).max(t[2].distance(t[0])) / 3f64.sqrt()
}

/// The wall of a void as printed, measured exactly on its faces.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
pub struct WallMeasure {
    /// Smallest distance between the void's surface and the outer surface (mm), triangle to
    /// triangle; +∞ for an empty void.
    pub min_wall_mm: f64,
    /// The point of the void's surface where it is attained (mm).
    pub min_wall_at_mm: [f64; 3],
    /// Area of the void's surface closer than `m (1 − WALL_TOLERANCE)` to the outer surface
    /// (mm²): 0 when the promise is kept. Exactly 0 when it is, estimated by subdividing the
    /// offending faces 4⁴-fold otherwise.
    pub thin_wall_area_mm2: f64,
    /// The wall asked for (mm).
    pub required_mm: f64,
}

impl WallMeasure {
    /// Whether every point of the void is at least `m (1 − WALL_TOLERANCE)` from the outer surface.
    pub fn holds(&self) -> bool {
        self.min_wall_mm >= self.required_mm * (1.0 - WALL_TOLERANCE)
    }
}

/// Measures the wall between `void` and the outer surface exactly (see [`WallMeasure`]):
/// triangles are visited in the order of their lower bound `min φ(v) − ℓ/√3`, and the
/// search stops once that bound exceeds the best distance found, so the minimum is exact.
pub fn measure_wall(outer: &OuterSurface, void: &TriMesh, m: f64) -> WallMeasure {
    let mut out =
        WallMeasure { min_wall_mm: f64::INFINITY, min_wall_at_mm: [0.0; 3], thin_wall_area_mm2: 0.0, required_mm: m };
    if void.is_empty() {
        return out;
    }
    let samples = outer.wall_all(&void.positions);
    let (mut best, mut at) = (f64::INFINITY, DVec3::ZERO);
    for (s, &p) in samples.iter().zip(&void.positions) {
        if s.phi < best {
            (best, at) = (s.phi, p);
        }
    }
    let mut order: Vec<(f64, usize)> = (0..void.triangles.len())
        .map(|t| {
            let lo = void.triangles[t].iter().map(|&v| samples[v as usize].phi).fold(f64::INFINITY, f64::min);
            (lo - reach_of_vertices(&void.corners(t)), t)
        })
        .collect();
    order.sort_by(|a, b| a.0.total_cmp(&b.0));
    let thin = m * (1.0 - WALL_TOLERANCE);
    // The faces the walk below can visit (those with a bound under the vertices' best or the
    // promise), measured in parallel up to that: the search finds a face's exact distance
    // whatever its bound above it, so the walk keeps what a bound of `best.max(thin)` keeps.
    let reach0 = best.max(thin);
    let visited = order.partition_point(|&(lb, _)| lb < reach0);
    let measured: Vec<Option<FaceWall>> = {
        use rayon::prelude::*;
        order[..visited].par_iter().map(|&(_, t)| outer.face_wall(void.corners(t), reach0)).collect()
    };
    for (&(lb, t), fw) in order.iter().zip(measured) {
        if lb >= best && lb >= thin {
            break;
        }
        let c = void.corners(t);
        let reach = best.max(thin);
        if let Some(fw) = fw.filter(|f| f.dist < reach) {
            if fw.dist < best {
                (best, at) = (fw.dist, fw.on_face);
            }
            if fw.dist < thin {
                out.thin_wall_area_mm2 += thin_area(outer, c, thin, 4);
            }
        }
    }
    out.min_wall_mm = best;
    out.min_wall_at_mm = at.to_array();
    out
}

/// The area of triangle `t` closer than `thin` to the outer surface: 0 for a part whose exact
/// distance is at least `thin`; at the last level of subdivision, the share of its corners and
/// centroid that are closer.
fn thin_area(outer: &OuterSurface, t: [DVec3; 3], thin: f64, depth: u32) -> f64 {
    if outer.face_wall(t, thin).is_none() {
        return 0.0;
    }
    let area = 0.5 * (t[1] - t[0]).cross(t[2] - t[0]).length();
    if depth == 0 {
        let c = (t[0] + t[1] + t[2]) / 3.0;
        let close = [t[0], t[1], t[2], c].iter().filter(|&&p| outer.wall(p).phi < thin).count();
        return area * close as f64 / 4.0;
    }
    let [a, b, c] = t;
    let (ab, bc, ca) = ((a + b) * 0.5, (b + c) * 0.5, (c + a) * 0.5);
    [[a, ab, ca], [ab, b, bc], [ca, bc, c], [ab, bc, ca]].iter().map(|&s| thin_area(outer, s, thin, depth - 1)).sum()
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::mesh::shapes;

    /// A sphere of radius r inside a sphere of radius R, concentric: the wall is R − r
    /// (less the outer polyhedron's inscribed deficit, which the face distance must see).
    #[test]
    fn concentric_spheres_wall_is_the_gap_between_the_polyhedra() {
        let outer_mesh = shapes::icosphere(10.0, 3);
        let outer = OuterSurface::new(&outer_mesh).unwrap();
        // A void's normals point out of the void, into the material: a sphere as it comes.
        let void = shapes::icosphere(8.0, 2);
        let w = measure_wall(&outer, &void, 1.5);
        // Independent: the inner polyhedron's vertices lie on r = 8, the outer's faces come as
        // close to the centre as their inradius; the gap is at least inradius − 8 and at most
        // the vertex distance found by projection.
        let inradius = outer_mesh
            .triangles
            .iter()
            .enumerate()
            .map(|(t, _)| {
                let [a, b, c] = outer_mesh.corners(t);
                let n = (b - a).cross(c - a).normalize();
                n.dot(a).abs()
            })
            .fold(f64::INFINITY, f64::min);
        assert!(w.min_wall_mm >= inradius - 8.0 - 1e-12, "{} vs {}", w.min_wall_mm, inradius - 8.0);
        assert!(w.holds());
        assert_eq!(w.thin_wall_area_mm2, 0.0);
    }

    /// A flat void face spanning an inward (reflex) edge of the outer surface: its vertices are
    /// at the wall, its middle is not. The face distance sees what the vertices cannot.
    #[test]
    fn a_face_across_a_reflex_edge_is_thinner_than_its_vertices() {
        // Outer: an L-shaped prism; its reflex edge runs along z at (10, 10).
        let outer_mesh = shapes::prism(
            &[
                glam::DVec2::new(0.0, 0.0),
                glam::DVec2::new(30.0, 0.0),
                glam::DVec2::new(30.0, 10.0),
                glam::DVec2::new(10.0, 10.0),
                glam::DVec2::new(10.0, 30.0),
                glam::DVec2::new(0.0, 30.0),
            ],
            0.0,
            20.0,
        );
        let outer = OuterSurface::new(&outer_mesh).unwrap();
        // A void triangle with two vertices at distance m from the reflex edge, where the
        // offset surface turns around it (a cylinder of radius m, concave seen from the
        // void): the chord between them passes the edge at m/√2.
        let m = 1.5;
        let a = DVec3::new(10.0 - m, 10.0, 10.0);
        let b = DVec3::new(10.0, 10.0 - m, 10.0);
        let c = DVec3::new(5.0, 5.0, 10.0);
        let fw = outer.face_wall([a, b, c], 10.0).unwrap();
        // Independent: the distance from the edge (10, 10, z) to the line through a and b.
        let d = (b - a).normalize();
        let e = DVec3::new(10.0, 10.0, 10.0) - a;
        let expect = (e - d * e.dot(d)).length();
        assert!((fw.dist - expect).abs() < 1e-12, "{} vs {expect}", fw.dist);
        assert!((expect - m / 2f64.sqrt()).abs() < 1e-12);
        assert!(fw.dist < m && outer.wall(a).phi >= m - 1e-12 && outer.wall(b).phi >= m - 1e-12);
    }
}
