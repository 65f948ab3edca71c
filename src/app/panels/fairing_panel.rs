//! The Fairing panel: the method, the target source and border, the run and its figures, and the last
//! run's before/after summary.

use crate::app::state::{Derived, Fairing, Scene, View};
use crate::core::fairing::{Border, Method, TargetSource};

/// What the Fairing panel asks the window to do.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub(crate) enum FairingAction {
    /// The method, target source or border changed: the region's preview depends on them.
    TargetsChanged,
    /// Fair the region with the parameters.
    Start,
    /// Stop the run in progress (the region stays as it was).
    Cancel,
}

/// The Fairing panel over the fairing's part (and *Show before* of the view, which changes what the
/// scene draws); what the user asked for that needs the rest of the window.
pub(crate) fn fairing_ui(
    fairing: &mut Fairing,
    view: &mut View,
    scene: &mut Scene,
    ui: &mut egui::Ui,
) -> Option<FairingAction> {
    let mut action = None;
    ui.heading("Fairing");
    let running = fairing.fair.is_some();
    ui.add_enabled_ui(!running, |ui| {
        let method_before = fairing.params.method;
        ui.horizontal(|ui| {
            ui.selectable_value(&mut fairing.params.method, Method::Highlight, "Highlight lines");
            ui.selectable_value(&mut fairing.params.method, Method::Bilaplacian, "Bi-Laplacian");
        });
        let (source_before, border_before) = (fairing.params.target_source, fairing.params.border);
        if fairing.params.method == Method::Highlight {
            egui::ComboBox::from_label("targets")
                .selected_text(target_source_name(fairing.params.target_source))
                .show_ui(ui, |ui| {
                    for mode in [TargetSource::Auto, TargetSource::Ogh, TargetSource::Predicted, TargetSource::Field] {
                        ui.selectable_value(&mut fairing.params.target_source, mode, target_source_name(mode));
                    }
                })
                .response
                .on_hover_text(
                    "Automatic: chosen by validation on the band around the region. OGH curves: the \
                         paper's targets. Predicted fill: the surface filled from a margin past the region. \
                         Field fill: the highlight distance filled over the region.",
                );
        }
        let mut free = fairing.params.border == Border::Free;
        ui.checkbox(&mut free, "Free border").on_hover_text(
            "Move every region vertex, as CGAL's fair does; the lines just outside the region change too. \
                 Off: the region's outer two rings stay fixed and every line outside it is untouched.",
        );
        fairing.params.border = if free { Border::Free } else { Border::Fixed };
        // The preview's targets and movable set depend on these (the baseline follows no targets).
        let changed = fairing.params.method != method_before
            || fairing.params.target_source != source_before
            || fairing.params.border != border_before;
        if changed {
            action = Some(FairingAction::TargetsChanged);
        }
        ui.add(egui::Slider::new(&mut fairing.params.w_fair, 0.01..=100.0).logarithmic(true).text("w1 (fair)"));
        ui.add(egui::Slider::new(&mut fairing.params.w_diff, 0.01..=1000.0).logarithmic(true).text("w2 (lines)"));
        ui.add(egui::Slider::new(&mut fairing.params.max_iterations, 1..=200).text("N max"));
        ui.add(egui::Slider::new(&mut fairing.params.epsilon, 1e-6..=1e-1).logarithmic(true).text("ε"));
    });
    ui.horizontal(|ui| {
        if running {
            if ui.button("Cancel").clicked() {
                action = Some(FairingAction::Cancel);
            }
        } else {
            let ready = fairing.current_preview(scene.preview_generation).is_some_and(|p| p.movable.is_ok());
            if ui.add_enabled(ready, egui::Button::new("Fair")).clicked() {
                action = Some(FairingAction::Start);
            }
        }
        let mut before = view.show_before;
        if ui.add_enabled(!running, egui::Checkbox::new(&mut before, "Show before")).changed() {
            view.show_before = before;
            scene.invalidate(Derived::MeshData);
        }
    });
    let figures = fairing.fair.as_ref().map_or(&fairing.last_figures, |f| &f.figures);
    if let Some(last) = figures.last() {
        if running {
            let n = fairing.params.max_iterations.max(1);
            ui.add(
                egui::ProgressBar::new(figures.len() as f32 / n as f32)
                    .text(format!("iteration {}  F {:.3e}  max|x|/ē {:.2e}", last.iteration, last.f, last.max_step)),
            );
        } else {
            ui.label(format!("{} iterations  F {:.3e}  max|x|/ē {:.2e}", figures.len(), last.f, last.max_step));
        }
        let points: Vec<[f64; 2]> = figures.iter().map(|f| [f.iteration as f64, f.f.max(1e-300).log10()]).collect();
        egui_plot::Plot::new("convergence")
            .height(90.0)
            .allow_drag(false)
            .allow_zoom(false)
            .allow_scroll(false)
            .show_axes([true, true])
            .y_axis_label("log10 F")
            .show(ui, |plot| plot.line(egui_plot::Line::new("F", egui_plot::PlotPoints::from(points))));
    }
    if let Some(s) = fairing.summary {
        ui.label(format!(
            "deviation from targets: {:.4} s RMS (before {:.4} s), max {:.4} s",
            s.target_rms_after, s.target_rms_before, s.target_max_after
        ));
        ui.label(format!("border kink: {:.2}° (before {:.2}°)", s.kink_after_deg, s.kink_before_deg));
        ui.label(format!("max displacement: {:.3} ē", s.max_displacement_edges));
        ui.label(format!("Willmore energy: {:.4} (before {:.4})", s.willmore_after, s.willmore_before));
    }
    action
}

/// The name of a target source in the fairing panel's choice.
fn target_source_name(mode: TargetSource) -> &'static str {
    match mode {
        TargetSource::Auto => "Automatic",
        TargetSource::Ogh => "OGH curves (paper)",
        TargetSource::Predicted => "Predicted fill",
        TargetSource::Field => "Field fill",
        TargetSource::Baseline => "Baseline",
    }
}
