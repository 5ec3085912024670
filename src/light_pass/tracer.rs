//! Photon tracing: a caustic photon follows its mirror and dielectric chain to the first
//! diffuse surface (paths L S+ D); an indirect photon goes on from diffuse surfaces too
//! (cosine-distributed, albedo-weighted) and is stored at every diffuse vertex after its first
//! (paths with two or more diffuse vertices). Russian roulette starts once a photon keeps
//! little of its flux, and every quantum of flux is booked in the ledger.

use super::emission::Emission;
use super::ledger::quanta;
use super::texels::Texels;
use super::{BATCH, LIGHT_SALT, Ledger, LightPassOptions, ROULETTE_BELOW};
use crate::accel::SurfaceHit;
use crate::geometry::offset_origin;
use crate::lightmap::Layout;
use crate::sampling::{cosine_hemisphere, stream};
use crate::scatter::{Transport, specular};
use crate::scene::{Material, Scene};
use glam::Vec3A;
use obvhs::ray::Ray;
use rand::{RngExt, rngs::SmallRng};
use rayon::prelude::*;

/// Traces photons and books where their flux goes.
#[derive(Clone, Copy)]
pub(super) struct PhotonTracer<'a> {
    /// The scene.
    pub(super) scene: &'a Scene,
    /// How photons leave the lights.
    pub(super) emission: &'a Emission<'a>,
    /// The wavefronts that stand in for the lights they cover, if any.
    pub(super) wavefronts: Option<&'a super::wavefront::Wavefronts<'a>>,
    /// The texels photons land in.
    pub(super) layout: &'a Layout,
    /// Indirect photons (diffuse bounces, stored after the first) rather than caustic ones.
    pub(super) indirect: bool,
}

/// Where a photon landed: patch, triangle within a mesh patch, (u, v) and flux in quanta.
#[derive(Clone, Copy, Debug)]
pub(super) struct Landing {
    pub(super) patch: usize,
    pub(super) local: u32,
    pub(super) u: f32,
    pub(super) v: f32,
    pub(super) quanta: [u64; 3],
}

/// `n` scaled by per-channel factors, rounded to quanta (`n` itself where every factor is 1
/// and `n` is exact in f64, as the product would round it: clear glass keeps it all).
#[inline]
fn scaled(n: [u64; 3], f: Vec3A) -> [u64; 3] {
    if f == Vec3A::ONE && n.iter().all(|&q| q < 1 << 52) {
        return n;
    }
    let f = f.to_array();
    std::array::from_fn(|c| quanta(n[c] as f64 * f[c].clamp(0.0, 1.0) as f64))
}

impl PhotonTracer<'_> {
    /// Traces `batches` in parallel into `texels`, and this shard's part of the wavefronts;
    /// their ledger. Each batch keeps its landings, sorted by stripe of texels, and adds them
    /// once it is done, a stripe at a time (no atomic adds in the photon loop).
    pub(super) fn shoot_into(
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
                // a caustic photon lands once at most (indirect ones may land more often)
                let mut landings = Vec::with_capacity(BATCH as usize);
                self.batch(opts, b, b, &mut ledger, &mut |l| {
                    landings.push((self.layout.texel(l.patch, l.local, l.u, l.v), l.quanta))
                });
                texels.add(&texels.sorted(landings));
                batch_done();
                ledger
            })
            .reduce(Ledger::default, Ledger::add)
            .add(self.wavefronts.map_or_else(Ledger::default, |w| {
                w.splat(self.layout, texels, self.emission.quantum, opts)
            }))
    }

    /// Traces the photons of batch `b` of `opts` from random stream `index`, handing each
    /// landing to `land` (none where no light shoots: wavefronts stand in for them all).
    pub(super) fn batch(
        &self,
        opts: &LightPassOptions,
        b: u64,
        index: u64,
        ledger: &mut Ledger,
        land: &mut dyn FnMut(Landing),
    ) {
        if !self.emission.shoots() {
            return;
        }
        let mut rng = stream(opts.seed ^ LIGHT_SALT, index);
        for _ in b * BATCH..((b + 1) * BATCH).min(opts.photons) {
            self.photon(&mut rng, ledger, land);
        }
    }

    /// Traces one photon through its specular chain and books where its flux went.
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
        let mut diffuse_vertices = 0;
        for bounce in 0..scene.light.max_depth {
            ledger.rays += 1;
            let Some(arrival) = scene.accel.arrive(&ray, time) else {
                return Ledger::book(&mut ledger.escaped, n);
            };
            let (sh, front, ng) = (arrival.sh, arrival.front, arrival.ng);
            let d = ray.direction;
            let material = &scene.materials[sh.info.material as usize];
            let dir = match material {
                Material::Emitter { .. } => return Ledger::book(&mut ledger.absorbed, n),
                Material::Diffuse { albedo } if self.indirect => {
                    diffuse_vertices += 1;
                    if diffuse_vertices > 1 && !self.store(&sh, front, n, ledger, land) {
                        return Ledger::book(&mut ledger.escaped, n);
                    }
                    let kept = scaled(n, *albedo);
                    Ledger::book(
                        &mut ledger.diffuse_absorbed,
                        std::array::from_fn(|c| n[c] - kept[c]),
                    );
                    // about the shading normal, as the eye pass and the references shade;
                    // what it sends below the geometric surface is the surface's to absorb
                    let dir = cosine_hemisphere(arrival.ns, (rng.random(), rng.random()));
                    if dir.dot(ng) <= 0.0 {
                        return Ledger::book(&mut ledger.diffuse_absorbed, kept);
                    }
                    n = kept;
                    dir
                }
                Material::Diffuse { .. } if bounce == 0 => {
                    return Ledger::book(&mut ledger.dropped, n);
                }
                Material::Diffuse { .. } => {
                    if self.store(&sh, front, n, ledger, land) {
                        Ledger::book(&mut ledger.deposited, n);
                    } else {
                        Ledger::book(&mut ledger.escaped, n);
                    }
                    return;
                }
                _ => {
                    let u = rng.random::<f32>();
                    let Some(b) = specular(material, &arrival, d, u, lambda, Transport::Flux)
                    else {
                        return;
                    };
                    let kept = scaled(n, b.weight);
                    if kept != n {
                        Ledger::book(
                            &mut ledger.absorbed,
                            std::array::from_fn(|c| n[c] - kept[c]),
                        );
                    }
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
                let boosted: [u64; 3] = std::array::from_fn(|c| quanta(n[c] as f64 / p));
                Ledger::book(
                    &mut ledger.roulette_gained,
                    std::array::from_fn(|c| boosted[c] - n[c]),
                );
                n = boosted;
            }
        }
        Ledger::book(&mut ledger.capped, n);
    }

    /// Stores a photon's flux where it landed on a diffuse surface (indirect photons book it
    /// as stored, passing through; caustic ones leave the booking to the caller); false where
    /// the surface has no texel there (a plane outside its region).
    fn store(
        &self,
        sh: &SurfaceHit,
        front: bool,
        n: [u64; 3],
        ledger: &mut Ledger,
        land: &mut dyn FnMut(Landing),
    ) -> bool {
        let shape = self.scene.accel.shape(sh);
        let Some((patch, u, v)) = self.layout.coords(shape, &sh.info, sh.local_p, front) else {
            return false;
        };
        land(Landing {
            patch,
            local: sh.info.local,
            u,
            v,
            quanta: n,
        });
        if self.indirect {
            Ledger::book(&mut ledger.stored, n);
        }
        true
    }
}
