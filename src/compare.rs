//! Side-by-side comparison of forward-only, two-pass and a reference: the images, difference
//! heat maps with colour scales, metrics, and a self-contained HTML page with a wipe slider.

use crate::error::{Error, Result};
use crate::false_colour::{linear_colour, with_colour_bar};
use crate::image_io::{self, Image};
use crate::light_pass::LightPassOptions;
use crate::metrics::{Metrics, compare};
use crate::reference::images::{self, Paths};
use crate::scene::Scene;
use serde::Serialize;
use std::path::Path;
use std::time::Instant;

/// What to compare against.
pub struct CompareOptions {
    /// A reference image; None: light tracing with `reference_photons`.
    pub reference: Option<Image>,
    /// Photons of the light-tracing reference.
    pub reference_photons: u64,
}

/// Errors of one method against the reference.
#[derive(Clone, Copy, Debug, Serialize)]
pub struct MethodMetrics {
    /// Seconds the render took.
    pub seconds: f64,
    /// Over every pixel.
    pub all: Metrics,
    /// Over the diffuse-primary pixels (what the light tracer can see).
    pub diffuse: Metrics,
}

/// The three images and the numbers.
pub struct Comparison {
    /// Forward-only render.
    pub forward: Image,
    /// Two-pass render.
    pub twopass: Image,
    /// The reference.
    pub reference: Image,
    /// How the reference was made.
    pub reference_how: String,
    /// Forward-only against the reference.
    pub forward_metrics: MethodMetrics,
    /// Two-pass against the reference.
    pub twopass_metrics: MethodMetrics,
}

/// Renders forward-only and two-pass (the scene's photon budget), and the reference, each
/// stage reported to `progress`.
pub fn run(
    scene: &Scene,
    opts: &CompareOptions,
    log: &dyn Fn(&str),
    progress: &dyn crate::render::Progress,
) -> Result<Comparison> {
    let s = &scene.settings;
    let (reference, reference_how) = images::reference(
        scene,
        opts.reference.as_ref(),
        "reference",
        opts.reference_photons,
        Paths::All,
        log,
        progress,
    )?;
    let mask = images::diffuse_mask(scene);
    let judge = |img: &Image, seconds: f64| MethodMetrics {
        seconds,
        all: compare(img, &reference, None),
        diffuse: compare(img, &reference, Some(&mask)),
    };
    let t = Instant::now();
    progress.start(
        "forward-only",
        crate::tiles::tile_count(s.width, s.height),
        "tiles",
    );
    let forward = crate::eye_pass::render(scene, None, &|| progress.step());
    progress.finish();
    let forward_metrics = judge(&forward, t.elapsed().as_secs_f64());
    log("forward-only done");
    let t = Instant::now();
    let opts = LightPassOptions {
        photons: scene.light.photons,
        seed: s.seed,
        shard: (0, 1),
    };
    let twopass = crate::render::two_pass(scene, &opts, progress)?.image;
    let twopass_metrics = judge(&twopass, t.elapsed().as_secs_f64());
    log("two-pass done");
    Ok(Comparison {
        forward,
        twopass,
        reference,
        reference_how,
        forward_metrics,
        twopass_metrics,
    })
}

/// Mean over channels of |a - b| per pixel, and of |a - b| / (b + 0.1 x mean b).
fn differences(a: &Image, b: &Image) -> (Vec<f32>, Vec<f32>) {
    let mean =
        b.pixels.iter().map(|p| p.element_sum() / 3.0).sum::<f32>() / b.pixels.len().max(1) as f32;
    a.pixels
        .iter()
        .zip(&b.pixels)
        .map(|(p, q)| {
            let d = (*p - *q).abs().element_sum() / 3.0;
            (
                d,
                d / (q.element_sum() / 3.0 + 0.1 * mean).max(f32::MIN_POSITIVE),
            )
        })
        .unzip()
}

