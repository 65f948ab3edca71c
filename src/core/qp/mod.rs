//! Sparse convex quadratic programs with box constraints: the QP of each fairing iteration (method.md §5).
//!
//! Solves
//!
//! ```text
//! minimize ½·xᵀQx + cᵀx   subject to   lo ≤ x ≤ hi
//! ```
//!
//! with `Q` sparse, symmetric and positive semidefinite, bounds finite or infinite (`lo_i = −∞`, `hi_i = +∞`),
//! `lo_i == hi_i` allowed (a fixed variable).
//!
//! # Method
//!
//! A primal-dual active-set method (Hintermüller–Ito–Kunisch, i.e. a semismooth Newton method on
//! `x − P(x − D⁻¹g) = 0`, `g = Qx + c`, `D = diag(Q)`, `P` the projection onto the box), kept feasible and made
//! globally convergent by a monotone safeguard:
//!
//! 1. **Active-set (PDAS) step.** From the feasible iterate `x` with gradient `g`, variable `i` is taken as
//!    active at its lower bound where `x_i − g_i/Q_ii ≤ lo_i`, at its upper bound where `x_i − g_i/Q_ii ≥ hi_i`,
//!    free otherwise. Active variables are put at their bounds and the free ones solve the reduced Newton
//!    system `Q_FF·x_F = −c_F − Q_FA·x_A` (sparse Cholesky, see below). The candidate is the projection of
//!    that point onto the box; it is accepted if it lowers the objective (the decrease is computed as
//!    `gᵀΔ + ½ΔᵀQΔ` from the step Δ, which is exact up to rounding in Δ, not in the objective).
//! 2. **Safeguard.** PDAS alone can cycle when Q is not an M-matrix. If the candidate does not lower the
//!    objective, or its active set was already tried in this solve (its candidate depends only on the set,
//!    so it cannot lower the objective below what was reached since), the iteration instead takes one
//!    Moré–Toraldo step: a projected-gradient search along `−D⁻¹g` (starting at the exact minimizer along the
//!    ray, halving until the Armijo condition holds), then a Newton step on the face of the resulting point
//!    (free = strictly between the bounds) with a projected Armijo search along it.
//!
//! Every iteration lowers the objective strictly, so no active set is accepted twice and the PDAS steps are
//! finitely many; from then on the safeguard steps are the gradient-projection method with subspace
//! acceleration, which converges (Moré & Toraldo 1991; Calamai & Moré 1987). In practice PDAS steps do
//! nearly all the work and the solution takes a handful of factorizations.
//!
//! **Factorization.** One symbolic analysis (AMD ordering) per sparsity pattern; an active set is handled
//! by refactoring, numerically only, the full-size matrix whose active rows and columns are replaced by
//! identity rows (see `factor.rs`). [`BoxQpSolver`] keeps the analysis across solves. A set that differs
//! from the one last factored in the same solve by at most 64 variables, needing at most 24 new columns,
//! is solved instead through that factor and a small dense Schur complement (`update.rs`); its solve is
//! refined against Q like any other, and the set is factored afresh if the Schur complement shows a
//! non-convex face or refinement does not reach a relative residual of min(1e-12, 1e-3·tolerance) (or the
//! refinement target, if that is larger).
//!
//! **Semidefinite Q.** If a factorization meets a non-positive pivot, the free diagonal is shifted by
//! `ρ·Q_ii` with `ρ` rising from 1e-13 by factors of 100 (kept for the rest of the solve); iterative
//! refinement against the unshifted matrix then corrects the solution, so the returned point satisfies the KKT
//! conditions of the original problem. A factorization that fails even at `ρ = 1e-7` means Q is not
//! positive semidefinite: [`QpError::NotConvex`].
//!
//! # Stopping test
//!
//! The KKT residual reported and tested against [`QpOptions::tolerance`] is
//!
//! ```text
//! max_i w_i·|π_i(x)|  /  max( max_i w_i·(|Q|·|x| + |c|)_i , tiny ),      w_i = 1/√Q_ii
//! ```
//!
//! where `π` is the projected gradient of the feasible `x`: `π_i = g_i` for `lo_i < x_i < hi_i`,
//! `min(g_i, 0)` at the lower bound, `max(g_i, 0)` at the upper bound, 0 when `lo_i == hi_i`. It is zero
//! exactly at a KKT point (for convex Q: a minimizer). The weights measure it in the variables rescaled to a
//! unit diagonal, so it does not change when the objective is scaled or a variable is rescaled
//! (`x_i → d_i·x_i`); without them a variable of large range and small curvature could keep a gradient that
//! is small in absolute terms but costs a visible amount of objective. The denominator is the size of the
//! terms whose sum is `g`, so rounding in `g` alone (about 1e-16 of it) never keeps the residual above a
//! sensible tolerance. (Where `Q_ii = 0`, `w_i` uses the largest diagonal entry instead.)
//!
//! Results are deterministic: the same input gives bit-identical output (everything runs sequentially).
//!
//! # Limitations
//!
//! - Direct factorization: memory and time grow with the Cholesky fill (about 5.4 million entries for a
//!   50k-variable grid bi-Laplacian, about 100 ms per iteration on one core); one core only, for
//!   determinism.
//! - Convexity is checked where the method meets the matrix: 2×2 minors up front, the first factorization
//!   (of every non-fixed variable on a cold start), every later factorization and the safeguard's curvature.
//!   With a warm start, negative curvature confined to variables that stay at their bounds can go unseen;
//!   the result is then a KKT point, not necessarily the global minimizer.
//! - `Unbounded` is detected from singular, inconsistent reduced systems and from zero-curvature gradient
//!   rays; other unbounded problems (only possible with infinite bounds and singular Q) end in
//!   `NoConvergence`.

