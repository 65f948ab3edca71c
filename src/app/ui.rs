//! The window's layout (the panels themselves are in `panels/`, the viewport in `viewport/`), the keyboard
//! shortcuts and the prompts.

use super::sheen_app::{PendingAction, Prompt, SheenApp};
use super::tools::SelectMode;

impl SheenApp {
    /// Keyboard shortcuts, dropped files and the close request.
    pub(crate) fn handle_global_input(&mut self, ctx: &egui::Context) {
        let typing = ctx.egui_wants_keyboard_input();
        let (undo, redo, save, open, fit, esc, enter, dropped, close) = ctx.input(|i| {
            let cmd = i.modifiers.command || i.modifiers.ctrl;
            (
                cmd && !i.modifiers.shift && i.key_pressed(egui::Key::Z),
                cmd && (i.modifiers.shift && i.key_pressed(egui::Key::Z) || i.key_pressed(egui::Key::Y)),
                cmd && i.key_pressed(egui::Key::S),
                cmd && i.key_pressed(egui::Key::O),
                !cmd && i.key_pressed(egui::Key::F),
                i.key_pressed(egui::Key::Escape),
                i.key_pressed(egui::Key::Enter),
                i.raw.dropped_files.first().map(|f| f.path().to_path_buf()).filter(|p| !p.as_os_str().is_empty()),
                i.viewport().close_requested(),
            )
        });
        if !typing {
            if undo {
                self.undo();
            }
            if redo {
                self.redo();
            }
            if fit {
                self.fit_view();
            }
            if esc {
                self.region_edit.lasso = None;
            }
            if enter {
                self.finish_polygon(SelectMode::from_modifiers(ctx.input(|i| i.modifiers)));
            }
        }
        if save {
            self.save();
        }
        if open {
            self.guarded(PendingAction::OpenDialog);
        }
        if let Some(path) = dropped {
            self.guarded(PendingAction::Open(path));
        }
        if close && !self.allow_close {
            if self.doc.as_ref().is_some_and(|d| d.dirty) {
                ctx.send_viewport_cmd(egui::ViewportCommand::CancelClose);
                self.prompt = Some(Prompt::UnsavedChanges(PendingAction::Close));
            } else {
                self.clear_recovery();
                self.allow_close = true;
            }
        }
        if self.allow_close {
            ctx.send_viewport_cmd(egui::ViewportCommand::Close);
        }
    }

    /// Frames the model.
    pub fn fit_view(&mut self) {
        if let Some(doc) = &self.doc {
            let (min, max) = doc.surface.mesh().bounding_box();
            let aspect = self.viewport_aspect();
            self.view.camera.fit(min, max, aspect);
        }
    }

    /// Lays out the whole window.
    pub(crate) fn show_ui(&mut self, ui: &mut egui::Ui) {
        egui::Panel::top("menu").show(ui, |ui| self.menu_ui(ui));
        egui::Panel::bottom("status").show(ui, |ui| self.status_ui(ui));
        egui::Panel::left("view").resizable(true).default_size(250.0).show(ui, |ui| {
            egui::ScrollArea::vertical().show(ui, |ui| {
                let changes = super::panels::view_panel::view_ui(&mut self.view, &mut self.scene, ui);
                if changes.lights && !self.region_edit.region.is_empty() {
                    self.request_preview();
                }
                ui.separator();
                super::panels::mesh_panel::mesh_ui(self, ui);
            });
        });
        egui::Panel::right("edit").resizable(true).default_size(280.0).show(ui, |ui| {
            egui::ScrollArea::vertical().show(ui, |ui| {
                use super::panels::irregularity_panel::{irregularity_ui, InspectionAction};
                match irregularity_ui(&mut self.inspection, self.scene.highlight_generation, ui) {
                    Some(InspectionAction::Focus(spot)) => self.focus_spot(spot),
                    Some(InspectionAction::SuggestRegion) => self.suggest_region(),
                    None => {}
                }
                ui.separator();
                use super::panels::region_panel::{region_ui, RegionAction};
                let preview = self.fairing.current_preview(self.scene.preview_generation);
                match region_ui(&mut self.region_edit, preview, ui) {
                    Some(RegionAction::Grow) => self.grow_region(),
                    Some(RegionAction::Shrink) => self.shrink_region(),
                    Some(RegionAction::Clear) => self.clear_region(),
                    Some(RegionAction::UseBaseline) => {
                        self.fairing.params.method = crate::core::fairing::Method::Bilaplacian;
                        self.request_preview();
                    }
                    None => {}
                }
                ui.separator();
                use super::panels::fairing_panel::{fairing_ui, FairingAction};
                match fairing_ui(&mut self.fairing, &mut self.view, &mut self.scene, ui) {
                    Some(FairingAction::TargetsChanged) if !self.region_edit.region.is_empty() => {
                        self.request_preview();
                    }
                    Some(FairingAction::Start) => self.start_fair(),
                    Some(FairingAction::Cancel) => self.cancel_fair(),
                    Some(FairingAction::TargetsChanged) | None => {}
                }
                ui.separator();
                let go_to = super::panels::history_panel::history_ui(&self.region_edit.history, &mut self.notices, ui);
                if let Some(done) = go_to {
                    self.go_to_history(done);
                }
            });
        });
        egui::CentralPanel::default().frame(egui::Frame::NONE).show(ui, |ui| self.viewport_ui(ui));
        self.prompts_ui(ui.ctx());
    }

