//! The texel sums a light pass adds its photons into: a batch's landings sorted by stripe of
//! texels and added stripe by stripe, each stripe under its own lock, so the photon loop makes
//! no atomic adds and no two threads write one stripe at once. Integer sums: the order of the
//! adds cannot change them.

use super::{BATCH, LightPassOptions};
use crate::lightmap::Lightmap;
use std::sync::Mutex;
use std::sync::atomic::{AtomicU32, AtomicU64, Ordering};

/// Texels are split into at most 2^STRIPE_BITS stripes of consecutive indices.
const STRIPE_BITS: u32 = 8;

/// A batch's landings (texel, quanta), sorted by stripe, and where each stripe begins.
pub(super) struct Landings {
    landings: Vec<(usize, [u64; 3])>,
    /// `starts[s]..starts[s + 1]` are stripe `s`'s landings.
    starts: Vec<usize>,
}

/// Texel sums the photons of many threads add into.
pub(super) struct Texels {
    quanta: Vec<AtomicU64>,
    counts: Vec<AtomicU32>,
    /// Texel indices of a stripe share the bits above these.
    stripe_shift: u32,
    /// A lock per stripe: held while a batch adds its landings there.
    stripes: Vec<Mutex<()>>,
}

/// `n` zeros as `A`s (atomics of the integer `T`), from zeroed memory: the system hands out
/// untouched pages, so a run pays only for the texels its light reaches, not for the whole
/// lightmap.
///
/// # Safety
/// `A` must have the bit validity of `T` (its size and alignment are checked).
unsafe fn zeroed<T: Copy + Default, A>(n: usize) -> Vec<A> {
    const { assert!(size_of::<A>() == size_of::<T>() && align_of::<A>() == align_of::<T>()) };
    let mut v = std::mem::ManuallyDrop::new(vec![T::default(); n]);
    // SAFETY: A has T's size and alignment (checked) and, by the caller, its bit validity
    unsafe { Vec::from_raw_parts(v.as_mut_ptr().cast(), v.len(), v.capacity()) }
}

impl Texels {
    /// `texels` empty sums.
    pub(super) fn new(texels: usize) -> Self {
        let shift = (usize::BITS - texels.leading_zeros()).saturating_sub(STRIPE_BITS);
        Texels {
            // SAFETY: AtomicU64 and AtomicU32 have the bit validity of u64 and u32
            quanta: unsafe { zeroed::<u64, AtomicU64>(texels * 3) },
            counts: unsafe { zeroed::<u32, AtomicU32>(texels) },
            stripe_shift: shift,
            stripes: (0..(texels >> shift) + 1).map(|_| Mutex::new(())).collect(),
        }
    }

    /// Adds quanta that no photon carried (a wavefront's) to texel `t`.
    #[inline]
    pub(super) fn deposit(&self, t: usize, n: [u64; 3]) {
        for (sum, q) in self.quanta[3 * t..3 * t + 3].iter().zip(n) {
            sum.fetch_add(q, Ordering::Relaxed);
        }
    }

    /// The lightmap of the photons of `batches`.
    pub(super) fn into_lightmap(
        self,
        scene_hash: u64,
        quantum: [f64; 3],
        opts: &LightPassOptions,
        batches: std::ops::Range<u64>,
    ) -> Lightmap {
        let mut lightmap = Lightmap::new(scene_hash, quantum, 0);
        lightmap.photons = batches
            .clone()
            .map(|b| ((b + 1) * BATCH).min(opts.photons) - b * BATCH)
            .sum();
        if !batches.is_empty() {
            lightmap.batches = vec![(opts.seed, batches.start, batches.end)];
        }
        // the sums become the lightmap's in place (texels no photon reached stay untouched)
        const { assert!(align_of::<AtomicU64>() == align_of::<[u64; 3]>()) };
        let mut quanta = std::mem::ManuallyDrop::new(self.quanta);
        assert!(quanta.len() == quanta.capacity() && quanta.len().is_multiple_of(3));
        // SAFETY: the threads are done; AtomicU64 has u64's layout, and the allocation of
        // 3n u64s is that of n [u64; 3] (same size and alignment)
        lightmap.quanta = unsafe {
            Vec::from_raw_parts(
                quanta.as_mut_ptr().cast(),
                quanta.len() / 3,
                quanta.len() / 3,
            )
        };
        let mut counts = std::mem::ManuallyDrop::new(self.counts);
        // SAFETY: the threads are done; AtomicU32 has u32's size, alignment and bit validity
        lightmap.counts = unsafe {
            Vec::from_raw_parts(counts.as_mut_ptr().cast(), counts.len(), counts.capacity())
        };
        lightmap
    }

