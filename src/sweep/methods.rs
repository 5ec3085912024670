//! The methods a sweep times, as data: each knows its curve's name, its first budget and
//! unit, and how to render at a budget.

use crate::error::Result;
use crate::image_io::Image;
use crate::light_pass::LightPassOptions;
use crate::reference::{light_trace, path_trace};
use crate::render::{Silent, two_pass};
use crate::scene::{Scene, Wavefront};

/// One curve of a sweep.
#[derive(Clone, Copy, Debug, PartialEq)]
pub enum Method {
    /// Two-pass with fixed texels of this size (m, as the scene got it).
    FixedTexels(f32),
    /// Two-pass with adaptive texels.
    Adaptive,
    /// Two-pass with caustic wavefronts into adaptive texels; the budget is the vertex
    /// budget, and the indirect light and the lights wavefronts do not cover get 4 photons
    /// per vertex.
    Wavefront,
    /// Two-pass as `render --seconds` makes it: the budget is the wall time in milliseconds,
    /// split between the passes by the time-budget probes (`budget::choose`).
    TimeBudget,
    /// Plain raytracing: no lightmap.
    ForwardOnly,
    /// Light tracing (the reference integrator whose error is the common target).
    LightTracing,
    /// Path tracing with next-event estimation.
    PathTracing,
}

impl Method {
    /// The curve's name, e.g. `two-pass (texel 7.10 mm)`.
    pub fn name(&self) -> String {
        match self {
            Method::FixedTexels(size) => format!("two-pass (texel {:.2} mm)", size * 1000.0),
            Method::Adaptive => "two-pass (adaptive)".into(),
            Method::Wavefront => "two-pass (wavefront)".into(),
            Method::TimeBudget => "two-pass (--seconds)".into(),
            Method::ForwardOnly => "forward-only".into(),
            Method::LightTracing => "light tracing".into(),
            Method::PathTracing => "path tracing".into(),
        }
    }

    /// True for the curves whose budget counts photons or vertices of a light pass (the
    /// photon and memory charts' x axis).
    pub fn counts_light(&self) -> bool {
        matches!(
            self,
            Method::FixedTexels(_) | Method::Adaptive | Method::Wavefront
        )
    }

    /// The budget of the curve's first run.
    pub fn first_budget(&self) -> u64 {
        match self {
            Method::FixedTexels(_) | Method::Adaptive => 10_000,
            Method::Wavefront => 4096,
            Method::TimeBudget => 250,
            Method::LightTracing => 100_000,
            Method::ForwardOnly | Method::PathTracing => 1,
        }
    }

    /// What the budget counts.
    pub fn unit(&self) -> &'static str {
        match self {
            Method::ForwardOnly | Method::PathTracing => "spp",
            Method::Wavefront => "vertices",
            Method::TimeBudget => "ms",
            _ => "photons",
        }
    }

    /// The image at `budget` from `seed`, and its lightmap's bytes (0 without one). `scene` is
    /// the method's own (its texels set up for it); forward-only sets its spp.
    pub fn render(&self, scene: &mut Scene, budget: u64, seed: u64) -> Result<(Image, usize)> {
        let none = &|| {};
        // the two-pass image of `photons` and its lightmap's bytes
        let two_pass_of = |scene: &Scene, photons: u64| -> Result<(Image, usize)> {
            let opts = LightPassOptions {
                photons,
                seed,
                shard: (0, 1),
            };
            let r = two_pass(scene, &opts, &Silent)?;
            let layout = &r.lighting.as_ref().expect("two-pass lighting").layout;
            Ok((r.image, crate::lightmap::adaptive::bytes(layout)))
        };
        Ok(match self {
            Method::FixedTexels(_) | Method::Adaptive => two_pass_of(scene, budget)?,
            Method::Wavefront => {
                scene.light.wavefront = Wavefront::On;
                scene.light.wavefront_vertices = Some(budget);
                two_pass_of(scene, 4 * budget)?
            }
            Method::TimeBudget => {
                let start = std::time::Instant::now();
                // the choice is this budget's own: the next starts from the scene as it was
                let (settings, light) = (scene.settings, scene.light);
                let seconds = budget as f64 / 1000.0;
                let choice = crate::budget::choose(scene, true, (None, None), seconds, start)?;
                choice.apply(scene);
                let r = two_pass_of(scene, choice.photons);
                (scene.settings, scene.light) = (settings, light);
                r?
            }
            Method::ForwardOnly => {
                scene.settings.spp = budget as u32;
                (crate::eye_pass::render(scene, None, none), 0)
            }
            Method::LightTracing => (light_trace(scene, budget, seed, u32::MAX, none), 0),
            Method::PathTracing => (path_trace(scene, budget as u32, seed, none), 0),
        })
    }
}
