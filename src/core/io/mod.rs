//! Mesh file I/O: loading OBJ, glTF/GLB, STL, PLY and OFF into a [`Mesh`], and saving moved positions back.
//!
//! Loading keeps, next to the mesh, what each format needs to write the file back faithfully: OBJ keeps its
//! text and rewrites only `v` lines; glTF keeps its JSON and buffers and replaces only POSITION (and NORMAL)
//! data; STL, PLY and OFF are written whole. Every file vertex is mapped to the mesh vertex it became
//! (formats that split vertices at seams, STL and glTF, are welded by exact position), so a save writes back
//! exactly the vertices that were read. Saves are atomic and refuse to replace the input unless asked.
//!
//! Every format parser returns a [`FormatError`]: its kind (malformed, unsupported, a bad reference, a
//! refused path, too large, not finite, empty) and the one-line message; [`IoError`] adds the file's path.

mod file_identity;
mod format_error;
mod gltf;
mod json_span;
mod obj;
mod off;
mod outputs;
mod ply;
mod stl;
mod tokens;
pub mod weld;

use std::path::{Path, PathBuf};

use glam::DVec3;

use super::mesh::normals::vertex_normals;
use super::mesh::{Mesh, MeshError};

pub use file_identity::{same_file, FileIdentity};
pub use format_error::FormatError;
pub use outputs::{check_output_paths, write_files_atomically};

/// The mesh file formats Sheen reads and writes.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum FileFormat {
    /// Wavefront OBJ.
    Obj,
    /// glTF 2.0, JSON with external or embedded buffers.
    Gltf,
    /// glTF 2.0 binary container.
    Glb,
    /// STL, ascii or binary.
    Stl,
    /// Stanford PLY, ascii or binary.
    Ply,
    /// Object File Format.
    Off,
}

impl FileFormat {
    /// The format a file name's extension names, case-insensitively; `None` for anything else.
    pub fn from_path(path: &Path) -> Option<Self> {
        let ext = path.extension()?.to_str()?.to_ascii_lowercase();
        Some(match ext.as_str() {
            "obj" => Self::Obj,
            "gltf" => Self::Gltf,
            "glb" => Self::Glb,
            "stl" => Self::Stl,
            "ply" => Self::Ply,
            "off" => Self::Off,
            _ => return None,
        })
    }

    /// Lower-case name, as used in messages.
    pub fn name(self) -> &'static str {
        match self {
            Self::Obj => "OBJ",
            Self::Gltf => "glTF",
            Self::Glb => "GLB",
            Self::Stl => "STL",
            Self::Ply => "PLY",
            Self::Off => "OFF",
        }
    }
}

/// A failure to load or save a mesh file. Its message is one line that names the file and the problem.
#[derive(Debug, thiserror::Error)]
pub enum IoError {
    /// The file could not be read or written at the operating-system level.
    #[error("{}: {source}", path.display())]
    Os {
        /// The file concerned.
        path: PathBuf,
        /// What the operating system said.
        source: std::io::Error,
    },
    /// The file's contents are not a valid mesh in its format.
    #[error("{}: {problem}", path.display())]
    Format {
        /// The file concerned.
        path: PathBuf,
        /// What is wrong with it, and of what kind.
        problem: FormatError,
    },
    /// The mesh cannot be written into the output's format or into the input's layout (an accessor the
    /// faired positions do not fit, an input that changed on disk since it was loaded).
    #[error("{}: {problem}", path.display())]
    Unwritable {
        /// The output concerned.
        path: PathBuf,
        /// Why it cannot be written.
        problem: String,
    },
    /// The request itself cannot be carried out (unknown extension, overwriting the input, ...).
    #[error("{}: {problem}", path.display())]
    Refused {
        /// The file concerned.
        path: PathBuf,
        /// Why it was refused.
        problem: String,
    },
}

/// Choices made when loading.
#[derive(Debug, Clone, Copy, Default)]
pub struct LoadOptions {
    /// Merge vertices closer than this distance (for CAD exports with cracked patch seams); `None` keeps them.
    pub weld_tolerance: Option<f64>,
}

/// Choices made when saving.
#[derive(Debug, Clone, Copy, Default)]
pub struct SaveOptions {
    /// Allow the output to be the very file that was loaded. Off by default so a slip never destroys the input.
    pub allow_overwrite_input: bool,
}

