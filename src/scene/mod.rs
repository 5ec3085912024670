//! A scene ready to render: camera, settings, materials, lights and the BVH, built from a
//! TOML scene file (see `scenes/README.md`).

mod build;
mod camera;
pub mod file;
mod material;
mod mesh;
mod obj_scan;
mod overrides;
mod settings;

pub use crate::light::Light;
pub use build::{load, parse, parse_with};
pub use camera::{Camera, FilmRays};
pub use file::{DEFAULT_BUDGET_MB, DEFAULT_NOISE_TARGET};
pub use material::Material;
pub use mesh::{Mesh, load_obj, placement};
pub use overrides::{Overrides, load_with};
pub use settings::{
    DEFAULT_VERTICES, LightSettings, MAX_DEPTH, PHOTONS_PER_VERTEX, RenderSettings,
    VERTICES_PER_TRIANGLE, WAVEFRONT_VERTICES, Wavefront,
};

use crate::accel::Accel;
use crate::geometry::Sphere;
use crate::light::Piece;
use crate::lightmap::Layout;
use std::sync::Arc;

/// Everything a pass needs to know about a scene.
pub struct Scene {
    /// The camera.
    pub camera: Camera,
    /// Image and sampling settings (the CLI may override them).
    pub settings: RenderSettings,
    /// Materials; `PrimInfo::material` indexes this.
    pub materials: Vec<Material>,
    /// Lights; `Material::Emitter::light` indexes this.
    pub lights: Vec<Light>,
    /// Geometry.
    pub accel: Accel,
    /// Notes for the user (e.g. skipped degenerate triangles).
    pub warnings: Vec<String>,
    /// Light pass settings (the CLI may override them).
    pub light: LightSettings,
    /// Bounding spheres of the specular objects: where the light pass aims its photons.
    pub targets: Vec<Sphere>,
    /// A bound of every object: where the indirect photons of point, spot and directional
    /// lights aim.
    pub geometry: Vec<Piece>,
    /// The patches of every diffuse surface.
    pub layout: Arc<Layout>,
    /// The indirect light's texels (coarser), where the scene asks for indirect light.
    pub indirect_layout: Option<Arc<Layout>>,
    /// Hash of geometry, materials, lights and lightmap layout: what a lightmap depends on.
    pub hash: u64,
    /// True when some shape's material disperses: then every path carries a sampled
    /// wavelength. Otherwise everything stays RGB and pays nothing.
    pub spectral: bool,
    /// True when the shutter is open for a while and some object moves: then every path and
    /// photon carries a time in the shutter.
    pub motion_blur: bool,
    /// What of the specular geometry default wavefronts must resolve.
    pub specular: SpecularGeometry,
}

/// The specular geometry as the default wavefronts (`Wavefront::Auto`) judge it.
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq)]
pub struct SpecularGeometry {
    /// Triangles of specular meshes.
    pub triangles: u64,
    /// Whether some distance field is specular (sphere-traced hits: left to photons unless
    /// wavefronts are asked for).
    pub distance_fields: bool,
}

impl Scene {
    /// Whether wavefronts stand in for photons where they can in a run of `photons` photons,
    /// and at how many vertices.
    pub fn wavefront_vertices(&self, photons: u64) -> Option<u64> {
        let vertices = self.light.wavefront_budget(photons);
        let resolved = !self.specular.distance_fields
            && self
                .specular
                .triangles
                .saturating_mul(VERTICES_PER_TRIANGLE)
                <= vertices;
        match self.light.wavefront {
            Wavefront::Off => None,
            Wavefront::Auto if !resolved => None,
            Wavefront::Auto | Wavefront::On => Some(vertices),
        }
    }
}
