//! The light pass: photons leave the lights aimed only at specular objects (cones around their
//! bounding spheres for point, spot and area lights; discs across the beam for directional
//! lights), follow mirror and dielectric chains, and deposit their flux into the lightmap when
//! they first reach a diffuse surface after at least one specular bounce (paths L S+ D).
//!
//! Each photon's flux is exact for the directions or area it was drawn from (a one-sample
//! mixture over overlapping cones or discs), and is carried as integer quanta per channel, so
//! every loss is booked exactly in the `Ledger` and sums do not depend on thread or batch order.

use crate::accel::SurfaceHit;
use crate::geometry::{Sphere, offset_origin};
use crate::lightmap::adaptive::{self, Adaptive, PilotPoint};
use crate::lightmap::{Layout, Lightmap};
use crate::sampling::{stream, to_frame, uniform_sphere};
use crate::scatter::{Transport, specular};
use crate::scene::{Light, Material, Scene};
use glam::Vec3A;
use obvhs::ray::Ray;
use rand::{RngExt, rngs::SmallRng};
use rayon::prelude::*;
use std::f64::consts::PI;
use std::sync::atomic::{AtomicU32, AtomicU64, Ordering};

/// Photons per batch: the unit of work, of random streams and of shards.
pub const BATCH: u64 = 1 << 14;

/// Salt that separates the light pass's random streams from the eye pass's.
const LIGHT_SALT: u64 = 0x6c69_6768_7470_6173;

/// Fixed-point scale: a photon of the reference flux carries 2^30 quanta per channel.
const QUANTA_PER_REFERENCE: f64 = (1u64 << 30) as f64;

/// Russian roulette starts once a photon keeps less than this fraction of its emitted flux.
const ROULETTE_BELOW: f64 = 0.1;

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

/// Where the emitted flux went, in quanta per channel: emitted + roulette_gained equals
/// deposited + absorbed + escaped + dropped + capped + roulette_lost, exactly.
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq)]
pub struct Ledger {
    /// Flux leaving the lights toward specular objects.
    pub emitted: [u128; 3],
    /// Deposited into lightmap texels.
    pub deposited: [u128; 3],
    /// Absorbed by mirrors, glass (Beer–Lambert) and emitter surfaces.
    pub absorbed: [u128; 3],
    /// Left the scene, or landed on a plane outside its lightmap region.
    pub escaped: [u128; 3],
    /// Reached a diffuse surface without a specular bounce (the eye pass's light).
    pub dropped: [u128; 3],
    /// Still travelling at the depth cap.
    pub capped: [u128; 3],
    /// Removed by Russian roulette.
    pub roulette_lost: [u128; 3],
    /// Added by Russian roulette (the survivors' boost).
    pub roulette_gained: [u128; 3],
}

impl Ledger {
    fn add(mut self, o: Ledger) -> Ledger {
        for c in 0..3 {
            self.emitted[c] += o.emitted[c];
            self.deposited[c] += o.deposited[c];
            self.absorbed[c] += o.absorbed[c];
            self.escaped[c] += o.escaped[c];
            self.dropped[c] += o.dropped[c];
            self.capped[c] += o.capped[c];
            self.roulette_lost[c] += o.roulette_lost[c];
            self.roulette_gained[c] += o.roulette_gained[c];
        }
        self
    }

    /// Books `n` quanta into one of the ledger's columns.
    fn book(column: &mut [u128; 3], n: [u64; 3]) {
        for c in 0..3 {
            column[c] += n[c] as u128;
        }
    }

    /// (in, out) totals over all channels: emitted + gained, and everything that left.
    pub fn totals(&self) -> (u128, u128) {
        let s = |a: &[u128; 3]| a.iter().sum::<u128>();
        let outflow = s(&self.deposited)
            + s(&self.absorbed)
            + s(&self.escaped)
            + s(&self.dropped)
            + s(&self.capped)
            + s(&self.roulette_lost);
        (s(&self.emitted) + s(&self.roulette_gained), outflow)
    }
}

/// The batches of shard `index` of `count` for a run of `photons` photons.
pub fn shard_batches(photons: u64, (index, count): (u64, u64)) -> std::ops::Range<u64> {
    let total = photons.div_ceil(BATCH) as u128;
    let at = |i: u64| (total * i as u128 / count.max(1) as u128) as u64;
    at(index)..at(index + 1)
}

