//! Lightmaps: per-patch texel grids on diffuse surfaces holding the flux the light pass
//! deposits, as exact fixed-point sums (so batches, threads and shards add up bit for bit), and
//! the irradiance E = flux / (photons x texel area) the eye pass reads.

pub mod adaptive;
pub mod coverage;
mod files;
mod hash;
pub mod inspect;
mod layout;
pub mod quadtree;
mod store;

pub use files::{indirect_path, merge_files, read_for};
pub use hash::SceneHash;
pub use layout::{Chart, Domain, Layout, Mapping, Patch, padded_size};
pub use store::{Header, PatchMeta, StoredPatch, read, write, write_patches};

use glam::Vec3A;
use std::sync::Arc;

/// Photons per batch: the unit of the light pass's work, random streams and shards, and of
/// a lightmap's record of the photon streams it holds.
pub const BATCH: u64 = 1 << 14;
/// Largest number of texels along one side of a grid patch (and of a quadtree's roots).
pub const MAX_GRID_SIDE: u32 = 2048;
/// Levels adaptive texels may go below the scene's fixed texel size.
pub const FINER: u32 = 3;
/// Bytes a texel takes in memory: quanta (3 x u64), count (u32), area (f32), irradiance (3 x f32).
pub const TEXEL_BYTES: usize = 3 * 8 + 4 + 4 + 3 * 4;
/// Bytes a quadtree node takes.
pub const NODE_BYTES: usize = 4;

/// A light pass's result: the layout of its texels and the flux they hold, which belong
/// together (fixed or adaptive texels, fresh from the light pass or read from a file).
#[derive(Clone, Debug)]
pub struct Lighting {
    /// Where the texels lie (shared with the scene's when the texels are the scene's own).
    pub layout: Arc<Layout>,
    /// The flux sums on `layout`'s texels.
    pub lightmap: Lightmap,
}

impl Lighting {
    /// The irradiance the eye pass reads.
    pub fn irradiance(&self) -> Irradiance {
        Irradiance::new(
            self.layout.clone(),
            self.lightmap.irradiance(&self.layout.areas),
        )
    }
}

/// Irradiance (W/m^2) of every texel of one layout: what the eye pass reads at diffuse hits.
#[derive(Clone, Debug)]
pub struct Irradiance {
    layout: Arc<Layout>,
    texels: Vec<Vec3A>,
    indirect: Option<Box<Irradiance>>,
    /// Per patch, what the smooth filter reads at its trees' corners (indirect parts only).
    corners: Vec<Option<quadtree::SmoothCorners>>,
}

impl Irradiance {
    /// `texels[i]` is the irradiance of `layout`'s texel `i`; panics if the counts differ.
    pub fn new(layout: Arc<Layout>, texels: Vec<Vec3A>) -> Self {
        assert_eq!(layout.texels(), texels.len(), "one value per texel");
        Irradiance {
            layout,
            texels,
            indirect: None,
            corners: Vec::new(),
        }
    }

    /// This irradiance with `indirect` (on a layout of the same patches) added at every point.
    pub fn with_indirect(self, mut indirect: Irradiance) -> Self {
        indirect.corners = (indirect.layout.patches.iter())
            .map(|p| {
                let tree = p.tree.as_ref()?;
                tree.smooth_corners(&indirect.texels[p.first..p.first + tree.leaves()])
            })
            .collect();
        Irradiance {
            indirect: Some(Box::new(indirect)),
            ..self
        }
    }

    /// The smooth (indirect light's) reading at (u, v) of `patch` (`local`: the triangle
    /// within a mesh patch): `Layout::smooth`, its trees' corners read from a table.
    #[inline]
    pub fn smooth(&self, patch: usize, local: u32, u: f32, v: f32) -> Vec3A {
        (self.layout).smooth(&self.texels, &self.corners, patch, local, (u, v))
    }

    /// The indirect part, if any.
    pub fn indirect(&self) -> Option<&Irradiance> {
        self.indirect.as_deref()
    }

    /// The texels' layout.
    pub fn layout(&self) -> &Layout {
        &self.layout
    }

    /// One value per texel.
    pub fn texels(&self) -> &[Vec3A] {
        &self.texels
    }
}

