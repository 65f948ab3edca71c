//! Optimized Geometric Hermite curves (method.md §3): interpolation, the closed-form magnitudes and their
//! optimality, arc-length accuracy against brute force, shape guarantees, scale invariance and error cases.

use glam::DVec3;
use proptest::prelude::*;
use sheen::core::fairing::ogh::{Ogh, OghError, MIN_TANGENT_FRACTION};

fn v(x: f64, y: f64, z: f64) -> DVec3 {
    DVec3::new(x, y, z)
}

/// Composite Simpson rule with `n` (even) intervals.
fn simpson(f: impl Fn(f64) -> f64, a: f64, b: f64, n: usize) -> f64 {
    let h = (b - a) / n as f64;
    let mut sum = f(a) + f(b);
    for i in 1..n {
        sum += if i % 2 == 1 { 4.0 } else { 2.0 } * f(a + i as f64 * h);
    }
    sum * h / 3.0
}

/// Brute-force arc length of `ogh` from `t = 0` to `t`, with composite Simpson on a grid of `n` intervals of
/// `[0, 1]` (fine Simpson on the last partial interval).
fn brute_arc(ogh: &Ogh, t: f64, n: usize) -> f64 {
    let speed = |s: f64| ogh.derivative(s).length();
    let whole = ((t * n as f64).floor() as usize) & !1; // an even number of grid intervals
    let t_whole = whole as f64 / n as f64;
    let mut s = if whole > 0 { simpson(speed, 0.0, t_whole, whole) } else { 0.0 };
    if t > t_whole {
        s += simpson(speed, t_whole, t, 64);
    }
    s
}

/// [`brute_arc`] with the grid refined until two grids agree to 1e-12 relative (or 5.12e6 intervals): the
/// integrand has a near-kink where a clamped curve almost stops, and coarse Simpson is poor there.
fn converged_arc(ogh: &Ogh, t: f64) -> f64 {
    let mut n = 20_000;
    let mut coarse = brute_arc(ogh, t, n);
    loop {
        n *= 4;
        let fine = brute_arc(ogh, t, n);
        if (fine - coarse).abs() <= 1e-12 * fine || n >= 5_120_000 {
            return fine;
        }
        coarse = fine;
    }
}

/// The Hermite curve's second derivative for arbitrary magnitudes, written out independently of the crate.
fn hermite_second(q0: DVec3, m0: DVec3, q1: DVec3, m1: DVec3, t: f64) -> DVec3 {
    (12.0 * t - 6.0) * q0 + (6.0 - 12.0 * t) * q1 + (6.0 * t - 4.0) * m0 + (6.0 * t - 2.0) * m1
}

/// Strain energy `∫|H''|²` by quadrature.
fn strain_energy(q0: DVec3, t0: DVec3, a0: f64, q1: DVec3, t1: DVec3, a1: f64) -> f64 {
    simpson(|t| hermite_second(q0, a0 * t0, q1, a1 * t1, t).length_squared(), 0.0, 1.0, 200)
}

/// Paper formula (eq. 5) for general, non-unit tangents; magnitudes multiply the given vectors.
fn paper_magnitudes(q0: DVec3, t0: DVec3, q1: DVec3, t1: DVec3) -> (f64, f64) {
    let d = q1 - q0;
    let (t00, t11, t01) = (t0.dot(t0), t1.dot(t1), t0.dot(t1));
    let a0 = (6.0 * d.dot(t0) * t11 - 3.0 * d.dot(t1) * t01) / (4.0 * t00 * t11 - t01 * t01);
    let a1 = (3.0 * d.dot(t0) * t01 - 6.0 * d.dot(t1) * t00) / (t01 * t01 - 4.0 * t00 * t11);
    (a0, a1)
}

