//! The `sheen lines` / `sheen info` contracts, run through the real binary.

use std::path::{Path, PathBuf};
use std::process::Command;

use sheen::core::testing::shapes;

fn sheen(args: &[&str]) -> std::process::Output {
    Command::new(env!("CARGO_BIN_EXE_sheen")).args(args).output().expect("run sheen")
}

/// `sheen fair MESH --region REGION --light LIGHT --out OUT` followed by `extra`.
fn fair(mesh: &Path, region: &Path, light: &Path, out: &Path, extra: &[&str]) -> std::process::Output {
    let path = |p: &Path| p.to_str().unwrap_or_default().to_string();
    let (mesh, region, light, out) = (path(mesh), path(region), path(light), path(out));
    let mut args = vec!["fair", &mesh, "--region", &region, "--light", &light, "--out", &out];
    args.extend_from_slice(extra);
    sheen(&args)
}

/// `sheen lines MESH --light LIGHT --out OUT` followed by `extra`.
fn lines(mesh: &Path, light: &Path, out: &Path, extra: &[&str]) -> std::process::Output {
    let path = |p: &Path| p.to_str().unwrap_or_default().to_string();
    let (mesh, light, out) = (path(mesh), path(light), path(out));
    let mut args = vec!["lines", &mesh, "--light", &light, "--out", &out];
    args.extend_from_slice(extra);
    sheen(&args)
}

fn write_panel(dir: &Path) -> (PathBuf, PathBuf) {
    let mesh = shapes::height_field(25, 25, (-1.0, 1.0), (-1.0, 1.0), 0.3, 9, shapes::panel_height).expect("mesh");
    let obj = dir.join("panel.obj");
    std::fs::write(&obj, shapes::obj_text(mesh.positions(), mesh.triangles())).expect("write");
    let light = dir.join("light.json");
    std::fs::write(
        &light,
        r#"{"origin":[0,0,1.0],"plane_normal":[0,0,1],"direction":[0.9578262852211513,0.28734788556634544,0],"spacing":0.04}"#,
    )
    .expect("write");
    (obj, light)
}

#[test]
fn lines_json_follows_the_contract() {
    let dir = tempfile::tempdir().expect("tempdir");
    let (obj, light) = write_panel(dir.path());
    let out = dir.path().join("lines.json");
    let o = lines(&obj, &light, &out, &[]);
    assert!(o.status.success(), "{}", String::from_utf8_lossy(&o.stderr));
    let doc: serde_json::Value = serde_json::from_slice(&std::fs::read(&out).expect("read")).expect("json");
    let nodes = doc["nodes"].as_array().expect("nodes");
    let polylines = doc["polylines"].as_array().expect("polylines");
    assert!(nodes.len() > 100 && !polylines.is_empty());
    for n in nodes {
        assert_eq!(n["position"].as_array().map(Vec::len), Some(3));
        assert!(n["m"].is_i64());
        let e = n["edge"].as_array().expect("edge");
        assert_eq!(e.len(), 2);
        assert!(e.iter().all(|v| v.as_u64().is_some_and(|v| v < 625)));
    }
    let mut seen = vec![0u32; nodes.len()];
    for p in polylines {
        assert!(p["closed"].is_boolean());
        let m = p["m"].as_i64().expect("m");
        for k in p["nodes"].as_array().expect("nodes") {
            let k = k.as_u64().expect("index") as usize;
            assert_eq!(nodes[k]["m"].as_i64(), Some(m));
            seen[k] += 1;
        }
    }
    // On this open panel every node is on exactly one line.
    assert!(seen.iter().all(|&c| c == 1));
    // Positions are printed in full precision: parsing them gives back the in-memory model exactly.
    let loaded = sheen::core::io::load(&obj, Default::default()).expect("load");
    let surface = sheen::core::Surface::new(loaded.mesh);
    let l = sheen::core::LightArray::from_json(&std::fs::read_to_string(&light).expect("read")).expect("light");
    let model = surface.highlight_lines(&l).expect("model");
    for (n, j) in model.nodes.iter().zip(nodes) {
        let p: Vec<f64> = j["position"].as_array().expect("p").iter().filter_map(|v| v.as_f64()).collect();
        assert_eq!(p, n.position.to_array().to_vec());
    }
}

