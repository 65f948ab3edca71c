//! The light array as the designer adjusts it: a plane above the model, its sources' direction, tilt,
//! spacing and count, and the sweep across the sources. Turned into a core [`LightArray`] for a model's
//! bounding box.

use glam::{DQuat, DVec3};

use crate::core::light::LightError;
use crate::core::LightArray;

/// A model axis.
#[derive(Debug, Clone, Copy, PartialEq, Eq, serde::Serialize, serde::Deserialize)]
pub enum Axis {
    /// x
    X,
    /// y
    Y,
    /// z
    Z,
}

impl Axis {
    /// The unit vector.
    pub fn vector(self) -> DVec3 {
        match self {
            Axis::X => DVec3::X,
            Axis::Y => DVec3::Y,
            Axis::Z => DVec3::Z,
        }
    }

    /// Its name.
    pub fn name(self) -> &'static str {
        match self {
            Axis::X => "X",
            Axis::Y => "Y",
            Axis::Z => "Z",
        }
    }
}

/// The light array controls, relative to the model so they keep their meaning on any model size.
#[derive(Debug, Clone, Copy, PartialEq, serde::Serialize, serde::Deserialize)]
pub struct LightControls {
    /// The plane faces the model along this axis (the plane's normal).
    pub plane_axis: Axis,
    /// The sources run along this axis before rotation.
    pub source_axis: Axis,
    /// Rotation of the sources within the plane, degrees.
    pub rotation_deg: f64,
    /// Tilt of the plane about the sources' direction, degrees.
    pub tilt_deg: f64,
    /// Height of the plane above the model's centre, in model radii.
    pub height: f64,
    /// Offset of the array across the sources, in model radii.
    pub sweep: f64,
    /// Distance between sources, in model radii.
    pub spacing: f64,
    /// Number of sources.
    pub count: u32,
    /// The grazing cut-off, degrees ([`LightArray::with_grazing`]): no line is drawn, and nothing is scored
    /// as an irregularity, where the surface leans less than this out of the light plane. Sessions saved
    /// before it existed load with the default.
    #[serde(default = "default_grazing_deg")]
    pub grazing_deg: f64,
}

/// The app's grazing cut-off when a model is opened, degrees. Chosen by looking at real models under
/// Xvfb (the projectile and the motorbike with rider of issue 15, at 0°, 5°, 10°, 15°, 20° and 25°): at 5°
/// the bands on the helmet and the rider's back stay black (the line density grows like 1/(N·Z)², 130
/// times the head-on density at 5°, 15 times at 15°); at 15° they are gone and the lines still cover the
/// flanks; at 25° whole flanks lose their lines. The stripes are also faded where they get denser than
/// about 2 pixels.
pub const DEFAULT_GRAZING_DEG: f64 = 15.0;

fn default_grazing_deg() -> f64 {
    DEFAULT_GRAZING_DEG
}

impl LightControls {
    /// The starting array: a plane above the model (normal along `up`), sources along `source`.
    pub fn preset(up: Axis, source: Axis) -> Self {
        Self {
            plane_axis: up,
            source_axis: if source == up { next_axis(up) } else { source },
            rotation_deg: 0.0,
            tilt_deg: 0.0,
            height: 1.0,
            sweep: 0.0,
            spacing: 0.06,
            count: 41,
            grazing_deg: DEFAULT_GRAZING_DEG,
        }
    }

    /// The light array for a model with bounding box centre `center` and radius `radius`.
    pub fn to_light(&self, center: DVec3, radius: f64) -> Result<LightArray, LightError> {
        let radius = if radius.is_finite() && radius > 0.0 { radius } else { 1.0 };
        let z0 = self.plane_axis.vector();
        let source_axis =
            if self.source_axis == self.plane_axis { next_axis(self.plane_axis) } else { self.source_axis };
        let h0 = source_axis.vector();
        let h = DQuat::from_axis_angle(z0, self.rotation_deg.to_radians()) * h0;
        let z = DQuat::from_axis_angle(h, self.tilt_deg.to_radians()) * z0;
        let across = h.cross(z);
        let spacing = self.spacing * radius;
        let count = self.count.max(1);
        let plane_center = center + z * (self.height * radius);
        let origin = plane_center + across * (self.sweep * radius - 0.5 * f64::from(count - 1) * spacing);
        LightArray::new(origin, z, h, spacing, Some(count))?.with_grazing(self.grazing_deg.clamp(0.0, 89.0))
    }

    /// The same controls with the sources crossed (rotated by 90° in the plane): the second array of a
    /// crossed fairing.
    pub fn crossed(&self) -> Self {
        Self { rotation_deg: self.rotation_deg + 90.0, ..*self }
    }
}

/// The axis after `a` (x → y → z → x).
fn next_axis(a: Axis) -> Axis {
    match a {
        Axis::X => Axis::Y,
        Axis::Y => Axis::Z,
        Axis::Z => Axis::X,
    }
}

/// The segments that draw a light array: each source across the model's extent, and the plane's outline.
pub fn light_segments(light: &LightArray, center: DVec3, radius: f64) -> Vec<(DVec3, DVec3)> {
    let h = light.direction();
    let (m0, m1) = light.index_range();
    let m1 = m1.min(m0 + 400);
    let half = 1.2 * radius;
    // The point of the plane closest to the model's centre, so the sources are drawn over the model.
    let (along, _) = light.plane_coordinates(center);
    let mut segments = Vec::new();
    for m in m0..=m1 {
        let p = light.source_point(m) + h * along;
        segments.push((p - h * half, p + h * half));
    }
    let first = light.source_point(m0) + h * along;
    let last = light.source_point(m1) + h * along;
    segments.push((first - h * half, last - h * half));
    segments.push((first + h * half, last + h * half));
    segments
}

/// Where the sweep handle is drawn: the middle of the array, over the model's centre.
pub fn handle_point(light: &LightArray, center: DVec3) -> DVec3 {
    let (m0, m1) = light.index_range();
    let (along, _) = light.plane_coordinates(center);
    let middle = 0.5 * (m0 as f64 + m1 as f64);
    light.origin() + light.across() * (middle * light.spacing()) + light.direction() * along
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn the_array_is_centred_over_the_model_and_follows_the_sweep() {
        let c = LightControls::preset(Axis::Z, Axis::X);
        let center = DVec3::new(1.0, 2.0, 3.0);
        let light = c.to_light(center, 2.0).expect("valid");
        assert!((light.plane_normal() - DVec3::Z).length() < 1e-12);
        assert!((light.direction() - DVec3::X).length() < 1e-12);
        // The middle source lies above the centre.
        let h = handle_point(&light, center);
        assert!((h - (center + DVec3::Z * 2.0)).length() < 1e-9, "{h:?}");
        let swept = LightControls { sweep: 0.5, ..c }.to_light(center, 2.0).expect("valid");
        let moved = handle_point(&swept, center) - h;
        assert!((moved.length() - 1.0).abs() < 1e-9 && moved.dot(light.across()) > 0.0);
    }

    #[test]
    fn rotation_and_tilt_keep_a_valid_array() {
        for rot in [0.0, 33.0, 90.0, 180.0] {
            for tilt in [-80.0, 0.0, 45.0] {
                let c = LightControls { rotation_deg: rot, tilt_deg: tilt, ..LightControls::preset(Axis::Y, Axis::Z) };
                let light = c.to_light(DVec3::ZERO, 1.0).expect("valid");
                assert!(light.direction().dot(light.plane_normal()).abs() < 1e-12);
            }
        }
    }
}
