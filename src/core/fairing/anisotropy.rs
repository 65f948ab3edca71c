//! An anisotropic Laplacian for the surface prediction (beyond the paper): where a part bends much more
//! one way than the other, the fill is soft across the bend and interpolates along it.
//!
//! A bi-Laplacian fill reproduces a surface only as far as the surface is a cubic at the scale of the fill.
//! Across the ridge of a fender the cross-section bends from the crest's curvature to none at its flank
//! within one region, and an isotropic fill of a region grown by a margin rounds it off (0.04–0.09
//! spacings off the true lines on the benchmark's fender, twice the baseline's error). Along the ridge the
//! same surface is nearly straight. The fill's Laplacian `div(D ∇)`, with `D` equal to 1 along the ridge
//! and to `ε` across it (`ε` the RMS curvature along over across), makes the fill interpolate mainly along
//! the ridge, from one side of the region to the other, where the surface is close to a cubic: on the
//! fender its lines came 6 times closer to the truth (BENCHMARKS.md). On a round part (`ε` near 1) the
//! operator is the usual cotangent Laplacian.

use glam::DVec3;

use crate::core::dense::solve_dense;
use crate::core::mesh::areas::{cotan_weights, MAX_COT};
use crate::core::mesh::topology::Topology;

/// The smallest stiffness ratio across the curved direction: with a smaller one the rows of the fill along
/// the ridge hardly see each other and the mesh's irregularity shows across them. With a fixed direction
/// on the benchmark's fender, 0.05–0.1 did best and 0.01 was twice as far off; 0.05 rather than 0.1 helped
/// beside the demo's crown line, a narrow feature whose bend across the fill still sees through `ε²`.
pub const MIN_RATIO: f64 = 0.05;

/// Below this largest curvature times the region's radius the part is treated as flat and the fill as
/// isotropic: the principal directions of a nearly flat part are noise.
pub const FLAT_BEND: f64 = 0.02;

/// Fewest samples for [`Anisotropy::estimate`]: twice the cubic's terms.
const MIN_SAMPLES: usize = 2 * CUBIC_TERMS;

/// The stiffness tensor of the fill's Laplacian, in each triangle's plane: 1 along `along` (projected into
/// the plane) and `ratio` across it. Projecting the direction along the bend, not the one across it, keeps
/// it well defined where a triangle's normal turns towards the across direction.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Anisotropy {
    along: DVec3,
    ratio: f64,
}

impl Anisotropy {
    /// The usual cotangent Laplacian.
    pub const ISOTROPIC: Self = Self { along: DVec3::ZERO, ratio: 1.0 };

    /// A tensor stiff along `along` and `ratio` times as stiff across it. Isotropic where `along` has no
    /// direction or `ratio` is not in `(0, 1)`; `ratio` is kept at [`MIN_RATIO`] or more, which keeps the
    /// fill's system positive definite and well conditioned.
    pub fn new(along: DVec3, ratio: f64) -> Self {
        let along = along.normalize_or_zero();
        if along == DVec3::ZERO || ratio.is_nan() || ratio >= 1.0 {
            return Self::ISOTROPIC;
        }
        Self { along, ratio: ratio.max(MIN_RATIO) }
    }

    /// The direction the fill interpolates along (unit; zero where isotropic).
    pub fn along(&self) -> DVec3 {
        self.along
    }

    /// Stiffness across, relative to along (`(0, 1]`; 1 is isotropic).
    pub fn ratio(&self) -> f64 {
        self.ratio
    }

    /// Whether the operator is the plain cotangent Laplacian.
    pub fn is_isotropic(&self) -> bool {
        self.ratio >= 1.0 || self.along == DVec3::ZERO
    }

