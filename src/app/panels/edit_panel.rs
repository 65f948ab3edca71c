//! The Region, Fairing and History panel: the region tools, the target preview and its validation, the
//! fairing parameters and run, the history list and the notices.

use egui::Color32;

use crate::app::sheen_app::SheenApp;
use crate::app::tools::Tool;
use crate::core::fairing::{Border, Method, TargetSource};

impl SheenApp {
    /// The Region, Fairing and History panel.
    pub(crate) fn edit_ui(&mut self, ui: &mut egui::Ui) {
        self.irregularity_ui(ui);
        ui.separator();
        ui.heading("Region");
        ui.horizontal(|ui| {
            ui.selectable_value(&mut self.region_edit.tool, Tool::Navigate, "Navigate");
            ui.selectable_value(&mut self.region_edit.tool, Tool::Lasso, "Lasso");
            ui.selectable_value(&mut self.region_edit.tool, Tool::PolygonLasso, "Polygon");
            ui.selectable_value(&mut self.region_edit.tool, Tool::Brush, "Brush");
        });
        if self.region_edit.tool == Tool::Brush {
            ui.add(
                egui::Slider::new(&mut self.region_edit.brush_radius_px, 3.0..=200.0)
                    .logarithmic(true)
                    .text("brush radius"),
            );
        }
        ui.label("Shift adds, Ctrl subtracts; right drag orbits in lasso tools.");
        ui.horizontal(|ui| {
            if ui.button("Grow").clicked() {
                self.grow_region();
            }
            if ui.button("Shrink").clicked() {
                self.shrink_region();
            }
            if ui.button("Clear").clicked() {
                self.clear_region();
            }
        });
        let (mut use_baseline, mut grow) = (false, false);
        if !self.region_edit.region.is_empty() {
            match self.preview() {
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
                    if let Some(mode) = p.target_source {
                        ui.label(target_source_label(mode, p.prediction, p.choice.as_ref())).on_hover_text(
                            "The blue lines are the targets the fairing will use. Automatic: every target source \
                             (the paper's OGH curves, the filled highlight field, fills of the surface from \
                             margins of several widths, isotropic or soft across the part's bend, and the \
                             bi-Laplacian baseline's own fill) predicts a band of rings just outside the region \
                             from further out; the one that lands closest to the known lines is used.",
                        );
                    }
                    if let Some(choice) = p.choice.clone() {
                        validation_ui(ui, &choice);
                        let just_faired = matches!(
                            self.region_edit.history.last(),
                            Some(crate::app::history::Change::Geometry { .. })
                        );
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
                            ui.horizontal(|ui| {
                                use_baseline = ui.button("Use the baseline").clicked();
                                grow = ui.button("Grow the region").clicked();
                            });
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
                        ui.label(format!("{} vertices; computing targets…", self.region_edit.region.len()));
                    });
                }
            }
        } else {
            ui.label("No region: pick the Lasso and draw around the irregularity.");
        }
        if use_baseline {
            self.fairing.params.method = Method::Bilaplacian;
            self.request_preview();
        }
        if grow {
            self.grow_region();
        }

        ui.separator();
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

        ui.separator();
        ui.heading("History");
        let done: Vec<String> = self.region_edit.history.done_labels().map(str::to_owned).collect();
        let undone: Vec<String> = self.region_edit.history.undone_labels().map(str::to_owned).collect();
        let mut go_to = None;
        if ui.selectable_label(done.is_empty(), "(opened)").clicked() {
            go_to = Some(0);
        }
        for (i, label) in done.iter().enumerate() {
            if ui.selectable_label(i + 1 == done.len(), label).clicked() {
                go_to = Some(i + 1);
            }
        }
        for (i, label) in undone.iter().enumerate() {
            if ui.add(egui::Button::selectable(false, egui::RichText::new(label).weak())).clicked() {
                go_to = Some(done.len() + i + 1);
            }
        }
        if let Some(n) = go_to {
            self.go_to_history(n);
        }

        if !self.notices.is_empty() {
            ui.separator();
            let mut dismiss = false;
            for n in self.notices.iter().rev() {
                let color = if n.is_error { Color32::LIGHT_RED } else { ui.visuals().text_color() };
                ui.colored_label(color, &n.text);
            }
            if ui.small_button("dismiss messages").clicked() {
                dismiss = true;
            }
            if dismiss {
                self.notices.clear();
            }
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

/// Every candidate's validation error on the band around the region, the chosen one marked.
fn validation_ui(ui: &mut egui::Ui, choice: &crate::core::fairing::choice::TargetChoice) {
    use crate::core::fairing::choice::improves;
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
            if let Some(change) = choice.change {
                ui.label(format!("the chosen source moves the region's lines by {change:.4} s"));
                ui.label(if improves(change, choice.validation_error, 0.0) {
                    "above √2 × its validation error: it can tell the defect from its surroundings"
                } else {
                    "within √2 × its validation error: it cannot tell the defect from its surroundings"
                });
            }
            if let Some(distance) = choice.result_error {
                ui.label(format!("the last result's lines lie {distance:.4} s from the source's"));
            }
            if choice.fell_back_to_baseline {
                ui.label("the result did not come close enough, so the baseline was kept");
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
        TargetSource::Baseline => "targets: none, the baseline (no band around the region to validate on)".to_string(),
    }
}
