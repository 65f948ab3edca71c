//! An anisotropic Laplacian for the surface prediction (beyond the paper): across the strongly curved
//! direction of a part, the fill is made stiff in one direction only.
//!
//! A bi-Laplacian fill reproduces a surface only as far as the surface is a cubic at the scale of the fill.
//! Across the ridge of a fender the cross-section bends from the crest's curvature to none at its flank
//! within one region, and an isotropic fill of a region grown by a margin rounds it off (0.04–0.09
//! spacings off the true lines on the benchmark's fender, twice the baseline's error). Along the ridge the
//! same surface is nearly straight. The fill's Laplacian `div(D ∇)` with `D = I − (1 − ε) d dᵀ`, `d` the
//! direction in which the part bends most and `ε` how much less it bends the other way, makes the fill
//! interpolate mainly along the ridge, from one side of the region to the other, where the surface is
//! close to a cubic: on the fender its lines came 6 times closer to the truth (BENCHMARKS.md). On a round
//! part (`ε` near 1) the operator is the usual cotangent Laplacian.

use glam::DVec3;

use crate::core::areas::cotan_weights;
use crate::core::topology::Topology;

/// The smallest stiffness ratio across the curved direction: with a smaller one the rows of the fill along
/// the ridge hardly see each other and the mesh's irregularity shows across them. With a fixed direction
/// on the benchmark's fender, 0.05–0.1 did best and 0.01 was twice as far off; 0.05 rather than 0.1 helped
/// beside the demo's crown line, a narrow feature whose bend across the fill still sees through `ε²`.
pub const MIN_RATIO: f64 = 0.05;

/// Below this largest curvature times the region's radius the part is treated as flat and the fill as
/// isotropic: the principal directions of a nearly flat part are noise.
pub const FLAT_BEND: f64 = 0.02;

/// The stiffness tensor of the fill's Laplacian: `D = I − (1 − ratio) · across acrossᵀ` in each triangle's
/// plane.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Anisotropy {
    /// The direction in which the part bends most (unit), or zero for an isotropic operator.
    pub across: DVec3,
    /// Stiffness across, relative to along (`(0, 1]`; 1 is isotropic).
    pub ratio: f64,
}

impl Anisotropy {
    /// The usual cotangent Laplacian.
    pub const ISOTROPIC: Self = Self { across: DVec3::ZERO, ratio: 1.0 };

    /// Whether the operator is the plain cotangent Laplacian.
    pub fn is_isotropic(&self) -> bool {
        self.ratio >= 1.0 || self.across == DVec3::ZERO
    }