/// A mesh loaded from a file, with the mapping to the file's own vertices and what is needed to save it back.
#[derive(Debug, Clone)]
pub struct LoadedMesh {
    /// The (welded) mesh.
    pub mesh: Mesh,
    /// The file it came from.
    pub path: PathBuf,
    /// The file's format.
    pub format: FileFormat,
    /// For each vertex of the file, in file order, the mesh vertex it became.
    ///
    /// "File vertex" means: OBJ `v` lines in order; PLY/OFF vertex records; STL corners in order of first
    /// appearance after exact welding; glTF the vertices of the loaded triangle primitives concatenated in load
    /// order (default scene, nodes depth-first in document order, primitives in order, a mesh instanced by two
    /// nodes counted twice).
    pub vertex_of_source: Vec<u32>,
    /// For each mesh vertex, the first file vertex that became it; used to name vertices in outputs.
    pub source_of_vertex: Vec<u32>,
    /// Things worth telling the user that did not stop the load (degenerate triangles, isolated vertices, ...).
    pub warnings: Vec<String>,
    backing: Backing,
}

/// Format-specific data kept from loading for a faithful save.
#[derive(Debug, Clone)]
pub(crate) enum Backing {
    Obj(obj::ObjBacking),
    Gltf(gltf::GltfBacking),
    Stl(stl::StlBacking),
    Ply(ply::PlyBacking),
    Off(off::OffBacking),
}

/// What a format parser produces: the file's own vertices and triangles, before welding and validation.
pub(crate) struct RawMesh {
    /// One position per file vertex, in file order (world space for glTF).
    pub positions: Vec<DVec3>,
    /// Triangles in file vertex indices (polygons already triangulated). Triangles with a repeated index are
    /// allowed here; they are dropped with a warning.
    pub triangles: Vec<[u32; 3]>,
    /// Whether file vertices with bit-identical positions must be merged (STL, glTF split vertices at seams).
    pub weld_exact: bool,
    /// Warnings found while parsing.
    pub warnings: Vec<String>,
    /// What the writer needs.
    pub backing: Backing,
}

/// What a writer needs to know about the new state, per file vertex.
pub(crate) struct SaveContext<'a> {
    /// New position of every file vertex (world space).
    pub positions: &'a [DVec3],
    /// Whether each file vertex moved since loading (bitwise comparison); unmoved ones keep their bytes.
    pub moved: &'a [bool],
    /// Area-weighted unit normal of every file vertex on the new mesh (world space; zero where undefined).
    pub normals: &'a [DVec3],
    /// Whether each file vertex's normal changed since loading.
    pub normal_changed: &'a [bool],
}

/// One file a save produces: its final path and its complete contents.
#[derive(Debug, Clone)]
pub struct OutputFile {
    /// Where it goes.
    pub path: PathBuf,
    /// What it contains.
    pub bytes: Vec<u8>,
}

/// What a save will write: its files and its warnings (see [`LoadedMesh::prepare_save`]).
#[derive(Debug, Clone)]
pub struct PreparedSave {
    /// The files, the mesh first.
    pub files: Vec<OutputFile>,
    /// Warnings of the save (for example properties a format conversion had to drop).
    pub warnings: Vec<String>,
}

/// A weld tolerance above this fraction of the mean edge length gets a warning: it no longer closes seams
/// only but collapses the model's own small triangles (a mm/m slip, `--weld 1` on a model in metres).
const WELD_WARNING_RATIO: f64 = 0.25;

/// Largest file Sheen will read into memory (16 GiB); protects against reading a device or a runaway file.
const MAX_FILE_BYTES: u64 = 16 << 30;

/// Loads a mesh file, picking the format from the extension.
pub fn load(path: &Path, options: LoadOptions) -> Result<LoadedMesh, IoError> {
    let format = FileFormat::from_path(path).ok_or_else(|| IoError::Refused {
        path: path.to_path_buf(),
        problem: "unknown mesh format (expected .obj, .gltf, .glb, .stl, .ply or .off)".into(),
    })?;
    let os = |source| IoError::Os { path: path.to_path_buf(), source };
    let meta = std::fs::metadata(path).map_err(os)?;
    if meta.is_dir() {
        return Err(IoError::Refused { path: path.to_path_buf(), problem: "is a directory, not a mesh file".into() });
    }
    if meta.len() > MAX_FILE_BYTES {
        return Err(IoError::Refused { path: path.to_path_buf(), problem: "file is larger than 16 GiB".into() });
    }
    let bytes = std::fs::read(path).map_err(os)?;
    load_bytes(std::borrow::Cow::Owned(bytes), path, format, options)
}