/// A heat map of `values` on a linear scale to `max`, with its colour bar.
fn heat_map(w: u32, h: u32, values: &[f32], max: f32) -> image::RgbImage {
    let img = image::RgbImage::from_fn(w, h, |x, y| {
        image::Rgb(linear_colour(values[(y * w + x) as usize], max))
    });
    with_colour_bar(&img, "0", &format!("{max:.2e}"))
}

/// The 99.5th percentile of `v` (a robust top of the colour scale).
fn percentile(v: &[f32]) -> f32 {
    let mut s: Vec<f32> = v.iter().copied().filter(|x| x.is_finite()).collect();
    s.sort_by(f32::total_cmp);
    s.get((s.len() as f32 * 0.995) as usize)
        .copied()
        .unwrap_or(0.0)
        .max(f32::MIN_POSITIVE)
}

fn save_png(img: &image::RgbImage, path: &Path) -> Result<()> {
    image_io::write_atomically(path, |tmp| {
        img.save_with_format(tmp, image::ImageFormat::Png)
            .map_err(|e| Error::Encode {
                path: path.to_path_buf(),
                message: e.to_string(),
            })
    })
}

/// Writes the images (EXR and PNG with `exposure`), heat maps, `metrics.json` and a
/// self-contained `index.html` into `dir`.
pub fn write(c: &Comparison, dir: &Path, title: &str, exposure: f32) -> Result<()> {
    std::fs::create_dir_all(dir).map_err(|e| Error::io(dir, e))?;
    let (w, h) = (c.reference.width, c.reference.height);
    let mut pngs: Vec<(&str, String)> = Vec::new();
    for (name, img) in [
        ("forward", &c.forward),
        ("twopass", &c.twopass),
        ("reference", &c.reference),
    ] {
        image_io::write(img, &dir.join(format!("{name}.exr")), exposure)?;
        image_io::write(img, &dir.join(format!("{name}.png")), exposure)?;
        pngs.push((name, format!("{name}.png")));
    }
    let (abs_f, rel_f) = differences(&c.forward, &c.reference);
    let (abs_t, rel_t) = differences(&c.twopass, &c.reference);
    let abs_max = percentile(&abs_f).max(percentile(&abs_t));
    for (name, values, max) in [
        ("diff_abs_forward", &abs_f, abs_max),
        ("diff_abs_twopass", &abs_t, abs_max),
        ("diff_rel_forward", &rel_f, 1.0),
        ("diff_rel_twopass", &rel_t, 1.0),
    ] {
        save_png(
            &heat_map(w, h, values, max),
            &dir.join(format!("{name}.png")),
        )?;
    }
    let metrics = serde_json::json!({
        "scene": title,
        "width": w,
        "height": h,
        "reference": c.reference_how,
        "forward_only": c.forward_metrics,
        "two_pass": c.twopass_metrics,
    });
    let json = serde_json::to_string_pretty(&metrics).map_err(|e| Error::Input(e.to_string()))?;
    let json_path = dir.join("metrics.json");
    image_io::write_atomically(&json_path, |tmp| {
        std::fs::write(tmp, &json).map_err(|e| Error::io(&json_path, e))
    })?;
    let html = page(dir, title, c)?;
    let html_path = dir.join("index.html");
    image_io::write_atomically(&html_path, |tmp| {
        std::fs::write(tmp, html).map_err(|e| Error::io(&html_path, e))
    })
}

fn row(name: &str, m: &MethodMetrics) -> String {
    format!(
        "<tr><td>{name}</td><td>{:.2}</td><td>{:.4e}</td><td>{:.4e}</td><td>{:.4}</td><td>{:.4e}</td><td>{:.4e}</td><td>{:.4}</td></tr>",
        m.seconds,
        m.all.rmse,
        m.all.relmse,
        m.all.mean_ratio,
        m.diffuse.rmse,
        m.diffuse.relmse,
        m.diffuse.mean_ratio
    )
}

