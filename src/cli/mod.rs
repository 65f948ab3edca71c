//! The headless `sheen` subcommands: argument parsing and thin wrappers over [`crate::core`].

mod bench;
mod bench_study;
pub use bench::{case_from_dir, run_case};
mod fair;
mod info;
mod inspect;
mod lines;

use std::path::{Path, PathBuf};

use clap::{Parser, Subcommand};

use crate::core::io::{self, LoadOptions, LoadedMesh};
use crate::core::light::LightArray;

/// Inspect and repair the surface quality of triangle meshes with highlight lines.
#[derive(Debug, Parser)]
#[command(name = "sheen", version, about, long_about = None)]
pub struct Cli {
    /// What to do; without one, the desktop app opens on the embedded demo.
    #[command(subcommand)]
    pub command: Option<Command>,
}

/// The subcommands.
#[derive(Debug, Subcommand)]
pub enum Command {
    /// Print vertex/triangle counts, boundary and non-manifold edges, bounding box and mean edge length.
    Info(info::InfoArgs),
    /// Benchmarks that are not timings: `sheen bench quality` scores fairing against known ground truth.
    Bench(bench::BenchArgs),
    /// Fair a region: highlight lines follow their targets (or the bi-Laplacian baseline), then save the mesh.
    Fair(fair::FairArgs),
    /// Compute the highlight line model of a mesh for a light array and write it as JSON, OBJ or SVG.
    Lines(lines::LinesArgs),
    /// Find irregular highlight lines: list the worst spots and suggest a region around the worst.
    Inspect(inspect::InspectArgs),
    /// Open the desktop app on a mesh (without MESH: on the embedded demo).
    View(ViewArgs),
}

/// Arguments of `sheen view`.
#[derive(Debug, clap::Args)]
pub struct ViewArgs {
    /// The mesh to open (.obj, .gltf, .glb, .stl, .ply, .off).
    pub mesh: Option<PathBuf>,
}

/// A failure of a subcommand: printed as one line, exit code 1.
#[derive(Debug, thiserror::Error)]
#[error("{0}")]
pub struct CliError(pub String);

impl From<io::IoError> for CliError {
    fn from(e: io::IoError) -> Self {
        Self(e.to_string())
    }
}

/// Runs a parsed command line; `Ok` means exit code 0.
pub fn run(cli: Cli) -> Result<(), CliError> {
    match cli.command {
        Some(Command::Bench(args)) => bench::run(args),
        Some(Command::Fair(args)) => fair::run(args),
        Some(Command::Info(args)) => info::run(args),
        Some(Command::Lines(args)) => lines::run(args),
        Some(Command::Inspect(args)) => inspect::run(args),
        Some(Command::View(_)) | None => {
            Err(CliError("the desktop app is started by the executable, not by run()".into()))
        }
    }
}

/// Loads a mesh and prints its load warnings to stderr.
pub(crate) fn load_mesh(path: &Path, weld: Option<f64>) -> Result<LoadedMesh, CliError> {
    let loaded = io::load(path, LoadOptions { weld_tolerance: weld })?;
    for w in &loaded.warnings {
        eprintln!("sheen: warning: {}: {w}", path.display());
    }
    Ok(loaded)
}

/// Reads and validates a `LIGHT.json`.
pub(crate) fn load_light(path: &Path) -> Result<LightArray, CliError> {
    let text = std::fs::read_to_string(path).map_err(|e| CliError(format!("{}: {e}", path.display())))?;
    LightArray::from_json(&text).map_err(|e| CliError(format!("{}: {e}", path.display())))
}

/// Checks, before any work, every path a command will write: each folder exists and is writable, no output
/// is a folder, another output or one of `inputs` (however it is spelled: links, `./`, hard links and bind
/// mounts are resolved).
pub(crate) fn check_outputs(outputs: &[&Path], inputs: &[&Path]) -> Result<(), CliError> {
    io::check_output_paths(outputs, inputs).map_err(CliError::from)
}

/// Writes a command's files all or nothing, after checking them against `inputs` once more (a glTF save
/// adds a buffer file whose name is known only now).
pub(crate) fn write_outputs(files: &[io::OutputFile], inputs: &[&Path]) -> Result<(), CliError> {
    let paths: Vec<&Path> = files.iter().map(|f| f.path.as_path()).collect();
    io::check_output_paths(&paths, inputs)?;
    io::write_files_atomically(files)?;
    Ok(())
}
