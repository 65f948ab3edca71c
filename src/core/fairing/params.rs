//! The parameters of a fairing run: which method, its weights and stopping rule, where the highlight
//! lines' targets come from and how a node's deviation is measured, and whether the region's border moves.

use serde::Serialize;

use super::energy::{FairMode, Residual, TargetSource};
use super::region::Border;
use super::FairingError;

/// Which fairing to run.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize)]
#[serde(rename_all = "lowercase")]
pub enum Method {
    /// The paper's method: highlight lines follow their targets (OGH curves, or the predicted surface's lines),
    /// fairness as a regularizer.
    Highlight,
    /// Bi-Laplacian fairing of the movable vertices (the CGAL baseline): fair, but blind to highlight lines.
    Bilaplacian,
}

/// Parameters of a fairing run. Weights are dimensionless (method.md "Units"), so the same values work in
/// metres and millimetres.
#[derive(Debug, Clone, Copy, PartialEq, Serialize)]
pub struct FairingParams {
    /// Which method.
    pub method: Method,
    /// Weight w1 of the fairness energy.
    pub w_fair: f64,
    /// Weight w2 of the highlight deviation energy.
    pub w_diff: f64,
    /// Most iterations (N_max).
    pub max_iterations: usize,
    /// Convergence threshold ε on `max |x_i| / ē`.
    pub epsilon: f64,
    /// Where the highlight lines' targets come from (highlight method).
    pub target_source: TargetSource,
    /// How a node's deviation from its OGH curve is measured (highlight method).
    pub residual: Residual,
    /// Start the highlight iterations from the bi-Laplacian solution instead of the input.
    pub start_from_baseline: bool,
    /// Which part of the curvature vector the fairness energy measures (highlight method).
    pub fair_mode: FairMode,
    /// Whether the region's outer rings stay fixed (the default, the paper's) or every region vertex moves
    /// (CGAL's choice), for both methods.
    pub border: Border,
}

impl Default for FairingParams {
    /// The defaults chosen on the quality benchmark (see BENCHMARKS.md).
    fn default() -> Self {
        Self {
            method: Method::Highlight,
            w_fair: 1.0,
            w_diff: 10.0,
            max_iterations: 50,
            epsilon: 1e-3,
            target_source: TargetSource::Auto,
            residual: Residual::Normal,
            start_from_baseline: false,
            fair_mode: FairMode::Normal,
            border: Border::Fixed,
        }
    }
}

pub(crate) fn check_params(params: &FairingParams) -> Result<(), FairingError> {
    let bad = |what: &str, v: f64| FairingError::Parameters(format!("{what} must be a finite number ≥ 0, got {v}"));
    if !(params.w_fair.is_finite() && params.w_fair >= 0.0) {
        return Err(bad("w_fair", params.w_fair));
    }
    if !(params.w_diff.is_finite() && params.w_diff >= 0.0) {
        return Err(bad("w_diff", params.w_diff));
    }
    if params.w_fair == 0.0 && params.w_diff == 0.0 {
        return Err(FairingError::Parameters("w_fair and w_diff cannot both be zero".into()));
    }
    if !(params.epsilon.is_finite() && params.epsilon > 0.0) {
        return Err(FairingError::Parameters(format!("epsilon must be positive, got {}", params.epsilon)));
    }
    if params.max_iterations == 0 {
        return Err(FairingError::Parameters("max_iterations must be at least 1".into()));
    }
    Ok(())
}
