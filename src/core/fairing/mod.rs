//! Removing local irregularities (method.md §2–6, the paper's Algorithm 2): a region, target highlight
//! lines (from OGH curves, or beyond the paper from the surface predicted without the defect, `predict`),
//! and a sequence of bound-constrained QPs that move the region's vertices along their
//! normals until the highlight lines inside follow the targets and the surface is fair. A bi-Laplacian
//! baseline (what CGAL's `Polygon_mesh_processing::fair` computes) sits beside it in the same API.

pub mod anisotropy;
mod bilaplacian;
pub mod choice;
pub mod contours;
pub mod derivatives;
pub mod energy;
pub mod patch;
pub mod predict;
pub mod quality;
pub mod region;
pub mod targets;

use std::sync::atomic::{AtomicBool, Ordering};
use std::time::Instant;

use glam::DVec3;
use serde::Serialize;

use self::energy::{assemble, Evaluation, Objective};
pub use self::energy::{FairMode, FieldTarget, TargetMode};
use self::patch::Patch;
pub use self::region::{Border, Region, RegionError};
use self::targets::{build_targets, translate_site, RunTarget, UntargetedRun};
use crate::core::highlight::HighlightError;
use crate::core::light::LightArray;
use crate::core::normals::triangle_cross;
use crate::core::qp::{BoxQp, BoxQpSolver, QpError, QpOptions, SparseSymmetric};
use crate::core::surface::Surface;

/// Which fairing to run.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize)]
#[serde(rename_all = "lowercase")]
pub enum Method {
    /// The paper's method: highlight lines follow their targets (OGH curves, or the predicted surface's lines),
    /// fairness as a regularizer.
    Highlight,
    /// Bi-Laplacian fairing of the movable vertices (the CGAL baseline): fair, but blind to highlight lines.
    Bilaplacian,
}

/// Parameters of a fairing run. Weights are dimensionless (method.md "Units"), so the same values work in
/// metres and millimetres.
#[derive(Debug, Clone, Copy, PartialEq, Serialize)]
pub struct FairingParams {
    /// Which method.
    pub method: Method,
    /// Weight w1 of the fairness energy.
    pub w_fair: f64,
    /// Weight w2 of the highlight deviation energy.
    pub w_diff: f64,
    /// Most iterations (N_max).
    pub max_iterations: usize,
    /// Convergence threshold ε on `max |x_i| / ē`.
    pub epsilon: f64,
    /// How node deviations from targets are measured (highlight method).
    pub target_mode: TargetMode,
    /// Start the highlight iterations from the bi-Laplacian solution instead of the input.
    pub start_from_baseline: bool,
    /// Which part of the curvature vector the fairness energy measures (highlight method).
    pub fair_mode: FairMode,
    /// Whether the region's outer rings stay fixed (the default, the paper's) or every region vertex moves
    /// (CGAL's choice), for both methods.
    pub border: Border,
}

impl Default for FairingParams {
    /// The defaults chosen on the quality benchmark (see BENCHMARKS.md).
    fn default() -> Self {
        Self {
            method: Method::Highlight,
            w_fair: 1.0,
            w_diff: 10.0,
            max_iterations: 50,
            epsilon: 1e-3,
            target_mode: TargetMode::Auto,
            start_from_baseline: false,
            fair_mode: FairMode::Normal,
            border: Border::Fixed,
        }
    }
}

/// Why fairing did not run.
#[derive(Debug, Clone, PartialEq, thiserror::Error)]
pub enum FairingError {
    /// The region is unusable.
    #[error(transparent)]
    Region(#[from] RegionError),
    /// Highlight lines could not be extracted.
    #[error(transparent)]
    Highlight(#[from] HighlightError),
    /// The QP solver failed.
    #[error("the QP solver failed: {0}")]
    Qp(QpError),
    /// The user cancelled; nothing changed.
    #[error("cancelled")]
    Cancelled,
    /// The highlight method needs a light array.
    #[error("the highlight method needs at least one light array")]
    NoLight,
    /// Parameters out of range.
    #[error("{0}")]
    Parameters(String),
    /// The region's lengths are outside what the fairing's arithmetic can represent.
    #[error(
        "the region's mean edge length is {mean_edge_length:e} and its extent {extent:e}: fairing works with up \
         to fourth powers of lengths, which f64 cannot represent outside {min:e} to {max:e}; rescale the mesh",
        min = FAIRING_LENGTHS.0,
        max = FAIRING_LENGTHS.1
    )]
    Scale {
        /// The region's mean edge length.
        mean_edge_length: f64,
        /// The diagonal of the patch's bounding box.
        extent: f64,
    },
}

/// The lengths (mean edge length and extent of the fairing patch) the fairing accepts. The energies and
/// their derivatives hold up to fourth powers of lengths and of their inverses, so beyond about 1e±75 they
/// overflow or underflow f64; these bounds leave a wide margin and refuse a model at 1e-200 rather than
/// report NaN.
pub const FAIRING_LENGTHS: (f64, f64) = (1e-60, 1e60);

