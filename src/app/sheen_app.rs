//! The application state and its frame loop: it owns the document, the workers and the view state, and
//! lays out the panels around the viewport.

use std::path::{Path, PathBuf};
use std::sync::Arc;
use std::time::Instant;

use glam::DVec3;

use super::camera::{Camera, UpAxis};
use super::document::Document;
use super::history::{Change, History};
use super::light_controls::{light_segments, Axis, LightControls};
use super::quality_summary::QualitySummary;
use super::state::scene::LightKey;
use super::state::{BrushStroke, Derived, Fairing, Inspection, RegionEdit, RunningFair, Scene, View};
pub use super::state::{DisplayState, ViewMode};
use super::tools::SelectMode;
use super::workers::fairing_worker::{FairingEvent, FairingJob};
use super::workers::latest_worker::Waker;
use super::workers::loader::LoadJob;
use super::workers::recovery::{Recovery, RecoveryRecord};
use super::workers::scene_jobs::{HighlightJob, Irregularities, PreviewJob, PreviewResult, SampledTarget};
use crate::core::fairing::{FairingParams, Region};
use crate::core::irregularity::{touching, widen_with_crossing_arrays, Spot};
use crate::core::mesh::normals::vertex_normals_of;
use crate::core::session::{Session, SessionFairing, SESSION_VERSION};
use crate::core::LightArray;

use crate::render::{LineData, LineInstance, MeshData, RegionMark};

/// A message shown in the window.
#[derive(Debug, Clone, PartialEq)]
pub struct Notice {
    /// The text.
    pub text: String,
    /// An error rather than information.
    pub is_error: bool,
}

/// A question the window is waiting for the user to answer.
#[derive(Debug, Clone, PartialEq)]
pub enum Prompt {
    /// Saving would replace the loaded file.
    ConfirmOverwrite(PathBuf),
    /// Unsaved changes before `then` happens.
    UnsavedChanges(PendingAction),
    /// Type a file name (when no file dialog is available).
    SavePath(String),
    /// Type a file name to open.
    OpenPath(String),
    /// A recovery copy from a session that did not end cleanly.
    Recover(RecoveryRecord),
    /// Type a project file name to save (when no file dialog is available).
    SaveSessionPath(String),
    /// Type a project file name to open.
    OpenSessionPath(String),
}

/// What waits for the unsaved-changes prompt.
#[derive(Debug, Clone, PartialEq)]
pub enum PendingAction {
    /// Close the window.
    Close,
    /// Open this file.
    Open(PathBuf),
    /// Show the open dialog.
    OpenDialog,
    /// Open the demo.
    Demo,
}

/// The Sheen window.
pub struct SheenApp {
    pub(crate) doc: Option<Document>,
    /// Camera, light arrays and display options.
    pub(crate) view: View,
    /// The region, its tools and the undo history.
    pub(crate) region_edit: RegionEdit,
    /// Fairing parameters, the run in progress and the region preview.
    pub(crate) fairing: Fairing,
    /// The irregularity finder.
    pub(crate) inspection: Inspection,
    /// What the viewport draws, derived from the rest.
    pub(crate) scene: Scene,
    /// The tolerance of the last seam weld (the Mesh panel's field).
    pub(crate) weld_tolerance: Option<f64>,
    pub(crate) loader: Option<LoadJob>,
    pub(crate) notices: Vec<Notice>,
    pub(crate) prompt: Option<Prompt>,
    pub(crate) allow_close: bool,
    pub(crate) waker: Waker,
    pub(crate) frame_ms: f32,
    pub(crate) last_frame: Option<Instant>,
    pub(crate) viewport_size_px: [u32; 2],
    pub(crate) viewport_rect: egui::Rect,
    pub(crate) title: String,
    pub(crate) recovery: Option<Recovery>,
    pub(crate) recovering: Option<RecoveryRecord>,
    pub(crate) pending_session: Option<Session>,
    pub(crate) has_gpu: bool,
    pub(crate) render_state: Option<egui_wgpu::RenderState>,
    pub(crate) pixels_per_point: f32,
}

impl SheenApp {
    /// Creates the app (for eframe), opening `path` or the demo.
    pub fn new(cc: &eframe::CreationContext<'_>, path: Option<PathBuf>) -> Self {
        let has_gpu = match &cc.wgpu_render_state {
            Some(rs) => {
                super::viewport::install(rs);
                true
            }
            None => false,
        };
        let ctx = cc.egui_ctx.clone();
        let waker: Waker = Arc::new(move || ctx.request_repaint());
        let mut app = Self::with_waker(waker);
        app.has_gpu = has_gpu;
        app.render_state = cc.wgpu_render_state.clone();
        match path {
            Some(p) => app.open(p),
            None => app.open_demo(),
        }
        app
    }

    /// Keeps a recovery copy of unsaved fairing results in `recovery`, and offers the copy a previous
    /// session left behind.
    pub fn with_recovery(mut self, recovery: Recovery) -> Self {
        if let Some(record) = recovery.pending() {
            self.prompt = Some(Prompt::Recover(record));
        }
        self.recovery = Some(recovery);
        self
    }

    /// The project file of the current review, if a mesh is open.
    pub fn session(&self) -> Option<Session> {
        let doc = self.doc.as_ref()?;
        let display = DisplayState {
            camera: self.view.camera,
            light: self.view.light,
            crossed: self.view.crossed,
            view_mode: self.view.view_mode,
            shading: self.view.display.shading,
        };
        Some(Session {
            version: SESSION_VERSION,
            mesh: doc.source_path.clone(),
            lights: self.lights().iter().map(LightArray::to_json).collect(),
            region: (!self.region_edit.region.is_empty())
                .then(|| self.region_edit.region.to_description(&doc.loaded.source_of_vertex)),
            fairing: SessionFairing::from(&self.fairing.params),
            display: serde_json::to_value(display).unwrap_or(serde_json::Value::Null),
        })
    }

    /// Saves the project file (`NAME.sheen.json`).
    pub fn save_session(&mut self, path: &Path) -> Result<(), String> {
        let session = self.session().ok_or("open a mesh first")?;
        session.save(path).map_err(|e| e.to_string())?;
        self.notify(format!("saved the session {}", path.display()), false);
        Ok(())
    }

