//! Fresnel, Snell, reflection and Beer–Lambert: the optics both passes share.

use glam::Vec3A;

/// Mirror reflection of direction `d` about unit normal `n` (either side).
#[inline]
pub fn reflect(d: Vec3A, n: Vec3A) -> Vec3A {
    d - 2.0 * d.dot(n) * n
}

/// Exact unpolarised Fresnel reflectance of a smooth dielectric interface.
/// `cos_i` is the cosine of the incident angle (>= 0) and `eta` = n_transmitted / n_incident.
/// Returns 1 under total internal reflection.
#[inline]
pub fn fresnel_dielectric(cos_i: f32, eta: f32) -> f32 {
    let cos_i = cos_i.clamp(0.0, 1.0);
    let sin2_t = (1.0 - cos_i * cos_i) / (eta * eta);
    if sin2_t >= 1.0 {
        return 1.0;
    }
    let cos_t = (1.0 - sin2_t).sqrt();
    let rs = (cos_i - eta * cos_t) / (cos_i + eta * cos_t);
    let rp = (eta * cos_i - cos_t) / (eta * cos_i + cos_t);
    0.5 * (rs * rs + rp * rp)
}

/// Snell refraction of unit direction `d` through a surface with unit normal `n` facing the
/// incident side (`d . n < 0`), `eta` = n_transmitted / n_incident. None under total internal
/// reflection.
#[inline]
pub fn refract(d: Vec3A, n: Vec3A, eta: f32) -> Option<Vec3A> {
    let cos_i = -d.dot(n);
    let sin2_t = (1.0 - cos_i * cos_i) / (eta * eta);
    if sin2_t >= 1.0 {
        return None;
    }
    let cos_t = (1.0 - sin2_t).sqrt();
    Some((d / eta + (cos_i / eta - cos_t) * n).normalize())
}

/// Beer–Lambert transmittance over `distance` metres with `absorption` per metre (per channel).
#[inline]
pub fn beer_lambert(absorption: Vec3A, distance: f32) -> Vec3A {
    if absorption == Vec3A::ZERO {
        Vec3A::ONE
    } else {
        (-absorption * distance).exp()
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn snell_law_holds() {
        let n = Vec3A::Y;
        let theta_i = 0.6f32;
        let d = Vec3A::new(theta_i.sin(), -theta_i.cos(), 0.0);
        let t = refract(d, n, 1.5).unwrap();
        let sin_t = t.x;
        assert!((theta_i.sin() - 1.5 * sin_t).abs() < 1e-6);
        assert!(t.y < 0.0 && (t.length() - 1.0).abs() < 1e-6);
    }

    #[test]
    fn fresnel_is_bounded_and_grows_with_the_angle() {
        for eta in [1.0 / 1.7, 1.0 / 1.33, 1.0, 1.33, 2.4] {
            let mut last = fresnel_dielectric(1.0, eta);
            for k in 1..=1000 {
                let c = 1.0 - k as f32 / 1000.0;
                let f = fresnel_dielectric(c, eta);
                assert!((0.0..=1.0).contains(&f), "eta {eta} cos {c}: {f}");
                assert!(f >= last - 1e-6, "eta {eta}: reflectance falls at cos {c}");
                last = f;
            }
            assert!((fresnel_dielectric(0.0, eta) - 1.0).abs() < 1e-6);
        }
        assert!(fresnel_dielectric(0.7, 1.0) < 1e-12);
    }

    #[test]
    fn beer_lambert_is_the_known_transmittance() {
        // T = exp(-a d): a = ln 2 per metre halves the light every metre, exactly; the f32
        // exponential is within a few ulps (a relative 1e-6 allows 8)
        let a = Vec3A::new(std::f32::consts::LN_2, 1.0, 2.0);
        for d in [0.0f32, 0.25, 1.0, 3.0] {
            let t = beer_lambert(a, d);
            let want = Vec3A::new(0.5f32.powf(d), (-d).exp(), (-2.0 * d).exp());
            assert!(
                ((t - want) / want).abs().max_element() < 1e-6,
                "d {d}: {t} vs {want}"
            );
        }
        // and it multiplies over segments, and a clear medium passes everything
        let whole = beer_lambert(a, 0.3);
        let parts = beer_lambert(a, 0.1) * beer_lambert(a, 0.2);
        assert!((whole - parts).abs().max_element() < 1e-6);
        assert_eq!(beer_lambert(Vec3A::ZERO, 10.0), Vec3A::ONE);
    }
}
