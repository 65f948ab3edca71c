//! The viewport's pointer input: orbit, pan and zoom, the lasso and polygon strokes, the brush, the light
//! array's sweep handle, and the curvature read-out under the pointer.

use egui::Pos2;
use glam::DVec2;

use crate::app::light_controls::handle_point;
use crate::app::sheen_app::SheenApp;
use crate::app::tools::{LassoStroke, SelectMode, Tool};

impl SheenApp {
    /// Applies this frame's pointer input over the viewport `rect` (its `response`) to the camera and the tools.
    pub(super) fn viewport_input(&mut self, ui: &egui::Ui, response: &egui::Response, rect: egui::Rect) {
        let size = DVec2::new(f64::from(rect.width().max(1.0)), f64::from(rect.height().max(1.0)));
        let aspect = size.x / size.y;
        let to_local = |p: Pos2| p - rect.min.to_vec2();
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

    /// Closes the polygon lasso being drawn and applies it to the region with `mode` (a polygon too small to
    /// close stays open).
    pub(crate) fn finish_polygon(&mut self, mode: SelectMode) {
        if let Some(stroke) = self.region_edit.lasso.take() {
            if stroke.tool == Tool::PolygonLasso && stroke.is_closed_shape() {
                self.apply_lasso(&stroke.points, mode);
            } else if stroke.tool == Tool::PolygonLasso {
                self.region_edit.lasso = Some(stroke);
            }
        }
    }

    /// The sweep handle in viewport pixels, if it is in front of the camera.
    pub(super) fn handle_screen_point(&self, size: DVec2) -> Option<Pos2> {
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
}