    /// Opens a project file: loads its mesh, then restores its lights, region, parameters and view.
    pub fn open_session(&mut self, path: &Path) -> Result<(), String> {
        let session = Session::load(path).map_err(|e| e.to_string())?;
        let is_demo = !session.mesh.exists() && session.mesh.file_name().is_some_and(|n| n == "demo-panel.obj");
        if is_demo {
            self.open_demo();
            self.pending_session = Some(session);
            self.apply_pending_session();
        } else {
            self.open(session.mesh.clone());
            self.pending_session = Some(session);
        }
        Ok(())
    }

    fn apply_pending_session(&mut self) {
        let Some(session) = self.pending_session.take() else { return };
        let Some(doc) = &self.doc else { return };
        self.fairing.params = session.fairing.params();
        if let Ok(display) = serde_json::from_value::<DisplayState>(session.display.clone()) {
            self.view.camera = display.camera;
            self.view.light = display.light;
            self.view.crossed = display.crossed;
            self.view.view_mode = display.view_mode;
            self.view.display.shading = display.shading;
        }
        if let Some(r) = &session.region {
            match Region::from_description(r, doc.surface.mesh().positions(), &doc.loaded.vertex_of_source) {
                Ok(region) => self.set_region(region, "session region"),
                Err(e) => self.notify(format!("the session's region does not fit this mesh: {e}"), true),
            }
        }
        self.scene.invalidate(Derived::Lines);
        self.request_preview();
    }

    /// Writes the last fairing's quality report into `dir`: `NAME-report.json` (the summary, the parameters
    /// and every iteration's figures) and `NAME-report.csv` (the summary), for a design review.
    pub fn export_report(&mut self, dir: &Path) -> Result<Vec<PathBuf>, String> {
        let summary = self.fairing.summary.ok_or("fair a region first: the report describes a fairing")?;
        let stem = self
            .doc
            .as_ref()
            .and_then(|d| d.source_path.file_stem().map(|s| s.to_string_lossy().into_owned()))
            .unwrap_or_else(|| "sheen".into());
        let json = serde_json::json!({
            "mesh": self.doc.as_ref().map(|d| d.source_path.display().to_string()),
            "summary": summary,
            "parameters": SessionFairing::from(&self.fairing.params),
            "iterations": self.fairing.last_figures,
        });
        let json_path = dir.join(format!("{stem}-report.json"));
        let csv_path = dir.join(format!("{stem}-report.csv"));
        let png_path = dir.join(format!("{stem}-viewport.png"));
        let text = serde_json::to_string_pretty(&json).map_err(|e| e.to_string())?;
        let mut files = vec![
            crate::core::io::OutputFile { path: json_path.clone(), bytes: text.into_bytes() },
            crate::core::io::OutputFile { path: csv_path.clone(), bytes: summary.to_csv().into_bytes() },
        ];
        match self.viewport_png() {
            Ok(png) => files.push(crate::core::io::OutputFile { path: png_path, bytes: png }),
            Err(e) => self.notify(format!("the report has no viewport image: {e}"), false),
        }
        crate::core::io::write_files_atomically(&files).map_err(|e| e.to_string())?;
        let paths: Vec<PathBuf> = files.into_iter().map(|f| f.path).collect();
        let names: Vec<String> = paths.iter().map(|p| p.display().to_string()).collect();
        self.notify(format!("wrote {}", names.join(", ")), false);
        Ok(paths)
    }

    /// The viewport as it is drawn now, rendered again offscreen at its size in pixels, as PNG bytes.
    pub fn viewport_png(&self) -> Result<Vec<u8>, String> {
        let rs = self.render_state.as_ref().ok_or("no GPU renderer")?;
        let r = self.viewport_rect;
        let size = [
            (r.width() * self.pixels_per_point).round().max(1.0) as u32,
            (r.height() * self.pixels_per_point).round().max(1.0) as u32,
        ];
        let frame = self.scene_frame(f64::from(r.width().max(1.0)) / f64::from(r.height().max(1.0)));
        let sample_count = crate::render::SceneRenderer::best_sample_count(&rs.adapter);
        let mut scene =
            crate::render::SceneRenderer::new(&rs.device, egui_wgpu::wgpu::TextureFormat::Rgba8Unorm, sample_count);
        let pixels = crate::render::render_to_rgba(&rs.device, &rs.queue, &mut scene, size, &frame)
            .map_err(|e| e.to_string())?;
        let image = image::RgbaImage::from_raw(size[0], size[1], pixels).ok_or("the image has the wrong size")?;
        let mut png = Vec::new();
        image.write_to(&mut std::io::Cursor::new(&mut png), image::ImageFormat::Png).map_err(|e| e.to_string())?;
        Ok(png)
    }

    /// Opens a recovery copy as unsaved work on its original file.
    pub fn recover(&mut self, record: RecoveryRecord) {
        self.open(record.copy.clone());
        self.recovering = Some(record);
    }

    pub(crate) fn write_recovery(&self) {
        if let (Some(recovery), Some(doc)) = (&self.recovery, &self.doc) {
            if doc.dirty {
                recovery.write(Arc::clone(&doc.loaded), doc.surface.mesh().clone());
            }
        }
    }

    pub(crate) fn clear_recovery(&self) {
        if let Some(recovery) = &self.recovery {
            recovery.clear();
        }
    }

    /// The app without a window (tests of its logic use it directly).
    pub fn with_waker(waker: Waker) -> Self {
        Self {
            doc: None,
            view: View::default(),
            region_edit: RegionEdit::default(),
            fairing: Fairing::new(&waker),
            inspection: Inspection::default(),
            scene: Scene::new(&waker),
            weld_tolerance: None,
            loader: None,
            notices: Vec::new(),
            prompt: None,
            allow_close: false,
            waker,
            frame_ms: 0.0,
            last_frame: None,
            viewport_size_px: [1, 1],
            viewport_rect: egui::Rect::from_min_size(egui::Pos2::ZERO, egui::vec2(1.0, 1.0)),
            title: String::new(),
            recovery: None,
            recovering: None,
            pending_session: None,
            has_gpu: false,
            render_state: None,
            pixels_per_point: 1.0,
        }
    }

    fn next_generation(&mut self) -> u64 {
        self.scene.next_generation()
    }

    /// Shows a message in the window.
    pub(crate) fn notify(&mut self, text: impl Into<String>, is_error: bool) {
        self.notices.push(Notice { text: text.into(), is_error });
        if self.notices.len() > 6 {
            self.notices.remove(0);
        }
    }

    // ----- documents -----

    /// Opens the embedded demo.
    pub fn open_demo(&mut self) {
        match Document::demo() {
            Ok(doc) => self.set_document(doc),
            Err(e) => self.notify(format!("could not build the demo: {e}"), true),
        }
    }

