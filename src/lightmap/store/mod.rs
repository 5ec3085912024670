//! The lightmap store: one multi-part EXR, a layer per patch. Each layer holds irradiance
//! (R, G, B in W/m^2, f32), the texel `area` (m^2), the photon `count` and the exact flux sums
//! (`quanta.R.hi`/`.lo`, ... as u32 pairs) that make reloads and merges bit-exact. A text
//! record per file and per layer (`records`) names the scene hash, photon count, photon
//! streams, flux quantum, texel size, arvo version and each patch, with a checksum over all.

mod compress;
mod records;

use super::quadtree::Quadtree;
use super::{Layout, Lightmap, coalesce};
use crate::error::{Error, Result};
use exr::prelude::*;
use glam::Vec3A;
use std::path::Path;

/// What a stored lightmap says about itself.
#[derive(Clone, Debug)]
pub struct Header {
    /// arvo version that wrote it.
    pub version: String,
    /// Texel size the scene asked for (m).
    pub texel_size: f32,
}

/// What the store records of a patch besides its texels.
#[derive(Clone, Debug, PartialEq)]
pub struct PatchMeta {
    /// The surface it covers.
    pub surface: String,
    /// Its mapping, in words.
    pub mapping: String,
    /// Texel image width.
    pub width: usize,
    /// Texel image height.
    pub height: usize,
    /// Index of its first texel in the lightmap.
    pub first: usize,
    /// Its adaptive texels (the image holds the leaves row-major, zero-padded).
    pub tree: Option<Quadtree>,
}

impl PatchMeta {
    /// Texels it holds (less than width x height where adaptive texels are padded).
    pub fn texels(&self) -> usize {
        self.tree
            .as_ref()
            .map_or(self.width * self.height, |t| t.leaves())
    }
}

impl PatchMeta {
    /// The records of every patch of `layout`.
    pub fn of(layout: &Layout) -> Vec<PatchMeta> {
        layout
            .patches
            .iter()
            .map(|p| {
                let (w, h) = p.image_size();
                PatchMeta {
                    surface: p.surface.clone(),
                    mapping: p.describe(),
                    width: w as usize,
                    height: h as usize,
                    first: p.first,
                    tree: p.tree.clone(),
                }
            })
            .collect()
    }
}

/// One stored patch, as `inspect` shows it.
#[derive(Clone, Debug)]
pub struct StoredPatch {
    /// Its record.
    pub meta: PatchMeta,
    /// Irradiance per texel (W/m^2).
    pub irradiance: Vec<Vec3A>,
    /// Area per texel (m^2).
    pub areas: Vec<f32>,
}

fn text(s: &str) -> AttributeValue {
    AttributeValue::Text(Text::from(s))
}

/// Most bytes of texel data a lightmap file may declare: far above any layout arvo makes
/// (6 Mi texels of 44 bytes; adaptive ones within their budget), far below what would exhaust
/// memory when a damaged header is believed.
const MAX_DECODED_BYTES: u128 = 8 << 30;
/// Longest side of a stored patch image (grids are at most 2048; adaptive leaves' near-square
/// images within the largest budget stay below this).
const MAX_LAYER_SIDE: usize = 1 << 16;

/// Largest flux quantum a file may state (W): far above any real one, far below overflow.
const MAX_QUANTUM: f64 = 1e30;

/// Writes `lightmap` of a scene with `layout` to `path` (atomically).
pub fn write(path: &Path, lightmap: &Lightmap, layout: &Layout) -> Result<()> {
    write_patches(
        path,
        lightmap,
        &PatchMeta::of(layout),
        &layout.areas,
        layout.texel_size,
    )
}

