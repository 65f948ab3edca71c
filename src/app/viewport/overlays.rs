//! What the viewport draws over the scene: the lasso or polygon being drawn, the brush, the light array's
//! sweep handle and the load progress.

use egui::{Color32, Pos2, Stroke, Vec2};
use glam::DVec2;

use crate::app::sheen_app::SheenApp;
use crate::app::tools::Tool;

impl SheenApp {
    /// Draws the overlays over the viewport `rect`.
    pub(super) fn viewport_overlays(&self, ui: &mut egui::Ui, rect: egui::Rect) {
        let size = DVec2::new(f64::from(rect.width().max(1.0)), f64::from(rect.height().max(1.0)));
        let (modifiers, pointer) = ui.ctx().input(|i| (i.modifiers, i.pointer.clone()));
        let handle_px = self.handle_screen_point(size);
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
}
