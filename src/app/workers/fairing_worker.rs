//! The fairing on a background thread: streams every iteration to the UI, can be cancelled, and turns a
//! panic into an error message instead of taking the window down.

use std::sync::atomic::{AtomicBool, Ordering};
use std::sync::mpsc::{channel, Receiver};
use std::sync::Arc;

use glam::DVec3;

use super::latest_worker::{panic_message, Waker};
use super::preview::SampledTarget;
use crate::app::quality_summary::QualitySummary;
use crate::core::fairing::{self, FairingOutcome, FairingParams, IterationFigures, Region};
use crate::core::{LightArray, Surface};

/// A message from the fairing thread.
pub enum FairingEvent {
    /// One iteration finished: its figures and the current positions of the movable vertices.
    Iteration {
        /// The figures.
        figures: IterationFigures,
        /// Movable vertices (full-mesh indices).
        vertices: Arc<Vec<u32>>,
        /// Their positions.
        positions: Vec<DVec3>,
    },
    /// The run ended.
    Finished(Box<FinishedFairing>),
    /// The run was cancelled; nothing changed.
    Cancelled,
    /// The run failed (bad region, solver failure, or a panic), with the message to show.
    Failed(String),
}

/// The result of a fairing and its quality figures.
pub struct FinishedFairing {
    /// New positions and the report.
    pub outcome: FairingOutcome,
    /// Measured against the targets of the preview.
    pub summary: QualitySummary,
}

/// A running fairing.
pub struct FairingJob {
    events: Receiver<FairingEvent>,
    cancel: Arc<AtomicBool>,
    done: bool,
}

impl FairingJob {
    /// Starts fairing `region` of `surface` on a new thread.
    pub fn start(
        surface: Arc<Surface>,
        region: Region,
        lights: Vec<LightArray>,
        params: FairingParams,
        targets: Vec<SampledTarget>,
        waker: Waker,
    ) -> Self {
        let (tx, events) = channel();
        let cancel = Arc::new(AtomicBool::new(false));
        let cancel_flag = Arc::clone(&cancel);
        let spawned = std::thread::Builder::new().name("sheen fairing".into()).spawn(move || {
            let progress_tx = tx.clone();
            let progress_waker = Arc::clone(&waker);
            let mut movable: Option<Arc<Vec<u32>>> = None;
            let run = std::panic::catch_unwind(std::panic::AssertUnwindSafe(|| {
                let mut progress = |p: &fairing::Progress| {
                    let vertices = match &movable {
                        Some(v) if v.as_slice() == p.vertices => Arc::clone(v),
                        _ => {
                            let v = Arc::new(p.vertices.to_vec());
                            movable = Some(Arc::clone(&v));
                            v
                        }
                    };
                    let _ = progress_tx.send(FairingEvent::Iteration {
                        figures: *p.figures,
                        vertices,
                        positions: p.positions.to_vec(),
                    });
                    progress_waker();
                };
                let outcome = fairing::fair(&surface, &region, &lights, &params, &mut progress, &cancel_flag)?;
                let mut after = (*surface).clone();
                let summary = match after.set_positions(outcome.positions.clone()) {
                    Ok(()) => {
                        let e = outcome.report.mean_edge_length.max(f64::MIN_POSITIVE);
                        let moved = outcome.report.max_displacement / e;
                        QualitySummary::measure(&surface, &after, &region, &lights, &targets, moved)
                    }
                    Err(_) => QualitySummary::default(),
                };
                Ok::<_, fairing::FairingError>(FinishedFairing { outcome, summary })
            }));
            // Let go of the surface before reporting, so the UI can update it in place instead of copying it.
            drop(surface);
            let event = match run {
                Ok(Ok(outcome)) => FairingEvent::Finished(Box::new(outcome)),
                Ok(Err(fairing::FairingError::Cancelled)) => FairingEvent::Cancelled,
                Ok(Err(e)) => FairingEvent::Failed(e.to_string()),
                Err(payload) => FairingEvent::Failed(format!(
                    "the fairing stopped on an internal error ({}); the mesh is unchanged",
                    panic_message(payload.as_ref())
                )),
            };
            let _ = tx.send(event);
            waker();
        });
        let mut job = Self { events, cancel, done: false };
        if let Err(e) = spawned {
            let (tx, events) = channel();
            let _ = tx.send(FairingEvent::Failed(format!("could not start the fairing thread: {e}")));
            job.events = events;
        }
        job
    }

    /// Asks the run to stop; it ends within one iteration with [`FairingEvent::Cancelled`].
    pub fn cancel(&self) {
        self.cancel.store(true, Ordering::Relaxed);
    }

    /// Whether cancelling was asked.
    pub fn is_cancelling(&self) -> bool {
        self.cancel.load(Ordering::Relaxed)
    }

    /// The events that arrived since the last call.
    pub fn poll(&mut self) -> Vec<FairingEvent> {
        let mut out = Vec::new();
        loop {
            match self.events.try_recv() {
                Ok(e) => {
                    if matches!(e, FairingEvent::Finished(_) | FairingEvent::Cancelled | FairingEvent::Failed(_)) {
                        self.done = true;
                    }
                    out.push(e);
                }
                Err(std::sync::mpsc::TryRecvError::Empty) => break,
                Err(std::sync::mpsc::TryRecvError::Disconnected) => {
                    if !self.done {
                        // A thread that died without a final event: never hang the UI on it.
                        self.done = true;
                        out.push(FairingEvent::Failed("the fairing thread ended unexpectedly".into()));
                    }
                    break;
                }
            }
        }
        out
    }
}
