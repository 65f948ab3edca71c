//! `sheen inspect MESH --light LIGHT.json [--threshold T] [--out SPOTS.json] [--suggest REGION.json]`: the
//! irregularity finder, headless, for checking a revised mesh in batch.

use std::path::{Path, PathBuf};

use clap::Args;

use super::{check_outputs, load_light, load_mesh, write_outputs, CliError};
use crate::core::fairing::GRAZING_FALLBACK_DEGREES;
use crate::core::highlight::HighlightModel;
use crate::core::io::OutputFile;
use crate::core::irregularity::{
    default_features, feature_mask, find_spots, score_lines_with, suggest_region, threshold_above_zigzag, touching,
    widen_with_crossing_arrays, LineScores, Spot, DEFAULT_THRESHOLD,
};
use crate::core::mesh::surface::Surface;

/// Most spots reported.
const MAX_SPOTS: usize = 50;

/// Arguments of `sheen inspect`.
#[derive(Debug, Args)]
pub struct InspectArgs {
    /// The mesh file (.obj, .gltf, .glb, .stl, .ply, .off).
    pub mesh: PathBuf,
    /// A light array (repeat for crossed arrays).
    #[arg(long, value_name = "LIGHT.json", required = true)]
    pub light: Vec<PathBuf>,
    /// Spots scoring at least this are reported (the score is the wobble of a line in line spacings). Default:
    /// 0.1, or the mesh's own zigzag (its tessellation wiggle, printed) where that is larger.
    #[arg(long, value_name = "T")]
    pub threshold: Option<f64>,
    /// Write the spots as JSON here.
    #[arg(long, value_name = "SPOTS.json")]
    pub out: Option<PathBuf>,
    /// Write the suggested region around the worst spot here, as REGION.json for `sheen fair --region`.
    #[arg(long, value_name = "REGION.json")]
    pub suggest: Option<PathBuf>,
    /// Merge vertices closer than this distance first (for CAD exports with cracked seams).
    #[arg(long, value_name = "EPS")]
    pub weld: Option<f64>,
    /// Leave out the lines' nodes where the surface grazes the light plane (|N·Z| < sin(DEG)), as
    /// `sheen lines --grazing` does, so that the clutter near a silhouette is not scored. Off by default.
    #[arg(long, value_name = "DEG")]
    pub grazing: Option<f64>,
    /// Treat edges sharper than this dihedral angle, and the mesh boundary, as design features: the lines
    /// are not scored within a few rings of them, so a line turning at a crease is not a wobble. Off by
    /// default (on the real-mesh benchmark's tune half it hid more dents than creases).
    #[arg(long, value_name = "DEG")]
    pub feature_angle: Option<f64>,
}

/// One spot in `SPOTS.json`.
#[derive(Debug, serde::Serialize)]
struct SpotJson {
    score: f64,
    center: [f64; 3],
    peak: [f64; 3],
    radius: f64,
    spacing: f64,
    light: usize,
    m: i64,
    vertices: usize,
}

/// `SPOTS.json`.
#[derive(Debug, serde::Serialize)]
struct SpotsJson {
    threshold: f64,
    max_score: f64,
    /// The mesh's own zigzag, in the score's unit (`LineScores::tessellation_wiggle`, the largest over the
    /// arrays): a mesh-quality figure, smoothed away before scoring.
    tessellation_wiggle: f64,
    spots: Vec<SpotJson>,
}

