//! Arbitrary bytes as a .stl file: loading must return a mesh or an error, never panic, hang or allocate
//! what a header merely claims; a loaded mesh must survive topology, normals and a save.
#![no_main]

use libfuzzer_sys::fuzz_target;
use sheen::core::io::FileFormat;

fuzz_target!(|data: &[u8]| {
    sheen::core::testing::fuzzing::exercise_loader(data, FileFormat::Stl, "fuzz.stl");
});
