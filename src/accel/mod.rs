//! One BVH (obvhs CwBvh) over every static bounded shape, the unbounded planes beside it, and
//! one BVH per moving object in its own frame: closest-hit and any-hit (shadow) queries at a
//! time in the shutter, and the surface data at a hit.

mod level;
mod motion;
mod traverse;

pub use motion::Motion;

use crate::geometry::{Shape, Triangle};
use glam::{Affine3A, Vec3A};
use level::Level;
use obvhs::{aabb::Aabb, ray::Ray};

/// What a primitive belongs to.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub struct PrimInfo {
    /// Index into the scene's materials.
    pub material: u32,
    /// Index of the scene object (shape entry or area light) it came from.
    pub object: u32,
    /// Index into the corner-normal table, or `NO_NORMALS`.
    pub normals: u32,
    /// First lightmap patch of its object, or `NO_PATCH`.
    pub patch: u32,
    /// Index of the triangle within its mesh (0 for other shapes).
    pub local: u32,
}

impl PrimInfo {
    /// A primitive of `object` with `material`, no vertex normals and no patch yet.
    pub fn new(material: u32, object: u32) -> Self {
        PrimInfo {
            material,
            object,
            normals: NO_NORMALS,
            patch: NO_PATCH,
            local: 0,
        }
    }
}

/// The index ranges of `prims` that belong to one object each (an object's primitives are
/// consecutive as the scene builder pushes them).
pub fn object_runs<T>(
    prims: &[(T, PrimInfo)],
) -> impl Iterator<Item = std::ops::Range<usize>> + '_ {
    let mut i = 0;
    std::iter::from_fn(move || {
        let object = prims.get(i)?.1.object;
        let start = i;
        i += prims[i..]
            .iter()
            .take_while(|p| p.1.object == object)
            .count();
        Some(start..i)
    })
}

/// `PrimInfo::normals` of a primitive shaded by its geometric normal.
pub const NO_NORMALS: u32 = u32::MAX;

/// `PrimInfo::patch` of a primitive that receives no lightmap (specular, emitter).
pub const NO_PATCH: u32 = u32::MAX;

/// `mover` of a static primitive.
pub const STATIC: u32 = u32::MAX;

/// The nearest hit of a ray: distance, primitive slot and which structure holds it.
#[derive(Clone, Copy, Debug)]
pub struct Hit {
    /// Distance along the (unit) ray direction.
    pub t: f32,
    /// Primitive slot in its structure.
    pub slot: u32,
    /// Index of the moving object, or `STATIC`.
    pub mover: u32,
    /// Shutter fraction of the ray.
    pub time: f32,
    /// Barycentrics (b1, b2) of a triangle hit (meaningless for other shapes).
    pub bary: [f32; 2],
}

/// Geometry at a hit point.
#[derive(Clone, Copy, Debug)]
pub struct SurfaceHit {
    /// World position (m).
    pub p: Vec3A,
    /// Position in the object's own frame (equals `p` for static objects): lightmaps of moving
    /// objects live there, so they gather light over the whole shutter.
    pub local_p: Vec3A,
    /// Unit geometric normal (outward, or agreeing with the mesh's vertex normals).
    pub ng: Vec3A,
    /// Unit shading normal (interpolated vertex normal, else `ng`).
    pub ns: Vec3A,
    /// Who the primitive belongs to.
    pub info: PrimInfo,
    /// Primitive slot (for `Accel::shape`).
    pub slot: u32,
    /// Moving object index, or `STATIC`.
    pub mover: u32,
}

/// A ray's nearest hit, seen from the side the ray arrives on.
#[derive(Clone, Copy, Debug)]
pub struct Arrival {
    /// Distance travelled.
    pub t: f32,
    /// The surface there.
    pub sh: SurfaceHit,
    /// True when the ray arrives against the geometric normal (from outside a closed shape).
    pub front: bool,
    /// Unit geometric normal facing the arrival side.
    pub ng: Vec3A,
    /// Unit shading normal facing the arrival side.
    pub ns: Vec3A,
}

/// A moving object: its motion, its own BVH (in its frame at shutter open) and swept bounds.
struct Mover {
    motion: Motion,
    level: Level,
    swept: Aabb,
}

