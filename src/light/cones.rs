//! Directions drawn uniformly in the union of cones around target spheres (point, spot
//! and area lights' caustic photons), points in the union of discs across a beam
//! (directional lights'), and how many of those cones or discs hold a draw.

use crate::geometry::Sphere;
use crate::sampling::to_frame;
use glam::Vec3A;
use rand::{RngExt, rngs::SmallRng};
use std::f64::consts::PI;

/// Solid angle (sr) and `1 - cos` of the half-angle of the cone from `x` around `s`
/// (the whole sphere of directions when `x` is inside it).
#[inline]
pub(super) fn cone(x: Vec3A, s: &Sphere) -> (Vec3A, f64) {
    let v = s.center - x;
    let d2 = v.length_squared() as f64;
    let r2 = (s.radius as f64).powi(2);
    if d2 <= r2 {
        return (Vec3A::Z, 2.0);
    }
    let sin2 = r2 / d2;
    let one_minus_cos = sin2 / (1.0 + (1.0 - sin2).sqrt());
    (v / d2.sqrt() as f32, one_minus_cos)
}

/// A cone from a point around a target: its unit axis, `1 - cos` of its half-angle, and the
/// frame about the axis its directions are drawn in.
#[derive(Clone, Copy, Debug)]
pub(super) struct Cone {
    axis: Vec3A,
    omc: f64,
    frame: (Vec3A, Vec3A),
}

impl Cone {
    /// The cone of axis and `1 - cos` `(axis, omc)` (as `cone` gives them).
    #[inline]
    fn new((axis, omc): (Vec3A, f64)) -> Cone {
        Cone {
            axis,
            omc,
            frame: crate::sampling::frame(axis),
        }
    }
}

/// The cones from a point toward each target, and their total `1 - cos`. A point or spot
/// light's are the same for every photon, so the light pass works them out once.
#[derive(Clone, Debug)]
pub struct Cones {
    pub(super) cones: Vec<Cone>,
    pub(super) total: f64,
}

impl Cones {
    /// The cones from `x` toward `targets`.
    pub fn new(x: Vec3A, targets: &[Sphere]) -> Self {
        let cones: Vec<Cone> = targets.iter().map(|t| Cone::new(cone(x, t))).collect();
        let total = cones.iter().map(|c| c.omc).sum();
        Cones { cones, total }
    }

    /// A direction uniform in the union of the cones, with its weight 1 / pdf.
    #[inline]
    pub(super) fn sample(&self, rng: &mut SmallRng) -> Option<(Vec3A, f64)> {
        sample_among(&self.cones, self.total, rng)
    }
}

/// A direction from `x` uniform in the union of the cones toward `targets`, with its weight
/// 1 / pdf (total solid angle over the number of cones that contain it). None if there is none.
pub(super) fn sample_cones(
    x: Vec3A,
    targets: &[Sphere],
    rng: &mut SmallRng,
) -> Option<(Vec3A, f64)> {
    // each cone worked out once per draw, on the stack for the usual few targets
    const STACK: usize = 8;
    if targets.len() > STACK {
        return Cones::new(x, targets).sample(rng);
    }
    let mut cones = [Cone::new((Vec3A::Z, 0.0)); STACK];
    for (c, t) in cones.iter_mut().zip(targets) {
        *c = Cone::new(cone(x, t));
    }
    let cones = &cones[..targets.len()];
    sample_among(cones, cones.iter().map(|c| c.omc).sum(), rng)
}

/// `sample_cones` over `cones`, whose `1 - cos` add up to `total`.
#[inline]
fn sample_among(cones: &[Cone], total: f64, rng: &mut SmallRng) -> Option<(Vec3A, f64)> {
    if total <= 0.0 {
        return None;
    }
    let mut pick = rng.random::<f64>() * total;
    let c = cones.iter().find(|c| {
        pick -= c.omc;
        pick < 0.0
    })?;
    let one_minus_cos = rng.random::<f64>() * c.omc;
    let cos = 1.0 - one_minus_cos;
    let sin = (one_minus_cos * (2.0 - one_minus_cos)).max(0.0).sqrt() as f32;
    // the azimuth's sine and cosine in f32, as the direction is kept (libm's f64 sincos was
    // about 6 % of a glass_ball photon's instructions)
    let (s, co) = ((2.0 * PI * rng.random::<f64>()) as f32).sin_cos();
    let (t, bt) = c.frame;
    let dir = (t * (sin * co) + bt * (sin * s) + c.axis * cos as f32).normalize();
    // one cone holds all it draws
    let m = if cones.len() == 1 {
        1
    } else {
        covering(cones.iter().map(|c| (c.axis, c.omc)), dir)
    };
    Some((dir, cone_weight(total, m)))
}

/// The weight (1 / pdf) of a direction `m` of the cones contain, drawn uniformly from cones
/// whose `1 - cos` add up to `total`.
#[inline]
pub(super) fn cone_weight(total: f64, m: usize) -> f64 {
    2.0 * PI * total / m as f64
}

/// How many of the cones from `x` toward `targets` contain the unit direction `dir` (at
/// least 1: the one it was drawn from).
pub(super) fn cones_covering(x: Vec3A, targets: &[Sphere], dir: Vec3A) -> usize {
    covering(targets.iter().map(|t| cone(x, t)), dir)
}

/// How many of `cones` contain the unit direction `dir` (at least 1).
pub(super) fn covering(cones: impl Iterator<Item = (Vec3A, f64)>, dir: Vec3A) -> usize {
    cones
        .filter(|(a, omc)| 1.0 - a.dot(dir) as f64 <= omc * (1.0 + 1e-6) + 1e-12)
        .count()
        .max(1)
}

/// How many of the discs across a beam along `d` that cover `targets` contain the point `x`
/// (at least 1).
pub(super) fn discs_covering(targets: &[Sphere], d: Vec3A, x: Vec3A) -> usize {
    targets
        .iter()
        .filter(|s| {
            let v = x - s.center;
            (v - v.dot(d) * d).length() <= s.radius * (1.0 + 1e-6)
        })
        .count()
        .max(1)
}

/// A point uniform in the union of the discs across a beam along `d` that cover `targets`,
/// with its weight 1 / pdf (total area over the number of discs that contain it).
pub(super) fn sample_discs(
    d: Vec3A,
    targets: &[Sphere],
    rng: &mut SmallRng,
) -> Option<(Vec3A, f64)> {
    let total: f64 = targets.iter().map(|t| (t.radius as f64).powi(2)).sum();
    let mut pick = rng.random::<f64>() * total;
    let t = targets.iter().find(|t| {
        pick -= (t.radius as f64).powi(2);
        pick < 0.0
    })?;
    let r = t.radius * rng.random::<f32>().sqrt();
    let phi = std::f32::consts::TAU * rng.random::<f32>();
    let x = t.center + to_frame(d, Vec3A::new(r * phi.cos(), r * phi.sin(), 0.0));
    Some((x, PI * total / discs_covering(targets, d, x) as f64))
}
