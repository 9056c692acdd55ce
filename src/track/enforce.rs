//! The wall enforced after every step: vertices projected back onto φ = m (Eq. 21) and
//! faces closer than m lifted.

use super::*;
use crate::mesh::hash::{fast_map, position_bits as bits, FastMap};
use crate::track::outer::{FaceWall, WallSample};
use rayon::prelude::*;

/// The wall at a void's vertices and on its faces, what each linearisation needs (Eq. 22 and
/// DESIGN.md §4): the exact sample at every vertex within reach, and per vertex the largest
/// sag of its faces, `σ_T = min_v φ(v) − d_T` (d_T the face's exact distance to the outer surface),
/// about L²/(8R) where the offset surface is concave seen from the void; the LP keeps each
/// vertex that much above m, so that its faces stay at the wall rather than pass it.
#[derive(Clone, Debug, PartialEq)]
pub struct WallState {
    /// φ and ∇φ at each vertex: exact within the state's reach (at every vertex of a face
    /// that may be measured, and wherever φ may be below the reach); elsewhere
    /// [`WallSample::below`] the grid's lower bound of φ, which leaves the LP's bound of that
    /// vertex's motion inactive, as the exact sample would for a step within the reach.
    pub samples: Vec<WallSample>,
    /// Each vertex's sag margin (mm, ≥ 0): the largest sag of its faces nearer to the outer
    /// surface than the state's reach. A face no nearer than that counts no sag: its vertices
    /// less its sag (its distance, at least) are then above the LP's wall by the largest step
    /// limit, so the wall's bound on their motion is inactive with its sag or without.
    pub sags: Vec<f64>,
}

impl WallState {
    /// From the samples (exact at every vertex of a measured face) and each face's distance
    /// (`None`: not measured, or no closer than its lowest vertex).
    fn from_faces(mesh: &TriMesh, samples: Vec<WallSample>, dist: &[Option<f64>]) -> WallState {
        let mut sags = vec![0.0f64; samples.len()];
        for (ids, d) in mesh.triangles.iter().zip(dist) {
            let Some(d) = *d else { continue };
            let lowest = ids.iter().map(|&v| samples[v as usize].phi).fold(f64::INFINITY, f64::min);
            let sag = (lowest - d).max(0.0);
            for &v in ids {
                sags[v as usize] = sags[v as usize].max(sag);
            }
        }
        WallState { samples, sags }
    }
}

/// A vertex's exact sample ([`Tracker::wall_at`]) and the position it was taken at.
type Known = (DVec3, WallSample);

/// A face's measure in a wall pass: φ at its corners as the test read them, and its distance
/// to the wall below the bound they set (`None`: none closer).
type FaceMeasure = ([f64; 3], Option<f64>);

/// What a wall pass with a sag reach measured on the mesh it left, by vertex and face index:
/// the exact samples and the faces' measures (faces too close to the wall are left out: they
/// are moved, not kept).
#[derive(Clone, Debug, PartialEq)]
pub(super) struct WallRecord {
    samples: Vec<WallSample>,
    sampled: Vec<bool>,
    faces: Vec<Option<FaceMeasure>>,
}

/// A [`WallRecord`] by position: a later pass (same tracker, same reach) over a mesh that keeps
/// some of those vertices and faces exactly, as a local topology change does, takes their
/// samples and measures instead of measuring again. Both are functions of the positions (and,
/// for a face, of the φ its test read at its corners, which must match too): what is taken is
/// what would have been found.
pub(super) struct WallMemo {
    samples: FastMap<[u64; 3], WallSample>,
    faces: FastMap<[[u64; 3]; 3], FaceMeasure>,
}

impl WallMemo {
    /// The memo of `record`, taken on `mesh`.
    pub(super) fn new(mesh: &TriMesh, record: &WallRecord) -> WallMemo {
        let mut samples = fast_map(mesh.positions.len());
        for ((p, s), &exact) in mesh.positions.iter().zip(&record.samples).zip(&record.sampled) {
            if exact {
                samples.insert(bits(*p), *s);
            }
        }
        let mut faces = fast_map(mesh.triangles.len());
        for (t, m) in record.faces.iter().enumerate() {
            if let Some(m) = m {
                faces.insert(mesh.corners(t).map(bits), *m);
            }
        }
        WallMemo { samples, faces }
    }

