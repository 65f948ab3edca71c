//! `sheen fair MESH --region REGION.json --light LIGHT.json --out OUT ...`.

use std::io::IsTerminal;
use std::path::{Path, PathBuf};
use std::sync::atomic::AtomicBool;

use clap::{Args, ValueEnum};

use super::{check_outputs, load_light, load_mesh, write_outputs, CliError};
use crate::core::fairing::{fair, Border, FairingParams, Method, Progress, Region, TargetSource};
use crate::core::io::{LoadedMesh, OutputFile, SaveOptions};
use crate::core::mesh::surface::Surface;
use crate::core::session::Session;

/// The fairing methods, as named on the command line.
#[derive(Debug, Clone, Copy, PartialEq, Eq, ValueEnum)]
pub enum MethodArg {
    /// Highlight line fairing (the paper's method).
    Highlight,
    /// Bi-Laplacian fairing of the movable vertices (the CGAL baseline).
    Bilaplacian,
}

/// The kinds of targets of the highlight method, as named on the command line.
#[derive(Debug, Clone, Copy, PartialEq, Eq, ValueEnum)]
pub enum TargetsArg {
    /// Whichever source predicts a hidden band of known rings around the region best: the OGH curves, the
    /// filled field, or a fill of the surface from one of several margins; the region is left as it is
    /// where none tells the defect from its surroundings (the report lists every candidate's error).
    Auto,
    /// The lines of the surface predicted without the defect, however far its predictions spread.
    Predicted,
    /// One OGH curve per line between its ends outside the region (the paper's targets).
    Ogh,
    /// The bi-harmonic fill of the highlight distance field from the region's border.
    Field,
}

/// Arguments of `sheen fair`.
#[derive(Debug, Args)]
pub struct FairArgs {
    /// The mesh file (.obj, .gltf, .glb, .stl, .ply, .off).
    pub mesh: PathBuf,
    /// The region: {"vertices":[file vertex indices]} or {"sphere":{"center":[x,y,z],"radius":r}}.
    /// Required unless --session gives one.
    #[arg(long, value_name = "REGION.json")]
    pub region: Option<PathBuf>,
    /// A project file saved by the app (NAME.sheen.json): its region, light arrays and fairing parameters
    /// are used where no flag gives them (the mesh is MESH, so a revised mesh can be re-run).
    #[arg(long, value_name = "SESSION.sheen.json")]
    pub session: Option<PathBuf>,
    /// A light array (repeat for several, e.g. crossed arrays).
    #[arg(long, value_name = "LIGHT.json")]
    pub light: Vec<PathBuf>,
    /// Output mesh; its extension picks the format (the input's own format keeps everything else intact).
    #[arg(long, value_name = "OUT")]
    pub out: PathBuf,
    /// Fairing method [default: highlight, or the session's].
    #[arg(long, value_enum)]
    pub method: Option<MethodArg>,
    /// Weight w1 of the fairness energy (dimensionless).
    #[arg(long = "w-fair", value_name = "W1")]
    pub w_fair: Option<f64>,
    /// Weight w2 of the highlight deviation energy (dimensionless).
    #[arg(long = "w-diff", value_name = "W2")]
    pub w_diff: Option<f64>,
    /// Most iterations N_max.
    #[arg(long = "max-iter", value_name = "N")]
    pub max_iter: Option<usize>,
    /// Stop when the largest step is below ε times the region's mean edge length.
    #[arg(long, value_name = "E")]
    pub epsilon: Option<f64>,
    /// Write the figures of the run (iterations, phase times, runs without targets) as JSON.
    #[arg(long, value_name = "REPORT.json")]
    pub report: Option<PathBuf>,
    /// Merge vertices closer than this distance first (for CAD exports with cracked seams).
    #[arg(long, value_name = "EPS")]
    pub weld: Option<f64>,
    /// What the highlight lines are faired towards (default: auto).
    #[arg(long, value_enum)]
    pub targets: Option<TargetsArg>,
    /// Move every region vertex (as CGAL's fair does) instead of keeping the region's outer two rings
    /// fixed; the highlight lines just outside the region then change too.
    #[arg(long)]
    pub free_border: bool,
}

