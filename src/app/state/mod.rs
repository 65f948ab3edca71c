//! The parts the window's state is made of, each owned by [`super::SheenApp`] and edited by its own panel:
//! what the user looks with ([`View`]), the region being edited ([`RegionEdit`]), the fairing
//! ([`Fairing`]), the irregularity finder ([`Inspection`]) and what the viewport draws ([`Scene`]).
//!
//! A new toggle belongs to one part and is shown by one panel; if it changes what is drawn, the panel
//! calls [`Scene::invalidate`].

mod fairing;
mod inspection;
mod region_edit;
pub(crate) mod scene;
mod view;

pub use fairing::Fairing;
pub(crate) use fairing::RunningFair;
pub use inspection::Inspection;
pub(crate) use region_edit::BrushStroke;
pub use region_edit::RegionEdit;
pub use scene::{Derived, Scene};
pub use view::{DisplayState, View, ViewMode};