/// Scores the lines, prints the worst spots, and writes what was asked for.
pub fn run(args: InspectArgs) -> Result<(), CliError> {
    if let Some(t) = args.threshold.filter(|t| !(t.is_finite() && *t > 0.0)) {
        return Err(CliError(format!("--threshold must be a positive number, not {t}")));
    }
    let inputs: Vec<&Path> = std::iter::once(&args.mesh).chain(&args.light).map(PathBuf::as_path).collect();
    let outputs: Vec<&Path> = args.out.iter().chain(&args.suggest).map(PathBuf::as_path).collect();
    check_outputs(&outputs, &inputs)?;
    let mut lights = args.light.iter().map(|p| load_light(p)).collect::<Result<Vec<_>, _>>()?;
    if let Some(degrees) = args.grazing {
        for light in &mut lights {
            *light = light.with_grazing(degrees).map_err(|e| CliError(format!("--grazing: {e}")))?;
        }
    }
    let mut loaded = load_mesh(&args.mesh, args.weld)?;
    let source_of_vertex = std::mem::take(&mut loaded.source_of_vertex);
    let surface = Surface::new(loaded.into_mesh());
    let mesh = surface.mesh();
    let features = match args.feature_angle {
        Some(degrees) if degrees.is_finite() && degrees > 0.0 => {
            feature_mask(mesh, surface.topology(), degrees, crate::core::irregularity::FEATURE_RINGS)
        }
        Some(degrees) => {
            return Err(CliError(format!("--feature-angle must be a positive number of degrees, not {degrees}")))
        }
        None => default_features(&surface),
    };
    let mut scored: Vec<(HighlightModel, LineScores)> = Vec::new();
    // Without --grazing, lines the node budget cannot hold (a light grazing the part somewhere) are drawn
    // with the least cut-off that fits, as the fairing draws them.
    let fallback: &[f64] = if args.grazing.is_none() { &GRAZING_FALLBACK_DEGREES } else { &[] };
    for (path, light) in args.light.iter().zip(lights.iter_mut()) {
        let (model, drawn) = surface
            .highlight_lines_within_budget(light, fallback)
            .map_err(|e| CliError(format!("{} with {}: {e}", args.mesh.display(), path.display())))?;
        if drawn.grazing_degrees() > light.grazing_degrees() {
            eprintln!(
                "sheen: note: {}: its lines exceed the node budget without a cut-off; drawn with a {:.0}° grazing \
                 cut-off (--grazing sets one)",
                path.display(),
                drawn.grazing_degrees()
            );
        }
        // The suggestion's crossing arrays take their cut-off from these.
        *light = drawn;
        let scores = score_lines_with(mesh.positions(), surface.topology(), surface.normals(), &model, &features);
        scored.push((model, scores));
    }
    let pairs: Vec<(&HighlightModel, &LineScores)> = scored.iter().map(|(m, s)| (m, s)).collect();
    let wiggle = threshold_above_zigzag(0.0, scored.iter().map(|(_, s)| s));
    let threshold =
        args.threshold.unwrap_or_else(|| threshold_above_zigzag(DEFAULT_THRESHOLD, scored.iter().map(|(_, s)| s)));
    if args.threshold.is_none() && threshold > DEFAULT_THRESHOLD {
        eprintln!(
            "sheen: warning: the triangles put a zigzag of {wiggle:.3} into the lines (tessellation wiggle, above \
             the default threshold {DEFAULT_THRESHOLD}): spots are listed from {threshold:.3}, a finer mesh would \
             show wobble below that (--threshold sets it by hand)"
        );
    }
    let spots = find_spots(surface.topology(), &pairs, threshold, MAX_SPOTS);
    let max_score = scored.iter().map(|(_, s)| s.max_score()).fold(0.0, f64::max);
    if scored.iter().all(|(m, _)| m.polylines.is_empty()) {
        eprintln!("sheen: warning: {}: no highlight lines to judge with these light arrays", args.mesh.display());
    }
    if spots.is_empty() {
        println!("no spot scores {threshold} or more (worst {max_score:.4})");
    }
    for (i, s) in spots.iter().enumerate() {
        let c = s.center_world;
        println!(
            "{:3}. score {:.4} at ({:.6}, {:.6}, {:.6}) radius {:.6} (light {}, line {})",
            i + 1,
            s.score,
            c.x,
            c.y,
            c.z,
            s.radius,
            s.light,
            s.m
        );
    }
    let mut files = Vec::new();
    if let Some(out) = &args.out {
        let json = SpotsJson {
            threshold,
            max_score,
            tessellation_wiggle: wiggle,
            spots: spots
                .iter()
                .map(|s| SpotJson {
                    score: s.score,
                    center: s.center_world.to_array(),
                    peak: s.peak_world.to_array(),
                    radius: s.radius,
                    spacing: s.spacing,
                    light: s.light,
                    m: s.m,
                    vertices: s.vertices.len(),
                })
                .collect(),
        };
        let bytes = serde_json::to_vec_pretty(&json).map_err(|e| CliError(e.to_string()))?;
        files.push(OutputFile { path: out.clone(), bytes });
    }
    if let Some(path) = &args.suggest {
        // The worst spot above the threshold with those touching it, else the worst of all.
        let group: Vec<Spot> = if spots.is_empty() {
            find_spots(surface.topology(), &pairs, 0.0, 1)
        } else {
            touching(&spots, 0, mesh.positions())
        };
        if group.is_empty() {
            return Err(CliError(format!(
                "{}: no highlight line long enough to suggest a region",
                args.mesh.display()
            )));
        }
        let group = widen_with_crossing_arrays(&surface, &lights, group, threshold, &features);
        let suggestion = suggest_region(mesh.positions(), surface.topology(), &group)
            .map_err(|e| CliError(format!("{}: {e}", args.mesh.display())))?;
        if suggestion.uncovered > 0 {
            eprintln!(
                "sheen: warning: {} vertices under the spot lie on or next to the mesh boundary and stay fixed",
                suggestion.uncovered
            );
        }
        let bytes = serde_json::to_vec(&suggestion.region.to_description(&source_of_vertex))
            .map_err(|e| CliError(e.to_string()))?;
        eprintln!(
            "sheen: suggested region: {} vertices, {} movable -> {}",
            suggestion.region.len(),
            suggestion.movable,
            path.display()
        );
        files.push(OutputFile { path: path.clone(), bytes });
    }
    write_outputs(&files, &inputs)?;
    Ok(())
}
