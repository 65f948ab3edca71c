//! `sheen bench quality`: the fairing quality benchmark on defects with known ground truth.

use std::path::PathBuf;
use std::sync::atomic::AtomicBool;

use clap::{Args, Subcommand};
use glam::DVec3;

use super::{fair::load_region, load_light, load_mesh, CliError};
use crate::core::fairing::quality::{line_deviation, Deviation};
use crate::core::fairing::region::movable_vertices;
use crate::core::fairing::GRAZING_FALLBACK_DEGREES;
use crate::core::fairing::{fair, Border, FairingParams, Method, Region};
use crate::core::highlight::{HighlightError, HighlightModel, NodeSite};
use crate::core::io::{write_files_atomically, OutputFile};
use crate::core::light::LightArray;
use crate::core::mesh::surface::Surface;
use crate::core::mesh::Mesh;
use crate::core::testing::quality_cases::builtin_cases;
use crate::core::testing::quality_cases::QualityCase;

/// Arguments of `sheen bench`.
#[derive(Debug, Args)]
pub struct BenchArgs {
    /// Which benchmark.
    #[command(subcommand)]
    pub which: BenchKind,
}

/// The benchmarks.
#[derive(Debug, Subcommand)]
pub enum BenchKind {
    /// Fair generated defects and score the highlight lines against the clean surface's.
    Quality(QualityArgs),
    /// Score a mesh faired by any tool against a case's ground truth, as `quality` scores its own results.
    Score(ScoreArgs),
}

/// Arguments of `sheen bench score`.
#[derive(Debug, Args)]
pub struct ScoreArgs {
    /// The case: a directory with clean.obj, dented.obj, region.json and light.json.
    #[arg(long = "case-dir", value_name = "DIR")]
    pub case_dir: PathBuf,
    /// The faired mesh (the dented mesh's vertices and faces, in the same order).
    #[arg(value_name = "FAIRED")]
    pub faired: PathBuf,
}

/// Arguments of `sheen bench quality`.
#[derive(Debug, Args)]
pub struct QualityArgs {
    /// Extra cases written by shared/bench/make_dent.py (directories with clean.obj, dented.obj,
    /// region.json, light.json); several may follow one flag, as a shell glob gives them.
    #[arg(long = "case-dir", value_name = "DIR", num_args = 1..)]
    pub case_dirs: Vec<PathBuf>,
    /// Skip the built-in generated cases.
    #[arg(long)]
    pub no_builtin: bool,
    /// Only run built-in cases whose name contains this text.
    #[arg(long)]
    pub filter: Option<String>,
    /// Weight w1 (default: the app's default).
    #[arg(long = "w-fair")]
    pub w_fair: Option<f64>,
    /// Weight w2 (default: the app's default).
    #[arg(long = "w-diff")]
    pub w_diff: Option<f64>,
    /// Most iterations.
    #[arg(long = "max-iter")]
    pub max_iter: Option<usize>,
    /// Measure node deviations as the paper does (full distance to the target point).
    #[arg(long)]
    pub point_targets: bool,
    /// Use the bi-harmonic fill of the highlight distance field as the target instead of OGH curves per
    /// line.
    #[arg(long, conflicts_with_all = ["point_targets", "ogh_targets", "predicted_targets"])]
    pub field_targets: bool,
    /// Use the OGH curves on every region (the default chooses the source by validation on a hidden band
    /// of rings around the region).
    #[arg(long, conflicts_with_all = ["point_targets", "predicted_targets"])]
    pub ogh_targets: bool,
    /// Use the predicted surface's lines on every region, however far its two predictions spread.
    #[arg(long, conflicts_with = "point_targets")]
    pub predicted_targets: bool,

