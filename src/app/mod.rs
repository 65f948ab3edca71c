//! The desktop app: an eframe window with a wgpu viewport, the light array, region tools, and the fairing
//! on a background worker. A thin client of [`crate::core`]; drawing goes through [`crate::render`].

// The window and its frame loop, and the parts its state is made of.
mod sheen_app;
mod state;
// What the user does: actions over the parts, the panels that trigger them, the viewport, the layout.
mod actions;
mod panels;
mod ui;
mod viewport;
// The background workers (lines, preview, fairing, loading, recovery).
mod workers;
// Building blocks the parts use.
mod camera;
mod curvature_view;
mod document;
mod history;
mod light_controls;
mod quality_summary;
mod targets_display;
mod tools;

use std::path::PathBuf;

pub use camera::{Camera, StandardView, UpAxis};
pub use document::Document;
pub use history::{Change, History};
pub use light_controls::{Axis, LightControls, DEFAULT_GRAZING_DEG};
pub use quality_summary::QualitySummary;
pub use sheen_app::{Notice, PendingAction, Prompt, SheenApp};
pub use state::{Derived, DisplayState, Fairing, Inspection, RegionEdit, Scene, View, ViewMode};
pub use targets_display::TargetsDisplay;
pub use tools::{LassoStroke, SelectMode, Tool};
pub use workers::latest_worker::{LatestWorker, Waker};
pub use workers::preview::{preview_region, PreviewJob, PreviewResult, SampledTarget};
pub use workers::recovery::{Recovery, RecoveryRecord};
pub use workers::scene_jobs::{
    extract_highlights, heat_color, FeatureOptions, HighlightJob, HighlightResult, HighlightScratch, Irregularities,
};

/// The window's options: size, title, and the wgpu renderer.
pub fn native_options() -> eframe::NativeOptions {
    eframe::NativeOptions {
        viewport: egui::ViewportBuilder::default()
            .with_title("Sheen")
            .with_inner_size([1280.0, 800.0])
            .with_min_inner_size([640.0, 400.0])
            .with_drag_and_drop(true),
        renderer: eframe::Renderer::Wgpu,
        ..Default::default()
    }
}

/// Opens the window on `path`, or on the embedded demo; returns when the window closes.
pub fn run(path: Option<PathBuf>) -> Result<(), String> {
    eframe::run_native(
        "Sheen",
        native_options(),
        Box::new(move |cc| {
            let app = SheenApp::new(cc, path);
            Ok(Box::new(match Recovery::default_dir() {
                Some(dir) => app.with_recovery(Recovery::new(dir)),
                None => app,
            }))
        }),
    )
    .map_err(|e| format!("could not open the window: {e}"))
}
