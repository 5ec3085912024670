//! What `arvo inspect` shows of a stored lightmap: a summary row per patch, and false-colour
//! PNGs (one per patch and an atlas with a colour scale).

use super::store::{Header, StoredPatch};
use super::{Lightmap, NODE_BYTES, TEXEL_BYTES};
use crate::error::{Error, Result};
use crate::false_colour::{log_colour, with_colour_bar};
use serde::Serialize;
use std::path::Path;

/// One patch's numbers.
#[derive(Clone, Debug, Serialize)]
pub struct PatchSummary {
    /// Patch index.
    pub patch: usize,
    /// The surface it covers.
    pub surface: String,
    /// Its mapping.
    pub mapping: String,
    /// Texel image width.
    pub width: usize,
    /// Texel image height.
    pub height: usize,
    /// Texels it holds (adaptive: its quadtree's leaves, fewer than width x height).
    pub texels: usize,
    /// Its texels are adaptive (a quadtree).
    pub adaptive: bool,
    /// Photons deposited in it.
    pub photons: u64,
    /// Total flux (W per channel).
    pub flux: [f64; 3],
    /// Largest irradiance of any texel and channel (W/m^2).
    pub peak_irradiance: f32,
    /// Estimated relative noise of its irradiance: the flux-weighted mean of 1/sqrt(count)
    /// over lit texels (photons carry near-equal flux), or null when nothing landed.
    pub relative_noise: Option<f64>,
    /// Memory of its texels (bytes).
    pub bytes: usize,
}

/// A summary row per patch.
pub fn summarize(lightmap: &Lightmap, patches: &[StoredPatch]) -> Vec<PatchSummary> {
    let n = lightmap.photons.max(1) as f64;
    patches
        .iter()
        .enumerate()
        .map(|(i, p)| {
            let range = p.meta.first..p.meta.first + p.irradiance.len();
            let quanta = &lightmap.quanta[range.clone()];
            let counts = &lightmap.counts[range];
            let flux: [f64; 3] = std::array::from_fn(|c| {
                quanta.iter().map(|q| q[c] as f64).sum::<f64>() * lightmap.quantum[c] / n
            });
            let weight = |q: &[u64; 3]| q.iter().map(|&v| v as f64).sum::<f64>();
            let (mut wsum, mut noise) = (0.0, 0.0);
            for (q, &c) in quanta.iter().zip(counts) {
                if c > 0 {
                    wsum += weight(q);
                    noise += weight(q) / (c as f64).sqrt();
                }
            }
            PatchSummary {
                patch: i,
                surface: p.meta.surface.clone(),
                mapping: p.meta.mapping.clone(),
                width: p.meta.width,
                height: p.meta.height,
                texels: p.meta.texels(),
                adaptive: p.meta.tree.is_some(),
                photons: counts.iter().map(|&c| c as u64).sum(),
                flux,
                peak_irradiance: p
                    .irradiance
                    .iter()
                    .map(|e| e.max_element())
                    .fold(0.0, f32::max),
                relative_noise: (wsum > 0.0).then(|| noise / wsum),
                bytes: p.irradiance.len() * TEXEL_BYTES
                    + p.meta.tree.as_ref().map_or(0, |t| t.nodes() * NODE_BYTES),
            }
        })
        .collect()
}