    /// Starts loading `path` in the background (the current document stays until it has loaded).
    pub fn open(&mut self, path: PathBuf) {
        self.loader = Some(LoadJob::start(path, Arc::clone(&self.waker)));
    }

    /// Whether a load is in progress.
    pub fn is_loading(&self) -> bool {
        self.loader.is_some()
    }

    fn set_document(&mut self, doc: Document) {
        if let Some(f) = &self.fairing.fair {
            f.job.cancel();
        }
        self.fairing.fair = None;
        let (min, max) = doc.surface.mesh().bounding_box();
        self.view.camera = Camera::fitted(min, max, doc.up, self.viewport_aspect());
        let up_axis = match doc.up {
            UpAxis::Y => Axis::Y,
            UpAxis::Z => Axis::Z,
        };
        self.view.light = LightControls::preset(up_axis, Axis::X);
        self.region_edit.region = Region::empty(doc.surface.mesh().vertex_count());
        self.weld_tolerance = None;
        self.region_edit.history.clear();
        for w in &doc.loaded.warnings {
            self.notices.push(Notice { text: format!("{}: {w}", doc.name), is_error: false });
        }
        self.doc = Some(doc);
        self.reset_derived();
    }

    /// The GPU index buffer, the lines, the preview and the fairing summary follow a change of the mesh's
    /// triangles (a mesh-health fix or its undo); the recovery copy too.
    fn topology_changed(&mut self) {
        self.reset_derived();
        self.write_recovery();
    }

    /// Drops everything derived from the document's mesh (GPU buffers, lines, preview, fairing summary) and
    /// asks for it again: after a new document or a change of its triangles.
    fn reset_derived(&mut self) {
        let topology_generation = self.next_generation();
        let Some(doc) = &self.doc else { return };
        self.scene.mesh_data = Arc::new(MeshData {
            generation: topology_generation,
            topology_generation,
            origin_world: doc.center,
            vertices: Vec::new(),
            indices: MeshData::indices_of(doc.surface.mesh().triangles()),
        });
        self.fairing.summary = None;
        self.fairing.last_figures.clear();
        self.fairing.preview = None;
        self.scene.preview_lines = Arc::new(LineData::default());
        self.scene.preview_lines_faint = Arc::new(LineData::default());
        self.scene.before_lines = Arc::new(LineData::default());
        self.scene.preview_positions = None;
        self.view.show_before = false;
        self.scene.invalidate(Derived::MeshData);
        self.scene.invalidate(Derived::Lines);
        self.request_preview();
    }

    /// Applies a mesh-health fix: `fix` turns the document's state into the fixed one (or says why not);
    /// the change is one undo step labelled `label`, and the region is cleared (its vertices are numbered
    /// by the old mesh).
    fn apply_mesh_fix(&mut self, label: &str, fix: impl FnOnce(&Document) -> Result<MeshFix, String>) {
        if self.fairing.fair.is_some() {
            self.notify("wait for the fairing to finish (or cancel it) before fixing the mesh", true);
            return;
        }
        let Some(doc) = &mut self.doc else { return };
        let (loaded, surface, original_positions, message) = match fix(doc) {
            Ok(fixed) => fixed,
            Err(e) => {
                self.notify(format!("{label}: {e}"), true);
                return;
            }
        };
        let before = Box::new(doc.mesh_state(&self.region_edit.region));
        let health = Arc::new(crate::core::health::mesh_health(surface.mesh(), surface.topology()));
        let after = Box::new(super::history::MeshState {
            loaded,
            region: Region::empty(surface.mesh().vertex_count()),
            surface: Arc::new(surface),
            original_positions,
            health,
        });
        self.region_edit.region = doc.set_mesh_state(&after);
        // The panel proposes a tolerance for the mesh as it now is.
        self.weld_tolerance = None;
        self.region_edit.history.push(Change::Mesh { label: label.into(), before, after });
        self.notify(message, false);
        self.topology_changed();
    }

    /// Merges the vertices closer than `eps` (the Mesh panel proposes
    /// [`crate::core::health::MeshHealth::proposed_weld_tolerance`]): open seams close and the lines run
    /// across them. The file's other bytes are kept by the save.
    pub fn weld_seams(&mut self, eps: f64) {
        self.apply_mesh_fix("weld seams", |doc| {
            let (loaded, merged, collapsed) = doc.loaded.welded(doc.surface.mesh(), eps).map_err(|e| e.to_string())?;
            let merged_count = doc.surface.mesh().vertex_count() - merged.vertex_count();
            let original = Arc::new(loaded.mesh.positions().to_vec());
            let message = format!("welded {merged_count} vertices within {eps:.3e} ({collapsed} triangles collapsed)");
            Ok((Arc::new(loaded), crate::core::Surface::new(merged), original, message))
        });
    }

    /// Drops the triangles whose vertex set repeats an earlier one's.
    pub fn drop_duplicate_faces(&mut self) {
        self.apply_mesh_fix("drop duplicated faces", |doc| {
            let (mesh, dropped) =
                crate::core::health::drop_duplicate_faces(doc.surface.mesh()).map_err(|e| e.to_string())?;
            rewritten(doc, &mesh, format!("dropped {dropped} duplicated faces"))
        });
    }

    /// Flips triangles so that each connected piece is consistently oriented (the larger area decides).
    pub fn orient_faces(&mut self) {
        self.apply_mesh_fix("orient faces", |doc| {
            let (mesh, flipped) = crate::core::health::orient_consistently(doc.surface.mesh(), doc.surface.topology())
                .map_err(|e| e.to_string())?;
            rewritten(doc, &mesh, format!("flipped {flipped} faces"))
        });
    }

    /// The open document.
    pub fn document(&self) -> Option<&Document> {
        self.doc.as_ref()
    }

    /// Saves to `path`. Replacing the loaded file needs `overwrite_input` (the window asks first).
    pub fn save_to(&mut self, path: &Path, overwrite_input: bool) -> Result<(), String> {
        let Some(doc) = &mut self.doc else { return Err("nothing to save".into()) };
        if self.fairing.fair.is_some() {
            return Err("wait for the fairing to finish (or cancel it) before saving".into());
        }
        let warnings = doc.save(path, overwrite_input)?;
        if let Some(recovery) = &self.recovery {
            recovery.clear();
        }
        let name = path.display().to_string();
        for w in warnings {
            self.notify(format!("{name}: {w}"), false);
        }
        self.notify(format!("saved {name}"), false);
        Ok(())
    }

