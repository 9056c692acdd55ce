//! The optimality certificate of float and stand: a lower bound on the final height of the
//! centre of mass that no carving can beat.
//!
//! **Relaxation.** Describe a carving by its void fraction ν(x) ∈ [0, 1]. A real void keeps a
//! wall of m, so ν = 0 wherever the (signed, 1-Lipschitz) distance φ to the outer surface is
//! below m. Allowing any fraction on a region F' ⊇ F = {φ ≥ m} only enlarges the choice, so the
//! best relaxed value is a lower bound on every carving's.
//!
//! **Float** (mass and c_xy fixed): with the solid's moments S and the target volume V_t,
//! minimising c_z is maximising ∫ν z subject to ∫ν (1, x, y) = A = (V_s − V_t, S_x − V_t b_x,
//! S_y − V_t b_y): a linear program with a box and three rows. Its Lagrangian dual
//! `D(λ) = ∫ (z − λ·(1, x, y))₊ + λ·A` is convex in three variables and `D(λ) ≥ max ∫ν z` for
//! *every* λ (weak duality), so `c_z ≥ (S_z − D(λ)) / V_t` whatever λ is used. The optimal ν
//! is a threshold: void where z > λ₀ + λ₁x + λ₂y.
//!
//! **Stand** (mass free, c_xy fixed): c_z = (S_z − ∫νz)/(V_s − ∫ν) is a ratio. By Dinkelbach,
//! c_z < t is possible iff `max ∫ν (z − t) > S_z − t V_s` over ν with ∫ν(x, y) = (S_x, S_y)
//! (in a frame with the target at x = y = 0); the same dual with λ₀ = t bounds the left side,
//! `U(t) = min_λ₁,λ₂ D_t(λ) + t V_s − S_z`, and every t with `U(t) ≤ 0` is a lower bound. keel
//! iterates t ← c_z(ν_t) (Dinkelbach) to find λ, then takes the largest t with `U(t) ≤ 0` at that λ.
//!
//! **Discretisation.** F' is a union of cubic cells of side h centred on a grid: a cell is kept
//! when it may hold a point with φ ≥ m, i.e. φ(centre) + r ≥ m with r = h√3/2 its half-diagonal
//! (cells with φ(centre) − r ≥ m are certainly free; the others are partial and are counted whole,
//! which enlarges F'). The multipliers come from Newton's method on a smoothed dual (each cell's
//! integral of (ℓ)₊ exact along z at the cell's centre xy, which makes the dual C¹ and piecewise
//! quadratic). The reported bound evaluates the dual at those multipliers with a per-cell upper
//! bound of ∫(ℓ)₊ over the whole cube (exact where ℓ keeps its sign on the cube, the chord of the
//! convex (·)₊ where it changes sign), so it is a true lower bound for every resolution, given
//! exact φ and inside tests. Its looseness comes from the partial cells and the straddling
//! cells; `discretisation_error_mm` is the distance to the same problem solved on the certainly
//! free cells only, an estimate from the other side, and shrinks with h. Partial cells are split
//! into eight [`REFINE_LEVELS`] times before they are counted whole; for stand, where F' would
//! then hold more than the model (its relaxation could remove it all), up to
//! [`MAX_REFINE_LEVELS`] times.

use super::report::{BoundFigures, BoundReport};
use crate::error::{KeelError, Result};
use crate::mass::Moments;
use crate::mesh::TriMesh;
use crate::track::grid::{narrow_band_distance, winding_numbers, Grid};
use glam::{DVec2, DVec3};
use std::time::Instant;

/// Default number of grid points over the model's bounding box.
pub const DEFAULT_GRID_POINTS: f64 = 2e5;

/// How many times a partial cell is split into eight before it is counted whole.
pub const REFINE_LEVELS: usize = 2;
/// At most this many splits for a stand bound whose cells, partial ones counted whole, would
/// hold more than the model (a large model with a thin wall, where a shell of partial cells
/// as thick as a cell outweighs the material between the wall and the surface).
pub const MAX_REFINE_LEVELS: usize = 5;

/// What is held fixed while c_z is lowered.
#[derive(Clone, Copy, Debug)]
pub enum BoundProblem {
    /// Mass = buoyancy (`target_volume` of material, mm³, of `density` kg/m³) and c_xy = the
    /// centre of buoyancy.
    Float { target_volume: f64, cob: DVec3, density: f64 },
    /// c_xy = `target` (input coordinates), mass free.
    Stand { target: DVec2 },
}

