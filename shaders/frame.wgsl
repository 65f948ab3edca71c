// The per-frame uniforms shared by the scene shaders (`render::FrameUniforms`); prepended to mesh.wgsl and
// lines.wgsl when they are compiled. Every position is in model space: world coordinates minus the model's
// centre, so f32 keeps precision on car bodies measured in millimetres far from the origin.

struct Frame {
    clip_from_model: mat4x4<f32>,
    eye_model: vec4<f32>,
    light_origin_model: vec4<f32>,
    light_normal: vec4<f32>,
    light_direction: vec4<f32>,
    // x: spacing, y: count (0 = unbounded), z: stripe width in pixels, w: sine of the grazing cut-off
    light_params: vec4<f32>,
    // x, y: viewport size in pixels, z: line width in pixels, w: point size in pixels
    viewport: vec4<f32>,
    // x: flat shading, y: per-pixel stripes (0 none, 1 highlight lines, 2 reflection lines),
    // z: colour map (0 none, 1 displacement, 2 diverging value, 3 sequential value), w: region tint
    flags: vec4<u32>,
    // x: displacement that maps to the top of the colour map
    colormap: vec4<f32>,
};

@group(0) @binding(0) var<uniform> frame: Frame;
