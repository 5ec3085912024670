//! Light tracing: photons from every light (all directions), through specular and diffuse
//! bounces; each diffuse vertex is connected to the pinhole camera and splatted into its pixel.

use super::{MAX_BOUNCES, ROULETTE_AFTER};
use crate::geometry::{Sphere, offset_origin};
use crate::image_io::Image;
use crate::sampling::{cosine_hemisphere, stream};
use crate::scatter::{Transport, specular};
use crate::scene::{Material, Scene};
use glam::Vec3A;
use obvhs::ray::Ray;
use rand::{RngExt, rngs::SmallRng};
use rayon::prelude::*;
use std::f32::consts::PI;

/// Photons per batch (the unit of random streams).
const BATCH: u64 = 1 << 12;
/// The photon budget is split into this many chunks whatever the thread count; each chunk
/// splats into its own image and the chunks are summed in order, so results are deterministic.
pub const CHUNKS: u64 = 32;
/// Chunks traced at once (each holds an image).
const CHUNKS_AT_ONCE: u64 = 4;
const SALT: u64 = 0x6c74_7261_6365_7221;

/// Renders the scene's camera view by light tracing `photons` photons; `chunk_done` is called
/// after each of the 32 chunks. Pixels hold radiance (box filter), like the eye pass. A photon
/// connects to the camera from at most `diffuse_depth` diffuse vertices and then stops:
/// `u32::MAX` gives every path (the truth), 1 exactly the paths two-pass models (L S* D E).
pub fn light_trace(
    scene: &Scene,
    photons: u64,
    seed: u64,
    diffuse_depth: u32,
    chunk_done: &(dyn Fn() + Sync),
) -> Image {
    let s = &scene.settings;
    let (w, h) = (s.width, s.height);
    // the beam of a directional light covers the bounded geometry, and the lightmap regions
    // of infinite planes (squares of side 4 x the diagonal) when there are any
    let world = match scene.accel.bounds() {
        Some(b) => Sphere {
            center: b.center(),
            radius: b.diagonal().length()
                * if scene.accel.has_unbounded() {
                    2.0 * 2f32.sqrt()
                } else {
                    0.5
                }
                * 1.01
                + 1e-3,
        },
        None => Sphere {
            center: Vec3A::ZERO,
            radius: 1.0,
        },
    };
    let power: Vec<f32> = scene
        .lights
        .iter()
        .map(|l| l.power(&world).max_element())
        .collect();
    let total: f32 = power.iter().sum();
    let tracer = LightTracer {
        scene,
        world,
        power,
        total,
        pixel_area: scene.camera.pixel_area(w, h),
        diffuse_depth,
    };
    let batches = photons.div_ceil(BATCH);
    let mut sum = vec![[0f64; 3]; (w * h) as usize];
    for group in (0..CHUNKS).step_by(CHUNKS_AT_ONCE as usize) {
        let images: Vec<Vec<[f64; 3]>> = (group..(group + CHUNKS_AT_ONCE).min(CHUNKS))
            .into_par_iter()
            .map(|c| {
                let mut img = vec![[0f64; 3]; (w * h) as usize];
                for b in batches * c / CHUNKS..batches * (c + 1) / CHUNKS {
                    let mut rng = stream(seed ^ SALT, b);
                    for _ in b * BATCH..((b + 1) * BATCH).min(photons) {
                        tracer.photon(&mut rng, &mut img);
                    }
                }
                chunk_done();
                img
            })
            .collect();
        for img in images {
            for (a, b) in sum.iter_mut().zip(img) {
                for c in 0..3 {
                    a[c] += b[c];
                }
            }
        }
    }
    let n = photons.max(1) as f64;
    let mut image = Image::new(w, h);
    for (p, v) in image.pixels.iter_mut().zip(sum) {
        *p = Vec3A::new((v[0] / n) as f32, (v[1] / n) as f32, (v[2] / n) as f32);
    }
    image
}

struct LightTracer<'a> {
    scene: &'a Scene,
    world: Sphere,
    power: Vec<f32>,
    total: f32,
    pixel_area: f32,
    diffuse_depth: u32,
}