/// The acceleration structures and the primitives they index.
pub struct Accel {
    fixed: Level,
    movers: Vec<Mover>,
    normals: Vec<[Vec3A; 3]>,
}

/// `ray` seen in the frame that `to_world` maps to the world (rigid: distances are kept).
#[inline]
fn to_local(ray: &Ray, to_world: &Affine3A) -> Ray {
    let inv = to_world.inverse();
    Ray::new(
        inv.transform_point3a(ray.origin),
        inv.transform_vector3a(ray.direction).normalize(),
        ray.tmin,
        ray.tmax,
    )
}

impl Accel {
    /// Builds the BVHs over `prims` (shape and owner) with the corner-normal table `normals`;
    /// objects listed in `motions` (object id, motion) get their own BVH and move.
    pub fn build(
        prims: Vec<(Shape, PrimInfo)>,
        normals: Vec<[Vec3A; 3]>,
        motions: &[(u32, Motion)],
    ) -> Accel {
        let mut fixed = Vec::new();
        let mut moving: Vec<Vec<(Shape, PrimInfo)>> = vec![Vec::new(); motions.len()];
        for p in prims {
            match motions.iter().position(|(o, _)| *o == p.1.object) {
                Some(m) => moving[m].push(p),
                None => fixed.push(p),
            }
        }
        let movers = motions
            .iter()
            .zip(moving)
            .filter(|(_, prims)| !prims.is_empty())
            .map(|(&(_, motion), prims)| {
                let level = Level::build(prims);
                let bounds = level.bvh.as_ref().map_or(Aabb::empty(), |b| b.total_aabb);
                Mover {
                    motion,
                    swept: motion.swept(&bounds),
                    level,
                }
            })
            .collect();
        Accel {
            fixed: Level::build(fixed),
            movers,
            normals,
        }
    }

    /// Number of primitives.
    pub fn len(&self) -> usize {
        self.fixed.shapes.len()
            + self
                .movers
                .iter()
                .map(|m| m.level.shapes.len())
                .sum::<usize>()
    }

    /// True when there is nothing to hit.
    pub fn is_empty(&self) -> bool {
        self.len() == 0
    }

    /// True when the scene has infinite planes (which `bounds` leaves out).
    pub fn has_unbounded(&self) -> bool {
        self.fixed.bounded < self.fixed.shapes.len()
    }

    /// Bounds of every bounded primitive over the shutter (planes excluded).
    pub fn bounds(&self) -> Option<Aabb> {
        let fixed = self.fixed.bvh.as_ref().map(|b| b.total_aabb);
        self.movers
            .iter()
            .map(|m| m.swept)
            .chain(fixed)
            .reduce(|a, b| a.union(&b))
    }

    /// The shape a surface hit lies on (in its object's own frame for moving objects).
    #[inline]
    pub fn shape(&self, sh: &SurfaceHit) -> &Shape {
        let level = if sh.mover == STATIC {
            &self.fixed
        } else {
            &self.movers[sh.mover as usize].level
        };
        &level.shapes[sh.slot as usize]
    }

    /// The nearest hit in `(ray.tmin, ray.tmax)` at shutter fraction `time`.
    #[inline(always)]
    pub fn intersect(&self, ray: &Ray, time: f32) -> Option<Hit> {
        let mut best = self.fixed.intersect(ray).map(|(t, slot, bary)| Hit {
            t,
            slot,
            mover: STATIC,
            time,
            bary,
        });
        // no movers: none of their per-ray set-up (the compiler hoists it above the loop)
        if self.movers.is_empty() {
            return best;
        }
        for (i, m) in self.movers.iter().enumerate() {
            let mut r = *ray;
            r.tmax = best.map_or(ray.tmax, |h| h.t);
            if !m.swept.intersect_ray(&r).is_finite() {
                continue;
            }
            if let Some((t, slot, bary)) = m.level.intersect(&to_local(&r, &m.motion.at(time))) {
                best = Some(Hit {
                    t,
                    slot,
                    mover: i as u32,
                    time,
                    bary,
                });
            }
        }
        best
    }

