//! Render settings and their limits.

use crate::lightmap::adaptive::Adaptive;

/// Image size and sampling. Checked by `validate` after any override.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct RenderSettings {
    /// Image width in pixels.
    pub width: u32,
    /// Image height in pixels.
    pub height: u32,
    /// Samples per pixel.
    pub spp: u32,
    /// Shadow rays per area light and pixel, at least: each camera sample casts
    /// `light_samples_per_sample()` of them.
    pub light_samples: u32,
    /// Maximum specular bounces along a camera path.
    pub max_depth: u32,
    /// Adaptive recursion cut-off on a branch's weight.
    pub threshold: f32,
    /// Random seed.
    pub seed: u64,
    /// PNG exposure in stops.
    pub exposure: f32,
}

/// Largest accepted image side, in pixels.
pub const MAX_SIDE: u32 = 16384;
/// Largest accepted pixel count.
pub const MAX_PIXELS: u64 = 64 << 20;
/// Largest accepted samples per pixel.
pub const MAX_SPP: u32 = 1 << 20;
/// Largest PNG exposure (stops) either way: 2^64 still leaves radiance finite.
pub const MAX_EXPOSURE: f32 = 64.0;
/// Most camera samples (pixels x spp) of one image: about a day on two cores.
pub const MAX_SAMPLES: u64 = 1 << 36;

/// Largest accepted `render.light_samples`.
pub const MAX_LIGHT_SAMPLES: u32 = 4096;

/// Largest accepted recursion depth.
pub const MAX_DEPTH: u32 = 256;

impl RenderSettings {
    /// Shadow rays per area light that each camera sample casts: enough that a pixel gets
    /// `light_samples` of them.
    pub fn light_samples_per_sample(&self) -> u32 {
        self.light_samples.div_ceil(self.spp.max(1))
    }

    /// Says what is out of range, as `field: expected ...`.
    pub fn validate(&self) -> Result<(), String> {
        for (name, v) in [("width", self.width), ("height", self.height)] {
            if !(1..=MAX_SIDE).contains(&v) {
                return Err(format!(
                    "render.{name}: expected 1 to {MAX_SIDE} pixels, got {v}"
                ));
            }
        }
        let pixels = self.width as u64 * self.height as u64;
        if pixels > MAX_PIXELS {
            return Err(format!(
                "render.width x render.height: expected at most {MAX_PIXELS} pixels, got {pixels}"
            ));
        }
        if !(1..=MAX_SPP).contains(&self.spp) {
            return Err(format!(
                "render.spp: expected 1 to {MAX_SPP} samples per pixel, got {}",
                self.spp
            ));
        }
        if !(1..=MAX_LIGHT_SAMPLES).contains(&self.light_samples) {
            return Err(format!(
                "render.light_samples: expected 1 to {MAX_LIGHT_SAMPLES} shadow rays per pixel, got {}",
                self.light_samples
            ));
        }
        if self.max_depth > MAX_DEPTH {
            return Err(format!(
                "render.max_depth: expected at most {MAX_DEPTH}, got {}",
                self.max_depth
            ));
        }
        if !(self.threshold.is_finite() && (0.0..1.0).contains(&self.threshold)) {
            return Err(format!(
                "render.threshold: expected a number in [0, 1), got {}",
                self.threshold
            ));
        }
        if self.exposure.is_nan() || self.exposure.abs() > MAX_EXPOSURE {
            return Err(format!(
                "render.exposure: expected -{MAX_EXPOSURE} to {MAX_EXPOSURE} stops, got {:.3e}",
                self.exposure
            ));
        }
        let samples = pixels * self.spp as u64;
        if samples > MAX_SAMPLES {
            return Err(format!(
                "render.width x render.height x render.spp: expected at most {MAX_SAMPLES} camera samples, got {samples}"
            ));
        }
        let shadow = samples * self.light_samples_per_sample() as u64;
        if shadow > MAX_SAMPLES {
            return Err(format!(
                "render.width x render.height x render.light_samples: expected at most {MAX_SAMPLES} shadow rays per area light, got {shadow}"
            ));
        }
        Ok(())
    }
}

/// Light pass settings.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct LightSettings {
    /// Photons to shoot.
    pub photons: u64,
    /// Most specular bounces of a photon.
    pub max_depth: u32,
    /// Adaptive texels and how far they refine (None: the fixed texels).
    pub adaptive: Option<Adaptive>,
    /// Light that bounced off diffuse surfaces too (`[lightmap] indirect`).
    pub indirect: bool,
    /// Where caustic wavefronts stand in for random photons (`[lightmap] wavefront`).
    pub wavefront: Wavefront,
    /// The wavefronts' vertex budget (`[lightmap] wavefront_vertices`), or None for one
    /// vertex per `PHOTONS_PER_VERTEX` photons.
    pub wavefront_vertices: Option<u64>,
}

