//! Resolving the requested target source into the targets of a run: for [`TargetSource::Auto`], the
//! candidate that predicts a hidden band of known rings best ([`super::choice`]), with the do-no-harm
//! rule; for an explicit source, its own targets.

use std::sync::atomic::AtomicBool;

use super::energy::TargetSource;
use super::fill_memo::FillMemo;
use super::iteration::folded_triangles;
use super::line_distance::MeshLines;
use super::patch::Patch;
use super::prepare::{field_targets, Prepared};
use super::report::PredictionReport;
use super::targets::RunTarget;
use super::{anisotropy, choice, line_change, predict, region, validation, FairingError};
use crate::core::light::LightArray;
use crate::core::mesh::surface::Surface;

/// Field targets take over from the OGH curves (where [`TargetSource::Predicted`] was asked for but no
/// prediction can be made) where the runs through the region,
/// weighted by their length, are on average this many times longer than the region is wide (twice its
/// inradius). Round regions measure 0.84–1.0 on the quality benchmark, the elongated scratch 2.9.
pub const FIELD_ELONGATION: f64 = 1.5;

/// What a request for [`TargetSource::Predicted`] falls back to where the surface cannot be predicted, for
/// this region and these runs: [`TargetSource::Field`] where the
/// runs are much longer than the region is wide (see [`FIELD_ELONGATION`]), else [`TargetSource::Ogh`].
/// The width is twice the inradius, measured in rings from the outside times the mean edge length.
///
/// Why: an OGH curve knows only its two ends. A run whose ends are far apart compared with its distance to
/// the region's border is better determined by the lines beside it, which the field's bi-harmonic fill
/// uses; across the same region the runs are short and the OGH curves do better (BENCHMARKS.md).
pub fn choose_target_source(patch: &Patch, targets: &[RunTarget]) -> TargetSource {
    let inradius = region_inradius(patch);
    let (sum, sum_sq) = targets.iter().fold((0.0, 0.0), |(s, q), t| {
        let (a, b) = t.curve.end_points();
        let chord = a.distance(b);
        (s + chord, q + chord * chord)
    });
    if !(inradius > 0.0 && sum > 0.0) {
        return TargetSource::Ogh;
    }
    // Length-weighted mean chord: the long runs, which carry most of the nodes, decide.
    let mean_chord = sum_sq / sum;
    if mean_chord > FIELD_ELONGATION * 2.0 * inradius {
        TargetSource::Field
    } else {
        TargetSource::Ogh
    }
}

/// The largest distance from a region vertex to the outside: its ring count ([`region::distance_to_outside`])
/// times the mean edge length.
fn region_inradius(patch: &Patch) -> f64 {
    let rings = region::distance_to_outside(&patch.region, patch.surface.topology());
    let deepest = rings.iter().copied().filter(|&r| r != u32::MAX).max().unwrap_or(0);
    f64::from(deepest) * patch.surface.mean_edge_length()
}

