//! glTF 2.0 / GLB reading and byte-preserving writing.
//!
//! # Loading
//!
//! The geometry is every triangle primitive (`TRIANGLES`, `TRIANGLE_STRIP`, `TRIANGLE_FAN`; points and lines
//! are skipped with a warning) of the default scene (else scene 0), visiting nodes depth-first in document
//! order from the scene roots and composing node transforms in f64 (`parent * child`, from the node's
//! `matrix` or its TRS). A file with no scene at all loads every mesh once, untransformed, and says so. The
//! file vertices are the POSITION elements of each loaded primitive instance, concatenated in that order: a
//! mesh used by two nodes contributes its vertices twice, once per placement, in world space. Skins and morph
//! targets are ignored (the bind/base shape is loaded) with a warning.
//!
//! Buffers come from the GLB `BIN` chunk, from external files named by a relative URI (percent-decoded,
//! resolved against the glTF file's directory) or from base64 `data:` URIs. Everything an accessor reads is
//! bounds-checked before the `gltf` crate's reader touches it, so malformed files give a one-line error
//! rather than a panic. Files that need Draco, meshopt or quantization decoding are refused.
//!
//! # Saving
//!
//! A save reproduces the input file byte for byte except:
//! - the POSITION elements of moved file vertices (world → node-local with the inverse of the instance's
//!   world matrix, written as little-endian f32 in place); unmoved vertices keep their bytes;
//! - the NORMAL elements of vertices whose mesh normal changed (the new area-weighted normal taken back to
//!   local space; see [`local_normal`]). Unaffected vertices keep their normals, so flat-shaded seams stay
//!   flat away from the edit, while the edited region takes the smooth mesh normal;
//! - the `min`/`max` text of the POSITION accessors that were written, when the bounds changed (absent bounds
//!   are not added);
//! - buffers whose bytes changed: the GLB `BIN` chunk is rewritten in place (same length), a `data:` URI is
//!   re-encoded in place, and an external buffer is written as a new file `<output stem>.bin` (or
//!   `<stem>_<buffer index>.bin` when several change) next to the output, its `uri` pointing there.
//!   Unchanged external buffers keep their `uri`, which is relative, so they are looked up relative to the
//!   *output's* directory: save next to the input (or copy those files) to keep them reachable.
//!
//! JSON edits are byte-range splices ([`json_span`]), so key order, whitespace, number formatting, extras and
//! unknown extensions all survive. A GLB is re-assembled with the same chunks in the same order (unknown
//! chunks copied verbatim); bytes after the length its header declares are not part of the GLB and are
//! dropped.
//!
//! When one accessor is shared by several primitive instances (a mesh placed by two nodes, or two primitives
//! sharing a POSITION accessor), the file can hold only one value per element: the first instance, in load
//! order, in which that vertex moved decides it, and the other placements follow on reload.

use std::collections::{BTreeSet, HashMap};
use std::panic::{catch_unwind, AssertUnwindSafe};
use std::path::{Path, PathBuf};

use base64::Engine as _;
use glam::{DMat3, DMat4, DQuat, DVec3};
use gltf::json;
use gltf::mesh::Mode;

use super::json_span::{self, Edit, Step};
use super::{Backing, OutputFile, RawMesh, SaveContext};

/// The four bytes every GLB file starts with.
const GLB_MAGIC: &[u8; 4] = b"glTF";
/// Chunk type of the GLB JSON chunk.
const CHUNK_JSON: [u8; 4] = *b"JSON";
/// Chunk type of the GLB binary buffer chunk.
const CHUNK_BIN: [u8; 4] = *b"BIN\0";
/// Size of the GLB file header (magic, version, length).
const GLB_HEADER: usize = 12;
/// Size of a GLB chunk header (length, type).
const CHUNK_HEADER: usize = 8;
/// Byte size of one FLOAT VEC3 element.
const VEC3_SIZE: usize = 12;
/// Most node visits a scene traversal makes; a hierarchy that reaches a node along more paths than this is
/// malformed (or hostile) and would only exhaust memory.
const MAX_NODE_VISITS: usize = 1 << 22;
/// Required extensions that change how geometry is stored, which Sheen cannot decode, with what they do.
const UNSUPPORTED_GEOMETRY_EXTENSIONS: &[(&str, &str)] = &[
    ("KHR_draco_mesh_compression", "Draco-compressed meshes"),
    ("KHR_mesh_quantization", "quantized (integer) vertex attributes"),
    ("EXT_meshopt_compression", "meshopt-compressed buffers"),
    ("KHR_meshopt_compression", "meshopt-compressed buffers"),
];

/// Everything kept from loading a glTF file that a faithful save needs.
#[derive(Debug, Clone)]
pub(crate) struct GltfBacking {
    /// How the file was packaged.
    container: Container,
    /// The JSON text exactly as in the file (for a GLB, the JSON chunk's data, padding included).
    json: Vec<u8>,
    /// Every buffer of the document, in index order.
    buffers: Vec<BufferData>,
    /// Layout of every POSITION and NORMAL accessor of the loaded primitives, by accessor index.
    accessors: HashMap<usize, AccessorLayout>,
    /// The loaded primitive instances, in load order.
    instances: Vec<Instance>,
    /// Number of file vertices (sum of the instances' vertex counts).
    vertex_count: usize,
    /// The file that was loaded (so a save can tell when it replaces it).
    source_path: PathBuf,
}

impl GltfBacking {
    /// The external buffer files that were read (so an output never replaces one).
    pub(crate) fn external_files(&self) -> Vec<PathBuf> {
        self.buffers
            .iter()
            .filter_map(|b| match &b.source {
                BufferSource::External { path, .. } => Some(path.clone()),
                _ => None,
            })
            .collect()
    }
}

/// The two packagings of glTF.
#[derive(Debug, Clone)]
enum Container {
    /// A `.gltf` JSON text with external or embedded buffers.
    Json,
    /// A GLB container with these chunks, in file order.
    Glb {
        /// The chunks after the header.
        chunks: Vec<Chunk>,
    },
}

/// One GLB chunk.
#[derive(Debug, Clone)]
struct Chunk {
    /// The chunk's four-byte type.
    kind: [u8; 4],
    /// Where its data lives.
    data: ChunkData,
}

/// Where a GLB chunk's data is kept, so the big ones are not stored twice.
#[derive(Debug, Clone)]
enum ChunkData {
    /// The JSON chunk: [`GltfBacking::json`].
    Json,
    /// The BIN chunk, which is the data of this buffer.
    Bin(usize),
    /// Any other chunk (or a BIN chunk no buffer uses), kept verbatim.
    Raw(Vec<u8>),
}

/// One buffer of the document and where it came from.
#[derive(Debug, Clone)]
struct BufferData {
    /// Its bytes (at least `byteLength` of them; a GLB BIN chunk may carry up to 3 bytes of padding more).
    bytes: Vec<u8>,
    /// Its origin.
    source: BufferSource,
}

/// Where a buffer's bytes came from, which decides how changed bytes are written back.
#[derive(Debug, Clone)]
enum BufferSource {
    /// The GLB BIN chunk.
    Bin,
    /// An external file.
    External {
        /// The file as found when loading (to avoid overwriting it by accident).
        path: PathBuf,
        /// Its URI, percent-decoded, as it resolves relative to the output's directory.
        relative: PathBuf,
    },
    /// A buffer the loaded geometry does not read: never opened or decoded, kept in the file as it is.
    Unloaded {
        /// Its URI as a relative file name, when it is one (a save must not write a file over it).
        relative: Option<PathBuf>,
    },
    /// A base64 `data:` URI; `prefix` is everything up to and including the comma.
    DataUri {
        /// The `data:<mediatype>;base64,` part, kept when re-encoding.
        prefix: String,
    },
}