/// Runs the light pass into `scene.layout`'s texels; `batch_done` is called after each batch
/// of `BATCH` photons.
pub fn run(
    scene: &Scene,
    opts: &LightPassOptions,
    batch_done: &(dyn Fn() + Sync),
) -> (Lightmap, Ledger) {
    let emission = Emission::new(scene);
    let tracer = PhotonTracer {
        scene,
        emission: &emission,
        layout: &scene.layout,
    };
    let texels = Texels::new(scene.layout.texels());
    let batches = shard_batches(opts.photons, opts.shard);
    let ledger = tracer.shoot_into(&texels, opts, batches.clone(), batch_done);
    (
        texels.into_lightmap(scene.hash, emission.quantum, opts, batches),
        ledger,
    )
}

/// The light pass as the scene asks (`scene.light.adaptive`): the adaptive layout it made
/// (None: the lightmap is on `scene.layout`), the lightmap and the ledger.
pub fn run_scene(
    scene: &Scene,
    opts: &LightPassOptions,
    batch_done: &(dyn Fn() + Sync),
) -> Result<(Option<Layout>, Lightmap, Ledger), String> {
    Ok(match &scene.light.adaptive {
        Some(a) => {
            let (layout, lm, ledger) = run_adaptive(scene, opts, a, batch_done)?;
            (Some(layout), lm, ledger)
        }
        None => {
            let (lm, ledger) = run(scene, opts, batch_done);
            (None, lm, ledger)
        }
    })
}

/// Batches the light pass of `scene` traces for shard `shard` (the pilot's included).
pub fn traced_batches(scene: &Scene, photons: u64, shard: (u64, u64)) -> u64 {
    let mine = shard_batches(photons, shard);
    let pilot = match scene.light.adaptive {
        Some(_) => pilot_photons(photons).div_ceil(BATCH),
        None => 0,
    };
    mine.end - mine.start + pilot
}

/// Photons of an adaptive run's pilot: a quarter of the run's, but no fewer than the run's
/// own or 65,536 (a small run's pilot could not see its caustics), and at most 16 Mi.
pub fn pilot_photons(photons: u64) -> u64 {
    photons.div_ceil(4).max(photons.min(1 << 16)).min(1 << 24)
}

/// Flag of the pilot's photon stream indices: no run's batch index reaches it, so the pilot's
/// photons are independent of every run's.
const PILOT_STREAMS: u64 = 1 << 63;

/// The light pass into adaptive texels. A pilot (`pilot_photons` more photons, from streams
/// of their own, traced by every shard so all shards build the same trees) decides each
/// patch's quadtree (`lightmap::adaptive`); then the run's photons are shot into it. The tree
/// does not depend on them, so each texel's estimate stays unbiased, and its flux equals a
/// fixed-texel run's of the same photons exactly. Returns the refined layout too.
pub fn run_adaptive(
    scene: &Scene,
    opts: &LightPassOptions,
    adaptive: &Adaptive,
    batch_done: &(dyn Fn() + Sync),
) -> Result<(Layout, Lightmap, Ledger), String> {
    let emission = Emission::new(scene);
    let tracer = PhotonTracer {
        scene,
        emission: &emission,
        layout: &scene.layout,
    };
    let pilot = LightPassOptions {
        photons: pilot_photons(opts.photons),
        ..*opts
    };
    let refinable: Vec<bool> = scene
        .layout
        .patches
        .iter()
        .map(|p| p.root_grid().is_some())
        .collect();
    let landed: Vec<Vec<PilotPoint>> = (0..pilot.photons.div_ceil(BATCH))
        .into_par_iter()
        .map(|b| {
            let mut out = Vec::new();
            tracer.batch(
                &pilot,
                b,
                PILOT_STREAMS | b,
                &mut Ledger::default(),
                &mut |l| {
                    if refinable[l.patch] {
                        out.push(PilotPoint {
                            patch: l.patch as u32,
                            u: l.u,
                            v: l.v,
                            flux: l.quanta.iter().sum(),
                        });
                    }
                },
            );
            batch_done();
            out
        })
        .collect();
    let points = landed.concat();
    let scale = opts.photons as f64 / pilot.photons.max(1) as f64;
    let trees = adaptive::trees(&scene.layout, &points, scale, adaptive)?;
    let layout = scene.layout.refine(trees)?;
    let texels = Texels::new(layout.texels());
    let mine = shard_batches(opts.photons, opts.shard);
    let tracer = PhotonTracer {
        layout: &layout,
        ..tracer
    };
    let ledger = tracer.shoot_into(&texels, opts, mine.clone(), batch_done);
    let lightmap = texels.into_lightmap(scene.hash, emission.quantum, opts, mine);
    Ok((layout, lightmap, ledger))
}

