//! Ray–plane intersection.

use super::within;
use glam::Vec3A;
use obvhs::ray::Ray;

/// An infinite plane through `point` with unit `normal`.
#[derive(Clone, Copy, Debug)]
pub struct Plane {
    /// A point on the plane.
    pub point: Vec3A,
    /// Unit normal.
    pub normal: Vec3A,
}

impl Plane {
    /// Hit distance, or infinity. A ray parallel to the plane misses (never NaN).
    #[inline]
    pub fn intersect(&self, ray: &Ray) -> f32 {
        let denom = self.normal.dot(ray.direction);
        if denom == 0.0 || !denom.is_finite() {
            return f32::INFINITY;
        }
        let t = (self.point - ray.origin).dot(self.normal) / denom;
        if t.is_nan() {
            f32::INFINITY
        } else {
            within(ray, t)
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn parallel_and_grazing_rays_give_no_nan() {
        let p = Plane {
            point: Vec3A::ZERO,
            normal: Vec3A::Y,
        };
        let parallel = Ray::new_inf(Vec3A::new(0.0, 1.0, 0.0), Vec3A::X);
        assert_eq!(p.intersect(&parallel), f32::INFINITY);
        let in_plane = Ray::new_inf(Vec3A::ZERO, Vec3A::X);
        assert_eq!(p.intersect(&in_plane), f32::INFINITY);
        let grazing = Ray::new_inf(
            Vec3A::new(0.0, 1.0, 0.0),
            Vec3A::new(1.0, -1e-7, 0.0).normalize(),
        );
        let t = p.intersect(&grazing);
        assert!(!t.is_nan() && t > 1e6, "{t}");
    }
}
