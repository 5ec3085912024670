//! Field checks: each returns `field: expected ...` on failure.

use crate::geometry::Quad;
use crate::scene::file::Triple;
use glam::{Quat, Vec3A};

/// A checked value, or the message naming the field that is wrong.
pub type Checked<T> = Result<T, String>;

/// Largest coordinate or length a scene may use (m). f32 positions there still resolve 8 mm,
/// and areas, fluxes and BVH bounds stay far from overflow.
pub const MAX_LENGTH: f32 = 1e5;
/// Smallest length a scene may use (m): ray offsets and intersection tolerances are about
/// 1e-4 of a shape's size, and the BVH builder needs boxes of representable extent.
pub const MIN_LENGTH: f32 = 1e-6;
/// Largest intensity, irradiance, radiance or absorption per channel: with lengths within
/// `MAX_LENGTH`, every flux and pixel stays finite in f32.
pub const MAX_RADIOMETRIC: f32 = 1e12;
/// Range of a scale factor's magnitude (mesh and distance-field scales).
pub const SCALE_RANGE: (f32, f32) = (1e-4, 1e4);

/// `x` in few digits: plain where that is short, else in scientific notation.
pub fn num(x: f32) -> String {
    let a = x.abs();
    if x == 0.0 || !x.is_finite() || (1e-3..1e6).contains(&a) {
        format!("{x}")
    } else {
        format!("{x:.3e}")
    }
}

/// Three numbers in few digits, as `[a, b, c]`.
pub fn nums(v: Vec3A) -> String {
    format!("[{}, {}, {}]", num(v.x), num(v.y), num(v.z))
}

/// Three numbers within +-`MAX_LENGTH` (a position, an offset or angles in degrees).
pub fn finite(path: &str, v: Triple) -> Checked<Vec3A> {
    let v = Vec3A::from(v);
    if v.is_finite() && v.abs().max_element() <= MAX_LENGTH {
        Ok(v)
    } else {
        Err(format!(
            "{path}: expected 3 finite numbers within +-{}, got {}",
            num(MAX_LENGTH),
            nums(v)
        ))
    }
}

/// One number within +-`MAX_LENGTH`.
pub fn finite_number(path: &str, x: f32) -> Checked<f32> {
    if x.is_finite() && x.abs() <= MAX_LENGTH {
        Ok(x)
    } else {
        Err(format!(
            "{path}: expected a finite number within +-{}, got {}",
            num(MAX_LENGTH),
            num(x)
        ))
    }
}

/// Three numbers in [0, `MAX_RADIOMETRIC`] (an intensity, irradiance, radiance or absorption).
pub fn non_negative(path: &str, v: Triple) -> Checked<Vec3A> {
    let v = Vec3A::from(v);
    if v.is_finite() && v.min_element() >= 0.0 && v.max_element() <= MAX_RADIOMETRIC {
        Ok(v)
    } else {
        Err(format!(
            "{path}: expected 3 non-negative numbers up to {}, got {}",
            num(MAX_RADIOMETRIC),
            nums(v)
        ))
    }
}

/// Three lengths in [`MIN_LENGTH`, `MAX_LENGTH`].
pub fn positive3(path: &str, v: Triple) -> Checked<Vec3A> {
    let v = Vec3A::from(v);
    if v.is_finite() && v.min_element() >= MIN_LENGTH && v.max_element() <= MAX_LENGTH {
        Ok(v)
    } else {
        Err(format!(
            "{path}: expected 3 lengths from {} to {} m, got {}",
            num(MIN_LENGTH),
            num(MAX_LENGTH),
            nums(v)
        ))
    }
}

/// Three scale factors, each of magnitude within `SCALE_RANGE` (negative mirrors).
pub fn non_zero3(path: &str, v: Triple) -> Checked<Vec3A> {
    let v = Vec3A::from(v);
    let a = v.abs();
    let (lo, hi) = SCALE_RANGE;
    if !(v.is_finite() && a.min_element() >= lo && a.max_element() <= hi) {
        return Err(format!(
            "{path}: expected 3 scale factors of magnitude {} to {}, got {}",
            num(lo),
            num(hi),
            nums(v)
        ));
    }
    Ok(v)
}

/// Three numbers in [0, 1].
pub fn reflectance(path: &str, v: Triple) -> Checked<Vec3A> {
    let v = Vec3A::from(v);
    if v.is_finite() && v.min_element() >= 0.0 && v.max_element() <= 1.0 {
        Ok(v)
    } else {
        Err(format!(
            "{path}: expected 3 numbers in [0, 1], got {}",
            nums(v)
        ))
    }
}

/// A non-zero direction of finite numbers, normalised (its length may be anything).
pub fn direction(path: &str, v: Triple) -> Checked<Vec3A> {
    let v = Vec3A::from(v);
    let big = v.abs().max_element();
    if !v.is_finite() {
        return Err(format!(
            "{path}: expected a direction of 3 finite numbers, got {}",
            nums(v)
        ));
    }
    (v / big.max(f32::MIN_POSITIVE))
        .try_normalize()
        .filter(|_| big > 0.0)
        .ok_or_else(|| format!("{path}: expected a non-zero direction, got {}", nums(v)))
}

/// A positive number in [`MIN_LENGTH`, `MAX_LENGTH`] (a length, an index of refraction).
pub fn positive(path: &str, x: f32) -> Checked<f32> {
    if x.is_finite() && (MIN_LENGTH..=MAX_LENGTH).contains(&x) {
        Ok(x)
    } else {
        Err(format!(
            "{path}: expected a positive number from {} to {}, got {}",
            num(MIN_LENGTH),
            num(MAX_LENGTH),
            num(x)
        ))
    }
}

/// An angle in (0, `max`] degrees, in radians.
pub fn angle(path: &str, degrees: f32, max: f32) -> Checked<f32> {
    if degrees.is_finite() && degrees > 0.0 && degrees <= max {
        Ok(degrees.to_radians())
    } else {
        Err(format!(
            "{path}: expected an angle in (0, {max}] degrees, got {}",
            num(degrees)
        ))
    }
}

/// A rotation by `degrees` about x, then y, then z.
pub fn rotation(path: &str, degrees: Triple) -> Checked<Quat> {
    let d = finite(path, degrees)?;
    Ok(Quat::from_euler(
        glam::EulerRot::ZYX,
        d.z.to_radians(),
        d.y.to_radians(),
        d.x.to_radians(),
    ))
}

/// A parallelogram that spans some area.
pub fn quad(path: &str, origin: Triple, edge_u: Triple, edge_v: Triple) -> Checked<Quad> {
    let q = Quad {
        origin: finite(&format!("{path}.origin"), origin)?,
        edge_u: finite(&format!("{path}.edge_u"), edge_u)?,
        edge_v: finite(&format!("{path}.edge_v"), edge_v)?,
    };
    let scale = q.edge_u.length() * q.edge_v.length();
    if q.area() <= 1e-6 * scale || !q.normal().is_finite() {
        return Err(format!(
            "{path}: edge_u and edge_v span no area (zero-area quad)"
        ));
    }
    Ok(q)
}
