//! Ray–shape intersection for every primitive arvo traces.
//!
//! Each `intersect` returns the hit distance `t` with `ray.tmin < t < ray.tmax`, or
//! `f32::INFINITY` on a miss: the convention obvhs traversal closures expect. Directions are unit
//! vectors, so `t` is a distance in metres.

mod aabox;
mod cylinder;
mod offset;
mod plane;
mod quad;
mod sdf;
mod sphere;
mod triangle;

pub use aabox::OrientedBox;
pub use cylinder::Cylinder;
pub use offset::offset_origin;
pub use plane::Plane;
pub use quad::Quad;
pub use sdf::{EPSILON as SDF_EPSILON, MAX_STEPS as SDF_MAX_STEPS, SdfNode, SdfTree};
pub use sphere::Sphere;
pub use triangle::{RayShear, Triangle};

use glam::Vec3A;
use obvhs::{aabb::Aabb, ray::Ray};

/// One traceable primitive. Plain data, matched in one place.
#[derive(Clone, Copy, Debug)]
pub enum Shape {
    /// A triangle (of a mesh).
    Triangle(Triangle),
    /// A sphere.
    Sphere(Sphere),
    /// A parallelogram.
    Quad(Quad),
    /// An infinite plane (kept outside the BVH).
    Plane(Plane),
    /// A box with its own orientation.
    Box(OrientedBox),
    /// An open cylinder (a tube without caps).
    Cylinder(Cylinder),
    /// A signed distance field, found by sphere tracing (trees live as long as the program).
    Sdf(&'static SdfTree),
}

impl Shape {
    /// True for shapes that lie in one plane (triangle, quad, infinite plane).
    #[inline]
    pub fn is_flat(&self) -> bool {
        matches!(self, Shape::Triangle(_) | Shape::Quad(_) | Shape::Plane(_))
    }

    /// Distance to the nearest hit in `(ray.tmin, ray.tmax)`, or infinity.
    #[inline(always)]
    pub fn intersect(&self, ray: &Ray, shear: &RayShear) -> f32 {
        match self {
            Shape::Triangle(s) => s.intersect(ray, shear).map_or(f32::INFINITY, |h| h.0),
            Shape::Sphere(s) => s.intersect(ray),
            Shape::Quad(s) => s.intersect(ray),
            Shape::Plane(s) => s.intersect(ray),
            Shape::Box(s) => s.intersect(ray),
            Shape::Cylinder(s) => s.intersect(ray),
            Shape::Sdf(s) => s.intersect(ray),
        }
    }

    /// World-space bounds (infinite planes have none and are traced outside the BVH).
    pub fn aabb(&self) -> Option<Aabb> {
        match self {
            Shape::Triangle(s) => Some(s.aabb()),
            Shape::Sphere(s) => Some(s.aabb()),
            Shape::Quad(s) => Some(s.aabb()),
            Shape::Plane(_) => None,
            Shape::Box(s) => Some(s.aabb()),
            Shape::Cylinder(s) => Some(s.aabb()),
            Shape::Sdf(s) => s.bounds,
        }
    }

    /// Unit geometric normal at a point `p` on the surface (outward for closed shapes; by
    /// winding or edge order for triangles and quads).
    #[inline]
    pub fn normal(&self, p: Vec3A) -> Vec3A {
        match self {
            Shape::Triangle(s) => s.normal(),
            Shape::Sphere(s) => (p - s.center).normalize(),
            Shape::Quad(s) => s.normal(),
            Shape::Plane(s) => s.normal,
            Shape::Box(s) => s.normal(p),
            Shape::Cylinder(s) => s.normal(p),
            Shape::Sdf(s) => s.normal(p),
        }
    }

    /// Surface area in m^2 (infinite for planes, unknown (NaN) for distance fields).
    pub fn area(&self) -> f32 {
        match self {
            Shape::Triangle(s) => s.area(),
            Shape::Sphere(s) => 4.0 * std::f32::consts::PI * s.radius * s.radius,
            Shape::Quad(s) => s.area(),
            Shape::Plane(_) => f32::INFINITY,
            Shape::Box(s) => s.area(),
            Shape::Cylinder(s) => s.area(),
            Shape::Sdf(_) => f32::NAN,
        }
    }
}

/// `t` if it lies strictly inside the ray's interval, else infinity.
#[inline]
pub(crate) fn within(ray: &Ray, t: f32) -> f32 {
    if t > ray.tmin && t < ray.tmax {
        t
    } else {
        f32::INFINITY
    }
}