    /// Save: to the last saved file, else ask for a name.
    pub(crate) fn save(&mut self) {
        let Some(doc) = &self.doc else { return };
        match doc.save_path.clone() {
            Some(p) if !doc.is_input(&p) => {
                if let Err(e) = self.save_to(&p, false) {
                    self.notify(e, true);
                }
            }
            Some(p) => self.prompt = Some(Prompt::ConfirmOverwrite(p)),
            None => self.save_as(),
        }
    }

    /// Save As: a file dialog with `NAME-faired.EXT` proposed.
    pub(crate) fn save_as(&mut self) {
        let Some(doc) = &self.doc else { return };
        let default = doc.default_save_name();
        let dialog = rfd::FileDialog::new()
            .set_file_name(default.file_name().map(|n| n.to_string_lossy().into_owned()).unwrap_or_default())
            .add_filter("meshes", &["obj", "gltf", "glb", "stl", "ply", "off"]);
        let dialog = match default.parent().filter(|p| !p.as_os_str().is_empty()) {
            Some(dir) => dialog.set_directory(dir),
            None => dialog,
        };
        match dialog.save_file() {
            Some(path) => self.save_checked(path),
            None => self.prompt = Some(Prompt::SavePath(default.display().to_string())),
        }
    }

    /// Saves to a path the user chose (a file dialog's answer), asking first if it is the opened file.
    pub fn save_checked(&mut self, path: PathBuf) {
        if self.doc.as_ref().is_some_and(|d| d.is_input(&path)) {
            self.prompt = Some(Prompt::ConfirmOverwrite(path));
        } else if let Err(e) = self.save_to(&path, false) {
            self.notify(e, true);
        }
    }

    /// Runs `action`, first asking about unsaved changes.
    pub(crate) fn guarded(&mut self, action: PendingAction) {
        if self.doc.as_ref().is_some_and(|d| d.dirty) {
            self.prompt = Some(Prompt::UnsavedChanges(action));
        } else {
            self.perform(action);
        }
    }

    pub(crate) fn perform(&mut self, action: PendingAction) {
        match action {
            PendingAction::Close => {
                self.clear_recovery();
                self.allow_close = true;
            }
            PendingAction::Open(p) => self.open(p),
            PendingAction::Demo => self.open_demo(),
            PendingAction::OpenDialog => {
                let dialog = rfd::FileDialog::new().add_filter("meshes", &["obj", "gltf", "glb", "stl", "ply", "off"]);
                match dialog.pick_file() {
                    Some(p) => self.open(p),
                    None => self.prompt = Some(Prompt::OpenPath(String::new())),
                }
            }
        }
    }

    // ----- lights -----

    /// The light arrays in use (the main one, and the crossed one when enabled).
    pub fn lights(&self) -> Vec<LightArray> {
        let Some(doc) = &self.doc else { return Vec::new() };
        let mut lights = Vec::new();
        match self.view.light.to_light(doc.center, doc.radius) {
            Ok(l) => lights.push(l),
            Err(_) => return lights,
        }
        if self.view.crossed {
            if let Ok(l) = self.view.light.crossed().to_light(doc.center, doc.radius) {
                lights.push(l);
            }
        }
        lights
    }

    /// The light arrays the fairing and its target preview work with: [`Self::lights`] without the grazing
    /// cut-off, as `sheen fair` and a replayed session see them.
    pub fn fairing_lights(&self) -> Vec<LightArray> {
        self.lights().into_iter().map(LightArray::without_grazing).collect()
    }

    /// The curvature shown by the colour map, or `None` when it is off.
    pub fn curvature_map(&self) -> Option<crate::core::curvature::CurvatureKind> {
        self.view.curvature.kind
    }

    /// Shows the curvature colour map of `kind` (or turns it off).
    pub fn set_curvature_map(&mut self, kind: Option<crate::core::curvature::CurvatureKind>) {
        if self.view.set_curvature_map(kind) {
            self.scene.invalidate(Derived::MeshData);
        }
    }

    /// The curvature map's colour range and the value under the pointer, where shown.
    pub fn curvature_readout(&self) -> Option<((f64, f64), Option<f64>)> {
        self.view.curvature.kind.map(|_| (self.view.curvature.range, self.view.curvature.hover))
    }

    /// How the targets and movable marks are drawn.
    pub fn set_targets_display(&mut self, display: super::targets_display::TargetsDisplay) {
        self.view.targets_display = display;
    }

    /// The light controls as set.
    pub fn light_controls(&self) -> &LightControls {
        &self.view.light
    }

    /// Polylines of the lines on show, over all arrays.
    pub fn polyline_count(&self) -> usize {
        self.scene.highlight_stats.polylines
    }

    /// Highlight nodes the grazing cut-off left out of the lines on show, over all arrays.
    pub fn grazing_left_out(&self) -> u64 {
        self.scene.highlight_stats.grazing_left_out
    }

    /// The light controls (tests and the panel change them).
    pub fn light_controls_mut(&mut self) -> &mut LightControls {
        &mut self.view.light
    }

    // ----- region -----

    /// The current region.
    pub fn region(&self) -> &Region {
        &self.region_edit.region
    }

    /// Replaces the region as one undo step.
    pub(crate) fn set_region(&mut self, region: Region, label: &str) {
        if region == self.region_edit.region {
            return;
        }
        let before = std::mem::replace(&mut self.region_edit.region, region);
        self.region_edit.history.push(Change::Region {
            label: label.into(),
            before,
            after: self.region_edit.region.clone(),
        });
        self.request_preview();
    }

    /// Selects the visible vertices inside `polygon_px` (viewport pixels) with `mode`.
    pub fn apply_lasso(&mut self, polygon_px: &[egui::Pos2], mode: SelectMode) {
        let Some(depth) = self.depth_buffer() else { return };
        let picked = match self.pick(polygon_px, &depth) {
            Ok(r) => r,
            Err(e) => {
                self.notify(e, true);
                return;
            }
        };
        let mut region = self.region_edit.region.clone();
        let label = match mode {
            SelectMode::Replace => {
                region = picked;
                "lasso"
            }
            SelectMode::Add => {
                region.combine(&picked, true);
                "lasso add"
            }
            SelectMode::Subtract => {
                region.combine(&picked, false);
                "lasso subtract"
            }
        };
        self.set_region(region, label);
    }