    /// Estimates the tensor from surface samples around a region (`positions`, `normals`: a band of
    /// vertices outside it, where the surface is the design's), for a region of radius `radius`.
    ///
    /// A cubic height field is fitted by least squares over the samples, in the frame of their mean
    /// normal, to the samples' heights and to their slopes (from the normals), and its Hessian `H` taken
    /// at every sample: the direction across the bend is the leading eigenvector of the mean of `H²`, and
    /// the ratio the square root of its eigenvalue ratio, the RMS curvature along over across. A cubic
    /// rather than a quadratic, so that a band around a ridge's flank, whose curvature changes sign across
    /// it and averages out, still reads as bent across. Isotropic where the fit is not determined or the
    /// part is flat at the region's scale ([`FLAT_BEND`]): fewer than [`MIN_SAMPLES`] samples, samples on
    /// a line, or normals too far apart for a height field.
    pub fn estimate(positions: &[DVec3], normals: &[DVec3], radius: f64) -> Self {
        let n = positions.len();
        if n < MIN_SAMPLES || normals.len() != n || !radius.is_finite() || radius <= 0.0 {
            return Self::ISOTROPIC;
        }
        let normal_sum = normals.iter().copied().sum::<DVec3>();
        let normal = normal_sum.normalize_or_zero();
        let center = positions.iter().copied().sum::<DVec3>() / n as f64;
        // Normals that half cancel (a thin tube, a band across a sharp crease) leave no height field.
        if normal == DVec3::ZERO || normal_sum.length() < 0.5 * n as f64 || !center.is_finite() {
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
        // Their derivatives in u and in v.
        let by_u = |u: f64, v: f64| [0.0, 1.0, 0.0, 2.0 * u, v, 0.0, 3.0 * u * u, 2.0 * u * v, v * v, 0.0];
        let by_v = |u: f64, v: f64| [0.0, 0.0, 1.0, 0.0, u, 2.0 * v, 0.0, u * u, 2.0 * u * v, 3.0 * v * v];
        let mut ata = [[0.0; CUBIC_TERMS]; CUBIC_TERMS];
        let mut atb = [0.0; CUBIC_TERMS];
        let mut add = |row: [f64; CUBIC_TERMS], value: f64| {
            for i in 0..CUBIC_TERMS {
                atb[i] += row[i] * value;
                for j in 0..CUBIC_TERMS {
                    ata[i][j] += row[i] * row[j];
                }
            }
        };
        // Heights and slopes (from the normals) both: on a band that is a thin ring the heights alone
        // cannot tell a constant from a bowl, since u² + v² is constant along a circle; the slopes can.
        for (&p, &vertex_normal) in positions.iter().zip(normals) {
            let (u, v, h) = local(p);
            add(monomials(u, v), h);
            let up = vertex_normal.dot(normal);
            if up > 0.2 {
                add(by_u(u, v), -vertex_normal.dot(e1) / up);
                add(by_v(u, v), -vertex_normal.dot(e2) / up);
            }
        }
        // The samples must spread in both directions of the plane (not a strip or a line): the (u, v)
        // second moments are ata's rows 3–5 in column 0.
        let (mu, mv) = (ata[0][1] / ata[0][0], ata[0][2] / ata[0][0]);
        let (cuu, cuv, cvv) =
            (ata[0][3] / ata[0][0] - mu * mu, ata[0][4] / ata[0][0] - mu * mv, ata[0][5] / ata[0][0] - mv * mv);
        let spread_gap = (0.25 * (cuu - cvv).powi(2) + cuv * cuv).sqrt();
        let (wide, narrow) = (0.5 * (cuu + cvv) + spread_gap, 0.5 * (cuu + cvv) - spread_gap);
        if !(narrow.is_finite() && narrow > 0.01 * wide) {
            return Self::ISOTROPIC;
        }
        let scale = ata.iter().flatten().fold(0.0f64, |m, v| m.max(v.abs()));
        let Some(c) = solve_dense(ata, atb, 1e-12 * scale).filter(|c| c.iter().all(|v| v.is_finite())) else {
            return Self::ISOTROPIC;
        };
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
        Self::new(normal.cross(across), (small / large).sqrt())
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
            if !area2.is_finite() || area2 <= 0.0 {
                continue;
            }
            let normal = doubled / area2;
            // Gradients of the hat functions times twice the area: the opposite edge turned in-plane.
            let g = [0, 1, 2].map(|k| normal.cross(p[(k + 2) % 3] - p[(k + 1) % 3]));
            let a = (self.along - normal * self.along.dot(normal)).normalize_or_zero();
            // D v = ratio v + (1 − ratio) a (a·v) for v in the plane; with no direction in the plane, D = I.
            let stiff =
                |v: DVec3| if a == DVec3::ZERO { v } else { v * self.ratio + a * ((1.0 - self.ratio) * a.dot(v)) };
            let edges = topology.triangle_edges(t);
            for k in 0..3 {
                // Edge k joins corners k and k+1: A ∇φ_k·D∇φ_{k+1} = g_k·D g_{k+1} / (4A) = … / (2 area2).
                // Each term is clamped like the cotangents of `cotan_weights`, against slivers.
                let term = -g[k].dot(stiff(g[(k + 1) % 3])) / area2;
                weights[edges[k] as usize] += term.clamp(-MAX_COT, MAX_COT);
            }
        }
        weights
    }
}

