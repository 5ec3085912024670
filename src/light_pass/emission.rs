//! How photons leave the lights: which light (by the flux it sends toward the specular
//! objects, or toward all the geometry), and the flux quantum. Each light aims its own
//! photons (`Light::aimed_photon`): caustic ones into its cones toward the specular objects,
//! indirect ones from a point or spot light into the directions that can reach some object
//! (`light::Directions`), from a directional light through the cells across its beam whose
//! lines can (`light::Beam`), from area lights toward a sphere around all the geometry.

use super::QUANTA_PER_REFERENCE;
use crate::geometry::Sphere;
use crate::light::Aim;
use crate::scene::{Light, Scene};
use glam::Vec3A;
use obvhs::ray::Ray;
use rand::{RngExt, rngs::SmallRng};

/// How photons leave the lights: which light, and the flux quantum.
pub(super) struct Emission<'a> {
    lights: &'a [Light],
    targets: Vec<Sphere>,
    /// Each light's aim, where it has one (`Light::aim`).
    aims: Vec<Option<Aim>>,
    /// Cumulative selection probabilities of the lights.
    cdf: Vec<f64>,
    /// Watts per quantum, per channel.
    pub(super) quantum: [f64; 3],
    /// Bounding sphere of the bounded geometry: directional photons start outside it.
    world: Sphere,
    /// Photons carry wavelengths (some glass disperses).
    spectral: bool,
    /// Each light's quanta a photon, where all its photons carry the same (`constant_flux`
    /// and no dispersion), worked out once.
    constant: Vec<Option<[u64; 3]>>,
    /// The reference flux of the lights' aims over that of their cones toward `targets`: of
    /// the photons those cones would send, the share the aims keep (1 for caustic photons).
    pub(super) share: f64,
}

impl<'a> Emission<'a> {
    /// The emission of `scene`'s lights toward its specular targets (`aimed`: caustic
    /// photons), or toward all its geometry (indirect photons): a sphere around the bounded
    /// shapes and the planes' lightmap regions. Lights `skip` names shoot no photons (their
    /// wavefronts stand in for them); the quantum stays that of all the lights.
    pub(super) fn new(scene: &'a Scene, aimed: bool, skip: impl Fn(usize) -> bool) -> Self {
        let world = world_sphere(scene);
        let targets = if aimed {
            scene.targets.clone()
        } else {
            vec![geometry_sphere(scene)]
        };
        let pieces = (!aimed).then_some(scene.geometry.as_slice());
        let aims: Vec<Option<Aim>> = scene
            .lights
            .iter()
            .map(|l| l.aim(&targets, pieces))
            .collect();
        let reference: Vec<[f64; 3]> = (scene.lights.iter().zip(&aims))
            .map(|(l, a)| l.reference_flux(&targets, a.as_ref()))
            .collect();
        let coned: f64 = (scene.lights.iter())
            .map(|l| l.reference_flux(&targets, None).iter().sum::<f64>())
            .sum();
        let kept: f64 = reference.iter().flatten().sum();
        let total: [f64; 3] = std::array::from_fn(|c| reference.iter().map(|r| r[c]).sum());
        let weight: Vec<f64> = reference
            .iter()
            .map(|r| r.iter().cloned().fold(0.0, f64::max))
            .collect();
        let sum: f64 = weight.iter().sum();
        let floor = 1e-3 * sum / weight.len().max(1) as f64;
        let weight: Vec<f64> = weight
            .iter()
            .enumerate()
            .map(|(i, &w)| {
                if w > 0.0 && !skip(i) {
                    w.max(floor)
                } else {
                    0.0
                }
            })
            .collect();
        let wsum: f64 = weight.iter().sum();
        let mut acc = 0.0;
        let cdf = weight.iter().map(|w| {
            acc += w / wsum.max(f64::MIN_POSITIVE);
            acc
        });
        let mut emission = Emission {
            lights: &scene.lights,
            aims,
            targets,
            cdf: cdf.collect(),
            quantum: total.map(|t| {
                if t > 0.0 {
                    t / QUANTA_PER_REFERENCE
                } else {
                    1.0
                }
            }),
            world,
            spectral: scene.spectral,
            constant: Vec::new(),
            share: if coned > 0.0 {
                (kept / coned).min(1.0)
            } else {
                1.0
            },
        };
        emission.constant = (0..scene.lights.len())
            .map(|l| {
                let flux = scene.lights[l].constant_flux(emission.aims[l].as_ref())?;
                let prob = emission.probability(l);
                (!emission.spectral && prob > 0.0).then(|| emission.quanta(flux, Vec3A::ONE, prob))
            })
            .collect();
        emission
    }

