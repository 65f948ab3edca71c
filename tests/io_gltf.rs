//! glTF 2.0 / GLB loading and byte-preserving saving, end to end through the public I/O API.
//!
//! Every file is built here from a hand-written JSON text and a little-endian binary buffer, so the expected
//! world positions can be computed by hand and the saved bytes compared one by one with the input.

use std::collections::{HashMap, HashSet};
use std::ops::Range;
use std::path::Path;

use base64::Engine as _;
use glam::DVec3;
use sheen::core::io::{load, load_from_bytes, FileFormat, LoadOptions, LoadedMesh, SaveOptions};
use sheen::core::mesh::normals::vertex_normals;
use sheen::core::Mesh;

/// Bytes per interleaved cube vertex: position, normal (12 each), uv (8), tangent (16).
const STRIDE: usize = 48;
/// Vertices of the cube split at its UV seams (4 per face).
const CUBE_VERTICES: usize = 24;
/// Byte offset of the cube's u16 indices in the buffer.
const INDEX_OFFSET: usize = CUBE_VERTICES * STRIDE;
/// Byte offset of the quad's positions in the buffer.
const QUAD_OFFSET: usize = INDEX_OFFSET + 36 * 2;
/// Length of the whole buffer.
const BIN_LENGTH: usize = QUAD_OFFSET + 4 * 12;
/// File vertices in load order: cube under node 0, quad under node 1, cube again under node 2.
const FILE_VERTICES: usize = CUBE_VERTICES + 4 + CUBE_VERTICES;

/// The cube's per-vertex data: position, normal, uv, tangent, and its triangles.
struct Cube {
    /// Corner positions, ±0.5 on every axis.
    positions: Vec<[f32; 3]>,
    /// Face normals.
    normals: Vec<[f32; 3]>,
    /// Per-face UVs.
    uvs: Vec<[f32; 2]>,
    /// Face tangents with handedness.
    tangents: Vec<[f32; 4]>,
    /// Two counter-clockwise triangles per face.
    indices: Vec<u16>,
}

/// A unit cube centred on the origin with four vertices per face, as exporters write it for UV seams.
fn cube() -> Cube {
    // (normal, u, v) with u × v = normal, so (0,1,2), (0,2,3) wind counter-clockwise seen from outside.
    let faces: [([f32; 3], [f32; 3], [f32; 3]); 6] = [
        ([1., 0., 0.], [0., 1., 0.], [0., 0., 1.]),
        ([-1., 0., 0.], [0., 0., 1.], [0., 1., 0.]),
        ([0., 1., 0.], [0., 0., 1.], [1., 0., 0.]),
        ([0., -1., 0.], [1., 0., 0.], [0., 0., 1.]),
        ([0., 0., 1.], [1., 0., 0.], [0., 1., 0.]),
        ([0., 0., -1.], [0., 1., 0.], [1., 0., 0.]),
    ];
    let mut c = Cube { positions: vec![], normals: vec![], uvs: vec![], tangents: vec![], indices: vec![] };
    for (f, (n, u, v)) in faces.iter().enumerate() {
        for (su, sv) in [(-1f32, -1f32), (1., -1.), (1., 1.), (-1., 1.)] {
            c.positions.push([0, 1, 2].map(|k| 0.5 * (n[k] + su * u[k] + sv * v[k])));
            c.normals.push(*n);
            c.uvs.push([(su + 1.) / 2., (sv + 1.) / 2.]);
            c.tangents.push([u[0], u[1], u[2], 1.]);
        }
        let b = 4 * f as u16;
        c.indices.extend([b, b + 1, b + 2, b, b + 2, b + 3]);
    }
    c
}

/// The quad drawn as a triangle strip: (0,0,0), (1,0,0), (0,1,0), (1,1,0).
const QUAD: [[f32; 3]; 4] = [[0., 0., 0.], [1., 0., 0.], [0., 1., 0.], [1., 1., 0.]];