/// Texel sums the photons of many threads add into.
struct Texels {
    quanta: Vec<AtomicU64>,
    counts: Vec<AtomicU32>,
}

impl Texels {
    fn new(texels: usize) -> Self {
        Texels {
            quanta: (0..texels * 3).map(|_| AtomicU64::new(0)).collect(),
            counts: (0..texels).map(|_| AtomicU32::new(0)).collect(),
        }
    }

    #[inline]
    fn add(&self, t: usize, n: [u64; 3]) {
        for (sum, q) in self.quanta[3 * t..3 * t + 3].iter().zip(n) {
            sum.fetch_add(q, Ordering::Relaxed);
        }
        self.counts[t].fetch_add(1, Ordering::Relaxed);
    }

    /// The lightmap of the photons of `batches`.
    fn into_lightmap(
        self,
        scene_hash: u64,
        quantum: [f64; 3],
        opts: &LightPassOptions,
        batches: std::ops::Range<u64>,
    ) -> Lightmap {
        let mut lightmap = Lightmap::new(scene_hash, quantum, self.counts.len());
        lightmap.photons = batches
            .clone()
            .map(|b| ((b + 1) * BATCH).min(opts.photons) - b * BATCH)
            .sum();
        if !batches.is_empty() {
            lightmap.batches = vec![(opts.seed, batches.start, batches.end)];
        }
        for (t, q) in lightmap.quanta.iter_mut().enumerate() {
            *q = std::array::from_fn(|c| self.quanta[3 * t + c].load(Ordering::Relaxed));
        }
        for (c, a) in lightmap.counts.iter_mut().zip(&self.counts) {
            *c = a.load(Ordering::Relaxed);
        }
        lightmap
    }
}

/// How photons leave the lights: which light, and the flux quantum.
struct Emission<'a> {
    lights: &'a [Light],
    targets: &'a [Sphere],
    /// Cumulative selection probabilities of the lights.
    cdf: Vec<f64>,
    /// Watts per quantum, per channel.
    quantum: [f64; 3],
    /// Bounding sphere of the bounded geometry: directional photons start outside it.
    world: Sphere,
    /// Photons carry wavelengths (some glass disperses).
    spectral: bool,
}

impl<'a> Emission<'a> {
    fn new(scene: &'a Scene) -> Self {
        let targets = &scene.targets[..];
        let reference: Vec<[f64; 3]> = scene
            .lights
            .iter()
            .map(|l| reference_flux(l, targets))
            .collect();
        let total: [f64; 3] = std::array::from_fn(|c| reference.iter().map(|r| r[c]).sum());
        let weight: Vec<f64> = reference
            .iter()
            .map(|r| r.iter().cloned().fold(0.0, f64::max))
            .collect();
        let sum: f64 = weight.iter().sum();
        let floor = 1e-3 * sum / weight.len().max(1) as f64;
        let weight: Vec<f64> = weight
            .iter()
            .map(|&w| if w > 0.0 { w.max(floor) } else { 0.0 })
            .collect();
        let wsum: f64 = weight.iter().sum();
        let mut acc = 0.0;
        let cdf = weight.iter().map(|w| {
            acc += w / wsum.max(f64::MIN_POSITIVE);
            acc
        });
        let world = match scene.accel.bounds() {
            Some(b) => Sphere {
                center: b.center(),
                radius: 0.5 * b.diagonal().length() + 1.0,
            },
            None => Sphere {
                center: Vec3A::ZERO,
                radius: 1.0,
            },
        };
        Emission {
            lights: &scene.lights,
            targets,
            cdf: cdf.collect(),
            quantum: total.map(|t| {
                if t > 0.0 {
                    t / QUANTA_PER_REFERENCE
                } else {
                    1.0
                }
            }),
            world,
            spectral: scene.spectral,
        }
    }

