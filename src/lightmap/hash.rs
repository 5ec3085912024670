//! The scene hash: what a lightmap depends on, so a stored one is refused for another scene.
//! Shapes go in as the bits of their floats (distance fields, materials and lights as text).

use super::Layout;

/// FNV-1a's 64-bit offset basis: the sum of nothing.
pub(super) const FNV_OFFSET: u64 = 0xcbf2_9ce4_8422_2325;
/// FNV-1a's 64-bit prime.
pub(super) const FNV_PRIME: u64 = 0x0000_0100_0000_01b3;

/// FNV-1a's sum `sum` with `bytes` fed.
#[inline]
pub(super) fn fnv1a(sum: u64, bytes: &[u8]) -> u64 {
    bytes
        .iter()
        .fold(sum, |h, &b| (h ^ b as u64).wrapping_mul(FNV_PRIME))
}

/// FNV-1a over what a lightmap depends on: floats' bits and text.
pub struct SceneHash(u64);

impl std::fmt::Write for SceneHash {
    fn write_str(&mut self, s: &str) -> std::fmt::Result {
        self.0 = fnv1a(self.0, s.as_bytes());
        Ok(())
    }
}

impl SceneHash {
    /// The hash of nothing yet.
    pub fn new() -> Self {
        SceneHash(FNV_OFFSET)
    }

    /// Feeds the text of `item` (its `Debug` or `Display` form, as formatted).
    pub fn add(&mut self, item: std::fmt::Arguments) {
        let _ = std::fmt::Write::write_fmt(self, item);
    }

    /// Feeds the bits of `floats` (each f32's little-endian bytes).
    pub fn floats(&mut self, floats: &[f32]) {
        for f in floats {
            self.0 = fnv1a(self.0, &f.to_bits().to_le_bytes());
        }
    }

    /// Feeds `word`'s little-endian bytes.
    pub fn word(&mut self, word: u32) {
        self.0 = fnv1a(self.0, &word.to_le_bytes());
    }

    /// Feeds the patches' mappings of `layout` and returns the hash.
    pub fn of_layout(mut self, layout: &Layout) -> u64 {
        for p in &layout.patches {
            self.add(format_args!("{:?}", p.mapping));
        }
        self.0
    }
}

impl Default for SceneHash {
    fn default() -> Self {
        Self::new()
    }
}
