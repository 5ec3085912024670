//! The `arvo` command line: parse, call the library, report progress and errors.

use arvo::{Error, Result, eye_pass, image_io, scene};
use clap::{Args, Parser, Subcommand};
use indicatif::{ProgressBar, ProgressDrawTarget, ProgressStyle};
use std::path::{Path, PathBuf};
use std::process::ExitCode;
use std::time::Instant;

/// arvo: a two-pass (backwards raytracing) renderer for caustic-heavy scenes.
#[derive(Parser)]
#[command(version, about, long_about = None)]
struct Cli {
    #[command(subcommand)]
    command: Command,
}

#[derive(Subcommand)]
enum Command {
    /// Render a scene file to an image (.exr: linear radiance; .png: tone-mapped sRGB).
    Render(RenderArgs),
}

#[derive(Args)]
struct RenderArgs {
    /// Scene file (TOML; the format is described in scenes/README.md).
    scene: PathBuf,
    /// Output image; the extension picks the format: .exr (linear f32 radiance) or .png
    /// (radiance times 2^exposure, sRGB-encoded, clamped).
    #[arg(short, long)]
    output: PathBuf,
    /// Samples per pixel (overrides render.spp).
    #[arg(long)]
    spp: Option<u32>,
    /// Image width in pixels (overrides render.width; alone, keeps the scene's aspect ratio).
    #[arg(long)]
    width: Option<u32>,
    /// Image height in pixels (overrides render.height; alone, keeps the scene's aspect ratio).
    #[arg(long)]
    height: Option<u32>,
    /// Random seed (overrides render.seed). The image depends only on scene and seed.
    #[arg(long)]
    seed: Option<u64>,
    /// PNG exposure in stops (overrides render.exposure; ignored for .exr).
    #[arg(long, allow_negative_numbers = true)]
    exposure: Option<f32>,
    /// Worker threads (0: one per core). The image does not depend on it.
    #[arg(long, default_value_t = 0)]
    threads: usize,
    /// Plain raytracing: no lightmaps, so light reaching diffuse surfaces through glass or
    /// mirrors (caustics) is missing. Until the light pass lands this is the only mode.
    #[arg(long)]
    forward_only: bool,
    /// Print nothing but errors (no progress bar, no summary).
    #[arg(short, long)]
    quiet: bool,
}

fn main() -> ExitCode {
    let cli = Cli::parse();
    let result = match cli.command {
        Command::Render(args) => render(&args),
    };
    match result {
        Ok(()) => ExitCode::SUCCESS,
        Err(e) => {
            eprintln!("error: {e}");
            ExitCode::from(if e.is_input() { 2 } else { 1 })
        }
    }
}

fn render(args: &RenderArgs) -> Result<()> {
    image_io::Format::from_path(&args.output)?;
    check_output_dir(&args.output)?;
    let mut scene = scene::load(&args.scene)?;
    apply_overrides(&mut scene.settings, args);
    scene
        .settings
        .validate()
        .map_err(|m| Error::input(&args.scene, format!("{m} (after command-line overrides)")))?;
    if !args.quiet {
        for w in &scene.warnings {
            eprintln!("warning: {w}");
        }
    }
    let pool = rayon::ThreadPoolBuilder::new()
        .num_threads(args.threads)
        .build()
        .map_err(|e| Error::Input(format!("--threads {}: {e}", args.threads)))?;
    let s = scene.settings;
    let bar = progress_bar(eye_pass::tile_count(s.width, s.height), args.quiet);
    let start = Instant::now();
    let image = pool.install(|| eye_pass::render(&scene, &|| bar.inc(1)));
    bar.finish_and_clear();
    image_io::write(&image, &args.output, s.exposure)?;
    if !args.quiet {
        eprintln!(
            "wrote {} ({}x{}, {} spp, {} primitives, {} threads) in {:.2} s",
            args.output.display(),
            s.width,
            s.height,
            s.spp,
            scene.accel.len(),
            pool.current_num_threads(),
            start.elapsed().as_secs_f64()
        );
    }
    Ok(())
}

fn apply_overrides(s: &mut scene::RenderSettings, args: &RenderArgs) {
    let aspect = s.height as f64 / s.width as f64;
    match (args.width, args.height) {
        (Some(w), Some(h)) => (s.width, s.height) = (w, h),
        (Some(w), None) => (s.width, s.height) = (w, ((w as f64 * aspect).round() as u32).max(1)),
        (None, Some(h)) => (s.width, s.height) = (((h as f64 / aspect).round() as u32).max(1), h),
        (None, None) => {}
    }
    s.spp = args.spp.unwrap_or(s.spp);
    s.seed = args.seed.unwrap_or(s.seed);
    s.exposure = args.exposure.unwrap_or(s.exposure);
}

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

fn progress_bar(tiles: u64, quiet: bool) -> ProgressBar {
    if quiet {
        return ProgressBar::hidden();
    }
    let bar = ProgressBar::with_draw_target(Some(tiles), ProgressDrawTarget::stderr());
    bar.set_style(
        ProgressStyle::with_template(
            "{spinner} rendering [{bar:40}] {pos}/{len} tiles, {elapsed} elapsed, eta {eta}",
        )
        .expect("static template")
        .progress_chars("=> "),
    );
    bar
}
