//! The eye pass: Whitted recursion from the camera, with shadow rays, mirror reflection,
//! Fresnel-weighted dielectric reflection and refraction, Beer–Lambert absorption and the
//! lecture's adaptive cut-off on each branch's weight.

use crate::accel::SurfaceHit;
use crate::geometry::offset_origin;
use crate::image_io::Image;
use crate::optics::{beer_lambert, fresnel_dielectric, reflect, refract};
use crate::sampling::{PixelSampler, sample_quad, sample_sphere_cone, stream};
use crate::scene::{Light, Material, Scene};
use glam::Vec3A;
use obvhs::ray::Ray;
use rayon::prelude::*;
use std::f32::consts::FRAC_1_PI;

/// Side of the square tiles the image is split into for the thread pool.
pub const TILE: u32 = 32;

/// Shadow rays stop this fraction short of the light, so its own surface never occludes it.
const SHADOW_GAP: f32 = 1e-4;

/// Number of tiles `render` reports progress over.
pub fn tile_count(width: u32, height: u32) -> u64 {
    width.div_ceil(TILE) as u64 * height.div_ceil(TILE) as u64
}

/// Renders the scene with its settings; `tile_done` is called once per finished tile.
/// `lightmap` is the irradiance of every texel of `scene.layout` (two-pass), or None
/// (forward-only: plain raytracing, no caustics). The result depends only on the scene, the
/// lightmap and the seed, never on the thread count.
pub fn render(scene: &Scene, lightmap: Option<&[Vec3A]>, tile_done: &(dyn Fn() + Sync)) -> Image {
    let s = &scene.settings;
    let (w, h) = (s.width, s.height);
    let tiles: Vec<(u32, u32)> = (0..h.div_ceil(TILE))
        .flat_map(|ty| (0..w.div_ceil(TILE)).map(move |tx| (tx, ty)))
        .collect();
    let eye = EyePass { scene, lightmap };
    let done: Vec<Vec<Vec3A>> = tiles
        .par_iter()
        .map(|&(tx, ty)| {
            let mut out = Vec::with_capacity((TILE * TILE) as usize);
            for y in ty * TILE..((ty + 1) * TILE).min(h) {
                for x in tx * TILE..((tx + 1) * TILE).min(w) {
                    out.push(eye.pixel(x, y));
                }
            }
            tile_done();
            out
        })
        .collect();
    let mut image = Image::new(w, h);
    for (&(tx, ty), px) in tiles.iter().zip(&done) {
        let tw = ((tx + 1) * TILE).min(w) - tx * TILE;
        for (k, &v) in px.iter().enumerate() {
            let (x, y) = (tx * TILE + k as u32 % tw, ty * TILE + k as u32 / tw);
            image.pixels[(y * w + x) as usize] = v;
        }
    }
    image
}

/// Per-render state of the eye pass.
struct EyePass<'a> {
    scene: &'a Scene,
    lightmap: Option<&'a [Vec3A]>,
}

