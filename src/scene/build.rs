//! Scene file -> Scene: parse the TOML, check every field, place meshes, build the BVH.

use super::file::{self as f, CameraFile, LightFile, MaterialFile, SceneFile, ShapeFile, Triple};
use super::{Camera, Light, LightSettings, Material, RenderSettings, Scene, load_obj, placement};
use crate::accel::{Accel, Motion, NO_NORMALS, PrimInfo};
use crate::error::{Error, Result};
use crate::lightmap::Layout;
use crate::lightmap::adaptive::Adaptive;
type Checked<T> = std::result::Result<T, String>;

/// Default lightmap texel size: the bounded geometry's diagonal over this.
const DEFAULT_TEXELS_PER_DIAGONAL: f32 = 1500.0;

/// Most texels a scene's lightmaps may have (about 40 bytes each while rendering).
const MAX_TEXELS: usize = 6 << 20;
use crate::geometry::{Cylinder, OrientedBox, Plane, Quad, SdfNode, SdfTree, Shape, Sphere};
use glam::{Quat, Vec3A};
use std::collections::BTreeMap;
use std::path::Path;

/// Reads and builds the scene at `path`.
pub fn load(path: &Path) -> Result<Scene> {
    load_with(path, None)
}

/// Reads and builds the scene at `path`, with `texel_size` (m) replacing `lightmap.texel_size`.
pub fn load_with(path: &Path, texel_size: Option<f32>) -> Result<Scene> {
    let text = std::fs::read_to_string(path)
        .map_err(|e| Error::input(path, format!("cannot read scene file: {e}")))?;
    parse_with(&text, path, texel_size)
}

/// Builds a scene from TOML `text`; `path` names it in messages and anchors relative mesh paths.
pub fn parse(text: &str, path: &Path) -> Result<Scene> {
    parse_with(text, path, None)
}

/// `parse`, with `texel_size` (m) replacing `lightmap.texel_size`.
pub fn parse_with(text: &str, path: &Path, texel_size: Option<f32>) -> Result<Scene> {
    let mut file: SceneFile = toml::from_str(text).map_err(|e| {
        // a type error inside a tagged entry comes without its key: find it with a second pass
        let (field, e) = match super::file::locate(text) {
            Some((field, precise)) => (format!("{field}: "), precise),
            None => (String::new(), e),
        };
        let (line, col) = e.span().map_or((1, 1), |s| line_col(text, s.start));
        let message = e
            .message()
            .lines()
            .next()
            .unwrap_or_default()
            .trim()
            .to_string();
        Error::input(path, format!("{field}line {line}, column {col}: {message}"))
    })?;
    if texel_size.is_some() {
        file.lightmap.texel_size = texel_size;
    }
    Builder::new(path)
        .scene(file)
        .map_err(|m| Error::input(path, m))
}

fn line_col(text: &str, offset: usize) -> (usize, usize) {
    let before = &text[..offset.min(text.len())];
    let line = before.matches('\n').count() + 1;
    let col = before.rsplit('\n').next().map_or(0, |l| l.chars().count()) + 1;
    (line, col)
}

/// Field checks: each returns `field: expected ...` on failure.
mod check {
    use super::{Checked, Triple};
    use glam::Vec3A;

    pub fn finite(path: &str, v: Triple) -> Checked<Vec3A> {
        let v = Vec3A::from(v);
        if v.is_finite() {
            Ok(v)
        } else {
            Err(format!("{path}: expected 3 finite numbers, got {v:?}"))
        }
    }

    pub fn non_negative(path: &str, v: Triple) -> Checked<Vec3A> {
        let v = Vec3A::from(v);
        if v.is_finite() && v.min_element() >= 0.0 {
            Ok(v)
        } else {
            Err(format!(
                "{path}: expected 3 non-negative numbers, got {:?}",
                v.to_array()
            ))
        }
    }

    pub fn reflectance(path: &str, v: Triple) -> Checked<Vec3A> {
        let v = Vec3A::from(v);
        if v.is_finite() && v.min_element() >= 0.0 && v.max_element() <= 1.0 {
            Ok(v)
        } else {
            Err(format!(
                "{path}: expected 3 numbers in [0, 1], got {:?}",
                v.to_array()
            ))
        }
    }

