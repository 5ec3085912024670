//! Direct irradiance at a diffuse point: one shadow ray per light (area lights sampled by
//! solid angle or area, so soft shadows). Shared by the eye pass and the path tracer.

use crate::geometry::offset_origin;
use crate::sampling::{sample_quad, sample_sphere_cone};
use crate::scene::{Light, Scene};
use glam::Vec3A;
use obvhs::ray::Ray;

/// Shadow rays stop this fraction short of the light, so its own surface never occludes it.
const SHADOW_GAP: f32 = 1e-4;

/// Irradiance at a diffuse point from every light, through shadow rays. Specular objects
/// block shadow rays. `ng`, `ns` face the side the light is gathered on; `time` is the
/// shutter fraction the shadow rays see the scene at; `sample(i)` gives the 2D sample for
/// light `i`.
pub fn irradiance(
    scene: &Scene,
    p: Vec3A,
    ng: Vec3A,
    ns: Vec3A,
    time: f32,
    mut sample: impl FnMut(usize) -> (f32, f32),
) -> Vec3A {
    let origin = offset_origin(p, ng);
    let mut e = Vec3A::ZERO;
    for (i, light) in scene.lights.iter().enumerate() {
        let toward = |wi: Vec3A| ns.dot(wi).max(0.0) * (ng.dot(wi) > 0.0) as u8 as f32;
        // a point or spot light: intensity x cos / r^2 where visible, times the spot's falloff
        let point_like = |position: Vec3A, intensity: Vec3A, falloff: f32| {
            let v = position - p;
            let dist = v.length();
            let wi = v / dist;
            let c = toward(wi) * falloff;
            if c > 0.0 && visible(scene, origin, wi, dist, time) {
                intensity * c / (dist * dist)
            } else {
                Vec3A::ZERO
            }
        };
        e += match *light {
            Light::Point {
                position,
                intensity,
            } => point_like(position, intensity, 1.0),
            Light::Spot {
                position,
                axis,
                intensity,
                cutoff,
                beam,
            } => {
                let wi = (position - p).normalize_or_zero();
                point_like(
                    position,
                    intensity,
                    Light::spot_falloff(axis, cutoff, beam, -wi),
                )
            }
            Light::Directional {
                direction,
                irradiance,
            } => {
                let wi = -direction;
                let c = toward(wi);
                if c > 0.0 && visible(scene, origin, wi, f32::INFINITY, time) {
                    irradiance * c
                } else {
                    Vec3A::ZERO
                }
            }
            Light::Sphere { sphere, radiance } => {
                let u = sample(i);
                match sample_sphere_cone(p, &sphere, u) {
                    Some((wi, dist, pdf)) => {
                        let c = toward(wi);
                        if c > 0.0 && visible(scene, origin, wi, dist * (1.0 - SHADOW_GAP), time) {
                            radiance * c / pdf
                        } else {
                            Vec3A::ZERO
                        }
                    }
                    None => Vec3A::ZERO,
                }
            }
            Light::Quad { quad, radiance } => {
                let y = sample_quad(&quad, sample(i));
                let v = y - p;
                let dist2 = v.length_squared();
                let dist = dist2.sqrt();
                let wi = v / dist;
                let cos_l = -quad.normal().dot(wi);
                let c = toward(wi);
                if c > 0.0
                    && cos_l > 0.0
                    && visible(scene, origin, wi, dist * (1.0 - SHADOW_GAP), time)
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

/// True when nothing lies between `origin` and `dist` along `wi` at shutter fraction `time`.
#[inline]
pub fn visible(scene: &Scene, origin: Vec3A, wi: Vec3A, dist: f32, time: f32) -> bool {
    !scene.accel.occluded(&Ray::new(origin, wi, 0.0, dist), time)
}

/// Radiance an area light's surface sends along `d` toward the viewer (`front`: the ray hit
/// the outside); point-like lights have no surface.
#[inline]
pub fn emitted(light: &Light, d: Vec3A, front: bool) -> Vec3A {
    match light {
        Light::Sphere { radiance, .. } if front => *radiance,
        Light::Quad { quad, radiance } if d.dot(quad.normal()) < 0.0 => *radiance,
        _ => Vec3A::ZERO,
    }
}
