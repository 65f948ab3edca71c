//! One solve of the active-set iteration ([`Run`]): the problem, its scaling, the regularization and the
//! Newton steps with their safeguard; [`super::solver::BoxQpSolver`] keeps what is shared across solves.

use std::sync::atomic::{AtomicBool, Ordering};

use super::factor::{Factor, FactorFailure};
use super::matrix::SparseSymmetric;
use super::update::{FullColumns, Update};
use super::{BoxQp, QpError, QpOptions, QpSolution};

/// First diagonal shift (relative to `Q_ii`) tried when a factorization meets a non-positive pivot.
pub(super) const RHO_FIRST: f64 = 1e-13;
/// Factor by which the shift grows after each failed factorization.
pub(super) const RHO_GROWTH: f64 = 100.0;
/// Largest shift tried: a factorization failing with it means Q is not positive semidefinite.
pub(super) const RHO_MAX: f64 = 1e-7;
/// Armijo constant of the safeguard's searches.
pub(super) const ARMIJO: f64 = 1e-4;
/// Step halvings a search tries before it gives up.
pub(super) const MAX_HALVINGS: usize = 60;
/// Iterative refinement steps per Newton solve (each a triangular solve pair and a product with Q).
pub(super) const MAX_REFINEMENTS: usize = 10;
/// Refinement of a Newton solve stops once its free residual, relative to the size of its terms, is at most
/// this fraction of the KKT tolerance (or stagnates). With the default tolerance (1e-10) that is 1e-17, below
/// rounding: refinement runs until it stagnates. A caller with a looser tolerance (the fairing loop) saves
/// the last refinement solve of every Newton step.
pub(super) const REFINEMENT_FRACTION: f64 = 1e-7;
/// The refinement target never goes below this (a tolerance of 0 asks for rounding level).
pub(super) const REFINEMENT_FLOOR: f64 = 1e-17;
/// A Newton solve through the Schur-complement update (`update.rs`) must refine to this relative residual
/// (or to 1e-3 of a tighter KKT tolerance, or to its refinement target), else the set is factored and solved
/// afresh.
pub(super) const UPDATE_ACCEPT: f64 = 1e-12;

/// FNV-1a of an active set: identifies sets already tried (a collision only costs a safeguard step).
pub(super) fn set_hash(status: &[i8]) -> u64 {
    status.iter().fold(0xcbf2_9ce4_8422_2325u64, |h, &s| (h ^ u64::from(s as u8)).wrapping_mul(0x0100_0000_01b3))
}

/// `½·xᵀQx + cᵀx` from `g = Qx + c` (no product with Q needed).
pub(super) fn objective_from_gradient(x: &[f64], g: &[f64], c: &[f64]) -> f64 {
    0.5 * (dot(x, g) + dot(x, c))
}

pub(super) fn dot(a: &[f64], b: &[f64]) -> f64 {
    a.iter().zip(b).map(|(x, y)| x * y).sum()
}

pub(super) fn max_abs(v: impl Iterator<Item = f64>) -> f64 {
    v.fold(0.0, |m, x| m.max(x.abs()))
}

/// One solve: the problem, its scaling, the current regularization and scratch vectors.
pub(super) struct Run<'a> {
    q: &'a SparseSymmetric,
    c: &'a [f64],
    lo: &'a [f64],
    hi: &'a [f64],
    n: usize,
    factor: &'a mut Factor,
    cancel: &'a AtomicBool,
    /// Per-variable scale `s_i` (Q_ii, or a fallback where it is zero): scales the active-set test, the
    /// gradient steps and the regularization.
    scale: Vec<f64>,
    /// `1/√s_i`: weights the gradient components so that residuals are measured as in the problem whose
    /// variables are rescaled to a unit diagonal (invariant under `x_i → d_i·x_i`).
    weight: Vec<f64>,
    fixed: Vec<bool>,
    /// Relative diagonal shift of the factorizations (0 until one fails).
    rho: f64,
    shift: Vec<f64>,
    tmp: Vec<f64>,
    tmp2: Vec<f64>,
    /// The solve's KKT tolerance (set by [`Run::solve`]; the refinement target follows it).
    tolerance: f64,
    /// The set last factored in this solve and the Schur complement of the current set against it.
    update: Option<Update>,
    /// Whether reduced solves go through `update` (else straight through the factor).
    updating: bool,
    /// Q's diagonal plus the shift of the last factorization.
    shifted_diagonal: Vec<f64>,
    /// Q's full columns, built the first time an update needs them.
    full: Option<FullColumns>,
}