/// Unit vector at `angle` from `axis`, rotated about `axis` by `azimuth`, for a unit `axis`.
fn cone(axis: DVec3, angle: f64, azimuth: f64) -> DVec3 {
    let u = axis.any_orthonormal_vector();
    let w = axis.cross(u);
    angle.cos() * axis + angle.sin() * (azimuth.cos() * u + azimuth.sin() * w)
}

fn arb_point() -> impl Strategy<Value = DVec3> {
    (-10.0..10.0f64, -10.0..10.0f64, -10.0..10.0f64).prop_map(|(x, y, z)| v(x, y, z))
}

fn arb_direction() -> impl Strategy<Value = DVec3> {
    (-1.0..1.0f64, 0.0..std::f64::consts::TAU).prop_map(|(z, phi)| {
        let r = (1.0 - z * z).sqrt();
        v(r * phi.cos(), r * phi.sin(), z)
    })
}

/// End points at least 0.1 apart and tangents within 60° of the chord, any azimuth: the well-behaved case.
fn arb_within_60() -> impl Strategy<Value = (DVec3, DVec3, DVec3, DVec3)> {
    (arb_point(), arb_direction(), 0.1..20.0f64, 0.0..60.0f64, 0.0..360.0f64, 0.0..60.0f64, 0.0..360.0f64).prop_map(
        |(q0, dir, len, th0, az0, th1, az1)| {
            let q1 = q0 + len * dir;
            (q0, cone(dir, th0.to_radians(), az0.to_radians()), q1, cone(dir, th1.to_radians(), az1.to_radians()))
        },
    )
}

/// Any end points at least 0.1 apart and arbitrary tangent directions, backwards ones included.
fn arb_any() -> impl Strategy<Value = (DVec3, DVec3, DVec3, DVec3)> {
    (arb_point(), arb_direction(), 0.1..20.0f64, arb_direction(), arb_direction())
        .prop_map(|(q0, dir, len, t0, t1)| (q0, t0, q0 + len * dir, t1))
}

/// Like [`arb_any`] but in the plane z = 0, where the velocity comes closest to vanishing.
fn arb_planar_any() -> impl Strategy<Value = (DVec3, DVec3, DVec3, DVec3)> {
    let angle = 0.0..std::f64::consts::TAU;
    (arb_point(), angle.clone(), 0.1..20.0f64, angle.clone(), angle).prop_map(|(q0, dir, len, a0, a1)| {
        let q0 = v(q0.x, q0.y, 0.0);
        let planar = |a: f64| v(a.cos(), a.sin(), 0.0);
        (q0, planar(a0), q0 + len * planar(dir), planar(a1))
    })
}

fn assert_close(a: DVec3, b: DVec3, tol: f64, what: &str) {
    assert!(a.distance(b) <= tol, "{what}: {a} vs {b} (distance {:e}, tolerance {tol:e})", a.distance(b));
}

#[test]
fn magnitudes_match_the_paper_formula_for_unnormalised_tangents() {
    let (q0, q1) = (v(0.3, -1.0, 2.0), v(2.5, 0.7, 1.1));
    let (t0, t1) = (v(2.0, 1.5, -0.4), v(0.3, -0.2, 0.1)); // not unit: the paper's T·T factors matter
    let ogh = Ogh::new(q0, t0, q1, t1).unwrap();
    assert!(!ogh.clamped());
    let (p0, p1) = paper_magnitudes(q0, t0, q1, t1);
    let (a0, a1) = ogh.tangent_magnitudes();
    // The paper's magnitudes multiply the given vectors; ours multiply the unit tangents.
    assert!((a0 - p0 * t0.length()).abs() <= 1e-14 * a0, "{a0} vs {}", p0 * t0.length());
    assert!((a1 - p1 * t1.length()).abs() <= 1e-14 * a1, "{a1} vs {}", p1 * t1.length());
    assert_eq!(ogh.optimal_magnitudes(), ogh.tangent_magnitudes());
    // With the (t − 1)t² basis and the paper's a1 the end velocity is +a1·T1.
    assert_close(ogh.derivative(1.0), p1 * t1, 1e-14, "H'(1)");
    assert_close(ogh.derivative(0.0), p0 * t0, 1e-14, "H'(0)");
}

