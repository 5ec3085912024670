//! Wavelengths, for scenes with dispersive glass. Spectral-to-RGB uses the CIE 1931 2-degree
//! matching functions (the multi-lobe Gaussian fit of Wyman, Sloan and Shirley, JCGT 2013) and
//! the XYZ-to-linear-sRGB matrix; each channel's response is clamped at zero and normalised to
//! integrate to one over 380-780 nm. RGB lights and albedos are upsampled as the same
//! responses: a value (r, g, b) is the spectrum r c_R + g c_G + b c_B. So an RGB quantity
//! carried at a wavelength sampled uniformly, weighted by `weights`, has the RGB value it had
//! without wavelengths: a scene of non-dispersive glass looks the same either way.

use glam::Vec3A;
use std::sync::OnceLock;

/// Shortest wavelength traced (nm).
pub const LAMBDA_MIN: f32 = 380.0;
/// Longest wavelength traced (nm).
pub const LAMBDA_MAX: f32 = 780.0;

fn lobe(l: f32, mu: f32, s1: f32, s2: f32) -> f32 {
    let s = if l < mu { s1 } else { s2 };
    (-0.5 * ((l - mu) / s).powi(2)).exp()
}

/// CIE 1931 (x, y, z) matching functions at wavelength `l` nm.
pub fn cie_xyz(l: f32) -> Vec3A {
    let x = 1.056 * lobe(l, 599.8, 37.9, 31.0) + 0.362 * lobe(l, 442.0, 16.0, 26.7)
        - 0.065 * lobe(l, 501.1, 20.4, 26.2);
    let y = 0.821 * lobe(l, 568.8, 46.9, 40.5) + 0.286 * lobe(l, 530.9, 16.3, 31.1);
    let z = 1.217 * lobe(l, 437.0, 11.8, 36.0) + 0.681 * lobe(l, 459.0, 26.0, 13.8);
    Vec3A::new(x, y, z)
}

/// Linear sRGB (D65) of CIE XYZ.
pub fn xyz_to_rgb(c: Vec3A) -> Vec3A {
    Vec3A::new(
        3.2406 * c.x - 1.5372 * c.y - 0.4986 * c.z,
        -0.9689 * c.x + 1.8758 * c.y + 0.0415 * c.z,
        0.0557 * c.x - 0.2040 * c.y + 1.0570 * c.z,
    )
}

/// The channel responses at 1 nm steps, each integrating to 1.
fn table() -> &'static [Vec3A] {
    static TABLE: OnceLock<Vec<Vec3A>> = OnceLock::new();
    TABLE.get_or_init(|| {
        let raw: Vec<Vec3A> = (0..=(LAMBDA_MAX - LAMBDA_MIN) as usize)
            .map(|i| xyz_to_rgb(cie_xyz(LAMBDA_MIN + i as f32)).max(Vec3A::ZERO))
            .collect();
        let sum = raw.iter().sum::<Vec3A>() - 0.5 * (raw[0] + raw[raw.len() - 1]); // trapezoid, 1 nm
        raw.iter().map(|v| *v / sum).collect()
    })
}

/// Per-channel weight of a wavelength drawn uniformly from [LAMBDA_MIN, LAMBDA_MAX]: the
/// channel responses over the uniform pdf, so the weights average to (1, 1, 1).
pub fn weights(lambda: f32) -> Vec3A {
    let t = table();
    let x = (lambda - LAMBDA_MIN).clamp(0.0, (t.len() - 1) as f32);
    let i = (x as usize).min(t.len() - 2);
    let f = x - i as f32;
    (t[i] * (1.0 - f) + t[i + 1] * f) * (LAMBDA_MAX - LAMBDA_MIN)
}

/// The wavelength (nm) for a uniform number `u` in [0, 1).
pub fn wavelength(u: f32) -> f32 {
    LAMBDA_MIN + u * (LAMBDA_MAX - LAMBDA_MIN)
}

/// The wavelength a path carries and its RGB weight, from a uniform number `u`: in a
/// `spectral` scene a wavelength and `weights`; otherwise none, and weight one.
#[inline]
pub fn sample(spectral: bool, u: f32) -> (Option<f32>, Vec3A) {
    if spectral {
        let l = wavelength(u);
        (Some(l), weights(l))
    } else {
        (None, Vec3A::ONE)
    }
}

/// Cauchy coefficients (A, B), with B in um^2, of a glass with index `n_d` at the helium d line
/// (587.56 nm) and Abbe number `v`.
pub fn cauchy_from_abbe(n_d: f32, v: f32) -> (f32, f32) {
    let um = |nm: f32| nm / 1000.0;
    let (d, f, c) = (um(587.56), um(486.13), um(656.27));
    let b = (n_d - 1.0) / (v * (1.0 / (f * f) - 1.0 / (c * c)));
    (n_d - b / (d * d), b)
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn weights_average_to_one_per_channel() {
        let n = 4000;
        let mean = (0..n)
            .map(|i| weights(wavelength((i as f32 + 0.5) / n as f32)))
            .sum::<Vec3A>()
            / n as f32;
        assert!((mean - Vec3A::ONE).abs().max_element() < 2e-3, "{mean}");
        // red light is long, blue short
        assert!(weights(650.0).x > weights(650.0).z && weights(450.0).z > weights(450.0).x);
    }

    #[test]
    fn abbe_number_round_trips() {
        let (a, b) = cauchy_from_abbe(1.5168, 64.17); // BK7
        let n = |nm: f32| a + b / (nm / 1000.0).powi(2);
        assert!((n(587.56) - 1.5168).abs() < 1e-5);
        assert!(((n(587.56) - 1.0) / (n(486.13) - n(656.27)) - 64.17).abs() < 1e-2);
    }
}