impl<'a> Run<'a> {
    pub(super) fn new(p: &BoxQp<'a>, factor: &'a mut Factor, cancel: &'a AtomicBool) -> Self {
        let n = p.q.n();
        let diag = p.q.diagonal();
        let max_diag = diag.iter().fold(0.0f64, |m, &d| m.max(d));
        let fallback = if max_diag > 0.0 { max_diag } else { 1.0 };
        let scale: Vec<f64> = diag.iter().map(|&d| if d > 0.0 { d } else { fallback }).collect();
        let weight = scale.iter().map(|s| 1.0 / s.sqrt()).collect();
        let fixed = (0..n).map(|i| p.lo[i] == p.hi[i]).collect();
        Run {
            q: p.q,
            c: p.c,
            lo: p.lo,
            hi: p.hi,
            n,
            factor,
            cancel,
            scale,
            weight,
            fixed,
            rho: 0.0,
            shift: vec![0.0; n],
            tmp: vec![0.0; n],
            tmp2: vec![0.0; n],
            tolerance: 0.0,
            update: None,
            updating: false,
            shifted_diagonal: Vec::new(),
            full: None,
        }
    }

    fn cancelled(&self) -> Result<(), QpError> {
        if self.cancel.load(Ordering::Relaxed) {
            Err(QpError::Cancelled)
        } else {
            Ok(())
        }
    }

    fn clamp(&self, i: usize, v: f64) -> f64 {
        if v < self.lo[i] {
            self.lo[i]
        } else if v > self.hi[i] {
            self.hi[i]
        } else {
            v
        }
    }

    /// `g = Q·x + c`.
    fn gradient(&self, x: &[f64], g: &mut [f64]) {
        self.q.mul_vec(x, g);
        for (gi, ci) in g.iter_mut().zip(self.c) {
            *gi += ci;
        }
    }

    /// The relative KKT residual of the module docs, for a feasible `x` with gradient `g`.
    fn kkt(&mut self, x: &[f64], g: &[f64]) -> f64 {
        let mut worst = 0.0f64;
        for i in 0..self.n {
            let pg = if self.fixed[i] {
                0.0
            } else if x[i] <= self.lo[i] {
                g[i].min(0.0)
            } else if x[i] >= self.hi[i] {
                g[i].max(0.0)
            } else {
                g[i]
            };
            worst = worst.max(pg.abs() * self.weight[i]);
        }
        self.q.abs_mul_vec(x, &mut self.tmp);
        let size = (0..self.n).fold(0.0f64, |m, i| m.max((self.tmp[i] + self.c[i].abs()) * self.weight[i]));
        worst / size.max(f64::MIN_POSITIVE)
    }

    /// The objective change `gᵀd + ½dᵀQd` of the step `d` from a point with gradient `g`; leaves `Q·d` in
    /// `qd`. Computed from the step, it stays accurate when the change is far below the objective's size.
    fn decrease(&self, g: &[f64], d: &[f64], qd: &mut [f64]) -> (f64, f64) {
        self.q.mul_vec(d, qd);
        let gd = dot(g, d);
        (gd + 0.5 * dot(d, qd), gd)
    }

