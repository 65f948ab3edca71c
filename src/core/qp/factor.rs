//! Sparse Cholesky of the reduced KKT matrix, with one symbolic analysis for every active set.
//!
//! The reduced system of an active set A is `Q_FF·x_F = r_F` on the free variables F. Factoring `Q_FF`
//! directly would need a new symbolic analysis whenever F changes. Instead this factors the full-size matrix
//! `K` that equals `Q` on `F × F`, is zero on the off-diagonal entries of active rows and columns, and has 1 on
//! active diagonal entries: `K` has the pattern of `Q` for every active set, so the fill-reducing ordering and
//! the symbolic factorization are computed once per pattern, and each active set costs a numeric
//! factorization only. Solving `K·y = r` with `r_A = 0` gives `y_A = 0` and `y_F = Q_FF⁻¹·r_F`.

use faer::dyn_stack::{MemBuffer, MemStack, StackReq};
use faer::linalg::cholesky::llt::factor::LltRegularization;
use faer::sparse::linalg::cholesky::{
    factorize_symbolic_cholesky, CholeskySymbolicParams, LltRef, SymbolicCholesky, SymmetricOrdering,
};
use faer::sparse::linalg::SupernodalThreshold;
use faer::sparse::{SparseColMatRef, SymbolicSparseColMatRef};
use faer::{Conj, MatMut, Par, Side};
use std::sync::{Arc, Mutex};

use super::matrix::SparseSymmetric;
use super::QpError;

/// Most right-hand sides [`Factor::solve_columns`] takes at once (its workspace is sized for them).
pub(crate) const BLOCK_COLUMNS: usize = 32;

/// Why a numeric factorization did not produce a factor.
pub(crate) enum FactorFailure {
    /// A pivot was not positive: the matrix (with the shift that was added) is not numerically positive
    /// definite.
    NotPositive,
}

/// The symbolic factorization of one sparsity pattern, plus the buffers its numeric factorizations reuse.
pub(crate) struct Factor {
    analysis: Arc<Analysis>,
    k_values: Vec<f64>,
    l_values: Vec<f64>,
    mem: MemBuffer,
    factored: bool,
}

/// One sparsity pattern with its symbolic Cholesky analysis (AMD ordering, elimination tree, supernodes).
struct Analysis {
    symbolic: SymbolicCholesky<usize>,
    col_ptr: Vec<usize>,
    row_idx: Vec<usize>,
}

impl Analysis {
    fn new(pattern: &SparseSymmetric) -> Result<Self, QpError> {
        let n = pattern.n();
        let col_ptr = pattern.col_ptr().to_vec();
        let row_idx = pattern.row_idx().to_vec();
        let sym = SymbolicSparseColMatRef::new_checked(n, n, &col_ptr, None, &row_idx);
        // Supernodal always: faer's automatic choice takes the simplicial factorization for the sparser
        // patterns, which on the fairing's bi-Laplacian systems was the slower (a whole 1k-vertex fairing
        // 15% slower in back-to-back runs, BENCHMARKS.md, Fairing speed, Session 32).
        let params = CholeskySymbolicParams {
            supernodal_flop_ratio_threshold: SupernodalThreshold::FORCE_SUPERNODAL,
            ..CholeskySymbolicParams::default()
        };
        let symbolic = factorize_symbolic_cholesky(sym, Side::Upper, SymmetricOrdering::Amd, params)
            .map_err(|e| QpError::Factorization(format!("symbolic Cholesky analysis failed: {e:?}")))?;
        Ok(Self { symbolic, col_ptr, row_idx })
    }

    fn matches(&self, q: &SparseSymmetric) -> bool {
        q.col_ptr() == self.col_ptr.as_slice() && q.row_idx() == self.row_idx.as_slice()
    }
}

/// The symbolic analysis of the last pattern factored through it, kept for the next matrix of the same
/// pattern: fills of one region with different weights (isotropic and anisotropic) have one pattern, and
/// the analysis costs about as much as the numeric factorization. Shared between threads; a matrix of
/// another pattern is analysed afresh and replaces it. The analysis depends on the pattern alone, so a
/// solve through a kept one is bit-identical to a fresh one.
#[derive(Default)]
pub struct SharedAnalysis {
    last: Mutex<Option<Arc<Analysis>>>,
}

impl std::fmt::Debug for SharedAnalysis {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        let kept = self.last.lock().map(|a| a.as_ref().map(|a| a.col_ptr.len().saturating_sub(1))).ok().flatten();
        f.debug_struct("SharedAnalysis").field("kept_n", &kept).finish()
    }
}

impl SharedAnalysis {
    /// The analysis of `q`'s pattern: the kept one where it matches, a fresh one (then kept) otherwise.
    fn of(&self, q: &SparseSymmetric) -> Result<Arc<Analysis>, QpError> {
        if let Some(kept) = self.last.lock().ok().and_then(|last| last.clone()).filter(|a| a.matches(q)) {
            return Ok(kept);
        }
        let fresh = Arc::new(Analysis::new(q)?);
        if let Ok(mut last) = self.last.lock() {
            *last = Some(fresh.clone());
        }
        Ok(fresh)
    }
}

