//! The Fairing panel: the method, the target source and border, the run and its figures, and the last
//! run's before/after summary.

use crate::app::sheen_app::SheenApp;
use crate::core::fairing::{Border, Method, TargetSource};

impl SheenApp {
    /// The Fairing panel.
    pub(crate) fn fairing_ui(&mut self, ui: &mut egui::Ui) {
        ui.heading("Fairing");
        let running = self.fairing.fair.is_some();
        ui.add_enabled_ui(!running, |ui| {
            let method_before = self.fairing.params.method;
            ui.horizontal(|ui| {
                ui.selectable_value(&mut self.fairing.params.method, Method::Highlight, "Highlight lines");
                ui.selectable_value(&mut self.fairing.params.method, Method::Bilaplacian, "Bi-Laplacian");
            });
            let (source_before, border_before) = (self.fairing.params.target_source, self.fairing.params.border);
            if self.fairing.params.method == Method::Highlight {
                egui::ComboBox::from_label("targets")
                    .selected_text(target_source_name(self.fairing.params.target_source))
                    .show_ui(ui, |ui| {
                        for mode in
                            [TargetSource::Auto, TargetSource::Ogh, TargetSource::Predicted, TargetSource::Field]
                        {
                            ui.selectable_value(&mut self.fairing.params.target_source, mode, target_source_name(mode));
                        }
                    })
                    .response
                    .on_hover_text(
                        "Automatic: chosen by validation on the band around the region. OGH curves: the \
                         paper's targets. Predicted fill: the surface filled from a margin past the region. \
                         Field fill: the highlight distance filled over the region.",
                    );
            }
            let mut free = self.fairing.params.border == Border::Free;
            ui.checkbox(&mut free, "Free border").on_hover_text(
                "Move every region vertex, as CGAL's fair does; the lines just outside the region change too. \
                 Off: the region's outer two rings stay fixed and every line outside it is untouched.",
            );
            self.fairing.params.border = if free { Border::Free } else { Border::Fixed };
            // The preview's targets and movable set depend on these (the baseline follows no targets).
            let changed = self.fairing.params.method != method_before
                || self.fairing.params.target_source != source_before
                || self.fairing.params.border != border_before;
            if changed && !self.region_edit.region.is_empty() {
                self.request_preview();
            }
            ui.add(
                egui::Slider::new(&mut self.fairing.params.w_fair, 0.01..=100.0).logarithmic(true).text("w1 (fair)"),
            );
            ui.add(
                egui::Slider::new(&mut self.fairing.params.w_diff, 0.01..=1000.0).logarithmic(true).text("w2 (lines)"),
            );
            ui.add(egui::Slider::new(&mut self.fairing.params.max_iterations, 1..=200).text("N max"));
            ui.add(egui::Slider::new(&mut self.fairing.params.epsilon, 1e-6..=1e-1).logarithmic(true).text("ε"));
        });
        ui.horizontal(|ui| {
            if running {
                if ui.button("Cancel").clicked() {
                    self.cancel_fair();
                }
            } else {
                let ready = self.preview().is_some_and(|p| p.movable.is_ok());
                if ui.add_enabled(ready, egui::Button::new("Fair")).clicked() {
                    self.start_fair();
                }
            }
            let mut before = self.view.show_before;
            if ui.add_enabled(!running, egui::Checkbox::new(&mut before, "Show before")).changed() {
                self.view.show_before = before;
                self.scene.invalidate(crate::app::state::Derived::MeshData);
            }
        });
        let figures = self.fairing.fair.as_ref().map_or(&self.fairing.last_figures, |f| &f.figures);
        if let Some(last) = figures.last() {
            if running {
                let n = self.fairing.params.max_iterations.max(1);
                ui.add(
                    egui::ProgressBar::new(figures.len() as f32 / n as f32).text(format!(
                        "iteration {}  F {:.3e}  max|x|/ē {:.2e}",
                        last.iteration, last.f, last.max_step
                    )),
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
        if let Some(s) = self.fairing.summary {
            ui.label(format!(
                "deviation from targets: {:.4} s RMS (before {:.4} s), max {:.4} s",
                s.target_rms_after, s.target_rms_before, s.target_max_after
            ));
            ui.label(format!("border kink: {:.2}° (before {:.2}°)", s.kink_after_deg, s.kink_before_deg));
            ui.label(format!("max displacement: {:.3} ē", s.max_displacement_edges));
            ui.label(format!("Willmore energy: {:.4} (before {:.4})", s.willmore_after, s.willmore_before));
        }
    }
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
