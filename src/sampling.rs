//! Deterministic random streams, stratified pixel samples and light sampling.

use crate::geometry::{Quad, Sphere};
use glam::Vec3A;
use obvhs::ray::Ray;
use rand::{RngExt, SeedableRng, rngs::SmallRng};

/// SplitMix64 finaliser: a well-mixed 64-bit hash.
#[inline]
pub fn mix64(mut z: u64) -> u64 {
    z = z.wrapping_add(0x9E37_79B9_7F4A_7C15);
    z = (z ^ (z >> 30)).wrapping_mul(0xBF58_476D_1CE4_E5B9);
    z = (z ^ (z >> 27)).wrapping_mul(0x94D0_49BB_1331_11EB);
    z ^ (z >> 31)
}

/// A point of [0, 1)^2 that depends only on `key` (a stateless draw: no stream advances).
#[inline]
pub fn hash_2d(key: u64) -> (f32, f32) {
    let h = mix64(key);
    let unit = |bits: u64| (bits & 0xFF_FFFF) as f32 / (1u32 << 24) as f32;
    (unit(h >> 40), unit(h >> 8))
}

/// The random stream of one unit of work (a pixel, a photon batch) for `seed`: the same
/// stream whichever thread runs it, so images do not depend on the thread count.
#[inline]
pub fn stream(seed: u64, index: u64) -> SmallRng {
    SmallRng::seed_from_u64(mix64(mix64(seed) ^ index))
}

/// Stratified 2D samples for the `n` samples of one pixel: with `n` a perfect square each
/// dimension pair takes one jittered cell of an sqrt(n) x sqrt(n) grid per sample. Dimension 0
/// (the film position) visits the cells in order; each further pair (a light) visits them in its
/// own random affine order `k -> a k + c mod n` (a coprime with n), drawn per pixel, so light
/// samples are stratified but not correlated with the film position or with each other. An
/// area light draws `m` points per camera sample, `n m` per pixel, stratified the same way over
/// a grid of `n m` cells (`get_light_2d`). Pairs past `STRATIFIED_DIMS`, and counts that are
/// not squares, get plain uniform random points.
pub struct PixelSampler {
    rng: SmallRng,
    film: Strata,
    lights: Strata,
    /// Light points per camera sample.
    m: u32,
    orders: [(u64, u64); STRATIFIED_DIMS],
}

/// A jittered grid of `n` cells in [0, 1)^2 (`side` x `side`; side 0 when `n` is not a square).
#[derive(Clone, Copy)]
struct Strata {
    n: u32,
    side: u32,
}

impl Strata {
    fn new(n: u32) -> Strata {
        let side = (n as f64).sqrt().round() as u32;
        let side = if side * side == n { side } else { 0 };
        Strata { n, side }
    }

    /// A random affine order `k -> a k + c mod n` (a coprime with n).
    fn order(&self, rng: &mut SmallRng) -> (u64, u64) {
        let m = self.n.max(1) as u64;
        let a = loop {
            let a = rng.random_range(0..m) | 1;
            if gcd(a, m) == 1 {
                break a;
            }
        };
        (a, rng.random_range(0..m))
    }

    /// The point jittered by `(jx, jy)` in cell `(a k + c) mod n`.
    fn point(&self, (a, c): (u64, u64), k: u64, (jx, jy): (f32, f32)) -> (f32, f32) {
        let cell = ((a * k + c) % self.n as u64) as u32;
        let s = self.side as f32;
        (
            ((cell % self.side) as f32 + jx) / s,
            ((cell / self.side) as f32 + jy) / s,
        )
    }
}

/// Dimension pairs that are stratified (film position, lens, wavelength and the first 5 lights).
pub const STRATIFIED_DIMS: usize = 8;
/// The dimension pair of the lens sample.
pub const LENS_DIM: usize = 1;
/// The dimension pair whose numbers pick the wavelength (scenes with dispersion) and the time
/// in the shutter (scenes with motion blur): one joint, stratified draw.
pub const WAVELENGTH_TIME_DIM: usize = 2;
/// The dimension pair of light 0's sample; light i uses `FIRST_LIGHT_DIM + i`.
pub const FIRST_LIGHT_DIM: usize = 3;

fn gcd(mut a: u64, mut b: u64) -> u64 {
    while b != 0 {
        (a, b) = (b, a % b);
    }
    a
}