    /// True when something lies in `(ray.tmin, ray.tmax)` at shutter fraction `time`.
    #[inline]
    pub fn occluded(&self, ray: &Ray, time: f32) -> bool {
        self.fixed.occluded(ray)
            || self.movers.iter().any(|m| {
                m.swept.intersect_ray(ray).is_finite()
                    && m.level.occluded(&to_local(ray, &m.motion.at(time)))
            })
    }

    /// The nearest hit of `ray` at shutter fraction `time` with its normals turned toward the
    /// side the ray comes from. (Always inlined: returned through memory, its 100 bytes were
    /// read back in pieces other than those they were written in, and the loads stalled.)
    #[inline(always)]
    pub fn arrive(&self, ray: &Ray, time: f32) -> Option<Arrival> {
        let hit = self.intersect(ray, time)?;
        let sh = self.surface(ray, &hit);
        let front = ray.direction.dot(sh.ng) < 0.0;
        let (ng, ns) = if front {
            (sh.ng, sh.ns)
        } else {
            (-sh.ng, -sh.ns)
        };
        Some(Arrival {
            t: hit.t,
            sh,
            front,
            ng,
            ns,
        })
    }

    /// How the unit shading normal at static hit `sh` (as stored: outward or by the mesh's
    /// normals) changes as the point moves by `dp` within the surface, to first order; None
    /// for moving objects and distance fields (not covered).
    pub fn normal_change(&self, sh: &SurfaceHit, dp: Vec3A) -> Option<Vec3A> {
        if sh.mover != STATIC {
            return None;
        }
        let without = |v: Vec3A, n: Vec3A| v - v.dot(n) * n;
        match self.shape(sh) {
            Shape::Quad(_) | Shape::Plane(_) | Shape::Box(_) => Some(Vec3A::ZERO),
            Shape::Sphere(s) => Some(without(dp, sh.ns) / s.radius),
            Shape::Cylinder(c) => Some(without(dp, c.axis) / c.radius),
            Shape::Sdf(_) => None,
            Shape::Triangle(t) => {
                let Some(n) = self.normals.get(sh.info.normals as usize) else {
                    return Some(Vec3A::ZERO);
                };
                // the interpolated normal m = b0 n0 + b1 n1 + b2 n2 and its change with (b1, b2)
                let (e1, e2) = (t.v1 - t.v0, t.v2 - t.v0);
                let (d00, d01, d11) = (e1.dot(e1), e1.dot(e2), e2.dot(e2));
                let inv = 1.0 / (d00 * d11 - d01 * d01);
                let bary = |v: Vec3A| {
                    let (a, b) = (v.dot(e1), v.dot(e2));
                    ((d11 * a - d01 * b) * inv, (d00 * b - d01 * a) * inv)
                };
                let (b1, b2) = bary(sh.p - t.v0);
                let m = (1.0 - b1 - b2) * n[0] + b1 * n[1] + b2 * n[2];
                let (db1, db2) = bary(dp);
                let dm = db1 * (n[1] - n[0]) + db2 * (n[2] - n[0]);
                let len = m.length();
                Some(if len > 0.0 {
                    without(dm, sh.ns) / len
                } else {
                    Vec3A::ZERO
                })
            }
        }
    }

    /// Position and normals at `hit` of `ray`.
    #[inline(always)]
    pub fn surface(&self, ray: &Ray, hit: &Hit) -> SurfaceHit {
        if hit.mover == STATIC {
            return self.level_surface(&self.fixed, ray, hit);
        }
        let m = &self.movers[hit.mover as usize];
        let to_world = m.motion.at(hit.time);
        let local = self.level_surface(&m.level, &to_local(ray, &to_world), hit);
        SurfaceHit {
            p: to_world.transform_point3a(local.p),
            ng: to_world.transform_vector3a(local.ng).normalize(),
            ns: to_world.transform_vector3a(local.ns).normalize(),
            ..local
        }
    }

