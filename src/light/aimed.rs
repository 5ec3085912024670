//! Photons aimed at the specular objects (the light pass's emission): how each light aims
//! them (its cones or discs toward the targets, the cells of its cube map or beam), each
//! photon's ray and flux, and the targets and pieces they aim at.

use super::beam::Beam;
use super::cones::{Cones, cone, cone_weight, sample_cones, sample_discs};
use super::directions::{Directions, Piece};
use super::{Light, scaled};
use crate::accel::{Motion, PrimInfo};
use crate::geometry::{Plane, Quad, Shape, Sphere, offset_origin};
use crate::sampling::uniform_sphere;
use glam::Vec3A;
use obvhs::ray::Ray;
use rand::{RngExt, rngs::SmallRng};
use std::f64::consts::PI;

/// How a point, spot or directional light aims its photons, worked out once for all of them.
#[derive(Clone, Debug)]
pub enum Aim {
    /// Into the union of its cones toward the targets.
    Cones(Cones),
    /// Into the live cells of the cube map around it (indirect photons, toward everything).
    Directions(Directions),
    /// A directional light's: from the live cells across its beam (indirect photons).
    Beam(Beam),
}

impl Light {
    /// A point or spot light's aim: its cones toward `targets`, or where `pieces` are given
    /// the directions that can reach them (and, for a spot light, lie in its cone); a
    /// directional light's where `pieces` are given: the cells across its beam over the one
    /// target that can reach them.
    pub fn aim(&self, targets: &[Sphere], pieces: Option<&[Piece]>) -> Option<Aim> {
        let (position, cone) = match *self {
            Light::Point { position, .. } => (position, None),
            Light::Spot {
                position,
                axis,
                cutoff,
                ..
            } => (position, Some((axis, cutoff))),
            Light::Directional { direction, .. } => {
                return match (pieces, targets) {
                    (Some(p), [s]) => Some(Aim::Beam(Beam::new(direction, s, p))),
                    _ => None,
                };
            }
            _ => return None,
        };
        Some(match pieces {
            Some(p) => Aim::Directions(Directions::new(position, p, cone)),
            None => Aim::Cones(Cones::new(position, targets)),
        })
    }

    /// A photon aimed at `targets` (directional: from upstream of `world`): its ray and flux
    /// estimate (W per channel), exact for the directions or area it was drawn from (a
    /// one-sample mixture over overlapping cones or discs). None when it carries nothing.
    /// `aim`: the light's `Light::aim`, worked out once (None: toward `targets` as they are).
    pub fn aimed_photon(
        &self,
        targets: &[Sphere],
        aim: Option<&Aim>,
        world: &Sphere,
        rng: &mut SmallRng,
    ) -> Option<(Ray, [f64; 3])> {
        let from = |position: Vec3A, rng: &mut SmallRng| match aim {
            Some(Aim::Cones(c)) => c.sample(rng),
            Some(Aim::Directions(d)) => d.sample(rng),
            _ => sample_cones(position, targets, rng),
        };
        match *self {
            Light::Point {
                position,
                intensity,
            } => {
                let (dir, k) = from(position, rng)?;
                Some((
                    Ray::new(position, dir, 0.0, f32::INFINITY),
                    scaled(intensity, k),
                ))
            }
            Light::Spot {
                position,
                axis,
                intensity,
                cutoff,
                beam,
            } => {
                let (dir, k) = from(position, rng)?;
                let f = Light::spot_falloff(axis, cutoff, beam, dir) as f64;
                (f > 0.0).then(|| {
                    (
                        Ray::new(position, dir, 0.0, f32::INFINITY),
                        scaled(intensity, k * f),
                    )
                })
            }
            Light::Directional {
                direction,
                irradiance,
            } => {
                let (x, k) = match aim {
                    Some(Aim::Beam(b)) => b.sample(rng)?,
                    _ => sample_discs(direction, targets, rng)?,
                };
                let back = (x - world.center).dot(direction) + world.radius;
                Some((
                    Ray::new(x - direction * back.max(0.0), direction, 0.0, f32::INFINITY),
                    scaled(irradiance, k),
                ))
            }
            Light::Sphere { sphere, radiance } => {
                let n = uniform_sphere((rng.random(), rng.random()));
                let y = sphere.center + n * sphere.radius;
                let (dir, k) = sample_cones(y, targets, rng)?;
                let cos = n.dot(dir) as f64;
                let area = 4.0 * PI * (sphere.radius as f64).powi(2);
                (cos > 0.0).then(|| {
                    (
                        Ray::new(offset_origin(y, n), dir, 0.0, f32::INFINITY),
                        scaled(radiance, k * cos * area),
                    )
                })
            }
            Light::Quad { quad, radiance } => {
                let y = quad.origin
                    + quad.edge_u * rng.random::<f32>()
                    + quad.edge_v * rng.random::<f32>();
                let n = quad.normal();
                let (dir, k) = sample_cones(y, targets, rng)?;
                let cos = n.dot(dir) as f64;
                (cos > 0.0).then(|| {
                    (
                        Ray::new(offset_origin(y, n), dir, 0.0, f32::INFINITY),
                        scaled(radiance, k * cos * quad.area() as f64),
                    )
                })
            }
        }
    }