    /// Use the paper's full curvature vector in f_fair instead of its normal part.
    #[arg(long)]
    pub vector_fair: bool,
    /// Start the highlight iterations from the bi-Laplacian solution.
    #[arg(long)]
    pub from_baseline: bool,
    /// Also write each built-in case as a make_dent.py-style directory (clean.obj, dented.obj, region.json,
    /// light.json) under this folder, for other tools to run on the same input.
    #[arg(long, value_name = "DIR")]
    pub write_cases: Option<PathBuf>,
    /// Also run the highlight method with every region vertex free (`sheen fair --free-border`).
    #[arg(long)]
    pub free_border: bool,
    /// CGAL's fair driver (built by ../shared/anchors/build_cgal.sh): run it on every case too.
    #[arg(long, value_name = "PATH")]
    pub cgal: Option<PathBuf>,
    /// Also score, on every case, each candidate fill's own prediction of the region against the ground
    /// truth, beside its validation error on the hidden band: whether the validation ranks the candidates
    /// as the truth does. Prints that study instead of the table; with `--free-border`, of the free-border
    /// run.
    #[arg(long)]
    pub study_candidates: bool,
}

/// The scores of one case.
#[derive(Debug, Clone)]
pub struct QualityRow {
    /// Case name.
    pub name: String,
    /// Vertex count.
    pub vertices: usize,
    /// Movable vertices.
    pub movable: usize,
    /// Deviation of the defective input's lines (in spacings).
    pub defective: Deviation,
    /// After bi-Laplacian fairing.
    pub bilaplacian: Deviation,
    /// After highlight fairing.
    pub highlight: Deviation,
    /// The defective input on the nodes a fairing can move (their edge or vertex touches a movable
    /// vertex): the rest of the region, two rings wide, stays fixed so that nothing outside it changes.
    pub defective_movable: Deviation,
    /// After bi-Laplacian fairing, on the same nodes.
    pub bilaplacian_movable: Deviation,
    /// After highlight fairing, on the same nodes.
    pub highlight_movable: Deviation,
    /// Iterations of the highlight fairing.
    pub iterations: usize,
    /// The target mode the highlight fairing used.
    pub target_source: crate::core::fairing::TargetSource,
    /// The spread of the surface prediction, where one was made (in spacings).
    pub prediction_spread: Option<f64>,
    /// Seconds of the highlight fairing.
    pub seconds: f64,
    /// Seconds of the bi-Laplacian fairing.
    pub baseline_seconds: f64,
    /// The highlight fairing with every region vertex free ([`Border::Free`]), where asked for.
    pub free_border: Option<Deviation>,
    /// CGAL's `fair` on the same region, where its driver was given.
    pub cgal: Option<Deviation>,
    /// Why CGAL's driver gave no result on this case (it refuses some meshes Sheen loads, such as ones
    /// whose faces its half-edge structure cannot take), where it failed.
    pub cgal_failure: Option<String>,
    /// The ground truth on every movable vertex (method.md §2), the region's outer rings as they are.
    pub oracle: Deviation,
    /// Whether the validation found that no target source could help (the region was left as it is).
    pub do_no_harm: bool,
}

/// Highlight line deviation inside the region from the clean lines, in units of each array's spacing,
/// pooled over the arrays.
///
/// With `movable` given, only nodes whose vertex, or an end of whose edge, is in it count.
pub(super) fn deviation(
    surface: &Surface,
    clean: &Surface,
    region: &Region,
    lights: &[LightArray],
    movable: Option<&[u32]>,
) -> Result<Deviation, CliError> {
    let mut all = Vec::new();
    let reachable = |v: u32| movable.is_none_or(|m| m.binary_search(&v).is_ok());
    for light in lights {
        let (model, reference) = scored_lines(surface, clean, light)?;
        let inside = |site: NodeSite, topo: &crate::core::Topology| match site {
            NodeSite::Vertex(v) => region.contains(v) && reachable(v),
            NodeSite::Edge(e) => {
                let [a, b] = topo.edges()[e as usize];
                region.contains_edge(a, b) && (reachable(a) || reachable(b))
            }
        };
        let d = line_deviation(&model, &reference, inside, surface.topology()).scaled(light.spacing());
        all.push(d);
    }
    let count: usize = all.iter().map(|d| d.count).sum();
    let sq: f64 = all.iter().map(|d| d.rms * d.rms * d.count as f64).sum();
    Ok(Deviation {
        rms: if count > 0 { (sq / count as f64).sqrt() } else { 0.0 },
        max: all.iter().map(|d| d.max).fold(0.0, f64::max),
        count,
    })
}

