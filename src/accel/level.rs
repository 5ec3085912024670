//! One BVH level: a BVH over bounded shapes (or, for a few, the shapes one by one) and the
//! unbounded planes beside it, queried for the nearest hit and for any hit.

use super::{PrimInfo, traverse};
use crate::geometry::{RayShear, Shape};
use glam::Vec3A;
use obvhs::{
    BvhBuildParams,
    aabb::Aabb,
    cwbvh::{CwBvh, builder::build_cwbvh},
    ray::Ray,
};
use std::time::Duration;

/// A shape on a cache line of its own: a mesh's triangle test reads one line, not two.
#[derive(Clone, Copy, Debug)]
#[repr(C, align(64))]
pub(super) struct Line(pub(super) Shape);
const _: () = assert!(size_of::<Shape>() <= 64);

impl std::ops::Deref for Line {
    type Target = Shape;
    #[inline(always)]
    fn deref(&self) -> &Shape {
        &self.0
    }
}

/// A BVH over some shapes, with the unbounded ones beside it.
pub(super) struct Level {
    pub(super) bvh: Option<CwBvh>,
    /// Shapes in BVH order, followed by the unbounded ones, a cache line each.
    pub(super) shapes: Vec<Line>,
    pub(super) info: Vec<PrimInfo>,
    pub(super) bounded: usize,
    /// At most `FEW` bounded shapes and no distance field among them: tested one by one.
    pub(super) few: bool,
    /// Some bounded shape is a triangle (the only shape that reads a ray's shear).
    triangles: bool,
    /// Which copy of the traversal walks the BVH (AVX2 where the CPU has it).
    loops: traverse::Loops,
}

impl Level {
    pub(super) fn build(prims: Vec<(Shape, PrimInfo)>) -> Level {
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
        let mut shapes: Vec<Line> = order.iter().map(|&i| Line(bounded[i].0)).collect();
        let mut info: Vec<PrimInfo> = order.iter().map(|&i| bounded[i].1).collect();
        let n_bounded = shapes.len();
        let few = n_bounded <= FEW && !shapes.iter().any(|s| matches!(s.0, Shape::Sdf(_)));
        let triangles = shapes.iter().any(|s| matches!(s.0, Shape::Triangle(_)));
        shapes.extend(unbounded.iter().map(|p| Line(p.0)));
        info.extend(unbounded.iter().map(|p| p.1));
        Level {
            bvh,
            shapes,
            few,
            triangles,
            info,
            bounded: n_bounded,
            loops: traverse::Loops::detect(),
        }
    }

    /// The shear triangles see `ray` through, where the level has triangles (the other
    /// shapes ignore it).
    #[inline]
    fn shear(&self, ray: &Ray) -> RayShear {
        match self.triangles {
            true => RayShear::new(ray),
            false => RayShear::UNUSED,
        }
    }

    /// Nearest (t, slot, barycentrics where it is a triangle) in `(ray.tmin, ray.tmax)`.
    #[inline]
    pub(super) fn intersect(&self, ray: &Ray) -> Option<(f32, u32, [f32; 2])> {
        let ray = &positive_zeros(ray);
        let mut best = (ray.tmax, u32::MAX);
        let mut bary = [0.0; 2];
        // the bounded shapes see the ray from `STEP_BACK` behind its origin, triangles too
        // (their shear carries the origin)
        let mut back = stepped_back(ray);
        let shear = self.shear(&back);
        if self.few {
            // every shape, on the ray and with the nearer-than rule the BVH traversal uses (it
            // would skip shapes by their boxes, which hold every hit)
            let mut found = None;
            for (slot, shape) in self.shapes[..self.bounded].iter().enumerate() {
                let t = nearer(shape, &back, &shear, &mut bary);
                if t < back.tmax {
                    back.tmax = t;
                    found = Some(slot as u32);
                }
            }
            if let Some(slot) = found {
                best = (back.tmax - STEP_BACK, slot);
            }
        } else if let Some(bvh) = &self.bvh
            && let Some((t, slot)) =
                traverse::closest(self.loops, bvh, &self.shapes, back, |r, slot| {
                    nearer(&self.shapes[slot], r, &shear, &mut bary)
                })
        {
            best = (t - STEP_BACK, slot);
        }
        // the unbounded shapes (planes) take the ray as it is; no shear (triangles' alone)
        let mut r = *ray;
        for slot in self.bounded..self.shapes.len() {
            r.tmax = best.0;
            let t = self.shapes[slot].intersect(&r, &shear);
            if t < best.0 {
                best = (t, slot as u32);
            }
        }
        (best.1 != u32::MAX).then_some((best.0, best.1, bary))
    }

