//! Field checks: each returns `field: expected ...` on failure.

use crate::geometry::Quad;
use crate::scene::file::Triple;
use glam::{Quat, Vec3A};

/// A checked value, or the message naming the field that is wrong.
pub type Checked<T> = Result<T, String>;

/// Three finite numbers.
pub fn finite(path: &str, v: Triple) -> Checked<Vec3A> {
    let v = Vec3A::from(v);
    if v.is_finite() {
        Ok(v)
    } else {
        Err(format!("{path}: expected 3 finite numbers, got {v:?}"))
    }
}

/// One finite number.
pub fn finite_number(path: &str, x: f32) -> Checked<f32> {
    if x.is_finite() {
        Ok(x)
    } else {
        Err(format!("{path}: expected a finite number, got {x}"))
    }
}

/// Three non-negative numbers.
pub fn non_negative(path: &str, v: Triple) -> Checked<Vec3A> {
    let v = Vec3A::from(v);
    if v.is_finite() && v.min_element() >= 0.0 {
        Ok(v)
    } else {
        Err(format!(
            "{path}: expected 3 non-negative numbers, got {:?}",
            v.to_array()
        ))
    }
}

/// Three positive numbers.
pub fn positive3(path: &str, v: Triple) -> Checked<Vec3A> {
    let v = Vec3A::from(v);
    if v.is_finite() && v.min_element() > 0.0 {
        Ok(v)
    } else {
        Err(format!(
            "{path}: expected 3 positive numbers, got {:?}",
            v.to_array()
        ))
    }
}

/// Three finite, non-zero numbers (scale factors).
pub fn non_zero3(path: &str, v: Triple) -> Checked<Vec3A> {
    let v = finite(path, v)?;
    if v.abs().min_element() == 0.0 {
        return Err(format!(
            "{path}: expected 3 non-zero numbers, got {:?}",
            v.to_array()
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
            "{path}: expected 3 numbers in [0, 1], got {:?}",
            v.to_array()
        ))
    }
}

/// A non-zero direction, normalised.
pub fn direction(path: &str, v: Triple) -> Checked<Vec3A> {
    finite(path, v)?
        .try_normalize()
        .ok_or_else(|| format!("{path}: expected a non-zero direction, got {v:?}"))
}

/// A positive number.
pub fn positive(path: &str, x: f32) -> Checked<f32> {
    if x.is_finite() && x > 0.0 {
        Ok(x)
    } else {
        Err(format!("{path}: expected a positive number, got {x}"))
    }
}

/// An angle in (0, `max`] degrees, in radians.
pub fn angle(path: &str, degrees: f32, max: f32) -> Checked<f32> {
    if degrees.is_finite() && degrees > 0.0 && degrees <= max {
        Ok(degrees.to_radians())
    } else {
        Err(format!(
            "{path}: expected an angle in (0, {max}] degrees, got {degrees}"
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