/// Loads a mesh from bytes already in memory; `path` names it in messages and locates external glTF buffers.
pub fn load_from_bytes(
    bytes: &[u8],
    path: &Path,
    format: FileFormat,
    options: LoadOptions,
) -> Result<LoadedMesh, IoError> {
    load_bytes(std::borrow::Cow::Borrowed(bytes), path, format, options)
}

/// [`load_from_bytes`] for borrowed or owned bytes: owned ones become an OBJ's backing as they are (the
/// text kept for the save), borrowed ones are copied there.
fn load_bytes(
    bytes: std::borrow::Cow<'_, [u8]>,
    path: &Path,
    format: FileFormat,
    options: LoadOptions,
) -> Result<LoadedMesh, IoError> {
    let fail = |problem: FormatError| IoError::Format { path: path.to_path_buf(), problem };
    if bytes.is_empty() {
        return Err(fail(FormatError::Empty("file is empty".into())));
    }
    if let Some(eps) = options.weld_tolerance.filter(|eps| !(eps.is_finite() && *eps >= 0.0)) {
        return Err(IoError::Refused {
            path: path.to_path_buf(),
            problem: format!("weld tolerance {eps} must be a finite non-negative number"),
        });
    }
    let raw = match format {
        FileFormat::Obj => obj::parse_owned(bytes.into_owned()),
        FileFormat::Gltf | FileFormat::Glb => gltf::parse(&bytes, path),
        FileFormat::Stl => stl::parse(&bytes),
        FileFormat::Ply => ply::parse(&bytes),
        FileFormat::Off => off::parse(&bytes),
    }
    .map_err(fail)?;
    assemble(raw, path, format, options).map_err(fail)
}

/// Welds, validates and builds the [`LoadedMesh`] from a parser's output.
fn assemble(raw: RawMesh, path: &Path, format: FileFormat, options: LoadOptions) -> Result<LoadedMesh, FormatError> {
    let RawMesh { positions, triangles, weld_exact, mut warnings, backing } = raw;
    if let Some((i, p)) = positions.iter().enumerate().find(|(_, p)| !p.is_finite()) {
        return Err(FormatError::NotFinite(format!(
            "vertex {i} has a non-finite coordinate ({}, {}, {})",
            p.x, p.y, p.z
        )));
    }
    let source_count = positions.len();
    if source_count > u32::MAX as usize {
        return Err(FormatError::TooLarge(format!(
            "{source_count} vertices is more than Sheen's 32-bit indices can address"
        )));
    }
    if let Some((t, &i)) = triangles
        .iter()
        .enumerate()
        .find_map(|(t, tri)| tri.iter().find(|&&i| i as usize >= source_count).map(|i| (t, i)))
    {
        return Err(FormatError::BadReference(format!(
            "triangle {t} refers to vertex {i}, but the file has only {source_count} vertices"
        )));
    }
    if triangles.is_empty() {
        return Err(FormatError::Empty("the file contains no triangles".into()));
    }
    let (lo, hi) =
        positions.iter().fold((DVec3::INFINITY, DVec3::NEG_INFINITY), |(lo, hi), p| (lo.min(*p), hi.max(*p)));
    if crate::core::mesh::robust_distance(lo, hi).is_infinite() {
        return Err(FormatError::NotFinite(format!(
            "the coordinates span from {lo} to {hi}, a distance f64 cannot represent; rescale the model"
        )));
    }
    let mut vertex_of_source: Vec<u32> = (0..source_count as u32).collect();
    if weld_exact {
        vertex_of_source = weld::weld_exact(&positions);
    }
    if let Some(eps) = options.weld_tolerance {
        if let Some(mean) = weld::mean_triangle_edge(&positions, &triangles) {
            if eps > WELD_WARNING_RATIO * mean {
                warnings.push(format!(
                    "the weld tolerance {eps} is {:.2} times the mean edge length ({mean:.3e}): it merges vertices \
                     of the same triangles, not only seams; a seam tolerance is usually well below the edge length",
                    eps / mean
                ));
            }
        }
        vertex_of_source = weld::weld_within(&positions, &vertex_of_source, eps);
    }
    let (mesh_positions, source_of_vertex) = weld::compact(&positions, &mut vertex_of_source);
    let mut mesh_triangles = Vec::with_capacity(triangles.len());
    let mut collapsed = 0usize;
    for tri in &triangles {
        let t = tri.map(|i| vertex_of_source[i as usize]);
        if t[0] == t[1] || t[1] == t[2] || t[0] == t[2] {
            collapsed += 1;
        } else {
            mesh_triangles.push(t);
        }
    }
    if collapsed > 0 {
        warnings.push(format!("{collapsed} triangles with a repeated vertex were skipped"));
    }
    let mesh = Mesh::new(mesh_positions, mesh_triangles).map_err(|e| match e {
        MeshError::NoTriangles if collapsed > 0 && options.weld_tolerance.is_some() => FormatError::Empty(format!(
            "welding within {} merged the corners of every triangle (the tolerance is larger than the \
             triangles; give a smaller --weld)",
            options.weld_tolerance.unwrap_or_default()
        )),
        MeshError::NoTriangles => {
            FormatError::Empty("the file contains no triangles with three distinct vertices".into())
        }
        other => FormatError::Malformed(other.to_string()),
    })?;
    let degenerate = (0..mesh.triangle_count())
        .filter(|&t| {
            let [a, b, c] = mesh.corners(t);
            (b - a).cross(c - a).length_squared() == 0.0
        })
        .count();
    if degenerate > 0 {
        warnings.push(format!("{degenerate} triangles have zero area"));
    }
    let mut used = vec![false; mesh.vertex_count()];
    for tri in mesh.triangles() {
        for &v in tri {
            used[v as usize] = true;
        }
    }
    let isolated = used.iter().filter(|u| !**u).count();
    if isolated > 0 {
        warnings.push(format!("{isolated} vertices belong to no triangle"));
    }
    Ok(LoadedMesh { mesh, path: path.to_path_buf(), format, vertex_of_source, source_of_vertex, warnings, backing })
}

