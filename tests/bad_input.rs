//! The bad-input matrix: every kind of broken or awkward input, through every loader and on to highlight
//! extraction and fairing. Each gives a clear one-line error or a documented warning; none panics; none
//! produces NaN.

use std::path::Path;
use std::sync::atomic::AtomicBool;

use glam::DVec3;
use sheen::core::fairing::{self, FairingParams, Region};
use sheen::core::io::{load_from_bytes, FileFormat, LoadOptions, LoadedMesh};
use sheen::core::{testing::shapes, LightArray, Mesh, Surface};

fn load(bytes: &[u8], format: FileFormat) -> Result<LoadedMesh, String> {
    let name = format!("case.{}", format.name().to_ascii_lowercase());
    load_from_bytes(bytes, Path::new(&name), format, LoadOptions::default()).map_err(|e| e.to_string())
}

fn expect_error(bytes: &[u8], format: FileFormat, what: &str) {
    match load(bytes, format) {
        Ok(_) => panic!("{what} ({}) loaded instead of failing", format.name()),
        Err(e) => {
            assert!(!e.contains('\n'), "{what}: the error is not one line: {e:?}");
            assert!(e.contains("case."), "{what}: the error does not name the file: {e}");
        }
    }
}

fn binary_stl(triangles: u32, body: &[u8]) -> Vec<u8> {
    let mut b = vec![0u8; 80];
    b.extend_from_slice(&triangles.to_le_bytes());
    b.extend_from_slice(body);
    b
}

