//! Image error metrics, optionally restricted to a mask.

use crate::image_io::Image;
use serde::Serialize;

/// How far image A is from reference B.
#[derive(Clone, Copy, Debug, Serialize, PartialEq)]
pub struct Metrics {
    /// Root mean squared error over pixels and channels (radiance units).
    pub rmse: f64,
    /// Relative MSE: mean over pixels and channels of (a - b)^2 / (b^2 + eps), with
    /// eps = 0.01 x (mean of b)^2: the usual "+ 0.01" for an image of mean 1, made
    /// scale-free, so near-black reference pixels do not dominate.
    pub relmse: f64,
    /// Mean of A over mean of B (1 when energy and units agree).
    pub mean_ratio: f64,
    /// Number of pixels compared.
    pub pixels: usize,
}

/// Metrics of `a` against reference `b` over the pixels where `mask` is true (all if None).
/// Images must have the same size (checked by the caller); non-finite pixels of A count as
/// infinitely wrong.
pub fn compare(a: &Image, b: &Image, mask: Option<&[bool]>) -> Metrics {
    let keep = |i: usize| mask.is_none_or(|m| m[i]);
    let idx: Vec<usize> = (0..a.pixels.len()).filter(|&i| keep(i)).collect();
    let n = idx.len().max(1) as f64;
    let mean = |img: &Image| {
        idx.iter()
            .map(|&i| {
                img.pixels[i]
                    .to_array()
                    .iter()
                    .map(|&v| v as f64)
                    .sum::<f64>()
                    / 3.0
            })
            .sum::<f64>()
            / n
    };
    let (ma, mb) = (mean(a), mean(b));
    let eps = (0.01 * mb * mb).max(f64::MIN_POSITIVE);
    let (mut se, mut rel) = (0.0, 0.0);
    for &i in &idx {
        for c in 0..3 {
            let (x, y) = (a.pixels[i][c] as f64, b.pixels[i][c] as f64);
            let d2 = if x.is_finite() {
                (x - y).powi(2)
            } else {
                f64::INFINITY
            };
            se += d2;
            rel += d2 / (y * y + eps);
        }
    }
    Metrics {
        rmse: (se / (3.0 * n)).sqrt(),
        relmse: rel / (3.0 * n),
        mean_ratio: if mb > 0.0 { ma / mb } else { f64::NAN },
        pixels: idx.len(),
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use glam::Vec3A;

    #[test]
    fn known_values() {
        let mut a = Image::new(2, 1);
        let mut b = Image::new(2, 1);
        a.pixels = vec![Vec3A::splat(2.0), Vec3A::splat(1.0)];
        b.pixels = vec![Vec3A::splat(1.0), Vec3A::splat(1.0)];
        let m = compare(&a, &b, None);
        assert!((m.rmse - 0.5f64.sqrt()).abs() < 1e-12);
        assert!((m.mean_ratio - 1.5).abs() < 1e-12);
        let masked = compare(&a, &b, Some(&[false, true]));
        assert_eq!(
            (masked.rmse, masked.mean_ratio, masked.pixels),
            (0.0, 1.0, 1)
        );
        assert!((m.relmse - 0.5 / 1.01).abs() < 1e-9);
    }
}
