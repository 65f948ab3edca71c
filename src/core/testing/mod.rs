//! Test support that the CLI, the tests and the app share: generated benchmark cases with ground truth.

pub mod quality_cases;

pub use quality_cases::{builtin_cases, CaseError, QualityCase};
