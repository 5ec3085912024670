//! Ray origins that do not re-hit the surface they leave.

use glam::Vec3A;

/// Moves `p` off its surface along the unit normal `n` (finite, so its offsets lie within
/// +-256 and convert exactly; toward the side `n` points to) by a
/// few ULPs of its coordinates, after Wächter and Binder, "A Fast and Robust Method for Avoiding
/// Self-Intersection" (Ray Tracing Gems, ch. 6). Scale-aware: works at any distance from the origin.
#[inline]
pub fn offset_origin(p: Vec3A, n: Vec3A) -> Vec3A {
    const ORIGIN: f32 = 1.0 / 32.0;
    const FLOAT_SCALE: f32 = 1.0 / 65536.0;
    const INT_SCALE: f32 = 256.0;
    let of_i = truncated(n * INT_SCALE);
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

/// `v`'s components as `as i32` converts them (toward zero, NaN to 0), for components below
/// 2^31 in magnitude: on x86-64 in one SSE2 conversion instead of three scalar saturating ones.
#[inline]
fn truncated(v: Vec3A) -> [i32; 3] {
    #[cfg(target_arch = "x86_64")]
    {
        use std::arch::x86_64::{
            __m128, _mm_and_si128, _mm_castps_si128, _mm_cmpord_ps, _mm_cvttps_epi32,
            _mm_storeu_si128,
        };
        let x: __m128 = v.into();
        let mut out = [0i32; 4];
        // SAFETY: SSE2 is part of x86-64; the store writes the four i32s of `out`
        unsafe {
            let t = _mm_and_si128(_mm_cvttps_epi32(x), _mm_castps_si128(_mm_cmpord_ps(x, x)));
            _mm_storeu_si128(out.as_mut_ptr().cast(), t);
        }
        [out[0], out[1], out[2]]
    }
    #[cfg(not(target_arch = "x86_64"))]
    v.to_array().map(|c| c as i32)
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

    #[test]
    fn truncation_is_that_of_as() {
        let values = [
            0.0,
            -0.0,
            0.4,
            -0.4,
            0.99,
            -0.99,
            1.0,
            -1.0,
            255.9,
            -255.9,
            256.0,
            -256.0,
            1e9,
            -1e9,
            f32::NAN,
            3.5,
            -7.25,
            1e-30,
        ];
        for w in values.windows(3) {
            let v = Vec3A::new(w[0], w[1], w[2]);
            assert_eq!(truncated(v), v.to_array().map(|c| c as i32), "{v}");
        }
    }
}
