//! The region preview off the UI thread: what a Fair click would do with the region (the movable
//! vertices, the crossing runs, the blue target curves, the target source's validation), prepared and
//! resolved as [`fairing::fair`] does.

use std::sync::atomic::AtomicBool;
use std::sync::Arc;

use glam::DVec3;

use super::scene_jobs::{MOVABLE_COLOR, TARGET_COLOR};
use crate::core::fairing::{self, region, Region};
use crate::core::{LightArray, Surface};
use crate::render::{LineData, LineInstance};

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
    /// The grazing cut-off (degrees) the region's lines were drawn with, where the arrays' own exceeded
    /// the node budget: Fair draws them alike ([`fairing::prepare_within_budget`]).
    pub grazing_cut_off: Option<f64>,
    /// Blue curves and movable marks to draw.
    pub lines: Arc<LineData>,
    /// Why the targets could not be built (the movable set may still exist).
    pub error: Option<String>,
}

/// Points per drawn target curve.
const TARGET_SAMPLES: usize = 48;

/// One border's preparation in the preview, as Fair would make it.
struct Resolved {
    prepared: fairing::Prepared,
    /// The target source and prediction resolved on it, or why its lines could not be drawn within the
    /// node budget (nothing resolved then).
    outcome: Result<(fairing::TargetSource, Option<fairing::PredictionReport>), String>,
    /// The arrays its lines were drawn with (cut where a grazing cut-off was needed).
    lights: Vec<LightArray>,
    /// That cut-off (degrees), where one was needed.
    grazing_cut_off: Option<f64>,
}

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
            grazing_cut_off: None,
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
        // Prepared as Fair prepares its runs: with the least grazing cut-off that draws the lines within
        // the node budget, where they need one (`fairing::prepare_within_budget`).
        let params_for = |border: region::Border| fairing::FairingParams {
            border,
            target_source: job.target_source,
            ..fairing::FairingParams::default()
        };
        let prepare_for = |border: region::Border| {
            fairing::prepare_within_budget(&job.surface, &job.region, &job.lights, &params_for(border))
        };
        let resolve = |budgeted: fairing::BudgetedPreparation| -> Result<Resolved, fairing::FairingError> {
            if cancel.load(std::sync::atomic::Ordering::Relaxed) {
                return Err(fairing::FairingError::Cancelled);
            }
            let lights = budgeted.lights(&job.lights).to_vec();
            let grazing_cut_off = budgeted.grazing_cut_off;
            let mut prepared = budgeted.prepared;
            let outcome = match budgeted.lines_unavailable {
                Some(why) => Err(why),
                None => {
                    let (mut mode, prediction) =
                        fairing::resolve_targets(&job.surface, &mut prepared, &lights, job.target_source, cancel)?;
                    // Where the band leaves the region as it is, Fair asks holes like the region whether the
                    // baseline's fill improves it (`fairing::probe::baseline_on_probes`); so does the preview.
                    if let Some(mut choice) = prepared.choice.take() {
                        if fairing::probe::baseline_on_probes(&job.surface, &prepared, &lights, &mut choice, cancel)?
                            .is_some()
                        {
                            mode = fairing::TargetSource::Baseline;
                        }
                        prepared.choice = Some(choice);
                    }
                    Ok((mode, prediction))
                }
            };
            Ok(Resolved { prepared, outcome, lights, grazing_cut_off })
        };
        let mut prepared = prepare_for(job.border).and_then(resolve);
        let folded = |p: &fairing::Prepared| {
            fairing::iteration::folded_triangles(&p.patch, &p.patch.moving_triangles()).into_iter().any(|f| f)
        };
        // As `fair` does: with a free border the region with its outer rings fixed is resolved too. Where
        // the free border's choice leaves the region as it is, the fixed rings' targets, if they are shown
        // to improve it, are the ones Fair follows; where the free border's source cannot show an
        // improvement with its error on the band next to the region (even a result on its lines), Fair
        // follows the fixed rings' targets or leaves the region as it is.
        if job.border == region::Border::Free && job.target_source == fairing::TargetSource::Auto {
            if let Ok(Resolved { prepared: free, outcome: Ok(_), .. }) = prepared.as_ref() {
                let left = free.left_as_is();
                // The free border's source on the band next to the region: the fixed rings' validation
                // alone, as `fair` reads it. A result kept to undo a fold of the input is not judged again.
                // The preview cannot know how close Fair's result will come to its targets, so it shows
                // the refusal only where even a result on them could not show the improvement (Fair may
                // refuse more: `TargetChoice::surely_improves_with` with the result's own distance).
                let mut fixed_prepared = None;
                let next = match free.choice.as_ref() {
                    Some(c) if !left && !folded(free) => {
                        fixed_prepared = prepare_for(region::Border::Fixed).ok();
                        fixed_prepared
                            .as_ref()
                            .filter(|fixed| fixed.lines_unavailable.is_none())
                            .and_then(|fixed| {
                                fairing::validate_candidates(
                                    &job.surface,
                                    &fixed.prepared,
                                    fixed.lights(&job.lights),
                                    cancel,
                                )
                                .ok()
                                .flatten()
                            })
                            .and_then(|f| f.error_of(c.chosen))
                            .filter(|&e| c.change.is_some_and(|change| 2.0 * e >= change))
                    }
                    _ => None,
                };
                // The fixed rings' targets are resolved only where Fair may follow them (on the
                // preparation the check above made, where it made one).
                let fixed = if left || next.is_some() {
                    fixed_prepared
                        .map_or_else(|| prepare_for(region::Border::Fixed), Ok)
                        .and_then(resolve)
                        .ok()
                        .filter(|f| f.outcome.is_ok())
                } else {
                    None
                };
                if let Some(fixed) = fixed {
                    if !fixed.prepared.left_as_is() || next.is_some() {
                        movable = Arc::new(
                            fixed
                                .prepared
                                .patch
                                .movable
                                .iter()
                                .map(|&v| fixed.prepared.patch.global_of_local[v as usize])
                                .collect(),
                        );
                        result.fixed_border_fallback = !fixed.prepared.left_as_is();
                        result.next_band_error = next;
                        prepared = Ok(fixed);
                    }
                }
            }
        }
        match prepared {
            Ok(Resolved { outcome: Err(why), grazing_cut_off, .. }) => {
                result.grazing_cut_off = grazing_cut_off;
                result.unvalidated = true;
                result.error = Some(format!(
                    "The lines around the region cannot be drawn within the node budget, even with a {}° grazing \
                     cut-off ({why}): Fair leaves the region as it is.",
                    fairing::GRAZING_FALLBACK_DEGREES[fairing::GRAZING_FALLBACK_DEGREES.len() - 1]
                ));
            }
            Ok(Resolved { prepared, outcome: Ok((mode, prediction)), lights, grazing_cut_off }) => {
                result.grazing_cut_off = grazing_cut_off;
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
                    fairing::contours::field_contours(&prepared.patch, &prepared.fields, &lights)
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

    /// Where the region's lines cannot be drawn within the node budget even with the least fallback
    /// cut-off that would be tried (an array far denser than the triangles, facing the part, so that no
    /// cut-off removes its nodes), Fair leaves the region as it is and says why; the preview says the same
    /// before Fair, instead of the budget's bare error, and shows no targets.
    #[test]
    fn the_preview_says_fair_leaves_the_region_where_no_cut_off_fits_the_node_budget() {
        let cases = crate::core::testing::builtin_cases().expect("cases");
        let case = cases.iter().find(|c| c.name == "panel-gauss").expect("case");
        let light = case.lights[0];
        let dense =
            LightArray::new(light.origin(), light.plane_normal(), light.direction(), light.spacing() / 2e4, None)
                .expect("light");
        let surface = Arc::new(Surface::new(case.dented.clone()));
        let last = fairing::GRAZING_FALLBACK_DEGREES[fairing::GRAZING_FALLBACK_DEGREES.len() - 1];
        assert!(
            matches!(
                surface.highlight_lines(&dense.with_grazing(last).expect("cut-off")),
                Err(crate::core::highlight::HighlightError::TooManyNodes { .. })
            ),
            "the array must exceed the node budget even with the largest fallback cut-off"
        );
        let outcome = fairing::fair(
            &surface,
            &case.region,
            &[dense],
            &fairing::FairingParams::default(),
            &mut |_| {},
            &AtomicBool::new(false),
        )
        .expect("fair");
        assert!(outcome.report.lines_unavailable.is_some() && outcome.report.left_as_is());
        let job = PreviewJob {
            surface,
            region: case.region.clone(),
            lights: vec![dense],
            target_source: TargetSource::Auto,
            border: crate::core::fairing::Border::Fixed,
            origin_world: DVec3::ZERO,
            generation: 1,
        };
        let result = preview_region(job, &AtomicBool::new(false));
        assert!(result.unvalidated);
        assert!(result.targets.is_empty() && result.target_source.is_none());
        let error = result.error.expect("says why");
        assert!(error.contains("Fair leaves the region as it is"), "{error}");
        assert_eq!(result.movable.expect("movable").len(), outcome.report.movable_vertices);
    }
}
