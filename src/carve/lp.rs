//! The linear program of each iteration (Eq. 17 of the paper), solved with good_lp:
//! minimise `c·v` subject to a few dense rows and per-variable bounds (the step box
//! of Eq. 18 intersected with the linearised wall bound of Eq. 22).
//!
//! An infeasible problem (the compensated equalities of Eqs. 30-42 cannot all be met
//! within the step box) is relaxed to the closest feasible step: every row gets
//! non-negative slacks whose sum is charged at a price far above any cost the
//! normalised objective can gain per unit of row violation (an exact penalty), so one
//! solve returns the plain solution when the rows can be met and otherwise the step that
//! violates them least, with the cost minimised among those.

use crate::error::{KeelError, Result};
use good_lp::{
    clarabel, microlp, variable, Expression, ProblemVariables, ResolutionError, Solution, SolverModel, Variable,
};
use std::time::Instant;

/// Which pure-Rust good_lp backend solves the LP.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Default)]
pub enum LpBackend {
    /// Dual simplex (microlp): exact vertex solutions; the default.
    #[default]
    MicroLp,
    /// Interior point (clarabel).
    Clarabel,
}

/// Sense of a dense row.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum RowKind {
    Equal,
    LessEqual,
}

/// One dense row `coeffs · v (= or ≤) rhs`.
#[derive(Clone, Debug)]
pub struct Row {
    pub coeffs: Vec<f64>,
    pub rhs: f64,
    pub kind: RowKind,
}

/// A solved step.
#[derive(Clone, Debug)]
pub struct LpSolution {
    /// Normal velocity per vertex (mm per iteration).
    pub v: Vec<f64>,
    /// True when the rows had to be relaxed to the closest feasible step.
    pub relaxed: bool,
    /// Total violation of the (normalised) rows that remained (0 when not relaxed).
    pub violation: f64,
    /// Wall time spent in the solver (s).
    pub seconds: f64,
    /// Multipliers of the (normalised) rows at the solution: a good start for the next,
    /// similar LP ([`solve`]'s `hint`).
    pub multipliers: Vec<f64>,
}

fn solve_with(
    backend: LpBackend,
    vars: ProblemVariables,
    objective: Expression,
    constraints: Vec<good_lp::Constraint>,
    v: &[Variable],
    extra: &[Variable],
) -> std::result::Result<(Vec<f64>, Vec<f64>), ResolutionError> {
    let pick =
        |sol: &dyn Solution| (v.iter().map(|&x| sol.value(x)).collect(), extra.iter().map(|&x| sol.value(x)).collect());
    match backend {
        LpBackend::MicroLp => {
            let mut m = vars.minimise(objective).using(microlp);
            for c in constraints {
                m = m.with(c);
            }
            let s = m.solve()?;
            Ok(pick(&s))
        }
        LpBackend::Clarabel => {
            let mut m = vars.minimise(objective).using(clarabel);
            for c in constraints {
                m = m.with(c);
            }
            let s = m.solve()?;
            Ok(pick(&s))
        }
    }
}

/// Solves `min cost·v` s.t. `rows`, `lower ≤ v ≤ upper`. Requires `lower ≤ upper`.
/// `hint`: the multipliers of a similar LP solved before (e.g. the previous iteration's),
/// which lets the working set start close to the optimum.
pub fn solve(
    cost: &[f64],
    lower: &[f64],
    upper: &[f64],
    rows: &[Row],
    backend: LpBackend,
    hint: Option<&[f64]>,
) -> Result<LpSolution> {
    let n = cost.len();
    if lower.len() != n || upper.len() != n || rows.iter().any(|r| r.coeffs.len() != n) {
        return Err(KeelError::Solver("LP dimensions disagree".into()));
    }
    if let Some(i) = (0..n).find(|&i| !(lower[i] <= upper[i]) || !cost[i].is_finite()) {
        return Err(KeelError::Solver(format!(
            "LP variable {i} has an empty or non-finite range [{}, {}] or cost {}",
            lower[i], upper[i], cost[i]
        )));
    }
    let t0 = Instant::now();
    // Normalise the cost and the rows: the solvers' tolerances are absolute.
    let cscale = cost.iter().fold(0.0f64, |a, &b| a.max(b.abs())).max(1e-300);
    let rows: Vec<Row> = rows
        .iter()
        .map(|r| {
            let s = r.coeffs.iter().fold(0.0f64, |a, &b| a.max(b.abs())).max(1e-300);
            Row { coeffs: r.coeffs.iter().map(|c| c / s).collect(), rhs: r.rhs / s, kind: r.kind }
        })
        .collect();

    let c: Vec<f64> = cost.iter().map(|x| x / cscale).collect();
    let (v, slack, multipliers) = if rows.is_empty() {
        // Bounds only: each variable sits at the bound its cost points to.
        ((0..n).map(|i| bang_bang(c[i], lower[i], upper[i])).collect(), Vec::new(), Vec::new())
    } else {
        let hint = hint.filter(|h| h.len() == rows.len() && h.iter().all(|x| x.is_finite() && x.abs() < PENALTY));
        working_set(&c, lower, upper, &rows, backend, hint)?
    };
    let violation: f64 = slack.iter().map(|(p, m)| p + m).sum();
    // Below the solvers' feasibility tolerance the rows are met.
    let relaxed = violation > 1e-9;
    Ok(LpSolution {
        v,
        relaxed,
        violation: if relaxed { violation } else { 0.0 },
        seconds: t0.elapsed().as_secs_f64(),
        multipliers,
    })
}

/// Per-variable (lower, upper) bounds.
type Bounds = Vec<(f64, f64)>;

/// The minimiser of `c v` over `[lo, hi]`; 0 (clamped) when the cost is zero.
fn bang_bang(c: f64, lo: f64, hi: f64) -> f64 {
    if c > 0.0 {
        lo
    } else if c < 0.0 {
        hi
    } else {
        0.0f64.clamp(lo, hi)
    }
}

