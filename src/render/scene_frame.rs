//! What one frame of the viewport shows: camera, light, display settings and the data to draw.

use std::sync::Arc;

use glam::{DMat4, DVec3};

use super::line_instance::LineData;
use super::mesh_data::MeshData;
use crate::core::LightArray;

/// How the surface is lit.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default, serde::Serialize, serde::Deserialize)]
pub enum Shading {
    /// Interpolated vertex normals.
    #[default]
    Smooth,
    /// One normal per triangle, showing the tessellation.
    Flat,
}

/// Which lines the fragment shader draws per pixel.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default, serde::Serialize, serde::Deserialize)]
pub enum Stripes {
    /// None.
    #[default]
    Off,
    /// Highlight lines (eq. 1): fixed on the surface, whatever the view.
    Highlight,
    /// Reflection lines of the light array as seen from the camera: they move with the eye.
    Reflection,
}

/// How a per-vertex value in 0..1 is coloured.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum ValueMap {
    /// Blue (0) through white (0.5) to red (1): signed values with 0 in the middle.
    Diverging,
    /// The displacement ramp, grey (0) to red (1).
    Sequential,
}

/// The display options of the viewport.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct DisplaySettings {
    /// Smooth or flat.
    pub shading: Shading,
    /// Per-pixel stripes (need a light).
    pub stripes: Stripes,
    /// Stripe width in pixels.
    pub stripe_width_px: f32,
    /// Colour by displacement, with this displacement at the top of the map.
    pub colormap_max: Option<f64>,
    /// Colour by a per-vertex value already scaled to 0..1 (the curvature map): diverging blue–white–red
    /// for signed values, or the displacement ramp for a sequential one. Takes precedence over
    /// `colormap_max`.
    pub value_map: Option<ValueMap>,
    /// Tint the region and its movable vertices.
    pub tint_region: bool,
    /// Width of polylines in pixels.
    pub line_width_px: f32,
    /// Size of point markers in pixels.
    pub point_size_px: f32,
    /// Background colour (display RGB).
    pub background: [f32; 3],
}

impl Default for DisplaySettings {
    fn default() -> Self {
        Self {
            shading: Shading::Smooth,
            stripes: Stripes::Off,
            stripe_width_px: 2.0,
            colormap_max: None,
            value_map: None,
            tint_region: true,
            line_width_px: 2.0,
            point_size_px: 4.0,
            background: [0.16, 0.17, 0.19],
        }
    }
}

/// Everything needed to draw one frame.
#[derive(Debug, Clone)]
pub struct SceneFrame {
    /// World to clip space (OpenGL-style depth −1…1 is fine: the renderer converts).
    pub clip_from_world: DMat4,
    /// Camera position, for lighting.
    pub eye_world: DVec3,
    /// The light array of the per-pixel stripes.
    pub light: Option<LightArray>,
    /// Display options.
    pub display: DisplaySettings,
    /// The mesh (none before a file is loaded).
    pub mesh: Option<Arc<MeshData>>,
    /// Line layers, drawn in order over the mesh.
    pub layers: Vec<Arc<LineData>>,
}
