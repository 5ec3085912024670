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
    snell(cos_i, eta).map_or(1.0, |cos_t| reflectance(cos_i, cos_t, eta))
}

/// Snell refraction of unit direction `d` through a surface with unit normal `n` facing the
/// incident side (`d . n < 0`), `eta` = n_transmitted / n_incident. None under total internal
/// reflection.
#[inline]
pub fn refract(d: Vec3A, n: Vec3A, eta: f32) -> Option<Vec3A> {
    let cos_i = -d.dot(n);
    snell(cos_i, eta).map(|cos_t| refracted(d, n, eta, cos_i, cos_t))
}

/// Light along unit `d` meeting a dielectric interface of unit normal `n` (facing `d`'s side)
/// and relative index `eta`: its Fresnel reflectance and its refracted direction, with Snell's
/// law worked out once for both (the same floats `fresnel_dielectric` at `(-d.n).max(0)` and
/// `refract` give one by one).
#[derive(Clone, Copy, Debug)]
pub struct Interface {
    d: Vec3A,
    n: Vec3A,
    eta: f32,
    /// `-d.n`, as `refract` takes it.
    cos_i: f32,
    /// `cos_i` in [0, 1], as `fresnel_dielectric` takes it.
    cos_clamped: f32,
    /// Snell's cosine of the refracted angle at `cos_clamped`; None under total internal
    /// reflection.
    cos_t: Option<f32>,
}

impl Interface {
    /// Light along `d` at normal `n`, index ratio `eta` (n_transmitted / n_incident).
    #[inline]
    pub fn new(d: Vec3A, n: Vec3A, eta: f32) -> Self {
        let cos_i = -d.dot(n);
        let cos_clamped = cos_i.max(0.0).clamp(0.0, 1.0);
        Interface {
            d,
            n,
            eta,
            cos_i,
            cos_clamped,
            cos_t: snell(cos_clamped, eta),
        }
    }

    /// The Fresnel reflectance (1 under total internal reflection).
    #[inline]
    pub fn fresnel(&self) -> f32 {
        (self.cos_t).map_or(1.0, |cos_t| reflectance(self.cos_clamped, cos_t, self.eta))
    }

    /// The refracted unit direction; None under total internal reflection.
    #[inline]
    pub fn refracted(&self) -> Option<Vec3A> {
        // Snell's cosine at the unclamped cosine, where clamping changed it
        let cos_t = match self.cos_i == self.cos_clamped {
            true => self.cos_t,
            false => snell(self.cos_i, self.eta),
        };
        cos_t.map(|cos_t| refracted(self.d, self.n, self.eta, self.cos_i, cos_t))
    }
}

/// Snell's law: the cosine of the refracted angle at incident cosine `cos_i` and index ratio
/// `eta`; None under total internal reflection.
#[inline]
fn snell(cos_i: f32, eta: f32) -> Option<f32> {
    let sin2_t = (1.0 - cos_i * cos_i) / (eta * eta);
    if sin2_t >= 1.0 {
        return None;
    }
    Some((1.0 - sin2_t).sqrt())
}

/// The unpolarised Fresnel reflectance at incident and refracted cosines `cos_i`, `cos_t`.
#[inline]
fn reflectance(cos_i: f32, cos_t: f32, eta: f32) -> f32 {
    let rs = (cos_i - eta * cos_t) / (cos_i + eta * cos_t);
    let rp = (eta * cos_i - cos_t) / (eta * cos_i + cos_t);
    0.5 * (rs * rs + rp * rp)
}

/// The refracted unit direction of `d` at normal `n`, from Snell's cosines.
#[inline]
fn refracted(d: Vec3A, n: Vec3A, eta: f32, cos_i: f32, cos_t: f32) -> Vec3A {
    (d / eta + (cos_i / eta - cos_t) * n).normalize()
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
