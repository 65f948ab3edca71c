//! The irregularity score of highlight lines: how much each line's curvature varies along its arc length
//! beyond a smooth trend, relative to the spacing of the lines.

use glam::DVec3;
use rayon::prelude::*;

use super::smoothing::{smooth, Ends};
use crate::core::dense::solve_dense;
use crate::core::highlight::{HighlightModel, NodeSite, Polyline};
use crate::core::mesh::topology::Topology;

/// The score above which a spot is reported as irregular, calibrated on the quality benchmark: every clean
/// surface scores below it, and every defect above it but the two broad dents (on the fender and on the
/// coarse mesh), which `tests/irregularity.rs` allows below it and which Suggest region still finds from the
/// worst spot.
pub const DEFAULT_THRESHOLD: f64 = 0.1;

/// The threshold the finder lists spots from by default: `threshold`, or the mesh's own zigzag where that is
/// larger (the largest [`LineScores::tessellation_wiggle`] of `scores`). A wobble smaller than what the
/// triangles themselves put into every line cannot be told from the tessellation: on the real-mesh
/// benchmark the clean scans and CAD exports zigzag at 0.05–0.27 in the score's unit where the generated
/// surfaces stay at 0.004–0.036, and a quarter of their false spots lie below it (BENCHMARKS.md,
/// "Irregularity finder on real meshes"). No constant: the floor is the run's own measurement, and on
/// finely tessellated surfaces it stays below the default threshold, which then decides alone.
pub fn threshold_above_zigzag<'a>(threshold: f64, scores: impl IntoIterator<Item = &'a LineScores>) -> f64 {
    scores.into_iter().map(|s| s.tessellation_wiggle).filter(|w| w.is_finite()).fold(threshold, f64::max)
}

/// Smoothing of the line before it is judged, in mean edge lengths of the mesh: removes the kinks and the
/// zigzag a piecewise linear mesh puts into highlight lines at the scale of its triangles.
pub const NOISE_SCALE: f64 = 1.5;

/// Lengths of the windows the line is judged over, in line spacings: within each, the curvature of a fair
/// line varies about linearly (a cubic follows it), and what a cubic cannot follow is the irregularity.
/// Each is twice the one before: the next one tells the design's share of a window's residual.
pub const WINDOWS: [f64; 6] = [2.0, 4.0, 8.0, 16.0, 32.0, 64.0];

/// Longest window that judges on its own where the line is too short for the doubled one (near its ends,
/// on short lines): short enough that a fair line's residual there stays well below the threshold.
pub const MAX_UNPAIRED_WINDOW: f64 = 8.0;

/// Most the line may turn (radians, in space) across a window for the window to judge it: over a stretch
/// that bends further a cubic no longer follows even a fair line (a line wrapping round a fender), so only
/// the shorter windows judge there.
pub const MAX_WINDOW_TURN: f64 = 0.6;

/// Fewest nodes a polyline needs to be scored.
pub const MIN_NODES: usize = 8;

/// The score of every highlight node.
#[derive(Debug, Clone, Default)]
pub struct LineScores {
    /// Per node of the model: the irregularity score there (0 on lines too short to judge).
    pub node_score: Vec<f32>,
    /// Per node: the scale of its score, in world units (0 where unknown): the spacing of the highlight
    /// lines around it, or the mean length of the mesh edges its line crosses where that is larger (lines
    /// denser than the triangles resolve nothing finer than the triangles). Spots link, merge and reach
    /// at this scale.
    pub node_spacing: Vec<f32>,
    /// Per node: the length (world units) of the window that gave its score: about the size of what the
    /// line bends around there.
    pub node_window: Vec<f32>,
    /// Per polyline of the model: its largest node score.
    pub polyline_score: Vec<f32>,
    /// The tessellation's share, kept apart from the spots: how far a line strays sideways from its own
    /// smoothing at [`NOISE_SCALE`] edge lengths (the zigzag a piecewise linear mesh, long thin triangles or
    /// normals interpolated over few vertices put into it), RMS along each scored line, the median over the
    /// lines (a defect's short wobble, smoothed off its few lines, does not move it), in the score's unit.
    /// The score never sees it; where it approaches the finder's threshold the triangles are too coarse to
    /// show wobble at that level, which is a mesh-quality warning, not a spot.
    pub tessellation_wiggle: f64,
}