/// Working-set solution of the elastic LP. At an optimum every variable whose reduced cost
/// `d_i = c_i − λ·a_i` is non-zero sits at the bound it points to, and only about as many
/// variables as there are rows lie strictly inside their range. So good_lp solves the LP
/// over a working set of the variables with the smallest reduced costs, the others fixed at
/// their bounds; the row multipliers λ are recovered from the reduced solution, and if any
/// fixed variable's reduced cost then points the other way it joins the set and the reduced
/// LP is solved again. When no fixed variable disagrees, the KKT conditions of the full LP
/// hold: the solution is the full LP's optimum, found with LPs of a hundred or so variables
/// instead of thousands. The first set is ranked by the reduced costs at the multipliers of
/// a smoothed LP ([`smoothed_multipliers`], started from the hint), which are close to the
/// LP's own: the first reduced LP is usually the last. Where the rows cannot all be met
/// (the smoothed LP has no multipliers), the first set is ranked at penalty prices
/// ([`penalty_prices`]) and the same test goes on with the elastic LP's multipliers, the
/// slackened rows priced at the penalty, which are exact there. Only when no such prices
/// are found is the whole LP solved at once.
fn working_set(
    c: &[f64],
    lower: &[f64],
    upper: &[f64],
    rows: &[Row],
    backend: LpBackend,
    hint: Option<&[f64]>,
) -> Result<(Vec<f64>, Bounds, Vec<f64>)> {
    let n = c.len();
    let k = rows.len();
    // The multipliers of the smoothed LP, from the hint (the last iteration's) or from zero,
    // pick the first set; when the rows cannot all be met, penalty prices do; failing both,
    // the whole LP is solved. With penalty prices (`priced`) a set whose LP slackens the
    // rows is tested like any other: the rows the full LP cannot meet are slackened by
    // every set.
    let start = hint.map(<[f64]>::to_vec).unwrap_or_else(|| vec![0.0; k]);
    let first = (WORKING_SET_BASE + WORKING_SET_PER_ROW * k).min(n);
    let (lambda, size, priced) = match smoothed_multipliers(c, lower, upper, rows, &start, 1.0) {
        Some(l) => (l, first, false),
        None => match penalty_prices(c, lower, upper, rows, &start) {
            Some(l) => (l, first, true),
            None => (start, n, false),
        },
    };
    grow_set(c, lower, upper, rows, backend, SetStart { lambda, size, priced })
}

/// Where [`grow_set`] starts: the multipliers that rank the first set, its size, and whether
/// they are penalty prices of rows the full LP cannot meet.
struct SetStart {
    lambda: Vec<f64>,
    size: usize,
    priced: bool,
}

/// [`working_set`]'s search from `start`: solve the elastic LP over the set, test the KKT
/// conditions of the variables held, add those that disagree, until none does.
fn grow_set(
    c: &[f64],
    lower: &[f64],
    upper: &[f64],
    rows: &[Row],
    backend: LpBackend,
    start: SetStart,
) -> Result<(Vec<f64>, Bounds, Vec<f64>)> {
    let n = c.len();
    let k = rows.len();
    let reduced = |lambda: &[f64], i: usize| c[i] - (0..k).map(|j| lambda[j] * rows[j].coeffs[i]).sum::<f64>();
    let SetStart { mut lambda, mut size, priced } = start;
    let mut in_set = vec![false; n];
    let pick = |lambda: &[f64], size: usize, in_set: &mut Vec<bool>| {
        let mut order: Vec<usize> = (0..n).filter(|&i| !in_set[i]).collect();
        let have = n - order.len();
        let want = size.saturating_sub(have).min(order.len());
        if want > 0 && want < order.len() {
            order.select_nth_unstable_by(want, |&a, &b| reduced(lambda, a).abs().total_cmp(&reduced(lambda, b).abs()));
        }
        for &i in &order[..want] {
            in_set[i] = true;
        }
    };
    pick(&lambda, size, &mut in_set);
    loop {
        let set: Vec<usize> = (0..n).filter(|&i| in_set[i]).collect();
        let mut v: Vec<f64> = (0..n).map(|i| bang_bang(reduced(&lambda, i), lower[i], upper[i])).collect();
        if set.len() < n && !priced && out_of_reach(rows, lower, upper, &in_set, &v) {
            // The set cannot meet some row even on its own: the LP would only relax it (its
            // solution is not used then), so the set grows at once, as after a relaxed solve.
            size = (2 * set.len()).min(n);
            pick(&lambda, size, &mut in_set);
            continue;
        }
        let (vs, slack) = elastic(
            c,
            lower,
            upper,
            rows,
            &set,
            Held { fixed: &v, prices: if set.len() >= SHIFT_FROM { &lambda } else { &[] } },
            backend,
        )?;
        for (&i, &x) in set.iter().zip(&vs) {
            v[i] = x;
        }
        let relaxed = slack.iter().any(|&(p, m)| p > 1e-12 || m > 1e-12);
        if set.len() == n {
            let mu = multipliers(c, lower, upper, rows, &set, &v, &slack);
            return Ok((v, slack, mu));
        }
        if relaxed && !priced {
            // The fixed variables leave the rows out of reach of this set: its multipliers
            // are penalty prices, no guide. Grow the set around the current estimate.
            size = (2 * set.len()).min(n);
            pick(&lambda, size, &mut in_set);
            continue;
        }
        lambda = multipliers(c, lower, upper, rows, &set, &v, &slack);
        let tol = 1e-9;
        let mut added = 0;
        for i in 0..n {
            if in_set[i] || upper[i] - lower[i] <= 0.0 {
                continue;
            }
            let d = reduced(&lambda, i);
            let (at_lower, at_upper) = (v[i] <= lower[i], v[i] >= upper[i]);
            // A variable at its lower bound needs d ≥ 0, at its upper bound d ≤ 0, and one
            // strictly inside its range d = 0.
            if (d < -tol && !at_upper) || (d > tol && !at_lower) {
                in_set[i] = true;
                added += 1;
            }
        }
        if added == 0 {
            return Ok((v, slack, lambda));
        }
    }
}

