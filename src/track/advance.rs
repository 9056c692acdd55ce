//! The initial void and one step of the void: move, re-mesh, wall, contacts.

use super::*;

/// Counts and times (ms) of one [`Tracker::advance`] (or [`Tracker::initial_void`]).
#[derive(Clone, Debug, Default, PartialEq)]
pub struct AdvanceStats {
    pub remesh_ms: f64,
    pub wall_ms: f64,
    pub collision_ms: f64,
    pub reextract_ms: f64,
    pub total_ms: f64,
    /// Remeshing passes run (one per remesh call).
    pub remeshes: usize,
    /// Contacts found (proximity pairs, crossings and folds), summed over checks.
    pub collisions: usize,
    /// Re-extractions from the implicit function (topology changes).
    pub reextractions: usize,
    /// Of these, the ones made locally (`TrackParams::local_topology`).
    pub local_reextractions: usize,
    /// Local changes redone globally because they left intersections, short edges or
    /// vertices below the wall.
    pub local_fallbacks: usize,
    /// Change of the enclosed volume across the re-extractions (mm³; 0 without).
    pub reextraction_volume_change: f64,
    /// Vertices projected back onto the wall.
    pub wall_projections: usize,
    /// Vertex moves of the face-level wall projection (faces closer than m).
    pub face_projections: usize,
    /// Void components removed (tiny or inside-out).
    pub components_removed: usize,
    /// Near-contacts across material still present after the last re-extraction
    /// (valid, but closer than the collision distance).
    pub unresolved_contacts: usize,
    /// Vertices of the result.
    pub vertices: usize,
    /// Where the topology changes were called for: the contacts and the vertices stuck
    /// below the wall that each re-extraction resolved (mm).
    pub change_sites: Vec<DVec3>,
}

impl Tracker {
    /// The initial void: the outer surface offset inward by m (DESIGN.md §4).
    /// φ sampled on the grid, the isosurface φ = m extracted (the void is {φ > m}),
    /// remeshed to L, vertices below the wall projected onto φ = m, contacts resolved.
    /// Regions thinner than 2m get no void.
    ///
    /// Errors: `Infeasible` if the model has no room for a void, naming the numbers.
    pub fn initial_void(&self) -> Result<TriMesh> {
        self.initial_void_with_stats().map(|(m, _)| m)
    }

    /// `void` (a void of this model tracked at another resolution) re-meshed to this tracker's
    /// edge length, its wall enforced and its contacts resolved: the same invariants as
    /// [`Tracker::initial_void`].
    pub fn adopt(&self, void: &TriMesh) -> Result<TriMesh> {
        if void.is_empty() {
            return Ok(TriMesh::default());
        }
        self.settle(void, &mut AdvanceStats::default())
    }

    /// `raw` re-meshed to the target edge length, its wall enforced and its contacts resolved.
    fn settle(&self, raw: &TriMesh, stats: &mut AdvanceStats) -> Result<TriMesh> {
        let mut mesh = self.remesh_full(raw, stats)?;
        let stuck = self.enforce_wall(&mut mesh, stats)?;
        Ok(self.resolve_contacts(mesh, stuck, None, stats)?.0)
    }

    /// The raw surface of the void {φ > d} on the grid (`phi` sampled there), parts thinner than
    /// the smallest allowed pocket removed; not re-meshed.
    pub(super) fn offset_surface(&self, phi: &[f64], d: f64) -> Result<TriMesh> {
        let mut f: Vec<f64> = phi.iter().map(|&p| p - d).collect();
        grid::remove_thin(&self.grid, &mut f, self.thin_tau());
        isosurface::extract(&self.grid, &f)
    }

    /// [`Tracker::initial_void`] with its counts and times.
    pub fn initial_void_with_stats(&self) -> Result<(TriMesh, AdvanceStats)> {
        let t0 = Instant::now();
        let mut stats = AdvanceStats::default();
        let m = self.params.min_wall;
        let t = Instant::now();
        let iso = self.offset_surface(&self.phi, m)?;
        stats.reextract_ms += ms(t);
        let no_room = |what: &str| {
            let phi_max = self.max_inscribed_distance();
            // The void is kept where the sampled φ exceeds m + τ (grid::remove_thin drops
            // voids thinner than about 2τ): the deepest sample decides, not the deepest point.
            let tau = self.thin_tau();
            let deepest = self.phi.iter().copied().fold(f64::NEG_INFINITY, f64::max);
            KeelError::Infeasible(format!(
                "no room for a void{what}: the model is at most about {:.2} mm thick (twice its largest \
                 distance to the surface, {:.2} mm); sampled every {:.2} mm, its deepest sample is {:.2} mm \
                 from the surface, and a void is kept only where the samples reach m + τ = {:.2} + {:.2} = \
                 {:.2} mm (walls of {:.2} mm, and a void at least {:.2} mm thick: {:.1} of its edge length \
                 {:.2} mm); use walls thinner than about {:.2} mm, or a finer void (--void-vertices)",
                2.0 * phi_max,
                phi_max,
                self.h(),
                deepest,
                m,
                tau,
                m + tau,
                m,
                2.0 * tau,
                self.params.min_void_thickness,
                self.params.target_edge,
                (deepest - tau).max(0.0),
            ))
        };
        if iso.is_empty() {
            return Err(no_room(""));
        }
        let mesh = self.settle(&iso, &mut stats)?;
        if mesh.is_empty() {
            return Err(no_room(" larger than the smallest allowed pocket"));
        }
        stats.total_ms = ms(t0);
        stats.vertices = mesh.positions.len();
        Ok((mesh, stats))
    }

