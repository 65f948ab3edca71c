//! The turntable camera: orbit about a vertical axis so the horizon stays level, pan, zoom to the cursor.

use glam::{DMat4, DVec2, DVec3, DVec4};

/// Which world axis points up (the turntable axis).
#[derive(Debug, Clone, Copy, PartialEq, Eq, serde::Serialize, serde::Deserialize)]
pub enum UpAxis {
    /// +Y up (glTF and most DCC tools).
    Y,
    /// +Z up (CAD and most car-body data).
    Z,
}

impl UpAxis {
    /// The up vector.
    pub fn vector(self) -> DVec3 {
        match self {
            UpAxis::Y => DVec3::Y,
            UpAxis::Z => DVec3::Z,
        }
    }

    /// The forward axis of the "front" view (looking along it).
    fn front(self) -> DVec3 {
        match self {
            UpAxis::Y => -DVec3::Z,
            UpAxis::Z => DVec3::Y,
        }
    }
}

/// Standard views.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum StandardView {
    /// Looking along the front axis.
    Front,
    /// Looking down the up axis.
    Top,
    /// Looking from the right side.
    Side,
    /// A three-quarter view.
    Iso,
}

/// An orbiting perspective camera. Angles are about the up axis (yaw) and above the horizon (pitch).
#[derive(Debug, Clone, Copy, PartialEq, serde::Serialize, serde::Deserialize)]
pub struct Camera {
    /// The point orbited and zoomed towards.
    pub target_world: DVec3,
    /// Distance from the eye to the target.
    pub distance: f64,
    /// Rotation about the up axis, radians.
    pub yaw: f64,
    /// Elevation above the horizon, radians, within ±89°.
    pub pitch: f64,
    /// Vertical field of view, radians.
    pub fov_y: f64,
    /// The turntable axis.
    pub up: UpAxis,
    /// Radius of the model, for the clip planes.
    pub scene_radius: f64,
}

/// How much farther than the tightest fit [`Camera::fit`] places the eye.
pub const FIT_MARGIN: f64 = 1.08;

const MAX_PITCH: f64 = 89.0 * std::f64::consts::PI / 180.0;

impl Camera {
    /// A three-quarter view of a bounding box, framed for a viewport of `aspect` = width / height.
    pub fn fitted(min: DVec3, max: DVec3, up: UpAxis, aspect: f64) -> Self {
        let mut camera = Self {
            target_world: DVec3::ZERO,
            distance: 1.0,
            yaw: 0.0,
            pitch: 0.0,
            fov_y: 35f64.to_radians(),
            up,
            scene_radius: 1.0,
        };
        camera.set_view(StandardView::Iso);
        camera.fit(min, max, aspect);
        camera
    }

    /// Frames a bounding box without changing the direction of view: the eye backs off until all eight
    /// corners lie inside the viewport of `aspect` = width / height, with a margin of [`FIT_MARGIN`]. A
    /// long part (a ship hull) seen from three quarters needs far less than its bounding sphere vertically
    /// and more than it horizontally in a narrow viewport; the sphere alone left its ends outside.
    pub fn fit(&mut self, min: DVec3, max: DVec3, aspect: f64) {
        if !(min.is_finite() && max.is_finite()) {
            return;
        }
        let radius = (0.5 * (max - min).length()).max(1e-9);
        let center = 0.5 * (min + max);
        self.target_world = center;
        self.scene_radius = radius;
        let aspect = if aspect.is_finite() && aspect > 0.0 { aspect } else { 1.0 };
        let tan_y = (0.5 * self.fov_y).tan();
        let tan_x = tan_y * aspect;
        let backward = self.backward();
        let right = (-backward).cross(self.up.vector()).normalize_or_zero();
        let up_view = right.cross(-backward);
        let mut distance: f64 = 0.0;
        for k in 0..8 {
            let corner = DVec3::new(
                if k & 1 == 0 { min.x } else { max.x },
                if k & 2 == 0 { min.y } else { max.y },
                if k & 4 == 0 { min.z } else { max.z },
            );
            let offset = corner - center;
            let (x, y, z) = (offset.dot(right), offset.dot(up_view), offset.dot(backward));
            distance = distance.max(z + (x.abs() / tan_x).max(y.abs() / tan_y));
        }
        self.distance = (FIT_MARGIN * distance).max(1e-3 * radius);
    }

