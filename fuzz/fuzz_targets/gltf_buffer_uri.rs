//! Arbitrary text as a glTF buffer's URI: a buffer is read only from inside the glTF file's folder.
#![no_main]

use libfuzzer_sys::fuzz_target;

fuzz_target!(|data: &[u8]| {
    sheen::core::testing::fuzzing::exercise_buffer_uri(data);
});
