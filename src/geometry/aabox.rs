//! Ray–box intersection for boxes with any orientation.

use super::within;
use glam::{Quat, Vec3A};
use obvhs::{aabb::Aabb, ray::Ray};

/// A box: centre, half extents along its own axes, and the rotation from box to world.
#[derive(Clone, Copy, Debug)]
pub struct OrientedBox {
    /// Centre (m).
    pub center: Vec3A,
    /// Half extents (m) along the box's local axes, all positive.
    pub half: Vec3A,
    /// Rotation from the box's frame to the world.
    pub rotation: Quat,
}

impl OrientedBox {
    /// Nearest hit in the ray's interval (entry, or exit when starting inside), or infinity.
    #[inline]
    pub fn intersect(&self, ray: &Ray) -> f32 {
        let inv = self.rotation.inverse();
        let o = Vec3A::from(inv * glam::Vec3::from(ray.origin - self.center));
        let d = Vec3A::from(inv * glam::Vec3::from(ray.direction));
        let inv_d = d.recip();
        let t0 = (-self.half - o) * inv_d;
        let t1 = (self.half - o) * inv_d;
        // NaN (0 * inf for a ray in a face's plane) is dropped by min/max: that slab then
        // does not constrain, which counts an edge-on ray as a grazing hit, never a NaN.
        let near = t0.min(t1).max_element();
        let far = t0.max(t1).min_element();
        if near > far {
            return f32::INFINITY;
        }
        let t = within(ray, near);
        if t.is_finite() { t } else { within(ray, far) }
    }

    /// Outward unit normal of the face nearest to `p`.
    pub fn normal(&self, p: Vec3A) -> Vec3A {
        let local = Vec3A::from(self.rotation.inverse() * glam::Vec3::from(p - self.center));
        let r = (local / self.half).abs();
        let axis = if r.x > r.y && r.x > r.z {
            0
        } else if r.y > r.z {
            1
        } else {
            2
        };
        let n = Vec3A::AXES[axis] * local[axis].signum();
        Vec3A::from(self.rotation * glam::Vec3::from(n))
    }

    /// Surface area (m^2).
    pub fn area(&self) -> f32 {
        let s = self.half * 2.0;
        2.0 * (s.x * s.y + s.y * s.z + s.z * s.x)
    }

    /// Bounds of the rotated box.
    pub fn aabb(&self) -> Aabb {
        let m = glam::Mat3A::from_quat(self.rotation);
        let ext = m.x_axis.abs() * self.half.x
            + m.y_axis.abs() * self.half.y
            + m.z_axis.abs() * self.half.z;
        Aabb::new(self.center - ext, self.center + ext)
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn rotated_box_hits_and_normals() {
        let b = OrientedBox {
            center: Vec3A::new(0.0, 0.0, -5.0),
            half: Vec3A::ONE,
            rotation: Quat::from_rotation_y(std::f32::consts::FRAC_PI_4),
        };
        let ray = Ray::new_inf(Vec3A::ZERO, Vec3A::NEG_Z);
        let t = b.intersect(&ray);
        assert!((t - (5.0 - 2f32.sqrt())).abs() < 1e-5, "{t}");
        let inside = Ray::new(Vec3A::new(0.0, 0.0, -5.0), Vec3A::Y, 1e-4, f32::INFINITY);
        assert!((b.intersect(&inside) - 1.0).abs() < 1e-5);
        assert!((b.normal(Vec3A::new(0.0, 1.0, -5.0)) - Vec3A::Y).length() < 1e-5);
        // axis-aligned edge-on ray along a face plane never gives NaN
        let flat = OrientedBox {
            rotation: Quat::IDENTITY,
            ..b
        };
        let edge = Ray::new_inf(Vec3A::new(1.0, 0.0, 0.0), Vec3A::NEG_Z);
        assert!(!flat.intersect(&edge).is_nan());
    }
}