    /// Numerically factors the reduced matrix of `active`, raising the regularization while pivots fail.
    fn factorize(&mut self, active: &[bool]) -> Result<(), QpError> {
        loop {
            self.cancelled()?;
            for i in 0..self.n {
                self.shift[i] = self.rho * self.scale[i];
            }
            match self.factor.factor(self.q, active, &self.shift) {
                Ok(()) => return Ok(()),
                Err(FactorFailure::NotPositive) => {
                    if self.rho >= RHO_MAX {
                        return Err(QpError::NotConvex(format!(
                            "the reduced Hessian does not factor even with a diagonal shift of {RHO_MAX:e}·Q_ii"
                        )));
                    }
                    self.rho = if self.rho == 0.0 { RHO_FIRST } else { self.rho * RHO_GROWTH };
                }
            }
        }
    }

    /// Relative residual at which a Newton solve's refinement stops (see [`REFINEMENT_FRACTION`]).
    fn refinement_target(&self) -> f64 {
        (REFINEMENT_FRACTION * self.tolerance).max(REFINEMENT_FLOOR)
    }

    /// Readies [`Run::solve_reduced`] for the reduced system of `active`: through the last factor and a
    /// Schur complement when `active` is near the set factored (and `allow_update`), else by factoring
    /// `active`.
    fn prepare_reduced(&mut self, active: &[bool], allow_update: bool) -> Result<(), QpError> {
        self.cancelled()?;
        if allow_update {
            if let Some(changed) = self.update.as_ref().and_then(|u| u.plan(active)) {
                if changed.is_empty() {
                    self.updating = false;
                    return Ok(());
                }
                let full = self.full.get_or_insert_with(|| FullColumns::new(self.q));
                if let Some(update) = self.update.as_mut() {
                    if update.prepare(changed, self.factor, full, &self.shifted_diagonal) {
                        self.updating = true;
                        return Ok(());
                    }
                }
            }
        }
        self.factorize(active)?;
        self.update = Some(Update::new(active));
        self.shifted_diagonal = self.q.diagonal().iter().zip(&self.shift).map(|(d, s)| d + s).collect();
        self.updating = false;
        Ok(())
    }

    /// Overwrites `d` (zero on the active set) with the reduced solve readied by [`Run::prepare_reduced`].
    fn solve_reduced(&mut self, d: &mut [f64]) {
        match (&self.update, &self.full) {
            (Some(update), Some(full)) if self.updating => update.solve(self.factor, full, d),
            _ => self.factor.solve(d),
        }
    }

    /// Newton step on the free variables: `xt` holds the active variables at their targets on entry and gets
    /// the free ones solving `Q_FF·x_F = −c_F − Q_FA·x_A` (refined against the unshifted Q) on exit.
    fn newton(&mut self, active: &[bool], xt: &mut [f64]) -> Result<(), QpError> {
        let start = xt.to_vec();
        self.prepare_reduced(active, true)?;
        if self.updating {
            let res_size = self.refine(active, xt, false)?;
            // Accept the update's solve where it refined as far as a factorization is asked to, or to 1e-12
            // (looser only with a loose tolerance).
            let accept = self.refinement_target().max(UPDATE_ACCEPT.min(1e-3 * self.tolerance));
            if res_size.0 <= accept * res_size.1 && xt.iter().all(|v| v.is_finite()) {
                return Ok(());
            }
            // The update was not accurate enough (an ill-conditioned Schur complement): factor the set.
            xt.copy_from_slice(&start);
            self.prepare_reduced(active, false)?;
        }
        self.refine(active, xt, true)?;
        if xt.iter().any(|v| !v.is_finite()) {
            return Err(QpError::Factorization("the reduced system solve produced non-finite values".into()));
        }
        Ok(())
    }

