//! The fairing's part of the state: its parameters, the run in progress, its result and the region preview.

use std::sync::Arc;
use std::time::Instant;

use super::super::quality_summary::QualitySummary;
use super::super::workers::fairing_worker::FairingJob;
use super::super::workers::latest_worker::{LatestWorker, Waker};
use super::super::workers::preview::{preview_region, PreviewJob, PreviewResult};
use crate::core::fairing::{FairingParams, IterationFigures, Region};

/// A fairing in progress.
pub(crate) struct RunningFair {
    pub(crate) job: FairingJob,
    pub(crate) figures: Vec<IterationFigures>,
    pub(crate) region: Region,
    pub(crate) started: Instant,
}

/// The Fairing panel's part: the parameters a Fair click uses, the run in progress, the last run's figures
/// and summary, and the preview of the region (movable vertices and target curves) from its worker.
pub struct Fairing {
    /// The parameters of the next run.
    pub params: FairingParams,
    pub(crate) fair: Option<RunningFair>,
    /// The per-iteration figures of the last finished run.
    pub last_figures: Vec<IterationFigures>,
    /// The last finished run's before/after summary.
    pub summary: Option<QualitySummary>,
    /// The latest region preview (it is current when its generation is the scene's preview generation).
    pub preview: Option<PreviewResult>,
    /// Computes the previews off the UI thread, the latest request first.
    pub preview_worker: LatestWorker<PreviewJob, PreviewResult>,
}

impl Fairing {
    /// No run, default parameters, and a preview worker that wakes the window with `waker`.
    pub fn new(waker: &Waker) -> Self {
        let preview_worker =
            LatestWorker::spawn_cancellable("sheen preview", Arc::clone(waker), preview_region, |msg| {
                PreviewResult::empty(0, 0, Err(format!("region preview failed: {msg}")))
            });
        Self {
            params: FairingParams::default(),
            fair: None,
            last_figures: Vec::new(),
            summary: None,
            preview: None,
            preview_worker,
        }
    }
}

impl Fairing {
    /// The preview if it is for the latest request (`preview_generation`, the scene's), not an older one.
    pub fn current_preview(&self, preview_generation: u64) -> Option<&PreviewResult> {
        self.preview.as_ref().filter(|p| p.generation == preview_generation)
    }
}
