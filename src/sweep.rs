//! Accuracy against speed: each method at growing budgets, timed (wall clock, whole render) and
//! measured on the diffuse-primary pixels and on the caustic pixels against two high-budget
//! light-tracing references: the truth (every path), and the model (only the paths two-pass
//! computes, L S* D E: light leaving the first diffuse vertex is not followed). The first shows
//! what a user gets; the second separates each estimator's convergence from model bias.

use crate::aov::{self, HitKind};
use crate::error::{Error, Result};
use crate::image_io::Image;
use crate::light_pass::LightPassOptions;
use crate::metrics::{Metrics, compare};
use crate::reference::{light_trace, path_trace};
use crate::scene::Scene;
use serde::Serialize;
use std::path::Path;
use std::time::Instant;

/// One timed render and its errors.
#[derive(Clone, Debug, Serialize)]
pub struct Run {
    /// Curve it belongs to, e.g. `two-pass (texel 7.10 mm)`.
    pub method: String,
    /// Its budget (photons or samples per pixel).
    pub budget: u64,
    /// What the budget counts.
    pub unit: &'static str,
    /// Wall-clock seconds of the whole render (light pass included).
    pub seconds: f64,
    /// Errors against the truth.
    pub truth: Errors,
    /// Errors against the model reference.
    pub model: Errors,
    /// Lightmap memory (bytes), two-pass only.
    pub lightmap_bytes: usize,
}

/// Errors of one image against one reference.
#[derive(Clone, Copy, Debug, Serialize)]
pub struct Errors {
    /// On the diffuse-primary pixels.
    pub diffuse: Metrics,
    /// On the caustic pixels.
    pub caustic: Metrics,
}

/// The time a method needs to reach a common error.
#[derive(Clone, Debug, Serialize)]
pub struct TimeToError {
    /// The method's curve.
    pub method: String,
    /// Seconds to reach the target (log-log interpolation between runs), if it did.
    pub seconds: Option<f64>,
    /// Light tracing's seconds over this method's.
    pub speedup_over_light_tracing: Option<f64>,
}

/// A whole sweep.
#[derive(Clone, Debug, Serialize)]
pub struct Sweep {
    /// Image size.
    pub width: u32,
    /// Image size.
    pub height: u32,
    /// How the reference was made.
    pub reference: String,
    /// Seconds the reference took (0 when given).
    pub reference_seconds: f64,
    /// Diffuse-primary pixels and, of those, caustic pixels.
    pub pixels: (usize, usize),
    /// Every run.
    pub runs: Vec<Run>,
    /// Common target against the truth on diffuse pixels: the best relative MSE light tracing
    /// reached.
    pub target_relmse: f64,
    /// Time of each curve to reach it.
    pub time_to_error: Vec<TimeToError>,
    /// Common target against the model on caustic pixels (light tracing's best).
    pub caustic_target_relmse: f64,
    /// Time of each curve to reach it.
    pub caustic_time_to_error: Vec<TimeToError>,
    /// Adaptive against the best fixed texels at each photon count.
    pub adaptive_vs_fixed: Vec<AdaptiveVsFixed>,
    /// The truth it measured against (written as `truth.exr`, for reuse with --reference).
    #[serde(skip_serializing)]
    pub truth: Image,
    /// The model reference (written as `model.exr`, for --model-reference).
    #[serde(skip_serializing)]
    pub model: Image,
    /// The caustic pixels (written as `mask_caustic.png`, for `arvo diff --mask`).
    #[serde(skip_serializing)]
    pub caustic: Vec<bool>,
}