    /// Solves and iteratively refines the reduced system readied by [`Run::prepare_reduced`], updating the
    /// free entries of `xt`; returns the final weighted free residual and the size of its terms. With
    /// `recession`, a refinement that stagnates above 1e-8 of that size checks whether its last correction is
    /// a ray of unbounded descent (a singular, inconsistent system).
    fn refine(&mut self, active: &[bool], xt: &mut [f64], recession: bool) -> Result<(f64, f64), QpError> {
        let n = self.n;
        let mut r = vec![0.0; n];
        let mut d = vec![0.0; n];
        let mut prev = xt.to_vec();
        self.gradient(xt, &mut r);
        let mut res = self.free_max(&r, active);
        self.q.abs_mul_vec(xt, &mut self.tmp);
        let size =
            (0..n).filter(|&i| !active[i]).fold(0.0f64, |m, i| m.max((self.tmp[i] + self.c[i].abs()) * self.weight[i]));
        for _ in 0..MAX_REFINEMENTS {
            if res <= self.refinement_target() * size {
                break;
            }
            for i in 0..n {
                d[i] = if active[i] { 0.0 } else { -r[i] };
            }
            self.solve_reduced(&mut d);
            prev.copy_from_slice(xt);
            for i in 0..n {
                if !active[i] {
                    xt[i] += d[i];
                }
            }
            self.gradient(xt, &mut r);
            let new_res = self.free_max(&r, active);
            if new_res.is_nan() || new_res >= 0.5 * res {
                // Refinement stagnates: rounding level reached, or the reduced system is singular and
                // inconsistent (then the last correction is a direction of near-zero curvature).
                if new_res.is_nan() || new_res > res {
                    xt.copy_from_slice(&prev);
                }
                if recession && res > 1e-8 * size.max(f64::MIN_POSITIVE) {
                    self.check_recession(&d, active)?;
                }
                if !(new_res.is_nan() || new_res > res) {
                    res = new_res;
                }
                break;
            }
            res = new_res;
        }
        Ok((res, size))
    }

    /// The largest weighted residual `|r_i|/√s_i` over the free variables.
    fn free_max(&self, r: &[f64], active: &[bool]) -> f64 {
        max_abs((0..self.n).filter(|&i| !active[i]).map(|i| r[i] * self.weight[i]))
    }

    /// `Unbounded` if `d` (a correction of a singular, inconsistent reduced system) is a ray of descent, zero
    /// curvature and no bounds: the objective then decreases without limit along it.
    fn check_recession(&mut self, d: &[f64], active: &[bool]) -> Result<(), QpError> {
        let big = max_abs(d.iter().copied());
        if big == 0.0 || !big.is_finite() {
            return Ok(());
        }
        let mut v = vec![0.0; self.n];
        for i in 0..self.n {
            if !active[i] && d[i].abs() > 1e-8 * big {
                let unbounded = if d[i] > 0.0 { self.hi[i] == f64::INFINITY } else { self.lo[i] == f64::NEG_INFINITY };
                if !unbounded {
                    return Ok(());
                }
                v[i] = d[i] / big;
            }
        }
        self.q.mul_vec(&v, &mut self.tmp);
        self.q.abs_mul_vec(&v, &mut self.tmp2);
        let qv = max_abs(self.tmp.iter().copied());
        let qv_size = max_abs(self.tmp2.iter().copied());
        if qv <= 1e-8 * qv_size && dot(self.c, &v) < 0.0 {
            return Err(QpError::Unbounded(
                "the reduced Hessian is singular and the linear term has a descent component in its null space \
                 along which every bound is infinite"
                    .into(),
            ));
        }
        Ok(())
    }

    /// The active-set guess at `x` with gradient `g` (PDAS rule with the Jacobi scaling of the module docs).
    fn identify(&self, x: &[f64], g: &[f64], status: &mut [i8]) {
        for i in 0..self.n {
            status[i] = if self.fixed[i] {
                -1
            } else {
                let t = x[i] - g[i] / self.scale[i];
                if t <= self.lo[i] {
                    -1
                } else if t >= self.hi[i] {
                    1
                } else {
                    0
                }
            };
        }
    }

    /// Puts the active variables of `status` at their bounds in `xt`; returns the mask of active variables.
    fn apply_status(&self, status: &[i8], xt: &mut [f64], active: &mut [bool]) {
        for i in 0..self.n {
            active[i] = match status[i] {
                _ if self.fixed[i] => {
                    xt[i] = self.lo[i];
                    true
                }
                -1 if self.lo[i].is_finite() => {
                    xt[i] = self.lo[i];
                    true
                }
                1 if self.hi[i].is_finite() => {
                    xt[i] = self.hi[i];
                    true
                }
                _ => false,
            };
        }
    }