/// The scene's binary buffer: interleaved cube vertices, cube indices, quad positions.
fn scene_bin() -> Vec<u8> {
    let c = cube();
    let mut bin = Vec::with_capacity(BIN_LENGTH);
    for i in 0..CUBE_VERTICES {
        let floats = c.positions[i].iter().chain(&c.normals[i]).chain(&c.uvs[i]).chain(&c.tangents[i]);
        bin.extend(floats.flat_map(|v| v.to_le_bytes()));
    }
    bin.extend(c.indices.iter().flat_map(|i| i.to_le_bytes()));
    bin.extend(QUAD.iter().flatten().flat_map(|v| v.to_le_bytes()));
    assert_eq!(bin.len(), BIN_LENGTH);
    bin
}

/// The scene's JSON text; `buffer` is inserted before the buffer's `byteLength` (a `"uri": ...,` or nothing).
///
/// Two meshes, three nodes (TRS root with a matrix child, and a second root placing the cube again), a
/// material with a texture, sampler and image, extras and an unknown extension, the cube with normals, UVs
/// and tangents, and a quad drawn as
/// a triangle strip plus a points primitive that loading skips.
fn scene_json(buffer: &str) -> String {
    r#"{
  "asset": {"version": "2.0", "generator": "sheen tests", "extras": {"note": "keep me"}},
  "extensionsUsed": ["EXT_sheen_test"],
  "scene": 0,
  "scenes": [{"name": "main", "nodes": [0, 2]}],
  "nodes": [
    {"name": "trs", "mesh": 0, "children": [1], "translation": [1, 2, 3], "rotation": [0, 0, 1, 0],
     "scale": [2, 2, 2], "extras": {"tag": "parent"}, "extensions": {"EXT_sheen_test": {"a": 1}}},
    {"name": "matrix", "mesh": 1, "matrix": [0.5, 0, 0, 0,  0, 0.5, 0, 0,  0, 0, 0.5, 0,  10, 0, 0, 1]},
    {"name": "again", "mesh": 0, "translation": [0, 0, -5]}
  ],
  "meshes": [
    {"name": "cube", "primitives": [
      {"attributes": {"POSITION": 0, "NORMAL": 1, "TEXCOORD_0": 2, "TANGENT": 3}, "indices": 4, "material": 0}]},
    {"name": "quad", "primitives": [
      {"attributes": {"POSITION": 5}, "mode": 5},
      {"attributes": {"POSITION": 5}, "mode": 0}]}
  ],
  "materials": [{"name": "paint", "pbrMetallicRoughness": {"baseColorFactor": [0.8, 0.1, 0.1, 1.0],
    "metallicFactor": 0.0, "baseColorTexture": {"index": 0, "texCoord": 0}}, "doubleSided": false}],
  "textures": [{"sampler": 0, "source": 0, "name": "flake"}],
  "samplers": [{"magFilter": 9729, "minFilter": 9987, "wrapS": 10497, "wrapT": 33648}],
  "images": [{"name": "flake", "uri": "data:image/png;base64,iVBORw0KGgoAAAANSUhEUgAAAAEAAAABCAYAAAAfFcSJAAAADUlEQVR42mP8z8BQDwAEhQGAhKmMIQAAAABJRU5ErkJggg=="}],
  "accessors": [
    {"bufferView": 0, "byteOffset": 0, "componentType": 5126, "count": 24, "type": "VEC3",
     "min": [-0.5, -0.5, -0.5], "max": [0.5, 0.5, 0.5]},
    {"bufferView": 0, "byteOffset": 12, "componentType": 5126, "count": 24, "type": "VEC3"},
    {"bufferView": 0, "byteOffset": 24, "componentType": 5126, "count": 24, "type": "VEC2"},
    {"bufferView": 0, "byteOffset": 32, "componentType": 5126, "count": 24, "type": "VEC4"},
    {"bufferView": 1, "componentType": 5123, "count": 36, "type": "SCALAR"},
    {"bufferView": 2, "componentType": 5126, "count": 4, "type": "VEC3", "min": [0, 0, 0], "max": [1, 1, 0]}
  ],
  "bufferViews": [
    {"buffer": 0, "byteOffset": 0, "byteLength": 1152, "byteStride": 48, "target": 34962},
    {"buffer": 0, "byteOffset": 1152, "byteLength": 72, "target": 34963},
    {"buffer": 0, "byteOffset": 1224, "byteLength": 48, "target": 34962}
  ],
  "buffers": [{BUFFER"byteLength": 1272}],
  "extras": {"app": {"answer": 42}}
}
"#
    .replace("BUFFER", buffer)
}