impl From<QpError> for FairingError {
    fn from(e: QpError) -> Self {
        match e {
            QpError::Cancelled => Self::Cancelled,
            other => Self::Qp(other),
        }
    }
}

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
    /// The predicted targets' figures, where a prediction was made ([`TargetMode::Auto`] and
    /// [`TargetMode::Predicted`]), whether or not it was used (`params.target_mode` says).
    pub prediction: Option<PredictionReport>,
    /// How [`TargetMode::Auto`] chose the targets: every candidate's validation error on the band of rings
    /// just outside the region, the one chosen, and whether it fell back to the baseline ([`choice`]).
    pub target_choice: Option<choice::TargetChoice>,
    /// Triangles touching a movable vertex that face against their neighbours in the input (folded by the
    /// defect); the run starts from the baseline's fill then, which unfolds them.
    pub folded_input_faces: usize,
    /// Triangles touching a movable vertex that face against the input's orientation after the run (the
    /// reverse of it where the input was folded); 0 unless a fold could not be undone.
    pub reversed_faces: usize,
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

/// Everything prepared before the first iteration: the patch, the targets and the objective's fixed data.
pub struct Prepared {
    /// The region the fairing works on (with [`Border::Free`], the user's region grown by two rings; see
    /// [`region::working_region`]), on the full mesh.
    pub region: Region,
    /// Whether the user's region's outer rings stay fixed.
    pub border: Border,
    /// The region's neighbourhood.
    pub patch: Patch,
    /// The targets of every light array.
    pub targets: Vec<RunTarget>,
    /// Runs without targets.
    pub untargeted: Vec<UntargetedRun>,
    /// Region vertices off the mesh boundary.
    pub fair_vertices: Vec<u32>,
    /// Region length scale L_R.
    pub length_scale: f64,
    /// Mean edge length of the region ē.
    pub mean_edge_length: f64,
    /// Area of the region.
    pub region_area: f64,
    /// Field targets per light array (where the highlight distance is defined over the whole region);
    /// computed by the fairing only in [`TargetMode::Field`].
    pub fields: Vec<FieldTarget>,
    /// How [`TargetMode::Auto`] chose the targets, once [`resolve_targets`] ran.
    pub choice: Option<choice::TargetChoice>,
    /// Time spent.
    pub times: PhaseTimes,
}

/// Each fairing QP stops once an active-set iteration gains less than this fraction of the model decrease
/// reached so far ([`QpOptions::stall_fraction`]). The early Gauss–Newton steps are far from the solution
/// and bound-limited, so their last active-set changes only cost factorizations; the later QPs converge
/// in one or two iterations and stay exact. Measured on the 10k benchmark in BENCHMARKS.md.
const QP_STALL_FRACTION: f64 = 0.01;

/// Relative KKT tolerance of the fairing QPs. The QP is a Gauss–Newton model of the energy, so 1e-8 is far
/// below what changes a step; compared with the solver's default (1e-10) it spares the last refinement solve
/// of each Newton step.
const QP_TOLERANCE: f64 = 1e-8;

/// Dihedral angle above which an edge counts as a crease.
pub const CREASE_ANGLE_DEGREES: f64 = 30.0;

/// Number of edges with both ends in the region whose two triangles meet at more than
/// [`CREASE_ANGLE_DEGREES`].
fn crease_edges(patch: &Patch) -> usize {
    let mesh = patch.surface.mesh();
    let topo = patch.surface.topology();
    let cos_limit = CREASE_ANGLE_DEGREES.to_radians().cos();
    let normal = |t: u32| {
        let [a, b, c] = mesh.corners(t as usize);
        triangle_cross(a, b, c).normalize_or_zero()
    };
    (0..topo.edges().len())
        .filter(|&e| {
            let [a, b] = topo.edges()[e];
            let tris = topo.edge_triangles(e);
            patch.region.contains_edge(a, b) && tris.len() == 2 && normal(tris[0]).dot(normal(tris[1])) < cos_limit
        })
        .count()
}

