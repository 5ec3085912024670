//! Ray–cylinder intersection (an open tube: no caps).

use super::within;
use glam::Vec3A;
use obvhs::{aabb::Aabb, ray::Ray};

/// The side wall of a cylinder: base centre, unit axis, radius and height along the axis.
#[derive(Clone, Copy, Debug)]
pub struct Cylinder {
    /// Centre of the base circle (m).
    pub base: Vec3A,
    /// Unit axis from the base toward the top.
    pub axis: Vec3A,
    /// Radius (m).
    pub radius: f32,
    /// Height (m) along the axis.
    pub height: f32,
}

impl Cylinder {
    /// Nearest hit of the wall (from outside or inside) in the ray's interval, or infinity.
    #[inline]
    pub fn intersect(&self, ray: &Ray) -> f32 {
        let f = ray.origin - self.base;
        let fa = f.dot(self.axis);
        let da = ray.direction.dot(self.axis);
        let fp = f - fa * self.axis; // components perpendicular to the axis
        let dp = ray.direction - da * self.axis;
        let a = dp.length_squared();
        if a == 0.0 {
            return f32::INFINITY; // parallel to the axis: never meets the wall
        }
        let b = -fp.dot(dp);
        let l = fp + (b / a) * dp; // closest approach to the axis, without cancellation
        let disc = a * (self.radius * self.radius - l.length_squared());
        if disc < 0.0 {
            return f32::INFINITY;
        }
        let q = b + b.signum() * disc.sqrt();
        let c = fp.length_squared() - self.radius * self.radius;
        let (r0, r1) = (c / q, q / a);
        let (near, far) = if r0 < r1 { (r0, r1) } else { (r1, r0) };
        for t in [near, far] {
            let h = fa + t * da;
            if (0.0..=self.height).contains(&h) && within(ray, t).is_finite() {
                return t;
            }
        }
        f32::INFINITY
    }

    /// Outward unit normal at a point on the wall.
    pub fn normal(&self, p: Vec3A) -> Vec3A {
        let f = p - self.base;
        (f - f.dot(self.axis) * self.axis).normalize()
    }

    /// Area of the wall (m^2).
    pub fn area(&self) -> f32 {
        std::f32::consts::TAU * self.radius * self.height
    }

    /// Bounds of the tube.
    pub fn aabb(&self) -> Aabb {
        let top = self.base + self.axis * self.height;
        let ext = self.radius
            * (Vec3A::ONE - self.axis * self.axis)
                .max(Vec3A::ZERO)
                .powf(0.5);
        Aabb::new(self.base.min(top) - ext, self.base.max(top) + ext)
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn outside_inside_and_open_ends() {
        let c = Cylinder {
            base: Vec3A::ZERO,
            axis: Vec3A::Y,
            radius: 1.0,
            height: 1.0,
        };
        let side = Ray::new_inf(Vec3A::new(-3.0, 0.5, 0.0), Vec3A::X);
        assert!((c.intersect(&side) - 2.0).abs() < 1e-6);
        let inside = Ray::new(Vec3A::new(0.0, 0.5, 0.0), Vec3A::X, 1e-4, f32::INFINITY);
        assert!((c.intersect(&inside) - 1.0).abs() < 1e-6);
        assert!((c.normal(Vec3A::new(1.0, 0.5, 0.0)) - Vec3A::X).length() < 1e-6);
        let through_top = Ray::new_inf(Vec3A::new(0.2, 3.0, 0.0), Vec3A::NEG_Y);
        assert!(c.intersect(&through_top).is_infinite());
        // enters the open top, meets the wall from inside
        let slanted = Ray::new_inf(
            Vec3A::new(0.0, 1.5, 0.0),
            Vec3A::new(1.0, -1.0, 0.0).normalize(),
        );
        let t = c.intersect(&slanted);
        assert!((t - 2f32.sqrt() * 1.0).abs() < 1e-5, "{t}");
        let bb = c.aabb();
        assert!((bb.max - Vec3A::new(1.0, 1.0, 1.0)).length() < 1e-6);
    }
}
