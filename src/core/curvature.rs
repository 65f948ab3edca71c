//! Per-vertex curvature: mean, Gaussian and the two principal curvatures, for the curvature colour map and
//! `sheen info --curvature` (issue 15). Designers judge a part by its curvature beside its highlight lines;
//! every tool they compare Sheen with shows it.
//!
//! The estimates are the discrete operators of Meyer et al. 2003 ("Discrete differential-geometry operators
//! for triangulated 2-manifolds"): the mean curvature normal from the cotangent Laplacian over the mixed
//! Voronoi area, the Gaussian curvature from the angle defect over the same area, and the principal
//! curvatures `H ± √(H² − K)`. On the boundary the angle defect is taken against π (a flat half disc), and
//! the mean curvature there is only indicative.

use glam::DVec3;

use super::mesh::areas::{cotan_weights, mixed_areas};
use super::mesh::topology::Topology;

/// Per-vertex curvatures, in 1/length.
///
/// Signs: `mean`, `k1` and `k2` are signed against the vertex normal, positive where the surface bends
/// away from it (a sphere with outward normals has `k1 = k2 = mean = 1/r`); `gaussian` does not depend on
/// the normal. `k1 ≥ k2`.
#[derive(Debug, Clone, Default, PartialEq)]
pub struct Curvature {
    /// Mean curvature H = (k1 + k2)/2.
    pub mean: Vec<f64>,
    /// Gaussian curvature K = k1·k2.
    pub gaussian: Vec<f64>,
    /// The larger principal curvature.
    pub k1: Vec<f64>,
    /// The smaller principal curvature.
    pub k2: Vec<f64>,
}

/// What the colour map shows.
#[derive(Debug, Clone, Copy, PartialEq, Eq, serde::Serialize, serde::Deserialize)]
pub enum CurvatureKind {
    /// Mean curvature.
    Mean,
    /// Gaussian curvature.
    Gaussian,
    /// The smaller principal curvature.
    Min,
    /// The larger principal curvature.
    Max,
    /// Radius of the larger absolute principal curvature, 1/max(|k1|, |k2|).
    Radius,
}

impl CurvatureKind {
    /// Every kind, in the order the display offers them.
    pub const ALL: [CurvatureKind; 5] =
        [CurvatureKind::Mean, CurvatureKind::Gaussian, CurvatureKind::Min, CurvatureKind::Max, CurvatureKind::Radius];

    /// A short name for the display.
    pub fn name(self) -> &'static str {
        match self {
            CurvatureKind::Mean => "mean",
            CurvatureKind::Gaussian => "Gaussian",
            CurvatureKind::Min => "min",
            CurvatureKind::Max => "max",
            CurvatureKind::Radius => "radius",
        }
    }

    /// The unit of its values.
    pub fn unit(self) -> &'static str {
        match self {
            CurvatureKind::Gaussian => "1/length²",
            CurvatureKind::Radius => "length",
            _ => "1/length",
        }
    }
}

impl Curvature {
    /// The values of `kind`, one per vertex (infinite radius where the surface is flat).
    pub fn values(&self, kind: CurvatureKind) -> Vec<f64> {
        match kind {
            CurvatureKind::Mean => self.mean.clone(),
            CurvatureKind::Gaussian => self.gaussian.clone(),
            CurvatureKind::Min => self.k2.clone(),
            CurvatureKind::Max => self.k1.clone(),
            CurvatureKind::Radius => self.k1.iter().zip(&self.k2).map(|(a, b)| 1.0 / a.abs().max(b.abs())).collect(),
        }
    }
}

/// The curvatures of the mesh `positions`/`triangles` with `topology`, signed against `normals` (unit
/// vertex normals).
pub fn vertex_curvatures(
    positions: &[DVec3],
    triangles: &[[u32; 3]],
    topology: &Topology,
    normals: &[DVec3],
) -> Curvature {
    let n = positions.len();
    let areas = mixed_areas(positions, triangles);
    let weights = cotan_weights(positions, triangles, topology);
    // Σ_j (cot α + cot β)(x_i − x_j) = 4 A_i H n_i (the mean curvature normal times twice the area).
    let mut laplacian = vec![DVec3::ZERO; n];
    for (e, &[a, b]) in topology.edges().iter().enumerate() {
        let w = weights[e];
        let d = positions[a as usize] - positions[b as usize];
        laplacian[a as usize] += w * d;
        laplacian[b as usize] -= w * d;
    }
    // Angle sums for the defect.
    let mut angle_sum = vec![0.0; n];
    for t in triangles {
        let p = t.map(|i| positions[i as usize]);
        for k in 0..3 {
            let (u, v) = (p[(k + 1) % 3] - p[k], p[(k + 2) % 3] - p[k]);
            let angle = u.cross(v).length().atan2(u.dot(v));
            angle_sum[t[k] as usize] += angle;
        }
    }
    let mut out = Curvature { mean: vec![0.0; n], gaussian: vec![0.0; n], k1: vec![0.0; n], k2: vec![0.0; n] };
    for v in 0..n {
        let area = areas[v];
        if !(area > 0.0) {
            continue;
        }
        let normal = normals.get(v).copied().unwrap_or(DVec3::ZERO);
        let mean = laplacian[v].dot(normal) / (4.0 * area);
        let full = if topology.is_boundary_vertex(v) { std::f64::consts::PI } else { std::f64::consts::TAU };
        let gaussian = (full - angle_sum[v]) / area;
        let root = (mean * mean - gaussian).max(0.0).sqrt();
        out.mean[v] = mean;
        out.gaussian[v] = gaussian;
        out.k1[v] = mean + root;
        out.k2[v] = mean - root;
    }
    out
}

