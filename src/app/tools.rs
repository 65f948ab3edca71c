//! The viewport tools and the lasso being drawn.

use egui::Pos2;

/// What a left drag in the viewport does.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Tool {
    /// Orbit (Shift or middle button: pan).
    Navigate,
    /// Freehand lasso: drag around the vertices to select.
    Lasso,
    /// Polygon lasso: click corners, double-click or Enter to close, Esc to cancel.
    PolygonLasso,
    /// Paint brush: drag to paint visible vertices, Shift to erase, Ctrl+wheel for the radius.
    Brush,
}

/// How a lasso combines with the current region.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum SelectMode {
    /// The lasso's vertices become the region.
    Replace,
    /// Shift: they are added.
    Add,
    /// Ctrl: they are removed.
    Subtract,
}

impl SelectMode {
    /// The mode the modifiers ask for.
    pub fn from_modifiers(m: egui::Modifiers) -> Self {
        if m.command || m.ctrl {
            SelectMode::Subtract
        } else if m.shift {
            SelectMode::Add
        } else {
            SelectMode::Replace
        }
    }
}

/// A lasso in progress, in viewport pixels (origin at the viewport's top left corner).
#[derive(Debug, Clone, PartialEq)]
pub struct LassoStroke {
    /// Freehand or polygon.
    pub tool: Tool,
    /// The corners so far.
    pub points: Vec<Pos2>,
}

impl LassoStroke {
    /// Adds a freehand point, skipping ones closer than a pixel to the last.
    pub fn add_freehand(&mut self, p: Pos2) {
        if self.points.last().is_none_or(|q| q.distance(p) >= 1.0) {
            self.points.push(p);
        }
    }

    /// Whether the stroke encloses anything.
    pub fn is_closed_shape(&self) -> bool {
        self.points.len() >= 3
    }
}
