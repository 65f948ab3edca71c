//! Test support that the CLI, the tests, the benches, the fuzz targets and the app share: generated
//! surfaces and defects ([`shapes`], also the app's demo panel), the benchmark's cases with ground truth
//! ([`quality_cases`]), and the fuzz targets' entry points ([`fuzzing`]).

pub mod fuzzing;
pub mod quality_cases;
pub mod shapes;

pub use quality_cases::{builtin_cases, CaseError, QualityCase};
