//! The light each kind of light sends to a point: what the eye pass's and the path tracer's
//! shadow rays gather.

use super::Light;
use crate::sampling::{sample_quad, sample_sphere_cone};
use glam::Vec3A;

/// Shadow rays stop this fraction short of the light, so its own surface never occludes it.
const SHADOW_GAP: f32 = 1e-4;

impl Light {
    /// Irradiance this light gives the point `p` through one shadow ray. `toward(wi)` is the
    /// receiver's cosine for the incident direction `wi` (0 behind it); `visible(wi, dist)`
    /// casts the shadow ray; `sample()` gives an area light's 2D sample (called only for them).
    #[inline]
    pub fn irradiance_at(
        &self,
        p: Vec3A,
        toward: impl Fn(Vec3A) -> f32,
        visible: impl Fn(Vec3A, f32) -> bool,
        sample: impl FnOnce() -> (f32, f32),
    ) -> Vec3A {
        // a point or spot light: intensity x cos / r^2 where visible, times the spot's falloff
        let point_like = |position: Vec3A, intensity: Vec3A, falloff: f32| {
            let v = position - p;
            let dist = v.length();
            let wi = v / dist;
            let c = toward(wi) * falloff;
            if c > 0.0 && visible(wi, dist) {
                intensity * c / (dist * dist)
            } else {
                Vec3A::ZERO
            }
        };
        match *self {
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
                if c > 0.0 && visible(wi, f32::INFINITY) {
                    irradiance * c
                } else {
                    Vec3A::ZERO
                }
            }
            Light::Sphere { sphere, radiance } => match sample_sphere_cone(p, &sphere, sample()) {
                Some((wi, dist, pdf)) => {
                    let c = toward(wi);
                    if c > 0.0 && visible(wi, dist * (1.0 - SHADOW_GAP)) {
                        radiance * c / pdf
                    } else {
                        Vec3A::ZERO
                    }
                }
                None => Vec3A::ZERO,
            },
            Light::Quad { quad, radiance } => {
                let y = sample_quad(&quad, sample());
                let v = y - p;
                let dist2 = v.length_squared();
                let dist = dist2.sqrt();
                let wi = v / dist;
                let cos_l = -quad.normal().dot(wi);
                let c = toward(wi);
                if c > 0.0 && cos_l > 0.0 && visible(wi, dist * (1.0 - SHADOW_GAP)) {
                    radiance * (c * cos_l * quad.area() / dist2)
                } else {
                    Vec3A::ZERO
                }
            }
        }
    }
}