/// The certificate.
#[derive(Clone, Debug)]
pub struct Bound {
    /// No carving with the asked wall reaches a lower centre of mass (mm, input coordinates).
    pub c_z_min: f64,
    /// The same relaxation on the certainly free cells only (mm), when its dual converged; the
    /// continuous relaxation's optimum lies between `c_z_min` and about this value.
    pub c_z_inner: Option<f64>,
    /// `c_z_inner − c_z_min` (mm); `None` when the inner problem has no solution (the grid is too
    /// coarse for the certainly free cells alone to hold the void) or its dual did not converge.
    pub discretisation_error: Option<f64>,
    /// Cell size h (mm).
    pub resolution: f64,
    /// Cells certainly free and partial (counted whole).
    pub cells_free: usize,
    pub cells_partial: usize,
    /// Multipliers (λ₀, λ₁, λ₂) of the threshold z = λ₀ + λ₁x + λ₂y (frame coordinates; for stand
    /// λ₀ is the Dinkelbach level).
    pub multipliers: [f64; 3],
    /// Whether the dual converged (Newton, and for stand every Newton solve and the Dinkelbach
    /// iteration). Short of it the bound still holds (any multipliers give one), but may be
    /// looser than the relaxation's optimum.
    pub dual_converged: bool,
    /// Origin of the frame the multipliers are in (input coordinates).
    pub frame_origin: DVec3,
    pub method: &'static str,
    pub seconds: f64,
}

const METHOD_FLOAT: &str = "LP relaxation (void fraction in [0,1] where the wall allows, mass and c_xy fixed), \
     3-multiplier Lagrangian dual by Newton on a voxel grid, evaluated with per-cell worst-case bounds";
const METHOD_STAND: &str = "LP relaxation (void fraction in [0,1] where the wall allows, c_xy fixed), \
     Dinkelbach on the ratio c_z with a 2-multiplier Lagrangian dual by Newton on a voxel grid, \
     evaluated with per-cell worst-case bounds";

/// The cells of F' in frame coordinates.
struct Cells {
    /// Centres (frame coordinates, mm).
    pts: Vec<DVec3>,
    /// Side of each cell (mm).
    sizes: Vec<f64>,
    /// The base grid's spacing (mm), the largest side.
    h: f64,
}

impl Cells {
    fn iter(&self) -> impl Iterator<Item = (DVec3, f64)> + '_ {
        self.pts.iter().copied().zip(self.sizes.iter().copied())
    }
    fn total_volume(&self) -> f64 {
        self.sizes.iter().map(|h| h * h * h).sum()
    }
    fn z_range(&self) -> (f64, f64) {
        let lo = self.iter().map(|(p, h)| p.z - 0.5 * h).fold(f64::INFINITY, f64::min);
        let hi = self.iter().map(|(p, h)| p.z + 0.5 * h).fold(f64::NEG_INFINITY, f64::max);
        (lo, hi)
    }
    /// The first `n` cells.
    fn first(&self, n: usize) -> Cells {
        Cells { pts: self.pts[..n].to_vec(), sizes: self.sizes[..n].to_vec(), h: self.h }
    }

    /// Smoothed Σ vol·g(ℓ) with g the mean of (ℓ + s)₊ over s ∈ [−h/2, h/2], its gradient with
    /// respect to λ (−Σ vol ν f) and Hessian (Σ vol/h f fᵀ over the cells the threshold crosses),
    /// with f = (1, x, y) and ℓ = z − λ·f.
    fn smooth(&self, lam: [f64; 3]) -> (f64, [f64; 3], [[f64; 3]; 3]) {
        let mut val = 0.0;
        let mut nuf = [0.0; 3];
        let mut hess = [[0.0; 3]; 3];
        for (p, h) in self.iter() {
            let l = p.z - lam[0] - lam[1] * p.x - lam[2] * p.y;
            if l <= -0.5 * h {
                continue;
            }
            let vol = h * h * h;
            let f = [1.0, p.x, p.y];
            let nu = if l >= 0.5 * h {
                val += vol * l;
                1.0
            } else {
                let u = l + 0.5 * h;
                val += vol * u * u / (2.0 * h);
                for a in 0..3 {
                    for b in 0..3 {
                        hess[a][b] += vol / h * f[a] * f[b];
                    }
                }
                u / h
            };
            for a in 0..3 {
                nuf[a] += vol * nu * f[a];
            }
        }
        (val, nuf, hess)
    }

    /// The void fractions of the smoothed problem: (∫ν, ∫ν z) with each cell's void at the top
    /// of the cell (the maximiser of the smoothed inner problem).
    fn void_moments(&self, lam: [f64; 3]) -> (f64, f64) {
        let (mut v, mut vz) = (0.0, 0.0);
        for (p, h) in self.iter() {
            let l = p.z - lam[0] - lam[1] * p.x - lam[2] * p.y;
            let nu = ((l + 0.5 * h) / h).clamp(0.0, 1.0);
            let vol = h * h * h;
            v += vol * nu;
            vz += vol * nu * (p.z + 0.5 * h * (1.0 - nu));
        }
        (v, vz)
    }

    /// An upper bound of Σ over the cells of ∫_cube (ℓ)₊ (mm⁴): exact where ℓ keeps its sign on
    /// the cube, the chord of the convex (·)₊ between ℓ's extremes where it changes sign.
    fn rigorous(&self, lam: [f64; 3]) -> f64 {
        let slope = 0.5 * (1.0 + lam[1].abs() + lam[2].abs());
        let mut s = 0.0;
        for (p, h) in self.iter() {
            let w = slope * h;
            let l = p.z - lam[0] - lam[1] * p.x - lam[2] * p.y;
            if l >= w {
                s += h * h * h * l;
            } else if l > -w {
                s += h * h * h * 0.5 * (l + w);
            }
        }
        s
    }
}

