//! The scene file's schema: what TOML deserialises into, before any checking.
//! Field-by-field documentation with units is in `scenes/README.md`.

use serde::Deserialize;
use std::collections::BTreeMap;
use toml::Spanned;
use toml::de::{DeTable, DeValue};

mod sdf;

pub use sdf::SdfFile;

/// An internally tagged enum (`type = "..."`) of newtype variants, plus `diagnose`, which
/// deserialises one entry's table as the variant's own struct. serde buffers tagged content and
/// so loses TOML spans; the second, untagged pass recovers the exact line and column of an error.
macro_rules! tagged {
    ($(#[$m:meta])* $name:ident { $($(#[$vm:meta])* $variant:ident($ty:ty) = $tag:literal,)* }) => {
        $(#[$m])*
        #[derive(Debug, Deserialize)]
        #[serde(tag = "type")]
        pub enum $name {
            $($(#[$vm])* #[serde(rename = $tag)] $variant($ty),)*
        }

        impl $name {
            /// The error in `table` (an entry of type `kind`, without its `type` key), if any.
            fn diagnose(kind: &str, table: Spanned<DeTable<'_>>) -> Option<toml::de::Error> {
                match kind {
                    $($tag => <$ty>::deserialize(toml::de::Deserializer::from(table)).err(),)*
                    _ => None,
                }
            }
        }
    };
}

/// Three numbers: a position, a direction or an RGB triple.
pub type Triple = [f32; 3];

/// A whole scene file.
#[derive(Debug, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct SceneFile {
    /// Render settings (all optional).
    #[serde(default)]
    pub render: RenderFile,
    /// Light pass and lightmap settings (all optional).
    #[serde(default)]
    pub lightmap: LightmapFile,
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
    /// Shadow rays per area light and pixel, at least (a sample casts ceil(light_samples / spp)).
    pub light_samples: u32,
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
            light_samples: 16,
            max_depth: 12,
            threshold: 1e-3,
            seed: 0,
            exposure: 0.0,
        }
    }
}

/// Default memory budget of adaptive lightmaps (MB).
pub const DEFAULT_BUDGET_MB: f64 = 64.0;
/// Default relative noise an adaptive texel may keep.
pub const DEFAULT_NOISE_TARGET: f64 = 1.0;

/// `[lightmap]`: the light pass's photon budget and the lightmaps' resolution.
#[derive(Debug, Deserialize)]
#[serde(deny_unknown_fields, default)]
pub struct LightmapFile {
    /// Photons shot by the light pass.
    pub photons: u64,
    /// Most specular bounces of a photon.
    pub max_depth: u32,
    /// Texel edge length in metres (default: the scene's bounding-box diagonal / 1500).
    pub texel_size: Option<f32>,
    /// Adaptive texels: quadtrees refined where a pilot batch finds structure.
    pub adaptive: bool,
    /// Most megabytes adaptive lightmaps may take.
    pub budget_mb: f64,
    /// Relative noise an adaptive texel may keep.
    pub noise_target: f64,
    /// Also light that bounced between diffuse surfaces (a second photon population).
    pub indirect: bool,
    /// Caustic wavefronts instead of random photons for the lights they cover (default:
    /// where they resolve the specular geometry).
    pub wavefront: Option<bool>,
    /// Vertex budget of the wavefronts (implies `wavefront`; default: one per 64 photons).
    pub wavefront_vertices: Option<u64>,
}

impl Default for LightmapFile {
    fn default() -> Self {
        LightmapFile {
            photons: 2_000_000,
            max_depth: 64,
            texel_size: None,
            adaptive: false,
            budget_mb: DEFAULT_BUDGET_MB,
            noise_target: DEFAULT_NOISE_TARGET,
            indirect: true,
            wavefront: None,
            wavefront_vertices: None,
        }
    }
}

/// `[camera]`.
#[derive(Debug, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct CameraFile {
    /// Camera model: "pinhole" or "thin_lens".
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
    /// Shutter interval [open, close] in seconds (default [0, 0]: no motion blur). Objects with
    /// a `motion` move through it; every eye sample and photon gets a time in it.
    pub shutter: Option<[f32; 2]>,
    /// Thin lens: lens radius in metres (0 gives a pinhole).
    pub aperture: Option<f32>,
    /// Thin lens: distance in metres of the plane in focus, along the view axis (default: the
    /// distance to `look_at`).
    pub focus_distance: Option<f32>,
}