/// Decides the target source for `requested` and builds what it needs: for [`TargetSource::Auto`] the
/// validated choice (the baseline where nothing can be validated), for [`TargetSource::Predicted`] the
/// surface prediction ([`predict::predict_targets`]), for the field sources
/// `prepared.fields`. Returns the mode resolved (never `Auto`) and the prediction's figures where one was
/// made. The fairing and the app's target preview both call it, so the preview shows what the fairing
/// will aim at.
pub fn resolve_targets(
    surface: &Surface,
    prepared: &mut Prepared,
    lights: &[LightArray],
    requested: TargetSource,
    cancel: &AtomicBool,
) -> Result<(TargetSource, Option<PredictionReport>), FairingError> {
    // The fills the choice makes, each made once (the validation's and the chosen source's can coincide).
    let memo = FillMemo::default();
    prepared.fields.clear();
    prepared.present_lines.clear();
    prepared.choice = None;
    prepared.unvalidated = false;
    let with_runs = arrays_with_runs(prepared, lights);
    if requested == TargetSource::Auto {
        if !lights.is_empty() {
            if let Some(mode) = choose_by_validation(surface, prepared, lights, &with_runs, &memo, cancel)? {
                return Ok((mode, None));
            }
        }
        // Nothing to validate on (the band around the region cannot be hidden or holds no line, or the
        // winner's targets cannot be built): no source, the baseline included, can show that it improves
        // the region, so the run leaves it as it is (do no harm). The baseline's fill is the preview: what
        // the app's "Use the baseline" would do.
        let baseline = predict::fill_targets(
            surface,
            &prepared.region,
            &prepared.patch,
            lights,
            &with_runs,
            0,
            anisotropy::Anisotropy::ISOTROPIC,
            &memo,
            cancel,
        )?;
        prepared.fields = baseline.map(|(fields, _)| fields).unwrap_or_default();
        prepared.unvalidated = true;
        return Ok((TargetSource::Baseline, None));
    }
    let prediction = if requested == TargetSource::Predicted && !lights.is_empty() {
        predict::predict_targets(surface, &prepared.region, &prepared.patch, lights, &with_runs, &memo, cancel)?
    } else {
        None
    };
    let figures = prediction.as_ref().map(|p| PredictionReport {
        grow_rings: p.grow_rings,
        spread: p.spread,
        stiffness_ratio: p.anisotropy.ratio(),
    });
    let mut mode = match (requested, prediction) {
        // Asked for explicitly, the prediction is used however far the two predictions spread.
        (TargetSource::Predicted, Some(p)) => {
            prepared.fields = p.fields;
            TargetSource::Predicted
        }
        (TargetSource::Predicted, None) => choose_target_source(&prepared.patch, &prepared.targets),
        (chosen, _) => chosen,
    };
    if mode == TargetSource::Field {
        prepared.fields = match field_targets(&prepared.patch, lights, cancel) {
            Ok(fields) => fields,
            Err(e) if requested == TargetSource::Field || e == FairingError::Cancelled => return Err(e),
            // Chosen automatically: a fill that fails leaves the OGH curves, below.
            Err(_) => Vec::new(),
        };
        // The automatic choice keeps the OGH curves unless every array with runs here has a field target
        // (the field is left out where the highlight distance is undefined or changes side in the region):
        // an array without either would lose its highlight term.
        let with_runs = (0..lights.len()).filter(|&k| prepared.targets.iter().any(|t| t.light == k));
        let covered = with_runs.clone().all(|k| prepared.fields.iter().any(|f| f.light == k));
        if requested != TargetSource::Field && !(covered && with_runs.count() > 0) {
            mode = TargetSource::Ogh;
            prepared.fields.clear();
        }
    }
    Ok((mode, figures))
}

/// The arrays of `lights` with runs through the region of `prepared` (with a target or not).
pub(super) fn arrays_with_runs(prepared: &Prepared, lights: &[LightArray]) -> Vec<bool> {
    (0..lights.len())
        .map(|k| prepared.targets.iter().any(|t| t.light == k) || prepared.untargeted.iter().any(|u| u.light == k))
        .collect()
}

/// The automatic choice's validation alone: every candidate's score on the hidden band, exactly as
/// [`resolve_targets`] with [`TargetSource::Auto`] first computes them for `prepared` (bit for bit: the
/// same fills, made afresh), without building the winner's targets. `Ok(None)` where nothing can be
/// validated (no array, or the band cannot be hidden or holds no line). A free border's run reads the
/// error of its source on the band next to the region from it, where the fixed rings' whole run would
/// cost a fairing more (`iteration::fair`).
pub fn validate_candidates(
    surface: &Surface,
    prepared: &Prepared,
    lights: &[LightArray],
    cancel: &AtomicBool,
) -> Result<Option<choice::TargetChoice>, FairingError> {
    if lights.is_empty() {
        return Ok(None);
    }
    let with_runs = arrays_with_runs(prepared, lights);
    let mesh_lines = whole_mesh_lines(surface, lights);
    let validation =
        validate_prepared(surface, prepared, lights, &with_runs, &mesh_lines, &FillMemo::default(), cancel)?;
    Ok(validation.map(|v| v.choice))
}

