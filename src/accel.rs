//! One BVH (obvhs CwBvh) over every bounded shape, plus the unbounded planes beside it:
//! closest-hit and any-hit (shadow) queries, and the surface data at a hit.

use crate::geometry::{RayShear, Shape, Triangle};
use glam::Vec3A;
use obvhs::{
    BvhBuildParams,
    aabb::Aabb,
    cwbvh::{CwBvh, builder::build_cwbvh},
    ray::{Ray, RayHit},
};
use std::time::Duration;

/// What a primitive belongs to.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub struct PrimInfo {
    /// Index into the scene's materials.
    pub material: u32,
    /// Index of the scene object (shape entry or area light) it came from.
    pub object: u32,
    /// Index into the corner-normal table, or `NO_NORMALS`.
    pub normals: u32,
    /// First lightmap patch of its object, or `lightmap::NO_PATCH`.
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
            patch: crate::lightmap::NO_PATCH,
            local: 0,
        }
    }
}

/// `PrimInfo::normals` of a primitive shaded by its geometric normal.
pub const NO_NORMALS: u32 = u32::MAX;

/// The nearest hit of a ray: distance and primitive slot.
#[derive(Clone, Copy, Debug)]
pub struct Hit {
    /// Distance along the (unit) ray direction.
    pub t: f32,
    /// Primitive slot in the accelerator.
    pub slot: u32,
}

/// Geometry at a hit point.
#[derive(Clone, Copy, Debug)]
pub struct SurfaceHit {
    /// World position (m).
    pub p: Vec3A,
    /// Unit geometric normal (outward, or agreeing with the mesh's vertex normals).
    pub ng: Vec3A,
    /// Unit shading normal (interpolated vertex normal, else `ng`).
    pub ns: Vec3A,
    /// Who the primitive belongs to.
    pub info: PrimInfo,
    /// Primitive slot (for `Accel::shape`).
    pub slot: u32,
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

/// The acceleration structure and the primitives it indexes.
pub struct Accel {
    bvh: Option<CwBvh>,
    /// Shapes in BVH order, followed by the unbounded ones.
    shapes: Vec<Shape>,
    info: Vec<PrimInfo>,
    bounded: usize,
    normals: Vec<[Vec3A; 3]>,
}

impl Accel {
    /// Builds the BVH over `prims` (shape and owner) with the corner-normal table `normals`.
    pub fn build(prims: Vec<(Shape, PrimInfo)>, normals: Vec<[Vec3A; 3]>) -> Accel {
        let (bounded, unbounded): (Vec<_>, Vec<_>) =
            prims.into_iter().partition(|(s, _)| s.aabb().is_some());
        let aabbs: Vec<Aabb> = bounded.iter().filter_map(|(s, _)| s.aabb()).collect();
        // obvhs's parallel leaf collapse orders primitives by thread timing; one thread makes
        // the BVH, and so the winner of exact-tie hits, the same on every run.
        let one_thread = rayon::ThreadPoolBuilder::new().num_threads(1).build();
        let build = || {
            build_cwbvh(
                &aabbs,
                BvhBuildParams::medium_build(),
                &mut Duration::default(),
            )
        };
        let bvh = (!aabbs.is_empty()).then(|| match &one_thread {
            Ok(pool) => pool.install(build),
            Err(_) => build(),
        });
        let order: Vec<usize> = match &bvh {
            Some(b) => b.primitive_indices.iter().map(|&i| i as usize).collect(),
            None => Vec::new(),
        };
        let mut shapes: Vec<Shape> = order.iter().map(|&i| bounded[i].0).collect();
        let mut info: Vec<PrimInfo> = order.iter().map(|&i| bounded[i].1).collect();
        let bounded = shapes.len();
        shapes.extend(unbounded.iter().map(|p| p.0));
        info.extend(unbounded.iter().map(|p| p.1));
        Accel {
            bvh,
            shapes,
            info,
            bounded,
            normals,
        }
    }