/// Minimises `smooth(λ).0 + Σ_{k∈free} λ_k a_k` over the free multipliers by damped Newton.
/// Returns the multipliers and whether the gradient vanished.
fn newton(cells: &Cells, mut lam: [f64; 3], free: &[usize], a: [f64; 3], scale: [f64; 3]) -> ([f64; 3], bool) {
    let objective = |lam: [f64; 3]| {
        let (v, nuf, hess) = cells.smooth(lam);
        let mut val = v;
        let mut g = [0.0; 3];
        for &k in free {
            val += lam[k] * a[k];
            g[k] = a[k] - nuf[k];
        }
        (val, g, hess)
    };
    let (mut val, mut g, mut hess) = objective(lam);
    for _ in 0..200 {
        if free.iter().all(|&k| g[k].abs() <= 1e-10 * scale[k]) {
            return (lam, true);
        }
        // Newton direction on the free block, regularised where the threshold crosses few cells.
        let n = free.len();
        let mut m = [[0.0; 3]; 3];
        let mut rhs = [0.0; 3];
        for (i, &ki) in free.iter().enumerate() {
            for (j, &kj) in free.iter().enumerate() {
                m[i][j] = hess[ki][kj];
            }
            m[i][i] += 1e-9 * hess[ki][ki] + cells.h * cells.h * (scale[ki] / scale[0]).powi(2);
            rhs[i] = -g[ki];
        }
        let d = solve(&m, &rhs, n);
        let mut step = [0.0; 3];
        for (i, &k) in free.iter().enumerate() {
            step[k] = d[i];
        }
        let slope: f64 = free.iter().map(|&k| g[k] * step[k]).sum();
        let mut t = 1.0;
        let mut improved = false;
        // Twenty halvings (a step of 1e-6 of Newton's): a line search that fails that far is at
        // rounding level, and each trial costs a pass over every cell.
        for _ in 0..20 {
            let trial = [lam[0] + t * step[0], lam[1] + t * step[1], lam[2] + t * step[2]];
            let (tv, tg, th) = objective(trial);
            // Strict decrease: once rounding stalls the value, the multipliers are as good as
            // they get (any multipliers give a valid bound; these only make it tight).
            if tv < val && tv <= val + 1e-4 * t * slope.min(0.0) {
                (lam, val, g, hess) = (trial, tv, tg, th);
                improved = true;
                break;
            }
            t *= 0.5;
        }
        if !improved {
            break;
        }
    }
    let ok = free.iter().all(|&k| g[k].abs() <= 1e-7 * scale[k]);
    (lam, ok)
}

/// Gaussian elimination with partial pivoting on the leading n×n block.
fn solve(m: &[[f64; 3]; 3], b: &[f64; 3], n: usize) -> [f64; 3] {
    let mut a = *m;
    let mut x = *b;
    for c in 0..n {
        let p = (c..n).max_by(|&i, &j| a[i][c].abs().total_cmp(&a[j][c].abs())).unwrap_or(c);
        a.swap(c, p);
        x.swap(c, p);
        if a[c][c].abs() < 1e-300 {
            return [0.0; 3];
        }
        for r in c + 1..n {
            let f = a[r][c] / a[c][c];
            for k in c..n {
                a[r][k] -= f * a[c][k];
            }
            x[r] -= f * x[c];
        }
    }
    for c in (0..n).rev() {
        let mut s = x[c];
        for k in c + 1..n {
            s -= a[c][k] * x[k];
        }
        x[c] = s / a[c][c];
    }
    x
}

/// The fewest cells of the bound's grid across the model's narrowest extent, for a resolution
/// given explicitly.
const MIN_CELLS_ACROSS: f64 = 4.0;

/// The cell size for `outer`: `resolution` if given, else the spacing of about
/// [`DEFAULT_GRID_POINTS`] points over its bounding box.
pub fn default_resolution(outer: &TriMesh) -> f64 {
    let e = outer.bbox().extent();
    (e.x * e.y * e.z / DEFAULT_GRID_POINTS).cbrt()
}

/// A cube as its centre and side (mm).
type Cube = (DVec3, f64);

/// A partial cell and the signed distance at its centre (mm, exact).
type Partial = (Cube, f64);

