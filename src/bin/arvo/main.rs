//! The `arvo` command line: parse, call the library, report progress and errors. One module per
//! command; each reads as parse, call, report.

mod args;
mod compare;
mod diff;
mod inspect;
mod light;
mod merge;
mod progress;
mod render;
mod sweep;

use args::{Cli, Command};
use arvo::scene::{Overrides, Scene};
use arvo::{Error, Result, image_io, scene};
use clap::Parser;
use std::path::Path;
use std::process::ExitCode;

/// Exit status of an internal error (a panic): a bug to report, never the user's input.
const INTERNAL_ERROR: u8 = 3;

/// Exit status after SIGINT or SIGTERM (128 + SIGINT, as shells report an interrupt).
const INTERRUPTED: i32 = 130;

fn main() -> ExitCode {
    let cli = Cli::parse();
    // an interrupted write leaves no temporary file behind (the output itself is never touched)
    let _ = ctrlc::set_handler(|| {
        image_io::remove_temporaries();
        eprintln!("error: interrupted; nothing was written");
        std::process::exit(INTERRUPTED);
    });
    let input = cli.command.input().display().to_string();
    std::panic::set_hook(Box::new(|info| {
        let place = info
            .location()
            .map_or(String::new(), |l| format!(" at {}:{}", l.file(), l.line()));
        let what = info
            .payload()
            .downcast_ref::<&str>()
            .map(|s| s.to_string())
            .or_else(|| info.payload().downcast_ref::<String>().cloned())
            .unwrap_or_default();
        *PANIC.lock().unwrap_or_else(|e| e.into_inner()) = format!("{what}{place}");
    }));
    let result = std::panic::catch_unwind(move || match cli.command {
        Command::Render(a) => render::run(&a),
        Command::Light(a) => light::run(&a),
        Command::Inspect(a) => inspect::run(&a),
        Command::Merge(a) => merge::run(&a),
        Command::Diff(a) => diff::run(&a),
        Command::Sweep(a) => sweep::run(&a),
        Command::Compare(a) => compare::run(&a),
    });
    match result {
        Ok(Ok(())) => ExitCode::SUCCESS,
        Ok(Err(e)) => {
            eprintln!("error: {e}");
            ExitCode::from(if e.is_input() { 2 } else { 1 })
        }
        Err(_) => {
            image_io::remove_temporaries();
            let what = PANIC.lock().unwrap_or_else(|e| e.into_inner()).clone();
            eprintln!("error: {input}: internal error ({what}); please report it with this input");
            ExitCode::from(INTERNAL_ERROR)
        }
    }
}

/// What the last panic said, for the one-line internal-error message.
static PANIC: std::sync::Mutex<String> = std::sync::Mutex::new(String::new());

/// A pool of `threads` workers (0: one per core).
fn thread_pool(threads: usize) -> Result<rayon::ThreadPool> {
    rayon::ThreadPoolBuilder::new()
        .num_threads(threads)
        .build()
        .map_err(|e| Error::Input(format!("--threads {threads}: {e}")))
}

/// The scene at `path` with `overrides`, its warnings printed unless `quiet`.
fn load_scene(path: &Path, overrides: &Overrides, quiet: bool) -> Result<Scene> {
    let scene = scene::load_with(path, overrides)?;
    if !quiet {
        for w in &scene.warnings {
            eprintln!("warning: {w}");
        }
    }
    Ok(scene)
}

/// Refuses an output path whose directory does not exist.
fn check_output_dir(output: &Path) -> Result<()> {
    let dir = output
        .parent()
        .filter(|d| !d.as_os_str().is_empty())
        .unwrap_or(Path::new("."));
    if dir.is_dir() {
        Ok(())
    } else {
        Err(Error::input(
            output,
            format!("output directory {} does not exist", dir.display()),
        ))
    }
}

/// The file stem of `path`, as a page or chart title.
fn title(path: &Path) -> String {
    path.file_stem()
        .map_or("scene".into(), |s| s.to_string_lossy().into_owned())
}
