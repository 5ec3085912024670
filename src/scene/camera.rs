//! The camera: film coordinates to primary rays, by `docs/DESIGN.md`'s pixel grid; a pinhole, or a
//! thin lens (depth of field) when its aperture is not zero.

use super::build::checks::{self, Checked};
use super::file::CameraFile;
use glam::{DVec3, Vec3A};
use obvhs::ray::Ray;

/// A pinhole or thin-lens camera. `fov` is the full horizontal field of view across the film's
/// width; a thin lens keeps the same framing of its focus plane.
#[derive(Clone, Copy, Debug)]
pub struct Camera {
    /// Eye position (m): the pinhole, or the centre of the lens.
    pub position: Vec3A,
    /// Unit view direction.
    pub forward: Vec3A,
    /// Unit film-right direction.
    pub right: Vec3A,
    /// Unit film-up direction.
    pub up: Vec3A,
    /// tan(fov / 2).
    pub tan_half_fov: f32,
    /// Lens radius (m); 0 for a pinhole.
    pub lens_radius: f32,
    /// Distance (m) along the view axis of the plane in focus.
    pub focus_distance: f32,
}

/// A point of the unit disc from a point of the unit square (Shirley–Chiu concentric map).
#[inline]
pub fn concentric_disc(u: (f32, f32)) -> (f32, f32) {
    let (a, b) = (2.0 * u.0 - 1.0, 2.0 * u.1 - 1.0);
    if a == 0.0 && b == 0.0 {
        return (0.0, 0.0);
    }
    let (r, phi) = if a.abs() > b.abs() {
        (a, std::f32::consts::FRAC_PI_4 * (b / a))
    } else {
        (
            b,
            std::f32::consts::FRAC_PI_2 - std::f32::consts::FRAC_PI_4 * (a / b),
        )
    };
    (r * phi.cos(), r * phi.sin())
}

impl Camera {
    /// A pinhole camera at `position` looking at `look_at`; None if the view direction is zero
    /// or parallel to `up`, or the field of view is outside (0, 180) degrees.
    pub fn look_at(position: Vec3A, look_at: Vec3A, up: Vec3A, fov_degrees: f32) -> Option<Camera> {
        let forward = (look_at - position).try_normalize()?;
        let right = forward.cross(up).try_normalize()?;
        let up = right.cross(forward);
        (fov_degrees > 0.0 && fov_degrees < 180.0).then(|| Camera {
            position,
            forward,
            right,
            up,
            tan_half_fov: (fov_degrees.to_radians() * 0.5).tan(),
            lens_radius: 0.0,
            focus_distance: 1.0,
        })
    }

    /// The camera that `[camera]` describes, every field checked.
    pub(super) fn from_file(c: &CameraFile) -> Checked<Camera> {
        let thin_lens = match c.model.as_str() {
            "pinhole" => false,
            "thin_lens" => true,
            other => {
                return Err(format!(
                    "camera.model: expected \"pinhole\" or \"thin_lens\", got {other:?}"
                ));
            }
        };
        if !thin_lens && (c.aperture.is_some() || c.focus_distance.is_some()) {
            return Err(
                "camera.aperture and camera.focus_distance need model = \"thin_lens\"".into(),
            );
        }
        let position = checks::finite("camera.position", c.position)?;
        let look_at = checks::finite("camera.look_at", c.look_at)?;
        let up = checks::direction("camera.up", c.up)?;
        if !(c.fov.is_finite() && c.fov > 0.0 && c.fov < 180.0) {
            return Err(format!(
                "camera.fov: expected a full horizontal field of view in (0, 180) degrees, got {}",
                c.fov
            ));
        }
        if (look_at - position).length_squared() == 0.0 {
            return Err("camera.look_at: must differ from camera.position".into());
        }
        let camera = Camera::look_at(position, look_at, up, c.fov)
            .ok_or_else(|| "camera.up: must not be parallel to the view direction".to_string())?;
        if !thin_lens {
            return Ok(camera);
        }
        let aperture = c.aperture.unwrap_or(0.0);
        if !(aperture.is_finite() && aperture >= 0.0) {
            return Err(format!(
                "camera.aperture: expected a lens radius >= 0 in metres, got {aperture}"
            ));
        }
        let focus = match c.focus_distance {
            Some(f) => checks::positive("camera.focus_distance", f)?,
            None => (look_at - position).dot(camera.forward),
        };
        Ok(camera.with_lens(aperture, focus))
    }

    /// The same camera with a thin lens of `radius` (m) focused at `focus_distance` (m).
    pub fn with_lens(self, radius: f32, focus_distance: f32) -> Camera {
        Camera {
            lens_radius: radius,
            focus_distance,
            ..self
        }
    }

