//! Explicit surface tracking of the void Ω (paper §3.4, DESIGN.md §4 "Initial void"
//! and "Surface tracking").
//!
//! The void is a closed, 2-manifold, consistently oriented triangle mesh, possibly of
//! several components, with normals pointing **out of the void, into the material**.
//! The optimizer asks the [`Tracker`] for an initial void (the outer surface offset
//! inward by the wall thickness m) and, each iteration, to advance the void by a
//! normal velocity per vertex. The tracker moves the vertices, re-meshes, pushes
//! vertices that came too close to the outer surface back onto the wall (Eq. 21), lifts
//! the faces between them that did ([`wall`]: the wall is kept on every point of the
//! surface, not only at vertices), detects collisions, and changes the topology when parts of the void touch or a
//! neck pinches, by re-extracting the void from an implicit function on a grid at the
//! mesh's resolution.
//!
//! Conventions:
//! - `advance(void, v)` moves vertex i by `v[i]·n_i`, `n_i` from
//!   [`TriMesh::vertex_normals`] of `void` (area-weighted, out of the void); Δt = 1;
//! - φ is the signed distance to the outer surface, positive inside the model; ∇φ
//!   points away from the wall into the model ([`OuterSurface::wall`]);
//! - the grid samples the void as `{f > 0}`; isosurfaces are oriented from `f > 0`
//!   to `f < 0`, i.e. out of the void ([`isosurface`]);
//! - after every call the void satisfies [`Tracker::check_invariants`].
//!
//! Parts: [`outer`] (φ and ∇φ, the distance to the outer surface), [`grid`]
//! (winding numbers and narrow-band distances on a grid), [`isosurface`] (marching
//! cubes, marching tetrahedra where those fail), [`mod@remesh`] (isotropic, volume-preserving remeshing), [`collide`]
//! (proximity detection), [`topology`] (components and their volumes).

mod advance;
mod contacts;
mod enforce;
mod invariants;
mod local;
pub mod outer;
mod params;
pub mod wall;
// The mesh toolkit the tracker is built on, under its former paths.
pub use crate::mesh::{collide, grid, isosurface, remesh, topology};

pub use advance::AdvanceStats;
pub use enforce::WallState;
pub use invariants::InvariantReport;
pub use outer::{OuterSurface, WallSample};
pub use params::TrackParams;
pub use remesh::{remesh, RemeshOptions, RemeshStats};
pub use wall::{measure_wall, WallMeasure, WALL_TOLERANCE};

use crate::error::{KeelError, Result};
use crate::mesh::{check, geom, intersect, TriMesh};
use collide::CollisionKind;
use glam::DVec3;
use grid::Grid;
use std::time::Instant;

/// Edge lengths of a valid void lie in `[EDGE_BAND.0·L, EDGE_BAND.1·L]`.
pub const EDGE_BAND: (f64, f64) = (0.2, 2.0);
/// Triangles of a valid void have no angle below this (degrees).
pub const MIN_ANGLE_DEG: f64 = 1.0;

/// The surface tracker: the outer surface, its distance field on a grid, and the
/// parameters. Build once per model; then [`Tracker::initial_void`] and repeated
/// [`Tracker::advance`].
pub struct Tracker {
    outer: OuterSurface,
    params: TrackParams,
    /// Sampling grid covering the model (spacing `grid_spacing·L`).
    grid: Grid,
    /// φ at the grid points, exact within `phi_band` inside and [`outside_band`] outside,
    /// clamped beyond.
    phi: Vec<f64>,
    /// The band of `phi` inside (mm): values below it are exact.
    phi_band: f64,
    /// The band of `phi` outside (mm, at most `phi_band`): values above its negative are exact.
    phi_outside: f64,
}

/// How far outside the outer surface the tracker's φ is exact (mm), for walls `m` on a grid of
/// spacing `h`: one spacing beyond `√3 h − m`. Outside, φ is read near the void's side of the
/// wall only, and no farther out than that (φ is 1-Lipschitz):
/// - the extractions read it at the corners of the cells they cut, where {φ ≥ m} meets the cell,
///   so within its diagonal √3 h of a point at m;
/// - the thin-part filter takes its largest value in a window, and a window holding such a cell
///   has its largest value inside;
/// - a local change compares the field at the old void's vertices with h/2, and a corner
///   clamped there is more than √3 h + h/2 below the level: the comparison comes out the same.
///
/// A vertex's nearest sample bounds the search for its exact φ only where that sample is exact.
/// Farther out only φ's sign is read, so the exact distances there, which cost as much as those
/// inside, are not computed. The initial void comes out the same, to the bit, as from φ exact
/// on both sides (the test `the_band_outside_holds_all_the_initial_void_reads`).
fn outside_band(m: f64, h: f64) -> f64 {
    (3f64.sqrt() * h - m).max(0.0) + h
}

impl Tracker {
    /// Builds the tracker for a closed, outward-oriented outer surface.
    ///
    /// Errors: `InvalidArgument` for bad parameters, `InvalidMesh` if the outer mesh
    /// is empty, open, inconsistently oriented or inside-out.
    pub fn new(outer: &TriMesh, params: TrackParams) -> Result<Tracker> {
        params.validate()?;
        let surface = OuterSurface::new(outer)?;
        check::check_topology(outer)
            .map_err(|defect| KeelError::InvalidMesh { what: "outer surface".into(), defect })?;
        if outer.signed_volume() <= 0.0 {
            return Err(KeelError::InvalidArgument(
                "the outer surface is oriented inward (negative volume); flip its triangles".into(),
            ));
        }
        let h = params.grid_spacing * params.target_edge;
        let grid = Grid::covering(outer.bbox(), h, 3)?;
        let band = params.min_wall + 3.0 * h;
        let outside = outside_band(params.min_wall, h).min(band);
        let phi = grid::clamped_signed_distance_outside(&grid, outer, band, outside);
        Ok(Tracker { outer: surface, params, grid, phi, phi_band: band, phi_outside: outside })
    }

    pub fn params(&self) -> &TrackParams {
        &self.params
    }

    pub fn outer(&self) -> &OuterSurface {
        &self.outer
    }

    fn h(&self) -> f64 {
        self.grid.h
    }

    /// Half the thinnest void the extraction keeps (mm).
    fn thin_tau(&self) -> f64 {
        0.5 * self.params.min_void_thickness * self.params.target_edge
    }
}

fn ms(t: Instant) -> f64 {
    t.elapsed().as_secs_f64() * 1e3
}

#[cfg(test)]
mod bench;
#[cfg(test)]
mod stress;
#[cfg(test)]
mod tests;
