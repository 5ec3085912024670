//! Arbitrary output variables: per-pixel buffers of the primary hits (what each pixel sees
//! first, through the lens centre at shutter open), for masks in error metrics and for debugging
//! scenes.

use crate::error::{Error, Result};
use crate::image_io::{self, Image};
use crate::scene::{Material, Scene};
use glam::Vec3A;
use std::path::Path;

/// Sub-pixel rays per side used to decide a pixel's masks (a 4 x 4 grid).
const MASK_GRID: u32 = 4;

/// What a pixel sees first.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum HitKind {
    /// Nothing (all sub-pixel rays escape).
    None,
    /// A diffuse surface, for every sub-pixel ray.
    Diffuse,
    /// A mirror or dielectric, for every sub-pixel ray.
    Specular,
    /// A mixture or an emitter.
    Mixed,
}

/// The buffers of one view.
pub struct Aov {
    /// Width in pixels.
    pub width: u32,
    /// Height in pixels.
    pub height: u32,
    /// Primary-hit kind per pixel (over a 4 x 4 sub-pixel grid).
    pub kind: Vec<HitKind>,
    /// Object id of the centre ray's hit (-1: none), as in the scene file's order: shapes,
    /// then lights.
    pub object: Vec<f32>,
    /// Diffuse albedo of the centre ray's hit (zero elsewhere).
    pub albedo: Image,
    /// Shading normal facing the camera.
    pub normal: Image,
    /// Distance along the ray (m), 0 for none.
    pub depth: Image,
}

fn kind_of(scene: &Scene, x: f32, y: f32) -> HitKind {
    let s = &scene.settings;
    let ray = scene.camera.ray(x, y, s.width, s.height);
    match scene
        .accel
        .intersect(&ray, 0.0)
        .map(|h| scene.materials[scene.accel.surface(&ray, &h).info.material as usize])
    {
        None => HitKind::None,
        Some(Material::Diffuse { .. }) => HitKind::Diffuse,
        Some(m) if m.is_specular() => HitKind::Specular,
        Some(_) => HitKind::Mixed,
    }
}

/// The AOV buffers of the scene's view.
pub fn render(scene: &Scene) -> Aov {
    let s = &scene.settings;
    let (w, h) = (s.width, s.height);
    let no_progress = || {};
    let code = crate::tiles::render(w, h, &no_progress, |x, y| {
        let mut kinds = (0..MASK_GRID * MASK_GRID).map(|k| {
            let (i, j) = (k % MASK_GRID, k / MASK_GRID);
            let g = MASK_GRID as f32;
            kind_of(
                scene,
                x as f32 + (i as f32 + 0.5) / g,
                y as f32 + (j as f32 + 0.5) / g,
            )
        });
        let first = kinds.next().unwrap_or(HitKind::None);
        let kind = if kinds.all(|k| k == first) {
            first
        } else {
            HitKind::Mixed
        };
        Vec3A::splat(kind as u8 as f32)
    });
    // a pixel is one kind only if its 8 neighbours are that kind too: a sliver of a light or
    // of glass that falls between the sub-pixel rays cannot leak into a diffuse mask
    let raw: Vec<u8> = code.pixels.iter().map(|k| k.x as u8).collect();
    let at = |x: i64, y: i64| {
        raw[(y.clamp(0, h as i64 - 1) * w as i64 + x.clamp(0, w as i64 - 1)) as usize]
    };
    let eroded: Vec<u8> = (0..(w * h) as i64)
        .map(|i| {
            let (x, y) = (i % w as i64, i / w as i64);
            let k = at(x, y);
            let same = (-1..=1).all(|dy| (-1..=1).all(|dx| at(x + dx, y + dy) == k));
            if same { k } else { u8::MAX }
        })
        .collect();
    let mut aov = Aov {
        width: w,
        height: h,
        kind: Vec::new(),
        object: Vec::new(),
        albedo: Image::new(w, h),
        normal: Image::new(w, h),
        depth: Image::new(w, h),
    };
    for (i, &k) in eroded.iter().enumerate() {
        aov.kind.push(match k {
            1 => HitKind::Diffuse,
            2 => HitKind::Specular,
            0 => HitKind::None,
            _ => HitKind::Mixed,
        });
        let (x, y) = (i as u32 % w, i as u32 / w);
        let ray = scene.camera.ray(x as f32 + 0.5, y as f32 + 0.5, w, h);
        match scene.accel.arrive(&ray, 0.0) {
            Some(a) => {
                aov.object.push(a.sh.info.object as f32);
                aov.albedo.pixels[i] = match scene.materials[a.sh.info.material as usize] {
                    Material::Diffuse { albedo } => albedo,
                    _ => Vec3A::ZERO,
                };
                aov.normal.pixels[i] = a.ns;
                aov.depth.pixels[i] = Vec3A::splat(a.t);
            }
            None => aov.object.push(-1.0),
        }
    }
    aov
}

/// A mask image: white where `keep` holds.
/// Writes `mask` (row-major, `width` wide) as a PNG, white where true (read by `read_mask`).
pub fn write_mask(mask: &[bool], width: u32, path: &Path) -> Result<()> {
    let height = (mask.len() as u32).div_ceil(width.max(1));
    let img = image::GrayImage::from_fn(width, height, |x, y| {
        image::Luma([if mask[(y * width + x) as usize] {
            255
        } else {
            0
        }])
    });
    image_io::write_atomically(path, |tmp| {
        img.save_with_format(tmp, image::ImageFormat::Png)
            .map_err(|e| Error::Encode {
                path: path.to_path_buf(),
                message: e.to_string(),
            })
    })
}

/// Writes the buffers into `dir`: `mask_diffuse.png`, `mask_specular.png`, `mask_none.png`
/// (white where every sub-pixel ray of the pixel and of its 8 neighbours hits that kind),
/// `object.exr` (id in every channel, -1 for none), `albedo.exr`, `normal.exr`, `depth.exr`.
pub fn write(aov: &Aov, dir: &Path) -> Result<()> {
    std::fs::create_dir_all(dir).map_err(|e| Error::io(dir, e))?;
    for (name, kind) in [
        ("mask_diffuse.png", HitKind::Diffuse),
        ("mask_specular.png", HitKind::Specular),
        ("mask_none.png", HitKind::None),
    ] {
        let m: Vec<bool> = aov.kind.iter().map(|&k| k == kind).collect();
        write_mask(&m, aov.width, &dir.join(name))?;
    }
    let mut object = Image::new(aov.width, aov.height);
    for (p, &id) in object.pixels.iter_mut().zip(&aov.object) {
        *p = Vec3A::splat(id);
    }
    for (name, img) in [
        ("object.exr", &object),
        ("albedo.exr", &aov.albedo),
        ("normal.exr", &aov.normal),
        ("depth.exr", &aov.depth),
    ] {
        image_io::write(img, &dir.join(name), 0.0)?;
    }
    Ok(())
}

/// Reads a mask PNG: true where a pixel is brighter than mid-grey.
pub fn read_mask(path: &Path) -> Result<(u32, u32, Vec<bool>)> {
    let img = image::open(path)
        .map_err(|e| Error::input(path, format!("cannot read mask: {e}")))?
        .to_luma8();
    Ok((
        img.width(),
        img.height(),
        img.pixels().map(|p| p.0[0] > 127).collect(),
    ))
}
