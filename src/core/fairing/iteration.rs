//! The run itself ([`fair`], the paper's Algorithm 2): the bi-Laplacian baseline, or the sequence of
//! bound-constrained QPs that move the region's vertices along their normals, with the line search that
//! keeps every triangle's orientation and the guard that leaves the region as it is where the result
//! went astray.

use std::sync::atomic::{AtomicBool, Ordering};
use std::time::Instant;

use glam::DVec3;

use super::budget::{prepare_within_budget, BudgetedPreparation};
use super::choice::Candidate;
use super::energy::{assemble, Evaluation, Objective, TargetSource};
use super::params::{check_params, FairingParams, Method};
use super::patch::Patch;
use super::prepare::crease_edges;
use super::prepare::Prepared;
use super::region::{Border, Region};
use super::report::{
    FairingOutcome, FairingReport, FreeBorderRefusal, IterationFigures, Progress, UntargetedRunReport,
};
use super::resolve::resolve_targets;
use super::{bilaplacian, choice, line_change, FairingError};
use crate::core::highlight::{HighlightError, HighlightModel};
use crate::core::light::LightArray;
use crate::core::mesh::normals::triangle_cross;
use crate::core::mesh::surface::Surface;
use crate::core::qp::{BoxQp, BoxQpSolver, QpError, QpOptions, SparseSymmetric};

/// Each fairing QP stops once an active-set iteration gains less than this fraction of the model decrease
/// reached so far ([`QpOptions::stall_fraction`]). The early Gauss–Newton steps are far from the solution
/// and bound-limited, so their last active-set changes only cost factorizations; the later QPs converge
/// in one or two iterations and stay exact. Measured on the 10k benchmark in BENCHMARKS.md.
const QP_STALL_FRACTION: f64 = 0.01;

/// Relative KKT tolerance of the fairing QPs. The QP is a Gauss–Newton model of the energy, so 1e-8 is far
/// below what changes a step; compared with the solver's default (1e-10) it spares the last refinement solve
/// of each Newton step.
const QP_TOLERANCE: f64 = 1e-8;

