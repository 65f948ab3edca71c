//! What the fuzz targets run (`fuzz/`), shared with the regression tests that replay what fuzzing found
//! (`tests/fuzz_regressions.rs`): each function feeds arbitrary bytes through a part of the core and checks
//! the invariants that must hold whatever the input. A violated invariant panics, which is what the fuzzer
//! reports; errors are the expected outcome for bad input.

use std::path::Path;
use std::sync::atomic::AtomicBool;

use glam::DVec3;

use crate::core::fairing::{self, FairingParams, Region};
use crate::core::io::{self, FileFormat, LoadOptions};
use crate::core::light::LightArray;
use crate::core::mesh::surface::Surface;
use crate::core::mesh::Mesh;

/// Loads `data` as a `format` file named `name`; a loaded mesh must be finite and consistent, and must
/// survive topology, normals and the highlight model.
pub fn exercise_loader(data: &[u8], format: FileFormat, name: &str) {
    let Ok(loaded) = io::load_from_bytes(data, Path::new(name), format, LoadOptions::default()) else { return };
    let mesh = &loaded.mesh;
    assert!(mesh.positions().iter().all(|p| p.is_finite()), "a loaded mesh has a non-finite coordinate");
    assert!(mesh.triangle_count() > 0, "a loaded mesh has no triangles");
    assert_eq!(loaded.source_of_vertex.len(), mesh.vertex_count());
    assert!(loaded.vertex_of_source.iter().all(|&v| (v as usize) < mesh.vertex_count()));
    check_surface(mesh.clone());
}

/// Builds the surface and the highlight lines of a light above the mesh.
fn check_surface(mesh: Mesh) -> Option<Surface> {
    // Large meshes cost the fuzzer time without finding more.
    if mesh.triangle_count() > 20_000 {
        return None;
    }
    let (min, max) = mesh.bounding_box();
    let surface = Surface::new(mesh);
    assert!(surface.normals().iter().all(|n| n.is_finite()), "a normal is not finite");
    let span = (max - min).length();
    let spacing = if span.is_finite() && span > 0.0 { span / 7.0 } else { 1.0 };
    let Ok(light) = LightArray::new(0.5 * (min + max) + DVec3::Z * span, DVec3::Z, DVec3::X, spacing, None) else {
        return Some(surface);
    };
    if let Ok(model) = surface.highlight_lines(&light) {
        assert!(model.nodes.iter().all(|n| n.position.is_finite()), "a highlight node is not finite");
        let nodes = model.nodes.len() as u32;
        assert!(model.segments.iter().all(|s| s.nodes[0] < nodes && s.nodes[1] < nodes));
    }
    Some(surface)
}

/// Parses `data` as LIGHT.json and as REGION.json (over a small fixed mesh).
pub fn exercise_json(data: &[u8]) {
    let Ok(text) = std::str::from_utf8(data) else { return };
    if let Ok(light) = LightArray::from_json(text) {
        assert!(light.spacing() > 0.0 && light.spacing().is_finite());
        assert!((light.plane_normal().length() - 1.0).abs() < 1e-9);
        assert!(light.direction().dot(light.plane_normal()).abs() < 1e-6);
        let back = LightArray::from_json(&serde_json::to_string(&light.to_json()).unwrap_or_default());
        assert!(back.is_ok(), "a valid light array does not round-trip: {back:?}");
    }
    let positions: Vec<DVec3> = (0..16).map(|i| DVec3::new(f64::from(i % 4), f64::from(i / 4), 0.0)).collect();
    let vertex_of_source: Vec<u32> = (0..16).collect();
    if let Ok(region) = Region::from_json(text, &positions, &vertex_of_source) {
        assert_eq!(region.flags().len(), positions.len());
    }
}

/// Reads little-endian numbers off the fuzzer's bytes.
struct Bytes<'a>(&'a [u8]);

impl Bytes<'_> {
    fn byte(&mut self) -> u8 {
        match self.0.split_first() {
            Some((&b, rest)) => {
                self.0 = rest;
                b
            }
            None => 0,
        }
    }

    /// A coordinate in −2 … 2 on a 1/64 grid (exact coincidences are likely, which is what breaks code).
    fn coordinate(&mut self) -> f64 {
        f64::from(self.byte() as i8) / 32.0
    }
}

