//! What the viewport draws, derived from the document, the view and the workers' results: the GPU vertex
//! data, the line sets, and the counters that tell a current result from a stale one.

use std::sync::Arc;

use glam::DVec3;

use super::super::light_controls::LightControls;
use super::super::workers::latest_worker::{LatestWorker, Waker};
use super::super::workers::scene_jobs::{
    extract_highlights, HighlightJob, HighlightResult, HighlightScratch, HighlightStats,
};
use crate::render::{LineData, MeshData};

/// What a change makes out of date, for [`Scene::invalidate`].
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Derived {
    /// The vertex data (positions, normals, region marks, colour map): rebuilt on the next frame.
    MeshData,
    /// The highlight lines (and the irregularities found on them): requested again from the worker.
    Lines,
    /// Both.
    All,
}

/// The light arrays' state a line set was requested for: the controls, the crossed array, and the
/// document's positions (their generation).
pub(crate) type LightKey = (LightControls, bool, Option<(u64, bool)>, (u64, bool, bool));

/// The derived data the viewport draws. Panels never rebuild it themselves: they say what they changed
/// with [`Scene::invalidate`], and the frame loop rebuilds what is out of date.
pub struct Scene {
    /// The vertex and index data of the drawn surface.
    pub mesh_data: Arc<MeshData>,
    mesh_stale: bool,
    /// The exact highlight polylines.
    pub highlight_lines: Arc<LineData>,
    /// The preview's target curves and movable marks.
    pub preview_lines: Arc<LineData>,
    /// The same, faint (while the faired lines are shown over them).
    pub preview_lines_faint: Arc<LineData>,
    /// The lines of the loaded surface, for the before/after comparison.
    pub before_lines: Arc<LineData>,
    /// The light sources and the array's handle.
    pub light_lines: Arc<LineData>,
    /// Positions drawn instead of the document's (a fairing's intermediate iterate).
    pub preview_positions: Option<Vec<DVec3>>,
    generation: u64,
    /// The generation of the latest line request.
    pub highlight_generation: u64,
    /// How long the latest extraction took.
    pub highlight_seconds: f64,
    /// Counts of the latest extraction (polylines, nodes left out).
    pub highlight_stats: HighlightStats,
    /// Why the latest extraction failed, if it did.
    pub highlight_error: Option<String>,
    /// The generation of the latest preview request.
    pub preview_generation: u64,
    last_light: Option<LightKey>,
    /// The colour map's largest displacement (0 when none is shown).
    pub colormap_max: f64,
    /// Extracts the lines (and finds irregularities) off the UI thread, the latest request first.
    pub highlight_worker: LatestWorker<HighlightJob, HighlightResult>,
}

impl Scene {
    /// Nothing derived yet, and a line worker that wakes the window with `waker`.
    pub fn new(waker: &Waker) -> Self {
        // The worker keeps its models and recent segment lists, so a sweep re-extracts into their buffers.
        let scratch = std::cell::RefCell::new(HighlightScratch::default());
        let extract = move |job| extract_highlights(job, &mut scratch.borrow_mut());
        let highlight_worker =
            LatestWorker::spawn("sheen highlights", Arc::clone(waker), extract, |msg| HighlightResult {
                generation: 0,
                lines: Arc::new(LineData::default()),
                stats: Default::default(),
                seconds: 0.0,
                error: Some(format!("highlight extraction failed: {msg}")),
                irregularities: None,
            });
        Self {
            mesh_data: Arc::new(MeshData::default()),
            mesh_stale: true,
            highlight_lines: Arc::new(LineData::default()),
            preview_lines: Arc::new(LineData::default()),
            preview_lines_faint: Arc::new(LineData::default()),
            before_lines: Arc::new(LineData::default()),
            light_lines: Arc::new(LineData::default()),
            preview_positions: None,
            generation: 1,
            highlight_generation: 0,
            highlight_seconds: 0.0,
            highlight_stats: HighlightStats::default(),
            highlight_error: None,
            preview_generation: 0,
            last_light: None,
            colormap_max: 0.0,
            highlight_worker,
        }
    }

    /// Marks `what` out of date: the frame loop rebuilds or requests it again.
    pub fn invalidate(&mut self, what: Derived) {
        if matches!(what, Derived::MeshData | Derived::All) {
            self.mesh_stale = true;
        }
        if matches!(what, Derived::Lines | Derived::All) {
            self.last_light = None;
        }
    }

    /// A new generation number, larger than every one handed out before: it tags a request or a buffer so
    /// that a stale result is told from the current one.
    pub fn next_generation(&mut self) -> u64 {
        self.generation += 1;
        self.generation
    }

    /// Whether the lines must be requested for `key` (it differs from the last request, or the lines were
    /// invalidated); records `key` as requested.
    pub(crate) fn lines_wanted(&mut self, key: LightKey) -> bool {
        if self.last_light == Some(key) {
            return false;
        }
        self.last_light = Some(key);
        true
    }

    /// Whether the last line request was for `key`.
    pub(crate) fn lines_requested_for(&self, key: &LightKey) -> bool {
        self.last_light.as_ref() == Some(key)
    }

    /// Whether the vertex data must be rebuilt; it counts as rebuilt from then on.
    pub(crate) fn take_mesh_stale(&mut self) -> bool {
        std::mem::take(&mut self.mesh_stale)
    }
}
