//! Time budgets: the photon count and samples per pixel that make a render take about a given
//! wall-clock time, chosen from the rates short probes measure on the scene itself. The
//! choice is printed, so the same image can be made again with `--photons` and `--spp`.

use crate::light_pass::{self, LightPassOptions, indirect_photons, pilot_photons};
use crate::render::{Silent, shoot_both};
use crate::scene::{DEFAULT_VERTICES, PHOTONS_PER_VERTEX, Scene, Wavefront};
use std::time::Instant;

/// Photons of the light-pass probe.
const PROBE_PHOTONS: u64 = 1 << 15;
/// The eye-pass probes render every `PROBE_STEP`-th pixel each way of the image itself (a
/// coarser image would see up to `PROBE_STEP`^2 more texels in each pixel's footprint)...
const PROBE_STEP: u32 = 8;
/// ... at no more samples per pixel than this (scenes without area lights).
const PROBE_SPP: u32 = 4;
/// Shortest budget (s) that tries wavefronts where the photon count buys them: at 1 s,
/// glass_ball's caustic pixels at 160x120 reach relMSE 0.0105 with them, where a threshold of
/// 1.5 s left photons at 0.128.
const WAVEFRONT_SECONDS: f64 = 0.75;
/// Share of the time left that the eye pass may take while the light pass runs too.
const EYE_SHARE: f64 = 0.5;

/// What a budget chose, and the rates it chose from.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Choice {
    /// Photons of the light pass (0 when the render shoots none).
    pub photons: u64,
    /// Samples per pixel.
    pub spp: u32,
    /// Shadow rays per area light and pixel, at least: the scene's, or fewer where even one
    /// sample per pixel with them would not fit.
    pub light_samples: u32,
    /// Light-pass photons per second the probe measured (0 when none was shot).
    pub photons_per_second: f64,
    /// Random photons only (`--no-wavefront`): where the scene leaves wavefronts to the
    /// default and the photon count buys their vertices, but even their fewest would not fit
    /// the light pass's share.
    pub photons_only: bool,
    /// Eye-pass camera samples per second the probe measured.
    pub samples_per_second: f64,
    /// Seconds the probes took.
    pub probe_seconds: f64,
    /// Seconds the eye pass is expected to take with the choice (more than the budget left
    /// when even 1 spp with 1 shadow ray per area light does not fit).
    pub eye_seconds: f64,
    /// Seconds of the budget left after loading and probing.
    pub left_seconds: f64,
}

impl Choice {
    /// Gives `scene` the chosen photons, spp and shadow rays per area light.
    pub fn apply(&self, scene: &mut Scene) {
        scene.light.photons = self.photons;
        if self.photons_only {
            scene.light.wavefront = Wavefront::Off;
        }
        scene.settings.spp = self.spp;
        scene.settings.light_samples = self.light_samples;
    }
}

