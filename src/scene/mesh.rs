//! OBJ meshes (via tobj) placed into the world by scale, rotation and translation.

use super::build::checks::{MAX_LENGTH, num, nums};
use crate::geometry::Triangle;
use glam::{Affine3A, Mat3A, Vec3A};
use std::path::Path;

/// Triangles of one mesh in world space, with per-corner unit normals when the OBJ has them.
pub struct Mesh {
    /// World-space triangles.
    pub triangles: Vec<Triangle>,
    /// Per-triangle corner normals, parallel to `triangles`, when the file has vertex normals.
    pub normals: Option<Vec<[Vec3A; 3]>>,
    /// Triangles dropped because they have no area or non-finite vertices.
    pub degenerate: usize,
    /// The materials of its MTL libraries (read only when asked for), and the index into
    /// them of each triangle's (`usemtl`), parallel to `triangles`.
    pub materials: Vec<tobj::Material>,
    /// Each triangle's material in `materials`, if it has one.
    pub material_of: Vec<Option<usize>>,
    /// The MTL files read, with their text (for `mtl_warnings`).
    pub libraries: Vec<(std::path::PathBuf, String)>,
}

/// The placement `translate * rotate(z) * rotate(y) * rotate(x) * scale`.
pub fn placement(scale: Vec3A, rotate_degrees: Vec3A, translate: Vec3A) -> Affine3A {
    let r = glam::Quat::from_euler(
        glam::EulerRot::ZYX,
        rotate_degrees.z.to_radians(),
        rotate_degrees.y.to_radians(),
        rotate_degrees.x.to_radians(),
    );
    Affine3A::from_scale_rotation_translation(scale.into(), r, translate.into())
}

/// Loads `path` and moves it by `to_world`, with its MTL libraries where `with_materials`.
/// The error string says what went wrong.
pub fn load_obj(path: &Path, to_world: Affine3A, with_materials: bool) -> Result<Mesh, String> {
    if !path.is_file() {
        return Err(format!(
            "cannot read OBJ file {}: no such file",
            path.display()
        ));
    }
    let text = std::fs::read_to_string(path)
        .map_err(|e| format!("cannot read OBJ file {}: {e}", path.display()))?;
    super::obj_scan::scan(path, &text)?;
    // `obj_scan` checked every mtllib is a small regular file beside the OBJ
    let dir = path.parent().unwrap_or(Path::new("."));
    let libraries = std::cell::RefCell::new(Vec::new());
    let read_library = |name: &Path| {
        if !with_materials {
            return Err(tobj::LoadError::OpenFileFailed);
        }
        let file = dir.join(name);
        let text = std::fs::read_to_string(&file).map_err(|_| tobj::LoadError::OpenFileFailed)?;
        let loaded = tobj::load_mtl_buf(&mut text.as_bytes());
        libraries.borrow_mut().push((file, text));
        loaded
    };
    let (models, materials) =
        tobj::load_obj_buf(&mut text.as_bytes(), &tobj::GPU_LOAD_OPTIONS, read_library)
            .map_err(|e| format!("cannot load OBJ file {}: {e}", path.display()))?;
    let materials = match (with_materials, materials) {
        (true, Ok(m)) => m,
        (true, Err(e)) => {
            return Err(format!(
                "cannot read the MTL library of OBJ file {}: {e}",
                path.display()
            ));
        }
        (false, _) => Vec::new(),
    };
    let mut material_of = Vec::new();
    let normal_matrix: Mat3A = to_world.matrix3.inverse().transpose();
    let has_normals = !models.is_empty() && models.iter().all(|m| !m.mesh.normals.is_empty());
    let mut triangles = Vec::new();
    let mut normals = Vec::new();
    let mut degenerate = 0;
    for model in &models {
        let mesh = &model.mesh;
        let fetch = |data: &[f32], i: u32| -> Option<Vec3A> {
            let i = 3 * i as usize;
            data.get(i..i + 3).map(Vec3A::from_slice)
        };
        for face in mesh.indices.chunks_exact(3) {
            let face = [face[0], face[1], face[2]];
            let corners =
                face.map(|i| fetch(&mesh.positions, i).map(|p| to_world.transform_point3a(p)));
            if let Some(far) = corners
                .iter()
                .flatten()
                .find(|p| p.is_finite() && p.abs().max_element() > MAX_LENGTH)
            {
                return Err(format!(
                    "{}: a vertex of model {:?} lies at {} after scale, rotate and translate; the scene must stay within +-{} m",
                    path.display(),
                    model.name,
                    nums(*far),
                    num(MAX_LENGTH)
                ));
            }
            let [Some(v0), Some(v1), Some(v2)] = corners else {
                return Err(format!(
                    "{}: model {:?} has a face index out of range",
                    path.display(),
                    model.name
                ));
            };
            let tri = Triangle { v0, v1, v2 };
            let n = face
                .map(|i| fetch(&mesh.normals, i).map(|n| (normal_matrix * n).normalize_or_zero()));
            let normals_ok = n
                .iter()
                .all(|n| n.is_some_and(|n| n != Vec3A::ZERO && n.is_finite()));
            let usable = v0.is_finite() && v1.is_finite() && v2.is_finite() && tri.area() > 0.0;
            if !usable || !tri.normal().is_finite() || (has_normals && !normals_ok) {
                degenerate += 1;
                continue;
            }
            triangles.push(tri);
            material_of.push(mesh.material_id);
            if has_normals {
                normals.push(n.map(|n| n.unwrap_or(Vec3A::ZERO)));
            }
        }
    }
    if triangles.is_empty() {
        return Err(format!(
            "OBJ file {} contains no usable triangles",
            path.display()
        ));
    }
    Ok(Mesh {
        triangles,
        normals: has_normals.then_some(normals),
        degenerate,
        materials,
        material_of,
        libraries: libraries.into_inner(),
    })
}