mod direct;
mod factor;
mod matrix;
mod run;
mod solver;
mod update;

pub use direct::{solve_positive_definite, solve_positive_definite_shared};
pub use factor::SharedAnalysis;
pub use matrix::SparseSymmetric;
pub use solver::BoxQpSolver;

use std::sync::atomic::AtomicBool;

/// A box-constrained QP: minimize `½·xᵀ·q·x + cᵀx` subject to `lo ≤ x ≤ hi`, borrowed from the caller.
///
/// All slices have length `q.n()`. Bounds may be infinite (`lo_i = −∞`, `hi_i = +∞`) but `lo_i ≤ hi_i`,
/// `lo_i < +∞` and `hi_i > −∞`; `c` is finite. `q` must be positive semidefinite.
#[derive(Debug, Clone, Copy)]
pub struct BoxQp<'a> {
    /// The Hessian Q (symmetric positive semidefinite).
    pub q: &'a SparseSymmetric,
    /// The linear term c.
    pub c: &'a [f64],
    /// Lower bounds (may be −∞).
    pub lo: &'a [f64],
    /// Upper bounds (may be +∞).
    pub hi: &'a [f64],
}

/// How precisely and how long to solve, and where to start.
#[derive(Debug, Clone, PartialEq)]
pub struct QpOptions {
    /// Relative KKT tolerance (see the module docs for the measure): the solve stops once the KKT residual is
    /// at most this. Default 1e-10. Must be finite and not negative.
    pub tolerance: f64,
    /// Outer iterations allowed (each costs one or two sparse factorizations) before
    /// [`QpError::NoConvergence`]. Default 200.
    pub max_iterations: usize,
    /// The active set of a previous solve ([`QpSolution::active`]: −1 at the lower bound, +1 at the upper,
    /// 0 free) to start from; fairing iterations change little from one to the next, so this saves
    /// iterations. An entry pointing at an infinite bound is treated as free. `None`: start with every
    /// variable free (the first step is then the unconstrained minimizer, projected onto the box).
    pub warm_start: Option<Vec<i8>>,
    /// Stop early once an iteration lowers the objective by at most this fraction of the decrease reached
    /// so far (from the starting point `clamp(0)`), returning that iterate with [`QpSolution::stalled`] set.
    /// Default 0: solve to the tolerance.
    ///
    /// Why: a caller that takes the solution as one step of an outer method (the Gauss–Newton fairing
    /// loop) gains nothing from the last few active-set changes of its early, far-from-converged QPs, and
    /// each one costs a sparse factorization. Near the outer solution the QPs change little and converge in
    /// one or two iterations, so they are still solved exactly. Must be in `[0, 1)`.
    pub stall_fraction: f64,
}

