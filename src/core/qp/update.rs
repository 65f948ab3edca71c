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
//! (solved in blocks) and is kept until the next factorization, so a set differing by k variables from the
//! base costs the new columns, an `O(k³)` dense factorization and one solve per right-hand side instead of a
//! factorization. The dense factorization also checks that the new face is convex (see [`BlockFactor`]).

use std::collections::HashMap;

use super::factor::{Factor, BLOCK_COLUMNS};
use super::matrix::SparseSymmetric;

/// The off-diagonal entries of every column of Q, from both triangles (Q itself stores only the upper one):
/// `u_i` needs the whole column `i`.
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

/// Most columns kept for one base (each is n values, so at most 96 n-vectors): beyond this the set is
/// factored afresh.
pub(crate) const MAX_KEPT_COLUMNS: usize = 96;

/// The base set, its columns `W_i`, and the Schur complement of the current set.
pub(crate) struct Update {
    /// Active mask of the factored set A₀.
    base: Vec<bool>,
    columns: HashMap<usize, Vec<f64>>,
    /// The changed variables `In ∪ Out`, ascending, and whether each is in Out (newly free).
    changed: Vec<(usize, bool)>,
    /// The factors of S (see [`BlockFactor`]).
    schur: BlockFactor,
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
            schur: BlockFactor::default(),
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
    /// does not show a positive definite reduced matrix (singular or non-convex: factor the set instead). `diagonal` is Q's diagonal plus the shift of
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
                    for (r, v) in self.base_free_column(q, i) {
                        w[r] = v;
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
                let vw = if out_a { self.base_free_column(q, ia).map(|(r, v)| v * w[r]).sum::<f64>() } else { w[ia] };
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
        let is_out: Vec<bool> = self.changed.iter().map(|&(_, out)| out).collect();
        match BlockFactor::new(&s, &is_out) {
            Some(schur) => {
                self.schur = schur;
                true
            }
            None => false,
        }
    }

    /// `u_i`: the off-diagonal entries of column `i` of Q on the rows free in the base.
    fn base_free_column<'q>(&'q self, q: &'q FullColumns, i: usize) -> impl Iterator<Item = (usize, f64)> + 'q {
        q.column(i).filter(|&(r, _)| !self.base[r])
    }