    fn sample(&self, p: DVec3) -> Option<WallSample> {
        self.samples.get(&bits(p)).copied()
    }

    /// The distance measured on the face with these corners, in this order, when its test read
    /// these very values of φ at them.
    fn face(&self, c: [DVec3; 3], floors: [f64; 3]) -> Option<Option<f64>> {
        self.faces.get(&c.map(bits)).filter(|m| m.0 == floors).map(|m| m.1)
    }
}

impl Tracker {
    /// Projects every vertex with φ < m(1 − tol) onto φ = m along ∇φ (a few Newton
    /// steps, φ being 1-Lipschitz with |∇φ| = 1). Near other parts of the void a
    /// projection that would make faces intersect or flip is not made: such vertices
    /// (where the void is too thin to respect the wall on both sides) are returned,
    /// for a topology change.
    pub(super) fn enforce_wall(&self, mesh: &mut TriMesh, stats: &mut AdvanceStats) -> Result<Vec<DVec3>> {
        Ok(self.enforce_wall_state(mesh, stats, None)?.0)
    }

    /// [`Self::enforce_wall`], and with `sag_reach` given, the [`WallState`] of the mesh it
    /// leaves (with that reach), found in its face pass, when no vertex is left stuck.
    pub(super) fn enforce_wall_state(
        &self,
        mesh: &mut TriMesh,
        stats: &mut AdvanceStats,
        sag_reach: Option<f64>,
    ) -> Result<(Vec<DVec3>, Option<WallState>)> {
        self.enforce_wall_memo(mesh, stats, sag_reach, None).map(|(stuck, state, _)| (stuck, state))
    }

    /// [`Self::enforce_wall_state`], taking what `memo` holds of the mesh instead of measuring
    /// it again (the same results), and with a sag reach the [`WallRecord`] of the mesh left.
    pub(super) fn enforce_wall_memo(
        &self,
        mesh: &mut TriMesh,
        stats: &mut AdvanceStats,
        sag_reach: Option<f64>,
        memo: Option<&WallMemo>,
    ) -> Result<(Vec<DVec3>, Option<WallState>, Option<WallRecord>)> {
        let t = Instant::now();
        let m = self.params.min_wall;
        let lim = m * (1.0 - self.params.wall_tolerance);
        // Each vertex's projection on its own (exact queries, in parallel), and the exact
        // sample where the vertex will be when it has one.
        let found: Vec<(Option<DVec3>, Option<Known>)> = mesh
            .positions
            .par_iter()
            .map(|p| {
                // φ is 1-Lipschitz: the nearest grid sample bounds it from below, which
                // spares the exact query for vertices well inside.
                let lb = self.phi_lower_bound(*p);
                if lb >= lim {
                    return (None, None);
                }
                // The full sample (not one bounded at lim), which the face pass reuses where
                // the vertex ends up: found once, not twice.
                let mut s = memo.and_then(|m| m.sample(*p)).unwrap_or_else(|| self.wall_at(*p));
                if s.phi >= lim {
                    return (None, Some((*p, s)));
                }
                let mut x = *p;
                for _ in 0..6 {
                    x += s.grad * (m - s.phi);
                    s = self.wall_at(x);
                    if s.phi >= m * (1.0 - 0.25 * self.params.wall_tolerance) {
                        break;
                    }
                }
                (Some(x), Some((x, s)))
            })
            .collect();
        let (targets, known): (Vec<Option<DVec3>>, Vec<Option<Known>>) = found.into_iter().unzip();
        let any = targets.iter().any(Option::is_some);
        let mut stuck = Vec::new();
        if any {
            let (moved, left) = remesh::guarded_moves(mesh, &targets, self.params.target_edge, 0.0)?;
            stats.wall_projections += targets.iter().filter(|t| t.is_some()).count() - left.len();
            stuck = left.iter().map(|&v| mesh.positions[v as usize]).collect();
            *mesh = moved;
        }
        let (lifted, state, record) = self.enforce_face_wall(mesh, stats, sag_reach, &known, memo)?;
        stuck.extend(lifted);
        stats.wall_ms += ms(t);
        let state = if stuck.is_empty() { state } else { None };
        Ok((stuck, state, record))
    }