impl LineScores {
    /// The largest score of any node (0 for no lines).
    pub fn max_score(&self) -> f64 {
        self.node_score.iter().copied().fold(0.0f32, f32::max) as f64
    }
}

/// Scores every polyline of `model` (extracted on a mesh with these positions, topology and vertex normals).
///
/// At each node the score is how far the line strays sideways (across itself, within the surface) from a
/// local cubic fit over windows of [`WINDOWS`] line spacings, in local spacings `d` of the lines, less what
/// the doubled window predicts for a fair line (a cubic's miss grows with the fourth power of the window, a
/// defect's stops growing once the window spans it); the largest excess over the windows counts. Where the
/// lines are denser than the triangles, the windows and the unit are the mean length of the edges the line
/// crosses instead of the spacing (whichever is larger): a wiggle smaller than a triangle is the
/// tessellation's. On a line whose own zigzag at the triangles' scale (see
/// [`LineScores::tessellation_wiggle`]) exceeds [`DEFAULT_THRESHOLD`], the score is in units of that zigzag
/// instead (times the threshold): its wobble counts as far as it stands out of what its triangles put into
/// it. It has no unit and does not change when the model is scaled or remeshed finer.
pub fn score_lines(positions: &[DVec3], topology: &Topology, normals: &[DVec3], model: &HighlightModel) -> LineScores {
    score_lines_with(positions, topology, normals, model, &[])
}

/// A dihedral angle, degrees, above which an edge may be taken as a design feature by the finder
/// (`sheen inspect --feature-angle`, off by default, see [`default_features`]).
pub const FEATURE_ANGLE_DEGREES: f64 = 45.0;

/// Rings around a feature (a sharp edge, the boundary, a non-manifold edge) where lines are not scored:
/// the smoothing and the windows reach this far from where a line turns or ends.
pub const FEATURE_RINGS: u32 = 3;

/// The edges of `mesh` that are features for the finder: sharper than `degrees`, on the boundary or
/// non-manifold (what the app draws when asked to show the features, so that the user sees what the finder
/// leaves out).
pub fn feature_edges(mesh: &crate::core::Mesh, topology: &Topology, degrees: f64) -> Vec<u32> {
    let sharp = crate::core::features::sharp_edges(mesh, topology, degrees);
    (0..topology.edges().len())
        .filter(|&e| sharp[e] || topology.edge_triangles(e).len() != 2)
        .map(|e| e as u32)
        .collect()
}

/// For each vertex of `mesh`, whether it lies within `rings` rings of a feature: an edge sharper than
/// `degrees`, a boundary edge or a non-manifold edge. What [`score_lines_with`] treats as the ends of runs.
pub fn feature_mask(mesh: &crate::core::Mesh, topology: &Topology, degrees: f64, rings: u32) -> Vec<bool> {
    mask_around(topology, &feature_edges(mesh, topology, degrees), rings)
}

/// For each vertex, whether it lies within `rings` rings of one of `edges` ([`feature_mask`] of edges
/// already found).
pub fn mask_around(topology: &Topology, edges: &[u32], rings: u32) -> Vec<bool> {
    let mut near = vec![false; topology.vertex_count()];
    for &e in edges {
        let [a, b] = topology.edges()[e as usize];
        near[a as usize] = true;
        near[b as usize] = true;
    }
    for _ in 0..rings {
        let grown: Vec<bool> =
            (0..near.len()).map(|v| near[v] || topology.neighbors(v).iter().any(|&w| near[w as usize])).collect();
        near = grown;
    }
    near
}

/// The finder's default feature mask of `surface`: none. Cutting the lines near sharp edges and the
/// boundary ([`feature_mask`]) was measured on the tune half of the real-mesh cases (BENCHMARKS.md,
/// "Irregularity finder on real meshes") and lost defects there: the real dents lie near creases and
/// borders or fold their own triangles past any crease angle tried (45°, 75°; the boundary alone lost one
/// too), so it is an option (`sheen inspect --feature-angle`), not the default.
pub fn default_features(_surface: &crate::core::Surface) -> Vec<bool> {
    Vec::new()
}

