//! Regression tests for hostile or careless inputs and outputs, one group per class of failure an adversarial
//! run found against the release binary: glTF buffers that reach outside their folder, outputs written in
//! the wrong order or over each other and over inputs, links followed by the benchmark's case writer,
//! temporaries left behind, a quadratic weld, a closed mesh collapsed, nonsense light indices, extreme
//! scales, and valid glTF `extras` refused.

use std::path::{Path, PathBuf};
use std::process::{Command, Output};
use std::time::Instant;

use glam::DVec3;
use sheen::core::io::{load, LoadOptions, SaveOptions};
use sheen::core::testing::shapes;

fn sheen(args: &[&str]) -> Output {
    Command::new(env!("CARGO_BIN_EXE_sheen")).args(args).output().expect("run sheen")
}

fn s(p: &Path) -> &str {
    p.to_str().expect("utf-8 path")
}

fn stderr(o: &Output) -> String {
    String::from_utf8_lossy(&o.stderr).into_owned()
}

/// Sorted names in a folder.
fn entries(dir: &Path) -> Vec<String> {
    let mut v: Vec<String> = std::fs::read_dir(dir)
        .expect("ls")
        .map(|e| e.expect("entry").file_name().to_string_lossy().into_owned())
        .collect();
    v.sort();
    v
}

/// The panel with a dent near the middle (so that a fairing moves vertices).
fn dented_panel(n: usize) -> sheen::core::Mesh {
    let height =
        |x: f64, y: f64| shapes::panel_height(x, y) - 0.012 * (-((x - 0.1).powi(2) + y * y) / 0.15f64.powi(2)).exp();
    shapes::height_field(n, n, (-1.0, 1.0), (-1.0, 1.0), 0.3, 9, height).expect("mesh")
}

/// A mesh as OBJ text (shortest round-trip coordinates).
fn obj_text(mesh: &sheen::core::Mesh) -> String {
    sheen::core::testing::shapes::obj_text(mesh.positions(), mesh.triangles())
}

/// The dented panel as OBJ text.
fn panel_obj(n: usize) -> String {
    obj_text(&dented_panel(n))
}

const LIGHT: &str = r#"{"origin":[0,0,1.0],"plane_normal":[0,0,1],"direction":[0.9578262852211513,0.28734788556634544,0],"spacing":0.04}"#;
const REGION: &str = r#"{"sphere":{"center":[0.1,0.0,0.0],"radius":0.45}}"#;

/// A panel OBJ, a light and a region in `dir`.
fn panel_case(dir: &Path) -> (PathBuf, PathBuf, PathBuf) {
    let mesh = dir.join("panel.obj");
    std::fs::write(&mesh, panel_obj(25)).expect("write");
    let light = dir.join("light.json");
    std::fs::write(&light, LIGHT).expect("write");
    let region = dir.join("region.json");
    std::fs::write(&region, REGION).expect("write");
    (mesh, light, region)
}

/// The panel as a glTF with its positions and indices in the external buffer `bin_name`.
fn panel_gltf(dir: &Path, name: &str, bin_name: &str) -> PathBuf {
    let mesh = dented_panel(25);
    let mut bin = Vec::new();
    let (mut lo, mut hi) = ([f32::INFINITY; 3], [f32::NEG_INFINITY; 3]);
    for p in mesh.positions() {
        for (k, c) in p.to_array().iter().enumerate() {
            let c = *c as f32;
            lo[k] = lo[k].min(c);
            hi[k] = hi[k].max(c);
            bin.extend(c.to_le_bytes());
        }
    }
    let positions_len = bin.len();
    for t in mesh.triangles() {
        for &i in t {
            bin.extend(i.to_le_bytes());
        }
    }
    let json = format!(
        r#"{{"asset":{{"version":"2.0"}},"scene":0,"scenes":[{{"nodes":[0]}}],"nodes":[{{"mesh":0}}],
"meshes":[{{"primitives":[{{"attributes":{{"POSITION":0}},"indices":1}}]}}],
"accessors":[{{"bufferView":0,"componentType":5126,"count":{},"type":"VEC3","min":{:?},"max":{:?}}},
{{"bufferView":1,"componentType":5125,"count":{},"type":"SCALAR"}}],
"bufferViews":[{{"buffer":0,"byteOffset":0,"byteLength":{positions_len}}},
{{"buffer":0,"byteOffset":{positions_len},"byteLength":{}}}],
"buffers":[{{"uri":"{bin_name}","byteLength":{}}}]}}"#,
        mesh.vertex_count(),
        lo,
        hi,
        mesh.triangle_count() * 3,
        bin.len() - positions_len,
        bin.len()
    );
    std::fs::write(dir.join(bin_name), &bin).expect("write bin");
    let path = dir.join(name);
    std::fs::write(&path, json).expect("write gltf");
    path
}