/// Adaptive lightmaps against the fixed resolution with the least caustic error at one
/// photon count (errors against the model on caustic pixels).
#[derive(Clone, Debug, Serialize)]
pub struct AdaptiveVsFixed {
    /// Photons of both runs.
    pub photons: u64,
    /// The best fixed curve there.
    pub best_fixed: String,
    /// Its relative MSE.
    pub fixed_relmse: f64,
    /// Its lightmap bytes.
    pub fixed_bytes: usize,
    /// Adaptive's relative MSE.
    pub adaptive_relmse: f64,
    /// Adaptive's lightmap bytes (texels and trees).
    pub adaptive_bytes: usize,
    /// Adaptive's error over the best fixed one's.
    pub error_ratio: f64,
    /// Adaptive's memory over the best fixed one's.
    pub memory_ratio: f64,
}

/// Name of the adaptive two-pass curve.
pub const ADAPTIVE: &str = "two-pass (adaptive)";

/// Knobs of a sweep.
pub struct SweepOptions {
    /// No ladder goes on once a run would take longer than this (s).
    pub max_seconds: f64,
    /// The truth; None: light tracing with `reference_photons`.
    pub reference: Option<Image>,
    /// The model reference; None: light tracing with `reference_photons`, first diffuse
    /// vertex only.
    pub model_reference: Option<Image>,
    /// Photons of the light-tracing reference.
    pub reference_photons: u64,
    /// Refinement of the adaptive curve.
    pub adaptive: crate::lightmap::adaptive::Adaptive,
    /// Only the two-pass curves (fixed and adaptive texels): no forward-only, light tracing
    /// or path tracing.
    pub two_pass_only: bool,
}

