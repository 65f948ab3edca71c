//! The two computations that follow the user's edits off the UI thread: the exact highlight polylines for
//! the current light, and the region preview (movable vertices, crossing runs, the blue target curves).

use std::sync::atomic::AtomicBool;
use std::sync::Arc;
use std::time::Instant;

use glam::DVec3;

use rayon::prelude::*;

use crate::core::fairing::{self, region, Region};
use crate::core::highlight::{HighlightModel, Segment};
use crate::core::irregularity::{
    default_features, feature_edges, feature_mask, find_spots, mask_around, score_lines_with, threshold_above_zigzag,
    LineScores, Spot, FEATURE_RINGS,
};
use crate::core::{LightArray, Surface};
use crate::render::{LineData, LineInstance};

/// Colour of the exact highlight polylines.
pub const HIGHLIGHT_COLOR: [f32; 4] = [0.05, 0.05, 0.06, 1.0];
/// Colour of the second (crossed) array's polylines.
pub const CROSSED_COLOR: [f32; 4] = [0.45, 0.10, 0.45, 1.0];
/// Colour of the target curves (blue, as in the paper).
pub const TARGET_COLOR: [f32; 4] = [0.15, 0.45, 1.0, 1.0];
/// Colour of the movable-vertex marks.
pub const MOVABLE_COLOR: [f32; 4] = [0.95, 0.35, 0.1, 0.55];

/// Extract the highlight lines of `lights` on `surface`.
pub struct HighlightJob {
    /// The geometry.
    pub surface: Arc<Surface>,
    /// The arrays (the first, and optionally the crossed one).
    pub lights: Vec<LightArray>,
    /// The renderer's model origin.
    pub origin_world: DVec3,
    /// Identifies the request.
    pub generation: u64,
    /// Score the lines for irregularities with this threshold (and colour them as a heat map).
    pub irregularity_threshold: Option<f64>,
    /// Whether spots are listed from the mesh's own zigzag where it exceeds the threshold
    /// ([`crate::core::irregularity::threshold_above_zigzag`]).
    pub above_zigzag: bool,
    /// What the finder does with the mesh's design features, and whether they are drawn.
    pub features: FeatureOptions,
}

/// How the finder treats the mesh's design features (edges sharper than an angle, the boundary,
/// non-manifold edges), and whether the viewport draws them so that the user sees what is left out.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct FeatureOptions {
    /// Dihedral angle, degrees, above which an edge is a feature.
    pub angle_degrees: f64,
    /// Lines are not scored within [`crate::core::irregularity::FEATURE_RINGS`] rings of a feature (off by
    /// default: on the real-mesh benchmark it lost defects, BENCHMARKS.md).
    pub exclude: bool,
    /// The features are drawn over the lines.
    pub show: bool,
}

impl Default for FeatureOptions {
    fn default() -> Self {
        Self { angle_degrees: crate::core::irregularity::FEATURE_ANGLE_DEGREES, exclude: false, show: false }
    }
}

impl FeatureOptions {
    /// Per vertex of `surface`, whether the finder leaves the lines there unscored: near a feature where
    /// `exclude` is on, else nowhere ([`default_features`]).
    pub fn mask(&self, surface: &Surface) -> Vec<bool> {
        if self.exclude {
            feature_mask(surface.mesh(), surface.topology(), self.angle_degrees, FEATURE_RINGS)
        } else {
            default_features(surface)
        }
    }

    /// What the lines on show depend on (a key that compares exactly).
    pub fn key(&self) -> (u64, bool, bool) {
        (self.angle_degrees.to_bits(), self.exclude, self.show)
    }
}

/// Colour of the design features drawn over the lines ([`FeatureOptions::show`]).
pub const FEATURE_COLOR: [f32; 4] = [0.10, 0.62, 0.25, 1.0];

/// Most spots listed.
pub const MAX_SPOTS: usize = 12;

