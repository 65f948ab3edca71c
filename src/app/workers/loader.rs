//! Loading a file on a background thread with progress, so a large car body never freezes the window.

use std::io::Read;
use std::path::PathBuf;
use std::sync::atomic::{AtomicU64, Ordering};
use std::sync::mpsc::{channel, Receiver};
use std::sync::Arc;

use super::latest_worker::{panic_message, Waker};
use crate::app::document::Document;
use crate::core::io::{self, FileFormat, LoadOptions};
use crate::core::Surface;

/// A load in progress.
pub struct LoadJob {
    /// The file.
    pub path: PathBuf,
    read: Arc<AtomicU64>,
    total: Arc<AtomicU64>,
    phase: Arc<std::sync::Mutex<&'static str>>,
    result: Receiver<Result<Document, String>>,
}

impl LoadJob {
    /// Starts loading `path`.
    pub fn start(path: PathBuf, waker: Waker) -> Self {
        let read = Arc::new(AtomicU64::new(0));
        let total = Arc::new(AtomicU64::new(0));
        let phase = Arc::new(std::sync::Mutex::new("reading"));
        let (tx, result) = channel();
        let job = Self { path: path.clone(), read: read.clone(), total: total.clone(), phase: phase.clone(), result };
        let spawned = std::thread::Builder::new().name("sheen loader".into()).spawn(move || {
            let outcome =
                std::panic::catch_unwind(std::panic::AssertUnwindSafe(|| load(&path, &read, &total, &phase, &waker)))
                    .unwrap_or_else(|p| {
                        Err(format!("{}: internal error while loading ({})", path.display(), panic_message(p.as_ref())))
                    });
            let _ = tx.send(outcome);
            waker();
        });
        if let Err(e) = spawned {
            let (tx, rx) = channel();
            let _ = tx.send(Err(format!("could not start loading: {e}")));
            return Self { result: rx, ..job };
        }
        job
    }

    /// Fraction of the file read (0 … 1) and the current phase.
    pub fn progress(&self) -> (f32, &'static str) {
        let total = self.total.load(Ordering::Relaxed).max(1);
        let phase = self.phase.lock().map_or("loading", |p| *p);
        (self.read.load(Ordering::Relaxed) as f32 / total as f32, phase)
    }

    /// The result, once finished.
    pub fn try_result(&self) -> Option<Result<Document, String>> {
        match self.result.try_recv() {
            Ok(r) => Some(r),
            Err(std::sync::mpsc::TryRecvError::Empty) => None,
            Err(std::sync::mpsc::TryRecvError::Disconnected) => Some(Err("the loader stopped unexpectedly".into())),
        }
    }
}

fn load(
    path: &std::path::Path,
    read: &AtomicU64,
    total: &AtomicU64,
    phase: &std::sync::Mutex<&'static str>,
    waker: &Waker,
) -> Result<Document, String> {
    let t = std::time::Instant::now();
    let set_phase = |p: &'static str| {
        if let Ok(mut slot) = phase.lock() {
            *slot = p;
        }
        waker();
    };
    let format = FileFormat::from_path(path).ok_or_else(|| {
        format!("{}: unknown format (expected .obj, .gltf, .glb, .stl, .ply or .off)", path.display())
    })?;
    let mut file = std::fs::File::open(path).map_err(|e| format!("{}: {e}", path.display()))?;
    let size = file.metadata().map(|m| m.len()).unwrap_or(0);
    total.store(size, Ordering::Relaxed);
    let mut bytes = Vec::with_capacity(usize::try_from(size).unwrap_or(0).min(1 << 34));
    let mut chunk = vec![0u8; 1 << 20];
    loop {
        let n = file.read(&mut chunk).map_err(|e| format!("{}: {e}", path.display()))?;
        if n == 0 {
            break;
        }
        bytes.extend_from_slice(&chunk[..n]);
        read.store(bytes.len() as u64, Ordering::Relaxed);
        waker();
    }
    set_phase("parsing");
    let loaded = io::load_from_bytes(&bytes, path, format, LoadOptions::default()).map_err(|e| e.to_string())?;
    drop(bytes);
    set_phase("building topology");
    let surface = Surface::new(loaded.mesh.clone());
    Ok(Document::new(loaded, surface, false, t.elapsed().as_secs_f64()))
}
