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
