//! The fairing's round trip: the region preview, a Fair click, the worker's iterations and result, and
//! undo/redo of every step in the history.

use crate::app::history::Change;
use crate::app::quality_summary::QualitySummary;
use crate::app::sheen_app::SheenApp;
use crate::app::state::{Derived, RunningFair};
use crate::app::workers::fairing_worker::{FairingEvent, FairingJob};
use crate::app::workers::preview::{PreviewJob, PreviewResult, SampledTarget};
use crate::render::LineData;
use glam::DVec3;
use std::sync::Arc;
use std::time::Instant;

impl SheenApp {
    /// The latest region preview, if it matches the current region.
    pub fn preview(&self) -> Option<&PreviewResult> {
        self.fairing.current_preview(self.scene.preview_generation)
    }

    pub(crate) fn request_preview(&mut self) {
        if self.doc.is_none() {
            return;
        }
        let generation = self.scene.next_generation();
        let lights = self.fairing_lights();
        let Some(doc) = &self.doc else { return };
        self.scene.preview_generation = generation;
        self.fairing.preview_worker.request(PreviewJob {
            surface: Arc::clone(&doc.surface),
            region: self.region_edit.region.clone(),
            lights,
            // The baseline follows no targets: the preview shows the OGH curves then, without predicting.
            target_source: match self.fairing.params.method {
                crate::core::fairing::Method::Bilaplacian => crate::core::fairing::TargetSource::Ogh,
                crate::core::fairing::Method::Highlight => self.fairing.params.target_source,
            },
            border: self.fairing.params.border,
            origin_world: doc.center,
            generation,
        });
        self.scene.invalidate(Derived::MeshData);
    }

    /// Starts fairing the region on the worker thread.
    pub fn start_fair(&mut self) {
        if self.fairing.fair.is_some() {
            return;
        }
        let Some(doc) = &self.doc else { return };
        if self.region_edit.region.is_empty() {
            self.notify("select a region first (lasso tool)", true);
            return;
        }
        let targets: Vec<SampledTarget> = self.preview().map(|p| p.targets.clone()).unwrap_or_default();
        let job = FairingJob::start(
            Arc::clone(&doc.surface),
            self.region_edit.region.clone(),
            self.fairing_lights(),
            self.fairing.params,
            targets,
            Arc::clone(&self.waker),
        );
        self.view.show_before = false;
        self.fairing.fair = Some(RunningFair {
            job,
            figures: Vec::new(),
            region: self.region_edit.region.clone(),
            started: Instant::now(),
        });
    }

    /// Asks the running fairing to stop.
    pub fn cancel_fair(&mut self) {
        if let Some(f) = &self.fairing.fair {
            f.job.cancel();
        }
    }

    /// Whether a fairing is running.
    pub fn is_fairing(&self) -> bool {
        self.fairing.fair.is_some()
    }

    /// The figures of the last finished fairing.
    pub fn summary(&self) -> Option<&QualitySummary> {
        self.fairing.summary.as_ref()
    }