impl LoadedMesh {
    /// Lets go of the file's bytes kept for a byte-preserving save (an OBJ's text, as large as the file)
    /// until the save, which reads the file again and refuses if it changed on disk meanwhile. For
    /// commands that save minutes later at most (`sheen fair`), so a large model's peak memory is lower.
    /// Other formats keep what they kept.
    pub fn release_source_bytes(&mut self) {
        if let Backing::Obj(b) = &mut self.backing {
            b.release_text();
        }
    }

    /// The mesh, with everything kept only for saving dropped (the file's bytes and layout): for commands
    /// that never write the mesh back, so a large file does not stay in memory twice.
    pub fn into_mesh(self) -> Mesh {
        self.mesh
    }

    /// Wraps a generated mesh (the app's demo) as if it had been loaded from the OBJ file `name`, so that it
    /// saves like any OBJ input. Nothing is read from or written to disk.
    pub fn from_generated(mesh: &Mesh, name: &Path) -> Result<LoadedMesh, IoError> {
        let bytes = obj::write_fresh(mesh.positions(), mesh.triangles());
        load_from_bytes(&bytes, name, FileFormat::Obj, LoadOptions::default())
    }

    /// The files this mesh was read from: the mesh file and, for glTF, its external buffers. An output must
    /// never replace any of them (see [`check_output_paths`]).
    pub fn input_files(&self) -> Vec<PathBuf> {
        let mut files = vec![self.path.clone()];
        if let Backing::Gltf(b) = &self.backing {
            files.extend(b.external_files());
        }
        files
    }

    /// Saves `mesh` (this file's mesh with moved vertices, same topology) to `out`, in the format `out`'s
    /// extension names, following the preservation rules of the module documentation.
    ///
    /// Returns the warnings of the save (for example properties a format conversion had to drop).
    pub fn save(&self, mesh: &Mesh, out: &Path, options: SaveOptions) -> Result<Vec<String>, IoError> {
        let prepared = self.prepare_save(mesh, out, options)?;
        write_files_atomically(&prepared.files)?;
        Ok(prepared.warnings)
    }

