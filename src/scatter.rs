//! Stochastic scattering at specular surfaces, shared by the particle tracers (light pass,
//! light tracer, path tracer): mirror reflection, Fresnel-weighted choice between dielectric
//! reflection and refraction (total internal reflection included), Beer–Lambert absorption.

use crate::accel::Arrival;
use crate::optics::{beer_lambert, fresnel_dielectric, reflect, refract};
use crate::scene::Material;
use glam::Vec3A;

/// The direction a particle leaves in and the factor its weight is multiplied by.
#[derive(Clone, Copy, Debug)]
pub struct Bounce {
    /// Unit outgoing direction.
    pub dir: Vec3A,
    /// Per-channel weight factor (reflectance, absorption, radiance scaling).
    pub weight: Vec3A,
}

/// Which quantity a particle carries: radiance (camera paths) scales by (n_i/n_t)^2 when it
/// crosses a dielectric interface; flux and importance (light paths) do not.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum Transport {
    /// Paths traced from the camera.
    Radiance,
    /// Paths traced from the lights.
    Flux,
}

/// Scatters a particle arriving along `d` at a specular surface `at` (its normals face the
/// incident side; inside a dielectric the segment just crossed, `at.t`, absorbs); `u` is a
/// uniform number for the Fresnel choice and `lambda` the wavelength (nm) the particle carries,
/// if any. None for materials that are not specular.
#[inline]
pub fn specular(
    material: &Material,
    at: &Arrival,
    d: Vec3A,
    u: f32,
    lambda: Option<f32>,
    transport: Transport,
) -> Option<Bounce> {
    let (ng, ns) = (at.ng, at.ns);
    match *material {
        Material::Mirror { reflectance } => Some(Bounce {
            dir: reflect(d, ns),
            weight: reflectance,
        }),
        Material::Dielectric {
            ior,
            absorption,
            cauchy,
        } => {
            let ior = Material::ior_at(ior, cauchy, lambda);
            let att = if at.front {
                Vec3A::ONE
            } else {
                beer_lambert(absorption, at.t)
            };
            let eta = if at.front { ior } else { 1.0 / ior };
            let f = fresnel_dielectric((-d.dot(ns)).max(0.0), eta);
            match refract(d, ns, eta).filter(|t| t.dot(ng) < 0.0) {
                Some(t) if u >= f => {
                    let scale = if transport == Transport::Radiance {
                        1.0 / (eta * eta)
                    } else {
                        1.0
                    };
                    Some(Bounce {
                        dir: t,
                        weight: att * scale,
                    })
                }
                _ => Some(Bounce {
                    dir: reflect(d, ns),
                    weight: att,
                }),
            }
        }
        Material::Diffuse { .. } | Material::Emitter { .. } => None,
    }
}
