//! The region being edited: the active tool, a lasso or brush stroke in progress, and the undo history.

use super::super::history::History;
use super::super::tools::{LassoStroke, Tool};
use crate::core::fairing::Region;

/// A brush stroke in progress: the region before it (the stroke is one undo step) and the depth buffer of
/// the view it is painted in.
pub(crate) struct BrushStroke {
    pub(crate) before: Region,
    pub(crate) depth: crate::core::mesh::visibility::DepthBuffer,
    pub(crate) erase: bool,
}

/// The region and the tools that edit it, with the document's undo history (region edits, fairings and
/// mesh fixes are its steps).
pub struct RegionEdit {
    /// The active tool.
    pub tool: Tool,
    /// A lasso or polygon being drawn.
    pub lasso: Option<LassoStroke>,
    /// Whether the light array's handle is being dragged.
    pub dragging_handle: bool,
    /// The selected region (vertices of the document's mesh).
    pub region: Region,
    /// The undo history of the document.
    pub history: History,
    pub(crate) brush_stroke: Option<BrushStroke>,
    /// The brush's radius, in points.
    pub brush_radius_px: f32,
}

impl Default for RegionEdit {
    fn default() -> Self {
        Self {
            tool: Tool::Navigate,
            lasso: None,
            dragging_handle: false,
            region: Region::empty(0),
            history: History::default(),
            brush_stroke: None,
            brush_radius_px: 20.0,
        }
    }
}
