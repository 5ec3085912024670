//! The command line's arguments: one struct per command, and the flag groups they share.

use arvo::scene::Overrides;
use clap::{Args, Parser, Subcommand};
use std::path::PathBuf;

#[derive(Parser)]
#[command(version, about, long_about = None)]
pub struct Cli {
    // the command (a comment, not a doc comment: clap would show it)
    #[command(subcommand)]
    pub command: Command,
}

#[derive(Subcommand)]
pub enum Command {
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

impl Command {
    /// The file the command works on first (its scene, lightmap or image), to name in a
    /// message about an internal error.
    pub fn input(&self) -> &std::path::Path {
        match self {
            Command::Render(a) => &a.scene,
            Command::Light(a) => &a.scene,
            Command::Inspect(a) => &a.lightmap,
            Command::Merge(a) => &a.inputs[0],
            Command::Diff(a) => &a.a,
            Command::Compare(a) => &a.scene,
            Command::Sweep(a) => &a.scene,
        }
    }
}

#[derive(Args)]
pub struct Common {
    /// Worker threads (0: one per core). Results do not depend on it.
    #[arg(long, default_value_t = 0)]
    pub threads: usize,
    /// Print nothing but errors (no progress bar, no summary).
    #[arg(short, long)]
    pub quiet: bool,
}

/// Lightmap flags (they override `[lightmap]` adaptive, budget_mb, noise_target, indirect,
/// wavefront, wavefront_vertices).
#[derive(Args)]
pub struct AdaptiveArgs {
    /// Adaptive lightmaps: a pilot (a quarter more photons) decides a quadtree of texels per
    /// patch, fine where caustics are sharp, coarse where light is smooth or absent.
    #[arg(long)]
    pub adaptive: bool,
    /// Most megabytes adaptive lightmaps may take (implies --adaptive; default 64).
    #[arg(long, value_name = "MB")]
    pub lightmap_budget: Option<f64>,
    /// Relative noise an adaptive texel may keep: no texel is split below 1/target^2 expected
    /// photons (implies --adaptive; default 1: the split rule alone decides).
    #[arg(long, value_name = "FRACTION")]
    pub noise_target: Option<f64>,
    /// Fixed texels (lightmap.texel_size) even where the scene asks for adaptive ones.
    #[arg(long, conflicts_with_all = ["adaptive", "lightmap_budget", "noise_target"])]
    pub fixed_texels: bool,
    /// No indirect light (light bounced between diffuse surfaces): caustics and direct light
    /// only, as `[lightmap] indirect = false`.
    #[arg(long)]
    pub no_indirect: bool,
    /// Caustic wavefronts instead of random photons for every point, spot and directional
    /// light they can cover (deterministic beams, no noise), as `[lightmap] wavefront = true`.
    /// Without it or --no-wavefront they stand in where their grids resolve the specular
    /// geometry: no specular distance field, and 32 vertices or more per specular triangle.
    #[arg(long, conflicts_with = "no_wavefront")]
    pub wavefront: bool,
    /// Random photons for every light, as `[lightmap] wavefront = false`.
    #[arg(long)]
    pub no_wavefront: bool,
    /// Vertex budget of the wavefronts: half go to the base grids, and splits where vertices
    /// disagree or the landing map bends add what they need, 2 levels at most (implies
    /// --wavefront; default one per 64 photons, 1024 to 16 Mi).
    #[arg(long, value_name = "N", conflicts_with = "no_wavefront")]
    pub wavefront_vertices: Option<u64>,
}

impl AdaptiveArgs {
    /// These flags as overrides of the scene's `[lightmap]` settings.
    pub fn overrides(&self) -> Overrides {
        Overrides {
            adaptive: self.adaptive,
            lightmap_budget: self.lightmap_budget,
            noise_target: self.noise_target,
            fixed_texels: self.fixed_texels,
            no_indirect: self.no_indirect,
            wavefront: match (self.wavefront, self.no_wavefront) {
                (true, _) => Some(true),
                (_, true) => Some(false),
                _ => None,
            },
            wavefront_vertices: self.wavefront_vertices,
            ..Overrides::default()
        }
    }
}

/// Image flags, the same for every command that renders (they override `[render]`).
#[derive(Args)]
pub struct ImageArgs {
    /// Image width in pixels (overrides render.width; alone, keeps the scene's aspect ratio).
    #[arg(long)]
    pub width: Option<u32>,
    /// Image height in pixels (overrides render.height; alone, keeps the scene's aspect ratio).
    #[arg(long)]
    pub height: Option<u32>,
    /// Samples per pixel (overrides render.spp; the two-pass and forward-only images, where
    /// a sweep does not raise it as their budget).
    #[arg(long)]
    pub spp: Option<u32>,
    /// Shadow rays per area light and pixel, at least (overrides render.light_samples, default
    /// 16): each camera sample casts ceil(N / spp), so soft shadows stay smooth at low spp.
    #[arg(long, value_name = "N")]
    pub light_samples: Option<u32>,
    /// Random seed of every pass (overrides render.seed). Images depend only on scene and
    /// seed.
    #[arg(long)]
    pub seed: Option<u64>,
    /// PNG exposure in stops (overrides render.exposure; ignored for .exr).
    #[arg(long, allow_negative_numbers = true)]
    pub exposure: Option<f32>,
}

impl ImageArgs {
    /// These flags as overrides of the scene's `[render]` settings.
    pub fn overrides(&self) -> Overrides {
        Overrides {
            width: self.width,
            height: self.height,
            spp: self.spp,
            light_samples: self.light_samples,
            seed: self.seed,
            exposure: self.exposure,
            ..Overrides::default()
        }
    }
}

#[derive(Args)]
pub struct RenderArgs {
    /// Scene file (TOML; the format is described in scenes/README.md).
    pub scene: PathBuf,
    /// Output image; the extension picks the format: .exr (linear f32 radiance) or .png
    /// (radiance times 2^exposure, sRGB-encoded, clamped).
    #[arg(short, long)]
    pub output: PathBuf,
    #[command(flatten)]
    pub image: ImageArgs,
    /// Wall-clock budget in seconds for the whole command: short probes measure this
    /// scene's photons/s and samples/s, then the photons and spp are chosen (and printed, to
    /// make the same image again with --photons and --spp) so the render ends about then. A
    /// given --photons or --spp is kept. Two-pass and forward-only only.
    #[arg(long, value_name = "T")]
    pub seconds: Option<f64>,
    /// Photons for the light pass (overrides lightmap.photons).
    #[arg(long)]
    pub photons: Option<u64>,
    /// Use this stored lightmap (from `arvo light` or `arvo merge`) instead of running the
    /// light pass. Refused if it was made for a different scene, unless --force.
    #[arg(long, conflicts_with_all = ["forward_only", "photons"])]
    pub lightmaps: Option<PathBuf>,
    /// Use --lightmaps even if its scene hash differs from this scene's (its layout must
    /// still fit).
    #[arg(long, requires = "lightmaps")]
    pub force: bool,
    /// Plain raytracing: no light pass, no lightmaps, so light reaching diffuse surfaces
    /// through glass or mirrors (caustics) is missing.
    #[arg(long)]
    pub forward_only: bool,
    /// Integrator: twopass (light pass + Whitted eye pass, the default), lighttrace (unbiased
    /// light tracing, budget --photons; shows only diffuse surfaces seen directly, caustics
    /// included) or pathtrace (unbiased path tracing with next-event estimation, budget --spp;
    /// never finds point or directional lights' caustics).
    #[arg(long, value_enum, default_value_t = IntegratorArg::Twopass)]
    pub integrator: IntegratorArg,
    /// Light tracing only: connect photons to the camera from at most this many diffuse
    /// vertices (default: all; 1 keeps exactly the paths two-pass models without indirect light, L S* D E).
    #[arg(long, default_value_t = u32::MAX, hide_default_value = true)]
    pub diffuse_depth: u32,
    /// Also write per-pixel buffers of the primary hits here: hit kind masks (diffuse,
    /// specular, none), object id, albedo, normal and depth.
    #[arg(long, value_name = "DIR")]
    pub aov: Option<PathBuf>,
    #[command(flatten)]
    pub adaptive: AdaptiveArgs,
    #[command(flatten)]
    pub common: Common,
}

/// The rendering methods, as --integrator names them.
#[derive(Clone, Copy, Debug, PartialEq, Eq, clap::ValueEnum)]
pub enum IntegratorArg {
    /// Light pass into lightmaps, then the eye pass.
    Twopass,
    /// Light tracing (reference): photons from the lights connected to the camera.
    Lighttrace,
    /// Path tracing (reference) with next-event estimation.
    Pathtrace,
}

#[derive(Args)]
pub struct LightArgs {
    /// Scene file (TOML).
    pub scene: PathBuf,
    /// Lightmap file to write (.exr).
    #[arg(short, long)]
    pub output: PathBuf,
    /// Photons in the whole run, over all shards (overrides lightmap.photons).
    #[arg(long)]
    pub photons: Option<u64>,
    /// Seed of the photon streams (overrides render.seed). Lightmaps of different seeds merge.
    #[arg(long)]
    pub seed: Option<u64>,
    /// Shoot only shard I of N (I from 0): a disjoint range of the run's photon batches, for
    /// spreading one run over processes or machines; `arvo merge` joins the shards. `slurm`
    /// takes I and N from a Slurm job array (SLURM_ARRAY_TASK_ID less SLURM_ARRAY_TASK_MIN,
    /// and SLURM_ARRAY_TASK_COUNT); tools/slurm/ has the recipe.
    #[arg(long, value_name = "I/N|slurm", value_parser = parse_shard)]
    pub shard: Option<(u64, u64)>,
    #[command(flatten)]
    pub adaptive: AdaptiveArgs,
    #[command(flatten)]
    pub common: Common,
}

#[derive(Args)]
pub struct InspectArgs {
    /// Lightmap file (.exr from `arvo light` or `arvo merge`).
    pub lightmap: PathBuf,
    /// Also write a false-colour PNG per patch, an atlas.png with a colour scale and an
    /// index.html (self-contained: every patch's numbers and image, click to zoom) here.
    #[arg(long, value_name = "DIR")]
    pub out: Option<PathBuf>,
    /// Print the table as JSON instead of text.
    #[arg(long)]
    pub json: bool,
}

#[derive(Args)]
pub struct MergeArgs {
    /// Lightmap files of the same scene (different seeds or shards).
    #[arg(required = true, num_args = 2..)]
    pub inputs: Vec<PathBuf>,
    /// Merged lightmap file to write.
    #[arg(short, long)]
    pub output: PathBuf,
    /// Print nothing but errors.
    #[arg(short, long)]
    pub quiet: bool,
}

#[derive(Args)]
pub struct DiffArgs {
    /// The image to judge (.exr).
    pub a: PathBuf,
    /// The reference (.exr).
    pub b: PathBuf,
    /// Compare only where this PNG is white (e.g. mask_diffuse.png from render --aov).
    #[arg(long)]
    pub mask: Option<PathBuf>,
}

#[derive(Args)]
pub struct CompareArgs {
    /// Scene file (TOML).
    pub scene: PathBuf,
    /// Directory for the images, heat maps, metrics.json and index.html.
    #[arg(long)]
    pub out: PathBuf,
    /// Reference image (.exr of the same size); default: light tracing with --reference-photons.
    #[arg(long)]
    pub reference: Option<PathBuf>,
    /// Photons of the light-tracing reference (default: 2000 per pixel).
    #[arg(long)]
    pub reference_photons: Option<u64>,
    #[command(flatten)]
    pub image: ImageArgs,
    /// Photons of the two-pass render (overrides lightmap.photons).
    #[arg(long)]
    pub photons: Option<u64>,
    #[command(flatten)]
    pub adaptive: AdaptiveArgs,
    #[command(flatten)]
    pub common: Common,
}

#[derive(Args)]
pub struct SweepArgs {
    /// Scene file (TOML).
    pub scene: PathBuf,
    /// Directory for sweep.csv, sweep.json, chart.svg/png and chart_caustic.svg/png.
    #[arg(long)]
    pub out: PathBuf,
    /// Stop raising a method's budget once its next run would take longer than this.
    #[arg(long, default_value_t = 30.0)]
    pub max_seconds: f64,
    /// Only the two-pass curves (fixed texel sizes and adaptive): no forward-only, light
    /// tracing or path tracing, so no times to error.
    #[arg(long)]
    pub two_pass_only: bool,
    /// Budget and noise target of the adaptive curve (--adaptive is implied).
    #[command(flatten)]
    pub adaptive: AdaptiveArgs,
    #[command(flatten)]
    pub image: ImageArgs,
    /// The truth (.exr of the same size, e.g. a sweep's truth.exr); default: light tracing
    /// with --reference-photons.
    #[arg(long)]
    pub reference: Option<PathBuf>,
    /// The model reference (.exr of the same size, e.g. a sweep's model.exr); default: light
    /// tracing with --reference-photons from the first diffuse vertex only.
    #[arg(long)]
    pub model_reference: Option<PathBuf>,
    /// Photons of the light-tracing reference (default: 2000 per pixel).
    #[arg(long)]
    pub reference_photons: Option<u64>,
    #[command(flatten)]
    pub common: Common,
}

/// Parses `I/N` (0 <= I < N) for `--shard`, or `slurm`: the task's place in a Slurm job array.
pub fn parse_shard(s: &str) -> std::result::Result<(u64, u64), String> {
    if s == "slurm" {
        return slurm_shard(&|name| std::env::var(name).ok());
    }
    let (i, n) = s
        .split_once('/')
        .ok_or("expected I/N, e.g. 0/4, or slurm")?;
    let (i, n): (u64, u64) = (
        i.trim().parse().map_err(|e| format!("I: {e}"))?,
        n.trim().parse().map_err(|e| format!("N: {e}"))?,
    );
    if n == 0 || i >= n {
        return Err(format!("expected 0 <= I < N, got {i}/{n}"));
    }
    Ok((i, n))
}

/// The shard of a Slurm array task, from the variables `var` reads: I = SLURM_ARRAY_TASK_ID
/// less SLURM_ARRAY_TASK_MIN (0 when unset: arrays may start at 0 or 1), N =
/// SLURM_ARRAY_TASK_COUNT.
fn slurm_shard(var: &dyn Fn(&str) -> Option<String>) -> std::result::Result<(u64, u64), String> {
    let number = |name: &str, default: Option<u64>| match var(name) {
        Some(v) => v
            .trim()
            .parse::<u64>()
            .map_err(|e| format!("{name}={v:?}: expected a whole number ({e})")),
        None => default.ok_or(format!(
            "--shard slurm: {name} is not set (run inside a Slurm job array, sbatch --array)"
        )),
    };
    let id = number("SLURM_ARRAY_TASK_ID", None)?;
    let min = number("SLURM_ARRAY_TASK_MIN", Some(0))?;
    let count = number("SLURM_ARRAY_TASK_COUNT", None)?;
    let i = id.checked_sub(min).ok_or(format!(
        "SLURM_ARRAY_TASK_ID {id} is below SLURM_ARRAY_TASK_MIN {min}"
    ))?;
    if count == 0 || i >= count {
        return Err(format!(
            "Slurm array task {i} (ID {id} - MIN {min}) of {count}: expected 0 <= I < COUNT (an array of consecutive IDs)"
        ));
    }
    Ok((i, count))
}

#[cfg(test)]
mod tests {
    use super::slurm_shard;