/// Where the elements of one accessor lie, checked against its buffer when loading.
#[derive(Debug, Clone)]
struct AccessorLayout {
    /// Buffer holding the elements (`None` for a sparse accessor without a buffer view).
    buffer: Option<usize>,
    /// Byte offset of element 0 in that buffer.
    start: usize,
    /// Bytes from one element to the next.
    stride: usize,
    /// Number of elements.
    count: usize,
    /// Whether the elements are FLOAT VEC3, the only kind Sheen writes.
    float_vec3: bool,
    /// Whether the accessor is sparse (its values are not all in place, so it cannot be written).
    sparse: bool,
    /// The `min` of the file, when it is three numbers.
    min: Option<[f32; 3]>,
    /// The `max` of the file, when it is three numbers.
    max: Option<[f32; 3]>,
}

/// One placement of one primitive: its file vertices are `first..first + count`.
#[derive(Debug, Clone)]
struct Instance {
    /// The node that placed it (`None` for a file without scenes).
    node: Option<usize>,
    /// The mesh index.
    mesh: usize,
    /// The primitive index within the mesh.
    primitive: usize,
    /// First file vertex of this instance.
    first: usize,
    /// Number of file vertices (the POSITION accessor's count).
    count: usize,
    /// Node-local to world transform.
    world: DMat4,
    /// The POSITION accessor.
    position: usize,
    /// The NORMAL accessor, when it is FLOAT VEC3 with one normal per vertex.
    normal: Option<usize>,
}

/// Parses a glTF JSON or GLB file (told apart by the GLB magic, whatever the extension) into its file
/// vertices and triangles; `path` locates external buffers.
pub(crate) fn parse(bytes: &[u8], path: &Path) -> Result<RawMesh, String> {
    let (mut container, json_bytes) =
        if bytes.starts_with(GLB_MAGIC) { split_glb(bytes)? } else { (Container::Json, bytes.to_vec()) };
    let root = parse_root(&json_bytes)?;
    check_document(&root)?;
    let document = gltf::Document::from_json_without_validation(root);
    let is_glb = matches!(container, Container::Glb { .. });
    let used = used_buffers(&document)?;
    // The first BIN chunk's data moves into the buffer that uses it (and stays raw if none does).
    let bin_chunk = match &mut container {
        Container::Glb { chunks } => chunks.iter_mut().find(|c| c.kind == CHUNK_BIN),
        Container::Json => None,
    };
    let buffers = match bin_chunk {
        Some(chunk) => {
            let data = match std::mem::replace(&mut chunk.data, ChunkData::Raw(Vec::new())) {
                ChunkData::Raw(data) => Some(data),
                _ => None,
            };
            let (buffers, bin_user, unused) = load_buffers(&document, data, is_glb, path, &used)?;
            chunk.data = match (bin_user, unused) {
                (Some(buffer), _) => ChunkData::Bin(buffer),
                (None, data) => ChunkData::Raw(data.unwrap_or_default()),
            };
            buffers
        }
        None => load_buffers(&document, None, is_glb, path, &used)?.0,
    };
    finish(container, json_bytes, &document, buffers, path)
}

/// Loads the geometry of a parsed document whose buffers are loaded (the second half of [`parse`]).
fn finish(
    container: Container,
    json_bytes: Vec<u8>,
    document: &gltf::Document,
    buffers: Vec<BufferData>,
    path: &Path,
) -> Result<RawMesh, String> {
    let mut warnings = Vec::new();
    let placements = placements(document, &mut warnings)?;
    let mut loader = Loader {
        buffers: &buffers,
        positions: Vec::new(),
        triangles: Vec::new(),
        accessors: HashMap::new(),
        instances: Vec::new(),
        skipped_modes: 0,
        leftover_indices: 0,
        unwritable_normals: 0,
    };
    for (node, world, mesh) in &placements {
        loader.load_mesh(*node, *world, mesh)?;
    }
    let Loader {
        positions, triangles, accessors, instances, skipped_modes, leftover_indices, unwritable_normals, ..
    } = loader;
    if skipped_modes > 0 {
        warnings.push(format!("{skipped_modes} point or line primitives were skipped (only triangles are loaded)"));
    }
    if leftover_indices > 0 {
        warnings.push(format!("{leftover_indices} indices that do not complete a triangle were ignored"));
    }
    if unwritable_normals > 0 {
        warnings.push(format!(
            "{unwritable_normals} primitives have a NORMAL attribute that is not one FLOAT VEC3 per vertex; \
             their normals will not be updated on save"
        ));
    }
    let mut morphed = BTreeSet::new();
    let mut skinned = false;
    for (node, _, mesh) in &placements {
        if mesh.primitives().any(|p| p.morph_targets().next().is_some()) {
            morphed.insert(mesh.index());
        }
        if let Some(n) = node {
            skinned |= document.nodes().nth(*n).is_some_and(|n| n.skin().is_some());
        }
    }
    if !morphed.is_empty() {
        warnings.push(format!("{} meshes have morph targets; their base shape was loaded", morphed.len()));
    }
    if skinned {
        warnings.push("skinned meshes were loaded in their bind pose, without the skin".into());
    }
    let vertex_count = positions.len();
    Ok(RawMesh {
        positions,
        triangles,
        weld_exact: true,
        warnings,
        backing: Backing::Gltf(GltfBacking {
            container,
            json: json_bytes,
            buffers,
            accessors,
            instances,
            vertex_count,
            source_path: path.to_path_buf(),
        }),
    })
}

/// Splits a GLB file into its container description (every chunk's data kept raw, except the JSON chunk's)
/// and the JSON chunk's data.
fn split_glb(bytes: &[u8]) -> Result<(Container, Vec<u8>), String> {
    if bytes.len() < GLB_HEADER {
        return Err(format!("truncated GLB: {} bytes is shorter than the 12-byte header", bytes.len()));
    }
    let version = read_u32(bytes, 4);
    if version != 2 {
        return Err(format!("GLB version {version} is not supported (only glTF 2.0)"));
    }
    let declared = read_u32(bytes, 8) as usize;
    if declared > bytes.len() {
        return Err(format!("truncated GLB: the header declares {declared} bytes, the file has {}", bytes.len()));
    }
    if declared < GLB_HEADER + CHUNK_HEADER {
        return Err(format!("malformed GLB: the header declares a length of {declared} bytes, too short for a chunk"));
    }
    let mut chunks = Vec::new();
    let mut json = None;
    let mut at = GLB_HEADER;
    while at < declared {
        if declared - at < CHUNK_HEADER {
            return Err(format!("truncated GLB: chunk {} at byte {at} has an incomplete header", chunks.len()));
        }
        let length = read_u32(bytes, at) as usize;
        let kind: [u8; 4] = [bytes[at + 4], bytes[at + 5], bytes[at + 6], bytes[at + 7]];
        let data_start = at + CHUNK_HEADER;
        if length > declared - data_start {
            return Err(format!(
                "truncated GLB: chunk {} declares {length} bytes, only {} remain",
                chunks.len(),
                declared - data_start
            ));
        }
        let data = bytes[data_start..data_start + length].to_vec();
        if chunks.is_empty() {
            if kind != CHUNK_JSON {
                return Err("malformed GLB: the first chunk is not the JSON chunk".into());
            }
            json = Some(data);
            chunks.push(Chunk { kind, data: ChunkData::Json });
        } else {
            if kind == CHUNK_JSON {
                return Err("malformed GLB: more than one JSON chunk".into());
            }
            chunks.push(Chunk { kind, data: ChunkData::Raw(data) });
        }
        at = data_start + length;
    }
    let json = json.ok_or("malformed GLB: no JSON chunk")?;
    Ok((Container::Glb { chunks }, json))
}

/// The little-endian `u32` at `at`; the caller has checked that four bytes are there.
fn read_u32(bytes: &[u8], at: usize) -> u32 {
    let mut b = [0u8; 4];
    b.copy_from_slice(&bytes[at..at + 4]);
    u32::from_le_bytes(b)
}