/// Runs the sweep. `scene_at(texel)` loads the scene (with that texel size, or its own).
pub fn run(
    scene_at: &dyn Fn(Option<f32>) -> Result<Scene>,
    opts: &SweepOptions,
    log: &dyn Fn(&str),
) -> Result<Sweep> {
    let base = scene_at(None)?;
    let (w, h) = (base.settings.width, base.settings.height);
    let seed = base.settings.seed;
    let no = &|| {};
    let t = Instant::now();
    let given = |img: &Option<Image>, what: &str| -> Result<Option<Image>> {
        match img {
            Some(i) if (i.width, i.height) != (w, h) => Err(Error::Input(format!(
                "{what} is {}x{}, the sweep renders {w}x{h}",
                i.width, i.height
            ))),
            i => Ok(i.clone()),
        }
    };
    let (truth, model) = (
        given(&opts.reference, "reference")?,
        given(&opts.model_reference, "model reference")?,
    );
    let how = match truth {
        Some(_) => "given".to_string(),
        None => format!("light tracing, {} photons", opts.reference_photons),
    };
    let truth = truth.unwrap_or_else(|| {
        log(&format!(
            "truth: light tracing {} photons",
            opts.reference_photons
        ));
        light_trace(&base, opts.reference_photons, seed ^ 0x5eed, u32::MAX, no)
    });
    let model = model.unwrap_or_else(|| {
        log(&format!(
            "model: light tracing {} photons, first diffuse vertex only",
            opts.reference_photons
        ));
        light_trace(&base, opts.reference_photons, seed ^ 0x5eed, 1, no)
    });
    let reference_seconds = t.elapsed().as_secs_f64();
    let diffuse: Vec<bool> = aov::render(&base)
        .kind
        .iter()
        .map(|k| *k == HitKind::Diffuse)
        .collect();
    // caustic pixels: diffuse pixels where the model holds clearly more than forward-only sees
    let mut fwd_scene = scene_at(None)?;
    fwd_scene.settings.spp = 64;
    let forward = crate::eye_pass::render(&fwd_scene, None, no);
    let caustic: Vec<bool> = (0..diffuse.len())
        .map(|i| {
            diffuse[i]
                && model.pixels[i].max_element() > 1.5 * forward.pixels[i].max_element() + 1e-6
        })
        .collect();
    let counts = (
        diffuse.iter().filter(|&&d| d).count(),
        caustic.iter().filter(|&&c| c).count(),
    );
    log(&format!(
        "{} diffuse pixels, {} caustic pixels",
        counts.0, counts.1
    ));
    let errors = |img: &Image, reference: &Image| Errors {
        diffuse: compare(img, reference, Some(&diffuse)),
        caustic: compare(img, reference, Some(&caustic)),
    };

    let mut runs = Vec::new();
    let measure = |method: String,
                   budget: u64,
                   unit: &'static str,
                   seconds: f64,
                   img: &Image,
                   bytes: usize| {
        let run = Run {
            method,
            budget,
            unit,
            seconds,
            truth: errors(img, &truth),
            model: errors(img, &model),
            lightmap_bytes: bytes,
        };
        log(&format!(
            "{}: {} {} in {:.2} s; relMSE vs truth: diffuse {:.4}, caustic {:.4}; vs model: diffuse {:.4}, caustic {:.4}",
            run.method,
            run.budget,
            run.unit,
            run.seconds,
            run.truth.diffuse.relmse,
            run.truth.caustic.relmse,
            run.model.diffuse.relmse,
            run.model.caustic.relmse
        ));
        run
    };
    // a ladder of budgets growing 4x, stopped before a run would pass max_seconds
    let ladder =
        |first: u64, mut render: Box<dyn FnMut(u64) -> Result<Run> + '_>| -> Result<Vec<Run>> {
            let mut out: Vec<Run> = Vec::new();
            let mut budget = first;
            loop {
                let r = render(budget)?;
                let next = r.seconds * 4.0;
                out.push(r);
                if next > opts.max_seconds || out.len() >= 8 {
                    return Ok(out);
                }
                budget *= 4;
            }
        };
    let default_texel = base.layout.texel_size;
    let two_pass = |s: &Scene, name: String, photons: u64| -> Result<Run> {
        let t = Instant::now();
        let opts = LightPassOptions {
            photons,
            seed,
            shard: (0, 1),
        };
        let r = crate::render::two_pass(s, &opts, &crate::render::Silent)?;
        let layout = &r.lighting.as_ref().expect("two-pass lighting").layout;
        Ok(measure(
            name,
            photons,
            "photons",
            t.elapsed().as_secs_f64(),
            &r.image,
            crate::lightmap::adaptive::bytes(layout),
        ))
    };
    let mut sizes: Vec<f32> = Vec::new();
    for texel in [2.0 * default_texel, default_texel, 0.5 * default_texel] {
        let mut s = scene_at(Some(texel))?;
        s.light.adaptive = None;
        // a size the texel budget coarsened to (within 1 % of) one already swept is not swept
        // twice
        let size = s.layout.texel_size;
        if sizes.iter().any(|&s| (s - size).abs() <= 0.01 * size) {
            log(&format!(
                "texel {:.2} mm coarsened to {:.2} mm: swept already",
                texel * 1000.0,
                size * 1000.0
            ));
            continue;
        }
        sizes.push(size);
        let name = format!("two-pass (texel {:.2} mm)", size * 1000.0);
        runs.extend(ladder(
            10_000,
            Box::new(|photons| two_pass(&s, name.clone(), photons)),
        )?);
    }
    let mut adaptive = scene_at(None)?;
    adaptive.light.adaptive = Some(opts.adaptive);
    runs.extend(ladder(
        10_000,
        Box::new(|photons| two_pass(&adaptive, ADAPTIVE.into(), photons)),
    )?);
    if opts.two_pass_only {
        return Ok(finish(
            (w, h),
            how,
            reference_seconds,
            counts,
            runs,
            (truth, model, caustic),
        ));
    }
    let mut fs = scene_at(None)?;
    runs.extend(ladder(
        1,
        Box::new(|spp| {
            fs.settings.spp = spp as u32;
            let t = Instant::now();
            let img = crate::eye_pass::render(&fs, None, no);
            Ok(measure(
                "forward-only".into(),
                spp,
                "spp",
                t.elapsed().as_secs_f64(),
                &img,
                0,
            ))
        }),
    )?);
    runs.extend(ladder(
        100_000,
        Box::new(|photons| {
            let t = Instant::now();
            let img = light_trace(&base, photons, seed, u32::MAX, no);
            Ok(measure(
                "light tracing".into(),
                photons,
                "photons",
                t.elapsed().as_secs_f64(),
                &img,
                0,
            ))
        }),
    )?);
    runs.extend(ladder(
        1,
        Box::new(|spp| {
            let t = Instant::now();
            let img = path_trace(&base, spp as u32, seed, no);
            Ok(measure(
                "path tracing".into(),
                spp,
                "spp",
                t.elapsed().as_secs_f64(),
                &img,
                0,
            ))
        }),
    )?);
    Ok(finish(
        (w, h),
        how,
        reference_seconds,
        counts,
        runs,
        (truth, model, caustic),
    ))
}

