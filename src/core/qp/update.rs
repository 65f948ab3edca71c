//! Reduced solves for an active set near the one last factored, without a new factorization.
//!
//! Successive active-set iterations of one QP change only a few variables, yet each new set cost a full
//! numeric factorization. With the factor of `K₀` (the full-size matrix of the base set A₀, see `factor.rs`)
//! the reduced system of a nearby set A is solved instead through a small dense Schur complement (the
//! Schur-complement method of active-set QP solvers, Gill, Murray, Saunders & Wright 1990). Let
//! `In = A \ A₀` (free in the base, now fixed at a bound) and `Out = A₀ \ A` (fixed in the base, now free).
//! With `u_i` the column `i` of Q on the base's free rows and `e_i` the unit vector, the system
//!
//! ```text
//! K₀·y + Σ_{i∈Out} u_i·z_i + Σ_{i∈In} e_i·μ_i = r₀
//! u_iᵀ·y + Σ_{j∈Out} Q_ij·z_j                 = r_i     (i ∈ Out)
//! e_iᵀ·y                                      = 0       (i ∈ In)
//! ```
//!
//! is the reduced system of A (z the newly free variables, μ the multipliers that pin the new active ones).
//! Eliminating y with `W_i = K₀⁻¹·v_i` (`v_i = u_i` or `e_i`) leaves the dense symmetric system
//! `S_ab = [a, b ∈ Out]·Q_ab − v_aᵀ·W_b` of size |In| + |Out|. Each `W_i` costs one triangular solve pair
//! and is kept until the next factorization, so a set differing by k variables from the base costs the new
//! columns, an `O(k³)` dense factorization and one solve per right-hand side instead of a factorization.

use std::collections::HashMap;

use super::factor::{Factor, BLOCK_COLUMNS};
use super::matrix::SparseSymmetric;

/// Every column of a symmetric matrix stored as its upper triangle, both triangles, without the diagonal:
/// `u_i` needs the whole column `i` of Q.
pub(crate) struct FullColumns {
    col_ptr: Vec<usize>,
    row_idx: Vec<usize>,
    values: Vec<f64>,
}

impl FullColumns {
    pub(crate) fn new(q: &SparseSymmetric) -> Self {
        let n = q.n();
        let (ptr, idx, val) = (q.col_ptr(), q.row_idx(), q.values());
        let mut counts = vec![0usize; n + 1];
        for j in 0..n {
            for &i in &idx[ptr[j]..ptr[j + 1] - 1] {
                counts[i + 1] += 1;
                counts[j + 1] += 1;
            }
        }
        for j in 0..n {
            counts[j + 1] += counts[j];
        }
        let mut next = counts.clone();
        let mut row_idx = vec![0usize; counts[n]];
        let mut values = vec![0.0; counts[n]];
        for j in 0..n {
            for p in ptr[j]..ptr[j + 1] - 1 {
                let i = idx[p];
                row_idx[next[j]] = i;
                values[next[j]] = val[p];
                next[j] += 1;
                row_idx[next[i]] = j;
                values[next[i]] = val[p];
                next[i] += 1;
            }
        }
        Self { col_ptr: counts, row_idx, values }
    }

    /// Off-diagonal entries `(row, Q_row,i)` of column `i`.
    fn column(&self, i: usize) -> impl Iterator<Item = (usize, f64)> + '_ {
        let range = self.col_ptr[i]..self.col_ptr[i + 1];
        self.row_idx[range.clone()].iter().copied().zip(self.values[range].iter().copied())
    }

    /// `Q_ij` for `i ≠ j` (0 where not stored).
    fn entry(&self, i: usize, j: usize) -> f64 {
        self.column(i).find(|&(r, _)| r == j).map_or(0.0, |(_, v)| v)
    }
}

/// Most variables by which an active set may differ from the base before it is factored afresh: beyond
/// this the dense work and the solves for the columns approach a factorization's cost.
pub(crate) const MAX_CHANGED: usize = 64;

/// Most new columns one set may need before it is factored afresh instead. Solved as one block, 24
/// columns cost about half a factorization of the fairing's matrices (a single solve about a seventh).
pub(crate) const MAX_NEW_COLUMNS: usize = 24;

