//! What the window does on the user's behalf, as `impl SheenApp` blocks, one file per part of the state
//! they mainly change. Each action may touch several parts (a fairing changes the document, the history
//! and the scene), which is why they live on [`super::SheenApp`] and not on the parts themselves.

mod document;
mod fairing;
mod inspection;
mod region;
