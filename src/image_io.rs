//! Frames: linear RGB radiance images, written as EXR (untouched f32) or PNG (exposure and
//! sRGB), always through a temporary file renamed into place.

use crate::error::{Error, Result};
use exr::prelude::{ReadChannels, ReadLayers};
use glam::Vec3A;
use std::path::{Path, PathBuf};

/// A linear RGB image; pixel (x, y) at `pixels[y * width + x]`, rows top-down.
#[derive(Clone, Debug, PartialEq)]
pub struct Image {
    /// Width in pixels.
    pub width: u32,
    /// Height in pixels.
    pub height: u32,
    /// Radiance per pixel, W sr^-1 m^-2 per channel.
    pub pixels: Vec<Vec3A>,
}

impl Image {
    /// A black image.
    pub fn new(width: u32, height: u32) -> Self {
        Image {
            width,
            height,
            pixels: vec![Vec3A::ZERO; width as usize * height as usize],
        }
    }

    /// The pixel at (x, y).
    pub fn at(&self, x: u32, y: u32) -> Vec3A {
        self.pixels[(y * self.width + x) as usize]
    }
}

/// The file formats arvo writes, chosen by extension.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum Format {
    /// OpenEXR, linear f32 RGB.
    Exr,
    /// 8-bit sRGB PNG, tone-mapped by exposure.
    Png,
}

impl Format {
    /// The format for `path`'s extension (case-insensitive), or an input error.
    pub fn from_path(path: &Path) -> Result<Format> {
        match path
            .extension()
            .and_then(|e| e.to_str())
            .map(str::to_ascii_lowercase)
            .as_deref()
        {
            Some("exr") => Ok(Format::Exr),
            Some("png") => Ok(Format::Png),
            _ => Err(Error::input(
                path,
                "unknown output format: expected a file name ending in .exr or .png",
            )),
        }
    }
}

/// sRGB encoding of a linear value in [0, 1].
#[inline]
pub fn srgb_encode(v: f32) -> f32 {
    if v <= 0.003_130_8 {
        12.92 * v
    } else {
        1.055 * v.powf(1.0 / 2.4) - 0.055
    }
}

/// 8-bit sRGB of a radiance value scaled by 2^exposure (clamped; NaN shows as black).
#[inline]
pub fn tone_map(v: f32, exposure: f32) -> u8 {
    let x = (v * exposure.exp2()).clamp(0.0, 1.0);
    if x.is_nan() {
        0
    } else {
        (srgb_encode(x) * 255.0 + 0.5) as u8
    }
}

/// Writes `image` to `path` in the format its extension names; PNGs use `exposure` (stops).
/// The file appears whole or not at all.
pub fn write(image: &Image, path: &Path, exposure: f32) -> Result<()> {
    let format = Format::from_path(path)?;
    if let Some(i) = image.pixels.iter().position(|p| !p.is_finite()) {
        let bad = image.pixels.iter().filter(|p| !p.is_finite()).count();
        let (x, y) = (i as u32 % image.width, i as u32 / image.width);
        return Err(Error::input(
            path,
            format!(
                "not written: {bad} pixels are not finite (the first at x {x}, y {y}); some light or size in the scene overflowed 32-bit floats"
            ),
        ));
    }
    write_atomically(path, |tmp| match format {
        Format::Exr => {
            let w = image.width as usize;
            use exr::prelude::{SpecificChannels, Vec2, WritableImage};
            let channels = SpecificChannels::rgb(|Vec2(x, y): Vec2<usize>| {
                let p = image.pixels[y * w + x];
                (p.x, p.y, p.z)
            });
            // sequential compression writes the blocks in order: the same image, the same bytes
            exr::prelude::Image::from_channels((w, image.height as usize), channels)
                .write()
                .non_parallel()
                .to_file(tmp)
                .map_err(|e| Error::Encode {
                    path: path.to_path_buf(),
                    message: e.to_string(),
                })
        }
        Format::Png => {
            let png = image::RgbImage::from_fn(image.width, image.height, |x, y| {
                image::Rgb(image.at(x, y).to_array().map(|v| tone_map(v, exposure)))
            });
            png.save_with_format(tmp, image::ImageFormat::Png)
                .map_err(|e| Error::Encode {
                    path: path.to_path_buf(),
                    message: e.to_string(),
                })
        }
    })
}

/// Reads an RGB(A) EXR into an image (alpha ignored); decoded on this thread, so a decoder
/// failure is an error, not an abort.
pub fn read_exr(path: &Path) -> Result<Image> {
    let img = exr::prelude::read()
        .no_deep_data()
        .largest_resolution_level()
        .rgba_channels(
            |res, _| Image::new(res.width() as u32, res.height() as u32),
            |img: &mut Image, pos, (r, g, b, _a): (f32, f32, f32, f32)| {
                let w = img.width as usize;
                img.pixels[pos.y() * w + pos.x()] = Vec3A::new(r, g, b);
            },
        )
        .first_valid_layer()
        .all_attributes()
        .non_parallel()
        .from_file(path)
        .map_err(|e| Error::input(path, format!("cannot read EXR: {e}")))?;
    Ok(img.layer_data.channel_data.pixels)
}

