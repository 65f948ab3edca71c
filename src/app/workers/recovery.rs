//! The recovery copy: after every fairing that leaves unsaved changes, the current mesh is written (in the
//! background, atomically) to a recovery folder; a save or a deliberate discard removes it. If Sheen ends
//! any other way (a crash, a killed process, a power cut), the next start offers the copy back.

use std::path::{Path, PathBuf};
use std::sync::Arc;

use crate::core::io::{LoadedMesh, OutputFile, SaveOptions};
use crate::core::Mesh;

/// What the recovery folder records about its copy.
#[derive(Debug, Clone, PartialEq, serde::Serialize, serde::Deserialize)]
pub struct RecoveryRecord {
    /// The file the work started from.
    pub input: PathBuf,
    /// The recovery copy of the unsaved mesh.
    pub copy: PathBuf,
    /// When it was written, seconds since 1970.
    pub written_unix: u64,
}

/// The recovery folder.
#[derive(Debug, Clone)]
pub struct Recovery {
    dir: PathBuf,
}

const RECORD: &str = "recovery.json";

impl Recovery {
    /// Recovery in `dir` (created when first needed).
    pub fn new(dir: PathBuf) -> Self {
        Self { dir }
    }

    /// `$SHEEN_RECOVERY_DIR`, else `$XDG_STATE_HOME/sheen/recovery`, else `~/.local/state/sheen/recovery`.
    pub fn default_dir() -> Option<PathBuf> {
        if let Some(d) = std::env::var_os("SHEEN_RECOVERY_DIR") {
            return Some(PathBuf::from(d));
        }
        if let Some(d) = std::env::var_os("XDG_STATE_HOME").filter(|d| !d.is_empty()) {
            return Some(PathBuf::from(d).join("sheen/recovery"));
        }
        std::env::var_os("HOME").map(|h| PathBuf::from(h).join(".local/state/sheen/recovery"))
    }

    /// The copy left by a session that did not end cleanly, if its file is still there.
    pub fn pending(&self) -> Option<RecoveryRecord> {
        let text = std::fs::read_to_string(self.dir.join(RECORD)).ok()?;
        let record: RecoveryRecord = serde_json::from_str(&text).ok()?;
        record.copy.is_file().then_some(record)
    }

    /// Writes `mesh` (the loaded file's mesh with moved vertices) as the recovery copy, on a background
    /// thread; the record is written only after the copy is complete, so a crash mid-write leaves the
    /// previous copy valid.
    pub fn write(&self, loaded: Arc<LoadedMesh>, mesh: Mesh) {
        let dir = self.dir.clone();
        let _ = std::thread::Builder::new().name("sheen recovery".into()).spawn(move || {
            if let Err(e) = write_now(&dir, &loaded, &mesh) {
                eprintln!("sheen: warning: could not write the recovery copy in {}: {e}", dir.display());
            }
        });
    }

    /// Removes the copy (after a save, or when the user discards the changes).
    pub fn clear(&self) {
        if let Some(record) = self.pending() {
            let _ = std::fs::remove_file(&record.copy);
        }
        let _ = std::fs::remove_file(self.dir.join(RECORD));
    }
}

fn write_now(dir: &Path, loaded: &LoadedMesh, mesh: &Mesh) -> Result<(), String> {
    std::fs::create_dir_all(dir).map_err(|e| e.to_string())?;
    let name = loaded.path.file_name().map_or_else(|| "mesh.obj".into(), |n| n.to_string_lossy().into_owned());
    let copy = dir.join(format!("recovered-{name}"));
    loaded.save(mesh, &copy, SaveOptions { allow_overwrite_input: false }).map_err(|e| e.to_string())?;
    let record = RecoveryRecord {
        input: loaded.path.clone(),
        copy,
        written_unix: std::time::SystemTime::now().duration_since(std::time::UNIX_EPOCH).map_or(0, |d| d.as_secs()),
    };
    let text = serde_json::to_string_pretty(&record).map_err(|e| e.to_string())?;
    crate::core::io::write_files_atomically(&[OutputFile { path: dir.join(RECORD), bytes: text.into_bytes() }])
        .map_err(|e| e.to_string())
}