/// The table `arvo inspect` prints: a line naming the file, then a row per patch.
pub fn table(file: &Path, lightmap: &Lightmap, header: &Header, rows: &[PatchSummary]) -> String {
    let mut lines = vec![
        format!(
            "{}: scene {:016x}, {} photons, texel size {} m, arvo {}",
            file.display(),
            lightmap.scene_hash,
            lightmap.photons,
            header.texel_size,
            header.version
        ),
        format!(
            "{:>5}  {:<34} {:>11} {:>10} {:>12} {:>12} {:>8} {:>10}",
            "patch", "surface", "texels", "photons", "flux W", "peak W/m2", "noise", "memory"
        ),
    ];
    for r in rows {
        let noise = r
            .relative_noise
            .map_or("-".into(), |n| format!("{:.1}%", 100.0 * n));
        lines.push(format!(
            "{:>5}  {:<34} {:>11} {:>10} {:>12.4e} {:>12.4e} {:>8} {:>9.1}K",
            r.patch,
            r.surface,
            if r.adaptive {
                format!("{} adapt.", r.texels)
            } else {
                format!("{}x{}", r.width, r.height)
            },
            r.photons,
            r.flux.iter().sum::<f64>() / 3.0,
            r.peak_irradiance,
            noise,
            r.bytes as f64 / 1024.0
        ));
    }
    lines.join("\n")
}

/// The document `arvo inspect --json` prints.
pub fn json(
    file: &Path,
    lightmap: &Lightmap,
    header: &Header,
    rows: &[PatchSummary],
) -> serde_json::Value {
    serde_json::json!({
        "file": file.display().to_string(),
        "arvo_version": header.version,
        "scene_hash": format!("{:016x}", lightmap.scene_hash),
        "photons": lightmap.photons,
        "photon_batches": lightmap.batches,
        "texel_size": header.texel_size,
        "kind": if lightmap.indirect { "indirect" } else { "caustic" },
        "patches": rows,
    })
}

/// Decades of irradiance below the peak that the false colours span.
pub const DECADES: f32 = 3.0;

/// Writes `patch_NNNNN.png` per patch and `atlas.png` into `dir`, on one colour scale.
pub fn write_pngs(dir: &Path, patches: &[StoredPatch]) -> Result<()> {
    std::fs::create_dir_all(dir).map_err(|e| Error::io(dir, e))?;
    let peak = patches
        .iter()
        .flat_map(|p| p.irradiance.iter().map(|e| e.max_element()))
        .fold(0.0, f32::max);
    let tiles: Vec<image::RgbImage> = patches.iter().map(|p| patch_image(p, peak)).collect();
    for (i, tile) in tiles.iter().enumerate() {
        save(tile, &dir.join(format!("patch_{i:05}.png")))?;
    }
    save(&atlas(&tiles, peak), &dir.join("atlas.png"))
}

fn save(img: &image::RgbImage, path: &Path) -> Result<()> {
    crate::image_io::write_atomically(path, |tmp| {
        img.save_with_format(tmp, image::ImageFormat::Png)
            .map_err(|e| Error::Encode {
                path: path.to_path_buf(),
                message: e.to_string(),
            })
    })
}

/// A patch's false-colour image (the largest irradiance channel), at most 1024 texels a side
/// (larger patches are subsampled). Adaptive texels are drawn at their finest level with
/// their boundaries as grey lines, so the refinement shows.
fn patch_image(p: &StoredPatch, peak: f32) -> image::RgbImage {
    let colour = |e: &glam::Vec3A| image::Rgb(log_colour(e.max_element(), peak, DECADES));
    if let Some(t) = &p.meta.tree {
        let fine = |roots: u32| (roots as u64) << t.depth();
        let (fw, fh) = (fine(t.w), fine(t.h));
        let scale = (1024.0 / fw.max(fh) as f64).min(1.0);
        let (w, h) = (
            ((fw as f64 * scale).ceil() as u32).max(1),
            ((fh as f64 * scale).ceil() as u32).max(1),
        );
        let leaf = |x: u32, y: u32| {
            t.locate((x as f32 + 0.5) / w as f32, (y as f32 + 0.5) / h as f32)
                .0
        };
        return image::RgbImage::from_fn(w, h, |x, y| {
            let l = leaf(x, y);
            let edge = (x > 0 && leaf(x - 1, y) != l) || (y > 0 && leaf(x, y - 1) != l);
            if edge {
                image::Rgb([128, 128, 128])
            } else {
                colour(&p.irradiance[l])
            }
        });
    }
    let (pw, ph) = (p.meta.width, p.meta.height);
    let step = pw.max(ph).div_ceil(1024).max(1);
    let (w, h) = (pw.div_ceil(step), ph.div_ceil(step));
    image::RgbImage::from_fn(w as u32, h as u32, |x, y| {
        colour(&p.irradiance[(y as usize * step) * pw + x as usize * step])
    })
}