/// `text` with the single occurrence of `from` replaced by `to` (fails if it is not there exactly once).
fn replace_once(text: &str, from: &str, to: &str) -> String {
    assert_eq!(text.matches(from).count(), 1, "{from:?} must occur once");
    text.replacen(from, to, 1)
}

/// A GLB container: the JSON chunk padded with spaces, the BIN chunk padded with zeros, then `extra` chunks.
fn glb(json: &str, bin: &[u8], extra: &[([u8; 4], &[u8])]) -> Vec<u8> {
    let mut j = json.as_bytes().to_vec();
    while !j.len().is_multiple_of(4) {
        j.push(b' ');
    }
    let mut b = bin.to_vec();
    while !b.len().is_multiple_of(4) {
        b.push(0);
    }
    let mut chunks: Vec<([u8; 4], Vec<u8>)> = vec![(*b"JSON", j), (*b"BIN\0", b)];
    chunks.extend(extra.iter().map(|(k, d)| (*k, d.to_vec())));
    let total = 12 + chunks.iter().map(|(_, d)| 8 + d.len()).sum::<usize>();
    let mut out = b"glTF".to_vec();
    out.extend(2u32.to_le_bytes());
    out.extend((total as u32).to_le_bytes());
    for (kind, data) in chunks {
        out.extend((data.len() as u32).to_le_bytes());
        out.extend(kind);
        out.extend(data);
    }
    out
}

/// The chunks of a GLB, checking its header.
fn glb_chunks(bytes: &[u8]) -> Vec<([u8; 4], Vec<u8>)> {
    assert_eq!(&bytes[..4], b"glTF");
    assert_eq!(u32::from_le_bytes(bytes[4..8].try_into().unwrap()), 2);
    assert_eq!(u32::from_le_bytes(bytes[8..12].try_into().unwrap()) as usize, bytes.len());
    let mut at = 12;
    let mut out = vec![];
    while at < bytes.len() {
        let len = u32::from_le_bytes(bytes[at..at + 4].try_into().unwrap()) as usize;
        let kind: [u8; 4] = bytes[at + 4..at + 8].try_into().unwrap();
        out.push((kind, bytes[at + 8..at + 8 + len].to_vec()));
        at += 8 + len;
    }
    assert_eq!(at, bytes.len());
    out
}

/// World transform of each placement, written out by hand: node 0 is T(1,2,3)·Rz(180°)·S(2); node 1 is node 0
/// times T(10,0,0)·S(0.5); node 2 is T(0,0,-5).
fn node0(p: [f32; 3]) -> DVec3 {
    let [x, y, z] = p.map(f64::from);
    DVec3::new(1. - 2. * x, 2. - 2. * y, 3. + 2. * z)
}

/// Node 1's world transform, see [`node0`].
fn node1(p: [f32; 3]) -> DVec3 {
    let [x, y, z] = p.map(f64::from);
    DVec3::new(-19. - x, 2. - y, 3. + z)
}

/// Node 2's world transform, see [`node0`].
fn node2(p: [f32; 3]) -> DVec3 {
    let [x, y, z] = p.map(f64::from);
    DVec3::new(x, y, z - 5.)
}

/// The world position of every file vertex of the scene as built.
fn expected_world() -> Vec<DVec3> {
    let c = cube();
    let mut v: Vec<DVec3> = c.positions.iter().map(|&p| node0(p)).collect();
    v.extend(QUAD.iter().map(|&p| node1(p)));
    v.extend(c.positions.iter().map(|&p| node2(p)));
    v
}

/// Position of file vertex `i` in a loaded mesh.
fn file_position(m: &LoadedMesh, i: usize) -> DVec3 {
    m.mesh.positions()[m.vertex_of_source[i] as usize]
}

