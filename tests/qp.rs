//! Box-constrained QP solver (`sheen::core::qp`) against an independent solver (Clarabel, an interior-point
//! method run with tight tolerances), on random sparse definite and semidefinite problems, a fairing-like
//! grid bi-Laplacian and edge cases; plus warm starts, solver reuse, determinism, cancellation and errors.

use std::sync::atomic::AtomicBool;

use clarabel::algebra::CscMatrix;
use clarabel::solver::{
    DefaultSettingsBuilder, DefaultSolver, IPSolver, SolverStatus, SupportedConeT, SupportedConeT::*,
};
use sheen::core::qp::{solve_box_qp, BoxQp, BoxQpSolver, QpError, QpOptions, QpSolution, SparseSymmetric};

// ---------------------------------------------------------------------------------------------------------
// Helpers

/// splitmix64: deterministic pseudo-random numbers without a dependency.
struct Rng(u64);

impl Rng {
    fn next_u64(&mut self) -> u64 {
        self.0 = self.0.wrapping_add(0x9e37_79b9_7f4a_7c15);
        let mut z = self.0;
        z = (z ^ (z >> 30)).wrapping_mul(0xbf58_476d_1ce4_e5b9);
        z = (z ^ (z >> 27)).wrapping_mul(0x94d0_49bb_1331_11eb);
        z ^ (z >> 31)
    }
    /// Uniform in [0, 1).
    fn unit(&mut self) -> f64 {
        (self.next_u64() >> 11) as f64 / (1u64 << 53) as f64
    }
    /// Uniform in [a, b).
    fn range(&mut self, a: f64, b: f64) -> f64 {
        a + (b - a) * self.unit()
    }
    fn index(&mut self, n: usize) -> usize {
        (self.next_u64() % n as u64) as usize
    }
}

/// A test problem with owned data.
struct Problem {
    n: usize,
    triplets: Vec<(u32, u32, f64)>,
    q: SparseSymmetric,
    c: Vec<f64>,
    lo: Vec<f64>,
    hi: Vec<f64>,
}

impl Problem {
    fn new(n: usize, triplets: Vec<(u32, u32, f64)>, c: Vec<f64>, lo: Vec<f64>, hi: Vec<f64>) -> Self {
        let q = SparseSymmetric::from_triplets(n, &triplets).expect("valid triplets");
        Self { n, triplets, q, c, lo, hi }
    }
    fn qp(&self) -> BoxQp<'_> {
        BoxQp { q: &self.q, c: &self.c, lo: &self.lo, hi: &self.hi }
    }
    fn with_box(mut self, lo: Vec<f64>, hi: Vec<f64>) -> Self {
        self.lo = lo;
        self.hi = hi;
        self
    }
    /// Q·x straight from the triplets (independent of `SparseSymmetric::mul_vec`).
    fn q_times(&self, x: &[f64]) -> Vec<f64> {
        let mut out = vec![0.0; self.n];
        for &(i, j, v) in &self.triplets {
            let (i, j) = (i as usize, j as usize);
            out[i] += v * x[j];
            if i != j {
                out[j] += v * x[i];
            }
        }
        out
    }
    fn objective(&self, x: &[f64]) -> f64 {
        let qx = self.q_times(x);
        (0..self.n).map(|i| 0.5 * x[i] * qx[i] + self.c[i] * x[i]).sum()
    }
    fn project(&self, x: &[f64]) -> Vec<f64> {
        (0..self.n).map(|i| x[i].max(self.lo[i]).min(self.hi[i])).collect()
    }
}

fn solve(p: &Problem) -> QpSolution {
    solve_box_qp(&p.qp(), &QpOptions::default(), &AtomicBool::new(false)).expect("QP solves")
}

fn inf_norm(v: &[f64]) -> f64 {
    v.iter().fold(0.0f64, |m, x| m.max(x.abs()))
}

/// Clarabel on the same problem: `P` = upper triangle of Q, box rows `x_i ≤ hi_i`, `−x_i ≤ −lo_i` (finite
/// ones only), `x_i = lo_i` as a zero cone where `lo_i == hi_i`.
fn clarabel(p: &Problem) -> Vec<f64> {
    let (x, status) = clarabel_with_status(p);
    assert_eq!(status, SolverStatus::Solved, "clarabel did not solve the oracle problem");
    x
}

fn clarabel_with_status(p: &Problem) -> (Vec<f64>, SolverStatus) {
    let n = p.n;
    let (mut pi, mut pj, mut pv) = (Vec::new(), Vec::new(), Vec::new());
    for &(i, j, v) in &p.triplets {
        let (i, j) = (i.min(j) as usize, i.max(j) as usize);
        pi.push(i);
        pj.push(j);
        pv.push(v);
    }
    let pm = CscMatrix::new_from_triplets(n, n, pi, pj, pv);
    let (mut ai, mut aj, mut av, mut b) = (Vec::new(), Vec::new(), Vec::new(), Vec::new());
    let mut row = 0;
    let mut push = |col: usize, sign: f64, rhs: f64, b: &mut Vec<f64>| {
        ai.push(row);
        aj.push(col);
        av.push(sign);
        b.push(rhs);
        row += 1;
    };
    let fixed: Vec<usize> = (0..n).filter(|&i| p.lo[i] == p.hi[i]).collect();
    for &i in &fixed {
        push(i, 1.0, p.lo[i], &mut b);
    }
    let mut inequalities = 0;
    for i in (0..n).filter(|&i| p.lo[i] != p.hi[i]) {
        if p.hi[i].is_finite() {
            push(i, 1.0, p.hi[i], &mut b);
            inequalities += 1;
        }
        if p.lo[i].is_finite() {
            push(i, -1.0, -p.lo[i], &mut b);
            inequalities += 1;
        }
    }
    let am = CscMatrix::new_from_triplets(b.len(), n, ai, aj, av);
    let mut cones: Vec<SupportedConeT<f64>> = Vec::new();
    if !fixed.is_empty() {
        cones.push(ZeroConeT(fixed.len()));
    }
    if inequalities > 0 {
        cones.push(NonnegativeConeT(inequalities));
    }
    let settings = DefaultSettingsBuilder::default()
        .verbose(false)
        .max_iter(500)
        .tol_gap_abs(1e-14)
        .tol_gap_rel(1e-14)
        .tol_feas(1e-13)
        .tol_ktratio(1e-12)
        .build()
        .expect("settings");
    let mut solver = DefaultSolver::new(&pm, &p.c, &am, &b, &cones, settings).expect("clarabel setup");
    solver.solve();
    (solver.solution.x.clone(), solver.solution.status)
}