    /// The wall on faces (DESIGN.md §4): every triangle closer than `m (1 − FACE_TRIGGER)` to
    /// the outer surface (exact triangle–triangle distance, [`OuterSurface::face_wall`]) is
    /// lifted to `m (1 + FACE_GOAL)` with the least motion of its vertices (see below); a
    /// vertex of several such faces takes the largest move. Rounds repeat, on the faces
    /// whose vertices moved, until no face is too close. Moves that would make faces
    /// intersect or flip, or an edge shorter than the remesher's band, are not made
    /// ([`remesh::guarded_moves`]); the vertices of faces still thinner than the promise
    /// (`m (1 − WALL_TOLERANCE/2)`) are returned for a topology change: the void is too thin
    /// there to keep its wall on both sides.
    ///
    /// With `sag_reach` given, φ is exact at every vertex within that reach
    /// ([`Self::vertices_within`]), the faces whose lowest vertex is
    /// within `sag_reach` (less [`wall::reach_of_vertices`]) of the wall are measured up to
    /// the lesser of that vertex's φ and the reach, and the [`WallState`] of the mesh left is
    /// returned with it when no face is left too close: the next linearisation's samples and
    /// sags, without a second pass. `known` holds the vertex pass's exact samples, by vertex,
    /// with the position each was taken at; `memo`, what an earlier pass measured by position
    /// (taken where it applies, in the first round). With a sag reach, the [`WallRecord`] of the
    /// mesh left comes with it, whatever the outcome.
    fn enforce_face_wall(
        &self,
        mesh: &mut TriMesh,
        stats: &mut AdvanceStats,
        sag_reach: Option<f64>,
        known: &[Option<Known>],
        memo: Option<&WallMemo>,
    ) -> Result<(Vec<DVec3>, Option<WallState>, Option<WallRecord>)> {
        const FACE_TRIGGER: f64 = 5e-4;
        const FACE_GOAL: f64 = 1e-3;
        const ROUNDS: usize = 6;
        let m = self.params.min_wall;
        let trigger = m * (1.0 - FACE_TRIGGER);
        let goal = m * (1.0 + FACE_GOAL);
        // φ at the vertices: the grid's lower bound (valid, if loose, in the face test below),
        // made exact where a face could be close: no point of a face is farther than ℓ/√3 from
        // its vertices, and edges stay below EDGE_BAND.1·L.
        let longest = EDGE_BAND.1 * self.params.target_edge / 3f64.sqrt();
        let exact = |p: DVec3, lb: f64| if lb < trigger + longest { self.wall_at(p).phi } else { lb };
        let skip_above = sag_reach.map_or(trigger, |r| r.max(trigger));
        // With a sag reach, the state's samples: exact wherever a face may be measured.
        let (mut samples, mut sampled) = if sag_reach.is_some() {
            self.wall_samples_within(mesh, skip_above, known, memo)
        } else {
            (Vec::new(), Vec::new())
        };
        let mut phi: Vec<f64> = if sag_reach.is_some() {
            samples.iter().map(|s| s.phi).collect()
        } else {
            mesh.positions.par_iter().map(|&p| exact(p, self.phi_lower_bound(p))).collect()
        };
        // Each face's distance to the wall below its bound, as last measured (with a sag reach).
        let mut dist: Vec<Option<f64>> = vec![None; if sag_reach.is_some() { mesh.triangles.len() } else { 0 }];
        // Each face's measure, as last taken (with a sag reach; `None` for a face too close).
        let mut measures: Vec<Option<FaceMeasure>> = vec![None; dist.len()];
        // With a sag reach, the record of the mesh as it is now (the state it ends in).
        let record = |mesh: &TriMesh, samples: &[WallSample], sampled: &[bool], measures: Vec<Option<FaceMeasure>>| {
            sag_reach.map(|_| {
                debug_assert_eq!(measures.len(), mesh.triangles.len());
                WallRecord { samples: samples.to_vec(), sampled: sampled.to_vec(), faces: measures }
            })
        };
        // Faces to test: all at first, then those with a moved vertex.
        let mut active: Vec<bool> = vec![true; mesh.triangles.len()];
        let mut previous_worst = 0.0;
        for round in 0..=ROUNDS {
            // A face measured again has its vertices' exact samples, as the first round's did.
            if sag_reach.is_some() && round > 0 {
                let mut want: Vec<u32> = Vec::new();
                for (t, ids) in mesh.triangles.iter().enumerate() {
                    if active[t] {
                        for &v in ids {
                            if !sampled[v as usize] {
                                sampled[v as usize] = true;
                                want.push(v);
                            }
                        }
                    }
                }
                let fresh: Vec<WallSample> =
                    want.par_iter().map(|&v| self.wall_at(mesh.positions[v as usize])).collect();
                for (&v, s) in want.iter().zip(fresh) {
                    phi[v as usize] = s.phi;
                    samples[v as usize] = s;
                }
            }
            let mut worst = f64::INFINITY;
            let normals = mesh.vertex_normals();
            let mut push: Vec<Option<(f64, DVec3)>> = vec![None; mesh.positions.len()];
            let mut close = Vec::new();
            // The exact face–wall distances in parallel; the pushes gathered in face order.
            // Each active face: where it comes closest (when closer than its bound), its
            // distance, and the φ its test read at its corners.
            type Found = (usize, Option<FaceWall>, Option<f64>, [f64; 3]);
            let found: Vec<Found> = (0..mesh.triangles.len())
                .into_par_iter()
                .filter_map(|t| {
                    if !active[t] {
                        return None;
                    }
                    let c = mesh.corners(t);
                    let floors = mesh.triangles[t].map(|v| phi[v as usize]);
                    let lo = floors.iter().copied().fold(f64::INFINITY, f64::min);
                    let fw = if lo - wall::reach_of_vertices(&c) >= skip_above {
                        None
                    } else {
                        // Measured before on these very corners, reading the same φ at them:
                        // what the test below would find (never a face too close: those are
                        // not recorded).
                        if round == 0 {
                            if let Some(d) = memo.and_then(|m| m.face(c, floors)) {
                                return Some((t, None, d, floors));
                            }
                        }
                        // φ at the corners (exact, or bounded from below) bounds their own
                        // distances: the search seeks only what could come closer.
                        // A face no nearer than the reach has no sag the LP could meet.
                        let bound = if sag_reach.is_some() { lo.min(skip_above).max(trigger) } else { trigger };
                        self.outer.face_wall_above(c, floors, bound)
                    };
                    (fw.is_some() || sag_reach.is_some()).then(|| (t, fw, fw.map(|f| f.dist), floors))
                })
                .collect();
            // ∇φ at the closest point of each face too close, in parallel (gathered in order).
            let grads: Vec<Option<DVec3>> = found
                .par_iter()
                .map(|(_, fw, _, _)| fw.filter(|f| f.dist < trigger).map(|f| self.wall_at(f.on_face).grad))
                .collect();
            for ((t, fw, d, floors), g) in found.into_iter().zip(grads) {
                if sag_reach.is_some() {
                    dist[t] = d;
                    measures[t] = d.is_none_or(|d| d >= trigger).then_some((floors, d));
                }
                // (A gradient was found exactly for the faces too close.)
                let (Some(fw), Some(g)) = (fw, g) else { continue };
                let ids = &mesh.triangles[t];
                let c = mesh.corners(t);
                close.push(t);
                // The least vertex motion that lifts the face's closest point by what it lacks:
                // vertex k moves by lack·β_k/Σβ² (β the point's barycentric coordinates), so a
                // face that comes closest at a vertex or an edge moves only that vertex or edge.
                // Each vertex retreats into the void along its normal, far enough to lift by
                // that much away from the wall (∇φ at the face's closest point): where the void
                // narrows to a tip between two walls this backs the tip out instead of pushing
                // it onto the other wall.
                let lack = goal - fw.dist;
                worst = worst.min(fw.dist);
                let beta = geom::barycentric(fw.on_face, c[0], c[1], c[2]);
                let b2: f64 = beta.iter().map(|b| b * b).sum();
                for (k, &v) in ids.iter().enumerate() {
                    if beta[k] <= 1e-6 {
                        continue;
                    }
                    let back = -normals[v as usize];
                    let step = lack * beta[k] / b2 / back.dot(g).max(0.25);
                    let slot = &mut push[v as usize];
                    if slot.is_none_or(|(l, _)| step > l) {
                        *slot = Some((step, back * step));
                    }
                }
            }
            if close.is_empty() {
                // The record holds the exact samples, taken before the state's bounds replace some.
                let kept = record(mesh, &samples, &sampled, measures);
                let state = sag_reach.map(|_| {
                    // As a fresh measure would sample the mesh left: bounds where it needs no more.
                    let (need, bounds) = self.vertices_within(mesh, skip_above);
                    for (v, (need, lb)) in need.into_iter().zip(bounds).enumerate() {
                        debug_assert!(!need || sampled[v], "vertex {v} of a measured face not sampled exactly");
                        if !need {
                            samples[v] = WallSample::below(lb);
                        }
                    }
                    WallState::from_faces(mesh, samples, &dist)
                });
                return Ok((Vec::new(), state, kept));
            }
            // A face pushed off one part of the wall onto another (the void is too thin
            // between them) gets worse, not better: stop there.
            let diverging = round >= 2 && worst < previous_worst;
            previous_worst = worst;
            if round == ROUNDS || diverging {
                // Faces a hair short of the goal keep the promise; only those thinner than it
                // call for a topology change.
                let promise = m * (1.0 - 0.5 * WALL_TOLERANCE);
                let left = close
                    .iter()
                    .filter(|&&t| self.outer.face_wall(mesh.corners(t), promise).is_some())
                    .map(|&t| mesh.corners(t)[0])
                    .collect();
                return Ok((left, None, record(mesh, &samples, &sampled, measures)));
            }
            let targets: Vec<Option<DVec3>> =
                push.iter().zip(&mesh.positions).map(|(p, &x)| p.map(|(_, d)| x + d)).collect();
            let wanted = targets.iter().filter(|t| t.is_some()).count();
            let min_edge = 1.05 * EDGE_BAND.0 * self.params.target_edge;
            let (moved, left) = remesh::guarded_moves(mesh, &targets, self.params.target_edge, min_edge)?;
            stats.face_projections += wanted - left.len();
            if left.len() == wanted {
                let stuck = left.iter().map(|&v| mesh.positions[v as usize]).collect();
                return Ok((stuck, None, record(mesh, &samples, &sampled, measures)));
            }
            *mesh = moved;
            // A move keeps the triangles (only positions change): the measures stay by face, and
            // those of the faces moved are taken again below.
            active.iter_mut().for_each(|a| *a = false);
            for (t, ids) in mesh.triangles.iter().enumerate() {
                if ids.iter().any(|&v| targets[v as usize].is_some()) {
                    active[t] = true;
                }
            }
            // The moved vertices' samples where they are now, in parallel (gathered in order).
            let moved_to: Vec<usize> = (0..targets.len()).filter(|&v| targets[v].is_some()).collect();
            let fresh: Vec<WallSample> = moved_to.par_iter().map(|&v| self.wall_at(mesh.positions[v])).collect();
            for (&v, s) in moved_to.iter().zip(fresh) {
                phi[v] = s.phi;
                if let Some(slot) = samples.get_mut(v) {
                    *slot = s;
                    sampled[v] = true;
                }
            }
        }
        Ok((Vec::new(), None, None))
    }

