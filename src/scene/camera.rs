//! The camera: film coordinates to primary rays, by DESIGN.md's pixel grid.

use glam::Vec3A;
use obvhs::ray::Ray;

/// A pinhole camera. `fov` is the full horizontal field of view across the film's width.
#[derive(Clone, Copy, Debug)]
pub struct Camera {
    /// Eye position (m).
    pub position: Vec3A,
    /// Unit view direction.
    pub forward: Vec3A,
    /// Unit film-right direction.
    pub right: Vec3A,
    /// Unit film-up direction.
    pub up: Vec3A,
    /// tan(fov / 2).
    pub tan_half_fov: f32,
}

impl Camera {
    /// A camera at `position` looking at `look_at`; None if the view direction is zero or
    /// parallel to `up`, or the field of view is outside (0, 180) degrees.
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
        })
    }

    /// The primary ray through film point `(x, y)` of a `width` x `height` film: x to the
    /// right and y down from the top-left corner, pixel (i, j) covering [i, i+1] x [j, j+1].
    #[inline]
    pub fn ray(&self, x: f32, y: f32, width: u32, height: u32) -> Ray {
        let (w, h) = (width as f32, height as f32);
        let sx = (2.0 * x / w - 1.0) * self.tan_half_fov;
        let sy = (1.0 - 2.0 * y / h) * self.tan_half_fov * (h / w);
        let d = (self.forward + sx * self.right + sy * self.up).normalize();
        Ray::new(self.position, d, 0.0, f32::INFINITY)
    }
}

impl Camera {
    /// Where world point `p` lands on a `width` x `height` film: (film x, film y, cosine of
    /// its angle to the view axis, distance). None behind the camera or off the film.
    #[inline]
    pub fn project(&self, p: Vec3A, width: u32, height: u32) -> Option<(f32, f32, f32, f32)> {
        let d = p - self.position;
        let z = d.dot(self.forward);
        if z <= 0.0 {
            return None;
        }
        let (w, h) = (width as f32, height as f32);
        let x = (d.dot(self.right) / z / self.tan_half_fov + 1.0) * 0.5 * w;
        let y = (1.0 - d.dot(self.up) / z / (self.tan_half_fov * h / w)) * 0.5 * h;
        let dist = d.length();
        ((0.0..w).contains(&x) && (0.0..h).contains(&y)).then_some((x, y, z / dist, dist))
    }

    /// Area of one pixel on the image plane at unit distance (m^2 at 1 m).
    pub fn pixel_area(&self, width: u32, height: u32) -> f32 {
        let t = self.tan_half_fov;
        (2.0 * t) * (2.0 * t * height as f32 / width as f32) / (width as f32 * height as f32)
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
        // project inverts ray
        let r = cam.ray(37.25, 81.5, 200, 100);
        let (x, y, cos, dist) = cam.project(r.origin + r.direction * 3.0, 200, 100).unwrap();
        assert!((x - 37.25).abs() < 1e-3 && (y - 81.5).abs() < 1e-3 && (dist - 3.0).abs() < 1e-5);
        assert!((cos - r.direction.dot(cam.forward)).abs() < 1e-6);
    }
}