/// Whether some row lies beyond what the variables in `in_set` can reach within their ranges,
/// the others held at `fixed`, by more than [`REACH_MARGIN`] (rows normalised to a largest
/// coefficient of 1): the elastic LP over that set would then certainly relax it. A row
/// alone is checked, so a set that passes may still be unable to meet the rows together.
fn out_of_reach(rows: &[Row], lower: &[f64], upper: &[f64], in_set: &[bool], fixed: &[f64]) -> bool {
    rows.iter().any(|r| {
        let (mut lo, mut hi) = (0.0, 0.0);
        for (i, &a) in r.coeffs.iter().enumerate() {
            if in_set[i] {
                let (x, y) = (a * lower[i], a * upper[i]);
                lo += x.min(y);
                hi += x.max(y);
            } else {
                lo += a * fixed[i];
                hi += a * fixed[i];
            }
        }
        let gap = match r.kind {
            RowKind::Equal => (lo - r.rhs).max(r.rhs - hi),
            RowKind::LessEqual => lo - r.rhs,
        };
        gap > REACH_MARGIN
    })
}

/// Multipliers near the elastic LP's where its rows cannot all be met: some rows then keep a
/// slack at the optimum, which prices each of them at the penalty, +P for a row short of its
/// right-hand side (a deficit) and −P for one beyond it, and the others are met, with
/// multipliers below the penalty. Tried in turn: the rows beyond the reach of every variable
/// free (by more than [`REACH_MARGIN`]) priced so; then, with up to three rows, every other
/// way of pricing them, fewest priced first; with more, each row alone at +P and at −P, and
/// every row at +P, then at −P. The rows left free take the smoothed multipliers
/// ([`smoothed_multipliers`]) of the LP whose cost the priced rows have shifted; a guess is
/// kept when the bound-to-bound step its reduced costs point to leaves each priced row on the
/// side its price says. `None` when no guess is kept. The working set's KKT test, not this
/// guess, decides the optimum: a poor guess only makes the set grow.
fn penalty_prices(c: &[f64], lower: &[f64], upper: &[f64], rows: &[Row], start: &[f64]) -> Option<Vec<f64>> {
    let k = rows.len();
    let every = vec![true; lower.len()];
    let out: Vec<i8> = rows
        .iter()
        .map(|r| {
            if !out_of_reach(std::slice::from_ref(r), lower, upper, &every, lower) {
                return 0;
            }
            let hi: f64 = r.coeffs.iter().zip(lower.iter().zip(upper)).map(|(a, (x, y))| (a * x).max(a * y)).sum();
            if r.kind == RowKind::Equal && r.rhs > hi {
                1
            } else {
                -1
            }
        })
        .collect();
    let mut patterns: Vec<Vec<i8>> = Vec::new();
    if out.iter().any(|&s| s != 0) {
        patterns.push(out);
    }
    if k <= 3 {
        // Every way of pricing the rows (+P, −P or free), fewest priced first.
        let mut ways: Vec<Vec<i8>> = (1..3usize.pow(k as u32))
            .map(|code| (0..k).map(|j| [0i8, 1, -1][code / 3usize.pow(j as u32) % 3]).collect())
            .collect();
        ways.sort_by_key(|p: &Vec<i8>| p.iter().filter(|&&s| s != 0).count());
        // The pattern of the rows out of reach alone, if any, is already first.
        ways.retain(|p| !patterns.contains(p));
        patterns.extend(ways);
    } else {
        for j in 0..k {
            for s in [1i8, -1] {
                let mut p = vec![0i8; k];
                p[j] = s;
                patterns.push(p);
            }
        }
        patterns.push(vec![1; k]);
        patterns.push(vec![-1; k]);
    }
    let n = c.len();
    'pattern: for p in patterns {
        // An inequality is never short of its right-hand side: it has no deficit to price.
        if (0..k).any(|j| p[j] == 1 && rows[j].kind == RowKind::LessEqual) {
            continue;
        }
        let mut lambda: Vec<f64> = p.iter().map(|&s| f64::from(s) * PENALTY).collect();
        let free: Vec<usize> = (0..k).filter(|&j| p[j] == 0).collect();
        if !free.is_empty() {
            let shifted: Vec<f64> = (0..n)
                .map(|i| c[i] - (0..k).filter(|&j| p[j] != 0).map(|j| lambda[j] * rows[j].coeffs[i]).sum::<f64>())
                .collect();
            let sub: Vec<Row> = free.iter().map(|&j| rows[j].clone()).collect();
            let guess: Vec<f64> = free.iter().map(|&j| if start[j].abs() < PENALTY { start[j] } else { 0.0 }).collect();
            let scale = shifted.iter().fold(0.0f64, |a, &b| a.max(b.abs()));
            let Some(l) = smoothed_multipliers(&shifted, lower, upper, &sub, &guess, scale) else { continue };
            for (&j, x) in free.iter().zip(l) {
                lambda[j] = x;
            }
        }
        let v: Vec<f64> = (0..n)
            .map(|i| {
                let d = c[i] - (0..k).map(|j| lambda[j] * rows[j].coeffs[i]).sum::<f64>();
                bang_bang(d, lower[i], upper[i])
            })
            .collect();
        for j in (0..k).filter(|&j| p[j] != 0) {
            let r = rows[j].coeffs.iter().zip(&v).map(|(a, x)| a * x).sum::<f64>() - rows[j].rhs;
            if (p[j] == 1 && r > 0.0) || (p[j] == -1 && r < 0.0) {
                continue 'pattern;
            }
        }
        return Some(lambda);
    }
    None
}