    /// The [`WallState`] of `mesh`, measured afresh: φ exact at every vertex within the reach
    /// ([`Self::vertices_within`]; a bound elsewhere), and the sag
    /// of every face whose lowest vertex is within `sag_reach` (less
    /// [`wall::reach_of_vertices`]) of the wall.
    pub fn wall_state(&self, mesh: &TriMesh, sag_reach: f64) -> WallState {
        let (samples, _) = self.wall_samples_within(mesh, sag_reach, &[], None);
        // The faces' distances in parallel (one exact query each), gathered in face order.
        let dist: Vec<Option<f64>> = (0..mesh.triangles.len())
            .into_par_iter()
            .map(|t| {
                let c = mesh.corners(t);
                let floors = mesh.triangles[t].map(|v| samples[v as usize].phi);
                let lowest = floors.iter().copied().fold(f64::INFINITY, f64::min);
                if lowest - wall::reach_of_vertices(&c) >= sag_reach {
                    return None;
                }
                // A face is never farther than its lowest vertex: only a closer one has a sag,
                // and bounding the search there lets most flat faces go at the first plane test
                // (and no corner, at or beyond the bound by its own φ, is tried). One no nearer
                // than the reach is not measured: whatever its sag, its vertices stay more than
                // the largest step above the LP's wall (see [`WallState::sags`]).
                self.outer.face_wall_above(c, floors, lowest.min(sag_reach)).map(|fw| fw.dist)
            })
            .collect();
        WallState::from_faces(mesh, samples, &dist)
    }