    /// Turns to a standard view.
    pub fn set_view(&mut self, view: StandardView) {
        let (yaw, pitch) = match view {
            StandardView::Front => (0.0, 0.0),
            StandardView::Top => (0.0, MAX_PITCH),
            StandardView::Side => (std::f64::consts::FRAC_PI_2, 0.0),
            StandardView::Iso => (-35f64.to_radians(), 30f64.to_radians()),
        };
        self.yaw = yaw;
        self.pitch = pitch;
    }

    /// Unit vector from the target towards the eye.
    fn backward(&self) -> DVec3 {
        let up = self.up.vector();
        let front = self.up.front();
        let side = front.cross(up);
        let (sy, cy) = self.yaw.sin_cos();
        let (sp, cp) = self.pitch.sin_cos();
        let horizontal = -front * cy + side * sy;
        (horizontal * cp + up * sp).normalize()
    }

    /// Eye position.
    pub fn eye_world(&self) -> DVec3 {
        self.target_world + self.backward() * self.distance
    }

    /// World to view (right-handed, looking down −z).
    pub fn view_from_world(&self) -> DMat4 {
        glam::dcamera::rh::view::look_at_mat4(self.eye_world(), self.target_world, self.up.vector())
    }

    /// View to clip for a viewport of `aspect` = width / height (OpenGL depth convention).
    pub fn clip_from_view(&self, aspect: f64) -> DMat4 {
        let near = (self.distance - 2.0 * self.scene_radius).max(self.distance * 1e-3).max(1e-9);
        let far = self.distance + 2.0 * self.scene_radius;
        glam::dcamera::rh::proj::opengl::perspective(self.fov_y, aspect.max(1e-6), near, far)
    }

    /// World to clip.
    pub fn clip_from_world(&self, aspect: f64) -> DMat4 {
        self.clip_from_view(aspect) * self.view_from_world()
    }

    /// Orbits by a pointer motion of `delta_px` pixels.
    pub fn orbit(&mut self, delta_px: DVec2) {
        self.yaw -= delta_px.x * 0.008;
        self.pitch = (self.pitch + delta_px.y * 0.008).clamp(-MAX_PITCH, MAX_PITCH);
    }

    /// World length of one pixel at the target's depth in a viewport `height_px` high.
    pub fn pixel_size_at_target(&self, height_px: f64) -> f64 {
        2.0 * self.distance * (0.5 * self.fov_y).tan() / height_px.max(1.0)
    }

    /// Moves the view so the content follows a pointer motion of `delta_px`.
    pub fn pan(&mut self, delta_px: DVec2, height_px: f64) {
        let view_from_world = self.view_from_world();
        let world_from_view = view_from_world.inverse();
        let right = world_from_view.transform_vector3(DVec3::X);
        let up = world_from_view.transform_vector3(DVec3::Y);
        let scale = self.pixel_size_at_target(height_px);
        self.target_world += (-right * delta_px.x + up * delta_px.y) * scale;
    }

    /// Zooms by `factor` (< 1 moves closer) keeping the point under the cursor fixed; `cursor_ndc` is the
    /// cursor in normalized device coordinates.
    pub fn zoom_to(&mut self, factor: f64, cursor_ndc: DVec2, aspect: f64) {
        let factor = factor.clamp(0.05, 20.0);
        let clip_from_world = self.clip_from_world(aspect);
        let world_from_clip = clip_from_world.inverse();
        // The point under the cursor on the plane through the target facing the camera.
        let target_clip = clip_from_world * self.target_world.extend(1.0);
        let depth_ndc = target_clip.z / target_clip.w;
        let p: DVec4 = world_from_clip * DVec4::new(cursor_ndc.x, cursor_ndc.y, depth_ndc, 1.0);
        if p.w.abs() < 1e-300 {
            return;
        }
        let p_world = p.truncate() / p.w;
        if !p_world.is_finite() {
            return;
        }
        self.target_world = p_world + (self.target_world - p_world) * factor;
        self.distance = (self.distance * factor).max(self.scene_radius * 1e-4);
    }

