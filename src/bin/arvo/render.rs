//! `arvo render`: a scene to an image, with any integrator.

use crate::args::{IntegratorArg, RenderArgs};
use crate::progress::Bars;
use crate::{check_output_dir, load_scene, thread_pool};
use arvo::lightmap::{self, Lighting};
use arvo::render::{Integrator, LightPassReport, Lightmaps};
use arvo::scene::{Overrides, Scene};
use arvo::{Error, Result, image_io};
use std::time::Instant;

/// The scene overrides `render`'s flags ask for.
fn overrides(args: &RenderArgs) -> Overrides {
    let lightmap = args.adaptive.overrides();
    Overrides {
        photons: args.photons,
        // forward-only and the reference integrators read no lightmap
        no_indirect: args.adaptive.no_indirect
            || args.forward_only
            || args.integrator != IntegratorArg::Twopass,
        ..args.image.overrides().with(lightmap)
    }
}

/// `arvo render`: the image (and AOVs) of a scene.
pub fn run(args: &RenderArgs) -> Result<()> {
    let began = Instant::now();
    image_io::Format::from_path(&args.output)?;
    check_output_dir(&args.output)?;
    let quiet = args.common.quiet;
    let mut scene = load_scene(&args.scene, &overrides(args), quiet)?;
    if args.integrator != IntegratorArg::Twopass && (args.forward_only || args.lightmaps.is_some())
    {
        return Err(Error::Input(
            "--forward-only and --lightmaps apply to --integrator twopass only".into(),
        ));
    }
    let pool = thread_pool(args.common.threads)?;
    if let Some(seconds) = args.seconds {
        budget(args, &mut scene, seconds, began, &pool)?;
    }
    let start = Instant::now();
    let integrator = match args.integrator {
        IntegratorArg::Twopass if args.forward_only => Integrator::TwoPass(Lightmaps::Off),
        IntegratorArg::Twopass => match &args.lightmaps {
            Some(path) => {
                let caustic =
                    lightmap::read_for(path, &scene.layout, scene.hash, args.force, false)?;
                let beside = lightmap::indirect_path(path);
                let indirect = match &scene.indirect_layout {
                    Some(layout) if beside.exists() => Some(lightmap::read_for(
                        &beside, layout, scene.hash, args.force, true,
                    )?),
                    _ => None,
                };
                Integrator::TwoPass(Lightmaps::Given {
                    caustic: Box::new(caustic),
                    indirect: indirect.map(Box::new),
                })
            }
            None => Integrator::TwoPass(Lightmaps::Shoot),
        },
        IntegratorArg::Lighttrace => Integrator::LightTrace {
            diffuse_depth: args.diffuse_depth,
        },
        IntegratorArg::Pathtrace => Integrator::PathTrace,
    };
    let bars = Bars::new(quiet);
    let rendered = pool.install(|| arvo::render::render(&scene, &integrator, &bars))?;
    if let (Some(report), Some(lighting), false) = (&rendered.light_pass, &rendered.lighting, quiet)
    {
        print_light_pass(&scene, lighting, report);
    }
    if let (Some(indirect), false) = (&rendered.indirect, quiet) {
        print_indirect(indirect);
        if rendered.light_pass.is_some() {
            eprintln!("(the light pass and the indirect light ran at once: their times overlap)");
        }
    }
    let s = scene.settings;
    image_io::write(&rendered.image, &args.output, s.exposure)?;
    if let Some(dir) = &args.aov {
        arvo::aov::write(&pool.install(|| arvo::aov::render(&scene)), dir)?;
    }
    if !quiet {
        let mode = match (&integrator, &rendered.lighting) {
            (Integrator::TwoPass(Lightmaps::Off), _) => "forward-only".to_string(),
            (Integrator::TwoPass(Lightmaps::Given { .. }), _) => {
                let path = args
                    .lightmaps
                    .as_deref()
                    .unwrap_or(std::path::Path::new(""));
                format!("lightmaps from {}", path.display())
            }
            (Integrator::TwoPass(Lightmaps::Shoot), Some(l)) => {
                format!("two-pass, {} photons", l.lightmap.photons)
            }
            (Integrator::LightTrace { .. }, _) => {
                format!("light tracing, {} photons", scene.light.photons)
            }
            _ => "path tracing".to_string(),
        };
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

/// Sets `scene`'s photons and spp for a render that ends about `seconds` after `began`
/// (`arvo::budget`), and says what it chose.
fn budget(
    args: &RenderArgs,
    scene: &mut Scene,
    seconds: f64,
    began: Instant,
    pool: &rayon::ThreadPool,
) -> Result<()> {
    if args.integrator != IntegratorArg::Twopass {
        return Err(Error::Input(
            "--seconds applies to --integrator twopass (with or without --forward-only); light tracing takes --photons and path tracing --spp".into(),
        ));
    }
    if !(seconds.is_finite() && seconds > 0.0 && seconds <= 1e7) {
        return Err(Error::Input(format!(
            "--seconds: expected a number of seconds above 0 and at most 1e7, got {seconds}"
        )));
    }
    let shoot = !args.forward_only && args.lightmaps.is_none();
    let given = (args.photons, args.image.spp);
    let c = pool.install(|| arvo::budget::choose(scene, shoot, given, seconds, began))?;
    c.apply(scene);
    scene
        .settings
        .validate()
        .map_err(|m| Error::input(&args.scene, format!("{m} (chosen for --seconds)")))?;
    if !args.common.quiet {
        let light = match shoot {
            true => format!(
                "--photons {}{} (light pass {:.2}M photons/s), ",
                c.photons,
                if c.photons_only {
                    " --no-wavefront"
                } else {
                    ""
                },
                c.photons_per_second / 1e6
            ),
            false => String::new(),
        };
        eprintln!(
            "--seconds {seconds}: chose {light}--spp {} --light-samples {} (eye pass {:.2}M samples/s); probes took {:.2} s",
            c.spp,
            c.light_samples,
            c.samples_per_second / 1e6,
            c.probe_seconds
        );
        if c.eye_seconds > c.left_seconds {
            eprintln!(
                "warning: --seconds {seconds} cannot be met: the eye pass alone needs about {:.1} s at {}x{} with 1 spp (a smaller --width would fit)",
                c.eye_seconds, scene.settings.width, scene.settings.height
            );
        }
    }
    Ok(())
}

/// Prints where the indirect light's flux went.
pub fn print_indirect(indirect: &arvo::render::IndirectLight) {
    let lm = &indirect.lighting.lightmap;
    let w = indirect.report.ledger.watts(lm.quantum, lm.photons);
    eprintln!(
        "indirect light: {} photons in {:.2} s into {} texels; flux (W, mean of RGB): emitted {:.4}, stored after diffuse bounces {:.4}, absorbed by diffuse surfaces {:.4}, by the rest {:.4}, escaped {:.4}",
        lm.photons,
        indirect.report.seconds,
        indirect.lighting.layout.texels(),
        w.emitted,
        w.stored,
        w.diffuse_absorbed,
        w.absorbed,
        w.escaped
    );
}

/// Prints where a light pass's flux went (and, adaptive, the texels it made).
pub fn print_light_pass(scene: &Scene, lighting: &Lighting, report: &LightPassReport) {
    let lm = &lighting.lightmap;
    let w = report.ledger.watts(lm.quantum, lm.photons);
    eprintln!(
        "light pass: {} photons in {:.2} s toward {} specular objects; flux (W, mean of RGB): emitted {:.4}, deposited {:.4}, absorbed {:.4}, escaped {:.4}, direct (dropped) {:.4}",
        lm.photons,
        report.seconds,
        scene.targets.len(),
        w.emitted,
        w.deposited,
        w.absorbed,
        w.escaped,
        w.dropped
    );
    let wf = report.ledger.wavefront;
    if wf.vertices > 0 {
        eprintln!(
            "wavefronts: {} vertices traced, {} triangles deposited as beams, {} mixed at the deepest split ({} levels), {:.4} W pruned below the threshold",
            wf.vertices,
            wf.beams,
            wf.mixed,
            arvo::light_pass::WAVEFRONT_LEVELS,
            report.ledger.watts(lm.quantum, lm.photons).pruned
        );
    }
    if scene.light.adaptive.is_some() {
        let mb = |l: &lightmap::Layout| lightmap::adaptive::bytes(l) as f64 / (1 << 20) as f64;
        eprintln!(
            "adaptive lightmap: {} texels, {:.2} MB (fixed texels: {}, {:.2} MB)",
            lighting.layout.texels(),
            mb(&lighting.layout),
            scene.layout.texels(),
            mb(&scene.layout),
        );
    }
}
