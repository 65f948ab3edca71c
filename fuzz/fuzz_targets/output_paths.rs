//! Two arbitrary output names: outputs that pass the check are distinct, never an input, and land whole.
#![no_main]

use libfuzzer_sys::fuzz_target;

fuzz_target!(|data: &[u8]| {
    sheen::core::testing::fuzzing::exercise_output_paths(data);
});