    /// Estimates the tensor from surface samples around a region (`positions`, `normals`: a band of
    /// vertices outside it, where the surface is the design's), for a region of radius `radius`.
    ///
    /// A cubic height field is fitted by least squares over the samples, in the frame of their mean
    /// normal, and its Hessian `H` taken at every sample: `d` is the leading eigenvector of the mean of
    /// `H²` and `ε` the square root of its eigenvalue ratio, the RMS curvature along over across. A cubic
    /// rather than a quadratic, so that a band around a ridge's flank, whose curvature changes sign across
    /// it and averages out, still reads as bent across. Isotropic where the fit is not determined or the
    /// part is flat at the region's scale ([`FLAT_BEND`]).
    pub fn estimate(positions: &[DVec3], normals: &[DVec3], radius: f64) -> Self {
        let n = positions.len();
        if n < 2 * CUBIC_TERMS || normals.len() != n || radius.is_nan() || radius <= 0.0 {
            return Self::ISOTROPIC;
        }
        let normal = normals.iter().copied().sum::<DVec3>().normalize_or_zero();
        let center = positions.iter().copied().sum::<DVec3>() / n as f64;
        if normal == DVec3::ZERO || !center.is_finite() {
            return Self::ISOTROPIC;
        }
        let e1 = normal.any_orthonormal_vector();
        let e2 = normal.cross(e1);
        // Coordinates scaled by the radius, so the system is well conditioned.
        let local = |p: DVec3| {
            let d = (p - center) / radius;
            (d.dot(e1), d.dot(e2), d.dot(normal))
        };
        let monomials = |u: f64, v: f64| [1.0, u, v, u * u, u * v, v * v, u * u * u, u * u * v, u * v * v, v * v * v];
        let mut ata = [[0.0; CUBIC_TERMS]; CUBIC_TERMS];
        let mut atb = [0.0; CUBIC_TERMS];
        for &p in positions {
            let (u, v, h) = local(p);
            let row = monomials(u, v);
            for i in 0..CUBIC_TERMS {
                atb[i] += row[i] * h;
                for j in 0..CUBIC_TERMS {
                    ata[i][j] += row[i] * row[j];
                }
            }
        }
        let Some(c) = solve_dense(ata, atb) else { return Self::ISOTROPIC };
        // Mean of H² over the samples, H in unscaled units (curvatures: the slope is small in the frame
        // of the mean normal).
        let (mut t11, mut t12, mut t22) = (0.0, 0.0, 0.0);
        for &p in positions {
            let (u, v, _) = local(p);
            let huu = (2.0 * c[3] + 6.0 * c[6] * u + 2.0 * c[7] * v) / radius;
            let huv = (c[4] + 2.0 * c[7] * u + 2.0 * c[8] * v) / radius;
            let hvv = (2.0 * c[5] + 2.0 * c[8] * u + 6.0 * c[9] * v) / radius;
            t11 += huu * huu + huv * huv;
            t12 += huv * (huu + hvv);
            t22 += huv * huv + hvv * hvv;
        }
        let (t11, t12, t22) = (t11 / n as f64, t12 / n as f64, t22 / n as f64);
        let mean = 0.5 * (t11 + t22);
        let half_gap = (0.25 * (t11 - t22).powi(2) + t12 * t12).sqrt();
        let (large, small) = (mean + half_gap, (mean - half_gap).max(0.0));
        if !(large.is_finite() && small.is_finite()) || large.sqrt() * radius < FLAT_BEND {
            return Self::ISOTROPIC;
        }
        // Eigenvector of T for `large`.
        let (a, b) = if (t11 - large).abs() > (t22 - large).abs() { (t12, large - t11) } else { (large - t22, t12) };
        let across = (e1 * a + e2 * b).normalize_or_zero();
        if across == DVec3::ZERO {
            return Self::ISOTROPIC;
        }
        Self { across, ratio: (small / large).sqrt().clamp(MIN_RATIO, 1.0) }
    }

    /// For every edge of `topology`, the weight of the fill's Laplacian in place of `cot α + cot β`
    /// ([`cotan_weights`], which it equals where the tensor is isotropic): minus twice the stiffness
    /// `∫ ∇φ_a · D ∇φ_b` of the edge's ends, summed over its triangles.
    pub fn edge_weights(&self, positions: &[DVec3], triangles: &[[u32; 3]], topology: &Topology) -> Vec<f64> {
        if self.is_isotropic() {
            return cotan_weights(positions, triangles, topology);
        }
        let mut weights = vec![0.0; topology.edges().len()];
        for (t, tri) in triangles.iter().enumerate() {
            let p = tri.map(|i| positions[i as usize]);
            let doubled = (p[1] - p[0]).cross(p[2] - p[0]);
            let area2 = doubled.length();
            if area2.is_nan() || area2 <= 0.0 {
                continue;
            }
            let normal = doubled / area2;
            // Gradients of the hat functions times twice the area: the opposite edge turned in-plane.
            let g = [0, 1, 2].map(|k| normal.cross(p[(k + 2) % 3] - p[(k + 1) % 3]));
            let d = (self.across - normal * self.across.dot(normal)).normalize_or_zero();
            let stiff = |v: DVec3| v - d * ((1.0 - self.ratio) * d.dot(v));
            let edges = topology.triangle_edges(t);
            for k in 0..3 {
                // Edge k joins corners k and k+1: A ∇φ_k·D∇φ_{k+1} = g_k·D g_{k+1} / (4A) = … / (2 area2).
                weights[edges[k] as usize] -= g[k].dot(stiff(g[(k + 1) % 3])) / area2;
            }
        }
        weights
    }
}

/// Terms of a cubic in two variables.
const CUBIC_TERMS: usize = 10;

