//! The bridge from egui to the renderer: an `egui_wgpu` paint callback that draws the scene into the
//! renderer's own textures in `prepare` and copies it into egui's pass in `paint`.

use egui_wgpu::wgpu;

use std::sync::Arc;

use crate::app::sheen_app::{SheenApp, ViewMode};
use crate::render::{SceneFrame, SceneRenderer, Stripes};

/// One frame of the viewport, handed to egui's renderer.
pub struct ViewportCallback {
    /// What to draw.
    pub frame: SceneFrame,
    /// The viewport's size in physical pixels.
    pub size_px: [u32; 2],
}

/// Puts the scene renderer into egui's callback resources (once, at start-up).
pub fn install(render_state: &egui_wgpu::RenderState) {
    let sample_count = SceneRenderer::best_sample_count(&render_state.adapter);
    let renderer = SceneRenderer::new(&render_state.device, render_state.target_format, sample_count);
    render_state.renderer.write().callback_resources.insert(renderer);
}

impl egui_wgpu::CallbackTrait for ViewportCallback {
    fn prepare(
        &self,
        device: &wgpu::Device,
        queue: &wgpu::Queue,
        _screen_descriptor: &egui_wgpu::ScreenDescriptor,
        egui_encoder: &mut wgpu::CommandEncoder,
        callback_resources: &mut egui_wgpu::CallbackResources,
    ) -> Vec<wgpu::CommandBuffer> {
        if let Some(renderer) = callback_resources.get_mut::<SceneRenderer>() {
            renderer.render(device, queue, egui_encoder, self.size_px, &self.frame);
        }
        Vec::new()
    }

    fn paint(
        &self,
        _info: egui::PaintCallbackInfo,
        render_pass: &mut wgpu::RenderPass<'static>,
        callback_resources: &egui_wgpu::CallbackResources,
    ) {
        if let Some(renderer) = callback_resources.get::<SceneRenderer>() {
            renderer.blit(render_pass);
        }
    }
}

impl SheenApp {
    /// What the viewport draws now, for a viewport of `aspect` = width / height.
    pub(crate) fn scene_frame(&self, aspect: f64) -> SceneFrame {
        use crate::app::targets_display::TargetsDisplay;
        let mut layers = Vec::new();
        // The targets first, so that the lines they are compared with are drawn over them.
        let faired_here = matches!(self.region_edit.history.last(), Some(crate::app::history::Change::Geometry { .. }));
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
}
