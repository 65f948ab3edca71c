//! Inputs the fuzzers (`fuzz/`, see FUZZING.md) found crashing, kept as tests named after what they pin.
//! Each replays the input through the same check the fuzz target runs.

use sheen::core::io::FileFormat;
use sheen::core::testing::fuzzing::{exercise_json, exercise_loader, exercise_pipeline};

#[test]
fn off_header_line_of_only_a_vertical_tab_is_an_error_not_an_index_panic() {
    // "\t\x0c\x0b\t#": ASCII trimming kept the vertical tab, Unicode splitting then found no word.
    exercise_loader(b"\x09\x0c\x0b\x09\x23\x00", FileFormat::Off, "fuzz.off");
    let err = sheen::core::io::load_from_bytes(
        b"\x0b\n",
        std::path::Path::new("vt.off"),
        FileFormat::Off,
        Default::default(),
    )
    .expect_err("an error");
    assert!(err.to_string().contains("OFF"), "{err}");
}

#[test]
fn seeds_of_every_fuzz_target_pass_their_checks() {
    let dir = std::path::Path::new(env!("CARGO_MANIFEST_DIR")).join("fuzz/seeds");
    let formats = [
        ("load_obj", FileFormat::Obj, "seed.obj"),
        ("load_stl", FileFormat::Stl, "seed.stl"),
        ("load_ply", FileFormat::Ply, "seed.ply"),
        ("load_off", FileFormat::Off, "seed.off"),
    ];
    let mut count = 0;
    for (target, format, name) in formats {
        for entry in std::fs::read_dir(dir.join(target)).expect("seed dir") {
            let bytes = std::fs::read(entry.expect("entry").path()).expect("seed");
            let loaded =
                sheen::core::io::load_from_bytes(&bytes, std::path::Path::new(name), format, Default::default());
            assert!(loaded.is_ok(), "{target} seed does not load: {:?}", loaded.err());
            exercise_loader(&bytes, format, name);
            count += 1;
        }
    }
    for entry in std::fs::read_dir(dir.join("load_gltf")).expect("seed dir") {
        let bytes = std::fs::read(entry.expect("entry").path()).expect("seed");
        let (format, name) = if bytes[0] & 1 == 0 { (FileFormat::Glb, "s.glb") } else { (FileFormat::Gltf, "s.gltf") };
        let loaded =
            sheen::core::io::load_from_bytes(&bytes[1..], std::path::Path::new(name), format, Default::default());
        assert!(loaded.is_ok(), "glTF seed does not load: {:?}", loaded.err());
        count += 1;
    }
    for entry in std::fs::read_dir(dir.join("light_region_json")).expect("seed dir") {
        exercise_json(&std::fs::read(entry.expect("entry").path()).expect("seed"));
        count += 1;
    }
    for entry in std::fs::read_dir(dir.join("mesh_pipeline")).expect("seed dir") {
        exercise_pipeline(&std::fs::read(entry.expect("entry").path()).expect("seed"));
        count += 1;
    }
    assert!(count >= 15, "{count} seeds");
}

