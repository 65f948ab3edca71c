//! OBJ loading and byte-preserving saving.

use std::path::Path;

use glam::DVec3;
use sheen::core::io::{load, LoadOptions, SaveOptions};

const CUBE_WITH_EXTRAS: &str = "# a cube with everything an exporter writes\r\n\
mtllib cube.mtl\r\n\
o Cube\r\n\
v 1.000000 1.000000 -1.000000\r\n\
v 1.000000 -1.000000 -1.000000 0.5 0.5 0.5\r\n\
v  1.000000 1.000000 1.000000\r\n\
v 1.000000 -1.000000 1.000000\r\n\
v -1.000000 1.000000 -1.000000\r\n\
v -1.000000 -1.000000 -1.000000\r\n\
v -1.000000 1.000000 1.000000   # trailing comment\r\n\
v -1.000000 -1.000000 1.000000\r\n\
vt 0.625 0.5\r\nvt 0.875 0.5\r\nvt 0.875 0.75\r\nvt 0.625 0.75\r\n\
vn 0 1 0\r\nvn 0 0 1\r\nvn -1 0 0\r\nvn 0 -1 0\r\nvn 1 0 0\r\nvn 0 0 -1\r\n\
usemtl Material\r\ns off\r\n\
g side\r\n\
f 1/1/1 5/2/1 7/3/1 3/4/1\r\n\
f 4/1/2 3/2/2 7/3/2 8/4/2\r\n\
f 8/1/3 7/2/3 5/3/3 6/4/3\r\n\
f 6/1/4 2/2/4 4/3/4 8/4/4\r\n\
f 2/1/5 1/2/5 3/3/5 4/4/5\r\n\
f 6/1/6 5/2/6 1/3/6 2/4/6\r\n";

fn write(dir: &Path, name: &str, text: &[u8]) -> std::path::PathBuf {
    let p = dir.join(name);
    std::fs::write(&p, text).expect("write");
    p
}

#[test]
fn keeps_v_order_and_matches_tobj() {
    let dir = tempfile::tempdir().expect("tempdir");
    let path = write(dir.path(), "cube.obj", CUBE_WITH_EXTRAS.as_bytes());
    let loaded = load(&path, LoadOptions::default()).expect("load");
    assert_eq!(loaded.mesh.vertex_count(), 8);
    assert_eq!(loaded.mesh.triangle_count(), 12);
    assert_eq!(loaded.mesh.positions()[1], DVec3::new(1.0, -1.0, -1.0));
    assert_eq!(loaded.vertex_of_source, (0..8).collect::<Vec<u32>>());
    // tobj, as an independent reader, must see the same triangles (by position). It rejects colours on only
    // some vertices, so it reads a copy without them.
    let plain = write(dir.path(), "plain.obj", CUBE_WITH_EXTRAS.replace(" 0.5 0.5 0.5", "").as_bytes());
    let (models, _) =
        tobj::load_obj(&plain, &tobj::LoadOptions { triangulate: true, ..Default::default() }).expect("tobj");
    let mut theirs = Vec::new();
    for m in &models {
        for t in m.mesh.indices.chunks(3) {
            theirs.push(
                t.iter()
                    .map(|&i| {
                        let p = &m.mesh.positions[3 * i as usize..3 * i as usize + 3];
                        [p[0] as f64, p[1] as f64, p[2] as f64]
                    })
                    .collect::<Vec<_>>(),
            );
        }
    }
    let ours: Vec<Vec<[f64; 3]>> = loaded
        .mesh
        .triangles()
        .iter()
        .map(|t| t.iter().map(|&i| loaded.mesh.positions()[i as usize].to_array()).collect())
        .collect();
    assert_eq!(ours, theirs);
}

