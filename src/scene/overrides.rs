//! Command-line overrides of a scene file's settings, applied when the scene is loaded and then
//! validated once, so every command means the same by the same flag.

use super::{DEFAULT_BUDGET_MB, DEFAULT_NOISE_TARGET, Scene, Wavefront, build};
use crate::error::{Error, Result};
use crate::lightmap::adaptive::{Adaptive, coarsest_bytes};
use std::path::Path;

/// Values that replace the scene file's (None or false: keep the file's).
#[derive(Clone, Debug, Default, PartialEq)]
pub struct Overrides {
    /// Image width (alone, the height follows the scene's aspect ratio).
    pub width: Option<u32>,
    /// Image height (alone, the width follows the scene's aspect ratio).
    pub height: Option<u32>,
    /// Samples per pixel.
    pub spp: Option<u32>,
    /// Shadow rays per area light and pixel, at least.
    pub light_samples: Option<u32>,
    /// Seed of both passes.
    pub seed: Option<u64>,
    /// PNG exposure (stops).
    pub exposure: Option<f32>,
    /// Photons of the light pass.
    pub photons: Option<u64>,
    /// Lightmap texel size (m); it changes the layout and so the scene hash.
    pub texel_size: Option<f32>,
    /// Adaptive lightmaps even where the scene asks for fixed texels.
    pub adaptive: bool,
    /// Adaptive lightmap budget (MB); implies `adaptive`.
    pub lightmap_budget: Option<f64>,
    /// Adaptive noise target; implies `adaptive`.
    pub noise_target: Option<f64>,
    /// Fixed texels even where the scene asks for adaptive ones.
    pub fixed_texels: bool,
    /// No indirect light even where the scene asks for it (its texels are not even built).
    pub no_indirect: bool,
    /// Caustic wavefronts on or off, whatever the scene asks.
    pub wavefront: Option<bool>,
    /// Wavefront vertex budget; implies wavefronts on.
    pub wavefront_vertices: Option<u64>,
}

impl Overrides {
    /// These overrides, with `other`'s lightmap ones (adaptive texels, budget, noise target,
    /// fixed texels, indirect light, wavefronts) in place of these.
    pub fn with(self, other: Overrides) -> Overrides {
        Overrides {
            adaptive: other.adaptive,
            lightmap_budget: other.lightmap_budget,
            noise_target: other.noise_target,
            fixed_texels: other.fixed_texels,
            no_indirect: other.no_indirect,
            wavefront: other.wavefront,
            wavefront_vertices: other.wavefront_vertices,
            ..self
        }
    }

    /// Applies the overrides (all but the texel size, which the layout is built with) to `scene`.
    fn apply(&self, scene: &mut Scene) {
        let s = &mut scene.settings;
        let aspect = s.height as f64 / s.width as f64;
        match (self.width, self.height) {
            (Some(w), Some(h)) => (s.width, s.height) = (w, h),
            (Some(w), None) => {
                (s.width, s.height) = (w, ((w as f64 * aspect).round() as u32).max(1))
            }
            (None, Some(h)) => {
                (s.width, s.height) = (((h as f64 / aspect).round() as u32).max(1), h)
            }
            (None, None) => {}
        }
        s.spp = self.spp.unwrap_or(s.spp);
        s.light_samples = self.light_samples.unwrap_or(s.light_samples);
        s.seed = self.seed.unwrap_or(s.seed);
        s.exposure = self.exposure.unwrap_or(s.exposure);
        scene.light.photons = self.photons.unwrap_or(scene.light.photons);
        if self.no_indirect {
            scene.light.indirect = false;
            scene.indirect_layout = None;
        }
        scene.light.wavefront = match (self.wavefront, self.wavefront_vertices) {
            (Some(false), _) => Wavefront::Off,
            (Some(true), _) | (None, Some(_)) => Wavefront::On,
            (None, None) => scene.light.wavefront,
        };
        if self.wavefront_vertices.is_some() {
            scene.light.wavefront_vertices = self.wavefront_vertices;
        }
        if self.fixed_texels {
            scene.light.adaptive = None;
            return;
        }
        let wanted = self.adaptive || self.lightmap_budget.is_some() || self.noise_target.is_some();
        let current = scene.light.adaptive;
        if wanted || current.is_some() {
            let mb = current.map_or(DEFAULT_BUDGET_MB, |a| {
                a.budget_bytes as f64 / (1 << 20) as f64
            });
            let noise = current.map_or(DEFAULT_NOISE_TARGET, |a| a.noise_target);
            scene.light.adaptive = Some(Adaptive::from_mb(
                self.lightmap_budget.unwrap_or(mb),
                self.noise_target.unwrap_or(noise),
            ));
        }
    }
}

/// Reads and builds the scene at `path` with `overrides`, and validates the result.
pub fn load_with(path: &Path, overrides: &Overrides) -> Result<Scene> {
    let mut scene = build::load_with(path, overrides.texel_size, overrides.no_indirect)?;
    if *overrides != Overrides::default() {
        overrides.apply(&mut scene);
        let checked = scene.settings.validate().and(scene.light.validate());
        checked.map_err(|m| Error::input(path, format!("{m} (after command-line overrides)")))?;
    }
    if let Some(a) = scene.light.adaptive {
        let need = coarsest_bytes(&scene.layout);
        if need > a.budget_bytes {
            let mb = |b: usize| b as f64 / (1 << 20) as f64;
            return Err(Error::input(
                path,
                format!(
                    "lightmap.budget_mb (--lightmap-budget): {:.3} MB is below the {:.3} MB the coarsest adaptive lightmap of this scene needs",
                    mb(a.budget_bytes),
                    mb(need)
                ),
            ));
        }
    }
    Ok(scene)
}
