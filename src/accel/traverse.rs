//! Closest-hit and any-hit traversal of an obvhs `CwBvh`: obvhs's own `traverse!` loop (so the
//! nodes and primitives are visited in its order, and every hit is the one its traversal
//! finds), with a faster test of a node's eight quantized child boxes: their bytes widened to
//! floats by SSE2 unpacks, eight at a time, where obvhs converts them one by one.

use glam::{UVec2, Vec3A};
use obvhs::{cwbvh::CwBvh, cwbvh::node::CwBvhNode, ray::Ray};

/// The nearest hit (t, primitive index in BVH order) of `ray` among the primitives `hit`
/// measures (infinite where one misses), or None.
#[inline]
pub(super) fn closest(
    bvh: &CwBvh,
    ray: Ray,
    mut hit: impl FnMut(&Ray, usize) -> f32,
) -> Option<(f32, u32)> {
    let mut ray = ray;
    let tmax = ray.tmax;
    let mut found = u32::MAX;
    let mut state = bvh.new_traversal(ray.direction);
    let mut node: &CwBvhNode;
    obvhs::traverse!(bvh, node, state, child_hits(node, &ray, state.oct_inv4), {
        let t = hit(&ray, state.primitive_id as usize);
        if t < ray.tmax {
            found = state.primitive_id;
            ray.tmax = t;
        }
    });
    (ray.tmax < tmax).then_some((ray.tmax, found))
}

/// Whether `ray` meets any of the primitives `hit` measures nearer than its `tmax`.
#[inline]
pub(super) fn any(bvh: &CwBvh, ray: Ray, mut hit: impl FnMut(&Ray, usize) -> f32) -> bool {
    let mut state = bvh.new_traversal(ray.direction);
    let mut node: &CwBvhNode;
    let mut met = false;
    'traversal: {
        obvhs::traverse!(bvh, node, state, child_hits(node, &ray, state.oct_inv4), {
            if hit(&ray, state.primitive_id as usize) < ray.tmax {
                met = true;
                break 'traversal;
            }
        });
    }
    met
}

/// Nearest distance a child box's entry may have (obvhs's traversal `EPSILON`).
const NEAREST: f32 = 1e-4;

/// The hit mask of `node`'s children along `ray` that obvhs's `CwBvhNode::intersect_ray`
/// gives, bit for bit (the same products and sums of the same floats).
#[inline(always)]
fn child_hits(node: &CwBvhNode, ray: &Ray, oct_inv4: u32) -> u32 {
    #[cfg(target_arch = "x86_64")]
    {
        // SAFETY: SSE2 is part of every x86-64 target
        unsafe { child_hits_sse2(node, ray, oct_inv4) }
    }
    #[cfg(not(target_arch = "x86_64"))]
    {
        node.intersect_ray(ray, oct_inv4)
    }
}

/// `child_hits` on SSE2.
#[cfg(target_arch = "x86_64")]
#[inline(always)]
unsafe fn child_hits_sse2(node: &CwBvhNode, ray: &Ray, oct_inv4: u32) -> u32 {
    use std::arch::x86_64::*;
    let scale = node.compute_extent() * ray.inv_direction;
    let offset = (Vec3A::from(node.p) - ray.origin) * ray.inv_direction;
    // the near and far planes of each axis, by the ray's direction
    let d = ray.direction;
    let (near_x, far_x) = match d.x < 0.0 {
        true => (&node.child_max_x, &node.child_min_x),
        false => (&node.child_min_x, &node.child_max_x),
    };
    let (near_y, far_y) = match d.y < 0.0 {
        true => (&node.child_max_y, &node.child_min_y),
        false => (&node.child_min_y, &node.child_max_y),
    };
    let (near_z, far_z) = match d.z < 0.0 {
        true => (&node.child_max_z, &node.child_min_z),
        false => (&node.child_min_z, &node.child_max_z),
    };
    // SAFETY: SSE2 is part of every x86-64 target; each load reads the 8 bytes of one array
    unsafe {
        // children 0-3 and 4-7 of an axis's planes, as floats (exact: they are bytes)
        let widen = |q: &[u8; 8]| {
            let zero = _mm_setzero_si128();
            let words = _mm_unpacklo_epi8(_mm_loadl_epi64(q.as_ptr().cast()), zero);
            (
                _mm_cvtepi32_ps(_mm_unpacklo_epi16(words, zero)),
                _mm_cvtepi32_ps(_mm_unpackhi_epi16(words, zero)),
            )
        };
        let axis = |near: &[u8; 8], far: &[u8; 8], s: f32, o: f32| {
            let (s, o) = (_mm_set1_ps(s), _mm_set1_ps(o));
            let (n, f) = (widen(near), widen(far));
            let at = |q| _mm_add_ps(_mm_mul_ps(q, s), o);
            ((at(n.0), at(n.1)), (at(f.0), at(f.1)))
        };
        let (nx, fx) = axis(near_x, far_x, scale.x, offset.x);
        let (ny, fy) = axis(near_y, far_y, scale.y, offset.y);
        let (nz, fz) = axis(near_z, far_z, scale.z, offset.z);
        let (nearest, tmax) = (_mm_set1_ps(NEAREST), _mm_set1_ps(ray.tmax));
        let mask = |nx, ny, nz, fx, fy, fz| {
            let tmin = _mm_max_ps(nx, _mm_max_ps(ny, nz));
            let tfar = _mm_min_ps(fx, _mm_min_ps(fy, fz));
            let tmin = _mm_max_ps(tmin, nearest);
            let tfar = _mm_min_ps(tfar, tmax);
            _mm_movemask_ps(_mm_cmple_ps(tmin, tfar)) as u32
        };
        let mut met = mask(nx.0, ny.0, nz.0, fx.0, fy.0, fz.0)
            | mask(nx.1, ny.1, nz.1, fx.1, fy.1, fz.1) << 4;
        let (child_bits, bit_index) = node.get_child_and_index_bits(oct_inv4);
        let mut hits = 0;
        while met != 0 {
            let c = 8 * met.trailing_zeros();
            hits |= ((child_bits >> c) as u32 & 0xff) << ((bit_index >> c) as u32 & 0xff);
            met &= met - 1;
        }
        hits
    }
}