#[test]
fn tangents_are_normalised() {
    let (q0, q1) = (v(0.0, 0.0, 0.0), v(1.0, 2.0, 0.0));
    let a = Ogh::new(q0, v(1.0, 0.0, 0.0), q1, v(0.0, 1.0, 1.0)).unwrap();
    let b = Ogh::new(q0, v(7.0, 0.0, 0.0), q1, v(0.0, 1e-3, 1e-3)).unwrap();
    assert_close(a.unit_tangents().0, b.unit_tangents().0, 1e-15, "T0");
    assert_close(a.unit_tangents().1, b.unit_tangents().1, 1e-15, "T1");
    assert!((a.unit_tangents().1.length() - 1.0).abs() < 1e-15);
    assert!((a.length() - b.length()).abs() < 1e-14);
    assert_eq!(a.end_points(), (q0, q1));
}

#[test]
fn straight_line_is_reproduced_with_uniform_arc_length() {
    let (q0, q1) = (v(1.0, -2.0, 0.5), v(4.0, 2.0, -0.7));
    let d = q1 - q0;
    for scale in [1.0, 3.0, 0.01] {
        let dir = scale * d / d.length();
        let ogh = Ogh::new(q0, dir, q1, dir).unwrap();
        assert!(!ogh.clamped());
        let (a0, a1) = ogh.tangent_magnitudes();
        assert!((a0 - d.length()).abs() < 1e-14 * d.length() && (a1 - d.length()).abs() < 1e-14 * d.length());
        assert!((ogh.length() - d.length()).abs() < 1e-14 * d.length(), "{}", ogh.length());
        for k in 0..=1000 {
            let c = k as f64 / 1000.0;
            assert_close(ogh.point(c), q0 + c * d, 1e-12 * d.length(), "point on the segment");
            assert_close(ogh.point_at_arc_fraction(c), q0 + c * d, 1e-12 * d.length(), "uniform arc length");
            assert!((ogh.t_at_arc_fraction(c) - c).abs() < 1e-12);
        }
    }
}

#[test]
fn circular_arcs_are_approximated_closely() {
    // For an arc of angle φ the OGH magnitude is 3r·sin φ/(2 + cos φ), slightly below the best circle
    // approximation 4r·tan(φ/4); the radial error grows like φ⁴. Measured errors: 15° 1.24e-5·r,
    // 30° 2.10e-4·r, 45° 1.15e-3·r, 90° 2.77e-2·r.
    let r = 2.5;
    let centre = v(1.0, 1.0, -3.0);
    for (deg, bound) in [(15.0f64, 1.5e-5), (30.0, 2.5e-4), (45.0, 1.3e-3), (90.0, 3.0e-2)] {
        let phi = deg.to_radians();
        let q0 = centre + v(r, 0.0, 0.0);
        let q1 = centre + r * v(phi.cos(), phi.sin(), 0.0);
        let ogh = Ogh::new(q0, v(0.0, 1.0, 0.0), q1, v(-phi.sin(), phi.cos(), 0.0)).unwrap();
        let expected = 3.0 * r * phi.sin() / (2.0 + phi.cos());
        let (a0, a1) = ogh.tangent_magnitudes();
        assert!((a0 - expected).abs() < 1e-13 && (a1 - expected).abs() < 1e-13, "{a0} {a1} vs {expected}");
        let mut worst: f64 = 0.0;
        for k in 0..=2000 {
            let p = ogh.point(k as f64 / 2000.0);
            worst = worst.max(((p - centre).length() - r).abs());
            assert!((p.z - centre.z).abs() < 1e-14, "stays in the plane");
        }
        assert!(worst < bound * r, "{deg}°: radial error {:e}·r", worst / r);
        // The arc length is close to the circle's, and the arc-length midpoint is on the bisector.
        assert!((ogh.length() - r * phi).abs() < 2.0 * bound * r * phi, "{deg}°: {} vs {}", ogh.length(), r * phi);
        let mid = ogh.point_at_arc_fraction(0.5) - centre;
        assert!((mid.normalize().dot(v((phi / 2.0).cos(), (phi / 2.0).sin(), 0.0)) - 1.0).abs() < 1e-13);
    }
}