#[test]
fn lines_obj_and_svg() {
    let dir = tempfile::tempdir().expect("tempdir");
    let (obj, light) = write_panel(dir.path());
    for ext in ["obj", "svg"] {
        let out = dir.path().join(format!("lines.{ext}"));
        let o = lines(&obj, &light, &out, &[]);
        assert!(o.status.success(), "{}", String::from_utf8_lossy(&o.stderr));
        let text = std::fs::read_to_string(&out).expect("read");
        if ext == "obj" {
            assert!(text.lines().any(|l| l.starts_with("l ")));
            assert!(text.lines().any(|l| l.starts_with("v ")));
        } else {
            assert!(text.starts_with("<svg") && text.contains("<polyline"));
        }
    }
}

#[test]
fn errors_exit_1_with_one_line_and_write_nothing() {
    let dir = tempfile::tempdir().expect("tempdir");
    let (obj, light) = write_panel(dir.path());
    let out = dir.path().join("out.json");
    let bad_lights = [
        r#"{"origin":[0,0,1],"plane_normal":[0,0,1],"direction":[0,0,1],"spacing":0.1}"#,
        r#"{"origin":[0,0,1],"plane_normal":[0,0,1],"direction":[1,0,0],"spacing":-1}"#,
        r#"{"origin":[0,0,1e400],"plane_normal":[0,0,1],"direction":[1,0,0],"spacing":1}"#,
        r#"{"origin":[0,0,1],"plane_normal":[0,0,1],"direction":[1,0,0]}"#,
        "not json",
        "",
    ];
    for (i, text) in bad_lights.iter().enumerate() {
        let l = dir.path().join(format!("bad{i}.json"));
        std::fs::write(&l, text).expect("write");
        let o = lines(&obj, &l, &out, &[]);
        assert_eq!(o.status.code(), Some(1), "light {i}");
        let err = String::from_utf8_lossy(&o.stderr);
        assert_eq!(err.trim_end().lines().count(), 1, "{err}");
        assert!(err.contains(&format!("bad{i}.json")), "{err}");
        assert!(!out.exists());
    }
    let bad_meshes: [(&str, &[u8]); 4] = [
        ("empty.obj", b""),
        ("nan.obj", b"v 0 0 0\nv nan 0 0\nv 0 1 0\nf 1 2 3\n"),
        ("junk.stl", b"\x00\x01\x02 this is not an stl file at all"),
        ("range.off", b"OFF\n3 1 0\n0 0 0\n1 0 0\n0 1 0\n3 0 1 7\n"),
    ];
    for (name, bytes) in bad_meshes {
        let m = dir.path().join(name);
        std::fs::write(&m, bytes).expect("write");
        for args in [
            vec![
                "lines",
                m.to_str().unwrap_or_default(),
                "--light",
                light.to_str().unwrap_or_default(),
                "--out",
                out.to_str().unwrap_or_default(),
            ],
            vec!["info", m.to_str().unwrap_or_default()],
        ] {
            let o = sheen(&args);
            assert_eq!(o.status.code(), Some(1), "{name}");
            let err = String::from_utf8_lossy(&o.stderr);
            assert!(err.contains(name) && err.trim_end().lines().count() == 1, "{name}: {err}");
            assert!(!out.exists());
        }
    }
    let o = lines(&obj, &light, &dir.path().join("x.txt"), &[]);
    assert_eq!(o.status.code(), Some(1));
    let o = lines(&obj, &light, &obj, &[]);
    assert_eq!(o.status.code(), Some(1), "must not overwrite the input");
}