/// The irregularity finder's findings for a [`HighlightJob`].
#[derive(Debug, Clone, Default)]
pub struct Irregularities {
    /// The threshold they were found with (the one asked for, or the mesh's zigzag where that was larger and
    /// the job asked for it).
    pub threshold: f64,
    /// The mesh's own zigzag in the score's unit (the largest `LineScores::tessellation_wiggle` of the
    /// arrays): a mesh-quality figure, smoothed away before scoring.
    pub tessellation_wiggle: f64,
    /// Spots scoring at least the threshold, worst first.
    pub spots: Vec<Spot>,
    /// The worst spot whatever its score (what "Suggest region" uses when no spot reaches the threshold).
    pub worst: Option<Spot>,
}

/// What the status bar and the Mesh panel say about the lines on show.
#[derive(Debug, Clone, Copy, Default, PartialEq)]
pub struct HighlightStats {
    /// Nodes over all arrays.
    pub nodes: usize,
    /// Polylines over all arrays.
    pub polylines: usize,
    /// Nodes the grazing cut-off left out, over all arrays.
    pub grazing_left_out: u64,
    /// Lines per edge length for the first array ([`crate::core::highlight::HighlightField::lines_per_edge`]).
    pub lines_per_edge: Option<f64>,
}

/// The polylines of a [`HighlightJob`].
pub struct HighlightResult {
    /// The request's generation.
    pub generation: u64,
    /// The segments to draw (generation set to the request's).
    pub lines: Arc<LineData>,
    /// Counts of what was extracted.
    pub stats: HighlightStats,
    /// Seconds spent extracting.
    pub seconds: f64,
    /// Why extraction failed, if it did (for example a light array in the plane of the surface).
    pub error: Option<String>,
    /// The irregularity finder's results, when the job asked for them.
    pub irregularities: Option<Irregularities>,
}

/// Heat-map colour of a highlight segment scoring `score` against `threshold`: the plain line colour well
/// below the threshold, then yellow through orange to red at and above it.
pub fn heat_color(base: [f32; 4], score: f64, threshold: f64) -> [f32; 4] {
    let t = if threshold > 0.0 { (score / threshold) as f32 } else { 0.0 };
    if t.is_nan() || t <= 0.25 {
        return base;
    }
    let hot = |a: [f32; 3], b: [f32; 3], f: f32| {
        [a[0] + (b[0] - a[0]) * f, a[1] + (b[1] - a[1]) * f, a[2] + (b[2] - a[2]) * f]
    };
    let yellow = [1.0, 0.85, 0.1];
    let orange = [1.0, 0.45, 0.0];
    let red = [0.9, 0.0, 0.0];
    let c = if t < 0.6 { hot(yellow, orange, (t - 0.25) / 0.35) } else { hot(orange, red, ((t - 0.6) / 0.4).min(1.0)) };
    [c[0], c[1], c[2], 1.0]
}

/// What the line worker keeps between jobs, so that a light being dragged re-extracts into the same
/// buffers instead of allocating (and faulting in) a million nodes and their segments per frame.
#[derive(Default)]
pub struct HighlightScratch {
    /// One highlight model per array.
    models: Vec<HighlightModel>,
    /// The last few results' segments: one the window and the renderer have let go of is refilled.
    recent: Vec<Arc<LineData>>,
    /// The design features of the last surface and angle asked for: they do not change when the light
    /// moves, so a sweep with the features shown or skipped does not find them again every frame.
    features: Option<FeatureCache>,
}

/// [`HighlightScratch::features`]: a surface's features at one angle.
struct FeatureCache {
    /// The surface they were found on (weak, so the cache keeps no mesh alive, and a new surface never
    /// matches an old one's address).
    surface: std::sync::Weak<Surface>,
    /// The angle, as bits.
    angle: u64,
    /// The feature edges ([`feature_edges`]).
    edges: Vec<u32>,
    /// Per vertex, whether it lies near one ([`feature_mask`]), once asked for.
    mask: Option<Vec<bool>>,
}

impl HighlightScratch {
    /// Results kept for their buffers (the window holds the newest, the renderer perhaps one more).
    const RECENT: usize = 3;