    /// One Moré–Toraldo step from `x`: a projected-gradient search, then a projected Newton search on the
    /// face it reaches. Returns false where no descent could be found (rounding limit).
    fn safeguard(&mut self, x: &mut [f64], g: &[f64], active: &mut [bool]) -> Result<bool, QpError> {
        let n = self.n;
        // Scaled steepest descent, without the components that the box blocks at once.
        let mut p = vec![0.0; n];
        for i in 0..n {
            let v = -g[i] / self.scale[i];
            let blocked = self.fixed[i] || (x[i] <= self.lo[i] && v < 0.0) || (x[i] >= self.hi[i] && v > 0.0);
            p[i] = if blocked { 0.0 } else { v };
        }
        if p.iter().all(|&v| v == 0.0) {
            return Ok(false);
        }
        let mut qd = vec![0.0; n];
        self.q.mul_vec(&p, &mut qd);
        let curvature = dot(&p, &qd);
        self.q.abs_mul_vec(&p, &mut self.tmp);
        let curvature_size: f64 = (0..n).map(|i| self.tmp[i] * p[i].abs()).sum();
        if curvature < -1e-8 * curvature_size {
            return Err(QpError::NotConvex(format!(
                "negative curvature {curvature:e} along the projected gradient (terms of size {curvature_size:e})"
            )));
        }
        let mut alpha = if curvature > 0.0 {
            -dot(g, &p) / curvature
        } else {
            // Linear along p: go to the last breakpoint; with none the ray never meets a bound.
            let mut last = 0.0f64;
            for i in 0..n {
                let t = if p[i] > 0.0 {
                    (self.hi[i] - x[i]) / p[i]
                } else if p[i] < 0.0 {
                    (self.lo[i] - x[i]) / p[i]
                } else {
                    continue;
                };
                if t.is_finite() {
                    last = last.max(t);
                }
            }
            if last == 0.0 {
                return Err(QpError::Unbounded(
                    "zero curvature and descent along the projected gradient, with no bound in the way".into(),
                ));
            }
            last
        };
        let mut y = vec![0.0; n];
        let mut d = vec![0.0; n];
        let mut found = false;
        for _ in 0..MAX_HALVINGS {
            for i in 0..n {
                y[i] = self.clamp(i, x[i] + alpha * p[i]);
                d[i] = y[i] - x[i];
            }
            let (df, gd) = self.decrease(g, &d, &mut qd);
            if gd < 0.0 && df < 0.0 && df <= ARMIJO * gd {
                found = true;
                break;
            }
            alpha *= 0.5;
        }
        if !found {
            return Ok(false);
        }
        // Gradient at y, then the Newton step on the face of y (free: strictly inside the bounds).
        let gy: Vec<f64> = (0..n).map(|i| g[i] + qd[i]).collect();
        for i in 0..n {
            active[i] = self.fixed[i] || y[i] <= self.lo[i] || y[i] >= self.hi[i];
        }
        let mut xt = y.clone();
        if active.iter().all(|&a| a) {
            x.copy_from_slice(&y);
            return Ok(true);
        }
        self.newton(active, &mut xt)?;
        let dir: Vec<f64> = (0..n).map(|i| xt[i] - y[i]).collect();
        let mut beta = 1.0;
        for _ in 0..MAX_HALVINGS {
            for i in 0..n {
                d[i] = self.clamp(i, y[i] + beta * dir[i]) - y[i];
            }
            let (df, gd) = self.decrease(&gy, &d, &mut qd);
            if gd < 0.0 && df < 0.0 && df <= ARMIJO * gd {
                for i in 0..n {
                    x[i] = self.clamp(i, y[i] + beta * dir[i]);
                }
                return Ok(true);
            }
            beta *= 0.5;
        }
        x.copy_from_slice(&y);
        Ok(true)
    }