impl EyePass<'_> {
    /// Box-filtered radiance of pixel (x, y): the mean over `spp` jittered film points in it.
    fn pixel(&self, x: u32, y: u32) -> Vec3A {
        let s = &self.scene.settings;
        let mut sampler = PixelSampler::new(stream(s.seed, (y as u64) << 32 | x as u64), s.spp);
        let mut sum = Vec3A::ZERO;
        for k in 0..s.spp {
            let (jx, jy) = sampler.get_2d(k, 0);
            let ray = self
                .scene
                .camera
                .ray(x as f32 + jx, y as f32 + jy, s.width, s.height);
            let l = self.radiance(&ray, 0, Vec3A::ONE, &mut sampler, k);
            sum += l;
        }
        sum / s.spp as f32
    }

    /// Radiance arriving along `ray`; `weight` is this branch's factor on the pixel.
    fn radiance(
        &self,
        ray: &Ray,
        depth: u32,
        weight: Vec3A,
        sampler: &mut PixelSampler,
        k: u32,
    ) -> Vec3A {
        let scene = self.scene;
        let Some(hit) = scene.accel.intersect(ray) else {
            return Vec3A::ZERO;
        };
        let sh = scene.accel.surface(ray, &hit);
        let d = ray.direction;
        let front = d.dot(sh.ng) < 0.0;
        // normals facing the side the ray arrives from
        let (ng, ns) = if front {
            (sh.ng, sh.ns)
        } else {
            (-sh.ng, -sh.ns)
        };
        let can_recurse = depth < scene.settings.max_depth;
        let threshold = scene.settings.threshold;
        match scene.materials[sh.info.material as usize] {
            Material::Emitter { light } => self.emitted(light as usize, d, front),
            Material::Diffuse { albedo } => {
                albedo * FRAC_1_PI * (self.direct(&sh, ng, ns, sampler, k) + self.caustic(&sh))
            }
            Material::Mirror { reflectance } => {
                let w = weight * reflectance;
                if !can_recurse || w.max_element() < threshold {
                    return Vec3A::ZERO;
                }
                let r = spawn(sh.p, ng, reflect(d, ns));
                reflectance * self.radiance(&r, depth + 1, w, sampler, k)
            }
            Material::Dielectric { ior, absorption } => {
                // Beer–Lambert over the segment just travelled inside the medium
                let att = if front {
                    Vec3A::ONE
                } else {
                    beer_lambert(absorption, hit.t)
                };
                if !can_recurse {
                    return Vec3A::ZERO;
                }
                let eta = if front { ior } else { 1.0 / ior }; // n_transmitted / n_incident
                let cos_i = (-d.dot(ns)).max(0.0);
                let f = fresnel_dielectric(cos_i, eta);
                let mut l = Vec3A::ZERO;
                let wr = weight * att * f;
                if wr.max_element() >= threshold {
                    let r = spawn(sh.p, ng, reflect(d, ns));
                    l += f * self.radiance(&r, depth + 1, wr, sampler, k);
                }
                // radiance crossing an interface scales by (n_incident / n_transmitted)^2
                let tscale = (1.0 - f) / (eta * eta);
                let wt = weight * att * tscale;
                if f < 1.0
                    && wt.max_element() >= threshold
                    && let Some(t) = refract(d, ns, eta).filter(|t| t.dot(ng) < 0.0)
                {
                    let r = spawn(sh.p, -ng, t);
                    l += tscale * self.radiance(&r, depth + 1, wt, sampler, k);
                }
                att * l
            }
        }
    }

    /// Radiance leaving an area light's surface toward the viewer.
    fn emitted(&self, light: usize, d: Vec3A, front: bool) -> Vec3A {
        match &self.scene.lights[light] {
            Light::Sphere { radiance, .. } if front => *radiance,
            Light::Quad { quad, radiance } if d.dot(quad.normal()) < 0.0 => *radiance,
            _ => Vec3A::ZERO,
        }
    }

    /// Irradiance at a diffuse point from every light, through shadow rays. Specular objects
    /// block shadow rays: the light they pass on is the light pass's.
    fn direct(
        &self,
        sh: &SurfaceHit,
        ng: Vec3A,
        ns: Vec3A,
        sampler: &mut PixelSampler,
        k: u32,
    ) -> Vec3A {
        let origin = offset_origin(sh.p, ng);
        let mut e = Vec3A::ZERO;
        for (i, light) in self.scene.lights.iter().enumerate() {
            let toward = |wi: Vec3A| ns.dot(wi).max(0.0) * (ng.dot(wi) > 0.0) as u8 as f32;
            e += match *light {
                Light::Point {
                    position,
                    intensity,
                } => {
                    let v = position - sh.p;
                    let dist = v.length();
                    let wi = v / dist;
                    let c = toward(wi);
                    if c > 0.0 && self.visible(origin, wi, dist) {
                        intensity * c / (dist * dist)
                    } else {
                        Vec3A::ZERO
                    }
                }
                Light::Spot {
                    position,
                    axis,
                    intensity,
                    cutoff,
                    beam,
                } => {
                    let v = position - sh.p;
                    let dist = v.length();
                    let wi = v / dist;
                    let c = toward(wi) * Light::spot_falloff(axis, cutoff, beam, -wi);
                    if c > 0.0 && self.visible(origin, wi, dist) {
                        intensity * c / (dist * dist)
                    } else {
                        Vec3A::ZERO
                    }
                }
                Light::Directional {
                    direction,
                    irradiance,
                } => {
                    let wi = -direction;
                    let c = toward(wi);
                    if c > 0.0 && self.visible(origin, wi, f32::INFINITY) {
                        irradiance * c
                    } else {
                        Vec3A::ZERO
                    }
                }
                Light::Sphere { sphere, radiance } => {
                    let u = sampler.get_2d(k, 1 + i);
                    match sample_sphere_cone(sh.p, &sphere, u) {
                        Some((wi, dist, pdf)) => {
                            let c = toward(wi);
                            if c > 0.0 && self.visible(origin, wi, dist * (1.0 - SHADOW_GAP)) {
                                radiance * c / pdf
                            } else {
                                Vec3A::ZERO
                            }
                        }
                        None => Vec3A::ZERO,
                    }
                }
                Light::Quad { quad, radiance } => {
                    let y = sample_quad(&quad, sampler.get_2d(k, 1 + i));
                    let v = y - sh.p;
                    let dist2 = v.length_squared();
                    let dist = dist2.sqrt();
                    let wi = v / dist;
                    let cos_l = -quad.normal().dot(wi);
                    let c = toward(wi);
                    if c > 0.0 && cos_l > 0.0 && self.visible(origin, wi, dist * (1.0 - SHADOW_GAP))
                    {
                        radiance * (c * cos_l * quad.area() / dist2)
                    } else {
                        Vec3A::ZERO
                    }
                }
            };
        }
        e
    }

    /// Irradiance the light pass left at a diffuse point (zero when forward-only).
    #[inline]
    fn caustic(&self, sh: &SurfaceHit) -> Vec3A {
        let Some(e) = self.lightmap else {
            return Vec3A::ZERO;
        };
        let layout = &self.scene.layout;
        match layout.coords(self.scene.accel.shape(sh.slot), &sh.info, sh.p) {
            Some((patch, u, v)) => layout.filtered(e, patch, sh.info.local, u, v),
            None => Vec3A::ZERO,
        }
    }

    /// True when nothing lies between `origin` and `dist` along `wi`.
    #[inline]
    fn visible(&self, origin: Vec3A, wi: Vec3A, dist: f32) -> bool {
        !self.scene.accel.occluded(&Ray::new(origin, wi, 0.0, dist))
    }
}

/// A secondary ray from `p`, offset toward the side of `side_normal`.
#[inline]
fn spawn(p: Vec3A, side_normal: Vec3A, dir: Vec3A) -> Ray {
    Ray::new(offset_origin(p, side_normal), dir, 0.0, f32::INFINITY)
}