/// Checks the KKT conditions of `s` independently of the solver: feasibility exactly, the projected gradient
/// (from the triplets) small against the size of the terms, and the reported residual within tolerance.
fn check_kkt(p: &Problem, s: &QpSolution, tol: f64) {
    let g: Vec<f64> = p.q_times(&s.x).iter().zip(&p.c).map(|(a, b)| a + b).collect();
    let abs_x: Vec<f64> = s.x.iter().map(|v| v.abs()).collect();
    // Weights 1/√Q_ii (Q_ii = 0: 1/√max Q_jj): the residual of the unit-diagonal rescaled problem.
    let mut diag = vec![0.0; p.n];
    for &(i, j, v) in &p.triplets {
        if i == j {
            diag[i as usize] += v;
        }
    }
    let max_diag = diag.iter().fold(0.0f64, |m, &d| m.max(d));
    let w: Vec<f64> = diag
        .iter()
        .map(|&d| {
            let s = if d > 0.0 {
                d
            } else if max_diag > 0.0 {
                max_diag
            } else {
                1.0
            };
            1.0 / s.sqrt()
        })
        .collect();
    let mut size = 0.0f64;
    {
        let mut terms = vec![0.0; p.n];
        for &(i, j, v) in &p.triplets {
            let (i, j) = (i as usize, j as usize);
            terms[i] += v.abs() * abs_x[j];
            if i != j {
                terms[j] += v.abs() * abs_x[i];
            }
        }
        for i in 0..p.n {
            size = size.max((terms[i] + p.c[i].abs()) * w[i]);
        }
    }
    let mut worst = 0.0f64;
    for i in 0..p.n {
        assert!(s.x[i] >= p.lo[i] && s.x[i] <= p.hi[i], "x[{i}] = {} outside [{}, {}]", s.x[i], p.lo[i], p.hi[i]);
        let pg = if p.lo[i] == p.hi[i] {
            0.0
        } else if s.x[i] == p.lo[i] {
            assert_eq!(s.active[i], -1);
            g[i].min(0.0)
        } else if s.x[i] == p.hi[i] {
            assert_eq!(s.active[i], 1);
            g[i].max(0.0)
        } else {
            assert_eq!(s.active[i], 0);
            g[i]
        };
        worst = worst.max(pg.abs() * w[i]);
    }
    let kkt = worst / size.max(f64::MIN_POSITIVE);
    assert!(s.kkt_residual <= tol, "reported KKT residual {:e} above {tol:e}", s.kkt_residual);
    // Our recomputation sums in another order: allow rounding on top of the tolerance.
    assert!(kkt <= tol + 1e-14, "recomputed KKT residual {kkt:e} above {tol:e}");
    let f = p.objective(&s.x);
    assert!((f - s.objective).abs() <= 1e-12 * (1.0 + f.abs()), "objective {} vs recomputed {f}", s.objective);
}

/// Same optimum as Clarabel: x within 1e-8·(1 + ‖x‖∞), objective within 1e-10 relative, and never worse than
/// Clarabel's point made feasible.
fn check_against_clarabel(p: &Problem, s: &QpSolution) {
    check_kkt(p, s, 1e-10);
    let xc = clarabel(p);
    let diff = inf_norm(&s.x.iter().zip(&xc).map(|(a, b)| a - b).collect::<Vec<_>>());
    let scale = 1.0 + inf_norm(&s.x);
    assert!(diff <= 1e-8 * scale, "‖x − x_clarabel‖∞ = {diff:e}, allowed {:e} (n = {})", 1e-8 * scale, p.n);
    let f = p.objective(&s.x);
    let fc = p.objective(&xc);
    assert!((f - fc).abs() <= 1e-10 * (1.0 + f.abs()), "objective {f} vs clarabel {fc}");
    let fc_feasible = p.objective(&p.project(&xc));
    assert!(f <= fc_feasible + 1e-13 * (1.0 + f.abs()), "objective {f} above clarabel's feasible {fc_feasible}");
}

fn active_fraction(s: &QpSolution) -> f64 {
    s.active.iter().filter(|&&a| a != 0).count() as f64 / s.active.len() as f64
}

/// Q = Σ_k a_k a_kᵀ + μI with sparse random a_k (3 entries of random sign each): positive definite, not an
/// M-matrix, about 13 nonzeros per row.
fn random_pd_triplets(rng: &mut Rng, n: usize, mu: f64) -> Vec<(u32, u32, f64)> {
    let mut t = Vec::new();
    for i in 0..n {
        t.push((i as u32, i as u32, mu));
    }
    for _ in 0..2 * n {
        let idx = [rng.index(n), rng.index(n), rng.index(n)];
        let val = [rng.range(-1.0, 1.0), rng.range(-1.0, 1.0), rng.range(-1.0, 1.0)];
        for a in 0..3 {
            for b in a..3 {
                if a == b || idx[a] != idx[b] {
                    t.push((idx[a] as u32, idx[b] as u32, val[a] * val[b]));
                } else {
                    // Same index twice: (i, i) from the pair (a, b) appears in both orders of the outer product.
                    t.push((idx[a] as u32, idx[b] as u32, 2.0 * val[a] * val[b]));
                }
            }
        }
    }
    t
}

