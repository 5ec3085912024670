//! The text records a lightmap file carries: one for the file (scene hash, photons, streams,
//! flux quantum, texel size, version, checksum) and one per patch layer (surface, mapping,
//! adaptive tree). One attribute each, its lines in a fixed order, so the same photons give the
//! same bytes (exr keeps other attributes in a hash map, written in no fixed order). The
//! checksum covers every record and every texel value, so an edited or damaged file is refused.

use super::PatchMeta;
use crate::lightmap::Lightmap;
use crate::lightmap::hash::{FNV_OFFSET, FNV_PRIME, fnv1a};
use glam::Vec3A;

/// Name of the file record's attribute.
pub const FILE_RECORD: &str = "arvo";
/// Name of a patch record's attribute.
pub const PATCH_RECORD: &str = "arvo.patch";

/// `FNV_PRIME` to the power `n` (mod 2^64): what `n` zero bytes multiply the sum by.
const fn fnv_prime_power(n: u32) -> u64 {
    let mut p = 1u64;
    let mut i = 0;
    while i < n {
        p = p.wrapping_mul(FNV_PRIME);
        i += 1;
    }
    p
}

/// FNV-1a, 64 bits, over everything a lightmap file says.
pub struct Checksum(u64);

impl Checksum {
    /// The checksum of nothing yet.
    pub fn new() -> Self {
        Checksum(FNV_OFFSET)
    }

    /// Feeds `bytes`.
    pub fn add(&mut self, bytes: &[u8]) {
        self.0 = fnv1a(self.0, bytes);
    }

    /// Feeds the little-endian bytes of `x` (`N` of them): where they are all zero, as one
    /// product (a zero byte only multiplies), the same sum at a fraction of the work on the
    /// texels no light reached.
    #[inline]
    fn add_word<const N: usize>(&mut self, x: u64) {
        const { assert!(N <= 8) };
        if x == 0 {
            self.0 = self.0.wrapping_mul(const { fnv_prime_power(N as u32) });
        } else {
            self.add(&x.to_le_bytes()[..N]);
        }
    }

    /// Feeds one patch: its record and its texels' sums, counts, areas and irradiance.
    pub fn add_patch(
        &mut self,
        record: &str,
        quanta: &[[u64; 3]],
        counts: &[u32],
        areas: &[f32],
        irradiance: &[Vec3A],
    ) {
        self.add(record.as_bytes());
        for q in quanta {
            for &c in q {
                self.add_word::<8>(c);
            }
        }
        for &c in counts {
            self.add_word::<4>(c as u64);
        }
        for a in areas {
            self.add_word::<4>(a.to_bits() as u64);
        }
        for e in irradiance {
            for v in e.to_array() {
                self.add_word::<4>(v.to_bits() as u64);
            }
        }
    }

    /// The checksum as 16 hex digits.
    pub fn hex(&self) -> String {
        format!("{:016x}", self.0)
    }
}

/// The file record without its checksum line.
pub fn file_record(lightmap: &Lightmap, texel_size: f32) -> String {
    let batches: Vec<String> = lightmap
        .batches
        .iter()
        .map(|(s, a, b)| format!("{s}:{a}-{b}"))
        .collect();
    let quantum: Vec<String> = lightmap
        .quantum
        .iter()
        .map(|q| format!("{:016x}", q.to_bits()))
        .collect();
    // caustic lightmaps keep the record they always had; indirect ones say so
    let kind = if lightmap.indirect {
        "kind=indirect\n"
    } else {
        ""
    };
    format!(
        "version={}\nscene_hash={:016x}\nphotons={}\nphoton_batches={}\nquantum={}\ntexel_size={:08x}\n{kind}",
        env!("CARGO_PKG_VERSION"),
        lightmap.scene_hash,
        lightmap.photons,
        batches.join(","),
        quantum.join(","),
        texel_size.to_bits()
    )
}

/// The record of patch `i`.
pub fn patch_record(i: usize, p: &PatchMeta) -> String {
    let mut r = format!("patch={i}\nsurface={}\nmapping={}\n", p.surface, p.mapping);
    if let Some(t) = &p.tree {
        r += &format!("tree_roots={}x{}\ntree={}\n", t.w, t.h, t.to_hex());
    }
    r
}

/// A record's value of `key`, if it has one.
pub fn field<'a>(record: &'a str, key: &str) -> Option<&'a str> {
    record
        .lines()
        .find_map(|l| l.split_once('=').filter(|(k, _)| *k == key).map(|(_, v)| v))
}

/// `record` without its checksum line, and the checksum it states.
pub fn split_checksum(record: &str) -> (String, Option<&str>) {
    let body: String = record
        .lines()
        .filter(|l| !l.starts_with("checksum="))
        .map(|l| format!("{l}\n"))
        .collect();
    (body, field(record, "checksum"))
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn words_hash_as_their_bytes_do() {
        let words = [0u64, 7, 0, u64::MAX, 0, 1 << 40, 0, 0, 0xdead_beef];
        let (mut by_word, mut by_byte) = (Checksum::new(), Checksum::new());
        for &w in &words {
            by_word.add_word::<8>(w);
            by_byte.add(&w.to_le_bytes());
            let w4 = w as u32 as u64;
            by_word.add_word::<4>(w4);
            by_byte.add(&w4.to_le_bytes()[..4]);
        }
        assert_eq!(by_word.hex(), by_byte.hex());
        assert_ne!(by_word.hex(), Checksum::new().hex());
    }
}