/// Checks the load of the scene: exact world positions, seams welded, cube closed, strip winding.
fn check_scene_load(m: &LoadedMesh) {
    assert_eq!(m.vertex_of_source.len(), FILE_VERTICES);
    for (i, want) in expected_world().iter().enumerate() {
        assert_eq!(file_position(m, i), *want, "file vertex {i}");
    }
    let first_cube: HashSet<u32> = m.vertex_of_source[..CUBE_VERTICES].iter().copied().collect();
    assert_eq!(first_cube.len(), 8, "the 24 seam vertices weld to 8 corners");
    assert_eq!(m.mesh.vertex_count(), 8 + 4 + 8);
    assert_eq!(m.mesh.triangle_count(), 12 + 2 + 12);
    let mut edges: HashMap<(u32, u32), usize> = HashMap::new();
    for t in &m.mesh.triangles()[..12] {
        for k in 0..3 {
            let (a, b) = (t[k], t[(k + 1) % 3]);
            *edges.entry((a.min(b), a.max(b))).or_default() += 1;
        }
    }
    assert_eq!(edges.len(), 18);
    assert!(edges.values().all(|&n| n == 2), "every cube edge is shared by two triangles: {edges:?}");
    let q = |i: usize| m.vertex_of_source[CUBE_VERTICES + i];
    let same_cycle = |t: [u32; 3], w: [u32; 3]| t == w || t == [w[1], w[2], w[0]] || t == [w[2], w[0], w[1]];
    assert!(same_cycle(m.mesh.triangles()[12], [q(0), q(1), q(2)]));
    assert!(same_cycle(m.mesh.triangles()[13], [q(1), q(3), q(2)]));
    assert!(m.warnings.iter().any(|w| w.contains("point")), "{:?}", m.warnings);
}

/// The moves every save test makes, in world space: the cube corner at local (-0.5, 0.5, 0.5) of node 0
/// (three seam vertices) and the quad's corner (1, 1, 0).
struct Moves {
    /// The mesh with the two vertices moved.
    mesh: Mesh,
    /// File vertices whose mesh vertex moved.
    moved: Vec<bool>,
}

/// New world position of the cube corner: local (-0.625, 0.5625, 0.75) under node 0.
const CORNER_TO: DVec3 = DVec3::new(2.25, 0.875, 4.5);
/// New world position of the quad corner: local (1.5, 1.25, 0.25) under node 1.
const QUAD_TO: DVec3 = DVec3::new(-20.5, 0.75, 3.25);

/// Applies the two moves to a loaded scene.
fn make_moves(m: &LoadedMesh) -> Moves {
    let c = cube();
    let corner = c.positions.iter().position(|p| *p == [-0.5, 0.5, 0.5]).unwrap();
    let corner_vertex = m.vertex_of_source[corner] as usize;
    let quad_vertex = m.vertex_of_source[CUBE_VERTICES + 3] as usize;
    let mut positions = m.mesh.positions().to_vec();
    positions[corner_vertex] = CORNER_TO;
    positions[quad_vertex] = QUAD_TO;
    let mut mesh = m.mesh.clone();
    mesh.set_positions(positions).unwrap();
    let moved = m.vertex_of_source.iter().map(|&v| v as usize == corner_vertex || v as usize == quad_vertex).collect();
    Moves { mesh, moved }
}

