//! The open mesh: what was loaded (kept for saving with the format's preservation rules), the current
//! geometry, and whether it has unsaved changes.

use std::path::{Path, PathBuf};
use std::sync::Arc;

use glam::DVec3;

use super::camera::UpAxis;
use crate::core::io::{FileFormat, LoadedMesh, SaveOptions};
use crate::core::{testing::shapes, Surface};

/// An open mesh.
pub struct Document {
    /// The file as loaded (its bytes and layout are what a save rewrites).
    pub loaded: Arc<LoadedMesh>,
    /// The current geometry.
    pub surface: Arc<Surface>,
    /// Positions as loaded: the "before" of the before/after toggle and the colour map.
    pub original_positions: Arc<Vec<DVec3>>,
    /// Shown in the title and the status bar.
    pub name: String,
    /// Where the last save went (never the input unless the user confirmed it).
    pub save_path: Option<PathBuf>,
    /// Unsaved changes.
    pub dirty: bool,
    /// The embedded demo rather than a file.
    pub is_demo: bool,
    /// The up axis the camera starts with.
    pub up: UpAxis,
    /// Bounding box centre (the model origin of the renderer).
    pub center: DVec3,
    /// Bounding radius.
    pub radius: f64,
    /// Seconds the load took.
    pub load_seconds: f64,
    /// What is wrong with the mesh (seams, duplicated or flipped faces, …), counted on load and after
    /// every fix, for the Mesh panel.
    pub health: Arc<crate::core::health::MeshHealth>,
    /// The file the work belongs to: the loaded file, or for a recovered copy the file it was made from
    /// (Save As proposes a name next to it).
    pub source_path: PathBuf,
}

impl Document {
    /// Wraps a loaded file.
    pub fn new(loaded: LoadedMesh, surface: Surface, is_demo: bool, load_seconds: f64) -> Self {
        let (min, max) = surface.mesh().bounding_box();
        let up = match loaded.format {
            FileFormat::Gltf | FileFormat::Glb => UpAxis::Y,
            _ => UpAxis::Z,
        };
        let source_path = loaded.path.clone();
        let name = loaded.path.file_name().map_or_else(|| "mesh".into(), |n| n.to_string_lossy().into_owned());
        let health = Arc::new(crate::core::health::mesh_health(surface.mesh(), surface.topology()));
        Self {
            health,
            original_positions: Arc::new(surface.mesh().positions().to_vec()),
            surface: Arc::new(surface),
            loaded: Arc::new(loaded),
            name,
            save_path: None,
            dirty: false,
            is_demo,
            up,
            center: 0.5 * (min + max),
            radius: (0.5 * (max - min).length()).max(1e-12),
            load_seconds,
            source_path,
        }
    }

    /// The embedded demo panel.
    pub fn demo() -> Result<Self, String> {
        let t = std::time::Instant::now();
        let mesh = shapes::demo_panel(181).map_err(|e| e.to_string())?;
        let loaded = LoadedMesh::from_generated(&mesh, Path::new("demo-panel.obj")).map_err(|e| e.to_string())?;
        let surface = Surface::new(loaded.mesh.clone());
        Ok(Self::new(loaded, surface, true, t.elapsed().as_secs_f64()))
    }

    /// The default name offered by Save As: `NAME-faired.EXT` next to the input.
    pub fn default_save_name(&self) -> PathBuf {
        let input = &self.source_path;
        let stem = input.file_stem().map_or_else(|| "mesh".into(), |s| s.to_string_lossy().into_owned());
        let ext = input.extension().map_or_else(|| "obj".into(), |s| s.to_string_lossy().into_owned());
        input.with_file_name(format!("{stem}-faired.{ext}"))
    }

    /// Whether `path` is the file this document was loaded from.
    pub fn is_input(&self, path: &Path) -> bool {
        if self.is_demo {
            return false;
        }
        crate::core::io::same_file(&self.loaded.path, path)
    }

    /// Saves the current geometry to `path` (atomically; the input only with `overwrite_input`). Returns the
    /// save's warnings.
    pub fn save(&mut self, path: &Path, overwrite_input: bool) -> Result<Vec<String>, String> {
        let warnings = self
            .loaded
            .save(self.surface.mesh(), path, SaveOptions { allow_overwrite_input: overwrite_input })
            .map_err(|e| e.to_string())?;
        self.save_path = Some(path.to_path_buf());
        self.dirty = false;
        Ok(warnings)
    }

    /// The parts a mesh-health fix replaces, for its undo step.
    pub fn mesh_state(&self, region: &crate::core::fairing::Region) -> super::history::MeshState {
        super::history::MeshState {
            loaded: Arc::clone(&self.loaded),
            surface: Arc::clone(&self.surface),
            original_positions: Arc::clone(&self.original_positions),
            health: Arc::clone(&self.health),
            region: region.clone(),
        }
    }

    /// Puts `state` in place (a fix, or its undo); returns its region.
    pub fn set_mesh_state(&mut self, state: &super::history::MeshState) -> crate::core::fairing::Region {
        self.loaded = Arc::clone(&state.loaded);
        self.surface = Arc::clone(&state.surface);
        self.original_positions = Arc::clone(&state.original_positions);
        self.health = Arc::clone(&state.health);
        self.dirty = true;
        state.region.clone()
    }

    /// Replaces the positions of `vertices`.
    pub fn set_vertices(&mut self, vertices: &[u32], positions: &[DVec3]) -> Result<(), String> {
        let mut all = self.surface.mesh().positions().to_vec();
        for (&v, &p) in vertices.iter().zip(positions) {
            if let Some(slot) = all.get_mut(v as usize) {
                *slot = p;
            }
        }
        Arc::make_mut(&mut self.surface).set_positions(all).map_err(|e| e.to_string())?;
        self.dirty = true;
        Ok(())
    }
}