/// All tiles (each at most 256 px a side) packed in rows, above a colour bar labelled with
/// its range in W/m^2 (log scale).
fn atlas(tiles: &[image::RgbImage], peak: f32) -> image::RgbImage {
    const WIDTH: u32 = 1024;
    const GAP: u32 = 4;
    let fit = |t: &image::RgbImage| {
        let s = (t.width().max(t.height()) as f32 / 256.0).max(1.0);
        (
            (t.width() as f32 / s).ceil() as u32,
            (t.height() as f32 / s).ceil() as u32,
        )
    };
    let mut places = Vec::new();
    let (mut x, mut y, mut row) = (GAP, GAP, 0);
    for t in tiles {
        let (w, h) = fit(t);
        if x + w + GAP > WIDTH {
            (x, y, row) = (GAP, y + row + GAP, 0);
        }
        places.push((x, y, w, h));
        x += w + GAP;
        row = row.max(h);
    }
    let mut img = image::RgbImage::from_pixel(WIDTH, y + row + GAP, image::Rgb([24, 24, 24]));
    for (t, &(x0, y0, w, h)) in tiles.iter().zip(&places) {
        for j in 0..h {
            for i in 0..w {
                let px = t.get_pixel(
                    (i * t.width() / w).min(t.width() - 1),
                    (j * t.height() / h).min(t.height() - 1),
                );
                img.put_pixel(x0 + i, y0 + j, *px);
            }
        }
    }
    with_colour_bar(
        &img,
        &format!("{:.2e}", peak * 10f32.powf(-DECADES)),
        &format!("{peak:.2e} W/m2"),
    )
}

/// One lightmap file for the inspect page: the caustic part or the indirect part beside it.
pub struct PagePart<'a> {
    /// "caustic" or "indirect".
    pub kind: &'a str,
    /// The file it was read from.
    pub file: &'a Path,
    /// Its flux sums.
    pub lightmap: &'a Lightmap,
    /// Its header.
    pub header: &'a Header,
    /// Its rows.
    pub rows: &'a [PatchSummary],
    /// Where `write_pngs` put its images, relative to the page.
    pub images: &'a str,
}

