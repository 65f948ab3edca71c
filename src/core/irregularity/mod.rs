//! The irregularity finder (beyond the paper, which relies on the designer's eye): scores every highlight
//! line by the variation of its curvature along arc length, lists the worst spots and proposes a region
//! around one, large enough that fairing can move all of it.

mod crossing;
mod score;
mod smoothing;
mod spot;
mod suggest;

pub use crossing::{crossing_array, widen_with_crossing_arrays};
pub use score::{
    default_features, feature_edges, feature_mask, mask_around, score_lines, score_lines_with, threshold_above_zigzag,
    LineScores, DEFAULT_THRESHOLD, FEATURE_ANGLE_DEGREES, FEATURE_RINGS, MIN_NODES, NOISE_SCALE, WINDOWS,
};
pub use smoothing::{smooth, Ends};
pub use spot::{find_spots, touching, Spot};
pub use suggest::{suggest_region, SuggestError, Suggestion};