/// The `lo`–`hi` percentiles of the finite `values`: a colour map range that a few wild values at
/// creases and tessellation artefacts do not stretch. `None` without finite values.
pub fn robust_range(values: &[f64], lo: f64, hi: f64) -> Option<(f64, f64)> {
    let mut finite: Vec<f64> = values.iter().copied().filter(|v| v.is_finite()).collect();
    if finite.is_empty() {
        return None;
    }
    finite.sort_unstable_by(f64::total_cmp);
    let at = |q: f64| finite[((q.clamp(0.0, 1.0) * (finite.len() - 1) as f64).round()) as usize];
    Some((at(lo), at(hi)))
}

/// The mesh with its curvatures as an ASCII PLY: the vertices (`x y z` as doubles) with the float
/// properties `mean`, `gaussian`, `k1` and `k2`, and the faces. What `sheen info --curvature` writes.
pub fn curvature_to_ply(positions: &[DVec3], triangles: &[[u32; 3]], curvature: &Curvature) -> Vec<u8> {
    use std::fmt::Write;
    let mut s = String::with_capacity(64 * positions.len() + 16 * triangles.len());
    let _ = write!(
        s,
        "ply\nformat ascii 1.0\ncomment sheen curvature: 1/length, signed against the vertex normal \
         (positive where the surface bends away from it), k1 >= k2\nelement vertex {}\nproperty double x\n\
         property double y\nproperty double z\nproperty float mean\nproperty float gaussian\nproperty float k1\n\
         property float k2\nelement face {}\nproperty list uchar int vertex_indices\nend_header\n",
        positions.len(),
        triangles.len()
    );
    // f32 values clamped to its range, so that a wild value on a sliver cannot print as `inf`.
    let f = |x: f64| if x.is_finite() { x.clamp(-f64::from(f32::MAX), f64::from(f32::MAX)) as f32 } else { 0.0 };
    for (v, p) in positions.iter().enumerate() {
        let _ = writeln!(
            s,
            "{:?} {:?} {:?} {:?} {:?} {:?} {:?}",
            p.x,
            p.y,
            p.z,
            f(curvature.mean[v]),
            f(curvature.gaussian[v]),
            f(curvature.k1[v]),
            f(curvature.k2[v])
        );
    }
    for t in triangles {
        let _ = writeln!(s, "3 {} {} {}", t[0], t[1], t[2]);
    }
    s.into_bytes()
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::core::mesh::normals::vertex_normals;
    use crate::core::testing::shapes;
    use crate::core::Mesh;

    fn curvature_of(mesh: &Mesh) -> Curvature {
        let topology = Topology::new(mesh);
        vertex_curvatures(mesh.positions(), mesh.triangles(), &topology, &vertex_normals(mesh))
    }

    #[test]
    fn a_sphere_has_one_over_r_everywhere() {
        let r = 2.5;
        let mesh = shapes::uv_sphere(DVec3::new(1.0, -2.0, 0.5), r, 60, 120).expect("mesh");
        let c = curvature_of(&mesh);
        // Away from the poles (whose fans are degenerate for the estimators).
        let mut checked = 0;
        for (v, p) in mesh.positions().iter().enumerate() {
            if ((p.z - 0.5) / r).abs() > 0.9 {
                continue;
            }
            checked += 1;
            assert!((c.mean[v] * r - 1.0).abs() < 0.02, "mean {} at {v}", c.mean[v] * r);
            assert!((c.gaussian[v] * r * r - 1.0).abs() < 0.03, "gaussian {}", c.gaussian[v] * r * r);
            assert!((c.k1[v] * r - 1.0).abs() < 0.1 && (c.k2[v] * r - 1.0).abs() < 0.1);
            assert!(c.k1[v] >= c.k2[v]);
        }
        assert!(checked > 1000);
    }

    #[test]
    fn a_cylinder_has_one_principal_curvature_and_no_gaussian() {
        let r = 0.8;
        let mesh = shapes::cylinder_x(r, (-2.0, 2.0), 96, 80).expect("mesh");
        let topology = Topology::new(&mesh);
        let c = curvature_of(&mesh);
        let mut checked = 0;
        for (v, p) in mesh.positions().iter().enumerate() {
            if topology.is_boundary_vertex(v) || p.x.abs() > 1.8 {
                continue;
            }
            checked += 1;
            // Normals point outwards or inwards depending on the winding: the magnitudes are what is fixed.
            assert!((c.mean[v].abs() * 2.0 * r - 1.0).abs() < 0.02, "mean {}", c.mean[v]);
            assert!(c.gaussian[v].abs() < 1e-6, "gaussian {}", c.gaussian[v]);
            let (big, small) = if c.mean[v] > 0.0 { (c.k1[v], c.k2[v]) } else { (c.k2[v], c.k1[v]) };
            assert!((big.abs() * r - 1.0).abs() < 0.03 && small.abs() < 0.03 / r, "{big} {small}");
        }
        assert!(checked > 1000);
    }

    #[test]
    fn robust_range_ignores_the_wild_tails() {
        let mut values: Vec<f64> = (0..1000).map(|i| f64::from(i) / 1000.0).collect();
        values.push(1e9);
        values.push(f64::NAN);
        let (lo, hi) = robust_range(&values, 0.02, 0.98).expect("range");
        assert!(lo < 0.03 && hi < 1.0, "{lo} {hi}");
        assert_eq!(robust_range(&[f64::NAN], 0.0, 1.0), None);
    }
}
