//! The History panel: the undo steps (click one to go back to it) and the window's messages.

use egui::Color32;

use crate::app::history::History;
use crate::app::sheen_app::Notice;

/// The History panel over the undo history and the messages under it (dismissing them clears
/// `notices`); the step clicked, as the number of steps to have done, for `SheenApp::go_to_history`.
pub(crate) fn history_ui(history: &History, notices: &mut Vec<Notice>, ui: &mut egui::Ui) -> Option<usize> {
    ui.heading("History");
    let done: Vec<&str> = history.done_labels().collect();
    let undone: Vec<&str> = history.undone_labels().collect();
    let mut go_to = None;
    if ui.selectable_label(done.is_empty(), "(opened)").clicked() {
        go_to = Some(0);
    }
    for (i, label) in done.iter().enumerate() {
        if ui.selectable_label(i + 1 == done.len(), *label).clicked() {
            go_to = Some(i + 1);
        }
    }
    for (i, label) in undone.iter().enumerate() {
        if ui.add(egui::Button::selectable(false, egui::RichText::new(*label).weak())).clicked() {
            go_to = Some(done.len() + i + 1);
        }
    }
    if !notices.is_empty() {
        ui.separator();
        for n in notices.iter().rev() {
            let color = if n.is_error { Color32::LIGHT_RED } else { ui.visuals().text_color() };
            ui.colored_label(color, &n.text);
        }
        if ui.small_button("dismiss messages").clicked() {
            notices.clear();
        }
    }
    go_to
}