fn page(dir: &Path, title: &str, c: &Comparison) -> Result<String> {
    let uri = |n: &str| image_io::png_data_uri(&dir.join(n));
    let figure = |n: &str, caption: &str| -> Result<String> {
        Ok(format!(
            "<figure><img src=\"{}\" alt=\"{caption}\"><figcaption>{caption}</figcaption></figure>",
            uri(n)?
        ))
    };
    let gallery = [
        figure("forward.png", "forward-only")?,
        figure("twopass.png", "two-pass")?,
        figure("reference.png", &format!("reference ({})", c.reference_how))?,
        figure("diff_abs_forward.png", "|forward-only - reference|")?,
        figure("diff_abs_twopass.png", "|two-pass - reference|")?,
        figure("diff_rel_forward.png", "relative difference, forward-only")?,
        figure("diff_rel_twopass.png", "relative difference, two-pass")?,
    ]
    .join("\n");
    Ok(format!(
        r#"<!DOCTYPE html>
<html lang="en"><head><meta charset="utf-8"><title>arvo compare: {title}</title>
<style>
body {{ font-family: sans-serif; background: #1b1b1b; color: #ddd; margin: 1.5em; }}
table {{ border-collapse: collapse; margin: 1em 0; }} td, th {{ border: 1px solid #555; padding: 0.3em 0.6em; text-align: right; }}
#wipe {{ position: relative; display: inline-block; line-height: 0; }}
#wipe img {{ display: block; image-rendering: pixelated; width: {dw}px; }}
#top {{ position: absolute; left: 0; top: 0; }}
#gallery {{ display: flex; flex-wrap: wrap; gap: 1em; }} figure {{ margin: 0; }} figure img {{ width: 360px; }}
</style></head>
<body data-loaded="0">
<h1>{title}: forward-only, two-pass and reference</h1>
<p>Reference: {how}. Pixels hold radiance (W sr<sup>-1</sup> m<sup>-2</sup>); PNGs are tone-mapped.
"Diffuse" rows compare only pixels whose primary hit is diffuse (what light tracing converges on).</p>
<table><tr><th>method</th><th>seconds</th><th>RMSE</th><th>relMSE</th><th>mean ratio</th><th>RMSE (diffuse)</th><th>relMSE (diffuse)</th><th>mean ratio (diffuse)</th></tr>
{rf}
{rt}
</table>
<p><label>left of the line: <select id="method"><option value="twopass">two-pass</option><option value="forward">forward-only</option></select></label>
&nbsp; right: reference &nbsp; <input id="slider" type="range" min="0" max="100" value="50" aria-label="wipe position"> <span id="pos">50%</span></p>
<div id="wipe"><img id="base" src="{ref_uri}" alt="reference"><img id="top" src="{tp_uri}" alt="method"></div>
<div id="gallery">
{gallery}
</div>
<script>
const sources = {{ twopass: "{tp_uri}", forward: "{fw_uri}" }};
const slider = document.getElementById("slider"), top_ = document.getElementById("top");
function wipe() {{
  const v = Number(slider.value);
  top_.style.clipPath = "inset(0% " + (100 - v) + "% 0% 0%)";
  document.getElementById("pos").textContent = v + "%";
}}
slider.addEventListener("input", wipe);
document.getElementById("method").addEventListener("change", e => {{ top_.src = sources[e.target.value]; }});
// #wipe=NN&method=forward sets the controls through their own events (used by the tests)
const params = new URLSearchParams(location.hash.slice(1));
if (params.has("method")) {{ const m = document.getElementById("method"); m.value = params.get("method"); m.dispatchEvent(new Event("change")); }}
if (params.has("wipe")) {{ slider.value = params.get("wipe"); slider.dispatchEvent(new Event("input")); }} else {{ wipe(); }}
window.addEventListener("load", () => {{
  const imgs = Array.from(document.images);
  document.body.dataset.loaded = imgs.filter(i => i.complete && i.naturalWidth > 0).length + "/" + imgs.length;
}});
</script>
</body></html>
"#,
        dw = c.reference.width.max(640),
        how = c.reference_how,
        rf = row("forward-only", &c.forward_metrics),
        rt = row("two-pass", &c.twopass_metrics),
        ref_uri = uri("reference.png")?,
        tp_uri = uri("twopass.png")?,
        fw_uri = uri("forward.png")?,
    ))
}