#[test]
fn derivatives_match_finite_differences() {
    let ogh = Ogh::new(v(0.0, 0.0, 0.0), v(1.0, 2.0, 0.5), v(3.0, 1.0, -1.0), v(0.5, -1.0, 1.0)).unwrap();
    let h = 1e-5;
    for k in 0..=10 {
        let t = 0.05 + 0.09 * k as f64;
        let d = (ogh.point(t + h) - ogh.point(t - h)) / (2.0 * h);
        assert_close(ogh.derivative(t), d, 1e-8, "H'");
        let dd = (ogh.derivative(t + h) - ogh.derivative(t - h)) / (2.0 * h);
        assert_close(ogh.second_derivative(t), dd, 1e-8, "H''");
        let (q0, q1) = ogh.end_points();
        let (t0, t1) = ogh.unit_tangents();
        let (a0, a1) = ogh.tangent_magnitudes();
        assert_close(ogh.second_derivative(t), hermite_second(q0, a0 * t0, q1, a1 * t1, t), 1e-12, "H'' formula");
    }
}

#[test]
fn arc_length_matches_brute_force_in_3d() {
    // A non-planar case: a piece of a helix, with the helix's tangents.
    let helix = |s: f64| v(s.cos(), s.sin(), 0.4 * s);
    let helix_tangent = |s: f64| v(-s.sin(), s.cos(), 0.4);
    let (s0, s1) = (0.2, 0.9);
    let ogh = Ogh::new(helix(s0), helix_tangent(s0), helix(s1), helix_tangent(s1)).unwrap();
    assert!(!ogh.clamped());
    // Non-planar: H(½) is off the plane of Q0, Q1 and the chord-perpendicular in-plane direction.
    let (q0, q1) = ogh.end_points();
    let normal = (q1 - q0).cross(ogh.derivative(0.0)).normalize();
    assert!((ogh.point(0.5) - q0).dot(normal).abs() > 1e-3);
    // Close to the helix, also point by point at equal arc fractions (the helix has constant speed √1.16).
    let helix_len = (s1 - s0) * 1.16f64.sqrt();
    assert!((ogh.length() - helix_len).abs() < 5e-4 * helix_len, "{} vs {helix_len}", ogh.length());
    let worst = (0..=100)
        .map(|k| k as f64 / 100.0)
        .map(|c| ogh.point_at_arc_fraction(c).distance(helix(s0 + c * (s1 - s0))))
        .fold(0.0, f64::max);
    assert!(worst < 1e-3, "{worst:e}");
    let n = 200_000;
    let reference = brute_arc(&ogh, 1.0, n);
    assert!((ogh.length() - reference).abs() <= 1e-12 * reference, "{} vs {reference}", ogh.length());
    for k in 1..20 {
        let c = k as f64 / 20.0;
        let t = ogh.t_at_arc_fraction(c);
        let s = brute_arc(&ogh, t, n) / reference;
        assert!((s - c).abs() <= 1e-12, "c = {c}: s(t)/L = {s}");
    }
}

