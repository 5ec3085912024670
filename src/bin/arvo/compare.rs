//! `arvo compare`: forward-only, two-pass and a reference, with heat maps and an HTML page.

use crate::args::CompareArgs;
use crate::{load_scene, thread_pool, title};
use arvo::scene::Overrides;
use arvo::{Result, image_io};

/// `arvo compare`: forward-only, two-pass and a reference side by side, with a page.
pub fn run(args: &CompareArgs) -> Result<()> {
    let quiet = args.common.quiet;
    let overrides = Overrides {
        photons: args.photons,
        ..args.image.overrides().with(args.adaptive.overrides())
    };
    let scene = load_scene(&args.scene, &overrides, quiet)?;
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
    let bars = crate::progress::Bars::new(quiet);
    let c = pool.install(|| arvo::compare::run(&scene, &opts, &log, &bars))?;
    arvo::compare::write(&c, &args.out, &title(&args.scene), s.exposure)?;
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