    /// Puts the vertices of `mesh` that came closer than m back on the wall and lifts the
    /// faces that did ([`Tracker::advance`]'s wall passes, without re-meshing or topology
    /// changes). Returns false when some could not be moved (a topology change would be
    /// needed); `mesh` is then partly moved and should be discarded. With it, the
    /// [`WallState`] of the mesh left for `sag_reach`, when its face pass found it (what
    /// [`Tracker::wall_state`] would measure afresh).
    pub fn settle_wall(&self, mesh: &mut TriMesh, sag_reach: f64) -> Result<(bool, Option<WallState>)> {
        let mut stats = AdvanceStats::default();
        let (stuck, state) = self.enforce_wall_state(mesh, &mut stats, Some(sag_reach))?;
        Ok((stuck.is_empty(), state))
    }

    /// [`OuterSurface::wall`] at `p`, its search bounded by the nearest grid sample: φ is
    /// 1-Lipschitz, so the outer surface is within |φ(g)| + |p − g| of `p` wherever φ(g) is
    /// exact (the same sample, found without visiting the farther parts of the surface).
    pub(super) fn wall_at(&self, p: DVec3) -> WallSample {
        if let Some((idx, d)) = self.grid.nearest(p) {
            if self.sample_exact(idx) {
                let v = self.phi[idx].abs();
                let reach = (v + d) * (1.0 + 1e-9) + 1e-9 * (1.0 + p.abs().max_element());
                if let Some(s) = self.outer.wall_within(p, reach) {
                    return s;
                }
            }
        }
        self.outer.wall(p)
    }

