//! The `arvo` command line: parse, call the library, report progress and errors.

use arvo::light_pass::{self, LightPassOptions};
use arvo::lightmap::adaptive::Adaptive;
use arvo::lightmap::{self, Lightmap, inspect};
use arvo::scene::Scene;
use arvo::{Error, Result, eye_pass, image_io, scene};
use clap::{Args, Parser, Subcommand};
use indicatif::{ProgressBar, ProgressDrawTarget, ProgressStyle};
use std::path::{Path, PathBuf};
use std::process::ExitCode;
use std::time::Instant;

/// arvo: a two-pass (backwards raytracing) renderer for caustic-heavy scenes. The light pass
/// shoots photons from the lights through glass and mirrors into per-patch lightmaps on diffuse
/// surfaces; the eye pass (Whitted raytracing) reads them, so caustics show.
/// `println!` that carries on when stdout is closed (`arvo inspect LM.exr | head`) instead of
/// panicking: what cannot be printed is dropped, the rest of the command still runs.
macro_rules! say {
    ($($arg:tt)*) => {{
        use std::io::Write as _;
        let _ = writeln!(std::io::stdout(), $($arg)*);
    }};
}

#[derive(Parser)]
#[command(version, about, long_about = None)]
struct Cli {
    #[command(subcommand)]
    command: Command,
}

#[derive(Subcommand)]
enum Command {
    /// Render a scene to an image (.exr: linear radiance; .png: tone-mapped sRGB). Runs the light
    /// pass, then the eye pass, unless --forward-only or --lightmaps says otherwise.
    Render(RenderArgs),
    /// Run the light pass alone and store the lightmaps (a multi-layer EXR, one layer per patch).
    Light(LightArgs),
    /// Print a table of a lightmap file's patches; optionally write false-colour PNGs.
    Inspect(InspectArgs),
    /// Add lightmaps of the same scene shot with different seeds or shards into one.
    Merge(MergeArgs),
    /// Compare image A with reference B (EXR): prints {rmse, relmse, mean_ratio, pixels} as JSON.
    Diff(DiffArgs),
    /// Render forward-only, two-pass and a reference; write the images, difference heat maps,
    /// metrics.json and a self-contained index.html with a wipe slider.
    Compare(CompareArgs),
    /// Time every method at growing budgets against a high-budget reference: sweep.csv,
    /// sweep.json and log-log charts of error against time.
    Sweep(SweepArgs),
}

#[derive(Args)]
struct CompareArgs {
    /// Scene file (TOML).
    scene: PathBuf,
    /// Directory for the images, heat maps, metrics.json and index.html.
    #[arg(long)]
    out: PathBuf,
    /// Reference image (.exr of the same size); default: light tracing with --reference-photons.
    #[arg(long)]
    reference: Option<PathBuf>,
    /// Photons of the light-tracing reference (default: 2000 per pixel).
    #[arg(long)]
    reference_photons: Option<u64>,
    /// Image width (overrides render.width; alone keeps the aspect ratio).
    #[arg(long)]
    width: Option<u32>,
    /// Photons of the two-pass render (overrides lightmap.photons).
    #[arg(long)]
    photons: Option<u64>,
    #[command(flatten)]
    common: Common,
}

#[derive(Args)]
struct SweepArgs {
    /// Scene file (TOML).
    scene: PathBuf,
    /// Directory for sweep.csv, sweep.json, chart.svg/png and chart_caustic.svg/png.
    #[arg(long)]
    out: PathBuf,
    /// Stop raising a method's budget once its next run would take longer than this.
    #[arg(long, default_value_t = 30.0)]
    max_seconds: f64,
    /// Only the two-pass curves (fixed texel sizes and adaptive): no forward-only, light
    /// tracing or path tracing, so no times to error.
    #[arg(long)]
    two_pass_only: bool,
    /// Budget and noise target of the adaptive curve (--adaptive is implied).
    #[command(flatten)]
    adaptive: AdaptiveArgs,
    /// Image width (overrides render.width; alone keeps the aspect ratio).
    #[arg(long)]
    width: Option<u32>,
    /// The truth (.exr of the same size, e.g. a sweep's truth.exr); default: light tracing
    /// with --reference-photons.
    #[arg(long)]
    reference: Option<PathBuf>,
    /// The model reference (.exr of the same size, e.g. a sweep's model.exr); default: light
    /// tracing with --reference-photons from the first diffuse vertex only.
    #[arg(long)]
    model_reference: Option<PathBuf>,
    /// Photons of the light-tracing reference (default: 2000 per pixel).
    #[arg(long)]
    reference_photons: Option<u64>,
    #[command(flatten)]
    common: Common,
}