/// A box around the unconstrained minimizer scale: centers and half-widths drawn against `sigma`, with some
/// fixed variables (`lo == hi`), some one-sided infinite bounds and some boxes not containing 0.
fn random_box(rng: &mut Rng, n: usize, sigma: f64) -> (Vec<f64>, Vec<f64>) {
    let (mut lo, mut hi) = (vec![0.0; n], vec![0.0; n]);
    for i in 0..n {
        let u = rng.unit();
        if u < 0.03 {
            let v = rng.range(-sigma, sigma);
            lo[i] = v;
            hi[i] = v;
        } else {
            let center = if u < 0.3 { rng.range(-sigma, sigma) } else { 0.0 };
            let w = rng.range(0.05, 1.0) * sigma;
            lo[i] = center - w;
            hi[i] = center + w;
            if u > 0.95 {
                lo[i] = f64::NEG_INFINITY;
            } else if u > 0.92 {
                hi[i] = f64::INFINITY;
            }
        }
    }
    (lo, hi)
}

fn unconstrained(n: usize) -> (Vec<f64>, Vec<f64>) {
    (vec![f64::NEG_INFINITY; n], vec![f64::INFINITY; n])
}

/// Median of |v|.
fn median_abs(v: &[f64]) -> f64 {
    let mut a: Vec<f64> = v.iter().map(|x| x.abs()).collect();
    a.sort_by(f64::total_cmp);
    a[a.len() / 2]
}

/// 5-point grid Laplacian (Dirichlet: 4 on the diagonal) of an `m × m` grid, as a dense-free row list.
fn grid_laplacian_rows(m: usize) -> Vec<Vec<(usize, f64)>> {
    let id = |r: usize, c: usize| r * m + c;
    let mut rows = vec![Vec::new(); m * m];
    for r in 0..m {
        for c in 0..m {
            let i = id(r, c);
            rows[i].push((i, 4.0));
            if r > 0 {
                rows[i].push((id(r - 1, c), -1.0));
            }
            if r + 1 < m {
                rows[i].push((id(r + 1, c), -1.0));
            }
            if c > 0 {
                rows[i].push((id(r, c - 1), -1.0));
            }
            if c + 1 < m {
                rows[i].push((id(r, c + 1), -1.0));
            }
        }
    }
    rows
}

/// Upper-triangle triplets of LᵀL + εI (L symmetric, so LᵀL = L²) for the `m × m` grid Laplacian.
fn grid_bilaplacian_triplets(m: usize, eps: f64) -> Vec<(u32, u32, f64)> {
    let rows = grid_laplacian_rows(m);
    let n = m * m;
    let mut t = Vec::new();
    // (L²)_ij = Σ_k L_ik L_kj: each k contributes to the pairs of its neighbours.
    for row in &rows {
        for &(i, a) in row {
            for &(j, b) in row {
                if i <= j {
                    t.push((i as u32, j as u32, a * b));
                }
            }
        }
    }
    for i in 0..n {
        t.push((i as u32, i as u32, eps));
    }
    t
}

/// The fairing-like instance: grid bi-Laplacian LᵀL + 1e-3·I, random c, symmetric box `|x_i| ≤ b`. Obstacle
/// problems of fourth order touch their obstacle on small sets, so `b` is found by bisection (on this
/// solver's active set count; the answer is then checked against Clarabel) to make about `target` of the
/// bounds active.
fn grid_problem_with(m: usize, seed: u64, target: f64) -> Problem {
    let n = m * m;
    let mut rng = Rng(seed);
    let c: Vec<f64> = (0..n).map(|_| rng.range(-1.0, 1.0)).collect();
    let (lo, hi) = unconstrained(n);
    let mut p = Problem::new(n, grid_bilaplacian_triplets(m, 1e-3), c, lo, hi);
    let top = inf_norm(&solve(&p).x);
    let (mut lo_b, mut hi_b) = (0.0, top);
    for _ in 0..12 {
        let b = 0.5 * (lo_b + hi_b);
        p.lo = vec![-b; n];
        p.hi = vec![b; n];
        if active_fraction(&solve(&p)) > target {
            lo_b = b;
        } else {
            hi_b = b;
        }
    }
    let b = 0.5 * (lo_b + hi_b);
    p.with_box(vec![-b; n], vec![b; n])
}

fn grid_problem(m: usize, seed: u64) -> Problem {
    grid_problem_with(m, seed, 0.3)
}

// ---------------------------------------------------------------------------------------------------------
// (a) random sparse positive definite problems

#[test]
fn random_sparse_pd_match_clarabel() {
    let mut total_safeguards = 0;
    for (k, &n) in [50usize, 120, 300, 800, 2000].iter().enumerate() {
        for rep in 0..3 {
            let mut rng = Rng(1000 + 10 * k as u64 + rep);
            let t = random_pd_triplets(&mut rng, n, 1e-2);
            let c: Vec<f64> = (0..n).map(|_| rng.range(-1.0, 1.0)).collect();
            let (lo, hi) = unconstrained(n);
            let p = Problem::new(n, t, c, lo, hi);
            let sigma = 0.5 * median_abs(&solve(&p).x);
            let (lo, hi) = random_box(&mut rng, n, sigma);
            let p = p.with_box(lo, hi);
            let s = solve(&p);
            assert!(active_fraction(&s) > 0.3, "n = {n}: only {:.0}% active", 100.0 * active_fraction(&s));
            check_against_clarabel(&p, &s);
            total_safeguards += s.safeguard_steps;
        }
    }
    eprintln!("safeguard steps over the random PD problems: {total_safeguards}");
}