#[test]
fn backward_tangent_is_clamped_and_reported() {
    let (q0, q1) = (v(0.0, 0.0, 0.0), v(2.0, 0.0, 0.0));
    // T0 points back against the chord: the unconstrained a0 is negative.
    let ogh = Ogh::new(q0, v(-1.0, 0.5, 0.0), q1, v(1.0, -0.2, 0.0)).unwrap();
    assert!(ogh.clamped());
    let (o0, _) = ogh.optimal_magnitudes();
    assert!(o0 < 0.0);
    let (a0, a1) = ogh.tangent_magnitudes();
    let floor = MIN_TANGENT_FRACTION * 2.0;
    assert!(a0 >= floor * (1.0 - 1e-15) && a1 >= floor * (1.0 - 1e-15), "{a0} {a1}");
    // The end velocities still point along the given tangents.
    let (t0, t1) = ogh.unit_tangents();
    assert!(ogh.derivative(0.0).normalize().dot(t0) > 1.0 - 1e-14);
    assert!(ogh.derivative(1.0).normalize().dot(t1) > 1.0 - 1e-14);
    // The constrained minimum: no feasible perturbation lowers the energy.
    let e = |x: f64, y: f64| strain_energy(q0, t0, x, q1, t1, y);
    let best = e(a0, a1);
    for (dx, dy) in [(1e-3, 0.0), (0.0, 1e-3), (0.0, -1e-3), (1e-3, 1e-3), (1e-3, -1e-3)] {
        if a0 + dx >= floor && a1 + dy >= floor {
            assert!(e(a0 + dx, a1 + dy) > best, "({dx}, {dy})");
        }
    }
    // The arc-length machinery still works.
    let reference = brute_arc(&ogh, 1.0, 200_000);
    assert!((ogh.length() - reference).abs() <= 1e-10 * reference);
    assert_eq!(ogh.point_at_arc_fraction(0.0), q0);
    assert_eq!(ogh.point_at_arc_fraction(1.0), q1);
}

#[test]
fn near_cusp_of_a_clamped_curve_is_integrated_accurately() {
    // Both tangents point backwards; with both magnitudes on the floor the curve almost stops near t = 0.984
    // (speed 5e-5 of the chord), where coarse quadrature goes wrong (a proptest-found case).
    let q1 = v(-0.08372712796539404, -0.05467877140780079, 0.0);
    let t0 = v(-0.20654494772779491, 0.9784371132413787, 0.0);
    let t1 = v(0.8199159309073932, 0.5724839440929875, 0.0);
    let ogh = Ogh::new(DVec3::ZERO, t0, q1, t1).unwrap();
    assert!(ogh.clamped());
    let chord = q1.length();
    let (a0, a1) = ogh.tangent_magnitudes();
    assert!((a0 - MIN_TANGENT_FRACTION * chord).abs() < 1e-15 && (a1 - MIN_TANGENT_FRACTION * chord).abs() < 1e-15);
    let min_speed = (0..=100_000).map(|k| ogh.derivative(k as f64 / 1e5).length()).fold(f64::INFINITY, f64::min);
    assert!(min_speed < 1e-4 * chord);
    // Composite Simpson with 2·10⁶ intervals: 0.100418372764235.
    let reference = brute_arc(&ogh, 1.0, 2_000_000);
    assert!((ogh.length() - reference).abs() <= 1e-12 * reference, "{} vs {reference}", ogh.length());
    for c in [0.5, 0.97, 0.99, 0.999] {
        let s = brute_arc(&ogh, ogh.t_at_arc_fraction(c), 2_000_000) / reference;
        assert!((s - c).abs() <= 1e-11, "c = {c}: s/L = {s}");
    }
}

#[test]
fn clamping_is_continuous() {
    // Rotate T1 through the angle where the optimal a1 crosses the floor: magnitudes change continuously.
    let (q0, q1) = (v(0.0, 0.0, 0.0), v(1.0, 0.0, 0.0));
    let at = |deg: f64| {
        let a = deg.to_radians();
        Ogh::new(q0, v(1.0, 0.0, 0.0), q1, v(a.cos(), a.sin(), 0.0)).unwrap()
    };
    let mut previous = at(80.0);
    let mut saw_clamp = false;
    for k in 1..=2000 {
        let next = at(80.0 + 20.0 * k as f64 / 2000.0);
        let (p, n) = (previous.tangent_magnitudes(), next.tangent_magnitudes());
        assert!((p.0 - n.0).abs() < 1e-2 && (p.1 - n.1).abs() < 1e-2, "jump at step {k}: {p:?} -> {n:?}");
        saw_clamp |= next.clamped();
        previous = next;
    }
    assert!(saw_clamp && !at(80.0).clamped());
}