impl LightTracer<'_> {
    /// A photon from a light chosen by power: its ray and flux (W).
    fn emit(&self, rng: &mut SmallRng) -> Option<(Ray, Vec3A)> {
        let mut pick = rng.random::<f32>() * self.total;
        let i = self.power.iter().position(|&p| {
            pick -= p;
            pick < 0.0
        })?;
        let prob = self.power[i] / self.total;
        let (ray, flux) = self.scene.lights[i].emit(&self.world, rng);
        Some((ray, flux / prob))
    }

    fn photon(&self, rng: &mut SmallRng, img: &mut [[f64; 3]]) {
        let Some((mut ray, mut beta)) = self.emit(rng) else {
            return;
        };
        let (lambda, w) = crate::spectrum::sample(self.scene.spectral, rng.random());
        let time = if self.scene.motion_blur {
            rng.random()
        } else {
            0.0
        };
        beta *= w;
        let scene = self.scene;
        let start = beta.max_element();
        let mut diffuse_vertices = 0;
        for bounce in 0..MAX_BOUNCES {
            let Some(arrival) = scene.accel.arrive(&ray, time) else {
                return;
            };
            let (sh, ng, ns) = (arrival.sh, arrival.ng, arrival.ns);
            let d = ray.direction;
            let material = &scene.materials[sh.info.material as usize];
            let dir = match *material {
                Material::Emitter { .. } => return,
                Material::Diffuse { albedo } => {
                    let lens = (rng.random(), rng.random());
                    self.connect(sh.p, ng, ns, -d, beta * albedo / PI, (lens, time), img);
                    diffuse_vertices += 1;
                    if diffuse_vertices >= self.diffuse_depth {
                        return;
                    }
                    beta *= albedo;
                    let dir = cosine_hemisphere(ns, (rng.random(), rng.random()));
                    if dir.dot(ng) <= 0.0 {
                        return; // below the geometric surface: the shading normal's blind spot
                    }
                    dir
                }
                _ => match specular(material, &arrival, d, rng.random(), lambda, Transport::Flux) {
                    Some(b) => {
                        beta *= b.weight;
                        b.dir
                    }
                    None => return,
                },
            };
            let side = if dir.dot(ng) > 0.0 { ng } else { -ng };
            ray = Ray::new(offset_origin(sh.p, side), dir, 0.0, f32::INFINITY);
            if bounce >= ROULETTE_AFTER {
                let p = (beta.max_element() / start).min(1.0);
                if rng.random::<f32>() >= p {
                    return;
                }
                beta /= p;
            }
        }
    }

    /// Splats the radiance a diffuse vertex at `p` (reflecting `f = beta * albedo / pi` of a
    /// photon that arrived from direction `wi`) sends to the camera into its pixel. With shading
    /// normals the photon's irradiance is taken by `ns` (as the eye pass does) and the pixel's
    /// footprint by `ng`.
    /// A thin lens is sampled at `lens` (uniform in area, whose pdf cancels the lens area in the
    /// camera's importance); the photon's shutter fraction is `time`.
    #[allow(clippy::too_many_arguments)]
    fn connect(
        &self,
        p: Vec3A,
        ng: Vec3A,
        ns: Vec3A,
        wi: Vec3A,
        f: Vec3A,
        (lens, time): ((f32, f32), f32),
        img: &mut [[f64; 3]],
    ) {
        let s = &self.scene.settings;
        let cam = &self.scene.camera;
        let eye = cam.lens_point(lens);
        let Some((x, y, cos_cam, dist)) = cam.project(p, eye, s.width, s.height) else {
            return;
        };
        let wc = (eye - p) / dist;
        let cos_p = ng.dot(wc);
        let shading = ns.dot(wi).max(0.0) / ng.dot(wi).max(1e-6);
        if cos_p <= 0.0 || shading == 0.0 {
            return;
        }
        if !crate::direct_light::visible(
            self.scene,
            offset_origin(p, ng),
            wc,
            dist * (1.0 - 1e-5),
            time,
        ) {
            return;
        }
        // pixel value = (1 / pixel area) * integral of L over the pixel's image-plane area:
        // dA_image = cos_p dA / (d^2 cos^3) for a plane at unit distance
        let v =
            f * (shading * cos_p / (dist * dist * self.pixel_area * cos_cam * cos_cam * cos_cam));
        let px = &mut img[(y as u32 * s.width + x as u32) as usize];
        for c in 0..3 {
            px[c] += v[c] as f64;
        }
    }
}
