//! The irregularity finder's part of the state: whether it runs, its threshold and what it found.

use super::super::workers::scene_jobs::{FeatureOptions, Irregularities};

/// The irregularity finder's settings and its latest result: the Irregularities panel's part.
pub struct Inspection {
    /// Whether the finder runs with every line extraction.
    pub find_irregularities: bool,
    /// Spots scoring at least this are listed.
    pub irregularity_threshold: f64,
    /// The latest result, if any.
    pub irregularities: Option<Irregularities>,
    /// The highlight generation it was computed for (it is current when that is the scene's).
    pub irregularities_generation: u64,
    /// The spot picked in the list.
    pub selected_spot: Option<usize>,
    /// Whether spots are listed from the mesh's own zigzag where it exceeds the threshold (on by default).
    pub above_zigzag: bool,
    /// Whether the finder leaves the lines near design features unscored, at which angle, and whether the
    /// features are drawn.
    pub features: FeatureOptions,
}

impl Default for Inspection {
    fn default() -> Self {
        Self {
            find_irregularities: false,
            irregularity_threshold: crate::core::irregularity::DEFAULT_THRESHOLD,
            irregularities: None,
            irregularities_generation: 0,
            selected_spot: None,
            above_zigzag: true,
            features: FeatureOptions::default(),
        }
    }
}

impl Inspection {
    /// The finder's result if it is for the lines of `highlight_generation` (the scene's current ones) and
    /// the finder is on.
    pub fn current(&self, highlight_generation: u64) -> Option<&Irregularities> {
        let current = self.irregularities_generation == highlight_generation && self.find_irregularities;
        self.irregularities.as_ref().filter(|_| current)
    }
}
