// The mesh pass: smooth or flat shading, the per-pixel highlight stripes (method.md eq. 1 evaluated from the
// interpolated position and normal), the region tint and the displacement colour map.
// The uniforms (`struct Frame`) come from frame.wgsl.


struct VertexIn {
    @location(0) position_model: vec3<f32>,
    @location(1) normal_model: vec3<f32>,
    // 0: outside the region, 1: in the region, 2: movable
    @location(2) region: f32,
    @location(3) displacement: f32,
};

struct VertexOut {
    @builtin(position) position_clip: vec4<f32>,
    @location(0) position_model: vec3<f32>,
    @location(1) normal_model: vec3<f32>,
    @location(2) region: f32,
    @location(3) displacement: f32,
};

@vertex
fn vs_main(v: VertexIn) -> VertexOut {
    var out: VertexOut;
    out.position_clip = frame.clip_from_model * vec4<f32>(v.position_model, 1.0);
    out.position_model = v.position_model;
    out.normal_model = v.normal_model;
    out.region = v.region;
    out.displacement = v.displacement;
    return out;
}

// A colour ramp through three stops: c0 at t = 0, c1 at 0.5, c2 at 1 (clamped).
fn three_stops(c0: vec3<f32>, c1: vec3<f32>, c2: vec3<f32>, t: f32) -> vec3<f32> {
    let x = clamp(t, 0.0, 1.0);
    if x < 0.5 {
        return mix(c0, c1, x * 2.0);
    }
    return mix(c1, c2, (x - 0.5) * 2.0);
}

// The displacement map: the neutral surface colour where nothing moved, through yellow to red at the
// largest displacement.
fn ramp(t: f32) -> vec3<f32> {
    return three_stops(vec3<f32>(0.72, 0.74, 0.78), vec3<f32>(0.98, 0.80, 0.25), vec3<f32>(0.80, 0.08, 0.08), t);
}

// Blue (0) through white (0.5) to red (1): the curvature map of signed values, 0 in the middle.
fn diverging(t: f32) -> vec3<f32> {
    return three_stops(vec3<f32>(0.15, 0.35, 0.85), vec3<f32>(0.92, 0.92, 0.92), vec3<f32>(0.85, 0.15, 0.12), t);
}

// Coverage in 0..1 of an anti-aliased stripe centred on every integer of `u`, `width_px` pixels wide.
// Where the stripes come closer than about two pixels apart (near a silhouette eq. 1 packs them without
// bound) they fade out over one more pixel of period instead of aliasing into black bands that read as
// defects: at a period of 3 px and more they are drawn in full.
fn stripe(u: f32, width_px: f32) -> f32 {
    let du = max(fwidth(u), 1e-6);
    let dist_px = abs(fract(u + 0.5) - 0.5) / du;
    let period_px = 1.0 / du;
    let fade = clamp(period_px - 2.0, 0.0, 1.0);
    return fade * clamp(0.5 * width_px + 0.5 - dist_px, 0.0, 1.0);
}

@fragment
fn fs_main(in: VertexOut, @builtin(front_facing) front: bool) -> @location(0) vec4<f32> {
    var n = normalize(in.normal_model);
    if frame.flags.x != 0u {
        n = normalize(cross(dpdx(in.position_model), dpdy(in.position_model)));
    }
    let to_eye = normalize(frame.eye_model.xyz - in.position_model);
    if dot(n, to_eye) < 0.0 {
        n = -n;
    }
    // A headlight plus a fixed fill light: the shape reads clearly from every direction.
    let key = normalize(to_eye + vec3<f32>(0.2, 0.3, 0.0));
    let diffuse = 0.25 + 0.65 * max(dot(n, key), 0.0);
    let half_vec = normalize(key + to_eye);
    let specular = 0.25 * pow(max(dot(n, half_vec), 0.0), 48.0);
    var base = vec3<f32>(0.72, 0.74, 0.78);
    if !front {
        base = vec3<f32>(0.55, 0.45, 0.45);
    }
    if frame.flags.z == 2u {
        base = diverging(in.displacement);
    } else if frame.flags.z != 0u {
        base = ramp(in.displacement / max(frame.colormap.x, 1e-30));
    }
    if frame.flags.w != 0u && frame.flags.z == 0u && in.region > 0.5 {
        let tint = select(vec3<f32>(1.0, 0.80, 0.45), vec3<f32>(1.0, 0.65, 0.35), in.region > 1.5);
        base = mix(base, tint, 0.3);
    }
    var color = base * diffuse + vec3<f32>(specular);

    if frame.flags.y != 0u {
        let nn = normalize(in.normal_model);
        var u = 0.0;
        var defined = false;
        if frame.flags.y == 1u {
            // Highlight lines, eq. 1 with the interpolated (unit) normal: d = ((P − A0) × H) · N / (Z · N).
            let zn = dot(frame.light_normal.xyz, nn);
            // The grazing cut-off (light_params.w = its sine), as the exact model applies it.
            if abs(zn) > max(1e-6, frame.light_params.w) {
                let d = dot(cross(in.position_model - frame.light_origin_model.xyz, frame.light_direction.xyz), nn) / zn;
                u = d / frame.light_params.x;
                defined = true;
            }
        } else {
            // Reflection lines: the view ray reflected at P meets the light plane at X; u is X's distance across
            // the sources (H × Z) from source 0, in spacings. They move with the eye, as a real reflection does.
            let view = normalize(in.position_model - frame.eye_model.xyz);
            let r = reflect(view, nn);
            let rz = dot(r, frame.light_normal.xyz);
            if abs(rz) > 1e-6 {
                let t = dot(frame.light_origin_model.xyz - in.position_model, frame.light_normal.xyz) / rz;
                if t > 0.0 {
                    let x = in.position_model + t * r;
                    let across = cross(frame.light_direction.xyz, frame.light_normal.xyz);
                    u = dot(x - frame.light_origin_model.xyz, across) / frame.light_params.x;
                    defined = true;
                }
            }
        }
        let count = frame.light_params.y;
        if defined && (count <= 0.0 || (u > -0.5 && u < count - 0.5)) {
            let a = stripe(u, frame.light_params.z);
            color = mix(color, vec3<f32>(0.04, 0.04, 0.05), a);
        }
    }
    return vec4<f32>(color, 1.0);
}
