//! Wide screen-space segments: highlight polylines, target curves, the light array and point markers.

use bytemuck::{Pod, Zeroable};
use glam::DVec3;

/// One segment of `shaders/lines.wgsl`, in model space. A segment whose two ends coincide draws a square
/// point marker.
#[repr(C)]
#[derive(Debug, Clone, Copy, PartialEq, Pod, Zeroable)]
pub struct LineInstance {
    /// First end, model space.
    pub a_model: [f32; 3],
    /// Second end, model space.
    pub b_model: [f32; 3],
    /// Linear RGBA colour (display values; the viewport is not colour managed).
    pub color: [f32; 4],
    /// Width scale (1 = the frame's line width or point size) and the pull towards the camera in
    /// normalized depth.
    pub style: [f32; 2],
}

impl LineInstance {
    /// A segment between two world points, stored relative to `origin_world`.
    pub fn new(a_world: DVec3, b_world: DVec3, origin_world: DVec3, color: [f32; 4], width: f32) -> Self {
        let a = (a_world - origin_world).as_vec3();
        let b = (b_world - origin_world).as_vec3();
        Self { a_model: a.to_array(), b_model: b.to_array(), color, style: [width, 2e-5] }
    }

    /// A square marker at a world point.
    pub fn point(p_world: DVec3, origin_world: DVec3, color: [f32; 4], size: f32) -> Self {
        Self::new(p_world, p_world, origin_world, color, size)
    }

    /// The same segment pulled towards the camera by `pull` in normalized depth (drawn over what it lies on).
    pub fn with_depth_pull(mut self, pull: f32) -> Self {
        self.style[1] = pull;
        self
    }
}

/// A set of segments drawn together, with a generation number that identifies its contents: the renderer
/// keeps one upload per generation, so every distinct `LineData` must carry a distinct generation.
#[derive(Debug, Clone, Default)]
pub struct LineData {
    /// Changes whenever `instances` does.
    pub generation: u64,
    /// The segments.
    pub instances: Vec<LineInstance>,
}