/// The cells of F' (all that may hold a point at least `m` inside) and how many are certainly free,
/// in the frame with `origin` at 0. The certainly free cells come first.
/// Partial cells are split into eight `levels` times (their children classified by the exact
/// signed distance at their centres, or, beyond the wall's reach, by its sign, which the
/// parent's distance gives where it can); what is still partial then is counted whole.
fn cells_of(outer: &TriMesh, m: f64, h: f64, origin: DVec3, levels: usize) -> Result<(Cells, usize)> {
    let grid = Grid::covering(outer.bbox(), h, 1)?;
    let half_diag = 0.5 * 3f64.sqrt();
    let r = half_diag * h;
    let w = winding_numbers(&grid, outer);
    let d = narrow_band_distance(&grid, outer, m + r);
    // Partial cells with the signed distance at their centres (exact: below m + r).
    let (mut free, mut partial): (Vec<Cube>, Vec<Partial>) = (Vec::new(), Vec::new());
    for idx in 0..grid.len() {
        let phi = if w[idx] > 0 { d[idx] } else { -d[idx] };
        if phi - r >= m {
            free.push((grid.point_of(idx), h));
        } else if phi + r >= m {
            partial.push(((grid.point_of(idx), h), phi));
        }
    }
    if levels > 0 && !partial.is_empty() {
        let surface = crate::track::OuterSurface::new(outer)?;
        use rayon::prelude::*;
        for _ in 0..levels {
            // Each partial cell's eight children on their own (in parallel), gathered in order.
            let split: Vec<(Vec<Cube>, Vec<Partial>)> = partial
                .par_iter()
                .map(|&((c, s), parent_phi)| {
                    let (q, hs) = (0.25 * s, 0.5 * s);
                    let rc = half_diag * hs;
                    let mut kids_free = Vec::with_capacity(8);
                    let mut kids_partial = Vec::new();
                    for k in 0..8 {
                        let o = DVec3::new(
                            if k & 1 == 0 { -q } else { q },
                            if k & 2 == 0 { -q } else { q },
                            if k & 4 == 0 { -q } else { q },
                        );
                        let p = c + o;
                        // The bounded search is faster; beyond m + rc only the sign matters.
                        // The child's centre is rc from the parent's, so φ ≥ φ_parent − rc
                        // (φ is 1-Lipschitz): with φ_parent > −m that excludes φ ≤ −(m + rc),
                        // and the child is inside, free, without the unbounded query.
                        let phi = match surface.wall_within(p, m + rc) {
                            Some(ws) => ws.phi,
                            None if parent_phi > -m => f64::INFINITY,
                            None => surface.wall(p).phi,
                        };
                        if phi - rc >= m {
                            kids_free.push((p, hs));
                        } else if phi + rc >= m {
                            kids_partial.push(((p, hs), phi));
                        }
                    }
                    // All eight certainly free: the parent is, as one cell (fewer cells to sum over).
                    if kids_free.len() == 8 {
                        (vec![(c, s)], kids_partial)
                    } else {
                        (kids_free, kids_partial)
                    }
                })
                .collect();
            let mut next = Vec::with_capacity(4 * partial.len());
            for (kids_free, kids_partial) in split {
                free.extend(kids_free);
                next.extend(kids_partial);
            }
            partial = next;
        }
    }
    let n_free = free.len();
    free.extend(partial.into_iter().map(|(c, _)| c));
    let (pts, sizes) = free.into_iter().map(|(p, s)| (p - origin, s)).unzip();
    Ok((Cells { pts, sizes, h }, n_free))
}

/// What a solve on one set of cells gives: the rigorous c_z bound (frame), the multipliers and
/// whether the dual converged (short of it, the bound is as valid and only looser).
fn solve_float(cells: &Cells, s: &Moments, vt: f64, density: f64, m: f64) -> Result<(f64, [f64; 3], bool)> {
    let a = [s.volume() - vt, s.0[1], s.0[2]];
    let free_vol = cells.total_volume();
    if a[0] < 0.0 {
        return Err(KeelError::Infeasible(format!(
            "the model is lighter than the buoyancy even when solid: it has {:.0} mm³ of material, the buoyancy \
             needs {vt:.0} mm³ (carving only removes material)",
            s.volume()
        )));
    }
    if a[0] > free_vol {
        let grams = |v: f64| density * v * crate::units::KG_M3_TO_G_MM3;
        return Err(KeelError::Infeasible(format!(
            "the model is too heavy to float at this draft even when hollowed to a {m} mm wall: at most \
             {:.0} mm³ of it lies farther than the wall from its surface, so no carving leaves less than \
             {:.0} mm³ ({:.1} g) of material, and the buoyancy carries {vt:.0} mm³ ({:.1} g). Try a deeper draft, \
             a thinner wall, or a lighter material (at most {} kg/m³)",
            free_vol.max(0.0),
            s.volume() - free_vol,
            grams(s.volume() - free_vol),
            grams(vt),
            crate::units::sig3(density * vt / (s.volume() - free_vol))
        )));
    }
    if a[0] == 0.0 {
        return Ok((s.0[3] / vt, [0.0; 3], true));
    }
    let (zlo, zhi) = cells.z_range();
    // Start: λ₁ = λ₂ = 0 and λ₀ such that the void above it has the right volume.
    let (mut lo, mut hi) = (zlo - cells.h, zhi + cells.h);
    for _ in 0..80 {
        let mid = 0.5 * (lo + hi);
        if cells.smooth([mid, 0.0, 0.0]).1[0] > a[0] {
            lo = mid;
        } else {
            hi = mid;
        }
    }
    let span = cells.pts.iter().map(|p| p.x.abs().max(p.y.abs())).fold(cells.h, f64::max);
    let scale = [free_vol, free_vol * span, free_vol * span];
    let (lam, ok) = newton(cells, [0.5 * (lo + hi), 0.0, 0.0], &[0, 1, 2], a, scale);
    let d = cells.rigorous(lam) + lam[0] * a[0] + lam[1] * a[1] + lam[2] * a[2];
    // Any feasible void of volume A₀ has ∫νz ≥ A₀·z_lo: a dual value below that proves that no
    // void fraction meets the three equalities.
    if d < a[0] * zlo {
        return Err(KeelError::Infeasible(format!(
            "no carving, not even a fractional one, removes {:.0} mm³ with its centroid at ({:.2}, {:.2}) mm from \
             the centre of buoyancy while keeping the wall: the material that can go is not placed to balance the \
             model at this draft. Try a deeper draft or a thinner wall",
            a[0],
            a[1] / a[0],
            a[2] / a[0]
        )));
    }
    // Short of convergence the bound holds all the same (weak duality: any multipliers give one),
    // only looser than the relaxation's optimum.
    Ok(((s.0[3] - d) / vt, lam, ok))
}

