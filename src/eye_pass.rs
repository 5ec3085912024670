//! The eye pass: Whitted recursion from the camera, with shadow rays, mirror reflection,
//! Fresnel-weighted dielectric reflection and refraction, Beer–Lambert absorption and the
//! lecture's adaptive cut-off on each branch's weight.

use crate::accel::{Arrival, STATIC};
use crate::direct_light;
use crate::geometry::offset_origin;
use crate::image_io::Image;
use crate::lightmap::Irradiance;
use crate::optics::{beer_lambert, fresnel_dielectric, reflect, refract};
use crate::sampling::{
    FIRST_LIGHT_DIM, LENS_DIM, PathSample, PixelSampler, hash_2d, mix64, stream,
};
use crate::scene::{Material, Scene};
use glam::Vec3A;
use obvhs::ray::Ray;
use std::f32::consts::FRAC_1_PI;

/// Renders the scene with its settings; `tile_done` is called once per finished tile.
/// `lighting` is the lightmap's irradiance (two-pass), or None (forward-only: plain
/// raytracing, no caustics). The result depends only on the scene, the lightmap and the seed,
/// never on the thread count.
pub fn render(
    scene: &Scene,
    lighting: Option<&Irradiance>,
    tile_done: &(dyn Fn() + Sync),
) -> Image {
    let eye = EyePass { scene, lighting };
    crate::tiles::render(
        scene.settings.width,
        scene.settings.height,
        tile_done,
        |x, y| eye.pixel(x, y),
    )
}

/// Sub-points per side that the lightmap is averaged over within a camera sample's film cell
/// at a directly seen flat surface (2: four lookups per sample).
const FOOTPRINT_SIDE: u32 = 2;

/// Mixed into the seed for the footprint points' jitter.
const FOOTPRINT_SALT: u64 = 0xF00D_5EED_CE11_u64;

/// The film cell a camera sample is jittered in (film coordinates), its lens sample and the
/// key of its footprint points' jitter (drawn apart from the pixel's stream, so two-pass and
/// forward-only trace the same camera paths).
struct Stratum {
    x: f32,
    y: f32,
    side: f32,
    lens: (f32, f32),
    key: u64,
}

/// Per-render state of the eye pass.
struct EyePass<'a> {
    scene: &'a Scene,
    lighting: Option<&'a Irradiance>,
}

