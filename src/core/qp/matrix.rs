//! The symmetric sparse matrix Q of a box QP, stored once as its upper triangle.

use super::QpError;

/// A sparse symmetric `n × n` matrix, stored as its upper triangle in compressed sparse column form.
///
/// Why this form: faer's sparse Cholesky reads one triangle of a self-adjoint matrix, and the product `Q·x`
/// needs each off-diagonal value only once. Every column stores its diagonal entry (an explicit zero where
/// the triplets gave none), as its last entry, so the solver can change the diagonal without changing the
/// sparsity pattern. Row indices inside a column are strictly increasing.
#[derive(Debug, Clone, PartialEq)]
pub struct SparseSymmetric {
    n: usize,
    col_ptr: Vec<usize>,
    row_idx: Vec<usize>,
    values: Vec<f64>,
}

impl SparseSymmetric {
    /// Builds the matrix from `(i, j, v)` triplets.
    ///
    /// Duplicates are summed. `(i, j)` and `(j, i)` name the same entry: an off-diagonal entry given once
    /// stands for both `Q[i][j]` and `Q[j][i]` (give it once, or give halves under both names). Indices must
    /// be below `n` and values finite, else [`QpError::InvalidInput`]. The sum of duplicates follows the order
    /// of the triplets, so the same input gives bit-identical values.
    pub fn from_triplets(n: usize, triplets: &[(u32, u32, f64)]) -> Result<Self, QpError> {
        let mut counts = vec![0usize; n + 1];
        for (k, &(i, j, v)) in triplets.iter().enumerate() {
            let (i, j) = (i as usize, j as usize);
            if i >= n || j >= n {
                return Err(QpError::InvalidInput(format!(
                    "triplet {k} has index ({i}, {j}) outside a {n} × {n} matrix"
                )));
            }
            if !v.is_finite() {
                return Err(QpError::InvalidInput(format!("triplet {k} ({i}, {j}) has the non-finite value {v}")));
            }
            counts[i.max(j) + 1] += 1;
        }
        // Bucket the entries by column (counting sort keeps the triplet order within a column).
        for j in 0..n {
            counts[j + 1] += counts[j];
        }
        let mut next = counts.clone();
        let mut rows = vec![0usize; triplets.len()];
        let mut vals = vec![0.0f64; triplets.len()];
        for &(i, j, v) in triplets {
            let (i, j) = (i as usize, j as usize);
            let col = i.max(j);
            rows[next[col]] = i.min(j);
            vals[next[col]] = v;
            next[col] += 1;
        }
        // Each column: merge duplicates through a row-indexed scatter slot (summing in triplet order, so the
        // result is reproducible), then sort only the distinct rows. Sorting every triplet of a column
        // instead cost most of the assembly time of a fairing iteration.
        let mut col_ptr = Vec::with_capacity(n + 1);
        let mut row_idx = Vec::with_capacity(triplets.len() / 2 + n);
        let mut values = Vec::with_capacity(triplets.len() / 2 + n);
        col_ptr.push(0);
        // `slot[i]`: where row i of the current column sits in `column`, valid while `seen[i] == j + 1`.
        let mut seen = vec![0usize; n];
        let mut slot = vec![0usize; n];
        let mut column: Vec<(usize, f64)> = Vec::new();
        for j in 0..n {
            column.clear();
            for p in counts[j]..counts[j + 1] {
                let row = rows[p];
                if seen[row] == j + 1 {
                    column[slot[row]].1 += vals[p];
                } else {
                    seen[row] = j + 1;
                    slot[row] = column.len();
                    column.push((row, vals[p]));
                }
            }
            if seen[j] != j + 1 {
                column.push((j, 0.0));
            }
            // Distinct rows: an unstable sort is exact.
            column.sort_unstable_by_key(|&(row, _)| row);
            for &(row, v) in &column {
                row_idx.push(row);
                values.push(v);
            }
            col_ptr.push(row_idx.len());
        }
        if values.iter().any(|v| !v.is_finite()) {
            return Err(QpError::InvalidInput("summing duplicate triplets overflowed to infinity".into()));
        }
        Ok(Self { n, col_ptr, row_idx, values })
    }

    /// The dimension `n` of the matrix.
    pub fn n(&self) -> usize {
        self.n
    }

    /// Stored entries of the upper triangle, diagonal included (the explicit zeros too).
    pub fn nnz_upper(&self) -> usize {
        self.values.len()
    }

    /// `out = Q·x`.
    ///
    /// # Panics
    /// If `x` or `out` does not have length `n`.
    pub fn mul_vec(&self, x: &[f64], out: &mut [f64]) {
        assert!(x.len() == self.n && out.len() == self.n, "mul_vec: vectors must have length n = {}", self.n);
        out.fill(0.0);
        for j in 0..self.n {
            let xj = x[j];
            let (start, diag) = (self.col_ptr[j], self.col_ptr[j + 1] - 1);
            let mut acc = self.values[diag] * xj;
            for p in start..diag {
                let (i, v) = (self.row_idx[p], self.values[p]);
                out[i] += v * xj;
                acc += v * x[i];
            }
            out[j] += acc;
        }
    }

    /// `out = |Q|·|x|`: the size of the terms that make up `Q·x`, for scaling residuals.
    pub(crate) fn abs_mul_vec(&self, x: &[f64], out: &mut [f64]) {
        out.fill(0.0);
        for j in 0..self.n {
            let xj = x[j].abs();
            let (start, diag) = (self.col_ptr[j], self.col_ptr[j + 1] - 1);
            let mut acc = self.values[diag].abs() * xj;
            for p in start..diag {
                let (i, v) = (self.row_idx[p], self.values[p].abs());
                out[i] += v * xj;
                acc += v * x[i].abs();
            }
            out[j] += acc;
        }
    }

    /// The diagonal of Q.
    pub(crate) fn diagonal(&self) -> Vec<f64> {
        (0..self.n).map(|j| self.values[self.col_ptr[j + 1] - 1]).collect()
    }

    pub(crate) fn col_ptr(&self) -> &[usize] {
        &self.col_ptr
    }

    pub(crate) fn row_idx(&self) -> &[usize] {
        &self.row_idx
    }

    pub(crate) fn values(&self) -> &[f64] {
        &self.values
    }

    /// A proof that Q is not positive semidefinite, if one is visible entry by entry: a negative diagonal
    /// entry, or a 2×2 principal minor `Q_ii·Q_jj − Q_ij²` clearly below zero.
    pub(crate) fn obvious_indefiniteness(&self) -> Option<String> {
        let d = self.diagonal();
        if let Some(i) = d.iter().position(|&v| v < 0.0) {
            return Some(format!("diagonal entry Q[{i}][{i}] = {} is negative", d[i]));
        }
        for j in 0..self.n {
            for p in self.col_ptr[j]..self.col_ptr[j + 1] - 1 {
                let (i, v) = (self.row_idx[p], self.values[p]);
                // Relative slack: a PSD matrix assembled in floating point may miss by a few ulps.
                if v * v > d[i] * d[j] * (1.0 + 1e-8) + f64::MIN_POSITIVE {
                    return Some(format!(
                        "the 2×2 principal minor of rows {i} and {j} is negative (Q_ij² = {:e} > Q_ii·Q_jj = {:e})",
                        v * v,
                        d[i] * d[j]
                    ));
                }
            }
        }
        None
    }
}