/// Deserialises the JSON text (a byte order mark and GLB padding of spaces or NULs are tolerated).
fn parse_root(text: &[u8]) -> Result<json::Root, String> {
    let mut t = text.strip_prefix(&[0xEF, 0xBB, 0xBF]).unwrap_or(text);
    while let Some((&last, rest)) = t.split_last() {
        if last == 0 || last.is_ascii_whitespace() {
            t = rest;
        } else {
            break;
        }
    }
    json::deserialize::from_slice(t).map_err(|e| format!("invalid glTF JSON: {e}"))
}

/// Refuses documents Sheen cannot read correctly: glTF 1, geometry-compressing extensions, and anything the
/// `gltf` crate's validation rejects (dangling indices, invalid enums, ...), except the rules that do not
/// matter for geometry (a missing or malformed POSITION `min`/`max`, required extensions about materials).
fn check_document(root: &json::Root) -> Result<(), String> {
    use gltf::json::validation::Validate;
    if !root.asset.version.starts_with("2.") {
        return Err(format!("glTF version {} is not supported (only glTF 2.0)", root.asset.version));
    }
    for required in &root.extensions_required {
        if let Some((name, what)) = UNSUPPORTED_GEOMETRY_EXTENSIONS.iter().find(|(n, _)| *n == required.as_str()) {
            return Err(format!("the file requires {name} ({what}), which Sheen cannot read; decode it first"));
        }
    }
    // The crate's validation indexes the POSITION accessor before checking the index, so check it first.
    for (m, mesh) in root.meshes.iter().enumerate() {
        for (p, primitive) in mesh.primitives.iter().enumerate() {
            let position = primitive.attributes.get(&json::validation::Checked::Valid(gltf::Semantic::Positions));
            if let Some(index) = position {
                if index.value() >= root.accessors.len() {
                    return Err(format!(
                        "mesh {m} primitive {p}: POSITION refers to accessor {index}, but the file has {} accessors",
                        root.accessors.len()
                    ));
                }
            }
        }
    }
    let mut problems = Vec::new();
    let validated = catch_unwind(AssertUnwindSafe(|| {
        root.validate(root, json::Path::new, &mut |path, error| {
            let path = path();
            let p = path.as_str();
            let tolerated = p.starts_with("extensionsRequired")
                || (p.contains("attributes[\"POSITION\"]") && (p.ends_with(".min") || p.ends_with(".max")));
            if !tolerated {
                problems.push(format!("{p}: {error}"));
            }
        })
    }));
    if validated.is_err() {
        return Err("invalid glTF: the document could not be validated".into());
    }
    match problems.len() {
        0 => Ok(()),
        1 => Err(format!("invalid glTF: {}", problems[0])),
        n => Err(format!("invalid glTF: {} (and {} more problems)", problems[0], n - 1)),
    }
}

/// What [`load_buffers`] gives: the buffers, which one took the BIN chunk, and the BIN data if none did.
type LoadedBuffers = (Vec<BufferData>, Option<usize>, Option<Vec<u8>>);

/// The buffers that the loaded geometry reads: those behind the POSITION, NORMAL and index accessors
/// (sparse parts included) of the triangle primitives that the scene places. Only these are loaded, so a
/// buffer nothing loads (perhaps naming a device or a private file) is never opened.
fn used_buffers(document: &gltf::Document) -> Result<BTreeSet<usize>, String> {
    let mut used = BTreeSet::new();
    let mut add = |accessor: Option<gltf::Accessor<'_>>| {
        let Some(accessor) = accessor else { return };
        if let Some(view) = accessor.view() {
            used.insert(view.buffer().index());
        }
        if let Some(sparse) = accessor.sparse() {
            used.insert(sparse.indices().view().buffer().index());
            used.insert(sparse.values().view().buffer().index());
        }
    };
    let mut meshes = BTreeSet::new();
    for (_, _, mesh) in placements(document, &mut Vec::new())? {
        if !meshes.insert(mesh.index()) {
            continue;
        }
        for primitive in mesh.primitives() {
            if !matches!(primitive.mode(), Mode::Triangles | Mode::TriangleStrip | Mode::TriangleFan) {
                continue;
            }
            add(primitive.get(&gltf::Semantic::Positions));
            add(primitive.get(&gltf::Semantic::Normals));
            add(primitive.indices());
        }
    }
    Ok(used)
}

/// Loads the buffers in `used` (the others stay empty, [`BufferSource::Unloaded`]); tells which buffer (if
/// any) took the GLB BIN chunk's data `bin`, and gives that data back when none did.
fn load_buffers(
    document: &gltf::Document,
    mut bin: Option<Vec<u8>>,
    is_glb: bool,
    path: &Path,
    used: &BTreeSet<usize>,
) -> Result<LoadedBuffers, String> {
    let dir = match path.parent() {
        Some(d) if !d.as_os_str().is_empty() => d,
        _ => Path::new("."),
    };
    let mut buffers = Vec::new();
    let mut bin_user = None;
    for buffer in document.buffers() {
        let i = buffer.index();
        let (bytes, source) = match buffer.source() {
            gltf::buffer::Source::Bin => {
                if !is_glb {
                    return Err(format!("buffer {i} has no uri"));
                }
                if let Some(first) = bin_user {
                    return Err(format!("buffers {first} and {i} both claim the GLB BIN chunk"));
                }
                let bytes = bin
                    .take()
                    .ok_or_else(|| format!("buffer {i} refers to the GLB BIN chunk, but the file has none"))?;
                bin_user = Some(i);
                (bytes, BufferSource::Bin)
            }
            gltf::buffer::Source::Uri(uri) if !used.contains(&i) => {
                let relative = if uri.starts_with("data:") { None } else { relative_path(uri).ok() };
                (Vec::new(), BufferSource::Unloaded { relative })
            }
            gltf::buffer::Source::Uri(uri) if uri.starts_with("data:") => {
                let (prefix, bytes) = decode_data_uri(uri).map_err(|e| format!("buffer {i}: {e}"))?;
                (bytes, BufferSource::DataUri { prefix })
            }
            gltf::buffer::Source::Uri(uri) => {
                let relative = relative_path(uri).map_err(|e| format!("buffer {i}: {e}"))?;
                let (file, bytes) =
                    read_confined(dir, &relative, buffer.length()).map_err(|e| format!("buffer {i}: {e}"))?;
                (bytes, BufferSource::External { path: file, relative })
            }
        };
        if bytes.len() < buffer.length() && !matches!(source, BufferSource::Unloaded { .. }) {
            return Err(format!(
                "buffer {i} is truncated: it declares {} bytes but holds {}",
                buffer.length(),
                bytes.len()
            ));
        }
        buffers.push(BufferData { bytes, source });
    }
    Ok((buffers, bin_user, bin))
}

/// Reads the first `length` bytes of the external buffer file `relative` (a checked relative path), which
/// must resolve, links followed, to a regular file inside `dir`, and hold at least `length` bytes. Returns
/// the file's path and its bytes.
fn read_confined(dir: &Path, relative: &Path, length: usize) -> Result<(PathBuf, Vec<u8>), String> {
    use std::io::Read;
    let shown = relative.display();
    let root = std::fs::canonicalize(dir).map_err(|e| format!("cannot resolve the folder {}: {e}", dir.display()))?;
    let file = root.join(relative);
    let canonical = std::fs::canonicalize(&file).map_err(|e| format!("cannot read {}: {e}", file.display()))?;
    if !canonical.starts_with(&root) {
        return Err(format!(
            "refused '{shown}': it leads (through a link) to {}, outside the glTF file's folder",
            canonical.display()
        ));
    }
    let mut options = std::fs::OpenOptions::new();
    options.read(true);
    #[cfg(unix)]
    {
        use std::os::unix::fs::OpenOptionsExt;
        // Never block on a FIFO or a device while opening; what was opened is checked below.
        options.custom_flags(libc_flags::NONBLOCK_NOFOLLOW);
    }
    let mut opened = options.open(&canonical).map_err(|e| format!("cannot read {}: {e}", canonical.display()))?;
    let meta = opened.metadata().map_err(|e| format!("cannot read {}: {e}", canonical.display()))?;
    if !meta.is_file() {
        return Err(format!("refused '{shown}': {} is not a regular file", canonical.display()));
    }
    if meta.len() < length as u64 {
        return Err(format!(
            "the file {} is shorter ({} bytes) than the {length} bytes the buffer declares",
            canonical.display(),
            meta.len()
        ));
    }
    if length as u64 > super::MAX_FILE_BYTES {
        return Err(format!("the buffer declares {length} bytes, more than Sheen reads (16 GiB)"));
    }
    let mut bytes = Vec::with_capacity(length);
    (&mut opened)
        .take(length as u64)
        .read_to_end(&mut bytes)
        .map_err(|e| format!("cannot read {}: {e}", canonical.display()))?;
    if bytes.len() < length {
        return Err(format!(
            "the file {} is shorter ({} bytes) than the {length} bytes the buffer declares",
            canonical.display(),
            bytes.len()
        ));
    }
    Ok((canonical, bytes))
}

