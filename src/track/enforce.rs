//! The wall enforced after every step: vertices projected back onto φ = m (Eq. 21) and
//! faces closer than m lifted.

use super::*;
use crate::track::outer::FaceWall;
use rayon::prelude::*;

impl Tracker {
    /// Projects every vertex with φ < m(1 − tol) onto φ = m along ∇φ (a few Newton
    /// steps, φ being 1-Lipschitz with |∇φ| = 1). Near other parts of the void a
    /// projection that would make faces intersect or flip is not made: such vertices
    /// (where the void is too thin to respect the wall on both sides) are returned,
    /// for a topology change.
    pub(super) fn enforce_wall(&self, mesh: &mut TriMesh, stats: &mut AdvanceStats) -> Result<Vec<DVec3>> {
        let t = Instant::now();
        let m = self.params.min_wall;
        let lim = m * (1.0 - self.params.wall_tolerance);
        // Each vertex's projection on its own (exact queries, in parallel).
        let targets: Vec<Option<DVec3>> = mesh
            .positions
            .par_iter()
            .map(|p| {
                // φ is 1-Lipschitz: the nearest grid sample bounds it from below, which
                // spares the exact query for vertices well inside.
                let lb = self.phi_lower_bound(*p);
                if lb >= lim {
                    return None;
                }
                // With 0 ≤ lb ≤ φ, φ < lim needs the wall within lim: a bounded search
                // (the same sample when it finds one).
                let mut s =
                    if lb >= 0.0 { self.outer.wall_within(*p, lim * (1.0 + 1e-9))? } else { self.outer.wall(*p) };
                if s.phi >= lim {
                    return None;
                }
                let mut x = *p;
                for _ in 0..6 {
                    x += s.grad * (m - s.phi);
                    s = self.outer.wall(x);
                    if s.phi >= m * (1.0 - 0.25 * self.params.wall_tolerance) {
                        break;
                    }
                }
                Some(x)
            })
            .collect();
        let any = targets.iter().any(Option::is_some);
        let mut stuck = Vec::new();
        if any {
            let (moved, left) = remesh::guarded_moves(mesh, &targets, self.params.target_edge, 0.0)?;
            stats.wall_projections += targets.iter().filter(|t| t.is_some()).count() - left.len();
            stuck = left.iter().map(|&v| mesh.positions[v as usize]).collect();
            *mesh = moved;
        }
        stuck.extend(self.enforce_face_wall(mesh, stats)?);
        stats.wall_ms += ms(t);
        Ok(stuck)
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
    fn enforce_face_wall(&self, mesh: &mut TriMesh, stats: &mut AdvanceStats) -> Result<Vec<DVec3>> {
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
        let exact = |p: DVec3, lb: f64| if lb < trigger + longest { self.outer.wall(p).phi } else { lb };
        let mut phi: Vec<f64> = mesh.positions.par_iter().map(|&p| exact(p, self.phi_lower_bound(p))).collect();
        // Faces to test: all at first, then those with a moved vertex.
        let mut active: Vec<bool> = vec![true; mesh.triangles.len()];
        let mut previous_worst = 0.0;
        for round in 0..=ROUNDS {
            let mut worst = f64::INFINITY;
            let normals = mesh.vertex_normals();
            let mut push: Vec<Option<(f64, DVec3)>> = vec![None; mesh.positions.len()];
            let mut close = Vec::new();
            // The exact face–wall distances in parallel; the pushes gathered in face order.
            let found: Vec<(usize, FaceWall)> = (0..mesh.triangles.len())
                .into_par_iter()
                .filter_map(|t| {
                    if !active[t] {
                        return None;
                    }
                    let c = mesh.corners(t);
                    let lo = mesh.triangles[t].iter().map(|&v| phi[v as usize]).fold(f64::INFINITY, f64::min);
                    if lo - wall::reach_of_vertices(&c) >= trigger {
                        return None;
                    }
                    self.outer.face_wall(c, trigger).map(|fw| (t, fw))
                })
                .collect();
            for (t, fw) in found {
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
                let g = self.outer.wall(fw.on_face).grad;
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
                return Ok(Vec::new());
            }
            // A face pushed off one part of the wall onto another (the void is too thin
            // between them) gets worse, not better: stop there.
            let diverging = round >= 2 && worst < previous_worst;
            previous_worst = worst;
            if round == ROUNDS || diverging {
                // Faces a hair short of the goal keep the promise; only those thinner than it
                // call for a topology change.
                let promise = m * (1.0 - 0.5 * WALL_TOLERANCE);
                return Ok(close
                    .iter()
                    .filter(|&&t| self.outer.face_wall(mesh.corners(t), promise).is_some())
                    .map(|&t| mesh.corners(t)[0])
                    .collect());
            }
            let targets: Vec<Option<DVec3>> =
                push.iter().zip(&mesh.positions).map(|(p, &x)| p.map(|(_, d)| x + d)).collect();
            let wanted = targets.iter().filter(|t| t.is_some()).count();
            let min_edge = 1.05 * EDGE_BAND.0 * self.params.target_edge;
            let (moved, left) = remesh::guarded_moves(mesh, &targets, self.params.target_edge, min_edge)?;
            stats.face_projections += wanted - left.len();
            if left.len() == wanted {
                return Ok(left.iter().map(|&v| mesh.positions[v as usize]).collect());
            }
            *mesh = moved;
            active.iter_mut().for_each(|a| *a = false);
            for (t, ids) in mesh.triangles.iter().enumerate() {
                if ids.iter().any(|&v| targets[v as usize].is_some()) {
                    active[t] = true;
                }
            }
            for (v, t) in targets.iter().enumerate() {
                if t.is_some() {
                    phi[v] = self.outer.wall(mesh.positions[v]).phi;
                }
            }
        }
        Ok(Vec::new())
    }

    /// Puts the vertices of `mesh` that came closer than m back on the wall and lifts the
    /// faces that did ([`Tracker::advance`]'s wall passes, without re-meshing or topology
    /// changes). Returns false when some could not be moved (a topology change would be
    /// needed); `mesh` is then partly moved and should be discarded.
    pub fn settle_wall(&self, mesh: &mut TriMesh) -> Result<bool> {
        let mut stats = AdvanceStats::default();
        Ok(self.enforce_wall(mesh, &mut stats)?.is_empty())
    }

    /// A lower bound of φ at `p` from the nearest grid sample (−∞ off the grid).
    pub(super) fn phi_lower_bound(&self, p: DVec3) -> f64 {
        let g = &self.grid;
        let f = (p - g.origin) / g.h;
        let r = f.round();
        if r.cmplt(DVec3::ZERO).any() || r.x >= g.n[0] as f64 || r.y >= g.n[1] as f64 || r.z >= g.n[2] as f64 {
            return f64::NEG_INFINITY;
        }
        let idx = g.index(r.x as usize, r.y as usize, r.z as usize);
        self.phi[idx] - (f - r).length() * g.h * (1.0 + 1e-9)
    }
}
