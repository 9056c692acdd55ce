//! Contacts that call for a topology change, and their resolution by re-extracting the
//! void from an implicit function on the grid.

use super::*;
use crate::mesh::hash::position_bits as bits;
use crate::track::enforce::{WallMemo, WallRecord};
use crate::track::local::Local;

/// A place calling for a topology change, and which way to force it: `Some(true)`
/// dilates (merge across material), `Some(false)` erodes (pinch a void neck), `None`
/// leaves it to the winding numbers (crossings).
/// `required` contacts (intersections, short edges) violate the invariants; the
/// others (near-contacts across material) are resolved when possible.
pub(super) struct Contact {
    point: DVec3,
    dilate: Option<bool>,
    required: bool,
}

/// The mesh and forcing a local topology change started from, and its patch's scale.
type BeforeLocal = (TriMesh, Vec<(DVec3, f64)>, f64, usize);

impl Tracker {
    /// Everything that calls for a topology change: proximity closer than the
    /// collision distance ([`collide::detect`]), intersecting triangles
    /// ([`intersect::self_intersections`]) and edges shorter
    /// than [`EDGE_BAND`]`.0·L` that remeshing could not remove (under-resolved
    /// tubes, [`remesh::short_edges`]).
    /// Timed into `stats.collision_ms`.
    pub(super) fn contacts(&self, mesh: &TriMesh, stats: &mut AdvanceStats) -> Result<Vec<Contact>> {
        let t = Instant::now();
        let l = self.params.target_edge;
        let delta = self.params.collision_distance * l;
        // Two parts of the void about to touch across material merge. Thin void
        // (two sides of a sheet close together) is left alone: it is valid, and it
        // pinches by itself once its sides cross or its edges get too short.
        // The proximity search and the crossing test read the same mesh: one on each core.
        let (near, crossings) = rayon::join(
            || collide::detect(mesh, &mesh.vertex_normals(), delta, 100_000, false),
            || intersect::self_intersections(mesh),
        );
        let mut out: Vec<Contact> = near
            .into_iter()
            .filter_map(|c| match c.kind {
                CollisionKind::Proximity { through_material: true, .. } => {
                    Some(Contact { point: c.point, dilate: Some(true), required: false })
                }
                _ => None,
            })
            .collect();
        // Crossings, folds of neighbours included, with the exact test the invariants use.
        for (a, _) in crossings {
            let [p, q, r] = mesh.corners(a as usize);
            out.push(Contact { point: (p + q + r) / 3.0, dilate: None, required: true });
        }
        for e in remesh::short_edges(mesh, EDGE_BAND.0 * l)? {
            out.push(Contact { point: e.point, dilate: Some(e.through_material), required: true });
        }
        stats.collision_ms += ms(t);
        Ok(out)
    }

    /// Detects contacts; while there are any, re-extracts the void (forcing the
    /// topology change at contacts that do not resolve themselves), re-meshes, and
    /// puts the vertices away from every contact back onto the surface as it was
    /// (so the change stays local up to resampling). With `sag_reach` given, the wall
    /// passes after a change find the [`WallState`] of what they leave, and the one of the
    /// mesh returned comes with it (`None` when no change was made: the caller's own wall
    /// pass found it).
    pub(super) fn resolve_contacts(
        &self,
        mesh: TriMesh,
        stuck: Vec<DVec3>,
        sag_reach: Option<f64>,
        stats: &mut AdvanceStats,
    ) -> Result<(TriMesh, Option<WallState>)> {
        self.resolve_contacts_recorded(mesh, stuck, sag_reach, None, stats)
    }