    /// Number of primitives.
    pub fn len(&self) -> usize {
        self.shapes.len()
    }

    /// True when there is nothing to hit.
    pub fn is_empty(&self) -> bool {
        self.shapes.is_empty()
    }

    /// True when the scene has infinite planes (which `bounds` leaves out).
    pub fn has_unbounded(&self) -> bool {
        self.bounded < self.shapes.len()
    }

    /// Bounds of every bounded primitive (planes excluded).
    pub fn bounds(&self) -> Option<Aabb> {
        self.bvh.as_ref().map(|b| b.total_aabb)
    }

    /// The shape in `slot`.
    #[inline]
    pub fn shape(&self, slot: u32) -> &Shape {
        &self.shapes[slot as usize]
    }

    /// The nearest hit in `(ray.tmin, ray.tmax)`.
    #[inline]
    pub fn intersect(&self, ray: &Ray) -> Option<Hit> {
        let shear = RayShear::new(ray);
        let mut best = Hit {
            t: ray.tmax,
            slot: u32::MAX,
        };
        if let Some(bvh) = &self.bvh {
            let mut hit = RayHit::none();
            if bvh.ray_traverse(*ray, &mut hit, |r, slot| {
                self.shapes[slot].intersect(r, &shear)
            }) {
                best = Hit {
                    t: hit.t,
                    slot: hit.primitive_id,
                };
            }
        }
        let mut r = *ray;
        for slot in self.bounded..self.shapes.len() {
            r.tmax = best.t;
            let t = self.shapes[slot].intersect(&r, &shear);
            if t < best.t {
                best = Hit {
                    t,
                    slot: slot as u32,
                };
            }
        }
        (best.slot != u32::MAX).then_some(best)
    }

    /// True when something lies in `(ray.tmin, ray.tmax)`.
    #[inline]
    pub fn occluded(&self, ray: &Ray) -> bool {
        let shear = RayShear::new(ray);
        if self.shapes[self.bounded..]
            .iter()
            .any(|s| s.intersect(ray, &shear).is_finite())
        {
            return true;
        }
        self.bvh.as_ref().is_some_and(|bvh| {
            !bvh.ray_traverse_miss(*ray, |r, slot| self.shapes[slot].intersect(r, &shear))
        })
    }

    /// The nearest hit of `ray` with its normals turned toward the side the ray comes from.
    #[inline]
    pub fn arrive(&self, ray: &Ray) -> Option<Arrival> {
        let hit = self.intersect(ray)?;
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

    /// Position and normals at `hit` of `ray`.
    pub fn surface(&self, ray: &Ray, hit: &Hit) -> SurfaceHit {
        let slot = hit.slot as usize;
        let shape = &self.shapes[slot];
        let info = self.info[slot];
        let along = ray.origin + ray.direction * hit.t;
        if let Shape::Triangle(tri) = shape {
            return self.triangle_surface(tri, ray, along, info, hit.slot);
        }
        let p = match shape {
            Shape::Sphere(s) => s.center + (along - s.center).normalize() * s.radius,
            _ => along,
        };
        let ng = shape.normal(p);
        SurfaceHit {
            p,
            ng,
            ns: ng,
            info,
            slot: hit.slot,
        }
    }

    fn triangle_surface(
        &self,
        tri: &Triangle,
        ray: &Ray,
        along: Vec3A,
        info: PrimInfo,
        slot: u32,
    ) -> SurfaceHit {
        let open = Ray::new(ray.origin, ray.direction, ray.tmin, f32::INFINITY);
        let (b1, b2) = tri
            .intersect(&open, &RayShear::new(&open))
            .map_or((1.0 / 3.0, 1.0 / 3.0), |h| (h.1, h.2));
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
        SurfaceHit {
            p,
            ng,
            ns,
            info,
            slot,
        }
    }
}
