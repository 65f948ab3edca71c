//! What the window does with the document: open, save, the project file and the report, the mesh-health
//! fixes, the recovery copy, and the unsaved-changes guard.

use crate::app::camera::{Camera, UpAxis};
use crate::app::document::Document;
use crate::app::history::Change;
use crate::app::light_controls::{Axis, LightControls};
use crate::app::sheen_app::{Notice, PendingAction, Prompt, SheenApp};
use crate::app::state::Derived;
use crate::app::state::DisplayState;
use crate::app::workers::loader::LoadJob;
use crate::app::workers::recovery::RecoveryRecord;
use crate::core::fairing::Region;
use crate::core::session::{Session, SessionFairing, SESSION_VERSION};
use crate::core::LightArray;
use crate::render::{LineData, MeshData};
use glam::DVec3;
use std::path::{Path, PathBuf};
use std::sync::Arc;

impl SheenApp {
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

    pub(crate) fn apply_pending_session(&mut self) {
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

    pub(crate) fn set_document(&mut self, doc: Document) {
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
    pub(crate) fn topology_changed(&mut self) {
        self.reset_derived();
        self.write_recovery();
    }

    /// Drops everything derived from the document's mesh (GPU buffers, lines, preview, fairing summary) and
    /// asks for it again: after a new document or a change of its triangles.
    fn reset_derived(&mut self) {
        let topology_generation = self.scene.next_generation();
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
        let after = Box::new(crate::app::history::MeshState {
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
}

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

/// What a mesh-health fix produces: the file mapping, the geometry, the positions to compare with, and
/// the notice to show.
type MeshFix = (Arc<crate::core::io::LoadedMesh>, crate::core::Surface, Arc<Vec<DVec3>>, String);