#[test]
fn a_five_vertex_obj_with_a_far_vertex_cannot_make_millions_of_nodes() {
    // One vertex at x = 222220.5 turns the light (placed by the fuzz check above the bounding box) nearly
    // perpendicular to a long thin triangle: its edges crossed tens of millions of levels, which took
    // seconds, before the node budget scaled with the mesh size.
    use sheen::core::highlight::{node_budget, HighlightError, MAX_NODES};
    let bytes = include_bytes!("fuzz_cases/obj_far_vertex_near_silhouette_timeout.obj");
    exercise_loader(bytes, FileFormat::Obj, "t.obj");
    exercise_loader(include_bytes!("fuzz_cases/obj_slow_unit.obj"), FileFormat::Obj, "s.obj");
    // The same blow-up through a GLB triangle strip (the fuzz target's first byte picks GLB).
    let glb = include_bytes!("fuzz_cases/gltf_strip_near_silhouette_timeout.bin");
    exercise_loader(&glb[1..], FileFormat::Glb, "t.glb");
    // And through an NOFF file with one vertex lifted to z = 56666.
    exercise_loader(include_bytes!("fuzz_cases/off_near_silhouette_timeout.off"), FileFormat::Off, "t.off");
    let loaded =
        sheen::core::io::load_from_bytes(bytes, std::path::Path::new("t.obj"), FileFormat::Obj, Default::default())
            .expect("loads");
    let (min, max) = loaded.mesh.bounding_box();
    let span = (max - min).length();
    let light = sheen::core::LightArray::new(
        0.5 * (min + max) + glam::DVec3::Z * span,
        glam::DVec3::Z,
        glam::DVec3::X,
        span / 7.0,
        None,
    )
    .expect("light");
    let surface = sheen::core::Surface::new(loaded.mesh);
    match surface.highlight_lines(&light) {
        Ok(model) => assert!(model.nodes.len() <= node_budget(surface.mesh().triangle_count())),
        Err(e) => assert_eq!(e, HighlightError::TooManyNodes { limit: 1_000_000 }),
    }
    assert_eq!(node_budget(8), 1_000_000);
    assert_eq!(node_budget(1_000_000), MAX_NODES);
}

#[test]
fn an_isolated_vertex_inside_the_region_is_not_movable_and_does_not_panic_the_patch() {
    // Re-wiring left a grid vertex in no triangle, inside the sphere region: its depth to the outside was
    // "unreachable", so it counted as movable, and cutting the patch indexed past its end.
    exercise_pipeline(include_bytes!("fuzz_cases/pipeline_isolated_vertex_in_region.bin"));
    use glam::DVec3;
    use sheen::core::fairing::{region::movable_vertices, Region};
    let mesh =
        sheen::core::testing::shapes::height_field(12, 12, (0.0, 1.0), (0.0, 1.0), 0.0, 1, |_, _| 0.0).expect("grid");
    let mut positions = mesh.positions().to_vec();
    positions.push(DVec3::new(0.5, 0.5, 0.0)); // isolated, in the middle of the region
    let mesh = sheen::core::Mesh::new(positions, mesh.triangles().to_vec()).expect("mesh");
    let topology = sheen::core::Topology::new(&mesh);
    let region = Region::from_sphere(mesh.positions(), DVec3::new(0.5, 0.5, 0.0), 0.45).expect("region");
    let movable = movable_vertices(&region, &topology).expect("movable");
    assert!(!movable.contains(&(mesh.vertex_count() as u32 - 1)));
}

/// The file-system targets' seeds and the URIs and output names the adversarial run used: no URI reads the
/// secret beside the glTF's folder, and no pair of outputs that passes the check overlaps or hits the input.
#[test]
fn buffer_uris_and_output_names_of_the_adversarial_run_pass_the_file_system_checks() {
    use sheen::core::testing::fuzzing::{exercise_buffer_uri, exercise_output_paths};
    let dir = std::path::Path::new(env!("CARGO_MANIFEST_DIR")).join("fuzz/seeds");
    for (target, run) in
        [("gltf_buffer_uri", exercise_buffer_uri as fn(&[u8])), ("output_paths", exercise_output_paths)]
    {
        for entry in std::fs::read_dir(dir.join(target)).expect("seed dir") {
            run(&std::fs::read(entry.expect("entry").path()).expect("seed"));
        }
    }
    for uri in [
        "../secret.bin",
        "..%2Fsecret.bin",
        "%2e%2e%2fsecret.bin",
        "lnk/../../secret.bin",
        "link.bin",
        "lnk/link.bin",
        "sub/../../secret.bin",
        "./../secret.bin",
        "tri.bin",
        "lnk/tri.bin",
        "/proc/self/environ",
        "%2Fetc%2Fpasswd",
    ] {
        exercise_buffer_uri(uri.as_bytes());
    }
    for names in [
        "o.obj\0./o.obj",
        "hard.obj\0r.json",
        "input.obj\0x",
        "lnk/r.json\0r.json",
        "sub\0a",
        "lnk/lnk/a\0a",
        "a\0b",
        "sub/a\0lnk/sub/a",
    ] {
        exercise_output_paths(names.as_bytes());
    }
}
