//! Optimized Geometric Hermite (OGH) curves (Yong & Cheng 2004): the target shape of a highlight line across
//! the region being faired (method.md §3).
//!
//! A highlight line leaves the irregular region at `Q0` and `Q1` with unit tangents `T0`, `T1`. Among all cubic
//! Hermite curves through those ends with those tangent *directions*, the OGH curve is the one whose tangent
//! *magnitudes* minimise the strain energy `∫₀¹ |H''(t)|² dt`. The fairing compares the faired line with the
//! curve re-parameterised by normalised arc length, so the curve carries a precomputed arc-length table that
//! makes [`Ogh::point_at_arc_fraction`] cheap enough to call for every node of every iteration.

use glam::DVec3;

/// Smallest tangent magnitude an [`Ogh`] curve uses, as a fraction of the chord length `|Q1 − Q0|`.
///
/// The unconstrained OGH magnitudes are zero or negative when a tangent points backwards relative to the chord
/// (the "tangent direction preserving" condition of Yong & Cheng fails): the curve would start or end by
/// running against its tangent, or stop dead in a cusp. Magnitudes are therefore kept at or above this floor,
/// which keeps `H'` non-zero at both ends, and [`Ogh::clamped`] tells the caller it happened.
pub const MIN_TANGENT_FRACTION: f64 = 0.1;

/// Why no OGH curve can be built from the given end conditions.
#[derive(Debug, Clone, Copy, PartialEq, Eq, thiserror::Error)]
pub enum OghError {
    /// An end point has a NaN or infinite coordinate.
    #[error("end point Q{end} has a coordinate that is not a finite number")]
    NonFiniteEndPoint {
        /// 0 for `Q0`, 1 for `Q1`.
        end: u8,
    },
    /// The end points are finite but so far apart that the chord `Q1 − Q0` or its length overflows.
    #[error("the chord Q1 − Q0 is too long to represent")]
    ChordOverflow,
    /// `Q0 == Q1`: there is no chord, so no direction of travel and no arc-length parameterisation.
    #[error("the end points Q0 and Q1 coincide")]
    CoincidentEndPoints,
    /// A tangent is the zero vector or has a NaN or infinite component, so it has no direction.
    #[error("tangent T{end} is the zero vector or not finite")]
    InvalidTangent {
        /// 0 for `T0`, 1 for `T1`.
        end: u8,
    },
}

/// Nodes and weights of 8-point Gauss–Legendre quadrature on [−1, 1] (positive half; the rule is symmetric).
const GL_NODES: [f64; 4] =
    [0.183_434_642_495_649_8, 0.525_532_409_916_329, 0.796_666_477_413_626_7, 0.960_289_856_497_536_3];
const GL_WEIGHTS: [f64; 4] =
    [0.362_683_783_378_362, 0.313_706_645_877_887_3, 0.222_381_034_453_374_5, 0.101_228_536_290_376_3];

/// Uniform pieces the arc-length table starts from, before adaptive refinement.
const INITIAL_PIECES: usize = 8;
/// Deepest bisection of an initial piece (width 1/8·2⁻³⁰ ≈ 1e-10 of the parameter range).
const MAX_DEPTH: u32 = 30;
/// Accepted quadrature discrepancy per piece, relative to the total length.
const PIECE_TOLERANCE: f64 = 1e-14;

/// Cumulative arc length at the breakpoints of a partition of `[0, 1]`, in units of the chord length.
///
/// Each piece's length is its 8-point Gauss–Legendre value; the partition is refined until halving a piece
/// changes its length by less than [`PIECE_TOLERANCE`] of the total, so lengths are accurate far beyond 1e-9.
#[derive(Debug, Clone, PartialEq)]
struct ArcLengthTable {
    /// Parameter breakpoints, `0 = t_0 < t_1 < … < t_n = 1`.
    breaks: Vec<f64>,
    /// `cum[i]`: arc length from `t = 0` to `breaks[i]`, chord-normalised; `cum[0] = 0`, non-decreasing.
    cum: Vec<f64>,
    /// `|H'|/|D|` at each breakpoint, for the inverse map's first guess.
    speeds: Vec<f64>,
}

/// The hodograph of the chord-normalised curve, `H'(t)/|Q1 − Q0| = c0 + c1·t + c2·t²`, which is all the
/// arc-length computations need; independent of the curve's position and scale.
#[derive(Debug, Clone, Copy, PartialEq)]
struct Hodograph {
    c0: DVec3,
    c1: DVec3,
    c2: DVec3,
}

