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
use arvo::{Error, Result, scene};
use clap::Parser;
use std::path::Path;
use std::process::ExitCode;

fn main() -> ExitCode {
    let cli = Cli::parse();
    let result = match cli.command {
        Command::Render(a) => render::run(&a),
        Command::Light(a) => light::run(&a),
        Command::Inspect(a) => inspect::run(&a),
        Command::Merge(a) => merge::run(&a),
        Command::Diff(a) => diff::run(&a),
        Command::Sweep(a) => sweep::run(&a),
        Command::Compare(a) => compare::run(&a),
    };
    match result {
        Ok(()) => ExitCode::SUCCESS,
        Err(e) => {
            eprintln!("error: {e}");
            ExitCode::from(if e.is_input() { 2 } else { 1 })
        }
    }
}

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
