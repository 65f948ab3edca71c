//! Arbitrary bytes as a glTF: the first byte picks binary GLB or JSON glTF. Loading must return a mesh or
//! an error, never panic, hang or allocate what a header merely claims.
#![no_main]

use libfuzzer_sys::fuzz_target;
use sheen::core::io::FileFormat;

fuzz_target!(|data: &[u8]| {
    if let Some((&pick, rest)) = data.split_first() {
        let (format, name) = if pick & 1 == 0 { (FileFormat::Glb, "fuzz.glb") } else { (FileFormat::Gltf, "fuzz.gltf") };
        sheen::core::testing::fuzzing::exercise_loader(rest, format, name);
    }
});
