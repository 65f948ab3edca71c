//! The curvature colour map of the viewport (issue 15): which curvature is shown, its values on the
//! surface as drawn, the robust range the colours span, and the value under the pointer.

use std::sync::Arc;

use glam::DVec3;

use crate::core::curvature::{robust_range, vertex_curvatures, CurvatureKind};
use crate::core::mesh::topology::Topology;
use crate::render::ValueMap;

/// Percentiles the colour range spans: a few wild values at creases and slivers do not wash out the map.
pub const RANGE_PERCENTILES: (f64, f64) = (0.02, 0.98);

/// The curvature map's state.
#[derive(Debug, Clone, Default)]
pub struct CurvatureView {
    /// The curvature shown, or `None` when the map is off.
    pub kind: Option<CurvatureKind>,
    /// Its value at every vertex of the surface as drawn (empty when off).
    pub values: Arc<Vec<f64>>,
    /// The values at the two ends of the colour ramp.
    pub range: (f64, f64),
    /// The value under the pointer, where it is over the surface.
    pub hover: Option<f64>,
}

impl CurvatureView {
    /// How the values are coloured: diverging around 0 for signed curvatures, sequential for the radius.
    pub fn value_map(&self) -> Option<ValueMap> {
        self.kind.map(|k| if k == CurvatureKind::Radius { ValueMap::Sequential } else { ValueMap::Diverging })
    }

    /// Recomputes the values and their range for the surface `positions` (with `normals`), and returns them
    /// scaled to 0..1 for the vertex buffer; empty when the map is off.
    pub fn update(
        &mut self,
        positions: &[DVec3],
        triangles: &[[u32; 3]],
        topology: &Topology,
        normals: &[DVec3],
    ) -> Vec<f64> {
        let Some(kind) = self.kind else {
            self.values = Arc::new(Vec::new());
            return Vec::new();
        };
        let curvature = vertex_curvatures(positions, triangles, topology, normals);
        let values = curvature.values(kind);
        let (lo, hi) = robust_range(&values, RANGE_PERCENTILES.0, RANGE_PERCENTILES.1).unwrap_or((0.0, 1.0));
        self.range = match self.value_map() {
            // Symmetric about 0, so that white is flat (or saddle-free for the Gaussian).
            Some(ValueMap::Diverging) => {
                let m = lo.abs().max(hi.abs()).max(1e-300);
                (-m, m)
            }
            _ => (lo, if hi > lo { hi } else { lo + 1.0 }),
        };
        let (a, b) = self.range;
        let scaled =
            values.iter().map(|&v| if v.is_finite() { ((v - a) / (b - a)).clamp(0.0, 1.0) } else { 1.0 }).collect();
        self.values = Arc::new(values);
        scaled
    }

    /// The value at a point of triangle `triangle` with barycentric `weights` (the nearest corner's: the
    /// estimates are per vertex).
    pub fn value_at(&self, triangle: &[u32; 3], weights: [f64; 3]) -> Option<f64> {
        let k = (0..3).max_by(|&i, &j| weights[i].total_cmp(&weights[j]))?;
        self.values.get(triangle[k] as usize).copied()
    }
}