    pub fn direction(path: &str, v: Triple) -> Checked<Vec3A> {
        finite(path, v)?
            .try_normalize()
            .ok_or_else(|| format!("{path}: expected a non-zero direction, got {v:?}"))
    }

    pub fn positive(path: &str, x: f32) -> Checked<f32> {
        if x.is_finite() && x > 0.0 {
            Ok(x)
        } else {
            Err(format!("{path}: expected a positive number, got {x}"))
        }
    }

    pub fn angle(path: &str, degrees: f32, max: f32) -> Checked<f32> {
        if degrees.is_finite() && degrees > 0.0 && degrees <= max {
            Ok(degrees.to_radians())
        } else {
            Err(format!(
                "{path}: expected an angle in (0, {max}] degrees, got {degrees}"
            ))
        }
    }
}

fn rotation(path: &str, degrees: Triple) -> Checked<Quat> {
    let d = check::finite(path, degrees)?;
    Ok(Quat::from_euler(
        glam::EulerRot::ZYX,
        d.z.to_radians(),
        d.y.to_radians(),
        d.x.to_radians(),
    ))
}

fn quad(path: &str, origin: Triple, edge_u: Triple, edge_v: Triple) -> Checked<Quad> {
    let q = Quad {
        origin: check::finite(&format!("{path}.origin"), origin)?,
        edge_u: check::finite(&format!("{path}.edge_u"), edge_u)?,
        edge_v: check::finite(&format!("{path}.edge_v"), edge_v)?,
    };
    let scale = q.edge_u.length() * q.edge_v.length();
    if q.area() <= 1e-6 * scale || !q.normal().is_finite() {
        return Err(format!(
            "{path}: edge_u and edge_v span no area (zero-area quad)"
        ));
    }
    Ok(q)
}

struct Builder<'a> {
    dir: &'a Path,
    materials: Vec<Material>,
    names: BTreeMap<String, u32>,
    lights: Vec<Light>,
    prims: Vec<(Shape, PrimInfo)>,
    normals: Vec<[Vec3A; 3]>,
    motions: Vec<(u32, Motion)>,
    warnings: Vec<String>,
}

impl<'a> Builder<'a> {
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

