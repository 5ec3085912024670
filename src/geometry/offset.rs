//! Ray origins that do not re-hit the surface they leave.

use glam::Vec3A;

/// Moves `p` off its surface along the unit normal `n` (toward the side `n` points to) by a
/// few ULPs of its coordinates, after Wächter and Binder, "A Fast and Robust Method for Avoiding
/// Self-Intersection" (Ray Tracing Gems, ch. 6). Scale-aware: works at any distance from the origin.
#[inline]
pub fn offset_origin(p: Vec3A, n: Vec3A) -> Vec3A {
    const ORIGIN: f32 = 1.0 / 32.0;
    const FLOAT_SCALE: f32 = 1.0 / 65536.0;
    const INT_SCALE: f32 = 256.0;
    let of_i = (n * INT_SCALE).to_array().map(|v| v as i32);
    let nudge = |x: f32, o: i32| {
        let bits = x.to_bits() as i32;
        f32::from_bits((bits + if x < 0.0 { -o } else { o }) as u32)
    };
    let p_i = Vec3A::new(
        nudge(p.x, of_i[0]),
        nudge(p.y, of_i[1]),
        nudge(p.z, of_i[2]),
    );
    let pick = |x: f32, xi: f32, nx: f32| {
        if x.abs() < ORIGIN {
            x + FLOAT_SCALE * nx
        } else {
            xi
        }
    };
    Vec3A::new(
        pick(p.x, p_i.x, n.x),
        pick(p.y, p_i.y, n.y),
        pick(p.z, p_i.z, n.z),
    )
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn moves_to_the_normal_side_at_any_scale() {
        for scale in [0.0, 1e-3, 1.0, 1e3, 1e5] {
            let p = Vec3A::new(scale, -scale, 0.5 * scale);
            let n = Vec3A::new(0.3, -0.5, 0.8).normalize();
            let q = offset_origin(p, n);
            assert!((q - p).dot(n) > 0.0, "scale {scale}: {p} -> {q}");
            assert!((q - p).length() < 1e-3 * scale.max(1.0));
        }
    }
}