    /// The features of `surface` at `angle_degrees`, found once per surface and angle.
    fn features(&mut self, surface: &Arc<Surface>, angle_degrees: f64) -> &mut FeatureCache {
        let current = self.features.as_ref().is_some_and(|c| {
            c.angle == angle_degrees.to_bits() && std::sync::Weak::ptr_eq(&c.surface, &Arc::downgrade(surface))
        });
        if !current {
            self.features = None;
        }
        self.features.get_or_insert_with(|| FeatureCache {
            surface: Arc::downgrade(surface),
            angle: angle_degrees.to_bits(),
            edges: feature_edges(surface.mesh(), surface.topology(), angle_degrees),
            mask: None,
        })
    }

    /// An empty segment list with the capacity of a result nobody holds any more, if there is one.
    fn recycled_instances(&mut self) -> Vec<LineInstance> {
        let free = self.recent.iter().position(|l| Arc::strong_count(l) == 1);
        let mut instances = free
            .and_then(|k| Arc::try_unwrap(self.recent.swap_remove(k)).ok())
            .map(|l| l.instances)
            .unwrap_or_default();
        instances.clear();
        instances
    }

    /// Keeps `lines` for its buffer.
    fn keep(&mut self, lines: &Arc<LineData>) {
        if self.recent.len() >= Self::RECENT {
            self.recent.remove(0);
        }
        self.recent.push(Arc::clone(lines));
    }
}

/// Runs a [`HighlightJob`], in the buffers of `scratch` (see [`HighlightScratch`]).
pub fn extract_highlights(job: HighlightJob, scratch: &mut HighlightScratch) -> HighlightResult {
    let t = Instant::now();
    let mut instances = scratch.recycled_instances();
    let features = match (job.irregularity_threshold, job.features.exclude) {
        (Some(_), true) => {
            let cache = scratch.features(&job.surface, job.features.angle_degrees);
            let edges = &cache.edges;
            cache.mask.get_or_insert_with(|| mask_around(job.surface.topology(), edges, FEATURE_RINGS)).clone()
        }
        _ => default_features(&job.surface),
    };
    let feature_lines = if job.features.show {
        scratch.features(&job.surface, job.features.angle_degrees).edges.clone()
    } else {
        Vec::new()
    };
    let models = &mut scratch.models;
    let mut stats = HighlightStats::default();
    let mut error = None;
    let mut scored = Vec::new();
    if models.len() < job.lights.len() {
        models.resize_with(job.lights.len(), HighlightModel::default);
    }
    for (k, light) in job.lights.iter().enumerate() {
        let color = if k == 0 { HIGHLIGHT_COLOR } else { CROSSED_COLOR };
        let model = &mut models[k];
        if let Err(e) = job.surface.highlight_lines_into(light, model) {
            error = Some(e.to_string());
            continue;
        }
        let model = &*model;
        stats.nodes += model.nodes.len();
        stats.polylines += model.polylines.len();
        stats.grazing_left_out = stats.grazing_left_out.saturating_add(model.grazing_left_out);
        if k == 0 {
            let mesh = job.surface.mesh();
            stats.lines_per_edge = model.field.lines_per_edge(mesh.positions(), mesh.triangles());
        }
        let scores = job.irregularity_threshold.map(|_| {
            let mesh = job.surface.mesh();
            score_lines_with(mesh.positions(), job.surface.topology(), job.surface.normals(), model, &features)
        });
        // This array's lines are coloured against the threshold its spots would be listed from.
        let threshold = match (&scores, job.irregularity_threshold) {
            (Some(sc), Some(asked)) if job.above_zigzag => Some(asked.max(sc.tessellation_wiggle)),
            (_, asked) => asked,
        };
        let instance = |s: &Segment| {
            let a = model.nodes[s.nodes[0] as usize].position;
            let b = model.nodes[s.nodes[1] as usize].position;
            match (&scores, threshold) {
                (Some(sc), Some(threshold)) => {
                    let score = sc.node_score[s.nodes[0] as usize].max(sc.node_score[s.nodes[1] as usize]) as f64;
                    let c = heat_color(color, score, threshold);
                    let width = if c == color { 1.0 } else { 1.0 + (score / threshold).min(1.0) as f32 };
                    LineInstance::new(a, b, job.origin_world, c, width)
                }
                _ => LineInstance::new(a, b, job.origin_world, color, 1.0),
            }
        };
        instances.par_extend(model.segments.par_iter().map(instance));
        if let Some(sc) = scores {
            scored.push((k, sc));
        }
    }
    if !feature_lines.is_empty() {
        let (positions, topology) = (job.surface.mesh().positions(), job.surface.topology());
        instances.extend(feature_lines.into_iter().map(|e| {
            let [a, b] = topology.edges()[e as usize];
            LineInstance::new(positions[a as usize], positions[b as usize], job.origin_world, FEATURE_COLOR, 2.0)
        }));
    }
    let irregularities = job.irregularity_threshold.map(|asked| {
        let pairs: Vec<(&HighlightModel, &LineScores)> = scored.iter().map(|(k, s)| (&models[*k], s)).collect();
        let tessellation_wiggle = threshold_above_zigzag(0.0, scored.iter().map(|(_, s)| s));
        let threshold = if job.above_zigzag { asked.max(tessellation_wiggle) } else { asked };
        let topology = job.surface.topology();
        let spots = find_spots(topology, &pairs, threshold, MAX_SPOTS);
        let worst = spots.first().cloned().or_else(|| find_spots(topology, &pairs, 0.0, 1).into_iter().next());
        Irregularities { threshold, tessellation_wiggle, spots, worst }
    });
    let lines = Arc::new(LineData { generation: job.generation, instances });
    scratch.keep(&lines);
    HighlightResult {
        generation: job.generation,
        lines,
        stats,
        seconds: t.elapsed().as_secs_f64(),
        error,
        irregularities,
    }
}