#[test]
fn info_prints_counts_and_bounds() {
    let dir = tempfile::tempdir().expect("tempdir");
    let (obj, _) = write_panel(dir.path());
    let o = sheen(&["info", obj.to_str().unwrap_or_default()]);
    assert!(o.status.success());
    let text = String::from_utf8_lossy(&o.stdout);
    assert!(text.contains("vertices: 625"), "{text}");
    assert!(text.contains("triangles: 1152"), "{text}");
    assert!(text.contains("boundary edges: 96"), "{text}");
    assert!(text.contains("non-manifold edges: 0"), "{text}");
    assert!(text.contains("bounding box min: -1 -1"), "{text}");
    let o = sheen(&["info", obj.to_str().unwrap_or_default(), "--json"]);
    let doc: serde_json::Value = serde_json::from_slice(&o.stdout).expect("json");
    assert_eq!(doc["triangles"], 1152);
    assert!(doc["mean_edge_length"].as_f64().is_some_and(|l| l > 0.05 && l < 0.12));
}

#[test]
fn help_lists_the_subcommands_and_the_app() {
    let o = sheen(&["--help"]);
    assert!(o.status.success());
    let text = String::from_utf8_lossy(&o.stdout);
    assert!(text.contains("Usage") && text.contains("view") && text.contains("fair"), "{text}");
}

#[test]
fn the_app_without_a_display_fails_with_a_clear_message() {
    for args in [&[][..], &["view"][..]] {
        let o = Command::new(env!("CARGO_BIN_EXE_sheen"))
            .args(args)
            .env_remove("DISPLAY")
            .env_remove("WAYLAND_DISPLAY")
            .output()
            .expect("run sheen");
        assert_eq!(o.status.code(), Some(1), "{args:?}");
        let err = String::from_utf8_lossy(&o.stderr);
        assert!(err.contains("sheen: error: could not open the window"), "{err}");
    }
}

fn write_dent(dir: &Path) -> (PathBuf, PathBuf, PathBuf) {
    write_dent_with(dir, 40)
}

