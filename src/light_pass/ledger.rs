//! Where a light pass's flux went, booked exactly in integer quanta.

/// `x` quanta rounded to the nearest count, halves up, as `x.round()` gives them (0 for
/// negative or NaN amounts, saturating above): without the call to libm's `round` that the
/// baseline x86-64 target makes, which the photon and beam loops pay several times a step.
#[inline]
pub(super) fn quanta(x: f64) -> u64 {
    // every f64 from 2^52 on is an integer; below it the fraction is exact
    if x.is_nan() || x <= 0.0 {
        return 0;
    }
    if x >= (1u64 << 52) as f64 {
        return x as u64;
    }
    // in (0, 2^52) the signed conversions are exact, a single instruction each way (the
    // unsigned ones take a dozen on x86-64, and `as` adds its saturation checks)
    // SAFETY: x is finite and in (0, 2^52), so its integer part fits an i64
    let t: i64 = unsafe { x.to_int_unchecked() };
    (t + (x - t as f64 >= 0.5) as i64) as u64
}

/// Where the emitted flux went, in quanta per channel: emitted + roulette_gained equals
/// deposited + absorbed + diffuse_absorbed + escaped + dropped + capped + pruned +
/// roulette_lost, exactly. `stored` (indirect photons) is flux that passed a diffuse vertex where it was
/// stored and went on: not a sink, so not in the balance.
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq)]
pub struct Ledger {
    /// Flux leaving the lights toward specular objects.
    pub emitted: [u128; 3],
    /// Deposited into lightmap texels.
    pub deposited: [u128; 3],
    /// Absorbed by mirrors, glass (Beer–Lambert) and emitter surfaces.
    pub absorbed: [u128; 3],
    /// Absorbed by diffuse surfaces (1 - albedo of what reached them, and what a shading
    /// normal sends below the geometric surface; indirect photons).
    pub diffuse_absorbed: [u128; 3],
    /// Stored at diffuse vertices after the first and carried on (indirect photons).
    pub stored: [u128; 3],
    /// Left the scene, or landed on a plane outside its lightmap region.
    pub escaped: [u128; 3],
    /// Reached a diffuse surface without a specular bounce (the eye pass's light).
    pub dropped: [u128; 3],
    /// Still travelling at the depth cap.
    pub capped: [u128; 3],
    /// Wavefront branches that fell below the contribution threshold (`render.threshold`).
    pub pruned: [u128; 3],
    /// Removed by Russian roulette.
    pub roulette_lost: [u128; 3],
    /// Added by Russian roulette (the survivors' boost).
    pub roulette_gained: [u128; 3],
    /// What the caustic wavefronts traced (counts, not flux).
    pub wavefront: super::WavefrontStats,
    /// Rays the photons cast, one a step of a path (a count, not flux).
    pub rays: u64,
}

impl Ledger {
    /// Both ledgers' columns added.
    pub(super) fn add(mut self, o: Ledger) -> Ledger {
        for c in 0..3 {
            self.emitted[c] += o.emitted[c];
            self.deposited[c] += o.deposited[c];
            self.absorbed[c] += o.absorbed[c];
            self.diffuse_absorbed[c] += o.diffuse_absorbed[c];
            self.stored[c] += o.stored[c];
            self.escaped[c] += o.escaped[c];
            self.dropped[c] += o.dropped[c];
            self.capped[c] += o.capped[c];
            self.pruned[c] += o.pruned[c];
            self.roulette_lost[c] += o.roulette_lost[c];
            self.roulette_gained[c] += o.roulette_gained[c];
        }
        self.wavefront = self.wavefront.add(o.wavefront);
        self.rays += o.rays;
        self
    }

    /// Books `n` quanta into one of the ledger's columns.
    pub(super) fn book(column: &mut [u128; 3], n: [u64; 3]) {
        for c in 0..3 {
            column[c] += n[c] as u128;
        }
    }

    /// (in, out) totals over all channels: emitted + gained, and everything that left.
    pub fn totals(&self) -> (u128, u128) {
        let s = |a: &[u128; 3]| a.iter().sum::<u128>();
        let outflow = s(&self.deposited)
            + s(&self.absorbed)
            + s(&self.diffuse_absorbed)
            + s(&self.escaped)
            + s(&self.dropped)
            + s(&self.capped)
            + s(&self.pruned)
            + s(&self.roulette_lost);
        (s(&self.emitted) + s(&self.roulette_gained), outflow)
    }

    /// The main columns in watts (mean over RGB) for a lightmap of `photons` photons with flux
    /// quantum `quantum`.
    pub fn watts(&self, quantum: [f64; 3], photons: u64) -> Watts {
        let w = |a: &[u128; 3]| {
            (0..3).map(|c| a[c] as f64 * quantum[c]).sum::<f64>() / 3.0 / photons.max(1) as f64
        };
        Watts {
            emitted: w(&self.emitted),
            deposited: w(&self.deposited),
            absorbed: w(&self.absorbed),
            escaped: w(&self.escaped),
            dropped: w(&self.dropped),
            diffuse_absorbed: w(&self.diffuse_absorbed),
            stored: w(&self.stored),
            pruned: w(&self.pruned),
        }
    }
}

/// A ledger's main columns in watts, mean over RGB.
#[derive(Clone, Copy, Debug)]
pub struct Watts {
    /// Left the lights (toward specular objects, for caustic photons).
    pub emitted: f64,
    /// Stored in the lightmap.
    pub deposited: f64,
    /// Absorbed on the way.
    pub absorbed: f64,
    /// Left the scene.
    pub escaped: f64,
    /// Reached a diffuse surface directly (the eye pass's light).
    pub dropped: f64,
    /// Absorbed by diffuse surfaces (indirect photons).
    pub diffuse_absorbed: f64,
    /// Stored on the way and carried on (indirect photons).
    pub stored: f64,
    /// Wavefront branches below the contribution threshold.
    pub pruned: f64,
}

#[cfg(test)]
mod tests {
    use super::quanta;

    #[test]
    fn quanta_round_as_f64_round_does() {
        let two52 = (1u64 << 52) as f64;
        let cases = [
            0.0,
            -0.0,
            -0.7,
            0.3,
            0.49999999999999994,
            0.5,
            1.5,
            2.5,
            1e6 + 0.5,
            two52 - 0.5,
            two52 - 1.5,
            two52,
            two52 + 2.0,
            1e18,
            1e30,
            f64::INFINITY,
            f64::NAN,
        ];
        for x in cases {
            assert_eq!(quanta(x), x.round().max(0.0) as u64, "{x}");
        }
        // and a sweep of halves and near-halves
        for i in 0..100_000u64 {
            let x = i as f64 * 0.25 + (i % 7) as f64 * 1e-17;
            assert_eq!(quanta(x), x.round() as u64, "{x}");
        }
    }
}
