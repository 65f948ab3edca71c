//! What a fairing run reports: per-iteration figures, phase times, the target choice and the runs left
//! without a target, for `--report` and the app's fairing panel.

use glam::DVec3;
use serde::Serialize;

use super::params::FairingParams;
use super::targets::UntargetedRun;
use super::{choice, targets};

/// The figures of one iteration, as streamed to the progress callback and written to the report.
#[derive(Debug, Clone, Copy, PartialEq, Serialize)]
pub struct IterationFigures {
    /// 1-based iteration number.
    pub iteration: usize,
    /// F = w1·f_fair + w2·f_diff after the iteration.
    pub f: f64,
    /// f_fair after the iteration.
    pub f_fair: f64,
    /// f_diff after the iteration (normalized, dimensionless).
    pub f_diff: f64,
    /// Largest displacement of the step divided by the region's mean edge length.
    pub max_step: f64,
    /// Runs matched to their target in this iteration.
    pub matched_runs: usize,
    /// Iterations of the QP solver.
    pub qp_iterations: usize,
    /// KKT residual of the QP solution.
    pub kkt_residual: f64,
    /// Step length factor accepted by the line search (1 = the full QP step).
    pub step_factor: f64,
}

/// Wall-clock seconds spent in each phase.
#[derive(Debug, Clone, Copy, Default, PartialEq, Serialize)]
pub struct PhaseTimes {
    /// Cutting out the patch and finding the movable vertices.
    pub setup: f64,
    /// Highlight line extraction and run matching (every evaluation).
    pub extraction: f64,
    /// Building the OGH targets (once).
    pub targets: f64,
    /// Linearization and QP assembly.
    pub assembly: f64,
    /// QP (or linear) solves.
    pub solve: f64,
    /// Everything.
    pub total: f64,
}

/// What a fairing run reports besides the new positions.
#[derive(Debug, Clone, Serialize)]
pub struct FairingReport {
    /// The parameters used.
    pub params: FairingParams,
    /// Vertices in the region.
    pub region_vertices: usize,
    /// Vertices that moved (could move).
    pub movable_vertices: usize,
    /// Runs of highlight lines crossing the region (with and without targets).
    pub crossing_runs: usize,
    /// Runs without a target, with the reason.
    pub runs_without_target: Vec<UntargetedRunReport>,
    /// Edges inside the region whose dihedral angle exceeds [`CREASE_ANGLE_DEGREES`]: fairing rounds such a
    /// crease off, which is rarely what a designer wants, so the user is warned.
    pub crease_edges: usize,
    /// Targets whose OGH tangent magnitudes had to be raised to their floor (a tangent pointing back or
    /// nearly across the chord): the curve is valid but worth a look in the preview.
    pub clamped_targets: usize,
    /// Mean edge length ē of the region.
    pub mean_edge_length: f64,
    /// One entry per iteration (the first is the state before any step, iteration 0).
    pub iterations: Vec<IterationFigures>,
    /// Whether the run converged within N_max iterations: `max|x|/ē < ε`, or no step along the QP solution
    /// lowers F any more (a local optimum of the model).
    pub converged: bool,
    /// Time per phase.
    pub times: PhaseTimes,
    /// Largest displacement of any vertex from the input, in model units.
    pub max_displacement: f64,
    /// The predicted targets' figures, where a prediction was made ([`TargetSource::Auto`] and
    /// [`TargetSource::Predicted`]), whether or not it was used (`params.target_source` says).
    pub prediction: Option<PredictionReport>,
    /// How [`TargetSource::Auto`] chose the targets: every candidate's validation error on the band of rings
    /// just outside the region, the one chosen, and whether it fell back to the baseline ([`choice`]).
    pub target_choice: Option<choice::TargetChoice>,
    /// Triangles touching a movable vertex that face against their neighbours in the input (folded by the
    /// defect); the run starts from the baseline's fill then, which unfolds them.
    pub folded_input_faces: usize,
    /// Triangles touching a movable vertex, other than those `folded_input_faces` counts, that the result
    /// turns against the input's orientation, whichever way the result was made: a fold the run made, or
    /// one the input hid from the fold test (folded deep enough to turn its corners' normals with it) that
    /// it undid. The CLI and the app say so where it is not 0.
    pub reversed_faces: usize,
    /// Why the highlight lines could not be drawn around the region (they would exceed the node budget even
    /// with the largest fallback cut-off, [`FairingReport::grazing_cut_off`]), where that happened: the
    /// automatic choice then left the region as it is (the baseline, which needs no lines, still runs).
    pub lines_unavailable: Option<String>,
    /// The grazing cut-off (degrees) the run drew every line with, where they could not be drawn without
    /// one within the node budget: the least of
    /// [`GRAZING_FALLBACK_DEGREES`](super::budget::GRAZING_FALLBACK_DEGREES) that fits. Nodes where the
    /// normal lies closer to the light plane than that are left out, lines split there.
    pub grazing_cut_off: Option<f64>,
    /// [`TargetSource::Auto`] found no band of known lines around the region to validate a source on (the
    /// region and its band reach the mesh's border all round, touch non-manifold edges, or the band holds
    /// no line), so it left the region as it is rather than run a source nothing checked, the baseline
    /// included (on dents made in real parts that baseline made 7 of 14 regions worse).
    pub unvalidated: bool,
    /// With [`Border::Free`](super::region::Border::Free), the free border's own run showed no source that
    /// improves the region (its validation band lies two rings further out, past the rings the free border
    /// moves), so the run kept the region's outer two rings fixed, as without a free border, validated on
    /// the band next to the region, and that run's result is the one written: a free border allows every
    /// surface a fixed one does. [`FairingReport::target_choice`] is then the fixed-border run's choice,
    /// and this the free border's (`None` where it found nothing to validate on).
    pub free_border_refused: Option<FreeBorderRefusal>,
    /// Why the highlight iterations took no step, where their start's lines could not be drawn: a folded
    /// input starts from the baseline's fill, whose lines can exceed the node budget where the input's did
    /// not (the fill turns the surface towards grazing the light plane). That start is then the result,
    /// judged by the result guard as any other; `converged` stays false.
    pub start_over_budget: Option<String>,
}