/// The lines of `light` on `surface` and on `clean`, for a score: where either cannot be drawn within the
/// node budget (the light grazes the part somewhere), both are drawn with the least cut-off of
/// [`GRAZING_FALLBACK_DEGREES`] that draws them, as the fairing draws its lines then.
fn scored_lines(
    surface: &Surface,
    clean: &Surface,
    light: &LightArray,
) -> Result<(HighlightModel, HighlightModel), CliError> {
    let both = |l: &LightArray| Ok::<_, HighlightError>((surface.highlight_lines(l)?, clean.highlight_lines(l)?));
    light
        .within_node_budget(&GRAZING_FALLBACK_DEGREES, both)
        .map(|(lines, _)| lines)
        .map_err(|e| CliError(e.to_string()))
}

/// What to run besides the default and the restricted bi-Laplacian.
#[derive(Debug, Clone, Default)]
pub struct Extras {
    /// Also run the highlight method with [`Border::Free`].
    pub free_border: bool,
    /// CGAL's `fair` driver (`../shared/anchors/cgal_fair`), run on the same region.
    pub cgal: Option<PathBuf>,
}

/// Runs one case with both methods (and the extras).
pub fn run_case(case: &QualityCase, params: &FairingParams) -> Result<QualityRow, CliError> {
    run_case_with(case, params, &Extras::default())
}

/// [`run_case`] with the extra columns.
pub fn run_case_with(case: &QualityCase, params: &FairingParams, extras: &Extras) -> Result<QualityRow, CliError> {
    let clean = Surface::new(case.clean.clone());
    let dented = Surface::new(case.dented.clone());
    let cancel = AtomicBool::new(false);
    let fail = |e: crate::core::fairing::FairingError| CliError(format!("{}: {e}", case.name));
    let hl = fair(&dented, &case.region, &case.lights, params, &mut |_| {}, &cancel).map_err(fail)?;
    let bl_params = FairingParams { method: Method::Bilaplacian, ..*params };
    let bl = fair(&dented, &case.region, &case.lights, &bl_params, &mut |_| {}, &cancel).map_err(fail)?;
    let with = |positions: Vec<DVec3>| -> Result<Surface, CliError> {
        let mut s = dented.clone();
        s.set_positions(positions).map_err(|e| CliError(e.to_string()))?;
        Ok(s)
    };
    let faired = with(hl.positions)?;
    let baseline = with(bl.positions)?;
    let movable = movable_vertices(&case.region, dented.topology()).map_err(|e| CliError(e.to_string()))?;
    let m = Some(movable.as_slice());
    let score = |s: &Surface| deviation(s, &clean, &case.region, &case.lights, None);
    let free_border = if extras.free_border {
        let free = FairingParams { border: Border::Free, ..*params };
        let out = fair(&dented, &case.region, &case.lights, &free, &mut |_| {}, &cancel).map_err(fail)?;
        Some(score(&with(out.positions)?)?)
    } else {
        None
    };
    let (cgal, cgal_failure) = match extras.cgal.as_ref().map(|driver| run_cgal(driver, case)) {
        Some(Ok(positions)) => (Some(score(&with(positions)?)?), None),
        Some(Err(e)) => (None, Some(e.0)),
        None => (None, None),
    };
    let mut oracle_positions = case.dented.positions().to_vec();
    for &v in &movable {
        oracle_positions[v as usize] = case.clean.positions()[v as usize];
    }
    let oracle = score(&with(oracle_positions)?)?;
    Ok(QualityRow {
        name: case.name.clone(),
        vertices: case.dented.vertex_count(),
        movable: hl.report.movable_vertices,
        defective: score(&dented)?,
        bilaplacian: score(&baseline)?,
        highlight: score(&faired)?,
        defective_movable: deviation(&dented, &clean, &case.region, &case.lights, m)?,
        bilaplacian_movable: deviation(&baseline, &clean, &case.region, &case.lights, m)?,
        highlight_movable: deviation(&faired, &clean, &case.region, &case.lights, m)?,
        iterations: hl.report.iterations.len().saturating_sub(1),
        target_source: hl.report.params.target_source,
        prediction_spread: hl.report.prediction.map(|p| p.spread),
        seconds: hl.report.times.total,
        baseline_seconds: bl.report.times.total,
        free_border,
        cgal,
        cgal_failure,
        oracle,
        do_no_harm: hl.report.target_choice.is_some_and(|c| c.do_no_harm) || hl.report.lines_unavailable.is_some(),
    })
}

