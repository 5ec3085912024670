//! Photons aimed at the specular objects: cones around their bounding spheres for point, spot
//! and area lights, discs across the beam for directional lights. The light pass's emission.

use super::Light;
use super::directions::{Beam, Directions, Piece};
use crate::accel::{Motion, PrimInfo};
use crate::geometry::{Plane, Quad, Shape, Sphere, offset_origin};
use crate::sampling::{to_frame, uniform_sphere};
use glam::{DVec3, Vec3A};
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

    /// Whether `wavefront_point` covers this light: point, spot and directional lights, whose
    /// caustics are deterministic functions of the emission direction or beam position.
    pub fn has_wavefront(&self) -> bool {
        matches!(
            self,
            Light::Point { .. } | Light::Spot { .. } | Light::Directional { .. }
        )
    }

    /// Point (u, v) of the unit square on this light's wavefront toward `targets[target]`
    /// (directional: from upstream of `world`), or None for lights without wavefronts and
    /// for a cone too wide for its map (the light within 15 degrees of inside the target's
    /// bounding sphere). Point and spot lights map the square onto the tangent plane of the
    /// cone around the target (gnomonic: straight lines there are great circles, so a
    /// triangle of the square is a spherical triangle of directions whose solid angle is
    /// exact); directional lights map it onto the square across the beam around the disc
    /// that covers the target (affine). Points outside the cone or the disc carry no ray.
    pub fn wavefront_point(
        &self,
        targets: &[Sphere],
        target: usize,
        world: &Sphere,
        (u, v): (f64, f64),
    ) -> Option<WavefrontPoint> {
        let (x, y) = (2.0 * u - 1.0, 2.0 * v - 1.0);
        let t = &targets[target];
        let cone_point = |position: Vec3A| {
            let (axis, omc) = cone(position, t);
            let cos_max = 1.0 - omc;
            if cos_max < (75f64).to_radians().cos() {
                return None;
            }
            let tan_max = (1.0 - cos_max * cos_max).sqrt() / cos_max;
            let (axis, (t1, t2)) = (axis.as_dvec3(), frame_f64(axis));
            let dir = (axis + (x * t1 + y * t2) * tan_max).normalize();
            let inside = 1.0 - axis.dot(dir) <= omc * (1.0 + 1e-9);
            Some((
                dir,
                inside,
                cones_covering(position, targets, dir.as_vec3a()),
            ))
        };
        match *self {
            Light::Point {
                position,
                intensity,
            } => {
                let (dir, inside, m) = cone_point(position)?;
                let ray = Ray::new(position, dir.as_vec3a(), 0.0, f32::INFINITY);
                Some(WavefrontPoint {
                    at: dir,
                    ray: inside.then(|| (ray, scaled(intensity, 1.0 / m as f64), m)),
                })
            }
            Light::Spot {
                position,
                axis,
                intensity,
                cutoff,
                beam,
            } => {
                let (dir, inside, m) = cone_point(position)?;
                let f = Light::spot_falloff(axis, cutoff, beam, dir.as_vec3a()) as f64;
                let ray = Ray::new(position, dir.as_vec3a(), 0.0, f32::INFINITY);
                Some(WavefrontPoint {
                    at: dir,
                    ray: (inside && f > 0.0).then(|| (ray, scaled(intensity, f / m as f64), m)),
                })
            }
            Light::Directional {
                direction,
                irradiance,
            } => {
                let (t1, t2) = frame_f64(direction);
                let r = t.radius as f64;
                let at = t.center.as_dvec3() + (x * t1 + y * t2) * r;
                let p = at.as_vec3a();
                let m = discs_covering(targets, direction, p);
                let back = (p - world.center).dot(direction) + world.radius;
                let ray = Ray::new(p - direction * back.max(0.0), direction, 0.0, f32::INFINITY);
                Some(WavefrontPoint {
                    at,
                    ray: (x * x + y * y <= 1.0)
                        .then(|| (ray, scaled(irradiance, 1.0 / m as f64), m)),
                })
            }
            Light::Sphere { .. } | Light::Quad { .. } => None,
        }
    }

    /// The measure of the wavefront triangle whose corners are at `a`, `b`, `c`
    /// (`WavefrontPoint::at`): the solid angle of the spherical triangle of directions from a
    /// point or spot light (Van Oosterom and Strackee), the area across a directional beam.
    pub fn wavefront_measure(&self, a: DVec3, b: DVec3, c: DVec3) -> f64 {
        match self {
            Light::Point { .. } | Light::Spot { .. } => {
                let det = a.dot(b.cross(c)).abs();
                2.0 * det.atan2(1.0 + a.dot(b) + b.dot(c) + c.dot(a))
            }
            _ => 0.5 * (b - a).cross(c - a).length(),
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
        [v.x as f64 * k, v.y as f64 * k, v.z as f64 * k]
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

/// Solid angle (sr) and `1 - cos` of the half-angle of the cone from `x` around `s`
/// (the whole sphere of directions when `x` is inside it).
#[inline]
fn cone(x: Vec3A, s: &Sphere) -> (Vec3A, f64) {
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
struct Cone {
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
    cones: Vec<Cone>,
    total: f64,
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
    fn sample(&self, rng: &mut SmallRng) -> Option<(Vec3A, f64)> {
        sample_among(&self.cones, self.total, rng)
    }
}

/// A direction from `x` uniform in the union of the cones toward `targets`, with its weight
/// 1 / pdf (total solid angle over the number of cones that contain it). None if there is none.
fn sample_cones(x: Vec3A, targets: &[Sphere], rng: &mut SmallRng) -> Option<(Vec3A, f64)> {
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
fn cone_weight(total: f64, m: usize) -> f64 {
    2.0 * PI * total / m as f64
}

/// `v` per channel times `k`, in f64.
#[inline]
fn scaled(v: Vec3A, k: f64) -> [f64; 3] {
    [v.x as f64 * k, v.y as f64 * k, v.z as f64 * k]
}

/// How many of the cones from `x` toward `targets` contain the unit direction `dir` (at
/// least 1: the one it was drawn from).
fn cones_covering(x: Vec3A, targets: &[Sphere], dir: Vec3A) -> usize {
    covering(targets.iter().map(|t| cone(x, t)), dir)
}

/// How many of `cones` contain the unit direction `dir` (at least 1).
fn covering(cones: impl Iterator<Item = (Vec3A, f64)>, dir: Vec3A) -> usize {
    cones
        .filter(|(a, omc)| 1.0 - a.dot(dir) as f64 <= omc * (1.0 + 1e-6) + 1e-12)
        .count()
        .max(1)
}

/// How many of the discs across a beam along `d` that cover `targets` contain the point `x`
/// (at least 1).
fn discs_covering(targets: &[Sphere], d: Vec3A, x: Vec3A) -> usize {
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
fn sample_discs(d: Vec3A, targets: &[Sphere], rng: &mut SmallRng) -> Option<(Vec3A, f64)> {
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

/// A point of a light's wavefront (`Light::wavefront_point`).
#[derive(Clone, Copy, Debug)]
pub struct WavefrontPoint {
    /// Where it lies on the emission domain: the unit direction (point and spot lights) or
    /// the point across the beam (directional lights).
    pub at: DVec3,
    /// Its ray, the light's flux density there (W/sr or W/m^2 per channel, shared among the
    /// m targets' wavefronts that cover it) and m; None outside the cone or disc.
    pub ray: Option<(Ray, [f64; 3], usize)>,
}

/// Two unit vectors completing `w` (unit) to an orthonormal frame, in f64.
fn frame_f64(w: Vec3A) -> (DVec3, DVec3) {
    (
        to_frame(w, Vec3A::X).as_dvec3().normalize(),
        to_frame(w, Vec3A::Y).as_dvec3().normalize(),
    )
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