#[test]
fn errors_are_reported_not_panicked() {
    let (p, q, t) = (v(0.0, 0.0, 0.0), v(1.0, 0.0, 0.0), v(1.0, 0.0, 0.0));
    assert_eq!(Ogh::new(v(f64::NAN, 0.0, 0.0), t, q, t).unwrap_err(), OghError::NonFiniteEndPoint { end: 0 });
    assert_eq!(Ogh::new(p, t, v(0.0, f64::INFINITY, 0.0), t).unwrap_err(), OghError::NonFiniteEndPoint { end: 1 });
    assert_eq!(Ogh::new(p, DVec3::ZERO, q, t).unwrap_err(), OghError::InvalidTangent { end: 0 });
    assert_eq!(Ogh::new(p, t, q, v(0.0, f64::NAN, 1.0)).unwrap_err(), OghError::InvalidTangent { end: 1 });
    assert_eq!(Ogh::new(p, v(f64::NEG_INFINITY, 0.0, 0.0), q, t).unwrap_err(), OghError::InvalidTangent { end: 0 });
    assert_eq!(Ogh::new(q, t, q, t).unwrap_err(), OghError::CoincidentEndPoints);
    let big = v(f64::MAX, 0.0, 0.0);
    assert_eq!(Ogh::new(-big, t, big, t).unwrap_err(), OghError::ChordOverflow);
    assert!(!OghError::CoincidentEndPoints.to_string().is_empty());
    // Extreme but valid magnitudes work: huge and subnormal tangents, tiny and huge chords.
    let ogh = Ogh::new(p, v(1e300, 1e300, 0.0), q, v(1e-310, -1e-310, 0.0)).unwrap();
    assert!(ogh.length().is_finite() && ogh.length() > 1.0);
    for len in [1e-300, 1e300] {
        let ogh = Ogh::new(p, v(1.0, 1.0, 0.0), len * q, v(1.0, -1.0, 0.0)).unwrap();
        let rel = ogh.length() / len;
        assert!(rel.is_finite() && rel > 1.0 && rel < 1.5, "{len}: {rel}");
        assert!((ogh.t_at_arc_fraction(0.5) - 0.5).abs() < 1e-12);
    }
}

#[test]
fn arc_fraction_clamps_and_hits_the_ends_exactly() {
    let (q0, q1) = (v(0.1, 0.2, 0.3), v(-1.0, 2.0, 0.5));
    let ogh = Ogh::new(q0, v(0.0, 1.0, 0.0), q1, v(-1.0, 0.0, 0.2)).unwrap();
    assert_eq!(ogh.t_at_arc_fraction(0.0), 0.0);
    assert_eq!(ogh.t_at_arc_fraction(1.0), 1.0);
    assert_eq!(ogh.t_at_arc_fraction(-3.0), 0.0);
    assert_eq!(ogh.t_at_arc_fraction(7.0), 1.0);
    assert!(ogh.t_at_arc_fraction(f64::NAN).is_nan());
    assert_eq!(ogh.point(0.0), q0);
    assert_eq!(ogh.point(1.0), q1);
    assert_eq!(ogh.point_at_arc_fraction(0.0), q0);
    assert_eq!(ogh.point_at_arc_fraction(1.0), q1);
    // Tiny fractions land near the ends, not on a wrong piece.
    let t = ogh.t_at_arc_fraction(1e-12);
    assert!(t > 0.0 && t < 1e-10, "{t}");
    let t = ogh.t_at_arc_fraction(1.0 - 1e-12);
    assert!(t < 1.0 && t > 1.0 - 1e-10, "{t}");
}

