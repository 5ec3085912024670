//! Unidirectional path tracing with next-event estimation at diffuse vertices.

use super::{MAX_BOUNCES, ROULETTE_AFTER};
use crate::direct_light;
use crate::geometry::offset_origin;
use crate::image_io::Image;
use crate::sampling::{LENS_DIM, PathSample, PixelSampler, cosine_hemisphere, stream};
use crate::scatter::{Transport, specular};
use crate::scene::{Material, Scene};
use glam::Vec3A;
use obvhs::ray::Ray;
use std::f32::consts::FRAC_1_PI;

const SALT: u64 = 0x7061_7468_7472_6163;

/// Renders the scene by path tracing with `spp` samples per pixel; `tile_done` is called once
/// per finished tile.
pub fn path_trace(scene: &Scene, spp: u32, seed: u64, tile_done: &(dyn Fn() + Sync)) -> Image {
    let s = &scene.settings;
    crate::tiles::render(s.width, s.height, tile_done, |x, y| {
        let mut sampler = PixelSampler::new(stream(seed ^ SALT, (y as u64) << 32 | x as u64), spp);
        let mut sum = Vec3A::ZERO;
        for k in 0..spp {
            let (jx, jy) = sampler.get_2d(k, 0);
            let (smp, w) = sampler.path_sample(k, scene.spectral, scene.motion_blur);
            sum += w * radiance(
                scene,
                scene.camera.ray_through_lens(
                    x as f32 + jx,
                    y as f32 + jy,
                    s.width,
                    s.height,
                    sampler.get_2d(k, LENS_DIM),
                ),
                &mut sampler,
                smp,
            );
        }
        sum / spp as f32
    })
}

fn radiance(scene: &Scene, mut ray: Ray, sampler: &mut PixelSampler, smp: PathSample) -> Vec3A {
    let mut l = Vec3A::ZERO;
    let mut beta = Vec3A::ONE;
    let mut after_specular = true; // emission seen directly or through specular bounces counts
    for bounce in 0..MAX_BOUNCES {
        let Some(arrival) = scene.accel.arrive(&ray, smp.time) else {
            break;
        };
        let (sh, front, ng, ns) = (arrival.sh, arrival.front, arrival.ng, arrival.ns);
        let d = ray.direction;
        let material = &scene.materials[sh.info.material as usize];
        let dir = match *material {
            Material::Emitter { light } => {
                if after_specular {
                    l += beta * scene.lights[light as usize].emitted(d, front);
                }
                break;
            }
            Material::Diffuse { albedo } => {
                let e = direct_light::irradiance(scene, sh.p, (ng, ns), smp.time, 1, |_, _| {
                    (sampler.get_1d(), sampler.get_1d())
                });
                l += beta * albedo * FRAC_1_PI * e;
                beta *= albedo;
                after_specular = false;
                cosine_hemisphere(ns, (sampler.get_1d(), sampler.get_1d()))
            }
            _ => match specular(
                material,
                &arrival,
                d,
                sampler.get_1d(),
                smp.lambda,
                Transport::Radiance,
            ) {
                Some(b) => {
                    beta *= b.weight;
                    after_specular = true;
                    b.dir
                }
                None => break,
            },
        };
        if dir.dot(ng) <= 0.0 && matches!(material, Material::Diffuse { .. }) {
            break;
        }
        let side = if dir.dot(ng) > 0.0 { ng } else { -ng };
        ray = Ray::new(offset_origin(sh.p, side), dir, 0.0, f32::INFINITY);
        if bounce >= ROULETTE_AFTER {
            let p = beta.max_element().min(1.0);
            if sampler.get_1d() >= p {
                break;
            }
            beta /= p;
        }
    }
    l
}
