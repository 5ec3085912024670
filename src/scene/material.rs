//! Surface materials.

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
}
