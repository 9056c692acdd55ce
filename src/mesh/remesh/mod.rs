//! Isotropic remeshing of a closed triangle mesh towards a target edge length L
//! (Botsch & Kobbelt, "A remeshing approach to multiresolution modeling", 2004):
//! split edges longer than 4/3·L, collapse edges shorter than 4/5·L, flip edges
//! towards valence 6, relax vertices tangentially; repeat a few rounds.
//!
//! Every operation keeps the mesh closed, 2-manifold and consistently oriented
//! (collapses only under the link condition, never producing a vertex of valence
//! below 3), and every operation preserves the enclosed volume exactly (up to
//! rounding): splits are coplanar; the merged vertex of a collapse is placed on the
//! plane, through the edge midpoint, where the volume is unchanged (the volume is
//! affine in one vertex's position); the volume change of a flip is cancelled by a
//! tiny move of one vertex along its volume gradient; and tangential relaxation
//! moves one vertex at a time orthogonally to its volume gradient (the area-weighted
//! normal, DESIGN.md §4), which leaves the volume unchanged. Only the removal of tiny
//! or inside-out components changes the volume.
//!
//! Near another part of the surface (a sheet thinner than about L, a knife-edge
//! rim, a narrow gap: vertices within 3/4·L of a face turned more than 60° away)
//! every collapse, flip and relaxation move is also checked against the faces
//! around it and refused if it would make two faces intersect, so thin parts are
//! remeshed without passing through themselves.

mod collapse;
mod components;
mod flip;
pub(crate) mod guard;
mod moves;
mod relax;
mod split;

use crate::error::{KeelError, Result};
use crate::mesh::distance::segment_crosses_triangle;
use crate::mesh::geom::{max_angle_cos, triangle_quality};
use crate::mesh::halfedge::{Diamond, FaceId, HalfEdgeId, HalfEdgeMesh, IdVec, VertexId};
use crate::mesh::TriMesh;
use glam::DVec3;
pub use moves::guarded_moves;
/// Flips never create an angle above 155° (cosine below this).
const COS_MAX_ANGLE: f64 = -0.906;
/// Vertices closer than this many target lengths to a part of the surface facing
/// another way are "thin": operations on them are checked against intersections.
const THIN_DISTANCE: f64 = 0.75;
/// A triangle with an angle above 150° is a cap, which flipping may repair.
const COS_CAP_ANGLE: f64 = -0.866;

/// Options of [`remesh`].
#[derive(Clone, Debug, PartialEq)]
pub struct RemeshOptions {
    /// Target edge length L (mm).
    pub target_edge: f64,
    /// Rounds of split / collapse / flip / relax (default: 5).
    pub iterations: usize,
    /// Tangential relaxation step, as a fraction of the way to the area-weighted
    /// centroid of the one-ring (default: 0.5).
    pub smoothing: f64,
    /// Components enclosing less than this volume (mm³) are removed
    /// (default: L³, about eight regular tetrahedra of edge L).
    pub min_component_volume: f64,
    /// Remove components of negative enclosed volume (inside-out shells; for a void,
    /// islands of material floating inside it, which cannot be printed) (default: true).
    pub remove_inverted: bool,
    /// Only vertices within this distance (mm) of one of these points are guarded against
    /// intersections (default: none, every vertex may be). For a surface of which only the
    /// part near the points is kept, the rest serving to close it.
    pub guard_within: Option<(Vec<DVec3>, f64)>,
    /// Per vertex of the input, whether it stays exactly where it is (default: none): no split,
    /// collapse, flip or relaxation moves or removes it, and no edge between two such vertices
    /// is split or flipped, so a surface made only of them comes out as it went in (unless it
    /// is part of a tiny or inside-out component, which is removed whole as ever). For a mesh
    /// changed only near some place, re-meshed there alone.
    pub frozen: Option<Vec<bool>>,
}

impl RemeshOptions {
    /// Options for target edge length `target_edge` (mm) with the defaults above.
    pub fn new(target_edge: f64) -> Self {
        RemeshOptions {
            target_edge,
            iterations: 5,
            smoothing: 0.5,
            min_component_volume: target_edge.powi(3),
            remove_inverted: true,
            guard_within: None,
            frozen: None,
        }
    }
}