    #[inline]
    pub(super) fn occluded(&self, ray: &Ray) -> bool {
        let ray = &positive_zeros(ray);
        let back = stepped_back(ray);
        let shear = self.shear(&back);
        // planes take the ray as it is (and no shear: that is triangles' alone)
        if self.shapes[self.bounded..]
            .iter()
            .any(|s| s.intersect(ray, &shear).is_finite())
        {
            return true;
        }
        if self.few {
            return self.shapes[..self.bounded]
                .iter()
                .any(|s| s.intersect(&back, &shear) < back.tmax);
        }
        self.bvh.as_ref().is_some_and(|bvh| {
            traverse::any(self.loops, bvh, &self.shapes, back, |r, slot| {
                self.shapes[slot].intersect(r, &shear)
            })
        })
    }
}

/// `shape`'s hit distance along `ray` (infinite where it misses); where it is a triangle hit
/// nearer than `ray.tmax`, the hit's barycentrics go to `bary`.
#[inline]
fn nearer(shape: &Shape, ray: &Ray, shear: &RayShear, bary: &mut [f32; 2]) -> f32 {
    match shape {
        Shape::Triangle(tri) => tri
            .intersect(ray, shear)
            .map_or(f32::INFINITY, |(t, b1, b2)| {
                if t < ray.tmax {
                    *bary = [b1, b2];
                }
                t
            }),
        s => s.intersect(ray, shear),
    }
}

/// Bounded shapes a level tests one by one rather than through its BVH: for so few, the
/// tree's node tests cost more than the shapes' own. Not distance fields: their march
/// depends on how near a hit the ray already has, so the order of the tests would show.
const FEW: usize = 4;

/// How far (in units of the ray's unit direction) BVH rays start behind their origin. The
/// traversal skips a node whose exit lies nearer than 1e-4 along the ray (`traverse::NEAREST`,
/// obvhs's `EPSILON`), so a
/// ray that starts inside a shape and leaves its bounds within 1e-4 (a refracted ray entering
/// a box just short of its edge) would miss the face it leaves by and leak through.
const STEP_BACK: f32 = 2e-4;
const _: () = assert!(STEP_BACK > super::traverse::NEAREST);

/// `ray` started `STEP_BACK` behind its origin, its interval shifted to match: the same hits,
/// at `STEP_BACK` more distance (and its direction's inverse kept, not worked out again).
#[inline]
fn stepped_back(ray: &Ray) -> Ray {
    Ray {
        origin: ray.origin - ray.direction * STEP_BACK,
        tmin: ray.tmin + STEP_BACK,
        tmax: ray.tmax + STEP_BACK,
        ..*ray
    }
}

/// `ray` with every -0.0 of its direction made +0.0. obvhs takes a ray's octant from
/// `d < 0.0` but its inverse direction from the sign bit, so a -0.0 component (a negated axis,
/// e.g. the shadow ray toward a light shining straight down) made it miss flat boxes.
#[inline]
fn positive_zeros(ray: &Ray) -> Ray {
    let d = ray.direction;
    // a -0.0 component: one equal to zero whose sign bit is set
    if d.cmpeq(Vec3A::ZERO).bitmask() & d.is_negative_bitmask() != 0 {
        Ray::new(ray.origin, d + Vec3A::ZERO, ray.tmin, ray.tmax)
    } else {
        *ray
    }
}