/// Cuts out the patch and builds the targets (also used by the app to preview the blue curves).
pub fn prepare(
    surface: &Surface,
    region: &Region,
    lights: &[LightArray],
    border: Border,
) -> Result<Prepared, FairingError> {
    let t0 = Instant::now();
    let mut times = PhaseTimes::default();
    let sharp = crate::core::features::design_creases(surface.mesh(), surface.topology(), region);
    let (work, movable) = region::working_region(region, surface.topology(), border, &sharp)?;
    let region = &work;
    let patch = Patch::new(surface.mesh(), surface.topology(), region, &movable, patch::PATCH_RINGS)?;
    let rings = patch::target_rings(surface.mesh(), surface.topology(), region);
    let target_patch = Patch::new(surface.mesh(), surface.topology(), region, &movable, rings)?;
    let pmesh = patch.surface.mesh();
    let ptopo = patch.surface.topology();
    let p = pmesh.positions();
    let (mut sum, mut count) = (0.0, 0usize);
    for &[a, b] in ptopo.edges() {
        if patch.region.contains_edge(a, b) {
            sum += crate::core::mesh::robust_distance(p[a as usize], p[b as usize]);
            count += 1;
        }
    }
    let mean_edge_length = if count > 0 { sum / count as f64 } else { patch.surface.mean_edge_length() };
    let (lo, hi) = pmesh.bounding_box();
    let extent = crate::core::mesh::robust_distance(lo, hi);
    let representable = |x: f64| (FAIRING_LENGTHS.0..=FAIRING_LENGTHS.1).contains(&x);
    if !representable(mean_edge_length) || !representable(extent) {
        return Err(FairingError::Scale { mean_edge_length, extent });
    }
    let area: f64 = pmesh
        .triangles()
        .iter()
        .filter(|t| t.iter().all(|&v| patch.region.contains(v)))
        .map(|&[a, b, c]| triangle_cross(p[a as usize], p[b as usize], p[c as usize]).length() / 2.0)
        .sum();
    let length_scale = if area > 0.0 { area.sqrt() } else { mean_edge_length.max(f64::MIN_POSITIVE) };
    // A crease's one-sided curvature is the design's, not a defect's.
    let fair_vertices: Vec<u32> = (0..pmesh.vertex_count() as u32)
        .filter(|&v| {
            patch.region.contains(v)
                && !ptopo.is_boundary_vertex(v as usize)
                && !sharp[patch.global_of_local[v as usize] as usize]
        })
        .collect();
    times.setup = t0.elapsed().as_secs_f64();
    let t1 = Instant::now();
    let mut targets = Vec::new();
    let mut untargeted = Vec::new();
    for (k, light) in lights.iter().enumerate() {
        let model = target_patch.surface.highlight_lines(light)?;
        let (t, u) = build_targets(&target_patch, &model, k, mean_edge_length);
        for mut target in t {
            // Q0 and Q1 lie next to the region, so they exist in the smaller iteration patch too.
            match (translate_site(target.q0, &target_patch, &patch), translate_site(target.q1, &target_patch, &patch)) {
                (Some(q0), Some(q1)) => {
                    target.q0 = q0;
                    target.q1 = q1;
                    targets.push(target);
                }
                _ => untargeted.push(UntargetedRun {
                    light: k,
                    m: target.m,
                    inside_nodes: 0,
                    reason: targets::NoTargetReason::Degenerate,
                }),
            }
        }
        untargeted.extend(u);
    }
    times.targets = t1.elapsed().as_secs_f64();
    Ok(Prepared {
        region: work.clone(),
        border,
        patch,
        targets,
        untargeted,
        fair_vertices,
        length_scale,
        mean_edge_length,
        region_area: area.max(f64::MIN_POSITIVE),
        fields: Vec::new(),
        choice: None,
        times,
    })
}

/// The bi-harmonic fill of each light's highlight distance field over the region, from the vertices whose
/// u never changes (those within one edge of the outside). A light whose distance is undefined or changes
/// side somewhere in the region gets no field target. `cancel` is polled by the fill's solve.
pub fn field_targets(
    patch: &Patch,
    lights: &[LightArray],
    cancel: &AtomicBool,
) -> Result<Vec<FieldTarget>, FairingError> {
    let depth = region::distance_to_outside(&patch.region, patch.surface.topology());
    let mut fields = Vec::new();
    for (k, light) in lights.iter().enumerate() {
        let model = patch.surface.highlight_lines(light)?;
        let field = &model.field;
        let vertices: Vec<u32> =
            (0..depth.len() as u32).filter(|&v| depth[v as usize] >= 2 && depth[v as usize] != u32::MAX).collect();
        if vertices.is_empty() || region_side(&field.side, &depth).is_none() {
            continue;
        }
        let mut variable = vec![u32::MAX; depth.len()];
        for (i, &v) in vertices.iter().enumerate() {
            variable[v as usize] = i as u32;
        }
        let values: Vec<DVec3> = field.u.iter().map(|&u| DVec3::new(u, 0.0, 0.0)).collect();
        let filled = bilaplacian::fill(
            patch,
            &values,
            &variable,
            vertices.len(),
            bilaplacian::Rows::All,
            anisotropy::Anisotropy::ISOTROPIC,
            cancel,
        )?;
        let target = vertices.iter().map(|&v| filled[v as usize].x).collect();
        fields.push(FieldTarget { light: k, vertices, target });
    }
    Ok(fields)
}

/// The side of the light plane every normal in the region faces (`depth`: rings to the outside, 0 outside
/// the region), or `None` where the highlight distance is undefined at some region vertex or changes side
/// inside the region (it jumps through infinity there, so no field of it can be filled or targeted).
fn region_side(side: &[i8], depth: &[u32]) -> Option<i8> {
    let mut inside = (0..depth.len()).filter(|&v| depth[v] >= 1 && depth[v] != u32::MAX);
    let first = side[inside.next()?];
    (first != 0 && inside.all(|v| side[v] == first)).then_some(first)
}