#[derive(Args)]
struct DiffArgs {
    /// The image to judge (.exr).
    a: PathBuf,
    /// The reference (.exr).
    b: PathBuf,
    /// Compare only where this PNG is white (e.g. mask_diffuse.png from render --aov).
    #[arg(long)]
    mask: Option<PathBuf>,
}

#[derive(Args)]
struct Common {
    /// Worker threads (0: one per core). Results do not depend on it.
    #[arg(long, default_value_t = 0)]
    threads: usize,
    /// Print nothing but errors (no progress bar, no summary).
    #[arg(short, long)]
    quiet: bool,
}

/// Adaptive lightmap flags (they override `[lightmap]` adaptive, budget_mb, noise_target).
#[derive(Args)]
struct AdaptiveArgs {
    /// Adaptive lightmaps: a pilot (a quarter more photons) decides a quadtree of texels per
    /// patch, fine where caustics are sharp, coarse where light is smooth or absent.
    #[arg(long)]
    adaptive: bool,
    /// Most megabytes adaptive lightmaps may take (implies --adaptive; default 64).
    #[arg(long, value_name = "MB")]
    lightmap_budget: Option<f64>,
    /// Relative noise an adaptive texel may keep: no texel is split below 1/target^2 expected
    /// photons (implies --adaptive; default 1: the split rule alone decides).
    #[arg(long, value_name = "FRACTION")]
    noise_target: Option<f64>,
    /// Fixed texels (lightmap.texel_size) even where the scene asks for adaptive ones.
    #[arg(long, conflicts_with_all = ["adaptive", "lightmap_budget", "noise_target"])]
    fixed_texels: bool,
}

impl AdaptiveArgs {
    /// Applies the flags to `scene`.
    fn apply(&self, scene: &mut Scene) {
        if self.fixed_texels {
            scene.light.adaptive = None;
            return;
        }
        let wanted = self.adaptive || self.lightmap_budget.is_some() || self.noise_target.is_some();
        let current = scene.light.adaptive;
        if wanted || current.is_some() {
            let mb = current.map_or(arvo::scene::DEFAULT_BUDGET_MB, |a| {
                a.budget_bytes as f64 / (1 << 20) as f64
            });
            let noise = current.map_or(arvo::scene::DEFAULT_NOISE_TARGET, |a| a.noise_target);
            scene.light.adaptive = Some(Adaptive::from_mb(
                self.lightmap_budget.unwrap_or(mb),
                self.noise_target.unwrap_or(noise),
            ));
        }
    }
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
    /// Random seed of both passes (overrides render.seed). The image depends only on scene
    /// and seed.
    #[arg(long)]
    seed: Option<u64>,
    /// PNG exposure in stops (overrides render.exposure; ignored for .exr).
    #[arg(long, allow_negative_numbers = true)]
    exposure: Option<f32>,
    /// Photons for the light pass (overrides lightmap.photons).
    #[arg(long)]
    photons: Option<u64>,
    /// Use this stored lightmap (from `arvo light` or `arvo merge`) instead of running the
    /// light pass. Refused if it was made for a different scene, unless --force.
    #[arg(long, conflicts_with_all = ["forward_only", "photons"])]
    lightmaps: Option<PathBuf>,
    /// Use --lightmaps even if its scene hash differs from this scene's (its layout must
    /// still fit).
    #[arg(long, requires = "lightmaps")]
    force: bool,
    /// Plain raytracing: no light pass, no lightmaps, so light reaching diffuse surfaces
    /// through glass or mirrors (caustics) is missing.
    #[arg(long)]
    forward_only: bool,
    /// Integrator: twopass (light pass + Whitted eye pass, the default), lighttrace (unbiased
    /// light tracing, budget --photons; shows only diffuse surfaces seen directly, caustics
    /// included) or pathtrace (unbiased path tracing with next-event estimation, budget --spp;
    /// never finds point or directional lights' caustics).
    #[arg(long, value_enum, default_value_t = Integrator::Twopass)]
    integrator: Integrator,
    /// Light tracing only: connect photons to the camera from at most this many diffuse
    /// vertices (default: all; 1 keeps exactly the paths two-pass models, L S* D E).
    #[arg(long, default_value_t = u32::MAX, hide_default_value = true)]
    diffuse_depth: u32,
    /// Also write per-pixel buffers of the primary hits here: hit kind masks (diffuse,
    /// specular, none), object id, albedo, normal and depth.
    #[arg(long, value_name = "DIR")]
    aov: Option<PathBuf>,
    #[command(flatten)]
    adaptive: AdaptiveArgs,
    #[command(flatten)]
    common: Common,
}

