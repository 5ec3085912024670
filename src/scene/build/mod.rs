//! Scene file -> Scene: parse the TOML, check every field, place meshes, build the BVH.

pub(super) mod checks;
mod lights;
mod sdf;
mod shapes;

use super::file::{LightmapFile, RenderFile, SceneFile};
use super::{
    Camera, Light, LightSettings, Material, RenderSettings, Scene, SpecularGeometry, Wavefront,
};
use crate::accel::{Accel, Motion, PrimInfo};
use crate::error::{Error, Result};
use crate::geometry::{Plane, Quad, Shape};
use crate::light;
use crate::lightmap::adaptive::Adaptive;
use crate::lightmap::{Layout, SceneHash};
use checks::Checked;
use glam::Vec3A;
use std::collections::BTreeMap;
use std::path::Path;

/// Default lightmap texel size: the bounded geometry's diagonal over this.
const DEFAULT_TEXELS_PER_DIAGONAL: f32 = 1500.0;
/// How much larger the indirect light's texels are than the lightmap's (it is smooth).
const INDIRECT_COARSER: f32 = 16.0;

/// Most texels a scene's lightmaps may have (about 40 bytes each while rendering).
const MAX_TEXELS: usize = 6 << 20;

/// Reads and builds the scene at `path`.
pub fn load(path: &Path) -> Result<Scene> {
    load_with(path, None, false)
}

/// Reads and builds the scene at `path`, with `texel_size` (m) replacing `lightmap.texel_size`
/// and, if `no_indirect`, `lightmap.indirect` off (its texels are then never built).
pub fn load_with(path: &Path, texel_size: Option<f32>, no_indirect: bool) -> Result<Scene> {
    let text = std::fs::read_to_string(path)
        .map_err(|e| Error::input(path, format!("cannot read scene file: {e}")))?;
    parse_with(&text, path, texel_size, no_indirect)
}

/// Builds a scene from TOML `text`; `path` names it in messages and anchors relative mesh paths.
pub fn parse(text: &str, path: &Path) -> Result<Scene> {
    parse_with(text, path, None, false)
}

/// `parse`, with `texel_size` (m) replacing `lightmap.texel_size` and, if `no_indirect`,
/// `lightmap.indirect` off.
pub fn parse_with(
    text: &str,
    path: &Path,
    texel_size: Option<f32>,
    no_indirect: bool,
) -> Result<Scene> {
    let mut file: SceneFile = toml::from_str(text).map_err(|e| toml_error(text, path, e))?;
    if texel_size.is_some() {
        file.lightmap.texel_size = texel_size;
    }
    file.lightmap.indirect &= !no_indirect;
    Builder::new(path)
        .scene(file)
        .map_err(|m| Error::input(path, m))
}

/// A TOML error in `text` as `field: line L, column C: message`.
fn toml_error(text: &str, path: &Path, e: toml::de::Error) -> Error {
    // a type error inside a tagged entry comes without its key: find it with a second pass
    let (field, e) = match super::file::locate(text) {
        Some((field, precise)) => (format!("{field}: "), precise),
        None => (
            e.span()
                .and_then(|s| key_at(text, s.start))
                .map_or(String::new(), |k| format!("{k}: ")),
            e,
        ),
    };
    let (line, col) = e.span().map_or((1, 1), |s| line_col(text, s.start));
    let message = plain(e.message().lines().next().unwrap_or_default().trim());
    Error::input(path, format!("{field}line {line}, column {col}: {message}"))
}

/// The dotted key of the `key = value` line holding byte `offset` of `text`, with its table
/// (`render.width`, `shapes[2].radius`), if the line has one.
fn key_at(text: &str, offset: usize) -> Option<String> {
    let start = text[..offset.min(text.len())]
        .rfind('\n')
        .map_or(0, |i| i + 1);
    let line = text[start..].lines().next()?;
    let key = line.split_once('=')?.0.trim().trim_matches('"');
    if key.is_empty() || key.starts_with('[') {
        return None;
    }
    let mut table = String::new();
    let mut counts: std::collections::BTreeMap<String, usize> = Default::default();
    for l in text[..start].lines().map(str::trim) {
        if let Some(name) = l.strip_prefix("[[").and_then(|l| l.split_once("]]")) {
            let n = counts.entry(name.0.trim().to_string()).or_insert(0);
            table = format!("{}[{}]", name.0.trim(), *n);
            *n += 1;
        } else if let Some(name) = l.strip_prefix('[').and_then(|l| l.split_once(']')) {
            table = name.0.trim().to_string();
        }
    }
    Some(if table.is_empty() {
        key.to_string()
    } else {
        format!("{table}.{key}")
    })
}

