//! `arvo sweep`: accuracy against time for every method, with charts.

use crate::args::SweepArgs;
use crate::{load_scene, thread_pool, title};
use arvo::lightmap::adaptive::Adaptive;
use arvo::scene::{self, Overrides};
use arvo::{Error, Result, image_io};

/// `arvo sweep`: every method at growing budgets, timed against references, and charts.
pub fn run(args: &SweepArgs) -> Result<()> {
    if args.adaptive.fixed_texels {
        return Err(Error::Input(
            "--fixed-texels does not apply to sweep: it sweeps fixed and adaptive texels".into(),
        ));
    }
    std::fs::create_dir_all(&args.out).map_err(|e| Error::io(&args.out, e))?;
    let quiet = args.common.quiet;
    // each curve sets its own texels and wavefronts; --no-indirect reaches them all
    let at = |texel_size: Option<f32>| Overrides {
        texel_size,
        ..args.image.overrides().with(args.adaptive.overrides())
    };
    let base = load_scene(&args.scene, &at(None), quiet)?;
    let (width, height) = (base.settings.width, base.settings.height);
    let scene_at = |texel: Option<f32>| scene::load_with(&args.scene, &at(texel));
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
    let bars = crate::progress::Bars::new(quiet);
    let result = pool.install(|| arvo::sweep::run(&scene_at, &opts, &log, &bars))?;
    arvo::sweep::write(&result, &args.out, &title(&args.scene))?;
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
