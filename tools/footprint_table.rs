//! Caustic-pixel error against eye samples per pixel, from one stored lightmap: how much of
//! two-pass's error is the eye pass's sampling of a lightmap sharper than a pixel.
//!
//! Per scene, indirect light off: a model reference (light tracing of the paths two-pass then
//! computes, L S* D E, with its own seed), the caustic pixels (`reference::images::caustic_mask`), one adaptive light
//! pass, then the eye pass on that one lightmap at each spp, timed (median of `--repeats`).
//! Prints a Markdown table: scene, spp, caustic-pixel RMSE, diffuse-pixel RMSE, eye seconds.
//!
//! Usage: `cargo run --release --bin footprint_table -- scenes/glass_ball.toml ...`

use arvo::light_pass::LightPassOptions;
use arvo::reference::images::{Paths, caustic_mask, diffuse_mask, reference};
use arvo::render::{Silent, shoot};
use arvo::scene::{Overrides, load_with};
use arvo::{eye_pass, metrics};
use clap::Parser;
use std::path::PathBuf;
use std::time::Instant;

/// Caustic-pixel error against spp from one stored lightmap.
#[derive(Parser)]
struct Args {
    /// Scene files.
    #[arg(required = true)]
    scenes: Vec<PathBuf>,
    /// Image width (the height keeps the scene's aspect ratio).
    #[arg(long, default_value_t = 320)]
    width: u32,
    /// Photons of the adaptive lightmap.
    #[arg(long, default_value_t = 16_000_000)]
    photons: u64,
    /// Photons of the model reference per pixel.
    #[arg(long, default_value_t = 2000)]
    reference_per_pixel: u64,
    /// Eye samples per pixel to render at (comma-separated).
    #[arg(long, value_delimiter = ',', default_value = "1,4,16,64,256,1024")]
    spp: Vec<u32>,
    /// Timed renders per spp (the median is printed; errors are identical across repeats).
    #[arg(long, default_value_t = 1)]
    repeats: usize,
    /// Also print each spp's sampling error alone: caustic-pixel RMSE of two-pass against
    /// two-pass at the largest spp (same lightmap), and of forward-only against forward-only
    /// at the largest spp (direct light, shadows, edges: what footprints cannot remove).
    #[arg(long)]
    sampling: bool,
}

fn main() -> arvo::Result<()> {
    let args = Args::parse();
    let (extra, rule) = if args.sampling {
        (
            " two-pass sampling RMSE | forward-only sampling RMSE |",
            "---:|---:|",
        )
    } else {
        ("", "")
    };
    println!("| scene | spp | caustic RMSE | diffuse RMSE | eye pass (s) |{extra}");
    println!("|---|---:|---:|---:|---:|{rule}");
    for path in &args.scenes {
        let overrides = Overrides {
            width: Some(args.width),
            photons: Some(args.photons),
            adaptive: true,
            // the model reference holds the paths two-pass computes without indirect light
            no_indirect: true,
            ..Overrides::default()
        };
        let mut scene = load_with(path, &overrides)?;
        let (w, h) = (scene.settings.width as u64, scene.settings.height as u64);
        let photons = args.reference_per_pixel * w * h;
        let (model, _) = reference(
            &scene,
            None,
            "model",
            photons,
            Paths::Model,
            &|m| eprintln!("{m}"),
            &arvo::render::Silent,
        )?;
        let diffuse = diffuse_mask(&scene);
        let caustic = caustic_mask(&mut scene, &diffuse, &model);
        let opts = LightPassOptions {
            photons: args.photons,
            seed: scene.settings.seed,
            shard: (0, 1),
        };
        let (lighting, _) = shoot(&scene, &opts, &Silent)?;
        let irradiance = lighting.irradiance();
        let name = path.file_stem().unwrap_or_default().to_string_lossy();
        let render_at = |scene: &mut arvo::scene::Scene, spp: u32, lit: bool| {
            scene.settings.spp = spp;
            eye_pass::render(scene, lit.then_some(&irradiance), &|| {})
        };
        let most = args.spp.iter().copied().max().unwrap_or(1);
        let best = args.sampling.then(|| {
            (
                render_at(&mut scene, most, true),
                render_at(&mut scene, most, false),
            )
        });
        for &spp in &args.spp {
            scene.settings.spp = spp;
            let mut times = Vec::new();
            let mut image = None;
            for _ in 0..args.repeats.max(1) {
                let start = Instant::now();
                image = Some(eye_pass::render(&scene, Some(&irradiance), &|| {}));
                times.push(start.elapsed().as_secs_f64());
            }
            times.sort_by(f64::total_cmp);
            let image = image.expect("at least one render");
            let c = metrics::compare(&image, &model, Some(&caustic));
            let d = metrics::compare(&image, &model, Some(&diffuse));
            let sampling = best.as_ref().map_or(String::new(), |(two, forward)| {
                let f = render_at(&mut scene, spp, false);
                format!(
                    " {:.4} | {:.4} |",
                    metrics::compare(&image, two, Some(&caustic)).rmse,
                    metrics::compare(&f, forward, Some(&caustic)).rmse
                )
            });
            println!(
                "| {name} | {spp} | {:.4} | {:.4} | {:.2} |{sampling}",
                c.rmse,
                d.rmse,
                times[times.len() / 2]
            );
        }
    }
    Ok(())
}