/// [`score_lines`] with the lines cut where they come near a feature (`near_feature`, per vertex, from
/// [`feature_mask`]; empty for none): a node on an edge with a vertex near a feature is not scored, and the
/// runs on either side are scored as lines of their own. A line turning at a crease or ending at the
/// boundary is the design, not a wobble.
pub fn score_lines_with(
    positions: &[DVec3],
    topology: &Topology,
    normals: &[DVec3],
    model: &HighlightModel,
    near_feature: &[bool],
) -> LineScores {
    let spacing = node_spacings(positions, topology, model);
    let edges = topology.edges();
    let edge_length = if edges.is_empty() {
        0.0
    } else {
        edges.iter().map(|&[a, b]| positions[a as usize].distance(positions[b as usize])).sum::<f64>()
            / edges.len() as f64
    };
    let excluded = |k: u32| -> bool {
        if near_feature.is_empty() {
            return false;
        }
        let near = |v: u32| near_feature.get(v as usize).copied().unwrap_or(false);
        match model.nodes[k as usize].site {
            NodeSite::Vertex(v) => near(v),
            NodeSite::Edge(e) => topology.edges().get(e as usize).is_some_and(|&[a, b]| near(a) || near(b)),
        }
    };
    let per_line: Vec<(Vec<(u32, f32, f32, f32)>, Wiggle)> = model
        .polylines
        .par_iter()
        .map(|line| {
            if near_feature.is_empty() || !line.nodes.iter().any(|&k| excluded(k)) {
                return score_polyline(positions, topology, normals, model, &spacing, edge_length, line);
            }
            // The runs between features, each an open line; a loop is opened at a feature.
            let n = line.nodes.len();
            let start = (0..n).find(|&j| excluded(line.nodes[j])).unwrap_or(0);
            let order: Vec<u32> =
                if line.closed { (0..n).map(|j| line.nodes[(start + j) % n]).collect() } else { line.nodes.clone() };
            let (mut scores, mut wiggle) = (Vec::new(), Wiggle::default());
            for run in order.split(|&k| excluded(k)).filter(|r| r.len() >= MIN_NODES) {
                let piece = Polyline { m: line.m, closed: false, nodes: run.to_vec() };
                let (s, w) = score_polyline(positions, topology, normals, model, &spacing, edge_length, &piece);
                scores.extend(s);
                wiggle.add(w);
            }
            (scores, wiggle)
        })
        .collect();
    let mut node_score = vec![0.0f32; model.nodes.len()];
    let mut node_window = vec![0.0f32; model.nodes.len()];
    let mut node_spacing: Vec<f32> = spacing.iter().map(|&d| d as f32).collect();
    let mut polyline_score = vec![0.0f32; model.polylines.len()];
    // The typical line's zigzag: the median over the lines, so that a defect's own short wobble, which the
    // smoothing also takes off its few lines, does not raise it.
    let tessellation_wiggle = positive_median(per_line.iter().filter_map(|(_, w)| w.rms()));
    for (k, (scores, wiggle)) in per_line.iter().enumerate() {
        // A line that zigzags more than the threshold at the triangles' scale is judged in units of its own
        // zigzag: its wobble counts as far as it stands out of what its triangles put into it.
        let factor = (DEFAULT_THRESHOLD / wiggle.rms().unwrap_or(0.0).max(DEFAULT_THRESHOLD)) as f32;
        for &(n, s, w, scale) in scores {
            let s = s * factor;
            if s > node_score[n as usize] {
                node_score[n as usize] = s;
                node_window[n as usize] = w;
            }
            if node_spacing[n as usize] > 0.0 {
                node_spacing[n as usize] = node_spacing[n as usize].max(scale);
            }
            polyline_score[k] = polyline_score[k].max(s);
        }
    }
    LineScores { node_score, node_spacing, node_window, polyline_score, tessellation_wiggle }
}

/// Sum of squares and count of the tessellation's sideways zigzag ([`LineScores::tessellation_wiggle`]).
#[derive(Debug, Clone, Copy, Default)]
struct Wiggle {
    sum_sq: f64,
    count: usize,
}

