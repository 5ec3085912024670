//! Ray differentials (Igehy 1999): how a camera ray's position and direction change with its
//! film position, carried through mirror reflections and refractions to first order, so the
//! eye pass knows the footprint of a film cell on a diffuse surface seen in a mirror or
//! through glass.

use crate::scene::FilmRays;
use glam::Vec3A;

/// Derivatives of a ray's origin (`dp`) and unit direction (`dd`) with respect to film x and
/// y (per pixel).
#[derive(Clone, Copy, Debug)]
pub struct Differential {
    /// d origin / d x, d origin / d y (m per pixel).
    pub dp: [Vec3A; 2],
    /// d direction / d x, d direction / d y (per pixel).
    pub dd: [Vec3A; 2],
}

impl Differential {
    /// The camera ray through film point (x, y) of `rays` (one lens point: the origin is fixed).
    pub fn camera(rays: &FilmRays, x: f32, y: f32) -> Differential {
        let d = rays.at(x as f64, y as f64).as_vec3a();
        let len = d.length();
        let unit = d / len;
        // d (d / |d|) = (a - (unit . a) unit) / |d| for a change a of d
        let along = |a: Vec3A| (a - unit.dot(a) * unit) / len;
        Differential {
            dp: [Vec3A::ZERO; 2],
            dd: [along(rays.dx.as_vec3a()), along(rays.dy.as_vec3a())],
        }
    }

    /// The solid angle (sr) the ray's direction sweeps per film pixel^2, to first order.
    pub fn spread(&self) -> f32 {
        self.dd[0].cross(self.dd[1]).length()
    }

    /// The differentials at the ray's hit, `t` along unit direction `d`, on a surface of unit
    /// normal `n` there: the origin moves within the surface's tangent plane.
    pub fn transfer(&self, d: Vec3A, t: f32, n: Vec3A) -> Differential {
        let dn = d.dot(n);
        let dp = std::array::from_fn(|k| {
            let moved = self.dp[k] + t * self.dd[k];
            moved - (moved.dot(n) / dn) * d
        });
        Differential { dp, dd: self.dd }
    }

    /// After mirror reflection of unit direction `d` about unit normal `n`, which changes by
    /// `dn[k]` along the film axes (both at the hit: call `transfer` first).
    pub fn reflect(&self, d: Vec3A, n: Vec3A, dn: [Vec3A; 2]) -> Differential {
        let dd = std::array::from_fn(|k| {
            let d_dn = self.dd[k].dot(n) + d.dot(dn[k]);
            self.dd[k] - 2.0 * (d.dot(n) * dn[k] + d_dn * n)
        });
        Differential { dp: self.dp, dd }
    }

    /// After refraction of unit direction `d` into unit direction `t` through unit normal `n`
    /// (facing `d`'s side), `eta` = n_transmitted / n_incident, `dn` as for `reflect`.
    pub fn refract(&self, d: Vec3A, t: Vec3A, n: Vec3A, eta: f32, dn: [Vec3A; 2]) -> Differential {
        // Igehy's form: t = mu_ratio d - mu n with mu_ratio = n_i / n_t
        let ratio = 1.0 / eta;
        let (dn_i, tn) = (d.dot(n), t.dot(n));
        let mu = ratio * dn_i - tn;
        let dd = std::array::from_fn(|k| {
            let d_dn = self.dd[k].dot(n) + d.dot(dn[k]);
            let d_mu = (ratio - ratio * ratio * dn_i / tn) * d_dn;
            ratio * self.dd[k] - (mu * dn[k] + d_mu * n)
        });
        Differential { dp: self.dp, dd }
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::optics::{reflect, refract};

    /// Where a ray from `o` along `d` (normalised) meets the plane y = 0, and the direction
    /// `bend` turns it into there.
    fn chain(o: Vec3A, d: Vec3A, bend: impl Fn(Vec3A) -> Vec3A) -> (Vec3A, Vec3A) {
        let d = d.normalize();
        let t = -o.y / d.y;
        let p = o + t * d;
        let out = bend(d);
        (p, out)
    }

    #[test]
    fn differentials_match_finite_differences_through_a_mirror_and_a_refraction() {
        let o = Vec3A::new(0.0, 2.0, 0.0);
        let rays = FilmRays {
            origin: o.as_dvec3(),
            d0: glam::DVec3::new(-0.3, -1.0, -0.5),
            dx: glam::DVec3::new(0.01, 0.0, 0.0),
            dy: glam::DVec3::new(0.0, 0.0, 0.01),
        };
        let n = Vec3A::Y;
        let h = 0.05f32;
        let mirror = |d: Vec3A| reflect(d, n);
        let glass = |d: Vec3A| refract(d, n, 1.5).unwrap();
        let bends: [(&str, &dyn Fn(Vec3A) -> Vec3A); 2] = [("mirror", &mirror), ("glass", &glass)];
        for (what, bend) in bends {
            let at = |x: f32| chain(o, rays.at(x as f64, 3.0).as_vec3a(), bend);
            let (p, out) = at(2.0);
            let t = (p - o).length();
            let d = (p - o) / t;
            let diff = Differential::camera(&rays, 2.0, 3.0).transfer(d, t, n);
            let diff = match what {
                "mirror" => diff.reflect(d, n, [Vec3A::ZERO; 2]),
                _ => diff.refract(d, out, n, 1.5, [Vec3A::ZERO; 2]),
            };
            let ((p1, o1), (p0, o0)) = (at(2.0 + h), at(2.0 - h));
            let (fd_p, fd_d) = ((p1 - p0) / (2.0 * h), (o1 - o0) / (2.0 * h));
            assert!(
                (diff.dp[0] - fd_p).length() < 1e-3 * fd_p.length(),
                "{what}: {diff:?} vs {fd_p}"
            );
            assert!(
                (diff.dd[0] - fd_d).length() < 2e-3 * fd_d.length(),
                "{what}: {diff:?} vs {fd_d}"
            );
        }
    }
}