    /// [`Self::resolve_contacts`], with the [`WallRecord`] of the wall pass that left `mesh`:
    /// the wall passes after a local change take what it measured on the part kept.
    pub(super) fn resolve_contacts_recorded(
        &self,
        mut mesh: TriMesh,
        mut stuck: Vec<DVec3>,
        sag_reach: Option<f64>,
        mut record: Option<WallRecord>,
        stats: &mut AdvanceStats,
    ) -> Result<(TriMesh, Option<WallState>)> {
        // The state of the last wall pass over `mesh` (None once anything else changed it).
        let mut state: Option<WallState> = None;
        // What the wall pass that left `mesh` measured (`record`), by position: made when first
        // needed.
        let mut memo: Option<WallMemo> = None;
        let wall =
            |mesh: &mut TriMesh, stats: &mut AdvanceStats, state: &mut Option<WallState>, memo: Option<&WallMemo>| {
                let (stuck, s, _) = self.enforce_wall_memo(mesh, stats, sag_reach, memo)?;
                *state = s;
                Ok::<_, KeelError>(stuck)
            };
        let reference = mesh.clone();
        let mut sites: Vec<DVec3> = Vec::new();
        let mut attempt = 0;
        // The last re-extraction before snapping, to fall back on (walled) where
        // snapping caused a contact; walled only when needed.
        let mut unsnapped: Option<TriMesh> = None;
        // The mesh and forcing before a local topology change, its scale and retries: when the
        // local one leaves anything the invariants forbid, it is made again from that mesh with
        // what it left joining its sites, at the same scale, then over a patch twice as wide,
        // then globally.
        let mut before_local: Option<BeforeLocal> = None;
        loop {
            let mut contacts = self.contacts(&mesh, stats)?;
            if let Some((previous, forcing, scale, tries)) = before_local.take() {
                if !stuck.is_empty() || contacts.iter().any(|c| c.required) {
                    stats.local_fallbacks += 1;
                    if tries < 2 {
                        // What the change left joins its sites, so that the next patch covers it.
                        sites.extend(contacts.iter().filter(|c| c.required).map(|c| c.point));
                        sites.extend(stuck.iter().copied());
                        let wider = if tries == 0 { scale } else { 2.0 };
                        if let Local::Made((out, grown)) =
                            self.local_change(&previous, &forcing, &sites, wider, stats)?
                        {
                            mesh = out;
                            sites = grown;
                            stuck = wall(&mut mesh, stats, &mut state, memo.as_ref())?;
                            before_local = Some((previous, forcing, wider, tries + 1));
                            continue;
                        }
                    }
                    let (out, alt) = self.global_change(&previous, &forcing, &reference, &sites, stats)?;
                    mesh = out;
                    stuck = wall(&mut mesh, stats, &mut state, None)?;
                    unsnapped = Some(alt);
                    continue;
                }
            }
            if !contacts.is_empty() || !stuck.is_empty() {
                if let Some(mut alt) = unsnapped.take() {
                    self.enforce_wall(&mut alt, stats)?;
                    let r2 = (3.0 * self.h()).powi(2);
                    for (p, &q) in mesh.positions.iter_mut().zip(&alt.positions) {
                        if contacts
                            .iter()
                            .any(|c| c.point.distance_squared(q) < r2 || c.point.distance_squared(*p) < r2)
                        {
                            *p = q;
                        }
                    }
                    contacts = self.contacts(&mesh, stats)?;
                    stuck = wall(&mut mesh, stats, &mut state, None)?;
                }
            }
            // Vertices the wall could not take back: the void is too thin there.
            contacts.extend(stuck.drain(..).map(|p| Contact { point: p, dilate: Some(false), required: true }));
            stats.collisions += contacts.len();
            if contacts.is_empty() {
                if attempt > 0 {
                    stats.reextraction_volume_change += mesh.signed_volume() - reference.signed_volume();
                }
                return Ok((mesh, state));
            }
            if attempt >= self.params.max_topology_attempts {
                if contacts.iter().all(|c| !c.required) {
                    // Near-contacts are not invalid: keep the mesh, report them.
                    stats.unresolved_contacts += contacts.len();
                    stats.reextraction_volume_change += mesh.signed_volume() - reference.signed_volume();
                    return Ok((mesh, state));
                }
                let contacts: Vec<&Contact> = contacts.iter().filter(|c| c.required).collect();
                return Err(KeelError::Topology(format!(
                    "{} intersection(s), unremovable short edge(s) or vertices stuck below the wall remain after \
                     {attempt} re-extraction(s), e.g. at ({:.3}, {:.3}, {:.3}) mm",
                    contacts.len(),
                    contacts[0].point.x,
                    contacts[0].point.y,
                    contacts[0].point.z
                )));
            }
            // Crossings resolve themselves through the winding-number union; proximity
            // contacts need the implicit function nudged across the gap: dilated where
            // two parts face each other across material (merge), eroded where a void
            // neck is thinner than the contact distance (pinch). Stronger each attempt.
            let amount = self.h() * (1.0 + attempt as f64);
            let forcing: Vec<(DVec3, f64)> =
                contacts.iter().filter_map(|c| c.dilate.map(|d| (c.point, if d { amount } else { -amount }))).collect();
            sites.extend(contacts.iter().map(|c| c.point));
            stats.change_sites.extend(contacts.iter().map(|c| c.point));
            // Where the patch's loops do not pair with the kept part's, a patch twice as wide
            // often reaches past what made them differ; where its regions are too wide, a
            // wider patch's would be wider still (none made so on the six bench carvings).
            let mut local = None;
            if self.params.local_topology {
                if memo.is_none() {
                    memo = record.take().map(|r| WallMemo::new(&reference, &r));
                }
                for scale in [1.0, 2.0] {
                    match self.local_change(&mesh, &forcing, &sites, scale, stats)? {
                        Local::Made((out, grown)) => {
                            local = Some((out, scale));
                            sites = grown;
                            break;
                        }
                        Local::TooWide => break,
                        Local::Failed => {}
                    }
                }
            }
            let made_locally = local.is_some();
            match local {
                Some((out, scale)) => {
                    before_local = Some((std::mem::replace(&mut mesh, out), forcing, scale, 0));
                    unsnapped = None;
                }
                None => {
                    let (out, alt) = self.global_change(&mesh, &forcing, &reference, &sites, stats)?;
                    mesh = out;
                    unsnapped = Some(alt);
                }
            }
            stuck = wall(&mut mesh, stats, &mut state, if made_locally { memo.as_ref() } else { None })?;
            attempt += 1;
        }
    }

