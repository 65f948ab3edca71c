//! Gaussian-like smoothing of sampled curves, in time independent of the width (three box passes).

use glam::DVec3;

/// How a sampled signal continues past its ends, so smoothing does not bend or shrink it there.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Ends {
    /// The samples form a loop.
    Periodic,
    /// Mirrored about the end value (`2·x₀ − x₋ₖ`): a straight continuation, for positions.
    Odd,
}

/// Smooths `x` with three passes of a box of the width whose variance matches a Gaussian of `sigma` samples
/// (a close approximation of one; the three passes cost the same whatever the width).
pub fn smooth(x: &[DVec3], sigma: f64, ends: Ends) -> Vec<DVec3> {
    // Three boxes of width w have variance 3·(w² − 1)/12 = σ².
    let half = (((4.0 * sigma * sigma + 1.0).sqrt() - 1.0) / 2.0).round().max(0.0) as usize;
    let mut y = x.to_vec();
    if half == 0 || x.len() < 2 {
        return y;
    }
    for _ in 0..3 {
        y = box_pass(&y, half, ends);
    }
    y
}

/// One centred box average of half-width `half` (width `2·half + 1`).
fn box_pass(x: &[DVec3], half: usize, ends: Ends) -> Vec<DVec3> {
    let n = x.len() as i64;
    let h = half as i64;
    let at = |i: i64| -> DVec3 {
        match ends {
            Ends::Periodic => x[i.rem_euclid(n) as usize],
            Ends::Odd => {
                let (value, flips) = reflect(i, n);
                if flips != 0 {
                    let pivot = if flips < 0 { x[0] } else { x[n as usize - 1] };
                    2.0 * pivot - x[value as usize]
                } else {
                    x[value as usize]
                }
            }
        }
    };
    let mut prefix = Vec::with_capacity(x.len() + 2 * half + 1);
    let mut sum = DVec3::ZERO;
    prefix.push(sum);
    for i in -h..n + h {
        sum += at(i);
        prefix.push(sum);
    }
    let inv = 1.0 / (2 * half + 1) as f64;
    (0..x.len()).map(|i| (prefix[i + 2 * half + 1] - prefix[i]) * inv).collect()
}

/// The index `i` reflected into `0..n` about the ends (without repeating the end sample), and on which side it
/// was reflected: −1 before the start, +1 past the end, 0 inside.
fn reflect(i: i64, n: i64) -> (i64, i8) {
    if n == 1 {
        return (
            0,
            if i < 0 {
                -1
            } else if i > 0 {
                1
            } else {
                0
            },
        );
    }
    if i < 0 {
        let j = (-i).min(n - 1);
        (j, -1)
    } else if i >= n {
        let j = (2 * (n - 1) - i).max(0);
        (j, 1)
    } else {
        (i, 0)
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn keeps_lines_and_constants_and_spreads_like_a_gaussian() {
        let line: Vec<DVec3> = (0..50).map(|i| DVec3::new(i as f64, 2.0 * i as f64, 1.0)).collect();
        for (got, want) in smooth(&line, 4.0, Ends::Odd).iter().zip(&line) {
            assert!(got.distance(*want) < 1e-9, "odd ends keep a straight line straight: {got} vs {want}");
        }
        let flat = vec![DVec3::splat(3.0); 20];
        assert!(smooth(&flat, 3.0, Ends::Odd).iter().all(|p| p.distance(DVec3::splat(3.0)) < 1e-12));
        // An impulse in a loop: the mass is kept and the spread matches σ².
        let mut pulse = vec![DVec3::ZERO; 101];
        pulse[50] = DVec3::X;
        let s = smooth(&pulse, 5.0, Ends::Periodic);
        let mass: f64 = s.iter().map(|p| p.x).sum();
        let var: f64 = s.iter().enumerate().map(|(i, p)| p.x * (i as f64 - 50.0).powi(2)).sum();
        assert!((mass - 1.0).abs() < 1e-12);
        assert!((var.sqrt() - 5.0).abs() < 0.5, "σ ≈ 5, got {}", var.sqrt());
    }
}