fn pinhole() -> String {
    "pinhole".into()
}

fn y_up() -> Triple {
    [0.0, 1.0, 0.0]
}

tagged! {
    /// One `[materials.NAME]` table.
    MaterialFile {
        /// Lambertian reflector.
        Diffuse(DiffuseMaterial) = "diffuse",
        /// Perfect specular reflector.
        Mirror(MirrorMaterial) = "mirror",
        /// Smooth glass-like interface with exact Fresnel.
        Dielectric(DielectricMaterial) = "dielectric",
    }
}

/// Lambertian reflector.
#[derive(Debug, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct DiffuseMaterial {
    /// Reflectance per channel, in [0, 1].
    pub albedo: Triple,
}

/// Perfect specular reflector.
#[derive(Debug, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct MirrorMaterial {
    /// Reflectance per channel, in [0, 1].
    #[serde(default = "ones")]
    pub reflectance: Triple,
}

/// Smooth glass-like interface with exact Fresnel.
#[derive(Debug, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct DielectricMaterial {
    /// Index of refraction against the outside medium (1.0).
    pub ior: f32,
    /// Beer–Lambert absorption coefficient inside, per metre per channel.
    #[serde(default)]
    pub absorption: Triple,
    /// Dispersion by an Abbe number (`ior` is then the index at 587.56 nm).
    pub abbe: Option<f32>,
    /// Dispersion by Cauchy coefficients [A, B], n = A + B / lambda^2 with lambda in um
    /// (`ior` is then ignored for rendering but kept as the d-line index).
    pub cauchy: Option<[f32; 2]>,
}

fn ones() -> Triple {
    [1.0; 3]
}

tagged! {
    /// One `[[lights]]` entry.
    LightFile {
        /// Isotropic point light.
        Point(PointLight) = "point",
        /// Point light limited to a cone.
        Spot(SpotLight) = "spot",
        /// Parallel light from infinitely far away.
        Directional(DirectionalLight) = "directional",
        /// Lambertian spherical emitter.
        Sphere(SphereLight) = "sphere",
        /// One-sided Lambertian parallelogram emitter; it emits toward `edge_u x edge_v`.
        Quad(QuadLight) = "quad",
    }
}

/// Isotropic point light.
#[derive(Debug, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct PointLight {
    /// Position (m).
    pub position: Triple,
    /// Radiant intensity, W/sr per channel.
    pub intensity: Triple,
}

/// Point light limited to a cone.
#[derive(Debug, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct SpotLight {
    /// Position (m).
    pub position: Triple,
    /// A point the spot is aimed at (m).
    pub look_at: Triple,
    /// Radiant intensity on the axis, W/sr per channel.
    pub intensity: Triple,
    /// Half-angle of the cone in degrees; nothing is emitted outside it.
    #[serde(default = "default_cutoff")]
    pub cutoff_angle: f32,
    /// Half-angle in degrees inside which the intensity is full; it falls linearly in angle
    /// from there to `cutoff_angle`. Default: 3/4 of `cutoff_angle`.
    pub beam_width: Option<f32>,
}

/// Parallel light from infinitely far away.
#[derive(Debug, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct DirectionalLight {
    /// Direction the light travels.
    pub direction: Triple,
    /// Irradiance on a plane perpendicular to `direction`, W/m^2 per channel.
    pub irradiance: Triple,
}

/// Lambertian spherical emitter.
#[derive(Debug, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct SphereLight {
    /// Centre (m).
    pub center: Triple,
    /// Radius (m).
    pub radius: f32,
    /// Emitted radiance, W sr^-1 m^-2 per channel.
    pub radiance: Triple,
}