    /// One local topology change of `mesh` ([`Tracker::reextract_local`], patch widened by
    /// `scale`), re-meshed, with the sites it was made for, or why it cannot be made.
    pub(super) fn local_change(
        &self,
        mesh: &TriMesh,
        forcing: &[(DVec3, f64)],
        sites: &[DVec3],
        scale: f64,
        stats: &mut AdvanceStats,
    ) -> Result<Local<(TriMesh, Vec<DVec3>)>> {
        let t = Instant::now();
        let stitched = self.reextract_local(mesh, sites, forcing, scale)?;
        stats.reextract_ms += ms(t);
        let (stitched, sites) = match stitched {
            Local::Made(m) => m,
            Local::TooWide => return Ok(Local::TooWide),
            Local::Failed => return Ok(Local::Failed),
        };
        let sites = &sites[..];
        stats.reextractions += 1;
        stats.local_reextractions += 1;
        // Re-meshed near the change only: the kept part, re-meshed by this advance already,
        // stays as it is but for a few rings of faces round the band and the patch.
        let old = position_set(mesh);
        let frozen = frozen_after_change(&old, &stitched, CHANGE_REMESH_RINGS);
        let mut out =
            self.remesh_rounds_frozen(&stitched, self.params.advance_remesh_iterations + 1, Some(frozen), stats)?;
        // Away from the change the surface is the one it came from, as after a global one.
        let t = Instant::now();
        // The patch itself is the new surface: only the band and the kept part are snapped, and
        // of the kept part only what the re-meshing moved.
        let r = self.patch_radius(forcing, scale).max(3.0 * self.h());
        let moved: Vec<bool> = out.positions.iter().map(|p| !old.contains_key(&bits(*p))).collect();
        self.snap_moved_away_from(&mut out, mesh, sites, r, Some(&moved));
        stats.reextract_ms += ms(t);
        Ok(Local::Made((out, sites.to_vec())))
    }

