//! Direct solves of sparse positive definite systems `Q·X = B`, for the bi-harmonic fills: one
//! factorization for all right-hand sides, without the active-set machinery an unconstrained problem does
//! not need.

use super::factor::{Factor, SharedAnalysis, BLOCK_COLUMNS};
use super::matrix::SparseSymmetric;
use super::QpError;

/// Overwrites the `columns` column-major right-hand sides in `rhs` (`n·columns` values, at most 32
/// columns) with `Q⁻¹·rhs`, by sparse Cholesky and one step of iterative refinement.
///
/// Fails with [`QpError::NotConvex`] where Q is not numerically positive definite or the solution is not
/// accurate (non-finite, or a relative residual above 1e-8), so the caller can fall back to the box QP
/// solver, which handles semidefinite Q; with [`QpError::InvalidInput`] on mismatched sizes.
pub fn solve_positive_definite(q: &SparseSymmetric, rhs: &mut [f64], columns: usize) -> Result<(), QpError> {
    solve_positive_definite_shared(q, rhs, columns, &SharedAnalysis::default())
}

/// [`solve_positive_definite`] through `shared`, which keeps the symbolic analysis for the next system of
/// the same pattern (bit-identical to a fresh analysis).
pub fn solve_positive_definite_shared(
    q: &SparseSymmetric,
    rhs: &mut [f64],
    columns: usize,
    shared: &SharedAnalysis,
) -> Result<(), QpError> {
    let n = q.n();
    if columns == 0 || columns > BLOCK_COLUMNS || rhs.len() != n * columns {
        return Err(QpError::InvalidInput(format!(
            "{} right-hand side values for {columns} columns of a {n} × {n} system (at most {BLOCK_COLUMNS} columns)",
            rhs.len()
        )));
    }
    if n == 0 {
        return Ok(());
    }
    let mut factor = Factor::new_shared(q, shared)?;
    factor
        .factor(q, &vec![false; n], &vec![0.0; n])
        .map_err(|_| QpError::NotConvex("the matrix is not numerically positive definite".into()))?;
    let b = rhs.to_vec();
    factor.solve_columns(rhs, columns);
    // One refinement step: the bi-Laplacian is ill-conditioned (its condition grows with the fourth power
    // of the region's size in edges).
    let mut residual = vec![0.0; n * columns];
    let mut product = vec![0.0; n];
    for k in 0..columns {
        q.mul_vec(&rhs[k * n..(k + 1) * n], &mut product);
        for i in 0..n {
            residual[k * n + i] = b[k * n + i] - product[i];
        }
    }
    factor.solve_columns(&mut residual, columns);
    for (x, r) in rhs.iter_mut().zip(&residual) {
        *x += r;
    }
    // A nearly singular Q can factor with a tiny pivot and give a large, wrong answer: check the residual,
    // and report a failure the caller can fall back from.
    let mut worst: f64 = 0.0;
    for k in 0..columns {
        q.mul_vec(&rhs[k * n..(k + 1) * n], &mut product);
        let norm_b = b[k * n..(k + 1) * n].iter().map(|v| v * v).sum::<f64>().sqrt();
        let norm_r = (0..n).map(|i| (b[k * n + i] - product[i]).powi(2)).sum::<f64>().sqrt();
        worst = worst.max(if norm_b > 0.0 { norm_r / norm_b } else { norm_r });
    }
    if rhs.iter().all(|x| x.is_finite()) && worst <= RESIDUAL_LIMIT {
        Ok(())
    } else {
        Err(QpError::NotConvex(format!("the direct solve left a relative residual of {worst:e}")))
    }
}

/// Largest relative residual `‖Q·x − b‖ / ‖b‖` a direct solve accepts.
const RESIDUAL_LIMIT: f64 = 1e-8;

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn solves_a_tridiagonal_system_for_several_columns() {
        // The 1D Laplacian with Dirichlet ends plus a shift: positive definite.
        let n = 50;
        let mut triplets = Vec::new();
        for i in 0..n as u32 {
            triplets.push((i, i, 2.1));
            if i + 1 < n as u32 {
                triplets.push((i, i + 1, -1.0));
            }
        }
        let q = SparseSymmetric::from_triplets(n, &triplets).expect("matrix");
        let x: Vec<f64> = (0..2 * n).map(|i| (i as f64 * 0.37).sin()).collect();
        let mut b = vec![0.0; 2 * n];
        for k in 0..2 {
            q.mul_vec(&x[k * n..(k + 1) * n], &mut b[k * n..(k + 1) * n]);
        }
        solve_positive_definite(&q, &mut b, 2).expect("solve");
        for (a, e) in b.iter().zip(&x) {
            assert!((a - e).abs() < 1e-12, "{a} vs {e}");
        }
    }

    #[test]
    fn an_indefinite_matrix_is_refused() {
        let q = SparseSymmetric::from_triplets(2, &[(0, 0, 1.0), (0, 1, 2.0), (1, 1, 1.0)]).expect("matrix");
        let mut b = vec![1.0, 1.0];
        assert!(matches!(solve_positive_definite(&q, &mut b, 1), Err(QpError::NotConvex(_))));
        assert!(matches!(solve_positive_definite(&q, &mut b, 2), Err(QpError::InvalidInput(_))));
    }
}
