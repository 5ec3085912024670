//! A light's caustic wavefront: the map from the unit square onto its emission domain
//! around a target (a cone's tangent plane, or a square across a beam), each point's ray
//! and flux density, and the measure of a wavefront triangle.

use super::cones::{cone, cones_covering, discs_covering};
use super::{Light, scaled};
use crate::geometry::Sphere;
use crate::sampling::to_frame;
use glam::{DVec3, Vec3A};
use obvhs::ray::Ray;

impl Light {
    /// Whether `wavefront_point` covers this light: point, spot and directional lights, whose
    /// caustics are deterministic functions of the emission direction or beam position.
    pub fn has_wavefront(&self) -> bool {
        matches!(
            self,
            Light::Point { .. } | Light::Spot { .. } | Light::Directional { .. }
        )
    }

    /// Point (u, v) of the unit square on this light's wavefront toward `targets[target]`
    /// (directional: from upstream of `world`), or None for lights without wavefronts and
    /// for a cone too wide for its map (the light within 15 degrees of inside the target's
    /// bounding sphere). Point and spot lights map the square onto the tangent plane of the
    /// cone around the target (gnomonic: straight lines there are great circles, so a
    /// triangle of the square is a spherical triangle of directions whose solid angle is
    /// exact); directional lights map it onto the square across the beam around the disc
    /// that covers the target (affine). Points outside the cone or the disc carry no ray.
    pub fn wavefront_point(
        &self,
        targets: &[Sphere],
        target: usize,
        world: &Sphere,
        (u, v): (f64, f64),
    ) -> Option<WavefrontPoint> {
        let (x, y) = (2.0 * u - 1.0, 2.0 * v - 1.0);
        let t = &targets[target];
        let cone_point = |position: Vec3A| {
            let (axis, omc) = cone(position, t);
            let cos_max = 1.0 - omc;
            if cos_max < (75f64).to_radians().cos() {
                return None;
            }
            let tan_max = (1.0 - cos_max * cos_max).sqrt() / cos_max;
            let (axis, (t1, t2)) = (axis.as_dvec3(), frame_f64(axis));
            let dir = (axis + (x * t1 + y * t2) * tan_max).normalize();
            let inside = 1.0 - axis.dot(dir) <= omc * (1.0 + 1e-9);
            Some((
                dir,
                inside,
                cones_covering(position, targets, dir.as_vec3a()),
            ))
        };
        match *self {
            Light::Point {
                position,
                intensity,
            } => {
                let (dir, inside, m) = cone_point(position)?;
                let ray = Ray::new(position, dir.as_vec3a(), 0.0, f32::INFINITY);
                Some(WavefrontPoint {
                    at: dir,
                    ray: inside.then(|| (ray, scaled(intensity, 1.0 / m as f64), m)),
                })
            }
            Light::Spot {
                position,
                axis,
                intensity,
                cutoff,
                beam,
            } => {
                let (dir, inside, m) = cone_point(position)?;
                let f = Light::spot_falloff(axis, cutoff, beam, dir.as_vec3a()) as f64;
                let ray = Ray::new(position, dir.as_vec3a(), 0.0, f32::INFINITY);
                Some(WavefrontPoint {
                    at: dir,
                    ray: (inside && f > 0.0).then(|| (ray, scaled(intensity, f / m as f64), m)),
                })
            }
            Light::Directional {
                direction,
                irradiance,
            } => {
                let (t1, t2) = frame_f64(direction);
                let r = t.radius as f64;
                let at = t.center.as_dvec3() + (x * t1 + y * t2) * r;
                let p = at.as_vec3a();
                let m = discs_covering(targets, direction, p);
                let back = (p - world.center).dot(direction) + world.radius;
                let ray = Ray::new(p - direction * back.max(0.0), direction, 0.0, f32::INFINITY);
                Some(WavefrontPoint {
                    at,
                    ray: (x * x + y * y <= 1.0)
                        .then(|| (ray, scaled(irradiance, 1.0 / m as f64), m)),
                })
            }
            Light::Sphere { .. } | Light::Quad { .. } => None,
        }
    }

    /// The measure of the wavefront triangle whose corners are at `a`, `b`, `c`
    /// (`WavefrontPoint::at`): the solid angle of the spherical triangle of directions from a
    /// point or spot light (Van Oosterom and Strackee), the area across a directional beam.
    pub fn wavefront_measure(&self, a: DVec3, b: DVec3, c: DVec3) -> f64 {
        match self {
            Light::Point { .. } | Light::Spot { .. } => {
                let det = a.dot(b.cross(c)).abs();
                2.0 * det.atan2(1.0 + a.dot(b) + b.dot(c) + c.dot(a))
            }
            _ => 0.5 * (b - a).cross(c - a).length(),
        }
    }
}

/// A point of a light's wavefront (`Light::wavefront_point`).
#[derive(Clone, Copy, Debug)]
pub struct WavefrontPoint {
    /// Where it lies on the emission domain: the unit direction (point and spot lights) or
    /// the point across the beam (directional lights).
    pub at: DVec3,
    /// Its ray, the light's flux density there (W/sr or W/m^2 per channel, shared among the
    /// m targets' wavefronts that cover it) and m; None outside the cone or disc.
    pub ray: Option<(Ray, [f64; 3], usize)>,
}

/// Two unit vectors completing `w` (unit) to an orthonormal frame, in f64.
fn frame_f64(w: Vec3A) -> (DVec3, DVec3) {
    (
        to_frame(w, Vec3A::X).as_dvec3().normalize(),
        to_frame(w, Vec3A::Y).as_dvec3().normalize(),
    )
}