    fn scene(mut self, file: SceneFile) -> Checked<Scene> {
        let r = &file.render;
        let settings = RenderSettings {
            width: r.width,
            height: r.height,
            spp: r.spp,
            max_depth: r.max_depth,
            threshold: r.threshold,
            seed: r.seed,
            exposure: r.exposure,
        };
        settings.validate()?;
        let camera = camera(&file.camera)?;
        for (name, m) in &file.materials {
            let m = material(&format!("materials.{name}"), m)?;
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
        let light = LightSettings {
            photons: file.lightmap.photons,
            max_depth: file.lightmap.max_depth,
            adaptive: file
                .lightmap
                .adaptive
                .then(|| Adaptive::from_mb(file.lightmap.budget_mb, file.lightmap.noise_target)),
        };
        light.validate()?;
        let bounds = self
            .prims
            .iter()
            .filter_map(|p| p.0.aabb())
            .reduce(|a, b| a.union(&b));
        let diagonal = bounds.map_or(1.0, |b| b.diagonal().length().max(1e-3));
        let texel_size = match file.lightmap.texel_size {
            Some(t) => check::positive("lightmap.texel_size", t)?,
            None => diagonal / DEFAULT_TEXELS_PER_DIAGONAL,
        };
        let centre = bounds.map_or(Vec3A::ZERO, |b| b.center());
        let materials = &self.materials;
        let build = |prims: &mut [(Shape, PrimInfo)], size: f32| {
            Layout::build(
                prims,
                |m| matches!(materials[m as usize], Material::Diffuse { .. }),
                size,
                |plane| plane_region(plane, centre, 4.0 * diagonal),
            )
        };
        let mut layout = build(&mut self.prims, texel_size);
        if layout.texels() > MAX_TEXELS {
            // coarsen to the budget: texel count scales with 1 / size^2 (less where sides clamp)
            let mut size = texel_size * (layout.texels() as f32 / MAX_TEXELS as f32).sqrt();
            for _ in 0..64 {
                layout = build(&mut self.prims, size);
                if layout.texels() <= MAX_TEXELS {
                    break;
                }
                size *= 1.25;
            }
            if layout.texels() > MAX_TEXELS {
                // every patch keeps at least one texel: too many diffuse triangles or shapes
                return Err(format!(
                    "the diffuse surfaces need {} lightmap texels even at their coarsest; at most {MAX_TEXELS} fit",
                    layout.texels()
                ));
            }
            self.warnings.push(format!(
                "lightmap.texel_size {texel_size:.4} m would need more than {MAX_TEXELS} texels: using {:.4} m",
                layout.texel_size
            ));
        }
        let targets = specular_targets(&self.prims, materials, &self.motions, |plane| {
            plane_region(plane, centre, 4.0 * diagonal)
        });
        let shutter = file.camera.shutter.unwrap_or([0.0, 0.0]);
        if !(shutter[0].is_finite() && shutter[1].is_finite() && shutter[0] <= shutter[1]) {
            return Err(format!(
                "camera.shutter: expected [open, close] seconds with open <= close, got {shutter:?}"
            ));
        }
        // a shutter of zero length shows every object at its shutter-open pose
        let motion_blur = shutter[1] > shutter[0] && !self.motions.is_empty();
        let motions = if motion_blur {
            std::mem::take(&mut self.motions)
        } else {
            Vec::new()
        };
        let hash = scene_hash(
            &self.prims,
            materials,
            &self.lights,
            &layout,
            &light,
            &motions,
        );
        let spectral = self
            .prims
            .iter()
            .any(|p| materials[p.1.material as usize].is_dispersive());
        Ok(Scene {
            camera,
            settings,
            materials: self.materials,
            lights: self.lights,
            accel: Accel::build(self.prims, self.normals, &motions),
            warnings: self.warnings,
            light,
            targets,
            layout: std::sync::Arc::new(layout),
            hash,
            spectral,
            motion_blur,
        })
    }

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

    fn push(&mut self, shape: Shape, material: u32, object: u32) {
        self.prims.push((shape, PrimInfo::new(material, object)));
    }

    fn shape(&mut self, path: &str, object: u32, s: &ShapeFile) -> Checked<()> {
        let field = |f: &str| format!("{path}.{f}");
        match s {
            ShapeFile::Sphere(f::SphereShape {
                material,
                center,
                radius,
                ..
            }) => {
                let m = self.material_id(path, material)?;
                let sphere = Sphere {
                    center: check::finite(&field("center"), *center)?,
                    radius: check::positive(&field("radius"), *radius)?,
                };
                self.push(Shape::Sphere(sphere), m, object);
            }
            ShapeFile::Quad(f::QuadShape {
                material,
                origin,
                edge_u,
                edge_v,
                ..
            }) => {
                let m = self.material_id(path, material)?;
                self.push(
                    Shape::Quad(quad(path, *origin, *edge_u, *edge_v)?),
                    m,
                    object,
                );
            }
            ShapeFile::Plane(f::PlaneShape {
                material,
                point,
                normal,
                ..
            }) => {
                let m = self.material_id(path, material)?;
                let plane = Plane {
                    point: check::finite(&field("point"), *point)?,
                    normal: check::direction(&field("normal"), *normal)?,
                };
                self.push(Shape::Plane(plane), m, object);
            }
            ShapeFile::Box(f::BoxShape {
                material,
                center,
                size,
                rotate,
                ..
            }) => {
                let m = self.material_id(path, material)?;
                let size = Vec3A::from(*size);
                if !(size.is_finite() && size.min_element() > 0.0) {
                    return Err(format!(
                        "{}: expected 3 positive numbers, got {:?}",
                        field("size"),
                        size.to_array()
                    ));
                }
                let b = OrientedBox {
                    center: check::finite(&field("center"), *center)?,
                    half: size * 0.5,
                    rotation: rotation(&field("rotate"), *rotate)?,
                };
                self.push(Shape::Box(b), m, object);
            }
            ShapeFile::Cylinder(f::CylinderShape {
                material,
                base,
                axis,
                radius,
                height,
                ..
            }) => {
                let m = self.material_id(path, material)?;
                let c = Cylinder {
                    base: check::finite(&field("base"), *base)?,
                    axis: check::direction(&field("axis"), *axis)?,
                    radius: check::positive(&field("radius"), *radius)?,
                    height: check::positive(&field("height"), *height)?,
                };
                self.push(Shape::Cylinder(c), m, object);
            }
            ShapeFile::Sdf(f::SdfShape { material, sdf, .. }) => {
                let m = self.material_id(path, material)?;
                let mut nodes = Vec::new();
                let root = sdf_node(&field("sdf"), sdf, &mut nodes)?;
                let tree = SdfTree::new(nodes, root);
                if tree.bounds.is_none()
                    && matches!(self.materials[m as usize], Material::Diffuse { .. })
                {
                    self.warnings.push(format!("{path}: an unbounded diffuse distance field has no lightmap chart: no caustics land on it"));
                }
                if tree.bounds.is_none() && self.materials[m as usize].is_specular() {
                    self.warnings.push(format!("{path}: an unbounded glass or mirror distance field is no photon target: it casts no caustics"));
                }
                // trees are small and live for the whole run; leaking them keeps Shape plain data
                self.push(Shape::Sdf(Box::leak(Box::new(tree))), m, object);
            }
            ShapeFile::Mesh(f::MeshShape {
                material,
                file,
                scale,
                rotate,
                translate,
                ..
            }) => {
                let m = self.material_id(path, material)?;
                let scale_v = check::finite(&field("scale"), *scale)?;
                if scale_v.abs().min_element() == 0.0 {
                    return Err(format!(
                        "{}: expected 3 non-zero numbers, got {:?}",
                        field("scale"),
                        scale_v.to_array()
                    ));
                }
                check::finite(&field("rotate"), *rotate)?;
                let to_world = placement(
                    scale_v,
                    Vec3A::from(*rotate),
                    check::finite(&field("translate"), *translate)?,
                );
                let mesh = load_obj(&self.dir.join(file), to_world)
                    .map_err(|e| format!("{}: {e}", field("file")))?;
                if mesh.degenerate > 0 {
                    self.warnings.push(format!(
                        "{}: skipped {} degenerate triangles of {file}",
                        field("file"),
                        mesh.degenerate
                    ));
                }
                let first_normal = self.normals.len() as u32;
                for (k, tri) in mesh.triangles.into_iter().enumerate() {
                    let normals = if mesh.normals.is_some() {
                        first_normal + k as u32
                    } else {
                        NO_NORMALS
                    };
                    self.prims.push((
                        Shape::Triangle(tri),
                        PrimInfo {
                            normals,
                            ..PrimInfo::new(m, object)
                        },
                    ));
                }
                self.normals.extend(mesh.normals.unwrap_or_default());
            }
        }
        if let Some(m) = s.motion() {
            let bounds = self
                .prims
                .iter()
                .filter(|p| p.1.object == object)
                .map(|p| p.0.aabb())
                .collect::<Option<Vec<_>>>();
            let Some(bounds) = bounds.and_then(|b| b.into_iter().reduce(|a, b| a.union(&b))) else {
                return Err(format!(
                    "{}: an infinite plane cannot move",
                    field("motion")
                ));
            };
            let translate = check::finite(&field("motion.translate"), m.translate)?;
            let turn = Vec3A::from(m.rotate).length();
            if turn >= 180.0 {
                return Err(format!(
                    "{}: expected less than 180 degrees of rotation over the shutter, got {turn:.1}",
                    field("motion.rotate")
                ));
            }
            let rotation = rotation(&field("motion.rotate"), m.rotate)?;
            self.motions.push((
                object,
                Motion {
                    pivot: bounds.center(),
                    translate,
                    rotation,
                },
            ));
        }
        Ok(())
    }

    fn light(&mut self, path: &str, object: u32, l: &LightFile) -> Checked<()> {
        let field = |f: &str| format!("{path}.{f}");
        let light = match l {
            LightFile::Point(f::PointLight {
                position,
                intensity,
            }) => Light::Point {
                position: check::finite(&field("position"), *position)?,
                intensity: check::non_negative(&field("intensity"), *intensity)?,
            },
            LightFile::Spot(f::SpotLight {
                position,
                look_at,
                intensity,
                cutoff_angle,
                beam_width,
            }) => {
                let position = check::finite(&field("position"), *position)?;
                let target = check::finite(&field("look_at"), *look_at)?;
                let axis = (target - position)
                    .try_normalize()
                    .ok_or_else(|| format!("{}: must differ from position", field("look_at")))?;
                let cutoff = check::angle(&field("cutoff_angle"), *cutoff_angle, 180.0)?;
                let beam = match beam_width {
                    Some(b) => check::angle(&field("beam_width"), *b, cutoff_angle.to_owned())?,
                    None => 0.75 * cutoff,
                };
                Light::Spot {
                    position,
                    axis,
                    intensity: check::non_negative(&field("intensity"), *intensity)?,
                    cutoff,
                    beam,
                }
            }
            LightFile::Directional(f::DirectionalLight {
                direction,
                irradiance,
            }) => Light::Directional {
                direction: check::direction(&field("direction"), *direction)?,
                irradiance: check::non_negative(&field("irradiance"), *irradiance)?,
            },
            LightFile::Sphere(f::SphereLight {
                center,
                radius,
                radiance,
            }) => Light::Sphere {
                sphere: Sphere {
                    center: check::finite(&field("center"), *center)?,
                    radius: check::positive(&field("radius"), *radius)?,
                },
                radiance: check::non_negative(&field("radiance"), *radiance)?,
            },
            LightFile::Quad(f::QuadLight {
                origin,
                edge_u,
                edge_v,
                radiance,
            }) => Light::Quad {
                quad: quad(path, *origin, *edge_u, *edge_v)?,
                radiance: check::non_negative(&field("radiance"), *radiance)?,
            },
        };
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

fn camera(c: &CameraFile) -> Checked<Camera> {
    let thin_lens = match c.model.as_str() {
        "pinhole" => false,
        "thin_lens" => true,
        other => {
            return Err(format!(
                "camera.model: expected \"pinhole\" or \"thin_lens\", got {other:?}"
            ));
        }
    };
    if !thin_lens && (c.aperture.is_some() || c.focus_distance.is_some()) {
        return Err("camera.aperture and camera.focus_distance need model = \"thin_lens\"".into());
    }
    let position = check::finite("camera.position", c.position)?;
    let look_at = check::finite("camera.look_at", c.look_at)?;
    let up = check::direction("camera.up", c.up)?;
    if !(c.fov.is_finite() && c.fov > 0.0 && c.fov < 180.0) {
        return Err(format!(
            "camera.fov: expected a full horizontal field of view in (0, 180) degrees, got {}",
            c.fov
        ));
    }
    if (look_at - position).length_squared() == 0.0 {
        return Err("camera.look_at: must differ from camera.position".into());
    }
    let camera = Camera::look_at(position, look_at, up, c.fov)
        .ok_or_else(|| "camera.up: must not be parallel to the view direction".to_string())?;
    if !thin_lens {
        return Ok(camera);
    }
    let aperture = c.aperture.unwrap_or(0.0);
    if !(aperture.is_finite() && aperture >= 0.0) {
        return Err(format!(
            "camera.aperture: expected a lens radius >= 0 in metres, got {aperture}"
        ));
    }
    let focus = match c.focus_distance {
        Some(f) => check::positive("camera.focus_distance", f)?,
        None => (look_at - position).dot(camera.forward),
    };
    Ok(camera.with_lens(aperture, focus))
}

fn material(path: &str, m: &MaterialFile) -> Checked<Material> {
    Ok(match m {
        MaterialFile::Diffuse(f::DiffuseMaterial { albedo }) => Material::Diffuse {
            albedo: check::reflectance(&format!("{path}.albedo"), *albedo)?,
        },
        MaterialFile::Mirror(f::MirrorMaterial { reflectance }) => Material::Mirror {
            reflectance: check::reflectance(&format!("{path}.reflectance"), *reflectance)?,
        },
        MaterialFile::Dielectric(f::DielectricMaterial {
            ior,
            absorption,
            abbe,
            cauchy,
        }) => {
            let ior = check::positive(&format!("{path}.ior"), *ior)?;
            let cauchy = match (abbe, cauchy) {
                (Some(_), Some(_)) => return Err(format!("{path}: give abbe or cauchy, not both")),
                (Some(v), None) => Some(crate::spectrum::cauchy_from_abbe(
                    ior,
                    check::positive(&format!("{path}.abbe"), *v)?,
                )),
                (None, Some([a, b])) => {
                    let n = |nm: f32| a + b / (nm * nm * 1e-6);
                    if !(a.is_finite()
                        && b.is_finite()
                        && n(crate::spectrum::LAMBDA_MIN) > 0.0
                        && n(crate::spectrum::LAMBDA_MAX) > 0.0)
                    {
                        return Err(format!(
                            "{path}.cauchy: expected [A, B] giving a positive index over 380-780 nm, got [{a}, {b}]"
                        ));
                    }
                    Some((*a, *b))
                }
                (None, None) => None,
            };
            Material::Dielectric {
                ior,
                absorption: check::non_negative(&format!("{path}.absorption"), *absorption)?,
                cauchy,
            }
        }
    })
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

/// A bounding sphere for each object with a specular material (exact for static spheres;
/// over the whole shutter for moving objects).
/// (Infinite planes are bounded by their lightmap region, `region`.)
fn specular_targets(
    prims: &[(Shape, PrimInfo)],
    materials: &[Material],
    motions: &[(u32, Motion)],
    region: impl Fn(&Plane) -> Quad,
) -> Vec<Sphere> {
    let mut targets = Vec::new();
    for run in crate::accel::object_runs(prims) {
        let (i, end) = (run.start, run.end);
        let object = prims[i].1.object;
        if materials[prims[i].1.material as usize].is_specular() {
            let target = match prims[i].0 {
                Shape::Sphere(s) if !motions.iter().any(|(o, _)| *o == object) => Some(s),
                Shape::Plane(p) => {
                    let q = region(&p);
                    Some(Sphere {
                        center: q.origin + 0.5 * (q.edge_u + q.edge_v),
                        radius: 0.5 * (q.edge_u + q.edge_v).length(),
                    })
                }
                _ => prims[i..end]
                    .iter()
                    .filter_map(|p| p.0.aabb())
                    .reduce(|a, b| a.union(&b))
                    .map(|b| match motions.iter().find(|(o, _)| *o == object) {
                        Some((_, m)) => m.swept(&b),
                        None => b,
                    })
                    .map(|b| Sphere {
                        center: b.center(),
                        radius: 0.5 * b.diagonal().length() * (1.0 + 1e-5),
                    }),
            };
            targets.extend(target);
        }
    }
    targets
}

/// FNV-1a over the text it is fed.
struct Fnv(u64);

impl std::fmt::Write for Fnv {
    fn write_str(&mut self, s: &str) -> std::fmt::Result {
        for b in s.bytes() {
            self.0 = (self.0 ^ b as u64).wrapping_mul(0x0000_0100_0000_01b3);
        }
        Ok(())
    }
}

/// Hash of what a lightmap depends on: every primitive, material, light, the layout, the
/// photons' depth cap and the motions.
fn scene_hash(
    prims: &[(Shape, PrimInfo)],
    materials: &[Material],
    lights: &[Light],
    layout: &Layout,
    light: &LightSettings,
    motions: &[(u32, Motion)],
) -> u64 {
    use std::fmt::Write;
    let mut h = Fnv(0xcbf2_9ce4_8422_2325);
    for (shape, info) in prims {
        let _ = write!(h, "{shape:?}{}", info.material);
    }
    let _ = write!(
        h,
        "{materials:?}{lights:?}{}{}{motions:?}",
        layout.texel_size, light.max_depth
    );
    for p in &layout.patches {
        let _ = write!(h, "{:?}", p.mapping);
    }
    h.0
}

/// Compiles a distance-field expression into `nodes`, checking every number; returns the index
/// of its root.
fn sdf_node(path: &str, f: &f::SdfFile, nodes: &mut Vec<SdfNode>) -> Checked<usize> {
    use f::SdfFile as F;
    let field = |name: &str| format!("{path}.{name}");
    let pos = |name: &str, x: f32| check::positive(&field(name), x);
    let child =
        |name: &str, c: &f::SdfFile, nodes: &mut Vec<SdfNode>| sdf_node(&field(name), c, nodes);
    let node = match f {
        F::Sphere { radius } => SdfNode::Sphere {
            radius: pos("radius", *radius)?,
        },
        F::Box { size } => SdfNode::Box {
            half: positive3(&field("size"), *size)? * 0.5,
        },
        F::RoundBox { size, radius } => {
            let (half, r) = (
                positive3(&field("size"), *size)? * 0.5,
                pos("radius", *radius)?,
            );
            if r >= half.min_element() {
                return Err(format!(
                    "{}: expected less than half the smallest size, got {r}",
                    field("radius")
                ));
            }
            SdfNode::RoundBox {
                half: half - Vec3A::splat(r),
                radius: r,
            }
        }
        F::Torus { major, minor } => SdfNode::Torus {
            major: pos("major", *major)?,
            minor: pos("minor", *minor)?,
        },
        F::Cylinder { radius } => SdfNode::Cylinder {
            radius: pos("radius", *radius)?,
        },
        F::CappedCylinder { radius, height } => SdfNode::CappedCylinder {
            radius: pos("radius", *radius)?,
            half_height: pos("height", *height)? * 0.5,
        },
        F::Cone { angle, height } => SdfNode::Cone {
            angle: check::angle(&field("angle"), *angle, 89.0)?,
            height: pos("height", *height)?,
        },
        F::Plane { normal, offset } => {
            let o = *offset;
            if !o.is_finite() {
                return Err(format!(
                    "{}: expected a finite number, got {o}",
                    field("offset")
                ));
            }
            SdfNode::Plane {
                normal: check::direction(&field("normal"), *normal)?,
                offset: o,
            }
        }
        F::Capsule { a, b, radius } => SdfNode::Capsule {
            a: check::finite(&field("a"), *a)?,
            b: check::finite(&field("b"), *b)?,
            radius: pos("radius", *radius)?,
        },
        F::Union { of } | F::Intersection { of } | F::SmoothUnion { of, .. } => {
            if of.is_empty() {
                return Err(format!("{}: expected at least one field", field("of")));
            }
            let k = match f {
                F::SmoothUnion { radius, .. } => Some(pos("radius", *radius)?),
                _ => None,
            };
            let mut level = Vec::with_capacity(of.len());
            for (i, g) in of.iter().enumerate() {
                level.push(child(&format!("of[{i}]"), g, nodes)?);
            }
            // a balanced tree: evaluation recurses log2(n) deep, not n
            while level.len() > 1 {
                let mut next = Vec::with_capacity(level.len().div_ceil(2));
                for pair in level.chunks(2) {
                    let [a, b] = match pair {
                        [a, b] => [*a, *b],
                        [a] => {
                            next.push(*a);
                            continue;
                        }
                        _ => unreachable!("chunks of 2"),
                    };
                    nodes.push(match (f, k) {
                        (F::Intersection { .. }, _) => SdfNode::Intersection(a, b),
                        (_, Some(k)) => SdfNode::SmoothUnion(a, b, k),
                        _ => SdfNode::Union(a, b),
                    });
                    next.push(nodes.len() - 1);
                }
                level = next;
            }
            return Ok(level[0]);
        }
        F::Subtraction { from, remove } => {
            let (a, b) = (child("from", from, nodes)?, child("remove", remove, nodes)?);
            SdfNode::Subtraction(a, b)
        }
        F::Translate { offset, child: c } => {
            let t = check::finite(&field("offset"), *offset)?;
            transform(
                child("child", c, nodes)?,
                glam::Affine3A::from_translation(t.into()),
            )
        }
        F::Rotate { degrees, child: c } => {
            let q = rotation(&field("degrees"), *degrees)?;
            transform(child("child", c, nodes)?, glam::Affine3A::from_quat(q))
        }
        F::Scale { factor, child: c } => {
            let s = check::finite(&field("factor"), *factor)?;
            if s.abs().min_element() == 0.0 {
                return Err(format!(
                    "{}: expected 3 non-zero numbers, got {:?}",
                    field("factor"),
                    s.to_array()
                ));
            }
            transform(
                child("child", c, nodes)?,
                glam::Affine3A::from_scale(s.into()),
            )
        }
        F::Affine { matrix, child: c } => {
            let m = glam::Mat3A::from_cols(
                Vec3A::new(matrix[0][0], matrix[1][0], matrix[2][0]),
                Vec3A::new(matrix[0][1], matrix[1][1], matrix[2][1]),
                Vec3A::new(matrix[0][2], matrix[1][2], matrix[2][2]),
            );
            let t = Vec3A::new(matrix[0][3], matrix[1][3], matrix[2][3]);
            if !(m.is_finite() && t.is_finite()) || m.determinant().abs() < 1e-9 {
                return Err(format!(
                    "{}: expected finite numbers forming an invertible map",
                    field("matrix")
                ));
            }
            transform(
                child("child", c, nodes)?,
                glam::Affine3A {
                    matrix3: m,
                    translation: t,
                },
            )
        }
        F::Repeat {
            period,
            count,
            child: c,
        } => {
            let p = Vec3A::from(*period);
            if !(p.is_finite() && p.min_element() >= 0.0 && p.max_element() > 0.0) {
                return Err(format!(
                    "{}: expected 3 numbers >= 0, not all 0, got {:?}",
                    field("period"),
                    p.to_array()
                ));
            }
            SdfNode::Repeat {
                child: child("child", c, nodes)?,
                period: p,
                count: *count,
            }
        }
        F::Displace {
            amplitude,
            frequency,
            child: c,
        } => {
            let (a, fq) = (*amplitude, *frequency);
            if !(a.is_finite() && fq.is_finite()) {
                return Err(format!("{path}: expected finite amplitude and frequency"));
            }
            SdfNode::Displace {
                child: child("child", c, nodes)?,
                amplitude: a,
                frequency: fq,
            }
        }
        F::Twist { rate, child: c } | F::Bend { rate, child: c } => {
            if !rate.is_finite() {
                return Err(format!(
                    "{}: expected a finite number, got {rate}",
                    field("rate")
                ));
            }
            let (i, r) = (child("child", c, nodes)?, rate.to_radians());
            if matches!(f, F::Twist { .. }) {
                SdfNode::Twist { child: i, rate: r }
            } else {
                SdfNode::Bend { child: i, rate: r }
            }
        }
    };
    nodes.push(node);
    Ok(nodes.len() - 1)
}

/// Three positive numbers.
fn positive3(path: &str, v: Triple) -> Checked<Vec3A> {
    let v = Vec3A::from(v);
    if v.is_finite() && v.min_element() > 0.0 {
        Ok(v)
    } else {
        Err(format!(
            "{path}: expected 3 positive numbers, got {:?}",
            v.to_array()
        ))
    }
}

/// The child moved by `to_world`, valued through the inverse and scaled to stay a distance
/// bound: by 1 / (the inverse's largest stretch, bounded by its Frobenius norm; exact for
/// rigid maps and uniform scales).
fn transform(child: usize, to_world: glam::Affine3A) -> SdfNode {
    let inverse = to_world.inverse();
    let l = inverse.matrix3;
    let cols = [l.x_axis.length(), l.y_axis.length(), l.z_axis.length()];
    let uniform = (cols[0] - cols[1]).abs() < 1e-6 * cols[0]
        && (cols[1] - cols[2]).abs() < 1e-6 * cols[0]
        && (l.transpose() * l - glam::Mat3A::from_diagonal(glam::Vec3::splat(cols[0] * cols[0])))
            .abs_diff_eq(glam::Mat3A::ZERO, 1e-5 * cols[0] * cols[0]);
    let stretch = if uniform {
        cols[0]
    } else {
        cols.iter().map(|c| c * c).sum::<f32>().sqrt()
    };
    SdfNode::Transform {
        child,
        inverse,
        scale: 1.0 / stretch,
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
