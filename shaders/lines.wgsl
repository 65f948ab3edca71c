// Screen-space wide segments and point markers: the exact highlight polylines, the blue target curves, the
// light array and the movable-vertex marks. One instance per segment; six vertices expand it to a quad of the
// frame's line width (or point size, for a segment whose ends coincide) in pixels, depth-tested with a small
// pull towards the camera so a line on the surface is not hidden by the surface it lies on. The uniforms
// (`struct Frame`) come from frame.wgsl.


struct SegmentIn {
    @location(0) a_model: vec3<f32>,
    @location(1) b_model: vec3<f32>,
    @location(2) color: vec4<f32>,
    // x: width scale (1 = the frame's line width), y: depth pull in normalized depth units
    @location(3) style: vec2<f32>,
};

struct VertexOut {
    @builtin(position) position_clip: vec4<f32>,
    @location(0) color: vec4<f32>,
    @location(1) across: f32,
};

@vertex
fn vs_main(@builtin(vertex_index) vertex: u32, s: SegmentIn) -> VertexOut {
    let a_clip = frame.clip_from_model * vec4<f32>(s.a_model, 1.0);
    let b_clip = frame.clip_from_model * vec4<f32>(s.b_model, 1.0);
    // Corner order of two triangles: (0,-) (1,-) (1,+) (0,-) (1,+) (0,+).
    var end_is_b = array<u32, 6>(0u, 1u, 1u, 0u, 1u, 0u);
    var side = array<f32, 6>(-1.0, -1.0, 1.0, -1.0, 1.0, 1.0);
    let at_b = end_is_b[vertex] == 1u;
    var p_clip = select(a_clip, b_clip, at_b);
    let size = frame.viewport.xy;
    let a_px = a_clip.xy / max(a_clip.w, 1e-9) * size * 0.5;
    let b_px = b_clip.xy / max(b_clip.w, 1e-9) * size * 0.5;
    var dir = b_px - a_px;
    let is_point = length(dir) < 1e-3;
    if is_point {
        dir = vec2<f32>(1.0, 0.0);
    }
    dir = normalize(dir);
    let normal = vec2<f32>(-dir.y, dir.x);
    var width = frame.viewport.z * s.style.x;
    if is_point {
        width = frame.viewport.w * s.style.x;
    }
    let half_width = 0.5 * width + 0.5;
    // Extend along the segment by half a width so joints between segments of a polyline have no gaps.
    let along = select(-1.0, 1.0, at_b) * half_width;
    let offset_px = normal * side[vertex] * half_width + dir * along;
    p_clip = vec4<f32>(p_clip.xy + offset_px / size * 2.0 * p_clip.w, p_clip.z - s.style.y * p_clip.w, p_clip.w);
    var out: VertexOut;
    out.position_clip = p_clip;
    out.color = s.color;
    out.across = side[vertex] * half_width;
    return out;
}

@fragment
fn fs_main(in: VertexOut) -> @location(0) vec4<f32> {
    return in.color;
}