impl Hodograph {
    /// `|H'(t)| / |Q1 − Q0|`.
    #[inline]
    fn speed(&self, t: f64) -> f64 {
        ((self.c2 * t + self.c1) * t + self.c0).length()
    }

    /// Chord-normalised arc length from `a` to `b` by 8-point Gauss–Legendre quadrature.
    #[inline]
    fn length(&self, a: f64, b: f64) -> f64 {
        let h = 0.5 * (b - a);
        let m = 0.5 * (a + b);
        let mut sum = 0.0;
        for (x, w) in GL_NODES.iter().zip(GL_WEIGHTS) {
            sum += w * (self.speed(m - h * x) + self.speed(m + h * x));
        }
        h * sum
    }

    /// Appends the accepted pieces of `[a, b]` (whose quadrature value is `whole`) as `(end, length)` pairs.
    fn refine(&self, a: f64, b: f64, whole: f64, depth: u32, tolerance: f64, out: &mut Vec<(f64, f64)>) {
        let m = 0.5 * (a + b);
        let (left, right) = (self.length(a, m), self.length(m, b));
        if depth >= MAX_DEPTH || (left + right - whole).abs() <= tolerance {
            out.push((b, whole));
        } else {
            self.refine(a, m, left, depth + 1, tolerance, out);
            self.refine(m, b, right, depth + 1, tolerance, out);
        }
    }

    fn table(&self) -> ArcLengthTable {
        let step = 1.0 / INITIAL_PIECES as f64;
        let ends: Vec<(f64, f64)> = (0..INITIAL_PIECES)
            .map(|i| {
                let (a, b) = (i as f64 * step, if i + 1 == INITIAL_PIECES { 1.0 } else { (i + 1) as f64 * step });
                (a, b)
            })
            .collect();
        let coarse: Vec<f64> = ends.iter().map(|&(a, b)| self.length(a, b)).collect();
        let tolerance = PIECE_TOLERANCE * coarse.iter().sum::<f64>();
        let mut pieces = Vec::new();
        for (&(a, b), &whole) in ends.iter().zip(&coarse) {
            self.refine(a, b, whole, 0, tolerance, &mut pieces);
        }
        let mut breaks = Vec::with_capacity(pieces.len() + 1);
        let mut cum = Vec::with_capacity(pieces.len() + 1);
        breaks.push(0.0);
        cum.push(0.0);
        let mut total = 0.0;
        for (end, len) in pieces {
            total += len;
            breaks.push(end);
            cum.push(total);
        }
        let speeds = breaks.iter().map(|&t| self.speed(t)).collect();
        ArcLengthTable { breaks, cum, speeds }
    }
}

/// An Optimized Geometric Hermite curve from `Q0` (tangent `T0`) to `Q1` (tangent `T1`), with its arc-length
/// table: the target shape of one highlight line run across the faired region.
///
/// `H(t) = (2t+1)(t−1)²·Q0 + (3−2t)t²·Q1 + (1−t)²t·a0·T0 + (t−1)t²·a1·T1`, `t ∈ [0, 1]`, so `H(0) = Q0`,
/// `H(1) = Q1`, `H'(0) = a0·T0` and `H'(1) = a1·T1`. The magnitudes `a0`, `a1` minimise `∫|H''|²` subject to
/// `a0, a1 ≥` [`MIN_TANGENT_FRACTION`]`·|Q1 − Q0|`; when that floor is not active they are Yong & Cheng's
/// closed form (method.md §3, eq. 5).
#[derive(Debug, Clone, PartialEq)]
pub struct Ogh {
    q0: DVec3,
    q1: DVec3,
    t0: DVec3,
    t1: DVec3,
    a0: f64,
    a1: f64,
    /// Unconstrained optimum, before the floor.
    optimal: (f64, f64),
    clamped: bool,
    /// `|Q1 − Q0|`.
    chord: f64,
    hodograph: Hodograph,
    arc: ArcLengthTable,
}

/// `v / |v|` without overflow or underflow in the length; `None` for a zero or non-finite vector.
fn unit(v: DVec3) -> Option<(DVec3, f64)> {
    if !v.is_finite() {
        return None;
    }
    let scale = v.abs().max_element();
    if scale == 0.0 {
        return None;
    }
    let w = v / scale;
    let len = w.length();
    Some((w / len, scale * len))
}

/// Strain energy `∫|H''|²` of the chord-normalised Hermite curve with magnitudes `(a0, a1)`, less the constant
/// `12` of the chord term; `d0 = D̂·T0`, `d1 = D̂·T1`, `c = T0·T1`.
fn energy(a0: f64, a1: f64, d0: f64, d1: f64, c: f64) -> f64 {
    4.0 * a0 * a0 + 4.0 * a1 * a1 + 4.0 * c * a0 * a1 - 12.0 * a0 * d0 - 12.0 * a1 * d1
}

