//! The lightmap store: one multi-part EXR, a layer per patch. Each layer holds irradiance
//! (R, G, B in W/m^2, f32), the texel `area` (m^2), the photon `count` and the exact flux sums
//! (`quanta.R.hi`/`.lo`, ... as u32 pairs) that make reloads and merges bit-exact. Header
//! attributes name the scene hash, photon count, photon streams, flux quantum and arvo version.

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
    let layers: Vec<Layer<AnyChannels<FlatSamples>>> = patches
        .iter()
        .enumerate()
        .map(|(i, p)| {
            let (w, h) = (p.width, p.height);
            let range = p.first..p.first + p.texels();
            let mut attrs = LayerAttributes::named(format!("patch_{i:05}").as_str());
            attrs
                .other
                .insert(Text::from("patch"), AttributeValue::I32(i as i32));
            attrs.other.insert(Text::from("surface"), text(&p.surface));
            attrs.other.insert(Text::from("mapping"), text(&p.mapping));
            if let Some(t) = &p.tree {
                attrs
                    .other
                    .insert(Text::from("tree_roots"), text(&format!("{}x{}", t.w, t.h)));
                attrs.other.insert(Text::from("tree"), text(&t.to_hex()));
            }
            // adaptive texels fill their near-square image row by row, the rest zero
            let pad = w * h - p.texels();
            let f32s = |f: &dyn Fn(usize) -> f32| {
                FlatSamples::F32(
                    range
                        .clone()
                        .map(f)
                        .chain(std::iter::repeat_n(0.0, pad))
                        .collect(),
                )
            };
            let u32s = |f: &dyn Fn(usize) -> u32| {
                FlatSamples::U32(
                    range
                        .clone()
                        .map(f)
                        .chain(std::iter::repeat_n(0, pad))
                        .collect(),
                )
            };
            let mut channels = vec![
                AnyChannel::new("R", f32s(&|t| e[t].x)),
                AnyChannel::new("G", f32s(&|t| e[t].y)),
                AnyChannel::new("B", f32s(&|t| e[t].z)),
                AnyChannel::new("area", f32s(&|t| areas[t])),
                AnyChannel::new("count", u32s(&|t| lightmap.counts[t])),
            ];
            for (c, name) in ["R", "G", "B"].iter().enumerate() {
                let q = &lightmap.quanta;
                channels.push(AnyChannel::new(
                    format!("quanta.{name}.hi").as_str(),
                    u32s(&|t| (q[t][c] >> 32) as u32),
                ));
                channels.push(AnyChannel::new(
                    format!("quanta.{name}.lo").as_str(),
                    u32s(&|t| q[t][c] as u32),
                ));
            }
            Layer::new(
                (w, h),
                attrs,
                Encoding::SMALL_LOSSLESS,
                AnyChannels::sort(SmallVec::from_vec(channels)),
            )
        })
        .collect();
    let max_w = layers.iter().map(|l| l.size.width()).max().unwrap_or(1);
    let max_h = layers.iter().map(|l| l.size.height()).max().unwrap_or(1);
    let mut attrs = ImageAttributes::new(IntegerBounds::from_dimensions((max_w, max_h)));
    let other = &mut attrs.other;
    other.insert(Text::from("arvo_version"), text(env!("CARGO_PKG_VERSION")));
    other.insert(
        Text::from("scene_hash"),
        text(&format!("{:016x}", lightmap.scene_hash)),
    );
    other.insert(Text::from("photons"), text(&lightmap.photons.to_string()));
    let batches: Vec<String> = lightmap
        .batches
        .iter()
        .map(|(s, a, b)| format!("{s}:{a}-{b}"))
        .collect();
    other.insert(Text::from("photon_batches"), text(&batches.join(",")));
    for (c, name) in ["R", "G", "B"].iter().enumerate() {
        other.insert(
            Text::from(format!("quantum.{name}").as_str()),
            AttributeValue::F64(lightmap.quantum[c]),
        );
    }
    other.insert(Text::from("texel_size"), AttributeValue::F32(texel_size));
    let image = Image::from_layers(attrs, layers);
    crate::image_io::write_atomically(path, |tmp| {
        image
            .write()
            .non_parallel()
            .to_file(tmp)
            .map_err(|e| Error::Encode {
                path: path.to_path_buf(),
                message: e.to_string(),
            })
    })
}

/// Reads a lightmap file: the lightmap, its patches and header. A corrupt, truncated or
/// foreign file is an input error, never a panic.
pub fn read(path: &Path) -> Result<(Lightmap, Vec<StoredPatch>, Header)> {
    let bad = |m: String| Error::input(path, format!("not a valid arvo lightmap: {m}"));
    if !path.is_file() {
        return Err(Error::input(path, "cannot read lightmap: no such file"));
    }
    let image = guarded(|| read_layers(path))
        .ok_or_else(|| bad("the EXR decoder failed on it".into()))?
        .map_err(|e| bad(e.to_string()))?;
    let first = image
        .layer_data
        .first()
        .ok_or_else(|| bad("no layers".into()))?;
    let attr = |key: &str| first.attributes.other.get(&Text::from(key));
    let text_attr = |key: &str| match attr(key) {
        Some(AttributeValue::Text(t)) => Ok(t.to_string()),
        _ => Err(bad(format!("header attribute {key} missing"))),
    };
    let scene_hash = u64::from_str_radix(&text_attr("scene_hash")?, 16)
        .map_err(|e| bad(format!("scene_hash: {e}")))?;
    let photons: u64 = text_attr("photons")?
        .parse()
        .map_err(|e| bad(format!("photons: {e}")))?;
    let batches = parse_batches(&text_attr("photon_batches")?)
        .ok_or_else(|| bad("photon_batches malformed".into()))?;
    let mut quantum = [0.0; 3];
    for (c, name) in ["R", "G", "B"].iter().enumerate() {
        quantum[c] = match attr(&format!("quantum.{name}")) {
            Some(AttributeValue::F64(q)) if q.is_finite() && *q > 0.0 => *q,
            _ => return Err(bad(format!("quantum.{name} missing"))),
        };
    }
    let header = Header {
        version: text_attr("arvo_version")?,
        texel_size: match attr("texel_size") {
            Some(AttributeValue::F32(t)) => *t,
            _ => return Err(bad("texel_size missing".into())),
        },
    };
    let mut lightmap = Lightmap {
        scene_hash,
        quantum,
        photons,
        batches: coalesce(batches).map_err(bad)?,
        quanta: Vec::new(),
        counts: Vec::new(),
    };
    let mut patches = Vec::new();
    for (i, layer) in image.layer_data.iter().enumerate() {
        let attr = |key: &str| match layer.attributes.other.get(&Text::from(key)) {
            Some(AttributeValue::Text(t)) => Some(t.to_string()),
            _ => None,
        };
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
        patches.push(StoredPatch {
            meta: PatchMeta {
                surface,
                mapping,
                width: layer.size.width(),
                height: layer.size.height(),
                first: lightmap.quanta.len(),
                tree,
            },
            irradiance: (0..n).map(|k| Vec3A::new(r[k], g[k], b[k])).collect(),
            areas,
        });
        lightmap.quanta.extend(q);
        lightmap.counts.extend(u32s("count")?);
    }
    Ok((lightmap, patches, header))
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