    /// Which vertices of `mesh` need their exact sample for a wall state of reach `reach`
    /// (mm), and every vertex's lower bound of φ from the grid. A vertex needs it when one
    /// of its faces may be measured (its lowest bound, less the face's reach
    /// [`wall::reach_of_vertices`], is below `reach`: only then can the exact test measure
    /// it), or when its own bound is below `reach` (plus a micrometre, against rounding).
    /// Any other vertex is more than `reach` above the wall, with no sag: no LP step within
    /// the reach's step limit can bring it to the wall, and the LP's bound of its motion is
    /// inactive whatever its exact φ and ∇φ.
    fn vertices_within(&self, mesh: &TriMesh, reach: f64) -> (Vec<bool>, Vec<f64>) {
        let bounds: Vec<f64> = mesh.positions.par_iter().map(|&p| self.phi_lower_bound(p)).collect();
        let mut need: Vec<bool> = bounds.iter().map(|&b| !(b >= reach + 1e-3)).collect();
        for (t, ids) in mesh.triangles.iter().enumerate() {
            let lo = ids.iter().map(|&v| bounds[v as usize]).fold(f64::INFINITY, f64::min);
            if !(lo - wall::reach_of_vertices(&mesh.corners(t)) >= reach) {
                for &v in ids {
                    need[v as usize] = true;
                }
            }
        }
        (need, bounds)
    }

    /// The samples of a wall state of reach `reach` (mm) at the vertices of `mesh`, and which
    /// are exact: [`Self::wall_at`] where [`Self::vertices_within`] needs it (taken from
    /// `known`, by vertex, where that holds the sample of the very same position),
    /// [`WallSample::below`] the grid's bound elsewhere.
    fn wall_samples_within(
        &self,
        mesh: &TriMesh,
        reach: f64,
        known: &[Option<Known>],
        memo: Option<&WallMemo>,
    ) -> (Vec<WallSample>, Vec<bool>) {
        let (need, bounds) = self.vertices_within(mesh, reach);
        let samples = mesh
            .positions
            .par_iter()
            .enumerate()
            .zip(&need)
            .zip(&bounds)
            .map(|(((v, &p), &need), &lb)| {
                if !need {
                    return WallSample::below(lb);
                }
                match known.get(v) {
                    Some(Some((at, s))) if *at == p => *s,
                    _ => memo.and_then(|m| m.sample(p)).unwrap_or_else(|| self.wall_at(p)),
                }
            })
            .collect();
        (samples, need)
    }