/// The sweep of `runs`, with its times to error and adaptive-against-fixed rows.
fn finish(
    (width, height): (u32, u32),
    reference: String,
    reference_seconds: f64,
    pixels: (usize, usize),
    runs: Vec<Run>,
    (truth, model, caustic): (Image, Image, Vec<bool>),
) -> Sweep {
    let (target_relmse, time_to_error) = times_to_error(&runs, |r| r.truth.diffuse.relmse);
    let (caustic_target_relmse, caustic_time_to_error) =
        times_to_error(&runs, |r| r.model.caustic.relmse);
    let adaptive_vs_fixed = runs
        .iter()
        .filter(|a| a.method == ADAPTIVE)
        .filter_map(|a| {
            let best = runs
                .iter()
                .filter(|f| f.method.starts_with("two-pass (texel") && f.budget == a.budget)
                .min_by(|x, y| x.model.caustic.relmse.total_cmp(&y.model.caustic.relmse))?;
            Some(AdaptiveVsFixed {
                photons: a.budget,
                best_fixed: best.method.clone(),
                fixed_relmse: best.model.caustic.relmse,
                fixed_bytes: best.lightmap_bytes,
                adaptive_relmse: a.model.caustic.relmse,
                adaptive_bytes: a.lightmap_bytes,
                error_ratio: a.model.caustic.relmse / best.model.caustic.relmse,
                memory_ratio: a.lightmap_bytes as f64 / best.lightmap_bytes as f64,
            })
        })
        .collect();
    Sweep {
        width,
        height,
        reference,
        reference_seconds,
        pixels,
        runs,
        target_relmse,
        time_to_error,
        caustic_target_relmse,
        caustic_time_to_error,
        adaptive_vs_fixed,
        truth,
        model,
        caustic,
    }
}

/// Curve names in first-appearance order.
fn curves(runs: &[Run]) -> Vec<String> {
    let mut names: Vec<String> = Vec::new();
    for r in runs {
        if !names.contains(&r.method) {
            names.push(r.method.clone());
        }
    }
    names
}

/// The common target of error `err` (the best light tracing reached: the bar is to reach a
/// light tracer's error sooner) and each curve's time to it.
fn times_to_error(runs: &[Run], err: impl Fn(&Run) -> f64) -> (f64, Vec<TimeToError>) {
    let names = curves(runs);
    let best = |name: &str| {
        runs.iter()
            .filter(|r| r.method == name)
            .map(&err)
            .fold(f64::INFINITY, f64::min)
    };
    let target = best("light tracing");
    if !target.is_finite() {
        return (f64::NAN, Vec::new());
    }
    let time = |name: &str| -> Option<f64> {
        let pts: Vec<(f64, f64)> = runs
            .iter()
            .filter(|r| r.method == name)
            .map(|r| (r.seconds, err(r)))
            .collect();
        let k = pts.iter().position(|p| p.1 <= target)?;
        if k == 0 {
            return Some(pts[0].0);
        }
        let ((t0, e0), (t1, e1)) = (pts[k - 1], pts[k]);
        let f = (e0.ln() - target.ln()) / (e0.ln() - e1.ln()).max(1e-12);
        Some((t0.ln() + f * (t1.ln() - t0.ln())).exp())
    };
    let lt = time("light tracing");
    let out = names
        .iter()
        .map(|n| {
            let seconds = time(n);
            TimeToError {
                method: n.clone(),
                seconds,
                speedup_over_light_tracing: lt.zip(seconds).map(|(a, b)| a / b),
            }
        })
        .collect();
    (target, out)
}