fn solve_stand(cells: &Cells, s: &Moments) -> Result<(f64, [f64; 3], bool)> {
    let vs = s.volume();
    let free_vol = cells.total_volume();
    if free_vol >= vs {
        return Err(KeelError::InvalidArgument(format!(
            "the optimality bound needs a finer grid: its cells of {:.3} mm, split {MAX_REFINE_LEVELS} times at the \
             wall, hold {free_vol:.0} mm³ with the partial ones counted whole, more than the model ({vs:.0} mm³); \
             with `keel bound`, give a finer --resolution",
            cells.h
        )));
    }
    let a = [0.0, s.0[1], s.0[2]];
    let (_, zhi) = cells.z_range();
    let span = cells.pts.iter().map(|p| p.x.abs().max(p.y.abs())).fold(cells.h, f64::max);
    let scale = [free_vol, vs * span, vs * span];
    let mut lam = [s.0[3] / vs, 0.0, 0.0];
    let u_rig = |lam: [f64; 3]| cells.rigorous(lam) + lam[1] * a[1] + lam[2] * a[2] + lam[0] * vs - s.0[3];
    // U(t) ≤ 0 proves c_z ≥ t at any multipliers (weak duality): where Newton stops short of
    // convergence (rounding, on cells of very different sizes) the bound holds, only looser.
    let (mut converged, mut dual_ok) = (false, true);
    for _ in 0..60 {
        let (l, ok) = newton(cells, lam, &[1, 2], a, scale);
        if !ok {
            // Every t ≤ z_hi a lower bound would mean no feasible void fraction at all.
            let top = [zhi + cells.h, l[1], l[2]];
            if u_rig(top) <= 0.0 {
                return Err(KeelError::Infeasible(
                    "no carving, not even a fractional one, brings the centre of mass over the target while \
                     keeping the wall"
                        .into(),
                ));
            }
            dual_ok = false;
        }
        let (v, vz) = cells.void_moments(l);
        let t = (s.0[3] - vz) / (vs - v);
        let done = (t - l[0]).abs() <= 1e-6 * (1.0 + zhi.abs());
        lam = [t, l[1], l[2]];
        if done {
            converged = true;
            break;
        }
    }

    // The largest t with U(t) ≤ 0 at these multipliers (U increases with t: its slope is
    // V_s less at most the cells' volume).
    let (mut lo, mut hi) = (lam[0] - cells.h, lam[0] + cells.h);
    while u_rig([lo, lam[1], lam[2]]) > 0.0 {
        lo -= 2.0 * (hi - lo);
    }
    while u_rig([hi, lam[1], lam[2]]) <= 0.0 {
        hi += 2.0 * (hi - lo);
    }
    for _ in 0..100 {
        let mid = 0.5 * (lo + hi);
        if u_rig([mid, lam[1], lam[2]]) <= 0.0 {
            lo = mid;
        } else {
            hi = mid;
        }
    }
    Ok((lo, lam, converged && dual_ok))
}