    /// The probability that a photon leaves light `l`.
    #[inline]
    fn probability(&self, l: usize) -> f64 {
        self.cdf[l] - if l == 0 { 0.0 } else { self.cdf[l - 1] }
    }

    /// The quanta of flux estimate `flux` at spectral weights `w` from a light picked with
    /// probability `prob`.
    #[inline]
    fn quanta(&self, flux: [f64; 3], w: Vec3A, prob: f64) -> [u64; 3] {
        std::array::from_fn(|c| {
            super::ledger::quanta((flux[c] * w[c] as f64 / prob / self.quantum[c]).min(1e18))
        })
    }

    /// Whether any light shoots photons (not all are skipped, and some send flux toward
    /// the targets).
    pub(super) fn shoots(&self) -> bool {
        !self.targets.is_empty() && self.cdf.last().is_some_and(|&c| c > 0.0)
    }

    /// A photon: ray, flux in quanta and, in a dispersive scene, its wavelength (nm); None
    /// when it carries nothing.
    pub(super) fn sample(&self, rng: &mut SmallRng) -> Option<(Ray, [u64; 3], Option<f32>)> {
        if self.targets.is_empty() || self.cdf.is_empty() {
            return None;
        }
        let u: f64 = rng.random();
        let l = self
            .cdf
            .iter()
            .position(|&c| u < c)
            .unwrap_or(self.cdf.len().saturating_sub(1));
        let prob = self.probability(l);
        if prob <= 0.0 {
            return None;
        }
        let (ray, flux) =
            self.lights[l].aimed_photon(&self.targets, self.aims[l].as_ref(), &self.world, rng)?;
        let (lambda, w) = crate::spectrum::sample(self.spectral, rng.random());
        let quanta = match self.constant[l] {
            Some(q) => q,
            None => self.quanta(flux, w, prob),
        };
        (quanta != [0; 3]).then_some((ray, quanta, lambda))
    }
}

/// Bounding sphere of the scene's bounded geometry, 1 m larger: directional photons start
/// outside it.
pub(super) fn world_sphere(scene: &Scene) -> Sphere {
    match scene.accel.bounds() {
        Some(b) => Sphere {
            center: b.center(),
            radius: 0.5 * b.diagonal().length() + 1.0,
        },
        None => Sphere {
            center: Vec3A::ZERO,
            radius: 1.0,
        },
    }
}

/// A sphere around everything photons can land on: the bounded shapes' box and the planes'
/// lightmap regions.
fn geometry_sphere(scene: &Scene) -> Sphere {
    let mut points: Vec<Vec3A> = scene
        .accel
        .bounds()
        .map(|b| vec![b.min, b.max])
        .unwrap_or_default();
    for region in scene.layout.patches.iter().filter_map(|p| p.region) {
        for (a, b) in [(0.0, 0.0), (1.0, 0.0), (0.0, 1.0), (1.0, 1.0)] {
            points.push(region.origin + a * region.edge_u + b * region.edge_v);
        }
    }
    let lo = points
        .iter()
        .fold(Vec3A::splat(f32::INFINITY), |m, &p| m.min(p));
    let hi = points
        .iter()
        .fold(Vec3A::splat(f32::NEG_INFINITY), |m, &p| m.max(p));
    if points.is_empty() {
        return Sphere {
            center: Vec3A::ZERO,
            radius: 1.0,
        };
    }
    Sphere {
        center: 0.5 * (lo + hi),
        radius: 0.5 * (hi - lo).length() * 1.001 + 1e-4,
    }
}