/// The rendering methods.
#[derive(Clone, Copy, Debug, PartialEq, Eq, clap::ValueEnum)]
enum Integrator {
    /// Light pass into lightmaps, then the eye pass.
    Twopass,
    /// Light tracing (reference): photons from the lights connected to the camera.
    Lighttrace,
    /// Path tracing (reference) with next-event estimation.
    Pathtrace,
}

#[derive(Args)]
struct LightArgs {
    /// Scene file (TOML).
    scene: PathBuf,
    /// Lightmap file to write (.exr).
    #[arg(short, long)]
    output: PathBuf,
    /// Photons in the whole run, over all shards (overrides lightmap.photons).
    #[arg(long)]
    photons: Option<u64>,
    /// Seed of the photon streams (overrides render.seed). Lightmaps of different seeds merge.
    #[arg(long)]
    seed: Option<u64>,
    /// Shoot only shard I of N (I from 0): a disjoint range of the run's photon batches, for
    /// spreading one run over processes or machines; `arvo merge` joins the shards.
    #[arg(long, value_name = "I/N", value_parser = parse_shard)]
    shard: Option<(u64, u64)>,
    #[command(flatten)]
    adaptive: AdaptiveArgs,
    #[command(flatten)]
    common: Common,
}

#[derive(Args)]
struct InspectArgs {
    /// Lightmap file (.exr from `arvo light` or `arvo merge`).
    lightmap: PathBuf,
    /// Also write a false-colour PNG per patch and an atlas.png with a colour scale here.
    #[arg(long, value_name = "DIR")]
    out: Option<PathBuf>,
    /// Print the table as JSON instead of text.
    #[arg(long)]
    json: bool,
}

#[derive(Args)]
struct MergeArgs {
    /// Lightmap files of the same scene (different seeds or shards).
    #[arg(required = true, num_args = 2..)]
    inputs: Vec<PathBuf>,
    /// Merged lightmap file to write.
    #[arg(short, long)]
    output: PathBuf,
    /// Print nothing but errors.
    #[arg(short, long)]
    quiet: bool,
}

fn parse_shard(s: &str) -> std::result::Result<(u64, u64), String> {
    let (i, n) = s.split_once('/').ok_or("expected I/N, e.g. 0/4")?;
    let (i, n): (u64, u64) = (
        i.trim().parse().map_err(|e| format!("I: {e}"))?,
        n.trim().parse().map_err(|e| format!("N: {e}"))?,
    );
    if n == 0 || i >= n {
        return Err(format!("expected 0 <= I < N, got {i}/{n}"));
    }
    Ok((i, n))
}

