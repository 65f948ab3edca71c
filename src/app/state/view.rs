//! How the user looks at the part: the camera, the light arrays and the display options.

use super::super::camera::{Camera, UpAxis};
use super::super::curvature_view::CurvatureView;
use super::super::light_controls::{Axis, LightControls};
use super::super::targets_display::TargetsDisplay;
use crate::render::DisplaySettings;
use glam::DVec3;

/// What the viewport shows on the surface.
#[derive(Debug, Clone, Copy, PartialEq, Eq, serde::Serialize, serde::Deserialize)]
pub enum ViewMode {
    /// Shading only.
    Shaded,
    /// The exact highlight polylines of the core over the shading.
    Polylines,
    /// Per-pixel highlight stripes (eq. 1 in the fragment shader).
    PerPixel,
    /// Per-pixel reflection lines of the light array, seen from the camera.
    Reflection,
}

/// The app's part of a project file: how the review looked.
#[derive(Debug, Clone, PartialEq, serde::Serialize, serde::Deserialize)]
pub struct DisplayState {
    /// The camera.
    pub camera: Camera,
    /// The light array controls.
    pub light: LightControls,
    /// The crossed second array.
    pub crossed: bool,
    /// Display mode.
    pub view_mode: ViewMode,
    /// Smooth or flat.
    pub shading: crate::render::Shading,
}

/// The camera, the light array and what is drawn over the surface: the View panel's part of the state.
/// Changing it never changes the document.
pub struct View {
    /// The viewport's camera.
    pub camera: Camera,
    /// The light array (and the crossed one's angle).
    pub light: LightControls,
    /// Whether a second array, crossed with the first, is shown and used.
    pub crossed: bool,
    /// Lines, stripes, reflection lines or shading only.
    pub view_mode: ViewMode,
    /// Shading and stripe options of the renderer.
    pub display: DisplaySettings,
    /// Whether the light sources are drawn in the scene.
    pub show_light_array: bool,
    /// How the target curves and movable marks of the preview are drawn.
    pub targets_display: TargetsDisplay,
    /// Whether the surface is coloured by its displacement from the loaded mesh.
    pub show_colormap: bool,
    /// The curvature colour map, if one is shown.
    pub curvature: CurvatureView,
    /// Whether the loaded (before) surface is drawn instead of the current one.
    pub show_before: bool,
}

impl Default for View {
    fn default() -> Self {
        Self {
            camera: Camera::fitted(DVec3::splat(-1.0), DVec3::splat(1.0), UpAxis::Z, 1.0),
            light: LightControls::preset(Axis::Z, Axis::X),
            crossed: false,
            view_mode: ViewMode::Polylines,
            display: DisplaySettings::default(),
            show_light_array: true,
            targets_display: TargetsDisplay::default(),
            show_colormap: false,
            curvature: CurvatureView::default(),
            show_before: false,
        }
    }
}

impl View {
    /// Shows the curvature map `kind` (or none); whether that changed what is drawn.
    pub fn set_curvature_map(&mut self, kind: Option<crate::core::curvature::CurvatureKind>) -> bool {
        if self.curvature.kind == kind {
            return false;
        }
        self.curvature.kind = kind;
        self.curvature.hover = None;
        true
    }
}
