//! The menu bar and the status bar.

use egui::Color32;

use crate::app::camera::{StandardView, UpAxis};
use crate::app::sheen_app::{PendingAction, Prompt, SheenApp};

impl SheenApp {
    /// The menu bar: File, Edit and View.
    pub(crate) fn menu_ui(&mut self, ui: &mut egui::Ui) {
        egui::MenuBar::new().ui(ui, |ui| {
            ui.menu_button("File", |ui| {
                if ui.button("Open…").clicked() {
                    self.guarded(PendingAction::OpenDialog);
                }
                if ui.button("Open demo").clicked() {
                    self.guarded(PendingAction::Demo);
                }
                ui.separator();
                let has_doc = self.doc.is_some();
                if ui.add_enabled(has_doc, egui::Button::new("Save")).clicked() {
                    self.save();
                }
                if ui.add_enabled(has_doc, egui::Button::new("Save As…")).clicked() {
                    self.save_as();
                }
                ui.separator();
                if ui.button("Open session…").clicked() {
                    let picked = rfd::FileDialog::new().add_filter("Sheen session", &["json"]).pick_file();
                    match picked {
                        Some(p) => {
                            if let Err(e) = self.open_session(&p) {
                                self.notify(e, true);
                            }
                        }
                        None => self.prompt = Some(Prompt::OpenSessionPath(String::new())),
                    }
                }
                if ui.add_enabled(self.fairing.summary.is_some(), egui::Button::new("Export quality report…")).clicked()
                {
                    let dir = rfd::FileDialog::new().pick_folder();
                    match dir {
                        Some(d) => {
                            if let Err(e) = self.export_report(&d) {
                                self.notify(e, true);
                            }
                        }
                        None => self.notify("no folder chosen for the report", false),
                    }
                }
                if ui.add_enabled(has_doc, egui::Button::new("Save session…")).clicked() {
                    let name = self.doc.as_ref().map_or_else(String::new, |d| {
                        let stem = d
                            .source_path
                            .file_stem()
                            .map_or_else(|| "review".into(), |s| s.to_string_lossy().into_owned());
                        format!("{stem}.sheen.json")
                    });
                    match rfd::FileDialog::new().set_file_name(&name).add_filter("Sheen session", &["json"]).save_file()
                    {
                        Some(p) => {
                            if let Err(e) = self.save_session(&p) {
                                self.notify(e, true);
                            }
                        }
                        None => self.prompt = Some(Prompt::SaveSessionPath(name)),
                    }
                }
                ui.separator();
                if ui.button("Quit").clicked() {
                    self.guarded(PendingAction::Close);
                }
            });
            ui.menu_button("Edit", |ui| {
                if ui.add_enabled(self.region_edit.history.can_undo(), egui::Button::new("Undo")).clicked() {
                    self.undo();
                }
                if ui.add_enabled(self.region_edit.history.can_redo(), egui::Button::new("Redo")).clicked() {
                    self.redo();
                }
            });
            ui.menu_button("View", |ui| {
                for (label, view) in [
                    ("Front", StandardView::Front),
                    ("Top", StandardView::Top),
                    ("Side", StandardView::Side),
                    ("Iso", StandardView::Iso),
                ] {
                    if ui.button(label).clicked() {
                        self.view.camera.set_view(view);
                    }
                }
                if ui.button("Fit (F)").clicked() {
                    self.fit_view();
                }
                ui.separator();
                let mut up = self.view.camera.up;
                ui.radio_value(&mut up, UpAxis::Z, "Z up");
                ui.radio_value(&mut up, UpAxis::Y, "Y up");
                if up != self.view.camera.up {
                    self.view.camera.up = up;
                    self.view.camera.set_view(StandardView::Iso);
                }
            });
        });
    }

    /// The status bar: the mesh, frame and extraction times, the workers.
    pub(crate) fn status_ui(&mut self, ui: &mut egui::Ui) {
        ui.horizontal(|ui| {
            match &self.doc {
                Some(doc) => {
                    let mesh = doc.surface.mesh();
                    ui.label(format!(
                        "{}{}  ·  {} vertices  ·  {} triangles",
                        doc.name,
                        if doc.dirty { " (modified)" } else { "" },
                        mesh.vertex_count(),
                        mesh.triangle_count()
                    ));
                }
                None => {
                    ui.label("no mesh");
                }
            }
            ui.separator();
            ui.label(format!("frame {:.1} ms", self.frame_ms));
            ui.separator();
            ui.label(format!(
                "highlights {:.1} ms ({} lines)",
                self.scene.highlight_seconds * 1000.0,
                self.scene.highlight_stats.polylines
            ));
            if self.scene.highlight_stats.grazing_left_out > 0 {
                ui.label(format!("{} nodes left out near silhouettes", self.scene.highlight_stats.grazing_left_out))
                    .on_hover_text(
                        "The grazing cut-off (Light array panel) leaves out the lines where the surface lies \
                     almost in the light plane: there they pack into bands that would read as defects.",
                    );
            }
            ui.separator();
            let worker = if let Some(f) = &self.fairing.fair {
                if f.job.is_cancelling() {
                    "fairing: cancelling".to_string()
                } else {
                    format!("fairing: iteration {}", f.figures.len())
                }
            } else if let Some(l) = &self.loader {
                let (fraction, phase) = l.progress();
                format!("loading: {phase} {:.0}%", fraction * 100.0)
            } else if self.scene.highlight_worker.is_busy() || self.fairing.preview_worker.is_busy() {
                "updating".into()
            } else {
                "idle".into()
            };
            ui.label(format!("worker {worker}"));
            if !self.has_gpu {
                ui.separator();
                ui.colored_label(Color32::LIGHT_RED, "no GPU renderer");
            }
        });
    }
}