    /// A void of about `volume` (mm³), less than `initial_volume`, the volume of
    /// [`Tracker::initial_void`]: the outer surface offset inward by the depth d > m whose void
    /// {φ > d} holds about that volume, re-meshed, its wall enforced and its contacts resolved
    /// as the initial void's. It is where a flow that shrinks the void at the same normal speed
    /// everywhere (the LP's step for a volume alone) arrives, without the topology changes on
    /// the way. φ beyond the band where it is exact is extended by [`grid::extend_inward`]; the
    /// depth is found by bisection on the samples' estimate of the volume (each sample holds
    /// the share of its cell that (φ − d)/h + ½ gives, clamped to [0, 1]), scaled by the initial
    /// void's volume over its own estimate. `None` where that depth leaves no void.
    pub fn deeper_void(&self, volume: f64, initial_volume: f64) -> Result<Option<TriMesh>> {
        let m = self.params.min_wall;
        if !(volume > 0.0 && volume < initial_volume) {
            return Ok(None);
        }
        let h = self.h();
        let mut phi = self.phi.clone();
        grid::extend_inward(&self.grid, &mut phi, self.phi_band);
        // Only the samples that can hold some of a void at depth m or more count.
        let inner: Vec<f64> = phi.iter().copied().filter(|&p| p > m - h).collect();
        let estimate = |d: f64| inner.iter().map(|&p| ((p - d) / h + 0.5).clamp(0.0, 1.0)).sum::<f64>() * h.powi(3);
        let at_wall = estimate(m);
        if !(at_wall > 0.0) {
            return Ok(None);
        }
        let want = volume / initial_volume * at_wall;
        let (mut lo, mut hi) = (m, inner.iter().copied().fold(m, f64::max) + h);
        for _ in 0..40 {
            let mid = 0.5 * (lo + hi);
            if estimate(mid) > want {
                lo = mid;
            } else {
                hi = mid;
            }
        }
        let iso = self.offset_surface(&phi, 0.5 * (lo + hi))?;
        if iso.is_empty() {
            return Ok(None);
        }
        let mesh = self.settle(&iso, &mut AdvanceStats::default())?;
        Ok((!mesh.is_empty()).then_some(mesh))
    }

    /// The largest distance from an interior point to the outer surface (mm): the best
    /// grid sample refined by hill climbing on φ. Twice it is the model's thickness at
    /// its thickest.
    pub fn max_inscribed_distance(&self) -> f64 {
        let best = (0..self.phi.len()).max_by(|&a, &b| self.phi[a].total_cmp(&self.phi[b])).unwrap_or(0);
        let mut p = self.grid.point_of(best);
        let mut s = self.outer.wall(p);
        let mut step = 0.5 * self.h();
        for _ in 0..60 {
            let q = p + s.grad * step;
            let sq = self.outer.wall(q);
            if sq.phi > s.phi {
                p = q;
                s = sq;
            } else {
                step *= 0.5;
                if step < 1e-6 * self.h() {
                    break;
                }
            }
        }
        s.phi.max(self.phi[best])
    }

