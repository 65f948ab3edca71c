//! Which vertices a camera sees: a software depth buffer, so a lasso on the near side of a car selects
//! nothing on the far side, without needing a GPU (the CLI, tests and headless tools use it too).

use glam::{DMat4, DVec3, DVec4};

/// The depth (normalized device z, −1 near … 1 far) of the nearest surface at every pixel of a viewport.
#[derive(Debug, Clone)]
pub struct DepthBuffer {
    width: usize,
    height: usize,
    depth: Vec<f32>,
    clip_from_world: DMat4,
}

impl DepthBuffer {
    /// Rasterizes every triangle through `clip_from_world` into a `width × height` buffer. Triangles with a
    /// corner behind the camera are skipped (the lasso only ever concerns what is in front of it).
    pub fn render(
        positions: &[DVec3],
        triangles: &[[u32; 3]],
        clip_from_world: DMat4,
        width: usize,
        height: usize,
    ) -> Self {
        let (width, height) = (width.clamp(1, 8192), height.clamp(1, 8192));
        let mut depth = vec![f32::INFINITY; width * height];
        let to_screen = |p: DVec3| -> Option<DVec3> {
            let c: DVec4 = clip_from_world * p.extend(1.0);
            if c.w <= f64::EPSILON {
                return None;
            }
            let ndc = c.truncate() / c.w;
            Some(DVec3::new((ndc.x + 1.0) * 0.5 * width as f64, (1.0 - ndc.y) * 0.5 * height as f64, ndc.z))
        };
        let screen: Vec<Option<DVec3>> = positions.iter().map(|&p| to_screen(p)).collect();
        for tri in triangles {
            let (Some(a), Some(b), Some(c)) =
                (screen[tri[0] as usize], screen[tri[1] as usize], screen[tri[2] as usize])
            else {
                continue;
            };
            let area = (b.x - a.x) * (c.y - a.y) - (b.y - a.y) * (c.x - a.x);
            if area.abs() < 1e-12 || !area.is_finite() {
                continue;
            }
            let x0 = a.x.min(b.x).min(c.x).floor().max(0.0) as usize;
            let x1 = (a.x.max(b.x).max(c.x).ceil().max(0.0) as usize).min(width - 1);
            let y0 = a.y.min(b.y).min(c.y).floor().max(0.0) as usize;
            let y1 = (a.y.max(b.y).max(c.y).ceil().max(0.0) as usize).min(height - 1);
            for y in y0..=y1 {
                for x in x0..=x1 {
                    let (px, py) = (x as f64 + 0.5, y as f64 + 0.5);
                    let w0 = ((b.x - px) * (c.y - py) - (b.y - py) * (c.x - px)) / area;
                    let w1 = ((c.x - px) * (a.y - py) - (c.y - py) * (a.x - px)) / area;
                    let w2 = 1.0 - w0 - w1;
                    if w0 < 0.0 || w1 < 0.0 || w2 < 0.0 {
                        continue;
                    }
                    let z = (w0 * a.z + w1 * b.z + w2 * c.z) as f32;
                    let slot = &mut depth[y * width + x];
                    if z < *slot {
                        *slot = z;
                    }
                }
            }
        }
        Self { width, height, depth, clip_from_world }
    }