impl Wiggle {
    fn add(&mut self, other: Wiggle) {
        self.sum_sq += other.sum_sq;
        self.count += other.count;
    }

    /// The RMS, where anything was measured.
    fn rms(&self) -> Option<f64> {
        (self.count > 0).then(|| (self.sum_sq / self.count as f64).sqrt())
    }
}

/// The vertex normal interpolated at a node.
fn node_normal(positions: &[DVec3], topology: &Topology, normals: &[DVec3], site: NodeSite, p: DVec3) -> DVec3 {
    match site {
        NodeSite::Vertex(v) => normals[v as usize],
        NodeSite::Edge(e) => {
            let [a, b] = topology.edges()[e as usize];
            let (pa, pb) = (positions[a as usize], positions[b as usize]);
            let t = ((p - pa).dot(pb - pa) / (pb - pa).length_squared()).clamp(0.0, 1.0);
            normals[a as usize].lerp(normals[b as usize], t).normalize_or_zero()
        }
    }
}

/// Spacing of the lines at each edge node: the distance between consecutive levels along its edge, times the
/// sine of the angle between the edge and the line (taken from the node's neighbours on its polyline).
/// Vertex nodes and nodes of lines too short get 0.
fn node_spacings(positions: &[DVec3], topology: &Topology, model: &HighlightModel) -> Vec<f64> {
    let mut spacing = vec![0.0; model.nodes.len()];
    let u = &model.field.u;
    for line in &model.polylines {
        let n = line.nodes.len();
        if n < 3 {
            continue;
        }
        for j in 0..n {
            let node = &model.nodes[line.nodes[j] as usize];
            let NodeSite::Edge(e) = node.site else { continue };
            let (prev, next) = match (j, line.closed) {
                (0, false) => (line.nodes[0], line.nodes[1]),
                (j, false) if j == n - 1 => (line.nodes[n - 2], line.nodes[n - 1]),
                (j, _) => (line.nodes[(j + n - 1) % n], line.nodes[(j + 1) % n]),
            };
            let tangent =
                (model.nodes[next as usize].position - model.nodes[prev as usize].position).normalize_or_zero();
            let [a, b] = topology.edges()[e as usize];
            let edge = positions[b as usize] - positions[a as usize];
            let du = (u[b as usize] - u[a as usize]).abs();
            if du > 0.0 && tangent != DVec3::ZERO {
                spacing[line.nodes[j] as usize] = edge.length() / du * edge.normalize_or_zero().cross(tangent).length();
            }
        }
    }
    spacing
}

/// The median of the positive values, or 0.
fn positive_median(values: impl Iterator<Item = f64>) -> f64 {
    let mut v: Vec<f64> = values.filter(|x| *x > 0.0 && x.is_finite()).collect();
    if v.is_empty() {
        return 0.0;
    }
    let mid = v.len() / 2;
    *v.select_nth_unstable_by(mid, f64::total_cmp).1
}