/// Builds a small mesh (a height-field grid, then perturbed and partly re-wired by the bytes), a light and a
/// region from `data`, then runs highlight extraction and a short fairing of both methods.
pub fn exercise_pipeline(data: &[u8]) {
    let mut b = Bytes(data);
    let n = 4 + usize::from(b.byte() % 9);
    let mut positions = Vec::with_capacity(n * n);
    for j in 0..n {
        for i in 0..n {
            let (x, y) = (i as f64 / (n - 1) as f64, j as f64 / (n - 1) as f64);
            positions.push(DVec3::new(x + b.coordinate() / 16.0, y + b.coordinate() / 16.0, b.coordinate() / 4.0));
        }
    }
    let mut triangles = Vec::new();
    for j in 0..n - 1 {
        for i in 0..n - 1 {
            let a = (j * n + i) as u32;
            let (c, d) = (a + n as u32, a + n as u32 + 1);
            triangles.push([a, a + 1, d]);
            triangles.push([a, d, c]);
        }
    }
    // Re-wire a few corners: duplicates, folds and non-manifold fans.
    for _ in 0..usize::from(b.byte() % 4) {
        let t = usize::from(b.byte()) % triangles.len();
        let k = usize::from(b.byte() % 3);
        triangles[t][k] = u32::from(b.byte()) % positions.len() as u32;
    }
    let Ok(mesh) = Mesh::new(positions, triangles) else { return };
    let Some(surface) = check_surface(mesh) else { return };
    let normal = DVec3::new(b.coordinate(), b.coordinate(), 1.0 + b.coordinate().abs());
    let direction = DVec3::new(1.0 + b.coordinate(), b.coordinate(), b.coordinate());
    let spacing = 0.05 + f64::from(b.byte()) / 255.0 * 0.3;
    let Ok(light) = LightArray::new(DVec3::new(0.5, 0.5, 2.0), normal, direction, spacing, None) else { return };
    let center = DVec3::new(0.5 + b.coordinate() / 8.0, 0.5 + b.coordinate() / 8.0, 0.0);
    let radius = 0.2 + f64::from(b.byte()) / 255.0 * 0.6;
    let flat: Vec<DVec3> = surface.mesh().positions().iter().map(|p| DVec3::new(p.x, p.y, 0.0)).collect();
    let Ok(region) = Region::from_sphere(&flat, center, radius) else { return };
    exercise_irregularity(&surface, &light);
    for method in [fairing::Method::Highlight, fairing::Method::Bilaplacian] {
        let params = FairingParams { method, max_iterations: 3, ..FairingParams::default() };
        let outcome = fairing::fair(&surface, &region, &[light], &params, &mut |_| {}, &AtomicBool::new(false));
        if let Ok(outcome) = outcome {
            let before = surface.mesh().positions();
            assert_eq!(outcome.positions.len(), before.len());
            for (v, (p, q)) in outcome.positions.iter().zip(before).enumerate() {
                assert!(p.is_finite(), "fairing produced a non-finite position at vertex {v}");
                if !region.contains(v as u32) {
                    assert!(p == q, "fairing moved vertex {v} outside the region");
                }
            }
        }
    }
}

/// The irregularity finder on whatever lines the light gives: scores finite and non-negative, spots with
/// vertices of this mesh, and a suggestion that is an error or a region whose movable set holds the spot.
fn exercise_irregularity(surface: &Surface, light: &LightArray) {
    use crate::core::irregularity::{find_spots, score_lines, suggest_region, touching, widen_with_crossing_arrays};
    let Ok(model) = surface.highlight_lines(light) else { return };
    let mesh = surface.mesh();
    let scores = score_lines(mesh.positions(), surface.topology(), surface.normals(), &model);
    assert_eq!(scores.node_score.len(), model.nodes.len());
    assert!(scores.node_score.iter().all(|s| s.is_finite() && *s >= 0.0), "a score is negative or not finite");
    let spots = find_spots(surface.topology(), &[(&model, &scores)], 0.0, 3);
    for (i, spot) in spots.iter().enumerate() {
        assert!(spot.vertices.iter().all(|&v| (v as usize) < mesh.vertex_count()));
        let group = touching(&spots, i, mesh.positions());
        let own = group.len();
        let features = crate::core::irregularity::default_features(surface);
        let group = widen_with_crossing_arrays(surface, std::slice::from_ref(light), group, 0.1, &features);
        assert!(group.len() >= own && group[0] == spots[i], "widening keeps the chosen spot first");
        if let Ok(s) = suggest_region(mesh.positions(), surface.topology(), &group) {
            assert!(s.movable > 0 && s.region.len() >= s.movable);
        }
    }
}