/// Most columns kept for one base (each is n values): beyond this the set is factored afresh, which also
/// bounds the memory to a small multiple of the factor's own vectors.
pub(crate) const MAX_KEPT_COLUMNS: usize = 96;

/// The base set, its columns `W_i`, and the Schur complement of the current set.
pub(crate) struct Update {
    /// Active mask of the factored set A₀.
    base: Vec<bool>,
    columns: HashMap<usize, Vec<f64>>,
    /// The changed variables `In ∪ Out`, ascending, and whether each is in Out (newly free).
    changed: Vec<(usize, bool)>,
    /// LU factors of S (row-major, m × m) with the row permutation.
    lu: Vec<f64>,
    perm: Vec<usize>,
    /// Symmetric scaling of S applied before its factorization.
    equilibrate: Vec<f64>,
}

impl Update {
    /// A base for the set `active` that was just factored.
    pub(crate) fn new(active: &[bool]) -> Self {
        Self {
            base: active.to_vec(),
            columns: HashMap::new(),
            changed: Vec::new(),
            lu: Vec::new(),
            perm: Vec::new(),
            equilibrate: Vec::new(),
        }
    }

    /// The variables whose status differs between `active` and the base, if few enough to update.
    pub(crate) fn plan(&self, active: &[bool]) -> Option<Vec<(usize, bool)>> {
        let mut changed = Vec::new();
        let mut new_columns = 0;
        for (i, (&a, &b)) in active.iter().zip(&self.base).enumerate() {
            if a != b {
                changed.push((i, b));
                new_columns += usize::from(!self.columns.contains_key(&i));
                if changed.len() > MAX_CHANGED
                    || new_columns > MAX_NEW_COLUMNS
                    || self.columns.len() + new_columns > MAX_KEPT_COLUMNS
                {
                    return None;
                }
            }
        }
        Some(changed)
    }

    /// Prepares solves for the set given by `changed` (from [`Update::plan`]); false if its Schur complement
    /// is numerically singular (then factor the set instead). `diagonal` is Q's diagonal plus the shift of
    /// the base factorization.
    pub(crate) fn prepare(
        &mut self,
        changed: Vec<(usize, bool)>,
        factor: &mut Factor,
        q: &FullColumns,
        diagonal: &[f64],
    ) -> bool {
        let n = self.base.len();
        // The missing columns, solved together in blocks (one pass over the factor per block).
        let missing: Vec<(usize, bool)> =
            changed.iter().copied().filter(|(i, _)| !self.columns.contains_key(i)).collect();
        for block in missing.chunks(BLOCK_COLUMNS) {
            let mut rhs = vec![0.0; n * block.len()];
            for (k, &(i, out)) in block.iter().enumerate() {
                let w = &mut rhs[k * n..(k + 1) * n];
                if out {
                    for (r, v) in q.column(i) {
                        if !self.base[r] {
                            w[r] = v;
                        }
                    }
                } else {
                    w[i] = 1.0;
                }
            }
            factor.solve_columns(&mut rhs, block.len());
            for (k, &(i, _)) in block.iter().enumerate() {
                self.columns.insert(i, rhs[k * n..(k + 1) * n].to_vec());
            }
        }
        let m = changed.len();
        let mut s = vec![0.0; m * m];
        for (a, &(ia, out_a)) in changed.iter().enumerate() {
            for (b, &(ib, out_b)) in changed.iter().enumerate() {
                let w = &self.columns[&ib];
                let vw = if out_a {
                    q.column(ia).filter(|&(r, _)| !self.base[r]).map(|(r, v)| v * w[r]).sum::<f64>()
                } else {
                    w[ia]
                };
                let qab = match (out_a && out_b, a == b) {
                    (true, true) => diagonal[ia],
                    (true, false) => q.entry(ia, ib),
                    _ => 0.0,
                };
                s[a * m + b] = qab - vw;
            }
        }
        // S mixes Q's scale (the Out block) with Q⁻¹'s (the In block): equilibrate it symmetrically by its
        // diagonal, so that the pivot test compares like with like.
        let equilibrate: Vec<f64> =
            (0..m).map(|a| if s[a * m + a] != 0.0 { 1.0 / s[a * m + a].abs().sqrt() } else { 1.0 }).collect();
        for a in 0..m {
            for b in 0..m {
                s[a * m + b] *= equilibrate[a] * equilibrate[b];
            }
        }
        self.equilibrate = equilibrate;
        self.changed = changed;
        match lu_factor(&mut s, m) {
            Some(perm) => {
                self.lu = s;
                self.perm = perm;
                true
            }
            None => false,
        }
    }

