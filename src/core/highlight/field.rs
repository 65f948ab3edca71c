//! Highlight distances at the vertices, in units of the source spacing.

use glam::DVec3;
use rayon::prelude::*;

use crate::core::light::LightArray;

/// Most triangles [`HighlightField::lines_per_edge`] takes its median over.
pub const LINES_PER_EDGE_SAMPLE: usize = 1 << 16;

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
    /// The vertex normals, kept only where the light has a grazing cut-off
    /// ([`LightArray::with_grazing`]): the extraction interpolates them along the edges to find where
    /// nodes are left out. Empty otherwise.
    pub normals: Vec<DVec3>,
    /// The light plane's unit normal Z and the cut-off's sine, where `normals` is kept.
    pub grazing: Option<(DVec3, f64)>,
}

impl HighlightField {
    /// Evaluates eq. 1 at every vertex.
    pub fn new(positions: &[DVec3], normals: &[DVec3], light: &LightArray) -> Self {
        let mut field = Self::default();
        field.refill(positions, normals, light);
        field
    }

    /// [`HighlightField::new`] into this field's buffers, so that sweeping the light allocates nothing.
    pub fn refill(&mut self, positions: &[DVec3], normals: &[DVec3], light: &LightArray) {
        let inv_s = 1.0 / light.spacing();
        let n = positions.len().min(normals.len());
        self.u.resize(n, 0.0);
        self.side.resize(n, 0);
        self.u.par_iter_mut().zip(self.side.par_iter_mut()).zip(positions.par_iter().zip(normals.par_iter())).for_each(
            |((u, side), (p, n))| {
                (*u, *side) = match light.highlight_distance(*p, *n) {
                    // Beyond the i32 range of source indices the normal all but lies in the plane: undefined.
                    Some(d) if (d * inv_s).abs() <= super::model::MAX_SOURCE_INDEX => {
                        (d * inv_s, if light.plane_normal().dot(*n) > 0.0 { 1 } else { -1 })
                    }
                    _ => (0.0, 0),
                }
            },
        );
        let grazing_sin = light.grazing_sin();
        self.normals.clear();
        if grazing_sin > 0.0 {
            self.normals.extend_from_slice(&normals[..n]);
            self.grazing = Some((light.plane_normal(), grazing_sin));
        } else {
            self.grazing = None;
        }
    }

    /// Whether the unit normal at vertex `v` leans at least the cut-off out of the light plane (always,
    /// without a cut-off).
    #[inline]
    pub fn vertex_lit(&self, v: usize) -> bool {
        match (self.grazing, self.normals.get(v)) {
            (Some((z, sin)), Some(n)) => {
                let len = n.length();
                len > 0.0 && n.dot(z).abs() >= sin * len
            }
            _ => true,
        }
    }

