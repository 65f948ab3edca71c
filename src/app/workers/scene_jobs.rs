//! The line job that follows the user's edits off the UI thread: the exact highlight polylines for the
//! current light, with the irregularities and the features where they are asked for. The region preview
//! is [`super::preview`].

use std::sync::Arc;
use std::time::Instant;

use glam::DVec3;

use rayon::prelude::*;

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

#[cfg(test)]
mod tests {
    use super::*;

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
}
