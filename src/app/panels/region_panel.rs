//! The Region panel: the region tools (lasso, polygon, brush), grow/shrink/clear, and the preview of
//! what a Fair click would do with the region (movable vertices, crossing lines, the chosen targets).

use egui::Color32;

use crate::app::state::RegionEdit;
use crate::app::tools::Tool;
use crate::app::workers::preview::PreviewResult;
use crate::core::fairing::TargetSource;

/// What the Region panel asks the window to do.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub(crate) enum RegionAction {
    /// Grow the region by one ring (one undo step).
    Grow,
    /// Shrink it by one ring.
    Shrink,
    /// Clear it.
    Clear,
    /// Fair with the bi-Laplacian baseline instead (the preview found no targets to follow).
    UseBaseline,
}

/// The Region panel over the region and its tools, with the current `preview` of the region (none while
/// it computes); what the user asked for that needs the rest of the window.
pub(crate) fn region_ui(
    region_edit: &mut RegionEdit,
    preview: Option<&PreviewResult>,
    ui: &mut egui::Ui,
) -> Option<RegionAction> {
    let mut action = None;
    ui.heading("Region");
    ui.horizontal(|ui| {
        ui.selectable_value(&mut region_edit.tool, Tool::Navigate, "Navigate");
        ui.selectable_value(&mut region_edit.tool, Tool::Lasso, "Lasso");
        ui.selectable_value(&mut region_edit.tool, Tool::PolygonLasso, "Polygon");
        ui.selectable_value(&mut region_edit.tool, Tool::Brush, "Brush");
    });
    if region_edit.tool == Tool::Brush {
        ui.add(egui::Slider::new(&mut region_edit.brush_radius_px, 3.0..=200.0).logarithmic(true).text("brush radius"));
    }
    ui.label("Shift adds, Ctrl subtracts; right drag orbits in lasso tools.");
    ui.horizontal(|ui| {
        if ui.button("Grow").clicked() {
            action = Some(RegionAction::Grow);
        }
        if ui.button("Shrink").clicked() {
            action = Some(RegionAction::Shrink);
        }
        if ui.button("Clear").clicked() {
            action = Some(RegionAction::Clear);
        }
    });
    let (mut use_baseline, mut grow) = (false, false);
    if !region_edit.region.is_empty() {
        match preview {
            Some(p) => {
                ui.label(format!("{} vertices", p.region_vertices));
                match &p.movable {
                    Ok(m) => {
                        ui.label(format!("{} movable", m.len()));
                    }
                    Err(e) => {
                        ui.colored_label(Color32::LIGHT_RED, format!("no movable vertices: {e}"));
                    }
                }
                ui.label(format!("{} crossing lines", p.crossing_runs));
                if let Some(degrees) = p.grazing_cut_off {
                    ui.label(format!("lines drawn with a {degrees}° grazing cut-off")).on_hover_text(
                        "Without one, the lines around the region graze the surface so densely that they exceed \
                         the node budget. Fair draws them with the same cut-off (the least that fits): lines that \
                         graze cross few triangles each and carry nothing to follow.",
                    );
                }
                if let Some(mode) = p.target_source {
                    ui.label(target_source_label(mode, p.prediction, p.choice.as_ref())).on_hover_text(
                        "The blue lines are the targets the fairing will use. Automatic: every target source \
                             (the paper's OGH curves, the filled highlight field, fills of the surface from \
                             margins of several widths, isotropic or soft across the part's bend, and the \
                             bi-Laplacian baseline's own fill) predicts a band of rings just outside the region \
                             from further out; the one that lands closest to the known lines is used.",
                    );
                }
                if p.unvalidated {
                    ui.colored_label(
                        Color32::YELLOW,
                        "No band of known lines around the region to check a target source on (it reaches the \
                         mesh's border or non-manifold edges all round, or no line crosses its surroundings): \
                         Fair leaves the region as it is. Use the baseline, or grow the region.",
                    );
                    (use_baseline, grow) = baseline_or_larger_region(ui);
                }
                if let Some(next) = p.next_band_error {
                    ui.colored_label(
                        Color32::YELLOW,
                        format!(
                            "Free border: its target source predicts the band next to the region only to {next:.4} \
                             spacings, and with that error even a result on its lines would not show an \
                             improvement. Fair keeps the region's outer two rings fixed instead{}.",
                            if p.fixed_border_fallback { "" } else { ", and leaves the region as it is" }
                        ),
                    );
                } else if p.fixed_border_fallback {
                    ui.colored_label(
                        Color32::YELLOW,
                        "Free border: no target source could be shown to improve the region on the band past \
                         the rings a free border moves. With the region's outer two rings fixed, one can, on the \
                         band next to the region: Fair follows it and keeps the result where it shows the improvement even in \
                         the worst case (the marks show the vertices that move).",
                    );
                }
                if let Some(choice) = p.choice.clone() {
                    validation_ui(ui, &choice);
                    let just_faired =
                        matches!(region_edit.history.last(), Some(crate::app::history::Change::Geometry { .. }));
                    if choice.do_no_harm && just_faired {
                        // After a Fair the same verdict means the region now fits its surroundings.
                        ui.label(
                            "Faired: the region's lines now fit their surroundings as well as any target \
                                 source predicts them; another Fair would leave it as it is.",
                        );
                    } else if choice.do_no_harm {
                        ui.colored_label(
                            Color32::YELLOW,
                            "No target source predicts the surroundings better than the region already fits \
                                 them: Fair leaves the region as it is rather than make it worse. Use the \
                                 baseline, or grow the region if the defect reaches past it.",
                        );
                        (use_baseline, grow) = baseline_or_larger_region(ui);
                    }
                }
                if !p.untargeted.is_empty() {
                    ui.colored_label(Color32::YELLOW, format!("{} runs without targets:", p.untargeted.len()));
                    for u in p.untargeted.iter().take(5) {
                        ui.small(u);
                    }
                }
                if let Some(e) = &p.error {
                    ui.colored_label(Color32::LIGHT_RED, e);
                }
            }
            None => {
                ui.horizontal(|ui| {
                    ui.spinner();
                    ui.label(format!("{} vertices; computing targets…", region_edit.region.len()));
                });
            }
        }
    } else {
        ui.label("No region: pick the Lasso and draw around the irregularity.");
    }
    if use_baseline {
        action = Some(RegionAction::UseBaseline);
    }
    if grow {
        action = Some(RegionAction::Grow);
    }
    action
}

