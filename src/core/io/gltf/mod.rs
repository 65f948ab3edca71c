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
//!   local space; see `save::local_normal`). Unaffected vertices keep their normals, so flat-shaded seams stay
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
//!
//! # Layout
//!
//! This file holds the types both directions share (the backing a save needs, buffers, accessor layouts,
//! instances); `load` reads (the placed primitives through `loader::Loader`), `save` writes, and `uri`
//! decodes `data:` URIs and percent-coding and reads an external buffer confined to the file's folder.

use std::collections::HashMap;
use std::path::PathBuf;

use glam::DMat4;

mod load;
mod loader;
mod save;
mod uri;

pub(crate) use load::parse;
pub(crate) use save::write;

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

/// Unit tests of this module.
#[cfg(test)]
mod tests {
    use std::path::Path;

    use base64::Engine as _;
    use glam::DVec3;

    use super::load::split_glb;
    use super::save::local_normal;
    use super::uri::{decode_data_uri, percent_decode, percent_encode, relative_path};
    use super::*;
    use crate::core::io::{Backing, RawMesh, SaveContext};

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
    /// The kinds a caller can act on: convert the file, or know that a reference was refused for safety.
    #[test]
    fn compression_is_unsupported_and_escaping_uris_are_refused() {
        use crate::core::io::FormatError;
        let text = triangle_json(Some("x.bin"), r#""extensionsRequired": ["KHR_draco_mesh_compression"],"#);
        let err = parse(text.as_bytes(), Path::new("t.gltf")).err();
        assert!(matches!(err, Some(FormatError::Unsupported(_))), "{err:?}");
        for uri in ["../secret.bin", "/etc/passwd", "https://example.com/x.bin"] {
            let err = parse(triangle_json(Some(uri), "").as_bytes(), Path::new("t.gltf")).err();
            assert!(matches!(err, Some(FormatError::Refused(ref m)) if m.starts_with("buffer 0: ")), "{uri}: {err:?}");
        }
    }

    #[test]
    fn geometry_compression_is_refused_clearly() {
        let text = triangle_json(Some("x.bin"), r#""extensionsRequired": ["KHR_draco_mesh_compression"],"#);
        let err = parse(text.as_bytes(), Path::new("t.gltf")).err().unwrap().to_string();
        assert!(err.contains("KHR_draco_mesh_compression"), "{err}");
        let text = triangle_json(Some("x.bin"), r#""extensionsRequired": ["KHR_mesh_quantization"],"#);
        assert!(parse(text.as_bytes(), Path::new("t.gltf"))
            .err()
            .unwrap()
            .to_string()
            .contains("KHR_mesh_quantization"));
    }

    /// A node hierarchy with a cycle would loop forever; it must be an error.
    #[test]
    fn node_cycles_are_an_error() {
        let text = r#"{"asset": {"version": "2.0"}, "scenes": [{"nodes": [0]}],
            "nodes": [{"children": [1]}, {"children": [0]}]}"#;
        let err = parse(text.as_bytes(), Path::new("t.gltf")).err().unwrap().to_string();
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
        let err = parse(text.as_bytes(), Path::new("t.gltf")).err().unwrap().to_string();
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
        assert!(split_glb(&bad).err().unwrap().to_string().contains("truncated"));
        let mut tiny = b"glTF".to_vec();
        tiny.extend_from_slice(&2u32.to_le_bytes());
        tiny.extend_from_slice(&4u32.to_le_bytes());
        assert!(split_glb(&tiny).is_err());
    }
}
