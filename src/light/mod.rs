//! Light sources, in the units of `docs/DESIGN.md`, and everything each kind does: the light
//! it sends to a point (shadow rays, `incident`), photons in every direction with its power (the
//! light tracer, `emission`) and photons aimed at the specular objects (the light pass, `aimed`).
//! A new kind of light is added here and nowhere else.

mod aimed;
mod beam;
mod cones;
mod directions;
mod emission;
mod incident;
mod wavefront_point;

pub use aimed::{Aim, geometry_pieces, specular_targets};
pub use beam::Beam;
pub use cones::Cones;
pub use directions::{Directions, Piece};
pub use wavefront_point::WavefrontPoint;

use crate::geometry::{Quad, Sphere};
use glam::Vec3A;

/// A light source. Area lights also appear as emitting geometry in the BVH.
#[derive(Clone, Copy, Debug)]
pub enum Light {
    /// Isotropic point light; `intensity` in W/sr.
    Point {
        /// Position (m).
        position: Vec3A,
        /// W/sr per channel.
        intensity: Vec3A,
    },
    /// Point light inside a cone, full inside `cos_beam`, falling linearly in angle to zero at
    /// the cutoff (the falloff of Mitsuba's `spot`).
    Spot {
        /// Position (m).
        position: Vec3A,
        /// Unit axis of the cone.
        axis: Vec3A,
        /// W/sr per channel on the axis.
        intensity: Vec3A,
        /// Cutoff half-angle (radians).
        cutoff: f32,
        /// Full-intensity half-angle (radians), <= cutoff.
        beam: f32,
    },
    /// Parallel light; `irradiance` in W/m^2 across the beam.
    Directional {
        /// Unit direction the light travels.
        direction: Vec3A,
        /// W/m^2 per channel.
        irradiance: Vec3A,
    },
    /// Lambertian sphere; `radiance` in W sr^-1 m^-2.
    Sphere {
        /// The emitting sphere.
        sphere: Sphere,
        /// Radiance per channel.
        radiance: Vec3A,
    },
    /// One-sided Lambertian parallelogram, emitting toward `edge_u x edge_v`.
    Quad {
        /// The emitting quad.
        quad: Quad,
        /// Radiance per channel.
        radiance: Vec3A,
    },
}

impl Light {
    /// Spot falloff factor for a unit direction `d` leaving the light.
    #[inline]
    pub fn spot_falloff(axis: Vec3A, cutoff: f32, beam: f32, d: Vec3A) -> f32 {
        let cos = axis.dot(d);
        if cos <= cutoff.cos() {
            return 0.0;
        }
        if cos >= beam.cos() || cutoff <= beam {
            return 1.0;
        }
        ((cutoff - cos.clamp(-1.0, 1.0).acos()) / (cutoff - beam)).clamp(0.0, 1.0)
    }

    /// Whether the light has a surface (its shadow rays sample points on it: soft shadows).
    #[inline]
    pub fn is_area(&self) -> bool {
        matches!(self, Light::Sphere { .. } | Light::Quad { .. })
    }

    /// Radiance an area light's surface sends along `d` toward the viewer (`front`: the ray hit
    /// the outside); point-like lights have no surface.
    #[inline]
    pub fn emitted(&self, d: Vec3A, front: bool) -> Vec3A {
        match self {
            Light::Sphere { radiance, .. } if front => *radiance,
            Light::Quad { quad, radiance } if d.dot(quad.normal()) < 0.0 => *radiance,
            _ => Vec3A::ZERO,
        }
    }
}

/// `v` per channel times `k`, in f64.
#[inline]
pub(super) fn scaled(v: Vec3A, k: f64) -> [f64; 3] {
    [v.x as f64 * k, v.y as f64 * k, v.z as f64 * k]
}