/// Open flags for external buffers on Unix: `O_NONBLOCK | O_NOFOLLOW` (values of the platform's libc).
#[cfg(unix)]
mod libc_flags {
    #[cfg(target_os = "linux")]
    pub(super) const NONBLOCK_NOFOLLOW: i32 = libc::O_NONBLOCK | libc::O_NOFOLLOW;
    // macOS and the BSDs: O_NONBLOCK 0x4, O_NOFOLLOW 0x100.
    #[cfg(not(target_os = "linux"))]
    pub(super) const NONBLOCK_NOFOLLOW: i32 = 0x0004 | 0x0100;
}

/// Splits a base64 `data:` URI into its prefix (up to and including the comma) and its decoded bytes.
fn decode_data_uri(uri: &str) -> Result<(String, Vec<u8>), String> {
    let comma = uri.find(',').ok_or("data URI without a comma")?;
    let (head, payload) = uri.split_at(comma + 1);
    if !head[..comma].ends_with(";base64") {
        return Err("data URI is not base64-encoded".into());
    }
    let engine = base64::engine::GeneralPurpose::new(
        &base64::alphabet::STANDARD,
        base64::engine::GeneralPurposeConfig::new()
            .with_decode_padding_mode(base64::engine::DecodePaddingMode::Indifferent),
    );
    let bytes = engine.decode(payload.trim()).map_err(|e| format!("invalid base64 in data URI: {e}"))?;
    Ok((head.to_string(), bytes))
}

/// The relative file path a buffer URI names (percent-decoded). Other URI schemes, absolute paths and paths
/// that climb out of the glTF file's folder (`..`) are refused, with the reason.
fn relative_path(uri: &str) -> Result<PathBuf, String> {
    let before_slash = uri.split('/').next().unwrap_or("");
    if let Some(colon) = before_slash.find(':') {
        let scheme = &before_slash[..colon];
        if scheme.len() > 1 {
            return Err(format!("URI scheme '{scheme}:' is not supported (only relative file names and data URIs)"));
        }
    }
    let decoded = percent_decode(uri);
    let decoded = String::from_utf8(decoded).map_err(|_| format!("URI '{uri}' is not UTF-8 once percent-decoded"))?;
    if decoded.is_empty() {
        return Err("empty URI".into());
    }
    let refuse = |why: &str| Err(format!("refused the URI '{uri}': {why} (only files inside the glTF file's folder)"));
    if decoded.contains('\\') || decoded.contains('\0') {
        return refuse("it contains a backslash or a NUL character");
    }
    if decoded.starts_with('/') || decoded.as_bytes().get(1) == Some(&b':') {
        return refuse("it is an absolute path");
    }
    let relative = PathBuf::from(&decoded);
    if relative.has_root() || relative.is_absolute() {
        return refuse("it is an absolute path");
    }
    if relative.components().any(|c| matches!(c, std::path::Component::ParentDir)) {
        return refuse("it climbs out of the folder with '..'");
    }
    Ok(relative)
}

/// Decodes `%XX` escapes; a `%` not followed by two hex digits is kept as it is.
fn percent_decode(s: &str) -> Vec<u8> {
    let b = s.as_bytes();
    let mut out = Vec::with_capacity(b.len());
    let mut i = 0;
    while i < b.len() {
        if b[i] == b'%' && i + 2 < b.len() {
            let hex = |c: u8| (c as char).to_digit(16);
            if let (Some(h), Some(l)) = (hex(b[i + 1]), hex(b[i + 2])) {
                out.push((h * 16 + l) as u8);
                i += 3;
                continue;
            }
        }
        out.push(b[i]);
        i += 1;
    }
    out
}

/// Percent-encodes a file name for use as a URI (unreserved characters and sub-delimiters stay as they are).
fn percent_encode(s: &str) -> String {
    let mut out = String::with_capacity(s.len());
    for &b in s.as_bytes() {
        if b.is_ascii_alphanumeric() || b"-._~!$&'()*+,;=@".contains(&b) {
            out.push(b as char);
        } else {
            out.push_str(&format!("%{b:02X}"));
        }
    }
    out
}

/// The meshes to load with their world transforms and placing nodes, in load order: the default scene's
/// (else scene 0's) nodes depth-first in document order, or every mesh once when there is no scene.
fn placements<'d>(
    document: &'d gltf::Document,
    warnings: &mut Vec<String>,
) -> Result<Vec<(Option<usize>, DMat4, gltf::Mesh<'d>)>, String> {
    let mut out = Vec::new();
    let Some(scene) = document.default_scene().or_else(|| document.scenes().next()) else {
        warnings.push("the file has no scene; every mesh was loaded once, untransformed".into());
        for mesh in document.meshes() {
            out.push((None, DMat4::IDENTITY, mesh));
        }
        return Ok(out);
    };
    // Iterative depth-first traversal; `path` holds the ancestors of the node being visited, to catch cycles.
    let mut stack: Vec<(gltf::Node<'d>, DMat4, usize)> =
        scene.nodes().collect::<Vec<_>>().into_iter().rev().map(|n| (n, DMat4::IDENTITY, 0)).collect();
    let mut path: Vec<usize> = Vec::new();
    let mut visits = 0usize;
    while let Some((node, parent, depth)) = stack.pop() {
        visits += 1;
        if visits > MAX_NODE_VISITS {
            return Err("the node hierarchy is too large (nodes are reachable along too many paths)".into());
        }
        path.truncate(depth);
        if path.contains(&node.index()) {
            return Err(format!("node {} is its own ancestor (the node hierarchy has a cycle)", node.index()));
        }
        path.push(node.index());
        let world = parent * local_matrix(&node)?;
        if let Some(mesh) = node.mesh() {
            out.push((Some(node.index()), world, mesh));
        }
        let children: Vec<_> = node.children().collect();
        for child in children.into_iter().rev() {
            stack.push((child, world, depth + 1));
        }
    }
    Ok(out)
}

/// A node's local transform in f64, from its `matrix` or its translation, rotation and scale.
fn local_matrix(node: &gltf::Node<'_>) -> Result<DMat4, String> {
    Ok(match node.transform() {
        gltf::scene::Transform::Matrix { matrix } => DMat4::from_cols_array_2d(&matrix.map(|c| c.map(f64::from))),
        gltf::scene::Transform::Decomposed { translation, rotation, scale } => {
            let [x, y, z, w] = rotation.map(f64::from);
            let q = DQuat::from_xyzw(x, y, z, w);
            let len = q.length();
            if !(len > 0.0 && len.is_finite()) {
                return Err(format!("node {} has a zero or non-finite rotation quaternion", node.index()));
            }
            DMat4::from_scale_rotation_translation(
                DVec3::from_array(scale.map(f64::from)),
                q / len,
                DVec3::from_array(translation.map(f64::from)),
            )
        }
    })
}

/// Accumulates the file vertices and triangles of the loaded primitives.
struct Loader<'b> {
    /// The document's buffers.
    buffers: &'b [BufferData],
    /// File vertex positions so far (world space).
    positions: Vec<DVec3>,
    /// Triangles so far (file vertex indices).
    triangles: Vec<[u32; 3]>,
    /// Layouts of the POSITION and NORMAL accessors met.
    accessors: HashMap<usize, AccessorLayout>,
    /// Primitive instances so far.
    instances: Vec<Instance>,
    /// Number of point and line primitives skipped.
    skipped_modes: usize,
    /// Number of trailing indices that did not make a whole triangle.
    leftover_indices: usize,
    /// Number of primitives whose NORMAL attribute cannot be updated.
    unwritable_normals: usize,
}