    /// A photon: ray and flux in quanta, or None when it carries nothing.
    /// A photon: ray, flux in quanta and, in a dispersive scene, its wavelength (nm).
    fn sample(&self, rng: &mut SmallRng) -> Option<(Ray, [u64; 3], Option<f32>)> {
        if self.targets.is_empty() || self.cdf.is_empty() {
            return None;
        }
        let u: f64 = rng.random();
        let l = self
            .cdf
            .iter()
            .position(|&c| u < c)
            .unwrap_or(self.cdf.len().saturating_sub(1));
        let prob = self.cdf[l] - if l == 0 { 0.0 } else { self.cdf[l - 1] };
        if prob <= 0.0 {
            return None;
        }
        let (ray, flux) = self.sample_light(&self.lights[l], rng)?;
        let (lambda, w) = crate::spectrum::sample(self.spectral, rng.random());
        let quanta: [u64; 3] = std::array::from_fn(|c| {
            (flux[c] * w[c] as f64 / prob / self.quantum[c])
                .round()
                .min(1e18) as u64
        });
        (quanta != [0; 3]).then_some((ray, quanta, lambda))
    }

    /// Origin, direction and flux estimate (W per channel) of one photon from `light`.
    fn sample_light(&self, light: &Light, rng: &mut SmallRng) -> Option<(Ray, [f64; 3])> {
        let scale = |v: Vec3A, k: f64| [v.x as f64 * k, v.y as f64 * k, v.z as f64 * k];
        match *light {
            Light::Point {
                position,
                intensity,
            } => {
                let (dir, k) = sample_cones(position, self.targets, rng)?;
                Some((
                    Ray::new(position, dir, 0.0, f32::INFINITY),
                    scale(intensity, k),
                ))
            }
            Light::Spot {
                position,
                axis,
                intensity,
                cutoff,
                beam,
            } => {
                let (dir, k) = sample_cones(position, self.targets, rng)?;
                let f = Light::spot_falloff(axis, cutoff, beam, dir) as f64;
                (f > 0.0).then(|| {
                    (
                        Ray::new(position, dir, 0.0, f32::INFINITY),
                        scale(intensity, k * f),
                    )
                })
            }
            Light::Directional {
                direction,
                irradiance,
            } => {
                let (x, k) = sample_discs(direction, self.targets, rng)?;
                let back = (x - self.world.center).dot(direction) + self.world.radius;
                Some((
                    Ray::new(x - direction * back.max(0.0), direction, 0.0, f32::INFINITY),
                    scale(irradiance, k),
                ))
            }
            Light::Sphere { sphere, radiance } => {
                let n = uniform_sphere((rng.random(), rng.random()));
                let y = sphere.center + n * sphere.radius;
                let (dir, k) = sample_cones(y, self.targets, rng)?;
                let cos = n.dot(dir) as f64;
                let area = 4.0 * PI * (sphere.radius as f64).powi(2);
                (cos > 0.0).then(|| {
                    (
                        Ray::new(offset_origin(y, n), dir, 0.0, f32::INFINITY),
                        scale(radiance, k * cos * area),
                    )
                })
            }
            Light::Quad { quad, radiance } => {
                let y = quad.origin
                    + quad.edge_u * rng.random::<f32>()
                    + quad.edge_v * rng.random::<f32>();
                let n = quad.normal();
                let (dir, k) = sample_cones(y, self.targets, rng)?;
                let cos = n.dot(dir) as f64;
                (cos > 0.0).then(|| {
                    (
                        Ray::new(offset_origin(y, n), dir, 0.0, f32::INFINITY),
                        scale(radiance, k * cos * quad.area() as f64),
                    )
                })
            }
        }
    }
}

/// Solid angle (sr) and `1 - cos` of the half-angle of the cone from `x` around `s`
/// (the whole sphere of directions when `x` is inside it).
#[inline]
fn cone(x: Vec3A, s: &Sphere) -> (Vec3A, f64) {
    let v = s.center - x;
    let d2 = v.length_squared() as f64;
    let r2 = (s.radius as f64).powi(2);
    if d2 <= r2 {
        return (Vec3A::Z, 2.0);
    }
    let sin2 = r2 / d2;
    let one_minus_cos = sin2 / (1.0 + (1.0 - sin2).sqrt());
    (v / d2.sqrt() as f32, one_minus_cos)
}

