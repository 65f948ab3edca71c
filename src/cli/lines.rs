//! `sheen lines MESH --light LIGHT.json --out OUT`.

use std::path::PathBuf;

use clap::Args;

use super::{check_outputs, load_light, load_mesh, write_outputs, CliError};
use crate::core::highlight::export;
use crate::core::io::OutputFile;
use crate::core::mesh::surface::Surface;

/// Arguments of `sheen lines`.
#[derive(Debug, Args)]
pub struct LinesArgs {
    /// The mesh file (.obj, .gltf, .glb, .stl, .ply, .off).
    pub mesh: PathBuf,
    /// The light array: {"origin":[x,y,z],"plane_normal":[x,y,z],"direction":[x,y,z],"spacing":s,"count":n}.
    #[arg(long, value_name = "LIGHT.json")]
    pub light: PathBuf,
    /// Output file; its extension picks the format: .json (nodes and polylines), .obj (`l` polylines) or .svg.
    #[arg(long, value_name = "OUT")]
    pub out: PathBuf,
    /// Merge vertices closer than this distance first (for CAD exports with cracked seams).
    #[arg(long, value_name = "EPS")]
    pub weld: Option<f64>,
    /// Leave out the nodes where the surface grazes the light plane: where the unit normal interpolated at
    /// the node has |N·Z| < sin(DEG). Lines are split there. Off by default (every node is written).
    #[arg(long, value_name = "DEG")]
    pub grazing: Option<f64>,
}

/// The output encodings of `sheen lines`.
enum LinesFormat {
    Json,
    Obj,
    Svg,
}

/// Computes the highlight line model and writes it.
pub fn run(args: LinesArgs) -> Result<(), CliError> {
    let ext = args.out.extension().and_then(|e| e.to_str()).map(str::to_ascii_lowercase);
    let format = match ext.as_deref() {
        Some("json") => LinesFormat::Json,
        Some("obj") => LinesFormat::Obj,
        Some("svg") => LinesFormat::Svg,
        _ => {
            return Err(CliError(format!(
                "{}: unknown output format (expected .json, .obj or .svg)",
                args.out.display()
            )))
        }
    };
    let inputs = [args.mesh.as_path(), args.light.as_path()];
    check_outputs(&[args.out.as_path()], &inputs)?;
    let mut light = load_light(&args.light)?;
    if let Some(degrees) = args.grazing {
        light = light.with_grazing(degrees).map_err(|e| CliError(format!("--grazing: {e}")))?;
    }
    let mut loaded = load_mesh(&args.mesh, args.weld)?;
    let source_of_vertex = std::mem::take(&mut loaded.source_of_vertex);
    let surface = Surface::new(loaded.into_mesh());
    let model = surface.highlight_lines(&light).map_err(|e| CliError(format!("{}: {e}", args.mesh.display())))?;
    if model.nodes.is_empty() {
        eprintln!(
            "sheen: warning: {}: no highlight lines: the light sources' image misses the mesh or the light plane \
             is perpendicular to the surface everywhere",
            args.mesh.display()
        );
    }
    // Only the JSON needs the connectivity, and none needs the positions or normals any more.
    let topology = surface.into_topology();
    let bytes = match format {
        LinesFormat::Json => export::model_to_json(&model, &topology, &source_of_vertex),
        LinesFormat::Obj => export::model_to_obj(&model),
        LinesFormat::Svg => export::model_to_svg(&model, &light),
    };
    write_outputs(&[OutputFile { path: args.out.clone(), bytes }], &inputs)?;
    if let Some(degrees) = args.grazing {
        eprintln!("sheen: the grazing cut-off ({degrees}°) left out {} nodes", model.grazing_left_out);
    }
    eprintln!(
        "sheen: {} nodes, {} segments, {} polylines -> {}",
        model.nodes.len(),
        model.segments.len(),
        model.polylines.len(),
        args.out.display()
    );
    Ok(())
}