/// One-sided Lambertian parallelogram emitter; it emits toward `edge_u x edge_v`.
#[derive(Debug, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct QuadLight {
    /// One corner (m).
    pub origin: Triple,
    /// First edge from `origin` (m).
    pub edge_u: Triple,
    /// Second edge from `origin` (m).
    pub edge_v: Triple,
    /// Emitted radiance, W sr^-1 m^-2 per channel.
    pub radiance: Triple,
}

fn default_cutoff() -> f32 {
    20.0
}

tagged! {
    /// One `[[shapes]]` entry.
    ShapeFile {
        /// A sphere.
        Sphere(SphereShape) = "sphere",
        /// A parallelogram; its normal is along `edge_u x edge_v`.
        Quad(QuadShape) = "quad",
        /// An infinite plane.
        Plane(PlaneShape) = "plane",
        /// A box, rotated about its centre.
        Box(BoxShape) = "box",
        /// An open cylinder (a tube without caps).
        Cylinder(CylinderShape) = "cylinder",
        /// A triangle mesh from an OBJ file.
        Mesh(MeshShape) = "mesh",
        /// A signed-distance-field object (sphere traced).
        Sdf(SdfShape) = "sdf",
    }
}

/// A sphere.
#[derive(Debug, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct SphereShape {
    /// Material name.
    pub material: String,
    /// Centre (m).
    pub center: Triple,
    /// Radius (m).
    pub radius: f32,
    /// Rigid motion over the shutter (none: static).
    #[serde(default)]
    pub motion: Option<MotionFile>,
}

/// A parallelogram; its normal is along `edge_u x edge_v`.
#[derive(Debug, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct QuadShape {
    /// Material name.
    pub material: String,
    /// One corner (m).
    pub origin: Triple,
    /// First edge (m).
    pub edge_u: Triple,
    /// Second edge (m).
    pub edge_v: Triple,
    /// Rigid motion over the shutter (none: static).
    #[serde(default)]
    pub motion: Option<MotionFile>,
}

/// An infinite plane.
#[derive(Debug, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct PlaneShape {
    /// Material name.
    pub material: String,
    /// A point on the plane (m).
    pub point: Triple,
    /// Normal.
    pub normal: Triple,
    /// Rigid motion over the shutter (none: static).
    #[serde(default)]
    pub motion: Option<MotionFile>,
}

/// A box, rotated about its centre.
#[derive(Debug, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct BoxShape {
    /// Material name.
    pub material: String,
    /// Centre (m).
    pub center: Triple,
    /// Full extents along the box's own axes (m).
    pub size: Triple,
    /// Rotation in degrees about x, then y, then z.
    #[serde(default)]
    pub rotate: Triple,
    /// Rigid motion over the shutter (none: static).
    #[serde(default)]
    pub motion: Option<MotionFile>,
}

/// An open cylinder (a tube without caps).
#[derive(Debug, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct CylinderShape {
    /// Material name.
    pub material: String,
    /// Centre of the base circle (m).
    pub base: Triple,
    /// Axis direction from the base toward the top.
    #[serde(default = "y_up")]
    pub axis: Triple,
    /// Radius (m).
    pub radius: f32,
    /// Height along the axis (m).
    pub height: f32,
    /// Rigid motion over the shutter (none: static).
    #[serde(default)]
    pub motion: Option<MotionFile>,
}

/// A signed-distance-field object.
#[derive(Debug, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct SdfShape {
    /// Material name.
    pub material: String,
    /// The field, as an expression tree.
    pub sdf: SdfFile,
    /// Rigid motion over the shutter (none: static).
    #[serde(default)]
    pub motion: Option<MotionFile>,
}