    fn prompts_ui(&mut self, ctx: &egui::Context) {
        // Taken out while shown: an action may open a new prompt (Save… → the overwrite question), which
        // then replaces this one.
        let Some(prompt) = self.prompt.take() else { return };
        let mut keep: Option<Prompt> = None;
        let modal = egui::Modal::new(egui::Id::unique("sheen prompt")).show(ctx, |ui| match prompt {
            Prompt::ConfirmOverwrite(path) => {
                ui.label(format!("Replace the original file {}?", path.display()));
                ui.label("The loaded file will be overwritten with the faired mesh.");
                ui.horizontal(|ui| {
                    if ui.button("Replace").clicked() {
                        if let Err(e) = self.save_to(&path, true) {
                            self.notify(e, true);
                        }
                    } else if !ui.button("Cancel").clicked() {
                        keep = Some(Prompt::ConfirmOverwrite(path.clone()));
                    }
                });
            }
            Prompt::UnsavedChanges(action) => {
                ui.label("The mesh has unsaved changes.");
                ui.horizontal(|ui| {
                    if ui.button("Save…").clicked() {
                        self.save_as();
                        if self.doc.as_ref().is_some_and(|d| !d.dirty) {
                            self.perform(action.clone());
                        }
                    } else if ui.button("Discard").clicked() {
                        if let Some(d) = &mut self.doc {
                            d.dirty = false;
                        }
                        self.clear_recovery();
                        self.perform(action.clone());
                    } else if !ui.button("Cancel").clicked() {
                        keep = Some(Prompt::UnsavedChanges(action.clone()));
                    }
                });
            }
            Prompt::SavePath(text) => match path_prompt(ui, "Save as:", "Save", text) {
                PathAnswer::Chosen(path) => self.save_checked(path.into()),
                PathAnswer::Editing(text) => keep = Some(Prompt::SavePath(text)),
                PathAnswer::Cancelled => {}
            },
            Prompt::Recover(record) => {
                ui.label("Sheen did not close cleanly last time, and had unsaved work:");
                ui.label(format!("{}", record.input.display()));
                ui.horizontal(|ui| {
                    if ui.button("Recover").clicked() {
                        self.recover(record.clone());
                    } else if ui.button("Discard").clicked() {
                        self.clear_recovery();
                    } else {
                        keep = Some(Prompt::Recover(record.clone()));
                    }
                });
            }
            Prompt::SaveSessionPath(text) => match path_prompt(ui, "Save session as:", "Save", text) {
                PathAnswer::Chosen(path) => {
                    if let Err(e) = self.save_session(std::path::Path::new(&path)) {
                        self.notify(e, true);
                    }
                }
                PathAnswer::Editing(text) => keep = Some(Prompt::SaveSessionPath(text)),
                PathAnswer::Cancelled => {}
            },
            Prompt::OpenSessionPath(text) => match path_prompt(ui, "Open session:", "Open", text) {
                PathAnswer::Chosen(path) => {
                    if let Err(e) = self.open_session(std::path::Path::new(&path)) {
                        self.notify(e, true);
                    }
                }
                PathAnswer::Editing(text) => keep = Some(Prompt::OpenSessionPath(text)),
                PathAnswer::Cancelled => {}
            },
            Prompt::OpenPath(text) => match path_prompt(ui, "Open file:", "Open", text) {
                PathAnswer::Chosen(path) => self.open(path.into()),
                PathAnswer::Editing(text) => keep = Some(Prompt::OpenPath(text)),
                PathAnswer::Cancelled => {}
            },
        });
        if modal.should_close() {
            keep = None;
        }
        if self.prompt.is_none() {
            self.prompt = keep;
        }
    }
}

/// What a path prompt's frame ended with.
enum PathAnswer {
    /// The user confirmed this path.
    Chosen(String),
    /// Still typing.
    Editing(String),
    /// Cancel was pressed.
    Cancelled,
}

/// A path text field with a confirm and a Cancel button (the fallback when no file dialog is available).
fn path_prompt(ui: &mut egui::Ui, label: &str, confirm: &str, mut text: String) -> PathAnswer {
    ui.label(label);
    let edit = ui.text_edit_singleline(&mut text);
    let enter = edit.lost_focus() && ui.input(|i| i.key_pressed(egui::Key::Enter));
    ui.horizontal(|ui| {
        if ui.button(confirm).clicked() || enter {
            PathAnswer::Chosen(text.clone())
        } else if ui.button("Cancel").clicked() {
            PathAnswer::Cancelled
        } else {
            PathAnswer::Editing(text.clone())
        }
    })
    .inner
}
