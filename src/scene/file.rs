//! The scene file's schema: what TOML deserialises into, before any checking.
//! Field-by-field documentation with units is in `scenes/README.md`.

use serde::Deserialize;
use std::collections::BTreeMap;

/// Three numbers: a position, a direction or an RGB triple.
pub type Triple = [f32; 3];

/// A whole scene file.
#[derive(Debug, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct SceneFile {
    /// Render settings (all optional).
    #[serde(default)]
    pub render: RenderFile,
    /// The camera.
    pub camera: CameraFile,
    /// Named materials, shared by shapes.
    #[serde(default)]
    pub materials: BTreeMap<String, MaterialFile>,
    /// Light sources.
    #[serde(default)]
    pub lights: Vec<LightFile>,
    /// Geometry.
    #[serde(default)]
    pub shapes: Vec<ShapeFile>,
}

/// `[render]`: image size, sampling and output settings.
#[derive(Debug, Deserialize)]
#[serde(deny_unknown_fields, default)]
pub struct RenderFile {
    /// Image width in pixels.
    pub width: u32,
    /// Image height in pixels.
    pub height: u32,
    /// Samples per pixel.
    pub spp: u32,
    /// Maximum number of specular bounces along a camera path.
    pub max_depth: u32,
    /// Adaptive cut-off: a branch stops when its weight on the pixel falls below this.
    pub threshold: f32,
    /// Random seed.
    pub seed: u64,
    /// PNG exposure in stops (PNG value = radiance * 2^exposure before sRGB encoding).
    pub exposure: f32,
}

impl Default for RenderFile {
    fn default() -> Self {
        RenderFile {
            width: 640,
            height: 480,
            spp: 16,
            max_depth: 12,
            threshold: 1e-3,
            seed: 0,
            exposure: 0.0,
        }
    }
}

/// `[camera]`.
#[derive(Debug, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct CameraFile {
    /// Camera model: "pinhole" (the only one so far; "thin_lens" is planned).
    #[serde(default = "pinhole")]
    pub model: String,
    /// Eye position (m).
    pub position: Triple,
    /// A point the camera looks at (m).
    pub look_at: Triple,
    /// Up direction (need not be unit or orthogonal to the view direction).
    #[serde(default = "y_up")]
    pub up: Triple,
    /// Full horizontal field of view in degrees, across the film's width.
    pub fov: f32,
}

fn pinhole() -> String {
    "pinhole".into()
}

fn y_up() -> Triple {
    [0.0, 1.0, 0.0]
}

/// One `[materials.NAME]` table.
#[derive(Debug, Deserialize)]
#[serde(tag = "type", rename_all = "snake_case", deny_unknown_fields)]
pub enum MaterialFile {
    /// Lambertian reflector.
    Diffuse {
        /// Reflectance per channel, in [0, 1].
        albedo: Triple,
    },
    /// Perfect specular reflector.
    Mirror {
        /// Reflectance per channel, in [0, 1].
        #[serde(default = "ones")]
        reflectance: Triple,
    },
    /// Smooth glass-like interface with exact Fresnel.
    Dielectric {
        /// Index of refraction against the outside medium (1.0).
        ior: f32,
        /// Beer–Lambert absorption coefficient inside, per metre per channel.
        #[serde(default)]
        absorption: Triple,
    },
}

fn ones() -> Triple {
    [1.0; 3]
}

/// One `[[lights]]` entry.
#[derive(Debug, Deserialize)]
#[serde(tag = "type", rename_all = "snake_case", deny_unknown_fields)]
pub enum LightFile {
    /// Isotropic point light.
    Point {
        /// Position (m).
        position: Triple,
        /// Radiant intensity, W/sr per channel.
        intensity: Triple,
    },
    /// Point light limited to a cone.
    Spot {
        /// Position (m).
        position: Triple,
        /// A point the spot is aimed at (m).
        look_at: Triple,
        /// Radiant intensity on the axis, W/sr per channel.
        intensity: Triple,
        /// Half-angle of the cone in degrees; nothing is emitted outside it.
        #[serde(default = "default_cutoff")]
        cutoff_angle: f32,
        /// Half-angle in degrees inside which the intensity is full; it falls linearly in angle
        /// from there to `cutoff_angle`. Default: 3/4 of `cutoff_angle`.
        beam_width: Option<f32>,
    },
    /// Parallel light from infinitely far away.
    Directional {
        /// Direction the light travels.
        direction: Triple,
        /// Irradiance on a plane perpendicular to `direction`, W/m^2 per channel.
        irradiance: Triple,
    },
    /// Lambertian spherical emitter.
    Sphere {
        /// Centre (m).
        center: Triple,
        /// Radius (m).
        radius: f32,
        /// Emitted radiance, W sr^-1 m^-2 per channel.
        radiance: Triple,
    },
    /// One-sided Lambertian parallelogram emitter; it emits toward `edge_u x edge_v`.
    Quad {
        /// One corner (m).
        origin: Triple,
        /// First edge from `origin` (m).
        edge_u: Triple,
        /// Second edge from `origin` (m).
        edge_v: Triple,
        /// Emitted radiance, W sr^-1 m^-2 per channel.
        radiance: Triple,
    },
}

fn default_cutoff() -> f32 {
    20.0
}

/// One `[[shapes]]` entry.
#[derive(Debug, Deserialize)]
#[serde(tag = "type", rename_all = "snake_case", deny_unknown_fields)]
pub enum ShapeFile {
    /// A sphere.
    Sphere {
        /// Material name.
        material: String,
        /// Centre (m).
        center: Triple,
        /// Radius (m).
        radius: f32,
    },
    /// A parallelogram; its normal is along `edge_u x edge_v`.
    Quad {
        /// Material name.
        material: String,
        /// One corner (m).
        origin: Triple,
        /// First edge (m).
        edge_u: Triple,
        /// Second edge (m).
        edge_v: Triple,
    },
    /// An infinite plane.
    Plane {
        /// Material name.
        material: String,
        /// A point on the plane (m).
        point: Triple,
        /// Normal.
        normal: Triple,
    },
    /// A box, rotated about its centre.
    Box {
        /// Material name.
        material: String,
        /// Centre (m).
        center: Triple,
        /// Full extents along the box's own axes (m).
        size: Triple,
        /// Rotation in degrees about x, then y, then z.
        #[serde(default)]
        rotate: Triple,
    },
    /// An open cylinder (a tube without caps).
    Cylinder {
        /// Material name.
        material: String,
        /// Centre of the base circle (m).
        base: Triple,
        /// Axis direction from the base toward the top.
        #[serde(default = "y_up")]
        axis: Triple,
        /// Radius (m).
        radius: f32,
        /// Height along the axis (m).
        height: f32,
    },
    /// A triangle mesh from an OBJ file.
    Mesh {
        /// Material name.
        material: String,
        /// Path of the OBJ file, relative to the scene file.
        file: String,
        /// Scale factors along x, y, z (applied first).
        #[serde(default = "ones")]
        scale: Triple,
        /// Rotation in degrees about x, then y, then z (applied second).
        #[serde(default)]
        rotate: Triple,
        /// Translation (m) (applied last).
        #[serde(default)]
        translate: Triple,
    },
}
