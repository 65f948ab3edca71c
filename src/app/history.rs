//! Undo and redo: every finished fairing, every region edit and every mesh-health fix is one step.

use glam::DVec3;

use std::sync::Arc;

use crate::core::fairing::Region;
use crate::core::health::MeshHealth;
use crate::core::io::LoadedMesh;
use crate::core::Surface;

/// The parts of a document a mesh-health fix replaces (its topology changes), kept whole for undo.
#[derive(Debug, Clone)]
pub struct MeshState {
    /// The file mapping the save writes through.
    pub loaded: Arc<LoadedMesh>,
    /// The geometry.
    pub surface: Arc<Surface>,
    /// The positions the colour map and "Show before" compare with.
    pub original_positions: Arc<Vec<DVec3>>,
    /// The health counts of `surface`.
    pub health: Arc<MeshHealth>,
    /// The region (its vertex numbering is the mesh's).
    pub region: Region,
}

/// One undoable change.
#[derive(Debug, Clone)]
pub enum Change {
    /// Vertices moved (a fairing): only the moved vertices are stored.
    Geometry {
        /// What the history list shows.
        label: String,
        /// The moved vertices.
        vertices: Vec<u32>,
        /// Their positions before.
        before: Vec<DVec3>,
        /// Their positions after.
        after: Vec<DVec3>,
    },
    /// The mesh's topology changed (a weld, duplicated faces dropped, faces oriented): the whole state
    /// before and after.
    Mesh {
        /// What the history list shows.
        label: String,
        /// The state before.
        before: Box<MeshState>,
        /// The state after.
        after: Box<MeshState>,
    },
    /// The region changed (lasso, grow, shrink, clear).
    Region {
        /// What the history list shows.
        label: String,
        /// The region before.
        before: Region,
        /// The region after.
        after: Region,
    },
}

impl Change {
    /// What the history list shows.
    pub fn label(&self) -> &str {
        match self {
            Change::Geometry { label, .. } | Change::Region { label, .. } | Change::Mesh { label, .. } => label,
        }
    }
}

/// The undo stack and the redo stack.
#[derive(Debug, Default)]
pub struct History {
    done: Vec<Change>,
    undone: Vec<Change>,
}

/// At most this many steps are kept; the oldest are forgotten first.
const MAX_STEPS: usize = 200;

impl History {
    /// Records a new change; the redo stack is dropped.
    pub fn push(&mut self, change: Change) {
        self.undone.clear();
        self.done.push(change);
        if self.done.len() > MAX_STEPS {
            self.done.remove(0);
        }
    }

    /// Takes the last change to undo it (the caller applies its `before`).
    pub fn undo(&mut self) -> Option<&Change> {
        let change = self.done.pop()?;
        self.undone.push(change);
        self.undone.last()
    }

    /// Takes the last undone change to redo it (the caller applies its `after`).
    pub fn redo(&mut self) -> Option<&Change> {
        let change = self.undone.pop()?;
        self.done.push(change);
        self.done.last()
    }

    /// The last change done (the one an undo would take back).
    pub fn last(&self) -> Option<&Change> {
        self.done.last()
    }

    /// Whether there is anything to undo.
    pub fn can_undo(&self) -> bool {
        !self.done.is_empty()
    }

    /// Whether there is anything to redo.
    pub fn can_redo(&self) -> bool {
        !self.undone.is_empty()
    }

    /// Labels of the applied changes, oldest first.
    pub fn done_labels(&self) -> impl Iterator<Item = &str> {
        self.done.iter().map(Change::label)
    }

    /// Labels of the undone changes, next to redo first.
    pub fn undone_labels(&self) -> impl Iterator<Item = &str> {
        self.undone.iter().rev().map(Change::label)
    }

    /// Number of applied changes.
    pub fn done_len(&self) -> usize {
        self.done.len()
    }

    /// Forgets everything (a new file).
    pub fn clear(&mut self) {
        self.done.clear();
        self.undone.clear();
    }
}