/// One lightmap: the flux sums of every texel of a scene's layout.
#[derive(Clone, Debug, PartialEq)]
pub struct Lightmap {
    /// Hash of the scene it belongs to (`Scene::hash`).
    pub scene_hash: u64,
    /// Watts per quantum, per channel: flux = quanta x quantum.
    pub quantum: [f64; 3],
    /// Photons shot (the estimator's N), over all merged runs.
    pub photons: u64,
    /// The photon streams it holds: (seed, first batch, end batch), sorted, non-overlapping.
    pub batches: Vec<(u64, u64, u64)>,
    /// Deposited flux per texel and channel, in quanta (summed over photons, not yet / N).
    pub quanta: Vec<[u64; 3]>,
    /// Photons deposited per texel.
    pub counts: Vec<u32>,
    /// Indirect light (a photon is stored at every diffuse vertex after its first), not
    /// caustic light (stored once, at its first diffuse vertex).
    pub indirect: bool,
}

impl Lightmap {
    /// An empty lightmap of `texels` texels.
    pub fn new(scene_hash: u64, quantum: [f64; 3], texels: usize) -> Self {
        Lightmap {
            scene_hash,
            quantum,
            photons: 0,
            batches: Vec::new(),
            quanta: vec![[0; 3]; texels],
            counts: vec![0; texels],
            indirect: false,
        }
    }

    /// Irradiance (W/m^2) of every texel: deposited flux / (photons x texel area).
    pub fn irradiance(&self, areas: &[f32]) -> Vec<Vec3A> {
        let n = self.photons.max(1) as f64;
        self.quanta
            .iter()
            .zip(areas)
            .map(|(q, &a)| {
                let e = |c: usize| (q[c] as f64 * self.quantum[c] / (n * a as f64)) as f32;
                Vec3A::new(e(0), e(1), e(2))
            })
            .collect()
    }

    /// Adds `other` (the same scene, other photons) into this one: flux and counts add exactly.
    pub fn merge(&mut self, other: &Lightmap) -> Result<(), String> {
        if other.scene_hash != self.scene_hash {
            return Err(format!(
                "lightmaps of different scenes (scene hash {:016x} vs {:016x})",
                self.scene_hash, other.scene_hash
            ));
        }
        if other.indirect != self.indirect {
            return Err("a caustic and an indirect lightmap".into());
        }
        if other.quantum != self.quantum || other.quanta.len() != self.quanta.len() {
            return Err("lightmaps with different layouts or flux quanta".into());
        }
        // all or nothing: nothing changes unless every sum fits
        let photons = self
            .photons
            .checked_add(other.photons)
            .ok_or("photon count overflows")?;
        let mut batches = self.batches.clone();
        batches.extend_from_slice(&other.batches);
        let batches = coalesce(batches)?;
        let quanta = self
            .quanta
            .iter()
            .zip(&other.quanta)
            .map(|(a, b)| {
                let mut sum = [0u64; 3];
                for c in 0..3 {
                    sum[c] = a[c].checked_add(b[c]).ok_or("flux sum overflows")?;
                }
                Ok(sum)
            })
            .collect::<Result<Vec<_>, String>>()?;
        (self.photons, self.batches, self.quanta) = (photons, batches, quanta);
        for (a, b) in self.counts.iter_mut().zip(&other.counts) {
            *a = a.saturating_add(*b);
        }
        Ok(())
    }
}

/// Sorts photon-stream ranges and joins adjacent ones; overlapping ranges (the same photons
/// twice) are an error.
pub fn coalesce(mut ranges: Vec<(u64, u64, u64)>) -> Result<Vec<(u64, u64, u64)>, String> {
    ranges.sort_unstable();
    let mut out: Vec<(u64, u64, u64)> = Vec::new();
    for r in ranges {
        match out.last_mut() {
            Some(last) if last.0 == r.0 && r.1 < last.2 => {
                return Err(format!(
                    "both lightmaps hold photon batches {}..{} of seed {}: they are not independent",
                    r.1,
                    r.2.min(last.2),
                    r.0
                ));
            }
            Some(last) if last.0 == r.0 && r.1 == last.2 => last.2 = r.2,
            _ => out.push(r),
        }
    }
    Ok(out)
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn a_merge_that_overflows_changes_nothing() {
        let mut a = Lightmap::new(7, [1.0; 3], 2);
        a.photons = u64::MAX - 1;
        a.batches = vec![(1, 0, 4)];
        a.quanta[0] = [5, 5, 5];
        let mut b = a.clone();
        b.batches = vec![(1, 4, 8)];
        let before = a.clone();
        assert!(a.merge(&b).unwrap_err().contains("overflows"));
        assert_eq!(a, before);
        b.photons = 1;
        b.quanta[1] = [u64::MAX, 0, 0];
        a.quanta[1] = [1, 0, 0];
        let before = a.clone();
        assert!(a.merge(&b).is_err());
        assert_eq!(a, before);
    }
}