/// What the panel proposes where Fair would leave the region as it is: the baseline, or a larger region.
/// Returns which of the two was clicked.
fn baseline_or_larger_region(ui: &mut egui::Ui) -> (bool, bool) {
    ui.horizontal(|ui| (ui.button("Use the baseline").clicked(), ui.button("Grow the region").clicked())).inner
}

/// Every candidate's validation error on the band around the region, the chosen one marked.
fn validation_ui(ui: &mut egui::Ui, choice: &crate::core::fairing::choice::TargetChoice) {
    use crate::core::fairing::choice::{improves, shown_to_improve};
    egui::CollapsingHeader::new(format!("validation: {} band nodes", choice.band_nodes)).id_salt("validation").show(
        ui,
        |ui| {
            for c in &choice.candidates {
                let text = match c.validation_error {
                    Some(e) => format!("{}: {e:.4} s", c.name),
                    None => format!("{}: cannot predict the band", c.name),
                };
                if c.candidate == choice.chosen {
                    ui.strong(format!("▶ {text}"));
                } else {
                    ui.label(text);
                }
            }
            if let Some(coverage) =
                choice.ogh_coverage.filter(|_| choice.chosen != crate::core::fairing::choice::Candidate::Ogh)
            {
                ui.label(format!(
                    "the OGH curves validated best but reach only {:.0}% of the region's lines: not followed",
                    100.0 * coverage
                ));
            }
            // A line source that validated below the fill followed, but not by the margin it must show.
            if let Some(line) = choice.undercut_line_source() {
                ui.label(format!(
                    "the {} validated below the fill, but not by the margin a line source must show over a fill \
                     of the surface (twice its square below the fill's): the fill is followed",
                    line.name
                ));
            }
            if let Some(probes) = &choice.probes {
                ui.label(format!(
                    "{} holes of the region's depth ({} rings) around it: the baseline's fill misplaces their lines \
                     by at most {:.4} s",
                    probes.errors.len(),
                    probes.rings,
                    probes.worst().unwrap_or(f64::NAN)
                ));
                ui.label(if probes.followed {
                    "its change is above 2 × that: the baseline's fill is followed"
                } else {
                    "its change is within 2 × that: it cannot tell the defect from its surroundings either"
                });
            }
            if let Some((tail, error)) = choice.tail {
                ui.label(format!(
                    "the best fill from a margin moves the fixed rings' lines by {tail:.4} s (its validation {error:.4} s)"
                ));
                ui.label(if improves(tail, error, 0.0) {
                    "the defect reaches the fixed rings the baseline's fill rests on: the baseline was not chosen"
                } else {
                    "the fixed rings the baseline's fill rests on look clean"
                });
            }
            for (source, coverage) in &choice.uncomparable {
                if *coverage == 0.0 {
                    ui.label(format!(
                        "{}: draws none of the region's lines (over the node budget, or no index in common): not \
                         followed",
                        source.name()
                    ));
                    continue;
                }
                ui.label(format!(
                    "{}: only {:.0}% of its and the region's nodes have a line of their index in the other: it \
                     draws lines the region does not have, not followed",
                    source.name(),
                    100.0 * coverage
                ));
            }
            if let Some(change) = choice.change {
                ui.label(format!("the chosen source moves the region's lines by {change:.4} s"));
                if let Some(u) = choice.unconfirmed.filter(|&u| u > 0.0) {
                    ui.label(format!(
                        "it draws lines where the region has none of their index ({u:.4} s): its expected error is \
                         {:.4} s",
                        choice.expected_error()
                    ));
                }
                ui.label(if choice.validation_error >= crate::core::fairing::choice::MAX_SOURCE_ERROR {
                    "its validation error is a spacing or more: it cannot tell which line is which"
                } else if shown_to_improve(change, choice.expected_error(), 0.0) {
                    "above 2 × its expected error: it can tell the defect from its surroundings"
                } else {
                    "within 2 × its expected error: it cannot tell the defect from its surroundings"
                });
            }
            if let Some(distance) = choice.result_error {
                ui.label(format!("the last result's lines lie {distance:.4} s from the source's"));
                if distance >= crate::core::fairing::choice::MAX_SOURCE_ERROR {
                    ui.label("a spacing or more: they run where the source's neighbouring lines do, not kept");
                }
            }
            if choice.do_no_harm && choice.fold_needs_larger_region {
                ui.label(
                    "the input is folded here, but the defect reaches the fixed rings and the result fell short of \
                     the source: left as it is; a larger region or a free border can undo the fold",
                );
            }
            if let (true, Some(wrong)) = (choice.do_no_harm, choice.unfold_refused) {
                ui.label(format!(
                    "the input is folded here, but undoing the fold would leave {wrong} faces folded or turned \
                     against the input, more than it mends: left as it is"
                ));
            }
            if choice.fell_back_to_baseline
                && choice.result_uncomparable()
            {
                ui.label("the result drew lines the source does not have, so the baseline's fill was kept");
            } else if choice.fell_back_to_baseline {
                ui.label("the baseline's fill came closer to the source than the result, so it was kept");
            }
        },
    );
}

/// How the region's targets are made, for the region panel (one line; the hover text explains).
fn target_source_label(
    mode: TargetSource,
    prediction: Option<crate::core::fairing::PredictionReport>,
    choice: Option<&crate::core::fairing::choice::TargetChoice>,
) -> String {
    let spread = prediction.map(|p| format!(" (spread {:.3} s)", p.spread)).unwrap_or_default();
    if let Some(choice) = choice {
        return match mode {
            TargetSource::Baseline if choice.do_no_harm => "targets: none, left as it is (do no harm)".to_string(),
            _ => format!("targets: {} (validation {:.4} s)", choice.chosen.name(), choice.validation_error),
        };
    }
    match mode {
        TargetSource::Predicted => format!("targets: predicted{spread}"),
        TargetSource::Ogh => format!("targets: OGH curves{spread}"),
        TargetSource::Field => "targets: filled field".to_string(),
        TargetSource::Auto => "targets: automatic".to_string(),
        TargetSource::Baseline => "targets: none, left as it is (no band around the region to validate on)".to_string(),
    }
}