/// What [`remesh`] did.
#[derive(Clone, Debug, Default, PartialEq)]
pub struct RemeshStats {
    pub splits: usize,
    pub collapses: usize,
    pub flips: usize,
    /// Collapses refused (topology or geometry) for edges still shorter than 4/5·L.
    pub refused_collapses: usize,
    /// Collapses refused, over all rounds, without being tried again: refused before in the
    /// same round, with nothing they are decided on changed since.
    pub refused_untried: usize,
    /// Components removed (tiny or inside-out).
    pub components_removed: usize,
    /// Enclosed volume before and after (mm³).
    pub volume_before: f64,
    pub volume_after: f64,
}

/// A half-edge mesh being remeshed, with the state of the intersection guard
/// ([`guard`]): the operations of this module are methods on it.
pub(crate) struct Remesher {
    pub(crate) mesh: HalfEdgeMesh,
    /// Vertices near another part of the surface (thin sheets, rims, narrow gaps):
    /// operations touching them are checked against intersections.
    pub(crate) thin: IdVec<VertexId, bool>,
    /// Faces by grid cell, for those checks (entries may be stale or repeated).
    pub(crate) hash: crate::mesh::spatial::SpatialGrid,
    /// Whether any vertex is thin (the checks and the hash are active).
    pub(crate) guard: bool,
    /// Per vertex, the number of the last collapse that moved it or changed its ring (0: none
    /// yet), within one [`Remesher::collapse_short_edges`]: a refused collapse whose
    /// neighbourhood has no later number is refused again without being tried.
    pub(crate) changed: IdVec<VertexId, u32>,
    /// Collapses made so far in that call.
    pub(crate) collapses: u32,
    /// Whether such a collapse is refused without being tried (false only to test that this
    /// changes nothing).
    pub(crate) skip_refused: bool,
    /// Vertices left exactly where they are ([`RemeshOptions::frozen`]; empty: none).
    pub(crate) frozen: IdVec<VertexId, bool>,
}

impl Remesher {
    /// `mesh` with no vertex thin (see [`Remesher::mark_thin`]).
    pub(crate) fn new(mesh: HalfEdgeMesh) -> Self {
        let nv = mesh.pos.len();
        Remesher {
            mesh,
            thin: IdVec::filled(false, nv),
            hash: crate::mesh::spatial::SpatialGrid::new(DVec3::ZERO, 1.0),
            guard: false,
            changed: IdVec::filled(0, nv),
            collapses: 0,
            skip_refused: true,
            frozen: IdVec::filled(false, 0),
        }
    }

    /// Whether `v` is left where it is (a vertex made by a split never is).
    #[inline]
    pub(crate) fn is_frozen(&self, v: VertexId) -> bool {
        self.frozen.get(v).copied().unwrap_or(false)
    }
}

/// Remeshes the closed, 2-manifold, consistently oriented `mesh` towards edge length
/// `opts.target_edge`. Returns the new mesh (same orientation) and statistics.
///
/// Errors: `InvalidMesh` if the input is not closed, 2-manifold and consistently
/// oriented, `InvalidArgument` for a non-positive target length.
pub fn remesh(mesh: &TriMesh, opts: &RemeshOptions) -> Result<(TriMesh, RemeshStats)> {
    if !(opts.target_edge > 0.0 && opts.target_edge.is_finite()) {
        return Err(KeelError::InvalidArgument(format!(
            "target edge length must be positive, got {}",
            opts.target_edge
        )));
    }
    remesh_with(Remesher::new(HalfEdgeMesh::from_trimesh(mesh)?), mesh, opts)
}