    /// Projects a world point to pixel coordinates in a `size_px` viewport (origin top left), if in front.
    pub fn project(&self, p_world: DVec3, size_px: DVec2) -> Option<DVec2> {
        let clip = self.clip_from_world(size_px.x / size_px.y.max(1.0)) * p_world.extend(1.0);
        if clip.w <= 0.0 {
            return None;
        }
        let ndc = clip.truncate() / clip.w;
        Some(DVec2::new((ndc.x + 1.0) * 0.5 * size_px.x, (1.0 - ndc.y) * 0.5 * size_px.y))
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn zoom_keeps_the_point_under_the_cursor() {
        let mut camera = Camera::fitted(DVec3::splat(-1.0), DVec3::splat(1.0), UpAxis::Z, 4.0 / 3.0);
        let size = DVec2::new(800.0, 600.0);
        let cursor_px = DVec2::new(600.0, 200.0);
        let ndc = DVec2::new(cursor_px.x / size.x * 2.0 - 1.0, 1.0 - cursor_px.y / size.y * 2.0);
        let aspect = size.x / size.y;
        let before = {
            let m = camera.clip_from_world(aspect).inverse();
            let t = camera.clip_from_world(aspect) * camera.target_world.extend(1.0);
            let p = m * DVec4::new(ndc.x, ndc.y, t.z / t.w, 1.0);
            p.truncate() / p.w
        };
        camera.zoom_to(0.5, ndc, aspect);
        let after = camera.project(before, size).expect("in front");
        assert!((after - cursor_px).length() < 1e-6, "{after:?}");
    }

    #[test]
    fn orbit_keeps_the_horizon_level() {
        let mut camera = Camera::fitted(DVec3::splat(-1.0), DVec3::splat(1.0), UpAxis::Z, 4.0 / 3.0);
        camera.orbit(DVec2::new(137.0, -55.0));
        let world_from_view = camera.view_from_world().inverse();
        let right = world_from_view.transform_vector3(DVec3::X);
        assert!(right.z.abs() < 1e-12, "camera right vector must stay horizontal: {right:?}");
        camera.orbit(DVec2::new(0.0, 1e6));
        assert!(camera.pitch <= MAX_PITCH);
    }

    /// Regression for issue 15 ("the ship hull opens partly outside the viewport, until F is pressed").
    #[test]
    fn a_long_part_is_fitted_whole_into_a_narrow_viewport() {
        let (min, max) = (DVec3::new(-5.0, -0.4, -0.3), DVec3::new(5.0, 0.4, 0.3));
        for (up, size) in [(UpAxis::Z, DVec2::new(690.0, 750.0)), (UpAxis::Y, DVec2::new(1200.0, 500.0))] {
            let camera = Camera::fitted(min, max, up, size.x / size.y);
            let mut nearest_border = f64::INFINITY;
            for k in 0..8 {
                let c = DVec3::new(
                    if k & 1 == 0 { min.x } else { max.x },
                    if k & 2 == 0 { min.y } else { max.y },
                    if k & 4 == 0 { min.z } else { max.z },
                );
                let p = camera.project(c, size).expect("in front of the camera");
                assert!(p.x >= 0.0 && p.x <= size.x && p.y >= 0.0 && p.y <= size.y, "corner {c} at {p}");
                nearest_border = nearest_border.min(p.x.min(size.x - p.x).min(p.y).min(size.y - p.y));
            }
            // Tight: the part fills the viewport, up to the margin.
            assert!(nearest_border < 0.1 * size.x.min(size.y), "{nearest_border} px to spare");
        }
    }

    #[test]
    fn pan_moves_content_with_the_pointer() {
        let mut camera = Camera::fitted(DVec3::splat(-1.0), DVec3::splat(1.0), UpAxis::Y, 4.0 / 3.0);
        let size = DVec2::new(640.0, 480.0);
        let p = DVec3::new(0.1, 0.2, 0.3);
        let before = camera.project(p, size).expect("visible");
        camera.pan(DVec2::new(25.0, -10.0), size.y);
        let after = camera.project(p, size).expect("visible");
        // Exact at the target's depth; p is close to it.
        assert!((after - before - DVec2::new(25.0, -10.0)).length() < 2.0, "{before:?} {after:?}");
    }
}
