//! Why a fairing run did not run or stopped: every failure the CLI and the app report in one line.

use super::region::RegionError;
use crate::core::highlight::HighlightError;
use crate::core::qp::QpError;

/// Why fairing did not run.
#[derive(Debug, Clone, PartialEq, thiserror::Error)]
pub enum FairingError {
    /// The region is unusable.
    #[error(transparent)]
    Region(#[from] RegionError),
    /// Highlight lines could not be extracted.
    #[error(transparent)]
    Highlight(#[from] HighlightError),
    /// The QP solver failed.
    #[error("the QP solver failed: {0}")]
    Qp(QpError),
    /// The user cancelled; nothing changed.
    #[error("cancelled")]
    Cancelled,
    /// The highlight method needs a light array.
    #[error("the highlight method needs at least one light array")]
    NoLight,
    /// Parameters out of range.
    #[error("{0}")]
    Parameters(String),
    /// The region's lengths are outside what the fairing's arithmetic can represent.
    #[error(
        "the region's mean edge length is {mean_edge_length:e} and its extent {extent:e}: fairing works with up \
         to fourth powers of lengths, which f64 cannot represent outside {min:e} to {max:e}; rescale the mesh",
        min = FAIRING_LENGTHS.0,
        max = FAIRING_LENGTHS.1
    )]
    Scale {
        /// The region's mean edge length.
        mean_edge_length: f64,
        /// The diagonal of the patch's bounding box.
        extent: f64,
    },
}

/// The lengths (mean edge length and extent of the fairing patch) the fairing accepts. The energies and
/// their derivatives hold up to fourth powers of lengths and of their inverses, so beyond about 1e±75 they
/// overflow or underflow f64; these bounds leave a wide margin and refuse a model at 1e-200 rather than
/// report NaN.
pub const FAIRING_LENGTHS: (f64, f64) = (1e-60, 1e60);

impl From<QpError> for FairingError {
    fn from(e: QpError) -> Self {
        match e {
            QpError::Cancelled => Self::Cancelled,
            other => Self::Qp(other),
        }
    }
}
