//! Ray–parallelogram intersection.

use super::within;
use glam::Vec3A;
use obvhs::{aabb::Aabb, ray::Ray};

/// The parallelogram `origin + a*edge_u + b*edge_v`, a, b in [0, 1]; normal along `edge_u x edge_v`.
#[derive(Clone, Copy, Debug)]
pub struct Quad {
    /// One corner.
    pub origin: Vec3A,
    /// First edge from `origin`.
    pub edge_u: Vec3A,
    /// Second edge from `origin`.
    pub edge_v: Vec3A,
}

impl Quad {
    /// Hit distance, or infinity; edge-parallel rays miss.
    #[inline]
    pub fn intersect(&self, ray: &Ray) -> f32 {
        self.intersect_uv(ray).map_or(f32::INFINITY, |h| h.0)
    }

    /// Hit distance and the (a, b) coordinates of the hit along the two edges.
    #[inline]
    pub fn intersect_uv(&self, ray: &Ray) -> Option<(f32, f32, f32)> {
        let n = self.edge_u.cross(self.edge_v);
        let denom = n.dot(ray.direction);
        if denom == 0.0 {
            return None;
        }
        let t = within(ray, (self.origin - ray.origin).dot(n) / denom);
        if !t.is_finite() {
            return None;
        }
        let q = ray.origin + ray.direction * t - self.origin;
        let inv = 1.0 / n.length_squared();
        let a = q.cross(self.edge_v).dot(n) * inv;
        let b = self.edge_u.cross(q).dot(n) * inv;
        ((0.0..=1.0).contains(&a) && (0.0..=1.0).contains(&b)).then_some((t, a, b))
    }

    /// Unit normal.
    pub fn normal(&self) -> Vec3A {
        self.edge_u.cross(self.edge_v).normalize()
    }

    /// Area (m^2).
    pub fn area(&self) -> f32 {
        self.edge_u.cross(self.edge_v).length()
    }

    /// Bounds.
    pub fn aabb(&self) -> Aabb {
        let mut b = Aabb::from_point(self.origin);
        for p in [
            self.origin + self.edge_u,
            self.origin + self.edge_v,
            self.origin + self.edge_u + self.edge_v,
        ] {
            b.extend(p);
        }
        b
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn hits_inside_misses_outside_and_parallel() {
        let q = Quad {
            origin: Vec3A::new(-1.0, 0.0, -1.0),
            edge_u: Vec3A::new(0.0, 0.0, 2.0),
            edge_v: Vec3A::new(2.0, 0.0, 0.0),
        };
        assert!((q.normal() - Vec3A::Y).length() < 1e-6);
        let down = |x: f32, z: f32| Ray::new_inf(Vec3A::new(x, 2.0, z), Vec3A::NEG_Y);
        let (t, a, b) = q.intersect_uv(&down(0.5, 0.0)).unwrap();
        assert!((t - 2.0).abs() < 1e-6 && (a - 0.5).abs() < 1e-6 && (b - 0.75).abs() < 1e-6);
        assert!(q.intersect(&down(1.01, 0.0)).is_infinite());
        assert!(
            q.intersect(&Ray::new_inf(Vec3A::new(0.0, 0.0, 0.0), Vec3A::X))
                .is_infinite()
        );
    }
}