/// Runs CGAL's `fair` driver (continuity 1) on the case's dented mesh and region; returns its positions.
fn run_cgal(driver: &std::path::Path, case: &QualityCase) -> Result<Vec<DVec3>, CliError> {
    let dir = tempfile_dir()?;
    let input = dir.join("in.obj");
    let output = dir.join("out.obj");
    let region = dir.join("region.txt");
    let io = |e: std::io::Error| CliError(format!("cgal: {e}"));
    std::fs::write(&input, obj_text(&case.dented)).map_err(io)?;
    let list: Vec<String> = case.region.vertices().iter().map(u32::to_string).collect();
    std::fs::write(&region, list.join(" ")).map_err(io)?;
    let status = std::process::Command::new(driver)
        .arg(&input)
        .arg(&output)
        .arg("--vertices")
        .arg(&region)
        .args(["--continuity", "1"])
        .output()
        .map_err(|e| CliError(format!("{}: {e}", driver.display())))?;
    let result = if status.status.success() {
        load_mesh(&output, None).map(|m| m.mesh.positions().to_vec())
    } else {
        Err(CliError(format!(
            "{}: {}: {}",
            case.name,
            driver.display(),
            String::from_utf8_lossy(&status.stderr).trim()
        )))
    };
    let _ = std::fs::remove_dir_all(&dir);
    result
}

/// A fresh private folder under the system's temporary folder.
fn tempfile_dir() -> Result<PathBuf, CliError> {
    static SEQUENCE: std::sync::atomic::AtomicU64 = std::sync::atomic::AtomicU64::new(0);
    let n = SEQUENCE.fetch_add(1, std::sync::atomic::Ordering::Relaxed);
    let dir = std::env::temp_dir().join(format!("sheen-bench-{}-{n}", std::process::id()));
    std::fs::create_dir(&dir).map_err(|e| CliError(format!("{}: {e}", dir.display())))?;
    Ok(dir)
}

/// A mesh as OBJ text with shortest round-trip coordinates.
fn obj_text(m: &Mesh) -> String {
    let mut s = String::new();
    for p in m.positions() {
        s.push_str(&format!("v {:?} {:?} {:?}\n", p.x, p.y, p.z));
    }
    for t in m.triangles() {
        s.push_str(&format!("f {} {} {}\n", t[0] + 1, t[1] + 1, t[2] + 1));
    }
    s
}

