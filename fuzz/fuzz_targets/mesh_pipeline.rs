//! An arbitrary small mesh, light and region built from the bytes: highlight extraction and a short
//! fairing must give a result or an error, never a panic, a NaN or a hang.
#![no_main]

use libfuzzer_sys::fuzz_target;

fuzz_target!(|data: &[u8]| {
    sheen::core::testing::fuzzing::exercise_pipeline(data);
});