    /// Unit-distance image-plane offset of film point `(x, y)` (right, up).
    #[inline]
    fn film(&self, x: f32, y: f32, width: u32, height: u32) -> (f32, f32) {
        let (w, h) = (width as f32, height as f32);
        (
            (2.0 * x / w - 1.0) * self.tan_half_fov,
            (1.0 - 2.0 * y / h) * self.tan_half_fov * (h / w),
        )
    }

    /// The ray through film point `(x, y)` of a `width` x `height` film (x to the right, y down
    /// from the top-left corner, pixel (i, j) covering [i, i+1] x [j, j+1]) and through the
    /// centre of the lens.
    #[inline]
    pub fn ray(&self, x: f32, y: f32, width: u32, height: u32) -> Ray {
        self.ray_through_lens(x, y, width, height, (0.5, 0.5))
    }

    /// The ray through film point `(x, y)` and the lens point that `lens` (a point of the unit
    /// square) maps to; for a pinhole, the lens sample changes nothing.
    #[inline]
    pub fn ray_through_lens(
        &self,
        x: f32,
        y: f32,
        width: u32,
        height: u32,
        lens: (f32, f32),
    ) -> Ray {
        let (origin, dir) = self.film_ray(x, y, width, height, lens);
        Ray::new(origin, dir.normalize(), 0.0, f32::INFINITY)
    }

    /// Origin and direction (not normalised) of `ray_through_lens`.
    #[inline]
    pub fn film_ray(
        &self,
        x: f32,
        y: f32,
        width: u32,
        height: u32,
        lens: (f32, f32),
    ) -> (Vec3A, Vec3A) {
        let (sx, sy) = self.film(x, y, width, height);
        let dir = self.forward + sx * self.right + sy * self.up;
        if self.lens_radius <= 0.0 {
            return (self.position, dir);
        }
        let origin = self.lens_point(lens);
        (origin, self.position + dir * self.focus_distance - origin)
    }

    /// The rays of `film_ray` for lens sample `lens`, in affine form and double precision.
    pub fn film_rays(&self, width: u32, height: u32, lens: (f32, f32)) -> FilmRays {
        let t = self.tan_half_fov as f64;
        let per_pixel = 2.0 * t / width as f64;
        let (fwd, right, up) = (
            self.forward.as_dvec3(),
            self.right.as_dvec3(),
            self.up.as_dvec3(),
        );
        let d0 = fwd - t * right + t * (height as f64 / width as f64) * up;
        let (dx, dy) = (per_pixel * right, -per_pixel * up);
        if self.lens_radius <= 0.0 {
            let origin = self.position.as_dvec3();
            return FilmRays { origin, d0, dx, dy };
        }
        let origin = self.lens_point(lens).as_dvec3();
        let focus = self.focus_distance as f64;
        FilmRays {
            origin,
            d0: self.position.as_dvec3() + focus * d0 - origin,
            dx: focus * dx,
            dy: focus * dy,
        }
    }

    /// The lens point (m) that `lens` (a point of the unit square) maps to.
    #[inline]
    pub fn lens_point(&self, lens: (f32, f32)) -> Vec3A {
        if self.lens_radius <= 0.0 {
            return self.position;
        }
        let (lx, ly) = concentric_disc(lens);
        self.position + self.lens_radius * (lx * self.right + ly * self.up)
    }

    /// Where world point `p`, seen from lens point `y` (`lens_point`), lands on a `width` x
    /// `height` film: (film x, film y, cosine of the ray's angle to the view axis, distance from
    /// `y`). None behind the lens or off the film.
    #[inline]
    pub fn project(
        &self,
        p: Vec3A,
        y: Vec3A,
        width: u32,
        height: u32,
    ) -> Option<(f32, f32, f32, f32)> {
        let d = p - y;
        let z = d.dot(self.forward);
        if z <= 0.0 {
            return None;
        }
        // the ray from y through p meets the focus plane at q; q's pinhole image is the pixel
        let q = if self.lens_radius > 0.0 {
            y + d * (self.focus_distance / z) - self.position
        } else {
            d / z
        };
        let qz = q.dot(self.forward);
        let (w, h) = (width as f32, height as f32);
        let x = (q.dot(self.right) / qz / self.tan_half_fov + 1.0) * 0.5 * w;
        let yy = (1.0 - q.dot(self.up) / qz / (self.tan_half_fov * h / w)) * 0.5 * h;
        let dist = d.length();
        ((0.0..w).contains(&x) && (0.0..h).contains(&yy)).then_some((x, yy, z / dist, dist))
    }

    /// Area of one pixel on the image plane at unit distance (m^2 at 1 m).
    pub fn pixel_area(&self, width: u32, height: u32) -> f32 {
        let t = self.tan_half_fov;
        (2.0 * t) * (2.0 * t * height as f32 / width as f32) / (width as f32 * height as f32)
    }