    /// This file with the vertices of `current` (the mesh as edited, with this file's topology) that lie
    /// within `eps` of each other merged: the open seams of a CAD export closed, as `--weld` does on load,
    /// but on the geometry as it is now. The file's own records stay: a save writes every file vertex the
    /// position of the vertex it merged into, and keeps the file's other bytes as any save does. Returns the
    /// new file mapping, the merged mesh (positions of `current`) and how many triangles collapsed.
    pub fn welded(&self, current: &Mesh, eps: f64) -> Result<(LoadedMesh, Mesh, usize), IoError> {
        let fail = |problem: String| IoError::Refused { path: self.path.clone(), problem };
        if !(eps.is_finite() && eps >= 0.0) {
            return Err(fail(format!("weld tolerance {eps} must be a finite non-negative number")));
        }
        if current.vertex_count() != self.mesh.vertex_count() || current.triangles() != self.mesh.triangles() {
            return Err(fail("the mesh to weld does not have the topology of the loaded file".into()));
        }
        let identity: Vec<u32> = (0..current.vertex_count() as u32).collect();
        let mut map = weld::weld_within(current.positions(), &identity, eps);
        let (merged_current, first_of) = weld::compact(current.positions(), &mut map);
        let merged_loaded: Vec<DVec3> = first_of.iter().map(|&v| self.mesh.positions()[v as usize]).collect();
        let mut triangles = Vec::with_capacity(current.triangle_count());
        for tri in current.triangles() {
            let t = tri.map(|i| map[i as usize]);
            if t[0] != t[1] && t[1] != t[2] && t[0] != t[2] {
                triangles.push(t);
            }
        }
        let collapsed = current.triangle_count() - triangles.len();
        let mesh_error = |e: crate::core::mesh::MeshError| fail(format!("welding leaves no valid mesh: {e}"));
        let loaded = LoadedMesh {
            mesh: Mesh::new(merged_loaded, triangles.clone()).map_err(mesh_error)?,
            path: self.path.clone(),
            format: self.format,
            vertex_of_source: self.vertex_of_source.iter().map(|&v| map[v as usize]).collect(),
            source_of_vertex: first_of.iter().map(|&v| self.source_of_vertex[v as usize]).collect(),
            warnings: Vec::new(),
            backing: self.backing.clone(),
        };
        let merged = Mesh::new(merged_current, triangles).map_err(mesh_error)?;
        Ok((loaded, merged, collapsed))
    }

    /// This file with its triangles replaced by `mesh`'s (the mesh-health fixes: duplicated faces
    /// dropped, orientation made consistent): the mesh is written afresh in the file's format, in memory, and
    /// read back, so that a later save writes that file with the moved positions. What a fresh write does not
    /// carry (an OBJ's normals, texture coordinates, groups and materials, a PLY's extra properties) is
    /// lost, which is why the app says so before the fix. glTF, whose save updates the input's buffers, is
    /// refused.
    pub fn with_mesh_rewritten(&self, mesh: &Mesh) -> Result<LoadedMesh, IoError> {
        let refuse = |problem: String| IoError::Refused { path: self.path.clone(), problem };
        let (positions, triangles) = (mesh.positions(), mesh.triangles());
        let bytes = match &self.backing {
            Backing::Obj(_) => obj::write_fresh(positions, triangles),
            Backing::Stl(b) => stl::write(b.binary, positions, triangles),
            Backing::Ply(_) => ply::write(None, positions, triangles, None),
            Backing::Off(_) => off::write(None, positions, triangles, None),
            Backing::Gltf(_) => {
                return Err(refuse(
                    "changing the triangles of a glTF file is not supported (its save updates the file's own \
                     buffers); export it as OBJ or PLY first"
                        .into(),
                ))
            }
        };
        load_from_bytes(&bytes, &self.path, self.format, LoadOptions::default())
    }

    /// Everything [`LoadedMesh::save`] would write, without writing it: the files (the mesh and, for glTF,
    /// any rewritten buffer next to it), checked against this mesh's own input files. A command that writes
    /// more than the mesh adds its files and writes them all at once with [`write_files_atomically`].
    pub fn prepare_save(&self, mesh: &Mesh, out: &Path, options: SaveOptions) -> Result<PreparedSave, IoError> {
        let refuse = |problem: String| IoError::Refused { path: out.to_path_buf(), problem };
        let format = FileFormat::from_path(out)
            .ok_or_else(|| refuse("unknown output format (expected .obj, .gltf, .glb, .stl, .ply or .off)".into()))?;
        if mesh.vertex_count() != self.mesh.vertex_count() || mesh.triangles() != self.mesh.triangles() {
            return Err(refuse("the mesh to save does not have the topology of the loaded file".into()));
        }
        if !options.allow_overwrite_input && same_file(&self.path, out) {
            return Err(refuse("refusing to overwrite the input file (ask explicitly to replace it)".into()));
        }
        let mut warnings = Vec::new();
        let files = if format == self.format {
            self.write_same_format(mesh, out)
        } else {
            self.write_converted(mesh, format, out, &mut warnings)
        }
        .map_err(|problem| IoError::Unwritable { path: out.to_path_buf(), problem })?;
        // Replacing the input in place may rewrite the input's own files; nothing else may.
        let inputs = self.input_files();
        let protected: Vec<&Path> =
            if options.allow_overwrite_input { Vec::new() } else { inputs.iter().map(PathBuf::as_path).collect() };
        let paths: Vec<&Path> = files.iter().map(|f| f.path.as_path()).collect();
        check_output_paths(&paths, &protected).map_err(|e| match e {
            IoError::Refused { path, problem } if problem.starts_with("refusing to overwrite") => IoError::Refused {
                path,
                problem: "saving would overwrite a file of the input (choose another name)".into(),
            },
            other => other,
        })?;
        Ok(PreparedSave { files, warnings })
    }