impl EyePass<'_> {
    /// Box-filtered radiance of pixel (x, y): the mean over `spp` jittered film points in it.
    fn pixel(&self, x: u32, y: u32) -> Vec3A {
        let s = &self.scene.settings;
        let pixel = (y as u64) << 32 | x as u64;
        let mut sampler = PixelSampler::new(stream(s.seed, pixel), s.spp);
        let footprint_key = mix64(mix64(s.seed ^ FOOTPRINT_SALT) ^ pixel) << 20;
        let (spectral, moving) = (self.scene.spectral, self.scene.motion_blur);
        let mut sum = Vec3A::ZERO;
        for k in 0..s.spp {
            let (jx, jy) = sampler.get_2d(k, 0);
            let lens = sampler.get_2d(k, LENS_DIM);
            let ray = self.scene.camera.ray_through_lens(
                x as f32 + jx,
                y as f32 + jy,
                s.width,
                s.height,
                lens,
            );
            let (cx, cy, side) = sampler.film_cell(k);
            let stratum = Stratum {
                x: x as f32 + cx,
                y: y as f32 + cy,
                side,
                lens,
                key: footprint_key ^ ((k as u64) << 2),
            };
            // with dispersion each sample carries one wavelength (weighted back to RGB), with
            // motion blur one time
            let (smp, w) = sampler.path_sample(k, spectral, moving);
            sum += w * self.radiance(&ray, 0, w, &mut sampler, smp, Some(&stratum));
        }
        sum / s.spp as f32
    }

    /// Radiance arriving along `ray` for camera sample `smp` (its wavelength and time);
    /// `weight` is this branch's factor on the pixel; `stratum` is the sample's film cell for a
    /// camera ray (None for secondary rays).
    fn radiance(
        &self,
        ray: &Ray,
        depth: u32,
        weight: Vec3A,
        sampler: &mut PixelSampler,
        smp: PathSample,
        stratum: Option<&Stratum>,
    ) -> Vec3A {
        let scene = self.scene;
        let Some(arrival) = scene.accel.arrive(ray, smp.time) else {
            return Vec3A::ZERO;
        };
        let (sh, front, ng, ns) = (arrival.sh, arrival.front, arrival.ng, arrival.ns);
        let d = ray.direction;
        let can_recurse = depth < scene.settings.max_depth;
        let threshold = scene.settings.threshold;
        match scene.materials[sh.info.material as usize] {
            Material::Emitter { light } => scene.lights[light as usize].emitted(d, front),
            Material::Diffuse { albedo } => {
                albedo
                    * FRAC_1_PI
                    * (direct_light::irradiance(scene, sh.p, ng, ns, smp.time, |i| {
                        sampler.get_2d(smp.k, FIRST_LIGHT_DIM + i)
                    }) + self.caustic(&arrival, stratum, smp.time))
            }
            Material::Mirror { reflectance } => {
                let w = weight * reflectance;
                if !can_recurse || w.max_element() < threshold {
                    return Vec3A::ZERO;
                }
                let r = spawn(sh.p, ng, reflect(d, ns));
                reflectance * self.radiance(&r, depth + 1, w, sampler, smp, None)
            }
            Material::Dielectric {
                ior,
                absorption,
                cauchy,
            } => {
                let ior = Material::ior_at(ior, cauchy, smp.lambda);
                // Beer–Lambert over the segment just travelled inside the medium
                let att = if front {
                    Vec3A::ONE
                } else {
                    beer_lambert(absorption, arrival.t)
                };
                if !can_recurse {
                    return Vec3A::ZERO;
                }
                let eta = if front { ior } else { 1.0 / ior }; // n_transmitted / n_incident
                // a refraction the shading normal bends below the surface reflects instead, as TIR
                let t = refract(d, ns, eta).filter(|t| t.dot(ng) < 0.0);
                let f = if t.is_some() {
                    fresnel_dielectric((-d.dot(ns)).max(0.0), eta)
                } else {
                    1.0
                };
                let mut l = Vec3A::ZERO;
                let wr = weight * att * f;
                if wr.max_element() >= threshold {
                    let r = spawn(sh.p, ng, reflect(d, ns));
                    l += f * self.radiance(&r, depth + 1, wr, sampler, smp, None);
                }
                // radiance crossing an interface scales by (n_incident / n_transmitted)^2
                let tscale = (1.0 - f) / (eta * eta);
                let wt = weight * att * tscale;
                if let Some(t) = t.filter(|_| wt.max_element() >= threshold) {
                    let r = spawn(sh.p, -ng, t);
                    l += tscale * self.radiance(&r, depth + 1, wt, sampler, smp, None);
                }
                att * l
            }
        }
    }

    /// Irradiance the light pass left at a diffuse point (zero when forward-only). Seen
    /// directly on a flat, static surface whose texel under the camera sample's film cell
    /// (`stratum`) is smaller than the cell projected onto it, it is the mean over 2x2
    /// stratified points of the cell, each projected onto the surface's plane, where the camera
    /// sees the surface there at shutter fraction `time`, and the hit point's own value where
    /// not. Both the choice (made per cell, from its centre) and the stand-in keep the
    /// expectation of the hit-point lookup, the box filter over the pixel: a caustic sharper
    /// than the cell costs less noise and no extra camera rays, only visibility tests.
    #[inline]
    fn caustic(&self, arrival: &Arrival, stratum: Option<&Stratum>, time: f32) -> Vec3A {
        let Some(lighting) = self.lighting else {
            return Vec3A::ZERO;
        };
        let (layout, e) = (lighting.layout(), lighting.texels());
        let (sh, front) = (&arrival.sh, arrival.front);
        let shape = self.scene.accel.shape(sh);
        let local = sh.info.local;
        let Some((patch, u, v)) = layout.coords(shape, &sh.info, sh.local_p, front) else {
            return Vec3A::ZERO;
        };
        let own = layout.filtered(e, patch, local, u, v);
        let Some(st) = stratum.filter(|_| shape.is_flat() && sh.mover == STATIC) else {
            return own;
        };
        let (s, camera, ng) = (&self.scene.settings, &self.scene.camera, arrival.ng);
        // film point -> (ray origin, unit direction, distance, texel coords) where its ray meets
        // the surface
        let onto = |fx: f32, fy: f32| {
            let (o, dir) = camera.film_ray(fx, fy, s.width, s.height, st.lens);
            let t = (sh.p - o).dot(ng) / dir.dot(ng);
            let len = dir.length();
            (t > 0.0 && t.is_finite())
                .then(|| layout.flat_coords(shape, &sh.info, o + t * dir, front))
                .flatten()
                .map(|c| (o, dir / len, t * len, c))
        };
        let half = 0.5 * st.side;
        let fine = onto(st.x + half, st.y + half).is_none_or(|(_, d, dist, (p, u, v))| {
            let cell = camera.pixel_footprint(d, dist, d.dot(ng).abs(), s.width, s.height);
            cell * st.side * st.side > layout.areas[layout.texel(p, local, u, v)]
        });
        if !fine {
            return own;
        }
        let sub = st.side / FOOTPRINT_SIDE as f32;
        let mut sum = Vec3A::ZERO;
        for i in 0..FOOTPRINT_SIDE * FOOTPRINT_SIDE {
            let (jx, jy) = hash_2d(st.key ^ i as u64);
            let fx = st.x + ((i % FOOTPRINT_SIDE) as f32 + jx) * sub;
            let fy = st.y + ((i / FOOTPRINT_SIDE) as f32 + jy) * sub;
            let seen = onto(fx, fy).filter(|&(o, d, dist, _)| {
                // hidden behind something nearer (a silhouette in the cell): not seen
                let sight = Ray::new(o, d, 0.0, dist * (1.0 - 1e-4));
                !self.scene.accel.occluded(&sight, time)
            });
            sum += seen.map_or(own, |(_, _, _, (p, u, v))| {
                layout.filtered(e, p, local, u, v)
            });
        }
        sum / (FOOTPRINT_SIDE * FOOTPRINT_SIDE) as f32
    }
}

/// A secondary ray from `p`, offset toward the side of `side_normal`.
#[inline]
fn spawn(p: Vec3A, side_normal: Vec3A, dir: Vec3A) -> Ray {
    Ray::new(offset_origin(p, side_normal), dir, 0.0, f32::INFINITY)
}
