//! The eye pass: Whitted recursion from the camera, with shadow rays, mirror reflection,
//! Fresnel-weighted dielectric reflection and refraction, Beer–Lambert absorption and the
//! lecture's adaptive cut-off on each branch's weight.

use crate::accel::{Arrival, STATIC};
use crate::direct_light;
use crate::footprint::{self, Sight};
use crate::geometry::offset_origin;
use crate::image_io::Image;
use crate::lightmap::Irradiance;
use crate::optics::{Interface, beer_lambert, reflect};
use crate::ray_differential::Differential;
use crate::sampling::{FIRST_LIGHT_DIM, LENS_DIM, PathSample, PixelSampler, stream};
use crate::scene::FilmRays;
use crate::scene::{Material, Scene};
use glam::Vec3A;
use obvhs::ray::Ray;
use std::f32::consts::FRAC_1_PI;

/// The least weight on the pixel a branch after mirrors or glass needs for its footprint to be
/// integrated (`EyePass::bounce`).
const FOOTPRINT_WEIGHT: f32 = 0.2;

/// How many times the camera's solid angle per pixel a chain may spread a pixel's rays over
/// and keep its first-order footprint (`EyePass::bounce`).
const MAX_SPREAD: f32 = 16.0;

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

/// The pixels `at` of the image `render` would make (in parallel, in their order): what a
/// time budget's probe times, at the image's own resolution, so that each pixel covers as
/// many texels as it will.
pub fn pixels(scene: &Scene, lighting: Option<&Irradiance>, at: &[(u32, u32)]) -> Vec<Vec3A> {
    use rayon::prelude::*;
    let eye = EyePass { scene, lighting };
    at.par_iter().map(|&(x, y)| eye.pixel(x, y)).collect()
}

/// The film cell a camera sample is jittered in (film coordinates), the sample's film point
/// and its lens sample.
struct Stratum {
    x: f32,
    y: f32,
    side: f32,
    at: (f32, f32),
    lens: (f32, f32),
}

