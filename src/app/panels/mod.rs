//! The window's panels, one file each. A panel over one part of the state is a `*_ui` function of that
//! part (egui's `backend_panel.rs` style) that returns what it needs the rest of the window to do:
//! `view_ui` (View, Scene), `irregularity_ui` (Inspection), `region_ui` (RegionEdit, with the preview),
//! `fairing_ui` (Fairing), `history_ui` (History and the messages). The menu bar with the status bar and
//! the Mesh panel act on the whole document (open, save, mesh fixes) and take the app. `ui.rs` keeps the
//! window layout and the prompts, and carries out what the panels return.

pub(crate) mod fairing_panel;
pub(crate) mod history_panel;
pub(crate) mod irregularity_panel;
mod menu_bar;
pub(crate) mod mesh_panel;
pub(crate) mod region_panel;
pub(crate) mod view_panel;