/// A triangle mesh from an OBJ file.
#[derive(Debug, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct MeshShape {
    /// Material name.
    pub material: String,
    /// Path of the OBJ file, relative to the scene file.
    pub file: String,
    /// Scale factors along x, y, z (applied first).
    #[serde(default = "ones")]
    pub scale: Triple,
    /// Rotation in degrees about x, then y, then z (applied second).
    #[serde(default)]
    pub rotate: Triple,
    /// Translation (m) (applied last).
    #[serde(default)]
    pub translate: Triple,
    /// Rigid motion over the shutter (none: static).
    #[serde(default)]
    pub motion: Option<MotionFile>,
}

/// A shape's rigid motion from shutter open to shutter close, about its bounding-box centre.
#[derive(Debug, Deserialize, Default)]
#[serde(deny_unknown_fields)]
pub struct MotionFile {
    /// Displacement (m) over the shutter.
    #[serde(default)]
    pub translate: Triple,
    /// Rotation (degrees about x, then y, then z) over the shutter.
    #[serde(default)]
    pub rotate: Triple,
}

impl ShapeFile {
    /// The name of the shape's material.
    pub(super) fn material(&self) -> &str {
        match self {
            ShapeFile::Sphere(s) => &s.material,
            ShapeFile::Quad(s) => &s.material,
            ShapeFile::Plane(s) => &s.material,
            ShapeFile::Box(s) => &s.material,
            ShapeFile::Cylinder(s) => &s.material,
            ShapeFile::Mesh(s) => &s.material,
            ShapeFile::Sdf(s) => &s.material,
        }
    }

    /// The shape's motion, if it moves.
    pub fn motion(&self) -> Option<&MotionFile> {
        match self {
            ShapeFile::Sphere(s) => s.motion.as_ref(),
            ShapeFile::Quad(s) => s.motion.as_ref(),
            ShapeFile::Plane(s) => s.motion.as_ref(),
            ShapeFile::Box(s) => s.motion.as_ref(),
            ShapeFile::Cylinder(s) => s.motion.as_ref(),
            ShapeFile::Mesh(s) => s.motion.as_ref(),
            ShapeFile::Sdf(s) => s.motion.as_ref(),
        }
    }
}

/// Finds the entry and key of a deserialisation error that serde reported without a precise
/// location: returns the entry's path with the key (e.g. `shapes[1].radius`) and the error.
pub fn locate(text: &str) -> Option<(String, toml::de::Error)> {
    type Diagnose = fn(&str, Spanned<DeTable<'_>>) -> Option<toml::de::Error>;
    let doc = DeTable::parse(text).ok()?.into_inner();
    let mut entries: Vec<(String, &Spanned<DeValue<'_>>, Diagnose)> = Vec::new();
    for (section, diagnose) in [
        ("lights", LightFile::diagnose as Diagnose),
        ("shapes", ShapeFile::diagnose),
    ] {
        if let Some(items) = doc.get(section).and_then(|v| v.get_ref().as_array()) {
            entries.extend(
                items
                    .iter()
                    .enumerate()
                    .map(|(i, v)| (format!("{section}[{i}]"), v, diagnose)),
            );
        }
    }
    if let Some(materials) = doc.get("materials").and_then(|v| v.get_ref().as_table()) {
        entries.extend(materials.iter().map(|(k, v)| {
            (
                format!("materials.{}", k.get_ref()),
                v,
                MaterialFile::diagnose as Diagnose,
            )
        }));
    }
    entries.into_iter().find_map(|(path, value, diagnose)| {
        let table = value.get_ref().as_table()?;
        let kind = table.get("type")?.get_ref().as_str()?;
        let rest: DeTable<'_> = table
            .iter()
            .filter(|(k, _)| k.get_ref() != "type")
            .map(|(k, v)| (k.clone(), v.clone()))
            .collect();
        let err = diagnose(kind, Spanned::new(value.span(), rest))?;
        let at = err.span().map_or(0, |s| s.start);
        let key = table
            .iter()
            .find(|(k, v)| k.span().contains(&at) || v.span().contains(&at))
            .map(|(k, _)| k.get_ref().to_string());
        Some((key.map_or(path.clone(), |k| format!("{path}.{k}")), err))
    })
}