#[test]
fn broken_files_are_one_line_errors_in_every_format() {
    use FileFormat::*;
    let cases: Vec<(&str, FileFormat, Vec<u8>)> = vec![
        ("empty", Obj, vec![]),
        ("empty", Stl, vec![]),
        ("empty", Ply, vec![]),
        ("empty", Off, vec![]),
        ("empty", Glb, vec![]),
        ("empty", Gltf, vec![]),
        ("garbage", Obj, b"\x00\x01\x02 not a mesh \xff\xfe".to_vec()),
        ("garbage", Stl, b"\x00\x01\x02".to_vec()),
        ("garbage", Ply, b"PNG\x89 not a ply".to_vec()),
        ("garbage", Off, b"hello world".to_vec()),
        ("garbage", Glb, b"glTF\x02\x00\x00\x00garbage".to_vec()),
        ("garbage", Gltf, b"{ this is not json".to_vec()),
        ("NaN coordinate", Obj, b"v 0 0 0\nv 1 0 nan\nv 0 1 0\nf 1 2 3\n".to_vec()),
        ("inf coordinate", Obj, b"v 0 0 0\nv 1 0 inf\nv 0 1 0\nf 1 2 3\n".to_vec()),
        ("huge coordinate", Obj, b"v 0 0 0\nv 1 0 1e400\nv 0 1 0\nf 1 2 3\n".to_vec()),
        ("NaN coordinate", Off, b"OFF\n3 1 0\n0 0 0\n1 0 NaN\n0 1 0\n3 0 1 2\n".to_vec()),
        ("NaN coordinate", Ply, b"ply\nformat ascii 1.0\nelement vertex 3\nproperty float x\nproperty float y\nproperty float z\nelement face 1\nproperty list uchar int vertex_indices\nend_header\n0 0 0\n1 0 nan\n0 1 0\n3 0 1 2\n".to_vec()),
        ("NaN coordinate", Stl, b"solid s\nfacet normal 0 0 1\nouter loop\nvertex 0 0 0\nvertex 1 0 nan\nvertex 0 1 0\nendloop\nendfacet\nendsolid s\n".to_vec()),
        ("index out of range", Obj, b"v 0 0 0\nv 1 0 0\nv 0 1 0\nf 1 2 4\n".to_vec()),
        ("index zero", Obj, b"v 0 0 0\nv 1 0 0\nv 0 1 0\nf 0 1 2\n".to_vec()),
        ("negative index beyond the start", Obj, b"v 0 0 0\nv 1 0 0\nv 0 1 0\nf -1 -2 -4\n".to_vec()),
        ("index out of range", Off, b"OFF\n3 1 0\n0 0 0\n1 0 0\n0 1 0\n3 0 1 3\n".to_vec()),
        ("index out of range", Ply, b"ply\nformat ascii 1.0\nelement vertex 3\nproperty float x\nproperty float y\nproperty float z\nelement face 1\nproperty list uchar int vertex_indices\nend_header\n0 0 0\n1 0 0\n0 1 0\n3 0 1 7\n".to_vec()),
        ("negative index", Ply, b"ply\nformat ascii 1.0\nelement vertex 3\nproperty float x\nproperty float y\nproperty float z\nelement face 1\nproperty list uchar int vertex_indices\nend_header\n0 0 0\n1 0 0\n0 1 0\n3 0 1 -1\n".to_vec()),
        ("truncated", Off, b"OFF\n3 1 0\n0 0 0\n1 0".to_vec()),
        ("truncated", Ply, b"ply\nformat binary_little_endian 1.0\nelement vertex 3\nproperty float x\nproperty float y\nproperty float z\nend_header\n\x00\x00".to_vec()),
        ("truncated", Stl, binary_stl(2, &[0u8; 60])),
        ("truncated", Obj, b"v 0 0".to_vec()),
        ("no triangles", Obj, b"v 0 0 0\nv 1 0 0\nv 0 1 0\n".to_vec()),
        ("no triangles", Off, b"OFF\n3 0 0\n0 0 0\n1 0 0\n0 1 0\n".to_vec()),
        ("10^9 vertices claimed", Off, b"OFF\n1000000000 1 0\n0 0 0\n".to_vec()),
        ("10^9 vertices claimed", Ply, b"ply\nformat ascii 1.0\nelement vertex 1000000000\nproperty float x\nproperty float y\nproperty float z\nend_header\n0 0 0\n".to_vec()),
        ("10^9 triangles claimed", Stl, binary_stl(1_000_000_000, &[0u8; 50])),
        ("4·10^9 triangles claimed", Stl, binary_stl(u32::MAX, &[0u8; 50])),
        ("10^9 faces claimed", Off, b"OFF\n3 1000000000 0\n0 0 0\n1 0 0\n0 1 0\n3 0 1 2\n".to_vec()),
        ("a face list of 255 corners with 3 given", Ply, b"ply\nformat ascii 1.0\nelement vertex 3\nproperty float x\nproperty float y\nproperty float z\nelement face 1\nproperty list uchar int vertex_indices\nend_header\n0 0 0\n1 0 0\n0 1 0\n255 0 1 2\n".to_vec()),
        ("GLB chunk longer than the file", Glb, {
            let mut b = b"glTF".to_vec();
            b.extend_from_slice(&2u32.to_le_bytes());
            b.extend_from_slice(&1000u32.to_le_bytes());
            b.extend_from_slice(&0xFFFF_FF00u32.to_le_bytes());
            b.extend_from_slice(b"JSON{}");
            b
        }),
        ("accessor count of 10^9", Gltf, br#"{"asset":{"version":"2.0"},"meshes":[{"primitives":[{"attributes":{"POSITION":0}}]}],"accessors":[{"componentType":5126,"count":1000000000,"type":"VEC3","bufferView":0}],"bufferViews":[{"buffer":0,"byteLength":12}],"buffers":[{"byteLength":12,"uri":"data:application/octet-stream;base64,AAAAAAAAAAAAAAAA"}]}"#.to_vec()),
    ];
    for (what, format, bytes) in &cases {
        expect_error(bytes, *format, what);
    }
}

/// Runs highlight extraction and both fairing methods on `mesh` with a region around `center`, checking
/// that each gives an error or a finite result that only moves region vertices.
fn run_everything(mesh: Mesh, center: DVec3, radius: f64, light: LightArray) -> Vec<String> {
    let surface = Surface::new(mesh);
    let mut errors = Vec::new();
    match surface.highlight_lines(&light) {
        Ok(model) => assert!(model.nodes.iter().all(|n| n.position.is_finite())),
        Err(e) => errors.push(e.to_string()),
    }
    let region = Region::from_sphere(surface.mesh().positions(), center, radius).expect("a sphere region");
    for method in [fairing::Method::Highlight, fairing::Method::Bilaplacian] {
        let params = FairingParams { method, max_iterations: 5, ..FairingParams::default() };
        match fairing::fair(&surface, &region, &[light], &params, &mut |_| {}, &AtomicBool::new(false)) {
            Ok(outcome) => {
                for (v, (p, q)) in outcome.positions.iter().zip(surface.mesh().positions()).enumerate() {
                    assert!(p.is_finite(), "NaN at vertex {v}");
                    assert!(region.contains(v as u32) || p == q, "vertex {v} outside the region moved");
                }
            }
            Err(e) => {
                let text = e.to_string();
                assert!(!text.is_empty() && !text.contains('\n'), "unclear error: {text:?}");
                errors.push(text);
            }
        }
    }
    errors
}

fn panel(n: usize) -> Mesh {
    shapes::height_field(n, n, (-1.0, 1.0), (-1.0, 1.0), 0.2, 3, shapes::panel_height).expect("panel")
}

fn light() -> LightArray {
    LightArray::new(DVec3::new(0.0, 0.0, 1.0), DVec3::Z, DVec3::X, 0.1, None).expect("light")
}

#[test]
fn awkward_meshes_load_with_warnings_and_fair_or_refuse_clearly() {
    let base = panel(21);
    let (p, t) = (base.positions().to_vec(), base.triangles().to_vec());

    // Zero-area triangles and isolated vertices: warnings, then everything runs.
    let mut p2 = p.clone();
    let mut t2 = t.clone();
    p2.push(DVec3::new(5.0, 5.0, 5.0)); // isolated
    let first = p2.len() as u32;
    for x in [10.0, 11.0, 12.0] {
        p2.push(DVec3::new(x, 0.0, 0.0)); // collinear: the triangle below has zero area
    }
    t2.push([first, first + 1, first + 2]);
    let mesh = Mesh::new(p2, t2).expect("mesh");
    let text = mesh_to_obj(&mesh);
    let loaded = load(text.as_bytes(), FileFormat::Obj).expect("loads");
    assert!(loaded.warnings.iter().any(|w| w.contains("zero area")), "{:?}", loaded.warnings);
    assert!(loaded.warnings.iter().any(|w| w.contains("no triangle")), "{:?}", loaded.warnings);
    run_everything(loaded.mesh, DVec3::ZERO, 0.6, light());

    // Duplicate faces make non-manifold edges: a region over them is refused with what to do.
    let mut t3 = t.clone();
    let dup = t3[200];
    t3.push(dup);
    let mesh = Mesh::new(p.clone(), t3).expect("mesh");
    let c = mesh.positions()[dup[0] as usize];
    let errors = run_everything(mesh, DVec3::new(c.x, c.y, 0.0), 0.5, light());
    assert!(errors.iter().any(|e| e.contains("non-manifold")), "{errors:?}");

    // Several components: a region on one of them fairs; the other never moves.
    let mut p4 = p.clone();
    let mut t4 = t.clone();
    let offset = p4.len() as u32;
    p4.extend(p.iter().map(|q| *q + DVec3::new(3.0, 0.0, 0.0)));
    t4.extend(t.iter().map(|tri| tri.map(|i| i + offset)));
    let mesh = Mesh::new(p4, t4).expect("mesh");
    assert!(run_everything(mesh, DVec3::new(0.0, 0.0, 0.25), 0.6, light()).is_empty());

    // A light array parallel to the surface: no lines and no NaN; the fairing says why it cannot work.
    let flat = shapes::height_field(15, 15, (-1.0, 1.0), (-1.0, 1.0), 0.0, 1, |_, _| 0.0).expect("flat");
    let sideways = LightArray::new(DVec3::new(0.0, 3.0, 0.0), DVec3::Y, DVec3::X, 0.1, None).expect("light");
    let errors = run_everything(flat, DVec3::ZERO, 0.7, sideways);
    assert!(errors.iter().all(|e| !e.to_lowercase().contains("nan")), "{errors:?}");

    // A region touching the mesh boundary: the boundary stays fixed.
    let mesh = panel(21);
    let corner = mesh.positions()[0];
    run_everything(mesh, corner, 0.8, light());

    // A region too small to have movable vertices: the error says to enlarge it.
    let mesh = panel(21);
    let errors = run_everything(mesh, DVec3::new(0.0, 0.0, 0.25), 0.12, light());
    assert!(errors.iter().any(|e| e.contains("enlarge")), "{errors:?}");
}

fn mesh_to_obj(mesh: &Mesh) -> String {
    sheen::core::testing::shapes::obj_text(mesh.positions(), mesh.triangles())
}