/// How far beyond its reach a row must lie for [`out_of_reach`]: far above the solvers'
/// feasibility tolerance, so that the LP skipped would have relaxed it.
const REACH_MARGIN: f64 = 1e-6;

/// Row multipliers of the LP with a small quadratic term added (`κ/2·|v − mid|²`, `mid` the
/// middle of each range), found by Newton's method on its smooth dual: each variable is
/// then `clamp(mid − d/κ)` of its reduced cost `d`, and the rows' residual is a piecewise
/// linear function of the k multipliers. As κ shrinks the multipliers tend to the LP's;
/// [`working_set`] starts from them, so its first set holds the variables that will be
/// inside their ranges. `None` when the rows cannot be met (no root).
fn smoothed_multipliers(
    c: &[f64],
    lower: &[f64],
    upper: &[f64],
    rows: &[Row],
    start: &[f64],
    cost_scale: f64,
) -> Option<Vec<f64>> {
    let n = c.len();
    let k = rows.len();
    if k > 8 {
        return None;
    }
    let range = (0..n).map(|i| upper[i] - lower[i]).fold(0.0f64, f64::max);
    if range <= 0.0 {
        return None;
    }
    let mut lambda = start.to_vec();
    // Residual and Jacobian at λ for the smoothing κ.
    let eval = |lambda: &[f64], kappa: f64| -> (nalgebra::DVector<f64>, nalgebra::DMatrix<f64>) {
        let mut f = nalgebra::DVector::from_fn(k, |j, _| -rows[j].rhs);
        let mut jm = nalgebra::DMatrix::zeros(k, k);
        let mut a = [0.0f64; 8];
        for i in 0..n {
            let mut d = c[i];
            for j in 0..k {
                a[j] = rows[j].coeffs[i];
                d -= lambda[j] * a[j];
            }
            let x = 0.5 * (lower[i] + upper[i]) - d / kappa;
            let v = x.clamp(lower[i], upper[i]);
            for j in 0..k {
                f[j] += a[j] * v;
            }
            if x > lower[i] && x < upper[i] {
                for p in 0..k {
                    for q in 0..k {
                        jm[(p, q)] += a[p] * a[q] / kappa;
                    }
                }
            }
        }
        (f, jm)
    };
    // The rows' size: their right-hand sides, or the activity the step box allows.
    let reach = rows.iter().map(|r| r.coeffs.iter().map(|a| a.abs()).sum::<f64>() * range).fold(0.0, f64::max);
    let scale = rows.iter().map(|r| r.rhs.abs()).fold(1e-9 * reach, f64::max).max(1e-300);
    let mut last = f64::INFINITY;
    for kappa in [1.0, 0.1, 0.01].map(|s| s * cost_scale / range) {
        let (mut f, mut jm) = eval(&lambda, kappa);
        for _ in 0..40 {
            if f.norm() <= 1e-10 * scale {
                break;
            }
            // A residual gone NaN (a Jacobian with no variable inside its range gives an
            // infinite step) stays NaN and ends with no multipliers: said at once.
            if f.norm().is_nan() {
                return None;
            }
            let reg = 1e-12 * (jm.trace() + 1e-300);
            for a in 0..k {
                jm[(a, a)] += reg;
            }
            let step = jm.clone().lu().solve(&(-&f))?;
            // Backtracking on the residual's norm. A step that lowers it nowhere down to a
            // millionth (Newton stalled at a kink of the piecewise-linear residual) is taken
            // at that length and ends this κ: steps after it would creep on by millionths,
            // twenty evaluations each, for the rest of the 40. The next κ starts from here; a
            // stall at the last κ that leaves the rows unmet gives no multipliers, and
            // [`working_set`] starts from penalty prices or the whole LP instead.
            let mut t = 1.0;
            let stalled = loop {
                let trial: Vec<f64> = (0..k).map(|j| lambda[j] + t * step[j]).collect();
                let (ft, jt) = eval(&trial, kappa);
                let lowered = ft.norm() < f.norm();
                if lowered || t < 1e-6 {
                    lambda = trial;
                    f = ft;
                    jm = jt;
                    break !lowered;
                }
                t *= 0.5;
            };
            if stalled {
                break;
            }
        }
        if !lambda.iter().all(|x| x.is_finite() && x.abs() < PENALTY) {
            return None;
        }
        last = f.norm();
    }
    (last <= 1e-6 * scale).then_some(lambda)
}

/// The smallest set whose elastic LP is solved with its objective shifted by the current
/// multipliers ([`Held::prices`]). The simplex then starts near the optimum; on smaller sets
/// it is fast anyway, and the plain objective is kept (the shift changes which of the
/// optima tied within the solver's tolerances it lands on).
const SHIFT_FROM: usize = 1000;

/// Variables the working set starts with, plus this many per row.
const WORKING_SET_BASE: usize = 50;
const WORKING_SET_PER_ROW: usize = 25;

/// The variables an elastic LP leaves out and the prices its objective is shifted by
/// ([`elastic`]).
struct Held<'a> {
    /// Every variable's value; those outside the set stay there.
    fixed: &'a [f64],
    /// Row multipliers near the optimum's (empty: none).
    prices: &'a [f64],
}