    #[test]
    fn slurm_array_variables_give_the_shard() {
        let env = |pairs: &'static [(&'static str, &'static str)]| {
            move |name: &str| pairs.iter().find(|p| p.0 == name).map(|p| p.1.to_string())
        };
        let four = env(&[
            ("SLURM_ARRAY_TASK_ID", "2"),
            ("SLURM_ARRAY_TASK_COUNT", "4"),
        ]);
        assert_eq!(slurm_shard(&four), Ok((2, 4)));
        let from_one = env(&[
            ("SLURM_ARRAY_TASK_ID", "4"),
            ("SLURM_ARRAY_TASK_MIN", "1"),
            ("SLURM_ARRAY_TASK_COUNT", "4"),
        ]);
        assert_eq!(slurm_shard(&from_one), Ok((3, 4)));
        let unset = env(&[("SLURM_ARRAY_TASK_COUNT", "4")]);
        assert!(
            slurm_shard(&unset)
                .unwrap_err()
                .contains("SLURM_ARRAY_TASK_ID is not set")
        );
        let past = env(&[
            ("SLURM_ARRAY_TASK_ID", "9"),
            ("SLURM_ARRAY_TASK_COUNT", "4"),
        ]);
        assert!(slurm_shard(&past).is_err());
        let junk = env(&[
            ("SLURM_ARRAY_TASK_ID", "x"),
            ("SLURM_ARRAY_TASK_COUNT", "4"),
        ]);
        assert!(slurm_shard(&junk).unwrap_err().contains("whole number"));
    }
}