impl Ogh {
    /// Builds the OGH curve from `q0` with tangent direction `t0` to `q1` with tangent direction `t1`.
    ///
    /// The tangents need not be unit vectors (they are normalised here) but must point along the direction of
    /// travel. When a tangent points backwards or nearly across the chord, its magnitude is raised to the
    /// floor [`MIN_TANGENT_FRACTION`]`·|q1 − q0|` and the other one re-optimised; [`Ogh::clamped`] reports it.
    /// The result depends continuously on the inputs either way.
    ///
    /// # Errors
    /// Non-finite end points or chord ([`OghError::NonFiniteEndPoint`], [`OghError::ChordOverflow`]),
    /// `q0 == q1` ([`OghError::CoincidentEndPoints`]), and zero or non-finite tangents
    /// ([`OghError::InvalidTangent`]).
    pub fn new(q0: DVec3, t0: DVec3, q1: DVec3, t1: DVec3) -> Result<Self, OghError> {
        if !q0.is_finite() {
            return Err(OghError::NonFiniteEndPoint { end: 0 });
        }
        if !q1.is_finite() {
            return Err(OghError::NonFiniteEndPoint { end: 1 });
        }
        let (t0, _) = unit(t0).ok_or(OghError::InvalidTangent { end: 0 })?;
        let (t1, _) = unit(t1).ok_or(OghError::InvalidTangent { end: 1 })?;
        let d = q1 - q0;
        if !d.is_finite() {
            return Err(OghError::ChordOverflow);
        }
        if d == DVec3::ZERO {
            return Err(OghError::CoincidentEndPoints);
        }
        let (dhat, chord) = unit(d).ok_or(OghError::ChordOverflow)?;
        if !chord.is_finite() {
            return Err(OghError::ChordOverflow);
        }

        // Everything below is in units of the chord, so it is exactly scale invariant.
        let d0 = dhat.dot(t0);
        let d1 = dhat.dot(t1);
        let c = t0.dot(t1).clamp(-1.0, 1.0);
        // Setting ∂E/∂a0 = ∂E/∂a1 = 0: 2a0 + c·a1 = 3·d0, c·a0 + 2a1 = 3·d1; det = 4 − c² ∈ [3, 4].
        let det = 4.0 - c * c;
        let a0_opt = (6.0 * d0 - 3.0 * c * d1) / det;
        let a1_opt = (6.0 * d1 - 3.0 * c * d0) / det;
        let floor = MIN_TANGENT_FRACTION;
        let (a0, a1, clamped) = if a0_opt >= floor && a1_opt >= floor {
            (a0_opt, a1_opt, false)
        } else {
            // The energy is strictly convex, so its minimum over {a0, a1 ≥ floor} lies on one of the two
            // boundary rays; on each ray it is the clamped one-dimensional optimum.
            let on_a0_floor = (floor, ((3.0 * d1 - c * floor) / 2.0).max(floor));
            let on_a1_floor = (((3.0 * d0 - c * floor) / 2.0).max(floor), floor);
            let e = |(x, y): (f64, f64)| energy(x, y, d0, d1, c);
            let best = if e(on_a0_floor) <= e(on_a1_floor) { on_a0_floor } else { on_a1_floor };
            (best.0, best.1, true)
        };

        let (m0, m1) = (a0 * t0, a1 * t1);
        // H'/|D| = (6t − 6t²)·D̂ + (3t² − 4t + 1)·m0 + (3t² − 2t)·m1 in powers of t.
        let hodograph =
            Hodograph { c0: m0, c1: 6.0 * dhat - 4.0 * m0 - 2.0 * m1, c2: -6.0 * dhat + 3.0 * m0 + 3.0 * m1 };
        let arc = hodograph.table();
        Ok(Ogh {
            q0,
            q1,
            t0,
            t1,
            a0: a0 * chord,
            a1: a1 * chord,
            optimal: (a0_opt * chord, a1_opt * chord),
            clamped,
            chord,
            hodograph,
            arc,
        })
    }

    /// `H(t)`. Exactly `Q0` at `t = 0` and exactly `Q1` at `t = 1`; outside `[0, 1]` the cubic is extrapolated.
    pub fn point(&self, t: f64) -> DVec3 {
        let s = 1.0 - t;
        let h00 = (2.0 * t + 1.0) * s * s;
        let h01 = (3.0 - 2.0 * t) * t * t;
        let h10 = s * s * t;
        let h11 = -s * t * t;
        h00 * self.q0 + h01 * self.q1 + (h10 * self.a0) * self.t0 + (h11 * self.a1) * self.t1
    }