#[test]
fn scaling_scales_everything_and_keeps_arc_fractions() {
    let (q0, t0, q1, t1) = (v(0.3, -0.2, 1.0), v(1.0, 0.8, -0.1), v(1.7, 0.4, 0.6), v(0.9, -0.7, 0.3));
    let small = Ogh::new(q0, t0, q1, t1).unwrap();
    let shift = v(5.0, -7.0, 11.0);
    let big = Ogh::new(1000.0 * q0 + shift, t0, 1000.0 * q1 + shift, t1).unwrap();
    let ((s0, s1), (b0, b1)) = (small.tangent_magnitudes(), big.tangent_magnitudes());
    assert!((b0 - 1000.0 * s0).abs() < 1e-12 * b0 && (b1 - 1000.0 * s1).abs() < 1e-12 * b1);
    assert!((big.length() - 1000.0 * small.length()).abs() < 1e-12 * big.length());
    for k in 0..=100 {
        let c = k as f64 / 100.0;
        assert!((big.t_at_arc_fraction(c) - small.t_at_arc_fraction(c)).abs() < 1e-13, "c = {c}");
        let expected = 1000.0 * small.point_at_arc_fraction(c) + shift;
        assert_close(big.point_at_arc_fraction(c), expected, 1e-11 * 1000.0, "scaled point");
    }
}

