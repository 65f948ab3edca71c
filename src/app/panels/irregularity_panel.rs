//! The Irregularities panel: the finder, its threshold, the worst spots and Suggest region.

use crate::app::sheen_app::SheenApp;

impl SheenApp {
    /// The Irregularities panel.
    pub(crate) fn irregularity_ui(&mut self, ui: &mut egui::Ui) {
        ui.heading("Irregularities");
        let mut on = self.inspection.find_irregularities;
        if ui
            .checkbox(&mut on, "Find irregularities")
            .on_hover_text("Score every highlight line by how its curvature varies along it; heat map on the lines")
            .changed()
        {
            self.set_find_irregularities(on);
        }
        if !on {
            return;
        }
        ui.add(
            egui::Slider::new(&mut self.inspection.irregularity_threshold, 0.01..=2.0)
                .logarithmic(true)
                .text("threshold"),
        );
        let Some(found) = self.irregularities() else {
            ui.horizontal(|ui| {
                ui.spinner();
                ui.label("scoring the lines…");
            });
            return;
        };
        let rows: Vec<String> = found
            .spots
            .iter()
            .enumerate()
            .take(6)
            .map(|(i, s)| {
                let p = s.center_world;
                format!("{}. score {:.2} at ({:.3}, {:.3}, {:.3})", i + 1, s.score, p.x, p.y, p.z)
            })
            .collect();
        let worst = found.worst.as_ref().map(|s| s.score);
        let more = found.spots.len().saturating_sub(rows.len());
        if rows.is_empty() {
            match worst {
                Some(w) => ui.label(format!("Nothing above the threshold (worst score {w:.3}).")),
                None => ui.label("No line long enough to judge."),
            };
        }
        let mut focus = None;
        for (i, row) in rows.iter().enumerate() {
            if ui.selectable_label(self.inspection.selected_spot == Some(i), row).clicked() {
                focus = Some(i);
            }
        }
        if more > 0 {
            ui.small(format!("and {more} more"));
        }
        if let Some(i) = focus {
            self.focus_spot(i);
        }
        if ui
            .add_enabled(worst.is_some(), egui::Button::new("Suggest region"))
            .on_hover_text("A region around the selected (or worst) spot, large enough that fairing can move all of it")
            .clicked()
        {
            self.suggest_region();
        }
    }
}