    /// `H'(t)`: the velocity with respect to the Hermite parameter `t`. Exactly `a0·T0` at `t = 0` and
    /// `a1·T1` at `t = 1`.
    pub fn derivative(&self, t: f64) -> DVec3 {
        let d = self.q1 - self.q0;
        let g = 6.0 * t * (1.0 - t);
        let g0 = (3.0 * t - 1.0) * (t - 1.0);
        let g1 = (3.0 * t - 2.0) * t;
        g * d + (g0 * self.a0) * self.t0 + (g1 * self.a1) * self.t1
    }

    /// `H''(t)`, whose squared norm integrated over `[0, 1]` is the strain energy the OGH minimises.
    pub fn second_derivative(&self, t: f64) -> DVec3 {
        let d = self.q1 - self.q0;
        (6.0 - 12.0 * t) * d + ((6.0 * t - 4.0) * self.a0) * self.t0 + ((6.0 * t - 2.0) * self.a1) * self.t1
    }

    /// Arc length of the whole curve, `∫₀¹ |H'(t)| dt` (relative accuracy far better than 1e-9).
    pub fn length(&self) -> f64 {
        self.chord * self.total_normalised()
    }

    fn total_normalised(&self) -> f64 {
        self.arc.cum.last().copied().unwrap_or(0.0)
    }

    /// The Hermite parameter `t` at which the arc length from `Q0` is the fraction `c` of [`Ogh::length`]:
    /// the inverse of the normalised arc-length function. `c` is clamped to `[0, 1]`; `0 ↦ 0` and `1 ↦ 1`
    /// exactly; NaN gives NaN. Non-decreasing in `c` up to rounding.
    pub fn t_at_arc_fraction(&self, c: f64) -> f64 {
        if c.is_nan() {
            return f64::NAN;
        }
        if c <= 0.0 {
            return 0.0;
        }
        if c >= 1.0 {
            return 1.0;
        }
        let cum = &self.arc.cum;
        let pieces = cum.len().saturating_sub(1);
        if pieces == 0 {
            return c;
        }
        let target = c * self.total_normalised();
        // The piece i with cum[i] <= target < cum[i + 1].
        let i = cum.partition_point(|&s| s <= target).saturating_sub(1).min(pieces - 1);
        let (ta, tb) = (self.arc.breaks[i], self.arc.breaks[i + 1]);
        let want = target - cum[i];
        let piece = cum[i + 1] - cum[i];
        if piece <= 0.0 {
            return ta;
        }
        // First guess: the speed varies linearly across the piece, so s(ta + τ) ≈ v0·τ + k·τ²/2.
        let (v0, v1) = (self.arc.speeds[i], self.arc.speeds[i + 1]);
        let k = (v1 - v0) / (tb - ta);
        let disc = (v0 * v0 + 2.0 * k * want).max(0.0);
        let denominator = v0 + disc.sqrt();
        let guess = if denominator > 0.0 { ta + 2.0 * want / denominator } else { ta + (tb - ta) * (want / piece) };
        // Safeguarded Newton on s(t) − want inside the bracketing piece (s' = |H'|/|D|), stopping once the
        // residual, which is the arc-length error itself, is at rounding level.
        let tolerance = 1e-15 * self.total_normalised();
        let (mut lo, mut hi) = (ta, tb);
        let mut t = guess.clamp(ta, tb);
        let mut last_step = tb - ta;
        for _ in 0..100 {
            let g = self.hodograph.length(ta, t) - want;
            if g.abs() <= tolerance {
                return t;
            }
            if g < 0.0 {
                lo = t;
            } else {
                hi = t;
            }
            let speed = self.hodograph.speed(t);
            let newton = t - g / speed;
            let next = if speed > 0.0 && newton > lo && newton < hi && (newton - t).abs() <= 0.5 * last_step {
                newton
            } else {
                0.5 * (lo + hi)
            };
            let step = (next - t).abs();
            t = next;
            if step <= 1e-16 || hi - lo <= 1e-16 {
                break;
            }
            last_step = step.max(f64::MIN_POSITIVE);
        }
        t
    }

    /// `H̃(c)`: the point whose arc length from `Q0` is the fraction `c` of the curve's length (the curve
    /// re-parameterised by normalised arc length, which the fairing's difference term compares against).
    /// `c` is clamped to `[0, 1]`; `H̃(0) = Q0` and `H̃(1) = Q1` exactly.
    pub fn point_at_arc_fraction(&self, c: f64) -> DVec3 {
        self.point(self.t_at_arc_fraction(c))
    }