/// What the free border's own run found where its verdict was not used and the fixed-border run's was
/// instead ([`FairingReport::free_border_refused`]): it left the region as it is, or its result did not
/// hold against its source's error on the band next to the region.
#[derive(Debug, Clone, Serialize)]
pub struct FreeBorderRefusal {
    /// The free border's target choice, where it validated one.
    pub choice: Option<choice::TargetChoice>,
    /// Its movable vertices (every vertex of the user's region off the design creases).
    pub movable_vertices: usize,
    /// Where the free border's run kept a result: its source's validation error on the band next to the
    /// region (the fixed rings' band), in spacings, with which the result could not be shown to improve
    /// the region. `None` where the free border's run left the region as it is.
    pub next_band_error: Option<f64>,
}

impl FairingReport {
    /// The run left the region as it is: nothing to validate a source on, the lines unavailable, or no
    /// source (the baseline included) shown to improve the region (do no harm).
    pub fn left_as_is(&self) -> bool {
        self.params.method == super::params::Method::Highlight
            && (self.unvalidated
                || self.lines_unavailable.is_some()
                || self.target_choice.as_ref().is_some_and(|c| c.do_no_harm))
    }
}

/// How the predicted targets were made and how far the two predictions agreed ([`predict::Prediction`]).
#[derive(Debug, Clone, Copy, PartialEq, Serialize)]
pub struct PredictionReport {
    /// Rings the region was grown by.
    pub grow_rings: u32,
    /// RMS difference from the prediction over twice the margin, in spacings.
    pub spread: f64,
    /// The fill's stiffness across the part's most curved direction relative to along it (1: the
    /// isotropic bi-Laplacian; see [`anisotropy::Anisotropy`]).
    pub stiffness_ratio: f64,
}

/// A run without target in report form.
#[derive(Debug, Clone, Serialize)]
pub struct UntargetedRunReport {
    /// Light array index.
    pub light: usize,
    /// Source index.
    pub m: i64,
    /// Nodes inside the region.
    pub inside_nodes: usize,
    /// Why it has no target.
    pub reason: String,
}

impl From<&UntargetedRun> for UntargetedRunReport {
    fn from(r: &UntargetedRun) -> Self {
        Self {
            light: r.light,
            m: r.m,
            inside_nodes: r.inside_nodes,
            reason: match r.reason {
                targets::NoTargetReason::LoopInside => "closed loop inside the region",
                targets::NoTargetReason::EndsInside => "line ends inside the region",
                targets::NoTargetReason::Degenerate => "degenerate end points or tangents",
            }
            .into(),
        }
    }
}

/// What the progress callback receives after every iteration.
pub struct Progress<'a> {
    /// This iteration's figures.
    pub figures: &'a IterationFigures,
    /// The movable vertices (full-mesh indices).
    pub vertices: &'a [u32],
    /// Their current positions, in the same order: the rest of the mesh is unchanged.
    pub positions: &'a [DVec3],
}

/// The result of a fairing run.
#[derive(Debug, Clone)]
pub struct FairingOutcome {
    /// New positions of every vertex of the full mesh (only movable vertices differ from the input).
    pub positions: Vec<DVec3>,
    /// Figures.
    pub report: FairingReport,
}