impl PixelSampler {
    /// A sampler for the `n` samples of the pixel whose stream is `rng`, one light point each.
    pub fn new(rng: SmallRng, n: u32) -> Self {
        PixelSampler::with_light_points(rng, n, 1)
    }

    /// A sampler for the `n` samples of the pixel whose stream is `rng`, where each sample
    /// draws `m` points on each area light.
    pub fn with_light_points(mut rng: SmallRng, n: u32, m: u32) -> Self {
        let m = m.max(1);
        let (film, lights) = (Strata::new(n), Strata::new(n.saturating_mul(m)));
        let orders = std::array::from_fn(|dim| {
            let strata = if dim >= FIRST_LIGHT_DIM { lights } else { film };
            if dim == 0 || strata.side == 0 {
                return (1, 0);
            }
            strata.order(&mut rng)
        });
        PixelSampler {
            rng,
            film,
            lights,
            m,
            orders,
        }
    }

    /// Light points each camera sample draws per area light.
    pub fn light_points(&self) -> u32 {
        self.m
    }

    /// A point in [0, 1)^2 for sample `k` in dimension pair `dim` (0: film position, then
    /// `LENS_DIM`, then the lights from `FIRST_LIGHT_DIM`, their first point).
    #[inline]
    pub fn get_2d(&mut self, k: u32, dim: usize) -> (f32, f32) {
        if dim >= FIRST_LIGHT_DIM {
            return self.get_light_2d(k, 0, dim);
        }
        let jitter = (self.rng.random(), self.rng.random());
        if self.film.side == 0 {
            return jitter;
        }
        self.film.point(self.orders[dim], k as u64, jitter)
    }

    /// Point `j` (of `light_points()`) on a light for sample `k`, in dimension pair `dim`
    /// (`FIRST_LIGHT_DIM` + the light's index).
    #[inline]
    pub fn get_light_2d(&mut self, k: u32, j: u32, dim: usize) -> (f32, f32) {
        let jitter = (self.rng.random(), self.rng.random());
        if self.lights.side == 0 || dim >= STRATIFIED_DIMS {
            return jitter;
        }
        let index = k as u64 * self.m as u64 + j as u64;
        self.lights.point(self.orders[dim], index, jitter)
    }

    /// The film cell sample `k` of dimension 0 is jittered in: its corner within the pixel and
    /// its side (the whole pixel when the count is not a square).
    #[inline]
    pub fn film_cell(&self, k: u32) -> (f32, f32, f32) {
        let Strata { n, side } = self.film;
        if side == 0 {
            return (0.0, 0.0, 1.0);
        }
        let s = side as f32;
        let cell = k % n;
        ((cell % side) as f32 / s, (cell / side) as f32 / s, 1.0 / s)
    }

    /// The wavelength and time of camera sample `k` and the RGB weight of the wavelength:
    /// a wavelength only in a `spectral` scene, a time only when `moving` (else 0).
    #[inline]
    pub fn path_sample(&mut self, k: u32, spectral: bool, moving: bool) -> (PathSample, Vec3A) {
        let (u, v) = self.get_2d(k, WAVELENGTH_TIME_DIM);
        let (lambda, w) = crate::spectrum::sample(spectral, u);
        (
            PathSample {
                k,
                lambda,
                time: if moving { v } else { 0.0 },
            },
            w,
        )
    }

    /// A uniform number in [0, 1).
    #[inline]
    pub fn get_1d(&mut self) -> f32 {
        self.rng.random()
    }
}

/// What one camera sample carries down its path besides the ray.
#[derive(Clone, Copy, Debug)]
pub struct PathSample {
    /// Sample index within the pixel (for stratified light samples).
    pub k: u32,
    /// Wavelength (nm) in a scene with dispersion.
    pub lambda: Option<f32>,
    /// Shutter fraction in [0, 1).
    pub time: f32,
}

/// A unit vector in the frame whose z axis is the unit vector `w`.
#[inline]
pub fn to_frame(w: Vec3A, local: Vec3A) -> Vec3A {
    let (t, bt) = frame(w);
    t * local.x + bt * local.y + w * local.z
}

