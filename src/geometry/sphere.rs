//! Ray–sphere intersection.

use super::within;
use glam::Vec3A;
use obvhs::{aabb::Aabb, ray::Ray};

/// A sphere by centre and radius.
#[derive(Clone, Copy, Debug)]
pub struct Sphere {
    /// Centre (m).
    pub center: Vec3A,
    /// Radius (m), positive.
    pub radius: f32,
}

impl Sphere {
    /// Nearest hit in the ray's interval, or infinity. Uses the cancellation-free discriminant
    /// of Haines et al. ("Precision Improvements for Ray/Sphere Intersection", Ray Tracing Gems).
    #[inline]
    pub fn intersect(&self, ray: &Ray) -> f32 {
        let f = ray.origin - self.center;
        let b = -f.dot(ray.direction);
        let l = f + b * ray.direction; // f minus its projection onto the ray
        let r2 = self.radius * self.radius;
        let disc = r2 - l.length_squared();
        if disc < 0.0 {
            return f32::INFINITY;
        }
        let c = f.length_squared() - r2;
        let q = b + b.signum() * disc.sqrt();
        if q == 0.0 {
            return within(ray, 0.0);
        }
        let (t0, t1) = (c / q, q);
        let (near, far) = if t0 < t1 { (t0, t1) } else { (t1, t0) };
        let t = within(ray, near);
        if t.is_finite() { t } else { within(ray, far) }
    }

    /// Bounds.
    pub fn aabb(&self) -> Aabb {
        Aabb::new(
            self.center - Vec3A::splat(self.radius),
            self.center + Vec3A::splat(self.radius),
        )
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn hits_front_then_back_from_inside() {
        let s = Sphere {
            center: Vec3A::new(0.0, 0.0, -5.0),
            radius: 1.0,
        };
        let ray = Ray::new_inf(Vec3A::ZERO, Vec3A::NEG_Z);
        assert!((s.intersect(&ray) - 4.0).abs() < 1e-6);
        let inside = Ray::new(
            Vec3A::new(0.0, 0.0, -5.0),
            Vec3A::NEG_Z,
            1e-4,
            f32::INFINITY,
        );
        assert!((s.intersect(&inside) - 1.0).abs() < 1e-6);
        let miss = Ray::new_inf(Vec3A::new(0.0, 1.001, 0.0), Vec3A::NEG_Z);
        assert!(s.intersect(&miss).is_infinite());
    }

    #[test]
    fn far_sphere_is_precise() {
        let s = Sphere {
            center: Vec3A::new(0.0, 0.0, -1.0e4),
            radius: 0.01,
        };
        let t = s.intersect(&Ray::new_inf(Vec3A::ZERO, Vec3A::NEG_Z));
        assert!((t - (1.0e4 - 0.01)).abs() < 2e-3, "{t}");
    }
}
