//! Per-vertex areas and cotangent edge weights: the discrete Laplace–Beltrami operator used by fairing.

use glam::DVec3;

use super::topology::Topology;

/// Largest magnitude a cotangent may take; caps the weight of a near-degenerate triangle (an angle of about
/// 0.006°) so a sliver cannot dominate the Laplacian with an infinite weight.
pub const MAX_COT: f64 = 1e4;

/// Cotangent of the angle between `u` and `v`, clamped to ±[`MAX_COT`]; zero for a zero-length vector.
pub fn cot(u: DVec3, v: DVec3) -> f64 {
    let cross = u.cross(v).length();
    let dot = u.dot(v);
    if cross <= f64::MIN_POSITIVE {
        return if dot == 0.0 { 0.0 } else { MAX_COT.copysign(dot) };
    }
    (dot / cross).clamp(-MAX_COT, MAX_COT)
}

/// One third of the area of the triangles around each vertex (the `A_i` of method.md §4).
pub fn barycentric_areas(positions: &[DVec3], triangles: &[[u32; 3]]) -> Vec<f64> {
    let mut areas = vec![0.0; positions.len()];
    for &[a, b, c] in triangles {
        let (pa, pb, pc) = (positions[a as usize], positions[b as usize], positions[c as usize]);
        let third = (pb - pa).cross(pc - pa).length() / 6.0;
        areas[a as usize] += third;
        areas[b as usize] += third;
        areas[c as usize] += third;
    }
    areas
}

/// Mixed Voronoi areas (Meyer et al. 2003): the Voronoi part of each non-obtuse triangle, and half / a
/// quarter of an obtuse one; they tile the surface like the barycentric areas but give better curvature
/// estimates on irregular meshes.
pub fn mixed_areas(positions: &[DVec3], triangles: &[[u32; 3]]) -> Vec<f64> {
    let mut areas = vec![0.0; positions.len()];
    for tri in triangles {
        let p = tri.map(|i| positions[i as usize]);
        let area = (p[1] - p[0]).cross(p[2] - p[0]).length() / 2.0;
        if area <= 0.0 {
            continue;
        }
        let obtuse = (0..3).find(|&k| (p[(k + 1) % 3] - p[k]).dot(p[(k + 2) % 3] - p[k]) < 0.0);
        match obtuse {
            Some(k) => {
                for j in 0..3 {
                    areas[tri[j] as usize] += if j == k { area / 2.0 } else { area / 4.0 };
                }
            }
            None => {
                for k in 0..3 {
                    let (i, j, l) = (k, (k + 1) % 3, (k + 2) % 3);
                    // Corner i gets 1/8 (|ij|² cot(angle at l) + |il|² cot(angle at j)).
                    let cot_l = cot(p[i] - p[l], p[j] - p[l]);
                    let cot_j = cot(p[i] - p[j], p[l] - p[j]);
                    areas[tri[i] as usize] +=
                        ((p[j] - p[i]).length_squared() * cot_l + (p[l] - p[i]).length_squared() * cot_j) / 8.0;
                }
            }
        }
    }
    areas
}

/// For every edge of `topology`, `cot α + cot β`: the sum over its triangles of the cotangent of the angle
/// opposite the edge (one term on the boundary).
pub fn cotan_weights(positions: &[DVec3], triangles: &[[u32; 3]], topology: &Topology) -> Vec<f64> {
    let mut weights = vec![0.0; topology.edges().len()];
    for (t, tri) in triangles.iter().enumerate() {
        let p = tri.map(|i| positions[i as usize]);
        let edges = topology.triangle_edges(t);
        for k in 0..3 {
            // Edge k joins corners k and k+1; the opposite corner is k+2.
            let o = (k + 2) % 3;
            weights[edges[k] as usize] += cot(p[k] - p[o], p[(k + 1) % 3] - p[o]);
        }
    }
    weights
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::core::mesh::Mesh;

    #[test]
    fn right_isosceles_pair() {
        // Unit square split along its diagonal (0,2): the diagonal's opposite angles are both 90°.
        let p = vec![DVec3::ZERO, DVec3::X, DVec3::new(1.0, 1.0, 0.0), DVec3::Y];
        let tris = vec![[0, 1, 2], [0, 2, 3]];
        let mesh = Mesh::new(p.clone(), tris.clone()).expect("mesh");
        let topo = Topology::new(&mesh);
        let w = cotan_weights(&p, &tris, &topo);
        let diag = topo.edge_between(0, 2).expect("diagonal") as usize;
        assert!(w[diag].abs() < 1e-15);
        let side = topo.edge_between(0, 1).expect("side") as usize;
        assert!((w[side] - 1.0).abs() < 1e-15, "cot 45° = 1");
        let bary: f64 = barycentric_areas(&p, &tris).iter().sum();
        let mixed: f64 = mixed_areas(&p, &tris).iter().sum();
        assert!((bary - 1.0).abs() < 1e-15 && (mixed - 1.0).abs() < 1e-15);
    }

    #[test]
    fn degenerate_triangle_is_clamped_not_infinite() {
        assert_eq!(cot(DVec3::X, DVec3::X * 2.0), MAX_COT);
        assert_eq!(cot(DVec3::ZERO, DVec3::X), 0.0);
    }
}