    /// The part of the edge from `a` (t = 0) to `b` (t = 1) where the interpolated normal
    /// `(1 − t)·N_a + t·N_b`, normalized, has `|N·Z|` at least the cut-off, as a `[t0, t1]` interval
    /// (`None` where no part does). Without a cut-off, the whole edge.
    ///
    /// Along the edge `N·Z` keeps its sign (both ends lie on the same side of the plane for a valid edge),
    /// and the normalized normal runs along a great-circle arc on which `|N·Z|` is a concave arc of a
    /// cosine, so the part that passes is one interval: where the quadratic
    /// `(N(t)·Z)² − sin²·|N(t)|²` is non-negative.
    pub fn lit_interval(&self, a: usize, b: usize) -> Option<(f64, f64)> {
        let (Some((z, sin)), Some(&na), Some(&nb)) = (self.grazing, self.normals.get(a), self.normals.get(b)) else {
            return Some((0.0, 1.0));
        };
        let s2 = sin * sin;
        let (za, dz) = (na.dot(z), (nb - na).dot(z));
        let dn = nb - na;
        // g(t) = qa·t² + qb·t + qc
        let qa = dz * dz - s2 * dn.length_squared();
        let qb = 2.0 * (za * dz - s2 * na.dot(dn));
        let qc = za * za - s2 * na.length_squared();
        let g = |t: f64| (qa * t + qb) * t + qc;
        let (g0, g1) = (g(0.0), g(1.0));
        if g0 >= 0.0 && g1 >= 0.0 {
            return Some((0.0, 1.0));
        }
        let disc = qb * qb - 4.0 * qa * qc;
        if !(disc >= 0.0) || qa == 0.0 && qb == 0.0 {
            return None;
        }
        // Roots in a cancellation-free form.
        let q = -0.5 * (qb + qb.signum() * disc.sqrt());
        let (r1, r2) = if qa != 0.0 { (q / qa, if q != 0.0 { qc / q } else { q / qa }) } else { (-qc / qb, -qc / qb) };
        let (lo, hi) = (r1.min(r2), r1.max(r2));
        // One end passes: the interval runs from it to the first root met going inwards.
        let interval = match (g0 >= 0.0, g1 >= 0.0) {
            (true, false) => (0.0, (if lo >= 0.0 { lo } else { hi }).min(1.0)),
            (false, true) => ((if hi <= 1.0 { hi } else { lo }).max(0.0), 1.0),
            _ => (lo.max(0.0), hi.min(1.0)),
        };
        let mid = 0.5 * (interval.0 + interval.1);
        (interval.0 <= interval.1 && g(mid) >= 0.0).then_some(interval)
    }

    /// Whether an edge between `a` and `b` can carry nodes: both distances defined and the normals on the same
    /// side of the plane (across a sign change the distance jumps through infinity).
    #[inline]
    pub fn edge_valid(&self, a: usize, b: usize) -> bool {
        let sa = self.side[a];
        sa != 0 && sa == self.side[b]
    }

    /// How many highlight lines cross one edge length, as the median over the triangles whose three
    /// distances are defined on one side: the triangle's mean edge length times the gradient of the
    /// interpolated u (lines per length). Above about 0.5 the triangles are too coarse against the spacing
    /// for the lines to be judged (a line every two edges is drawn as straight pieces that bend at every
    /// vertex); the Mesh panel warns with this ratio. `None` without such a triangle. On a large mesh the
    /// median is taken over every k-th triangle, at most [`LINES_PER_EDGE_SAMPLE`] of them spread over the
    /// whole mesh (the app recomputes it at every light move; a median of that many is within a fraction of
    /// a percent of the full one in rank).
    pub fn lines_per_edge(&self, positions: &[DVec3], triangles: &[[u32; 3]]) -> Option<f64> {
        let stride = triangles.len().div_ceil(LINES_PER_EDGE_SAMPLE).max(1);
        let mut ratios: Vec<f64> = triangles
            .par_iter()
            .step_by(stride)
            .filter_map(|t| {
                let [a, b, c] = t.map(|i| i as usize);
                let side = *self.side.get(a)?;
                if side == 0 || self.side.get(b) != Some(&side) || self.side.get(c) != Some(&side) {
                    return None;
                }
                let (pa, pb, pc) = (positions[a], positions[b], positions[c]);
                let normal = (pb - pa).cross(pc - pa);
                let twice_area = normal.length();
                if !(twice_area > 0.0) {
                    return None;
                }
                let n = normal / twice_area;
                // ∇u = Σ u_i (n × e_i) / (2A), e_i the edge opposite corner i, run counter-clockwise.
                let gradient =
                    (n.cross(pc - pb) * self.u[a] + n.cross(pa - pc) * self.u[b] + n.cross(pb - pa) * self.u[c])
                        / twice_area;
                let edge = (pa.distance(pb) + pb.distance(pc) + pc.distance(pa)) / 3.0;
                let ratio = gradient.length() * edge;
                ratio.is_finite().then_some(ratio)
            })
            .collect();
        if ratios.is_empty() {
            return None;
        }
        let k = ratios.len() / 2;
        let (_, median, _) = ratios.select_nth_unstable_by(k, f64::total_cmp);
        Some(*median)
    }
}