/// Solves the elastic LP over the variables `set`, the others held at `held.fixed`. Returns
/// the set's values and each row's slacks (excess, deficit).
fn elastic(
    c: &[f64],
    lower: &[f64],
    upper: &[f64],
    rows: &[Row],
    set: &[usize],
    held: Held<'_>,
    backend: LpBackend,
) -> Result<(Vec<f64>, Bounds)> {
    let Held { fixed, prices } = held;
    // The objective less prices·(rows − rhs), which is constant where the rows hold: the same
    // LP, whose costs are then the reduced costs at those prices. The simplex starts every
    // variable at the bound its cost points to, so with prices near the optimum's it starts
    // near the optimum and needs few pivots. Only equalities are shifted, at prices below the
    // penalty (an inequality's term is not constant on its feasible side).
    let price = |j: usize| match prices.get(j) {
        Some(&l) if rows[j].kind == RowKind::Equal && l.abs() < 0.5 * PENALTY => l,
        _ => 0.0,
    };
    let shifted = |i: usize| c[i] - (0..rows.len()).map(|j| price(j) * rows[j].coeffs[i]).sum::<f64>();
    let mut member = vec![false; c.len()];
    for &i in set {
        member[i] = true;
    }
    let mut vars = ProblemVariables::new();
    let v: Vec<Variable> = set.iter().map(|&i| vars.add(variable().min(lower[i]).max(upper[i]))).collect();
    let mut slacks = Vec::with_capacity(2 * rows.len());
    let mut constraints = Vec::with_capacity(rows.len());
    let mut objective = Expression::with_capacity(set.len() + 2 * rows.len());
    for (x, &i) in v.iter().zip(set) {
        let ci = shifted(i);
        if ci != 0.0 {
            objective.add_mul(ci, *x);
        }
    }
    for (j, r) in rows.iter().enumerate() {
        let rest: f64 = (0..c.len()).filter(|&i| !member[i]).map(|i| r.coeffs[i] * fixed[i]).sum();
        let mut e = Expression::with_capacity(set.len() + 2);
        for (x, &i) in v.iter().zip(set) {
            if r.coeffs[i] != 0.0 {
                e.add_mul(r.coeffs[i], *x);
            }
        }
        // Excess p and deficit m: a·v − p + m = rhs (a ≤ row has no deficit to pay for).
        let p = vars.add(variable().min(0.0));
        let m = vars.add(variable().min(0.0).max(if r.kind == RowKind::Equal { f64::INFINITY } else { 0.0 }));
        e.add_mul(-1.0, p);
        e.add_mul(1.0, m);
        objective.add_mul(PENALTY + price(j), p);
        objective.add_mul(PENALTY - price(j), m);
        slacks.push(p);
        slacks.push(m);
        constraints.push(match r.kind {
            RowKind::Equal => e.eq(r.rhs - rest),
            RowKind::LessEqual => e.leq(r.rhs - rest),
        });
    }
    let (x, s) = solve_with(backend, vars, objective, constraints, &v, &slacks)
        .map_err(|e| KeelError::Solver(format!("LP solver failed: {e}")))?;
    Ok((x, s.chunks(2).map(|p| (p[0], p[1])).collect()))
}

/// Row multipliers of a solution: a row with a positive slack is priced at the penalty;
/// the others follow from `c_i = λ·a_i` over the variables strictly inside their range
/// (least squares).
fn multipliers(
    c: &[f64],
    lower: &[f64],
    upper: &[f64],
    rows: &[Row],
    set: &[usize],
    v: &[f64],
    slack: &[(f64, f64)],
) -> Vec<f64> {
    let k = rows.len();
    let mut lambda = vec![0.0; k];
    let mut free = Vec::new();
    for j in 0..k {
        let (p, m) = slack[j];
        if p > 1e-12 {
            lambda[j] = -PENALTY;
        } else if m > 1e-12 {
            lambda[j] = PENALTY;
        } else {
            free.push(j);
        }
    }
    if free.is_empty() {
        return lambda;
    }
    let inner: Vec<usize> = set
        .iter()
        .copied()
        .filter(|&i| {
            let w = (upper[i] - lower[i]).max(1e-300);
            v[i] > lower[i] + 1e-9 * w && v[i] < upper[i] - 1e-9 * w
        })
        .collect();
    if inner.is_empty() {
        return lambda;
    }
    let a = nalgebra::DMatrix::from_fn(inner.len(), free.len(), |r, q| rows[free[q]].coeffs[inner[r]]);
    let b = nalgebra::DVector::from_fn(inner.len(), |r, _| {
        let i = inner[r];
        c[i] - (0..k).filter(|j| !free.contains(j)).map(|j| lambda[j] * rows[j].coeffs[i]).sum::<f64>()
    });
    if let Ok(x) = a.svd(true, true).solve(&b, 1e-12) {
        for (q, &j) in free.iter().enumerate() {
            lambda[j] = x[q];
        }
    }
    lambda
}

/// Price of one unit of (normalised) row violation. The normalised cost changes by at most
/// `max|c|/max|a|`-like ratios per unit of row activity, which are O(1) for the smooth
/// fields of the optimizer, so this exceeds every row's multiplier by orders of magnitude.
const PENALTY: f64 = 1e5;

#[cfg(test)]
mod tests {
    use super::*;

    /// min -x0 - 2x1 s.t. x0 + x1 = 1, 0 ≤ x ≤ 1 has the vertex solution (0, 1).
    #[test]
    fn small_lp_has_the_vertex_solution() {
        for backend in [LpBackend::MicroLp, LpBackend::Clarabel] {
            let row = Row { coeffs: vec![1.0, 1.0], rhs: 1.0, kind: RowKind::Equal };
            let s = solve(&[-1.0, -2.0], &[0.0, 0.0], &[1.0, 1.0], &[row], backend, None).unwrap();
            assert!(!s.relaxed);
            assert!((s.v[0] - 0.0).abs() < 1e-6 && (s.v[1] - 1.0).abs() < 1e-6, "{backend:?}: {:?}", s.v);
        }
    }

