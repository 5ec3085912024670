//! Direct irradiance at a diffuse point: one shadow ray per point-like light, `points` per
//! area light (sampled by solid angle or area, so soft shadows). Shared by the eye pass and
//! the path tracer.

use crate::geometry::offset_origin;
use crate::scene::Scene;
use glam::Vec3A;
use obvhs::ray::Ray;

/// Irradiance at a diffuse point from every light, through shadow rays. Specular objects
/// block shadow rays. `ng`, `ns` face the side the light is gathered on; `time` is the
/// shutter fraction the shadow rays see the scene at; an area light is the mean of `points`
/// shadow rays, `sample(i, j)` giving the 2D sample of point `j` on light `i`.
pub fn irradiance(
    scene: &Scene,
    p: Vec3A,
    (ng, ns): (Vec3A, Vec3A),
    time: f32,
    points: u32,
    mut sample: impl FnMut(usize, u32) -> (f32, f32),
) -> Vec3A {
    let origin = offset_origin(p, ng);
    let toward = |wi: Vec3A| ns.dot(wi).max(0.0) * (ng.dot(wi) > 0.0) as u8 as f32;
    let seen = |wi: Vec3A, dist: f32| visible(scene, origin, wi, dist, time);
    let mut e = Vec3A::ZERO;
    for (i, light) in scene.lights.iter().enumerate() {
        let n = if light.is_area() { points.max(1) } else { 1 };
        let mut sum = Vec3A::ZERO;
        for j in 0..n {
            sum += light.irradiance_at(p, toward, seen, || sample(i, j));
        }
        e += sum / n as f32;
    }
    e
}

/// True when nothing lies between `origin` and `dist` along `wi` at shutter fraction `time`.
#[inline]
pub fn visible(scene: &Scene, origin: Vec3A, wi: Vec3A, dist: f32, time: f32) -> bool {
    !scene.accel.occluded(&Ray::new(origin, wi, 0.0, dist), time)
}
