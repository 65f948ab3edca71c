//! Rendering without a window: for render tests, screenshots and the frame-time benchmark.

use super::scene_frame::SceneFrame;
use super::scene_renderer::SceneRenderer;

/// Why offscreen rendering is unavailable.
#[derive(Debug, thiserror::Error)]
pub enum OffscreenError {
    /// No adapter (not even a software one such as lavapipe) is installed.
    #[error("no graphics adapter: {0} (install mesa-vulkan-drivers for software rendering)")]
    NoAdapter(String),
    /// The adapter refused to create a device.
    #[error("could not open the graphics device: {0}")]
    Device(String),
    /// Reading the image back failed.
    #[error("reading the rendered image back failed: {0}")]
    Readback(String),
}

/// A headless device with a [`SceneRenderer`].
pub struct OffscreenRenderer {
    device: wgpu::Device,
    queue: wgpu::Queue,
    scene: SceneRenderer,
    adapter_name: String,
}

impl OffscreenRenderer {
    /// Opens the default adapter (`WGPU_BACKEND` and friends are honoured).
    pub fn new() -> Result<Self, OffscreenError> {
        let instance = wgpu::Instance::new(wgpu::InstanceDescriptor::new_without_display_handle_from_env());
        let adapter = pollster::block_on(instance.request_adapter(&wgpu::RequestAdapterOptions {
            power_preference: wgpu::PowerPreference::HighPerformance,
            ..Default::default()
        }))
        .map_err(|e| OffscreenError::NoAdapter(e.to_string()))?;
        let (device, queue) = pollster::block_on(
            adapter.request_device(&wgpu::DeviceDescriptor { label: Some("sheen offscreen"), ..Default::default() }),
        )
        .map_err(|e| OffscreenError::Device(e.to_string()))?;
        let sample_count = SceneRenderer::best_sample_count(&adapter);
        let scene = SceneRenderer::new(&device, wgpu::TextureFormat::Rgba8Unorm, sample_count);
        let info = adapter.get_info();
        Ok(Self { device, queue, scene, adapter_name: format!("{} ({:?})", info.name, info.backend) })
    }

    /// The adapter's name and backend, for benchmark records.
    pub fn adapter_name(&self) -> &str {
        &self.adapter_name
    }

    /// Draws one frame and waits until the GPU has finished it.
    pub fn render(&mut self, size: [u32; 2], frame: &SceneFrame) -> Result<(), OffscreenError> {
        let mut encoder = self.device.create_command_encoder(&wgpu::CommandEncoderDescriptor { label: None });
        self.scene.render(&self.device, &self.queue, &mut encoder, size, frame);
        self.queue.submit([encoder.finish()]);
        self.device
            .poll(wgpu::PollType::Wait { submission_index: None, timeout: None })
            .map_err(|e| OffscreenError::Readback(e.to_string()))?;
        Ok(())
    }

    /// Draws one frame and returns its pixels, RGBA8 rows top to bottom.
    pub fn render_to_rgba(&mut self, size: [u32; 2], frame: &SceneFrame) -> Result<Vec<u8>, OffscreenError> {
        render_to_rgba(&self.device, &self.queue, &mut self.scene, size, frame)
    }
}

/// Draws `frame` with `scene` (created for an `Rgba8Unorm` output) and reads the pixels back, RGBA8 rows top
/// to bottom: the viewport's image for tests, benchmarks and the app's PNG export.
pub fn render_to_rgba(
    device: &wgpu::Device,
    queue: &wgpu::Queue,
    scene: &mut SceneRenderer,
    size: [u32; 2],
    frame: &SceneFrame,
) -> Result<Vec<u8>, OffscreenError> {
    let mut encoder = device.create_command_encoder(&wgpu::CommandEncoderDescriptor { label: None });
    scene.render(device, queue, &mut encoder, size, frame);
    let texture = scene.scene_texture().ok_or_else(|| OffscreenError::Readback("no scene".into()))?;
    let [w, h] = [texture.width(), texture.height()];
    let row = (w * 4).div_ceil(wgpu::COPY_BYTES_PER_ROW_ALIGNMENT) * wgpu::COPY_BYTES_PER_ROW_ALIGNMENT;
    let buffer = device.create_buffer(&wgpu::BufferDescriptor {
        label: Some("sheen readback"),
        size: u64::from(row) * u64::from(h),
        usage: wgpu::BufferUsages::COPY_DST | wgpu::BufferUsages::MAP_READ,
        mapped_at_creation: false,
    });
    encoder.copy_texture_to_buffer(
        texture.as_image_copy(),
        wgpu::TexelCopyBufferInfo {
            buffer: &buffer,
            layout: wgpu::TexelCopyBufferLayout { offset: 0, bytes_per_row: Some(row), rows_per_image: Some(h) },
        },
        wgpu::Extent3d { width: w, height: h, depth_or_array_layers: 1 },
    );
    queue.submit([encoder.finish()]);
    let slice = buffer.slice(..);
    let (tx, rx) = std::sync::mpsc::channel();
    slice.map_async(wgpu::MapMode::Read, move |r| {
        let _ = tx.send(r);
    });
    device
        .poll(wgpu::PollType::Wait { submission_index: None, timeout: None })
        .map_err(|e| OffscreenError::Readback(e.to_string()))?;
    rx.recv()
        .map_err(|e| OffscreenError::Readback(e.to_string()))?
        .map_err(|e| OffscreenError::Readback(e.to_string()))?;
    let data = slice.get_mapped_range().map_err(|e| OffscreenError::Readback(e.to_string()))?;
    let mut pixels = Vec::with_capacity((w * h * 4) as usize);
    for y in 0..h as usize {
        let start = y * row as usize;
        pixels.extend_from_slice(&data[start..start + (w * 4) as usize]);
    }
    drop(data);
    buffer.unmap();
    Ok(pixels)
}