    /// The flux estimate shared by every photon `aimed_photon` draws, where they all share
    /// one: a point light aimed into a single cone or into the cells of its cube map
    /// (indirect photons), a directional light through the cells across its beam.
    pub fn constant_flux(&self, aim: Option<&Aim>) -> Option<[f64; 3]> {
        match (self, aim) {
            (Light::Point { intensity, .. }, Some(Aim::Cones(c))) if c.cones.len() == 1 => {
                (c.total > 0.0).then(|| scaled(*intensity, cone_weight(c.total, 1)))
            }
            (Light::Point { intensity, .. }, Some(Aim::Directions(d))) => {
                Some(scaled(*intensity, d.solid_angle()))
            }
            (Light::Directional { irradiance, .. }, Some(Aim::Beam(b))) => {
                Some(scaled(*irradiance, b.area()))
            }
            _ => None,
        }
    }

    /// A scale for the flux a light sends toward the targets (exact for point and directional
    /// lights, a rough bound for the others), or where a point or spot light's `aim` is
    /// directions or a beam's cells, into them; it sets the quantum and the light selection.
    pub fn reference_flux(&self, targets: &[Sphere], aim: Option<&Aim>) -> [f64; 3] {
        let cones = |x: Vec3A| 2.0 * PI * targets.iter().map(|t| cone(x, t).1).sum::<f64>();
        let (v, k) = match *self {
            Light::Point {
                position,
                intensity,
            }
            | Light::Spot {
                position,
                intensity,
                ..
            } => match aim {
                Some(Aim::Directions(d)) => (intensity, d.solid_angle()),
                _ => (intensity, cones(position)),
            },
            Light::Directional { irradiance, .. } => match aim {
                Some(Aim::Beam(b)) => (irradiance, b.area()),
                _ => (
                    irradiance,
                    PI * targets
                        .iter()
                        .map(|t| (t.radius as f64).powi(2))
                        .sum::<f64>(),
                ),
            },
            Light::Sphere { sphere, radiance } => (
                radiance,
                0.5 * 4.0 * PI * (sphere.radius as f64).powi(2) * cones(sphere.center),
            ),
            Light::Quad { quad, radiance } => (
                radiance,
                0.5 * quad.area() as f64 * cones(quad.origin + 0.5 * (quad.edge_u + quad.edge_v)),
            ),
        };
        scaled(v, k)
    }
}

/// Where photons are aimed: a bounding sphere around each object's primitives of each
/// specular material (exact for static spheres; over the whole shutter for moving objects; infinite planes are
/// bounded by their lightmap region, `region`).
pub fn specular_targets(
    prims: &[(Shape, PrimInfo)],
    is_specular: impl Fn(u32) -> bool,
    motions: &[(u32, Motion)],
    region: impl Fn(&Plane) -> Quad,
) -> Vec<Sphere> {
    let mut targets = Vec::new();
    for run in crate::accel::object_runs(prims) {
        let (i, end) = (run.start, run.end);
        let object = prims[i].1.object;
        // a mesh with materials from its MTL may be part glass, part mirror, part diffuse:
        // aim at each specular material's part on its own
        let mut materials: Vec<u32> = prims[i..end]
            .iter()
            .map(|p| p.1.material)
            .filter(|&m| is_specular(m))
            .collect();
        materials.sort_unstable();
        materials.dedup();
        for material in materials {
            let part = || {
                prims[i..end]
                    .iter()
                    .filter(move |p| p.1.material == material)
            };
            let target = match prims[i].0 {
                Shape::Sphere(s) if !motions.iter().any(|(o, _)| *o == object) => Some(s),
                Shape::Plane(p) => {
                    let q = region(&p);
                    Some(Sphere {
                        center: q.origin + 0.5 * (q.edge_u + q.edge_v),
                        radius: 0.5 * (q.edge_u + q.edge_v).length(),
                    })
                }
                _ => bounding_sphere(part().map(|p| &p.0), object, motions),
            };
            targets.extend(target);
        }
    }
    targets
}