/// Preview a region: what would move and what the targets are.
pub struct PreviewJob {
    /// The geometry.
    pub surface: Arc<Surface>,
    /// The region.
    pub region: Region,
    /// The arrays.
    pub lights: Vec<LightArray>,
    /// The target mode the fairing will be asked for (the preview resolves it the same way).
    pub target_source: fairing::TargetSource,
    /// Whether the region's outer rings stay fixed (what moves depends on it).
    pub border: fairing::Border,
    /// The renderer's model origin.
    pub origin_world: DVec3,
    /// Identifies the request.
    pub generation: u64,
}

/// A target curve sampled densely, for drawing and for the quality summary.
#[derive(Debug, Clone)]
pub struct SampledTarget {
    /// Which array.
    pub light: usize,
    /// Source index.
    pub m: i64,
    /// Points along the curve from Q0 to Q1.
    pub points: Vec<DVec3>,
}

/// The region preview.
pub struct PreviewResult {
    /// The request's generation.
    pub generation: u64,
    /// Region vertex count.
    pub region_vertices: usize,
    /// The movable vertices, or why there are none.
    pub movable: Result<Arc<Vec<u32>>, String>,
    /// Runs of highlight lines through the region.
    pub crossing_runs: usize,
    /// One line per run without a target.
    pub untargeted: Vec<String>,
    /// The target curves: the OGH curves, or the level sets of the target field (pieces, one per
    /// triangle) where the fairing will use one.
    pub targets: Vec<SampledTarget>,
    /// The kind of targets the fairing will use, once resolved.
    pub target_source: Option<fairing::TargetSource>,
    /// The surface prediction's figures, where one was made.
    pub prediction: Option<fairing::PredictionReport>,
    /// How the automatic choice scored every target source on the band around the region.
    pub choice: Option<fairing::choice::TargetChoice>,
    /// The automatic choice found nothing to validate a source on: Fair will leave the region as it is.
    pub unvalidated: bool,
    /// With a free border, its own choice leaves the region as it is (or does not hold on the band next to
    /// the region, [`PreviewResult::next_band_error`]), and the region with its outer rings fixed has
    /// targets shown to improve it: those are shown, and Fair follows them ([`fairing::fair`]).
    pub fixed_border_fallback: bool,
    /// With a free border, its own choice would keep a result, but its source's error on the band next to
    /// the region (the fixed rings' validation of it, this figure in spacings) does not let it show the
    /// improvement: the fixed rings' targets are shown (or the region is left as it is), as Fair does.
    pub next_band_error: Option<f64>,
    /// Blue curves and movable marks to draw.
    pub lines: Arc<LineData>,
    /// Why the targets could not be built (the movable set may still exist).
    pub error: Option<String>,
}