/// A serde message in plain words: Rust type names become what they accept.
fn plain(message: &str) -> String {
    let mut m = message.to_string();
    if let (Some(a), Some(b)) = (m.find("integer `"), m.find("` as i128")) {
        let n = m[a + 9..b].to_string();
        m = format!(
            "{n} is out of range,{}",
            &m[m.find(", expected").map_or(m.len(), |i| i + 1)..]
        );
    }
    for (rust, words) in [
        (
            "expected u32",
            "expected a whole number from 0 to 4294967295",
        ),
        (
            "expected u64",
            "expected a whole number from 0 to 18446744073709551615",
        ),
        ("expected f32", "expected a number"),
        ("expected f64", "expected a number"),
        ("expected a boolean", "expected true or false"),
    ] {
        m = m.replace(rust, words);
    }
    m
}

/// Line and column (both from 1, the column in characters) of byte `offset` of `text`.
fn line_col(text: &str, offset: usize) -> (usize, usize) {
    let before = &text[..offset.min(text.len())];
    let line = before.matches('\n').count() + 1;
    let col = before.rsplit('\n').next().map_or(0, |l| l.chars().count()) + 1;
    (line, col)
}

/// Assembles a Scene from a scene file's parts, checking each as it goes.
struct Builder<'a> {
    /// Folder that relative mesh paths start from.
    dir: &'a Path,
    /// Named materials first, then one emitter per area light.
    materials: Vec<Material>,
    /// Material name -> index into `materials`.
    names: BTreeMap<String, u32>,
    /// Lights, in file order.
    lights: Vec<Light>,
    /// Every primitive with its material and object.
    prims: Vec<(Shape, PrimInfo)>,
    /// Per-vertex normals of mesh triangles (`PrimInfo::normals` indexes this).
    normals: Vec<[Vec3A; 3]>,
    /// (object, motion) of each moving object.
    motions: Vec<(u32, Motion)>,
    /// Notes for the user.
    warnings: Vec<String>,
}

impl<'a> Builder<'a> {
    /// An empty builder for the scene file at `path`.
    fn new(path: &'a Path) -> Self {
        Builder {
            dir: path.parent().unwrap_or(Path::new(".")),
            materials: Vec::new(),
            names: BTreeMap::new(),
            lights: Vec::new(),
            prims: Vec::new(),
            normals: Vec::new(),
            motions: Vec::new(),
            warnings: Vec::new(),
        }
    }