/// Writes `lightmap` with the given patch records and texel areas to `path` (atomically).
pub fn write_patches(
    path: &Path,
    lightmap: &Lightmap,
    patches: &[PatchMeta],
    areas: &[f32],
    texel_size: f32,
) -> Result<()> {
    if patches.is_empty() {
        return Err(Error::input(
            path,
            "the scene has no diffuse surfaces: there is no lightmap to store",
        ));
    }
    let e = lightmap.irradiance(areas);
    let file_record = records::file_record(lightmap, texel_size);
    let records: Vec<String> = (patches.iter().enumerate())
        .map(|(i, p)| records::patch_record(i, p))
        .collect();
    let range = |p: &PatchMeta| p.first..p.first + p.texels();
    // the checksum (serial, byte by byte) on one thread while the layers are laid out
    let sum = || {
        let mut checksum = records::Checksum::new();
        checksum.add(file_record.as_bytes());
        for (p, record) in patches.iter().zip(&records) {
            let r = range(p);
            checksum.add_patch(
                record,
                &lightmap.quanta[r.clone()],
                &lightmap.counts[r.clone()],
                &areas[r.clone()],
                &e[r],
            );
        }
        checksum
    };
    let lay_out = || -> Vec<Layer<AnyChannels<FlatSamples>>> {
        (patches.iter().zip(&records).enumerate())
            .map(|(i, (p, record))| {
                let (w, h) = (p.width, p.height);
                let range = range(p);
                let mut attrs = LayerAttributes::named(format!("patch_{i:05}").as_str());
                attrs
                    .other
                    .insert(Text::from(records::PATCH_RECORD), text(record));
                // adaptive texels fill their near-square image row by row, the rest zero
                let pad = w * h - p.texels();
                let (e, q) = (&e[range.clone()], &lightmap.quanta[range.clone()]);
                let mut channels = vec![
                    AnyChannel::new("R", FlatSamples::F32(padded(e, pad, |v| v.x))),
                    AnyChannel::new("G", FlatSamples::F32(padded(e, pad, |v| v.y))),
                    AnyChannel::new("B", FlatSamples::F32(padded(e, pad, |v| v.z))),
                    AnyChannel::new(
                        "area",
                        FlatSamples::F32(padded(&areas[range.clone()], pad, |&a| a)),
                    ),
                    AnyChannel::new(
                        "count",
                        FlatSamples::U32(padded(&lightmap.counts[range], pad, |&n| n)),
                    ),
                ];
                for (c, name) in ["R", "G", "B"].iter().enumerate() {
                    channels.push(AnyChannel::new(
                        format!("quanta.{name}.hi").as_str(),
                        FlatSamples::U32(padded(q, pad, |q| (q[c] >> 32) as u32)),
                    ));
                    channels.push(AnyChannel::new(
                        format!("quanta.{name}.lo").as_str(),
                        FlatSamples::U32(padded(q, pad, |q| q[c] as u32)),
                    ));
                }
                Layer::new(
                    (w, h),
                    attrs,
                    Encoding::SMALL_LOSSLESS,
                    AnyChannels::sort(SmallVec::from_vec(channels)),
                )
            })
            .collect()
    };
    let (checksum, layers) = rayon::join(sum, lay_out);
    let max_w = layers.iter().map(|l| l.size.width()).max().unwrap_or(1);
    let max_h = layers.iter().map(|l| l.size.height()).max().unwrap_or(1);
    let mut attrs = ImageAttributes::new(IntegerBounds::from_dimensions((max_w, max_h)));
    let record = format!("{file_record}checksum={}\n", checksum.hex());
    attrs
        .other
        .insert(Text::from(records::FILE_RECORD), text(&record));
    let image = Image::from_layers(attrs, layers);
    crate::image_io::write_atomically(path, |tmp| {
        compress::write(&image, tmp).map_err(|e| Error::Encode {
            path: path.to_path_buf(),
            message: e.to_string(),
        })
    })
}

/// `f` of every item, then `pad` zeros.
fn padded<S, T: Default + Clone>(items: &[S], pad: usize, f: impl Fn(&S) -> T) -> Vec<T> {
    let mut v = Vec::with_capacity(items.len() + pad);
    v.extend(items.iter().map(f));
    v.resize(items.len() + pad, T::default());
    v
}