    /// Area (m^2) one pixel covers on a surface seen along unit direction `dir` at distance
    /// `dist`, with `cos_surface` the cosine between `dir` and the surface normal (pinhole
    /// geometry; a thin lens blurs it further).
    #[inline]
    pub fn pixel_footprint(
        &self,
        dir: Vec3A,
        dist: f32,
        cos_surface: f32,
        width: u32,
        height: u32,
    ) -> f32 {
        let cos_axis = dir.dot(self.forward).max(1e-3);
        self.pixel_area(width, height) * cos_axis.powi(3) * dist * dist / cos_surface.max(1e-3)
    }
}

/// The camera rays through every film point for one lens point: origin and a direction
/// (not normalised) affine in film position (pixels), as `Camera::film_ray` gives them.
#[derive(Clone, Copy, Debug)]
pub struct FilmRays {
    /// Origin of every ray (the lens point).
    pub origin: DVec3,
    /// Direction through film point (0, 0).
    pub d0: DVec3,
    /// Change of direction per pixel to the right.
    pub dx: DVec3,
    /// Change of direction per pixel down.
    pub dy: DVec3,
}

impl FilmRays {
    /// Direction through film point (x, y).
    #[inline]
    pub fn at(&self, x: f64, y: f64) -> DVec3 {
        self.d0 + x * self.dx + y * self.dy
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn film_edges_span_the_horizontal_fov() {
        let cam = Camera::look_at(Vec3A::ZERO, Vec3A::NEG_Z, Vec3A::Y, 90.0).unwrap();
        let left = cam.ray(0.0, 50.0, 200, 100).direction;
        let right = cam.ray(200.0, 50.0, 200, 100).direction;
        assert!((left.angle_between(right).to_degrees() - 90.0).abs() < 1e-3);
        assert!(right.x > 0.0 && left.x < 0.0);
        let top = cam.ray(100.0, 0.0, 200, 100).direction;
        assert!(top.y > 0.0 && (top.y / -top.z - 0.5).abs() < 1e-6);
        let centre = cam.ray(100.0, 50.0, 200, 100).direction;
        assert!((centre - Vec3A::NEG_Z).length() < 1e-6);
        assert!(Camera::look_at(Vec3A::ZERO, Vec3A::Y, Vec3A::Y, 40.0).is_none());
    }

    #[test]
    fn project_inverts_the_ray_for_pinhole_and_thin_lens() {
        let pin = Camera::look_at(Vec3A::ZERO, Vec3A::NEG_Z, Vec3A::Y, 90.0).unwrap();
        for cam in [pin, pin.with_lens(0.05, 2.0)] {
            for lens in [(0.5, 0.5), (0.1, 0.8), (0.93, 0.2)] {
                let r = cam.ray_through_lens(37.25, 81.5, 200, 100, lens);
                assert!((r.origin - cam.lens_point(lens)).length() < 1e-6);
                let (x, y, cos, dist) = cam
                    .project(r.origin + r.direction * 3.0, r.origin, 200, 100)
                    .unwrap();
                assert!(
                    (x - 37.25).abs() < 1e-3
                        && (y - 81.5).abs() < 1e-3
                        && (dist - 3.0).abs() < 1e-5,
                    "{x} {y} {dist}"
                );
                assert!((cos - r.direction.dot(cam.forward)).abs() < 1e-6);
            }
        }
    }

    #[test]
    fn film_rays_are_film_ray_in_affine_form() {
        let pin =
            Camera::look_at(Vec3A::ZERO, Vec3A::new(0.3, -0.2, -1.0), Vec3A::Y, 50.0).unwrap();
        for cam in [pin, pin.with_lens(0.05, 2.0)] {
            for lens in [(0.5, 0.5), (0.1, 0.8)] {
                let rays = cam.film_rays(200, 100, lens);
                for (x, y) in [(0.0, 0.0), (37.25, 81.5), (200.0, 100.0)] {
                    let (o, d) = cam.film_ray(x, y, 200, 100, lens);
                    let (o2, d2) = (
                        rays.origin.as_vec3a(),
                        rays.at(x as f64, y as f64).as_vec3a(),
                    );
                    assert!(
                        (o - o2).length() < 1e-6 && (d - d2).length() < 1e-5,
                        "{d} {d2}"
                    );
                }
            }
        }
    }

    #[test]
    fn concentric_map_stays_in_the_disc_and_covers_it_evenly() {
        let n = 64;
        let mut inner = 0;
        for i in 0..n {
            for j in 0..n {
                let (x, y) =
                    concentric_disc(((i as f32 + 0.5) / n as f32, (j as f32 + 0.5) / n as f32));
                let r2 = x * x + y * y;
                assert!(r2 <= 1.0 + 1e-6);
                inner += (r2 < 0.25) as usize;
            }
        }
        // the disc of radius 1/2 holds a quarter of the area
        assert!((inner as f32 / (n * n) as f32 - 0.25).abs() < 0.01);
    }
}