/// Scores of the nodes of one polyline, as `(node, score, window length, the line's mean edge length)`,
/// lengths in world units, and the zigzag its smoothing removed.
fn score_polyline(
    positions: &[DVec3],
    topology: &Topology,
    normals: &[DVec3],
    model: &HighlightModel,
    spacing: &[f64],
    edge_length: f64,
    line: &Polyline,
) -> (Vec<(u32, f32, f32, f32)>, Wiggle) {
    let n = line.nodes.len();
    if n < MIN_NODES {
        return Default::default();
    }
    let points: Vec<DVec3> = line.nodes.iter().map(|&k| model.nodes[k as usize].position).collect();
    let line_edge = mean_edge_crossed(positions, topology, model, line);
    let node_normals: Vec<DVec3> = line
        .nodes
        .iter()
        .zip(&points)
        .map(|(&k, &p)| node_normal(positions, topology, normals, model.nodes[k as usize].site, p))
        .collect();
    // Arc length at every node (and, for a loop, of the closing segment's end).
    let segments = if line.closed { n } else { n - 1 };
    let mut arc = Vec::with_capacity(segments + 1);
    arc.push(0.0);
    for j in 0..segments {
        let step = points[j].distance(points[(j + 1) % n]);
        arc.push(arc[j] + step);
    }
    let length = arc[segments];
    let d = positive_median(line.nodes.iter().map(|&k| spacing[k as usize]));
    if length.is_nan() || length <= 0.0 || d.is_nan() || d <= 0.0 {
        return Default::default();
    }
    // Local spacing per node, never below the line's median (where the lines spread apart, around a
    // critical point of the highlight distance, a sharp turn is the field's own, not a wobble), nor below
    // the edges the line crosses: where the lines are denser than the triangles, a wiggle smaller than a
    // triangle is the tessellation's, whatever it measures in spacings.
    let node_d: Vec<f64> = line.nodes.iter().map(|&k| spacing[k as usize].max(d).max(line_edge)).collect();
    // The windows too span at least as many edge lengths as spacings.
    let d = d.max(line_edge);
    let mean_segment = length / segments as f64;
    // Resample at a uniform step: the smoothing then works in arc length, not in nodes.
    let step = (mean_segment / 2.0).min(edge_length / 2.0).max(length * 1e-6);
    let samples = ((length / step).ceil() as usize).max(2);
    let step = length / samples as f64;
    let count = if line.closed { samples } else { samples + 1 };
    let mut q = Vec::with_capacity(count);
    let mut qn = Vec::with_capacity(count);
    let mut qd = Vec::with_capacity(count);
    let mut j = 0;
    for k in 0..count {
        let s = k as f64 * step;
        while j + 1 < segments && arc[j + 1] < s {
            j += 1;
        }
        let span = arc[j + 1] - arc[j];
        let t = if span > 0.0 { ((s - arc[j]) / span).clamp(0.0, 1.0) } else { 0.0 };
        let (a, b) = (j, (j + 1) % n);
        q.push(points[a].lerp(points[b], t));
        qn.push(node_normals[a].lerp(node_normals[b], t));
        let (da, db) = (node_d[a], node_d[b]);
        qd.push(da + (db - da) * t);
    }
    if count < 5 {
        return Default::default();
    }
    let ends_pos = if line.closed { Ends::Periodic } else { Ends::Odd };
    let noise_sigma = NOISE_SCALE * edge_length / step;
    let raw = q;
    let q = smooth(&raw, noise_sigma, ends_pos);
    let tangent: Vec<DVec3> = (0..count)
        .map(|i| {
            let (ia, ic) = if line.closed {
                ((i + count - 1) % count, (i + 1) % count)
            } else {
                (i.saturating_sub(1), (i + 1).min(count - 1))
            };
            (q[ic] - q[ia]).normalize_or_zero()
        })
        .collect();
    let side: Vec<DVec3> = (0..count).map(|i| qn[i].cross(tangent[i]).normalize_or_zero()).collect();
    let wiggle = (0..count).fold(Wiggle::default(), |w, i| {
        let x = (raw[i] - q[i]).dot(side[i]) / qd[i];
        if x.is_finite() {
            Wiggle { sum_sq: w.sum_sq + x * x, count: w.count + 1 }
        } else {
            w
        }
    });
    // Sideways deviation from the local cubic fit, at each window, in spacings; the largest counts.
    // Signed sideways residual from the local cubic fit at each window (NaN where it cannot judge).
    let residuals: Vec<Vec<f64>> = WINDOWS
        .iter()
        .map(|&window| {
            let half = (window * d / step / 2.0).round() as usize;
            let width = 2 * half + 1;
            if half < 2 || (line.closed && width > count / 2) || (!line.closed && width > count) {
                return vec![f64::NAN; count];
            }
            let fit = cubic_fit(&q, half, line.closed);
            let fit = refit_without_outliers(&q, fit, half, line.closed, |i, f| (q[i] - f).dot(side[i]).abs() / qd[i]);
            (0..count)
                .map(|i| {
                    let (a, b) = if line.closed {
                        ((i + count - half) % count, (i + half) % count)
                    } else {
                        (i.saturating_sub(half), (i + half).min(count - 1))
                    };
                    if tangent[a].dot(tangent[b]) < MAX_WINDOW_TURN.cos() {
                        return f64::NAN;
                    }
                    (q[i] - fit[i]).dot(side[i]) / qd[i]
                })
                .collect()
        })
        .collect();
    // A fair line's residual grows with the fourth power of the window (what a cubic misses is its fourth
    // derivative), a defect's stops growing once the window spans it: what the doubled window predicts for
    // this one is the design's share, the excess is irregularity.
    let mut deviation = vec![0.0f64; count];
    let mut window_at = vec![0.0f64; count];
    for w in 0..residuals.len() - 1 {
        for i in 0..count {
            let e = residuals[w][i];
            let wider = residuals.get(w + 1).map_or(f64::NAN, |r| r[i]);
            let excess = if wider.is_finite() {
                e - wider / 16.0
            } else if WINDOWS[w] <= MAX_UNPAIRED_WINDOW {
                e
            } else {
                f64::NAN
            };
            if excess.is_finite() && excess.abs() > deviation[i] {
                deviation[i] = excess.abs();
                window_at[i] = WINDOWS[w] * d;
            }
        }
    }
    let scores = line
        .nodes
        .iter()
        .zip(&arc)
        .map(|(&n, &s)| {
            let k = ((s / step).round() as usize).min(count - 1);
            (n, deviation[k] as f32, window_at[k] as f32, line_edge as f32)
        })
        .collect();
    (scores, wiggle)
}

