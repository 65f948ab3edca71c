//! The window's layout: menu bar, side panels, status bar, the viewport and its interaction, and prompts.

use std::sync::Arc;

use egui::{Color32, Pos2, Sense, Stroke, Vec2};
use glam::DVec2;

use super::camera::{StandardView, UpAxis};
use super::light_controls::{handle_point, Axis};
use super::sheen_app::{PendingAction, Prompt, SheenApp, ViewMode};
use super::tools::{LassoStroke, SelectMode, Tool};
use super::viewport_callback::ViewportCallback;
use crate::core::fairing::{Border, Method, TargetSource};
use crate::render::{SceneFrame, Shading, Stripes};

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
                self.lasso = None;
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

    /// The curvature map's controls in the Display panel: which curvature, its legend (the colour ramp
    /// with the values at its ends) and the value under the pointer.
    fn curvature_ui(&mut self, ui: &mut egui::Ui) {
        use crate::core::curvature::CurvatureKind;
        let mut kind = self.curvature.kind;
        egui::ComboBox::from_label("curvature map").selected_text(kind.map_or("off", CurvatureKind::name)).show_ui(
            ui,
            |ui| {
                ui.selectable_value(&mut kind, None, "off");
                for k in CurvatureKind::ALL {
                    ui.selectable_value(&mut kind, Some(k), k.name());
                }
            },
        );
        self.set_curvature_map(kind);
        let Some(kind) = kind else { return };
        let (lo, hi) = self.curvature.range;
        let (w, h) = (ui.available_width().min(260.0), 12.0);
        let (rect, _) = ui.allocate_exact_size(Vec2::new(w, h), egui::Sense::hover());
        let painter = ui.painter_at(rect);
        let steps = 32;
        for i in 0..steps {
            let t = (i as f32 + 0.5) / steps as f32;
            let c = legend_color(self.curvature.value_map(), t);
            let x0 = rect.left() + rect.width() * i as f32 / steps as f32;
            let x1 = rect.left() + rect.width() * (i + 1) as f32 / steps as f32;
            painter.rect_filled(egui::Rect::from_x_y_ranges(x0..=x1, rect.y_range()), 0.0, c);
        }
        ui.horizontal(|ui| {
            ui.label(format!("{lo:.3e}"));
            ui.with_layout(egui::Layout::right_to_left(egui::Align::Center), |ui| {
                ui.label(format!("{hi:.3e} {}", kind.unit()));
            });
        });
        match self.curvature.hover {
            Some(v) => ui.label(format!("at pointer: {v:.4e} {}", kind.unit())),
            None => ui.label("hover the surface to read the value"),
        };
    }

    /// The curvature value on the surface under the viewport point `local` (pixels from its corner).
    fn value_under(&self, local: Pos2, size: DVec2) -> Option<f64> {
        let doc = self.doc.as_ref()?;
        let aspect = size.x / size.y.max(1.0);
        let world_from_clip = self.camera.clip_from_world(aspect).inverse();
        let ndc = DVec2::new(f64::from(local.x) / size.x * 2.0 - 1.0, 1.0 - f64::from(local.y) / size.y * 2.0);
        let near_world = world_from_clip.project_point3(ndc.extend(-1.0));
        let far_world = world_from_clip.project_point3(ndc.extend(1.0));
        let mesh = doc.surface.mesh();
        let positions = self.preview_positions.as_deref().unwrap_or(mesh.positions());
        let (t, weights) = crate::core::visibility::pick_triangle(
            positions,
            mesh.triangles(),
            near_world,
            (far_world - near_world).normalize_or_zero(),
        )?;
        self.curvature.value_at(&mesh.triangles()[t], weights)
    }

    /// Frames the model.
    pub fn fit_view(&mut self) {
        if let Some(doc) = &self.doc {
            let (min, max) = doc.surface.mesh().bounding_box();
            let aspect = self.viewport_aspect();
            self.camera.fit(min, max, aspect);
        }
    }

    fn finish_polygon(&mut self, mode: SelectMode) {
        if let Some(stroke) = self.lasso.take() {
            if stroke.tool == Tool::PolygonLasso && stroke.is_closed_shape() {
                self.apply_lasso(&stroke.points, mode);
            } else if stroke.tool == Tool::PolygonLasso {
                self.lasso = Some(stroke);
            }
        }
    }

    /// Lays out the whole window.
    pub(crate) fn show_ui(&mut self, ui: &mut egui::Ui) {
        egui::Panel::top("menu").show(ui, |ui| self.menu_bar(ui));
        egui::Panel::bottom("status").show(ui, |ui| self.status_bar(ui));
        egui::Panel::left("view").resizable(true).default_size(250.0).show(ui, |ui| {
            egui::ScrollArea::vertical().show(ui, |ui| {
                self.view_panel(ui);
                ui.separator();
                super::panels::mesh_panel::mesh_ui(self, ui);
            });
        });
        egui::Panel::right("edit").resizable(true).default_size(280.0).show(ui, |ui| {
            egui::ScrollArea::vertical().show(ui, |ui| self.edit_panel(ui));
        });
        egui::CentralPanel::default().frame(egui::Frame::NONE).show(ui, |ui| self.viewport(ui));
        self.prompts(ui.ctx());
    }

    fn menu_bar(&mut self, ui: &mut egui::Ui) {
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
                if ui.add_enabled(self.summary.is_some(), egui::Button::new("Export quality report…")).clicked() {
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
                if ui.add_enabled(self.history.can_undo(), egui::Button::new("Undo")).clicked() {
                    self.undo();
                }
                if ui.add_enabled(self.history.can_redo(), egui::Button::new("Redo")).clicked() {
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
                        self.camera.set_view(view);
                    }
                }
                if ui.button("Fit (F)").clicked() {
                    self.fit_view();
                }
                ui.separator();
                let mut up = self.camera.up;
                ui.radio_value(&mut up, UpAxis::Z, "Z up");
                ui.radio_value(&mut up, UpAxis::Y, "Y up");
                if up != self.camera.up {
                    self.camera.up = up;
                    self.camera.set_view(StandardView::Iso);
                }
            });
        });
    }

    fn status_bar(&mut self, ui: &mut egui::Ui) {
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
                self.highlight_seconds * 1000.0,
                self.highlight_stats.polylines
            ));
            if self.highlight_stats.grazing_left_out > 0 {
                ui.label(format!("{} nodes left out near silhouettes", self.highlight_stats.grazing_left_out))
                    .on_hover_text(
                        "The grazing cut-off (Light array panel) leaves out the lines where the surface lies \
                     almost in the light plane: there they pack into bands that would read as defects.",
                    );
            }
            ui.separator();
            let worker = if let Some(f) = &self.fair {
                if f.job.is_cancelling() {
                    "fairing: cancelling".to_string()
                } else {
                    format!("fairing: iteration {}", f.figures.len())
                }
            } else if let Some(l) = &self.loader {
                let (fraction, phase) = l.progress();
                format!("loading: {phase} {:.0}%", fraction * 100.0)
            } else if self.highlight_worker.is_busy() || self.preview_worker.is_busy() {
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

    fn view_panel(&mut self, ui: &mut egui::Ui) {
        ui.heading("Display");
        ui.horizontal(|ui| {
            ui.selectable_value(&mut self.view_mode, ViewMode::Shaded, "Shaded");
            ui.selectable_value(&mut self.view_mode, ViewMode::Polylines, "Polylines");
            ui.selectable_value(&mut self.view_mode, ViewMode::PerPixel, "Per-pixel");
            ui.selectable_value(&mut self.view_mode, ViewMode::Reflection, "Reflection");
        });
        ui.horizontal(|ui| {
            ui.selectable_value(&mut self.display.shading, Shading::Smooth, "Smooth");
            ui.selectable_value(&mut self.display.shading, Shading::Flat, "Flat");
        });
        ui.checkbox(&mut self.show_light_array, "Show light array");
        {
            use super::targets_display::TargetsDisplay;
            let mut targets = self.targets_display;
            egui::ComboBox::from_label("targets and movable marks").selected_text(targets.name()).show_ui(ui, |ui| {
                for t in TargetsDisplay::ALL {
                    ui.selectable_value(&mut targets, t, t.name());
                }
            });
            self.targets_display = targets;
        }
        if ui.checkbox(&mut self.show_colormap, "Displacement colour map").changed() {
            self.mesh_stale = true;
        }
        self.curvature_ui(ui);
        if ui.checkbox(&mut self.display.tint_region, "Tint region").changed() {
            self.mesh_stale = true;
        }
        ui.add(egui::Slider::new(&mut self.display.line_width_px, 1.0..=6.0).text("line width"));
        ui.add(egui::Slider::new(&mut self.display.stripe_width_px, 1.0..=8.0).text("stripe width"));

        ui.separator();
        ui.heading("Light array");
        let before = (self.light, self.crossed);
        let l = &mut self.light;
        ui.add(egui::Slider::new(&mut l.sweep, -1.5..=1.5).text("sweep"));
        ui.add(egui::Slider::new(&mut l.height, 0.05..=5.0).logarithmic(true).text("height"));
        ui.add(egui::Slider::new(&mut l.rotation_deg, -180.0..=180.0).text("rotate °"));
        ui.add(egui::Slider::new(&mut l.tilt_deg, -80.0..=80.0).text("tilt °"));
        ui.add(egui::Slider::new(&mut l.spacing, 0.005..=0.5).logarithmic(true).text("spacing"));
        ui.add(egui::Slider::new(&mut l.count, 1..=400).text("sources"));
        ui.add(egui::Slider::new(&mut l.grazing_deg, 0.0..=30.0).text("grazing cut-off °")).on_hover_text(
            "No line is drawn, and nothing is scored as an irregularity, where the surface leans less than \
             this out of the light plane (near silhouettes the lines pack into black bands). 0: off.",
        );
        ui.horizontal(|ui| {
            ui.label("plane normal");
            for a in [Axis::X, Axis::Y, Axis::Z] {
                ui.selectable_value(&mut l.plane_axis, a, a.name());
            }
        });
        ui.horizontal(|ui| {
            ui.label("sources along");
            for a in [Axis::X, Axis::Y, Axis::Z] {
                ui.add_enabled_ui(a != l.plane_axis, |ui| ui.selectable_value(&mut l.source_axis, a, a.name()));
            }
        });
        ui.checkbox(&mut self.crossed, "Crossed second array");
        if (self.light, self.crossed) != before && !self.region.is_empty() {
            self.request_preview();
        }
        if let Some(e) = &self.highlight_error {
            ui.colored_label(Color32::LIGHT_RED, e);
        }
    }

    fn irregularity_panel(&mut self, ui: &mut egui::Ui) {
        ui.heading("Irregularities");
        let mut on = self.find_irregularities;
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
        ui.add(egui::Slider::new(&mut self.irregularity_threshold, 0.01..=2.0).logarithmic(true).text("threshold"));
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
            if ui.selectable_label(self.selected_spot == Some(i), row).clicked() {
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

    fn edit_panel(&mut self, ui: &mut egui::Ui) {
        self.irregularity_panel(ui);
        ui.separator();
        ui.heading("Region");
        ui.horizontal(|ui| {
            ui.selectable_value(&mut self.tool, Tool::Navigate, "Navigate");
            ui.selectable_value(&mut self.tool, Tool::Lasso, "Lasso");
            ui.selectable_value(&mut self.tool, Tool::PolygonLasso, "Polygon");
            ui.selectable_value(&mut self.tool, Tool::Brush, "Brush");
        });
        if self.tool == Tool::Brush {
            ui.add(egui::Slider::new(&mut self.brush_radius_px, 3.0..=200.0).logarithmic(true).text("brush radius"));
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
        if !self.region.is_empty() {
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
                        let just_faired = matches!(self.history.last(), Some(super::history::Change::Geometry { .. }));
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
                        ui.label(format!("{} vertices; computing targets…", self.region.len()));
                    });
                }
            }
        } else {
            ui.label("No region: pick the Lasso and draw around the irregularity.");
        }
        if use_baseline {
            self.params.method = Method::Bilaplacian;
            self.request_preview();
        }
        if grow {
            self.grow_region();
        }

        ui.separator();
        ui.heading("Fairing");
        let running = self.fair.is_some();
        ui.add_enabled_ui(!running, |ui| {
            let method_before = self.params.method;
            ui.horizontal(|ui| {
                ui.selectable_value(&mut self.params.method, Method::Highlight, "Highlight lines");
                ui.selectable_value(&mut self.params.method, Method::Bilaplacian, "Bi-Laplacian");
            });
            let (source_before, border_before) = (self.params.target_source, self.params.border);
            if self.params.method == Method::Highlight {
                egui::ComboBox::from_label("targets")
                    .selected_text(target_source_name(self.params.target_source))
                    .show_ui(ui, |ui| {
                        for mode in
                            [TargetSource::Auto, TargetSource::Ogh, TargetSource::Predicted, TargetSource::Field]
                        {
                            ui.selectable_value(&mut self.params.target_source, mode, target_source_name(mode));
                        }
                    })
                    .response
                    .on_hover_text(
                        "Automatic: chosen by validation on the band around the region. OGH curves: the \
                         paper's targets. Predicted fill: the surface filled from a margin past the region. \
                         Field fill: the highlight distance filled over the region.",
                    );
            }
            let mut free = self.params.border == Border::Free;
            ui.checkbox(&mut free, "Free border").on_hover_text(
                "Move every region vertex, as CGAL's fair does; the lines just outside the region change too. \
                 Off: the region's outer two rings stay fixed and every line outside it is untouched.",
            );
            self.params.border = if free { Border::Free } else { Border::Fixed };
            // The preview's targets and movable set depend on these (the baseline follows no targets).
            let changed = self.params.method != method_before
                || self.params.target_source != source_before
                || self.params.border != border_before;
            if changed && !self.region.is_empty() {
                self.request_preview();
            }
            ui.add(egui::Slider::new(&mut self.params.w_fair, 0.01..=100.0).logarithmic(true).text("w1 (fair)"));
            ui.add(egui::Slider::new(&mut self.params.w_diff, 0.01..=1000.0).logarithmic(true).text("w2 (lines)"));
            ui.add(egui::Slider::new(&mut self.params.max_iterations, 1..=200).text("N max"));
            ui.add(egui::Slider::new(&mut self.params.epsilon, 1e-6..=1e-1).logarithmic(true).text("ε"));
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
            let mut before = self.show_before;
            if ui.add_enabled(!running, egui::Checkbox::new(&mut before, "Show before")).changed() {
                self.show_before = before;
                self.mesh_stale = true;
            }
        });
        let figures = self.fair.as_ref().map_or(&self.last_figures, |f| &f.figures);
        if let Some(last) = figures.last() {
            if running {
                let n = self.params.max_iterations.max(1);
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
        if let Some(s) = self.summary {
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
        let done: Vec<String> = self.history.done_labels().map(str::to_owned).collect();
        let undone: Vec<String> = self.history.undone_labels().map(str::to_owned).collect();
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
            self.dragging_handle =
                self.show_light_array && matches!((press, handle_px), (Some(p), Some(h)) if p.distance(h) < 14.0);
            if !self.dragging_handle && matches!(self.tool, Tool::Lasso) {
                self.lasso = Some(LassoStroke { tool: Tool::Lasso, points: press.into_iter().collect() });
            }
            if !self.dragging_handle && self.tool == Tool::Brush {
                if let Some(p) = press {
                    self.brush_start(p, modifiers.shift);
                }
            }
        }
        if response.dragged_by(egui::PointerButton::Primary) {
            if self.dragging_handle {
                self.drag_handle(delta, size);
            } else {
                match self.tool {
                    Tool::Navigate if modifiers.shift => self.camera.pan(delta, size.y),
                    Tool::Navigate => self.camera.orbit(delta),
                    Tool::Lasso => {
                        if let (Some(stroke), Some(p)) = (&mut self.lasso, pointer.interact_pos()) {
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
            if self.tool == Tool::Brush {
                self.brush_end();
            }
            if !self.dragging_handle && self.tool == Tool::Lasso {
                if let Some(stroke) = self.lasso.take() {
                    if stroke.is_closed_shape() {
                        self.apply_lasso(&stroke.points, SelectMode::from_modifiers(modifiers));
                    }
                }
            }
            self.dragging_handle = false;
        }
        if response.dragged_by(egui::PointerButton::Secondary) {
            self.camera.orbit(delta);
        }
        if self.curvature.kind.is_some() {
            let hover = if response.hovered() { pointer.hover_pos().map(to_local) } else { None };
            self.curvature.hover = hover.and_then(|p| self.value_under(p, size));
        }
        if response.dragged_by(egui::PointerButton::Middle) {
            self.camera.pan(delta, size.y);
        }
        if self.tool == Tool::PolygonLasso {
            if response.double_clicked() {
                self.finish_polygon(SelectMode::from_modifiers(modifiers));
            } else if response.clicked() {
                if let Some(p) = response.interact_pointer_pos() {
                    let stroke =
                        self.lasso.get_or_insert_with(|| LassoStroke { tool: Tool::PolygonLasso, points: Vec::new() });
                    stroke.points.push(to_local(p));
                }
            }
        }
        if response.hovered() && scroll != 0.0 && self.tool == Tool::Brush && (modifiers.ctrl || modifiers.command) {
            self.brush_radius_px = (self.brush_radius_px * (f64::from(scroll) * 0.003).exp() as f32).clamp(3.0, 200.0);
        } else if response.hovered() && scroll != 0.0 {
            if let Some(p) = pointer.hover_pos() {
                let local = to_local(p);
                let ndc = DVec2::new(f64::from(local.x) / size.x * 2.0 - 1.0, 1.0 - f64::from(local.y) / size.y * 2.0);
                self.camera.zoom_to((-f64::from(scroll) * 0.002).exp(), ndc, aspect);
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
        if let Some(stroke) = &self.lasso {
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
        if self.tool == Tool::Brush {
            if let Some(p) = pointer.hover_pos() {
                let erase = modifiers.shift;
                let color = if erase { Color32::from_rgb(120, 180, 255) } else { Color32::from_rgb(255, 170, 80) };
                painter.circle_filled(p, self.brush_radius_px, color.gamma_multiply(0.15));
                painter.circle_stroke(p, self.brush_radius_px, Stroke::new(1.5, color));
            }
        }
        if let (true, Some(h)) = (self.show_light_array, handle_px) {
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
        let faired_here = matches!(self.history.last(), Some(super::history::Change::Geometry { .. }));
        let targets = match self.targets_display {
            TargetsDisplay::Full => Some(&self.preview_lines),
            TargetsDisplay::Faint => Some(&self.preview_lines_faint),
            TargetsDisplay::BeforeFair if !faired_here => Some(&self.preview_lines),
            TargetsDisplay::BeforeFair | TargetsDisplay::Hidden => None,
        };
        if let (Some(targets), true) = (targets, self.fair.is_none()) {
            layers.push(Arc::clone(targets));
        }
        if self.view_mode == ViewMode::Polylines {
            // With *Show before*, the lines before the last fairing in their own colour, the faired ones
            // (black) over them.
            if self.show_before {
                layers.push(Arc::clone(&self.before_lines));
            }
            layers.push(Arc::clone(&self.highlight_lines));
        }
        if self.show_light_array {
            layers.push(Arc::clone(&self.light_lines));
        }
        let mut display = self.display;
        display.stripes = match self.view_mode {
            ViewMode::PerPixel => Stripes::Highlight,
            ViewMode::Reflection => Stripes::Reflection,
            ViewMode::Shaded | ViewMode::Polylines => Stripes::Off,
        };
        display.colormap_max = self.show_colormap.then(|| self.max_displacement().max(1e-12));
        display.value_map = self.curvature.value_map();
        SceneFrame {
            clip_from_world: self.camera.clip_from_world(aspect),
            eye_world: self.camera.eye_world(),
            light: self.lights().first().copied(),
            display,
            mesh: self.doc.as_ref().map(|_| Arc::clone(&self.mesh_data)),
            layers,
        }
    }

    /// The sweep handle in viewport pixels, if it is in front of the camera.
    fn handle_screen_point(&self, size: DVec2) -> Option<Pos2> {
        let doc = self.doc.as_ref()?;
        let light = *self.lights().first()?;
        let p = self.camera.project(handle_point(&light, doc.center), size)?;
        Some(Pos2::new(p.x as f32, p.y as f32))
    }

    /// Sweeps the array by the part of a pointer motion along the array's across direction on screen.
    fn drag_handle(&mut self, delta_px: DVec2, size: DVec2) {
        let Some(doc) = &self.doc else { return };
        let Some(light) = self.lights().first().copied() else { return };
        let h = handle_point(&light, doc.center);
        let (Some(a), Some(b)) =
            (self.camera.project(h, size), self.camera.project(h + light.across() * doc.radius, size))
        else {
            return;
        };
        let axis = b - a;
        let len2 = axis.length_squared();
        if len2 < 1e-6 {
            return;
        }
        // Pixels along the axis → model radii.
        self.light.sweep = (self.light.sweep + delta_px.dot(axis) / len2).clamp(-3.0, 3.0);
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

/// The legend's colour at `t` in 0..1, as the shader colours the curvature map.
fn legend_color(map: Option<crate::render::ValueMap>, t: f32) -> Color32 {
    let mix = |a: [f32; 3], b: [f32; 3], f: f32| {
        let c = |i: usize| ((a[i] + (b[i] - a[i]) * f).clamp(0.0, 1.0) * 255.0) as u8;
        Color32::from_rgb(c(0), c(1), c(2))
    };
    let (c0, c1, c2) = match map {
        Some(crate::render::ValueMap::Diverging) => ([0.15, 0.35, 0.85], [0.92, 0.92, 0.92], [0.85, 0.15, 0.12]),
        _ => ([0.72, 0.74, 0.78], [0.98, 0.80, 0.25], [0.80, 0.08, 0.08]),
    };
    if t < 0.5 {
        mix(c0, c1, t * 2.0)
    } else {
        mix(c1, c2, (t - 0.5) * 2.0)
    }
}