    /// x0 + x1 = 5 with x in [0,1]² is infeasible: the closest feasible step is (1, 1),
    /// violating the row by 3, and the cost is minimised among such steps.
    #[test]
    fn infeasible_rows_relax_to_the_closest_step() {
        // The simplex lands on the vertex exactly; the interior-point method stops within its
        // tolerance relative to the objective, which the penalty makes about 3e5 here.
        for (backend, tol) in [(LpBackend::MicroLp, 1e-9), (LpBackend::Clarabel, 1e-4)] {
            let rows = [Row { coeffs: vec![1.0, 1.0, 0.0], rhs: 5.0, kind: RowKind::Equal }];
            let s = solve(&[0.0, 0.0, 1.0], &[0.0, 0.0, -1.0], &[1.0, 1.0, 1.0], &rows, backend, None).unwrap();
            assert!(s.relaxed);
            assert!((s.violation - 3.0).abs() < tol, "{}", s.violation);
            assert!((s.v[0] - 1.0).abs() < tol && (s.v[1] - 1.0).abs() < tol);
            assert!((s.v[2] + 1.0).abs() < tol, "cost still minimised: {:?}", s.v);
        }
    }

    /// A random LP of the optimizer's shape: `n` boxed variables, `k` dense rows.
    fn random_lp(
        n: usize,
        k: usize,
        rhs_scale: f64,
        rnd: &mut impl FnMut() -> f64,
    ) -> (Vec<f64>, Vec<f64>, Vec<f64>, Vec<Row>) {
        let c: Vec<f64> = (0..n).map(|i| (i as f64 * 0.01).sin() + 0.3 * rnd()).collect();
        let lo: Vec<f64> = (0..n).map(|_| -0.3 + 0.05 * rnd()).collect();
        let hi: Vec<f64> = (0..n).map(|_| 0.3 + 0.05 * rnd()).collect();
        let rows: Vec<Row> = (0..k)
            .map(|j| Row {
                coeffs: (0..n).map(|i| ((i * (j + 1)) as f64 * 0.003).cos() + 0.2 * rnd()).collect(),
                rhs: rhs_scale * rnd(),
                kind: RowKind::Equal,
            })
            .collect();
        (c, lo, hi, rows)
    }

    fn lcg(seed: u64) -> impl FnMut() -> f64 {
        let mut seed = seed;
        move || {
            seed = seed.wrapping_mul(6364136223846793005).wrapping_add(1442695040888963407);
            ((seed >> 11) as f64) / ((1u64 << 53) as f64) - 0.5
        }
    }

    /// The elastic LP over every variable, nothing held: what the working set must reach.
    fn whole(c: &[f64], lo: &[f64], hi: &[f64], rows: &[Row]) -> (Vec<f64>, Bounds) {
        let all: Vec<usize> = (0..c.len()).collect();
        elastic(c, lo, hi, rows, &all, Held { fixed: &vec![0.0; c.len()], prices: &[] }, LpBackend::MicroLp).unwrap()
    }

    /// The elastic objective (cost plus the penalty on the violation) of the step `v` that
    /// violates the rows by `violation`, and of [`whole`]'s optimum, with that optimum's
    /// violation; `c` and `rows` normalised. Cost and violation trade at the penalty within
    /// the solver's tolerances, so it is the objective that must agree.
    fn against_whole(c: &[f64], lo: &[f64], hi: &[f64], rows: &[Row], v: &[f64], violation: f64) -> (f64, f64, f64) {
        let (full, slack) = whole(c, lo, hi, rows);
        let full_violation: f64 = slack.iter().map(|(p, m)| p + m).sum();
        let obj = |v: &[f64], viol: f64| v.iter().zip(c).map(|(a, b)| a * b).sum::<f64>() + PENALTY * viol;
        (obj(v, violation), obj(&full, full_violation), full_violation)
    }

    /// `c` and `rows` as [`solve`] normalises them.
    fn normalised(c: &[f64], rows: &[Row]) -> (Vec<f64>, Vec<Row>) {
        let cscale = c.iter().fold(0.0f64, |a, &b| a.max(b.abs()));
        let rn = rows
            .iter()
            .map(|r| {
                let s = r.coeffs.iter().fold(0.0f64, |a, &b| a.max(b.abs()));
                Row { coeffs: r.coeffs.iter().map(|x| x / s).collect(), rhs: r.rhs / s, kind: r.kind }
            })
            .collect();
        (c.iter().map(|x| x / cscale).collect(), rn)
    }

    /// The working set reaches the optimum of the full LP: on random problems of the
    /// optimizer's shape (thousands of boxed variables, a few dense rows, some of them
    /// infeasible), its objective equals that of good_lp solving the whole LP at once, both
    /// without a hint and started from the multipliers of a similar LP.
    #[test]
    fn working_set_matches_the_full_lp() {
        let mut rnd = lcg(7);
        for (n, k, rhs_scale) in [(3000usize, 1usize, 0.1), (3000, 4, 0.1), (2500, 3, 50.0), (4000, 5, 1.0)] {
            let (c0, lo, hi, rows) = random_lp(n, k, rhs_scale, &mut rnd);
            let first = solve(&c0, &lo, &hi, &rows, LpBackend::MicroLp, None).unwrap();
            let c1: Vec<f64> = c0.iter().map(|x| x * (1.0 + 0.02 * rnd())).collect();
            let ws = solve(&c1, &lo, &hi, &rows, LpBackend::MicroLp, Some(&first.multipliers)).unwrap();
            for (c, s) in [(&c0, &first), (&c1, &ws)] {
                let (cn, rn) = normalised(c, &rows);
                let (a, b, full_viol) = against_whole(&cn, &lo, &hi, &rn, &s.v, s.violation);
                assert!((a - b).abs() <= 1e-9 * b.abs().max(1.0), "n={n} k={k}: working set {a} vs full {b}");
                assert_eq!(s.relaxed, full_viol > 1e-9, "n={n} k={k}");
                for i in 0..n {
                    assert!(s.v[i] >= lo[i] - 1e-12 && s.v[i] <= hi[i] + 1e-12);
                }
            }
        }
    }