/// Small dense, strongly coupled problems (Q = BᵀB + 0.01·I, B random): far from M-matrices, where plain
/// PDAS is known to cycle. The safeguard must be exercised here, and every solve must still match Clarabel.
#[test]
fn dense_coupled_problems_exercise_the_safeguard() {
    let mut total_safeguards = 0;
    for seed in 0..40u64 {
        let mut rng = Rng(77 + seed);
        let n = 12 + rng.index(30);
        let m = n + 3;
        let b: Vec<Vec<f64>> = (0..m).map(|_| (0..n).map(|_| rng.range(-1.0, 1.0)).collect()).collect();
        let mut t = Vec::new();
        for i in 0..n {
            for j in i..n {
                let v: f64 = (0..m).map(|r| b[r][i] * b[r][j]).sum::<f64>() + if i == j { 1e-2 } else { 0.0 };
                t.push((i as u32, j as u32, v));
            }
        }
        let c: Vec<f64> = (0..n).map(|_| rng.range(-10.0, 10.0)).collect();
        let (lo, hi) = unconstrained(n);
        let p = Problem::new(n, t, c, lo, hi);
        let sigma = 0.3 * median_abs(&solve(&p).x);
        let p = p.with_box(vec![-sigma; n], vec![sigma; n]);
        let s = solve(&p);
        check_against_clarabel(&p, &s);
        total_safeguards += s.safeguard_steps;
    }
    assert!(total_safeguards > 0, "the safeguard never ran: these problems do not test it");
    eprintln!("safeguard steps over the dense coupled problems: {total_safeguards}");
}

// ---------------------------------------------------------------------------------------------------------
// (b) semidefinite Q = AᵀA with fewer rows than columns

#[test]
fn rank_deficient_psd_match_clarabel() {
    for (k, &n) in [40usize, 150, 500].iter().enumerate() {
        for rep in 0..3 {
            let mut rng = Rng(5000 + 10 * k as u64 + rep);
            let m = n / 2;
            // Sparse A: each row has 8 random entries; Q = AᵀA has rank ≤ m < n.
            let mut t = Vec::new();
            for _ in 0..m {
                let cols: Vec<usize> = (0..8).map(|_| rng.index(n)).collect();
                let vals: Vec<f64> = (0..8).map(|_| rng.range(-1.0, 1.0)).collect();
                for a in 0..8 {
                    for b in 0..8 {
                        let (i, j) = (cols[a], cols[b]);
                        // Each ordered pair once; (i, j) and (j, i) name the same entry, so halve off-diagonals.
                        let v = vals[a] * vals[b] * if i == j { 1.0 } else { 0.5 };
                        t.push((i as u32, j as u32, v));
                    }
                }
            }
            let c: Vec<f64> = (0..n).map(|_| rng.range(-1.0, 1.0)).collect();
            let lo: Vec<f64> = (0..n).map(|_| rng.range(-1.0, 0.0)).collect();
            let hi: Vec<f64> = (0..n).map(|_| rng.range(0.0, 1.0)).collect();
            let p = Problem::new(n, t, c, lo, hi);
            let s = solve(&p);
            check_against_clarabel(&p, &s);
            assert!(active_fraction(&s) >= 0.4, "a rank-deficient problem must have at least n − rank active");
        }
    }
}

/// Semidefinite with c in the range of Q (c = Q·r): bounded even without bounds, and the minimizers form an
/// affine set, so only the objective and the KKT conditions can be compared. The optimum is known:
/// f* = −½·rᵀQr (at x = −r, inside the box when the box is wide).
#[test]
fn semidefinite_with_non_unique_minimizers() {
    let mut rng = Rng(4242);
    let n = 300;
    let mut t = Vec::new();
    for _ in 0..n / 3 {
        let cols: Vec<usize> = (0..6).map(|_| rng.index(n)).collect();
        let vals: Vec<f64> = (0..6).map(|_| rng.range(-1.0, 1.0)).collect();
        for a in 0..6 {
            for b in 0..6 {
                let (i, j) = (cols[a], cols[b]);
                t.push((i as u32, j as u32, vals[a] * vals[b] * if i == j { 1.0 } else { 0.5 }));
            }
        }
    }
    let r: Vec<f64> = (0..n).map(|_| rng.range(-1.0, 1.0)).collect();
    let (lo, hi) = unconstrained(n);
    let mut p = Problem::new(n, t, vec![0.0; n], lo, hi);
    p.c = p.q_times(&r);
    let f_star = -0.5 * r.iter().zip(&p.c).map(|(a, b)| a * b).sum::<f64>();
    for (lo, hi) in [unconstrained(n), (vec![-2.0; n], vec![2.0; n])] {
        let p = Problem::new(n, p.triplets.clone(), p.c.clone(), lo, hi);
        let s = solve(&p);
        check_kkt(&p, &s, 1e-10);
        assert!((s.objective - f_star).abs() <= 1e-10 * (1.0 + f_star.abs()), "{} vs {f_star}", s.objective);
    }
    // With a tight box the minimizer is constrained; compare with Clarabel's objective.
    let p = Problem::new(n, p.triplets.clone(), p.c.clone(), vec![-0.3; n], vec![0.3; n]);
    let s = solve(&p);
    check_kkt(&p, &s, 1e-10);
    let fc = p.objective(&p.project(&clarabel(&p)));
    assert!((s.objective - fc).abs() <= 1e-10 * (1.0 + fc.abs()), "{} vs clarabel {fc}", s.objective);
}

// ---------------------------------------------------------------------------------------------------------
// (c) fairing-like: grid bi-Laplacian

#[test]
fn grid_bilaplacian_matches_clarabel() {
    for seed in [1u64, 2, 3] {
        let p = grid_problem(30, seed);
        let s = solve(&p);
        let f = active_fraction(&s);
        assert!((0.15..0.5).contains(&f), "active fraction {f}");
        check_against_clarabel(&p, &s);
        eprintln!("grid 30×30 seed {seed}: {} iterations, {:.0}% active", s.iterations, 100.0 * f);
    }
}

// ---------------------------------------------------------------------------------------------------------
// (d) edge cases

