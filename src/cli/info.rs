//! `sheen info MESH`.

use std::path::PathBuf;

use clap::Args;

use super::{check_outputs, load_mesh, write_outputs, CliError};
use crate::core::curvature::{curvature_to_ply, vertex_curvatures};
use crate::core::health::mesh_health;
use crate::core::io::OutputFile;
use crate::core::mesh::surface::Surface;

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
    /// Also write the mesh with its per-vertex curvatures as an ASCII PLY: float properties `mean`,
    /// `gaussian`, `k1` and `k2` (1/length, signed against the vertex normal, k1 ≥ k2).
    #[arg(long, value_name = "OUT.ply")]
    pub curvature: Option<PathBuf>,
}

/// Prints the mesh statistics.
pub fn run(args: InfoArgs) -> Result<(), CliError> {
    if let Some(out) = &args.curvature {
        if !out.extension().and_then(|e| e.to_str()).is_some_and(|e| e.eq_ignore_ascii_case("ply")) {
            return Err(CliError(format!("{}: --curvature writes a .ply file", out.display())));
        }
        check_outputs(&[out.as_path()], &[args.mesh.as_path()])?;
    }
    let loaded = load_mesh(&args.mesh, args.weld)?;
    let format = loaded.format;
    let surface = Surface::new(loaded.into_mesh());
    let topo = surface.topology();
    let (lo, hi) = surface.mesh().bounding_box();
    let mean = surface.mean_edge_length();
    let health = mesh_health(surface.mesh(), topo);
    if let Some(out) = &args.curvature {
        let mesh = surface.mesh();
        let curvature = vertex_curvatures(mesh.positions(), mesh.triangles(), topo, surface.normals());
        let bytes = curvature_to_ply(mesh.positions(), mesh.triangles(), &curvature);
        write_outputs(&[OutputFile { path: out.clone(), bytes }], &[args.mesh.as_path()])?;
    }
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
            "duplicate_faces": health.duplicate_faces,
            "misoriented_edges": health.misoriented_edges,
            "orientation_patches": health.orientation_patches,
            "components": health.components,
            "seam_vertices": health.seam_vertices,
            "proposed_weld_tolerance": health.proposed_weld_tolerance,
            "degenerate_triangles": health.degenerate_triangles,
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
        println!("duplicate faces: {}", health.duplicate_faces);
        println!("misoriented edges: {}", health.misoriented_edges);
        println!("orientation patches: {} (in {} connected pieces)", health.orientation_patches, health.components);
        println!("seam vertices: {} (within {:e})", health.seam_vertices, health.proposed_weld_tolerance);
        println!("degenerate triangles: {}", health.degenerate_triangles);
    }
    if let Some(out) = &args.curvature {
        eprintln!("sheen: curvature -> {}", out.display());
    }
    Ok(())
}
