//! `arvo light`: the light pass alone, stored as a lightmap file.

use crate::args::LightArgs;
use crate::progress::Bars;
use crate::render::{print_indirect, print_light_pass};
use crate::{check_output_dir, load_scene, thread_pool};
use arvo::light_pass::LightPassOptions;
use arvo::scene::Overrides;
use arvo::{Error, Result, lightmap};

/// `arvo light`: shoots the scene's photons (or one shard of them) and writes the lightmap.
pub fn run(args: &LightArgs) -> Result<()> {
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
    let overrides = Overrides {
        photons: args.photons,
        seed: args.seed,
        ..args.adaptive.overrides()
    };
    let scene = load_scene(&args.scene, &overrides, quiet)?;
    if scene.layout.patches.is_empty() {
        return Err(Error::input(
            &args.scene,
            "the scene has no diffuse surfaces: there is nothing to light",
        ));
    }
    let opts = LightPassOptions {
        photons: scene.light.photons,
        seed: scene.settings.seed,
        shard: args.shard.unwrap_or((0, 1)),
    };
    let pool = thread_pool(args.common.threads)?;
    let start = std::time::Instant::now();
    let ((lighting, report), indirect) =
        pool.install(|| arvo::render::shoot_both(&scene, &opts, &Bars::new(quiet)))?;
    let seconds = start.elapsed().as_secs_f64();
    if !quiet {
        print_light_pass(&scene, &lighting, &report);
        if let Some(i) = &indirect {
            print_indirect(i);
            eprintln!("both at once in {seconds:.2} s");
        }
    }
    // written on the run's threads (`--threads 1`: one)
    pool.install(|| lightmap::write(&args.output, &lighting.lightmap, &lighting.layout))?;
    let beside = lightmap::indirect_path(&args.output);
    match &indirect {
        Some(i) => {
            pool.install(|| lightmap::write(&beside, &i.lighting.lightmap, &i.lighting.layout))?
        }
        // a stale indirect part of an earlier run must not pair with this lightmap
        None if beside.exists() => std::fs::remove_file(&beside).map_err(|e| {
            Error::input(
                &beside,
                format!("cannot remove the stale indirect part: {e}"),
            )
        })?,
        None => {}
    }
    if !quiet {
        eprintln!(
            "wrote {} ({} patches, {} texels)",
            args.output.display(),
            lighting.layout.patches.len(),
            lighting.layout.texels()
        );
        if let Some(i) = &indirect {
            eprintln!(
                "wrote {} (the indirect part, {} texels)",
                beside.display(),
                i.lighting.layout.texels()
            );
        }
    }
    Ok(())
}