    /// Where the rows cannot all be met by any step in the box, the working set started from
    /// penalty prices still reaches the full LP's optimum: the violation is the least the box
    /// allows and the cost the least among such steps. Cases: an equality short of its
    /// right-hand side, one beyond it and a ≤ row beyond it, beside rows that can be met; and
    /// two rows each within reach but not together (the second leaning on the first's
    /// variables, their right-hand sides near opposite ends of their reach), where no row
    /// alone shows it.
    #[test]
    fn working_set_matches_the_full_lp_where_the_rows_cannot_be_met() {
        let mut rnd = lcg(13);
        for (n, k, kind, sign, together) in [
            (3000usize, 1usize, RowKind::Equal, 1.0, false),
            (3000, 2, RowKind::Equal, -1.0, false),
            (2500, 3, RowKind::LessEqual, -1.0, false),
            (4000, 2, RowKind::Equal, 1.0, false),
            (3000, 2, RowKind::Equal, 1.0, true),
            (2500, 3, RowKind::Equal, -1.0, true),
        ] {
            let (c, lo, hi, mut rows) = random_lp(n, k, 0.1, &mut rnd);
            let reach: f64 =
                rows[0].coeffs.iter().zip(lo.iter().zip(&hi)).map(|(a, (x, y))| (a * x).abs().max((a * y).abs())).sum();
            rows[0].kind = kind;
            if together {
                // Row 1 leans on row 0's variables: each can reach 0.9 of its extreme alone.
                let a0 = rows[0].coeffs.clone();
                rows[1].coeffs = rows[1].coeffs.iter().zip(&a0).map(|(a, b)| 0.5 * a + b).collect();
                let ends = |r: &Row| -> (f64, f64) {
                    r.coeffs
                        .iter()
                        .zip(lo.iter().zip(&hi))
                        .fold((0.0, 0.0), |(l, h), (a, (x, y))| (l + (a * x).min(a * y), h + (a * x).max(a * y)))
                };
                let ((_, h0), (l1, h1)) = (ends(&rows[0]), ends(&rows[1]));
                rows[0].rhs = 0.9 * h0;
                rows[1].rhs = if sign > 0.0 { 0.9 * l1 } else { -0.9 * h1.abs() };
            } else {
                rows[0].rhs = sign * 1.5 * reach;
            }
            let (cn, rn) = normalised(&c, &rows);
            assert!(smoothed_multipliers(&cn, &lo, &hi, &rn, &vec![0.0; k], 1.0).is_none(), "n={n} k={k}");
            assert!(penalty_prices(&cn, &lo, &hi, &rn, &vec![0.0; k]).is_some(), "n={n} k={k}: no penalty prices");
            let first = solve(&c, &lo, &hi, &rows, LpBackend::MicroLp, None).unwrap();
            let c1: Vec<f64> = c.iter().map(|x| x * (1.0 + 0.02 * rnd())).collect();
            let again = solve(&c1, &lo, &hi, &rows, LpBackend::MicroLp, Some(&first.multipliers)).unwrap();
            for (c, s) in [(&c, &first), (&c1, &again)] {
                let (cn1, _) = normalised(c, &rows);
                let (a, b, full_viol) = against_whole(&cn1, &lo, &hi, &rn, &s.v, s.violation);
                assert!(s.relaxed && full_viol > 1e-3, "n={n} k={k}");
                assert!(
                    (s.violation - full_viol).abs() <= 1e-9 * full_viol,
                    "n={n} k={k}: {} vs {full_viol}",
                    s.violation
                );
                assert!((a - b).abs() <= 1e-9 * b.abs().max(1.0), "n={n} k={k}: working set {a} vs full {b}");
                for i in 0..n {
                    assert!(s.v[i] >= lo[i] - 1e-12 && s.v[i] <= hi[i] + 1e-12);
                }
            }
            // From prices that are off (the rows left free at 0, the first set a tenth of its
            // size) the search still ends at the optimum, by the KKT test alone.
            let good = penalty_prices(&cn, &lo, &hi, &rn, &vec![0.0; k]).unwrap();
            let off: Vec<f64> = good.iter().map(|&l| if l.abs() >= PENALTY { l } else { 0.0 }).collect();
            let start = SetStart { lambda: off, size: 10, priced: true };
            let (v, slack, _) = grow_set(&cn, &lo, &hi, &rn, LpBackend::MicroLp, start).unwrap();
            let violation: f64 = slack.iter().map(|(p, m)| p + m).sum();
            let (a, b, _) = against_whole(&cn, &lo, &hi, &rn, &v, violation);
            assert!((a - b).abs() <= 1e-9 * b.abs().max(1.0), "n={n} k={k}: from off prices {a} vs full {b}");
        }
    }

    /// A row is out of reach of a set when the set's ranges, the rest held, cannot meet it by
    /// more than the margin: x0 + x1 + x2 = rhs with every x ∈ [−1, 1] and x2 held at 0.5 meets
    /// rhs ∈ [−1.5, 2.5] with x0 and x1 free, only [0, 2] with x1 held at 0.5 too; a ≤
    /// row is out of reach only from below.
    #[test]
    fn rows_out_of_reach_of_a_set() {
        let (lo, hi) = (vec![-1.0; 3], vec![1.0; 3]);
        let fixed = vec![0.0, 0.5, 0.5];
        let row = |rhs: f64, kind: RowKind| vec![Row { coeffs: vec![1.0, 1.0, 1.0], rhs, kind }];
        let both = [true, true, false];
        let one = [true, false, false];
        for (rhs, set, out) in [
            (2.5, &both, false),
            (2.5 + 1e-3, &both, true),
            (-1.5 - 1e-3, &both, true),
            (2.0, &one, false),
            (2.1, &one, true),
            (-0.1, &one, true),
        ] {
            assert_eq!(out_of_reach(&row(rhs, RowKind::Equal), &lo, &hi, set, &fixed), out, "rhs {rhs}");
        }
        assert!(!out_of_reach(&row(5.0, RowKind::LessEqual), &lo, &hi, &both, &fixed));
        assert!(out_of_reach(&row(-1.6, RowKind::LessEqual), &lo, &hi, &both, &fixed));
        assert!(!out_of_reach(&row(2.5 + 1e-7, RowKind::Equal), &lo, &hi, &both, &fixed), "within the margin");
    }

