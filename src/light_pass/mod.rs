//! The light pass: caustic photons leave the lights aimed only at specular objects (cones
//! around their bounding spheres for point, spot and area lights; discs across the beam for
//! directional lights), follow mirror and dielectric chains, and deposit their flux into the
//! lightmap when they first reach a diffuse surface after at least one specular bounce (paths
//! L S+ D). Where the scene asks for indirect light (`run_indirect`), a second population
//! leaves the lights toward wherever there is geometry to hit, bounces off diffuse surfaces
//! too and is stored at every diffuse vertex after its first (see `docs/DESIGN.md` for what
//! each pass owns).
//!
//! Each photon's flux is exact for the directions or area it was drawn from, and is carried as
//! integer quanta per channel, so every loss is booked exactly in the `Ledger` and sums do not
//! depend on thread or batch order.

mod adaptive;
mod emission;
mod ledger;
mod texels;
mod tracer;
mod wavefront;

pub use adaptive::pilot_photons;
pub use ledger::{Ledger, Watts};
pub use wavefront::{MAX_LEVELS as WAVEFRONT_LEVELS, WavefrontStats};

use crate::lightmap::{Layout, Lighting};
use crate::scene::Scene;
use emission::Emission;
use std::sync::Arc;
use texels::Texels;
use tracer::PhotonTracer;
use wavefront::Wavefronts;

pub use crate::lightmap::BATCH;

/// Salt that separates the light pass's random streams from the eye pass's.
pub(crate) const LIGHT_SALT: u64 = 0x6c69_6768_7470_6173;

/// Fixed-point scale: a photon of the reference flux carries 2^30 quanta per channel.
const QUANTA_PER_REFERENCE: f64 = (1u64 << 30) as f64;

/// Russian roulette starts once a photon keeps less than this fraction of its emitted flux.
const ROULETTE_BELOW: f64 = 0.1;

/// Pilot photons per wavefront vertex (see `Sources::pilot_photons`).
const PILOT_PER_VERTEX: u64 = 4;

/// Which photons to shoot.
#[derive(Clone, Copy, Debug)]
pub struct LightPassOptions {
    /// Photons in the whole run (all shards).
    pub photons: u64,
    /// Seed of the photon streams.
    pub seed: u64,
    /// This process's shard: (index, count); (0, 1) shoots everything.
    pub shard: (u64, u64),
}

/// The batches of shard `index` of `count` for a run of `photons` photons.
pub fn shard_batches(photons: u64, shard: (u64, u64)) -> std::ops::Range<u64> {
    shard_range(photons.div_ceil(BATCH), shard)
}

/// Shard `index` of `count`'s part of `0..total` (each shard a contiguous range).
fn shard_range(total: u64, (index, count): (u64, u64)) -> std::ops::Range<u64> {
    let at = |i: u64| (total as u128 * i as u128 / count.max(1) as u128) as u64;
    at(index)..at(index + 1)
}

/// Runs the light pass as the scene asks: into the scene's own texels, or into adaptive ones
/// (`scene.light.adaptive`) that a pilot decides; `batch_done` is called after each batch of
/// `BATCH` photons (the pilot's included). Returns the lighting and where the flux went; fails
/// only when adaptive texels do not fit their budget.
pub fn run(
    scene: &Scene,
    opts: &LightPassOptions,
    batch_done: &(dyn Fn() + Sync),
) -> Result<(Lighting, Ledger), String> {
    shoot(scene, &scene.layout, false, opts, batch_done)
}

/// Mixed into the seed for the indirect photons' streams, apart from the caustic ones'.
const INDIRECT_SALT: u64 = 0x696e_6469_7265_6374;

/// The indirect light of `scene` (`scene.light.indirect`), or None where it asks for none:
/// `indirect_photons(opts.photons)` photons from every light toward wherever there is
/// geometry to hit (`Emission`), through specular and diffuse
/// bounces, stored at every diffuse vertex after their first into the scene's indirect
/// layout (coarser texels: indirect light is smooth), refined by a pilot of its own where the
/// scene asks for adaptive lightmaps. With the caustic photons (L S+ D) and the eye pass's
/// direct light (L D) every path to a diffuse vertex is counted once. Fails only when
/// adaptive texels do not fit their budget.
pub fn run_indirect(
    scene: &Scene,
    opts: &LightPassOptions,
    batch_done: &(dyn Fn() + Sync),
) -> Option<Result<(Lighting, Ledger), String>> {
    let layout = scene.indirect_layout.as_ref()?;
    let opts = LightPassOptions {
        seed: opts.seed ^ INDIRECT_SALT,
        photons: indirect_photons(scene, opts.photons),
        ..*opts
    };
    Some(
        shoot(scene, layout, true, &opts, batch_done).map(|(mut lighting, ledger)| {
            lighting.lightmap.indirect = true;
            (lighting, ledger)
        }),
    )
}

