//! Rigid motion of an object over the shutter, and the bounds it sweeps.

use glam::{Affine3A, Quat, Vec3A};
use obvhs::aabb::Aabb;

/// Rigid motion of an object over the shutter: at shutter fraction s in [0, 1], rotation by
/// s of `rotation` (slerp) about `pivot`, then translation by s x `translate`.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Motion {
    /// Point the rotation turns about (m).
    pub pivot: Vec3A,
    /// Displacement over the whole shutter (m).
    pub translate: Vec3A,
    /// Rotation over the whole shutter.
    pub rotation: Quat,
}

impl Motion {
    /// Object-to-world transform at shutter fraction `s`.
    #[inline]
    pub fn at(&self, s: f32) -> Affine3A {
        let r = Quat::IDENTITY.slerp(self.rotation, s);
        Affine3A::from_translation((self.pivot + s * self.translate).into())
            * Affine3A::from_quat(r)
            * Affine3A::from_translation((-self.pivot).into())
    }

    /// Bounds of `b` over the whole shutter (sampled at 17 instants, padded for the arcs).
    pub fn swept(&self, b: &Aabb) -> Aabb {
        let corners = |m: Affine3A| {
            (0..8).map(move |k| {
                m.transform_point3a(Vec3A::new(
                    [b.min.x, b.max.x][k & 1],
                    [b.min.y, b.max.y][k >> 1 & 1],
                    [b.min.z, b.max.z][k >> 2],
                ))
            })
        };
        let mut out = Aabb::empty();
        for i in 0..=16 {
            for p in corners(self.at(i as f32 / 16.0)) {
                out.extend(p);
            }
        }
        // a rotating corner bulges between samples by at most r (1 - cos(angle / 32))
        let (_, angle) = self.rotation.to_axis_angle();
        let pad = b.diagonal().length() * (1.0 - (angle / 32.0).cos()) + 1e-6;
        Aabb::new(out.min - Vec3A::splat(pad), out.max + Vec3A::splat(pad))
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn swept_bounds_hold_the_object_at_every_instant() {
        let m = Motion {
            pivot: Vec3A::new(0.0, 1.0, 0.0),
            translate: Vec3A::new(2.0, 0.0, 0.0),
            rotation: Quat::from_rotation_z(1.5),
        };
        let b = Aabb::new(Vec3A::new(-1.0, 0.5, -0.2), Vec3A::new(1.0, 1.5, 0.2));
        let swept = m.swept(&b);
        for i in 0..=1000 {
            let t = m.at(i as f32 / 1000.0);
            for k in 0..8 {
                let c = Vec3A::new(
                    [b.min.x, b.max.x][k & 1],
                    [b.min.y, b.max.y][k >> 1 & 1],
                    [b.min.z, b.max.z][k >> 2],
                );
                let p = t.transform_point3a(c);
                assert!(
                    p.cmpge(swept.min - 1e-5).all() && p.cmple(swept.max + 1e-5).all(),
                    "{p} outside at {i}"
                );
            }
        }
        assert!((m.at(1.0).transform_point3a(m.pivot) - (m.pivot + m.translate)).length() < 1e-6);
    }
}