/// Writes a case as a `make_dent.py`-style directory: all its files at once (atomically), never through a
/// symbolic link (a link planted where a case folder or file goes is refused or replaced, never followed).
fn write_case(dir: &std::path::Path, case: &QualityCase) -> Result<(), CliError> {
    let io = |e: std::io::Error| CliError(format!("{}: {e}", dir.display()));
    match std::fs::symlink_metadata(dir) {
        Ok(meta) if meta.file_type().is_symlink() => {
            return Err(CliError(format!("{}: is a symbolic link; refusing to write a case through it", dir.display())))
        }
        Ok(meta) if !meta.is_dir() => return Err(CliError(format!("{}: exists and is not a folder", dir.display()))),
        Ok(_) => {}
        Err(_) => std::fs::create_dir_all(dir).map_err(io)?,
    }
    let obj = obj_text;
    let region = serde_json::json!({ "vertices": case.region.vertices() });
    let mut files = vec![
        OutputFile { path: dir.join("clean.obj"), bytes: obj(&case.clean).into_bytes() },
        OutputFile { path: dir.join("dented.obj"), bytes: obj(&case.dented).into_bytes() },
        OutputFile { path: dir.join("region.json"), bytes: region.to_string().into_bytes() },
    ];
    for (k, light) in case.lights.iter().enumerate() {
        let name = if k == 0 { "light.json".to_string() } else { format!("light{}.json", k + 1) };
        let text = serde_json::to_string(&light.to_json()).map_err(|e| CliError(e.to_string()))?;
        files.push(OutputFile { path: dir.join(name), bytes: text.into_bytes() });
    }
    write_files_atomically(&files)?;
    Ok(())
}

/// Loads a `make_dent.py` output directory as a case.
pub fn case_from_dir(dir: &std::path::Path) -> Result<QualityCase, CliError> {
    let clean = load_mesh(&dir.join("clean.obj"), None)?;
    let dented = load_mesh(&dir.join("dented.obj"), None)?;
    let region = load_region(&dir.join("region.json"), &dented)?;
    let light = load_light(&dir.join("light.json"))?;
    // scripts/make_real_cases.py records the split in meta.json; other case folders are "check".
    let split = std::fs::read_to_string(dir.join("meta.json"))
        .ok()
        .and_then(|t| serde_json::from_str::<serde_json::Value>(&t).ok())
        .and_then(|m| m["split"].as_str().map(str::to_string))
        .unwrap_or_else(|| "check".into());
    Ok(QualityCase {
        name: dir.file_name().map(|n| n.to_string_lossy().into_owned()).unwrap_or_else(|| "case".into()),
        clean: clean.mesh,
        dented: dented.mesh,
        region,
        lights: vec![light],
        split,
    })
}

/// Relative precision to which a goal's "at most" is checked (see [`print_half`]).
const GOAL_TOLERANCE: f64 = 1e-6;

/// Whether the ratio `x` is at most `bar` to the scores' precision ([`GOAL_TOLERANCE`], [`GOAL_FLOOR`]).
fn at_most(x: f64, bar: f64) -> bool {
    x <= bar * (1.0 + GOAL_TOLERANCE) + GOAL_FLOOR
}

/// Ratios below this are the same result: rounding in the lines' nodes, not a deviation. On a flat face
/// of a CAD part (a fresh draw's fandisk-face) the free border's fill and CGAL's, equal to 5e-14 in every
/// position, scored 1.1e-11 and 4.3e-12 of the input, and the independent scorer (`hleval.py compare`)
/// put the free border's a hair below CGAL's.
const GOAL_FLOOR: f64 = 1e-9;

