//! The box-QP solver that keeps one sparsity pattern's symbolic analysis across solves, and its input checks;
//! each solve is a [`super::run::Run`] (the safeguarded primal-dual active-set iteration; see the module docs
//! of `qp` for the method).

use std::sync::atomic::AtomicBool;

use super::factor::Factor;
use super::matrix::SparseSymmetric;
use super::run::Run;
use super::{BoxQp, QpError, QpOptions, QpSolution};

/// A box-QP solver that keeps the symbolic Cholesky analysis of one sparsity pattern across solves.
///
/// Fairing iterations build a QP with the same pattern every time (the pattern comes from the mesh
/// connectivity, only the values change), so the AMD ordering and the symbolic factorization, which cost as
/// much as several numeric factorizations, are done once in [`BoxQpSolver::new`]. No numeric state is carried
/// from one solve to the next: a reused solver gives bit-identical results to a fresh one.
pub struct BoxQpSolver {
    factor: Factor,
    n: usize,
}

impl std::fmt::Debug for BoxQpSolver {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        f.debug_struct("BoxQpSolver").field("n", &self.n).field("factor_nnz", &self.factor.factor_nnz()).finish()
    }
}

impl BoxQpSolver {
    /// Analyses the sparsity pattern of `pattern` (its values are not used). Every problem passed to
    /// [`BoxQpSolver::solve`] must have a `q` with exactly this pattern (same triplet positions give the same
    /// pattern; values may differ, zeros included).
    pub fn new(pattern: &SparseSymmetric) -> Result<Self, QpError> {
        Ok(Self { factor: Factor::new(pattern)?, n: pattern.n() })
    }

    /// Whether `q` has exactly the sparsity pattern this solver was built for, i.e. whether
    /// [`BoxQpSolver::solve`] accepts it (otherwise build a new solver for it).
    pub fn matches(&self, q: &SparseSymmetric) -> bool {
        self.factor.matches(q)
    }

    /// Stored entries of the Cholesky factor: the memory (8 bytes each) and, roughly, the cost of one
    /// iteration.
    pub fn factor_nnz(&self) -> usize {
        self.factor.factor_nnz()
    }

    /// Solves `problem` (module docs: method, stopping test). `cancel` is polled before every
    /// factorization and at the start of every iteration; raising it gives [`QpError::Cancelled`].
    pub fn solve(&mut self, problem: &BoxQp, options: &QpOptions, cancel: &AtomicBool) -> Result<QpSolution, QpError> {
        validate(problem, options, self)?;
        if self.n == 0 {
            return Ok(QpSolution {
                x: Vec::new(),
                active: Vec::new(),
                iterations: 0,
                safeguard_steps: 0,
                kkt_residual: 0.0,
                objective: 0.0,
                stalled: false,
            });
        }
        if let Some(why) = problem.q.obvious_indefiniteness() {
            return Err(QpError::NotConvex(why));
        }
        Run::new(problem, &mut self.factor, cancel).solve(options)
    }
}

fn validate(p: &BoxQp, options: &QpOptions, solver: &BoxQpSolver) -> Result<(), QpError> {
    let n = p.q.n();
    if !solver.factor.matches(p.q) {
        return Err(QpError::InvalidInput("q does not have the sparsity pattern this solver was built for".into()));
    }
    for (name, v) in [("c", p.c), ("lo", p.lo), ("hi", p.hi)] {
        if v.len() != n {
            return Err(QpError::InvalidInput(format!("{name} has length {}, q has n = {n}", v.len())));
        }
    }
    for i in 0..n {
        let (c, lo, hi) = (p.c[i], p.lo[i], p.hi[i]);
        if !c.is_finite() {
            return Err(QpError::InvalidInput(format!("c[{i}] = {c} is not finite")));
        }
        if lo.is_nan() || hi.is_nan() {
            return Err(QpError::InvalidInput(format!("bound {i} is NaN (lo = {lo}, hi = {hi})")));
        }
        if lo > hi {
            return Err(QpError::InvalidInput(format!("lo[{i}] = {lo} > hi[{i}] = {hi}")));
        }
        if lo == f64::INFINITY || hi == f64::NEG_INFINITY {
            return Err(QpError::InvalidInput(format!("bound {i} leaves no finite value (lo = {lo}, hi = {hi})")));
        }
    }
    if options.tolerance.is_nan() || options.tolerance < 0.0 {
        return Err(QpError::InvalidInput(format!("tolerance {} must be a non-negative number", options.tolerance)));
    }
    if !(0.0..1.0).contains(&options.stall_fraction) {
        return Err(QpError::InvalidInput(format!("stall_fraction {} must be in [0, 1)", options.stall_fraction)));
    }
    if let Some(w) = &options.warm_start {
        if w.len() != n {
            return Err(QpError::InvalidInput(format!("warm_start has length {}, q has n = {n}", w.len())));
        }
        if let Some(i) = w.iter().position(|s| !(-1..=1).contains(s)) {
            return Err(QpError::InvalidInput(format!("warm_start[{i}] = {} is not -1, 0 or 1", w[i])));
        }
    }
    Ok(())
}