impl Loader<'_> {
    /// Loads every triangle primitive of `mesh` placed by `node` with `world`.
    fn load_mesh(&mut self, node: Option<usize>, world: DMat4, mesh: &gltf::Mesh<'_>) -> Result<(), String> {
        for primitive in mesh.primitives() {
            self.load_primitive(node, world, mesh.index(), &primitive)?;
        }
        Ok(())
    }

    /// Loads one primitive instance (or skips it, when it is not made of triangles).
    fn load_primitive(
        &mut self,
        node: Option<usize>,
        world: DMat4,
        mesh: usize,
        primitive: &gltf::Primitive<'_>,
    ) -> Result<(), String> {
        let name = format!("mesh {mesh} primitive {}", primitive.index());
        let mode = primitive.mode();
        if !matches!(mode, Mode::Triangles | Mode::TriangleStrip | Mode::TriangleFan) {
            self.skipped_modes += 1;
            return Ok(());
        }
        let accessor =
            primitive.get(&gltf::Semantic::Positions).ok_or_else(|| format!("{name} has no POSITION attribute"))?;
        if accessor.data_type() != gltf::accessor::DataType::F32
            || accessor.dimensions() != gltf::accessor::Dimensions::Vec3
        {
            return Err(format!(
                "{name}: POSITION accessor {} is not FLOAT VEC3 (quantized positions are not supported)",
                accessor.index()
            ));
        }
        let layout = check_accessor(&accessor, self.buffers)?;
        let count = layout.count;
        let first = self.positions.len();
        if first.saturating_add(count) > u32::MAX as usize {
            return Err("more vertices than Sheen's 32-bit indices can address".into());
        }
        let buffers = self.buffers;
        let get = |b: gltf::Buffer<'_>| buffers.get(b.index()).map(|d| d.bytes.as_slice());
        let reader = primitive.reader(get);
        let local: Vec<[f32; 3]> = guarded(|| reader.read_positions().map(|it| it.collect()))
            .ok_or_else(|| format!("{name}: cannot read POSITION accessor {}", accessor.index()))?;
        if local.len() != count {
            return Err(format!(
                "{name}: POSITION accessor {} yields {} of its {count} elements",
                accessor.index(),
                local.len()
            ));
        }
        let indices: Vec<u32> = match primitive.indices() {
            Some(ia) => {
                if ia.dimensions() != gltf::accessor::Dimensions::Scalar
                    || !matches!(
                        ia.data_type(),
                        gltf::accessor::DataType::U8 | gltf::accessor::DataType::U16 | gltf::accessor::DataType::U32
                    )
                {
                    return Err(format!("{name}: index accessor {} is not unsigned integer SCALAR", ia.index()));
                }
                let il = check_accessor(&ia, self.buffers)?;
                let v: Vec<u32> = guarded(|| reader.read_indices().map(|it| it.into_u32().collect()))
                    .ok_or_else(|| format!("{name}: cannot read index accessor {}", ia.index()))?;
                if v.len() != il.count {
                    return Err(format!(
                        "{name}: index accessor {} yields {} of its {} elements",
                        ia.index(),
                        v.len(),
                        il.count
                    ));
                }
                if let Some(bad) = v.iter().find(|&&i| i as usize >= count) {
                    return Err(format!(
                        "{name}: index {bad} is out of range (the POSITION accessor has {count} elements)"
                    ));
                }
                v
            }
            None => (0..count as u32).collect(),
        };
        let base = first as u32;
        let mut push = |a: u32, b: u32, c: u32| self.triangles.push([base + a, base + b, base + c]);
        match mode {
            Mode::Triangles => {
                for t in indices.chunks_exact(3) {
                    push(t[0], t[1], t[2]);
                }
                self.leftover_indices += indices.len() % 3;
            }
            Mode::TriangleStrip => {
                // glTF: triangle i is (v[i], v[i + 1 + i % 2], v[i + 2 - i % 2]), keeping a consistent winding.
                for i in 0..indices.len().saturating_sub(2) {
                    let odd = i % 2;
                    push(indices[i], indices[i + 1 + odd], indices[i + 2 - odd]);
                }
            }
            _ => {
                // Fan: triangle i is (v[i + 1], v[i + 2], v[0]).
                for i in 0..indices.len().saturating_sub(2) {
                    push(indices[i + 1], indices[i + 2], indices[0]);
                }
            }
        }
        self.positions.extend(local.iter().map(|p| world.transform_point3(DVec3::from_array(p.map(f64::from)))));
        let normal = match primitive.get(&gltf::Semantic::Normals) {
            Some(na) => {
                let nl = check_accessor(&na, self.buffers)?;
                if nl.float_vec3 && nl.count == count {
                    self.accessors.insert(na.index(), nl);
                    Some(na.index())
                } else {
                    self.unwritable_normals += 1;
                    None
                }
            }
            None => None,
        };
        self.accessors.insert(accessor.index(), layout);
        self.instances.push(Instance {
            node,
            mesh,
            primitive: primitive.index(),
            first,
            count,
            world,
            position: accessor.index(),
            normal,
        });
        Ok(())
    }
}

/// Runs a read through the `gltf` crate's reader, turning a panic (which the bounds checks before it should
/// make impossible) into `None`, so a malformed file can never bring the program down.
fn guarded<T>(f: impl FnOnce() -> Option<T>) -> Option<T> {
    catch_unwind(AssertUnwindSafe(f)).ok().flatten()
}

/// The byte range `(start, length)` of a buffer view within its buffer, checked against the buffer's bytes.
fn view_range(view: &gltf::buffer::View<'_>, buffers: &[BufferData]) -> Result<(usize, usize), String> {
    let buffer = view.buffer().index();
    let have = buffers.get(buffer).map_or(0, |b| b.bytes.len());
    let end = view.offset().checked_add(view.length());
    match end {
        Some(end) if end <= have => Ok((view.offset(), view.length())),
        _ => Err(format!(
            "buffer view {} (bytes {}..+{}) lies outside buffer {buffer}, which has {have} bytes",
            view.index(),
            view.offset(),
            view.length()
        )),
    }
}

/// Checks that `count` elements of `size` bytes, `stride` apart from `offset`, fit in a view of `length`.
fn check_span(
    what: &str,
    offset: usize,
    stride: usize,
    size: usize,
    count: usize,
    length: usize,
) -> Result<(), String> {
    if stride < size {
        return Err(format!("{what}: byteStride {stride} is less than the element size {size}"));
    }
    let end = count
        .checked_sub(1)
        .and_then(|c| c.checked_mul(stride))
        .and_then(|b| b.checked_add(offset))
        .and_then(|b| b.checked_add(size));
    match end {
        Some(end) if end <= length => Ok(()),
        Some(end) => Err(format!("{what} reaches byte {end} of its buffer view, which has only {length} bytes")),
        None => Err(format!("{what} has an impossible size (count {count}, offset {offset}, stride {stride})")),
    }
}