/// Prints one half's table; returns whether every goal was met. The goals (issue 13): the default at most
/// the larger of CGAL's ratio and 1.1 × the oracle's (without CGAL: at most the restricted bi-Laplacian),
/// the free border at most CGAL's, both at most the input.
fn print_half(split: &str, rows: &[&Result<QualityRow, (String, String)>], extras: &Extras) -> bool {
    let ratio = |d: &Deviation, r: &QualityRow| if r.defective.rms > 0.0 { d.rms / r.defective.rms } else { 0.0 };
    let opt = |x: Option<f64>| x.map_or_else(|| "—".to_string(), |x| format!("{x:.3}"));
    // A ratio over CGAL's is shown only where CGAL left a measurable deviation.
    let over = |x: f64, c: Option<f64>| c.filter(|&c| c >= 1e-4).map(|c| x / c);
    println!("### {split} half ({} cases)", rows.len());
    println!();
    println!("| case | vertices | movable | defective RMS | default | free border | restricted bi-Laplacian | CGAL | oracle | default / CGAL | free / CGAL | targets | default goal | free goal | time default / bi-Laplacian |");
    println!("|---|---:|---:|---:|---:|---:|---:|---:|---:|---:|---:|---|:---:|:---:|---:|");
    let (mut met_default, mut met_free) = (0, 0);
    let mut free_over_cgal = Vec::new();
    for row in rows {
        let r = match row {
            Ok(r) => r,
            Err((name, e)) => {
                println!("| {name} | error: {} |||||||||||||", e.replace('|', "/"));
                continue;
            }
        };
        let d = ratio(&r.highlight, r);
        let f = r.free_border.as_ref().map(|x| ratio(x, r));
        let c = r.cgal.as_ref().map(|x| ratio(x, r));
        let o = ratio(&r.oracle, r);
        let b = ratio(&r.bilaplacian, r);
        // "At most" holds to the scores' precision: where the free border runs the same bi-Laplacian as
        // CGAL (positions equal to 1e-13), the two ratios differ in the tenth digit and are the same result;
        // and where both are below GOAL_FLOOR, both are exact.
        let goal_default = at_most(d, 1.0) && at_most(d, c.map_or(b, |c| c.max(1.1 * o)));
        let goal_free = f.is_some_and(|f| at_most(f, 1.0) && c.is_none_or(|c| at_most(f, c)));
        met_default += usize::from(goal_default);
        met_free += usize::from(goal_free);
        if let Some(f) = f.and_then(|f| over(f, c)) {
            free_over_cgal.push(f);
        }
        if let Some(e) = &r.cgal_failure {
            eprintln!("sheen: warning: {}: CGAL gave no result: {e}", r.name);
        }
        let targets = if r.do_no_harm {
            "left as it is (do no harm)".to_string()
        } else {
            mode_name(r.target_source).to_string()
        };
        println!(
            "| {} | {} | {} | {:.4} | {d:.3} | {} | {b:.3} | {} | {o:.3} | {} | {} | {targets} | {} | {} | {:.3} s / {:.3} s |",
            r.name,
            r.vertices,
            r.movable,
            r.defective.rms,
            opt(f),
            if r.cgal_failure.is_some() { "failed".to_string() } else { opt(c) },
            opt(over(d, c)),
            opt(f.and_then(|f| over(f, c))),
            if goal_default { "met" } else { "missed" },
            if extras.free_border { if goal_free { "met" } else { "missed" } } else { "—" },
            r.seconds,
            r.baseline_seconds
        );
    }
    println!();
    free_over_cgal.sort_by(f64::total_cmp);
    let median = free_over_cgal.get(free_over_cgal.len() / 2).copied();
    println!(
        "Default goal met on {met_default} of {}; free-border goal met on {met_free} of {}; median free / CGAL: {}.",
        rows.len(),
        rows.len(),
        opt(median)
    );
    println!();
    met_default == rows.len() && (!extras.free_border || met_free == rows.len())
}

/// The name of a target mode in the table.
fn mode_name(mode: crate::core::fairing::TargetSource) -> &'static str {
    use crate::core::fairing::TargetSource;
    match mode {
        TargetSource::Ogh => "OGH",
        TargetSource::Field => "field",
        TargetSource::Predicted => "predicted",
        TargetSource::Auto => "auto",
        TargetSource::Baseline => "baseline",
    }
}

