//! `sheen info MESH`.

use std::path::PathBuf;

use clap::Args;

use super::{load_mesh, CliError};
use crate::core::surface::Surface;

/// Arguments of `sheen info`.
#[derive(Debug, Args)]
pub struct InfoArgs {
    /// The mesh file (.obj, .gltf, .glb, .stl, .ply, .off).
    pub mesh: PathBuf,
    /// Merge vertices closer than this distance first (for CAD exports with cracked seams).
    #[arg(long, value_name = "EPS")]
    pub weld: Option<f64>,
    /// Print the figures as one JSON object instead of text.
    #[arg(long)]
    pub json: bool,
}

/// Prints the mesh statistics.
pub fn run(args: InfoArgs) -> Result<(), CliError> {
    let loaded = load_mesh(&args.mesh, args.weld)?;
    let format = loaded.format;
    let surface = Surface::new(loaded.into_mesh());
    let topo = surface.topology();
    let (lo, hi) = surface.mesh().bounding_box();
    let mean = surface.mean_edge_length();
    if args.json {
        let doc = serde_json::json!({
            "file": args.mesh.display().to_string(),
            "format": format.name(),
            "vertices": surface.mesh().vertex_count(),
            "triangles": surface.mesh().triangle_count(),
            "edges": topo.edges().len(),
            "boundary_edges": topo.boundary_edge_count(),
            "non_manifold_edges": topo.non_manifold_edges().len(),
            "bounding_box": {"min": lo.to_array(), "max": hi.to_array()},
            "mean_edge_length": mean,
        });
        println!("{doc}");
    } else {
        println!("file: {}", args.mesh.display());
        println!("format: {}", format.name());
        println!("vertices: {}", surface.mesh().vertex_count());
        println!("triangles: {}", surface.mesh().triangle_count());
        println!("edges: {}", topo.edges().len());
        println!("boundary edges: {}", topo.boundary_edge_count());
        println!("non-manifold edges: {}", topo.non_manifold_edges().len());
        println!("bounding box min: {} {} {}", lo.x, lo.y, lo.z);
        println!("bounding box max: {} {} {}", hi.x, hi.y, hi.z);
        println!("mean edge length: {mean}");
    }
    Ok(())
}
