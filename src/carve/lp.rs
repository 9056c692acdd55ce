//! The linear program of each iteration (Eq. 17 of the paper), solved with good_lp:
//! minimise `c·v` subject to a few dense rows and per-variable bounds (the step box
//! of Eq. 18 intersected with the linearised wall bound of Eq. 22).
//!
//! An infeasible problem (the compensated equalities of Eqs. 30-42 cannot all be met
//! within the step box) is relaxed to the closest feasible step: a first LP finds the
//! least total violation of the rows, a second minimises the cost among the steps
//! that violate them by no more than that.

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

    let build = |slack: bool, phase_one: bool, budget: f64| {
        let mut vars = ProblemVariables::new();
        let v: Vec<Variable> =
            (0..n).map(|i| vars.add(variable().min(lower[i]).max(upper[i]))).collect();
        let mut extra = Vec::new();
        let mut constraints = Vec::with_capacity(rows.len() + 1);
        let mut violation = Expression::with_capacity(2 * rows.len());
        for r in &rows {
            let mut e = Expression::with_capacity(n + 2);
            for (i, &c) in r.coeffs.iter().enumerate() {
                if c != 0.0 {
                    e.add_mul(c, v[i]);
                }
            }
            if slack {
                let (p, m) = (vars.add(variable().min(0.0)), vars.add(variable().min(0.0)));
                e.add_mul(1.0, p);
                if r.kind == RowKind::Equal {
                    e.add_mul(-1.0, m);
                    violation.add_mul(1.0, m);
                }
                violation.add_mul(1.0, p);
                extra.push(p);
                extra.push(m);
            }
            constraints.push(match r.kind {
                RowKind::Equal => e.eq(r.rhs),
                RowKind::LessEqual => e.leq(r.rhs),
            });
        }
        let objective = if phase_one {
            violation
        } else {
            if slack {
                constraints.push(violation.leq(budget));
            }
            let mut o = Expression::with_capacity(n);
            for i in 0..n {
                if cost[i] != 0.0 {
                    o.add_mul(cost[i] / cscale, v[i]);
                }
            }
            o
        };
        (vars, objective, constraints, v, extra)
    };

    let failed = |e: ResolutionError| KeelError::Solver(format!("LP solver failed: {e}"));
    let (vars, obj, cons, v, extra) = build(false, false, 0.0);
    match solve_with(backend, vars, obj, cons, &v, &extra) {
        Ok((x, _)) => Ok(LpSolution { v: x, relaxed: false, violation: 0.0, seconds: t0.elapsed().as_secs_f64() }),
        Err(ResolutionError::Infeasible) => {
            let (vars, obj, cons, v, extra) = build(true, true, 0.0);
            let (_, s) = solve_with(backend, vars, obj, cons, &v, &extra).map_err(failed)?;
            let least: f64 = s.iter().sum();
            let budget = least * (1.0 + 1e-9) + 1e-12;
            let (vars, obj, cons, v, extra) = build(true, false, budget);
            let (x, _) = solve_with(backend, vars, obj, cons, &v, &extra).map_err(failed)?;
            Ok(LpSolution { v: x, relaxed: true, violation: least, seconds: t0.elapsed().as_secs_f64() })
        }
        Err(e) => Err(failed(e)),
    }
}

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
        for backend in [LpBackend::MicroLp, LpBackend::Clarabel] {
            let rows = [
                Row { coeffs: vec![1.0, 1.0, 0.0], rhs: 5.0, kind: RowKind::Equal },
            ];
            let s = solve(&[0.0, 0.0, 1.0], &[0.0, 0.0, -1.0], &[1.0, 1.0, 1.0], &rows, backend).unwrap();
            assert!(s.relaxed);
            assert!((s.violation - 3.0).abs() < 1e-6, "{}", s.violation);
            assert!((s.v[0] - 1.0).abs() < 1e-6 && (s.v[1] - 1.0).abs() < 1e-6);
            assert!((s.v[2] + 1.0).abs() < 1e-6, "cost still minimised: {:?}", s.v);
        }
    }

    /// An empty range is reported, not solved.
    #[test]
    fn empty_range_is_an_error() {
        assert!(solve(&[1.0], &[1.0], &[0.0], &[], LpBackend::MicroLp).is_err());
    }
}
