//! `Builder::shape`: each kind of `[[shapes]]` entry to primitives, and its motion.

use super::Builder;
use super::checks::{self, Checked};
use super::sdf;
use crate::accel::{Motion, NO_NORMALS, PrimInfo};
use crate::geometry::{Cylinder, OrientedBox, Plane, SdfTree, Shape, Sphere};
use crate::scene::file::{self as f, MotionFile, ShapeFile};
use crate::scene::mesh::{from_mtl, mtl_warnings};
use crate::scene::{Material, load_obj, placement};

/// A mesh's `material` that takes each triangle's from the OBJ's MTL libraries.
pub const FROM_MTL: &str = "mtl";
use glam::Vec3A;

impl Builder<'_> {
    /// Adds shape `s` as object `object`, with its motion; `path` names it in messages.
    pub(super) fn shape(&mut self, path: &str, object: u32, s: &ShapeFile) -> Checked<()> {
        self.geometry(path, object, s)?;
        match s.motion() {
            Some(m) => self.motion(path, object, m),
            None => Ok(()),
        }
    }

    /// Adds the primitives of shape `s`.
    fn geometry(&mut self, path: &str, object: u32, s: &ShapeFile) -> Checked<()> {
        let field = |f: &str| format!("{path}.{f}");
        if let ShapeFile::Mesh(mesh) = s
            && mesh.material == FROM_MTL
        {
            return self.mesh(path, None, object, mesh);
        }
        let m = self.material_id(path, s.material())?;
        let shape = match s {
            ShapeFile::Sphere(f::SphereShape { center, radius, .. }) => Shape::Sphere(Sphere {
                center: checks::finite(&field("center"), *center)?,
                radius: checks::positive(&field("radius"), *radius)?,
            }),
            ShapeFile::Quad(f::QuadShape {
                origin,
                edge_u,
                edge_v,
                ..
            }) => Shape::Quad(checks::quad(path, *origin, *edge_u, *edge_v)?),
            ShapeFile::Plane(f::PlaneShape { point, normal, .. }) => Shape::Plane(Plane {
                point: checks::finite(&field("point"), *point)?,
                normal: checks::direction(&field("normal"), *normal)?,
            }),
            ShapeFile::Box(f::BoxShape {
                center,
                size,
                rotate,
                ..
            }) => {
                let half = checks::positive3(&field("size"), *size)? * 0.5;
                Shape::Box(OrientedBox {
                    center: checks::finite(&field("center"), *center)?,
                    half,
                    rotation: checks::rotation(&field("rotate"), *rotate)?,
                })
            }
            ShapeFile::Cylinder(f::CylinderShape {
                base,
                axis,
                radius,
                height,
                ..
            }) => Shape::Cylinder(Cylinder {
                base: checks::finite(&field("base"), *base)?,
                axis: checks::direction(&field("axis"), *axis)?,
                radius: checks::positive(&field("radius"), *radius)?,
                height: checks::positive(&field("height"), *height)?,
            }),
            ShapeFile::Sdf(f::SdfShape { sdf, .. }) => Shape::Sdf(self.sdf(path, m, sdf)?),
            ShapeFile::Mesh(mesh) => return self.mesh(path, Some(m), object, mesh),
        };
        self.push(shape, m, object);
        Ok(())
    }

    /// The compiled distance field of an sdf shape with material `m`; warns when it is
    /// unbounded where that loses its caustics.
    fn sdf(&mut self, path: &str, m: u32, sdf: &f::SdfFile) -> Checked<&'static SdfTree> {
        let tree = sdf::compile(&format!("{path}.sdf"), sdf)?;
        if tree.bounds.is_none() && matches!(self.materials[m as usize], Material::Diffuse { .. }) {
            self.warnings.push(format!("{path}: an unbounded diffuse distance field has no lightmap chart: no caustics land on it"));
        }
        if tree.bounds.is_none() && self.materials[m as usize].is_specular() {
            self.warnings.push(format!("{path}: an unbounded glass or mirror distance field is no photon target: it casts no caustics"));
        }
        // trees are small and live for the whole run; leaking them keeps Shape plain data
        Ok(Box::leak(Box::new(tree)))
    }

    /// Adds the triangles of a mesh with material `m`, or (None) each with its own from the
    /// OBJ's MTL libraries, placed in the world.
    fn mesh(
        &mut self,
        path: &str,
        m: Option<u32>,
        object: u32,
        shape: &f::MeshShape,
    ) -> Checked<()> {
        let field = |f: &str| format!("{path}.{f}");
        let scale = checks::non_zero3(&field("scale"), shape.scale)?;
        checks::finite(&field("rotate"), shape.rotate)?;
        let to_world = placement(
            scale,
            Vec3A::from(shape.rotate),
            checks::finite(&field("translate"), shape.translate)?,
        );
        let file = &shape.file;
        let mesh = load_obj(&self.dir.join(file), to_world, m.is_none())
            .map_err(|e| format!("{}: {e}", field("file")))?;
        for (library, text) in &mesh.libraries {
            self.warnings.extend(mtl_warnings(library, text));
        }
        // each MTL material once: a scene material of the same name overrides it
        let mut from_library: Vec<Option<u32>> = vec![None; mesh.materials.len()];
        let mut unassigned = 0;
        if mesh.degenerate > 0 {
            self.warnings.push(format!(
                "{}: skipped {} degenerate triangles of {file}",
                field("file"),
                mesh.degenerate
            ));
        }
        let first_normal = self.normals.len() as u32;
        for (k, tri) in mesh.triangles.into_iter().enumerate() {
            let m = match (m, mesh.material_of[k]) {
                (Some(m), _) => m,
                (None, Some(i)) if i < mesh.materials.len() => *from_library[i]
                    .get_or_insert_with(|| self.library_material(&mesh.materials[i])),
                (None, _) => {
                    unassigned += 1;
                    self.library_material(&tobj::Material::default())
                }
            };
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
        if unassigned > 0 {
            self.warnings.push(format!(
                "{}: {unassigned} triangles of {file} have no usemtl material: diffuse, albedo 0.8",
                field("material")
            ));
        }
        Ok(())
    }

    /// The material of MTL material `mtl`: the scene's of the same name where it has one,
    /// else `from_mtl`'s, added under that name.
    fn library_material(&mut self, mtl: &tobj::Material) -> u32 {
        if let Some(&id) = self.names.get(&mtl.name) {
            return id;
        }
        let id = self.materials.len() as u32;
        self.materials.push(from_mtl(mtl));
        if !mtl.name.is_empty() {
            self.names.insert(mtl.name.clone(), id);
        }
        id
    }

    /// Records the rigid motion `m` of object `object` (whose primitives are all added) about
    /// its bounding-box centre.
    fn motion(&mut self, path: &str, object: u32, m: &MotionFile) -> Checked<()> {
        let field = |f: &str| format!("{path}.{f}");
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
        let translate = checks::finite(&field("motion.translate"), m.translate)?;
        let turn = Vec3A::from(m.rotate).length();
        if turn >= 180.0 {
            return Err(format!(
                "{}: expected less than 180 degrees of rotation over the shutter, got {turn:.1}",
                field("motion.rotate")
            ));
        }
        let rotation = checks::rotation(&field("motion.rotate"), m.rotate)?;
        self.motions.push((
            object,
            Motion {
                pivot: bounds.center(),
                translate,
                rotation,
            },
        ));
        Ok(())
    }
}