    /// One global re-extraction of `mesh` forced by `forcing` ([`Tracker::reextract`]),
    /// re-meshed; returned snapped back onto `reference` away from `sites`
    /// ([`Tracker::snap_away_from`]) and as extracted.
    pub(super) fn global_change(
        &self,
        mesh: &TriMesh,
        forcing: &[(DVec3, f64)],
        reference: &TriMesh,
        sites: &[DVec3],
        stats: &mut AdvanceStats,
    ) -> Result<(TriMesh, TriMesh)> {
        let t = Instant::now();
        let iso = self.reextract(mesh, forcing)?;
        stats.reextract_ms += ms(t);
        stats.reextractions += 1;
        let mut out = if iso.is_empty() { iso } else { self.remesh_full(&iso, stats)? };
        let alt = out.clone();
        let t = Instant::now();
        self.snap_away_from(&mut out, reference, sites, 3.0 * self.h());
        stats.reextract_ms += ms(t);
        Ok((out, alt))
    }

    /// Moves every vertex of `mesh` farther than `radius` (mm; 3h after a global change, the
    /// patch's radius after a local one) from all `sites` onto `reference`:
    /// to its closest point there (when within h and facing the same way), lifted
    /// onto the smooth Phong surface through the reference's vertices and normals
    /// (Boubekeur & Alexa 2008), which the reference's own vertices lie on. A global
    /// re-extraction thereby changes the surface only near the topology change; the
    /// rest is resampled from the surface it came from. (Landing on the flat faces
    /// instead would cut every corner twice and lose volume systematically.)
    pub(super) fn snap_away_from(&self, mesh: &mut TriMesh, reference: &TriMesh, sites: &[DVec3], radius: f64) {
        self.snap_moved_away_from(mesh, reference, sites, radius, None);
    }

    /// [`Self::snap_away_from`] for the vertices of `mesh` marked in `moved` only (all without).
    fn snap_moved_away_from(
        &self,
        mesh: &mut TriMesh,
        reference: &TriMesh,
        sites: &[DVec3],
        radius: f64,
        moved: Option<&[bool]>,
    ) {
        if mesh.is_empty() || reference.is_empty() || moved.is_some_and(|m| !m.iter().any(|&m| m)) {
            return;
        }
        let h = self.h();
        let near = crate::mesh::spatial::NearSites::new(sites, radius);
        let Ok(tree) = parry3d_f64::shape::TriMesh::new(reference.positions.clone(), reference.triangles.clone())
        else {
            return;
        };
        let normals = mesh.vertex_normals();
        let ref_normals = reference.vertex_normals();
        // Each vertex on its own: in parallel, the same positions.
        use rayon::prelude::*;
        mesh.positions.par_iter_mut().zip(&normals).enumerate().for_each_init(Vec::new, |cand, (v, (p, n))| {
            if moved.is_some_and(|m| !m[v]) || near.contains(*p, cand) {
                return;
            }
            use parry3d_f64::query::PointQueryWithLocation;
            if let Some((proj, (tri, _))) = tree.project_local_point_and_get_location_with_max_dist(*p, false, h) {
                let face = reference.triangle_cross(tri as usize).normalize_or_zero();
                if face.dot(*n) > 0.5 {
                    let ids = reference.triangles[tri as usize];
                    *p = geom::phong_point(
                        proj.point,
                        ids.map(|i| reference.positions[i as usize]),
                        ids.map(|i| ref_normals[i as usize]),
                    );
                }
            }
        });
    }

    /// Re-extracts the void from an implicit function on the tracker's grid: the
    /// signed distance to `void` (positive where its winding number is positive, so
    /// overlapping parts merge and inverted, inside-out parts vanish), plus the
    /// `forcing` offsets (mm, positive dilates) applied with a tent of radius 2h around
    /// each point, intersected with {φ ≥ m}. Returns the raw isosurface (not remeshed).
    pub fn reextract(&self, void: &TriMesh, forcing: &[(DVec3, f64)]) -> Result<TriMesh> {
        if void.is_empty() {
            return Ok(TriMesh::default());
        }
        let Some((sub, off)) = self.grid.sub_grid(void.bbox(), 4) else {
            return Ok(TriMesh::default()); // entirely outside the model
        };
        isosurface::extract(&sub, &self.implicit(&sub, off, void, forcing))
    }

