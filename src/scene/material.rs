//! Surface materials.

use super::build::checks::{self, Checked};
use super::file::{self as f, MaterialFile};
use crate::spectrum::{LAMBDA_MAX, LAMBDA_MIN, cauchy_from_abbe};
use glam::Vec3A;

/// What a surface does to light.
#[derive(Clone, Copy, Debug, PartialEq)]
pub enum Material {
    /// Lambertian: outgoing radiance = albedo / pi * irradiance.
    Diffuse {
        /// Reflectance per channel.
        albedo: Vec3A,
    },
    /// Perfect specular reflector.
    Mirror {
        /// Reflectance per channel.
        reflectance: Vec3A,
    },
    /// Smooth dielectric with exact Fresnel against the outside medium (index 1).
    Dielectric {
        /// Index of refraction (at 587.56 nm when dispersive).
        ior: f32,
        /// Beer–Lambert absorption per metre, per channel.
        absorption: Vec3A,
        /// Cauchy coefficients (A, B in um^2) of a dispersive glass: n = A + B / lambda^2.
        cauchy: Option<(f32, f32)>,
    },
    /// The surface of an area light (index into the scene's lights); black otherwise.
    Emitter {
        /// Light index.
        light: u32,
    },
}

impl Material {
    /// The index of refraction of a dielectric at wavelength `lambda` (nm), or its plain index
    /// when it does not disperse or no wavelength is traced.
    #[inline]
    pub fn ior_at(ior: f32, cauchy: Option<(f32, f32)>, lambda: Option<f32>) -> f32 {
        match (cauchy, lambda) {
            (Some((a, b)), Some(l)) => a + b / (l * l * 1e-6),
            _ => ior,
        }
    }

    /// True for a dielectric whose index depends on the wavelength.
    pub fn is_dispersive(&self) -> bool {
        matches!(
            self,
            Material::Dielectric {
                cauchy: Some(_),
                ..
            }
        )
    }

    /// True for materials that reflect or refract specularly.
    pub fn is_specular(&self) -> bool {
        matches!(self, Material::Mirror { .. } | Material::Dielectric { .. })
    }

    /// The material that `[materials.NAME]` (`path`) describes, every field checked.
    pub(super) fn from_file(path: &str, m: &MaterialFile) -> Checked<Material> {
        Ok(match m {
            MaterialFile::Diffuse(f::DiffuseMaterial { albedo }) => Material::Diffuse {
                albedo: checks::reflectance(&format!("{path}.albedo"), *albedo)?,
            },
            MaterialFile::Mirror(f::MirrorMaterial { reflectance }) => Material::Mirror {
                reflectance: checks::reflectance(&format!("{path}.reflectance"), *reflectance)?,
            },
            MaterialFile::Dielectric(d) => {
                let ior = checks::positive(&format!("{path}.ior"), d.ior)?;
                let cauchy = dispersion(path, ior, d)?;
                Material::Dielectric {
                    ior,
                    absorption: checks::non_negative(&format!("{path}.absorption"), d.absorption)?,
                    cauchy,
                }
            }
        })
    }
}

/// The Cauchy coefficients of dielectric `d` (index `ior`), from its abbe number or its own
/// coefficients; None when it does not disperse.
fn dispersion(path: &str, ior: f32, d: &f::DielectricMaterial) -> Checked<Option<(f32, f32)>> {
    match (d.abbe, d.cauchy) {
        (Some(_), Some(_)) => Err(format!("{path}: give abbe or cauchy, not both")),
        (Some(v), None) => Ok(Some(cauchy_from_abbe(
            ior,
            checks::positive(&format!("{path}.abbe"), v)?,
        ))),
        (None, Some([a, b])) => {
            let n = |nm: f32| a + b / (nm * nm * 1e-6);
            if !(a.is_finite() && b.is_finite() && n(LAMBDA_MIN) > 0.0 && n(LAMBDA_MAX) > 0.0) {
                return Err(format!(
                    "{path}.cauchy: expected [A, B] giving a positive index over 380-780 nm, got [{a}, {b}]"
                ));
            }
            Ok(Some((a, b)))
        }
        (None, None) => Ok(None),
    }
}
