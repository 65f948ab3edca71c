//! Loading glTF / GLB: the container, the buffers, the scene's placements and the triangle primitives.

use crate::core::io::FormatError;
use std::collections::{BTreeSet, HashMap};
use std::panic::{catch_unwind, AssertUnwindSafe};
use std::path::Path;

use glam::{DMat4, DQuat, DVec3};
use gltf::json;
use gltf::mesh::Mode;

use super::loader::Loader;
use super::uri::{decode_data_uri, read_confined, relative_path};
use super::*;
use crate::core::io::{Backing, RawMesh};

/// Parses a glTF JSON or GLB file (told apart by the GLB magic, whatever the extension) into its file
/// vertices and triangles; `path` locates external buffers.
pub(crate) fn parse(bytes: &[u8], path: &Path) -> Result<RawMesh, FormatError> {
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
pub(super) fn finish(
    container: Container,
    json_bytes: Vec<u8>,
    document: &gltf::Document,
    buffers: Vec<BufferData>,
    path: &Path,
) -> Result<RawMesh, FormatError> {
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
pub(super) fn split_glb(bytes: &[u8]) -> Result<(Container, Vec<u8>), FormatError> {
    if bytes.len() < GLB_HEADER {
        return Err(FormatError::Malformed(format!(
            "truncated GLB: {} bytes is shorter than the 12-byte header",
            bytes.len()
        )));
    }
    let version = read_u32(bytes, 4);
    if version != 2 {
        return Err(FormatError::Unsupported(format!("GLB version {version} is not supported (only glTF 2.0)")));
    }
    let declared = read_u32(bytes, 8) as usize;
    if declared > bytes.len() {
        return Err(FormatError::Malformed(format!(
            "truncated GLB: the header declares {declared} bytes, the file has {}",
            bytes.len()
        )));
    }
    if declared < GLB_HEADER + CHUNK_HEADER {
        return Err(FormatError::Malformed(format!(
            "malformed GLB: the header declares a length of {declared} bytes, too short for a chunk"
        )));
    }
    let mut chunks = Vec::new();
    let mut json = None;
    let mut at = GLB_HEADER;
    while at < declared {
        if declared - at < CHUNK_HEADER {
            return Err(FormatError::Malformed(format!(
                "truncated GLB: chunk {} at byte {at} has an incomplete header",
                chunks.len()
            )));
        }
        let length = read_u32(bytes, at) as usize;
        let kind: [u8; 4] = [bytes[at + 4], bytes[at + 5], bytes[at + 6], bytes[at + 7]];
        let data_start = at + CHUNK_HEADER;
        if length > declared - data_start {
            return Err(FormatError::Malformed(format!(
                "truncated GLB: chunk {} declares {length} bytes, only {} remain",
                chunks.len(),
                declared - data_start
            )));
        }
        let data = bytes[data_start..data_start + length].to_vec();
        if chunks.is_empty() {
            if kind != CHUNK_JSON {
                return Err(FormatError::Malformed("malformed GLB: the first chunk is not the JSON chunk".into()));
            }
            json = Some(data);
            chunks.push(Chunk { kind, data: ChunkData::Json });
        } else {
            if kind == CHUNK_JSON {
                return Err(FormatError::Malformed("malformed GLB: more than one JSON chunk".into()));
            }
            chunks.push(Chunk { kind, data: ChunkData::Raw(data) });
        }
        at = data_start + length;
    }
    let json = json.ok_or_else(|| FormatError::Malformed("malformed GLB: no JSON chunk".into()))?;
    Ok((Container::Glb { chunks }, json))
}

/// The little-endian `u32` at `at`; the caller has checked that four bytes are there.
pub(super) fn read_u32(bytes: &[u8], at: usize) -> u32 {
    let mut b = [0u8; 4];
    b.copy_from_slice(&bytes[at..at + 4]);
    u32::from_le_bytes(b)
}

/// Deserialises the JSON text (a byte order mark and GLB padding of spaces or NULs are tolerated).
pub(super) fn parse_root(text: &[u8]) -> Result<json::Root, FormatError> {
    let mut t = text.strip_prefix(&[0xEF, 0xBB, 0xBF]).unwrap_or(text);
    while let Some((&last, rest)) = t.split_last() {
        if last == 0 || last.is_ascii_whitespace() {
            t = rest;
        } else {
            break;
        }
    }
    json::deserialize::from_slice(t).map_err(|e| FormatError::Malformed(format!("invalid glTF JSON: {e}")))
}

/// Refuses documents Sheen cannot read correctly: glTF 1, geometry-compressing extensions, and anything the
/// `gltf` crate's validation rejects (dangling indices, invalid enums, ...), except the rules that do not
/// matter for geometry (a missing or malformed POSITION `min`/`max`, required extensions about materials).
pub(super) fn check_document(root: &json::Root) -> Result<(), FormatError> {
    use gltf::json::validation::Validate;
    if !root.asset.version.starts_with("2.") {
        return Err(FormatError::Unsupported(format!(
            "glTF version {} is not supported (only glTF 2.0)",
            root.asset.version
        )));
    }
    for required in &root.extensions_required {
        if let Some((name, what)) = UNSUPPORTED_GEOMETRY_EXTENSIONS.iter().find(|(n, _)| *n == required.as_str()) {
            return Err(FormatError::Unsupported(format!(
                "the file requires {name} ({what}), which Sheen cannot read; decode it first"
            )));
        }
    }
    // The crate's validation indexes the POSITION accessor before checking the index, so check it first.
    for (m, mesh) in root.meshes.iter().enumerate() {
        for (p, primitive) in mesh.primitives.iter().enumerate() {
            let position = primitive.attributes.get(&json::validation::Checked::Valid(gltf::Semantic::Positions));
            if let Some(index) = position {
                if index.value() >= root.accessors.len() {
                    return Err(FormatError::BadReference(format!(
                        "mesh {m} primitive {p}: POSITION refers to accessor {index}, but the file has {} accessors",
                        root.accessors.len()
                    )));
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
        return Err(FormatError::Malformed("invalid glTF: the document could not be validated".into()));
    }
    match problems.len() {
        0 => Ok(()),
        1 => Err(FormatError::Malformed(format!("invalid glTF: {}", problems[0]))),
        n => Err(FormatError::Malformed(format!("invalid glTF: {} (and {} more problems)", problems[0], n - 1))),
    }
}

/// What [`load_buffers`] gives: the buffers, which one took the BIN chunk, and the BIN data if none did.
pub(super) type LoadedBuffers = (Vec<BufferData>, Option<usize>, Option<Vec<u8>>);

/// The buffers that the loaded geometry reads: those behind the POSITION, NORMAL and index accessors
/// (sparse parts included) of the triangle primitives that the scene places. Only these are loaded, so a
/// buffer nothing loads (perhaps naming a device or a private file) is never opened.
pub(super) fn used_buffers(document: &gltf::Document) -> Result<BTreeSet<usize>, FormatError> {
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
pub(super) fn load_buffers(
    document: &gltf::Document,
    mut bin: Option<Vec<u8>>,
    is_glb: bool,
    path: &Path,
    used: &BTreeSet<usize>,
) -> Result<LoadedBuffers, FormatError> {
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
                    return Err(FormatError::Malformed(format!("buffer {i} has no uri")));
                }
                if let Some(first) = bin_user {
                    return Err(FormatError::Malformed(format!(
                        "buffers {first} and {i} both claim the GLB BIN chunk"
                    )));
                }
                let bytes = bin.take().ok_or_else(|| {
                    FormatError::BadReference(format!("buffer {i} refers to the GLB BIN chunk, but the file has none"))
                })?;
                bin_user = Some(i);
                (bytes, BufferSource::Bin)
            }
            gltf::buffer::Source::Uri(uri) if !used.contains(&i) => {
                let relative = if uri.starts_with("data:") { None } else { relative_path(uri).ok() };
                (Vec::new(), BufferSource::Unloaded { relative })
            }
            gltf::buffer::Source::Uri(uri) if uri.starts_with("data:") => {
                let (prefix, bytes) = decode_data_uri(uri).map_err(|e| e.context(format!("buffer {i}")))?;
                (bytes, BufferSource::DataUri { prefix })
            }
            gltf::buffer::Source::Uri(uri) => {
                let relative = relative_path(uri).map_err(|e| e.context(format!("buffer {i}")))?;
                let (file, bytes) =
                    read_confined(dir, &relative, buffer.length()).map_err(|e| e.context(format!("buffer {i}")))?;
                (bytes, BufferSource::External { path: file, relative })
            }
        };
        if bytes.len() < buffer.length() && !matches!(source, BufferSource::Unloaded { .. }) {
            return Err(FormatError::Malformed(format!(
                "buffer {i} is truncated: it declares {} bytes but holds {}",
                buffer.length(),
                bytes.len()
            )));
        }
        buffers.push(BufferData { bytes, source });
    }
    Ok((buffers, bin_user, bin))
}

/// The meshes to load with their world transforms and placing nodes, in load order: the default scene's
/// (else scene 0's) nodes depth-first in document order, or every mesh once when there is no scene.
pub(super) fn placements<'d>(
    document: &'d gltf::Document,
    warnings: &mut Vec<String>,
) -> Result<Vec<(Option<usize>, DMat4, gltf::Mesh<'d>)>, FormatError> {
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
            return Err(FormatError::TooLarge(
                "the node hierarchy is too large (nodes are reachable along too many paths)".into(),
            ));
        }
        path.truncate(depth);
        if path.contains(&node.index()) {
            return Err(FormatError::BadReference(format!(
                "node {} is its own ancestor (the node hierarchy has a cycle)",
                node.index()
            )));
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
pub(super) fn local_matrix(node: &gltf::Node<'_>) -> Result<DMat4, FormatError> {
    Ok(match node.transform() {
        gltf::scene::Transform::Matrix { matrix } => DMat4::from_cols_array_2d(&matrix.map(|c| c.map(f64::from))),
        gltf::scene::Transform::Decomposed { translation, rotation, scale } => {
            let [x, y, z, w] = rotation.map(f64::from);
            let q = DQuat::from_xyzw(x, y, z, w);
            let len = q.length();
            if !(len > 0.0 && len.is_finite()) {
                return Err(FormatError::NotFinite(format!(
                    "node {} has a zero or non-finite rotation quaternion",
                    node.index()
                )));
            }
            DMat4::from_scale_rotation_translation(
                DVec3::from_array(scale.map(f64::from)),
                q / len,
                DVec3::from_array(translation.map(f64::from)),
            )
        }
    })
}

/// Runs a read through the `gltf` crate's reader, turning a panic (which the bounds checks before it should
/// make impossible) into `None`, so a malformed file can never bring the program down.
pub(super) fn guarded<T>(f: impl FnOnce() -> Option<T>) -> Option<T> {
    catch_unwind(AssertUnwindSafe(f)).ok().flatten()
}

/// The byte range `(start, length)` of a buffer view within its buffer, checked against the buffer's bytes.
pub(super) fn view_range(view: &gltf::buffer::View<'_>, buffers: &[BufferData]) -> Result<(usize, usize), FormatError> {
    let buffer = view.buffer().index();
    let have = buffers.get(buffer).map_or(0, |b| b.bytes.len());
    let end = view.offset().checked_add(view.length());
    match end {
        Some(end) if end <= have => Ok((view.offset(), view.length())),
        _ => Err(FormatError::Refused(format!(
            "buffer view {} (bytes {}..+{}) lies outside buffer {buffer}, which has {have} bytes",
            view.index(),
            view.offset(),
            view.length()
        ))),
    }
}

/// Checks that `count` elements of `size` bytes, `stride` apart from `offset`, fit in a view of `length`.
pub(super) fn check_span(
    what: &str,
    offset: usize,
    stride: usize,
    size: usize,
    count: usize,
    length: usize,
) -> Result<(), FormatError> {
    if stride < size {
        return Err(FormatError::Malformed(format!(
            "{what}: byteStride {stride} is less than the element size {size}"
        )));
    }
    let end = count
        .checked_sub(1)
        .and_then(|c| c.checked_mul(stride))
        .and_then(|b| b.checked_add(offset))
        .and_then(|b| b.checked_add(size));
    match end {
        Some(end) if end <= length => Ok(()),
        Some(end) => Err(FormatError::Malformed(format!(
            "{what} reaches byte {end} of its buffer view, which has only {length} bytes"
        ))),
        None => Err(FormatError::Malformed(format!(
            "{what} has an impossible size (count {count}, offset {offset}, stride {stride})"
        ))),
    }
}

/// Checks that everything `accessor` reads (its elements and, if sparse, its indices and values) lies inside
/// the buffers, with strides no smaller than the elements, and returns where its elements are.
pub(super) fn check_accessor(
    accessor: &gltf::Accessor<'_>,
    buffers: &[BufferData],
) -> Result<AccessorLayout, FormatError> {
    let what = format!("accessor {}", accessor.index());
    let count = accessor.count();
    if count == 0 {
        return Err(FormatError::Malformed(format!("{what} has count 0")));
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
            return Err(FormatError::Malformed(format!(
                "{what}: sparse count {n} is not between 1 and the accessor's count {count}"
            )));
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
