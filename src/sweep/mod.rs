//! Accuracy against speed: each method at growing budgets, timed (wall clock, whole render) and
//! measured on the diffuse-primary pixels and on the caustic pixels against two high-budget
//! light-tracing references: the truth (every path), and the model (only the paths two-pass
//! computes, L S* D E: light leaving the first diffuse vertex is not followed). The first shows
//! what a user gets; the second separates each estimator's convergence from model bias.

mod methods;
mod output;

pub use methods::Method;
pub use output::write;

use crate::error::Result;
use crate::image_io::Image;
use crate::metrics::{Metrics, compare};
use crate::reference::images::{Paths, caustic_mask, diffuse_mask, reference};
use crate::scene::Scene;
use serde::Serialize;
use std::time::Instant;

/// One timed render and its errors.
#[derive(Clone, Debug, Serialize)]
pub struct Run {
    /// Curve it belongs to, e.g. `two-pass (texel 7.10 mm)`.
    pub method: String,
    /// The same curve as data.
    #[serde(skip)]
    pub kind: Method,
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

/// Runs the sweep, the references' light tracing reported to `progress`. `scene_at(texel)`
/// loads the scene (with that texel size, or its own).
pub fn run(
    scene_at: &dyn Fn(Option<f32>) -> Result<Scene>,
    opts: &SweepOptions,
    log: &dyn Fn(&str),
    progress: &dyn crate::render::Progress,
) -> Result<Sweep> {
    let mut base = scene_at(None)?;
    let (w, h) = (base.settings.width, base.settings.height);
    let seed = base.settings.seed;
    let t = Instant::now();
    let (truth, how) = reference(
        &base,
        opts.reference.as_ref(),
        "reference",
        opts.reference_photons,
        Paths::All,
        log,
        progress,
    )?;
    let (model, _) = reference(
        &base,
        opts.model_reference.as_ref(),
        "model reference",
        opts.reference_photons,
        Paths::Model,
        log,
        progress,
    )?;
    let reference_seconds = t.elapsed().as_secs_f64();
    let diffuse = diffuse_mask(&base);
    let caustic = caustic_mask(&mut base, &diffuse, &model);
    let counts = (
        diffuse.iter().filter(|&&d| d).count(),
        caustic.iter().filter(|&&c| c).count(),
    );
    log(&format!(
        "{} diffuse pixels, {} caustic pixels",
        counts.0, counts.1
    ));
    // with indirect light two-pass computes every path: its model is the truth (the model
    // reference still picks the caustic pixels)
    if base.light.indirect {
        log("indirect light on: the model errors are taken against the truth");
    }
    let model_judge = if base.light.indirect { &truth } else { &model };
    let errors = |img: &Image, reference: &Image| Errors {
        diffuse: compare(img, reference, Some(&diffuse)),
        caustic: compare(img, reference, Some(&caustic)),
    };
    let mut runs = Vec::new();
    for (kind, mut scene) in plan(scene_at, base, opts, log)? {
        // a ladder of budgets growing 4x, stopped before a run would pass max_seconds
        let mut budget = kind.first_budget();
        for rung in 1.. {
            let t = Instant::now();
            let (img, lightmap_bytes) = kind.render(&mut scene, budget, seed)?;
            let run = Run {
                method: kind.name(),
                kind,
                budget,
                unit: kind.unit(),
                seconds: t.elapsed().as_secs_f64(),
                truth: errors(&img, &truth),
                model: errors(&img, model_judge),
                lightmap_bytes,
            };
            log(&run.summary());
            let next = run.seconds * 4.0;
            runs.push(run);
            if next > opts.max_seconds || rung >= 8 {
                break;
            }
            budget *= 4;
        }
    }
    Ok(finish(
        (w, h),
        how,
        reference_seconds,
        counts,
        runs,
        (truth, model, caustic),
    ))
}

/// The curves to sweep, each with its own scene: two-pass at twice, once and half the scene's
/// texel size (a size the texel budget coarsened onto one already planned is left out), with
/// wavefronts (adaptive texels), adaptive (on `base`, the scene as loaded) and the scene as
/// loaded under time budgets (`render --seconds`); then, unless two-pass only, forward-only,
/// light tracing and path tracing.
fn plan(
    scene_at: &dyn Fn(Option<f32>) -> Result<Scene>,
    mut base: Scene,
    opts: &SweepOptions,
    log: &dyn Fn(&str),
) -> Result<Vec<(Method, Scene)>> {
    let default_texel = base.layout.texel_size;
    let mut plan: Vec<(Method, Scene)> = Vec::new();
    for texel in [2.0 * default_texel, default_texel, 0.5 * default_texel] {
        let mut s = scene_at(Some(texel))?;
        s.light.adaptive = None;
        s.light.wavefront = crate::scene::Wavefront::Off;
        let size = s.layout.texel_size;
        let swept =
            |m: &Method| matches!(m, Method::FixedTexels(t) if (t - size).abs() <= 0.01 * size);
        if plan.iter().any(|(m, _)| swept(m)) {
            log(&format!(
                "texel {:.2} mm coarsened to {:.2} mm: swept already",
                texel * 1000.0,
                size * 1000.0
            ));
            continue;
        }
        plan.push((Method::FixedTexels(size), s));
    }
    let mut wavefront = scene_at(None)?;
    wavefront.light.adaptive = Some(opts.adaptive);
    plan.push((Method::Wavefront, wavefront));
    base.light.adaptive = Some(opts.adaptive);
    base.light.wavefront = crate::scene::Wavefront::Off;
    plan.push((Method::Adaptive, base));
    plan.push((Method::TimeBudget, scene_at(None)?));
    if !opts.two_pass_only {
        for m in [
            Method::ForwardOnly,
            Method::LightTracing,
            Method::PathTracing,
        ] {
            plan.push((m, scene_at(None)?));
        }
    }
    Ok(plan)
}

impl Run {
    /// One line on how the run went.
    fn summary(&self) -> String {
        format!(
            "{}: {} {} in {:.2} s; relMSE vs truth: diffuse {:.4}, caustic {:.4}; vs model: diffuse {:.4}, caustic {:.4}",
            self.method,
            self.budget,
            self.unit,
            self.seconds,
            self.truth.diffuse.relmse,
            self.truth.caustic.relmse,
            self.model.diffuse.relmse,
            self.model.caustic.relmse
        )
    }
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
        .filter(|a| a.kind == Method::Adaptive)
        .filter_map(|a| {
            let best = runs
                .iter()
                .filter(|f| matches!(f.kind, Method::FixedTexels(_)) && f.budget == a.budget)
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

/// The curves in first-appearance order.
fn curves(runs: &[Run]) -> Vec<Method> {
    let mut kinds: Vec<Method> = Vec::new();
    for r in runs {
        if !kinds.contains(&r.kind) {
            kinds.push(r.kind);
        }
    }
    kinds
}

/// The common target of error `err` (the best light tracing reached: the bar is to reach a
/// light tracer's error sooner) and each curve's time to it.
fn times_to_error(runs: &[Run], err: impl Fn(&Run) -> f64) -> (f64, Vec<TimeToError>) {
    let kinds = curves(runs);
    let best = |kind: Method| {
        runs.iter()
            .filter(|r| r.kind == kind)
            .map(&err)
            .fold(f64::INFINITY, f64::min)
    };
    let target = best(Method::LightTracing);
    if !target.is_finite() {
        return (f64::NAN, Vec::new());
    }
    let time = |kind: Method| -> Option<f64> {
        let pts: Vec<(f64, f64)> = runs
            .iter()
            .filter(|r| r.kind == kind)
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
    let lt = time(Method::LightTracing);
    let out = kinds
        .iter()
        .map(|&kind| {
            let seconds = time(kind);
            TimeToError {
                method: kind.name(),
                seconds,
                speedup_over_light_tracing: lt.zip(seconds).map(|(a, b)| a / b),
            }
        })
        .collect();
    (target, out)
}