/// Reads a lightmap file: the lightmap, its patches and header. A corrupt, truncated or
/// foreign file is an input error, never a panic.
pub fn read(path: &Path) -> Result<(Lightmap, Vec<StoredPatch>, Header)> {
    let bad = |m: String| Error::input(path, format!("not a valid arvo lightmap: {m}"));
    if !path.is_file() {
        return Err(Error::input(path, "cannot read lightmap: no such file"));
    }
    // the decoder allocates what the header declares before it reads a byte: bound that first
    let meta = guarded(|| exr::meta::MetaData::read_from_file(path, false))
        .ok_or_else(|| bad("the EXR decoder failed on its header".into()))?
        .map_err(|e| bad(e.to_string()))?;
    let declared: u128 = meta
        .headers
        .iter()
        .map(|h| h.layer_size.area() as u128 * h.channels.bytes_per_pixel as u128)
        .sum();
    let widest = meta
        .headers
        .iter()
        .map(|h| h.layer_size.width().max(h.layer_size.height()));
    if declared > MAX_DECODED_BYTES || widest.max().unwrap_or(0) > MAX_LAYER_SIDE {
        return Err(bad(format!(
            "its header declares {declared} bytes of texels (at most {MAX_DECODED_BYTES}, layers at most {MAX_LAYER_SIDE} a side)"
        )));
    }
    let image = guarded(|| read_layers(path))
        .ok_or_else(|| bad("the EXR decoder failed on it".into()))?
        .map_err(|e| bad(e.to_string()))?;
    let first = image
        .layer_data
        .first()
        .ok_or_else(|| bad("no layers".into()))?;
    let record = match first
        .attributes
        .other
        .get(&Text::from(records::FILE_RECORD))
    {
        Some(AttributeValue::Text(t)) => t.to_string(),
        _ => {
            return Err(bad(
                "it has no arvo record (written by an arvo before 0.1 checksums, or not by arvo): re-run `arvo light`".into(),
            ));
        }
    };
    let (body, stated) = records::split_checksum(&record);
    let get = |key: &str| {
        records::field(&body, key).ok_or_else(|| bad(format!("its record lacks {key}")))
    };
    let scene_hash =
        u64::from_str_radix(get("scene_hash")?, 16).map_err(|e| bad(format!("scene_hash: {e}")))?;
    let photons: u64 = get("photons")?
        .parse()
        .map_err(|e| bad(format!("photons: {e}")))?;
    let batches = parse_batches(get("photon_batches")?)
        .ok_or_else(|| bad("photon_batches malformed".into()))?;
    let quanta_bits: Vec<u64> = get("quantum")?
        .split(',')
        .map(|q| u64::from_str_radix(q, 16))
        .collect::<std::result::Result<_, _>>()
        .map_err(|e| bad(format!("quantum: {e}")))?;
    let quantum: [f64; 3] = match quanta_bits[..] {
        [r, g, b] => [r, g, b].map(f64::from_bits),
        _ => return Err(bad("quantum: expected 3 values".into())),
    };
    if !quantum
        .iter()
        .all(|q| q.is_finite() && *q > 0.0 && *q <= MAX_QUANTUM)
    {
        return Err(bad(format!(
            "quantum {quantum:?}: expected 3 positive numbers up to {MAX_QUANTUM:e} W"
        )));
    }
    let texel_size = u32::from_str_radix(get("texel_size")?, 16)
        .map(f32::from_bits)
        .map_err(|e| bad(format!("texel_size: {e}")))?;
    if !(texel_size.is_finite() && texel_size > 0.0) {
        return Err(bad(format!(
            "texel_size {texel_size}: expected a positive length"
        )));
    }
    let indirect = match records::field(&body, "kind") {
        None => false,
        Some("indirect") => true,
        Some(k) => return Err(bad(format!("kind {k:?}: expected indirect or none"))),
    };
    let header = Header {
        version: get("version")?.to_string(),
        texel_size,
    };
    let mut checksum = records::Checksum::new();
    checksum.add(body.as_bytes());
    let mut lightmap = Lightmap {
        indirect,
        scene_hash,
        quantum,
        photons,
        batches: coalesce(batches).map_err(bad)?,
        quanta: Vec::new(),
        counts: Vec::new(),
    };
    let mut patches = Vec::new();
    for (i, layer) in image.layer_data.iter().enumerate() {
        let record = match layer
            .attributes
            .other
            .get(&Text::from(records::PATCH_RECORD))
        {
            Some(AttributeValue::Text(t)) => t.to_string(),
            _ => return Err(bad(format!("layer {i} has no patch record"))),
        };
        let attr = |key: &str| records::field(&record, key).map(str::to_string);
        let tree = match (attr("tree_roots"), attr("tree")) {
            (None, None) => None,
            (Some(roots), Some(bits)) => {
                let (w, h) = roots
                    .split_once('x')
                    .and_then(|(w, h)| Some((w.parse().ok()?, h.parse().ok()?)))
                    .ok_or_else(|| bad(format!("layer {i}: tree_roots {roots:?} is not WxH")))?;
                let t = Quadtree::from_hex(w, h, &bits, layer.size.area())
                    .map_err(|m| bad(format!("layer {i}: {m}")))?;
                let (pw, ph) = super::padded_size(t.leaves());
                if (pw as usize, ph as usize) != (layer.size.width(), layer.size.height()) {
                    return Err(bad(format!(
                        "layer {i}: {} adaptive texels do not fill a {}x{} image",
                        t.leaves(),
                        layer.size.width(),
                        layer.size.height()
                    )));
                }
                Some(t)
            }
            _ => return Err(bad(format!("layer {i}: tree_roots and tree come together"))),
        };
        let size = layer.size.area();
        let n = tree.as_ref().map_or(size, |t| t.leaves());
        let channel = |name: &str| {
            layer
                .channel_data
                .list
                .iter()
                .find(|c| c.name == *name)
                .map(|c| &c.sample_data)
        };
        let f32s = |name: &str| match channel(name) {
            Some(FlatSamples::F32(v)) if v.len() == size => Ok(v[..n].to_vec()),
            _ => Err(bad(format!("layer {i}: f32 channel {name} missing"))),
        };
        let u32s = |name: &str| match channel(name) {
            Some(FlatSamples::U32(v)) if v.len() == size => Ok(v[..n].to_vec()),
            _ => Err(bad(format!("layer {i}: u32 channel {name} missing"))),
        };
        let (r, g, b, areas) = (f32s("R")?, f32s("G")?, f32s("B")?, f32s("area")?);
        let mut q = vec![[0u64; 3]; n];
        for (c, name) in ["R", "G", "B"].iter().enumerate() {
            let (hi, lo) = (
                u32s(&format!("quanta.{name}.hi"))?,
                u32s(&format!("quanta.{name}.lo"))?,
            );
            for k in 0..n {
                q[k][c] = (hi[k] as u64) << 32 | lo[k] as u64;
            }
        }
        let surface = attr("surface").unwrap_or_else(|| format!("layer {i}"));
        let mapping = attr("mapping").unwrap_or_default();
        let irradiance: Vec<Vec3A> = (0..n).map(|k| Vec3A::new(r[k], g[k], b[k])).collect();
        let counts = u32s("count")?;
        checksum.add_patch(&record, &q, &counts, &areas, &irradiance);
        patches.push(StoredPatch {
            meta: PatchMeta {
                surface,
                mapping,
                width: layer.size.width(),
                height: layer.size.height(),
                first: lightmap.quanta.len(),
                tree,
            },
            irradiance,
            areas,
        });
        lightmap.quanta.extend(q);
        lightmap.counts.extend(counts);
    }
    if stated != Some(checksum.hex().as_str()) {
        return Err(bad(
            "its checksum does not match its contents (the file was changed or damaged)".into(),
        ));
    }
    check_sums(&lightmap, &patches).map_err(bad)?;
    Ok((lightmap, patches, header))
}