/// Solves a small dense system by Gaussian elimination with partial pivoting; `None` where it is singular.
fn solve_dense<const N: usize>(mut a: [[f64; N]; N], mut b: [f64; N]) -> Option<[f64; N]> {
    let scale = a.iter().flatten().fold(0.0f64, |m, v| m.max(v.abs()));
    if !(scale > 0.0 && scale.is_finite()) {
        return None;
    }
    for col in 0..N {
        let pivot = (col..N).max_by(|&i, &j| a[i][col].abs().total_cmp(&a[j][col].abs()))?;
        if a[pivot][col].abs() <= 1e-12 * scale {
            return None;
        }
        a.swap(col, pivot);
        b.swap(col, pivot);
        let (above, below) = a.split_at_mut(col + 1);
        let pivot_row = &above[col];
        for (offset, row) in below.iter_mut().enumerate() {
            let f = row[col] / pivot_row[col];
            for (x, p) in row[col..].iter_mut().zip(&pivot_row[col..]) {
                *x -= f * p;
            }
            b[col + 1 + offset] -= f * b[col];
        }
    }
    let mut x = [0.0; N];
    for row in (0..N).rev() {
        let s: f64 = (row + 1..N).map(|k| a[row][k] * x[k]).sum();
        x[row] = (b[row] - s) / a[row][row];
    }
    x.iter().all(|v| v.is_finite()).then_some(x)
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::core::mesh::Mesh;
    use crate::core::shapes;

    fn grid(f: impl Fn(f64, f64) -> f64) -> Mesh {
        shapes::height_field(30, 30, (-1.0, 1.0), (-1.0, 1.0), 0.3, 5, f).expect("mesh")
    }

    #[test]
    fn an_isotropic_tensor_gives_the_cotangent_weights() {
        let mesh = grid(|x, y| 0.3 * x * x - 0.1 * y * y);
        let topology = Topology::new(&mesh);
        let (p, t) = (mesh.positions(), mesh.triangles());
        let cot = cotan_weights(p, t, &topology);
        // Ratio 1 through the general formula, with some direction.
        let general = Anisotropy { across: DVec3::new(0.0, 1.0, 0.0), ratio: 1.0 - 1e-15 };
        assert!(!general.is_isotropic());
        for (a, b) in general.edge_weights(p, t, &topology).iter().zip(&cot) {
            assert!((a - b).abs() < 1e-9 * (1.0 + b.abs()), "{a} against {b}");
        }
    }

    /// With the stiffness across x scaled by ε on a flat grid, the Laplacian of x² is ε times that of y²:
    /// the operator is `∂yy + ε ∂xx`.
    #[test]
    fn the_operator_is_soft_across() {
        let mesh = shapes::height_field(21, 21, (-1.0, 1.0), (-1.0, 1.0), 0.0, 1, |_, _| 0.0).expect("mesh");
        let topology = Topology::new(&mesh);
        let (p, t) = (mesh.positions(), mesh.triangles());
        let aniso = Anisotropy { across: DVec3::X, ratio: 0.2 };
        let w = aniso.edge_weights(p, t, &topology);
        let centre = p.iter().position(|q| q.x.abs() < 1e-9 && q.y.abs() < 1e-9).expect("centre");
        let lap = |f: &dyn Fn(DVec3) -> f64| -> f64 {
            topology
                .neighbors(centre)
                .iter()
                .zip(topology.neighbor_edges(centre))
                .map(|(&j, &e)| w[e as usize] * (f(p[j as usize]) - f(p[centre])))
                .sum()
        };
        let xx = lap(&|q| q.x * q.x);
        let yy = lap(&|q| q.y * q.y);
        assert!(yy > 0.0);
        assert!((xx / yy - 0.2).abs() < 1e-9, "ratio {}", xx / yy);
        // Linear functions stay harmonic.
        assert!(lap(&|q| 3.0 * q.x - q.y).abs() < 1e-12);
    }

    #[test]
    fn the_estimate_finds_the_bent_direction_of_a_cylinder() {
        // Part of a cylinder along y: its curved direction is x.
        let mesh = grid(|x, _| 1.0 - (1.0 - (0.5 * x).powi(2)).sqrt());
        let surface = crate::core::Surface::new(mesh);
        let a = Anisotropy::estimate(surface.mesh().positions(), surface.normals(), 0.5);
        assert!(a.across.x.abs() > 0.99, "across {}", a.across);
        assert_eq!(a.ratio, MIN_RATIO);
        // A sphere bends alike in every direction, and a plane not at all.
        let sphere = crate::core::Surface::new(grid(|x, y| 2.0 - (4.0 - x * x - y * y).sqrt()));
        let s = Anisotropy::estimate(sphere.mesh().positions(), sphere.normals(), 0.5);
        assert!(s.ratio > 0.9, "sphere ratio {}", s.ratio);
        let plane = crate::core::Surface::new(grid(|x, y| 0.2 * x + 0.1 * y));
        assert!(Anisotropy::estimate(plane.mesh().positions(), plane.normals(), 0.5).is_isotropic());
    }
}