/// Runs the quality benchmark and prints a Markdown table.
pub fn run(args: BenchArgs) -> Result<(), CliError> {
    let q = match args.which {
        BenchKind::Quality(q) => q,
        BenchKind::Score(s) => return super::bench_study::score(&s),
    };
    let defaults = FairingParams::default();
    let params = FairingParams {
        w_fair: q.w_fair.unwrap_or(defaults.w_fair),
        w_diff: q.w_diff.unwrap_or(defaults.w_diff),
        max_iterations: q.max_iter.unwrap_or(defaults.max_iterations),
        start_from_baseline: q.from_baseline,
        fair_mode: if q.vector_fair { crate::core::fairing::FairMode::Vector } else { defaults.fair_mode },
        // The paper's point residual is measured against its OGH curves.
        residual: if q.point_targets { crate::core::fairing::Residual::Point } else { defaults.residual },
        target_source: if q.point_targets {
            crate::core::fairing::TargetSource::Ogh
        } else if q.field_targets {
            crate::core::fairing::TargetSource::Field
        } else if q.predicted_targets {
            crate::core::fairing::TargetSource::Predicted
        } else if q.ogh_targets {
            crate::core::fairing::TargetSource::Ogh
        } else {
            defaults.target_source
        },
        ..defaults
    };
    let mut cases = Vec::new();
    if !q.no_builtin {
        cases.extend(
            builtin_cases()
                .map_err(|e| CliError(e.to_string()))?
                .into_iter()
                .filter(|c| q.filter.as_ref().is_none_or(|f| c.name.contains(f.as_str()))),
        );
    }
    if let Some(root) = &q.write_cases {
        for case in &cases {
            write_case(&root.join(&case.name), case)?;
        }
    }
    for dir in &q.case_dirs {
        cases.push(case_from_dir(dir)?);
    }
    println!(
        "w_fair = {}, w_diff = {}, N_max = {}, ε = {}",
        params.w_fair, params.w_diff, params.max_iterations, params.epsilon
    );
    println!();
    let extras = Extras { free_border: q.free_border, cgal: q.cgal.clone() };
    let mut rows = Vec::with_capacity(cases.len());
    if q.study_candidates {
        // With --free-border the study judges the free-border run instead of the default.
        let studied = if q.free_border { FairingParams { border: Border::Free, ..params } } else { params };
        for case in &cases {
            if let Err(e) = super::bench_study::study_candidates(case, &studied) {
                eprintln!("sheen: warning: {}: {e}", case.name);
            }
        }
        return Ok(());
    }
    for case in &cases {
        // A case that cannot be faired is a row of the table (a missed goal), not the end of the benchmark.
        let row = run_case_with(case, &params, &extras).map_err(|e| (case.name.clone(), e.0));
        rows.push((case.split.clone(), row));
    }
    let mut all_ok = true;
    // The tune half, the check half, then any other split the cases name (a fresh draw), each apart.
    let mut splits: Vec<&str> = vec!["tune", "check"];
    for (split, _) in &rows {
        if !splits.contains(&split.as_str()) {
            splits.push(split);
        }
    }
    for split in splits {
        let half: Vec<&Result<QualityRow, (String, String)>> =
            rows.iter().filter(|(s, _)| s == split).map(|(_, r)| r).collect();
        if half.is_empty() {
            continue;
        }
        all_ok &= print_half(split, &half, &extras);
    }
    println!("Ratios are RMS line deviations over the defective input's, inside the region: each highlight node's distance to the clean surface's line of the same index, in spacings.");
    println!("Default: the defaults (targets chosen by validation, the region's outer two rings fixed). Free border: every region vertex moves, as CGAL's fair frees them. Restricted bi-Laplacian: Sheen's baseline on the default's movable vertices. Oracle: the clean surface on every movable vertex, the outer rings as they are.");
    if !all_ok {
        eprintln!("sheen: warning: a goal was missed on some case (see the table)");
    }
    Ok(())
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn exact_results_on_a_flat_face_tie_with_cgal() {
        // Fresh 16000's fandisk-face: the free border's fill and CGAL's, equal to 5e-14 in every position.
        assert!(at_most(1.1032043383877096e-11, 4.2944094061442416e-12));
        // The same result to the tenth digit.
        assert!(at_most(0.4150000001, 0.415));
        // A real difference is still one.
        assert!(!at_most(0.0010, 0.0009));
        assert!(!at_most(1.0001, 1.0));
        assert!(!at_most(2e-9, 0.0));
    }
}