    /// The software depth buffer of the current view (what the lasso and the brush test visibility with).
    pub(crate) fn depth_buffer(&self) -> Option<crate::core::mesh::visibility::DepthBuffer> {
        let doc = self.doc.as_ref()?;
        let [w, h] = self.viewport_size_px;
        let aspect = f64::from(w.max(1)) / f64::from(h.max(1));
        let mesh = doc.surface.mesh();
        Some(crate::core::mesh::visibility::DepthBuffer::render(
            mesh.positions(),
            mesh.triangles(),
            self.view.camera.clip_from_world(aspect),
            w as usize,
            h as usize,
        ))
    }

    /// The visible vertices inside `polygon_px` (viewport points).
    pub(crate) fn pick(
        &self,
        polygon_px: &[egui::Pos2],
        depth: &crate::core::mesh::visibility::DepthBuffer,
    ) -> Result<Region, String> {
        let doc = self.doc.as_ref().ok_or("no mesh")?;
        let [w, h] = self.viewport_size_px;
        let (wf, hf) = (f64::from(w.max(1)), f64::from(h.max(1)));
        let polygon_ndc: Vec<glam::DVec2> = polygon_px
            .iter()
            .map(|p| glam::DVec2::new(f64::from(p.x) / wf * 2.0 - 1.0, 1.0 - f64::from(p.y) / hf * 2.0))
            .collect();
        let positions = doc.surface.mesh().positions();
        Region::from_lasso(positions, self.view.camera.clip_from_world(wf / hf), &polygon_ndc, |v| {
            depth.is_visible(positions[v as usize], 2e-4)
        })
        .map_err(|e| e.to_string())
    }

    /// Starts a brush stroke (painting, or erasing with `erase`) at `center_px` (viewport points).
    pub fn brush_start(&mut self, center_px: egui::Pos2, erase: bool) {
        let Some(depth) = self.depth_buffer() else { return };
        self.region_edit.brush_stroke = Some(BrushStroke { before: self.region_edit.region.clone(), depth, erase });
        self.brush_dab(center_px);
    }

    /// Paints (or erases) the visible vertices under the brush at `center_px`.
    pub fn brush_dab(&mut self, center_px: egui::Pos2) {
        let Some(stroke) = self.region_edit.brush_stroke.take() else { return };
        let r = self.region_edit.brush_radius_px;
        let circle: Vec<egui::Pos2> = (0..24)
            .map(|i| {
                let a = i as f32 / 24.0 * std::f32::consts::TAU;
                center_px + egui::vec2(r * a.cos(), r * a.sin())
            })
            .collect();
        if let Ok(dab) = self.pick(&circle, &stroke.depth) {
            self.region_edit.region.combine(&dab, !stroke.erase);
            self.scene.invalidate(Derived::MeshData);
        }
        self.region_edit.brush_stroke = Some(stroke);
    }

    /// Ends the stroke: one undo step for the whole stroke.
    pub fn brush_end(&mut self) {
        let Some(stroke) = self.region_edit.brush_stroke.take() else { return };
        if stroke.before != self.region_edit.region {
            let label = if stroke.erase { "brush erase" } else { "brush" };
            self.region_edit.history.push(Change::Region {
                label: label.into(),
                before: stroke.before,
                after: self.region_edit.region.clone(),
            });
            self.request_preview();
        }
    }

    /// The brush radius in points.
    pub fn brush_radius_mut(&mut self) -> &mut f32 {
        &mut self.region_edit.brush_radius_px
    }

    /// Grows the region by one ring.
    pub fn grow_region(&mut self) {
        if let Some(doc) = &self.doc {
            let mut r = self.region_edit.region.clone();
            r.grow(doc.surface.topology());
            self.set_region(r, "grow");
        }
    }

    /// Shrinks the region by one ring.
    pub fn shrink_region(&mut self) {
        if let Some(doc) = &self.doc {
            let mut r = self.region_edit.region.clone();
            r.shrink(doc.surface.topology());
            self.set_region(r, "shrink");
        }
    }

    /// Clears the region.
    pub fn clear_region(&mut self) {
        if let Some(doc) = &self.doc {
            let empty = Region::empty(doc.surface.mesh().vertex_count());
            self.set_region(empty, "clear region");
        }
    }

    /// The latest region preview, if it matches the current region.
    pub fn preview(&self) -> Option<&PreviewResult> {
        self.fairing.preview.as_ref().filter(|p| p.generation == self.scene.preview_generation)
    }

    pub(crate) fn request_preview(&mut self) {
        if self.doc.is_none() {
            return;
        }
        let generation = self.next_generation();
        let lights = self.fairing_lights();
        let Some(doc) = &self.doc else { return };
        self.scene.preview_generation = generation;
        self.fairing.preview_worker.request(PreviewJob {
            surface: Arc::clone(&doc.surface),
            region: self.region_edit.region.clone(),
            lights,
            // The baseline follows no targets: the preview shows the OGH curves then, without predicting.
            target_source: match self.fairing.params.method {
                crate::core::fairing::Method::Bilaplacian => crate::core::fairing::TargetSource::Ogh,
                crate::core::fairing::Method::Highlight => self.fairing.params.target_source,
            },
            border: self.fairing.params.border,
            origin_world: doc.center,
            generation,
        });
        self.scene.invalidate(Derived::MeshData);
    }

    // ----- fairing -----

    /// Starts fairing the region on the worker thread.
    pub fn start_fair(&mut self) {
        if self.fairing.fair.is_some() {
            return;
        }
        let Some(doc) = &self.doc else { return };
        if self.region_edit.region.is_empty() {
            self.notify("select a region first (lasso tool)", true);
            return;
        }
        let targets: Vec<SampledTarget> = self.preview().map(|p| p.targets.clone()).unwrap_or_default();
        let job = FairingJob::start(
            Arc::clone(&doc.surface),
            self.region_edit.region.clone(),
            self.fairing_lights(),
            self.fairing.params,
            targets,
            Arc::clone(&self.waker),
        );
        self.view.show_before = false;
        self.fairing.fair = Some(RunningFair {
            job,
            figures: Vec::new(),
            region: self.region_edit.region.clone(),
            started: Instant::now(),
        });
    }

    /// Asks the running fairing to stop.
    pub fn cancel_fair(&mut self) {
        if let Some(f) = &self.fairing.fair {
            f.job.cancel();
        }
    }

    /// Whether a fairing is running.
    pub fn is_fairing(&self) -> bool {
        self.fairing.fair.is_some()
    }

