//! The viewport: the pointer's input (camera, lasso, brush, the light array's handle), the paint callback
//! that draws the scene, and the overlays over it (strokes, brush, handle, load progress).

mod callback;
mod input;
mod overlays;

pub(crate) use callback::install;

use egui::{Color32, Sense};
use glam::DVec2;

use super::sheen_app::SheenApp;
use callback::ViewportCallback;

impl SheenApp {
    /// The central viewport: takes the pointer, paints the scene, draws the overlays.
    pub(crate) fn viewport_ui(&mut self, ui: &mut egui::Ui) {
        let rect = ui.max_rect();
        let response = ui.allocate_rect(rect, Sense::click_and_drag());
        let ppp = ui.ctx().pixels_per_point();
        self.pixels_per_point = ppp;
        let size_px = [(rect.width() * ppp).round().max(1.0) as u32, (rect.height() * ppp).round().max(1.0) as u32];
        self.viewport_size_px = [rect.width().max(1.0) as u32, rect.height().max(1.0) as u32];
        self.viewport_rect = rect;
        let size = DVec2::new(f64::from(rect.width().max(1.0)), f64::from(rect.height().max(1.0)));
        let aspect = size.x / size.y;

        self.viewport_input(ui, &response, rect);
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

        self.viewport_overlays(ui, rect);
    }
}
