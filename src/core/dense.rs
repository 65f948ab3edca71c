//! Small dense linear systems: the normal equations of the least-squares fits (end tangents, line trends,
//! the prediction's curvature fit), a handful of unknowns each.

use std::ops::{Div, Mul, SubAssign};

/// Solves the `N × N` system `a·x = b` by Gaussian elimination with partial pivoting, for one right-hand
/// side (`T = f64`) or three at once (`T = DVec3`). `None` where a pivot is NaN or not larger than
/// `min_pivot` in magnitude: the system is singular to the caller's tolerance, which each fit scales to
/// its own equations.
pub fn solve_dense<const N: usize, T>(mut a: [[f64; N]; N], mut b: [T; N], min_pivot: f64) -> Option<[T; N]>
where
    T: Copy + Default + SubAssign + Mul<f64, Output = T> + Div<f64, Output = T>,
{
    for col in 0..N {
        let pivot = (col..N).max_by(|&x, &y| a[x][col].abs().total_cmp(&a[y][col].abs()))?;
        a.swap(col, pivot);
        b.swap(col, pivot);
        let diag = a[col][col];
        if diag.is_nan() || diag.abs() <= min_pivot {
            return None;
        }
        for r in col + 1..N {
            let f = a[r][col] / diag;
            let pivot_row = a[col];
            for (x, p) in a[r].iter_mut().zip(pivot_row.iter()).skip(col) {
                *x -= f * p;
            }
            let sub = b[col] * f;
            b[r] -= sub;
        }
    }
    let mut x = [T::default(); N];
    for r in (0..N).rev() {
        let mut v = b[r];
        for k in r + 1..N {
            v -= x[k] * a[r][k];
        }
        x[r] = v / a[r][r];
    }
    Some(x)
}

#[cfg(test)]
mod tests {
    use super::*;
    use glam::DVec3;

    #[test]
    fn solves_with_pivoting_and_refuses_singular_systems() {
        let a = [[2.0, 1.0, 0.0], [1.0, 3.0, 1.0], [0.0, 1.0, 4.0]];
        let x = solve_dense(a, [3.0, 5.0, 5.0], 0.0).expect("regular");
        for got in x {
            assert!((got - 1.0).abs() < 1e-12, "{x:?}");
        }
        // Three right-hand sides at once.
        let x = solve_dense(a, [DVec3::new(3.0, 2.0, 0.0), DVec3::new(5.0, 1.0, 0.0), DVec3::new(5.0, 0.0, 4.0)], 0.0)
            .expect("regular");
        for (row, rhs) in
            a.iter().zip([DVec3::new(3.0, 2.0, 0.0), DVec3::new(5.0, 1.0, 0.0), DVec3::new(5.0, 0.0, 4.0)])
        {
            let back = x[0] * row[0] + x[1] * row[1] + x[2] * row[2];
            assert!((back - rhs).length() < 1e-12, "{back} against {rhs}");
        }
        // A zero first pivot: the rows swap.
        assert_eq!(solve_dense([[0.0, 1.0], [1.0, 0.0]], [2.0, 3.0], 0.0), Some([3.0, 2.0]));
        assert!(solve_dense([[1.0, 2.0], [2.0, 4.0]], [1.0, 2.0], 1e-12).is_none());
        assert!(solve_dense([[0.0; 2]; 2], [0.0; 2], 0.0).is_none());
        assert!(solve_dense([[f64::NAN, 0.0], [0.0, 1.0]], [1.0, 1.0], 0.0).is_none());
        // The tolerance is the caller's.
        assert!(solve_dense([[1e-9, 0.0], [0.0, 1.0]], [1.0, 1.0], 1e-8).is_none());
        assert!(solve_dense([[1e-9, 0.0], [0.0, 1.0]], [1.0, 1.0], 1e-10).is_some());
    }
}