    pub(crate) fn poll_fair(&mut self) {
        let Some(fair) = &mut self.fairing.fair else { return };
        let events = fair.job.poll();
        let mut finished = None;
        for event in events {
            match event {
                FairingEvent::Iteration { figures, vertices, positions } => {
                    fair.figures.push(figures);
                    if let Some(doc) = &self.doc {
                        let mut all = doc.surface.mesh().positions().to_vec();
                        for (&v, &p) in vertices.iter().zip(&positions) {
                            if let Some(slot) = all.get_mut(v as usize) {
                                *slot = p;
                            }
                        }
                        self.scene.preview_positions = Some(all);
                        self.scene.invalidate(Derived::MeshData);
                    }
                }
                other => finished = Some(other),
            }
        }
        let Some(end) = finished else { return };
        let Some(fair) = self.fairing.fair.take() else { return };
        self.scene.preview_positions = None;
        self.scene.invalidate(Derived::MeshData);
        self.fairing.last_figures = fair.figures;
        match end {
            FairingEvent::Finished(done) => {
                // The lines on show are the surface's before this fairing (if they are current).
                self.scene.before_lines = if self.highlights_ready() {
                    let generation = self.scene.next_generation();
                    Arc::new(crate::app::targets_display::recolored(
                        &self.scene.highlight_lines,
                        crate::app::targets_display::BEFORE_COLOR,
                        generation,
                    ))
                } else {
                    Arc::new(LineData::default())
                };
                let Some(doc) = &mut self.doc else { return };
                let old = doc.surface.mesh().positions();
                let new = &done.outcome.positions;
                let vertices: Vec<u32> =
                    (0..old.len() as u32).filter(|&v| old[v as usize] != new[v as usize]).collect();
                let before: Vec<DVec3> = vertices.iter().map(|&v| old[v as usize]).collect();
                let after: Vec<DVec3> = vertices.iter().map(|&v| new[v as usize]).collect();
                if let Err(e) = doc.set_vertices(&vertices, &after) {
                    self.notify(format!("the fairing result was not applied: {e}"), true);
                    return;
                }
                let report = &done.outcome.report;
                let label = format!(
                    "fair {} vertices ({} it.{})",
                    vertices.len(),
                    report.iterations.len(),
                    if report.converged { "" } else { ", not converged" }
                );
                self.region_edit.history.push(Change::Geometry { label, vertices, before, after });
                self.fairing.summary = Some(done.summary);
                self.write_recovery();
                if let Some(reason) = &report.start_over_budget {
                    self.notify(
                        format!(
                            "the highlight iterations could not start from the baseline's fill that undoes the \
                             input's folds ({reason}); that fill was judged as the result"
                        ),
                        false,
                    );
                } else if !report.converged {
                    self.notify(
                        format!("the fairing did not converge within {} iterations", report.params.max_iterations),
                        false,
                    );
                }
                if !report.runs_without_target.is_empty() {
                    self.notify(format!("{} runs had no target", report.runs_without_target.len()), false);
                }
                if let Some(degrees) = report.grazing_cut_off {
                    self.notify(
                        format!(
                            "the light grazes the part near the region: the fairing drew its lines with a {degrees}° \
                             cut-off"
                        ),
                        false,
                    );
                }
                if let Some(reason) = &report.lines_unavailable {
                    self.notify(format!("{reason}: the region was left as it is; try the bi-Laplacian"), false);
                }
                match report.free_border_refused.as_ref().map(|r| r.next_band_error) {
                    Some(Some(next)) => self.notify(
                        format!(
                            "free border: its source predicts the band next to the region only to {next:.4} \
                             spacings, and with that error its result was not shown to improve the region; {}",
                            if report.left_as_is() {
                                "the region was left as it is"
                            } else {
                                "the region was faired with its outer two rings fixed instead"
                            }
                        ),
                        false,
                    ),
                    Some(None) => self.notify(
                        "free border: no target source was shown to improve the region past the rings it moves; \
                         the region was faired with its outer two rings fixed instead",
                        false,
                    ),
                    None => {}
                }
                if report.unvalidated {
                    self.notify(
                        "nothing around the region to check a target source on: it was left as it is; use the \
                         baseline or grow the region",
                        false,
                    );
                }
                if report.reversed_faces > 0 {
                    self.notify(
                        format!(
                            "{} faces now face against the mesh's orientation: a fold undone where the input was \
                             folded over, else a fold the fairing made (undo, and try a larger region)",
                            report.reversed_faces
                        ),
                        false,
                    );
                }
                if report.crease_edges > 0 {
                    self.notify(
                        format!("the region spans a crease ({} sharp edges): it was smoothed too", report.crease_edges),
                        false,
                    );
                }
                self.notify(format!("faired in {:.2} s", fair.started.elapsed().as_secs_f64()), false);
                self.scene.invalidate(Derived::Lines);
                self.request_preview();
            }
            FairingEvent::Cancelled => self.notify("fairing cancelled; the mesh is as it was", false),
            FairingEvent::Failed(msg) => self.notify(msg, true),
            FairingEvent::Iteration { .. } => {}
        }
    }

    /// Undoes the last change.
    pub fn undo(&mut self) {
        if self.fairing.fair.is_some() {
            return;
        }
        let Some(change) = self.region_edit.history.undo().cloned() else { return };
        self.apply(&change, false);
    }

    /// Redoes the last undone change.
    pub fn redo(&mut self) {
        if self.fairing.fair.is_some() {
            return;
        }
        let Some(change) = self.region_edit.history.redo().cloned() else { return };
        self.apply(&change, true);
    }

    /// Undoes or redoes until `done` changes are applied (the history list).
    pub(crate) fn go_to_history(&mut self, done: usize) {
        while self.region_edit.history.done_len() > done && self.region_edit.history.can_undo() {
            self.undo();
        }
        while self.region_edit.history.done_len() < done && self.region_edit.history.can_redo() {
            self.redo();
        }
    }

    fn apply(&mut self, change: &Change, forward: bool) {
        match change {
            Change::Geometry { vertices, before, after, .. } => {
                self.scene.before_lines = Arc::new(LineData::default());
                let Some(doc) = &mut self.doc else { return };
                let target = if forward { after } else { before };
                if let Err(e) = doc.set_vertices(vertices, target) {
                    self.notify(e, true);
                }
                self.scene.invalidate(Derived::Lines);
                self.write_recovery();
            }
            Change::Region { before, after, .. } => {
                self.region_edit.region = if forward { after.clone() } else { before.clone() };
            }
            Change::Mesh { before, after, .. } => {
                let Some(doc) = &mut self.doc else { return };
                self.region_edit.region = doc.set_mesh_state(if forward { after } else { before });
                self.topology_changed();
            }
        }
        self.request_preview();
    }
}