impl Factor {
    /// Analyses the pattern of `pattern` (AMD ordering, elimination tree, supernodes).
    pub(crate) fn new(pattern: &SparseSymmetric) -> Result<Self, QpError> {
        Self::with_analysis(Arc::new(Analysis::new(pattern)?))
    }

    /// [`Factor::new`] through `shared`, which keeps the analysis for the next matrix of the same pattern.
    pub(crate) fn new_shared(pattern: &SparseSymmetric, shared: &SharedAnalysis) -> Result<Self, QpError> {
        Self::with_analysis(shared.of(pattern)?)
    }

    fn with_analysis(analysis: Arc<Analysis>) -> Result<Self, QpError> {
        let symbolic = &analysis.symbolic;
        let req = StackReq::any_of(&[
            symbolic.factorize_numeric_llt_scratch::<f64>(Par::Seq, Default::default()),
            symbolic.solve_in_place_scratch::<f64>(BLOCK_COLUMNS, Par::Seq),
        ]);
        let mem = MemBuffer::try_new(req)
            .map_err(|_| QpError::Factorization("cannot allocate the factorization workspace".into()))?;
        let l_len = symbolic.len_val();
        let mut l_values = Vec::new();
        l_values
            .try_reserve_exact(l_len)
            .map_err(|_| QpError::Factorization(format!("cannot allocate a Cholesky factor of {l_len} entries")))?;
        l_values.resize(l_len, 0.0);
        let k_values = vec![0.0; analysis.row_idx.len()];
        Ok(Self { analysis, k_values, l_values, mem, factored: false })
    }

    /// Whether `q` has the pattern this factor was analysed for.
    pub(crate) fn matches(&self, q: &SparseSymmetric) -> bool {
        self.analysis.matches(q)
    }

    /// Stored entries of the Cholesky factor (a measure of the cost of one factorization).
    pub(crate) fn factor_nnz(&self) -> usize {
        self.l_values.len()
    }

    /// Numerically factors `K` for the active set `active` (true = fixed at a bound), with `shift[i]` added
    /// to the diagonal of every free variable (a regularization; zero for none). `q` must have the pattern
    /// this factor was built for.
    pub(crate) fn factor(&mut self, q: &SparseSymmetric, active: &[bool], shift: &[f64]) -> Result<(), FactorFailure> {
        self.factored = false;
        let q_values = q.values();
        let Analysis { symbolic, col_ptr, row_idx } = &*self.analysis;
        for j in 0..q.n() {
            let (start, diag) = (col_ptr[j], col_ptr[j + 1] - 1);
            if active[j] {
                self.k_values[start..diag].fill(0.0);
                self.k_values[diag] = 1.0;
            } else {
                for p in start..diag {
                    self.k_values[p] = if active[row_idx[p]] { 0.0 } else { q_values[p] };
                }
                self.k_values[diag] = q_values[diag] + shift[j];
            }
        }
        let n = q.n();
        let sym = SymbolicSparseColMatRef::new_checked(n, n, col_ptr, None, row_idx);
        let k = SparseColMatRef::new(sym, &self.k_values);
        let stack = MemStack::new(&mut self.mem);
        match symbolic.factorize_numeric_llt::<f64>(
            &mut self.l_values,
            k,
            Side::Upper,
            LltRegularization::default(),
            Par::Seq,
            stack,
            Default::default(),
        ) {
            Ok(_) => {
                self.factored = true;
                Ok(())
            }
            // The only failure faer reports here is a non-positive pivot.
            Err(_) => Err(FactorFailure::NotPositive),
        }
    }

    /// Overwrites the `k ≤ BLOCK_COLUMNS` column-major right-hand sides in `rhs` (n·k values) with `K⁻¹·rhs`:
    /// one pass over the factor for all of them, much cheaper per column than `k` single solves.
    pub(crate) fn solve_columns(&mut self, rhs: &mut [f64], k: usize) {
        debug_assert!(self.factored, "solve before a successful factorization");
        debug_assert!(k <= BLOCK_COLUMNS && rhs.len().is_multiple_of(k.max(1)));
        if k == 0 {
            return;
        }
        let n = rhs.len() / k;
        let llt = LltRef::new(&self.analysis.symbolic, &self.l_values);
        let stack = MemStack::new(&mut self.mem);
        llt.solve_in_place_with_conj(Conj::No, MatMut::from_column_major_slice_mut(rhs, n, k), Par::Seq, stack);
    }

    /// Overwrites `rhs` with `K⁻¹·rhs` for the last successful factorization.
    pub(crate) fn solve(&mut self, rhs: &mut [f64]) {
        debug_assert!(self.factored, "solve before a successful factorization");
        let n = rhs.len();
        let llt = LltRef::new(&self.analysis.symbolic, &self.l_values);
        let stack = MemStack::new(&mut self.mem);
        llt.solve_in_place_with_conj(Conj::No, MatMut::from_column_major_slice_mut(rhs, n, 1), Par::Seq, stack);
    }
}