/// The x and y axes of the orthonormal frame whose z axis is the unit vector `w` (Duff et
/// al., "Building an Orthonormal Basis, Revisited", JCGT 2017).
#[inline]
pub fn frame(w: Vec3A) -> (Vec3A, Vec3A) {
    let sign = 1f32.copysign(w.z);
    let a = -1.0 / (sign + w.z);
    let b = w.x * w.y * a;
    let t = Vec3A::new(1.0 + sign * w.x * w.x * a, sign * b, -sign * w.x);
    let bt = Vec3A::new(b, sign + w.y * w.y * a, -w.y);
    (t, bt)
}

/// A cosine-weighted direction about the unit normal `n` (pdf cos / pi).
#[inline]
pub fn cosine_hemisphere(n: Vec3A, u: (f32, f32)) -> Vec3A {
    let r = u.0.sqrt();
    let phi = std::f32::consts::TAU * u.1;
    to_frame(
        n,
        Vec3A::new(r * phi.cos(), r * phi.sin(), (1.0 - u.0).max(0.0).sqrt()),
    )
    .normalize()
}

/// A uniform direction on the unit sphere.
#[inline]
pub fn uniform_sphere(u: (f32, f32)) -> Vec3A {
    let z = 1.0 - 2.0 * u.0;
    let s = (1.0 - z * z).max(0.0).sqrt();
    let phi = std::f32::consts::TAU * u.1;
    Vec3A::new(s * phi.cos(), s * phi.sin(), z)
}

/// A direction toward the sphere seen from `p`, uniform in its solid angle: (unit direction,
/// distance to the sphere's surface, solid-angle pdf). None when `p` is inside the sphere.
#[inline]
pub fn sample_sphere_cone(p: Vec3A, s: &Sphere, u: (f32, f32)) -> Option<(Vec3A, f32, f32)> {
    let to_c = s.center - p;
    let dc2 = to_c.length_squared();
    let r2 = s.radius * s.radius;
    if dc2 <= r2 {
        return None;
    }
    let sin2_max = r2 / dc2;
    let cos_max = (1.0 - sin2_max).max(0.0).sqrt();
    let one_minus_cos_max = sin2_max / (1.0 + cos_max); // no cancellation for small spheres
    let one_minus_cos = u.0 * one_minus_cos_max;
    let cos = 1.0 - one_minus_cos;
    let sin = (one_minus_cos * (2.0 - one_minus_cos)).max(0.0).sqrt();
    let phi = std::f32::consts::TAU * u.1;
    let dir = to_frame(
        to_c / dc2.sqrt(),
        Vec3A::new(sin * phi.cos(), sin * phi.sin(), cos),
    )
    .normalize();
    let t = s.intersect(&Ray::new(p, dir, 0.0, f32::INFINITY));
    let dist = if t.is_finite() { t } else { dc2.sqrt() * cos }; // tangent ray: closest approach
    Some((dir, dist, 1.0 / (std::f32::consts::TAU * one_minus_cos_max)))
}

/// A point on the parallelogram, uniform in area.
#[inline]
pub fn sample_quad(q: &Quad, u: (f32, f32)) -> Vec3A {
    q.origin + q.edge_u * u.0 + q.edge_v * u.1
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn cone_sampling_integrates_the_solid_angle() {
        // E from a sphere light of radiance 1 at normal incidence is pi * sin^2(theta_max).
        let s = Sphere {
            center: Vec3A::new(0.0, 3.0, 0.0),
            radius: 1.0,
        };
        let mut sampler = PixelSampler::new(stream(1, 2), 4096);
        let mut e = 0.0;
        for k in 0..4096 {
            let (d, dist, pdf) = sample_sphere_cone(Vec3A::ZERO, &s, sampler.get_2d(k, 1)).unwrap();
            assert!(dist >= 2.0 - 1e-4 && dist <= 8f32.sqrt() + 1e-4, "{dist}");
            e += d.y.max(0.0) / pdf;
        }
        e /= 4096.0;
        let want = std::f32::consts::PI / 9.0;
        assert!((e - want).abs() / want < 2e-3, "{e} vs {want}");
    }

    #[test]
    fn strata_cover_the_square_once() {
        let mut s = PixelSampler::new(stream(3, 4), 16);
        for dim in 0..3 {
            let mut seen = [false; 16];
            for k in 0..16 {
                let (x, y) = s.get_2d(k, dim);
                let cell = (y * 4.0) as usize * 4 + (x * 4.0) as usize;
                assert!(!seen[cell]);
                seen[cell] = true;
            }
        }
    }
}