/// A direction from `x` uniform in the union of the cones toward `targets`, with its weight
/// 1 / pdf (total solid angle over the number of cones that contain it). None if there is none.
fn sample_cones(x: Vec3A, targets: &[Sphere], rng: &mut SmallRng) -> Option<(Vec3A, f64)> {
    let total: f64 = targets.iter().map(|t| cone(x, t).1).sum();
    if total <= 0.0 {
        return None;
    }
    let mut pick = rng.random::<f64>() * total;
    let (axis, omc) = targets.iter().map(|t| cone(x, t)).find(|c| {
        pick -= c.1;
        pick < 0.0
    })?;
    let one_minus_cos = rng.random::<f64>() * omc;
    let cos = 1.0 - one_minus_cos;
    let sin = (one_minus_cos * (2.0 - one_minus_cos)).max(0.0).sqrt();
    let phi = 2.0 * PI * rng.random::<f64>();
    let dir = to_frame(
        axis,
        Vec3A::new(
            (sin * phi.cos()) as f32,
            (sin * phi.sin()) as f32,
            cos as f32,
        ),
    )
    .normalize();
    let m = targets
        .iter()
        .filter(|t| {
            let (a, omc) = cone(x, t);
            1.0 - a.dot(dir) as f64 <= omc * (1.0 + 1e-6) + 1e-12
        })
        .count()
        .max(1);
    Some((dir, 2.0 * PI * total / m as f64))
}

/// A point uniform in the union of the discs across a beam along `d` that cover `targets`,
/// with its weight 1 / pdf (total area over the number of discs that contain it).
fn sample_discs(d: Vec3A, targets: &[Sphere], rng: &mut SmallRng) -> Option<(Vec3A, f64)> {
    let total: f64 = targets.iter().map(|t| (t.radius as f64).powi(2)).sum();
    let mut pick = rng.random::<f64>() * total;
    let t = targets.iter().find(|t| {
        pick -= (t.radius as f64).powi(2);
        pick < 0.0
    })?;
    let r = t.radius * rng.random::<f32>().sqrt();
    let phi = std::f32::consts::TAU * rng.random::<f32>();
    let x = t.center + to_frame(d, Vec3A::new(r * phi.cos(), r * phi.sin(), 0.0));
    let m = targets
        .iter()
        .filter(|s| {
            let v = x - s.center;
            (v - v.dot(d) * d).length() <= s.radius * (1.0 + 1e-6)
        })
        .count()
        .max(1);
    Some((x, PI * total / m as f64))
}

/// A scale for the flux a light sends toward the targets (exact for point and directional
/// lights, a rough bound for the others); it sets the quantum and the light selection.
fn reference_flux(light: &Light, targets: &[Sphere]) -> [f64; 3] {
    let cones = |x: Vec3A| 2.0 * PI * targets.iter().map(|t| cone(x, t).1).sum::<f64>();
    let (v, k) = match *light {
        Light::Point {
            position,
            intensity,
        }
        | Light::Spot {
            position,
            intensity,
            ..
        } => (intensity, cones(position)),
        Light::Directional { irradiance, .. } => (
            irradiance,
            PI * targets
                .iter()
                .map(|t| (t.radius as f64).powi(2))
                .sum::<f64>(),
        ),
        Light::Sphere { sphere, radiance } => (
            radiance,
            0.5 * 4.0 * PI * (sphere.radius as f64).powi(2) * cones(sphere.center),
        ),
        Light::Quad { quad, radiance } => (
            radiance,
            0.5 * quad.area() as f64 * cones(quad.origin + 0.5 * (quad.edge_u + quad.edge_v)),
        ),
    };
    [v.x as f64 * k, v.y as f64 * k, v.z as f64 * k]
}

/// Traces photons and books where their flux goes.
#[derive(Clone, Copy)]
struct PhotonTracer<'a> {
    scene: &'a Scene,
    emission: &'a Emission<'a>,
    /// The texels photons land in.
    layout: &'a Layout,
}

/// Where a photon landed: patch, triangle within a mesh patch, (u, v) and flux in quanta.
#[derive(Clone, Copy, Debug)]
struct Landing {
    patch: usize,
    local: u32,
    u: f32,
    v: f32,
    quanta: [u64; 3],
}

/// `n` scaled by per-channel factors, rounded to quanta.
#[inline]
fn scaled(n: [u64; 3], f: Vec3A) -> [u64; 3] {
    let f = f.to_array();
    std::array::from_fn(|c| (n[c] as f64 * f[c].clamp(0.0, 1.0) as f64).round() as u64)
}

