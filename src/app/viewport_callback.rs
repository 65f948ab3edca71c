//! The bridge from egui to the renderer: an `egui_wgpu` paint callback that draws the scene into the
//! renderer's own textures in `prepare` and copies it into egui's pass in `paint`.

use egui_wgpu::wgpu;

use crate::render::{SceneFrame, SceneRenderer};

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
