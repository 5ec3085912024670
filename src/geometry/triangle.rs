//! Watertight ray–triangle intersection (Woop, Benthin and Wald, JCGT 2013).

use super::within;
use glam::{Mat3A, Vec3A};
use obvhs::{aabb::Aabb, ray::Ray};

/// A triangle by its three vertices; the normal follows the winding `(v1-v0) x (v2-v0)`.
#[derive(Clone, Copy, Debug)]
pub struct Triangle {
    /// First vertex.
    pub v0: Vec3A,
    /// Second vertex.
    pub v1: Vec3A,
    /// Third vertex.
    pub v2: Vec3A,
}

/// The per-ray shear of the watertight test: maps `p - origin` into a frame where the ray runs
/// along +z through (0, 0). Computed once per ray, shared by every triangle it meets.
#[derive(Clone, Copy, Debug)]
pub struct RayShear {
    m: Mat3A,
    origin: Vec3A,
}

impl RayShear {
    /// A shear for rays that meet no triangle (no other shape reads it).
    pub const UNUSED: RayShear = RayShear {
        m: Mat3A::IDENTITY,
        origin: Vec3A::ZERO,
    };

    /// The shear for `ray` (direction need not be unit, but must be non-zero).
    #[inline]
    pub fn new(ray: &Ray) -> Self {
        let d = ray.direction;
        let a = d.abs();
        let kz = if a.x > a.y {
            if a.x > a.z { 0 } else { 2 }
        } else if a.y > a.z {
            1
        } else {
            2
        };
        let (mut kx, mut ky) = ((kz + 1) % 3, (kz + 2) % 3);
        if d[kz] < 0.0 {
            std::mem::swap(&mut kx, &mut ky);
        }
        let e = |k: usize| Vec3A::AXES[k];
        let (sx, sy, sz) = (d[kx] / d[kz], d[ky] / d[kz], 1.0 / d[kz]);
        let rows = [e(kx) - sx * e(kz), e(ky) - sy * e(kz), sz * e(kz)];
        RayShear {
            m: Mat3A::from_cols(rows[0], rows[1], rows[2]).transpose(),
            origin: ray.origin,
        }
    }
}

impl Triangle {
    /// Hit distance and barycentrics `(t, b1, b2)` with `P = (1-b1-b2) v0 + b1 v1 + b2 v2`.
    /// Watertight: a ray through a shared edge or vertex hits at least one of the triangles.
    #[inline]
    pub fn intersect(&self, ray: &Ray, shear: &RayShear) -> Option<(f32, f32, f32)> {
        let a = shear.m * (self.v0 - shear.origin);
        let b = shear.m * (self.v1 - shear.origin);
        let c = shear.m * (self.v2 - shear.origin);
        let mut u = c.x * b.y - c.y * b.x;
        let mut v = a.x * c.y - a.y * c.x;
        let mut w = b.x * a.y - b.y * a.x;
        if u == 0.0 || v == 0.0 || w == 0.0 {
            let f = |p: Vec3A, q: Vec3A| (p.x as f64 * q.y as f64 - p.y as f64 * q.x as f64) as f32;
            u = f(c, b);
            v = f(a, c);
            w = f(b, a);
        }
        if (u < 0.0 || v < 0.0 || w < 0.0) && (u > 0.0 || v > 0.0 || w > 0.0) {
            return None;
        }
        let det = u + v + w;
        if det == 0.0 {
            return None;
        }
        let t = within(ray, (u * a.z + v * b.z + w * c.z) / det);
        t.is_finite().then(|| (t, v / det, w / det))
    }

    /// Unit geometric normal.
    pub fn normal(&self) -> Vec3A {
        (self.v1 - self.v0).cross(self.v2 - self.v0).normalize()
    }

    /// Area (m^2).
    pub fn area(&self) -> f32 {
        0.5 * (self.v1 - self.v0).cross(self.v2 - self.v0).length()
    }

    /// Bounds.
    pub fn aabb(&self) -> Aabb {
        Aabb::new(
            self.v0.min(self.v1).min(self.v2),
            self.v0.max(self.v1).max(self.v2),
        )
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use rand::{RngExt, SeedableRng, rngs::SmallRng};

    fn hit(tri: &Triangle, o: Vec3A, d: Vec3A) -> Option<(f32, f32, f32)> {
        let ray = Ray::new_inf(o, d.normalize());
        tri.intersect(&ray, &RayShear::new(&ray))
    }

    #[test]
    fn barycentrics_reconstruct_the_hit_point() {
        let tri = Triangle {
            v0: Vec3A::new(-1.0, -1.0, 0.0),
            v1: Vec3A::new(1.0, -1.0, 0.0),
            v2: Vec3A::new(0.0, 1.0, 0.0),
        };
        let o = Vec3A::new(0.1, 0.2, 3.0);
        let d = Vec3A::new(0.05, -0.1, -1.0).normalize();
        let (t, b1, b2) = hit(&tri, o, d).unwrap();
        let p = (1.0 - b1 - b2) * tri.v0 + b1 * tri.v1 + b2 * tri.v2;
        assert!((p - (o + d * t)).length() < 1e-5);
        assert!(hit(&tri, o, -d).is_none());
    }

    #[test]
    fn shared_edges_leak_no_rays() {
        // A fan of triangles around a centre: every ray through the fan's interior must hit one.
        let n = 7;
        let c = Vec3A::new(0.3, 0.1, 0.0);
        let rim = |k: usize| {
            let a = k as f32 / n as f32 * std::f32::consts::TAU;
            Vec3A::new(a.cos(), a.sin(), 0.05 * (3.0 * a).sin())
        };
        let tris: Vec<Triangle> = (0..n)
            .map(|k| Triangle {
                v0: c,
                v1: rim(k),
                v2: rim(k + 1),
            })
            .collect();
        let mut rng = SmallRng::seed_from_u64(7);
        let o = Vec3A::new(0.01, -0.02, 4.0);
        for _ in 0..20000 {
            // aim at points exactly on the shared edges (centre to rim vertex)
            let k = rng.random_range(0..n);
            let s: f32 = rng.random_range(0.0..0.9);
            let target = c + (rim(k) - c) * s;
            let d = target - o;
            assert!(
                tris.iter().any(|t| hit(t, o, d).is_some()),
                "leak at {target}"
            );
        }
    }
}
