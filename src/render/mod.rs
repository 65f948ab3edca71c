//! GPU drawing of meshes and polylines with wgpu: the pipelines, buffers and shaders of the viewport.
//!
//! This layer knows meshes, polylines and a camera matrix; it knows nothing of egui panels. The app hands it a
//! [`SceneFrame`] per frame through an `egui_wgpu` paint callback; the offscreen renderer hands it the same
//! frame for tests and benchmarks without a window. Everything is drawn into the renderer's own colour and
//! depth textures (so it works where the host render pass has no depth attachment) and then copied into the
//! host pass.

mod frame_uniforms;
mod line_instance;
mod mesh_data;
mod offscreen;
mod scene_frame;
mod scene_renderer;

pub use frame_uniforms::FrameUniforms;
pub use line_instance::{LineData, LineInstance};
pub use mesh_data::{MeshData, MeshVertex, RegionMark};
pub use offscreen::{render_to_rgba, OffscreenError, OffscreenRenderer};
pub use scene_frame::{DisplaySettings, SceneFrame, Shading, Stripes, ValueMap};
pub use scene_renderer::SceneRenderer;
