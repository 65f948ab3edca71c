//! The `sheen` executable: without a subcommand (or with `view`) the desktop app; otherwise a headless
//! subcommand.

use std::process::ExitCode;

use clap::Parser;
use sheen::cli::{run, Cli, Command};

fn main() -> ExitCode {
    let cli = Cli::parse();
    let view = match &cli.command {
        None => Some(None),
        Some(Command::View(args)) => Some(args.mesh.clone()),
        Some(_) => None,
    };
    if let Some(path) = view {
        return match open_app(path) {
            Ok(()) => ExitCode::SUCCESS,
            Err(e) => {
                eprintln!("sheen: error: {e}");
                ExitCode::from(1)
            }
        };
    }
    return_large_blocks_to_the_system();
    // A panic is a bug, but it must still end as a one-line error with exit code 1, never exit code 101.
    std::panic::set_hook(Box::new(|info| {
        let msg = info
            .payload()
            .downcast_ref::<&str>()
            .map(|s| s.to_string())
            .or_else(|| info.payload().downcast_ref::<String>().cloned())
            .unwrap_or_else(|| "unknown".into());
        eprintln!("sheen: internal error: {msg} (please report this)");
    }));
    match std::panic::catch_unwind(|| run(cli)) {
        Ok(Ok(())) => ExitCode::SUCCESS,
        Ok(Err(e)) => {
            eprintln!("sheen: error: {e}");
            ExitCode::from(1)
        }
        Err(_) => ExitCode::from(1),
    }
}

/// Makes every allocation of 128 KiB or more its own mapping, returned to the system when freed.
///
/// glibc raises its mmap threshold after the first large block is freed, so later large vectors come from
/// the heap, and a headless run's phases (load, topology, fairing, save) leave holes it cannot give back:
/// on a million-triangle `sheen fair` the resident size was 267 MB for a heap that never exceeded 174 MB;
/// with a fixed threshold it is 179 MB, and no slower. Headless subcommands only: the app's repeated
/// allocations per light sweep are better served from the heap.
#[cfg(all(target_os = "linux", target_env = "gnu"))]
fn return_large_blocks_to_the_system() {
    extern "C" {
        fn mallopt(param: std::os::raw::c_int, value: std::os::raw::c_int) -> std::os::raw::c_int;
    }
    /// glibc's `M_MMAP_THRESHOLD`.
    const M_MMAP_THRESHOLD: std::os::raw::c_int = -3;
    // SAFETY: mallopt only changes allocator tuning; called before any other thread exists.
    unsafe {
        mallopt(M_MMAP_THRESHOLD, 128 * 1024);
    }
}

/// Other C libraries keep their own policy.
#[cfg(not(all(target_os = "linux", target_env = "gnu")))]
fn return_large_blocks_to_the_system() {}

/// Opens the desktop app (returns when its window closes).
#[cfg(feature = "app")]
fn open_app(path: Option<std::path::PathBuf>) -> Result<(), String> {
    sheen::app::run(path)
}

/// This build has no app: say so instead of opening nothing.
#[cfg(not(feature = "app"))]
fn open_app(_path: Option<std::path::PathBuf>) -> Result<(), String> {
    Err("this sheen was built without the desktop app (cargo feature `app`); run `sheen --help` for the \
         headless subcommands"
        .into())
}