#[test]
fn one_variable() {
    let cases: [(f64, f64, f64, f64, f64); 7] = [
        // (q, c, lo, hi, expected x)
        (2.0, -4.0, -1.0, 1.0, 1.0),
        (2.0, 1.0, -1.0, 1.0, -0.5),
        (2.0, 10.0, -1.0, 1.0, -1.0),
        (0.0, 1.0, -3.0, 2.0, -3.0),
        (0.0, -1.0, -3.0, 2.0, 2.0),
        (1.0, 0.5, 0.25, 0.25, 0.25),
        (4.0, -2.0, f64::NEG_INFINITY, f64::INFINITY, 0.5),
    ];
    for (q, c, lo, hi, expected) in cases {
        let p = Problem::new(1, vec![(0, 0, q)], vec![c], vec![lo], vec![hi]);
        let s = solve(&p);
        assert_eq!(s.x, vec![expected], "q = {q}, c = {c}, [{lo}, {hi}]");
        check_kkt(&p, &s, 1e-10);
    }
}

#[test]
fn all_active_and_none_active() {
    let mut rng = Rng(9);
    let n = 300;
    let t = random_pd_triplets(&mut rng, n, 1e-1);
    let c: Vec<f64> = (0..n).map(|_| rng.range(-1.0, 1.0)).collect();
    let (lo, hi) = unconstrained(n);
    let p = Problem::new(n, t, c, lo, hi);
    let xu = solve(&p).x;
    let big = 10.0 * inf_norm(&xu);
    // None active: a box far outside the unconstrained minimizer gives it back.
    let none = Problem::new(n, p.triplets.clone(), p.c.clone(), vec![-big; n], vec![big; n]);
    let s = solve(&none);
    assert!(s.active.iter().all(|&a| a == 0));
    check_against_clarabel(&none, &s);
    // All active: a tiny box pushed by a large linear term.
    let c: Vec<f64> = (0..n).map(|i| if i % 2 == 0 { 1e3 } else { -1e3 }).collect();
    let all = Problem::new(n, p.triplets.clone(), c, vec![-1e-3; n], vec![1e-3; n]);
    let s = solve(&all);
    assert!(s.active.iter().enumerate().all(|(i, &a)| a == if i % 2 == 0 { -1 } else { 1 }));
    check_against_clarabel(&all, &s);
    // Some variables fixed (lo == hi), including all of them.
    let mut lo = vec![-0.5 * inf_norm(&xu); n];
    let mut hi = vec![0.5 * inf_norm(&xu); n];
    for i in (0..n).step_by(7) {
        lo[i] = 0.1 * xu[i];
        hi[i] = lo[i];
    }
    let fixed = Problem::new(n, p.triplets.clone(), p.c.clone(), lo, hi);
    let s = solve(&fixed);
    for i in (0..n).step_by(7) {
        assert_eq!(s.x[i], 0.1 * xu[i]);
    }
    check_against_clarabel(&fixed, &s);
    let every: Vec<f64> = (0..n).map(|i| i as f64 * 1e-3).collect();
    let all_fixed = Problem::new(n, p.triplets.clone(), p.c.clone(), every.clone(), every.clone());
    let s = solve(&all_fixed);
    assert_eq!(s.x, every);
    assert_eq!(s.kkt_residual, 0.0);
}

/// Dense Cholesky solve of Q·x = −c, independent of faer and of the solver.
fn dense_solve(p: &Problem) -> Vec<f64> {
    let n = p.n;
    let mut a = vec![vec![0.0; n]; n];
    for &(i, j, v) in &p.triplets {
        let (i, j) = (i as usize, j as usize);
        a[i][j] += v;
        if i != j {
            a[j][i] += v;
        }
    }
    for j in 0..n {
        for k in 0..j {
            let l = a[j][k];
            for row in a.iter_mut().skip(j) {
                row[j] -= row[k] * l;
            }
        }
        let d = a[j][j].sqrt();
        for row in a.iter_mut().skip(j) {
            row[j] /= d;
        }
    }
    let mut y: Vec<f64> = p.c.iter().map(|v| -v).collect();
    for i in 0..n {
        for k in 0..i {
            y[i] -= a[i][k] * y[k];
        }
        y[i] /= a[i][i];
    }
    for i in (0..n).rev() {
        for k in i + 1..n {
            y[i] -= a[k][i] * y[k];
        }
        y[i] /= a[i][i];
    }
    y
}

#[test]
fn infinite_bounds_give_the_linear_solve() {
    for (seed, n) in [(3u64, 60usize), (4, 250)] {
        let mut rng = Rng(seed);
        let t = random_pd_triplets(&mut rng, n, 1e-2);
        let c: Vec<f64> = (0..n).map(|_| rng.range(-1.0, 1.0)).collect();
        let (lo, hi) = unconstrained(n);
        let p = Problem::new(n, t, c, lo, hi);
        let s = solve(&p);
        assert!(s.active.iter().all(|&a| a == 0));
        assert_eq!(s.iterations, 1, "an unconstrained problem is one Newton step");
        let x = dense_solve(&p);
        let diff = inf_norm(&s.x.iter().zip(&x).map(|(a, b)| a - b).collect::<Vec<_>>());
        assert!(diff <= 1e-10 * inf_norm(&x), "‖x − Q⁻¹(−c)‖∞ = {diff:e}");
        check_kkt(&p, &s, 1e-10);
    }
    // And on the grid, against Clarabel with no constraints.
    let mut g = grid_problem(12, 5);
    let (lo, hi) = unconstrained(g.n);
    g.lo = lo;
    g.hi = hi;
    check_against_clarabel(&g, &solve(&g));
}

// ---------------------------------------------------------------------------------------------------------
// Warm start, reuse, determinism