/// Terms of a cubic in two variables.
const CUBIC_TERMS: usize = 10;

#[cfg(test)]
mod tests {
    use super::*;
    use crate::core::mesh::Mesh;
    use crate::core::testing::shapes;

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
        let general = Anisotropy::new(DVec3::new(1.0, 0.0, 0.0), 1.0 - 1e-12);
        assert!(!general.is_isotropic());
        for (a, b) in general.edge_weights(p, t, &topology).iter().zip(&cot) {
            assert!((a - b).abs() < 1e-9 * (1.0 + b.abs()), "{a} against {b}");
        }
    }

    /// Along y with the stiffness across (x) scaled by ε, on a flat grid, the Laplacian of x² is ε times
    /// that of y²: the operator is `∂yy + ε ∂xx`.
    #[test]
    fn the_operator_is_soft_across() {
        let mesh = shapes::height_field(21, 21, (-1.0, 1.0), (-1.0, 1.0), 0.0, 1, |_, _| 0.0).expect("mesh");
        let topology = Topology::new(&mesh);
        let (p, t) = (mesh.positions(), mesh.triangles());
        let aniso = Anisotropy::new(DVec3::Y, 0.2);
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

    /// The samples of a band around a region, as the prediction takes them: the vertices between two
    /// radii of `center` in the xy plane.
    fn band(surface: &crate::core::Surface, center: (f64, f64), inner: f64, outer: f64) -> (Vec<DVec3>, Vec<DVec3>) {
        let p = surface.mesh().positions();
        (0..p.len())
            .filter(|&v| (inner..outer).contains(&((p[v].x - center.0).hypot(p[v].y - center.1))))
            .map(|v| (p[v], surface.normals()[v]))
            .unzip()
    }

    #[test]
    fn the_estimate_finds_the_bent_direction_of_a_cylinder() {
        // Part of a cylinder along y: it interpolates along y, as soft across as allowed.
        let cylinder = crate::core::Surface::new(grid(|x, _| 1.0 - (1.0 - (0.5 * x).powi(2)).sqrt()));
        let a = Anisotropy::estimate(cylinder.mesh().positions(), cylinder.normals(), 0.5);
        assert!(a.along().y.abs() > 0.99, "along {}", a.along());
        assert_eq!(a.ratio(), MIN_RATIO);
        // From a thin ring of samples only, as around a deep region, where heights alone cannot tell a
        // constant from a bowl.
        let (p, n) = band(&cylinder, (0.1, 0.0), 0.5, 0.56);
        let ring = Anisotropy::estimate(&p, &n, 0.5);
        assert!(ring.along().y.abs() > 0.99 && ring.ratio() < 0.1, "{ring:?}");
        // A sphere bends alike in every direction, and a plane not at all.
        let sphere = crate::core::Surface::new(grid(|x, y| 2.0 - (4.0 - x * x - y * y).sqrt()));
        let s = Anisotropy::estimate(sphere.mesh().positions(), sphere.normals(), 0.5);
        assert!(s.ratio() > 0.9, "sphere ratio {}", s.ratio());
        let (p, n) = band(&sphere, (0.1, 0.0), 0.5, 0.56);
        assert!(Anisotropy::estimate(&p, &n, 0.5).ratio() > 0.9);
        let plane = crate::core::Surface::new(grid(|x, y| 0.2 * x + 0.1 * y));
        assert!(Anisotropy::estimate(plane.mesh().positions(), plane.normals(), 0.5).is_isotropic());
        // A ridge's flank, where the curvature across changes sign inside the band: still bent across.
        let ridge = crate::core::Surface::new(grid(|x, _| 0.45 * (-(x * x) / 0.35).exp()));
        let (p, n) = band(&ridge, (0.42, 0.0), 0.3, 0.45);
        let flank = Anisotropy::estimate(&p, &n, 0.3);
        assert!(flank.along().y.abs() > 0.99 && flank.ratio() < 0.2, "{flank:?}");
    }

    /// Input it cannot fit leaves the fill isotropic instead of guessing a direction.
    #[test]
    fn degenerate_samples_give_the_isotropic_fill() {
        let cylinder = crate::core::Surface::new(grid(|x, _| 1.0 - (1.0 - (0.5 * x).powi(2)).sqrt()));
        let (p, n) = (cylinder.mesh().positions(), cylinder.normals());
        // Too few samples, a bad radius, mismatched normals.
        assert!(Anisotropy::estimate(&p[..MIN_SAMPLES - 1], &n[..MIN_SAMPLES - 1], 0.5).is_isotropic());
        for radius in [0.0, -1.0, f64::NAN, f64::INFINITY] {
            assert!(Anisotropy::estimate(p, n, radius).is_isotropic(), "radius {radius}");
        }
        assert!(Anisotropy::estimate(p, &n[1..], 0.5).is_isotropic());
        // Samples on a line (a section across the cylinder), and normals that cancel.
        let (line_p, line_n): (Vec<DVec3>, Vec<DVec3>) = (0..40)
            .map(|i| {
                let x = -1.0 + 0.05 * f64::from(i);
                let z = 1.0 - (1.0 - (0.5 * x).powi(2)).sqrt();
                (DVec3::new(x, 0.3, z), DVec3::new(-0.25 * x / (1.0 - z), 0.0, 1.0).normalize())
            })
            .unzip();
        assert!(Anisotropy::estimate(&line_p, &line_n, 0.5).is_isotropic());
        let flipped: Vec<DVec3> = n.iter().enumerate().map(|(i, &v)| if i % 2 == 0 { v } else { -v }).collect();
        assert!(Anisotropy::estimate(p, &flipped, 0.5).is_isotropic());
        // Non-finite samples.
        let mut bad = p.to_vec();
        bad[3] = DVec3::splat(f64::NAN);
        assert!(Anisotropy::estimate(&bad, n, 0.5).is_isotropic());
        // The constructor keeps the ratio in range.
        assert!(Anisotropy::new(DVec3::ZERO, 0.2).is_isotropic());
        assert!(Anisotropy::new(DVec3::X, f64::NAN).is_isotropic());
        assert!(Anisotropy::new(DVec3::X, 2.0).is_isotropic());
        assert_eq!(Anisotropy::new(DVec3::X, -1.0).ratio(), MIN_RATIO);
        assert_eq!(Anisotropy::new(DVec3::new(0.0, 3.0, 0.0), 0.5).along(), DVec3::Y);
    }
}