    /// Stripes the texels are split into.
    fn stripes(&self) -> usize {
        self.stripes.len()
    }

    /// `landings` sorted by stripe (a counting sort: the order within a stripe is kept).
    pub(super) fn sorted(&self, landings: Vec<(usize, [u64; 3])>) -> Landings {
        let mut starts = vec![0; self.stripes() + 1];
        for &(t, _) in &landings {
            starts[(t >> self.stripe_shift) + 1] += 1;
        }
        for s in 1..starts.len() {
            starts[s] += starts[s - 1];
        }
        let mut next = starts.clone();
        let mut sorted = vec![(0, [0; 3]); landings.len()];
        for l in landings {
            let at = &mut next[l.0 >> self.stripe_shift];
            sorted[*at] = l;
            *at += 1;
        }
        Landings {
            landings: sorted,
            starts,
        }
    }

    /// Adds `batch`'s landings, stripe by stripe, each under its stripe's lock (the
    /// wavefronts' `deposit`s must not run meanwhile: they add without it).
    pub(super) fn add(&self, batch: &Landings) {
        for (s, lock) in self.stripes.iter().enumerate() {
            let mine = &batch.landings[batch.starts[s]..batch.starts[s + 1]];
            if mine.is_empty() {
                continue;
            }
            // a poisoned lock guards nothing that a panic could have left half-written
            let _held = lock.lock().unwrap_or_else(|e| e.into_inner());
            for &(t, n) in mine {
                // only the holder of the stripe's lock writes it: plain loads and stores
                for (sum, q) in self.quanta[3 * t..3 * t + 3].iter().zip(n) {
                    sum.store(
                        sum.load(Ordering::Relaxed).wrapping_add(q),
                        Ordering::Relaxed,
                    );
                }
                let count = &self.counts[t];
                count.store(
                    count.load(Ordering::Relaxed).wrapping_add(1),
                    Ordering::Relaxed,
                );
            }
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::sampling::stream;
    use rand::RngExt;

    #[test]
    fn sorted_landings_add_every_quantum_to_its_texel() {
        let n = 100_000;
        let texels = Texels::new(n);
        assert!(texels.stripes() > 100, "{} stripes", texels.stripes());
        let mut rng = stream(5, 0);
        let mut expected = vec![([0u64; 3], 0u32); n];
        let batches: Vec<Landings> = (0..3)
            .map(|_| {
                // most landings in a few hot texels, as under a caustic, the rest anywhere
                let landings: Vec<(usize, [u64; 3])> = (0..20_000)
                    .map(|_| {
                        let t = match rng.random::<f32>() < 0.5 {
                            true => 4096 + rng.random_range(0..8),
                            false => rng.random_range(0..n),
                        };
                        (t, [rng.random_range(0..1 << 40), 1, rng.random_range(0..9)])
                    })
                    .collect();
                for &(t, q) in &landings {
                    (0..3).for_each(|c| expected[t].0[c] += q[c]);
                    expected[t].1 += 1;
                }
                let sorted = texels.sorted(landings.clone());
                // each stripe holds its own texels, in the order they landed
                for s in 0..texels.stripes() {
                    let mine = &sorted.landings[sorted.starts[s]..sorted.starts[s + 1]];
                    assert!(mine.iter().all(|l| l.0 >> texels.stripe_shift == s));
                    let kept: Vec<_> = (landings.iter())
                        .filter(|l| l.0 >> texels.stripe_shift == s)
                        .collect();
                    assert!(kept.iter().zip(mine).all(|(a, b)| **a == *b));
                }
                sorted
            })
            .collect();
        // from two threads at once, as the photon loop's batches add them
        rayon::join(|| texels.add(&batches[0]), || texels.add(&batches[1]));
        texels.add(&batches[2]);
        for (t, (q, count)) in expected.iter().enumerate() {
            let sums: Vec<u64> = (0..3)
                .map(|c| texels.quanta[3 * t + c].load(Ordering::Relaxed))
                .collect();
            assert_eq!(
                (sums.as_slice(), texels.counts[t].load(Ordering::Relaxed)),
                (&q[..], *count)
            );
        }
    }
}