    /// Whether a point is visible: in front of the camera, inside the viewport and not behind the stored
    /// surface by more than `tolerance` (in normalized depth; a few 1e-4 absorbs the point's own surface).
    pub fn is_visible(&self, p_world: DVec3, tolerance: f64) -> bool {
        let c = self.clip_from_world * p_world.extend(1.0);
        if c.w <= f64::EPSILON {
            return false;
        }
        let ndc = c.truncate() / c.w;
        let x = (ndc.x + 1.0) * 0.5 * self.width as f64;
        let y = (1.0 - ndc.y) * 0.5 * self.height as f64;
        if !(x >= 0.0 && y >= 0.0 && x < self.width as f64 && y < self.height as f64) {
            return false;
        }
        // A vertex sits on the edges of its own triangles, where pixel centres may belong to a neighbour, and
        // on a slope the depth changes from pixel to pixel: compare with the nearest depth of the 3 × 3
        // neighbourhood, allowing for the depth range the surface itself spans there.
        let (xi, yi) = (x as usize, y as usize);
        let (mut nearest, mut farthest) = (f32::INFINITY, f32::NEG_INFINITY);
        for yy in yi.saturating_sub(1)..=(yi + 1).min(self.height - 1) {
            for xx in xi.saturating_sub(1)..=(xi + 1).min(self.width - 1) {
                let d = self.depth[yy * self.width + xx];
                if d.is_finite() {
                    nearest = nearest.min(d);
                    farthest = farthest.max(d);
                }
            }
        }
        if !nearest.is_finite() {
            return true;
        }
        ndc.z <= f64::from(nearest) + tolerance + f64::from(farthest - nearest)
    }
}

/// The nearest triangle a ray from `origin_world` along `direction_world` hits, with the barycentric
/// weights of the hit on its three corners: what the pointer is over, for reading a value off the
/// surface (the curvature map's hover readout).
pub fn pick_triangle(
    positions: &[DVec3],
    triangles: &[[u32; 3]],
    origin_world: DVec3,
    direction_world: DVec3,
) -> Option<(usize, [f64; 3])> {
    let mut best: Option<(f64, usize, [f64; 3])> = None;
    for (t, tri) in triangles.iter().enumerate() {
        let [a, b, c] = tri.map(|i| positions[i as usize]);
        // Möller–Trumbore, both faces.
        let (e1, e2) = (b - a, c - a);
        let p = direction_world.cross(e2);
        let det = e1.dot(p);
        if det.abs() < 1e-300 || !det.is_finite() {
            continue;
        }
        let inv = 1.0 / det;
        let s = origin_world - a;
        let u = s.dot(p) * inv;
        if !(0.0..=1.0).contains(&u) {
            continue;
        }
        let q = s.cross(e1);
        let v = direction_world.dot(q) * inv;
        if v < 0.0 || u + v > 1.0 {
            continue;
        }
        let distance = e2.dot(q) * inv;
        if distance > 0.0 && best.is_none_or(|(d, _, _)| distance < d) {
            best = Some((distance, t, [1.0 - u - v, u, v]));
        }
    }
    best.map(|(_, t, w)| (t, w))
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::core::fairing::Region;
    use crate::core::testing::shapes;
    use glam::DVec2;

    #[test]
    fn a_full_screen_lasso_selects_only_the_near_hemisphere() {
        let sphere = shapes::uv_sphere(DVec3::ZERO, 1.0, 40, 80).expect("mesh");
        let view = glam::dcamera::rh::view::look_at_mat4(DVec3::new(0.0, 0.0, 5.0), DVec3::ZERO, DVec3::Y);
        let clip_from_world = glam::dcamera::rh::proj::opengl::perspective(0.8, 1.0, 0.1, 100.0) * view;
        let depth = DepthBuffer::render(sphere.positions(), sphere.triangles(), clip_from_world, 400, 400);
        let screen = [DVec2::new(-1.0, -1.0), DVec2::new(1.0, -1.0), DVec2::new(1.0, 1.0), DVec2::new(-1.0, 1.0)];
        let region = Region::from_lasso(sphere.positions(), clip_from_world, &screen, |v| {
            depth.is_visible(sphere.positions()[v as usize], 2e-4)
        })
        .expect("lasso");
        assert!(!region.is_empty());
        for v in region.vertices() {
            // Seen from z = 5, the horizon of a unit sphere is at z = 1/5.
            assert!(sphere.positions()[v as usize].z > 0.15, "far-side vertex {v} selected");
        }
        let front = sphere.positions().iter().filter(|p| p.z > 0.3).count();
        let selected_front = region.vertices().iter().filter(|&&v| sphere.positions()[v as usize].z > 0.3).count();
        assert_eq!(selected_front, front, "a visible front vertex was missed");
    }
}