    /// Overwrites `d` (zero on the current active set) with the reduced solve of the prepared set.
    pub(crate) fn solve(&self, factor: &mut Factor, q: &FullColumns, d: &mut [f64]) {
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
            .map(
                |(&(i, out), &r)| {
                    if out {
                        r - self.base_free_column(q, i).map(|(row, v)| v * d[row]).sum::<f64>()
                    } else {
                        -d[i]
                    }
                },
            )
            .collect();
        for (r, e) in rhs.iter_mut().zip(&self.equilibrate) {
            *r *= e;
        }
        self.schur.solve(&mut rhs);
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

/// The factorization of the (equilibrated) symmetric S through its In block: `N = −S_II` by Cholesky, then
/// the Out block's Schur complement `T = S_OO + S_OI·N⁻¹·S_IO` by Cholesky.
///
/// Why not LU: S is indefinite by construction (its In block is `−K₀⁻¹` restricted), and the reduced matrix
/// of the new set is positive definite exactly when N and T both are (Haynsworth's inertia additivity). A
/// failed Cholesky therefore says that the new face is not convex; the caller then factors the set itself,
/// which reports a non-convex problem the way a cold start would.
#[derive(Default)]
struct BlockFactor {
    ins: Vec<usize>,
    outs: Vec<usize>,
    /// Lower Cholesky factor of N, row-major k × k.
    n_factor: Vec<f64>,
    /// `X = N⁻¹·S_IO`, row-major k × o.
    x: Vec<f64>,
    /// `S_OI`, row-major o × k.
    s_oi: Vec<f64>,
    /// Lower Cholesky factor of T, row-major o × o.
    t_factor: Vec<f64>,
}

impl BlockFactor {
    /// Factors the row-major `m × m` matrix `s` whose rows and columns `is_out` marks as Out; None unless
    /// N and T are numerically positive definite.
    fn new(s: &[f64], is_out: &[bool]) -> Option<Self> {
        let m = is_out.len();
        let ins: Vec<usize> = (0..m).filter(|&a| !is_out[a]).collect();
        let outs: Vec<usize> = (0..m).filter(|&a| is_out[a]).collect();
        let (k, o) = (ins.len(), outs.len());
        let mut n_factor: Vec<f64> = ins.iter().flat_map(|&a| ins.iter().map(move |&b| -s[a * m + b])).collect();
        if !cholesky(&mut n_factor, k) {
            return None;
        }
        let s_oi: Vec<f64> = outs.iter().flat_map(|&a| ins.iter().map(move |&b| s[a * m + b])).collect();
        // X = N⁻¹·S_IO, column by column (S_IO = S_OIᵀ).
        let mut x = vec![0.0; k * o];
        let mut column = vec![0.0; k];
        for c in 0..o {
            for r in 0..k {
                column[r] = s_oi[c * k + r];
            }
            cholesky_solve(&n_factor, k, &mut column);
            for r in 0..k {
                x[r * o + c] = column[r];
            }
        }
        let mut t_factor = vec![0.0; o * o];
        for (a, &ia) in outs.iter().enumerate() {
            for (b, &ib) in outs.iter().enumerate() {
                let coupling: f64 = (0..k).map(|r| s_oi[a * k + r] * x[r * o + b]).sum();
                t_factor[a * o + b] = s[ia * m + ib] + coupling;
            }
        }
        if !cholesky(&mut t_factor, o) {
            return None;
        }
        Some(Self { ins, outs, n_factor, x, s_oi, t_factor })
    }

    /// Overwrites `b` (length m) with `S⁻¹·b`.
    fn solve(&self, b: &mut [f64]) {
        let (k, o) = (self.ins.len(), self.outs.len());
        // y = N⁻¹·r_I; z = T⁻¹·(r_O + S_OI·y); a = X·z − y.
        let mut y: Vec<f64> = self.ins.iter().map(|&a| b[a]).collect();
        cholesky_solve(&self.n_factor, k, &mut y);
        let mut z: Vec<f64> =
            (0..o).map(|a| b[self.outs[a]] + (0..k).map(|r| self.s_oi[a * k + r] * y[r]).sum::<f64>()).collect();
        cholesky_solve(&self.t_factor, o, &mut z);
        for (r, &ia) in self.ins.iter().enumerate() {
            b[ia] = (0..o).map(|c| self.x[r * o + c] * z[c]).sum::<f64>() - y[r];
        }
        for (c, &ia) in self.outs.iter().enumerate() {
            b[ia] = z[c];
        }
    }
}

/// In-place lower Cholesky factor of the row-major symmetric `m × m` matrix `a`; false if a pivot is not
/// positive against the matrix's diagonal (the matrix is not numerically positive definite).
fn cholesky(a: &mut [f64], m: usize) -> bool {
    let size = (0..m).fold(0.0f64, |s, i| s.max(a[i * m + i].abs()));
    for j in 0..m {
        let mut d = a[j * m + j];
        for p in 0..j {
            d -= a[j * m + p] * a[j * m + p];
        }
        if d.is_nan() || d <= 1e-12 * size {
            return false;
        }
        let d = d.sqrt();
        a[j * m + j] = d;
        for i in j + 1..m {
            let mut v = a[i * m + j];
            for p in 0..j {
                v -= a[i * m + p] * a[j * m + p];
            }
            a[i * m + j] = v / d;
        }
    }
    true
}

/// Solves `L·Lᵀ·x = b` with the factor of [`cholesky`], overwriting `b`.
fn cholesky_solve(l: &[f64], m: usize, b: &mut [f64]) {
    for i in 0..m {
        for p in 0..i {
            b[i] -= l[i * m + p] * b[p];
        }
        b[i] /= l[i * m + i];
    }
    for i in (0..m).rev() {
        for p in i + 1..m {
            b[i] -= l[p * m + i] * b[p];
        }
        b[i] /= l[i * m + i];
    }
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

    /// Regression (review of the update): Q indefinite although every 2×2 minor is positive, factored on
    /// the convex face {0, 1}; freeing variable 2 reaches the whole space, which the update must refuse (a
    /// factorization then reports the problem as not convex) instead of solving for a saddle point.
    #[test]
    fn an_update_to_a_non_convex_face_is_refused() {
        let t = [(0, 0, 1.0), (1, 1, 1.0), (2, 2, 1.0), (0, 1, 0.9), (0, 2, 0.9), (1, 2, -0.9)];
        let q = SparseSymmetric::from_triplets(3, &t).expect("matrix");
        let base = [false, false, true];
        let mut factor = Factor::new(&q).expect("analysis");
        assert!(factor.factor(&q, &base, &[0.0; 3]).is_ok(), "the face {{0, 1}} is convex");
        let mut update = Update::new(&base);
        let changed = update.plan(&[false; 3]).expect("one variable away");
        assert!(!update.prepare(changed, &mut factor, &FullColumns::new(&q), &q.diagonal()));
        assert!(factor.factor(&q, &[false; 3], &[0.0; 3]).is_err(), "and a factorization fails too");
    }

    #[test]
    fn the_block_factor_solves_s_and_refuses_a_non_convex_face() {
        // S = [[−2, 1, 0], [1, 3, 1], [0, 1, 2]] with row 0 In (its block negative) and rows 1, 2 Out.
        let s = vec![-2.0, 1.0, 0.0, 1.0, 3.0, 1.0, 0.0, 1.0, 2.0];
        let factor = BlockFactor::new(&s, &[false, true, true]).expect("inertia (1 negative, 2 positive)");
        let x = [1.0, -2.0, 3.0];
        let mut b: Vec<f64> = (0..3).map(|i| (0..3).map(|j| s[i * 3 + j] * x[j]).sum()).collect();
        factor.solve(&mut b);
        for (got, want) in b.iter().zip(x) {
            assert!((got - want).abs() < 1e-14, "{b:?}");
        }
        // Two negative eigenvalues where only one row is In: T = −0.5 + 0.1²/1 < 0, a non-convex face.
        let bad = vec![-1.0, 0.1, 0.1, -0.5];
        assert!(BlockFactor::new(&bad, &[false, true]).is_none());
        // The coupling itself keeps T positive: S = [[−0.5, 1], [1, 0.1]] has T = 0.1 + 1/0.5.
        assert!(BlockFactor::new(&[-0.5, 1.0, 1.0, 0.1], &[false, true]).is_some());
        // An In block that is not negative definite.
        assert!(BlockFactor::new(&[1.0], &[false]).is_none());
    }
}