    /// The implicit function of a re-extraction on `sub` (a sub-grid of the tracker's grid at
    /// offset `off`): the clamped signed distance to `void`, forced, intersected with
    /// {φ ≥ m}, thin parts removed (see [`Tracker::reextract`]).
    pub(super) fn implicit(&self, sub: &Grid, off: [usize; 3], void: &TriMesh, forcing: &[(DVec3, f64)]) -> Vec<f64> {
        let h = self.h();
        // Exact values are needed where the forced field can cross zero in a cell.
        let push = forcing.iter().map(|f| f.1.abs()).fold(0.0, f64::max);
        let band = 2.0 * h + push;
        let mut s = grid::clamped_signed_distance(sub, void, band);
        let radius = 2.0 * h;
        for &(c, amount) in forcing {
            let lo = c - DVec3::splat(radius);
            let hi = c + DVec3::splat(radius);
            let r = |a: usize| {
                let i0 = ((lo[a] - sub.origin[a]) / h).ceil().max(0.0) as usize;
                let i1 = (((hi[a] - sub.origin[a]) / h).floor().max(-1.0) + 1.0) as usize;
                (i0, i1.min(sub.n[a]))
            };
            let ((i0, i1), (j0, j1), (k0, k1)) = (r(0), r(1), r(2));
            for k in k0..k1 {
                for j in j0..j1 {
                    for i in i0..i1 {
                        let w = 1.0 - sub.point(i, j, k).distance(c) / radius;
                        if w > 0.0 {
                            let idx = sub.index(i, j, k);
                            // Keep the strongest push at each point (tents do not add up).
                            let base = s[idx];
                            let pushed = base + amount * w;
                            s[idx] = if amount > 0.0 { pushed.max(base) } else { pushed.min(base) };
                        }
                    }
                }
            }
        }
        let m = self.params.min_wall;
        // Per layer of the sub-grid, in parallel.
        use rayon::prelude::*;
        s.par_chunks_mut(sub.n[0] * sub.n[1]).enumerate().for_each(|(k, layer)| {
            for j in 0..sub.n[1] {
                for i in 0..sub.n[0] {
                    let g = self.grid.index(i + off[0], j + off[1], k + off[2]);
                    let idx = i + sub.n[0] * j;
                    layer[idx] = layer[idx].min(self.phi[g] - m);
                }
            }
        });
        grid::remove_thin(sub, &mut s, self.thin_tau());
        s
    }
}

/// Rings of faces round a local change's band and patch that are re-meshed with them: room for
/// the zipped band's faces to relax into the kept part. With 2 rings the elephant's spin
/// objective came out 0.4576 and blub's float 0.1399, against 0.4517 and 0.1152 re-meshing
/// everything; with 5, 0.4549 and 0.1095 (bunny, spot and armadillo stand c_z 0.02–0.08 mm lower
/// than re-meshing everything), at the same cost on the 16 000-vertex bunny as with 2.
const CHANGE_REMESH_RINGS: usize = 5;

/// The positions of `mesh`, by their bits.
fn position_set(mesh: &TriMesh) -> crate::mesh::hash::FastMap<[u64; 3], ()> {
    let mut set = crate::mesh::hash::fast_map(mesh.positions.len());
    for &p in &mesh.positions {
        set.insert(bits(p), ());
    }
    set
}

/// Which vertices of `changed` (a local change of the mesh whose positions are `was`, by
/// [`position_set`]) the re-meshing leaves where they are: the old vertices, at the very same
/// position, more than `rings` rings of faces from any face with a vertex that is not (the band
/// and the patch).
fn frozen_after_change(was: &crate::mesh::hash::FastMap<[u64; 3], ()>, changed: &TriMesh, rings: usize) -> Vec<bool> {
    let mut free: Vec<bool> = changed.positions.iter().map(|&p| !was.contains_key(&bits(p))).collect();
    for _ in 0..=rings {
        let mut grown = free.clone();
        for t in &changed.triangles {
            if t.iter().any(|&v| free[v as usize]) {
                for &v in t {
                    grown[v as usize] = true;
                }
            }
        }
        free = grown;
    }
    free.into_iter().map(|f| !f).collect()
}