    /// The tangent magnitudes `(a0, a1)` the curve uses: `H'(0) = a0·T0`, `H'(1) = a1·T1`. Always at least
    /// [`MIN_TANGENT_FRACTION`]` · |Q1 − Q0|`.
    pub fn tangent_magnitudes(&self) -> (f64, f64) {
        (self.a0, self.a1)
    }

    /// Yong & Cheng's unconstrained optimal magnitudes, before the floor; either may be zero or negative.
    /// Equal to [`Ogh::tangent_magnitudes`] unless [`Ogh::clamped`].
    pub fn optimal_magnitudes(&self) -> (f64, f64) {
        self.optimal
    }

    /// Whether a tangent magnitude was raised to the floor [`MIN_TANGENT_FRACTION`]`·|Q1 − Q0|` because the
    /// unconstrained optimum was below it (a tangent pointing backwards, or nearly across the chord). The curve
    /// is then outside the conditions under which Yong & Cheng guarantee no loops, cusps or folds, and the
    /// fairing should report the line (`degenerate_tangents`).
    pub fn clamped(&self) -> bool {
        self.clamped
    }

    /// The end points `(Q0, Q1)`.
    pub fn end_points(&self) -> (DVec3, DVec3) {
        (self.q0, self.q1)
    }

    /// The unit end tangents `(T0, T1)`, normalised from the directions given to [`Ogh::new`].
    pub fn unit_tangents(&self) -> (DVec3, DVec3) {
        (self.t0, self.t1)
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    fn v(x: f64, y: f64, z: f64) -> DVec3 {
        DVec3::new(x, y, z)
    }

    #[test]
    fn gauss_legendre_rule_integrates_degree_15_exactly() {
        // Σ w = 2 on [−1, 1], and x^14 integrates to 2/15.
        let sum: f64 = 2.0 * GL_WEIGHTS.iter().sum::<f64>();
        assert!((sum - 2.0).abs() < 1e-15);
        let x14: f64 = 2.0 * GL_NODES.iter().zip(GL_WEIGHTS).map(|(x, w)| w * x.powi(14)).sum::<f64>();
        assert!((x14 - 2.0 / 15.0).abs() < 1e-15, "{x14}");
    }

    #[test]
    fn hodograph_matches_derivative() {
        let ogh = Ogh::new(v(0.0, 0.0, 0.0), v(1.0, 2.0, 0.5), v(3.0, 1.0, -1.0), v(0.5, -1.0, 1.0)).unwrap();
        for k in 0..=20 {
            let t = k as f64 / 20.0;
            let speed = ogh.derivative(t).length() / ogh.chord;
            assert!((ogh.hodograph.speed(t) - speed).abs() < 1e-14, "t = {t}");
        }
    }

    #[test]
    fn table_is_a_monotone_partition() {
        let ogh = Ogh::new(v(0.0, 0.0, 0.0), v(-1.0, 1.0, 0.0), v(1.0, 0.0, 0.0), v(-1.0, -1.0, 0.2)).unwrap();
        let ArcLengthTable { breaks, cum, .. } = &ogh.arc;
        assert_eq!(breaks.len(), cum.len());
        assert_eq!(breaks[0], 0.0);
        assert_eq!(*breaks.last().unwrap(), 1.0);
        assert!(breaks.windows(2).all(|w| w[0] < w[1]));
        assert!(cum.windows(2).all(|w| w[0] <= w[1]));
    }

    #[test]
    fn clamping_picks_the_constrained_minimum() {
        // Brute-force the constrained minimum of the energy on a grid and compare.
        let ogh = Ogh::new(v(0.0, 0.0, 0.0), v(-1.0, 0.3, 0.0), v(1.0, 0.0, 0.0), v(0.8, -0.6, 0.1)).unwrap();
        assert!(ogh.clamped());
        let (t0, t1) = ogh.unit_tangents();
        let dhat = v(1.0, 0.0, 0.0);
        let (d0, d1, c) = (dhat.dot(t0), dhat.dot(t1), t0.dot(t1));
        let (a0, a1) = ogh.tangent_magnitudes();
        let best = energy(a0, a1, d0, d1, c);
        for i in 0..400 {
            for j in 0..400 {
                let (x, y) = (MIN_TANGENT_FRACTION + i as f64 * 0.01, MIN_TANGENT_FRACTION + j as f64 * 0.01);
                assert!(energy(x, y, d0, d1, c) >= best - 1e-12, "({x}, {y}) beats ({a0}, {a1})");
            }
        }
    }
}