/// Points per drawn target curve.
const TARGET_SAMPLES: usize = 48;

impl PreviewResult {
    /// A preview with no lines, targets or choice yet: what a region without vertices shows, where a run
    /// starts filling in, and what a failed preview reports (its `movable` says why).
    pub fn empty(generation: u64, region_vertices: usize, movable: Result<Arc<Vec<u32>>, String>) -> Self {
        Self {
            generation,
            region_vertices,
            movable,
            crossing_runs: 0,
            untargeted: Vec::new(),
            targets: Vec::new(),
            target_source: None,
            prediction: None,
            choice: None,
            unvalidated: false,
            fixed_border_fallback: false,
            next_band_error: None,
            lines: Arc::new(LineData { generation, instances: Vec::new() }),
            error: None,
        }
    }
}

/// Runs a [`PreviewJob`]; `cancel` (a newer preview was asked for) stops its surface prediction early.
pub fn preview_region(job: PreviewJob, cancel: &AtomicBool) -> PreviewResult {
    let mut result = PreviewResult::empty(job.generation, job.region.len(), Err(String::new()));
    if job.region.is_empty() {
        return result;
    }
    let sharp = crate::core::features::design_creases_of(&job.surface, &job.region);
    let movable = match region::working_region(&job.region, job.surface.topology(), job.border, &sharp).map(|(_, m)| m)
    {
        Ok(m) if m.is_empty() => {
            result.movable = Err("no vertex of the region is three rings from its border: grow the region".into());
            return result;
        }
        Ok(m) => Arc::new(m),
        Err(e) => {
            result.movable = Err(e.to_string());
            return result;
        }
    };
    let mut instances = Vec::new();
    let positions = job.surface.mesh().positions();
    let mut movable = movable;
    if !job.lights.is_empty() {
        let resolve = |border: region::Border| {
            fairing::prepare(&job.surface, &job.region, &job.lights, border).and_then(|mut prepared| {
                if cancel.load(std::sync::atomic::Ordering::Relaxed) {
                    return Err(fairing::FairingError::Cancelled);
                }
                let resolved =
                    fairing::resolve_targets(&job.surface, &mut prepared, &job.lights, job.target_source, cancel)?;
                Ok((prepared, resolved))
            })
        };
        let mut prepared = resolve(job.border);
        let folded = |p: &fairing::Prepared| {
            fairing::iteration::folded_triangles(&p.patch, &p.patch.moving_triangles()).into_iter().any(|f| f)
        };
        // As `fair` does: with a free border the region with its outer rings fixed is resolved too. Where
        // the free border's choice leaves the region as it is, the fixed rings' targets, if they are shown
        // to improve it, are the ones Fair follows; where the free border's source cannot show an
        // improvement with its error on the band next to the region (even a result on its lines), Fair
        // follows the fixed rings' targets or leaves the region as it is.
        if job.border == region::Border::Free && job.target_source == fairing::TargetSource::Auto {
            if let Ok((free, _)) = prepared.as_ref() {
                let left = free.left_as_is();
                // The free border's source on the band next to the region: the fixed rings' validation
                // alone, as `fair` reads it. A result kept to undo a fold of the input is not judged again.
                let next = match free.choice.as_ref() {
                    Some(c) if !left && !folded(free) => {
                        fairing::prepare(&job.surface, &job.region, &job.lights, region::Border::Fixed)
                            .and_then(|fixed| fairing::validate_candidates(&job.surface, &fixed, &job.lights, cancel))
                            .ok()
                            .flatten()
                            .and_then(|f| f.error_of(c.chosen))
                            .filter(|&e| c.change.is_some_and(|change| 2.0 * e >= change))
                    }
                    _ => None,
                };
                // The fixed rings' targets are resolved only where Fair may follow them.
                let fixed = if left || next.is_some() { resolve(region::Border::Fixed).ok() } else { None };
                if let Some((fixed, resolved)) = fixed {
                    if !fixed.left_as_is() || next.is_some() {
                        movable = Arc::new(
                            fixed.patch.movable.iter().map(|&v| fixed.patch.global_of_local[v as usize]).collect(),
                        );
                        result.fixed_border_fallback = !fixed.left_as_is();
                        result.next_band_error = next;
                        prepared = Ok((fixed, resolved));
                    }
                }
            }
        }
        match prepared {
            Ok((prepared, (mode, prediction))) => {
                result.crossing_runs = prepared.targets.len() + prepared.untargeted.len();
                result.target_source = Some(mode);
                result.prediction = prediction;
                result.choice = prepared.choice.clone();
                result.unvalidated = prepared.unvalidated;
                for u in &prepared.untargeted {
                    let r = fairing::UntargetedRunReport::from(u);
                    result.untargeted.push(format!("array {} line {}: {}", r.light + 1, r.m, r.reason));
                }
                let curves: Vec<SampledTarget> = if prepared.fields.is_empty() {
                    prepared
                        .targets
                        .iter()
                        .map(|t| SampledTarget {
                            light: t.light,
                            m: t.m,
                            points: (0..=TARGET_SAMPLES)
                                .map(|i| t.curve.point_at_arc_fraction(i as f64 / TARGET_SAMPLES as f64))
                                .collect(),
                        })
                        .collect()
                } else {
                    fairing::contours::field_contours(&prepared.patch, &prepared.fields, &job.lights)
                        .into_iter()
                        .map(|c| SampledTarget { light: c.light, m: c.m, points: c.points })
                        .collect()
                };
                for t in curves {
                    for w in t.points.windows(2) {
                        instances.push(
                            LineInstance::new(w[0], w[1], job.origin_world, TARGET_COLOR, 1.5).with_depth_pull(6e-5),
                        );
                    }
                    result.targets.push(t);
                }
            }
            Err(e) => result.error = Some(e.to_string()),
        }
    }
    // The movable marks first, under the target curves (the set a free border's fallback moves, if any).
    let mut marks: Vec<LineInstance> = movable
        .iter()
        .map(|&v| LineInstance::point(positions[v as usize], job.origin_world, MOVABLE_COLOR, 0.4))
        .collect();
    marks.append(&mut instances);
    result.movable = Ok(movable);
    result.lines = Arc::new(LineData { generation: job.generation, instances: marks });
    result
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::core::fairing::quality::point_segment_distance;
    use crate::core::fairing::TargetSource;

    /// The features drawn on request are those of the job's surface and angle, although the worker keeps
    /// them between jobs: a crease of about 53° is drawn at 45° and not at 60°, and a new surface (with no
    /// crease) gets its own.
    #[test]
    fn shown_features_follow_the_surface_and_the_angle_across_kept_jobs() {
        use crate::core::testing::shapes::height_field;
        let ridge = Arc::new(Surface::new(
            height_field(21, 21, (-1.0, 1.0), (-1.0, 1.0), 0.0, 0, |x, _| 0.5 * x.abs()).expect("mesh"),
        ));
        let flat =
            Arc::new(Surface::new(height_field(21, 21, (-1.0, 1.0), (-1.0, 1.0), 0.0, 0, |_, _| 0.0).expect("mesh")));
        let light = LightArray::new(DVec3::new(0.0, 0.0, 2.0), DVec3::Z, DVec3::Y, 0.1, None).expect("light");
        let job = |surface: &Arc<Surface>, angle_degrees: f64| HighlightJob {
            surface: Arc::clone(surface),
            lights: vec![light],
            origin_world: DVec3::ZERO,
            generation: 1,
            irregularity_threshold: None,
            above_zigzag: true,
            features: FeatureOptions { angle_degrees, exclude: false, show: true },
        };
        let green = |r: &HighlightResult| r.lines.instances.iter().filter(|i| i.color == FEATURE_COLOR).count();
        let mut kept = HighlightScratch::default();
        let at_45 = green(&extract_highlights(job(&ridge, 45.0), &mut kept));
        let at_60 = green(&extract_highlights(job(&ridge, 60.0), &mut kept));
        let again = green(&extract_highlights(job(&ridge, 45.0), &mut kept));
        let flat_45 = green(&extract_highlights(job(&flat, 45.0), &mut kept));
        let boundary = 4 * 20;
        assert_eq!(at_60, boundary, "only the boundary at 60°");
        assert_eq!(at_45, boundary + 20, "the boundary and the crease's 20 edges at 45°");
        assert_eq!(again, at_45);
        assert_eq!(flat_45, boundary, "the flat surface's own features");
        assert_eq!(green(&extract_highlights(job(&ridge, 45.0), &mut HighlightScratch::default())), at_45);
        // Skipping the lines near the features, the kept mask scores as a fresh one does.
        let fine = Arc::new(Surface::new(
            height_field(61, 61, (-1.0, 1.0), (-1.0, 1.0), 0.2, 3, |x, y| 0.5 * x.abs() + 0.05 * (3.0 * y).sin())
                .expect("mesh"),
        ));
        let skipping = |angle: f64| HighlightJob {
            irregularity_threshold: Some(0.1),
            features: FeatureOptions { angle_degrees: angle, exclude: true, show: false },
            ..job(&fine, angle)
        };
        let _ = extract_highlights(skipping(60.0), &mut kept);
        let kept_run = extract_highlights(skipping(45.0), &mut kept);
        let fresh_run = extract_highlights(skipping(45.0), &mut HighlightScratch::default());
        let colours = |r: &HighlightResult| r.lines.instances.iter().map(|i| i.color).collect::<Vec<_>>();
        assert_eq!(colours(&kept_run), colours(&fresh_run));
        let worst = |r: &HighlightResult| r.irregularities.as_ref().and_then(|i| i.worst.as_ref().map(|s| s.score));
        assert_eq!(worst(&kept_run), worst(&fresh_run));
        assert!(worst(&kept_run).is_some(), "the ridge's lines are scored away from the crease");
    }

    /// The line worker refills the buffers of models and segment lists it kept: a sweep (a finer array,
    /// then a coarser one, with the finder on, then a crossed pair) draws exactly what fresh buffers draw,
    /// and a list the window still holds is never reused.
    #[test]
    fn a_sweep_in_kept_buffers_draws_what_fresh_buffers_draw() {
        let surface = Arc::new(Surface::new(crate::core::testing::shapes::demo_panel(40).expect("demo")));
        let light = |spacing: f64, rotate: f64| {
            let h = DVec3::new(rotate.cos(), rotate.sin(), 0.0);
            LightArray::new(DVec3::new(0.0, 0.0, 2.0), DVec3::Z, h, spacing, None).expect("light")
        };
        let job = |lights: Vec<LightArray>, threshold: Option<f64>| HighlightJob {
            surface: Arc::clone(&surface),
            lights,
            origin_world: DVec3::ZERO,
            generation: 7,
            irregularity_threshold: threshold,
            above_zigzag: true,
            features: FeatureOptions::default(),
        };
        let jobs = [
            (vec![light(0.01, 0.0)], None),
            (vec![light(0.05, 0.3)], Some(0.1)),
            (vec![light(0.03, 0.1), light(0.03, 1.6)], None),
            (vec![light(0.02, 0.7)], None),
        ];
        let mut kept = HighlightScratch::default();
        let mut held = Vec::new();
        for (k, (lights, threshold)) in jobs.into_iter().enumerate() {
            let swept = extract_highlights(job(lights.clone(), threshold), &mut kept);
            let fresh = extract_highlights(job(lights, threshold), &mut HighlightScratch::default());
            assert!(!fresh.lines.instances.is_empty());
            assert_eq!(swept.lines.instances, fresh.lines.instances);
            assert_eq!(swept.stats, fresh.stats);
            // The window still holds the results of the even jobs: those lists must survive the later jobs.
            if k % 2 == 0 {
                held.push((swept.lines, fresh.lines.instances.clone()));
            }
        }
        for (lines, copy) in &held {
            assert_eq!(&lines.instances, copy);
        }
    }

    /// On a smooth panel the preview resolves the default mode to the predicted targets, as the fairing
    /// does, and its blue curves run where the clean surface's lines run: a tenth of the defect's error.
    /// The curves lie on the surface as it is, so they are compared seen from above (the panel is a height
    /// field), not across the dent's depth.
    #[test]
    fn the_preview_draws_the_predicted_lines_where_the_fairing_uses_them() {
        let cases = crate::core::testing::builtin_cases().expect("cases");
        let case = cases.iter().find(|c| c.name == "panel-gauss").expect("case");
        let job = PreviewJob {
            surface: Arc::new(Surface::new(case.dented.clone())),
            region: case.region.clone(),
            lights: case.lights.clone(),
            target_source: TargetSource::Auto,
            border: crate::core::fairing::Border::Fixed,
            origin_world: DVec3::ZERO,
            generation: 1,
        };
        let result = preview_region(job, &AtomicBool::new(false));
        assert_eq!(result.target_source, Some(TargetSource::Predicted), "{:?} {:?}", result.prediction, result.choice);
        assert!(result.error.is_none(), "{:?}", result.error);
        assert!(result.targets.len() > 100, "{} target pieces", result.targets.len());
        assert!(result.lines.instances.len() > result.targets.len());
        let clean = Surface::new(case.clean.clone()).highlight_lines(&case.lights[0]).expect("lines");
        let dented = Surface::new(case.dented.clone()).highlight_lines(&case.lights[0]).expect("lines");
        let flat = |p: DVec3| DVec3::new(p.x, p.y, 0.0);
        let distance = |model: &crate::core::highlight::HighlightModel, m: i64, q: DVec3| {
            let q = flat(q);
            model
                .segments
                .iter()
                .filter(|s| s.m == m)
                .map(|s| {
                    let [a, b] = s.nodes.map(|n| flat(model.nodes[n as usize].position));
                    point_segment_distance(q, a, b)
                })
                .fold(f64::INFINITY, f64::min)
        };
        let (mut to_clean, mut to_dented, mut count) = (0.0, 0.0, 0);
        for t in &result.targets {
            assert_eq!(t.points.len(), 2);
            let mid = (t.points[0] + t.points[1]) / 2.0;
            to_clean += distance(&clean, t.m, mid).powi(2);
            to_dented += distance(&dented, t.m, mid).powi(2);
            count += 1;
        }
        let s = case.lights[0].spacing();
        let (to_clean, to_dented) = ((to_clean / count as f64).sqrt() / s, (to_dented / count as f64).sqrt() / s);
        assert!(
            to_clean < 0.1 * to_dented,
            "targets {to_clean:.4} s from the clean lines, {to_dented:.4} s from the dented"
        );
        // Fairing (as the app's worker does, default parameters) brings the lines onto these curves, as the
        // summary after a fairing measures it.
        let before = Surface::new(case.dented.clone());
        let cancel = std::sync::atomic::AtomicBool::new(false);
        let params = fairing::FairingParams::default();
        let out = fairing::fair(&before, &case.region, &case.lights, &params, &mut |_| {}, &cancel).expect("fair");
        assert_eq!(out.report.params.target_source, TargetSource::Predicted);
        let mut after = before.clone();
        after.set_positions(out.positions).expect("positions");
        let summary =
            crate::app::QualitySummary::measure(&before, &after, &case.region, &case.lights, &result.targets, 0.0);
        assert!(
            summary.target_rms_after < 0.25 * summary.target_rms_before,
            "deviation from the targets {:.4} s -> {:.4} s",
            summary.target_rms_before,
            summary.target_rms_after
        );
    }
}