    /// `surface` in `level`'s frame (always inlined, as `arrive` is).
    #[inline(always)]
    fn level_surface(&self, level: &Level, ray: &Ray, hit: &Hit) -> SurfaceHit {
        let shape: &Shape = &level.shapes[hit.slot as usize];
        let info = level.info[hit.slot as usize];
        let along = ray.origin + ray.direction * hit.t;
        let (p, ng, ns) = match shape {
            Shape::Triangle(tri) => self.triangle_surface(tri, hit.bary, along, &info),
            Shape::Sphere(s) => {
                // the hit moved onto the sphere along its normal there
                let n = (along - s.center).normalize();
                (s.center + n * s.radius, n, n)
            }
            _ => {
                let n = shape.normal(along);
                (along, n, n)
            }
        };
        SurfaceHit {
            p,
            local_p: p,
            ng,
            ns,
            info,
            slot: hit.slot,
            mover: hit.mover,
        }
    }

    fn triangle_surface(
        &self,
        tri: &Triangle,
        [b1, b2]: [f32; 2],
        along: Vec3A,
        info: &PrimInfo,
    ) -> (Vec3A, Vec3A, Vec3A) {
        let b0 = 1.0 - b1 - b2;
        let p = if b0 >= 0.0 {
            b0 * tri.v0 + b1 * tri.v1 + b2 * tri.v2
        } else {
            along
        };
        let mut ng = tri.normal();
        let ns = match self.normals.get(info.normals as usize) {
            Some(n) => {
                let ns = (b0 * n[0] + b1 * n[1] + b2 * n[2]).normalize_or(ng);
                if ns.dot(ng) < 0.0 {
                    ng = -ng;
                }
                ns
            }
            None => ng,
        };
        (p, ng, ns)
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn triangle_hits_are_as_far_as_sphere_hits_with_and_without_the_bvh() {
        // a triangle in the plane z = 3 and a sphere touching z = 5, alone (tested one by
        // one) and among 20 far-off triangles (through the BVH)
        let tri = |z: f32, x: f32| {
            Shape::Triangle(Triangle {
                v0: Vec3A::new(x - 1.0, -1.0, z),
                v1: Vec3A::new(x + 1.0, -1.0, z),
                v2: Vec3A::new(x, 1.0, z),
            })
        };
        let ball = Shape::Sphere(crate::geometry::Sphere {
            center: Vec3A::new(0.0, 0.0, 6.0),
            radius: 1.0,
        });
        for extra in [0, 20] {
            let mut prims = vec![
                (tri(3.0, 0.0), PrimInfo::new(0, 0)),
                (ball, PrimInfo::new(0, 1)),
            ];
            prims.extend((0..extra).map(|i| (tri(3.0, 10.0 + i as f32), PrimInfo::new(0, 2))));
            let accel = Accel::build(prims, Vec::new(), &[]);
            let at = |x: f32, tmax: f32| {
                let ray = Ray::new(Vec3A::new(x, 0.0, 0.0), Vec3A::Z, 0.0, tmax);
                (
                    accel.intersect(&ray, 0.0).map(|h| h.t),
                    accel.occluded(&ray, 0.0),
                )
            };
            let (t, _) = at(0.0, f32::INFINITY);
            assert!(
                (t.unwrap() - 3.0).abs() < 1e-5,
                "{extra} extra: triangle at {t:?}"
            );
            let (t, _) = at(0.0, 2.9999);
            assert!(
                t.is_none(),
                "{extra} extra: a triangle beyond tmax hit at {t:?}"
            );
            assert!(
                !at(0.0, 2.9999).1,
                "{extra} extra: occluded by a triangle beyond tmax"
            );
            let (t, _) = at(0.5, f32::INFINITY);
            assert!((t.unwrap() - 3.0).abs() < 1e-5, "{extra} extra");
            // beside the triangle, the sphere
            let ray = Ray::new(Vec3A::new(0.0, 1.5, 0.0), Vec3A::Z, 0.0, f32::INFINITY);
            assert!(accel.intersect(&ray, 0.0).is_none());
            let ray = Ray::new(Vec3A::new(0.0, -0.5, 4.0), Vec3A::Z, 0.0, f32::INFINITY);
            let t = accel.intersect(&ray, 0.0).unwrap().t;
            assert!(
                (t - (2.0 - 0.75f32.sqrt())).abs() < 1e-5,
                "{extra} extra: sphere at {t}"
            );
        }
    }
}