/// Checks that everything `accessor` reads (its elements and, if sparse, its indices and values) lies inside
/// the buffers, with strides no smaller than the elements, and returns where its elements are.
fn check_accessor(accessor: &gltf::Accessor<'_>, buffers: &[BufferData]) -> Result<AccessorLayout, String> {
    let what = format!("accessor {}", accessor.index());
    let count = accessor.count();
    if count == 0 {
        return Err(format!("{what} has count 0"));
    }
    let size = accessor.size();
    let (buffer, start, stride) = match accessor.view() {
        Some(view) => {
            let (view_start, view_length) = view_range(&view, buffers)?;
            let stride = view.stride().unwrap_or(size);
            check_span(&what, accessor.offset(), stride, size, count, view_length)?;
            (Some(view.buffer().index()), view_start + accessor.offset(), stride)
        }
        None => (None, 0, size),
    };
    let sparse = accessor.sparse();
    if let Some(sparse) = &sparse {
        let n = sparse.count();
        if n == 0 || n > count {
            return Err(format!("{what}: sparse count {n} is not between 1 and the accessor's count {count}"));
        }
        let indices = sparse.indices();
        let view = indices.view();
        let (_, length) = view_range(&view, buffers)?;
        let index_size = indices.index_type().size();
        let stride = view.stride().unwrap_or(index_size);
        check_span(&format!("{what} sparse indices"), indices.offset(), stride, index_size, n, length)?;
        let values = sparse.values();
        let view = values.view();
        let (_, length) = view_range(&view, buffers)?;
        let stride = view.stride().unwrap_or(size);
        check_span(&format!("{what} sparse values"), values.offset(), stride, size, n, length)?;
    }
    let float_vec3 = accessor.data_type() == gltf::accessor::DataType::F32
        && accessor.dimensions() == gltf::accessor::Dimensions::Vec3;
    let bound = |v: Option<json::Value>| v.and_then(|v| serde_json::from_value::<[f32; 3]>(v).ok());
    Ok(AccessorLayout {
        buffer,
        start,
        stride,
        count,
        float_vec3,
        sparse: sparse.is_some(),
        min: bound(accessor.min()),
        max: bound(accessor.max()),
    })
}

/// Writes the file back with the new positions (and normals) of `ctx`, keeping every other byte; see the
/// module documentation. Returns the main file at `out` and any rewritten external buffers next to it.
pub(crate) fn write(backing: &GltfBacking, ctx: &SaveContext, out: &Path) -> Result<Vec<OutputFile>, String> {
    let n = backing.vertex_count;
    if ctx.positions.len() != n || ctx.moved.len() != n || ctx.normals.len() != n || ctx.normal_changed.len() != n {
        return Err(format!(
            "internal error: the save has data for {} vertices, the file has {n}",
            ctx.positions.len()
        ));
    }
    let mut buffers: Vec<Vec<u8>> = backing.buffers.iter().map(|b| b.bytes.clone()).collect();

    // Positions: the first instance in which a vertex moved decides the value of its accessor element.
    let mut written: HashMap<usize, Vec<bool>> = HashMap::new();
    let mut touched = BTreeSet::new();
    for inst in &backing.instances {
        let range = inst.first..inst.first + inst.count;
        if !ctx.moved[range.clone()].iter().any(|&m| m) {
            continue;
        }
        let layout = writable(backing, inst.position, "POSITION", inst)?;
        let inverse = inverse_of(inst)?;
        let done = written.entry(inst.position).or_insert_with(|| vec![false; layout.count]);
        for (j, i) in range.enumerate() {
            if !ctx.moved[i] || done[j] {
                continue;
            }
            done[j] = true;
            let local = inverse.transform_point3(ctx.positions[i]);
            let v = to_f32(local).ok_or_else(|| {
                format!("vertex {i} moved to {local} in the space of its node, beyond the range of f32")
            })?;
            put_vec3(&mut buffers, layout, j, v)?;
        }
        touched.insert(inst.position);
    }

    // Normals of the vertices whose mesh normal changed, likewise first instance first.
    let mut written_normals: HashMap<usize, Vec<bool>> = HashMap::new();
    for inst in &backing.instances {
        let Some(accessor) = inst.normal else { continue };
        let range = inst.first..inst.first + inst.count;
        if !range.clone().any(|i| ctx.normal_changed[i] && ctx.normals[i] != DVec3::ZERO) {
            continue;
        }
        let layout = writable(backing, accessor, "NORMAL", inst)?;
        let done = written_normals.entry(accessor).or_insert_with(|| vec![false; layout.count]);
        for (j, i) in range.enumerate() {
            if !ctx.normal_changed[i] || done[j] {
                continue;
            }
            let Some(local) = local_normal(inst.world, ctx.normals[i]) else { continue };
            done[j] = true;
            put_vec3(&mut buffers, layout, j, local)?;
        }
    }

    // New bounds of the written POSITION accessors, edited in the JSON text only where they changed.
    let mut edits = Vec::new();
    for &accessor in &touched {
        let Some(layout) = backing.accessors.get(&accessor) else { continue };
        let (min, max) = bounds(&buffers, layout)?;
        for (key, new, old) in [("min", min, layout.min), ("max", max, layout.max)] {
            if old == Some(new) {
                continue;
            }
            let path = [Step::Key("accessors"), Step::Index(accessor), Step::Key(key)];
            if let Some(range) = json_span::find(&backing.json, &path)? {
                let original = &backing.json[range.clone()];
                let separator = if original.windows(2).any(|w| w == b", ") { ", " } else { "," };
                edits.push(Edit { range, text: json_span::f32_array_text(&new, separator).into_bytes() });
            }
        }
    }

    // Buffers whose bytes changed.
    let changed: Vec<usize> = (0..buffers.len()).filter(|&k| buffers[k] != backing.buffers[k].bytes).collect();
    let external_changed: Vec<usize> = changed
        .iter()
        .copied()
        .filter(|&k| matches!(backing.buffers[k].source, BufferSource::External { .. }))
        .collect();
    let dir = out.parent().unwrap_or_else(|| Path::new(""));
    let stem = out.file_stem().map(|s| s.to_string_lossy().into_owned()).unwrap_or_else(|| "buffer".into());
    let replacing_input = super::same_file(&backing.source_path, out);
    let mut files = Vec::new();
    for &k in &changed {
        let uri = match &backing.buffers[k].source {
            BufferSource::Bin | BufferSource::Unloaded { .. } => continue,
            BufferSource::DataUri { prefix } => {
                format!("{prefix}{}", base64::engine::general_purpose::STANDARD.encode(&buffers[k]))
            }
            BufferSource::External { .. } => {
                let name = if external_changed.len() == 1 { format!("{stem}.bin") } else { format!("{stem}_{k}.bin") };
                let path = dir.join(&name);
                check_bin_target(backing, &path, k, replacing_input)?;
                files.push(OutputFile { path, bytes: std::mem::take(&mut buffers[k]) });
                percent_encode(&name)
            }
        };
        let path = [Step::Key("buffers"), Step::Index(k), Step::Key("uri")];
        let range = json_span::find(&backing.json, &path)?
            .ok_or_else(|| format!("internal error: the uri of buffer {k} is not in the JSON text"))?;
        edits.push(Edit { range, text: json_span::string_literal(&uri).into_bytes() });
    }

    let json = if edits.is_empty() { None } else { Some(json_span::apply(&backing.json, &edits)?) };
    let main = match &backing.container {
        Container::Json => json.unwrap_or_else(|| backing.json.clone()),
        Container::Glb { chunks } => assemble_glb(backing, chunks, json, &buffers)?,
    };
    files.insert(0, OutputFile { path: out.to_path_buf(), bytes: main });
    Ok(files)
}