/// An arvo material for an MTL one, by the usual conventions: glass where `illum` is 4, 6, 7
/// or 9 or `d` (dissolve) is below 1 (index `Ni`, default 1.5); a mirror where `illum` is 3
/// or 5 (reflectance `Ks`, default 1); else diffuse with albedo `Kd` (default 0.8). Colours
/// outside [0, 1] and indices outside [1, 4] take the defaults.
pub fn from_mtl(m: &tobj::Material) -> crate::scene::Material {
    // values out of range (or not numbers) fall back to the defaults
    let rgb = |c: Option<[f32; 3]>, d: f32| {
        c.map(Vec3A::from)
            .filter(|v| v.is_finite() && v.min_element() >= 0.0 && v.max_element() <= 1.0)
            .unwrap_or(Vec3A::splat(d))
    };
    let illum = m.illumination_model.unwrap_or(2);
    if matches!(illum, 4 | 6 | 7 | 9) || m.dissolve.is_some_and(|d| d < 1.0) {
        crate::scene::Material::Dielectric {
            ior: m
                .optical_density
                .filter(|n| (1.0..=4.0).contains(n))
                .unwrap_or(1.5),
            absorption: Vec3A::ZERO,
            cauchy: None,
        }
    } else if matches!(illum, 3 | 5) {
        crate::scene::Material::Mirror {
            reflectance: rgb(m.specular, 1.0),
        }
    } else {
        crate::scene::Material::Diffuse {
            albedo: rgb(m.diffuse, 0.8),
        }
    }
}

/// One warning per MTL statement arvo does not use, naming the file and line: textures,
/// emission, transmission filters and anything unknown (`Ka`, `Ns` and comments are
/// understood and need none).
pub fn mtl_warnings(file: &Path, text: &str) -> Vec<String> {
    const USED: [&str; 7] = ["newmtl", "Kd", "Ks", "Ni", "d", "Tr", "illum"];
    const SILENT: [&str; 2] = ["Ka", "Ns"];
    text.lines()
        .enumerate()
        .filter_map(|(i, line)| {
            let key = line.split_whitespace().next()?;
            if key.starts_with('#') || USED.contains(&key) || SILENT.contains(&key) {
                return None;
            }
            Some(format!(
                "{}:{}: MTL statement `{key}` is not supported: ignored",
                file.display(),
                i + 1
            ))
        })
        .collect()
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn placement_scales_then_rotates_then_translates() {
        let m = placement(
            Vec3A::splat(2.0),
            Vec3A::new(0.0, 90.0, 0.0),
            Vec3A::new(0.0, 1.0, 0.0),
        );
        let p = m.transform_point3a(Vec3A::X);
        assert!((p - Vec3A::new(0.0, 1.0, -2.0)).length() < 1e-5, "{p}");
    }
}