/// Fairs `region` of `surface` against `lights` (the highlight method) or with the bi-Laplacian baseline.
///
/// `progress` receives every iteration's figures and positions; `cancel` is checked between phases and
/// inside the solver, and a cancelled run returns [`FairingError::Cancelled`] with nothing changed.
pub fn fair(
    surface: &Surface,
    region: &Region,
    lights: &[LightArray],
    params: &FairingParams,
    progress: &mut dyn FnMut(&Progress),
    cancel: &AtomicBool,
) -> Result<FairingOutcome, FairingError> {
    check_params(params)?;
    if params.method == Method::Highlight && lights.is_empty() {
        return Err(FairingError::NoLight);
    }
    let start = Instant::now();
    let mut prepared = prepare(surface, region, lights, params.border)?;
    let mut report = FairingReport {
        params: *params,
        region_vertices: region.len(),
        movable_vertices: prepared.patch.movable.len(),
        crossing_runs: prepared.targets.len() + prepared.untargeted.len(),
        runs_without_target: prepared.untargeted.iter().map(UntargetedRunReport::from).collect(),
        clamped_targets: prepared.targets.iter().filter(|t| t.curve.clamped()).count(),
        crease_edges: crease_edges(&prepared.patch),
        mean_edge_length: prepared.mean_edge_length,
        iterations: Vec::new(),
        converged: false,
        times: prepared.times,
        max_displacement: 0.0,
        prediction: None,
        target_choice: None,
        folded_input_faces: 0,
        reversed_faces: 0,
    };
    let movable_global: Vec<u32> =
        prepared.patch.movable.iter().map(|&v| prepared.patch.global_of_local[v as usize]).collect();
    let final_local = match params.method {
        Method::Bilaplacian => {
            let t = Instant::now();
            let positions = baseline_positions(&prepared.patch, cancel)?;
            report.times.solve = t.elapsed().as_secs_f64();
            report.converged = true;
            positions
        }
        Method::Highlight => {
            let local =
                run_highlight(surface, &mut prepared, lights, params, &mut report, &movable_global, progress, cancel)?;
            overreach_guard(&prepared, lights, local, &mut report)
        }
    };
    let mut positions = surface.mesh().positions().to_vec();
    let before = positions.clone();
    for (&v, &g) in prepared.patch.movable.iter().zip(&movable_global) {
        positions[g as usize] = final_local[v as usize];
    }
    report.max_displacement =
        movable_global.iter().map(|&g| positions[g as usize].distance(before[g as usize])).fold(0.0, f64::max);
    report.times.total = start.elapsed().as_secs_f64();
    if params.method == Method::Bilaplacian {
        let movable_positions: Vec<DVec3> = movable_global.iter().map(|&g| positions[g as usize]).collect();
        let figures = IterationFigures {
            iteration: 1,
            f: 0.0,
            f_fair: 0.0,
            f_diff: 0.0,
            max_step: report.max_displacement / prepared.mean_edge_length,
            matched_runs: 0,
            qp_iterations: 1,
            kkt_residual: 0.0,
            step_factor: 1.0,
        };
        progress(&Progress { figures: &figures, vertices: &movable_global, positions: &movable_positions });
    }
    Ok(FairingOutcome { positions, report })
}

fn check_params(params: &FairingParams) -> Result<(), FairingError> {
    let bad = |what: &str, v: f64| FairingError::Parameters(format!("{what} must be a finite number ≥ 0, got {v}"));
    if !(params.w_fair.is_finite() && params.w_fair >= 0.0) {
        return Err(bad("w_fair", params.w_fair));
    }
    if !(params.w_diff.is_finite() && params.w_diff >= 0.0) {
        return Err(bad("w_diff", params.w_diff));
    }
    if params.w_fair == 0.0 && params.w_diff == 0.0 {
        return Err(FairingError::Parameters("w_fair and w_diff cannot both be zero".into()));
    }
    if !(params.epsilon.is_finite() && params.epsilon > 0.0) {
        return Err(FairingError::Parameters(format!("epsilon must be positive, got {}", params.epsilon)));
    }
    if params.max_iterations == 0 {
        return Err(FairingError::Parameters("max_iterations must be at least 1".into()));
    }
    Ok(())
}

/// Field targets take over from the OGH curves ([`TargetMode::Auto`]) where the runs through the region,
/// weighted by their length, are on average this many times longer than the region is wide (twice its
/// inradius). Round regions measure 0.84–1.0 on the quality benchmark, the elongated scratch 2.9.
pub const FIELD_ELONGATION: f64 = 1.5;

/// What [`TargetMode::Auto`] resolves to for this region and these runs: [`TargetMode::Field`] where the
/// runs are much longer than the region is wide (see [`FIELD_ELONGATION`]), else [`TargetMode::Normal`].
/// The width is twice the inradius, measured in rings from the outside times the mean edge length.
///
/// Why: an OGH curve knows only its two ends. A run whose ends are far apart compared with its distance to
/// the region's border is better determined by the lines beside it, which the field's bi-harmonic fill
/// uses; across the same region the runs are short and the OGH curves do better (BENCHMARKS.md).
pub fn choose_target_mode(patch: &Patch, targets: &[RunTarget]) -> TargetMode {
    let inradius = region_inradius(patch);
    let (sum, sum_sq) = targets.iter().fold((0.0, 0.0), |(s, q), t| {
        let (a, b) = t.curve.end_points();
        let chord = a.distance(b);
        (s + chord, q + chord * chord)
    });
    if !(inradius > 0.0 && sum > 0.0) {
        return TargetMode::Normal;
    }
    // Length-weighted mean chord: the long runs, which carry most of the nodes, decide.
    let mean_chord = sum_sq / sum;
    if mean_chord > FIELD_ELONGATION * 2.0 * inradius {
        TargetMode::Field
    } else {
        TargetMode::Normal
    }
}