#[test]
fn warm_start_saves_iterations() {
    let p = grid_problem(30, 11);
    let first = solve(&p);
    let mut rng = Rng(12);
    let perturbed = Problem::new(
        p.n,
        p.triplets.clone(),
        p.c.iter().map(|v| v + 0.01 * rng.range(-1.0, 1.0)).collect(),
        p.lo.clone(),
        p.hi.clone(),
    );
    let cold = solve(&perturbed);
    let options = QpOptions { warm_start: Some(first.active.clone()), ..QpOptions::default() };
    let warm = solve_box_qp(&perturbed.qp(), &options, &AtomicBool::new(false)).expect("warm solve");
    eprintln!("cold {} iterations, warm {}", cold.iterations, warm.iterations);
    assert!(warm.iterations < cold.iterations, "warm {} vs cold {}", warm.iterations, cold.iterations);
    check_against_clarabel(&perturbed, &warm);
    let diff = inf_norm(&warm.x.iter().zip(&cold.x).map(|(a, b)| a - b).collect::<Vec<_>>());
    assert!(diff <= 1e-9 * (1.0 + inf_norm(&cold.x)));
    // A warm start from the exact answer finishes in its first step.
    let options = QpOptions { warm_start: Some(warm.active.clone()), ..QpOptions::default() };
    let again = solve_box_qp(&perturbed.qp(), &options, &AtomicBool::new(false)).expect("warm solve");
    assert_eq!(again.iterations, 1);
}

#[test]
fn reused_solver_matches_fresh_solves_bit_for_bit() {
    let p = grid_problem(20, 21);
    // Same pattern, other values: scale Q and change c.
    // 1.3·Q plus a nonnegative diagonal: still positive definite, same pattern, other values.
    let t2: Vec<(u32, u32, f64)> =
        p.triplets.iter().map(|&(i, j, v)| (i, j, 1.3 * v + if i == j { 0.1 * (i % 3) as f64 } else { 0.0 })).collect();
    let mut rng = Rng(22);
    let c2: Vec<f64> = (0..p.n).map(|_| rng.range(-1.0, 1.0)).collect();
    let p2 = Problem::new(p.n, t2, c2, p.lo.clone(), p.hi.clone());
    let mut solver = BoxQpSolver::new(&p.q).expect("analysis");
    assert!(solver.matches(&p2.q) && solver.matches(&p.q));
    assert!(!solver.matches(&SparseSymmetric::from_triplets(p.n, &[(0, 1, 1.0)]).expect("valid")));
    let cancel = AtomicBool::new(false);
    let o = QpOptions::default();
    let a1 = solver.solve(&p.qp(), &o, &cancel).expect("solve");
    let a2 = solver.solve(&p2.qp(), &o, &cancel).expect("solve");
    let a3 = solver.solve(&p.qp(), &o, &cancel).expect("solve");
    assert_eq!(a1, solve(&p));
    assert_eq!(a2, solve(&p2));
    assert_eq!(a1, a3);
    check_against_clarabel(&p2, &a2);
}

// ---------------------------------------------------------------------------------------------------------
// Cancellation, errors

#[test]
fn cancel_returns_cancelled() {
    let p = grid_problem(10, 1);
    let r = solve_box_qp(&p.qp(), &QpOptions::default(), &AtomicBool::new(true));
    assert_eq!(r, Err(QpError::Cancelled));
}

#[test]
fn invalid_input_is_rejected() {
    let p = grid_problem(6, 1);
    let n = p.n;
    let cancel = AtomicBool::new(false);
    let o = QpOptions::default();
    let run =
        |c: &[f64], lo: &[f64], hi: &[f64], o: &QpOptions| solve_box_qp(&BoxQp { q: &p.q, c, lo, hi }, o, &cancel);
    let invalid = |r: Result<QpSolution, QpError>| matches!(r, Err(QpError::InvalidInput(_)));
    let mut c = p.c.clone();
    c[3] = f64::NAN;
    assert!(invalid(run(&c, &p.lo, &p.hi, &o)));
    c[3] = f64::INFINITY;
    assert!(invalid(run(&c, &p.lo, &p.hi, &o)));
    let mut lo = p.lo.clone();
    lo[5] = f64::NAN;
    assert!(invalid(run(&p.c, &lo, &p.hi, &o)));
    let mut hi = p.hi.clone();
    hi[0] = f64::NAN;
    assert!(invalid(run(&p.c, &p.lo, &hi, &o)));
    let mut lo = p.lo.clone();
    lo[2] = p.hi[2] + 1.0;
    assert!(invalid(run(&p.c, &lo, &p.hi, &o)));
    let mut lo = p.lo.clone();
    lo[2] = f64::INFINITY;
    let mut hi = p.hi.clone();
    hi[2] = f64::INFINITY;
    assert!(invalid(run(&p.c, &lo, &hi, &o)));
    assert!(invalid(run(&p.c[1..], &p.lo, &p.hi, &o)));
    assert!(invalid(run(&p.c, &p.lo, &p.hi[1..], &o)));
    assert!(invalid(run(&p.c, &p.lo, &p.hi, &QpOptions { tolerance: f64::NAN, ..QpOptions::default() })));
    for stall_fraction in [f64::NAN, -0.1, 1.0] {
        assert!(invalid(run(&p.c, &p.lo, &p.hi, &QpOptions { stall_fraction, ..QpOptions::default() })));
    }
    assert!(invalid(run(&p.c, &p.lo, &p.hi, &QpOptions { warm_start: Some(vec![0; n - 1]), ..QpOptions::default() })));
    assert!(invalid(run(&p.c, &p.lo, &p.hi, &QpOptions { warm_start: Some(vec![2; n]), ..QpOptions::default() })));
    assert!(matches!(SparseSymmetric::from_triplets(3, &[(0, 3, 1.0)]), Err(QpError::InvalidInput(_))));
    assert!(matches!(SparseSymmetric::from_triplets(3, &[(0, 1, f64::NAN)]), Err(QpError::InvalidInput(_))));
    // A solver built for one pattern refuses another.
    let other = SparseSymmetric::from_triplets(n, &[(0, 0, 1.0)]).expect("valid");
    let mut solver = BoxQpSolver::new(&other).expect("analysis");
    assert!(invalid(solver.solve(&p.qp(), &o, &cancel)));
}

