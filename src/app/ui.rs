//! The window's layout (the panels themselves are in `panels/`), the viewport and its interaction, and the prompts.

use std::sync::Arc;

use egui::{Color32, Pos2, Sense, Stroke, Vec2};
use glam::DVec2;

use super::light_controls::handle_point;
use super::sheen_app::{PendingAction, Prompt, SheenApp, ViewMode};
use super::tools::{LassoStroke, SelectMode, Tool};
use super::viewport_callback::ViewportCallback;
use crate::render::{SceneFrame, Stripes};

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

    /// The curvature value on the surface under the viewport point `local` (pixels from its corner).
    fn value_under(&self, local: Pos2, size: DVec2) -> Option<f64> {
        let doc = self.doc.as_ref()?;
        let aspect = size.x / size.y.max(1.0);
        let world_from_clip = self.view.camera.clip_from_world(aspect).inverse();
        let ndc = DVec2::new(f64::from(local.x) / size.x * 2.0 - 1.0, 1.0 - f64::from(local.y) / size.y * 2.0);
        let near_world = world_from_clip.project_point3(ndc.extend(-1.0));
        let far_world = world_from_clip.project_point3(ndc.extend(1.0));
        let mesh = doc.surface.mesh();
        let positions = self.scene.preview_positions.as_deref().unwrap_or(mesh.positions());
        let (t, weights) = crate::core::mesh::visibility::pick_triangle(
            positions,
            mesh.triangles(),
            near_world,
            (far_world - near_world).normalize_or_zero(),
        )?;
        self.view.curvature.value_at(&mesh.triangles()[t], weights)
    }

    /// Frames the model.
    pub fn fit_view(&mut self) {
        if let Some(doc) = &self.doc {
            let (min, max) = doc.surface.mesh().bounding_box();
            let aspect = self.viewport_aspect();
            self.view.camera.fit(min, max, aspect);
        }
    }

    fn finish_polygon(&mut self, mode: SelectMode) {
        if let Some(stroke) = self.region_edit.lasso.take() {
            if stroke.tool == Tool::PolygonLasso && stroke.is_closed_shape() {
                self.apply_lasso(&stroke.points, mode);
            } else if stroke.tool == Tool::PolygonLasso {
                self.region_edit.lasso = Some(stroke);
            }
        }
    }

    /// Lays out the whole window.
    pub(crate) fn show_ui(&mut self, ui: &mut egui::Ui) {
        egui::Panel::top("menu").show(ui, |ui| self.menu_ui(ui));
        egui::Panel::bottom("status").show(ui, |ui| self.status_ui(ui));
        egui::Panel::left("view").resizable(true).default_size(250.0).show(ui, |ui| {
            egui::ScrollArea::vertical().show(ui, |ui| {
                self.view_ui(ui);
                ui.separator();
                super::panels::mesh_panel::mesh_ui(self, ui);
            });
        });
        egui::Panel::right("edit").resizable(true).default_size(280.0).show(ui, |ui| {
            egui::ScrollArea::vertical().show(ui, |ui| self.edit_ui(ui));
        });
        egui::CentralPanel::default().frame(egui::Frame::NONE).show(ui, |ui| self.viewport(ui));
        self.prompts(ui.ctx());
    }

    fn viewport(&mut self, ui: &mut egui::Ui) {
        let rect = ui.max_rect();
        let response = ui.allocate_rect(rect, Sense::click_and_drag());
        let ppp = ui.ctx().pixels_per_point();
        self.pixels_per_point = ppp;
        let size_px = [(rect.width() * ppp).round().max(1.0) as u32, (rect.height() * ppp).round().max(1.0) as u32];
        self.viewport_size_px = [rect.width().max(1.0) as u32, rect.height().max(1.0) as u32];
        self.viewport_rect = rect;
        let size = DVec2::new(f64::from(rect.width().max(1.0)), f64::from(rect.height().max(1.0)));
        let aspect = size.x / size.y;
        let to_local = |p: Pos2| p - rect.min.to_vec2();

        // Camera and tools.
        let (modifiers, scroll, pointer) =
            ui.ctx().input(|i| (i.modifiers, i.smooth_scroll_delta.y, i.pointer.clone()));
        let delta = response.drag_delta();
        let delta = DVec2::new(f64::from(delta.x), f64::from(delta.y));
        let handle_px = self.handle_screen_point(size);
        if response.drag_started_by(egui::PointerButton::Primary) {
            let press = pointer.press_origin().map(to_local);
            self.region_edit.dragging_handle =
                self.view.show_light_array && matches!((press, handle_px), (Some(p), Some(h)) if p.distance(h) < 14.0);
            if !self.region_edit.dragging_handle && matches!(self.region_edit.tool, Tool::Lasso) {
                self.region_edit.lasso = Some(LassoStroke { tool: Tool::Lasso, points: press.into_iter().collect() });
            }
            if !self.region_edit.dragging_handle && self.region_edit.tool == Tool::Brush {
                if let Some(p) = press {
                    self.brush_start(p, modifiers.shift);
                }
            }
        }
        if response.dragged_by(egui::PointerButton::Primary) {
            if self.region_edit.dragging_handle {
                self.drag_handle(delta, size);
            } else {
                match self.region_edit.tool {
                    Tool::Navigate if modifiers.shift => self.view.camera.pan(delta, size.y),
                    Tool::Navigate => self.view.camera.orbit(delta),
                    Tool::Lasso => {
                        if let (Some(stroke), Some(p)) = (&mut self.region_edit.lasso, pointer.interact_pos()) {
                            stroke.add_freehand(to_local(p));
                        }
                    }
                    Tool::PolygonLasso => {}
                    Tool::Brush => {
                        if let Some(p) = pointer.interact_pos() {
                            self.brush_dab(to_local(p));
                        }
                    }
                }
            }
        }
        if response.drag_stopped_by(egui::PointerButton::Primary) {
            if self.region_edit.tool == Tool::Brush {
                self.brush_end();
            }
            if !self.region_edit.dragging_handle && self.region_edit.tool == Tool::Lasso {
                if let Some(stroke) = self.region_edit.lasso.take() {
                    if stroke.is_closed_shape() {
                        self.apply_lasso(&stroke.points, SelectMode::from_modifiers(modifiers));
                    }
                }
            }
            self.region_edit.dragging_handle = false;
        }
        if response.dragged_by(egui::PointerButton::Secondary) {
            self.view.camera.orbit(delta);
        }
        if self.view.curvature.kind.is_some() {
            let hover = if response.hovered() { pointer.hover_pos().map(to_local) } else { None };
            self.view.curvature.hover = hover.and_then(|p| self.value_under(p, size));
        }
        if response.dragged_by(egui::PointerButton::Middle) {
            self.view.camera.pan(delta, size.y);
        }
        if self.region_edit.tool == Tool::PolygonLasso {
            if response.double_clicked() {
                self.finish_polygon(SelectMode::from_modifiers(modifiers));
            } else if response.clicked() {
                if let Some(p) = response.interact_pointer_pos() {
                    let stroke = self
                        .region_edit
                        .lasso
                        .get_or_insert_with(|| LassoStroke { tool: Tool::PolygonLasso, points: Vec::new() });
                    stroke.points.push(to_local(p));
                }
            }
        }
        if response.hovered()
            && scroll != 0.0
            && self.region_edit.tool == Tool::Brush
            && (modifiers.ctrl || modifiers.command)
        {
            self.region_edit.brush_radius_px =
                (self.region_edit.brush_radius_px * (f64::from(scroll) * 0.003).exp() as f32).clamp(3.0, 200.0);
        } else if response.hovered() && scroll != 0.0 {
            if let Some(p) = pointer.hover_pos() {
                let local = to_local(p);
                let ndc = DVec2::new(f64::from(local.x) / size.x * 2.0 - 1.0, 1.0 - f64::from(local.y) / size.y * 2.0);
                self.view.camera.zoom_to((-f64::from(scroll) * 0.002).exp(), ndc, aspect);
            }
        }

        let frame = self.scene_frame(aspect);
        if self.has_gpu {
            ui.painter().add(egui_wgpu::Callback::new_paint_callback(rect, ViewportCallback { frame, size_px }));
        } else {
            ui.painter().rect_filled(rect, 0.0, Color32::from_gray(40));
            ui.painter().text(
                rect.center(),
                egui::Align2::CENTER_CENTER,
                "The viewport needs a wgpu adapter (install mesa-vulkan-drivers for software rendering).",
                egui::FontId::proportional(14.0),
                Color32::LIGHT_GRAY,
            );
        }

        // Overlays.
        let painter = ui.painter_at(rect);
        if let Some(stroke) = &self.region_edit.lasso {
            let mut points: Vec<Pos2> = stroke.points.iter().map(|p| *p + rect.min.to_vec2()).collect();
            if stroke.tool == Tool::PolygonLasso {
                if let Some(h) = pointer.hover_pos() {
                    points.push(h);
                }
            }
            if points.len() >= 2 {
                painter.add(egui::Shape::closed_line(points, Stroke::new(1.5, Color32::from_rgb(255, 220, 80))));
            }
        }
        if self.region_edit.tool == Tool::Brush {
            if let Some(p) = pointer.hover_pos() {
                let erase = modifiers.shift;
                let color = if erase { Color32::from_rgb(120, 180, 255) } else { Color32::from_rgb(255, 170, 80) };
                painter.circle_filled(p, self.region_edit.brush_radius_px, color.gamma_multiply(0.15));
                painter.circle_stroke(p, self.region_edit.brush_radius_px, Stroke::new(1.5, color));
            }
        }
        if let (true, Some(h)) = (self.view.show_light_array, handle_px) {
            let c = h + rect.min.to_vec2();
            painter.circle_stroke(c, 7.0, Stroke::new(2.0, Color32::from_rgb(255, 216, 77)));
        }
        if let Some(loader) = &self.loader {
            let (fraction, phase) = loader.progress();
            let area = egui::Rect::from_center_size(rect.center(), Vec2::new(300.0, 24.0));
            ui.put(
                area,
                egui::ProgressBar::new(fraction)
                    .text(format!("{} {}: {phase}", "loading", loader.path.display()))
                    .animate(true),
            );
        }
    }

    /// What the viewport draws now, for a viewport of `aspect` = width / height.
    pub(crate) fn scene_frame(&self, aspect: f64) -> SceneFrame {
        use super::targets_display::TargetsDisplay;
        let mut layers = Vec::new();
        // The targets first, so that the lines they are compared with are drawn over them.
        let faired_here = matches!(self.region_edit.history.last(), Some(super::history::Change::Geometry { .. }));
        let targets = match self.view.targets_display {
            TargetsDisplay::Full => Some(&self.scene.preview_lines),
            TargetsDisplay::Faint => Some(&self.scene.preview_lines_faint),
            TargetsDisplay::BeforeFair if !faired_here => Some(&self.scene.preview_lines),
            TargetsDisplay::BeforeFair | TargetsDisplay::Hidden => None,
        };
        if let (Some(targets), true) = (targets, self.fairing.fair.is_none()) {
            layers.push(Arc::clone(targets));
        }
        if self.view.view_mode == ViewMode::Polylines {
            // With *Show before*, the lines before the last fairing in their own colour, the faired ones
            // (black) over them.
            if self.view.show_before {
                layers.push(Arc::clone(&self.scene.before_lines));
            }
            layers.push(Arc::clone(&self.scene.highlight_lines));
        }
        if self.view.show_light_array {
            layers.push(Arc::clone(&self.scene.light_lines));
        }
        let mut display = self.view.display;
        display.stripes = match self.view.view_mode {
            ViewMode::PerPixel => Stripes::Highlight,
            ViewMode::Reflection => Stripes::Reflection,
            ViewMode::Shaded | ViewMode::Polylines => Stripes::Off,
        };
        display.colormap_max = self.view.show_colormap.then(|| self.max_displacement().max(1e-12));
        display.value_map = self.view.curvature.value_map();
        SceneFrame {
            clip_from_world: self.view.camera.clip_from_world(aspect),
            eye_world: self.view.camera.eye_world(),
            light: self.lights().first().copied(),
            display,
            mesh: self.doc.as_ref().map(|_| Arc::clone(&self.scene.mesh_data)),
            layers,
        }
    }

    /// The sweep handle in viewport pixels, if it is in front of the camera.
    fn handle_screen_point(&self, size: DVec2) -> Option<Pos2> {
        let doc = self.doc.as_ref()?;
        let light = *self.lights().first()?;
        let p = self.view.camera.project(handle_point(&light, doc.center), size)?;
        Some(Pos2::new(p.x as f32, p.y as f32))
    }

    /// Sweeps the array by the part of a pointer motion along the array's across direction on screen.
    fn drag_handle(&mut self, delta_px: DVec2, size: DVec2) {
        let Some(doc) = &self.doc else { return };
        let Some(light) = self.lights().first().copied() else { return };
        let h = handle_point(&light, doc.center);
        let (Some(a), Some(b)) =
            (self.view.camera.project(h, size), self.view.camera.project(h + light.across() * doc.radius, size))
        else {
            return;
        };
        let axis = b - a;
        let len2 = axis.length_squared();
        if len2 < 1e-6 {
            return;
        }
        // Pixels along the axis → model radii.
        self.view.light.sweep = (self.view.light.sweep + delta_px.dot(axis) / len2).clamp(-3.0, 3.0);
    }

    fn prompts(&mut self, ctx: &egui::Context) {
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
