//! `Builder::light`: each kind of `[[lights]]` entry to a light, plus its emitting shape.

use super::Builder;
use super::checks::{self, Checked};
use crate::geometry::{Shape, Sphere};
use crate::scene::file::{self as f, LightFile};
use crate::scene::{Light, Material};

impl Builder<'_> {
    /// Adds light `l`; an area light also becomes emitting geometry, object `object`.
    pub(super) fn light(&mut self, path: &str, object: u32, l: &LightFile) -> Checked<()> {
        let light = source(path, l)?;
        let emitter = match light {
            Light::Sphere { sphere, .. } => Some(Shape::Sphere(sphere)),
            Light::Quad { quad, .. } => Some(Shape::Quad(quad)),
            _ => None,
        };
        if let Some(shape) = emitter {
            let m = self.materials.len() as u32;
            self.materials.push(Material::Emitter {
                light: self.lights.len() as u32,
            });
            self.push(shape, m, object);
        }
        self.lights.push(light);
        Ok(())
    }
}

/// The light source that entry `l` (named `path` in messages) describes.
fn source(path: &str, l: &LightFile) -> Checked<Light> {
    let field = |f: &str| format!("{path}.{f}");
    Ok(match l {
        LightFile::Point(f::PointLight {
            position,
            intensity,
        }) => Light::Point {
            position: checks::finite(&field("position"), *position)?,
            intensity: checks::non_negative(&field("intensity"), *intensity)?,
        },
        LightFile::Spot(spot_light) => spot(path, spot_light)?,
        LightFile::Directional(f::DirectionalLight {
            direction,
            irradiance,
        }) => Light::Directional {
            direction: checks::direction(&field("direction"), *direction)?,
            irradiance: checks::non_negative(&field("irradiance"), *irradiance)?,
        },
        LightFile::Sphere(f::SphereLight {
            center,
            radius,
            radiance,
        }) => Light::Sphere {
            sphere: Sphere {
                center: checks::finite(&field("center"), *center)?,
                radius: checks::positive(&field("radius"), *radius)?,
            },
            radiance: checks::non_negative(&field("radiance"), *radiance)?,
        },
        LightFile::Quad(f::QuadLight {
            origin,
            edge_u,
            edge_v,
            radiance,
        }) => Light::Quad {
            quad: checks::quad(path, *origin, *edge_u, *edge_v)?,
            radiance: checks::non_negative(&field("radiance"), *radiance)?,
        },
    })
}

/// A spot light aimed at its `look_at`; the beam defaults to 3/4 of the cutoff angle.
fn spot(path: &str, s: &f::SpotLight) -> Checked<Light> {
    let field = |f: &str| format!("{path}.{f}");
    let position = checks::finite(&field("position"), s.position)?;
    let target = checks::finite(&field("look_at"), s.look_at)?;
    let axis = (target - position)
        .try_normalize()
        .ok_or_else(|| format!("{}: must differ from position", field("look_at")))?;
    let cutoff = checks::angle(&field("cutoff_angle"), s.cutoff_angle, 180.0)?;
    let beam = match s.beam_width {
        Some(b) => checks::angle(&field("beam_width"), b, s.cutoff_angle)?,
        None => 0.75 * cutoff,
    };
    Ok(Light::Spot {
        position,
        axis,
        intensity: checks::non_negative(&field("intensity"), s.intensity)?,
        cutoff,
        beam,
    })
}
