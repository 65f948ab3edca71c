//! The uniform block shared by every shader of the viewport.

use bytemuck::{Pod, Zeroable};
use glam::{DMat4, DVec3};

use super::scene_frame::{SceneFrame, Shading, Stripes, ValueMap};

/// The per-frame constants of `shaders/*.wgsl` (`struct Frame`), in model space (world minus the model
/// origin), laid out as the shaders expect.
#[repr(C)]
#[derive(Debug, Clone, Copy, Pod, Zeroable)]
pub struct FrameUniforms {
    /// Model space to clip space.
    pub clip_from_model: [[f32; 4]; 4],
    /// Camera position in model space.
    pub eye_model: [f32; 4],
    /// A point on light source 0, in model space.
    pub light_origin_model: [f32; 4],
    /// Unit normal of the light plane (Z).
    pub light_normal: [f32; 4],
    /// Unit direction of the sources (H).
    pub light_direction: [f32; 4],
    /// Spacing, count (0 for unbounded), stripe width in pixels, sine of the grazing cut-off.
    pub light_params: [f32; 4],
    /// Viewport width and height in pixels, line width and point size in pixels.
    pub viewport: [f32; 4],
    /// Flat shading (0/1), per-pixel stripes (0 none, 1 highlight, 2 reflection), displacement colour map
    /// (0/1), region tint (0/1).
    pub flags: [u32; 4],
    /// Displacement at the top of the colour map, then unused.
    pub colormap: [f32; 4],
}

fn vec4(v: DVec3) -> [f32; 4] {
    [v.x as f32, v.y as f32, v.z as f32, 0.0]
}

impl FrameUniforms {
    /// The uniforms for drawing `frame` into a `width × height` pixel target, with model space centred on
    /// `origin_world`.
    pub fn new(frame: &SceneFrame, origin_world: DVec3, width: u32, height: u32) -> Self {
        // OpenGL-style clip depth (−1…1) to wgpu's (0…1): z' = (z + w) / 2.
        let depth_fix = DMat4::from_cols_array(&[
            1.0, 0.0, 0.0, 0.0, //
            0.0, 1.0, 0.0, 0.0, //
            0.0, 0.0, 0.5, 0.0, //
            0.0, 0.0, 0.5, 1.0,
        ]);
        let clip_from_model = depth_fix * frame.clip_from_world * DMat4::from_translation(origin_world);
        let d = &frame.display;
        let stripes = match (&frame.light, d.stripes) {
            (None, _) | (_, Stripes::Off) => 0,
            (Some(_), Stripes::Highlight) => 1,
            (Some(_), Stripes::Reflection) => 2,
        };
        let (origin, normal, direction, spacing, count, grazing_sin) = match &frame.light {
            Some(light) if stripes != 0 => (
                light.origin() - origin_world,
                light.plane_normal(),
                light.direction(),
                light.spacing(),
                light.count().map_or(0.0, |n| n as f32),
                light.grazing_sin() as f32,
            ),
            _ => (DVec3::ZERO, DVec3::Z, DVec3::X, 1.0, 0.0, 0.0),
        };
        Self {
            clip_from_model: clip_from_model.as_mat4().to_cols_array_2d(),
            eye_model: vec4(frame.eye_world - origin_world),
            light_origin_model: vec4(origin),
            light_normal: vec4(normal),
            light_direction: vec4(direction),
            light_params: [spacing as f32, count, d.stripe_width_px, grazing_sin],
            viewport: [width as f32, height as f32, d.line_width_px, d.point_size_px],
            flags: [
                u32::from(d.shading == Shading::Flat),
                stripes,
                match (d.value_map, d.colormap_max) {
                    (Some(ValueMap::Diverging), _) => 2,
                    (Some(ValueMap::Sequential), _) => 3,
                    (None, Some(_)) => 1,
                    (None, None) => 0,
                },
                u32::from(d.tint_region),
            ],
            colormap: [if d.value_map.is_some() { 1.0 } else { d.colormap_max.unwrap_or(1.0) as f32 }, 0.0, 0.0, 0.0],
        }
    }
}