/// The largest distance from a region vertex to the outside: its ring count ([`region::distance_to_outside`])
/// times the mean edge length.
fn region_inradius(patch: &Patch) -> f64 {
    let rings = region::distance_to_outside(&patch.region, patch.surface.topology());
    let deepest = rings.iter().copied().filter(|&r| r != u32::MAX).max().unwrap_or(0);
    f64::from(deepest) * patch.surface.mean_edge_length()
}

/// Decides the target mode for `requested` and builds what it needs: for [`TargetMode::Auto`] and
/// [`TargetMode::Predicted`] the surface prediction ([`predict::predict_targets`]), for the field modes
/// `prepared.fields`. Returns the mode resolved (never `Auto`) and the prediction's figures where one was
/// made. The fairing and the app's target preview both call it, so the preview shows what the fairing
/// will aim at.
pub fn resolve_targets(
    surface: &Surface,
    prepared: &mut Prepared,
    lights: &[LightArray],
    requested: TargetMode,
    cancel: &AtomicBool,
) -> Result<(TargetMode, Option<PredictionReport>), FairingError> {
    prepared.fields.clear();
    prepared.choice = None;
    // The arrays with runs through the region (with a target or not).
    let with_runs: Vec<bool> = (0..lights.len())
        .map(|k| prepared.targets.iter().any(|t| t.light == k) || prepared.untargeted.iter().any(|u| u.light == k))
        .collect();
    if requested == TargetMode::Auto && !lights.is_empty() {
        if let Some(mode) = choose_by_validation(surface, prepared, lights, &with_runs, cancel)? {
            return Ok((mode, None));
        }
    }
    let prediction = if matches!(requested, TargetMode::Auto | TargetMode::Predicted) && !lights.is_empty() {
        predict::predict_targets(surface, &prepared.region, &prepared.patch, lights, &with_runs, cancel)?
    } else {
        None
    };
    let figures = prediction.as_ref().map(|p| PredictionReport {
        grow_rings: p.grow_rings,
        spread: p.spread,
        stiffness_ratio: p.anisotropy.ratio(),
    });
    let mut mode = match (requested, prediction) {
        // Asked for explicitly, the prediction is used however far the two predictions spread.
        (TargetMode::Auto, Some(p)) | (TargetMode::Predicted, Some(p))
            if p.trusted() || requested == TargetMode::Predicted =>
        {
            prepared.fields = p.fields;
            TargetMode::Predicted
        }
        (TargetMode::Auto | TargetMode::Predicted, _) => choose_target_mode(&prepared.patch, &prepared.targets),
        (chosen, _) => chosen,
    };
    if mode == TargetMode::Field {
        prepared.fields = match field_targets(&prepared.patch, lights, cancel) {
            Ok(fields) => fields,
            Err(e) if requested == TargetMode::Field || e == FairingError::Cancelled => return Err(e),
            // Chosen automatically: a fill that fails leaves the OGH curves, below.
            Err(_) => Vec::new(),
        };
        // The automatic choice keeps the OGH curves unless every array with runs here has a field target
        // (the field is left out where the highlight distance is undefined or changes side in the region):
        // an array without either would lose its highlight term.
        let with_runs = (0..lights.len()).filter(|&k| prepared.targets.iter().any(|t| t.light == k));
        let covered = with_runs.clone().all(|k| prepared.fields.iter().any(|f| f.light == k));
        if requested != TargetMode::Field && !(covered && with_runs.count() > 0) {
            mode = TargetMode::Normal;
            prepared.fields.clear();
        }
    }
    Ok((mode, figures))
}