/// Checks a saved buffer against the original: only the moved POSITION elements and the NORMAL elements of
/// vertices whose mesh normal changed differ, and those hold the new mesh normal in node 0's local space.
///
/// (The moved corner's own area-weighted normal does not change: around a closed fan it does not depend on
/// the centre's position. Its neighbours' normals do.)
fn check_saved_bin(m: &LoadedMesh, moves: &Moves, old: &[u8], new: &[u8]) {
    assert_eq!(old.len(), new.len());
    let mut allowed: Vec<Range<usize>> = vec![];
    for j in 0..CUBE_VERTICES {
        if moves.moved[j] {
            allowed.push(j * STRIDE..j * STRIDE + 12);
        }
    }
    assert_eq!(allowed.len(), 3, "the corner is three seam vertices");
    allowed.push(QUAD_OFFSET + 36..QUAD_OFFSET + 48);
    for r in &allowed {
        assert_ne!(old[r.clone()], new[r.clone()], "moved POSITION bytes {r:?} must change");
    }
    let before = vertex_normals(&m.mesh);
    let after = vertex_normals(&moves.mesh);
    let mut normals_changed = 0;
    for j in 0..CUBE_VERTICES {
        let v = m.vertex_of_source[j] as usize;
        if before[v] == after[v] {
            continue;
        }
        normals_changed += 1;
        let at = j * STRIDE + 12;
        allowed.push(at..at + 12);
        // Node 0's linear part is Rz(180°)·2: local = normalize(Mᵀ n) = normalize(-nx, -ny, nz).
        let n = after[v];
        let want = DVec3::new(-n.x, -n.y, n.z).normalize();
        let got: Vec<f64> =
            new[at..at + 12].chunks(4).map(|c| f64::from(f32::from_le_bytes(c.try_into().unwrap()))).collect();
        assert!((DVec3::new(got[0], got[1], got[2]) - want).length() < 1e-6, "normal {j}: {got:?} vs {want}");
    }
    assert!(normals_changed > 0, "the normals around the moved corner are recomputed");
    for (b, (x, y)) in old.iter().zip(new).enumerate() {
        if x != y {
            assert!(allowed.iter().any(|r| r.contains(&b)), "byte {b} changed: {x} -> {y}");
        }
    }
}

/// Byte ranges in the scene JSON `text` of the cube's and the quad's POSITION `min` and `max` arrays.
fn bounds_spans(text: &str) -> Vec<Range<usize>> {
    ["[-0.5, -0.5, -0.5]", "[0.5, 0.5, 0.5]", "[0, 0, 0]", "[1, 1, 0]"]
        .iter()
        .map(|s| {
            assert_eq!(text.matches(s).count(), 1, "{s}");
            let at = text.find(s).unwrap();
            at..at + s.len()
        })
        .collect()
}

/// Checks that `new` is `old` with only the JSON values at `spans` (sorted byte ranges of `old`, each an
/// array or a string) replaced, and returns the replacement texts.
fn json_replacements(old: &str, new: &str, spans: &[Range<usize>]) -> Vec<String> {
    let (mut p_old, mut p_new) = (0, 0);
    let mut out = vec![];
    for s in spans {
        let keep = &old[p_old..s.start];
        assert_eq!(&new[p_new..p_new + keep.len()], keep, "text before byte {} must be kept", s.start);
        p_new += keep.len();
        let close = match new.as_bytes()[p_new] {
            b'[' => new[p_new..].find(']').unwrap() + 1,
            b'"' => new[p_new + 1..].find('"').unwrap() + 2,
            other => panic!("unexpected value start {:?}", other as char),
        };
        out.push(new[p_new..p_new + close].to_string());
        p_new += close;
        p_old = s.end;
    }
    assert_eq!(&new[p_new..], &old[p_old..], "text after the last edit must be kept");
    out
}

/// Checks the bounds texts of a save: the cube's min and max and the quad's max changed to the new local
/// bounds, the quad's min (unchanged by the move) kept as it was.
fn check_bounds_texts(texts: &[String]) {
    let parse = |t: &str| serde_json::from_str::<Vec<f64>>(t).unwrap();
    let close = |t: &str, want: [f64; 3]| {
        let got = parse(t);
        assert!(got.iter().zip(want).all(|(g, w)| (g - w).abs() < 1e-6), "{t} vs {want:?}");
    };
    close(&texts[0], [-0.625, -0.5, -0.5]);
    close(&texts[1], [0.5, 0.5625, 0.75]);
    assert_eq!(texts[2], "[0, 0, 0]");
    close(&texts[3], [1.5, 1.25, 0.25]);
}

/// Checks a reload of the moved save: the moved vertices are where they were put (within f32 precision),
/// the second placement of the cube follows its shared corner, and every other vertex is bit-identical.
fn check_reload(original: &LoadedMesh, moves: &Moves, reloaded: &LoadedMesh) {
    assert_eq!(reloaded.vertex_of_source.len(), FILE_VERTICES);
    for i in 0..FILE_VERTICES {
        let got = file_position(reloaded, i);
        let want = if i >= CUBE_VERTICES + 4 && moves.moved[i - CUBE_VERTICES - 4] {
            // Node 2 shows the same mesh: its copy of the corner moved in local space too.
            Some(node2([-0.625, 0.5625, 0.75]))
        } else if moves.moved[i] {
            Some(moves.mesh.positions()[original.vertex_of_source[i] as usize])
        } else {
            None
        };
        match want {
            Some(w) => assert!((got - w).length() < 1e-5, "file vertex {i}: {got} vs {w}"),
            None => assert_eq!(got, file_position(original, i), "file vertex {i} must not move"),
        }
    }
}