fn main() -> ExitCode {
    let cli = Cli::parse();
    let result = match cli.command {
        Command::Render(a) => render(&a),
        Command::Light(a) => light(&a),
        Command::Inspect(a) => inspect_cmd(&a),
        Command::Merge(a) => merge(&a),
        Command::Diff(a) => diff(&a),
        Command::Sweep(a) => sweep(&a),
        Command::Compare(a) => compare_cmd(&a),
    };
    match result {
        Ok(()) => ExitCode::SUCCESS,
        Err(e) => {
            eprintln!("error: {e}");
            ExitCode::from(if e.is_input() { 2 } else { 1 })
        }
    }
}

fn thread_pool(threads: usize) -> Result<rayon::ThreadPool> {
    rayon::ThreadPoolBuilder::new()
        .num_threads(threads)
        .build()
        .map_err(|e| Error::Input(format!("--threads {threads}: {e}")))
}

fn load_scene(path: &Path, quiet: bool) -> Result<Scene> {
    let scene = scene::load(path)?;
    print_warnings(&scene, quiet);
    Ok(scene)
}

fn render(args: &RenderArgs) -> Result<()> {
    image_io::Format::from_path(&args.output)?;
    check_output_dir(&args.output)?;
    let quiet = args.common.quiet;
    let mut scene = load_scene(&args.scene, quiet)?;
    apply_overrides(&mut scene, args);
    scene
        .settings
        .validate()
        .map_err(|m| Error::input(&args.scene, format!("{m} (after command-line overrides)")))?;
    scene
        .light
        .validate()
        .map_err(|m| Error::input(&args.scene, format!("{m} (after command-line overrides)")))?;
    if args.integrator != Integrator::Twopass && (args.forward_only || args.lightmaps.is_some()) {
        return Err(Error::Input(
            "--forward-only and --lightmaps apply to --integrator twopass only".into(),
        ));
    }
    let pool = thread_pool(args.common.threads)?;
    let start = Instant::now();
    let s = scene.settings;
    let tiles = arvo::tiles::tile_count(s.width, s.height);
    let (image, mode) = match args.integrator {
        Integrator::Twopass => {
            let lightmap = if args.forward_only {
                None
            } else if let Some(path) = &args.lightmaps {
                Some(stored_lightmap(&mut scene, path, args.force)?)
            } else {
                let opts = LightPassOptions {
                    photons: scene.light.photons,
                    seed: s.seed,
                    shard: (0, 1),
                };
                let (layout, lm) = pool.install(|| shoot(&scene, &opts, quiet))?;
                scene.layout = layout;
                Some(lm)
            };
            let irradiance = lightmap.as_ref().map(|l| l.irradiance(&scene.layout.areas));
            let bar = progress_bar("rendering", tiles, "tiles", quiet);
            let image =
                pool.install(|| eye_pass::render(&scene, irradiance.as_deref(), &|| bar.inc(1)));
            bar.finish_and_clear();
            let mode = match (&lightmap, &args.lightmaps) {
                (None, _) => "forward-only".to_string(),
                (Some(_), Some(p)) => format!("lightmaps from {}", p.display()),
                (Some(l), None) => format!("two-pass, {} photons", l.photons),
            };
            (image, mode)
        }
        Integrator::Lighttrace => {
            let bar = progress_bar("light tracing", 32, "chunks", quiet);
            let image = pool.install(|| {
                arvo::reference::light_trace(
                    &scene,
                    scene.light.photons,
                    s.seed,
                    args.diffuse_depth,
                    &|| bar.inc(1),
                )
            });
            bar.finish_and_clear();
            (
                image,
                format!("light tracing, {} photons", scene.light.photons),
            )
        }
        Integrator::Pathtrace => {
            let bar = progress_bar("path tracing", tiles, "tiles", quiet);
            let image =
                pool.install(|| arvo::reference::path_trace(&scene, s.spp, s.seed, &|| bar.inc(1)));
            bar.finish_and_clear();
            (image, "path tracing".to_string())
        }
    };
    image_io::write(&image, &args.output, s.exposure)?;
    if let Some(dir) = &args.aov {
        arvo::aov::write(&pool.install(|| arvo::aov::render(&scene)), dir)?;
    }
    if !quiet {
        eprintln!(
            "wrote {} ({}x{}, {} spp, {mode}, {} primitives, {} threads) in {:.2} s",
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

/// Reads a stored lightmap for `scene`, refusing one of another scene unless `force`; an
/// adaptive one's texels replace the scene's layout.
fn stored_lightmap(scene: &mut Scene, path: &Path, force: bool) -> Result<Lightmap> {
    let (lm, patches, _) = lightmap::read(path)?;
    if lm.scene_hash != scene.hash && !force {
        return Err(Error::input(
            path,
            format!(
                "lightmap was made for another scene (scene hash {:016x}, this scene {:016x}); re-run `arvo light`, or pass --force",
                lm.scene_hash, scene.hash
            ),
        ));
    }
    if patches.len() != scene.layout.patches.len() {
        return Err(Error::input(
            path,
            format!(
                "lightmap has {} patches but this scene has {}: it cannot be used",
                patches.len(),
                scene.layout.patches.len()
            ),
        ));
    }
    if patches.iter().any(|p| p.meta.tree.is_some()) {
        let trees = patches.iter().map(|p| p.meta.tree.clone()).collect();
        scene.layout = scene.layout.refine(trees).map_err(|m| {
            Error::input(
                path,
                format!("its adaptive texels do not fit this scene: {m}"),
            )
        })?;
    }
    if let Some((i, (p, q))) = patches
        .iter()
        .zip(&scene.layout.patches)
        .enumerate()
        .find(|(_, (p, q))| p.meta.texels() != q.texels())
    {
        return Err(Error::input(
            path,
            format!(
                "lightmap patch {i} has {} texels but this scene's {} has {}: it cannot be used",
                p.meta.texels(),
                q.surface,
                q.texels()
            ),
        ));
    }
    Ok(lm)
}

/// The light pass (adaptive if the scene asks) with a progress bar; prints where the flux
/// went unless quiet. Returns the layout of the lightmap's texels.
fn shoot(
    scene: &Scene,
    opts: &LightPassOptions,
    quiet: bool,
) -> Result<(lightmap::Layout, Lightmap)> {
    let batches = light_pass::traced_batches(scene, opts.photons, opts.shard);
    let bar = progress_bar("light pass", batches, "photon batches", quiet);
    let start = Instant::now();
    let (layout, lm, ledger) = light_pass::run_scene(scene, opts, &|| bar.inc(1))
        .map_err(|m| Error::Input(format!("adaptive lightmap: {m}")))?;
    let layout = layout.unwrap_or_else(|| scene.layout.clone());
    bar.finish_and_clear();
    if !quiet {
        let q = lm.quantum;
        let watts = |a: &[u128; 3]| {
            (0..3).map(|c| a[c] as f64 * q[c]).sum::<f64>() / 3.0 / lm.photons.max(1) as f64
        };
        eprintln!(
            "light pass: {} photons in {:.2} s toward {} specular objects; flux (W, mean of RGB): emitted {:.4}, deposited {:.4}, absorbed {:.4}, escaped {:.4}, direct (dropped) {:.4}",
            lm.photons,
            start.elapsed().as_secs_f64(),
            scene.targets.len(),
            watts(&ledger.emitted),
            watts(&ledger.deposited),
            watts(&ledger.absorbed),
            watts(&ledger.escaped),
            watts(&ledger.dropped)
        );
        if scene.light.adaptive.is_some() {
            eprintln!(
                "adaptive lightmap: {} texels, {:.2} MB (fixed texels: {}, {:.2} MB)",
                layout.texels(),
                lightmap::adaptive::bytes(&layout) as f64 / (1 << 20) as f64,
                scene.layout.texels(),
                lightmap::adaptive::bytes(&scene.layout) as f64 / (1 << 20) as f64,
            );
        }
    }
    Ok((layout, lm))
}

fn light(args: &LightArgs) -> Result<()> {
    check_output_dir(&args.output)?;
    if !args
        .output
        .extension()
        .is_some_and(|e| e.eq_ignore_ascii_case("exr"))
    {
        return Err(Error::input(
            &args.output,
            "lightmaps are stored as EXR: expected a file name ending in .exr",
        ));
    }
    let quiet = args.common.quiet;
    let mut scene = load_scene(&args.scene, quiet)?;
    scene.light.photons = args.photons.unwrap_or(scene.light.photons);
    args.adaptive.apply(&mut scene);
    scene
        .light
        .validate()
        .map_err(|m| Error::input(&args.scene, format!("{m} (after command-line overrides)")))?;
    if scene.layout.patches.is_empty() {
        return Err(Error::input(
            &args.scene,
            "the scene has no diffuse surfaces: there is nothing to light",
        ));
    }
    let opts = LightPassOptions {
        photons: scene.light.photons,
        seed: args.seed.unwrap_or(scene.settings.seed),
        shard: args.shard.unwrap_or((0, 1)),
    };
    let pool = thread_pool(args.common.threads)?;
    let (layout, lm) = pool.install(|| shoot(&scene, &opts, quiet))?;
    lightmap::write(&args.output, &lm, &layout)?;
    if !quiet {
        eprintln!(
            "wrote {} ({} patches, {} texels)",
            args.output.display(),
            layout.patches.len(),
            layout.texels()
        );
    }
    Ok(())
}

fn inspect_cmd(args: &InspectArgs) -> Result<()> {
    let (lm, patches, header) = lightmap::read(&args.lightmap)?;
    let rows = inspect::summarize(&lm, &patches);
    if args.json {
        let doc = serde_json::json!({
            "file": args.lightmap.display().to_string(),
            "arvo_version": header.version,
            "scene_hash": format!("{:016x}", lm.scene_hash),
            "photons": lm.photons,
            "photon_batches": lm.batches,
            "texel_size": header.texel_size,
            "patches": rows,
        });
        say!(
            "{}",
            serde_json::to_string_pretty(&doc).map_err(|e| Error::Input(e.to_string()))?
        );
    } else {
        say!(
            "{}: scene {:016x}, {} photons, texel size {} m, arvo {}",
            args.lightmap.display(),
            lm.scene_hash,
            lm.photons,
            header.texel_size,
            header.version
        );
        say!(
            "{:>5}  {:<34} {:>11} {:>10} {:>12} {:>12} {:>8} {:>10}",
            "patch",
            "surface",
            "texels",
            "photons",
            "flux W",
            "peak W/m2",
            "noise",
            "memory"
        );
        for r in &rows {
            let noise = r
                .relative_noise
                .map_or("-".into(), |n| format!("{:.1}%", 100.0 * n));
            say!(
                "{:>5}  {:<34} {:>11} {:>10} {:>12.4e} {:>12.4e} {:>8} {:>9.1}K",
                r.patch,
                r.surface,
                if r.adaptive {
                    format!("{} adapt.", r.texels)
                } else {
                    format!("{}x{}", r.width, r.height)
                },
                r.photons,
                r.flux.iter().sum::<f64>() / 3.0,
                r.peak_irradiance,
                noise,
                r.bytes as f64 / 1024.0
            );
        }
    }
    if let Some(dir) = &args.out {
        inspect::write_pngs(dir, &patches)?;
        if !args.json {
            say!(
                "wrote {} patch images and atlas.png to {}",
                patches.len(),
                dir.display()
            );
        }
    }
    Ok(())
}

fn merge(args: &MergeArgs) -> Result<()> {
    check_output_dir(&args.output)?;
    let mut merged: Option<(Lightmap, Vec<lightmap::StoredPatch>)> = None;
    let mut texel_size = 0.0;
    for path in &args.inputs {
        let (lm, patches, header) = lightmap::read(path)?;
        match &mut merged {
            None => {
                texel_size = header.texel_size;
                merged = Some((lm, patches));
            }
            Some((m, first)) => {
                let same = first.len() == patches.len()
                    && first.iter().zip(&patches).all(|(a, b)| a.meta == b.meta);
                if !same {
                    return Err(Error::input(
                        path,
                        "cannot merge: its patches or adaptive texels differ from the first file's (adaptive lightmaps merge only as shards of one run)",
                    ));
                }
                m.merge(&lm)
                    .map_err(|e| Error::input(path, format!("cannot merge: {e}")))?
            }
        }
    }
    let (lm, patches) = merged.ok_or_else(|| Error::Input("merge: no input files".into()))?;
    let metas: Vec<_> = patches.iter().map(|p| p.meta.clone()).collect();
    let areas: Vec<f32> = patches
        .iter()
        .flat_map(|p| p.areas.iter().copied())
        .collect();
    lightmap::write_patches(&args.output, &lm, &metas, &areas, texel_size)?;
    if !args.quiet {
        eprintln!(
            "wrote {} ({} photons from {} files)",
            args.output.display(),
            lm.photons,
            args.inputs.len()
        );
    }
    Ok(())
}

fn diff(args: &DiffArgs) -> Result<()> {
    let (a, b) = (image_io::read_exr(&args.a)?, image_io::read_exr(&args.b)?);
    if (a.width, a.height) != (b.width, b.height) {
        return Err(Error::input(
            &args.a,
            format!(
                "is {}x{} but {} is {}x{}",
                a.width,
                a.height,
                args.b.display(),
                b.width,
                b.height
            ),
        ));
    }
    let mask = match &args.mask {
        Some(path) => {
            let (w, h, m) = arvo::aov::read_mask(path)?;
            if (w, h) != (a.width, a.height) {
                return Err(Error::input(
                    path,
                    format!("mask is {w}x{h}, images are {}x{}", a.width, a.height),
                ));
            }
            Some(m)
        }
        None => None,
    };
    let m = arvo::metrics::compare(&a, &b, mask.as_deref());
    say!(
        "{}",
        serde_json::to_string(&m).map_err(|e| Error::Input(e.to_string()))?
    );
    Ok(())
}

/// The scene at `path` rendered `width` wide (keeping its aspect ratio), with `texel` (m)
/// replacing its lightmap texel size.
fn scene_at_width(path: &Path, width: Option<u32>, texel: Option<f32>) -> Result<Scene> {
    let mut s = scene::load_with(path, texel)?;
    if let Some(w) = width {
        let aspect = s.settings.height as f64 / s.settings.width as f64;
        (s.settings.width, s.settings.height) = (w, ((w as f64 * aspect).round() as u32).max(1));
    }
    s.settings.validate().map_err(|m| Error::input(path, m))?;
    Ok(s)
}

fn print_warnings(scene: &Scene, quiet: bool) {
    if !quiet {
        for w in &scene.warnings {
            eprintln!("warning: {w}");
        }
    }
}

fn compare_cmd(args: &CompareArgs) -> Result<()> {
    let quiet = args.common.quiet;
    let mut scene = scene_at_width(&args.scene, args.width, None)?;
    print_warnings(&scene, quiet);
    scene.light.photons = args.photons.unwrap_or(scene.light.photons);
    scene
        .light
        .validate()
        .map_err(|m| Error::input(&args.scene, m))?;
    let s = scene.settings;
    let opts = arvo::compare::CompareOptions {
        reference: args
            .reference
            .as_deref()
            .map(image_io::read_exr)
            .transpose()?,
        reference_photons: args
            .reference_photons
            .unwrap_or(2000 * s.width as u64 * s.height as u64),
    };
    let pool = thread_pool(args.common.threads)?;
    let log = |m: &str| {
        if !quiet {
            eprintln!("compare: {m}");
        }
    };
    let c = pool.install(|| arvo::compare::run(&scene, &opts, &log))?;
    let title = args
        .scene
        .file_stem()
        .map_or("scene".into(), |s| s.to_string_lossy().into_owned());
    arvo::compare::write(&c, &args.out, &title, s.exposure)?;
    if !quiet {
        for (name, m) in [
            ("forward-only", &c.forward_metrics),
            ("two-pass", &c.twopass_metrics),
        ] {
            eprintln!(
                "{name}: {:.2} s; diffuse pixels: rmse {:.4e}, relmse {:.4e}, mean ratio {:.4}",
                m.seconds, m.diffuse.rmse, m.diffuse.relmse, m.diffuse.mean_ratio
            );
        }
        eprintln!("wrote {}/index.html", args.out.display());
    }
    Ok(())
}

fn sweep(args: &SweepArgs) -> Result<()> {
    if args.adaptive.fixed_texels {
        return Err(Error::Input(
            "--fixed-texels does not apply to sweep: it sweeps fixed and adaptive texels".into(),
        ));
    }
    std::fs::create_dir_all(&args.out).map_err(|e| Error::io(&args.out, e))?;
    let quiet = args.common.quiet;
    let base = scene_at_width(&args.scene, args.width, None)?;
    print_warnings(&base, quiet);
    let (width, height) = (base.settings.width, base.settings.height);
    let scene_at = |texel: Option<f32>| scene_at_width(&args.scene, args.width, texel);
    let reference = args
        .reference
        .as_deref()
        .map(image_io::read_exr)
        .transpose()?;
    let model_reference = args
        .model_reference
        .as_deref()
        .map(image_io::read_exr)
        .transpose()?;
    let opts = arvo::sweep::SweepOptions {
        max_seconds: args.max_seconds,
        model_reference,
        adaptive: Adaptive::from_mb(
            args.adaptive
                .lightmap_budget
                .unwrap_or(arvo::scene::DEFAULT_BUDGET_MB),
            args.adaptive
                .noise_target
                .unwrap_or(arvo::scene::DEFAULT_NOISE_TARGET),
        ),
        two_pass_only: args.two_pass_only,
        reference,
        reference_photons: args
            .reference_photons
            .unwrap_or(2000 * width as u64 * height as u64),
    };
    let pool = thread_pool(args.common.threads)?;
    let log = |m: &str| {
        if !quiet {
            eprintln!("sweep: {m}");
        }
    };
    let result = pool.install(|| arvo::sweep::run(&scene_at, &opts, &log))?;
    let title = args
        .scene
        .file_stem()
        .map_or("scene".into(), |s| s.to_string_lossy().into_owned());
    arvo::sweep::write(&result, &args.out, &title)?;
    if !quiet {
        for (what, target, times) in [
            (
                "diffuse pixels vs the truth",
                result.target_relmse,
                &result.time_to_error,
            ),
            (
                "caustic pixels vs the model",
                result.caustic_target_relmse,
                &result.caustic_time_to_error,
            ),
        ] {
            eprintln!("time to relative MSE {target:.4e} on {what}:");
            for t in times {
                let secs = t
                    .seconds
                    .map_or("not reached".into(), |s| format!("{s:.3} s"));
                let ratio = t.speedup_over_light_tracing.map_or(String::new(), |r| {
                    format!(" ({r:.1}x light tracing's speed)")
                });
                eprintln!("  {}: {secs}{ratio}", t.method);
            }
        }
        eprintln!(
            "wrote {}/sweep.csv, sweep.json, truth.exr, model.exr and charts",
            args.out.display()
        );
    }
    Ok(())
}

fn apply_overrides(scene: &mut Scene, args: &RenderArgs) {
    let s = &mut scene.settings;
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
    scene.light.photons = args.photons.unwrap_or(scene.light.photons);
    args.adaptive.apply(scene);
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

fn progress_bar(what: &str, len: u64, unit: &str, quiet: bool) -> ProgressBar {
    if quiet {
        return ProgressBar::hidden();
    }
    let bar = ProgressBar::with_draw_target(Some(len), ProgressDrawTarget::stderr());
    let template = format!(
        "{{spinner}} {what} [{{bar:40}}] {{pos}}/{{len}} {unit}, {{elapsed}} elapsed, eta {{eta}}"
    );
    bar.set_style(
        ProgressStyle::with_template(&template)
            .expect("static template")
            .progress_chars("=> "),
    );
    bar
}