    /// Overwrites `d` (zero on the current active set) with the reduced solve of the prepared set.
    pub(crate) fn solve(&self, factor: &mut Factor, q: &FullColumns, d: &mut [f64]) {
        let m = self.changed.len();
        // r_Out, then the base system's right-hand side: zero on every base-active row.
        let r_out: Vec<f64> = self.changed.iter().map(|&(i, out)| if out { d[i] } else { 0.0 }).collect();
        for (i, di) in d.iter_mut().enumerate() {
            if self.base[i] {
                *di = 0.0;
            }
        }
        for &(i, out) in &self.changed {
            if !out {
                d[i] = 0.0;
            }
        }
        factor.solve(d);
        let mut rhs: Vec<f64> = self
            .changed
            .iter()
            .zip(&r_out)
            .map(|(&(i, out), &r)| {
                if out {
                    r - q.column(i).filter(|&(row, _)| !self.base[row]).map(|(row, v)| v * d[row]).sum::<f64>()
                } else {
                    -d[i]
                }
            })
            .collect();
        for (r, e) in rhs.iter_mut().zip(&self.equilibrate) {
            *r *= e;
        }
        lu_solve(&self.lu, &self.perm, m, &mut rhs);
        for (r, e) in rhs.iter_mut().zip(&self.equilibrate) {
            *r *= e;
        }
        for (&(i, _), &coef) in self.changed.iter().zip(&rhs) {
            let w = &self.columns[&i];
            for (dk, wk) in d.iter_mut().zip(w) {
                *dk -= wk * coef;
            }
        }
        for (&(i, out), &coef) in self.changed.iter().zip(&rhs) {
            d[i] = if out { coef } else { 0.0 };
        }
    }
}

/// In-place LU with partial pivoting of the row-major `m × m` matrix `a`; the row order, or None if a
/// pivot is negligible against the matrix's largest entry.
fn lu_factor(a: &mut [f64], m: usize) -> Option<Vec<usize>> {
    let size = a.iter().fold(0.0f64, |s, v| s.max(v.abs()));
    let mut perm: Vec<usize> = (0..m).collect();
    for k in 0..m {
        let p = (k..m).max_by(|&x, &y| a[x * m + k].abs().total_cmp(&a[y * m + k].abs()))?;
        let pivot_size = a[p * m + k].abs();
        // (Written so that a NaN pivot fails too.)
        if pivot_size.is_nan() || pivot_size <= 1e-12 * size {
            return None;
        }
        if p != k {
            for j in 0..m {
                a.swap(k * m + j, p * m + j);
            }
            perm.swap(k, p);
        }
        let pivot = a[k * m + k];
        for i in k + 1..m {
            let l = a[i * m + k] / pivot;
            a[i * m + k] = l;
            for j in k + 1..m {
                a[i * m + j] -= l * a[k * m + j];
            }
        }
    }
    Some(perm)
}

/// Solves with the factors of [`lu_factor`], overwriting `b`.
fn lu_solve(lu: &[f64], perm: &[usize], m: usize, b: &mut [f64]) {
    let mut y: Vec<f64> = perm.iter().map(|&p| b[p]).collect();
    for i in 0..m {
        for j in 0..i {
            y[i] -= lu[i * m + j] * y[j];
        }
    }
    for i in (0..m).rev() {
        for j in i + 1..m {
            y[i] -= lu[i * m + j] * y[j];
        }
        y[i] /= lu[i * m + i];
    }
    b.copy_from_slice(&y);
}

#[cfg(test)]
mod tests {
    use super::*;