    /// The scene `file` describes.
    fn scene(mut self, file: SceneFile) -> Checked<Scene> {
        let settings = render_settings(&file.render)?;
        let camera = Camera::from_file(&file.camera)?;
        for (name, m) in &file.materials {
            let m = Material::from_file(&format!("materials.{name}"), m)?;
            self.names.insert(name.clone(), self.materials.len() as u32);
            self.materials.push(m);
        }
        for (i, s) in file.shapes.iter().enumerate() {
            self.shape(&format!("shapes[{i}]"), i as u32, s)?;
        }
        for (i, l) in file.lights.iter().enumerate() {
            self.light(&format!("lights[{i}]"), (file.shapes.len() + i) as u32, l)?;
        }
        if self.lights.is_empty() {
            self.warnings
                .push("the scene has no lights: the image will be black".into());
        }
        let light = light_settings(&file.lightmap)?;
        let bounds = self
            .prims
            .iter()
            .filter_map(|p| p.0.aabb())
            .reduce(|a, b| a.union(&b));
        let diagonal = bounds.map_or(1.0, |b| b.diagonal().length().max(1e-3));
        let texel_size = match file.lightmap.texel_size {
            Some(t) => checks::positive("lightmap.texel_size", t)?,
            None => diagonal / DEFAULT_TEXELS_PER_DIAGONAL,
        };
        let centre = bounds.map_or(Vec3A::ZERO, |b| b.center());
        let region = |plane: &Plane| plane_region(plane, centre, 4.0 * diagonal);
        let materials = &self.materials;
        let is_diffuse = |m: u32| matches!(materials[m as usize], Material::Diffuse { .. });
        // the indirect light's coarser texels first: the layout built last numbers the patches
        // the primitives keep, and both number them alike
        let indirect_layout = match light.indirect {
            true => {
                let coarse = texel_size * INDIRECT_COARSER;
                let (l, warning) =
                    Layout::build_within(&mut self.prims, is_diffuse, coarse, region, MAX_TEXELS)?;
                self.warnings.extend(warning);
                Some(std::sync::Arc::new(l))
            }
            false => None,
        };
        let (layout, warning) =
            Layout::build_within(&mut self.prims, is_diffuse, texel_size, region, MAX_TEXELS)?;
        self.warnings.extend(warning);
        debug_assert!(
            indirect_layout
                .as_ref()
                .is_none_or(|l| l.patches.len() == layout.patches.len())
        );
        let is_specular = |m: u32| self.materials[m as usize].is_specular();
        let targets = light::specular_targets(&self.prims, is_specular, &self.motions, region);
        let geometry = light::geometry_pieces(&self.prims, &self.motions);
        // a shutter of zero length shows every object at its shutter-open pose
        let motion_blur = shutter_open(file.camera.shutter)? && !self.motions.is_empty();
        let motions = if motion_blur {
            std::mem::take(&mut self.motions)
        } else {
            Vec::new()
        };
        let hash = scene_hash(
            &self.prims,
            &self.normals,
            &self.materials,
            &self.lights,
            &layout,
            &light,
            &motions,
        );
        let specular = SpecularGeometry {
            triangles: self
                .prims
                .iter()
                .filter(|p| is_specular(p.1.material) && matches!(p.0, Shape::Triangle(_)))
                .count() as u64,
            distance_fields: self
                .prims
                .iter()
                .any(|p| is_specular(p.1.material) && matches!(p.0, Shape::Sdf(_))),
        };
        let spectral = self
            .prims
            .iter()
            .any(|p| self.materials[p.1.material as usize].is_dispersive());
        Ok(Scene {
            camera,
            settings,
            materials: self.materials,
            lights: self.lights,
            accel: Accel::build(self.prims, self.normals, &motions),
            warnings: self.warnings,
            light,
            targets,
            geometry,
            layout: std::sync::Arc::new(layout),
            indirect_layout,
            hash,
            spectral,
            motion_blur,
            specular,
        })
    }

    /// The index of material `name`, used by the entry at `path`.
    fn material_id(&self, path: &str, name: &str) -> Checked<u32> {
        self.names.get(name).copied().ok_or_else(|| {
            let known: Vec<&str> = self.names.keys().map(String::as_str).collect();
            format!(
                "{path}.material: unknown material {name:?} (defined: {})",
                if known.is_empty() {
                    "none".into()
                } else {
                    known.join(", ")
                }
            )
        })
    }

    /// Adds one primitive of object `object` with material `material`.
    fn push(&mut self, shape: Shape, material: u32, object: u32) {
        self.prims.push((shape, PrimInfo::new(material, object)));
    }
}

/// `[render]`, checked.
fn render_settings(r: &RenderFile) -> Checked<RenderSettings> {
    let settings = RenderSettings {
        width: r.width,
        height: r.height,
        spp: r.spp,
        light_samples: r.light_samples,
        max_depth: r.max_depth,
        threshold: r.threshold,
        seed: r.seed,
        exposure: r.exposure,
    };
    settings.validate()?;
    Ok(settings)
}

/// The light pass settings of `[lightmap]`, checked (the adaptive fields even when the scene
/// is not adaptive: a flag may make it so).
fn light_settings(l: &LightmapFile) -> Checked<LightSettings> {
    let adaptive = Adaptive::from_mb(l.budget_mb, l.noise_target);
    super::settings::validate_adaptive(&adaptive)?;
    let light = LightSettings {
        photons: l.photons,
        max_depth: l.max_depth,
        adaptive: l.adaptive.then_some(adaptive),
        indirect: l.indirect,
        wavefront: match (l.wavefront, l.wavefront_vertices) {
            (Some(false), _) => Wavefront::Off,
            (Some(true), _) | (None, Some(_)) => Wavefront::On,
            (None, None) => Wavefront::Auto,
        },
        wavefront_vertices: l.wavefront_vertices,
    };
    light.validate()?;
    Ok(light)
}