/// One triangle, its positions in buffer 0; `buffers` is the JSON text of the buffers array.
fn triangle_gltf(buffers: &str) -> String {
    format!(
        r#"{{"asset":{{"version":"2.0"}},"scene":0,"scenes":[{{"nodes":[0]}}],"nodes":[{{"mesh":0}}],
"meshes":[{{"primitives":[{{"attributes":{{"POSITION":0}}}}]}}],
"accessors":[{{"bufferView":0,"componentType":5126,"count":3,"type":"VEC3"}}],
"bufferViews":[{{"buffer":0,"byteLength":36}}],"buffers":{buffers}}}"#
    )
}

/// The 36 bytes of the triangle (0,0,0), (1,0,0), (0,1,0).
fn triangle_bin() -> Vec<u8> {
    [0f32, 0., 0., 1., 0., 0., 0., 1., 0.].iter().flat_map(|v| v.to_le_bytes()).collect()
}

fn load_err(path: &Path) -> String {
    match load(path, LoadOptions::default()) {
        Ok(_) => panic!("{} loaded", path.display()),
        Err(e) => e.to_string(),
    }
}

// ---- 1. glTF buffer URIs are confined to the glTF file's folder ----

#[test]
fn gltf_buffer_uris_cannot_reach_outside_the_files_folder() {
    let root = tempfile::tempdir().expect("tempdir");
    let secret = root.path().join("secret.bin");
    std::fs::write(&secret, b"-----BEGIN OPENSSH PRIVATE KEY----- and more bytes than thirty-six").expect("write");
    let dir = root.path().join("model");
    std::fs::create_dir(&dir).expect("mkdir");
    std::os::unix::fs::symlink(&secret, dir.join("link.bin")).expect("symlink");
    std::os::unix::fs::symlink(root.path(), dir.join("up")).expect("symlink");
    let absolute = secret.to_str().expect("utf-8").to_string();
    let encoded = absolute.replace('/', "%2F");
    for uri in [
        absolute.as_str(),
        &encoded,
        "../secret.bin",
        "..%2Fsecret.bin",
        "%2E%2E/secret.bin",
        "link.bin",
        "up/secret.bin",
        "/proc/self/environ",
    ] {
        let path = dir.join("m.gltf");
        std::fs::write(&path, triangle_gltf(&format!(r#"[{{"uri":"{uri}","byteLength":36}}]"#))).expect("write");
        let e = load_err(&path);
        assert!(e.contains("refused"), "{uri}: {e}");
    }
}

#[test]
fn gltf_buffers_are_regular_files_read_up_to_their_declared_length() {
    let dir = tempfile::tempdir().expect("tempdir");
    let path = dir.path().join("m.gltf");
    // A FIFO would block a plain open forever.
    let fifo = dir.path().join("pipe.bin");
    assert!(Command::new("mkfifo").arg(&fifo).status().expect("mkfifo").success());
    std::fs::write(&path, triangle_gltf(r#"[{"uri":"pipe.bin","byteLength":36}]"#)).expect("write");
    let e = load_err(&path);
    assert!(e.contains("not a regular file"), "{e}");
    // Shorter than declared: refused without reading a huge allocation.
    std::fs::write(dir.path().join("short.bin"), &triangle_bin()[..20]).expect("write");
    std::fs::write(&path, triangle_gltf(r#"[{"uri":"short.bin","byteLength":36}]"#)).expect("write");
    assert!(load_err(&path).contains("shorter"), "a short buffer loaded");
    std::fs::write(&path, triangle_gltf(r#"[{"uri":"short.bin","byteLength":900000000000000}]"#)).expect("write");
    assert!(load_err(&path).contains("shorter"), "a buffer declaring 900 TB loaded");
    // Longer than declared: only the declared bytes are read.
    let mut long = triangle_bin();
    long.extend(vec![7u8; 1000]);
    std::fs::write(dir.path().join("long.bin"), &long).expect("write");
    std::fs::write(&path, triangle_gltf(r#"[{"uri":"long.bin","byteLength":36}]"#)).expect("write");
    let loaded = load(&path, LoadOptions::default()).expect("load");
    assert_eq!(loaded.mesh.vertex_count(), 3);
}

#[test]
fn gltf_buffers_no_loaded_primitive_uses_are_never_opened() {
    let dir = tempfile::tempdir().expect("tempdir");
    std::fs::write(dir.path().join("tri.bin"), triangle_bin()).expect("write");
    let path = dir.path().join("m.gltf");
    // An unused /dev/zero allocated until the address space ran out; an unused private file leaked.
    for unused in ["/dev/zero", "/etc/shadow", "../../../../etc/passwd", "http://example.com/x.bin"] {
        let buffers =
            format!(r#"[{{"uri":"tri.bin","byteLength":36}},{{"uri":"{unused}","byteLength":1000000000000}}]"#);
        std::fs::write(&path, triangle_gltf(&buffers)).expect("write");
        let t = Instant::now();
        let loaded = load(&path, LoadOptions::default()).unwrap_or_else(|e| panic!("{unused}: {e}"));
        assert_eq!(loaded.mesh.vertex_count(), 3);
        assert!(t.elapsed().as_secs_f64() < 5.0, "{unused} was read");
        // Saving it keeps the unused buffer's URI as it is and writes nothing from it.
        let mut moved = loaded.mesh.clone();
        let mut p = moved.positions().to_vec();
        p[1].x = 2.0;
        moved.set_positions(p).expect("positions");
        let out = dir.path().join("out.gltf");
        loaded.save(&moved, &out, SaveOptions::default()).expect("save");
        let text = std::fs::read_to_string(&out).expect("read");
        assert!(text.contains(unused), "{text}");
        assert_eq!(std::fs::read(dir.path().join("out.bin")).expect("bin").len(), 36);
    }
}

// ---- 2. every output is checked first and all land together ----

#[test]
fn fair_writes_no_mesh_when_the_report_cannot_be_written() {
    let dir = tempfile::tempdir().expect("tempdir");
    let (mesh, light, region) = panel_case(dir.path());
    let out = dir.path().join("o.obj");
    let base = ["fair", s(&mesh), "--region", s(&region), "--light", s(&light), "--out", s(&out)];
    let missing = dir.path().join("nodir/r.json");
    let o = sheen(&[&base[..], &["--report", s(&missing)]].concat());
    assert_eq!(o.status.code(), Some(1), "{}", stderr(&o));
    assert!(stderr(&o).contains("does not exist"), "{}", stderr(&o));
    assert!(!out.exists(), "the mesh was written before the report failed");
    // The report named through another spelling of the mesh's path.
    let same = dir.path().join(".").join("o.obj");
    let o = sheen(&[&base[..], &["--report", s(&same)]].concat());
    assert_eq!(o.status.code(), Some(1), "{}", stderr(&o));
    assert!(!out.exists());
    // A report path that is a folder.
    std::fs::create_dir(dir.path().join("r.json")).expect("mkdir");
    let o = sheen(&[&base[..], &["--report", s(&dir.path().join("r.json"))]].concat());
    assert_eq!(o.status.code(), Some(1), "{}", stderr(&o));
    assert!(!out.exists());
    assert_eq!(entries(dir.path()), vec!["light.json", "panel.obj", "r.json", "region.json"]);
}

#[test]
fn inspect_refuses_one_output_named_twice() {
    let dir = tempfile::tempdir().expect("tempdir");
    let (mesh, light, _) = panel_case(dir.path());
    let spots = dir.path().join("sp.json");
    let o = sheen(&[
        "inspect",
        s(&mesh),
        "--light",
        s(&light),
        "--out",
        s(&spots),
        "--suggest",
        s(&dir.path().join(".").join("sp.json")),
    ]);
    assert_eq!(o.status.code(), Some(1), "{}", stderr(&o));
    assert!(stderr(&o).contains("same file"), "{}", stderr(&o));
    assert!(!spots.exists());
}

// ---- 3. an input reached through another path is never replaced ----

#[test]
fn outputs_never_replace_an_input_through_a_hard_link_or_a_buffer_name() {
    let dir = tempfile::tempdir().expect("tempdir");
    let (mesh, light, region) = panel_case(dir.path());
    let link = dir.path().join("same.obj");
    std::fs::hard_link(&mesh, &link).expect("hard link");
    let before = std::fs::read(&mesh).expect("read");
    let o = sheen(&["fair", s(&mesh), "--region", s(&region), "--light", s(&light), "--out", s(&link)]);
    assert_eq!(o.status.code(), Some(1), "{}", stderr(&o));
    assert!(stderr(&o).contains("input"), "{}", stderr(&o));
    assert_eq!(std::fs::read(&mesh).expect("read"), before);

    // A glTF save writes o.bin next to o.gltf: here o.bin is the light array given as input.
    let gltf = panel_gltf(dir.path(), "panel.gltf", "panel.bin");
    let light_bin = dir.path().join("o.bin");
    std::fs::write(&light_bin, LIGHT).expect("write");
    let out = dir.path().join("o.gltf");
    let o = sheen(&["fair", s(&gltf), "--region", s(&region), "--light", s(&light_bin), "--out", s(&out)]);
    assert_eq!(o.status.code(), Some(1), "{}", stderr(&o));
    assert_eq!(std::fs::read_to_string(&light_bin).expect("read"), LIGHT, "the light input was overwritten");
    assert!(!out.exists());

    // The output's buffer name is the input's own buffer.
    let out = dir.path().join("panel-out.gltf");
    let own = panel_gltf(dir.path(), "m.gltf", "panel-out.bin");
    let own_bin = std::fs::read(dir.path().join("panel-out.bin")).expect("read");
    let o = sheen(&["fair", s(&own), "--region", s(&region), "--light", s(&light), "--out", s(&out)]);
    assert_eq!(o.status.code(), Some(1), "{}", stderr(&o));
    assert_eq!(std::fs::read(dir.path().join("panel-out.bin")).expect("read"), own_bin);
    assert!(!out.exists());

    // The buffer's target is a folder: neither the glTF nor its buffer is written.
    std::fs::create_dir(dir.path().join("q.bin")).expect("mkdir");
    let out = dir.path().join("q.gltf");
    let o = sheen(&["fair", s(&gltf), "--region", s(&region), "--light", s(&light), "--out", s(&out)]);
    assert_eq!(o.status.code(), Some(1), "{}", stderr(&o));
    assert!(!out.exists(), "q.gltf was written without its buffer");

    // And a plain glTF fair writes both.
    let out = dir.path().join("fine.gltf");
    let o = sheen(&["fair", s(&gltf), "--region", s(&region), "--light", s(&light), "--out", s(&out)]);
    assert!(o.status.success(), "{}", stderr(&o));
    assert!(out.exists() && dir.path().join("fine.bin").exists());
}

// ---- 4. the benchmark's case writer never follows links ----

#[test]
fn bench_write_cases_replaces_planted_links_instead_of_following_them() {
    let dir = tempfile::tempdir().expect("tempdir");
    let victim = dir.path().join("victim.txt");
    std::fs::write(&victim, b"precious").expect("write");
    let root = dir.path().join("cases");
    let case = root.join("coarse-gauss");
    std::fs::create_dir_all(&case).expect("mkdir");
    std::os::unix::fs::symlink(&victim, case.join("clean.obj")).expect("symlink");
    let o = sheen(&["bench", "quality", "--filter", "coarse-gauss", "--max-iter", "1", "--write-cases", s(&root)]);
    assert!(o.status.success(), "{}", stderr(&o));
    assert_eq!(std::fs::read(&victim).expect("read"), b"precious", "the link was followed");
    let meta = std::fs::symlink_metadata(case.join("clean.obj")).expect("meta");
    assert!(meta.is_file(), "clean.obj is still a link");
    assert!(load(&case.join("clean.obj"), LoadOptions::default()).is_ok());
    // A case folder that is itself a link is refused.
    std::fs::remove_dir_all(&case).expect("rm");
    let elsewhere = dir.path().join("elsewhere");
    std::fs::create_dir(&elsewhere).expect("mkdir");
    std::os::unix::fs::symlink(&elsewhere, &case).expect("symlink");
    let o = sheen(&["bench", "quality", "--filter", "coarse-gauss", "--max-iter", "1", "--write-cases", s(&root)]);
    assert_eq!(o.status.code(), Some(1), "{}", stderr(&o));
    assert!(entries(&elsewhere).is_empty());
}

// ---- 5. no temporary is left behind ----

#[test]
fn saves_leave_no_temporaries_and_clear_those_of_killed_processes() {
    let dir = tempfile::tempdir().expect("tempdir");
    let (mesh, light, region) = panel_case(dir.path());
    // What a process killed between naming and renaming its temporary left (its pid no longer runs).
    let stale = dir.path().join(".o.obj.sheen-4194999-1700000000000000000-0.tmp");
    std::fs::write(&stale, vec![0u8; 4096]).expect("write");
    let out = dir.path().join("o.obj");
    let report = dir.path().join("r.json");
    let o = sheen(&[
        "fair",
        s(&mesh),
        "--region",
        s(&region),
        "--light",
        s(&light),
        "--out",
        s(&out),
        "--report",
        s(&report),
    ]);
    assert!(o.status.success(), "{}", stderr(&o));
    assert_eq!(entries(dir.path()), vec!["light.json", "o.obj", "panel.obj", "r.json", "region.json"]);
}

// ---- 6. the weld is not quadratic, and warns about a tolerance as large as the edges ----

#[test]
fn weld_of_a_dense_cluster_is_fast_and_a_huge_tolerance_warns() {
    let dir = tempfile::tempdir().expect("tempdir");
    // 30000 vertices inside one 1e-7 cube: the old grid compared every pair (quadratic).
    let mut text = String::new();
    let mut seed = 7u64;
    let mut next = || {
        seed = seed.wrapping_mul(6364136223846793005).wrapping_add(1442695040888963407);
        (seed >> 11) as f64 / (1u64 << 53) as f64 * 1e-7
    };
    for _ in 0..30000 {
        text.push_str(&format!("v {:?} {:?} {:?}\n", next(), next(), next()));
    }
    text.push_str("v 1 0 0\nv 0 1 0\nf 30001 30002 1\n");
    let path = dir.path().join("cluster.obj");
    std::fs::write(&path, text).expect("write");
    let t = Instant::now();
    let loaded = load(&path, LoadOptions { weld_tolerance: Some(1e-6) }).expect("load");
    assert!(t.elapsed().as_secs_f64() < 20.0, "the weld took {:?}", t.elapsed());
    assert_eq!(loaded.mesh.vertex_count(), 3);
    // A tolerance far above the edge length (a mm/m slip) is named as such.
    let panel = dir.path().join("panel.obj");
    std::fs::write(&panel, panel_obj(9)).expect("write");
    let o = sheen(&["info", s(&panel), "--weld", "0.2"]);
    assert!(o.status.success(), "{}", stderr(&o));
    assert!(stderr(&o).contains("times the mean edge length"), "{}", stderr(&o));
    let o = sheen(&["info", s(&panel), "--weld", "10"]);
    assert_eq!(o.status.code(), Some(1));
    assert!(stderr(&o).contains("smaller --weld"), "{}", stderr(&o));
    // A tolerance below the coordinates' precision (saturated cell indices) merges nothing.
    let loaded = load(&panel, LoadOptions { weld_tolerance: Some(1e-300) }).expect("load");
    assert_eq!(loaded.mesh.vertex_count(), 81);
}

// ---- 7. a region without a fixed border is refused ----

#[test]
fn fairing_a_region_that_covers_a_whole_closed_mesh_is_refused() {
    let dir = tempfile::tempdir().expect("tempdir");
    let sphere = shapes::uv_sphere(DVec3::ZERO, 1.0, 16, 24).expect("sphere");
    let text = obj_text(&sphere);
    let mesh = dir.path().join("sphere.obj");
    std::fs::write(&mesh, text).expect("write");
    let region = dir.path().join("all.json");
    std::fs::write(&region, r#"{"sphere":{"center":[0,0,0],"radius":5}}"#).expect("write");
    let light = dir.path().join("light.json");
    std::fs::write(&light, LIGHT).expect("write");
    for method in ["bilaplacian", "highlight"] {
        let out = dir.path().join(format!("{method}.obj"));
        let o = sheen(&[
            "fair",
            s(&mesh),
            "--region",
            s(&region),
            "--light",
            s(&light),
            "--out",
            s(&out),
            "--method",
            method,
        ]);
        assert_eq!(o.status.code(), Some(1), "{method}: {}", stderr(&o));
        assert!(stderr(&o).contains("fixed border"), "{}", stderr(&o));
        assert!(!out.exists());
    }
}

// ---- 8. light indices beyond i32 are refused ----

#[test]
fn light_arrays_numbering_sources_beyond_i32_are_refused() {
    let dir = tempfile::tempdir().expect("tempdir");
    let mesh = dir.path().join("panel.obj");
    std::fs::write(&mesh, panel_obj(9)).expect("write");
    for light in [
        r#"{"origin":[0,0,1],"plane_normal":[0,0,1],"direction":[1,0,0],"spacing":1e-300}"#,
        r#"{"origin":[1e300,0,1],"plane_normal":[0,0,1],"direction":[1,0,0],"spacing":0.1}"#,
    ] {
        let path = dir.path().join("light.json");
        std::fs::write(&path, light).expect("write");
        let out = dir.path().join("lines.json");
        let o = sheen(&["lines", s(&mesh), "--light", s(&path), "--out", s(&out)]);
        assert_eq!(o.status.code(), Some(1), "{light}: {}", stderr(&o));
        assert!(stderr(&o).contains("2^31"), "{}", stderr(&o));
        assert!(!out.exists());
    }
}

// ---- 9. extreme scales ----

#[test]
fn info_is_exact_at_extreme_scales_and_fair_refuses_them() {
    let dir = tempfile::tempdir().expect("tempdir");
    let mesh = dented_panel(9);
    let surface = sheen::core::mesh::surface::Surface::new(mesh.clone());
    let unit = surface.mean_edge_length();
    for scale in [1e160, 1e-200] {
        let scaled: Vec<DVec3> = mesh.positions().iter().map(|p| *p * scale).collect();
        let text = obj_text(&sheen::core::Mesh::new(scaled, mesh.triangles().to_vec()).expect("mesh"));
        let path = dir.path().join("scaled.obj");
        std::fs::write(&path, text).expect("write");
        let o = sheen(&["info", s(&path), "--json"]);
        assert!(o.status.success(), "{}", stderr(&o));
        let doc: serde_json::Value = serde_json::from_slice(&o.stdout).expect("json");
        let mean = doc["mean_edge_length"].as_f64().expect("a number");
        assert!((mean / (unit * scale) - 1.0).abs() < 1e-9, "scale {scale}: {mean}");
        let region = dir.path().join("region.json");
        std::fs::write(&region, format!(r#"{{"sphere":{{"center":[0,0,0],"radius":{:?}}}}}"#, 0.8 * scale))
            .expect("write");
        let out = dir.path().join("out.obj");
        let o = sheen(&["fair", s(&path), "--region", s(&region), "--out", s(&out), "--method", "bilaplacian"]);
        assert_eq!(o.status.code(), Some(1), "scale {scale}: {}", stderr(&o));
        assert!(stderr(&o).contains("rescale"), "{}", stderr(&o));
        assert!(!out.exists());
    }
    // Coordinates whose span overflows f64 are refused at load.
    let path = dir.path().join("huge.obj");
    std::fs::write(&path, "v -1.7e308 0 0\nv 1.7e308 0 0\nv 0 1 0\nf 1 2 3\n").expect("write");
    assert!(load_err(&path).contains("rescale"));
}

// ---- 10. any JSON value is valid in extras ----

#[test]
fn gltf_extras_of_any_json_type_load_and_survive_a_save() {
    let dir = tempfile::tempdir().expect("tempdir");
    std::fs::write(dir.path().join("tri.bin"), triangle_bin()).expect("write");
    for extras in [r#"[1]"#, r#""text""#, "42", "null", "true", r#"{"a":[1,{"b":null}]}"#] {
        let text = triangle_gltf(r#"[{"uri":"tri.bin","byteLength":36,"extras":EX}]"#)
            .replace("EX", extras)
            .replacen(
                '{',
                &format!(r#"{{"extras":{extras},"extensions":{{"EXT_unknown":{{"x":[1,2]}},"X_other":7}},"#),
                1,
            )
            .replace(r#""nodes":[{"mesh":0}]"#, &format!(r#""nodes":[{{"mesh":0,"extras":{extras}}}]"#));
        let path = dir.path().join("m.gltf");
        std::fs::write(&path, &text).expect("write");
        let loaded = load(&path, LoadOptions::default()).unwrap_or_else(|e| panic!("extras {extras}: {e}"));
        let mut moved = loaded.mesh.clone();
        let mut p = moved.positions().to_vec();
        p[2] += DVec3::new(0.0, 0.5, 0.0);
        moved.set_positions(p).expect("positions");
        let out = dir.path().join("out.gltf");
        loaded.save(&moved, &out, SaveOptions::default()).expect("save");
        let saved = std::fs::read_to_string(&out).expect("read");
        assert!(saved.contains(&format!(r#""extras":{extras}"#)), "{saved}");
        assert!(saved.contains(r#""EXT_unknown":{"x":[1,2]}"#), "{saved}");
    }
}
