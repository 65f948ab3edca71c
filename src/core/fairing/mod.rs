//! Removing local irregularities (method.md §2–6, the paper's Algorithm 2): a region, target highlight
//! lines (from OGH curves, or beyond the paper from the surface predicted without the defect, `predict`),
//! and a sequence of bound-constrained QPs that move the region's vertices along their
//! normals until the highlight lines inside follow the targets and the surface is fair. A bi-Laplacian
//! baseline (what CGAL's `Polygon_mesh_processing::fair` computes) sits beside it in the same API.
//!
//! Reading order: [`params`] (what a run is asked to do), [`prepare`] (the region, its patch and the OGH
//! targets; [`budget`] draws their lines within the node budget), [`resolve`] (which target source a run
//! uses: the rules in [`choice`], the validation in [`validation`], the measures of a source's change in
//! [`line_change`]; where the band leaves a region as it is, [`probe`] measures the baseline's fill on
//! holes of the region's size around it),
//! [`iteration`] (the run), [`report`] (what it says). The rest are the pieces they use: the region and
//! its rings ([`region`], [`patch`]), the targets ([`targets`], [`predict`], [`anisotropy`],
//! [`contours`]), the energies and their derivatives ([`energy`], [`derivatives`]), the fills
//! (`bilaplacian`, each made once per run through [`fill_memo`]), and the measures of the lines
//! ([`line_distance`], [`quality`]).

pub mod anisotropy;
mod bilaplacian;
pub mod budget;
pub mod choice;
pub mod contours;
pub mod derivatives;
pub mod energy;
mod error;
pub mod fill_memo;
pub mod iteration;
pub mod line_change;
pub mod line_distance;
pub mod ogh;
pub mod params;
pub mod patch;
pub mod predict;
pub mod prepare;
pub mod probe;
pub mod quality;
pub mod region;
pub mod report;
pub mod resolve;
pub mod targets;
pub mod validation;

pub use self::budget::{prepare_within_budget, BudgetedPreparation, GRAZING_FALLBACK_DEGREES};
pub use self::energy::{FairMode, FieldTarget, Residual, TargetSource};
pub use self::error::{FairingError, FAIRING_LENGTHS};
pub use self::iteration::fair;
pub use self::params::{FairingParams, Method};
pub(crate) use self::prepare::region_side;
pub use self::prepare::{field_targets, prepare, Prepared, CREASE_ANGLE_DEGREES};
pub use self::region::{Border, Region, RegionError};
pub use self::report::{
    FairingOutcome, FairingReport, FreeBorderRefusal, IterationFigures, PhaseTimes, PredictionReport, Progress,
    UntargetedRunReport,
};
pub use self::resolve::{choose_target_source, resolve_targets, validate_candidates, FIELD_ELONGATION};
