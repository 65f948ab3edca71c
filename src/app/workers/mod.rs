//! The app's background work, off the UI thread: a generic "latest request wins" worker
//! ([`latest_worker`]) and what runs on such threads: loading a file ([`loader`]), extracting the lines
//! and the irregularities after every change ([`scene_jobs`]), the region's target preview
//! ([`preview`]), fairing ([`fairing_worker`]), and the crash-recovery journal the workers' results are
//! written to ([`recovery`]).

pub mod fairing_worker;
pub mod latest_worker;
pub mod loader;
pub mod preview;
pub mod recovery;
pub mod scene_jobs;