/// What indirect photons aim at: a bound of every object (a static sphere or quad as
/// itself, an infinite plane as itself, anything else as the sphere around its primitives,
/// over the whole shutter for moving objects, and an object without bounds as everywhere).
pub fn geometry_pieces(prims: &[(Shape, PrimInfo)], motions: &[(u32, Motion)]) -> Vec<Piece> {
    crate::accel::object_runs(prims)
        .map(|run| {
            let object = prims[run.start].1.object;
            let moves = motions.iter().any(|(o, _)| *o == object);
            match prims[run.start].0 {
                Shape::Plane(p) => Piece::Plane(p),
                Shape::Sphere(s) if run.len() == 1 && !moves => Piece::Ball(s),
                Shape::Quad(q) if run.len() == 1 && !moves => Piece::Quad(q),
                _ => bounding_sphere(prims[run].iter().map(|p| &p.0), object, motions)
                    .map_or(Piece::Everywhere, Piece::Ball),
            }
        })
        .collect()
}

/// The sphere around the bounds of `shapes` (of object `object`), over the whole shutter
/// where it moves; None where none is bounded.
fn bounding_sphere<'a>(
    shapes: impl Iterator<Item = &'a Shape>,
    object: u32,
    motions: &[(u32, Motion)],
) -> Option<Sphere> {
    shapes
        .filter_map(|s| s.aabb())
        .reduce(|a, b| a.union(&b))
        .map(|b| match motions.iter().find(|(o, _)| *o == object) {
            Some((_, m)) => m.swept(&b),
            None => b,
        })
        .map(|b| Sphere {
            center: b.center(),
            radius: 0.5 * b.diagonal().length() * (1.0 + 1e-5),
        })
}

#[cfg(test)]
mod tests {
    use super::*;
    use rand::SeedableRng;

    #[test]
    fn a_constant_flux_is_the_flux_every_photon_carries() {
        // a point light into one cone and into its cube map's cells, a directional light
        // through its beam's cells: each photon's flux, bit for bit; a spot light (falloff)
        // and a point light toward two targets (overlap) have none
        let ball = Sphere {
            center: Vec3A::new(0.2, 0.5, -0.1),
            radius: 0.5,
        };
        let far = Sphere {
            center: Vec3A::new(3.0, 0.5, 0.0),
            radius: 0.3,
        };
        let world = Sphere {
            center: Vec3A::ZERO,
            radius: 6.0,
        };
        let point = Light::Point {
            position: Vec3A::new(-1.2, 2.6, 0.8),
            intensity: Vec3A::new(12.0, 7.0, 3.0),
        };
        let directional = Light::Directional {
            direction: Vec3A::new(0.3, -1.0, 0.2).normalize(),
            irradiance: Vec3A::new(2.0, 1.5, 0.7),
        };
        let pieces = [Piece::Ball(ball), Piece::Ball(far)];
        let mut rng = SmallRng::seed_from_u64(9);
        for (light, targets, pieces) in [
            (&point, vec![ball], None),
            (&point, vec![ball], Some(&pieces[..])),
            (&directional, vec![ball], Some(&pieces[..])),
        ] {
            let aim = light.aim(&targets, pieces);
            let flux = light.constant_flux(aim.as_ref()).expect("a constant flux");
            for _ in 0..1000 {
                if let Some((_, f)) = light.aimed_photon(&targets, aim.as_ref(), &world, &mut rng) {
                    assert_eq!(f.map(f64::to_bits), flux.map(f64::to_bits));
                }
            }
        }
        let spot = Light::Spot {
            position: Vec3A::new(-1.2, 2.6, 0.8),
            axis: Vec3A::NEG_Y,
            intensity: Vec3A::ONE,
            cutoff: 0.6,
            beam: 0.3,
        };
        let two = [ball, far];
        assert!(
            spot.constant_flux(spot.aim(&[ball], None).as_ref())
                .is_none()
        );
        assert!(
            point
                .constant_flux(point.aim(&two, None).as_ref())
                .is_none()
        );
    }
}