/// The mean length of the mesh edges a line crosses (its edge nodes' edges); 0 for a line through vertices
/// only.
fn mean_edge_crossed(positions: &[DVec3], topology: &Topology, model: &HighlightModel, line: &Polyline) -> f64 {
    let (mut sum, mut count) = (0.0, 0usize);
    for &k in &line.nodes {
        if let NodeSite::Edge(e) = model.nodes[k as usize].site {
            if let Some(&[a, b]) = topology.edges().get(e as usize) {
                sum += positions[a as usize].distance(positions[b as usize]);
                count += 1;
            }
        }
    }
    if count > 0 {
        sum / count as f64
    } else {
        0.0
    }
}

/// The least-squares cubic through the `2·half + 1` samples around each sample, evaluated there (a
/// Savitzky–Golay filter of degree 3); NaN near the ends of an open line, where the window runs out.
fn cubic_fit(q: &[DVec3], half: usize, closed: bool) -> Vec<DVec3> {
    let n = q.len();
    let m = half as f64;
    // Centre weights of the degree-3 (= degree-2) filter: (3(3M² + 3M − 1) − 15k²) / ((2M − 1)(2M + 1)(2M + 3)).
    let norm = (2.0 * m - 1.0) * (2.0 * m + 1.0) * (2.0 * m + 3.0);
    let weights: Vec<f64> =
        (0..=half).map(|k| (3.0 * (3.0 * m * m + 3.0 * m - 1.0) - 15.0 * (k * k) as f64) / norm).collect();
    let centred = |i: usize| -> DVec3 {
        let mut sum = q[i] * weights[0];
        for (k, w) in weights.iter().enumerate().skip(1) {
            let (a, b) = if closed { ((i + n - k) % n, (i + k) % n) } else { (i - k, i + k) };
            sum += (q[a] + q[b]) * *w;
        }
        sum
    };
    if closed {
        return (0..n).map(centred).collect();
    }
    // Near the ends of an open line the window runs out: no judgement at this width there (NaN).
    (0..n).map(|i| if i >= half && i + half < n { centred(i) } else { DVec3::NAN }).collect()
}

/// Residual (in spacings) above which a sample is left out of the refit: it belongs to the wobble, not to
/// the trend the wobble is measured from.
pub const OUTLIER_SPACINGS: f64 = 0.05;