#[test]
fn indefinite_q_is_not_convex() {
    let not_convex = |p: &Problem| {
        matches!(solve_box_qp(&p.qp(), &QpOptions::default(), &AtomicBool::new(false)), Err(QpError::NotConvex(_)))
    };
    let (lo, hi) = (vec![-1.0; 2], vec![1.0; 2]);
    assert!(not_convex(&Problem::new(2, vec![(0, 0, 1.0), (1, 1, -1.0)], vec![0.0; 2], lo.clone(), hi.clone())));
    assert!(not_convex(&Problem::new(2, vec![(0, 0, 1.0), (1, 1, 1.0), (0, 1, 2.0)], vec![0.0; 2], lo, hi)));
    // Grid Laplacian minus I: positive diagonal and 2×2 minors, eigenvalues from about −0.9 to 7.
    let m = 15;
    let mut t = Vec::new();
    for (i, row) in grid_laplacian_rows(m).iter().enumerate() {
        for &(j, v) in row {
            if i <= j {
                t.push((i as u32, j as u32, if i == j { v - 1.0 } else { v }));
            }
        }
    }
    let n = m * m;
    assert!(not_convex(&Problem::new(n, t, vec![1.0; n], vec![-1.0; n], vec![1.0; n])));
}

#[test]
fn unbounded_is_reported() {
    // Q = [[1, −1], [−1, 1]]: null space (1, 1), and c·(1, 1) < 0.
    let t = vec![(0, 0, 1.0), (1, 1, 1.0), (0, 1, -1.0)];
    let (lo, hi) = unconstrained(2);
    let p = Problem::new(2, t.clone(), vec![-1.0, -1.0], lo, hi);
    assert!(matches!(
        solve_box_qp(&p.qp(), &QpOptions::default(), &AtomicBool::new(false)),
        Err(QpError::Unbounded(_))
    ));
    // With finite upper bounds the same problem has its minimizer at the corner.
    let bounded = Problem::new(2, t, vec![-1.0, -1.0], vec![f64::NEG_INFINITY; 2], vec![5.0; 2]);
    let s = solve(&bounded);
    assert_eq!(s.x, vec![5.0, 5.0]);
    // A linear variable (Q = 0) with no lower bound.
    let lin = Problem::new(1, vec![], vec![1.0], vec![f64::NEG_INFINITY], vec![0.0]);
    assert!(matches!(
        solve_box_qp(&lin.qp(), &QpOptions::default(), &AtomicBool::new(false)),
        Err(QpError::Unbounded(_))
    ));
}

#[test]
fn stall_fraction_stops_early_with_a_feasible_descending_iterate() {
    let p = grid_problem(30, 4);
    let exact = solve(&p);
    assert!(!exact.stalled);
    assert!(exact.iterations >= 4, "the case needs several active-set steps ({})", exact.iterations);
    let o = QpOptions { stall_fraction: 0.2, ..QpOptions::default() };
    let early = solve_box_qp(&p.qp(), &o, &AtomicBool::new(false)).expect("stalled solve is a result");
    assert!(early.stalled, "a 20% stall fraction stops before the active set settles");
    assert!(early.iterations < exact.iterations, "{} vs {}", early.iterations, exact.iterations);
    assert!(early.kkt_residual > QpOptions::default().tolerance);
    assert_eq!(early.x, p.project(&early.x), "feasible");
    // It lowers the objective from the start (x = 0), most of the way to the minimum.
    let (f_early, f_exact) = (p.objective(&early.x), p.objective(&exact.x));
    assert!(f_early < 0.0 && f_early >= f_exact);
    assert!(f_early - f_exact <= 0.2 * -f_exact, "early {f_early} vs exact {f_exact}");
    assert!((early.objective - f_early).abs() <= 1e-12 * f_early.abs());
    // A fraction too small to trigger changes nothing, bit for bit.
    let tiny = QpOptions { stall_fraction: 1e-300, ..QpOptions::default() };
    let same = solve_box_qp(&p.qp(), &tiny, &AtomicBool::new(false)).expect("solve");
    assert_eq!(same.x, exact.x);
    assert!(!same.stalled);
}

#[test]
fn iteration_limit_returns_the_best_iterate() {
    let p = grid_problem(30, 4);
    let o = QpOptions { max_iterations: 1, ..QpOptions::default() };
    match solve_box_qp(&p.qp(), &o, &AtomicBool::new(false)) {
        Err(QpError::NoConvergence { iterations, kkt_residual, best }) => {
            assert_eq!(iterations, 1);
            assert!(kkt_residual > 1e-10);
            assert_eq!(best.kkt_residual, kkt_residual);
            assert!(best.x.iter().zip(&p.lo).zip(&p.hi).all(|((x, l), h)| x >= l && x <= h));
        }
        other => panic!("expected NoConvergence, got {other:?}"),
    }
}

#[test]
fn triplets_name_symmetric_entries_once() {
    // (0, 1) and (1, 0) are the same entry: their values add up.
    let q = SparseSymmetric::from_triplets(3, &[(0, 1, 1.0), (1, 0, 2.0), (2, 2, 5.0), (2, 2, 1.0), (0, 2, -1.0)])
        .expect("valid");
    let mut out = vec![0.0; 3];
    q.mul_vec(&[1.0, 10.0, 100.0], &mut out);
    // Q = [[0, 3, −1], [3, 0, 0], [−1, 0, 6]].
    assert_eq!(out, vec![30.0 - 100.0, 3.0, -1.0 + 600.0]);
    assert_eq!(q.n(), 3);
}

// ---------------------------------------------------------------------------------------------------------
// Manufactured solutions: the exact minimizer is known by construction, degenerate bounds included