/// True when the shutter `[open, close]` (default `[0, 0]`) stays open for a while.
fn shutter_open(shutter: Option<[f32; 2]>) -> Checked<bool> {
    let shutter = shutter.unwrap_or([0.0, 0.0]);
    if !(shutter[0].is_finite() && shutter[1].is_finite() && shutter[0] <= shutter[1]) {
        return Err(format!(
            "camera.shutter: expected [open, close] seconds with open <= close, got {shutter:?}"
        ));
    }
    Ok(shutter[1] > shutter[0])
}

/// The square region (side `side`, centred on `centre`'s projection) that stands for an
/// infinite plane in the lightmap.
fn plane_region(plane: &Plane, centre: Vec3A, side: f32) -> Quad {
    let n = plane.normal;
    let c = centre - (centre - plane.point).dot(n) * n;
    let (t1, t2) = (
        crate::sampling::to_frame(n, Vec3A::X),
        crate::sampling::to_frame(n, Vec3A::Y),
    );
    Quad {
        origin: c - 0.5 * side * (t1 + t2),
        edge_u: side * t1,
        edge_v: side * t2,
    }
}

/// Hash of what a lightmap depends on: every primitive (the bits of its floats, a distance
/// field's text), its material, object and corner normals, every material, light, the
/// layout, the photons' depth cap and the motions.
fn scene_hash(
    prims: &[(Shape, PrimInfo)],
    normals: &[[Vec3A; 3]],
    materials: &[Material],
    lights: &[Light],
    layout: &Layout,
    light: &LightSettings,
    motions: &[(u32, Motion)],
) -> u64 {
    let mut h = SceneHash::new();
    h.word(prims.len() as u32);
    for (shape, info) in prims {
        shape_bits(&mut h, shape);
        h.word(info.material);
        h.word(info.object);
        // whether corner normals follow, so no stream of words reads as another
        let corners = normals.get(info.normals as usize);
        h.word(corners.is_some() as u32);
        for v in corners.into_iter().flatten() {
            h.floats(&v.to_array());
        }
    }
    h.add(format_args!(
        "{materials:?}{lights:?}{}{}{motions:?}",
        layout.texel_size, light.max_depth
    ));
    h.of_layout(layout)
}

/// Feeds `shape` to `h`: its kind and the bits of every float it holds (the patterns name
/// every field, so a new one must be added here), a distance field as its text.
fn shape_bits(h: &mut SceneHash, shape: &Shape) {
    use crate::geometry::{Cylinder, OrientedBox, Plane, Sphere, Triangle};
    let mut put = |kind: u32, floats: &[f32]| {
        h.word(kind);
        h.floats(floats);
    };
    match *shape {
        Shape::Triangle(Triangle { v0, v1, v2 }) => {
            put(0, &[v0.x, v0.y, v0.z, v1.x, v1.y, v1.z, v2.x, v2.y, v2.z])
        }
        Shape::Sphere(Sphere { center: c, radius }) => put(1, &[c.x, c.y, c.z, radius]),
        Shape::Quad(Quad {
            origin: o,
            edge_u: u,
            edge_v: v,
        }) => put(2, &[o.x, o.y, o.z, u.x, u.y, u.z, v.x, v.y, v.z]),
        Shape::Plane(Plane {
            point: p,
            normal: n,
        }) => put(3, &[p.x, p.y, p.z, n.x, n.y, n.z]),
        Shape::Box(OrientedBox {
            center: c,
            half: e,
            rotation: q,
        }) => put(4, &[c.x, c.y, c.z, e.x, e.y, e.z, q.x, q.y, q.z, q.w]),
        Shape::Cylinder(Cylinder {
            base: b,
            axis: a,
            radius,
            height,
        }) => put(5, &[b.x, b.y, b.z, a.x, a.y, a.z, radius, height]),
        Shape::Sdf(tree) => {
            h.word(6);
            h.add(format_args!("{tree:?}"));
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn line_and_column_count_from_one() {
        assert_eq!(line_col("a\nbc\nd", 0), (1, 1));
        assert_eq!(line_col("a\nbc\nd", 3), (2, 2));
        assert_eq!(line_col("a\nbc\nd", 5), (3, 1));
    }
}