/// The layout of `accessor` when Sheen can write into it in place (FLOAT VEC3, not sparse, in a buffer view).
fn writable<'b>(
    backing: &'b GltfBacking,
    accessor: usize,
    semantic: &str,
    inst: &Instance,
) -> Result<&'b AccessorLayout, String> {
    let layout =
        backing.accessors.get(&accessor).ok_or_else(|| format!("internal error: no layout for accessor {accessor}"))?;
    let why = if !layout.float_vec3 {
        Some("it is not FLOAT VEC3")
    } else if layout.sparse || layout.buffer.is_none() {
        Some("it is sparse")
    } else {
        None
    };
    match why {
        Some(why) => Err(format!(
            "cannot save into {semantic} accessor {accessor} of mesh {} primitive {}: {why}",
            inst.mesh, inst.primitive
        )),
        None => Ok(layout),
    }
}

/// The world-to-local transform of an instance, when its world matrix can be inverted.
fn inverse_of(inst: &Instance) -> Result<DMat4, String> {
    let det = inst.world.determinant();
    let inverse = inst.world.inverse();
    if det == 0.0 || !det.is_finite() || !inverse.is_finite() {
        let placed = inst.node.map_or_else(|| "the root".to_string(), |n| format!("node {n}"));
        return Err(format!(
            "cannot save moved vertices of mesh {}: the transform of {placed} cannot be inverted",
            inst.mesh
        ));
    }
    Ok(inverse)
}

/// The local-space f32 unit normal stored for world normal `n` under `world`, or `None` when it is undefined.
///
/// World normals of a transformed surface are `M⁻ᵀ n` (M the linear part), so the local normal is `Mᵀ n`,
/// normalized. The mesh computes normals from the world triangles, whose winding a mirroring transform
/// (negative determinant) reverses, so for those the sign is flipped back.
fn local_normal(world: DMat4, n: DVec3) -> Option<[f32; 3]> {
    if n == DVec3::ZERO || !n.is_finite() {
        return None;
    }
    let linear = DMat3::from_mat4(world);
    let sign = if linear.determinant() < 0.0 { -1.0 } else { 1.0 };
    let local = (linear.transpose() * n * sign).try_normalize()?;
    to_f32(local)
}

/// `v` as f32, or `None` when a coordinate is outside the f32 range.
fn to_f32(v: DVec3) -> Option<[f32; 3]> {
    let f = v.to_array().map(|c| c as f32);
    f.iter().all(|c| c.is_finite()).then_some(f)
}

/// The bytes of element `j` of a FLOAT VEC3 accessor, mutably.
fn element_mut<'a>(buffers: &'a mut [Vec<u8>], layout: &AccessorLayout, j: usize) -> Result<&'a mut [u8], String> {
    let at = j.checked_mul(layout.stride).and_then(|o| o.checked_add(layout.start));
    layout
        .buffer
        .zip(at)
        .and_then(|(b, at)| buffers.get_mut(b)?.get_mut(at..at.checked_add(VEC3_SIZE)?))
        .ok_or_else(|| format!("internal error: element {j} of an accessor lies outside its buffer"))
}

/// Writes `v` as little-endian f32 into element `j` of a FLOAT VEC3 accessor.
fn put_vec3(buffers: &mut [Vec<u8>], layout: &AccessorLayout, j: usize, v: [f32; 3]) -> Result<(), String> {
    let slot = element_mut(buffers, layout, j)?;
    for (dst, c) in slot.chunks_exact_mut(4).zip(v) {
        dst.copy_from_slice(&c.to_le_bytes());
    }
    Ok(())
}

/// Component-wise minimum and maximum over all elements of a FLOAT VEC3 accessor, as now in `buffers`.
fn bounds(buffers: &[Vec<u8>], layout: &AccessorLayout) -> Result<([f32; 3], [f32; 3]), String> {
    let mut min = [f32::INFINITY; 3];
    let mut max = [f32::NEG_INFINITY; 3];
    let buffer = layout.buffer.and_then(|b| buffers.get(b)).ok_or("internal error: accessor without a buffer")?;
    for j in 0..layout.count {
        let at = layout.start + j * layout.stride;
        let bytes = buffer.get(at..at + VEC3_SIZE).ok_or("internal error: accessor element outside its buffer")?;
        for (k, c) in bytes.chunks_exact(4).enumerate() {
            let v = f32::from_le_bytes([c[0], c[1], c[2], c[3]]);
            min[k] = min[k].min(v);
            max[k] = max[k].max(v);
        }
    }
    Ok((min, max))
}

/// Refuses to write a rewritten buffer over a file the output still references or over an input buffer
/// (unless the whole input is being replaced, which the caller allowed explicitly).
fn check_bin_target(backing: &GltfBacking, target: &Path, buffer: usize, replacing_input: bool) -> Result<(), String> {
    let dir = target.parent().unwrap_or_else(|| Path::new(""));
    for (k, b) in backing.buffers.iter().enumerate() {
        let (path, relative) = match &b.source {
            BufferSource::External { path, relative } => (Some(path), relative),
            BufferSource::Unloaded { relative: Some(relative) } => (None, relative),
            _ => continue,
        };
        if k == buffer {
            if !replacing_input && path.is_some_and(|p| super::same_file(p, target)) {
                return Err(format!(
                    "saving would overwrite {}, a buffer file of the input (choose another output name)",
                    target.display()
                ));
            }
            continue;
        }
        let kept = dir.join(relative);
        if super::same_file(&kept, target) || (!replacing_input && path.is_some_and(|p| super::same_file(p, target))) {
            return Err(format!(
                "saving would overwrite {}, a buffer file the model uses (choose another output name)",
                target.display()
            ));
        }
    }
    Ok(())
}

/// A GLB with the same chunks in the same order: the JSON chunk (edited and re-padded with spaces if `json`
/// is given, else verbatim), the BIN chunk from `buffers`, and other chunks verbatim.
fn assemble_glb(
    backing: &GltfBacking,
    chunks: &[Chunk],
    json: Option<Vec<u8>>,
    buffers: &[Vec<u8>],
) -> Result<Vec<u8>, String> {
    let json = json.map(|mut j| {
        while let Some(b' ' | 0) = j.last() {
            j.pop();
        }
        while !j.len().is_multiple_of(4) {
            j.push(b' ');
        }
        j
    });
    let mut parts: Vec<([u8; 4], &[u8])> = Vec::with_capacity(chunks.len());
    for chunk in chunks {
        let data: &[u8] = match &chunk.data {
            ChunkData::Json => json.as_deref().unwrap_or(&backing.json),
            ChunkData::Bin(b) => {
                buffers.get(*b).map(Vec::as_slice).ok_or("internal error: BIN chunk buffer missing")?
            }
            ChunkData::Raw(d) => d,
        };
        parts.push((chunk.kind, data));
    }
    let total = GLB_HEADER + parts.iter().map(|(_, d)| CHUNK_HEADER + d.len()).sum::<usize>();
    let total32 = u32::try_from(total).map_err(|_| format!("the GLB would be {total} bytes, more than 4 GiB"))?;
    let mut out = Vec::with_capacity(total);
    out.extend_from_slice(GLB_MAGIC);
    out.extend_from_slice(&2u32.to_le_bytes());
    out.extend_from_slice(&total32.to_le_bytes());
    for (kind, data) in parts {
        // Each chunk is shorter than the whole, which fits in u32.
        out.extend_from_slice(&(data.len() as u32).to_le_bytes());
        out.extend_from_slice(&kind);
        out.extend_from_slice(data);
    }
    Ok(out)
}

/// Unit tests of this module.
#[cfg(test)]
mod tests {
    use super::*;

