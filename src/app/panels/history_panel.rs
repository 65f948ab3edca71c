//! The History panel: the undo steps (click one to go back to it) and the window's messages.

use egui::Color32;

use crate::app::sheen_app::SheenApp;

impl SheenApp {
    /// The History panel and the messages under it.
    pub(crate) fn history_ui(&mut self, ui: &mut egui::Ui) {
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