/// Where caustic wavefronts stand in for the random photons of point, spot and directional
/// lights.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum Wavefront {
    /// Nowhere: random photons for every light (`wavefront = false`).
    Off,
    /// Where their grids resolve the specular geometry (the default): no specular distance
    /// field, and at least `VERTICES_PER_TRIANGLE` vertices per specular triangle.
    Auto,
    /// For every light they can cover (`wavefront = true`).
    On,
}

/// Photons a wavefront vertex stands for where no vertex budget is given: glass_ball's
/// 2M photons buy 31,250 vertices, whose caustic light pass takes 0.36 s on 2 cores
/// (caustic-pixel relMSE 0.0080 at 160x120, against 0.037 from 2.56M adaptive photons in 1.0 s).
pub const PHOTONS_PER_VERTEX: u64 = 64;
/// Wavefront vertices per specular triangle the default (`Wavefront::Auto`) asks for: a
/// coarser grid cannot follow the folds a smooth-shaded mesh draws at its edges (on pool,
/// 37,632 triangles, 65k vertices leave a caustic-pixel relMSE of 0.53 where 4M photons
/// leave 0.039; pool's pane at 2,496 triangles, 25 vertices each, 0.108 in 1.3 s where its
/// 4M photons into fixed texels leave 0.0058 in 1.9 s).
pub const VERTICES_PER_TRIANGLE: u64 = 32;
/// Fewest and most wavefront vertices a run may ask for.
pub const WAVEFRONT_VERTICES: std::ops::RangeInclusive<u64> = 16..=(1 << 32);
/// Fewest and most vertices the photon count buys where no budget is given.
pub const DEFAULT_VERTICES: std::ops::RangeInclusive<u64> = 1024..=(1 << 24);

impl LightSettings {
    /// The wavefronts' vertex budget in a run of `photons` photons: the one given, or one
    /// per `PHOTONS_PER_VERTEX` photons (1024 to 16 Mi).
    pub fn wavefront_budget(&self, photons: u64) -> u64 {
        self.wavefront_vertices.unwrap_or_else(|| {
            (photons / PHOTONS_PER_VERTEX).clamp(*DEFAULT_VERTICES.start(), *DEFAULT_VERTICES.end())
        })
    }
}

/// Largest accepted adaptive lightmap budget (MB).
pub const MAX_BUDGET_MB: f64 = 65536.0;

/// Smallest accepted adaptive noise target: 1/target^2 photons per texel stays a count.
pub const MIN_NOISE_TARGET: f64 = 1e-3;

/// Says what is out of range in adaptive lightmap settings (`[lightmap]` budget_mb and
/// noise_target, or their flags), as `field: expected ...`.
pub fn validate_adaptive(a: &Adaptive) -> Result<(), String> {
    let mb = a.budget_bytes as f64 / (1 << 20) as f64;
    if !(a.budget_bytes > 0 && mb <= MAX_BUDGET_MB) {
        return Err(format!(
            "lightmap.budget_mb (--lightmap-budget): expected more than 0 and at most {MAX_BUDGET_MB} MB (a number), got {mb:.3e} MB"
        ));
    }
    if !(MIN_NOISE_TARGET..=1.0).contains(&a.noise_target) {
        return Err(format!(
            "lightmap.noise_target (--noise-target): expected a number from {MIN_NOISE_TARGET} to 1, got {:.3e}",
            a.noise_target
        ));
    }
    Ok(())
}

/// Largest accepted photon budget.
pub const MAX_PHOTONS: u64 = 1 << 40;

impl LightSettings {
    /// Says what is out of range, as `field: expected ...`.
    pub fn validate(&self) -> Result<(), String> {
        if self.photons > MAX_PHOTONS {
            return Err(format!(
                "lightmap.photons: expected at most {MAX_PHOTONS}, got {}",
                self.photons
            ));
        }
        if !(1..=MAX_DEPTH).contains(&self.max_depth) {
            return Err(format!(
                "lightmap.max_depth: expected 1 to {MAX_DEPTH}, got {}",
                self.max_depth
            ));
        }
        if let Some(n) = self
            .wavefront_vertices
            .filter(|n| !WAVEFRONT_VERTICES.contains(n))
        {
            return Err(format!(
                "lightmap.wavefront_vertices (--wavefront-vertices): expected {} to {}, got {n}",
                WAVEFRONT_VERTICES.start(),
                WAVEFRONT_VERTICES.end()
            ));
        }
        match self.adaptive {
            Some(a) => validate_adaptive(&a),
            None => Ok(()),
        }
    }
}