    /// A lower bound of φ at `p` from the nearest grid sample, less the distance to it (φ is
    /// 1-Lipschitz): where the sample is exact, or clamped inside (below φ there). −∞ off the grid
    /// and where the sample is clamped outside, which is above φ. (Callers compare the bound with
    /// thresholds above zero, which a sample outside never reaches either way.)
    pub(super) fn phi_lower_bound(&self, p: DVec3) -> f64 {
        match self.grid.nearest(p) {
            Some((idx, d)) if self.phi[idx] > 0.0 || self.sample_exact(idx) => self.phi[idx] - d * (1.0 + 1e-9),
            _ => f64::NEG_INFINITY,
        }
    }

    /// Whether φ's grid sample `idx` is exact: within the band inside, within the band outside
    /// there (a clamped value, which may round a hair below its band, counts as clamped).
    fn sample_exact(&self, idx: usize) -> bool {
        let v = self.phi[idx];
        if v > 0.0 {
            v < self.phi_band
        } else {
            -v < self.phi_outside * (1.0 - 1e-12)
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::mesh::shapes;

    /// A wall pass after a local change, given the memo of the pass before it, finds what it
    /// finds without (the same mesh, state and record), having taken most faces from the memo;
    /// and a memo with wrong distances changes the state, so the memo is what was read.
    #[test]
    fn a_wall_pass_with_a_memo_finds_what_it_finds_without() {
        let outer = shapes::icosphere(20.0, 4);
        let tr = Tracker::new(&outer, TrackParams { min_wall: 2.0, target_edge: 1.5, ..Default::default() }).unwrap();
        let reach = 1.0;
        let mut before = tr.initial_void().unwrap();
        let mut stats = AdvanceStats::default();
        let (stuck, _, record) = tr.enforce_wall_memo(&mut before, &mut stats, Some(reach), None).unwrap();
        assert!(stuck.is_empty());
        let memo = WallMemo::new(&before, &record.unwrap());
        let site = before.positions[0];
        let (changed, _) =
            tr.local_change(&before, &[], &[site], 1.0, &mut stats).unwrap().made().expect("a local change");
        let pass = |memo: Option<&WallMemo>| {
            let mut mesh = changed.clone();
            let (stuck, state, record) =
                tr.enforce_wall_memo(&mut mesh, &mut AdvanceStats::default(), Some(reach), memo).unwrap();
            assert!(stuck.is_empty());
            (mesh, state.expect("a state"), record.expect("a record"))
        };
        let with = pass(Some(&memo));
        let without = pass(None);
        assert!(with == without, "the memo changed the wall pass");
        // Most faces of the changed void are kept faces, measured before with the same φ.
        let (mesh, state, _) = &without;
        let hits = (0..mesh.triangles.len())
            .filter(|&t| {
                let floors = mesh.triangles[t].map(|v| state.samples[v as usize].phi);
                memo.face(mesh.corners(t), floors).is_some()
            })
            .count();
        let measured = without.2.faces.iter().filter(|m| m.is_some()).count();
        eprintln!("{hits} of {} faces ({measured} measured) taken from the memo", mesh.triangles.len());
        assert!(hits > measured / 2, "{hits} hits of {measured} measured faces");
        // Every sample a record keeps is the exact one at its position (not a bound).
        for (m, rec) in [(&before, None), (&without.0, Some(&without.2))] {
            let memo_of = rec.map(|r| WallMemo::new(m, r));
            let memo_of = memo_of.as_ref().unwrap_or(&memo);
            assert!(!memo_of.samples.is_empty());
            for (k, s) in &memo_of.samples {
                let p = DVec3::new(f64::from_bits(k[0]), f64::from_bits(k[1]), f64::from_bits(k[2]));
                assert_eq!(*s, tr.wall_at(p), "the memo's sample at {p} is not the exact one");
            }
        }
        let mut wrong = memo;
        wrong.faces.values_mut().for_each(|m| m.1 = Some(-5.0));
        assert!(pass(Some(&wrong)).1 != without.1, "a wrong memo left the state as it was");
    }
}
