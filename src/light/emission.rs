//! Photons in every direction a light sends light, and its total power: the light tracer's
//! emission.

use super::Light;
use crate::geometry::{Sphere, offset_origin};
use crate::sampling::{cosine_hemisphere, to_frame, uniform_sphere};
use glam::Vec3A;
use obvhs::ray::Ray;
use rand::{RngExt, rngs::SmallRng};
use std::f32::consts::PI;

impl Light {
    /// Total power (W) the light emits (directional: through the disc across `world`).
    pub fn power(&self, world: &Sphere) -> Vec3A {
        match *self {
            Light::Point { intensity, .. } => intensity * 4.0 * PI,
            Light::Spot {
                intensity, cutoff, ..
            } => intensity * (2.0 * PI * (1.0 - cutoff.cos())),
            Light::Directional { irradiance, .. } => irradiance * PI * world.radius * world.radius,
            Light::Sphere { sphere, radiance } => {
                radiance * PI * 4.0 * PI * sphere.radius * sphere.radius
            }
            Light::Quad { quad, radiance } => radiance * PI * quad.area(),
        }
    }

    /// A photon leaving the light in any direction it emits (directional: from the disc
    /// across `world`, upstream of it): its ray and flux (W), whose mean is `power`.
    pub fn emit(&self, world: &Sphere, rng: &mut SmallRng) -> (Ray, Vec3A) {
        let u2 = |rng: &mut SmallRng| (rng.random::<f32>(), rng.random::<f32>());
        match *self {
            Light::Point {
                position,
                intensity,
            } => (
                Ray::new_inf(position, uniform_sphere(u2(rng))),
                intensity * 4.0 * PI,
            ),
            Light::Spot {
                position,
                axis,
                intensity,
                cutoff,
                beam,
            } => {
                let omc = 1.0 - cutoff.cos();
                let cos = 1.0 - rng.random::<f32>() * omc;
                let sin = (1.0 - cos * cos).max(0.0).sqrt();
                let phi = 2.0 * PI * rng.random::<f32>();
                let d =
                    to_frame(axis, Vec3A::new(sin * phi.cos(), sin * phi.sin(), cos)).normalize();
                (
                    Ray::new_inf(position, d),
                    intensity * Light::spot_falloff(axis, cutoff, beam, d) * 2.0 * PI * omc,
                )
            }
            Light::Directional {
                direction,
                irradiance,
            } => {
                let r = world.radius * rng.random::<f32>().sqrt();
                let phi = 2.0 * PI * rng.random::<f32>();
                let x = world.center
                    + to_frame(direction, Vec3A::new(r * phi.cos(), r * phi.sin(), 0.0))
                    - direction * world.radius;
                (
                    Ray::new_inf(x, direction),
                    irradiance * PI * world.radius * world.radius,
                )
            }
            Light::Sphere { sphere, radiance } => {
                let n = uniform_sphere(u2(rng));
                let y = sphere.center + n * sphere.radius;
                (
                    Ray::new_inf(offset_origin(y, n), cosine_hemisphere(n, u2(rng))),
                    radiance * PI * 4.0 * PI * sphere.radius * sphere.radius,
                )
            }
            Light::Quad { quad, radiance } => {
                let y = quad.origin
                    + quad.edge_u * rng.random::<f32>()
                    + quad.edge_v * rng.random::<f32>();
                let n = quad.normal();
                (
                    Ray::new_inf(offset_origin(y, n), cosine_hemisphere(n, u2(rng))),
                    radiance * PI * quad.area(),
                )
            }
        }
    }
}