/// Loads a scene file from disk and checks it with [`check_scene_load`].
fn load_checked(path: &Path) -> LoadedMesh {
    let m = load(path, LoadOptions::default()).unwrap();
    check_scene_load(&m);
    m
}

/// The full GLB scene: exact world positions on load, byte-identical unchanged save, minimal moved save.
#[test]
fn glb_loads_world_positions_and_saves_only_what_moved() {
    let dir = tempfile::tempdir().unwrap();
    let json = scene_json("");
    let bin = scene_bin();
    let extra: &[u8] = &[1, 2, 3, 4, 5, 6, 7, 8];
    let input = glb(&json, &bin, &[(*b"XTRA", extra)]);
    let path = dir.path().join("scene.glb");
    std::fs::write(&path, &input).unwrap();
    let m = load_checked(&path);
    assert_eq!(m.format, FileFormat::Glb);

    let same = dir.path().join("same.glb");
    m.save(&m.mesh, &same, SaveOptions::default()).unwrap();
    assert_eq!(std::fs::read(&same).unwrap(), input, "a save with nothing moved is byte-identical");

    let moves = make_moves(&m);
    let out = dir.path().join("moved.glb");
    m.save(&moves.mesh, &out, SaveOptions::default()).unwrap();
    let saved = std::fs::read(&out).unwrap();
    let chunks = glb_chunks(&saved);
    assert_eq!(chunks.len(), 3);
    assert_eq!(chunks[0].0, *b"JSON");
    assert_eq!(chunks[0].1.len() % 4, 0);
    assert_eq!(chunks[1].0, *b"BIN\0");
    assert_eq!(chunks[2], (*b"XTRA", extra.to_vec()), "unknown chunks are copied verbatim");
    let new_json = std::str::from_utf8(&chunks[0].1).unwrap().trim_end_matches(' ');
    let texts = json_replacements(&json, new_json, &bounds_spans(&json));
    check_bounds_texts(&texts);
    check_saved_bin(&m, &moves, &bin, &chunks[1].1);
    check_reload(&m, &moves, &load(&out, LoadOptions::default()).unwrap());
}

