//! The window's panels, one file each, every one a `*_ui` function over the part of the app it edits
//! (egui's `backend_panel.rs` style) or an `impl SheenApp` block holding that panel's methods. `ui.rs`
//! keeps the window layout, the viewport and the prompts.

mod fairing_panel;
pub(crate) mod history_panel;
pub(crate) mod irregularity_panel;
mod menu_bar;
pub(crate) mod mesh_panel;
mod region_panel;
pub(crate) mod view_panel;