/// The window fit again, leaving out the samples whose residual `off(i, fit)` exceeds [`OUTLIER_SPACINGS`]
/// (one round of robust regression). Without it a wobble pulls the cubic of every window that contains it,
/// and the line looks irregular for half a window on either side; with it, the wobble keeps its full
/// residual and the line beside it none. Only windows that contain an outlier are refitted.
fn refit_without_outliers(
    q: &[DVec3],
    mut fit: Vec<DVec3>,
    half: usize,
    closed: bool,
    off: impl Fn(usize, DVec3) -> f64,
) -> Vec<DVec3> {
    let n = q.len();
    let outlier: Vec<bool> = (0..n).map(|i| fit[i].is_finite() && off(i, fit[i]) > OUTLIER_SPACINGS).collect();
    if !outlier.iter().any(|&o| o) {
        return fit;
    }
    // Outliers before each index, over the line three times for loops (windows reach either side).
    let mut before = vec![0u32; 3 * n + 1];
    for i in 0..3 * n {
        before[i + 1] = before[i] + u32::from(outlier[i % n]);
    }
    let index = |j: i64| -> Option<usize> {
        if closed {
            Some(j.rem_euclid(n as i64) as usize)
        } else {
            (j >= 0 && j < n as i64).then_some(j as usize)
        }
    };
    let refit: Vec<(usize, DVec3)> = (0..n)
        .filter(|&i| fit[i].is_finite())
        .filter_map(|i| {
            let (lo, hi) = if closed { (i + n - half, i + n + half + 1) } else { (i - half, i + half + 1) };
            if before[hi] == before[lo] {
                return None;
            }
            let mut ata = [[0.0f64; 4]; 4];
            let mut atb = [DVec3::ZERO; 4];
            let mut inliers = 0;
            for k in -(half as i64)..=half as i64 {
                let j = index(i as i64 + k)?;
                if outlier[j] {
                    continue;
                }
                inliers += 1;
                let t = k as f64 / half as f64;
                let powers = [1.0, t, t * t, t * t * t];
                for r in 0..4 {
                    for c in 0..4 {
                        ata[r][c] += powers[r] * powers[c];
                    }
                    atb[r] += q[j] * powers[r];
                }
            }
            // Too little trend left to fit: keep the plain fit.
            if inliers < (half + 1).max(8) {
                return None;
            }
            solve_dense(ata, atb, 1e-12).map(|coef| (i, coef[0]))
        })
        .collect();
    for (i, p) in refit {
        fit[i] = p;
    }
    fit
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::core::{testing::shapes, LightArray, Surface};

    /// A gently curved panel with an optional sinusoidal bump of amplitude `amp` in the middle.
    fn panel(amp: f64) -> (Surface, LightArray) {
        let mesh = shapes::height_field(90, 90, (-1.0, 1.0), (-1.0, 1.0), 0.25, 3, move |x: f64, y: f64| {
            let r2 = x * x + y * y;
            0.1 * (1.0 - 0.3 * x * x) + amp * (-(r2 / 0.04)).exp() * (12.0 * x).cos()
        })
        .expect("mesh");
        let light = LightArray::new(DVec3::new(0.0, 0.0, 1.0), DVec3::Z, DVec3::Y, 0.03, None).expect("light");
        (Surface::new(mesh), light)
    }

    fn max_score(amp: f64) -> f64 {
        let (surface, light) = panel(amp);
        let model = surface.highlight_lines(&light).expect("lines");
        score_lines(surface.mesh().positions(), surface.topology(), surface.normals(), &model).max_score()
    }

    #[test]
    fn fair_lines_score_low_and_a_wobble_scores_in_proportion_to_its_size() {
        let fair = max_score(0.0);
        let small = max_score(0.003);
        let large = max_score(0.006);
        assert!(fair < 0.2 * DEFAULT_THRESHOLD, "a fair panel scores {fair}");
        assert!(small > DEFAULT_THRESHOLD, "a small wobble scores {small}");
        // Linear in the defect's amplitude (the lines' deflection is), within the fair lines' own share.
        let ratio = large / small;
        assert!((1.6..2.6).contains(&ratio), "doubling the bump scales the score by {ratio}");
    }

    #[test]
    fn short_lines_and_empty_models_score_zero() {
        let (surface, _) = panel(0.0);
        let empty = HighlightModel::default();
        let s = score_lines(surface.mesh().positions(), surface.topology(), surface.normals(), &empty);
        assert_eq!(s.max_score(), 0.0);
        assert!(s.node_score.is_empty() && s.polyline_score.is_empty());
    }
}