/// External buffers: a changed buffer becomes `<stem>.bin` next to the output and only its uri changes.
#[test]
fn gltf_with_external_buffer_writes_a_new_bin_next_to_the_output() {
    let dir = tempfile::tempdir().unwrap();
    let json = scene_json(r#""uri": "my%20data.bin", "#);
    let bin = scene_bin();
    let path = dir.path().join("scene.gltf");
    std::fs::write(&path, &json).unwrap();
    std::fs::write(dir.path().join("my data.bin"), &bin).unwrap();
    let m = load_checked(&path);
    assert_eq!(m.format, FileFormat::Gltf);

    let same = dir.path().join("same.gltf");
    m.save(&m.mesh, &same, SaveOptions::default()).unwrap();
    assert_eq!(std::fs::read(&same).unwrap(), json.as_bytes(), "a save with nothing moved is byte-identical");
    assert!(!dir.path().join("same.bin").exists(), "an unchanged buffer is not written again");
    check_scene_load(&load(&same, LoadOptions::default()).unwrap());

    let moves = make_moves(&m);
    let out = dir.path().join("moved.gltf");
    m.save(&moves.mesh, &out, SaveOptions::default()).unwrap();
    let new_json = std::fs::read_to_string(&out).unwrap();
    let mut spans = bounds_spans(&json);
    let uri = "\"my%20data.bin\"";
    let at = json.find(uri).unwrap();
    spans.push(at..at + uri.len());
    spans.sort_by_key(|r| r.start);
    let texts = json_replacements(&json, &new_json, &spans);
    // The buffers come after the accessors in the text, so the uri is the last edit.
    check_bounds_texts(&texts[..4]);
    assert_eq!(texts[4], "\"moved.bin\"");
    assert_eq!(std::fs::read(dir.path().join("my data.bin")).unwrap(), bin, "the input buffer is untouched");
    check_saved_bin(&m, &moves, &bin, &std::fs::read(dir.path().join("moved.bin")).unwrap());
    check_reload(&m, &moves, &load(&out, LoadOptions::default()).unwrap());
}

/// Embedded buffers: the data URI is re-encoded in place and no extra file appears.
#[test]
fn gltf_with_data_uri_buffer_is_re_encoded_in_place() {
    let dir = tempfile::tempdir().unwrap();
    let bin = scene_bin();
    let engine = base64::engine::general_purpose::STANDARD;
    let uri = format!("\"data:application/octet-stream;base64,{}\"", engine.encode(&bin));
    let json = scene_json(&format!("\"uri\": {uri}, "));
    let path = dir.path().join("embedded.gltf");
    std::fs::write(&path, &json).unwrap();
    let m = load_checked(&path);

    let same = dir.path().join("same.gltf");
    m.save(&m.mesh, &same, SaveOptions::default()).unwrap();
    assert_eq!(std::fs::read(&same).unwrap(), json.as_bytes());

    let moves = make_moves(&m);
    let out = dir.path().join("moved.gltf");
    m.save(&moves.mesh, &out, SaveOptions::default()).unwrap();
    let new_json = std::fs::read_to_string(&out).unwrap();
    let mut spans = bounds_spans(&json);
    let at = json.find(&uri).unwrap();
    spans.push(at..at + uri.len());
    let texts = json_replacements(&json, &new_json, &spans);
    check_bounds_texts(&texts[..4]);
    let payload = texts[4].trim_matches('"').strip_prefix("data:application/octet-stream;base64,").unwrap();
    check_saved_bin(&m, &moves, &bin, &engine.decode(payload).unwrap());
    check_reload(&m, &moves, &load(&out, LoadOptions::default()).unwrap());
    let outputs: Vec<_> = std::fs::read_dir(dir.path()).unwrap().map(|e| e.unwrap().file_name()).collect();
    assert_eq!(outputs.len(), 3, "no extra buffer file: {outputs:?}");
}

/// Without scenes every mesh is loaded once with the identity transform, and the user is told.
#[test]
fn a_file_without_scenes_loads_every_mesh_once_untransformed() {
    let bin = scene_bin();
    let json = replace_once(
        &scene_json(""),
        r#""scene": 0,
  "scenes": [{"name": "main", "nodes": [0, 2]}],"#,
        "",
    );
    let m =
        load_from_bytes(&glb(&json, &bin, &[]), Path::new("x.glb"), FileFormat::Glb, LoadOptions::default()).unwrap();
    assert!(m.warnings.iter().any(|w| w.contains("no scene")), "{:?}", m.warnings);
    assert_eq!(m.vertex_of_source.len(), CUBE_VERTICES + 4);
    let c = cube();
    for (i, p) in c.positions.iter().chain(QUAD.iter()).enumerate() {
        assert_eq!(file_position(&m, i), DVec3::from_array(p.map(f64::from)));
    }
}

/// Loads `bytes` as a GLB (or as glTF JSON) and returns the error message, failing if it loads.
fn load_error(bytes: &[u8], name: &str) -> String {
    let format = FileFormat::from_path(Path::new(name)).unwrap();
    match load_from_bytes(bytes, Path::new(name), format, LoadOptions::default()) {
        Ok(_) => panic!("{name} should not load"),
        Err(e) => e.to_string(),
    }
}

/// Each kind of broken file gives an error whose message names the problem.
#[test]
fn malformed_files_are_errors_with_a_message() {
    let json = scene_json("");
    let bin = scene_bin();
    let good = glb(&json, &bin, &[]);

    let e = load_error(&good[..good.len() - 10], "t.glb");
    assert!(e.contains("truncated"), "{e}");
    assert!(load_error(&good[..30], "t.glb").contains("truncated"));
    assert!(load_error(&good[..6], "t.glb").contains("truncated"));
    assert!(load_error(b"this is not a mesh at all", "g.glb").contains("JSON"));
    assert!(load_error(b"glTF\x02\0\0\0\xff\xff\xff\x7fgarbage", "g.glb").contains("truncated"));
    assert!(load_error(b"glTF\x01\0\0\0\x0c\0\0\0", "g.glb").contains("version"));
    assert!(load_error(b"{ \"asset\": ", "g.gltf").contains("JSON"));
    assert!(load_error(json.as_bytes(), "nobin.gltf").contains("uri"));

    let dir = tempfile::tempdir().unwrap();
    let missing = dir.path().join("missing.gltf");
    std::fs::write(&missing, scene_json(r#""uri": "absent.bin", "#)).unwrap();
    let e = load(&missing, LoadOptions::default()).unwrap_err().to_string();
    assert!(e.contains("absent.bin") && e.contains("missing.gltf"), "{e}");

    let short = glb(&json, &bin[..1000], &[]);
    assert!(load_error(&short, "s.glb").contains("truncated"));

    let too_many = replace_once(&json, r#""count": 4,"#, r#""count": 400,"#);
    let e = load_error(&glb(&too_many, &bin, &[]), "c.glb");
    assert!(e.contains("accessor 5"), "{e}");
    let outside =
        replace_once(&json, r#""byteOffset": 1224, "byteLength": 48"#, r#""byteOffset": 1260, "byteLength": 48"#);
    let e = load_error(&glb(&outside, &bin, &[]), "o.glb");
    assert!(e.contains("buffer view 2"), "{e}");
    let wide = replace_once(&json, r#""byteStride": 48"#, r#""byteStride": 52"#);
    assert!(load_error(&glb(&wide, &bin, &[]), "w.glb").contains("accessor"));

    let no_position = replace_once(
        &json,
        r#"{"attributes": {"POSITION": 5}, "mode": 5}"#,
        r#"{"attributes": {"TEXCOORD_0": 2}, "mode": 5}"#,
    );
    assert!(load_error(&glb(&no_position, &bin, &[]), "p.glb").contains("POSITION"));
    let draco = replace_once(
        &json,
        r#""extensionsUsed""#,
        r#""extensionsRequired": ["KHR_draco_mesh_compression"], "extensionsUsed""#,
    );
    assert!(load_error(&glb(&draco, &bin, &[]), "d.glb").contains("KHR_draco_mesh_compression"));
    let quantized = replace_once(
        &json,
        r#""extensionsUsed""#,
        r#""extensionsRequired": ["KHR_mesh_quantization"], "extensionsUsed""#,
    );
    assert!(load_error(&glb(&quantized, &bin, &[]), "q.glb").contains("KHR_mesh_quantization"));

    let mut bad_index = bin.clone();
    bad_index[INDEX_OFFSET..INDEX_OFFSET + 2].copy_from_slice(&99u16.to_le_bytes());
    assert!(load_error(&glb(&json, &bad_index, &[]), "i.glb").contains("out of range"));
}

/// Truncations, bit flips and absurd numbers anywhere in a file give Ok or Err, never a panic.
#[test]
fn damaged_files_never_panic() {
    let json = scene_json("");
    let good = glb(&json, &scene_bin(), &[]);
    for len in (0..good.len()).step_by(13) {
        let _ = load_from_bytes(&good[..len], Path::new("t.glb"), FileFormat::Glb, LoadOptions::default());
    }
    // Flip bytes all over the header, the JSON and the buffer.
    for at in (0..good.len()).step_by(7) {
        for flip in [0x01u8, 0x10, 0x80, 0xff] {
            let mut bad = good.clone();
            bad[at] ^= flip;
            let _ = load_from_bytes(&bad, Path::new("t.glb"), FileFormat::Glb, LoadOptions::default());
        }
    }
    // Replace every digit of the JSON in turn by a 9, making counts, offsets and indices absurd.
    for (at, _) in json.char_indices().filter(|(_, c)| c.is_ascii_digit()) {
        let mut text = json.clone();
        text.replace_range(at..at + 1, "9");
        let _ = load_from_bytes(
            &glb(&text, &scene_bin(), &[]),
            Path::new("t.glb"),
            FileFormat::Glb,
            LoadOptions::default(),
        );
    }
}