/// What a consistent lightmap must satisfy beyond its checksum: no more deposits than
/// photons (each caustic photon deposits once, an indirect one once per segment at most), no more photons than its streams hold, texel areas positive, and every irradiance
/// finite in f32.
fn check_sums(lightmap: &Lightmap, patches: &[StoredPatch]) -> std::result::Result<(), String> {
    let streams: u64 = lightmap.batches.iter().map(|(_, a, b)| b - a).sum();
    if lightmap.photons > streams.saturating_mul(super::BATCH) {
        return Err(format!(
            "{} photons from {streams} batches of at most {} each",
            lightmap.photons,
            super::BATCH
        ));
    }
    let deposits: u64 = lightmap.counts.iter().map(|&c| c as u64).sum();
    // an indirect photon is stored at most once per segment of its path
    let per_photon = if lightmap.indirect {
        crate::scene::MAX_DEPTH as u64
    } else {
        1
    };
    if deposits > lightmap.photons.saturating_mul(per_photon) {
        return Err(format!(
            "{deposits} photon deposits but only {} photons",
            lightmap.photons
        ));
    }
    let n = lightmap.photons.max(1) as f64;
    for p in patches {
        let range = p.meta.first..p.meta.first + p.areas.len();
        for (q, &a) in lightmap.quanta[range].iter().zip(&p.areas) {
            if !(a.is_finite() && a > 0.0) {
                return Err(format!("{}: a texel area of {a}", p.meta.surface));
            }
            let e = (0..3).map(|c| q[c] as f64 * lightmap.quantum[c] / (n * a as f64));
            if e.clone().any(|e| e > f32::MAX as f64) {
                return Err(format!("{}: an irradiance beyond f32", p.meta.surface));
            }
        }
    }
    Ok(())
}

/// A decoded multi-layer EXR of arbitrary channels.
type LayeredImage = Image<Layers<AnyChannels<FlatSamples>>>;

fn read_layers(path: &Path) -> exr::error::Result<LayeredImage> {
    exr::prelude::read()
        .no_deep_data()
        .largest_resolution_level()
        .all_channels()
        .all_layers()
        .all_attributes()
        .non_parallel() // a decoder panic on a worker thread would abort, not unwind
        .from_file(path)
}

/// Runs `f`, turning a panic inside it (a decoder bug on hostile input) into None, silently.
fn guarded<T>(f: impl FnOnce() -> T + std::panic::UnwindSafe) -> Option<T> {
    let hook = std::panic::take_hook();
    std::panic::set_hook(Box::new(|_| {}));
    let out = std::panic::catch_unwind(f).ok();
    std::panic::set_hook(hook);
    out
}

fn parse_batches(s: &str) -> Option<Vec<(u64, u64, u64)>> {
    if s.is_empty() {
        return Some(Vec::new());
    }
    s.split(',')
        .map(|r| {
            let (seed, range) = r.split_once(':')?;
            let (a, b) = range.split_once('-')?;
            let (a, b) = (a.parse().ok()?, b.parse().ok()?);
            (a <= b).then_some((seed.parse().ok()?, a, b))
        })
        .collect()
}
