//! Highlight distances at the vertices, in units of the source spacing.

use glam::DVec3;
use rayon::prelude::*;

use crate::core::light::LightArray;

/// Per-vertex highlight distance divided by the spacing (`u = d/s`, so a node of index m sits where the
/// interpolated u equals m), and the side of the light plane each normal faces.
///
/// Working in u rather than d makes every later decision (which integers an edge spans, whether a node falls
/// exactly on a vertex) use the same numbers, so edge nodes and vertex nodes can never disagree.
#[derive(Debug, Clone, Default)]
pub struct HighlightField {
    /// `d/s` per vertex; meaningless where `side` is 0.
    pub u: Vec<f64>,
    /// Sign of `Z·N` per vertex: +1 or −1, or 0 where the distance is undefined (normal zero or in the plane,
    /// or `|u|` beyond the i32 range of source indices).
    pub side: Vec<i8>,
}

impl HighlightField {
    /// Evaluates eq. 1 at every vertex.
    pub fn new(positions: &[DVec3], normals: &[DVec3], light: &LightArray) -> Self {
        let inv_s = 1.0 / light.spacing();
        let (u, side) = positions
            .par_iter()
            .zip(normals.par_iter())
            .map(|(p, n)| match light.highlight_distance(*p, *n) {
                // Beyond the i32 range of source indices the normal all but lies in the plane: undefined.
                Some(d) if (d * inv_s).abs() <= super::model::MAX_SOURCE_INDEX => {
                    (d * inv_s, if light.plane_normal().dot(*n) > 0.0 { 1 } else { -1 })
                }
                _ => (0.0, 0),
            })
            .unzip();
        Self { u, side }
    }

    /// Whether an edge between `a` and `b` can carry nodes: both distances defined and the normals on the same
    /// side of the plane (across a sign change the distance jumps through infinity).
    #[inline]
    pub fn edge_valid(&self, a: usize, b: usize) -> bool {
        let sa = self.side[a];
        sa != 0 && sa == self.side[b]
    }
}