/// Builds `c` so that a chosen `x*` is the minimizer: free variables get gradient 0, active ones a gradient
/// of the right sign, a fifth of them exactly 0 (degenerate: at the bound with a zero multiplier).
fn manufactured(rng: &mut Rng, n: usize, triplets: Vec<(u32, u32, f64)>) -> (Problem, Vec<f64>) {
    let (mut lo, mut hi, mut x, mut g) = (vec![0.0; n], vec![0.0; n], vec![0.0; n], vec![0.0; n]);
    for i in 0..n {
        lo[i] = rng.range(-1.0, 0.0);
        hi[i] = rng.range(0.0, 1.0);
        let u = rng.unit();
        let multiplier = if rng.unit() < 0.2 { 0.0 } else { rng.range(0.01, 1.0) };
        if u < 0.2 {
            x[i] = lo[i];
            g[i] = multiplier;
        } else if u < 0.4 {
            x[i] = hi[i];
            g[i] = -multiplier;
        } else {
            x[i] = rng.range(lo[i], hi[i]);
        }
    }
    let (l, h) = unconstrained(n);
    let mut p = Problem::new(n, triplets, vec![0.0; n], l, h);
    let qx = p.q_times(&x);
    p.c = (0..n).map(|i| g[i] - qx[i]).collect();
    (p.with_box(lo, hi), x)
}

#[test]
fn manufactured_degenerate_solutions_are_recovered() {
    let mut rng = Rng(31);
    let cases = vec![(500, random_pd_triplets(&mut rng, 500, 1e-2)), (900, grid_bilaplacian_triplets(30, 1e-3))];
    for (n, t) in cases {
        let (p, x_star) = manufactured(&mut rng, n, t);
        let s = solve(&p);
        check_kkt(&p, &s, 1e-10);
        let diff = inf_norm(&s.x.iter().zip(&x_star).map(|(a, b)| a - b).collect::<Vec<_>>());
        assert!(diff <= 1e-9, "n = {n}: ‖x − x*‖∞ = {diff:e}");
        eprintln!("manufactured n = {n}: {} iterations, {} safeguard steps", s.iterations, s.safeguard_steps);
    }
}

// ---------------------------------------------------------------------------------------------------------
// Stress (run with `cargo test --release --test qp -- --ignored`): many random problems of every family

#[test]
#[ignore]
fn stress_many_random_problems() {
    let (mut safeguards, mut oracle_failures, mut max_iterations) = (0, 0, 0);
    let seeds: u64 = std::env::var("QP_STRESS_SEEDS").ok().and_then(|v| v.parse().ok()).unwrap_or(400);
    for seed in 0..seeds {
        let mut rng = Rng(90_000 + seed);
        let n = 5 + rng.index(if seed % 8 < 4 { 60 } else { 250 });
        let family = seed % 4;
        let t = match family {
            0 => random_pd_triplets(&mut rng, n, 1e-3),
            _ => {
                // Dense BᵀB with m rows: m < n gives a semidefinite Q.
                let m = if family == 1 { n + 2 } else { 1 + rng.index(n) };
                let b: Vec<Vec<f64>> = (0..m).map(|_| (0..n).map(|_| rng.range(-1.0, 1.0)).collect()).collect();
                let mut t = Vec::new();
                for i in 0..n {
                    for j in i..n {
                        t.push((i as u32, j as u32, (0..m).map(|r| b[r][i] * b[r][j]).sum::<f64>()));
                    }
                }
                t
            }
        };
        let c: Vec<f64> = (0..n).map(|_| rng.range(-3.0, 3.0)).collect();
        let (mut lo, mut hi) = random_box(&mut rng, n, 0.5);
        if family >= 2 {
            // Semidefinite: keep the problem bounded with finite bounds everywhere.
            for i in 0..n {
                lo[i] = if lo[i].is_finite() { lo[i] } else { -1.0 };
                hi[i] = if hi[i].is_finite() { hi[i] } else { 1.0 };
            }
        }
        let (mut t, mut c) = (t, c);
        if seed % 3 == 0 {
            // Badly scaled variables: x = D·x', Q' = DQD, c' = Dc, bounds divided by D, D from 1e-3 to 1e3.
            let d: Vec<f64> = (0..n).map(|_| 10f64.powf(rng.range(-3.0, 3.0))).collect();
            t = t.iter().map(|&(i, j, v)| (i, j, v * d[i as usize] * d[j as usize])).collect();
            c = (0..n).map(|i| c[i] * d[i]).collect();
            lo = (0..n).map(|i| lo[i] / d[i]).collect();
            hi = (0..n).map(|i| hi[i] / d[i]).collect();
        }
        let p = Problem::new(n, t, c, lo, hi);
        let s = solve(&p);
        safeguards += s.safeguard_steps;
        max_iterations = max_iterations.max(s.iterations);
        check_kkt(&p, &s, 1e-10);
        let (xc, status) = clarabel_with_status(&p);
        if !matches!(status, SolverStatus::Solved | SolverStatus::AlmostSolved) {
            // The oracle failed (it happens on the badly scaled semidefinite ones); our KKT check stands.
            oracle_failures += 1;
            continue;
        }
        let fc = p.objective(&p.project(&xc));
        let f = p.objective(&s.x);
        assert!(f <= fc + 1e-10 * (1.0 + f.abs()), "seed {seed}: objective {f} above clarabel's {fc}");
        // x itself only where Q is comfortably definite: on the nearly singular dense BᵀB (m = n + 2) the
        // interior-point x is less accurate than 1e-8 although its objective agrees to 1e-13.
        if family == 0 && seed % 3 != 0 && status == SolverStatus::Solved {
            check_against_clarabel(&p, &s);
        }
    }
    eprintln!(
        "stress: {seeds} problems, {safeguards} safeguard steps, at most {max_iterations} iterations, \
         {oracle_failures} oracle failures"
    );
    assert!(oracle_failures * 20 < seeds, "the oracle failed too often to mean anything");
}

#[test]
fn empty_problem() {
    let q = SparseSymmetric::from_triplets(0, &[]).expect("valid");
    let s = solve_box_qp(&BoxQp { q: &q, c: &[], lo: &[], hi: &[] }, &QpOptions::default(), &AtomicBool::new(false))
        .expect("solves");
    assert!(s.x.is_empty() && s.objective == 0.0);
}
