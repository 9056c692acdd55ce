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
    clarabel, microlp, variable, Expression, ProblemVariables, ResolutionError, Solution,
    SolverModel, Variable,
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
}

fn solve_with(
    backend: LpBackend,
    vars: ProblemVariables,
    objective: Expression,
    constraints: Vec<good_lp::Constraint>,
    v: &[Variable],
    extra: &[Variable],
) -> std::result::Result<(Vec<f64>, Vec<f64>), ResolutionError> {
    let pick = |sol: &dyn Solution| {
        (v.iter().map(|&x| sol.value(x)).collect(), extra.iter().map(|&x| sol.value(x)).collect())
    };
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
pub fn solve(
    cost: &[f64],
    lower: &[f64],
    upper: &[f64],
    rows: &[Row],
    backend: LpBackend,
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

    let mut vars = ProblemVariables::new();
    let v: Vec<Variable> = (0..n).map(|i| vars.add(variable().min(lower[i]).max(upper[i]))).collect();
    let mut slacks = Vec::with_capacity(2 * rows.len());
    let mut constraints = Vec::with_capacity(rows.len());
    let mut objective = Expression::with_capacity(n + 2 * rows.len());
    for i in 0..n {
        if cost[i] != 0.0 {
            objective.add_mul(cost[i] / cscale, v[i]);
        }
    }
    for r in &rows {
        let mut e = Expression::with_capacity(n + 2);
        for (i, &c) in r.coeffs.iter().enumerate() {
            if c != 0.0 {
                e.add_mul(c, v[i]);
            }
        }
        let p = vars.add(variable().min(0.0));
        e.add_mul(1.0, p);
        objective.add_mul(PENALTY, p);
        slacks.push(p);
        if r.kind == RowKind::Equal {
            let m = vars.add(variable().min(0.0));
            e.add_mul(-1.0, m);
            objective.add_mul(PENALTY, m);
            slacks.push(m);
        }
        constraints.push(match r.kind {
            RowKind::Equal => e.eq(r.rhs),
            RowKind::LessEqual => e.leq(r.rhs),
        });
    }
    let (x, s) = solve_with(backend, vars, objective, constraints, &v, &slacks)
        .map_err(|e| KeelError::Solver(format!("LP solver failed: {e}")))?;
    let violation: f64 = s.iter().sum();
    // Below the solvers' feasibility tolerance the rows are met.
    let relaxed = violation > 1e-9;
    Ok(LpSolution { v: x, relaxed, violation: if relaxed { violation } else { 0.0 }, seconds: t0.elapsed().as_secs_f64() })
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
            let s = solve(&[-1.0, -2.0], &[0.0, 0.0], &[1.0, 1.0], &[row], backend).unwrap();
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
            let s = solve(&[0.0, 0.0, 1.0], &[0.0, 0.0, -1.0], &[1.0, 1.0, 1.0], &rows, backend).unwrap();
            assert!(s.relaxed);
            assert!((s.violation - 3.0).abs() < tol, "{}", s.violation);
            assert!((s.v[0] - 1.0).abs() < tol && (s.v[1] - 1.0).abs() < tol);
            assert!((s.v[2] + 1.0).abs() < tol, "cost still minimised: {:?}", s.v);
        }
    }

    /// An empty range is reported, not solved.
    #[test]
    fn empty_range_is_an_error() {
        assert!(solve(&[1.0], &[1.0], &[0.0], &[], LpBackend::MicroLp).is_err());
    }
}