/// The lower bound on c_z for `problem` with a wall of `thickness` mm on cells of `resolution` mm
/// (default [`default_resolution`]). Errors: `Infeasible` with the numbers when no void fraction
/// meets the equalities (so no carving can), `InvalidArgument` for a bad thickness or resolution.
pub fn lower_bound(outer: &TriMesh, problem: BoundProblem, thickness: f64, resolution: Option<f64>) -> Result<Bound> {
    let t0 = Instant::now();
    if !(thickness > 0.0 && thickness.is_finite()) {
        return Err(KeelError::InvalidArgument(format!("the wall thickness must be positive, got {thickness} mm")));
    }
    let h = resolution.unwrap_or_else(|| default_resolution(outer));
    if !(h > 0.0 && h.is_finite()) {
        return Err(KeelError::InvalidArgument(format!("the bound's resolution must be positive, got {h} mm")));
    }
    // An explicit resolution coarser than the model says nothing; the default is sized to the
    // model's box (a flat model may get fewer cells across its thickness, and a bound all the same).
    let smallest = outer.bbox().extent().min_element();
    if resolution.is_some() && h > smallest / MIN_CELLS_ACROSS {
        let default = default_resolution(outer);
        return Err(KeelError::InvalidArgument(format!(
            "the bound's resolution {h} mm is too coarse for a model {} mm across at its narrowest: give at most {} \
             mm ({MIN_CELLS_ACROSS} cells across){}",
            crate::units::sig3(smallest),
            crate::units::sig3(smallest / MIN_CELLS_ACROSS),
            if default < h {
                format!(", or leave --resolution out for the default {} mm", crate::units::sig3(default))
            } else {
                String::new()
            }
        )));
    }
    let origin = match problem {
        BoundProblem::Float { cob, .. } => cob,
        BoundProblem::Stand { target } => DVec3::new(target.x, target.y, outer.bbox().min.z),
    };
    let mut framed = outer.clone();
    framed.translate(-origin);
    let s = Moments::of_mesh(&framed);
    let (mut cells, mut n_free) = cells_of(outer, thickness, h, origin, REFINE_LEVELS)?;
    // The stand's relaxation needs F' to hold less than the model: where the partial cells
    // counted whole make it hold more, they are split further, which thins their shell.
    if matches!(problem, BoundProblem::Stand { .. }) {
        let mut levels = REFINE_LEVELS;
        while cells.total_volume() >= s.volume() && levels < MAX_REFINE_LEVELS {
            levels += 1;
            (cells, n_free) = cells_of(outer, thickness, h, origin, levels)?;
        }
    }
    let solve = |c: &Cells| match problem {
        BoundProblem::Float { target_volume, density, .. } => solve_float(c, &s, target_volume, density, thickness),
        BoundProblem::Stand { .. } => solve_stand(c, &s),
    };
    let (cz, lam, dual_converged) = solve(&cells)?;
    let n_partial = cells.pts.len() - n_free;
    let inner = cells.first(n_free);
    // The inner problem's value bounds its optimum from below only: short of convergence it may
    // lie below that optimum, and says nothing of the discretisation error.
    let c_z_inner = if n_free > 0 {
        solve(&inner).ok().filter(|(_, _, converged)| *converged).map(|(z, _, _)| z + origin.z)
    } else {
        None
    };
    let c_z_min = cz + origin.z;
    let discretisation_error = c_z_inner.map(|z| (z - c_z_min).max(0.0));
    Ok(Bound {
        c_z_min,
        c_z_inner,
        discretisation_error,
        resolution: h,
        cells_free: n_free,
        cells_partial: n_partial,
        multipliers: lam,
        dual_converged,
        frame_origin: origin,
        method: match problem {
            BoundProblem::Float { .. } => METHOD_FLOAT,
            BoundProblem::Stand { .. } => METHOD_STAND,
        },
        seconds: t0.elapsed().as_secs_f64(),
    })
}

impl Bound {
    /// The bound's figures for a result whose centre of mass is at `c_z` (mm) on a model
    /// `height` mm high (`keel bound --json` prints them).
    pub fn figures(&self, c_z: Option<f64>, height: f64) -> BoundFigures {
        let gap = c_z.map(|z| z - self.c_z_min);
        BoundFigures {
            c_z_min_mm: self.c_z_min,
            c_z_inner_mm: self.c_z_inner,
            gap_mm: gap,
            gap_percent_of_height: gap.map(|g| 100.0 * g / height),
            method: self.method.into(),
            resolution_mm: self.resolution,
            discretisation_error_mm: self.discretisation_error,
            dual_converged: self.dual_converged,
            cells_free: self.cells_free,
            cells_partial: self.cells_partial,
            threshold_multipliers: self.multipliers,
            frame_origin_mm: [self.frame_origin.x, self.frame_origin.y, self.frame_origin.z],
            seconds: self.seconds,
        }
    }

