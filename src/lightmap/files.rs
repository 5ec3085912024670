//! Stored lightmaps put to use: reading one for a scene (the compatibility rules) and merging
//! files of one scene (the validation that makes the sum exact).

use super::{Layout, Lighting, Lightmap, read, write_patches};
use crate::error::{Error, Result};
use std::path::{Path, PathBuf};
use std::sync::Arc;

/// Where the indirect part of the lightmap file `path` is kept: beside it, as
/// `NAME.indirect.exr` (a lightmap file of its own, on the scene's indirect texels).
pub fn indirect_path(path: &Path) -> PathBuf {
    let stem = path.file_stem().unwrap_or_default().to_string_lossy();
    path.with_file_name(format!("{stem}.indirect.exr"))
}

/// Reads the lightmap at `path` for a scene whose texels are `layout` and whose hash is
/// `scene_hash`, caustic or (`indirect`) indirect: refused if it is of the other kind, belongs
/// to another scene (unless `force`) or if its patches and texels do not fit the layout; an
/// adaptive one's trees refine the layout.
pub fn read_for(
    path: &Path,
    layout: &Arc<Layout>,
    scene_hash: u64,
    force: bool,
    indirect: bool,
) -> Result<Lighting> {
    let (lightmap, patches, _) = read(path)?;
    if lightmap.indirect != indirect {
        let (is, expected) = match lightmap.indirect {
            true => (
                "an indirect lightmap",
                "a caustic one (its indirect part goes beside it, as NAME.indirect.exr)",
            ),
            false => ("a caustic lightmap", "the indirect part beside a lightmap"),
        };
        return Err(Error::input(path, format!("is {is}; expected {expected}")));
    }
    if lightmap.scene_hash != scene_hash && !force {
        return Err(Error::input(
            path,
            format!(
                "lightmap was made for another scene (scene hash {:016x}, this scene {scene_hash:016x}); re-run `arvo light`, or pass --force",
                lightmap.scene_hash
            ),
        ));
    }
    if patches.len() != layout.patches.len() {
        return Err(Error::input(
            path,
            format!(
                "lightmap has {} patches but this scene has {}: it cannot be used",
                patches.len(),
                layout.patches.len()
            ),
        ));
    }
    let layout = if patches.iter().any(|p| p.meta.tree.is_some()) {
        let trees = patches.iter().map(|p| p.meta.tree.clone()).collect();
        Arc::new(layout.refine(trees).map_err(|m| {
            Error::input(
                path,
                format!("its adaptive texels do not fit this scene: {m}"),
            )
        })?)
    } else {
        Arc::clone(layout)
    };
    if let Some((i, (p, q))) = patches
        .iter()
        .zip(&layout.patches)
        .enumerate()
        .find(|(_, (p, q))| p.meta.texels() != q.texels())
    {
        return Err(Error::input(
            path,
            format!(
                "lightmap patch {i} has {} texels but this scene's {} has {}: it cannot be used",
                p.meta.texels(),
                q.surface,
                q.texels()
            ),
        ));
    }
    Ok(Lighting { layout, lightmap })
}

/// Adds the lightmaps in `inputs` (one scene: shards or runs of different seeds) and writes
/// the sum to `output`, each file read reported to `progress`; refused when their patches or
/// adaptive texels differ, when they are of different scenes, or when two hold the same
/// photons. Returns the sum.
pub fn merge_files(
    inputs: &[PathBuf],
    output: &Path,
    progress: &dyn crate::render::Progress,
) -> Result<Lightmap> {
    let mut merged: Option<(Lightmap, Vec<super::StoredPatch>)> = None;
    let mut texel_size = 0.0;
    progress.start("merging", inputs.len() as u64, "files");
    for path in inputs {
        progress.step();
        let (lm, patches, header) = read(path)?;
        match &mut merged {
            None => {
                texel_size = header.texel_size;
                merged = Some((lm, patches));
            }
            Some((m, first)) => {
                let same = first.len() == patches.len()
                    && first.iter().zip(&patches).all(|(a, b)| a.meta == b.meta);
                if !same {
                    return Err(Error::input(
                        path,
                        "cannot merge: its patches or adaptive texels differ from the first file's (adaptive lightmaps merge only as shards of one run)",
                    ));
                }
                m.merge(&lm)
                    .map_err(|e| Error::input(path, format!("cannot merge: {e}")))?
            }
        }
    }
    progress.finish();
    let (lm, patches) = merged.ok_or_else(|| Error::Input("merge: no input files".into()))?;
    let metas: Vec<_> = patches.iter().map(|p| p.meta.clone()).collect();
    let areas: Vec<f32> = patches
        .iter()
        .flat_map(|p| p.areas.iter().copied())
        .collect();
    write_patches(output, &lm, &metas, &areas, texel_size)?;
    Ok(lm)
}
