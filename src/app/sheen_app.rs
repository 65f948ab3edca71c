//! The window: [`SheenApp`] owns the document and the parts of the state (`state/`), and runs the frame
//! loop that takes the workers' results and rebuilds what the scene says is out of date. What the user
//! does is in `actions/`, the panels in `panels/`, the viewport in `viewport/`.

use std::path::PathBuf;
use std::sync::Arc;
use std::time::Instant;

use glam::DVec3;

use super::camera::Camera;
use super::document::Document;
use super::history::History;
use super::light_controls::{light_segments, LightControls};
use super::state::scene::LightKey;
pub use super::state::ViewMode;
use super::state::{Derived, Fairing, Inspection, RegionEdit, Scene, View};
use super::workers::latest_worker::Waker;
use super::workers::loader::LoadJob;
use super::workers::recovery::{Recovery, RecoveryRecord};
use super::workers::scene_jobs::HighlightJob;
use crate::core::fairing::FairingParams;
use crate::core::mesh::normals::vertex_normals_of;
use crate::core::session::Session;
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

    /// Shows a message in the window.
    pub(crate) fn notify(&mut self, text: impl Into<String>, is_error: bool) {
        self.notices.push(Notice { text: text.into(), is_error });
        if self.notices.len() > 6 {
            self.notices.remove(0);
        }
    }

    // ----- documents -----

    /// The open document.
    pub fn document(&self) -> Option<&Document> {
        self.doc.as_ref()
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

    // ----- fairing -----

    // ----- undo -----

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

    /// How many line pieces the viewport draws for the highlight lines (with the design features, when
    /// they are shown).
    pub fn line_instance_count(&self) -> usize {
        self.scene.highlight_lines.instances.len()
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

    /// What the lines on show depend on besides the mesh: the light controls, the crossed array, the
    /// finder's threshold (when it is on) and its feature options.
    fn light_key(&self) -> LightKey {
        (
            self.view.light,
            self.view.crossed,
            self.inspection
                .find_irregularities
                .then(|| (self.inspection.irregularity_threshold.to_bits(), self.inspection.above_zigzag)),
            self.inspection.features.key(),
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
                let generation = self.scene.next_generation();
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
            let generation = self.scene.next_generation();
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
                above_zigzag: self.inspection.above_zigzag,
                features: self.inspection.features,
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
            let light_generation = self.scene.next_generation();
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