/// Reads REGION.json and maps it onto the loaded mesh.
pub(crate) fn load_region(path: &Path, loaded: &LoadedMesh) -> Result<Region, CliError> {
    let fail = |m: String| CliError(format!("{}: {m}", path.display()));
    let text = std::fs::read_to_string(path).map_err(|e| fail(e.to_string()))?;
    Region::from_json(&text, loaded.mesh.positions(), &loaded.vertex_of_source).map_err(|e| fail(e.to_string()))
}

/// Runs the fairing and writes the mesh (and the report).
pub fn run(args: FairArgs) -> Result<(), CliError> {
    let mut inputs: Vec<&Path> = vec![&args.mesh];
    inputs.extend(args.region.iter().map(PathBuf::as_path));
    inputs.extend(args.session.iter().map(PathBuf::as_path));
    inputs.extend(args.light.iter().map(PathBuf::as_path));
    let mut outputs: Vec<&Path> = vec![&args.out];
    outputs.extend(args.report.iter().map(PathBuf::as_path));
    check_outputs(&outputs, &inputs)?;
    let session = match &args.session {
        Some(path) => Some((path, Session::load(path).map_err(|e| CliError(e.to_string()))?)),
        None => None,
    };
    let defaults = session.as_ref().map_or_else(FairingParams::default, |(_, s)| s.fairing.params());
    let method = match args.method {
        Some(MethodArg::Highlight) => Method::Highlight,
        Some(MethodArg::Bilaplacian) => Method::Bilaplacian,
        None => defaults.method,
    };
    let params = FairingParams {
        method,
        w_fair: args.w_fair.unwrap_or(defaults.w_fair),
        w_diff: args.w_diff.unwrap_or(defaults.w_diff),
        max_iterations: args.max_iter.unwrap_or(defaults.max_iterations),
        epsilon: args.epsilon.unwrap_or(defaults.epsilon),
        target_source: match args.targets {
            Some(TargetsArg::Auto) => TargetSource::Auto,
            Some(TargetsArg::Predicted) => TargetSource::Predicted,
            Some(TargetsArg::Ogh) => TargetSource::Ogh,
            Some(TargetsArg::Field) => TargetSource::Field,
            None => defaults.target_source,
        },
        border: if args.free_border { Border::Free } else { defaults.border },
        ..defaults
    };
    let lights = match (&session, args.light.is_empty()) {
        (Some((path, s)), true) => s.light_arrays().map_err(|e| CliError(format!("{}: {e}", path.display())))?,
        _ => args.light.iter().map(|p| load_light(p)).collect::<Result<Vec<_>, _>>()?,
    };
    if method == Method::Highlight && lights.is_empty() {
        return Err(CliError("the highlight method needs --light LIGHT.json (or a --session with lights)".into()));
    }
    let mut loaded = load_mesh(&args.mesh, args.weld)?;
    // Fairing errors concern the region: name the file it came from.
    let region_source: &Path = match (&args.region, &session) {
        (Some(p), _) => p,
        (None, Some((p, _))) => p,
        (None, None) => &args.mesh,
    };
    let region = match (&args.region, &session) {
        (Some(path), _) => load_region(path, &loaded)?,
        (None, Some((path, s))) => match &s.region {
            Some(r) => Region::from_description(r, loaded.mesh.positions(), &loaded.vertex_of_source)
                .map_err(|e| CliError(format!("{}: {e}", path.display())))?,
            None => return Err(CliError(format!("{}: the session has no region; give --region", path.display()))),
        },
        (None, None) => return Err(CliError("give --region REGION.json (or a --session with a region)".into())),
    };
    // The file's bytes are read again for the save: not held while the topology and the fairing peak.
    loaded.release_source_bytes();
    let surface = Surface::new(loaded.mesh.clone());
    let bar = if std::io::stderr().is_terminal() {
        let bar = indicatif::ProgressBar::new(params.max_iterations as u64);
        bar.set_style(
            indicatif::ProgressStyle::with_template("{bar:30} {pos}/{len} {msg}")
                .unwrap_or_else(|_| indicatif::ProgressStyle::default_bar()),
        );
        Some(bar)
    } else {
        None
    };
    let mut on_progress = |p: &Progress| {
        if let Some(bar) = &bar {
            bar.set_position(p.figures.iteration as u64);
            bar.set_message(format!("F {:.4e}  max|x|/ē {:.2e}", p.figures.f, p.figures.max_step));
        }
    };
    let cancel = AtomicBool::new(false);
    let outcome = fair(&surface, &region, &lights, &params, &mut on_progress, &cancel)
        .map_err(|e| CliError(format!("{}: {e}", region_source.display())))?;
    if let Some(bar) = &bar {
        bar.finish_and_clear();
    }
    if params.method == Method::Highlight
        && params.target_source == TargetSource::Predicted
        && outcome.report.params.target_source != TargetSource::Predicted
    {
        eprintln!(
            "sheen: warning: no surface prediction could be made for this region (it reaches non-manifold \
             edges, or the light grazes the surface there); the lines were faired towards the OGH curves"
        );
    }
    if outcome.report.crease_edges > 0 {
        eprintln!(
            "sheen: warning: the region spans a sharp crease ({} edges sharper than {}°); fairing rounds it off",
            outcome.report.crease_edges,
            crate::core::fairing::CREASE_ANGLE_DEGREES
        );
    }
    if let Some(degrees) = outcome.report.grazing_cut_off {
        eprintln!(
            "sheen: note: the light grazes the part near the region: its lines were drawn with a {degrees}° grazing \
             cut-off (the least that fits the node budget)"
        );
    }
    if let Some(reason) = &outcome.report.lines_unavailable {
        if outcome.report.params.method == Method::Bilaplacian {
            eprintln!("sheen: warning: {reason}; the baseline needs no lines and ran");
        } else {
            eprintln!(
                "sheen: warning: {reason}: no target source can be checked around the region, so it was left as \
                 it is; try --method bilaplacian, a larger spacing or a tilted light"
            );
        }
    }
    if outcome.report.unvalidated {
        eprintln!(
            "sheen: warning: no band of known lines around the region to check a target source on (the region \
             reaches the mesh's border or non-manifold edges all round, or no line crosses its surroundings), \
             so it was left as it is; try --method bilaplacian or a larger region"
        );
    }
    if let Some(choice) = outcome.report.target_choice.as_ref() {
        let (error, change) = (choice.expected_error(), choice.change.unwrap_or(0.0));
        // The lines it draws where the region has none of their index count in its expected error.
        let unconfirmed = match choice.unconfirmed.filter(|&u| u > 0.0) {
            Some(u) => format!(
                " and draws lines where the region has none of their index ({u:.4} spacings; its expected error \
                 {error:.4})"
            ),
            None => String::new(),
        };
        if let Some(coverage) =
            choice.ogh_coverage.filter(|_| choice.chosen != crate::core::fairing::choice::Candidate::Ogh)
        {
            eprintln!(
                "sheen: warning: the OGH curves predicted the lines around the region best but reach only {:.0}% of \
                 the region's lines (the others end inside it): the next best source ({}) was used",
                100.0 * coverage,
                choice.chosen.name()
            );
        }
        if let Some(probes) = choice.followed_probes() {
            eprintln!(
                "sheen: no target source could be shown to improve the region on the band around it, but the \
                 baseline's fill can on {} holes of the region's depth ({} rings) cut out around it: it misplaces \
                 their lines by at most {:.4} spacings, and moves the region's by {change:.4}, more than twice \
                 that{}: the region was faired with the baseline",
                probes.errors.len(),
                probes.rings,
                probes.worst().unwrap_or(f64::NAN),
                if choice.unconfirmed.is_some_and(|u| u > 0.0) { " with its unconfirmed lines" } else { "" },
            );
        }
        // A line source that validated below the fill followed, but not by the margin it must show.
        if let Some(line) = choice.undercut_line_source() {
            eprintln!(
                "sheen: the {} predicted the lines around the region to {:.4} spacings, below the {}'s {:.4}, but \
                 not by the margin a source must show to be followed over a fill of the surface (twice its \
                 square below the fill's): the fill was used",
                line.name,
                line.validation_error.unwrap_or(f64::NAN),
                choice.chosen.name(),
                choice.validation_error
            );
        }
        if let (true, Some((tail, tail_error))) = (choice.baseline_struck_by_tail(), choice.tail) {
            eprintln!(
                "sheen: the baseline's fill predicted the lines around the region best, but the defect reaches the \
                 region's fixed outer rings that it rests on (the best fill from a margin moves their lines by \
                 {tail:.4} spacings, its error {tail_error:.4}): {} was used",
                choice.chosen.name()
            );
        }
        for (source, coverage) in &choice.uncomparable {
            if *coverage == 0.0 {
                eprintln!(
                    "sheen: warning: {} draws none of the region's lines (its lines would exceed the node budget, \
                     or none has a line of its index among the region's), so it cannot show that it improves the \
                     region: not followed",
                    source.name()
                );
                continue;
            }
            eprintln!(
                "sheen: warning: {} draws lines the region does not have (only {:.0}% of its and the region's \
                 nodes have a line of their index in the other), so it cannot show that it improves the region: \
                 not followed",
                source.name(),
                100.0 * coverage
            );
        }
        if let (true, true, Some(wrong)) = (choice.do_no_harm, choice.nothing_comparable(), choice.unfold_refused) {
            eprintln!(
                "sheen: warning: the input has {} folded faces in the region, but no target source draws lines the \
                 region's can be compared with, and undoing the fold with the baseline's fill would leave {wrong} \
                 faces folded or turned against the input: the region was left as it is; try a larger region",
                outcome.report.folded_input_faces
            );
        } else if choice.do_no_harm && choice.nothing_comparable() {
            eprintln!(
                "sheen: warning: no target source draws lines the region's can be compared with: the region was \
                 left as it is; try --method bilaplacian or a larger region"
            );
        } else if choice.do_no_harm && choice.fold_needs_larger_region {
            eprintln!(
                "sheen: warning: the input has {} folded faces in the region, but the defect reaches the region's \
                 fixed outer rings and the result did not come close enough to the targets ({}) to be better than \
                 the region as it is: the region was left as it is, folds included; try a larger region or \
                 --free-border",
                outcome.report.folded_input_faces,
                choice.chosen.name()
            );
        } else if let (true, Some(wrong)) = (choice.do_no_harm, choice.unfold_refused) {
            eprintln!(
                "sheen: warning: the input has {} folded faces in the region, but neither the result nor the \
                 baseline came close enough to the targets ({}) to be better than the region as it is, and undoing \
                 the fold would leave {wrong} faces folded or turned against the input: the region was left as it \
                 is; try a larger region",
                outcome.report.folded_input_faces,
                choice.chosen.name()
            );
        } else if choice.do_no_harm
            && choice.result_error.is_none()
            && choice.validation_error >= crate::core::fairing::choice::MAX_SOURCE_ERROR
        {
            eprintln!(
                "sheen: warning: the best target source ({}) misplaces the lines around the region by {:.4} \
                 spacings, a spacing or more, so it cannot tell which line is which: the region was left as it is; \
                 try a light array whose lines lie less densely here, or a larger region",
                choice.chosen.name(),
                choice.validation_error
            );
        } else if choice.do_no_harm && choice.result_error.is_none() {
            eprintln!(
                "sheen: warning: the best target source ({}) predicts the lines around the region to {:.4} \
                 spacings{unconfirmed}, too close to how far it would move the region's lines ({change:.4}) to tell \
                 the defect from its surroundings: the region was left as it is; try --method bilaplacian or a \
                 larger region",
                choice.chosen.name(),
                choice.validation_error
            );
        } else if choice.do_no_harm {
            // The baseline's fill is not tried where the defect reaches the fixed rings it rests on.
            let (baseline, advice) = if choice.baseline_struck_by_tail() {
                ("the baseline (which rests on rings the defect reaches) was not tried", "a larger region")
            } else {
                ("neither did the baseline", "--method bilaplacian or a larger region")
            };
            eprintln!(
                "sheen: warning: the result ({:.4} spacings from the targets' lines) did not come close enough to \
                 the targets ({}, error {error:.4}, change {change:.4}) to be better than the region as it is, and \
                 {baseline}: the region was left as it is; try {advice}",
                choice.result_error.unwrap_or(f64::NAN),
                choice.chosen.name()
            );
        } else if choice.fell_back_to_baseline && choice.result_uncomparable() {
            eprintln!(
                "sheen: warning: the result draws lines the targets ({}) do not have (only {:.0}% of its and their \
                 nodes have a line of their index in the other): the bi-Laplacian baseline was kept instead",
                choice.chosen.name(),
                100.0 * choice.result_coverage.unwrap_or(0.0)
            );
        } else if choice.fell_back_to_baseline {
            eprintln!(
                "sheen: warning: the result stayed {:.4} spacings from the targets' lines ({}): the bi-Laplacian \
                 baseline ({:.4}) came closer and was kept instead",
                choice.result_error.unwrap_or(f64::NAN),
                choice.chosen.name(),
                choice.baseline_error.unwrap_or(f64::NAN)
            );
        }
    }
    if let Some(refusal) = &outcome.report.free_border_refused {
        let used = match outcome.report.target_choice.as_ref() {
            Some(c) if outcome.report.params.target_source != TargetSource::Baseline => c.chosen.name(),
            _ => "the bi-Laplacian baseline".to_string(),
        };
        match (&refusal.choice, refusal.next_band_error) {
            (Some(c), Some(next)) => {
                let written = if outcome.report.left_as_is() {
                    "the region was left as it is".to_string()
                } else {
                    format!(
                        "with the region's outer two rings kept fixed, as without --free-border, {used} could: that \
                         result was written ({} of the {} vertices --free-border frees moved)",
                        outcome.report.movable_vertices, refusal.movable_vertices
                    )
                };
                eprintln!(
                    "sheen: with --free-border the best source ({}) predicts the band past the rings it frees to \
                     {:.4} spacings but the band next to the region to {next:.4}, and with the larger error its \
                     result could not be shown to improve the region: {written}",
                    c.chosen.name(),
                    c.expected_error()
                );
            }
            (choice, _) => {
                let free = match choice {
                    Some(c) => format!(
                        "its best source ({}, error {:.4}) could not be shown to improve the region",
                        c.chosen.name(),
                        c.expected_error()
                    ),
                    None => "nothing around the region could check a source on".to_string(),
                };
                eprintln!(
                    "sheen: with --free-border {free} on the band past the rings it frees; with the region's outer \
                     two rings kept fixed, as without --free-border, {used} could, on the band next to the region: \
                     that result was written ({} of the {} vertices --free-border frees moved)",
                    outcome.report.movable_vertices, refusal.movable_vertices
                );
            }
        }
    }
    for warning in untargeted_warnings(&outcome.report.runs_without_target, args.report.is_some()) {
        eprintln!("{warning}");
    }
    // The topology and normals are not needed for saving: let them go before the save's own buffers exist.
    let mut faired = surface.into_mesh();
    faired.set_positions(outcome.positions).map_err(|e| CliError(e.to_string()))?;
    let report_bytes = match &args.report {
        Some(path) => {
            Some((path.clone(), serde_json::to_vec_pretty(&outcome.report).map_err(|e| CliError(e.to_string()))?))
        }
        None => None,
    };
    // The mesh (with any glTF buffer) and the report land together or not at all.
    let mut save = loaded.prepare_save(&faired, &args.out, SaveOptions::default())?;
    if let Some((path, bytes)) = report_bytes {
        save.files.push(OutputFile { path, bytes });
    }
    let mesh_inputs = loaded.input_files();
    inputs.extend(mesh_inputs.iter().map(PathBuf::as_path));
    write_outputs(&save.files, &inputs)?;
    for w in &save.warnings {
        eprintln!("sheen: warning: {}: {w}", args.out.display());
    }
    let r = &outcome.report;
    if r.reversed_faces > 0 {
        eprintln!(
            "sheen: warning: {} faces of the result face against the input's orientation (where the input was \
             folded over there, that is the fold undone; elsewhere a fold the fairing made: try a larger region)",
            r.reversed_faces
        );
    }
    if let Some(reason) = &r.start_over_budget {
        eprintln!(
            "sheen: warning: the highlight iterations could not start from the baseline's fill, which undoes the \
             input's folds: {reason}; that fill was judged as the result"
        );
    } else if !r.converged {
        eprintln!(
            "sheen: warning: not converged after {} iterations (max|x|/ē = {:.3e} > ε = {}); result written",
            params.max_iterations,
            r.iterations.last().map(|f| f.max_step).unwrap_or(0.0),
            params.epsilon
        );
    }
    eprintln!(
        "sheen: {} of {} region vertices movable, {} crossing runs ({} without target), {} iterations, {:.3} s -> {}",
        r.movable_vertices,
        r.region_vertices,
        r.crossing_runs,
        r.runs_without_target.len(),
        r.iterations.len().saturating_sub(1),
        r.times.total,
        args.out.display()
    );
    Ok(())
}