/// Indirect photons a run of `photons` photons traces: of the photons the lights would send
/// toward a sphere around all the geometry, the share headed where some object may be
/// (`Emission::share`). Each carries the flux quantum it would have had, so the light that
/// reaches the geometry keeps its noise, and the photons that would fly into empty space
/// are not traced.
pub fn indirect_photons(scene: &Scene, photons: u64) -> u64 {
    let share = Emission::new(scene, false, |_| false).share;
    ((photons as f64 * share).ceil() as u64).min(photons)
}

/// `opts`'s photons (caustic, or `indirect`) into `layout`'s texels, or into adaptive ones
/// refining it where the scene asks.
fn shoot(
    scene: &Scene,
    layout: &Arc<Layout>,
    indirect: bool,
    opts: &LightPassOptions,
    batch_done: &(dyn Fn() + Sync),
) -> Result<(Lighting, Ledger), String> {
    match &scene.light.adaptive {
        Some(a) => adaptive::run_adaptive(scene, layout, indirect, opts, a, batch_done),
        None => Ok(shoot_fixed(scene, layout, indirect, opts, batch_done)),
    }
}

/// `opts`'s photons into `layout`'s fixed texels: caustic photons aimed at the specular
/// objects, or (`indirect`) photons toward all the geometry, stored after a diffuse bounce.
fn shoot_fixed(
    scene: &Scene,
    layout: &Arc<Layout>,
    indirect: bool,
    opts: &LightPassOptions,
    batch_done: &(dyn Fn() + Sync),
) -> (Lighting, Ledger) {
    let sources = Sources::new(scene, indirect, opts.photons);
    let tracer = sources.tracer(layout);
    let texels = Texels::new(layout.texels());
    let batches = shard_batches(opts.photons, opts.shard);
    let ledger = tracer.shoot_into(&texels, opts, batches.clone(), batch_done);
    let quantum = sources.emission.quantum;
    let lightmap = texels.into_lightmap(scene.hash, quantum, opts, batches);
    let layout = Arc::clone(layout);
    (Lighting { layout, lightmap }, ledger)
}

/// Batches one photon population of `scene` (caustic, or `indirect`) traces for shard
/// `shard` (the pilot's included).
pub fn traced_batches(scene: &Scene, photons: u64, indirect: bool, shard: (u64, u64)) -> u64 {
    let photons = match indirect {
        true => indirect_photons(scene, photons),
        false => photons,
    };
    let mine = shard_batches(photons, shard);
    let pilot = match scene.light.adaptive {
        Some(_) => Sources::new(scene, indirect, photons)
            .pilot_photons(photons)
            .div_ceil(BATCH),
        None => 0,
    };
    mine.end - mine.start + pilot
}

/// One photon population's sources: how its photons leave the lights and, for caustic
/// photons, the wavefronts that stand in for the lights they cover (whose photons are then
/// not shot).
struct Sources<'a> {
    scene: &'a Scene,
    indirect: bool,
    emission: Emission<'a>,
    wavefronts: Option<Wavefronts<'a>>,
}

impl<'a> Sources<'a> {
    /// The caustic population of `scene` for a run of `photons` photons, or (`indirect`) its
    /// indirect one.
    fn new(scene: &'a Scene, indirect: bool, photons: u64) -> Self {
        let wavefronts = (!indirect)
            .then(|| Wavefronts::new(scene, photons))
            .flatten();
        let covered = |l: usize| wavefronts.as_ref().is_some_and(|w| w.covers(l));
        Sources {
            scene,
            indirect,
            emission: Emission::new(scene, !indirect, covered),
            wavefronts,
        }
    }

    /// Photons of an adaptive run of `photons` photons' pilot: `pilot_photons` where the run
    /// shoots photons (none where wavefronts stand in for every light), and where wavefronts
    /// stand in for lights at least `PILOT_PER_VERTEX` per wavefront vertex (the trees must
    /// resolve the caustics the wavefronts draw), at most 16 Mi.
    fn pilot_photons(&self, photons: u64) -> u64 {
        let own = match self.emission.shoots() {
            true => pilot_photons(photons),
            false => 0,
        };
        let wavefronts = self.wavefronts.as_ref().map_or(0, |w| w.vertices);
        own.max((PILOT_PER_VERTEX * wavefronts).min(1 << 24))
    }

    /// The population's photons from every light, wavefronts or not.
    fn photons_only(scene: &'a Scene, indirect: bool) -> Self {
        Sources {
            scene,
            indirect,
            emission: Emission::new(scene, !indirect, |_| false),
            wavefronts: None,
        }
    }

    /// A tracer of these sources into `layout`'s texels.
    fn tracer<'b>(&'b self, layout: &'b Layout) -> PhotonTracer<'b> {
        PhotonTracer {
            scene: self.scene,
            emission: &self.emission,
            wavefronts: self.wavefronts.as_ref(),
            layout,
            indirect: self.indirect,
        }
    }
}
