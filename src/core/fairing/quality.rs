//! Quality figures of a fairing: how far highlight lines are from reference lines, and how the surface
//! changed. Used by the benchmark (against the clean surface) and by the app's summary (against targets).

use glam::DVec3;

use crate::core::highlight::{HighlightModel, NodeSite};
use crate::core::mesh::topology::Topology;

/// RMS and maximum of a set of distances.
#[derive(Debug, Clone, Copy, Default, PartialEq, serde::Serialize)]
pub struct Deviation {
    /// Root mean square.
    pub rms: f64,
    /// Maximum.
    pub max: f64,
    /// How many nodes were measured.
    pub count: usize,
}

impl Deviation {
    /// Summarizes `distances`.
    pub fn of(distances: &[f64]) -> Self {
        if distances.is_empty() {
            return Self::default();
        }
        let sq: f64 = distances.iter().map(|d| d * d).sum();
        Self {
            rms: (sq / distances.len() as f64).sqrt(),
            max: distances.iter().copied().fold(0.0, f64::max),
            count: distances.len(),
        }
    }

    /// The same figures divided by `s` (for example the light spacing).
    pub fn scaled(self, s: f64) -> Self {
        Self { rms: self.rms / s, max: self.max / s, count: self.count }
    }
}

/// Distance from `p` to the segment `a`–`b`.
pub fn point_segment_distance(p: DVec3, a: DVec3, b: DVec3) -> f64 {
    let ab = b - a;
    let len2 = ab.length_squared();
    let t = if len2 > 0.0 { ((p - a).dot(ab) / len2).clamp(0.0, 1.0) } else { 0.0 };
    p.distance(a + ab * t)
}

/// For every node of `model` selected by `select` (its site and index), the distance to the nearest segment
/// of `reference` with the same index m. Nodes whose index has no reference line are skipped, and so are
/// the grazing bunches of both ([`super::line_distance::MAX_MEASURED_NODES_PER_EDGE`]).
pub fn line_deviation(
    model: &HighlightModel,
    reference: &HighlightModel,
    select: impl Fn(NodeSite, &Topology) -> bool,
    topology: &Topology,
) -> Deviation {
    let lines = super::line_distance::LinesByIndex::new(reference);
    let distances: Vec<f64> = model
        .nodes
        .iter()
        .enumerate()
        .filter(|&(k, node)| select(node.site, topology) && super::line_distance::is_measured(model, k))
        .filter_map(|(_, node)| lines.distance(node.position, node.m))
        .collect();
    Deviation::of(&distances)
}

/// Distance of the nodes of `model` inside `region` to the target curves of their line, each curve given as
/// its source index and a dense polyline. Nodes of a line without a target curve are skipped. This is the
/// app's "deviation from targets" after a fairing.
pub fn target_deviation(
    model: &HighlightModel,
    topology: &Topology,
    region: &crate::core::fairing::Region,
    curves: &[(i64, Vec<DVec3>)],
) -> Deviation {
    let inside = |site: NodeSite| region.contains_site(site, topology);
    let mut distances = Vec::new();
    for node in &model.nodes {
        if !inside(node.site) {
            continue;
        }
        let d = curves
            .iter()
            .filter(|(m, _)| *m == node.m)
            .flat_map(|(_, poly)| poly.windows(2).map(|w| point_segment_distance(node.position, w[0], w[1])))
            .fold(f64::INFINITY, f64::min);
        if d.is_finite() {
            distances.push(d);
        }
    }
    Deviation::of(&distances)
}

/// The largest angle, in degrees, between the normals of two triangles that share an edge where the region
/// meets the rest of the mesh (one triangle with every corner in the region, the other without): how sharp
/// a kink the fairing left at the region's border. Zero when the region has no such edge.
pub fn boundary_kink_degrees(
    mesh: &crate::core::Mesh,
    topology: &Topology,
    region: &crate::core::fairing::Region,
) -> f64 {
    let normal = |t: u32| {
        let [a, b, c] = mesh.corners(t as usize);
        crate::core::mesh::normals::triangle_cross(a, b, c).normalize_or_zero()
    };
    let in_region = |t: u32| mesh.triangles()[t as usize].iter().all(|&v| region.contains(v));
    let mut worst: f64 = 0.0;
    for e in 0..topology.edges().len() {
        let tris = topology.edge_triangles(e);
        if tris.len() != 2 || in_region(tris[0]) == in_region(tris[1]) {
            continue;
        }
        let (n0, n1) = (normal(tris[0]), normal(tris[1]));
        if n0 == DVec3::ZERO || n1 == DVec3::ZERO {
            continue;
        }
        worst = worst.max(n0.dot(n1).clamp(-1.0, 1.0).acos().to_degrees());
    }
    worst
}

/// The discrete Willmore energy ∑ H²·A over the vertices of `region` off the mesh boundary, with the mean
/// curvature from the cotangent Laplacian (H = |Δx| / 2) and mixed Voronoi areas: how much the surface bends
/// there, the fairness a bi-Laplacian fairing minimizes. Dimensionless (invariant under scaling).
pub fn willmore_energy(mesh: &crate::core::Mesh, topology: &Topology, region: &crate::core::fairing::Region) -> f64 {
    let p = mesh.positions();
    let areas = crate::core::mesh::areas::mixed_areas(p, mesh.triangles());
    let weights = crate::core::mesh::areas::cotan_weights(p, mesh.triangles(), topology);
    let mut laplacian = vec![DVec3::ZERO; p.len()];
    for (e, &[a, b]) in topology.edges().iter().enumerate() {
        let (a, b) = (a as usize, b as usize);
        let d = (p[b] - p[a]) * weights[e];
        laplacian[a] += d;
        laplacian[b] -= d;
    }
    (0..p.len())
        .filter(|&v| region.contains(v as u32) && !topology.is_boundary_vertex(v) && areas[v] > 0.0)
        .map(|v| {
            let delta = laplacian[v] / (2.0 * areas[v]);
            let h = 0.5 * delta.length();
            h * h * areas[v]
        })
        .sum()
}