/// The whole mesh's lines per array: where a line the patches lack runs, as the score finds it (drawn
/// only if a patch lacks one).
pub(super) fn whole_mesh_lines<'a>(surface: &'a Surface, lights: &[LightArray]) -> Vec<Option<MeshLines<'a>>> {
    lights.iter().map(|l| Some(MeshLines::lazy(surface, l))).collect()
}

/// [`validation::validate`] for the region and patch of `prepared`: the one call both the automatic
/// choice and [`validate_candidates`] make, so that their scores agree.
fn validate_prepared(
    surface: &Surface,
    prepared: &Prepared,
    lights: &[LightArray],
    with_runs: &[bool],
    mesh_lines: &[Option<MeshLines>],
    memo: &FillMemo,
    cancel: &AtomicBool,
) -> Result<Option<validation::Validation>, FairingError> {
    validation::validate(
        surface,
        &prepared.region,
        &prepared.patch,
        lights,
        with_runs,
        prepared.mean_edge_length,
        mesh_lines,
        memo,
        cancel,
    )
}

/// [`TargetSource::Auto`] by validation ([`choice`]): scores every candidate on the hidden band, builds the
/// winner's targets into `prepared` and returns the mode they need ([`TargetSource::Baseline`] for the
/// baseline's fill, or where no candidate tells the defect from its surroundings); `Ok(None)` where the
/// band cannot be hidden or the winner's targets cannot be built (the caller then runs the baseline).
fn choose_by_validation(
    surface: &Surface,
    prepared: &mut Prepared,
    lights: &[LightArray],
    with_runs: &[bool],
    memo: &FillMemo,
    cancel: &AtomicBool,
) -> Result<Option<TargetSource>, FairingError> {
    use choice::Candidate;
    let mesh_lines = whole_mesh_lines(surface, lights);
    let Some(validation) = validate_prepared(surface, prepared, lights, with_runs, &mesh_lines, memo, cancel)? else {
        return Ok(None);
    };
    let mut choice = validation.choice;
    let patch = &prepared.patch;
    let models: Vec<crate::core::highlight::HighlightModel> =
        lights.iter().map(|l| patch.surface.highlight_lines(l).unwrap_or_default()).collect();
    // The fill the tail test made, kept in case it is the one chosen.
    let mut made: Option<validation::BaselineTail> = None;
    if prepared.border == region::Border::Fixed && choice.chosen.is_baseline() {
        // The baseline's data are the region's own fixed rings, which the validation cannot judge.
        made = validation::tail_of_baseline(
            surface,
            &prepared.region,
            patch,
            &choice,
            validation.anisotropy,
            &models,
            lights,
            with_runs,
            memo,
            cancel,
        )?;
        choice.tail = made.as_ref().map(|t| (t.change, t.error));
    }
    // Struck out so far: the baseline where its tail showed, then any source that cannot be compared with
    // the region's lines.
    let mut excluded: Vec<Candidate> = Vec::new();
    if choice.baseline_struck_by_tail() {
        excluded.push(choice.chosen);
        if !choice.choose_excluding(&excluded) {
            // No other candidate validated: the baseline stays.
            excluded.clear();
        }
    }
    let with = |k: usize| with_runs.get(k).copied().unwrap_or(false);
    let (mode, fields, lines) = loop {
        let (mode, fields, lines) = match choice.chosen {
            Candidate::Ogh => {
                // The OGH curves are followed only where they reach most of the region's lines.
                choice.ogh_coverage = line_change::ogh_coverage(patch, &models, &prepared.targets, with_runs);
                if choice.ogh_coverage.is_some_and(|c| c >= choice::MIN_COVERAGE) {
                    break (TargetSource::Ogh, Vec::new(), Vec::new());
                }
                excluded.push(Candidate::Ogh);
                if !choice.choose_excluding(&excluded) {
                    return Ok(None);
                }
                continue;
            }
            Candidate::Field => {
                let fields = field_targets(patch, lights, cancel)?;
                let lines = line_change::target_lines(patch, &models, &fields, lights);
                (TargetSource::Field, fields, lines)
            }
            Candidate::Fill { margin, anisotropic } => {
                let mode = if margin > 0 { TargetSource::Predicted } else { TargetSource::Baseline };
                match made.take().filter(|t| t.fill == choice.chosen) {
                    // The tail test's fill, made once: the same fields and lines as a fresh one.
                    Some(t) => match predict::fields_of_predicted(patch, lights, with_runs, &t.predicted) {
                        fields if fields.is_empty() => return Ok(None),
                        fields => (mode, fields, t.lines),
                    },
                    None => {
                        let a = if anisotropic { validation.anisotropy } else { anisotropy::Anisotropy::ISOTROPIC };
                        match predict::fill_targets(
                            surface,
                            &prepared.region,
                            patch,
                            lights,
                            with_runs,
                            margin,
                            a,
                            memo,
                            cancel,
                        )? {
                            Some((fields, predicted)) => {
                                (mode, fields, line_change::surface_lines(patch, &predicted, lights, with))
                            }
                            None => return Ok(None),
                        }
                    }
                }
            }
        };
        // A source whose lines in the region mostly have no line of their index among the present ones (or
        // the other way round) draws lines the region does not have: its change cannot be measured on most
        // of them, so it cannot show that it improves the region. The next candidate is tried.
        // So does a fill whose lines cannot be drawn at all for an array with runs here (they would exceed
        // the node budget: the fill turns the surface towards grazing the light plane): none can be compared.
        let undrawn = matches!(choice.chosen, Candidate::Fill { .. })
            && (0..lights.len()).any(|k| with(k) && lines.get(k).is_none_or(Option::is_none));
        let measured =
            line_change::source_change(patch, &models, &lines, lights, &mesh_lines, surface.mesh().triangles());
        let compared = measured.compared;
        let coverage = if undrawn { Some(0.0) } else { compared.coverage };
        if let Some(c) = coverage.filter(|&c| c < choice::MIN_COVERAGE) {
            choice.uncomparable.push((choice.chosen, c));
            excluded.push(choice.chosen);
            if !choice.choose_excluding(&excluded) {
                // No source left that the region's lines can be compared with.
                break (TargetSource::Baseline, Vec::new(), Vec::new());
            }
            continue;
        }
        choice.change_coverage = compared.coverage;
        choice.change = measured.change;
        choice.unconfirmed = measured.unconfirmed;
        break (mode, fields, lines);
    };
    let comparable = !choice.nothing_comparable();
    // The fills' and the field's change was measured with their coverage above.
    if !comparable {
        choice.change = None;
    } else if choice.chosen == Candidate::Ogh {
        choice.change = line_change::ogh_change(patch, &models, &prepared.targets, lights);
    }
    // A fold is a defect whatever the lines say: it is always undone.
    let folded = folded_triangles(patch, &patch.moving_triangles()).into_iter().any(|f| f);
    choice.do_no_harm = !folded
        && (!comparable || choice.change.is_some_and(|c| !choice::shown_to_improve(c, choice.expected_error(), 0.0)));
    let (mode, fields) = if choice.do_no_harm && (mode != TargetSource::Baseline || !comparable) {
        // The baseline's fill, for the preview: it is what the run will do.
        let baseline = predict::fill_targets(
            surface,
            &prepared.region,
            patch,
            lights,
            with_runs,
            0,
            anisotropy::Anisotropy::ISOTROPIC,
            memo,
            cancel,
        )?;
        (TargetSource::Baseline, baseline.map(|(fields, _)| fields).unwrap_or_default())
    } else {
        (mode, fields)
    };
    // With the baseline the fields only show its lines in the preview; the run does not follow them.
    prepared.fields = fields;
    prepared.source_lines = lines;
    prepared.present_lines = models;
    prepared.choice = Some(choice);
    Ok(Some(mode))
}