/// Writes `index.html` into `dir`: a self-contained page (images inline, no network) with each
/// part's atlas and colour scale and a row per patch (its numbers and false-colour image, leaf
/// boundaries in grey; click an image to see it large, click again to close). The PNGs must
/// have been written (`write_pngs`) into `dir` and its `images` subdirectories.
pub fn write_page(dir: &Path, title: &str, parts: &[PagePart]) -> Result<()> {
    let mut sections = String::new();
    let mut count = 0;
    for part in parts {
        let at = |name: &str| dir.join(part.images).join(name);
        let mut rows = String::new();
        for r in part.rows {
            let noise = r
                .relative_noise
                .map_or("-".into(), |n| format!("{:.1}%", 100.0 * n));
            let texels = match r.adaptive {
                true => format!("{} adaptive", r.texels),
                false => format!("{}x{}", r.width, r.height),
            };
            rows += &format!(
                "<tr class=\"patch\"><td>{}</td><td class=\"l\">{}</td><td>{texels}</td><td>{}</td><td>{:.4e}</td><td>{:.4e}</td><td>{noise}</td><td>{:.1}K</td><td><img class=\"thumb\" alt=\"{} patch {}\" src=\"{}\"></td></tr>\n",
                r.patch,
                escape(&r.surface),
                r.photons,
                r.flux.iter().sum::<f64>() / 3.0,
                r.peak_irradiance,
                r.bytes as f64 / 1024.0,
                part.kind,
                r.patch,
                crate::image_io::png_data_uri(&at(&format!("patch_{:05}.png", r.patch)))?,
            );
            count += 1;
        }
        sections += &format!(
            "<section id=\"{kind}\"><h2>{kind} part</h2>\n<p>{file}: scene {hash:016x}, {photons} photons, texel size {texel} m, arvo {version}. False colours span {DECADES} decades of irradiance below the peak (log scale); grey lines are adaptive leaf boundaries.</p>\n<img class=\"atlas\" alt=\"{kind} atlas\" src=\"{atlas}\">\n<table><tr><th>patch</th><th>surface</th><th>texels</th><th>photons</th><th>flux W</th><th>peak W/m<sup>2</sup></th><th>noise</th><th>memory</th><th>irradiance</th></tr>\n{rows}</table></section>\n",
            kind = part.kind,
            file = escape(&part.file.display().to_string()),
            hash = part.lightmap.scene_hash,
            photons = part.lightmap.photons,
            texel = part.header.texel_size,
            version = escape(&part.header.version),
            atlas = crate::image_io::png_data_uri(&at("atlas.png"))?,
        );
    }
    let html = format!(
        r#"<!DOCTYPE html>
<html lang="en"><head><meta charset="utf-8"><title>arvo inspect: {title}</title>
<style>
body {{ font-family: sans-serif; background: #1b1b1b; color: #ddd; margin: 1.5em; }}
table {{ border-collapse: collapse; margin: 1em 0; }} td, th {{ border: 1px solid #555; padding: 0.3em 0.6em; text-align: right; }}
td.l {{ text-align: left; }} img {{ image-rendering: pixelated; }} img.atlas {{ max-width: 100%; }}
img.thumb {{ width: 96px; cursor: zoom-in; }}
#zoom {{ display: none; position: fixed; inset: 0; background: rgba(0,0,0,0.85); align-items: center; justify-content: center; cursor: zoom-out; }}
#zoom.open {{ display: flex; }} #zoom img {{ width: min(90vw, 90vh); }}
</style></head>
<body data-loaded="0" data-errors="0" data-patches="{count}">
<h1>{title}: lightmaps</h1>
{sections}
<div id="zoom"><img id="zoomed" alt="patch, large"></div>
<script>
window.addEventListener("error", () => {{ document.body.dataset.errors = Number(document.body.dataset.errors) + 1; }});
const zoom = document.getElementById("zoom"), zoomed = document.getElementById("zoomed");
function show(img) {{ zoomed.src = img.src; zoomed.alt = img.alt + ", large"; zoom.classList.add("open"); }}
document.querySelectorAll("img.thumb").forEach(img => img.addEventListener("click", () => show(img)));
zoom.addEventListener("click", () => zoom.classList.remove("open"));
// #zoom=N opens patch N of the first part through its own click (used by the tests)
const params = new URLSearchParams(location.hash.slice(1));
if (params.has("zoom")) {{ const t = document.querySelectorAll("img.thumb")[Number(params.get("zoom"))]; if (t) t.click(); }}
window.addEventListener("load", () => {{
  const imgs = Array.from(document.images).filter(i => i.id !== "zoomed" || zoom.classList.contains("open"));
  document.body.dataset.loaded = imgs.filter(i => i.complete && i.naturalWidth > 0).length + "/" + imgs.length;
}});
</script>
</body></html>
"#,
        title = escape(title),
    );
    let path = dir.join("index.html");
    crate::image_io::write_atomically(&path, |tmp| {
        std::fs::write(tmp, html).map_err(|e| Error::io(&path, e))
    })
}

/// `s` with the characters HTML gives meaning to escaped.
fn escape(s: &str) -> String {
    s.replace('&', "&amp;")
        .replace('<', "&lt;")
        .replace('>', "&gt;")
        .replace('"', "&quot;")
}
