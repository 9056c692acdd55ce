//! The tracker's parameters.

use crate::error::{KeelError, Result};

/// Parameters of the tracker. Lengths in mm.
#[derive(Clone, Debug, PartialEq)]
pub struct TrackParams {
    /// Minimum wall thickness m (mm): every void vertex keeps φ ≥ m (Eq. 21)
    /// (default: 1.5, the paper's value for most models).
    pub min_wall: f64,
    /// Target edge length L of the void mesh (mm) (default: 2.0; see
    /// [`TrackParams::for_model`]).
    pub target_edge: f64,
    /// Tolerance on the wall, as a fraction of m: vertices with φ < m(1 − tol) are
    /// projected back onto φ = m (default: 0.01).
    pub wall_tolerance: f64,
    /// Spacing of the sampling grid used for extraction, as a fraction of L
    /// (default: 0.5).
    pub grid_spacing: f64,
    /// Vertex–triangle distance below which two parts of the void facing each
    /// other across material are in contact and merge, as a fraction of L
    /// (default: 0.02). Parts that cross merge in any case.
    pub collision_distance: f64,
    /// Remeshing rounds after an extraction (default: 4).
    pub extraction_remesh_iterations: usize,
    /// Remeshing rounds per advance (default: 1).
    pub advance_remesh_iterations: usize,
    /// Void components smaller than this fraction of L³ are removed (default: 1.0).
    pub min_component_volume: f64,
    /// Re-extractions tried per advance before giving up (default: 3).
    pub max_topology_attempts: usize,
    /// Parts of the void thinner than this fraction of L are dropped whenever the
    /// void is extracted from the grid (default: 0.6, i.e. 1.2 grid steps): sheets
    /// that thin, where the model is barely thicker than 2m, cannot be sampled and
    /// would come out torn; they are also useless for the print.
    pub min_void_thickness: f64,
    /// Topology changes made near their sites only (re-extracting and re-meshing a
    /// neighbourhood, the rest of the void kept as it is), falling back to a global
    /// re-extraction where that fails (default: true).
    pub local_topology: bool,
}

impl Default for TrackParams {
    fn default() -> Self {
        TrackParams {
            min_wall: 1.5,
            target_edge: 2.0,
            wall_tolerance: 0.01,
            grid_spacing: 0.5,
            collision_distance: 0.02,
            extraction_remesh_iterations: 4,
            advance_remesh_iterations: 1,
            min_component_volume: 1.0,
            max_topology_attempts: 3,
            min_void_thickness: 0.6,
            local_topology: true,
        }
    }
}

impl TrackParams {
    /// Parameters for a model of bounding-box diagonal `diagonal` (mm) and wall
    /// thickness `min_wall` (mm): L = D/70, which gives about 5 000 void vertices on a
    /// 100 mm sphere, the paper's resolution (its Tables 1-3).
    pub fn for_model(diagonal: f64, min_wall: f64) -> Self {
        TrackParams { min_wall, target_edge: diagonal / 70.0, ..Default::default() }
    }

    pub(super) fn validate(&self) -> Result<()> {
        let pos = |x: f64, name: &str| {
            if x > 0.0 && x.is_finite() {
                Ok(())
            } else {
                Err(KeelError::InvalidArgument(format!("{name} must be positive and finite, got {x}")))
            }
        };
        pos(self.min_wall, "minimum wall thickness")?;
        pos(self.target_edge, "target edge length")?;
        pos(self.grid_spacing, "grid spacing")?;
        pos(self.collision_distance, "collision distance")?;
        if !(0.0..=2.0).contains(&self.min_void_thickness) {
            return Err(KeelError::InvalidArgument(format!(
                "minimum void thickness must be in [0, 2] target edge lengths, got {}",
                self.min_void_thickness
            )));
        }
        if !(0.0..0.5).contains(&self.wall_tolerance) {
            return Err(KeelError::InvalidArgument(format!(
                "wall tolerance must be in [0, 0.5) of the wall thickness, got {}",
                self.wall_tolerance
            )));
        }
        Ok(())
    }
}