impl Default for QpOptions {
    fn default() -> Self {
        Self { tolerance: 1e-10, max_iterations: 200, warm_start: None, stall_fraction: 0.0 }
    }
}

/// A solution of a box QP.
#[derive(Debug, Clone, PartialEq)]
pub struct QpSolution {
    /// The minimizer (inside the box; active variables exactly at their bounds).
    pub x: Vec<f64>,
    /// Where each variable ended: −1 at its lower bound, +1 at its upper bound, 0 strictly between (−1 for
    /// `lo == hi`). Pass it as [`QpOptions::warm_start`] of the next, similar solve.
    pub active: Vec<i8>,
    /// Outer iterations taken (the first step included).
    pub iterations: usize,
    /// Of those, how many needed the monotone safeguard because the active-set step alone did not descend.
    pub safeguard_steps: usize,
    /// The relative KKT residual of `x` (module docs): at most the requested tolerance, unless `stalled`.
    pub kkt_residual: f64,
    /// Whether the solve stopped at [`QpOptions::stall_fraction`] before meeting the tolerance: `x` is then
    /// feasible and lowers the objective below its starting value, but is not the minimizer.
    pub stalled: bool,
    /// `½·xᵀQx + cᵀx` at `x`.
    pub objective: f64,
}

/// Why a box QP was not solved.
#[derive(Debug, Clone, PartialEq, thiserror::Error)]
pub enum QpError {
    /// The cancel flag was raised; the solve stopped at the start of an iteration.
    #[error("cancelled")]
    Cancelled,
    /// Q is not positive semidefinite (a negative diagonal entry or 2×2 minor, a factorization that fails even
    /// with regularization, or a direction of negative curvature), so the problem is not convex.
    #[error("the QP is not convex: {0}")]
    NotConvex(String),
    /// The objective decreases without bound inside the box: a direction of zero curvature and descent
    /// along which no bound stops the motion (possible only with infinite bounds and singular Q).
    #[error("the QP is unbounded below: {0}")]
    Unbounded(String),
    /// Mismatched lengths, NaN, `lo > hi`, an index out of range, a pattern that does not match the solver.
    #[error("invalid QP input: {0}")]
    InvalidInput(String),
    /// The sparse factorization could not be computed (out of memory).
    #[error("sparse factorization failed: {0}")]
    Factorization(String),
    /// The iteration limit was reached, or rounding stopped progress, before the KKT residual met the
    /// tolerance. `best` is the last (and best: the iterates descend) feasible iterate.
    #[error("no convergence after {iterations} iterations: KKT residual {kkt_residual:e} above the tolerance")]
    NoConvergence {
        /// Iterations taken.
        iterations: usize,
        /// The KKT residual of `best`.
        kkt_residual: f64,
        /// The best feasible iterate, with its active set and objective.
        best: Box<QpSolution>,
    },
}

/// Solves one box QP from scratch (symbolic analysis included).
///
/// For a sequence of QPs with the same sparsity pattern, keep a [`BoxQpSolver`] instead so that the
/// symbolic analysis is done once. `cancel` is polled at the start of every iteration.
pub fn solve_box_qp(problem: &BoxQp, options: &QpOptions, cancel: &AtomicBool) -> Result<QpSolution, QpError> {
    BoxQpSolver::new(problem.q)?.solve(problem, options, cancel)
}
