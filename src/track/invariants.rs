//! The invariants every void satisfies after every step, checked.

use super::*;

/// What [`Tracker::check_invariants`] measured on a valid void.
#[derive(Clone, Debug, PartialEq)]
pub struct InvariantReport {
    pub vertices: usize,
    pub triangles: usize,
    /// Volume of each component (mm³), all positive.
    pub component_volumes: Vec<f64>,
    /// Smallest φ over the vertices (mm).
    pub min_phi: f64,
    /// Smallest distance from any point of the void's faces to the outer surface (mm).
    pub min_face_wall: f64,
    /// Shortest and longest edge (mm).
    pub min_edge: f64,
    pub max_edge: f64,
    /// Smallest triangle angle (degrees).
    pub min_angle_deg: f64,
}

impl Tracker {
    /// Checks the tracker's invariants on `void`:
    /// - closed, 2-manifold, consistently oriented (an empty void is valid);
    /// - every component encloses a positive volume (normals out of the void);
    /// - no two triangles intersect (other than along shared edges and vertices);
    /// - every vertex has φ ≥ m(1 − tol);
    /// - every point of every face is at least m(1 − [`WALL_TOLERANCE`]) from the outer
    ///   surface ([`measure_wall`], exact);
    /// - every edge length lies in [`EDGE_BAND`]·L;
    /// - no triangle has an angle below [`MIN_ANGLE_DEG`].
    ///
    /// Returns what it measured, or a description of every violated invariant.
    pub fn check_invariants(&self, void: &TriMesh) -> std::result::Result<InvariantReport, String> {
        let mut problems = Vec::new();
        let mut volumes = Vec::new();
        if !void.is_empty() {
            match topology::closed_components(void) {
                Ok(comps) => volumes = comps.iter().map(|c| c.volume).collect(),
                Err(defect) => problems.push(format!("not a valid closed mesh: {defect}")),
            }
        }
        if let Some(v) = volumes.iter().find(|&&v| v <= 0.0) {
            problems.push(format!("a component has non-positive volume {v:.4} mm³ (normals into the void)"));
        }
        let crossings = if problems.is_empty() { intersect::self_intersections(void).len() } else { 0 };
        if crossings > 0 {
            problems.push(format!("{crossings} pair(s) of intersecting triangles"));
        }
        let m = self.params.min_wall;
        let lim = m * (1.0 - self.params.wall_tolerance);
        let walls = self.outer.wall_all(&void.positions);
        let min_phi = walls.iter().map(|w| w.phi).fold(f64::INFINITY, f64::min);
        let below = walls.iter().filter(|w| w.phi < lim).count();
        if below > 0 {
            problems.push(format!("{below} vertex/vertices closer than m(1 − tol) = {lim:.4} mm to the outer surface (min φ = {min_phi:.4})"));
        }
        let face = wall::measure_wall(&self.outer, void, m);
        if !face.holds() {
            let [x, y, z] = face.min_wall_at_mm;
            problems.push(format!(
                "the void's faces come within {:.4} mm of the outer surface (< m(1 − {WALL_TOLERANCE}) = {:.4} mm) at \
                 ({x:.3}, {y:.3}, {z:.3}) mm, over {:.4} mm²",
                face.min_wall_mm,
                m * (1.0 - WALL_TOLERANCE),
                face.thin_wall_area_mm2
            ));
        }
        let l = self.params.target_edge;
        let (mut min_edge, mut max_edge) = (f64::INFINITY, 0.0f64);
        let mut min_angle = std::f64::consts::PI;
        for t in 0..void.triangles.len() {
            let [a, b, c] = void.corners(t);
            for (p, q) in [(a, b), (b, c), (c, a)] {
                let d = p.distance(q);
                min_edge = min_edge.min(d);
                max_edge = max_edge.max(d);
            }
            min_angle = min_angle.min(geom::min_angle(a, b, c));
        }
        if !void.is_empty() {
            if min_edge < EDGE_BAND.0 * l || max_edge > EDGE_BAND.1 * l {
                problems.push(format!(
                    "edge lengths [{min_edge:.4}, {max_edge:.4}] mm outside [{:.4}, {:.4}] mm",
                    EDGE_BAND.0 * l,
                    EDGE_BAND.1 * l
                ));
            }
            if min_angle.to_degrees() < MIN_ANGLE_DEG {
                problems
                    .push(format!("a triangle has an angle of {:.3}° (< {MIN_ANGLE_DEG}°)", min_angle.to_degrees()));
            }
        }
        if problems.is_empty() {
            Ok(InvariantReport {
                vertices: void.positions.len(),
                triangles: void.triangles.len(),
                component_volumes: volumes,
                min_phi,
                min_face_wall: face.min_wall_mm,
                min_edge,
                max_edge,
                min_angle_deg: min_angle.to_degrees(),
            })
        } else {
            Err(problems.join("; "))
        }
    }
}