/// A fixed folder for the file-system targets: `model/` holds a valid triangle buffer `tri.bin`, a link
/// `link.bin` to the `secret.bin` beside the folder (a different triangle), a sub-folder `sub/` and `lnk` (a
/// link to `model/` itself); `input.obj` is an input with a hard link `hard.obj`.
fn sandbox() -> Option<&'static std::path::Path> {
    static DIR: std::sync::OnceLock<Option<std::path::PathBuf>> = std::sync::OnceLock::new();
    DIR.get_or_init(|| {
        let root = std::env::temp_dir().join(format!("sheen-fuzz-{}", std::process::id()));
        let model = root.join("model");
        std::fs::create_dir_all(model.join("sub")).ok()?;
        let bin = |v: [f32; 9]| v.iter().flat_map(|c| c.to_le_bytes()).collect::<Vec<u8>>();
        std::fs::write(model.join("tri.bin"), bin([0., 0., 0., 1., 0., 0., 0., 1., 0.])).ok()?;
        std::fs::write(root.join("secret.bin"), bin([5., 5., 5., 6., 5., 5., 5., 6., 5.])).ok()?;
        #[cfg(unix)]
        {
            let _ = std::os::unix::fs::symlink(root.join("secret.bin"), model.join("link.bin"));
            let _ = std::os::unix::fs::symlink(&model, model.join("lnk"));
        }
        std::fs::write(model.join("input.obj"), "v 0 0 0\nv 1 0 0\nv 0 1 0\nf 1 2 3\n").ok()?;
        let _ = std::fs::hard_link(model.join("input.obj"), model.join("hard.obj"));
        Some(root)
    })
    .as_deref()
}

/// A glTF in the sandbox whose one buffer's URI is `data`: loading gives a mesh only from a file inside the
/// glTF's folder, never the secret beside it (through `..`, an absolute path, an encoding or a link).
pub fn exercise_buffer_uri(data: &[u8]) {
    let Some(root) = sandbox() else { return };
    let Ok(uri) = std::str::from_utf8(data) else { return };
    let json = format!(
        r#"{{"asset":{{"version":"2.0"}},"scene":0,"scenes":[{{"nodes":[0]}}],"nodes":[{{"mesh":0}}],
"meshes":[{{"primitives":[{{"attributes":{{"POSITION":0}}}}]}}],
"accessors":[{{"bufferView":0,"componentType":5126,"count":3,"type":"VEC3"}}],
"bufferViews":[{{"buffer":0,"byteLength":36}}],"buffers":[{{"uri":{},"byteLength":36}}]}}"#,
        serde_json::Value::String(uri.to_string())
    );
    let path = root.join("model").join("m.gltf");
    if let Ok(loaded) = io::load_from_bytes(json.as_bytes(), &path, FileFormat::Gltf, LoadOptions::default()) {
        assert!(
            loaded.mesh.positions().iter().all(|p| p.x < 4.0),
            "the URI {uri:?} read the secret outside the glTF's folder"
        );
    }
}

/// Two output names from `data` (split at the first NUL; `..` and roots dropped, so everything stays in the
/// sandbox) checked against the sandbox's input: when the check passes, the two are different files, neither
/// reaches the input, and writing them lands both and leaves no temporary.
pub fn exercise_output_paths(data: &[u8]) {
    let Some(root) = sandbox() else { return };
    let model = root.join("model");
    let text = String::from_utf8_lossy(data);
    let mut names = text.splitn(2, '\0').map(|s| {
        let clean: std::path::PathBuf = std::path::Path::new(s)
            .components()
            .filter(|c| matches!(c, std::path::Component::Normal(_) | std::path::Component::CurDir))
            .collect();
        model.join(clean)
    });
    let (Some(a), Some(b)) = (names.next(), names.next()) else { return };
    let input = model.join("input.obj");
    let before = std::fs::read(&input).unwrap_or_default();
    if io::check_output_paths(&[&a, &b], &[&input]).is_err() {
        return;
    }
    assert!(!io::same_file(&a, &b), "{a:?} and {b:?} passed as two outputs");
    assert!(!io::same_file(&a, &input) && !io::same_file(&b, &input), "an output reaches the input");
    let files = [
        io::OutputFile { path: a.clone(), bytes: b"a".to_vec() },
        io::OutputFile { path: b.clone(), bytes: b"b".to_vec() },
    ];
    if io::write_files_atomically(&files).is_ok() {
        assert_eq!(std::fs::read(&a).ok().as_deref(), Some(&b"a"[..]));
        assert_eq!(std::fs::read(&b).ok().as_deref(), Some(&b"b"[..]));
    }
    assert_eq!(std::fs::read(&input).unwrap_or_default(), before, "the input changed");
    for p in [&a, &b] {
        let keep = ["tri.bin", "input.obj", "hard.obj", "link.bin", "lnk", "sub"];
        if p.file_name().and_then(|n| n.to_str()).is_some_and(|n| !keep.contains(&n)) {
            let _ = std::fs::remove_file(p);
        }
    }
    for dir in [model.clone(), model.join("sub")] {
        for entry in std::fs::read_dir(&dir).into_iter().flatten().flatten() {
            let name = entry.file_name().to_string_lossy().into_owned();
            assert!(!name.contains(".sheen-"), "a temporary was left: {name}");
        }
    }
}