    /// The objective shifted by row prices is the same LP: over random problems of the
    /// optimizer's shape, feasible and not (rhs 2000, with costs near the penalty), with an
    /// inequality among the rows, priced at the optimum's multipliers, at prices 30 % off
    /// them, at a third of the penalty (which prices the slacks of rows that cannot be met)
    /// and beyond half of it (not applied), the unshifted objective and the violation come
    /// out as without prices, and the values stay in their ranges.
    #[test]
    fn shifted_objective_is_the_same_lp() {
        let mut rnd = lcg(5);
        for (n, k, rhs_scale, weight) in
            [(2000usize, 2usize, 0.1, 1.0), (2000, 4, 1.0, 1.0), (1500, 3, 2000.0, 1e5), (1500, 5, -2000.0, 1e5)]
        {
            let (c, lo, hi, mut rows) = random_lp(n, k, rhs_scale, &mut rnd);
            rows[k - 1].kind = RowKind::LessEqual;
            let (cn, rn) = normalised(&c, &rows);
            // Costs near the penalty make the rows that cannot be met trade violation for cost.
            let cn: Vec<f64> = cn.iter().map(|x| x * weight).collect();
            let all: Vec<usize> = (0..n).collect();
            let zero = vec![0.0; n];
            let exact = solve(&c, &lo, &hi, &rows, LpBackend::MicroLp, None).unwrap().multipliers;
            let objective = |prices: &[f64]| {
                let held = Held { fixed: &zero, prices };
                let (v, slack) = elastic(&cn, &lo, &hi, &rn, &all, held, LpBackend::MicroLp).unwrap();
                for i in 0..n {
                    assert!(v[i] >= lo[i] - 1e-12 && v[i] <= hi[i] + 1e-12);
                }
                let viol: f64 = slack.iter().map(|(p, m)| p + m).sum();
                (v.iter().zip(&cn).map(|(a, b)| a * b).sum::<f64>(), viol)
            };
            let (plain, plain_viol) = objective(&[]);
            let off: Vec<f64> = exact.iter().map(|l| 1.3 * l + 0.01).collect();
            let strong: Vec<f64> = (0..k).map(|j| if j % 2 == 0 { 0.3 * PENALTY } else { -0.4 * PENALTY }).collect();
            let huge: Vec<f64> = (0..k).map(|j| if j % 2 == 0 { 2.0 * PENALTY } else { -0.7 * PENALTY }).collect();
            for prices in [&exact, &off, &strong, &huge] {
                let (obj, viol) = objective(prices);
                let (a, b) = (obj + PENALTY * viol, plain + PENALTY * plain_viol);
                assert!((a - b).abs() <= 1e-8 * b.abs().max(1.0), "n={n} k={k}: shifted {a} vs plain {b}");
                assert!((viol - plain_viol).abs() <= 1e-8 * plain_viol.max(1.0), "n={n} k={k}: {viol} vs {plain_viol}");
            }
        }
    }

    /// The smoothed multipliers predict the optimum: the variables off the bound their reduced
    /// cost points to, at those multipliers, are the ones the exact optimum has inside its
    /// range or at the other bound, all but a few, and far fewer than at λ = 0; and they fit
    /// in the first working set. Where the rows cannot be met there are none.
    #[test]
    fn smoothed_multipliers_predict_the_optimum() {
        let mut rnd = lcg(11);
        for (n, k) in [(3000usize, 1usize), (3000, 2), (4000, 4)] {
            let (c, lo, hi, rows) = random_lp(n, k, 1.0, &mut rnd);
            let (cn, rn) = normalised(&c, &rows);
            let (opt, slack) = whole(&cn, &lo, &hi, &rn);
            assert!(slack.iter().all(|&(p, m)| p + m < 1e-9), "n={n} k={k}: the test LP should be feasible");
            let wrong = |lambda: &[f64]| {
                (0..n)
                    .filter(|&i| {
                        let d = cn[i] - (0..k).map(|j| lambda[j] * rn[j].coeffs[i]).sum::<f64>();
                        (bang_bang(d, lo[i], hi[i]) - opt[i]).abs() > 1e-9
                    })
                    .count()
            };
            let lambda =
                smoothed_multipliers(&cn, &lo, &hi, &rn, &vec![0.0; k], 1.0).expect("feasible rows have multipliers");
            let (at_smoothed, at_zero) = (wrong(&lambda), wrong(&vec![0.0; k]));
            assert!(at_smoothed <= WORKING_SET_BASE + WORKING_SET_PER_ROW * k, "n={n} k={k}: {at_smoothed} off");
            assert!(10 * at_smoothed < at_zero, "n={n} k={k}: {at_smoothed} off against {at_zero} at λ = 0");
        }
        // x0 + x1 = 5 with x in [0, 1]²: no multipliers, the whole LP is solved.
        let rows = [Row { coeffs: vec![1.0, 1.0], rhs: 5.0, kind: RowKind::Equal }];
        assert!(smoothed_multipliers(&[1.0, -1.0], &[0.0, 0.0], &[1.0, 1.0], &rows, &[0.0], 1.0).is_none());
    }

    /// An empty range is reported, not solved.
    #[test]
    fn empty_range_is_an_error() {
        assert!(solve(&[1.0], &[1.0], &[0.0], &[], LpBackend::MicroLp, None).is_err());
    }
}
