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
        /// Index of refraction.
        ior: f32,
        /// Beer–Lambert absorption per metre, per channel.
        absorption: Vec3A,
    },
    /// The surface of an area light (index into the scene's lights); black otherwise.
    Emitter {
        /// Light index.
        light: u32,
    },
}

impl Material {
    /// True for materials that reflect or refract specularly.
    pub fn is_specular(&self) -> bool {
        matches!(self, Material::Mirror { .. } | Material::Dielectric { .. })
    }
}