/// [`TargetMode::Auto`] by validation ([`choice`]): scores every candidate on the hidden band, builds the
/// winner's targets into `prepared` and returns the mode they need ([`TargetMode::Baseline`] for the
/// baseline's fill, or where no candidate tells the defect from its surroundings); `Ok(None)` where the
/// band cannot be hidden or the winner's targets cannot be built (the caller falls back to the prediction's
/// spread).
fn choose_by_validation(
    surface: &Surface,
    prepared: &mut Prepared,
    lights: &[LightArray],
    with_runs: &[bool],
    cancel: &AtomicBool,
) -> Result<Option<TargetMode>, FairingError> {
    use choice::Candidate;
    let Some(validation) = choice::validate(
        surface,
        &prepared.region,
        &prepared.patch,
        lights,
        with_runs,
        prepared.mean_edge_length,
        prepared.border,
        cancel,
    )?
    else {
        return Ok(None);
    };
    let mut choice = validation.choice;
    let patch = &prepared.patch;
    let models: Vec<crate::core::highlight::HighlightModel> =
        lights.iter().map(|l| patch.surface.highlight_lines(l).unwrap_or_default()).collect();
    let (mode, fields) = match choice.chosen {
        Candidate::Ogh => (TargetMode::Normal, Vec::new()),
        Candidate::Field => (TargetMode::Field, field_targets(patch, lights, cancel)?),
        Candidate::Fill { margin, anisotropic } => {
            let a = if anisotropic { validation.anisotropy } else { anisotropy::Anisotropy::ISOTROPIC };
            match predict::fill_targets(surface, &prepared.region, patch, lights, with_runs, margin, a, cancel)? {
                Some(fields) if margin > 0 => (TargetMode::Predicted, fields),
                Some(fields) => (TargetMode::Baseline, fields),
                None => return Ok(None),
            }
        }
    };
    choice.change = match choice.chosen {
        Candidate::Ogh => choice::ogh_change(patch, &models, &prepared.targets, lights),
        _ => choice::field_change(patch, &models, &fields, lights),
    };
    // A fold is a defect whatever the lines say: it is always undone.
    let moving: Vec<usize> = {
        let triangles = patch.surface.mesh().triangles();
        (0..triangles.len()).filter(|&t| triangles[t].iter().any(|&v| patch.is_movable(v))).collect()
    };
    let folded = folded_triangles(patch, &moving).into_iter().any(|f| f);
    choice.do_no_harm = !folded && choice.change.is_some_and(|c| c <= choice.validation_error);
    let (mode, fields) = if choice.do_no_harm && mode != TargetMode::Baseline {
        // The baseline's fill, for the preview: it is what the run will do.
        let baseline = predict::fill_targets(
            surface,
            &prepared.region,
            patch,
            lights,
            with_runs,
            0,
            anisotropy::Anisotropy::ISOTROPIC,
            cancel,
        )?;
        (TargetMode::Baseline, baseline.unwrap_or_default())
    } else {
        (mode, fields)
    };
    // With the baseline the fields only show its lines in the preview; the run does not follow them.
    prepared.fields = fields;
    prepared.choice = Some(choice);
    Ok(Some(mode))
}