proptest! {
    #![proptest_config(ProptestConfig::with_cases(64))]

    /// Exact interpolation and positive end velocities along the tangents.
    #[test]
    fn interpolates_ends_and_tangents((q0, t0, q1, t1) in arb_any()) {
        let ogh = Ogh::new(q0, t0, q1, t1).unwrap();
        prop_assert_eq!(ogh.point(0.0), q0);
        prop_assert_eq!(ogh.point(1.0), q1);
        let (a0, a1) = ogh.tangent_magnitudes();
        let chord = (q1 - q0).length();
        prop_assert!(a0 >= MIN_TANGENT_FRACTION * chord * (1.0 - 1e-12));
        prop_assert!(a1 >= MIN_TANGENT_FRACTION * chord * (1.0 - 1e-12));
        prop_assert!(ogh.derivative(0.0).normalize().dot(t0) > 1.0 - 1e-12);
        prop_assert!(ogh.derivative(1.0).normalize().dot(t1) > 1.0 - 1e-12);
        prop_assert!((ogh.derivative(0.0) - a0 * t0).length() <= 1e-14 * a0);
        prop_assert!((ogh.derivative(1.0) - a1 * t1).length() <= 1e-14 * a1);
        if !ogh.clamped() {
            prop_assert_eq!(ogh.optimal_magnitudes(), ogh.tangent_magnitudes());
        }
    }

    /// The closed-form magnitudes minimise the strain energy: it is stationary there and rises under any
    /// perturbation.
    #[test]
    fn magnitudes_minimise_strain_energy((q0, t0, q1, t1) in arb_within_60()) {
        let ogh = Ogh::new(q0, t0, q1, t1).unwrap();
        prop_assert!(!ogh.clamped());
        let (a0, a1) = ogh.tangent_magnitudes();
        let chord = (q1 - q0).length();
        let e = |x: f64, y: f64| strain_energy(q0, t0, x, q1, t1, y);
        let best = e(a0, a1);
        let d = 1e-3 * chord;
        // Stationary: central differences of the energy vanish (relative to the energy's natural scale).
        let g0 = (e(a0 + d, a1) - e(a0 - d, a1)) / (2.0 * d);
        let g1 = (e(a0, a1 + d) - e(a0, a1 - d)) / (2.0 * d);
        prop_assert!(g0.abs() < 1e-9 * chord && g1.abs() < 1e-9 * chord, "gradient {} {}", g0, g1);
        for (dx, dy) in [(1.0, 0.0), (-1.0, 0.0), (0.0, 1.0), (0.0, -1.0), (1.0, 1.0), (1.0, -1.0), (-1.0, 1.0)] {
            prop_assert!(e(a0 + dx * d, a1 + dy * d) > best);
        }
    }

    /// Within 60° of the chord (any azimuth, so also non-planar) the curve is a graph over its chord: the
    /// velocity's chord component stays positive, so there is no loop, cusp or fold.
    #[test]
    fn no_loops_or_cusps_within_60_degrees((q0, t0, q1, t1) in arb_within_60()) {
        let ogh = Ogh::new(q0, t0, q1, t1).unwrap();
        prop_assert!(!ogh.clamped());
        let d = q1 - q0;
        let dhat = d / d.length();
        for k in 0..=2000 {
            let t = k as f64 / 2000.0;
            let along = ogh.derivative(t).dot(dhat) / d.length();
            prop_assert!(along > 0.1, "t = {}: H'·D̂/|D| = {}", t, along);
        }
    }

    /// Planar C-shaped case with comparable angles (ratio ≤ 2, both in [1°, 60°]): the curvature keeps its sign.
    /// (With very unequal angles a C-shape needs an inflection: starting along the chord and ending at an angle
    /// forces an S-bend, whatever the magnitudes.)
    #[test]
    fn planar_c_shape_has_no_inflection(th0 in 1.0..60.0f64, ratio in 0.5..2.0f64, rot in 0.0..360.0f64, len in 0.1..10.0f64) {
        let th1 = (th0 * ratio).clamp(1.0, 60.0);
        let (a, b, r) = (th0.to_radians(), th1.to_radians(), rot.to_radians());
        let turn = |x: DVec3| v(x.x * r.cos() - x.y * r.sin(), x.x * r.sin() + x.y * r.cos(), 0.0);
        let q1 = turn(v(len, 0.0, 0.0));
        let ogh = Ogh::new(DVec3::ZERO, turn(v(a.cos(), a.sin(), 0.0)), q1, turn(v(b.cos(), -b.sin(), 0.0))).unwrap();
        for k in 0..=1000 {
            let t = k as f64 / 1000.0;
            let k_num = ogh.derivative(t).cross(ogh.second_derivative(t)).z;
            prop_assert!(k_num < 0.0, "t = {}: curvature numerator {}", t, k_num);
        }
    }

    /// Length and inverse arc-length map against brute force, for arbitrary (also clamped) tangents; the map is
    /// monotone and ends at 0 and 1.
    #[test]
    fn arc_length_accurate_and_monotone((q0, t0, q1, t1) in prop_oneof![arb_any(), arb_planar_any()]) {
        let ogh = Ogh::new(q0, t0, q1, t1).unwrap();
        let reference = converged_arc(&ogh, 1.0);
        prop_assert!((ogh.length() - reference).abs() <= 1e-9 * reference, "{} vs {}", ogh.length(), reference);
        prop_assert!(ogh.length() >= (q1 - q0).length() * (1.0 - 1e-12));
        prop_assert_eq!(ogh.t_at_arc_fraction(0.0), 0.0);
        prop_assert_eq!(ogh.t_at_arc_fraction(1.0), 1.0);
        let mut previous = 0.0;
        for k in 1..=1000 {
            let t = ogh.t_at_arc_fraction(k as f64 / 1000.0);
            prop_assert!(t >= previous, "not monotone at c = {}", k as f64 / 1000.0);
            previous = t;
        }
        for k in 1..10 {
            let c = k as f64 / 10.0;
            let s = converged_arc(&ogh, ogh.t_at_arc_fraction(c)) / reference;
            prop_assert!((s - c).abs() <= 1e-9, "c = {}: s/L = {}", c, s);
        }
    }
}