/// [`remesh`] of `mesh`, made half-edge as `m`.
fn remesh_with(mut m: Remesher, mesh: &TriMesh, opts: &RemeshOptions) -> Result<(TriMesh, RemeshStats)> {
    let mut stats = RemeshStats { volume_before: mesh.signed_volume(), ..Default::default() };
    let l = opts.target_edge;
    let (lo, hi) = (0.8 * l, 4.0 / 3.0 * l);
    // Operations near another part of the surface are checked against intersections.
    m.mark_thin(mesh, THIN_DISTANCE * l);
    if let Some((points, r)) = &opts.guard_within {
        m.guard_only_near(points, *r);
    }
    if let Some(frozen) = &opts.frozen {
        if frozen.len() != mesh.positions.len() {
            return Err(KeelError::InvalidArgument(format!(
                "{} frozen flags for {} vertices",
                frozen.len(),
                mesh.positions.len()
            )));
        }
        m.frozen = frozen.clone().into();
    }
    // The face hash is filled after the first splits (which ask nothing of it).
    for _ in 0..opts.iterations {
        stats.splits += m.split_long_edges(hi);
        m.rebuild_hash();
        let (c, r, untried) = m.collapse_short_edges(lo, hi, l);
        stats.collapses += c;
        stats.refused_collapses = r;
        stats.refused_untried += untried;
        m.rebuild_hash();
        stats.flips += m.flip_edges(l);
        m.rebuild_hash();
        // The face hash is not rebuilt after the relaxation: the splits that come next
        // only file faces (they ask nothing), and it is rebuilt after them.
        m.relax(opts.smoothing, l);
    } // Relaxation can stretch an edge a little past 4/3·L: split once more so the
      // result's longest edge is bounded.
    stats.splits += m.split_long_edges(hi);
    stats.components_removed = m.remove_components(opts.min_component_volume, opts.remove_inverted);
    let out = m.mesh.to_trimesh();
    stats.volume_after = out.signed_volume();
    Ok((out, stats))
}

/// An edge shorter than wanted that remeshing could not remove, and which way a
/// topology change should resolve it.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct ShortEdge {
    /// Midpoint of the edge (mm).
    pub point: DVec3,
    /// Length (mm).
    pub length: f64,
    /// True when the edge lies on a thin strut of the *outside* wrapped by the
    /// surface (normals pointing towards the strut), false when it lies on a thin
    /// tube of the inside (normals pointing away), the usual reason a collapse is
    /// blocked: a cycle of three edges around a tube narrower than the edge length.
    pub through_material: bool,
}

/// Edges of the closed manifold `mesh` shorter than `min_len` (mm). A short edge
/// whose collapse breaks the link condition sits on a separating cycle of three
/// edges (v0, v1, w): a tube of triangular section, an under-resolved feature that
/// only a topology change removes. Errors as [`remesh`] for invalid input.
pub fn short_edges(mesh: &TriMesh, min_len: f64) -> Result<Vec<ShortEdge>> {
    let any = mesh.triangles.iter().any(|t| {
        (0..3).any(|k| mesh.positions[t[k] as usize].distance(mesh.positions[t[(k + 1) % 3] as usize]) < min_len)
    });
    if !any {
        return Ok(Vec::new());
    }
    let m = HalfEdgeMesh::from_trimesh(mesh)?;
    let normals = mesh.vertex_normals();
    let mut out = Vec::new();
    let mut buf = Vec::new();
    for h in HalfEdgeId::range(m.to.len()) {
        if !m.live(h) || h > m.twin[h] {
            continue;
        }
        let length = m.edge_len(h);
        if length >= min_len {
            continue;
        }
        let (v0, v1) = (m.from(h), m.to[h]);
        let vl = m.to[m.next[h]];
        let vr = m.to[m.next[m.twin[h]]];
        // A third common neighbour closes a cycle around a tube.
        m.ring(v0, &mut buf);
        let n0: Vec<VertexId> = buf.iter().map(|&o| m.to[o]).collect();
        m.ring(v1, &mut buf);
        let w = buf.iter().map(|&o| m.to[o]).find(|w| *w != vl && *w != vr && n0.contains(w));
        let cycle: Vec<VertexId> = match w {
            Some(w) => vec![v0, v1, w],
            None => vec![v0, v1, vl, vr],
        };
        let c = cycle.iter().map(|&v| m.pos[v]).sum::<DVec3>() / cycle.len() as f64;
        let s: f64 = cycle.iter().map(|&v| normals[v.idx()].dot(m.pos[v] - c)).sum();
        let p = 0.5 * (m.pos[v0] + m.pos[v1]);
        out.push(ShortEdge { point: p, length, through_material: s < 0.0 });
    }
    Ok(out)
}

#[cfg(test)]
mod bench;
#[cfg(test)]
mod tests;