/// Algorithm 2 on the patch; returns the final patch positions.
#[allow(clippy::too_many_arguments)]
fn run_highlight(
    surface: &Surface,
    prepared: &mut Prepared,
    lights: &[LightArray],
    params: &FairingParams,
    report: &mut FairingReport,
    movable_global: &[u32],
    progress: &mut dyn FnMut(&Progress),
    cancel: &AtomicBool,
) -> Result<Vec<DVec3>, FairingError> {
    let t = Instant::now();
    let (mut mode, prediction) = resolve_targets(surface, prepared, lights, params.target_mode, cancel)?;
    report.times.targets += t.elapsed().as_secs_f64();
    report.prediction = prediction;
    report.params.target_mode = mode;
    report.target_choice = prepared.choice.clone();
    if prepared.choice.as_ref().is_some_and(|c| c.do_no_harm) {
        // No candidate can tell the defect from its surroundings: writing a prediction could only make the
        // region worse. It is left as it is (the report and the app say so and propose the baseline or a
        // larger region).
        report.converged = true;
        return Ok(prepared.patch.surface.mesh().positions().to_vec());
    }
    if mode == TargetMode::Baseline {
        let t = Instant::now();
        let positions = baseline_positions(&prepared.patch, cancel)?;
        report.times.solve += t.elapsed().as_secs_f64();
        report.converged = true;
        return Ok(positions);
    }
    // The energy's field term does not care where its targets came from.
    if mode == TargetMode::Predicted {
        mode = TargetMode::Field;
    }
    let patch = &prepared.patch;
    let objective = Objective {
        patch,
        lights,
        targets: &prepared.targets,
        w_fair: params.w_fair,
        w_diff: params.w_diff,
        length_scale: prepared.length_scale,
        fair_vertices: &prepared.fair_vertices,
        mode,
        fair_mode: params.fair_mode,
        fields: &prepared.fields,
        region_area: prepared.region_area,
    };
    let n = patch.movable.len();
    let triangles = patch.surface.mesh().triangles();
    let topology = patch.surface.topology();
    // Triangles that can change: those with a movable corner, checked for flips after every step against
    // their orientation in the input, or its reverse where the defect folded them (`folded`).
    let moving_triangles: Vec<usize> =
        (0..triangles.len()).filter(|&t| triangles[t].iter().any(|&v| patch.is_movable(v))).collect();
    let input = patch.surface.mesh().positions();
    let folded = folded_triangles(patch, &moving_triangles);
    let reference: Vec<DVec3> = moving_triangles
        .iter()
        .zip(&folded)
        .map(|(&t, &f)| {
            let [a, b, c] = triangles[t].map(|i| i as usize);
            let n = triangle_cross(input[a], input[b], input[c]);
            if f {
                -n
            } else {
                n
            }
        })
        .collect();
    report.folded_input_faces = folded.iter().filter(|&&f| f).count();
    // A fold cannot be undone by steps along the normals that never pass through a flat triangle: start
    // from the baseline's fill, which unfolds it (as CGAL's fair does), and keep the orientation it has
    // there (the fold's own triangles, whose corners' normals the fold corrupts, are not all found above).
    let start_positions = if report.folded_input_faces > 0 {
        let t = Instant::now();
        let p = bilaplacian::solve_unfolding(patch, cancel)?;
        report.times.solve += t.elapsed().as_secs_f64();
        p
    } else if params.start_from_baseline {
        let t = Instant::now();
        let p = bilaplacian::solve(patch, cancel)?;
        report.times.solve += t.elapsed().as_secs_f64();
        p
    } else {
        patch.surface.mesh().positions().to_vec()
    };
    let reference: Vec<DVec3> = if report.folded_input_faces > 0 {
        moving_triangles
            .iter()
            .zip(&reference)
            .map(|(&t, &r)| {
                let [a, b, c] = triangles[t].map(|i| i as usize);
                let n = triangle_cross(start_positions[a], start_positions[b], start_positions[c]);
                // The baseline's orientation where it agrees with the input's (or the fold's reverse)...
                if n.dot(r) > 0.0 || n.length_squared() == 0.0 {
                    r
                } else {
                    // ...and where the fold hid a triangle from the test above, the baseline's.
                    n
                }
            })
            .collect()
    } else {
        reference
    };
    let t = Instant::now();
    let mut eval = objective.evaluate(start_positions)?;
    report.times.extraction += t.elapsed().as_secs_f64();
    let matched = |e: &Evaluation| e.runs.iter().filter(|r| r.is_some()).count();
    report.iterations.push(IterationFigures {
        iteration: 0,
        f: eval.total,
        f_fair: eval.f_fair,
        f_diff: eval.f_diff,
        max_step: 0.0,
        matched_runs: matched(&eval),
        qp_iterations: 0,
        kkt_residual: 0.0,
        step_factor: 0.0,
    });
    let mut solver: Option<BoxQpSolver> = None;
    let mut warm: Option<Vec<i8>> = None;
    for iteration in 1..=params.max_iterations {
        if cancel.load(Ordering::Relaxed) {
            return Err(FairingError::Cancelled);
        }
        let t = Instant::now();
        let terms = objective.terms(&eval);
        let (triplets, c) = assemble(&terms, n);
        let mut triplets = triplets;
        // Diagonal entries for every variable keep the pattern fixed across iterations (a variable can lose
        // all its terms when a line moves away) and let the symbolic factorization be reused.
        triplets.extend((0..n as u32).map(|k| (k, k, 0.0)));
        let q = SparseSymmetric::from_triplets(n, &triplets)?;
        let p = &eval.positions;
        let bounds: Vec<f64> = patch
            .movable
            .iter()
            .map(|&v| {
                let shortest = topology
                    .neighbors(v as usize)
                    .iter()
                    .map(|&w| p[v as usize].distance(p[w as usize]))
                    .fold(f64::INFINITY, f64::min);
                0.5 * shortest
            })
            .collect();
        let lo: Vec<f64> = bounds.iter().map(|b| -b).collect();
        report.times.assembly += t.elapsed().as_secs_f64();
        let t = Instant::now();
        // Reuse the symbolic factorization while the pattern stays the same.
        let mut active_solver = match solver.take() {
            Some(s) if s.matches(&q) => s,
            _ => BoxQpSolver::new(&q)?,
        };
        let options = QpOptions {
            warm_start: warm.clone(),
            tolerance: QP_TOLERANCE,
            stall_fraction: QP_STALL_FRACTION,
            ..QpOptions::default()
        };
        let solved = active_solver.solve(&BoxQp { q: &q, c: &c, lo: &lo, hi: &bounds }, &options, cancel);
        solver = Some(active_solver);
        let solution = match solved {
            Ok(s) => s,
            // The best iterate is feasible and lowers the model: still a valid Gauss–Newton step.
            Err(QpError::NoConvergence { best, .. }) => *best,
            Err(e) => return Err(e.into()),
        };
        report.times.solve += t.elapsed().as_secs_f64();
        warm = Some(solution.active.clone());
        // Line search on the true objective, rejecting steps that flip a triangle.
        let t = Instant::now();
        let mut factor = 1.0;
        let mut accepted = None;
        for _ in 0..6 {
            let mut trial = eval.positions.clone();
            for (k, &v) in patch.movable.iter().enumerate() {
                trial[v as usize] += eval.normals[v as usize] * (solution.x[k] * factor);
            }
            // A triangle that faces its reference way must keep facing it; one that does not yet (a fold
            // still being undone) may do anything but is counted at the end.
            let flips = moving_triangles.iter().zip(&reference).any(|(&t, r)| {
                let [a, b, c] = triangles[t].map(|i| i as usize);
                let now = triangle_cross(p[a], p[b], p[c]);
                let after = triangle_cross(trial[a], trial[b], trial[c]);
                r.dot(now) > 0.0 && r.dot(after) <= 0.0
            });
            if !flips {
                let candidate = objective.evaluate(trial)?;
                if candidate.total <= eval.total {
                    accepted = Some(candidate);
                    break;
                }
            }
            factor *= 0.5;
        }
        report.times.extraction += t.elapsed().as_secs_f64();
        let max_x = solution.x.iter().fold(0.0f64, |m, x| m.max(x.abs()));
        let Some(next) = accepted else {
            // No step decreases F: the current state is a (local) optimum of the model.
            report.converged = true;
            break;
        };
        eval = next;
        let figures = IterationFigures {
            iteration,
            f: eval.total,
            f_fair: eval.f_fair,
            f_diff: eval.f_diff,
            max_step: max_x * factor / prepared.mean_edge_length,
            matched_runs: matched(&eval),
            qp_iterations: solution.iterations,
            kkt_residual: solution.kkt_residual,
            step_factor: factor,
        };
        report.iterations.push(figures);
        let current: Vec<DVec3> = patch.movable.iter().map(|&v| eval.positions[v as usize]).collect();
        progress(&Progress { figures: &figures, vertices: movable_global, positions: &current });
        if figures.max_step < params.epsilon {
            report.converged = true;
            break;
        }
    }
    let p = &eval.positions;
    report.reversed_faces = moving_triangles
        .iter()
        .zip(&reference)
        .filter(|(&t, r)| {
            let [a, b, c] = triangles[t].map(|i| i as usize);
            r.dot(triangle_cross(p[a], p[b], p[c])) <= 0.0
        })
        .count();
    Ok(eval.positions)
}