/// Writes `sweep.csv`, `sweep.json`, `chart.svg` and `chart.png` (relative MSE against the
/// truth on diffuse pixels, against time) and `chart_caustic.*` (against the model on caustic
/// pixels) into `dir`.
pub fn write(sweep: &Sweep, dir: &Path, title: &str) -> Result<()> {
    std::fs::create_dir_all(dir).map_err(|e| Error::io(dir, e))?;
    crate::image_io::write(&sweep.truth, &dir.join("truth.exr"), 0.0)?;
    crate::image_io::write(&sweep.model, &dir.join("model.exr"), 0.0)?;
    crate::aov::write_mask(&sweep.caustic, sweep.width, &dir.join("mask_caustic.png"))?;
    let mut csv = String::from("method,budget,unit,seconds,lightmap_bytes");
    for reference in ["truth", "model"] {
        for region in ["diffuse", "caustic"] {
            for m in ["rmse", "relmse", "mean_ratio"] {
                csv += &format!(",{reference}_{region}_{m}");
            }
        }
    }
    csv.push('\n');
    for r in &sweep.runs {
        csv += &format!(
            "{},{},{},{:.4},{}",
            r.method, r.budget, r.unit, r.seconds, r.lightmap_bytes
        );
        for e in [&r.truth, &r.model] {
            for m in [&e.diffuse, &e.caustic] {
                csv += &format!(",{:.6e},{:.6e},{:.5}", m.rmse, m.relmse, m.mean_ratio);
            }
        }
        csv.push('\n');
    }
    let csv_path = dir.join("sweep.csv");
    crate::image_io::write_atomically(&csv_path, |tmp| {
        std::fs::write(tmp, &csv).map_err(|e| Error::io(&csv_path, e))
    })?;
    let json = serde_json::to_string_pretty(sweep).map_err(|e| Error::Input(e.to_string()))?;
    let json_path = dir.join("sweep.json");
    crate::image_io::write_atomically(&json_path, |tmp| {
        std::fs::write(tmp, &json).map_err(|e| Error::io(&json_path, e))
    })?;
    type Pick = fn(&Run) -> (f64, f64);
    let charts: [(&str, &str, &str, &str, Pick); 4] = [
        (
            "chart",
            "error on diffuse pixels vs the truth",
            "wall-clock seconds (whole render)",
            "relative MSE",
            |r| (r.seconds, r.truth.diffuse.relmse),
        ),
        (
            "chart_caustic",
            "error on caustic pixels vs the model",
            "wall-clock seconds (whole render)",
            "relative MSE",
            |r| (r.seconds, r.model.caustic.relmse),
        ),
        (
            "chart_photons",
            "two-pass error on caustic pixels vs the model",
            "photons",
            "relative MSE",
            |r| (r.budget as f64, r.model.caustic.relmse),
        ),
        (
            "chart_memory",
            "two-pass lightmap memory",
            "photons",
            "lightmap MB",
            |r| (r.budget as f64, r.lightmap_bytes as f64 / (1 << 20) as f64),
        ),
    ];
    for (stem, what, x, y, pick) in charts {
        let two_pass_only = stem == "chart_photons" || stem == "chart_memory";
        let curves: Vec<crate::chart::Curve> = curves(&sweep.runs)
            .into_iter()
            .filter(|name| !two_pass_only || name.starts_with("two-pass"))
            .map(|name| crate::chart::Curve {
                points: sweep
                    .runs
                    .iter()
                    .filter(|r| r.method == name)
                    .map(pick)
                    .collect(),
                name,
            })
            .collect();
        crate::chart::write(dir, stem, &format!("{title}: {what}"), x, y, &curves)?;
    }
    Ok(())
}