    /// The figures of the last finished fairing.
    pub fn summary(&self) -> Option<&QualitySummary> {
        self.fairing.summary.as_ref()
    }

    fn poll_fair(&mut self) {
        let Some(fair) = &mut self.fairing.fair else { return };
        let events = fair.job.poll();
        let mut finished = None;
        for event in events {
            match event {
                FairingEvent::Iteration { figures, vertices, positions } => {
                    fair.figures.push(figures);
                    if let Some(doc) = &self.doc {
                        let mut all = doc.surface.mesh().positions().to_vec();
                        for (&v, &p) in vertices.iter().zip(&positions) {
                            if let Some(slot) = all.get_mut(v as usize) {
                                *slot = p;
                            }
                        }
                        self.scene.preview_positions = Some(all);
                        self.scene.invalidate(Derived::MeshData);
                    }
                }
                other => finished = Some(other),
            }
        }
        let Some(end) = finished else { return };
        let Some(fair) = self.fairing.fair.take() else { return };
        self.scene.preview_positions = None;
        self.scene.invalidate(Derived::MeshData);
        self.fairing.last_figures = fair.figures;
        match end {
            FairingEvent::Finished(done) => {
                // The lines on show are the surface's before this fairing (if they are current).
                self.scene.before_lines = if self.highlights_ready() {
                    let generation = self.next_generation();
                    Arc::new(super::targets_display::recolored(
                        &self.scene.highlight_lines,
                        super::targets_display::BEFORE_COLOR,
                        generation,
                    ))
                } else {
                    Arc::new(LineData::default())
                };
                let Some(doc) = &mut self.doc else { return };
                let old = doc.surface.mesh().positions();
                let new = &done.outcome.positions;
                let vertices: Vec<u32> =
                    (0..old.len() as u32).filter(|&v| old[v as usize] != new[v as usize]).collect();
                let before: Vec<DVec3> = vertices.iter().map(|&v| old[v as usize]).collect();
                let after: Vec<DVec3> = vertices.iter().map(|&v| new[v as usize]).collect();
                if let Err(e) = doc.set_vertices(&vertices, &after) {
                    self.notify(format!("the fairing result was not applied: {e}"), true);
                    return;
                }
                let report = &done.outcome.report;
                let label = format!(
                    "fair {} vertices ({} it.{})",
                    vertices.len(),
                    report.iterations.len(),
                    if report.converged { "" } else { ", not converged" }
                );
                self.region_edit.history.push(Change::Geometry { label, vertices, before, after });
                self.fairing.summary = Some(done.summary);
                self.write_recovery();
                if !report.converged {
                    self.notify(
                        format!("the fairing did not converge within {} iterations", report.params.max_iterations),
                        false,
                    );
                }
                if !report.runs_without_target.is_empty() {
                    self.notify(format!("{} runs had no target", report.runs_without_target.len()), false);
                }
                if let Some(reason) = &report.lines_unavailable {
                    self.notify(format!("{reason}: the region was left as it is; try the bi-Laplacian"), false);
                }
                if report.crease_edges > 0 {
                    self.notify(
                        format!("the region spans a crease ({} sharp edges): it was smoothed too", report.crease_edges),
                        false,
                    );
                }
                self.notify(format!("faired in {:.2} s", fair.started.elapsed().as_secs_f64()), false);
                self.scene.invalidate(Derived::Lines);
                self.request_preview();
            }
            FairingEvent::Cancelled => self.notify("fairing cancelled; the mesh is as it was", false),
            FairingEvent::Failed(msg) => self.notify(msg, true),
            FairingEvent::Iteration { .. } => {}
        }
    }

    // ----- undo -----

    /// Undoes the last change.
    pub fn undo(&mut self) {
        if self.fairing.fair.is_some() {
            return;
        }
        let Some(change) = self.region_edit.history.undo().cloned() else { return };
        self.apply(&change, false);
    }

    /// Redoes the last undone change.
    pub fn redo(&mut self) {
        if self.fairing.fair.is_some() {
            return;
        }
        let Some(change) = self.region_edit.history.redo().cloned() else { return };
        self.apply(&change, true);
    }

    /// Undoes or redoes until `done` changes are applied (the history list).
    pub(crate) fn go_to_history(&mut self, done: usize) {
        while self.region_edit.history.done_len() > done && self.region_edit.history.can_undo() {
            self.undo();
        }
        while self.region_edit.history.done_len() < done && self.region_edit.history.can_redo() {
            self.redo();
        }
    }

    fn apply(&mut self, change: &Change, forward: bool) {
        match change {
            Change::Geometry { vertices, before, after, .. } => {
                self.scene.before_lines = Arc::new(LineData::default());
                let Some(doc) = &mut self.doc else { return };
                let target = if forward { after } else { before };
                if let Err(e) = doc.set_vertices(vertices, target) {
                    self.notify(e, true);
                }
                self.scene.invalidate(Derived::Lines);
                self.write_recovery();
            }
            Change::Region { before, after, .. } => {
                self.region_edit.region = if forward { after.clone() } else { before.clone() };
            }
            Change::Mesh { before, after, .. } => {
                let Some(doc) = &mut self.doc else { return };
                self.region_edit.region = doc.set_mesh_state(if forward { after } else { before });
                self.topology_changed();
            }
        }
        self.request_preview();
    }

    /// The viewport's rectangle in window points (as laid out in the last frame).
    pub fn viewport_rect(&self) -> egui::Rect {
        self.viewport_rect
    }

    /// Width over height of the viewport as last laid out (1 before the first frame).
    pub fn viewport_aspect(&self) -> f64 {
        let r = self.viewport_rect;
        if r.width() > 1.0 && r.height() > 1.0 {
            f64::from(r.width()) / f64::from(r.height())
        } else {
            1.0
        }
    }

    /// Where a world point appears in the window, in points (for tests that drive the pointer).
    pub fn screen_point(&self, p_world: DVec3) -> Option<egui::Pos2> {
        let r = self.viewport_rect;
        let size = glam::DVec2::new(f64::from(r.width()), f64::from(r.height()));
        let p = self.view.camera.project(p_world, size)?;
        Some(r.min + egui::vec2(p.x as f32, p.y as f32))
    }

    // ----- irregularity finder -----

    /// Turns the irregularity finder (line scores, heat map, worst spots) on or off.
    pub fn set_find_irregularities(&mut self, on: bool) {
        self.inspection.find_irregularities = on;
    }

