//! Stochastic scattering at specular surfaces, shared by the particle tracers (light pass,
//! light tracer, path tracer): mirror reflection, Fresnel-weighted choice between dielectric
//! reflection and refraction (total internal reflection included), Beer–Lambert absorption.

use crate::accel::Arrival;
use crate::optics::{Interface, beer_lambert, reflect};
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

/// Both ways a particle may leave a specular surface: mirror reflection, or a dielectric's
/// reflection and refraction (None under total internal reflection), each `Bounce` weighted
/// by absorption and radiance scaling but not by the Fresnel split, which `fresnel` gives
/// (the reflected share where there is a refracted branch).
#[derive(Clone, Copy, Debug)]
pub struct Branches {
    /// The reflected direction and its weight.
    pub reflected: Bounce,
    /// The refracted direction and its weight, where light refracts.
    pub refracted: Option<Bounce>,
    /// Fresnel reflectance: the reflected branch's share where both exist.
    pub fresnel: f32,
}

/// The branches of a particle arriving along `d` at a specular surface `at` (its normals face
/// the incident side; inside a dielectric the segment just crossed, `at.t`, absorbs), for
/// wavelength `lambda` (nm), if any. None for materials that are not specular.
#[inline]
pub fn specular_branches(
    material: &Material,
    at: &Arrival,
    d: Vec3A,
    lambda: Option<f32>,
    transport: Transport,
) -> Option<Branches> {
    let (ng, ns) = (at.ng, at.ns);
    match *material {
        Material::Mirror { reflectance } => Some(Branches {
            reflected: Bounce {
                dir: reflect(d, ns),
                weight: reflectance,
            },
            refracted: None,
            fresnel: 1.0,
        }),
        Material::Dielectric {
            ior,
            absorption,
            cauchy,
        } => {
            let (eta, att, scale) = dielectric(ior, absorption, cauchy, at, lambda, transport);
            let interface = Interface::new(d, ns, eta);
            Some(Branches {
                reflected: Bounce {
                    dir: reflect(d, ns),
                    weight: att,
                },
                refracted: interface
                    .refracted()
                    .filter(|t| t.dot(ng) < 0.0)
                    .map(|t| Bounce {
                        dir: t,
                        weight: att * scale,
                    }),
                fresnel: interface.fresnel(),
            })
        }
        Material::Diffuse { .. } | Material::Emitter { .. } => None,
    }
}

/// A dielectric's relative index `eta` on the side `at` arrives from, the absorption of the
/// segment just crossed (inside: Beer–Lambert over `at.t`) and the radiance scaling of the
/// refracted branch.
#[inline]
fn dielectric(
    ior: f32,
    absorption: Vec3A,
    cauchy: Option<(f32, f32)>,
    at: &Arrival,
    lambda: Option<f32>,
    transport: Transport,
) -> (f32, Vec3A, f32) {
    let ior = Material::ior_at(ior, cauchy, lambda);
    let att = if at.front {
        Vec3A::ONE
    } else {
        beer_lambert(absorption, at.t)
    };
    let eta = if at.front { ior } else { 1.0 / ior };
    let scale = if transport == Transport::Radiance {
        1.0 / (eta * eta)
    } else {
        1.0
    };
    (eta, att, scale)
}

/// Scatters a particle arriving along `d` at a specular surface `at` (as `specular_branches`);
/// `u` is a uniform number for the Fresnel choice. None for materials that are not specular.
/// A dielectric works out only the branch it takes.
#[inline]
pub fn specular(
    material: &Material,
    at: &Arrival,
    d: Vec3A,
    u: f32,
    lambda: Option<f32>,
    transport: Transport,
) -> Option<Bounce> {
    let Material::Dielectric {
        ior,
        absorption,
        cauchy,
    } = *material
    else {
        return specular_branches(material, at, d, lambda, transport).map(|b| b.reflected);
    };
    let (eta, att, scale) = dielectric(ior, absorption, cauchy, at, lambda, transport);
    let ns = at.ns;
    let interface = Interface::new(d, ns, eta);
    if u >= interface.fresnel()
        && let Some(t) = interface.refracted().filter(|t| t.dot(at.ng) < 0.0)
    {
        return Some(Bounce {
            dir: t,
            weight: att * scale,
        });
    }
    Some(Bounce {
        dir: reflect(d, ns),
        weight: att,
    })
}