/// Runs `write_to` on a temporary file beside `path`, then renames it into place; on failure
/// the temporary file is removed and `path` is left as it was.
pub fn write_atomically(path: &Path, write_to: impl FnOnce(&Path) -> Result<()>) -> Result<()> {
    let tmp = temp_path(path);
    temporaries().push(tmp.clone());
    let result =
        write_to(&tmp).and_then(|()| std::fs::rename(&tmp, path).map_err(|e| Error::io(path, e)));
    if result.is_err() {
        let _ = std::fs::remove_file(&tmp);
    }
    temporaries().retain(|t| *t != tmp);
    result
}

/// The temporary files being written now (see `remove_temporaries`).
fn temporaries() -> std::sync::MutexGuard<'static, Vec<PathBuf>> {
    static TEMPORARIES: std::sync::Mutex<Vec<PathBuf>> = std::sync::Mutex::new(Vec::new());
    TEMPORARIES.lock().unwrap_or_else(|e| e.into_inner())
}

/// Removes every temporary file being written now: for a process that is about to die
/// (interrupted, or an internal error), so no `.NAME.PID.tmp` is left behind.
pub fn remove_temporaries() {
    for tmp in temporaries().drain(..) {
        let _ = std::fs::remove_file(tmp);
    }
}

fn temp_path(path: &Path) -> PathBuf {
    let name = path
        .file_name()
        .map(|n| n.to_string_lossy().into_owned())
        .unwrap_or_default();
    path.with_file_name(format!(".{name}.{}.tmp", std::process::id()))
}

/// The `data:` URI of the PNG file at `path`, so a page can hold its images and open offline.
pub fn png_data_uri(path: &Path) -> Result<String> {
    let bytes = std::fs::read(path).map_err(|e| Error::io(path, e))?;
    Ok(format!("data:image/png;base64,{}", base64(&bytes)))
}

/// Standard base64 (RFC 4648, padded).
fn base64(bytes: &[u8]) -> String {
    const A: &[u8; 64] = b"ABCDEFGHIJKLMNOPQRSTUVWXYZabcdefghijklmnopqrstuvwxyz0123456789+/";
    let mut out = String::with_capacity(bytes.len().div_ceil(3) * 4);
    for chunk in bytes.chunks(3) {
        let b = [
            chunk[0],
            *chunk.get(1).unwrap_or(&0),
            *chunk.get(2).unwrap_or(&0),
        ];
        let n = (b[0] as u32) << 16 | (b[1] as u32) << 8 | b[2] as u32;
        for k in 0..4 {
            out.push(if k <= chunk.len() {
                A[(n >> (18 - 6 * k) & 63) as usize] as char
            } else {
                '='
            });
        }
    }
    out
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn srgb_endpoints_and_exposure() {
        assert_eq!(tone_map(0.0, 0.0), 0);
        assert_eq!(tone_map(1.0, 0.0), 255);
        assert_eq!(tone_map(0.5, 1.0), 255);
        assert_eq!(tone_map(f32::NAN, 0.0), 0);
        assert!((srgb_encode(0.2140) - 0.5).abs() < 1e-3);
    }

    #[test]
    fn exr_round_trips_exactly_and_failed_writes_leave_nothing() {
        let dir = std::env::temp_dir().join(format!("arvo-io-{}", std::process::id()));
        std::fs::create_dir_all(&dir).unwrap();
        let mut img = Image::new(5, 3);
        for (i, p) in img.pixels.iter_mut().enumerate() {
            *p = Vec3A::new(i as f32 * 0.1, 1e-30, 3e5);
        }
        let path = dir.join("a.exr");
        write(&img, &path, 0.0).unwrap();
        assert_eq!(read_exr(&path).unwrap(), img);
        let before = std::fs::read(&path).unwrap();
        // a write that fails after its temporary file exists (half of it written) leaves the
        // existing output untouched and no temporary file
        let failed = write_atomically(&path, |tmp| {
            std::fs::write(tmp, &before[..before.len() / 2]).unwrap();
            assert!(tmp.exists(), "the temporary file was created");
            Err(Error::Input("encoder gave up".into()))
        });
        assert!(failed.is_err());
        assert_eq!(
            std::fs::read(&path).unwrap(),
            before,
            "the old output survives"
        );
        let names: Vec<String> = std::fs::read_dir(&dir)
            .unwrap()
            .map(|e| e.unwrap().file_name().to_string_lossy().into_owned())
            .collect();
        assert_eq!(names, ["a.exr"], "nothing else is left");
        // and a write that cannot start (no directory) fails cleanly
        assert!(write(&img, &dir.join("missing-dir").join("b.png"), 0.0).is_err());
        std::fs::remove_dir_all(&dir).unwrap();
    }

    #[test]
    fn base64_matches_the_rfc_examples() {
        for (raw, enc) in [
            ("", ""),
            ("f", "Zg=="),
            ("fo", "Zm8="),
            ("foo", "Zm9v"),
            ("foobar", "Zm9vYmFy"),
        ] {
            assert_eq!(super::base64(raw.as_bytes()), enc);
        }
    }
}