    /// A 2-D grid Laplacian squared plus a small diagonal (a fairing-like positive definite Q).
    fn grid_q(m: usize) -> SparseSymmetric {
        let n = m * m;
        let mut rows = vec![Vec::new(); n];
        for y in 0..m {
            for x in 0..m {
                let i = y * m + x;
                let mut nb = Vec::new();
                if x > 0 {
                    nb.push(i - 1);
                }
                if x + 1 < m {
                    nb.push(i + 1);
                }
                if y > 0 {
                    nb.push(i - m);
                }
                if y + 1 < m {
                    nb.push(i + m);
                }
                rows[i].push((i, 4.0));
                for j in nb {
                    rows[i].push((j, -1.0));
                }
            }
        }
        // L² through dense-ish accumulation per row.
        let mut t = Vec::new();
        for i in 0..n {
            let mut acc: HashMap<usize, f64> = HashMap::new();
            for &(k, a) in &rows[i] {
                for &(j, b) in &rows[k] {
                    *acc.entry(j).or_default() += a * b;
                }
            }
            let mut entries: Vec<_> = acc.into_iter().filter(|&(j, _)| j >= i).collect();
            entries.sort_unstable_by_key(|e| e.0);
            for (j, v) in entries {
                t.push((i as u32, j as u32, v + if i == j { 1e-3 } else { 0.0 }));
            }
        }
        SparseSymmetric::from_triplets(n, &t).expect("matrix")
    }

    #[test]
    fn the_schur_update_solves_the_reduced_system_of_a_nearby_set_like_a_fresh_factorization() {
        let q = grid_q(12);
        let n = q.n();
        let full = FullColumns::new(&q);
        let no_shift = vec![0.0; n];
        let base: Vec<bool> = (0..n).map(|i| i % 7 == 3).collect();
        let mut factor = Factor::new(&q).expect("analysis");
        assert!(factor.factor(&q, &base, &no_shift).is_ok());
        let mut update = Update::new(&base);
        // Nearby set: five variables fixed that were free, four freed that were fixed.
        let mut active = base.clone();
        for i in [0usize, 5, 50, 51, 100] {
            assert!(!active[i]);
            active[i] = true;
        }
        for i in [3usize, 10, 73, 143] {
            assert!(active[i]);
            active[i] = false;
        }
        let changed = update.plan(&active).expect("near enough");
        assert_eq!(changed.len(), 9);
        assert!(update.prepare(changed, &mut factor, &full, &q.diagonal()));
        let rhs: Vec<f64> = (0..n).map(|i| if active[i] { 0.0 } else { ((i * 37) % 11) as f64 - 5.0 }).collect();
        let mut via_update = rhs.clone();
        update.solve(&mut factor, &full, &mut via_update);
        let mut fresh = Factor::new(&q).expect("analysis");
        assert!(fresh.factor(&q, &active, &no_shift).is_ok());
        let mut direct = rhs.clone();
        fresh.solve(&mut direct);
        let size = direct.iter().fold(0.0f64, |m, v| m.max(v.abs()));
        for i in 0..n {
            assert!((via_update[i] - direct[i]).abs() <= 1e-9 * size, "{i}: {} vs {}", via_update[i], direct[i]);
            if active[i] {
                assert_eq!(via_update[i], 0.0);
            }
        }
        // A set too far from the base is left to a factorization.
        let far: Vec<bool> = (0..n).map(|i| i % 2 == 0).collect();
        assert!(update.plan(&far).is_none());
        // The base itself needs no update.
        assert_eq!(update.plan(&base).map(|c| c.len()), Some(0));
    }

    #[test]
    fn dense_lu_solves_a_system_that_needs_pivoting() {
        // [[0, 2, 1], [1, 1, 0], [3, 0, −1]]·x = b with x = (1, −2, 3).
        let mut a = vec![0.0, 2.0, 1.0, 1.0, 1.0, 0.0, 3.0, 0.0, -1.0];
        let x = [1.0, -2.0, 3.0];
        let mut b: Vec<f64> = (0..3).map(|i| (0..3).map(|j| a[i * 3 + j] * x[j]).sum()).collect();
        let perm = lu_factor(&mut a, 3).expect("regular");
        lu_solve(&a, &perm, 3, &mut b);
        for (got, want) in b.iter().zip(x) {
            assert!((got - want).abs() < 1e-14, "{b:?}");
        }
        let mut singular = vec![1.0, 2.0, 2.0, 4.0];
        assert!(lu_factor(&mut singular, 2).is_none());
    }
}