    /// The score above which a spot is listed.
    pub fn irregularity_threshold_mut(&mut self) -> &mut f64 {
        &mut self.inspection.irregularity_threshold
    }

    /// The finder's results for the lines on screen, once they are computed.
    pub fn irregularities(&self) -> Option<&Irregularities> {
        let current = self.inspection.irregularities_generation == self.scene.highlight_generation
            && self.inspection.find_irregularities;
        self.inspection.irregularities.as_ref().filter(|_| current)
    }

    /// Selects spot `index` of the list and centres the view on it.
    pub fn focus_spot(&mut self, index: usize) {
        let Some(spot) = self.irregularities().and_then(|i| i.spots.get(index)).cloned() else { return };
        self.inspection.selected_spot = Some(index);
        self.view.camera.target_world = spot.center_world;
    }

    /// Proposes a region around the selected spot (the worst one if none is selected) and the spots touching
    /// it, as one undo step: grown until fairing can move every vertex under them.
    pub fn suggest_region(&mut self) {
        let Some(found) = self.irregularities() else {
            self.notify("turn on Find irregularities and wait for the scores first", true);
            return;
        };
        let threshold = found.threshold;
        let chosen =
            self.inspection.selected_spot.filter(|&i| i < found.spots.len()).or((!found.spots.is_empty()).then_some(0));
        let group: Vec<Spot> = match chosen {
            Some(i) => {
                let positions = self.doc.as_ref().map_or(&[][..], |d| d.surface.mesh().positions());
                touching(&found.spots, i, positions)
            }
            None => found.worst.iter().cloned().collect(),
        };
        let Some(spot) = group.first().cloned() else {
            self.notify("no highlight line is long enough to judge: nothing to suggest", true);
            return;
        };
        let lights = self.lights();
        let Some(doc) = &self.doc else { return };
        let mesh = doc.surface.mesh();
        // The crossing arrays see the parts of the defect that run along the lines (module docs of
        // `core::irregularity::crossing`); scoring them here costs about one extraction and scoring pass.
        let features = crate::core::irregularity::default_features(&doc.surface);
        let group = widen_with_crossing_arrays(&doc.surface, &lights, group, threshold, &features);
        match crate::core::irregularity::suggest_region(mesh.positions(), doc.surface.topology(), &group) {
            Ok(suggestion) => {
                if spot.score < threshold {
                    self.notify(
                        format!(
                            "no spot reaches the threshold {threshold:.3}: suggested a region around the worst one \
                             (score {:.3})",
                            spot.score
                        ),
                        false,
                    );
                }
                if suggestion.uncovered > 0 {
                    self.notify(
                        format!(
                            "{} vertices under the spot lie on the mesh boundary or too close to it and stay fixed",
                            suggestion.uncovered
                        ),
                        false,
                    );
                }
                self.set_region(suggestion.region, "suggest region");
            }
            Err(e) => self.notify(format!("could not suggest a region: {e}"), true),
        }
    }

    /// Whether the highlight polylines for the current light are drawn (not an older result).
    pub fn highlights_ready(&self) -> bool {
        // A change that asks for new lines (a fix, an undo, a light move) clears `last_light` until the next
        // frame sends the request: until then the lines on show are not the current ones either.
        let requested = self.scene.lines_requested_for(&self.light_key());
        requested
            && self.scene.highlight_lines.generation == self.scene.highlight_generation
            && self.scene.highlight_generation != 0
    }

    /// What the lines on show depend on besides the mesh: the light controls, the crossed array and the
    /// finder's threshold (when it is on).
    fn light_key(&self) -> LightKey {
        (
            self.view.light,
            self.view.crossed,
            self.inspection.find_irregularities.then(|| self.inspection.irregularity_threshold.to_bits()),
        )
    }

    /// The display mode.
    pub fn set_view_mode(&mut self, mode: ViewMode) {
        self.view.view_mode = mode;
    }

    /// The fairing parameters (the panel edits them).
    pub fn params_mut(&mut self) -> &mut FairingParams {
        &mut self.fairing.params
    }

    /// The camera.
    pub fn camera_mut(&mut self) -> &mut Camera {
        &mut self.view.camera
    }

    /// The waiting prompt, if any.
    pub fn prompt(&self) -> Option<&Prompt> {
        self.prompt.as_ref()
    }

    /// Messages shown in the window.
    pub fn notices(&self) -> &[Notice] {
        &self.notices
    }

    fn update_title(&mut self, ctx: &egui::Context) {
        let title = match &self.doc {
            Some(d) => format!("{}{} — Sheen", d.name, if d.dirty { " *" } else { "" }),
            None => "Sheen".into(),
        };
        if self.title != title {
            ctx.send_viewport_cmd(egui::ViewportCommand::Title(title.clone()));
            self.title = title;
        }
    }

    /// The undo history (its labels are what the History panel lists).
    pub fn history(&self) -> &History {
        &self.region_edit.history
    }

    /// Whether there is a step to undo.
    pub fn can_undo(&self) -> bool {
        self.region_edit.history.can_undo()
    }

    // ----- per frame -----