    fn solution(&mut self, x: Vec<f64>, g: &[f64], iterations: usize, safeguard_steps: usize) -> QpSolution {
        let kkt_residual = self.kkt(&x, g);
        self.q.mul_vec(&x, &mut self.tmp);
        let objective = (0..self.n).map(|i| x[i] * (0.5 * self.tmp[i] + self.c[i])).sum();
        let active = (0..self.n)
            .map(|i| {
                if x[i] <= self.lo[i] {
                    -1
                } else if x[i] >= self.hi[i] {
                    1
                } else {
                    0
                }
            })
            .collect();
        QpSolution { x, active, iterations, safeguard_steps, kkt_residual, objective, stalled: false }
    }

    pub(super) fn solve(mut self, options: &QpOptions) -> Result<QpSolution, QpError> {
        let n = self.n;
        self.cancelled()?;
        self.tolerance = options.tolerance;
        let mut status = options.warm_start.clone().unwrap_or_else(|| vec![0; n]);
        let mut active = vec![false; n];
        let mut tried = std::collections::HashSet::new();
        // First step: the Newton point of the warm-start set (or of the all-free set), projected.
        let mut x: Vec<f64> = (0..n).map(|i| self.clamp(i, 0.0)).collect();
        let mut g = vec![0.0; n];
        let start_objective = if options.stall_fraction > 0.0 {
            self.gradient(&x, &mut g);
            objective_from_gradient(&x, &g, self.c)
        } else {
            0.0
        };
        self.apply_status(&status, &mut x, &mut active);
        for i in 0..n {
            status[i] = if !active[i] {
                0
            } else if x[i] == self.lo[i] {
                -1
            } else {
                1
            };
        }
        tried.insert(set_hash(&status));
        self.newton(&active, &mut x)?;
        for (i, xi) in x.iter_mut().enumerate() {
            *xi = self.clamp(i, *xi);
        }
        let mut iterations = 1;
        let mut safeguard_steps = 0;
        let mut previous_objective = f64::INFINITY;
        let mut xt = vec![0.0; n];
        let mut d = vec![0.0; n];
        let mut qd = vec![0.0; n];
        loop {
            self.cancelled()?;
            self.gradient(&x, &mut g);
            let kkt = self.kkt(&x, &g);
            if kkt <= options.tolerance {
                return Ok(self.solution(x, &g, iterations, safeguard_steps));
            }
            if options.stall_fraction > 0.0 {
                let objective = objective_from_gradient(&x, &g, self.c);
                let reached = start_objective - objective;
                if reached > 0.0 && previous_objective - objective <= options.stall_fraction * reached {
                    let mut stalled = self.solution(x, &g, iterations, safeguard_steps);
                    stalled.stalled = true;
                    return Ok(stalled);
                }
                previous_objective = objective;
            }
            if iterations >= options.max_iterations {
                let best = Box::new(self.solution(x, &g, iterations, safeguard_steps));
                return Err(QpError::NoConvergence { iterations, kkt_residual: kkt, best });
            }
            iterations += 1;
            self.identify(&x, &g, &mut status);
            let mut descended = false;
            if tried.insert(set_hash(&status)) {
                xt.copy_from_slice(&x);
                self.apply_status(&status, &mut xt, &mut active);
                self.newton(&active, &mut xt)?;
                for i in 0..n {
                    d[i] = self.clamp(i, xt[i]) - x[i];
                }
                let (df, _) = self.decrease(&g, &d, &mut qd);
                if df < 0.0 {
                    // Assign the projected point itself (not x + d) so active variables sit exactly on
                    // their bounds.
                    for i in 0..n {
                        x[i] = self.clamp(i, xt[i]);
                    }
                    descended = true;
                }
            }
            if !descended {
                safeguard_steps += 1;
                if !self.safeguard(&mut x, &g, &mut active)? {
                    // No descent direction found although the residual is above the tolerance: rounding
                    // limits this problem above the requested tolerance.
                    self.gradient(&x, &mut g);
                    let best = Box::new(self.solution(x, &g, iterations, safeguard_steps));
                    return Err(QpError::NoConvergence { iterations, kkt_residual: best.kkt_residual, best });
                }
            }
        }
    }
}