impl PhotonTracer<'_> {
    /// Traces `batches` in parallel into `texels`; their ledger.
    fn shoot_into(
        &self,
        texels: &Texels,
        opts: &LightPassOptions,
        batches: std::ops::Range<u64>,
        batch_done: &(dyn Fn() + Sync),
    ) -> Ledger {
        batches
            .into_par_iter()
            .map(|b| {
                let mut ledger = Ledger::default();
                self.batch(opts, b, b, &mut ledger, &mut |l| {
                    texels.add(self.layout.texel(l.patch, l.local, l.u, l.v), l.quanta)
                });
                batch_done();
                ledger
            })
            .reduce(Ledger::default, Ledger::add)
    }

    /// Traces the photons of batch `b`, handing each landing to `land`.
    /// Traces the photons of batch `b` of `opts` from random stream `index`, handing each
    /// landing to `land`.
    fn batch(
        &self,
        opts: &LightPassOptions,
        b: u64,
        index: u64,
        ledger: &mut Ledger,
        land: &mut dyn FnMut(Landing),
    ) {
        let mut rng = stream(opts.seed ^ LIGHT_SALT, index);
        for _ in b * BATCH..((b + 1) * BATCH).min(opts.photons) {
            self.photon(&mut rng, ledger, land);
        }
    }

    fn photon(&self, rng: &mut SmallRng, ledger: &mut Ledger, land: &mut dyn FnMut(Landing)) {
        let Some((mut ray, mut n, lambda)) = self.emission.sample(rng) else {
            return;
        };
        let time = if self.scene.motion_blur {
            rng.random()
        } else {
            0.0
        };
        Ledger::book(&mut ledger.emitted, n);
        let emitted_max = *n.iter().max().unwrap_or(&0) as f64;
        let scene = self.scene;
        for bounce in 0..scene.light.max_depth {
            let Some(arrival) = scene.accel.arrive(&ray, time) else {
                return Ledger::book(&mut ledger.escaped, n);
            };
            let (sh, front, ng) = (arrival.sh, arrival.front, arrival.ng);
            let d = ray.direction;
            let material = &scene.materials[sh.info.material as usize];
            let dir = match material {
                Material::Emitter { .. } => return Ledger::book(&mut ledger.absorbed, n),
                Material::Diffuse { .. } if bounce == 0 => {
                    return Ledger::book(&mut ledger.dropped, n);
                }
                Material::Diffuse { .. } => return self.deposit(&sh, front, n, ledger, land),
                _ => {
                    let u = rng.random::<f32>();
                    let Some(b) = specular(material, &arrival, d, u, lambda, Transport::Flux)
                    else {
                        return;
                    };
                    let kept = scaled(n, b.weight);
                    Ledger::book(
                        &mut ledger.absorbed,
                        std::array::from_fn(|c| n[c] - kept[c]),
                    );
                    n = kept;
                    b.dir
                }
            };
            let side = if dir.dot(ng) > 0.0 { ng } else { -ng };
            ray = Ray::new(offset_origin(sh.p, side), dir, 0.0, f32::INFINITY);
            let now = *n.iter().max().unwrap_or(&0) as f64;
            if now == 0.0 {
                return;
            }
            if now < ROULETTE_BELOW * emitted_max {
                let p = now / (ROULETTE_BELOW * emitted_max);
                if rng.random::<f64>() >= p {
                    return Ledger::book(&mut ledger.roulette_lost, n);
                }
                let boosted: [u64; 3] = std::array::from_fn(|c| (n[c] as f64 / p).round() as u64);
                Ledger::book(
                    &mut ledger.roulette_gained,
                    std::array::from_fn(|c| boosted[c] - n[c]),
                );
                n = boosted;
            }
        }
        Ledger::book(&mut ledger.capped, n);
    }

    fn deposit(
        &self,
        sh: &SurfaceHit,
        front: bool,
        n: [u64; 3],
        ledger: &mut Ledger,
        land: &mut dyn FnMut(Landing),
    ) {
        let shape = self.scene.accel.shape(sh);
        let Some((patch, u, v)) = self.layout.coords(shape, &sh.info, sh.local_p, front) else {
            return Ledger::book(&mut ledger.escaped, n);
        };
        land(Landing {
            patch,
            local: sh.info.local,
            u,
            v,
            quanta: n,
        });
        Ledger::book(&mut ledger.deposited, n);
    }
}