/// A panel of `n` × `n` samples with a dent, its light and a region around the dent.
fn write_dent_with(dir: &Path, n: usize) -> (PathBuf, PathBuf, PathBuf) {
    use sheen::core::testing::shapes::Defect;
    let d = Defect::Gauss { amp: 0.006, rho: 0.15 };
    let mesh = shapes::height_field(n, n, (-1.0, 1.0), (-1.0, 1.0), 0.3, 9, move |x, y| {
        shapes::panel_height(x, y) + d.dz((0.1, -0.05), x, y)
    })
    .expect("mesh");
    let mut text = String::from("# dented panel\n");
    for p in mesh.positions() {
        text.push_str(&format!("v {:?} {:?} {:?}\n", p.x, p.y, p.z));
    }
    text.push_str("g panel\n");
    for t in mesh.triangles() {
        text.push_str(&format!("f {} {} {}\n", t[0] + 1, t[1] + 1, t[2] + 1));
    }
    let obj = dir.join("dented.obj");
    std::fs::write(&obj, text).expect("write");
    let light = dir.join("light.json");
    std::fs::write(&light, r#"{"origin":[0,0,1],"plane_normal":[0,0,1],"direction":[1,0.3,0],"spacing":0.04}"#)
        .expect("write");
    let region = dir.join("region.json");
    std::fs::write(&region, r#"{"sphere":{"center":[0.1,-0.05,0.26],"radius":0.4}}"#).expect("write");
    (obj, light, region)
}

#[test]
fn fair_writes_the_mesh_and_the_report() {
    let dir = tempfile::tempdir().expect("tempdir");
    let (obj, light, region) = write_dent(dir.path());
    let out = dir.path().join("faired.obj");
    let report = dir.path().join("report.json");
    let s = |p: &PathBuf| p.to_str().unwrap_or_default().to_string();
    let o = fair(&obj, &region, &light, &out, &["--report", &s(&report)]);
    assert!(o.status.success(), "{}", String::from_utf8_lossy(&o.stderr));
    let doc: serde_json::Value = serde_json::from_slice(&std::fs::read(&report).expect("read")).expect("json");
    assert!(doc["movable_vertices"].as_u64().is_some_and(|m| m > 20));
    assert!(doc["crossing_runs"].as_u64().is_some_and(|m| m > 3));
    assert!(doc["runs_without_target"].is_array());
    assert!(doc["iterations"].as_array().is_some_and(|i| i.len() >= 2));
    for key in ["f", "f_fair", "f_diff", "max_step"] {
        assert!(doc["iterations"][1][key].is_f64(), "{key}");
    }
    for key in ["extraction", "targets", "assembly", "solve", "total"] {
        assert!(doc["times"][key].is_f64(), "{key}");
    }
    assert_eq!(doc["converged"], true);
    // On the smooth panel the validation picks a fill from a margin, and the report lists every candidate.
    assert_eq!(doc["params"]["target_source"], "predicted", "{}", doc["target_choice"]);
    let choice = &doc["target_choice"];
    assert_eq!(choice["chosen"]["kind"], "fill", "{choice}");
    assert!(choice["chosen"]["margin"].as_u64().is_some_and(|r| (4..=32).contains(&r)), "{choice}");
    assert!(choice["validation_error"].as_f64().is_some_and(|e| e < 0.05), "{choice}");
    assert!(choice["candidates"].as_array().is_some_and(|c| c.len() >= 5), "{choice}");
    assert_eq!(choice["do_no_harm"], false);
    assert_eq!(doc["reversed_faces"], 0);
    // Only v lines changed; comments, groups and faces are kept byte for byte, same vertex count.
    let before = std::fs::read_to_string(&obj).expect("read");
    let after = std::fs::read_to_string(&out).expect("read");
    let (b, a): (Vec<&str>, Vec<&str>) = (before.lines().collect(), after.lines().collect());
    assert_eq!(b.len(), a.len());
    let mut changed = 0;
    for (x, y) in b.iter().zip(&a) {
        if x != y {
            assert!(x.starts_with("v ") && y.starts_with("v "));
            changed += 1;
        }
    }
    assert!(changed > 20);
    // The baseline through the same contract, with a vertex-list region.
    let vertices: Vec<u32> =
        (0..1600).filter(|v| (10..30).contains(&(v % 40)) && (10..30).contains(&(v / 40))).collect();
    let vregion = dir.path().join("vregion.json");
    std::fs::write(&vregion, serde_json::json!({ "vertices": vertices }).to_string()).expect("write");
    let out2 = dir.path().join("baseline.ply");
    let o = sheen(&["fair", &s(&obj), "--region", &s(&vregion), "--method", "bilaplacian", "--out", &s(&out2)]);
    assert!(o.status.success(), "{}", String::from_utf8_lossy(&o.stderr));
    assert!(out2.exists());
    // The paper's targets on request: no prediction made.
    let out3 = dir.path().join("ogh.obj");
    let report3 = dir.path().join("ogh.json");
    let o = fair(&obj, &region, &light, &out3, &["--targets", "ogh", "--report", &s(&report3)]);
    assert!(o.status.success(), "{}", String::from_utf8_lossy(&o.stderr));
    let doc: serde_json::Value = serde_json::from_slice(&std::fs::read(&report3).expect("read")).expect("json");
    assert_eq!(doc["params"]["target_source"], "ogh");
    assert!(doc["prediction"].is_null());
}

#[test]
fn fair_errors_write_nothing_and_non_convergence_warns() {
    let dir = tempfile::tempdir().expect("tempdir");
    let (obj, light, region) = write_dent(dir.path());
    let out = dir.path().join("faired.obj");
    let cases = [
        (r#"{"vertices":[1,2,999999]}"#, "does not exist"),
        (r#"{"sphere":{"center":[5,5,5],"radius":0.1}}"#, "no vertices"),
        (r#"{"sphere":{"center":[0.1,-0.05,0.26],"radius":0.05}}"#, "enlarge the region"),
        (r#"{"sphere":{"center":[0,0,0],"radius":-1}}"#, "positive radius"),
        (r#"{"vertices":[1],"sphere":{"center":[0,0,0],"radius":1}}"#, "exactly one"),
    ];
    for (i, (text, needle)) in cases.iter().enumerate() {
        let r = dir.path().join(format!("r{i}.json"));
        std::fs::write(&r, text).expect("write");
        let o = fair(&obj, &r, &light, &out, &[]);
        assert_eq!(o.status.code(), Some(1), "{text}");
        let err = String::from_utf8_lossy(&o.stderr);
        assert!(err.contains(needle), "{text}: {err}");
        assert!(!out.exists());
    }
    let o = fair(&obj, &region, &light, &out, &["--w-diff=-1"]);
    assert_eq!(o.status.code(), Some(1));
    assert!(!out.exists());
    let o = fair(&obj, &region, &light, &out, &["--max-iter", "1", "--epsilon", "1e-12"]);
    assert_eq!(o.status.code(), Some(0));
    assert!(String::from_utf8_lossy(&o.stderr).contains("not converged"));
    assert!(out.exists());
}

#[test]
fn fair_with_a_session_uses_its_region_lights_and_parameters() {
    let dir = tempfile::tempdir().expect("tempdir");
    let (obj, light, region) = write_dent(dir.path());
    let s = |p: &PathBuf| p.to_str().unwrap_or_default().to_string();
    // The explicit run.
    let explicit = dir.path().join("explicit.obj");
    let o = fair(&obj, &region, &light, &explicit, &["--w-diff", "20"]);
    assert!(o.status.success(), "{}", String::from_utf8_lossy(&o.stderr));
    // The same through a session file (as the app writes it), with the region as file vertices.
    let loaded = sheen::core::io::load(&obj, Default::default()).expect("load");
    let region_set = sheen::core::fairing::Region::from_json(
        &std::fs::read_to_string(&region).expect("read"),
        loaded.mesh.positions(),
        &loaded.vertex_of_source,
    )
    .expect("region");
    let light_json: sheen::core::light::LightArrayJson =
        serde_json::from_str(&std::fs::read_to_string(&light).expect("read")).expect("light");
    let session = sheen::core::session::Session {
        version: sheen::core::session::SESSION_VERSION,
        mesh: obj.clone(),
        lights: vec![light_json],
        region: Some(region_set.to_description(&loaded.source_of_vertex)),
        fairing: sheen::core::session::SessionFairing::from(&sheen::core::fairing::FairingParams {
            w_diff: 20.0,
            ..Default::default()
        }),
        display: serde_json::Value::Null,
    };
    let session_path = dir.path().join("review.sheen.json");
    session.save(&session_path).expect("save session");
    let batch = dir.path().join("batch.obj");
    let o = sheen(&["fair", &s(&obj), "--session", &s(&session_path), "--out", &s(&batch)]);
    assert!(o.status.success(), "{}", String::from_utf8_lossy(&o.stderr));
    assert_eq!(std::fs::read(&batch).expect("read"), std::fs::read(&explicit).expect("read"));
    // Without a region from anywhere, a clear error.
    let o = sheen(&["fair", &s(&obj), "--light", &s(&light), "--out", &s(&dir.path().join("x.obj"))]);
    assert_eq!(o.status.code(), Some(1));
    assert!(String::from_utf8_lossy(&o.stderr).contains("--region"));
}

#[test]
fn inspect_lists_spots_and_suggests_a_region_that_fair_accepts() {
    let dir = tempfile::tempdir().expect("tempdir");
    // Fine enough to resolve the dent (about ten edges across it).
    let (obj, light, _) = write_dent_with(dir.path(), 80);
    let s = |p: &PathBuf| p.to_str().unwrap_or_default().to_string();
    let spots = dir.path().join("spots.json");
    let region = dir.path().join("suggested.json");
    let o = sheen(&["inspect", &s(&obj), "--light", &s(&light), "--out", &s(&spots), "--suggest", &s(&region)]);
    assert!(o.status.success(), "{}", String::from_utf8_lossy(&o.stderr));
    let doc: serde_json::Value = serde_json::from_slice(&std::fs::read(&spots).expect("read")).expect("json");
    let list = doc["spots"].as_array().expect("spots");
    assert!(!list.is_empty(), "the dent scores below the threshold: {doc}");
    let worst = &list[0];
    let c = worst["center"].as_array().expect("center");
    let (x, y) = (c[0].as_f64().unwrap_or(9.0), c[1].as_f64().unwrap_or(9.0));
    assert!(
        ((x - 0.1).powi(2) + (y + 0.05).powi(2)).sqrt() < 0.35,
        "worst spot at ({x}, {y}), the dent at (0.1, -0.05)"
    );
    assert!(worst["score"].as_f64().is_some_and(|v| v >= doc["threshold"].as_f64().unwrap_or(1.0)));
    let stdout = String::from_utf8_lossy(&o.stdout);
    assert!(stdout.contains("1. score"), "{stdout}");
    // The suggested region is a REGION.json that `sheen fair` takes.
    let r: serde_json::Value = serde_json::from_slice(&std::fs::read(&region).expect("read")).expect("json");
    let vertices = r["vertices"].as_array().expect("vertices");
    assert!(vertices.len() > 100 && vertices.len() < 2500, "{} vertices", vertices.len());
    let out = dir.path().join("faired.obj");
    let o = fair(&obj, &region, &light, &out, &[]);
    assert!(o.status.success(), "{}", String::from_utf8_lossy(&o.stderr));
    // Fairing the suggestion removes the spot.
    let after = dir.path().join("after.json");
    let o = sheen(&["inspect", &s(&out), "--light", &s(&light), "--out", &s(&after)]);
    assert!(o.status.success(), "{}", String::from_utf8_lossy(&o.stderr));
    let doc: serde_json::Value = serde_json::from_slice(&std::fs::read(&after).expect("read")).expect("json");
    let near: Vec<&serde_json::Value> = doc["spots"]
        .as_array()
        .expect("spots")
        .iter()
        .filter(|s| {
            let c = s["center"].as_array().expect("center");
            let (cx, cy) = (c[0].as_f64().unwrap_or(9.0), c[1].as_f64().unwrap_or(9.0));
            ((cx - x).powi(2) + (cy - y).powi(2)).sqrt() < 0.2
        })
        .collect();
    assert!(near.is_empty(), "the spot is still there after fairing: {near:?}");
}

#[test]
fn inspect_on_a_clean_panel_reports_nothing_and_bad_arguments_write_nothing() {
    let dir = tempfile::tempdir().expect("tempdir");
    let (obj, light) = write_panel(dir.path());
    let s = |p: &PathBuf| p.to_str().unwrap_or_default().to_string();
    let spots = dir.path().join("spots.json");
    let o = sheen(&["inspect", &s(&obj), "--light", &s(&light), "--out", &s(&spots)]);
    assert!(o.status.success(), "{}", String::from_utf8_lossy(&o.stderr));
    assert!(String::from_utf8_lossy(&o.stdout).starts_with("no spot scores"));
    let doc: serde_json::Value = serde_json::from_slice(&std::fs::read(&spots).expect("read")).expect("json");
    assert_eq!(doc["spots"].as_array().map(Vec::len), Some(0));
    let never = dir.path().join("never.json");
    for args in [
        vec!["inspect", &s(&obj), "--light", &s(&light), "--threshold", "0", "--out", &s(&never)],
        vec!["inspect", &s(&obj), "--light", &s(&light), "--suggest", &s(&obj)],
        vec!["inspect", &s(&obj), "--light", &s(&obj), "--out", &s(&never)],
        vec!["inspect", &s(&obj), "--light", &s(&light), "--out", &s(&never), "--suggest", &s(&never)],
    ] {
        let before = std::fs::read(&obj).expect("read");
        let o = sheen(&args);
        assert_eq!(o.status.code(), Some(1), "{args:?}");
        let err = String::from_utf8_lossy(&o.stderr);
        assert_eq!(err.trim().lines().count(), 1, "one line: {err}");
        assert!(!never.exists(), "{args:?} wrote a file");
        assert_eq!(std::fs::read(&obj).expect("read"), before, "the mesh is untouched");
    }
}

#[test]
fn lines_grazing_leaves_out_nodes_near_the_silhouette_and_refuses_a_bad_angle() {
    // A unit sphere under a horizontal light plane: with `--grazing 20` no node lies within about 20° of
    // the equator, and the stderr says how many were left out; without it, nodes reach the equator.
    let dir = tempfile::tempdir().expect("tempdir");
    let mesh = shapes::uv_sphere(glam::DVec3::ZERO, 1.0, 40, 80).expect("mesh");
    let obj = dir.path().join("sphere.obj");
    write_obj(&obj, mesh.positions(), mesh.triangles());
    let light = dir.path().join("light.json");
    std::fs::write(&light, r#"{"origin":[0,0,3],"plane_normal":[0,0,1],"direction":[1,0,0],"spacing":0.2}"#)
        .expect("write");
    let lowest_node = |extra: &[&str]| {
        let out = dir.path().join("lines.json");
        let _ = std::fs::remove_file(&out);
        let o = lines(&obj, &light, &out, extra);
        assert!(o.status.success(), "{}", String::from_utf8_lossy(&o.stderr));
        let doc: serde_json::Value = serde_json::from_slice(&std::fs::read(&out).expect("read")).expect("json");
        let lowest = doc["nodes"]
            .as_array()
            .expect("nodes")
            .iter()
            .filter_map(|n| n["position"][2].as_f64())
            .fold(f64::INFINITY, |m, z| m.min(z.abs()));
        (lowest, String::from_utf8_lossy(&o.stderr).into_owned())
    };
    let (full, _) = lowest_node(&[]);
    assert!(full < 0.1, "without a cut-off the lines reach the equator ({full})");
    let (cut, stderr) = lowest_node(&["--grazing", "20"]);
    assert!(cut > 20f64.to_radians().sin() - 0.02, "a node at height {cut}");
    assert!(stderr.contains("grazing cut-off (20°) left out"), "{stderr}");
    let out = dir.path().join("bad.json");
    let o = lines(&obj, &light, &out, &["--grazing", "95"]);
    assert!(!o.status.success());
    assert!(String::from_utf8_lossy(&o.stderr).contains("between 0 and 90"));
    assert!(!out.exists(), "no output on a refused angle");
}

/// Writes `positions` and `triangles` as an OBJ.
fn write_obj(path: &Path, positions: &[glam::DVec3], triangles: &[[u32; 3]]) {
    std::fs::write(path, shapes::obj_text(positions, triangles)).expect("write");
}

#[test]
fn info_json_counts_duplicate_faces_and_misoriented_edges() {
    // A grid with one face flipped (its three interior edges now run the same way as the neighbours') and
    // one face repeated, reversed (its boundary edges then have two faces that agree, its interior edge
    // three).
    let dir = tempfile::tempdir().expect("tempdir");
    let mesh = shapes::height_field(6, 6, (0.0, 1.0), (0.0, 1.0), 0.0, 0, |_, _| 0.0).expect("mesh");
    let mut triangles = mesh.triangles().to_vec();
    let t = triangles[24];
    triangles[24] = [t[0], t[2], t[1]];
    let d = triangles[0];
    triangles.push([d[2], d[1], d[0]]);
    let obj = dir.path().join("messy.obj");
    write_obj(&obj, mesh.positions(), &triangles);
    let o = sheen(&["info", obj.to_str().unwrap_or_default(), "--json"]);
    assert!(o.status.success(), "{}", String::from_utf8_lossy(&o.stderr));
    let doc: serde_json::Value = serde_json::from_slice(&o.stdout).expect("json");
    assert_eq!(doc["duplicate_faces"].as_u64(), Some(1), "{doc}");
    assert_eq!(doc["misoriented_edges"].as_u64(), Some(3), "{doc}");
    // The flipped face is a patch of its own: one more than the connected pieces (the repeated face and
    // its original, cut off by their non-manifold edge, are a piece of their own).
    let pieces = doc["components"].as_u64().expect("components");
    assert_eq!(doc["orientation_patches"].as_u64(), Some(pieces + 1), "{doc}");
    // The text form prints the same counts.
    let o = sheen(&["info", obj.to_str().unwrap_or_default()]);
    let text = String::from_utf8_lossy(&o.stdout);
    assert!(text.contains("duplicate faces: 1") && text.contains("misoriented edges: 3"), "{text}");
}

#[test]
fn info_curvature_writes_a_ply_with_mean_gaussian_k1_k2() {
    let dir = tempfile::tempdir().expect("tempdir");
    let r = 2.0;
    let mesh = shapes::uv_sphere(glam::DVec3::ZERO, r, 40, 80).expect("mesh");
    let obj = dir.path().join("sphere.obj");
    write_obj(&obj, mesh.positions(), mesh.triangles());
    let out = dir.path().join("curvature.ply");
    let o = sheen(&["info", obj.to_str().unwrap_or_default(), "--curvature", out.to_str().unwrap_or_default()]);
    assert!(o.status.success(), "{}", String::from_utf8_lossy(&o.stderr));
    let text = std::fs::read_to_string(&out).expect("read");
    let (header, body) = text.split_once("end_header\n").expect("header");
    for property in ["float mean", "float gaussian", "float k1", "float k2"] {
        assert!(header.contains(&format!("property {property}\n")), "{header}");
    }
    assert!(header.contains(&format!("element vertex {}\n", mesh.vertex_count())));
    assert!(header.contains(&format!("element face {}\n", mesh.triangle_count())));
    let mut checked = 0;
    for line in body.lines().take(mesh.vertex_count()) {
        let v: Vec<f64> = line.split_whitespace().filter_map(|x| x.parse().ok()).collect();
        assert_eq!(v.len(), 7, "{line}");
        if v[2].abs() / r > 0.8 {
            continue;
        }
        checked += 1;
        // A sphere with outward normals: every curvature 1/r (Gaussian 1/r²), in 1/length.
        assert!((v[3] * r - 1.0).abs() < 0.03, "mean {}", v[3]);
        assert!((v[4] * r * r - 1.0).abs() < 0.05, "gaussian {}", v[4]);
        assert!(v[5] >= v[6] && (v[5] * r - 1.0).abs() < 0.15 && (v[6] * r - 1.0).abs() < 0.15);
    }
    assert!(checked > 1000);
    assert_eq!(body.lines().skip(mesh.vertex_count()).filter(|l| l.starts_with("3 ")).count(), mesh.triangle_count());
    // Anything but .ply is refused before the mesh is read, and nothing is written.
    let bad = dir.path().join("curvature.obj");
    let o = sheen(&["info", obj.to_str().unwrap_or_default(), "--curvature", bad.to_str().unwrap_or_default()]);
    assert!(!o.status.success() && !bad.exists());
}

/// `sheen bench score` scores any tool's result as `sheen bench quality` scores its own: the input is 1 of
/// itself, the ground truth 0, a fairing in between; a mesh that is not the case's is refused.
#[test]
fn bench_score_rates_a_faired_mesh_against_the_case_truth() {
    let dir = tempfile::tempdir().expect("tempdir");
    let (dented, light, region) = write_dent(dir.path());
    let clean = shapes::height_field(40, 40, (-1.0, 1.0), (-1.0, 1.0), 0.3, 9, shapes::panel_height).expect("mesh");
    std::fs::write(dir.path().join("clean.obj"), shapes::obj_text(clean.positions(), clean.triangles()))
        .expect("write");
    let faired = dir.path().join("faired.obj");
    let o = fair(&dented, &region, &light, &faired, &[]);
    assert!(o.status.success(), "{}", String::from_utf8_lossy(&o.stderr));
    let s = |p: &Path| p.to_str().unwrap_or_default().to_string();
    let ratio = |mesh: &Path| {
        let o = sheen(&["bench", "score", "--case-dir", &s(dir.path()), &s(mesh)]);
        assert!(o.status.success(), "{}", String::from_utf8_lossy(&o.stderr));
        let text = String::from_utf8_lossy(&o.stdout).to_string();
        text.trim().rsplit("ratio ").next().and_then(|r| r.parse::<f64>().ok()).unwrap_or(f64::NAN)
    };
    assert_eq!(ratio(&dented), 1.0);
    assert_eq!(ratio(&dir.path().join("clean.obj")), 0.0);
    let r = ratio(&faired);
    assert!(r > 0.0 && r < 0.5, "{r}");
    let (other, _) = write_panel(dir.path());
    let o = sheen(&["bench", "score", "--case-dir", &s(dir.path()), &s(&other)]);
    assert_eq!(o.status.code(), Some(1));
    assert!(
        String::from_utf8_lossy(&o.stderr).contains("not the case's mesh"),
        "{}",
        String::from_utf8_lossy(&o.stderr)
    );
}