/// Chooses photons and spp so that the render of `scene` ends about `seconds` after `start`
/// (scene loading included): `shoot` when it runs a light pass, keeping `photons` or `spp`
/// where they are given. The eye pass keeps the scene's spp while that takes at most half of
/// the time left (else the largest square count that does, at least 1, with fewer shadow
/// rays per area light if even that does not fit); the light pass gets the rest. Without a
/// light pass the eye pass gets it all.
pub fn choose(
    scene: &mut Scene,
    shoot_light: bool,
    (photons, spp): (Option<u64>, Option<u32>),
    seconds: f64,
    start: Instant,
) -> crate::error::Result<Choice> {
    let probing = Instant::now();
    let (mut photons_per_second, mut lighting, mut fewest_vertices) = (0.0, None, None);
    // where the photon count buys wavefront vertices, the probe buys their fewest (below
    // that the cost no longer falls with the count); where the scene leaves wavefronts to
    // the default, budgets too short for them and their probe get random photons
    let chosen = shoot_light && photons.is_none();
    let vertices = chosen
        && scene.light.wavefront_vertices.is_none()
        && scene.wavefront_vertices(PROBE_PHOTONS).is_some();
    let may_drop = vertices && scene.light.wavefront == Wavefront::Auto;
    let buys = vertices && (seconds >= WAVEFRONT_SECONDS || !may_drop);
    if chosen {
        let (rate, spent, shot) = match buys {
            true => probe_light(scene, DEFAULT_VERTICES.start() * PHOTONS_PER_VERTEX, false)?,
            false => probe_light(scene, PROBE_PHOTONS, may_drop)?,
        };
        photons_per_second = rate;
        lighting = Some(shot);
        fewest_vertices = buys.then_some(spent);
    }
    let settings = scene.settings;
    let (width, height) = (settings.width, settings.height);
    let irradiance = lighting.as_ref().map(|(c, i)| match i {
        Some(i) => c.irradiance().with_indirect(i.lighting.irradiance()),
        None => c.irradiance(),
    });
    // eye probes: a lattice of the image's own pixels; seconds per pixel at (spp, light
    // samples per pixel)
    let (pw, ph) = (width.div_ceil(PROBE_STEP), height.div_ceil(PROBE_STEP));
    let area = scene.lights.iter().any(|l| l.is_area()) && settings.light_samples > 1;
    let lattice: Vec<(u32, u32)> = (0..ph)
        .flat_map(|j| (0..pw).map(move |i| (i, j)))
        .map(|(i, j)| {
            let at = |k: u32, n: u32| (k * PROBE_STEP + PROBE_STEP / 2).min(n - 1);
            (at(i, width), at(j, height))
        })
        .collect();
    let mut probe = |spp: u32, light_samples: u32| {
        (scene.settings.spp, scene.settings.light_samples) = (spp, light_samples);
        let t = Instant::now();
        crate::eye_pass::pixels(scene, irradiance.as_ref(), &lattice);
        t.elapsed().as_secs_f64().max(1e-6) / lattice.len() as f64
    };
    // per pixel: spp camera samples and max(spp, light samples) shadow rays per area light
    let (camera, shadow) = if area {
        let (one, many) = (probe(1, 1), probe(1, settings.light_samples));
        let shadow = ((many - one) / (settings.light_samples - 1) as f64).max(0.0);
        ((one - shadow).max(0.1 * one), shadow)
    } else {
        let spp = settings.spp.min(PROBE_SPP);
        (probe(spp, settings.light_samples) / spp as f64, 0.0)
    };
    scene.settings = settings;
    let pixels = width as f64 * height as f64;
    let eye_seconds =
        |spp: u32, l: u32| pixels * (spp as f64 * camera + spp.max(l) as f64 * shadow);
    let samples_per_second = 1.0 / (camera + shadow);
    let left = (seconds - start.elapsed().as_secs_f64()).max(0.0);
    let light_shoots = shoot_light && photons.is_none();
    let eye_time = if light_shoots { EYE_SHARE * left } else { left };
    let mut light_samples = settings.light_samples;
    let spp = spp.unwrap_or_else(|| {
        if light_shoots && eye_seconds(settings.spp, light_samples) <= eye_time {
            return settings.spp;
        }
        // the largest square count that fits (stratified), at least 1
        let mut side = 1u32;
        while eye_seconds((side + 1).pow(2), light_samples) <= eye_time && side < 256 {
            side += 1;
        }
        side * side
    });
    // where even that does not fit, fewer shadow rays per pixel (at least 1)
    while light_samples > 1 && eye_seconds(spp, light_samples) > eye_time {
        light_samples /= 2;
    }
    let light_time = (left - eye_seconds(spp, light_samples)).max(0.0);
    // where even the fewest wavefront vertices would not fit, random photons
    let photons_only = may_drop && fewest_vertices.is_none_or(|t| t > light_time);
    if buys && photons_only {
        photons_per_second = probe_light(scene, PROBE_PHOTONS, true)?.0;
    }
    let batches =
        |n: f64| ((n as u64) / light_pass::BATCH * light_pass::BATCH).max(light_pass::BATCH);
    let photons = match (photons, fewest_vertices) {
        (Some(p), _) => p,
        (None, Some(t1)) if light_shoots && !photons_only && light_time > 3.0 * t1 => {
            // the fewest vertices cost mostly what does not grow with them (the pilot's least,
            // lit texels): a second probe at 4x their photons measures what does
            let p1 = DEFAULT_VERTICES.start() * PHOTONS_PER_VERTEX;
            let (_, t2, _) = probe_light(scene, 4 * p1, false)?;
            let per_photon = ((t2 - t1) / (3 * p1) as f64).max(1e-12);
            let fixed = t1 - per_photon * p1 as f64;
            batches((light_time - t2 - fixed) / per_photon).max(p1)
        }
        (None, _) if light_shoots => {
            let traced_per_photon = traced(scene, 1 << 24) as f64 / (1u64 << 24) as f64;
            batches(light_time * photons_per_second / traced_per_photon)
        }
        (None, _) => scene.light.photons,
    };
    Ok(Choice {
        photons,
        spp,
        light_samples,
        photons_per_second,
        photons_only,
        samples_per_second,
        probe_seconds: probing.elapsed().as_secs_f64(),
        eye_seconds: eye_seconds(spp, light_samples),
        left_seconds: left,
    })
}

/// A probe's caustic lighting and indirect light.
type Shot = (
    crate::lightmap::Lighting,
    Option<crate::render::IndirectLight>,
);

/// The light passes (caustic and indirect) of `scene` at `photons` photons (random photons
/// only where `photons_only`): photons traced per second, seconds taken, and their lighting.
fn probe_light(
    scene: &mut Scene,
    photons: u64,
    photons_only: bool,
) -> crate::error::Result<(f64, f64, Shot)> {
    let opts = LightPassOptions {
        photons,
        seed: scene.settings.seed,
        shard: (0, 1),
    };
    let saved = scene.light.wavefront;
    if photons_only {
        scene.light.wavefront = Wavefront::Off;
    }
    let t = Instant::now();
    let shot =
        shoot_both(scene, &opts, &Silent).map(|((caustic, _), indirect)| (caustic, indirect));
    let spent = t.elapsed().as_secs_f64().max(1e-6);
    scene.light.wavefront = saved;
    Ok((traced(scene, photons) as f64 / spent, spent, shot?))
}

/// Photons a light pass of `photons` traces: both populations where the scene has indirect
/// light, and adaptive lightmaps' pilots.
fn traced(scene: &Scene, photons: u64) -> u64 {
    let with_pilot = |photons: u64| {
        photons
            + match scene.light.adaptive {
                Some(_) => pilot_photons(photons),
                None => 0,
            }
    };
    with_pilot(photons)
        + match scene.indirect_layout {
            Some(_) => with_pilot(indirect_photons(scene, photons)),
            None => 0,
        }
}