/// How many times the chosen source's own estimate of the defect (its change plus its validation error) the
/// result may move the region's lines before the run is judged to have gone astray ([`overreach_guard`]).
pub const OVERREACH: f64 = 3.0;

/// The last line of defence of [`TargetMode::Auto`]: where the result moved the region's lines (RMS, across
/// the lines, in spacings) by more than [`OVERREACH`] times what the chosen source said the defect is (its
/// change plus its validation error), the fairing followed something that is not the defect (a region
/// across a thin part, lines grazing the surface) and the region is left as it is, with the report saying
/// so (`target_choice.do_no_harm`, `overreach`). A fold is never left.
fn overreach_guard(
    prepared: &Prepared,
    lights: &[LightArray],
    result: Vec<DVec3>,
    report: &mut FairingReport,
) -> Vec<DVec3> {
    let Some(choice) = report.target_choice.as_mut() else { return result };
    if choice.do_no_harm || report.folded_input_faces > 0 {
        return result;
    }
    let Some(expected) = choice.change.map(|c| c + choice.validation_error) else { return result };
    let patch = &prepared.patch;
    let depth = region::distance_to_outside(&patch.region, patch.surface.topology());
    let triangles = patch.surface.mesh().triangles();
    let normals = crate::core::normals::vertex_normals_of(&result, triangles);
    let models: Vec<crate::core::highlight::HighlightModel> =
        lights.iter().map(|l| patch.surface.highlight_lines(l).unwrap_or_default()).collect();
    let fields: Vec<FieldTarget> = lights
        .iter()
        .enumerate()
        .map(|(k, light)| {
            let field = crate::core::highlight::HighlightField::new(&result, &normals, light);
            let vertices: Vec<u32> = (0..depth.len() as u32)
                .filter(|&v| (1..u32::MAX).contains(&depth[v as usize]) && field.side[v as usize] != 0)
                .collect();
            let target = vertices.iter().map(|&v| field.u[v as usize]).collect();
            FieldTarget { light: k, vertices, target }
        })
        .collect();
    let moved = choice::field_change(patch, &models, &fields, lights);
    choice.result_change = moved;
    match moved {
        Some(m) if m > OVERREACH * expected => {
            choice.do_no_harm = true;
            choice.overreach = true;
            patch.surface.mesh().positions().to_vec()
        }
        _ => result,
    }
}

/// The baseline's fill of the patch: [`bilaplacian::solve`], or where the input is folded,
/// [`bilaplacian::solve_unfolding`] (the folded triangles' cotangent weights would keep the fold).
fn baseline_positions(patch: &Patch, cancel: &AtomicBool) -> Result<Vec<DVec3>, FairingError> {
    let triangles = patch.surface.mesh().triangles();
    let moving: Vec<usize> =
        (0..triangles.len()).filter(|&t| triangles[t].iter().any(|&v| patch.is_movable(v))).collect();
    if folded_triangles(patch, &moving).into_iter().any(|f| f) {
        bilaplacian::solve_unfolding(patch, cancel)
    } else {
        bilaplacian::solve(patch, cancel)
    }
}

/// Which of `triangles` (of the patch) the input has folded over: facing against the mean normal of their
/// corners (the area-weighted vertex normals, which the neighbouring triangles dominate).
fn folded_triangles(patch: &Patch, triangles: &[usize]) -> Vec<bool> {
    let mesh = patch.surface.mesh();
    let p = mesh.positions();
    let normals = patch.surface.normals();
    triangles
        .iter()
        .map(|&t| {
            let [a, b, c] = mesh.triangles()[t].map(|i| i as usize);
            let n = triangle_cross(p[a], p[b], p[c]);
            n.length_squared() > 0.0 && n.dot(normals[a] + normals[b] + normals[c]) < 0.0
        })
        .collect()
}
