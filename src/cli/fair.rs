//! `sheen fair MESH --region REGION.json --light LIGHT.json --out OUT ...`.

use std::io::IsTerminal;
use std::path::{Path, PathBuf};
use std::sync::atomic::AtomicBool;

use clap::{Args, ValueEnum};

use super::{check_not_input, load_light, load_mesh, CliError};
use crate::core::fairing::{fair, FairingParams, Method, Progress, Region};
use crate::core::io::{write_files_atomically, LoadedMesh, OutputFile, SaveOptions};
use crate::core::surface::Surface;

/// The fairing methods, as named on the command line.
#[derive(Debug, Clone, Copy, PartialEq, Eq, ValueEnum)]
pub enum MethodArg {
    /// Highlight line fairing (the paper's method).
    Highlight,
    /// Bi-Laplacian fairing of the movable vertices (the CGAL baseline).
    Bilaplacian,
}

/// Arguments of `sheen fair`.
#[derive(Debug, Args)]
pub struct FairArgs {
    /// The mesh file (.obj, .gltf, .glb, .stl, .ply, .off).
    pub mesh: PathBuf,
    /// The region: {"vertices":[file vertex indices]} or {"sphere":{"center":[x,y,z],"radius":r}}.
    #[arg(long, value_name = "REGION.json")]
    pub region: PathBuf,
    /// A light array (repeat for several, e.g. crossed arrays).
    #[arg(long, value_name = "LIGHT.json")]
    pub light: Vec<PathBuf>,
    /// Output mesh; its extension picks the format (the input's own format keeps everything else intact).
    #[arg(long, value_name = "OUT")]
    pub out: PathBuf,
    /// Fairing method.
    #[arg(long, value_enum, default_value = "highlight")]
    pub method: MethodArg,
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
}

/// Reads REGION.json and maps it onto the loaded mesh.
pub(crate) fn load_region(path: &Path, loaded: &LoadedMesh) -> Result<Region, CliError> {
    let fail = |m: String| CliError(format!("{}: {m}", path.display()));
    let text = std::fs::read_to_string(path).map_err(|e| fail(e.to_string()))?;
    Region::from_json(&text, loaded.mesh.positions(), &loaded.vertex_of_source).map_err(|e| fail(e.to_string()))
}

/// Runs the fairing and writes the mesh (and the report).
pub fn run(args: FairArgs) -> Result<(), CliError> {
    let mut inputs = vec![&args.mesh, &args.region];
    inputs.extend(args.light.iter());
    check_not_input(&args.out, &inputs)?;
    if let Some(report) = &args.report {
        check_not_input(report, &inputs)?;
        if report == &args.out {
            return Err(CliError(format!("{}: the report and the mesh need different files", report.display())));
        }
    }
    let method = match args.method {
        MethodArg::Highlight => Method::Highlight,
        MethodArg::Bilaplacian => Method::Bilaplacian,
    };
    if method == Method::Highlight && args.light.is_empty() {
        return Err(CliError("the highlight method needs --light LIGHT.json".into()));
    }
    let defaults = FairingParams::default();
    let params = FairingParams {
        method,
        w_fair: args.w_fair.unwrap_or(defaults.w_fair),
        w_diff: args.w_diff.unwrap_or(defaults.w_diff),
        max_iterations: args.max_iter.unwrap_or(defaults.max_iterations),
        epsilon: args.epsilon.unwrap_or(defaults.epsilon),
        ..defaults
    };
    let lights = args.light.iter().map(|p| load_light(p)).collect::<Result<Vec<_>, _>>()?;
    let loaded = load_mesh(&args.mesh, args.weld)?;
    let region = load_region(&args.region, &loaded)?;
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
        .map_err(|e| CliError(format!("{}: {e}", args.region.display())))?;
    if let Some(bar) = &bar {
        bar.finish_and_clear();
    }
    if outcome.report.crease_edges > 0 {
        eprintln!(
            "sheen: warning: the region spans a sharp crease ({} edges sharper than {}°); fairing rounds it off",
            outcome.report.crease_edges,
            crate::core::fairing::CREASE_ANGLE_DEGREES
        );
    }
    for r in &outcome.report.runs_without_target {
        eprintln!("sheen: warning: light {} line m={} has no target inside the region ({})", r.light, r.m, r.reason);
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
    for w in loaded.save(&faired, &args.out, SaveOptions::default())? {
        eprintln!("sheen: warning: {}: {w}", args.out.display());
    }
    if let Some((path, bytes)) = report_bytes {
        write_files_atomically(&[OutputFile { path, bytes }])?;
    }
    let r = &outcome.report;
    if !r.converged {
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