/// What is known of a ray's footprint: its camera sample's film cell, and after mirrors and
/// glass the ray's differentials (None: straight from the camera).
#[derive(Clone, Copy)]
struct Footprint<'a> {
    stratum: &'a Stratum,
    chain: Option<Differential>,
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
        let mut sampler = PixelSampler::with_light_points(
            stream(s.seed, pixel),
            s.spp,
            s.light_samples_per_sample(),
        );
        let (spectral, moving) = (self.scene.spectral, self.scene.motion_blur);
        let mut sum = Vec3A::ZERO;
        for k in 0..s.spp {
            let (jx, jy) = sampler.get_2d(k, 0);
            let lens = sampler.get_2d(k, LENS_DIM);
            let at = (x as f32 + jx, y as f32 + jy);
            let ray = self
                .scene
                .camera
                .ray_through_lens(at.0, at.1, s.width, s.height, lens);
            let (cx, cy, side) = sampler.film_cell(k);
            let stratum = Stratum {
                x: x as f32 + cx,
                y: y as f32 + cy,
                side,
                at,
                lens,
            };
            let footprint = Footprint {
                stratum: &stratum,
                chain: None,
            };
            // with dispersion each sample carries one wavelength (weighted back to RGB), with
            // motion blur one time
            let (smp, w) = sampler.path_sample(k, spectral, moving);
            sum += w * self.radiance(&ray, 0, w, &mut sampler, smp, Some(footprint));
        }
        sum / s.spp as f32
    }

    /// Radiance arriving along `ray` for camera sample `smp` (its wavelength and time);
    /// `weight` is this branch's factor on the pixel; `footprint` is what is known of the
    /// ray's footprint (None where nothing is: moving or unsupported surfaces on the way).
    fn radiance(
        &self,
        ray: &Ray,
        depth: u32,
        weight: Vec3A,
        sampler: &mut PixelSampler,
        smp: PathSample,
        footprint: Option<Footprint>,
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
                    * (direct_light::irradiance(
                        scene,
                        sh.p,
                        (ng, ns),
                        smp.time,
                        sampler.light_points(),
                        |i, j| sampler.get_light_2d(smp.k, j, FIRST_LIGHT_DIM + i),
                    ) + self.lightmap(ray, &arrival, footprint, smp.time))
            }
            Material::Mirror { reflectance } => {
                let w = weight * reflectance;
                if !can_recurse || w.max_element() < threshold {
                    return Vec3A::ZERO;
                }
                let r = spawn(sh.p, ng, reflect(d, ns));
                let f = self.bounce(ray, &arrival, footprint, w, |c, dn| c.reflect(d, ns, dn));
                reflectance * self.radiance(&r, depth + 1, w, sampler, smp, f)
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
                let interface = Interface::new(d, ns, eta);
                let t = interface.refracted().filter(|t| t.dot(ng) < 0.0);
                let f = if t.is_some() {
                    interface.fresnel()
                } else {
                    1.0
                };
                let mut l = Vec3A::ZERO;
                let wr = weight * att * f;
                if wr.max_element() >= threshold {
                    let r = spawn(sh.p, ng, reflect(d, ns));
                    let fr =
                        self.bounce(ray, &arrival, footprint, wr, |c, dn| c.reflect(d, ns, dn));
                    l += f * self.radiance(&r, depth + 1, wr, sampler, smp, fr);
                }
                // radiance crossing an interface scales by (n_incident / n_transmitted)^2
                let tscale = (1.0 - f) / (eta * eta);
                let wt = weight * att * tscale;
                if let Some(t) = t.filter(|_| wt.max_element() >= threshold) {
                    let r = spawn(sh.p, -ng, t);
                    let ft = self.bounce(ray, &arrival, footprint, wt, |c, dn| {
                        c.refract(d, t, ns, eta, dn)
                    });
                    l += tscale * self.radiance(&r, depth + 1, wt, sampler, smp, ft);
                }
                att * l
            }
        }
    }

    /// Irradiance the light pass left at a diffuse point: caustic plus indirect (zero when
    /// forward-only).
    #[inline]
    fn lightmap(
        &self,
        ray: &Ray,
        arrival: &Arrival,
        footprint: Option<Footprint>,
        time: f32,
    ) -> Vec3A {
        let Some(lighting) = self.lighting else {
            return Vec3A::ZERO;
        };
        let sh = &arrival.sh;
        let shape = self.scene.accel.shape(sh);
        // the caustic and the indirect texels share patches and (u, v): one lookup serves both
        let Some(at) = lighting
            .layout()
            .coords(shape, &sh.info, sh.local_p, arrival.front)
        else {
            return Vec3A::ZERO;
        };
        self.caustic(lighting, ray, arrival, at, footprint, time)
            + indirect(lighting, sh.info.local, at)
    }

    /// The caustic part of the lightmap at a diffuse point, hit by `ray`. Seen directly on a
    /// static surface, it is the exact film-space mean of the texels over the camera sample's
    /// film cell (`footprint::mean`): a caustic sharper than the cell costs no noise and no
    /// extra camera rays, only a visibility ray per quarter of the cell, at shutter fraction
    /// `time`. Seen after mirrors or glass (`footprint` with a chain), the same mean over the
    /// cell's first-order footprint from the ray's differentials.
    #[inline]
    fn caustic(
        &self,
        lighting: &Irradiance,
        ray: &Ray,
        arrival: &Arrival,
        (patch, u, v): (usize, f32, f32),
        footprint: Option<Footprint>,
        time: f32,
    ) -> Vec3A {
        let (layout, e) = (lighting.layout(), lighting.texels());
        let (sh, front) = (&arrival.sh, arrival.front);
        let shape = self.scene.accel.shape(sh);
        let smooth = || layout.filtered(e, patch, sh.info.local, u, v);
        let Some(fp) = footprint.filter(|_| sh.mover == STATIC) else {
            return smooth();
        };
        let Some(chart) = layout.chart(shape, &sh.info, sh.p, arrival.ng, front, (patch, u, v))
        else {
            return smooth();
        };
        let st = fp.stratum;
        let sight = match fp.chain {
            None => Sight::Camera(self.film_rays(st)),
            Some(chain) => Sight::Chain {
                at: st.at,
                dp: chain.transfer(ray.direction, arrival.t, arrival.ng).dp,
            },
        };
        let cell = footprint::Cell {
            x: st.x,
            y: st.y,
            side: st.side,
        };
        let accel = &self.scene.accel;
        footprint::mean(layout, e, &chart, sight, cell, |o, d, dist| {
            if chart.exact {
                // the point is on the primitive: seen unless something nearer hides it
                !accel.occluded(&Ray::new(o, d, 0.0, dist * (1.0 - 1e-4)), time)
            } else {
                // a tangent-plane point: seen where the sight ray meets this primitive's side
                accel
                    .arrive(&Ray::new(o, d, 0.0, f32::INFINITY), time)
                    .is_some_and(|a| {
                        (a.sh.info.patch, a.sh.info.local, a.front)
                            == (sh.info.patch, sh.info.local, front)
                    })
            }
        })
    }

    /// The camera rays of stratum `st`'s lens point.
    fn film_rays(&self, st: &Stratum) -> FilmRays {
        let s = &self.scene.settings;
        self.scene.camera.film_rays(s.width, s.height, st.lens)
    }

    /// The footprint of the ray leaving `arrival` (the hit of `ray`) with branch weight
    /// `weight` after a specular event that `turn` applies to the differentials at the hit,
    /// given the change of the (arrival-side) shading normal along each film axis; None where
    /// the surface moves or its normal's change is not known, for faint branches (weight
    /// under `FOOTPRINT_WEIGHT`: Fresnel reflections, light that bounced inside glass), whose
    /// sampling noise is as faint, and where the chain spreads the rays over more than
    /// `MAX_SPREAD` times the camera's solid angle; those read the lightmap at their hit.
    fn bounce<'a>(
        &self,
        ray: &Ray,
        arrival: &Arrival,
        footprint: Option<Footprint<'a>>,
        weight: Vec3A,
        turn: impl Fn(&Differential, [Vec3A; 2]) -> Differential,
    ) -> Option<Footprint<'a>> {
        let fp = footprint.filter(|_| weight.max_element() >= FOOTPRINT_WEIGHT)?;
        let st = fp.stratum;
        let camera = Differential::camera(&self.film_rays(st), st.at.0, st.at.1);
        let at_hit = fp
            .chain
            .unwrap_or(camera)
            .transfer(ray.direction, arrival.t, arrival.ng);
        let side = if arrival.front { 1.0 } else { -1.0 };
        let change = |k: usize| {
            let dn = self.scene.accel.normal_change(&arrival.sh, at_hit.dp[k])?;
            Some(side * dn)
        };
        let next = turn(&at_hit, [change(0)?, change(1)?]);
        // first order fails where the chain spreads a pixel's rays much wider than the camera
        // does (near a lens's rim): read at the hit there
        (next.spread() <= MAX_SPREAD * camera.spread()).then_some(Footprint {
            stratum: st,
            chain: Some(next),
        })
    }
}

/// The indirect part of `lighting` at (u, v) of `patch` (`local`: the triangle within a mesh
/// patch): bilinear on its own coarse texels, across adaptive refinement boundaries too.
#[inline]
fn indirect(lighting: &Irradiance, local: u32, (patch, u, v): (usize, f32, f32)) -> Vec3A {
    lighting
        .indirect()
        .map_or(Vec3A::ZERO, |i| i.smooth(patch, local, u, v))
}

/// A secondary ray from `p`, offset toward the side of `side_normal`.
#[inline]
fn spawn(p: Vec3A, side_normal: Vec3A, dir: Vec3A) -> Ray {
    Ray::new(offset_origin(p, side_normal), dir, 0.0, f32::INFINITY)
}
