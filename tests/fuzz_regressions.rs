//! Inputs the fuzzers (`fuzz/`, see FUZZING.md) found crashing, kept as tests named after what they pin.
//! Each replays the input through the same check the fuzz target runs.

use sheen::core::fuzzing::{exercise_json, exercise_loader, exercise_pipeline};
use sheen::core::io::FileFormat;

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
    .err()
    .expect("an error");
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