    fn write_same_format(&self, mesh: &Mesh, out: &Path) -> Result<Vec<OutputFile>, String> {
        let source_count = self.vertex_of_source.len();
        let old = self.mesh.positions();
        let new = mesh.positions();
        // Only formats that store normals need them (two full-mesh normal arrays are a large part of a save's
        // memory on a big OBJ or STL).
        let wants_normals = matches!(self.backing, Backing::Gltf(_) | Backing::Ply(_) | Backing::Off(_));
        let (old_normals, new_normals) =
            if wants_normals { (vertex_normals(&self.mesh), vertex_normals(mesh)) } else { (Vec::new(), Vec::new()) };
        let mut positions = Vec::with_capacity(source_count);
        let mut moved = Vec::with_capacity(source_count);
        let mut normals = Vec::with_capacity(if wants_normals { source_count } else { 0 });
        let mut normal_changed = Vec::with_capacity(if wants_normals { source_count } else { 0 });
        for &v in &self.vertex_of_source {
            let v = v as usize;
            positions.push(new[v]);
            moved.push(!same_bits(old[v], new[v]));
            if wants_normals {
                normals.push(new_normals[v]);
                normal_changed.push(!same_bits(old_normals[v], new_normals[v]));
            }
        }
        let ctx =
            SaveContext { positions: &positions, moved: &moved, normals: &normals, normal_changed: &normal_changed };
        let single = |bytes: Vec<u8>| vec![OutputFile { path: out.to_path_buf(), bytes }];
        Ok(match &self.backing {
            Backing::Obj(b) => single(obj::write(b, &b.text(&self.path)?, &ctx)),
            Backing::Gltf(b) => gltf::write(b, &ctx, out)?,
            Backing::Stl(b) => single(stl::write(b.binary, &positions, &b.triangles)),
            Backing::Ply(b) => single(ply::write(Some(b), &positions, &[], Some((&normals, &normal_changed)))),
            Backing::Off(b) => single(off::write(Some(b), &positions, &[], Some((&normals, &normal_changed)))),
        })
    }

    fn write_converted(
        &self,
        mesh: &Mesh,
        format: FileFormat,
        out: &Path,
        warnings: &mut Vec<String>,
    ) -> Result<Vec<OutputFile>, String> {
        warnings.push(format!(
            "converting {} to {}: only positions and triangles are written",
            self.format.name(),
            format.name()
        ));
        let positions = mesh.positions();
        let triangles = mesh.triangles();
        let bytes = match format {
            FileFormat::Obj => obj::write_fresh(positions, triangles),
            FileFormat::Stl => stl::write(true, positions, triangles),
            FileFormat::Ply => ply::write(None, positions, triangles, None),
            FileFormat::Off => off::write(None, positions, triangles, None),
            FileFormat::Gltf | FileFormat::Glb => {
                return Err(format!(
                    "cannot convert {} to {}: glTF output needs a glTF input to update",
                    self.format.name(),
                    format.name()
                ))
            }
        };
        Ok(vec![OutputFile { path: out.to_path_buf(), bytes }])
    }
}

/// Bitwise equality of two vectors (so -0.0 and 0.0 differ, and a vertex counts as moved only if its bits did).
fn same_bits(a: DVec3, b: DVec3) -> bool {
    a.x.to_bits() == b.x.to_bits() && a.y.to_bits() == b.y.to_bits() && a.z.to_bits() == b.z.to_bits()
}