    /// report.json's `bound`: [`Bound::figures`], with a note when it does not apply.
    pub fn report(&self, c_z: Option<f64>, height: f64, note: Option<String>) -> BoundReport {
        BoundReport { figures: Some(self.figures(c_z, height)), note }
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::mesh::shapes;

    /// Box barge L×B×H on z = 0, wall m, fluid/material ratio q at draft T: the best void is the
    /// top slab of the inner box holding the material that must go.
    fn barge_float_closed_form(l: f64, b: f64, hgt: f64, m: f64, vt: f64) -> f64 {
        let a = (l - 2.0 * m) * (b - 2.0 * m);
        let v = l * b * hgt;
        let remove = v - vt;
        let z0 = hgt - m - remove / a;
        (v * hgt / 2.0 - remove * (z0 + hgt - m) / 2.0) / vt
    }

    fn barge_stand_closed_form(l: f64, b: f64, hgt: f64, m: f64) -> f64 {
        // c_z(t) with the void the slab [t, H − m] of the inner box; the optimum is its fixed point.
        let a = (l - 2.0 * m) * (b - 2.0 * m);
        let v = l * b * hgt;
        let mut t = hgt / 2.0;
        for _ in 0..200 {
            let top = hgt - m;
            t = (v * hgt / 2.0 - a * (top - t) * (top + t) / 2.0) / (v - a * (top - t));
        }
        t
    }

    /// The cells of a cube whose wall is thin against the cells (m = 0.3 mm, cells of 2 mm,
    /// so some partial cells have centres outside the model and children both sides of it):
    /// every cell counted free lies wholly in the inner cube [m, L − m]³, the closed form of
    /// F', the free and partial cells together cover it, and the free ones cover it but for a
    /// layer of one finest cell.
    #[test]
    fn free_cells_lie_in_the_inner_cube_when_the_wall_is_thin() {
        let (l, m) = (20.0, 0.3);
        let outer = shapes::cuboid(DVec3::ZERO, DVec3::splat(l));
        let (cells, n_free) = cells_of(&outer, m, 2.0, DVec3::ZERO, REFINE_LEVELS).unwrap();
        for (c, s) in cells.first(n_free).iter() {
            for a in 0..3 {
                let (lo, hi) = (c[a] - 0.5 * s, c[a] + 0.5 * s);
                assert!(lo >= m - 1e-9 && hi <= l - m + 1e-9, "free cell at {c} (side {s}) leaves the inner cube");
            }
        }
        let inner = (l - 2.0 * m).powi(3);
        assert!(cells.total_volume() >= inner - 1e-6, "cells {} do not cover {inner}", cells.total_volume());
        // A finest cell (side s) whose centre is m + rc inside is free, so the free cells cover
        // the cube shrunk by m + rc + s/2.
        let s = 2.0 / 2f64.powi(REFINE_LEVELS as i32);
        let rc = 0.5 * 3f64.sqrt() * s;
        let least = (l - 2.0 * (m + rc + 0.5 * s)).powi(3);
        let free = cells.first(n_free).total_volume();
        assert!(free >= least - 1e-6, "free {free} below {least} (inner cube {inner})");
    }

    #[test]
    fn float_box_barge_converges_to_the_closed_form_from_below() {
        let (l, b, hgt, m) = (60.0, 40.0, 30.0, 2.0);
        let outer = shapes::cuboid(DVec3::ZERO, DVec3::new(l, b, hgt));
        // Material 1.25 times the fluid's density, 12 mm draft.
        let vt = l * b * 12.0 / 1.25;
        let exact = barge_float_closed_form(l, b, hgt, m, vt);
        let cob = DVec3::new(l / 2.0, b / 2.0, 6.0);
        let mut last = f64::INFINITY;
        for h in [4.0, 2.0, 1.0] {
            let bd = lower_bound(&outer, BoundProblem::Float { target_volume: vt, cob, density: 1200.0 }, m, Some(h))
                .unwrap();
            let err = exact - bd.c_z_min;
            println!(
                "float barge h {h} mm: bound {:.4} inner {:?} exact {exact:.4} error {err:.4} stated {:?} ({} free, {} partial cells, {:.3} s)",
                bd.c_z_min, bd.c_z_inner, bd.discretisation_error, bd.cells_free, bd.cells_partial, bd.seconds
            );
            assert!(err >= -1e-9, "h {h}: bound {} above the optimum {exact}", bd.c_z_min);
            assert!(err < 0.6 * last, "h {h}: no convergence ({err} after {last})");
            if let Some(inner) = bd.c_z_inner {
                assert!(inner + 1e-9 >= exact - 0.05 * h, "h {h}: inner {inner} below the optimum {exact}");
                assert!(bd.discretisation_error.unwrap() >= err - 1e-9);
            }
            last = err;
        }
        assert!(last < 0.1 * hgt, "at 1 mm the bound is {last} mm below the optimum");
    }

    #[test]
    fn stand_box_converges_to_the_closed_form_from_below() {
        let (l, b, hgt, m) = (50.0, 40.0, 30.0, 2.0);
        let outer = shapes::cuboid(DVec3::ZERO, DVec3::new(l, b, hgt));
        let exact = barge_stand_closed_form(l, b, hgt, m);
        let mut last = f64::INFINITY;
        for h in [4.0, 2.0] {
            let bd =
                lower_bound(&outer, BoundProblem::Stand { target: DVec2::new(l / 2.0, b / 2.0) }, m, Some(h)).unwrap();
            let err = exact - bd.c_z_min;
            println!(
                "stand box h {h} mm: bound {:.4} exact {exact:.4} error {err:.4} ({:.3} s)",
                bd.c_z_min, bd.seconds
            );
            assert!(err >= -1e-9, "h {h}: bound {} above the optimum {exact}", bd.c_z_min);
            assert!(err < last, "h {h}: bound {} vs {exact}", bd.c_z_min);
            last = err;
        }
    }

    /// A box 100×50×40 mm with a 0.5 mm wall on cells of 2.5 mm: split twice at the wall, its
    /// cells (the partial ones counted whole) hold more than the box, which left the stand's
    /// relaxation without a bound. Split further, they hold less, and the bound lies below the
    /// closed-form optimum (the top slab of the inner box), within its own discretisation
    /// estimate of it.
    #[test]
    fn a_thin_wall_on_coarse_cells_is_refined_until_the_cells_hold_less_than_the_model() {
        let (l, b, hgt, m, h) = (100.0, 50.0, 40.0, 0.5, 2.5);
        let outer = shapes::cuboid(DVec3::ZERO, DVec3::new(l, b, hgt));
        let (coarse, _) = cells_of(&outer, m, h, DVec3::ZERO, REFINE_LEVELS).unwrap();
        assert!(coarse.total_volume() >= l * b * hgt, "{} against {}", coarse.total_volume(), l * b * hgt);
        let bd = lower_bound(&outer, BoundProblem::Stand { target: DVec2::new(l / 2.0, b / 2.0) }, m, Some(h)).unwrap();
        let exact = barge_stand_closed_form(l, b, hgt, m);
        println!("thin-walled box: bound {:.4} exact {exact:.4} ({:.2} s)", bd.c_z_min, bd.seconds);
        assert!(bd.c_z_min <= exact + 1e-9, "bound {} above the optimum {exact}", bd.c_z_min);
        let estimate = bd.discretisation_error.unwrap();
        assert!(exact - bd.c_z_min <= estimate, "bound {} exact {exact} estimate {estimate}", bd.c_z_min);
    }

    /// A wall of 0.3 mm on cells of 2.5 mm: the cells are split five times at the wall, and on
    /// cells of such different sizes Newton stalls at rounding a little short of its gradient
    /// tolerance. The bound is given all the same (any multipliers give one), flagged, and it
    /// holds against the closed form, within the inner problem's estimate.
    #[test]
    fn a_dual_short_of_convergence_still_bounds_the_optimum() {
        let (l, b, hgt, m, h) = (100.0, 50.0, 40.0, 0.3, 2.5);
        let outer = shapes::cuboid(DVec3::ZERO, DVec3::new(l, b, hgt));
        let bd = lower_bound(&outer, BoundProblem::Stand { target: DVec2::new(l / 2.0, b / 2.0) }, m, Some(h)).unwrap();
        let exact = barge_stand_closed_form(l, b, hgt, m);
        println!(
            "0.3 mm wall on 2.5 mm cells: bound {:.4} exact {exact:.4}, converged {}",
            bd.c_z_min, bd.dual_converged
        );
        assert!(!bd.dual_converged, "this case no longer stalls: pick another for the test");
        assert!(bd.c_z_min <= exact + 1e-9, "bound {} above the optimum {exact}", bd.c_z_min);
        let estimate = bd.discretisation_error.unwrap();
        assert!(exact - bd.c_z_min <= estimate, "bound {} exact {exact} estimate {estimate}", bd.c_z_min);
        assert!(!bd.figures(None, hgt).dual_converged);
    }

    #[test]
    fn infeasible_float_requests_are_refused_with_numbers() {
        let outer = shapes::cuboid(DVec3::ZERO, DVec3::new(40.0, 40.0, 40.0));
        let cob = DVec3::new(20.0, 20.0, 5.0);
        // Too heavy even when hollowed: almost all material must go.
        let e =
            lower_bound(&outer, BoundProblem::Float { target_volume: 1000.0, cob, density: 1200.0 }, 2.0, Some(1.0))
                .unwrap_err();
        assert!(matches!(e, KeelError::Infeasible(_)), "{e}");
        // Lighter than the buoyancy when solid.
        let e =
            lower_bound(&outer, BoundProblem::Float { target_volume: 70000.0, cob, density: 1200.0 }, 2.0, Some(1.0))
                .unwrap_err();
        assert!(matches!(e, KeelError::Infeasible(_)), "{e}");
        // Volume feasible, but the centre of buoyancy far off-centre cannot be met with nearly the
        // whole interior removed.
        let inner = 36f64.powi(3);
        let vt = 64000.0 - 0.98 * inner;
        let off = DVec3::new(30.0, 20.0, 5.0);
        let e =
            lower_bound(&outer, BoundProblem::Float { target_volume: vt, cob: off, density: 1200.0 }, 2.0, Some(1.0))
                .unwrap_err();
        assert!(matches!(e, KeelError::Infeasible(_)), "{e}");
        // The same volume at the centre is feasible.
        assert!(lower_bound(&outer, BoundProblem::Float { target_volume: vt, cob, density: 1200.0 }, 2.0, Some(1.0))
            .is_ok());
        assert!(matches!(
            lower_bound(&outer, BoundProblem::Float { target_volume: vt, cob, density: 1200.0 }, -1.0, None),
            Err(KeelError::InvalidArgument(_))
        ));
    }

    #[test]
    fn off_centre_stand_target_is_met_by_a_tilted_threshold() {
        // A target off the centroid: the bound is above the centred one (less freedom) and the
        // threshold plane tilts toward the target's side.
        let outer = shapes::cuboid(DVec3::ZERO, DVec3::new(50.0, 40.0, 30.0));
        let c = lower_bound(&outer, BoundProblem::Stand { target: DVec2::new(25.0, 20.0) }, 2.0, Some(4.0)).unwrap();
        let o = lower_bound(&outer, BoundProblem::Stand { target: DVec2::new(30.0, 20.0) }, 2.0, Some(4.0)).unwrap();
        assert!(o.c_z_min > c.c_z_min + 0.1, "{} vs {}", o.c_z_min, c.c_z_min);
        // Void on the side away from the target: where z > λ₀ + λ₁x with λ₁ > 0.
        assert!(o.multipliers[1] > c.multipliers[1] + 0.05, "{:?} {:?}", o.multipliers, c.multipliers);
    }
}