#[test]
fn save_rewrites_only_moved_v_lines() {
    let dir = tempfile::tempdir().expect("tempdir");
    let path = write(dir.path(), "cube.obj", CUBE_WITH_EXTRAS.as_bytes());
    let loaded = load(&path, LoadOptions::default()).expect("load");
    // Unchanged mesh: the output is byte-identical.
    let same = dir.path().join("same.obj");
    loaded.save(&loaded.mesh, &same, SaveOptions::default()).expect("save");
    assert_eq!(std::fs::read(&same).expect("read"), CUBE_WITH_EXTRAS.as_bytes());
    // Move vertices 2 (has colours) and 7 (has a trailing comment).
    let mut moved = loaded.mesh.clone();
    let mut p = moved.positions().to_vec();
    p[1] = DVec3::new(1.0, -1.0, -1.25);
    p[6] = DVec3::new(-1.0, 1.0 / 3.0, 1.0);
    moved.set_positions(p.clone()).expect("positions");
    let out = dir.path().join("moved.obj");
    loaded.save(&moved, &out, SaveOptions::default()).expect("save");
    let text = std::fs::read_to_string(&out).expect("read");
    let expected =
        CUBE_WITH_EXTRAS.replace("v 1.000000 -1.000000 -1.000000 0.5 0.5 0.5", "v 1 -1 -1.25 0.5 0.5 0.5").replace(
            "v -1.000000 1.000000 1.000000   # trailing comment",
            "v -1 0.3333333333333333 1   # trailing comment",
        );
    assert_eq!(text, expected);
    let again = load(&out, LoadOptions::default()).expect("reload");
    assert_eq!(again.mesh.positions(), &p[..]);
    assert_eq!(again.mesh.triangles(), loaded.mesh.triangles());
}

#[test]
fn refuses_to_overwrite_input_unless_asked() {
    let dir = tempfile::tempdir().expect("tempdir");
    let path = write(dir.path(), "cube.obj", CUBE_WITH_EXTRAS.as_bytes());
    let loaded = load(&path, LoadOptions::default()).expect("load");
    let err = loaded.save(&loaded.mesh, &path, SaveOptions::default()).expect_err("must refuse");
    assert!(err.to_string().contains("overwrite"), "{err}");
    loaded.save(&loaded.mesh, &path, SaveOptions { allow_overwrite_input: true }).expect("explicit overwrite");
    assert_eq!(std::fs::read(&path).expect("read"), CUBE_WITH_EXTRAS.as_bytes());
}

#[test]
fn conversion_to_other_formats_round_trips() {
    let dir = tempfile::tempdir().expect("tempdir");
    let path = write(dir.path(), "cube.obj", CUBE_WITH_EXTRAS.as_bytes());
    let loaded = load(&path, LoadOptions::default()).expect("load");
    for ext in ["ply", "off", "obj"] {
        let out = dir.path().join(format!("converted.{ext}"));
        let name = if ext == "obj" { dir.path().join("converted2.obj") } else { out };
        loaded.save(&loaded.mesh, &name, SaveOptions::default()).expect("save");
        let back = load(&name, LoadOptions::default()).expect("reload");
        assert_eq!(back.mesh.positions(), loaded.mesh.positions(), "{ext}");
        assert_eq!(back.mesh.triangles(), loaded.mesh.triangles(), "{ext}");
    }
}

#[test]
fn bad_files_give_one_line_errors_naming_the_file() {
    let dir = tempfile::tempdir().expect("tempdir");
    let cases: [(&str, &[u8], &str); 7] = [
        ("empty.obj", b"", "empty"),
        ("garbage.obj", b"\x89PNG\r\n\x1a\n\0\0\0binary", "no vertices"),
        ("nan.obj", b"v 0 0 0\nv 1 0 0\nv 0 nan 0\nf 1 2 3\n", "non-finite"),
        ("inf.obj", b"v 0 0 0\nv 1 0 0\nv 0 inf 0\nf 1 2 3\n", "non-finite"),
        ("range.obj", b"v 0 0 0\nv 1 0 0\nv 0 1 0\nf 1 2 4\n", "not defined"),
        ("notris.obj", b"v 0 0 0\nv 1 0 0\nv 0 1 0\n", "no triangles"),
        ("truncated.obj", b"v 0 0 0\nv 1 0 0\nv 0 1", "three coordinates"),
    ];
    for (name, bytes, needle) in cases {
        let path = write(dir.path(), name, bytes);
        let err = load(&path, LoadOptions::default()).expect_err(name).to_string();
        assert!(err.contains(name) && err.contains(needle), "{name}: {err}");
        assert!(!err.contains('\n'), "{name}: multi-line error");
    }
    let missing = load(&dir.path().join("missing.obj"), LoadOptions::default()).expect_err("missing").to_string();
    assert!(missing.contains("missing.obj"), "{missing}");
}