    /// A one-triangle glTF JSON document whose buffer is the given URI (or the GLB BIN chunk if `None`).
    fn triangle_json(uri: Option<&str>, extra: &str) -> String {
        let uri = uri.map(|u| format!("\"uri\": \"{u}\", ")).unwrap_or_default();
        format!(
            r#"{{"asset": {{"version": "2.0"}}, {extra}
  "scenes": [{{"nodes": [0]}}], "nodes": [{{"mesh": 0, "translation": [1, 0, 0]}}],
  "meshes": [{{"primitives": [{{"attributes": {{"POSITION": 0}}}}]}}],
  "accessors": [{{"bufferView": 0, "componentType": 5126, "count": 3, "type": "VEC3",
                 "min": [0, 0, 0], "max": [1, 1, 0]}}],
  "bufferViews": [{{"buffer": 0, "byteLength": 36}}],
  "buffers": [{{{uri}"byteLength": 36}}]}}"#
        )
    }

    /// The 36 bytes of the triangle (0,0,0), (1,0,0), (0,1,0).
    fn triangle_bin() -> Vec<u8> {
        [0f32, 0., 0., 1., 0., 0., 0., 1., 0.].iter().flat_map(|v| v.to_le_bytes()).collect()
    }

    /// The backing of a parse.
    fn backing(raw: &RawMesh) -> &GltfBacking {
        match &raw.backing {
            Backing::Gltf(b) => b,
            _ => panic!("not a glTF backing"),
        }
    }

    /// A data-URI buffer decodes and the node translation is applied in f64.
    #[test]
    fn data_uri_triangle_loads_in_world_space() {
        let uri = format!(
            "data:application/octet-stream;base64,{}",
            base64::engine::general_purpose::STANDARD.encode(triangle_bin())
        );
        let text = triangle_json(Some(&uri), "");
        let raw = parse(text.as_bytes(), Path::new("t.gltf")).unwrap();
        assert_eq!(raw.positions, vec![DVec3::new(1., 0., 0.), DVec3::new(2., 0., 0.), DVec3::new(1., 1., 0.)]);
        assert_eq!(raw.triangles, vec![[0, 1, 2]]);
        assert!(raw.weld_exact);
        assert_eq!(backing(&raw).instances.len(), 1);
    }

    /// Nothing moved gives the input bytes; a move rewrites its element and only the bound that changed.
    #[test]
    fn unchanged_save_is_identical_and_moves_write_in_place() {
        let uri = format!(
            "data:application/octet-stream;base64,{}",
            base64::engine::general_purpose::STANDARD.encode(triangle_bin())
        );
        let text = triangle_json(Some(&uri), "");
        let raw = parse(text.as_bytes(), Path::new("t.gltf")).unwrap();
        let b = backing(&raw);
        let mut positions = raw.positions.clone();
        let normals = vec![DVec3::ZERO; 3];
        let mut moved = vec![false; 3];
        let ctx = SaveContext { positions: &positions, moved: &moved, normals: &normals, normal_changed: &moved };
        let files = write(b, &ctx, Path::new("/nonexistent/o.gltf")).unwrap();
        assert_eq!(files.len(), 1);
        assert_eq!(files[0].bytes, text.as_bytes());

        positions[2] = DVec3::new(1.0, 2.5, 0.0);
        moved[2] = true;
        let unchanged = vec![false; 3];
        let ctx = SaveContext { positions: &positions, moved: &moved, normals: &normals, normal_changed: &unchanged };
        let files = write(b, &ctx, Path::new("/nonexistent/o.gltf")).unwrap();
        let out = String::from_utf8(files[0].bytes.clone()).unwrap();
        assert!(out.contains("\"max\": [1, 2.5, 0]"), "{out}");
        assert!(out.contains("\"min\": [0, 0, 0]"), "{out}");
        let again = parse(out.as_bytes(), Path::new("t.gltf")).unwrap();
        assert_eq!(again.positions[2], DVec3::new(1.0, 2.5, 0.0));
        assert_eq!(again.positions[..2], raw.positions[..2]);
    }

    /// Draco and quantization cannot be decoded, so they are refused by name instead of loading garbage.
    #[test]
    fn geometry_compression_is_refused_clearly() {
        let text = triangle_json(Some("x.bin"), r#""extensionsRequired": ["KHR_draco_mesh_compression"],"#);
        let err = parse(text.as_bytes(), Path::new("t.gltf")).err().unwrap();
        assert!(err.contains("KHR_draco_mesh_compression"), "{err}");
        let text = triangle_json(Some("x.bin"), r#""extensionsRequired": ["KHR_mesh_quantization"],"#);
        assert!(parse(text.as_bytes(), Path::new("t.gltf")).err().unwrap().contains("KHR_mesh_quantization"));
    }

    /// A node hierarchy with a cycle would loop forever; it must be an error.
    #[test]
    fn node_cycles_are_an_error() {
        let text = r#"{"asset": {"version": "2.0"}, "scenes": [{"nodes": [0]}],
            "nodes": [{"children": [1]}, {"children": [0]}]}"#;
        let err = parse(text.as_bytes(), Path::new("t.gltf")).err().unwrap();
        assert!(err.contains("cycle"), "{err}");
    }

    /// Local normals invert the mesh normal computation, including the winding flip of mirrors.
    #[test]
    fn normals_follow_the_mesh_through_mirroring_transforms() {
        // A local triangle facing +z, mirrored in x: the mesh sees its world triangle facing -z.
        let mirror = DMat4::from_scale(DVec3::new(-1.0, 1.0, 1.0));
        assert_eq!(local_normal(mirror, DVec3::new(0.0, 0.0, -1.0)), Some([0.0, 0.0, 1.0]));
        // A non-uniform scale: world normals are M^-T n, so the local normal is M^T n normalized.
        let stretch = DMat4::from_scale(DVec3::new(2.0, 1.0, 1.0));
        let n = DVec3::new(1.0, 1.0, 0.0).normalize();
        let [x, y, z] = local_normal(stretch, n).unwrap();
        let want = DVec3::new(2.0, 1.0, 0.0).normalize();
        assert!((DVec3::new(x.into(), y.into(), z.into()) - want).length() < 1e-7);
        assert_eq!(local_normal(stretch, DVec3::ZERO), None);
    }

    /// The gltf crate's validation would panic on this; the pre-check turns it into an error.
    #[test]
    fn dangling_position_index_is_an_error() {
        let text = triangle_json(Some("x.bin"), "").replace("\"POSITION\": 0", "\"POSITION\": 7");
        let err = parse(text.as_bytes(), Path::new("t.gltf")).err().unwrap();
        assert!(err.contains("accessor 7"), "{err}");
    }

    /// Percent coding and URI classification of buffer references.
    #[test]
    fn buffer_uris_are_percent_coded_and_confined_to_the_folder() {
        assert_eq!(percent_decode("my%20data%2Bx.bin%"), b"my data+x.bin%".to_vec());
        assert_eq!(percent_encode("my data.bin"), "my%20data.bin");
        assert!(relative_path("http://example.com/a.bin").is_err());
        assert_eq!(relative_path("sub/a%20b.bin").unwrap(), PathBuf::from("sub/a b.bin"));
        for hostile in [
            "/etc/shadow",
            "../../../../etc/passwd",
            "..%2F..%2Fetc%2Fpasswd",
            "%2Fproc%2Fself%2Fenviron",
            "sub/../../x.bin",
            "C:/Windows/x.bin",
            "a\\..\\..\\b.bin",
            "file:///etc/passwd",
            "%2e%2e/x.bin",
        ] {
            assert!(relative_path(hostile).is_err(), "{hostile} was accepted");
        }
        assert!(decode_data_uri("data:application/octet-stream,abc").is_err());
        assert_eq!(decode_data_uri("data:application/gltf-buffer;base64,AAEC").unwrap().1, vec![0, 1, 2]);
    }

    /// Short or inconsistent GLB headers are errors, never out-of-bounds reads.
    #[test]
    fn glb_container_errors() {
        assert!(split_glb(b"glTF").is_err());
        let mut bad = b"glTF".to_vec();
        bad.extend_from_slice(&2u32.to_le_bytes());
        bad.extend_from_slice(&1000u32.to_le_bytes());
        assert!(split_glb(&bad).err().unwrap().contains("truncated"));
        let mut tiny = b"glTF".to_vec();
        tiny.extend_from_slice(&2u32.to_le_bytes());
        tiny.extend_from_slice(&4u32.to_le_bytes());
        assert!(split_glb(&tiny).is_err());
    }
}
