//! Arbitrary text as LIGHT.json and REGION.json: parsing gives a valid array or region or an error.
#![no_main]

use libfuzzer_sys::fuzz_target;

fuzz_target!(|data: &[u8]| {
    sheen::core::testing::fuzzing::exercise_json(data);
});