#[test]
fn degenerate_triangles_and_isolated_vertices_warn_without_nan() {
    let dir = tempfile::tempdir().expect("tempdir");
    let text = b"v 0 0 0\nv 1 0 0\nv 2 0 0\nv 0 1 0\nv 9 9 9\nf 1 2 3\nf 1 2 4\nf 1 1 2\n";
    let path = write(dir.path(), "degenerate.obj", text);
    let loaded = load(&path, LoadOptions::default()).expect("loads with warnings");
    let all = loaded.warnings.join("; ");
    assert!(all.contains("zero area"), "{all}");
    assert!(all.contains("belong to no triangle"), "{all}");
    assert!(all.contains("repeated vertex"), "{all}");
    let normals = sheen::core::mesh::normals::vertex_normals(&loaded.mesh);
    assert!(normals.iter().all(|n| n.is_finite()));
}

#[test]
fn weld_tolerance_closes_cracked_seams() {
    // Two triangles whose shared edge is cracked by 1e-7.
    let text = b"v 0 0 0\nv 1 0 0\nv 0 1 0\nv 1.0000001 0 0\nv 0 1.0000001 0\nv 1 1 0\nf 1 2 3\nf 4 6 5\n";
    let dir = tempfile::tempdir().expect("tempdir");
    let path = write(dir.path(), "cracked.obj", text);
    let open = load(&path, LoadOptions::default()).expect("load");
    assert_eq!(open.mesh.vertex_count(), 6);
    let welded = load(&path, LoadOptions { weld_tolerance: Some(1e-6) }).expect("load");
    assert_eq!(welded.mesh.vertex_count(), 4);
    assert_eq!(welded.vertex_of_source, vec![0, 1, 2, 1, 2, 3]);
    let topo = sheen::core::Topology::new(&welded.mesh);
    assert_eq!(topo.boundary_edge_count(), 4);
    // Saving writes every file vertex back (the welded ones unchanged).
    let out = dir.path().join("welded-out.obj");
    welded.save(&welded.mesh, &out, SaveOptions::default()).expect("save");
    assert_eq!(std::fs::read(&out).expect("read"), text);
}

#[test]
fn a_released_text_is_read_again_for_the_save_and_a_changed_input_is_refused() {
    let dir = tempfile::tempdir().expect("tempdir");
    let path = write(dir.path(), "cube.obj", CUBE_WITH_EXTRAS.as_bytes());
    let mut loaded = load(&path, LoadOptions::default()).expect("load");
    let kept = load(&path, LoadOptions::default()).expect("load");
    loaded.release_source_bytes();
    let mut moved = loaded.mesh.clone();
    let mut p = moved.positions().to_vec();
    p[3] = DVec3::new(1.0, -1.0, 1.5);
    moved.set_positions(p).expect("positions");
    // The same bytes as a save that kept the text all along.
    let (a, b) = (dir.path().join("released.obj"), dir.path().join("kept.obj"));
    loaded.save(&moved, &a, SaveOptions::default()).expect("save after release");
    kept.save(&moved, &b, SaveOptions::default()).expect("save");
    assert_eq!(std::fs::read(&a).expect("read"), std::fs::read(&b).expect("read"));
    // The input changed on disk meanwhile: a clear error and no output, rather than a mixed file.
    std::fs::write(&path, CUBE_WITH_EXTRAS.replace("o Cube", "o Box")).expect("edit the input");
    let c = dir.path().join("after-edit.obj");
    let err = loaded.save(&moved, &c, SaveOptions::default()).expect_err("a changed input is refused");
    assert!(err.to_string().contains("changed on disk"), "{err}");
    assert!(!c.exists());
    // And a deleted input is an error too.
    std::fs::remove_file(&path).expect("remove");
    let err = loaded.save(&moved, &c, SaveOptions::default()).expect_err("a missing input is refused");
    assert!(err.to_string().contains("could not read the input"), "{err}");
    assert!(!c.exists());
}
