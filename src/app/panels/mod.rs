//! The window's panels, one file each, every one a `*_ui` function over the part of the app it edits
//! (egui's `backend_panel.rs` style). The rest of the panels still live in `ui.rs` (issue 16 moves them
//! here one by one).

pub(crate) mod mesh_panel;