    /// Advances the void by `normal_velocity` (mm per step, Δt = 1): every vertex moves
    /// by `v_i n_i` with `n_i` the unit area-weighted vertex normal of `void`,
    /// [`TriMesh::vertex_normals`] (pointing out of the void, so `v > 0` grows it; the
    /// direction of the vertex's volume gradient). The optimizer should use the same
    /// normals in Eq. 22 and take φ, ∇φ from [`Tracker::outer`].
    /// Then re-meshes (one round of [`remesh()`]), projects vertices with
    /// φ < m(1 − tol) back onto φ = m, lifts faces closer than m to the wall, and changes the topology where needed by
    /// re-extracting the void from an implicit function on the grid: the signed
    /// distance to the moved mesh (inside where its winding number is positive, so
    /// overlapping parts unite and inverted, inside-out parts vanish) intersected
    /// with {φ ≥ m}; see [`Tracker::reextract`]. Triggers: intersecting triangles
    /// (parts that crossed: merges, pinches), edges shorter than `EDGE_BAND.0·L`
    /// that cannot be collapsed (under-resolved tubes: pinched by a local erosion),
    /// vertices the wall projection cannot move without an intersection and faces the
    /// face pass cannot lift (the void is too thin there: local erosion), and parts closer than the collision distance
    /// across material (merged by a local dilation). After a re-extraction the
    /// vertices away from these places are put back on the surface they came from.
    ///
    /// The result is closed, manifold, oriented, free of intersections, of edges
    /// shorter than `EDGE_BAND.0·L`, of vertices below the wall and of faces closer than
    /// m(1 − [`WALL_TOLERANCE`]/2) to the outer surface (these are enforced); the rest of [`Tracker::check_invariants`] (longest edge, smallest
    /// angle) follows from the remesher and held after every step of every test and
    /// benchmark, but is not enforced. An empty result means the void vanished.
    /// Errors: `InvalidArgument` for a velocity vector of the wrong
    /// length or non-finite entries, `InvalidMesh` for an input that is not a closed
    /// oriented manifold, `Topology` if intersections, short edges or stuck vertices
    /// persist after `max_topology_attempts` re-extractions (near-contacts that
    /// persist are only counted in [`AdvanceStats::unresolved_contacts`]).
    pub fn advance(&self, void: &TriMesh, normal_velocity: &[f64]) -> Result<(TriMesh, AdvanceStats)> {
        self.advance_with_wall(void, normal_velocity, None).map(|(mesh, stats, _)| (mesh, stats))
    }

    /// [`Self::advance`], and with `sag_reach` given, the [`WallState`] of the void it returns
    /// (with that reach), found by the last wall pass over it (the one after a topology change,
    /// if any) when that pass left no vertex stuck: what [`Self::wall_state`] would measure,
    /// without measuring again.
    pub fn advance_with_wall(
        &self,
        void: &TriMesh,
        normal_velocity: &[f64],
        sag_reach: Option<f64>,
    ) -> Result<(TriMesh, AdvanceStats, Option<WallState>)> {
        let t0 = Instant::now();
        let mut stats = AdvanceStats::default();
        if normal_velocity.len() != void.positions.len() {
            return Err(KeelError::InvalidArgument(format!(
                "{} normal velocities for {} void vertices",
                normal_velocity.len(),
                void.positions.len()
            )));
        }
        if let Some(i) = normal_velocity.iter().position(|v| !v.is_finite()) {
            return Err(KeelError::InvalidArgument(format!("normal velocity {i} is not finite")));
        }
        if void.is_empty() {
            return Ok((TriMesh::default(), stats, None));
        }
        let normals = void.vertex_normals();
        let moved = TriMesh {
            positions: void
                .positions
                .iter()
                .zip(&normals)
                .zip(normal_velocity)
                .map(|((&p, &n), &v)| p + n * v)
                .collect(),
            triangles: void.triangles.clone(),
        };
        let mut mesh = self.remesh_rounds(&moved, self.params.advance_remesh_iterations, &mut stats)?;
        let (stuck, state, record) = self.enforce_wall_memo(&mut mesh, &mut stats, sag_reach, None)?;
        let (mesh, after) = self.resolve_contacts_recorded(mesh, stuck, sag_reach, record, &mut stats)?;
        // The state holds only for the very mesh a wall pass left: the contacts change it
        // only by re-extracting (locally or globally), after which their own wall pass found it.
        let state = if stats.reextractions == 0 { state } else { after };
        stats.total_ms = ms(t0);
        stats.vertices = mesh.positions.len();
        Ok((mesh, stats, state))
    }

    /// A freshly extracted void re-meshed (`extraction_remesh_iterations` rounds).
    pub(super) fn remesh_full(&self, mesh: &TriMesh, stats: &mut AdvanceStats) -> Result<TriMesh> {
        self.remesh_rounds(mesh, self.params.extraction_remesh_iterations, stats)
    }

    /// `rounds` rounds of [`remesh()`] towards the target edge, tiny or inside-out
    /// components removed, counted and timed in `stats`.
    pub(super) fn remesh_rounds(&self, mesh: &TriMesh, rounds: usize, stats: &mut AdvanceStats) -> Result<TriMesh> {
        self.remesh_rounds_frozen(mesh, rounds, None, stats)
    }

    /// [`Self::remesh_rounds`], the vertices marked in `frozen` left where they are
    /// ([`RemeshOptions::frozen`]).
    pub(super) fn remesh_rounds_frozen(
        &self,
        mesh: &TriMesh,
        rounds: usize,
        frozen: Option<Vec<bool>>,
        stats: &mut AdvanceStats,
    ) -> Result<TriMesh> {
        let t = Instant::now();
        let opts = RemeshOptions {
            iterations: rounds,
            min_component_volume: self.params.min_component_volume * self.params.target_edge.powi(3),
            frozen,
            ..RemeshOptions::new(self.params.target_edge)
        };
        let (out, rs) = remesh(mesh, &opts)?;
        stats.remesh_ms += ms(t);
        stats.remeshes += 1;
        stats.components_removed += rs.components_removed;
        Ok(out)
    }
}