    /// Collects worker results and keeps the drawn data up to date; called at the start of every frame.
    pub fn update_state(&mut self) {
        if let Some(loader) = &self.loader {
            if let Some(result) = loader.try_result() {
                self.loader = None;
                match result {
                    Ok(mut doc) => {
                        if let Some(record) = self.recovering.take() {
                            doc.dirty = true;
                            doc.source_path = record.input.clone();
                            doc.name = record
                                .input
                                .file_name()
                                .map_or_else(|| doc.name.clone(), |n| format!("{} (recovered)", n.to_string_lossy()));
                            self.notify(format!("recovered the unsaved work on {}", record.input.display()), false);
                        }
                        self.set_document(doc);
                        self.apply_pending_session();
                    }
                    Err(e) => {
                        self.recovering = None;
                        self.pending_session = None;
                        self.notify(e, true);
                    }
                }
            }
        }
        self.poll_fair();
        if let Some(r) = self.scene.highlight_worker.latest() {
            if r.generation == self.scene.highlight_generation || r.generation == 0 {
                self.scene.highlight_seconds = r.seconds;
                self.scene.highlight_stats = r.stats;
                self.scene.highlight_error = r.error;
                self.scene.highlight_lines = r.lines;
                if r.irregularities.is_some() || !self.inspection.find_irregularities {
                    self.inspection.irregularities = r.irregularities;
                    self.inspection.irregularities_generation = r.generation;
                    self.inspection.selected_spot = None;
                }
            } else {
                // An older result: still better than nothing while the new one computes.
                self.scene.highlight_lines = r.lines;
            }
        }
        if let Some(p) = self.fairing.preview_worker.latest() {
            if p.generation == self.scene.preview_generation {
                let generation = self.next_generation();
                self.scene.preview_lines_faint = Arc::new(super::targets_display::faint(&p.lines, generation));
                self.scene.preview_lines = Arc::clone(&p.lines);
                self.fairing.preview = Some(p);
                self.scene.invalidate(Derived::MeshData);
            }
        }
        if self.doc.is_none() {
            return;
        }
        let light_key = self.light_key();
        if self.scene.lines_wanted(light_key) {
            let lights = self.lights();
            let generation = self.next_generation();
            self.scene.highlight_generation = generation;
            let Some(doc) = &self.doc else { return };
            self.scene.highlight_worker.request(HighlightJob {
                surface: Arc::clone(&doc.surface),
                lights: lights.clone(),
                origin_world: doc.center,
                generation,
                irregularity_threshold: self
                    .inspection
                    .find_irregularities
                    .then_some(self.inspection.irregularity_threshold),
            });
            let mut instances = Vec::new();
            for (k, light) in lights.iter().enumerate() {
                let color = if k == 0 { [1.0, 0.85, 0.3, 0.35] } else { [0.85, 0.5, 1.0, 0.35] };
                for (a, b) in light_segments(light, doc.center, doc.radius) {
                    instances.push(LineInstance::new(a, b, doc.center, color, 0.5));
                }
                if k == 0 {
                    let h = super::light_controls::handle_point(light, doc.center);
                    instances.push(LineInstance::point(h, doc.center, [1.0, 0.85, 0.3, 1.0], 3.0));
                }
            }
            let light_generation = self.next_generation();
            self.scene.light_lines = Arc::new(LineData { generation: light_generation, instances });
            if !self.region_edit.region.is_empty() {
                self.request_preview();
            }
        }
        if self.scene.take_mesh_stale() {
            self.rebuild_mesh_data();
        }
    }

    fn rebuild_mesh_data(&mut self) {
        let generation = self.scene.next_generation();
        let Some(doc) = &self.doc else { return };
        let mesh = doc.surface.mesh();
        let (positions, normals): (&[DVec3], Vec<DVec3>) = if let Some(p) = &self.scene.preview_positions {
            (p, vertex_normals_of(p, mesh.triangles()))
        } else if self.view.show_before {
            (&doc.original_positions, vertex_normals_of(&doc.original_positions, mesh.triangles()))
        } else {
            (mesh.positions(), doc.surface.normals().to_vec())
        };
        let mut marks = vec![RegionMark::Outside; positions.len()];
        let region = self.fairing.fair.as_ref().map_or(&self.region_edit.region, |f| &f.region);
        for (mark, &inside) in marks.iter_mut().zip(region.flags()) {
            if inside {
                *mark = RegionMark::Region;
            }
        }
        if let Some(Ok(movable)) = self.preview().map(|p| &p.movable) {
            for &v in movable.iter() {
                if let Some(m) = marks.get_mut(v as usize) {
                    *m = RegionMark::Movable;
                }
            }
        }
        let displacement: Vec<f64> = if self.view.curvature.kind.is_some() {
            // The curvature map replaces the displacement map in the vertex buffer, already scaled.
            self.scene.colormap_max = 0.0;
            self.view.curvature.update(positions, mesh.triangles(), doc.surface.topology(), &normals)
        } else if self.view.show_colormap {
            let d: Vec<f64> =
                positions.iter().zip(doc.original_positions.iter()).map(|(a, b)| a.distance(*b)).collect();
            self.scene.colormap_max = d.iter().copied().fold(0.0, f64::max);
            d
        } else {
            self.scene.colormap_max = 0.0;
            Vec::new()
        };
        let vertices = MeshData::vertices_of(positions, &normals, &marks, &displacement, doc.center);
        let old = Arc::clone(&self.scene.mesh_data);
        self.scene.mesh_data = Arc::new(MeshData {
            generation,
            topology_generation: old.topology_generation,
            origin_world: doc.center,
            vertices,
            indices: old.indices.clone(),
        });
    }

    /// The largest displacement from the loaded positions of what is drawn (the colour map's scale).
    pub(crate) fn max_displacement(&self) -> f64 {
        self.scene.colormap_max
    }
}

impl eframe::App for SheenApp {
    fn ui(&mut self, ui: &mut egui::Ui, frame: &mut eframe::Frame) {
        // The previous frame's CPU time as eframe measured it (layout, our callbacks and the submit); between
        // frames the window idles, so wall time between frames would overstate it.
        let t = Instant::now();
        let previous = frame.info().cpu_usage.map(|s| s * 1000.0);
        if let Some(ms) = previous.or_else(|| self.last_frame.map(|l| l.elapsed().as_secs_f32() * 1000.0)) {
            self.frame_ms = if self.frame_ms == 0.0 { ms } else { 0.8 * self.frame_ms + 0.2 * ms };
        }
        self.last_frame = Some(t);
        self.update_title(ui.ctx());
        self.update_state();
        self.handle_global_input(ui.ctx());
        self.show_ui(ui);
        if self.fairing.fair.is_some() || self.loader.is_some() || self.scene.highlight_worker.is_busy() {
            ui.ctx().request_repaint_after(std::time::Duration::from_millis(50));
        }
    }
}

/// What a mesh-health fix produces: the file mapping, the geometry, the positions to compare with, and
/// the notice to show.
type MeshFix = (Arc<crate::core::io::LoadedMesh>, crate::core::Surface, Arc<Vec<DVec3>>, String);

/// The document's file with its triangles replaced by `mesh`'s, for a fix that changes them
/// ([`crate::core::io::LoadedMesh::with_mesh_rewritten`]); `message` is what the notice says.
fn rewritten(doc: &Document, mesh: &crate::core::Mesh, message: String) -> Result<MeshFix, String> {
    let loaded = doc.loaded.with_mesh_rewritten(mesh).map_err(|e| e.to_string())?;
    let surface = crate::core::Surface::new(loaded.mesh.clone());
    // The positions to compare with keep their meaning where the vertices kept their numbering.
    let original = if loaded.mesh.vertex_count() == doc.original_positions.len() {
        Arc::clone(&doc.original_positions)
    } else {
        Arc::new(loaded.mesh.positions().to_vec())
    };
    Ok((Arc::new(loaded), surface, original, message))
}
