//! The pixel-by-pixel mean of EXR images of one size: a light-tracing reference rendered in
//! parts (the same photons each, different `--seed`s, on as many processes or machines as
//! there are parts) joined into one with the parts' photons together. Each part's noise is
//! independent, so n equal parts average to the noise of one run of n times the photons.
//!
//! Usage: `cargo run --release --bin mean_exr -- OUT.exr PART.exr PART.exr ...`

use arvo::image_io::{Image, read_exr, write};
use clap::Parser;
use std::path::{Path, PathBuf};
use std::process::ExitCode;

/// The pixel-by-pixel mean of EXR images of one size.
#[derive(Parser)]
struct Args {
    /// The mean to write (.exr; written whole or not at all).
    out: PathBuf,
    /// The images (.exr), all of one size: each counts alike, so they should hold equal
    /// photon counts.
    #[arg(required = true)]
    parts: Vec<PathBuf>,
}

fn main() -> ExitCode {
    let args = Args::parse();
    match run(&args) {
        Ok(()) => ExitCode::SUCCESS,
        Err(message) => {
            eprintln!("mean_exr: {message}");
            ExitCode::from(2)
        }
    }
}

/// Reads every part, checks their sizes against the first's, and writes their mean.
fn run(args: &Args) -> Result<(), String> {
    if args.out.extension().and_then(|e| e.to_str()) != Some("exr") {
        return Err(format!(
            "{}: the mean is written as EXR (linear radiance); name it .exr",
            args.out.display()
        ));
    }
    let mut sum: Option<(Image, Vec<[f64; 3]>)> = None;
    for path in &args.parts {
        let part = read_exr(path).map_err(|e| e.to_string())?;
        let (first, acc) = sum.get_or_insert_with(|| {
            let acc = vec![[0.0; 3]; part.pixels.len()];
            (Image::new(part.width, part.height), acc)
        });
        check_size(path, &part, first, &args.parts[0])?;
        for (a, p) in acc.iter_mut().zip(&part.pixels) {
            for c in 0..3 {
                a[c] += p[c] as f64;
            }
        }
    }
    let (mut mean, acc) = sum.expect("clap requires one part at least");
    let n = args.parts.len() as f64;
    for (m, a) in mean.pixels.iter_mut().zip(&acc) {
        *m = glam::Vec3A::new((a[0] / n) as f32, (a[1] / n) as f32, (a[2] / n) as f32);
    }
    write(&mean, &args.out, 0.0).map_err(|e| e.to_string())
}

/// An error naming `path` where `part` is not the size of `first` (read from `first_path`).
fn check_size(path: &Path, part: &Image, first: &Image, first_path: &Path) -> Result<(), String> {
    if (part.width, part.height) == (first.width, first.height) {
        return Ok(());
    }
    Err(format!(
        "{}: {} x {} pixels, where {} has {} x {}: the parts of a mean must be one size",
        path.display(),
        part.width,
        part.height,
        first_path.display(),
        first.width,
        first.height
    ))
}