/// Fairs `region` of `surface` against `lights` (the highlight method) or with the bi-Laplacian baseline.
///
/// `progress` receives every iteration's figures and positions; `cancel` is checked between phases and
/// inside the solver, and a cancelled run returns [`FairingError::Cancelled`] with nothing changed.
///
/// With a free border and the automatic choice the region is also validated with its outer rings fixed,
/// on the band next to it, and faired so (the fixed rings' run) where the free border's verdict does not
/// stand:
/// - where the free border's run leaves the region as it is (no source shown to improve it on its band,
///   two rings further out than a fixed border's) and the fixed rings' run shows an improvement even in
///   the worst case ([`choice::TargetChoice::surely_improves`]); a free border allows every surface a
///   fixed one does, so the user gets the best surface either validation stands for (session 24: only
///   rows left as they were changed, each to below the input);
/// - where the free border's run keeps a result by its worst case that its source's error on the band
///   next to the region (the fixed rings' validation of the same source) does not let it show as an
///   improvement ([`choice::TargetChoice::surely_improves_with`]): both bands are clean data the source
///   predicts, and the worst case takes the larger error. A result kept to undo a fold of the input
///   stays. The fixed rings' result is then written where it surely improves the region, else the region
///   is left as it is. Where the result holds, only the fixed rings' validation is made, not their
///   whole run ([`super::resolve::validate_candidates`]). On a fresh draw's shallow dent in a CAD part
///   the free border's fill validated at 0.18 spacings on its own band against 0.40 on the nearer one, and
///   ended at 8.7 times the input (BENCHMARKS.md, Real meshes, Session 27).
///
/// [`FairingReport::free_border_refused`] says so.
pub fn fair(
    surface: &Surface,
    region: &Region,
    lights: &[LightArray],
    params: &FairingParams,
    progress: &mut dyn FnMut(&Progress),
    cancel: &AtomicBool,
) -> Result<FairingOutcome, FairingError> {
    let mut outcome = fair_with_border(surface, region, lights, params, progress, cancel)?;
    let validated = params.method == Method::Highlight && params.target_source == TargetSource::Auto;
    if !(validated && params.border == Border::Free) {
        return Ok(outcome);
    }
    let left = outcome.report.left_as_is();
    let fixed = FairingParams { border: Border::Fixed, ..*params };
    let next_band_error = if left {
        None
    } else {
        // Only a result the free border kept by its worst case is judged again: one kept to undo a fold of
        // the input (a fold is never left) stays, and so does a run without a choice.
        let Some(free) = outcome.report.target_choice.as_ref().filter(|c| c.surely_improves()) else {
            return Ok(outcome);
        };
        // The fixed rings' validation alone tells the source's error on the band next to the region; their
        // whole run is made only where that error refuses the result.
        let t = Instant::now();
        let next = match fixed_rings_validation(surface, region, lights, &fixed, cancel) {
            Ok(choice) => choice.and_then(|c| c.error_of(free.chosen)),
            Err(FairingError::Cancelled) => return Err(FairingError::Cancelled),
            // No fixed-border validation possible (a region too thin to keep rings fixed): the free
            // border's verdict stands.
            Err(_) => None,
        };
        outcome.report.times.total += t.elapsed().as_secs_f64();
        match next {
            Some(e) if !free.surely_improves_with(e) => Some(e),
            // No error on the nearer band, or the result holds against it: the free border's result.
            _ => return Ok(outcome),
        }
    };
    // Where the free border kept a result, the fixed rings' run is a check whose frames are not shown.
    let mut quiet = |_: &Progress| {};
    let fixed_progress: &mut dyn FnMut(&Progress) = if left { progress } else { &mut quiet };
    let inner = match fair_with_border(surface, region, lights, &fixed, fixed_progress, cancel) {
        Ok(inner) => inner,
        Err(FairingError::Cancelled) => return Err(FairingError::Cancelled),
        // No fixed-border run possible (a region too thin to keep rings fixed): the free border's verdict
        // stands.
        Err(_) => return Ok(outcome),
    };
    // The fixed rings' run must show its improvement by its lines (`TargetChoice::surely_improves`), as
    // its guard asks: a surface kept there only to undo a fold is not taken over a free border's verdict.
    // (A run left as it is has no such choice: `surely_improves` is false where do-no-harm held.)
    let inner_improves = inner.report.target_choice.as_ref().is_some_and(|c| c.surely_improves());
    // Refused by the nearer band, the free border's result gives way to the fixed rings' where that
    // surely improves the region, and to the region as it is (the fixed run left it so) otherwise; a fixed
    // run that kept a surface for another reason (a fold undone) does not overrule the free border.
    let use_inner = inner_improves || (next_band_error.is_some() && inner.report.left_as_is());
    if !use_inner {
        return Ok(outcome);
    }
    let mut inner = inner;
    inner.report.free_border_refused = Some(FreeBorderRefusal {
        choice: outcome.report.target_choice,
        movable_vertices: outcome.report.movable_vertices,
        next_band_error,
    });
    inner.report.params.border = Border::Free;
    // Both runs' time; the phases are the fixed-border run's.
    inner.report.times.total += outcome.report.times.total;
    Ok(inner)
}

/// The automatic choice's validation of a run with `params` (its border fixed, from [`fair`]), prepared as
/// that run would be ([`prepare_within_budget`]): the same scores its report would hold. `Ok(None)` where
/// it has no lines to validate on.
fn fixed_rings_validation(
    surface: &Surface,
    region: &Region,
    lights: &[LightArray],
    params: &FairingParams,
    cancel: &AtomicBool,
) -> Result<Option<choice::TargetChoice>, FairingError> {
    check_params(params)?;
    let budgeted = prepare_within_budget(surface, region, lights, params)?;
    if budgeted.lines_unavailable.is_some() {
        return Ok(None);
    }
    super::resolve::validate_candidates(surface, &budgeted.prepared, budgeted.lights(lights), cancel)
}