/// At most this many runs without a target are named one by one; the rest are counted.
const NAMED_UNTARGETED_RUNS: usize = 8;

/// The warnings for the runs left without a target: one per run where there are few, otherwise the first
/// few and a count per light and reason. A scanned or noisy part can break its lines into thousands of
/// fragments that end inside the region (24,379 on the real bunny-large case), and a warning per fragment
/// buries every other message.
fn untargeted_warnings(runs: &[crate::core::fairing::UntargetedRunReport], with_report: bool) -> Vec<String> {
    let mut out: Vec<String> = runs
        .iter()
        .take(NAMED_UNTARGETED_RUNS)
        .map(|r| {
            format!("sheen: warning: light {} line m={} has no target inside the region ({})", r.light, r.m, r.reason)
        })
        .collect();
    if runs.len() <= NAMED_UNTARGETED_RUNS {
        return out;
    }
    let mut groups: std::collections::BTreeMap<(usize, &str), (usize, i64, i64)> = Default::default();
    for r in &runs[NAMED_UNTARGETED_RUNS..] {
        let g = groups.entry((r.light, r.reason.as_str())).or_insert((0, r.m, r.m));
        *g = (g.0 + 1, g.1.min(r.m), g.2.max(r.m));
    }
    for ((light, reason), (count, low, high)) in groups {
        out.push(format!(
            "sheen: warning: light {light}: {count} more lines (m={low}..{high}) have no target inside the region ({reason})"
        ));
    }
    if !with_report {
        out.push("sheen: every run without a target is listed in the --report file".to_string());
    }
    out
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::core::fairing::UntargetedRunReport;

    fn run(light: usize, m: i64, reason: &str) -> UntargetedRunReport {
        UntargetedRunReport { light, m, inside_nodes: 2, reason: reason.to_string() }
    }

    /// Regression (session 18): `sheen fair` on the real bunny-large case printed 24,379 warning lines, one
    /// per line fragment ending inside the region. A few runs are still named one by one; many are named up
    /// to a handful and counted per light and reason, and the count adds up.
    #[test]
    fn many_runs_without_target_are_counted_not_listed() {
        let few: Vec<_> = (0..3).map(|m| run(0, m, "line ends inside the region")).collect();
        assert_eq!(untargeted_warnings(&few, false).len(), 3);
        let mut many: Vec<_> = (-500..20_000).map(|m| run(0, m, "line ends inside the region")).collect();
        many.extend((0..40).map(|m| run(1, m, "closed loop")));
        let lines = untargeted_warnings(&many, false);
        assert_eq!(lines.len(), NAMED_UNTARGETED_RUNS + 3, "{lines:#?}");
        let counted = lines.iter().filter_map(|l| l.split(": ").nth(3)?.split(' ').next()?.parse::<usize>().ok());
        assert_eq!(counted.sum::<usize>() + NAMED_UNTARGETED_RUNS, many.len());
        assert!(lines[NAMED_UNTARGETED_RUNS].contains("m=-492..19999"), "{}", lines[NAMED_UNTARGETED_RUNS]);
        assert!(lines.last().is_some_and(|l| l.contains("--report")));
        assert!(!untargeted_warnings(&many, true).iter().any(|l| l.contains("--report")));
    }
}