/// [`fair`] with the border `params` asks for, and no other.
fn fair_with_border(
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
    let BudgetedPreparation { mut prepared, cut_lights, grazing_cut_off, lines_unavailable } =
        prepare_within_budget(surface, region, lights, params)?;
    let lights = if grazing_cut_off.is_some() { &cut_lights[..] } else { lights };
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
        lines_unavailable,
        grazing_cut_off,
        unvalidated: false,
        free_border_refused: None,
        start_over_budget: None,
    };
    let movable_global: Vec<u32> =
        prepared.patch.movable.iter().map(|&v| prepared.patch.global_of_local[v as usize]).collect();
    let final_local = match params.method {
        Method::Highlight if report.lines_unavailable.is_some() => {
            report.converged = true;
            prepared.patch.surface.mesh().positions().to_vec()
        }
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
            let guarded = result_guard(&mut prepared, lights, local, &mut report, cancel)?;
            // Left as it is by the band: the baseline's fill, where holes like the region show it improves.
            let probed = match report.target_choice.as_mut() {
                Some(choice) => super::probe::baseline_on_probes(surface, &prepared, lights, choice, cancel)?,
                None => None,
            };
            match probed {
                Some(positions) => {
                    report.params.target_source = TargetSource::Baseline;
                    positions
                }
                None => guarded,
            }
        }
    };
    // The result's folds, counted alike whichever way it was made (the highlight iterations, the baseline, a
    // fallback to it, the region left as it is).
    let (folded_input, reversed) = orientation_against_input(&prepared.patch, &final_local);
    report.folded_input_faces = folded_input;
    report.reversed_faces = reversed;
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
    let (mut mode, prediction) = resolve_targets(surface, prepared, lights, params.target_source, cancel)?;
    report.times.targets += t.elapsed().as_secs_f64();
    report.prediction = prediction;
    report.params.target_source = mode;
    report.target_choice = prepared.choice.clone();
    report.unvalidated = prepared.unvalidated;
    if prepared.unvalidated || prepared.choice.as_ref().is_some_and(|c| c.do_no_harm) {
        // No candidate can tell the defect from its surroundings, or nothing can be checked around the
        // region: writing a prediction could only make the region worse. It is left as it is (the report
        // and the app say so and propose the baseline or a larger region).
        report.converged = true;
        return Ok(prepared.patch.surface.mesh().positions().to_vec());
    }
    // Triangles that can change: those with a movable corner, checked for flips after every step against
    // their orientation in the input, or its reverse where the defect folded them (`folded`). Counted
    // before the baseline's own run too, so that the result guard knows the input is folded whichever
    // source was chosen (with the baseline chosen it did not, and a fold's price went unchecked).
    let moving_triangles: Vec<usize> = prepared.patch.moving_triangles();
    let folded = folded_triangles(&prepared.patch, &moving_triangles);
    report.folded_input_faces = folded.iter().filter(|&&f| f).count();
    if mode == TargetSource::Baseline {
        let t = Instant::now();
        let positions = baseline_positions(&prepared.patch, cancel)?;
        report.times.solve += t.elapsed().as_secs_f64();
        report.converged = true;
        return Ok(positions);
    }
    // The energy's field term does not care where its targets came from.
    if mode == TargetSource::Predicted {
        mode = TargetSource::Field;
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
        source: mode,
        residual: params.residual,
        fair_mode: params.fair_mode,
        fields: &prepared.fields,
        region_area: prepared.region_area,
    };
    let n = patch.movable.len();
    let triangles = patch.surface.mesh().triangles();
    let topology = patch.surface.topology();
    let input = patch.surface.mesh().positions();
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
    // A fold cannot be undone by steps along the normals that never pass through a flat triangle: start
    // from the baseline's fill, which unfolds it (as CGAL's fair does), and keep the orientation it has
    // there (the fold's own triangles, whose corners' normals the fold corrupts, are not all found above).
    let start_positions = if report.folded_input_faces > 0 {
        let t = Instant::now();
        let p = baseline_positions(patch, cancel)?;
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
    let mut eval = match objective.evaluate(start_positions.clone()) {
        Ok(eval) => eval,
        // A folded input starts from the baseline's fill, whose lines can exceed the node budget where the
        // input's did not (the fill turns the surface towards grazing the light plane): no step can be
        // measured from there, so the start is the result, which the result guard judges as any other.
        Err(e @ HighlightError::TooManyNodes { .. }) => {
            report.times.extraction += t.elapsed().as_secs_f64();
            report.start_over_budget = Some(e.to_string());
            return Ok(start_positions);
        }
        Err(e) => return Err(e.into()),
    };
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
                match objective.evaluate(trial) {
                    Ok(candidate) if candidate.total <= eval.total => {
                        accepted = Some(candidate);
                        break;
                    }
                    Ok(_) => {}
                    // A step whose lines exceed the node budget (it turns the surface towards grazing the
                    // light plane) is refused like a step that flips a triangle: a shorter one is tried.
                    Err(HighlightError::TooManyNodes { .. }) => {}
                    Err(e) => return Err(e.into()),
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
    Ok(eval.positions)
}

/// Of the triangles with a movable corner, how many the input has folded over ([`folded_triangles`]), and
/// how many of the others `positions` (the patch's, after the run) turn against the input's orientation: a
/// fold the run made, or one the input hid from the fold test (a fold deep enough to turn its corners'
/// normals with it) that the run undid. Triangles the input leaves degenerate have no orientation to keep.
fn orientation_against_input(patch: &Patch, positions: &[DVec3]) -> (usize, usize) {
    let triangles = patch.surface.mesh().triangles();
    let input = patch.surface.mesh().positions();
    let moving: Vec<usize> = patch.moving_triangles();
    let folded = folded_triangles(patch, &moving);
    let reversed = moving
        .iter()
        .zip(&folded)
        .filter(|(&t, &f)| {
            let [a, b, c] = triangles[t].map(|i| i as usize);
            let before = triangle_cross(input[a], input[b], input[c]);
            !f && before.length_squared() > 0.0
                && before.dot(triangle_cross(positions[a], positions[b], positions[c])) <= 0.0
        })
        .count();
    (folded.iter().filter(|&&f| f).count(), reversed)
}

/// The last line of defence of [`TargetSource::Auto`]: of the result and the baseline's fill, the one
/// whose lines land closer to the chosen source's is kept, provided it came close enough to be closer to
/// the true lines than the region as it is even in the worst case ([`choice::shown_to_improve`]: the sum
/// of squares let results through at 2.8 and 254 times the input on real parts, BENCHMARKS.md, Real
/// meshes, Session 25); where the closer one does not and the other does, the other is kept. A baseline
/// struck out because the defect reaches into its fixed rings
/// ([`choice::TargetChoice::baseline_struck_by_tail`]) is not among them: its lines can land near the
/// source's on the indices both draw and still carry the defect's tail (on the real shark-face case it
/// scored 1.76 of the input). Where neither does (a region across a thin part, lines grazing the surface,
/// a fairing held back by the fixed rings) the region is left as it is. The report says
/// which (`target_choice`). A folded input is not left as it is either: the closer of the two is kept even
/// where it does not pass, provided it leaves fewer faces wrong (still folded, or turned against the input)
/// than the input has folded (a fill that turns a whole stretch of a thin part inside out to undo two
/// folded faces mends nothing); else the region is left as it is (`unfold_refused`).
fn result_guard(
    prepared: &mut Prepared,
    lights: &[LightArray],
    result: Vec<DVec3>,
    report: &mut FairingReport,
    cancel: &AtomicBool,
) -> Result<Vec<DVec3>, FairingError> {
    let folded = report.folded_input_faces > 0;
    let Some(choice) = report.target_choice.as_mut() else { return Ok(result) };
    if choice.do_no_harm {
        return Ok(result);
    }
    let patch = &prepared.patch;
    let input_folds = report.folded_input_faces;
    let moving = patch.moving_triangles();
    let tail_struck = choice.baseline_struck_by_tail();
    // With a folded input the region is not left as it is, even where the lines cannot show that a
    // candidate improves it, unless undoing the fold costs more than it mends: a candidate kept for the
    // fold alone must leave fewer faces wrong (folded, or turned against the input) than the input has
    // folded.
    // Where the defect reaches the fixed rings, no surface they allow is kept for a fold alone: the
    // baseline's fill carries the defect's tail into the region, and a result that missed its source
    // cannot be shown to do better (on the real shark-face case it ended at 1.93 of the input).
    let mut unfold_cost = None;
    let mut fold_left = false;
    let mut unfolds = |positions: &[DVec3]| {
        if !folded {
            return false;
        }
        if tail_struck {
            fold_left = true;
            return false;
        }
        let wrong = faces_left_wrong(patch, positions, &moving);
        unfold_cost = Some(unfold_cost.map_or(wrong, |c: usize| c.min(wrong)));
        wrong < input_folds
    };
    let Some(change) = choice.change else {
        // No source's lines could be compared with the region's (the resolution leaves such a region as it
        // is unless the input is folded there): the result is kept for the fold alone, at the fold's price.
        // On a fresh draw's thin blade (six folded faces) the baseline's fill kept this way without it
        // turned 100 faces against the input and ended at 2.8 of it.
        if !folded || unfolds(&result) {
            return Ok(result);
        }
        choice.unfold_refused = unfold_cost;
        choice.fold_needs_larger_region = fold_left;
        choice.do_no_harm = true;
        return Ok(patch.surface.mesh().positions().to_vec());
    };
    // The present lines the choice measured its change on (drawn again only if it kept none).
    let present = prepared.present_lines_for(lights);
    let models: &[HighlightModel] = &present;
    let error = choice.expected_error();
    // How far a result's lines land from the chosen source's, how far they moved from the present ones, and
    // the share of its and the source's nodes that have a line of their index in the other: below
    // MIN_COVERAGE it draws lines the source does not, and its distance says nothing of them.
    let distance_to_source = |positions: &[DVec3]| {
        let drawn = line_change::surface_lines(patch, positions, lights, |_| true);
        // A surface whose lines cannot be drawn (they would exceed the node budget: it turns the surface
        // towards grazing the light plane) shows nothing by them: it is compared with nothing, not kept
        // for lacking a measure.
        if drawn.iter().any(Option::is_none) {
            return (None, None, Some(0.0));
        }
        let lines: Vec<HighlightModel> = drawn.into_iter().map(Option::unwrap_or_default).collect();
        let (distance, coverage) = match choice.chosen {
            Candidate::Ogh => (line_change::ogh_change(patch, &lines, &prepared.targets, lights), None),
            _ => {
                let compared = line_change::lines_compared(patch, &lines, &prepared.source_lines, lights);
                (compared.change, compared.coverage)
            }
        };
        let moved = line_change::lines_change(patch, models, &lines.into_iter().map(Some).collect::<Vec<_>>(), lights);
        (distance, moved, coverage)
    };
    let comparable = |coverage: Option<f64>| coverage.is_none_or(|c| c >= choice::MIN_COVERAGE);
    let (distance, moved, coverage) = distance_to_source(&result);
    choice.result_error = distance;
    choice.result_change = moved;
    choice.result_coverage = coverage;
    // The baseline's fill is measured against the same source: the result of following a source is the
    // one that lands closest to it, whichever of the two that is (a free border can leave the highlight
    // iterations short of a source that the plain fill of the region meets).
    // Where the defect reaches the fixed rings the baseline's fill rests on, it is no fallback, and no
    // surface they allow is kept for a fold alone (above).
    let mut baseline = None;
    if report.params.target_source != TargetSource::Baseline && !tail_struck {
        let positions = baseline_positions(patch, cancel)?;
        let (baseline_distance, baseline_moved, baseline_coverage) = distance_to_source(&positions);
        choice.baseline_error = baseline_distance;
        choice.baseline_coverage = baseline_coverage;
        baseline = Some((positions, baseline_distance, baseline_moved, comparable(baseline_coverage)));
    }
    let result_comparable = comparable(coverage);
    let passes = |d: Option<f64>| d.is_some_and(|d| choice::shown_to_improve(change, error, d));
    let closer = |b: Option<f64>| b.is_some_and(|b| !result_comparable || distance.is_none_or(|d| b < d));
    match baseline {
        Some((positions, b, b_moved, b_comparable))
            if b_comparable && closer(b) && (passes(b) || unfolds(&positions)) =>
        {
            choice.fell_back_to_baseline = true;
            choice.result_change = b_moved;
            report.params.target_source = TargetSource::Baseline;
            return Ok(positions);
        }
        // A result whose distance cannot be measured (no node of it has a source line) is kept.
        _ if (result_comparable && (distance.is_none() || passes(distance))) || unfolds(&result) => return Ok(result),
        _ => {}
    }
    choice.unfold_refused = unfold_cost;
    choice.fold_needs_larger_region = fold_left;
    choice.do_no_harm = true;
    Ok(patch.surface.mesh().positions().to_vec())
}

/// The baseline's fill of the patch: [`bilaplacian::solve`] (CGAL's `fair`, to rounding), also where the
/// input is folded if its result has no fold left ([`folded_in`]), as CGAL's unfolds most; where a fold
/// survives it (a folded triangle's cotangent weights can hold the fold in), the fill with non-negative
/// weights, [`bilaplacian::solve_unfolding`].
pub(super) fn baseline_positions(patch: &Patch, cancel: &AtomicBool) -> Result<Vec<DVec3>, FairingError> {
    let moving = patch.moving_triangles();
    let plain = bilaplacian::solve(patch, cancel)?;
    if !folded_triangles(patch, &moving).into_iter().any(|f| f) || folded_in(patch, &plain, &moving) == 0 {
        return Ok(plain);
    }
    bilaplacian::solve_unfolding(patch, cancel)
}

/// How many faces `positions` leave wrong: turned against the input's orientation, or folded among the
/// patch's `moving` triangles. A surface kept for undoing a fold must leave fewer than the input has folded.
fn faces_left_wrong(patch: &Patch, positions: &[DVec3], moving: &[usize]) -> usize {
    let (_, turned) = orientation_against_input(patch, positions);
    turned + folded_in(patch, positions, moving)
}

/// How many of `triangles` (of the patch) are folded with the patch's vertices at `positions`, by the test
/// [`folded_triangles`] makes of the input.
fn folded_in(patch: &Patch, positions: &[DVec3], triangles: &[usize]) -> usize {
    let all = patch.surface.mesh().triangles();
    let normals = crate::core::mesh::normals::vertex_normals_of(positions, all);
    fold_flags(positions, all, &normals, triangles).filter(|&f| f).count()
}

/// Which of `triangles` (of the patch) the input has folded over: facing against the mean normal of their
/// corners (the area-weighted vertex normals, which the neighbouring triangles dominate).
pub(crate) fn folded_triangles(patch: &Patch, triangles: &[usize]) -> Vec<bool> {
    let mesh = patch.surface.mesh();
    fold_flags(mesh.positions(), mesh.triangles(), patch.surface.normals(), triangles).collect()
}

/// For each of `triangles`, whether it faces against the sum of its corners' `normals` (at `positions`).
fn fold_flags<'a>(
    positions: &'a [DVec3],
    all: &'a [[u32; 3]],
    normals: &'a [DVec3],
    triangles: &'a [usize],
) -> impl Iterator<Item = bool> + 'a {
    triangles.iter().map(move |&t| {
        let [a, b, c] = all[t].map(|i| i as usize);
        let n = triangle_cross(positions[a], positions[b], positions[c]);
        n.length_squared() > 0.0 && n.dot(normals[a] + normals[b] + normals[c]) < 0.0
    })
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::core::fairing::region::movable_vertices;
    use crate::core::testing::shapes;
    use crate::core::Mesh;

    fn patch_of(surface: &Surface, region: &Region) -> Patch {
        let movable = movable_vertices(region, surface.topology()).expect("movable");
        Patch::new(surface.mesh(), surface.topology(), region, &movable, super::super::patch::PATCH_RINGS)
            .expect("patch")
    }

    /// Regression (session 15): the report counted reversed faces only after the highlight iterations, so a
    /// baseline (the default where nothing can be validated, or a fallback to it) that turned long thin
    /// triangles over on the real anchor-thin-triangles case reported 0 where the output had 3 (and 6 with a
    /// free border). The count is now taken from the result, whichever way it was made: here a movable
    /// vertex pushed across its neighbours turns its star over, and the count says how many; the input
    /// itself reverses nothing, and a fold of the input undone is not a reversal.
    #[test]
    fn reversed_faces_are_counted_from_the_result_whichever_way_it_was_made() {
        let mesh = shapes::height_field(21, 21, (-1.0, 1.0), (-1.0, 1.0), 0.0, 1, |_, _| 0.0).expect("mesh");
        let surface = Surface::new(mesh.clone());
        let region = Region::from_sphere(mesh.positions(), DVec3::ZERO, 0.5).expect("region");
        let patch = patch_of(&surface, &region);
        let input = patch.surface.mesh().positions().to_vec();
        assert_eq!(orientation_against_input(&patch, &input), (0, 0));
        // The movable vertex nearest the centre, pushed 1.6 edge lengths sideways: part of its star folds.
        let centre = patch
            .movable
            .iter()
            .copied()
            .min_by(|&a, &b| input[a as usize].length().total_cmp(&input[b as usize].length()))
            .expect("a movable vertex") as usize;
        let mut pushed = input.clone();
        pushed[centre].x += 1.6 * 0.1;
        let triangles = patch.surface.mesh().triangles();
        let expected = triangles
            .iter()
            .filter(|t| {
                let [a, b, c] = t.map(|i| i as usize);
                triangle_cross(input[a], input[b], input[c]).dot(triangle_cross(pushed[a], pushed[b], pushed[c])) <= 0.0
            })
            .count();
        assert!(expected > 0, "the push folds part of the star");
        assert_eq!(orientation_against_input(&patch, &pushed), (0, expected));
        // The same fold as the input: its folded triangles are seen, and the flat plane undoes them without
        // a reversal.
        let folded = Surface::new(
            Mesh::new(
                mesh.positions()
                    .iter()
                    .enumerate()
                    .map(|(v, &p)| if patch.local(v as u32) == Some(centre as u32) { pushed[centre] } else { p })
                    .collect(),
                mesh.triangles().to_vec(),
            )
            .expect("mesh"),
        );
        let folded_patch = patch_of(&folded, &region);
        let (seen, reversed) = orientation_against_input(&folded_patch, &input);
        assert!(seen > 0, "the fold test sees the input's fold");
        assert_eq!(reversed, expected - seen, "only the folded triangles the test missed count as reversed");
    }
}
