//! Closest-hit and any-hit traversal of an obvhs `CwBvh`: obvhs's own `traverse!` loop (so the
//! nodes and primitives are visited in its order, and every hit is the one its traversal
//! finds), with a faster test of a node's eight quantized child boxes: their bytes widened to
//! floats by SSE2 unpacks, four at a time, or where the CPU has AVX2 all eight in one register
//! (a second copy of the loop, compiled for AVX2 without FMA: the same hits). A node test also
//! prefetches what its hit children hold.

use glam::{UVec2, Vec3A};
use obvhs::{cwbvh::CwBvh, cwbvh::node::CwBvhNode, ray::Ray};

/// Which copy of the traversal loops runs: the one compiled for AVX2 only where the CPU has
/// it (the only way to make one is `detect`, so the unsafe calls it guards stay sound).
#[derive(Clone, Copy, Debug)]
pub(super) struct Loops {
    avx2: bool,
}

impl Loops {
    /// The AVX2 loops where the CPU has AVX2 and the environment does not set
    /// `ARVO_NO_AVX2` (for timing the SSE2 loops on the same build), else the SSE2 ones.
    pub(super) fn detect() -> Self {
        #[cfg(target_arch = "x86_64")]
        if std::env::var_os("ARVO_NO_AVX2").is_none() {
            return Loops {
                avx2: std::arch::is_x86_feature_detected!("avx2"),
            };
        }
        Loops { avx2: false }
    }
}

/// The nearest hit (t, primitive index in BVH order) of `ray` among the primitives `hit`
/// measures (infinite where one misses), or None; by `loops`' copy of the loop.
#[inline]
pub(super) fn closest<P>(
    loops: Loops,
    bvh: &CwBvh,
    prims: &[P],
    ray: Ray,
    hit: impl FnMut(&Ray, usize) -> f32,
) -> Option<(f32, u32)> {
    #[cfg(target_arch = "x86_64")]
    if loops.avx2 {
        // SAFETY: `Loops::detect` sets avx2 only where the CPU has AVX2
        return unsafe { closest_avx2(bvh, prims, ray, hit) };
    }
    let _ = loops;
    // SAFETY: not WIDE: SSE2 alone, which every x86-64 target has
    unsafe { closest_by::<false, P>(bvh, prims, ray, hit) }
}

/// `closest`, its node tests eight children wide in AVX2 and the rest (the primitives' tests
/// inlined into it) compiled for AVX2 too: the same floating-point operations in the same
/// order (no FMA), so the same hits.
///
/// # Safety
/// The CPU must have AVX2 (`is_x86_feature_detected!("avx2")`).
#[cfg(target_arch = "x86_64")]
#[target_feature(enable = "avx2")]
unsafe fn closest_avx2<P>(
    bvh: &CwBvh,
    prims: &[P],
    ray: Ray,
    hit: impl FnMut(&Ray, usize) -> f32,
) -> Option<(f32, u32)> {
    // SAFETY: the caller vouches for AVX2
    unsafe { closest_by::<true, P>(bvh, prims, ray, hit) }
}

/// `closest`, its node tests in AVX2 where `WIDE` (only in a function compiled for it).
///
/// # Safety
/// Where `WIDE`, the CPU must have AVX2.
#[inline(always)]
unsafe fn closest_by<const WIDE: bool, P>(
    bvh: &CwBvh,
    prims: &[P],
    mut ray: Ray,
    mut hit: impl FnMut(&Ray, usize) -> f32,
) -> Option<(f32, u32)> {
    let tmax = ray.tmax;
    let mut found = u32::MAX;
    let mut state = bvh.new_traversal(ray.direction);
    let mut node: &CwBvhNode;
    obvhs::traverse!(
        bvh,
        node,
        state,
        // SAFETY: where WIDE, this function's caller vouches for AVX2
        unsafe { fetched_hits::<WIDE, P>(bvh, prims, node, &ray, state.oct_inv4) },
        {
            let t = hit(&ray, state.primitive_id as usize);
            if t < ray.tmax {
                found = state.primitive_id;
                ray.tmax = t;
            }
        }
    );
    (ray.tmax < tmax).then_some((ray.tmax, found))
}

/// Whether `ray` meets any of the primitives `hit` measures nearer than its `tmax`; by
/// `loops`' copy of the loop.
#[inline]
pub(super) fn any<P>(
    loops: Loops,
    bvh: &CwBvh,
    prims: &[P],
    ray: Ray,
    hit: impl FnMut(&Ray, usize) -> f32,
) -> bool {
    #[cfg(target_arch = "x86_64")]
    if loops.avx2 {
        // SAFETY: `Loops::detect` sets avx2 only where the CPU has AVX2
        return unsafe { any_avx2(bvh, prims, ray, hit) };
    }
    let _ = loops;
    // SAFETY: not WIDE: SSE2 alone, which every x86-64 target has
    unsafe { any_by::<false, P>(bvh, prims, ray, hit) }
}

/// `any` compiled for AVX2, as `closest_avx2` is.
///
/// # Safety
/// The CPU must have AVX2 (`is_x86_feature_detected!("avx2")`).
#[cfg(target_arch = "x86_64")]
#[target_feature(enable = "avx2")]
unsafe fn any_avx2<P>(
    bvh: &CwBvh,
    prims: &[P],
    ray: Ray,
    hit: impl FnMut(&Ray, usize) -> f32,
) -> bool {
    // SAFETY: the caller vouches for AVX2
    unsafe { any_by::<true, P>(bvh, prims, ray, hit) }
}

/// `any`, its node tests in AVX2 where `WIDE` (only in a function compiled for it).
///
/// # Safety
/// Where `WIDE`, the CPU must have AVX2.
#[inline(always)]
unsafe fn any_by<const WIDE: bool, P>(
    bvh: &CwBvh,
    prims: &[P],
    ray: Ray,
    mut hit: impl FnMut(&Ray, usize) -> f32,
) -> bool {
    let mut state = bvh.new_traversal(ray.direction);
    let mut node: &CwBvhNode;
    let mut met = false;
    'traversal: {
        obvhs::traverse!(
            bvh,
            node,
            state,
            // SAFETY: where WIDE, this function's caller vouches for AVX2
            unsafe { fetched_hits::<WIDE, P>(bvh, prims, node, &ray, state.oct_inv4) },
            {
                if hit(&ray, state.primitive_id as usize) < ray.tmax {
                    met = true;
                    break 'traversal;
                }
            }
        );
    }
    met
}

/// The node test (`child_hits_in_order`), after asking the CPU to fetch what the hit children hold: an inner child's
/// node, a leaf's primitives in `prims` (BVH order). The traversal visits them a few steps
/// later, so their cache misses overlap the tests in between instead of stalling each step.
/// `WIDE`: the node test in AVX2 (only in a function compiled for it).
///
/// # Safety
/// Where `WIDE`, the CPU must have AVX2.
#[inline(always)]
unsafe fn fetched_hits<const WIDE: bool, P>(
    bvh: &CwBvh,
    prims: &[P],
    node: &CwBvhNode,
    ray: &Ray,
    oct_inv4: u32,
) -> u32 {
    #[cfg(target_arch = "x86_64")]
    let (hits, mut met) = match WIDE {
        // SAFETY: WIDE: the caller vouches for AVX2
        true => unsafe { child_hits_avx2(node, ray, oct_inv4) },
        false => child_hits_in_order(node, ray, oct_inv4),
    };
    #[cfg(not(target_arch = "x86_64"))]
    let (hits, mut met) = child_hits_in_order(node, ray, oct_inv4);
    while met != 0 {
        let meta = node.child_meta[met.trailing_zeros() as usize] as u32;
        met &= met - 1;
        if meta & 0b11000 == 0b11000 {
            // an inner child: its node follows those of the inner children before its slot
            let below = node.imask as u32 & ((1 << ((meta & 31) - 24)) - 1);
            prefetch(
                bvh.nodes.as_ptr(),
                (node.child_base_idx + below.count_ones()) as usize,
            );
        } else {
            // a leaf: its primitives from `meta`'s offset, as many as its unary count has bits
            let first = (node.primitive_base_idx + (meta & 31)) as usize;
            for k in 0..(meta >> 5).count_ones() as usize {
                prefetch(prims.as_ptr(), first + k);
            }
        }
    }
    hits
}

/// Asks the CPU to fetch the cache lines `items[i]` begins and ends in (a hint: it reads
/// nothing, and any address is allowed).
#[inline(always)]
fn prefetch<T>(items: *const T, i: usize) {
    #[cfg(target_arch = "x86_64")]
    // SAFETY: prefetching is a hint; it reads nothing and faults on no address
    unsafe {
        use std::arch::x86_64::{_MM_HINT_T0, _mm_prefetch};
        let at = items.wrapping_add(i).cast::<i8>();
        _mm_prefetch::<_MM_HINT_T0>(at);
        _mm_prefetch::<_MM_HINT_T0>(at.wrapping_add(size_of::<T>() - 1));
    }
    #[cfg(not(target_arch = "x86_64"))]
    let _ = (items, i);
}

/// Nearest distance a child box's entry may have (obvhs's traversal `EPSILON`).
pub(super) const NEAREST: f32 = 1e-4;

/// The hit mask of `node`'s children along `ray` that obvhs's `CwBvhNode::intersect_ray`
/// gives, bit for bit (the same products and sums of the same floats).
#[cfg(test)]
fn child_hits(node: &CwBvhNode, ray: &Ray, oct_inv4: u32) -> u32 {
    child_hits_in_order(node, ray, oct_inv4).0
}

/// The traversal's hit mask of `node`'s children along `ray` (obvhs's `intersect_ray`, bit for
/// bit), and the mask of the hit children in the node's own order (bit i: child i).
#[cfg(target_arch = "x86_64")]
#[inline(always)]
fn child_hits_in_order(node: &CwBvhNode, ray: &Ray, oct_inv4: u32) -> (u32, u32) {
    use std::arch::x86_64::*;
    let (scale, offset) = node_frame(node, ray);
    let [(near_x, far_x), (near_y, far_y), (near_z, far_z)] = planes(node, ray.direction);
    // SAFETY: these intrinsics need SSE2 alone, which every x86-64 target has
    let in_order = unsafe {
        // children 0-3 and 4-7 of an axis's planes, as floats (exact: they are bytes)
        let widen = |q: &[u8; 8]| {
            let zero = _mm_setzero_si128();
            let bytes = _mm_set_epi64x(0, i64::from_le_bytes(*q));
            let words = _mm_unpacklo_epi8(bytes, zero);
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
        mask(nx.0, ny.0, nz.0, fx.0, fy.0, fz.0) | mask(nx.1, ny.1, nz.1, fx.1, fy.1, fz.1) << 4
    };
    (hit_bits(node, in_order, oct_inv4), in_order)
}

/// `child_hits_in_order` in AVX2: all eight children in one register, with the same
/// products, sums, minima and maxima of the same floats as the SSE2 test (no FMA).
///
/// # Safety
/// The CPU must have AVX2.
#[cfg(target_arch = "x86_64")]
#[target_feature(enable = "avx2")]
#[inline]
unsafe fn child_hits_avx2(node: &CwBvhNode, ray: &Ray, oct_inv4: u32) -> (u32, u32) {
    use std::arch::x86_64::*;
    let (scale, offset) = node_frame(node, ray);
    let [(near_x, far_x), (near_y, far_y), (near_z, far_z)] = planes(node, ray.direction);
    // an axis's planes of the eight children as floats (exact: they are bytes), placed
    let at = |q: &[u8; 8], s: f32, o: f32| {
        let bytes = _mm_set_epi64x(0, i64::from_le_bytes(*q));
        let q = _mm256_cvtepi32_ps(_mm256_cvtepu8_epi32(bytes));
        _mm256_add_ps(_mm256_mul_ps(q, _mm256_set1_ps(s)), _mm256_set1_ps(o))
    };
    let (nx, fx) = (at(near_x, scale.x, offset.x), at(far_x, scale.x, offset.x));
    let (ny, fy) = (at(near_y, scale.y, offset.y), at(far_y, scale.y, offset.y));
    let (nz, fz) = (at(near_z, scale.z, offset.z), at(far_z, scale.z, offset.z));
    let tmin = _mm256_max_ps(nx, _mm256_max_ps(ny, nz));
    let tfar = _mm256_min_ps(fx, _mm256_min_ps(fy, fz));
    let tmin = _mm256_max_ps(tmin, _mm256_set1_ps(NEAREST));
    let tfar = _mm256_min_ps(tfar, _mm256_set1_ps(ray.tmax));
    let in_order = _mm256_movemask_ps(_mm256_cmp_ps::<_CMP_LE_OS>(tmin, tfar)) as u32;
    (hit_bits(node, in_order, oct_inv4), in_order)
}

/// The scale and offset that turn `node`'s quantized child planes into distances along `ray`.
#[cfg(target_arch = "x86_64")]
#[inline(always)]
fn node_frame(node: &CwBvhNode, ray: &Ray) -> (Vec3A, Vec3A) {
    let scale = node.compute_extent() * ray.inv_direction;
    (
        scale,
        (Vec3A::from(node.p) - ray.origin) * ray.inv_direction,
    )
}

/// `node`'s near and far child planes on each axis for a ray along `d`.
#[cfg(target_arch = "x86_64")]
#[inline(always)]
fn planes(node: &CwBvhNode, d: Vec3A) -> [(&[u8; 8], &[u8; 8]); 3] {
    let by = |negative: bool, min, max| if negative { (max, min) } else { (min, max) };
    [
        by(d.x < 0.0, &node.child_min_x, &node.child_max_x),
        by(d.y < 0.0, &node.child_min_y, &node.child_max_y),
        by(d.z < 0.0, &node.child_min_z, &node.child_max_z),
    ]
}

/// The traversal's hit mask (inner children in the high byte by the ray's octant, leaves'
/// primitives below) of the children hit, `in_order` (bit i: child i).
#[cfg(target_arch = "x86_64")]
#[inline(always)]
fn hit_bits(node: &CwBvhNode, in_order: u32, oct_inv4: u32) -> u32 {
    let (child_bits, bit_index) = node.get_child_and_index_bits(oct_inv4);
    let (mut hits, mut met) = (0, in_order);
    while met != 0 {
        let c = 8 * met.trailing_zeros();
        hits |= ((child_bits >> c) as u32 & 0xff) << ((bit_index >> c) as u32 & 0xff);
        met &= met - 1;
    }
    hits
}

/// `child_hits_in_order` off x86-64: obvhs's own test, and no children to prefetch.
#[cfg(not(target_arch = "x86_64"))]
#[inline(always)]
fn child_hits_in_order(node: &CwBvhNode, ray: &Ray, oct_inv4: u32) -> (u32, u32) {
    (node.intersect_ray(ray, oct_inv4), 0)
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::sampling::stream;
    use obvhs::{BvhBuildParams, cwbvh::builder::build_cwbvh};
    use rand::RngExt;

    #[test]
    fn child_hits_are_obvhs_node_tests_bit_for_bit() {
        // (and the AVX2 test the SSE2 one's, where the CPU has AVX2)
        // small boxes scattered in a cube, and rays of every kind through all the nodes:
        // random, axis-aligned (infinite inverses), with -0.0 components, short and long
        let mut rng = stream(3, 0);
        let mut r = || rng.random::<f32>();
        let boxes: Vec<obvhs::aabb::Aabb> = (0..3000)
            .map(|_| {
                let c = Vec3A::new(r(), r(), r()) * 4.0 - 2.0;
                let e = Vec3A::new(r(), r(), r()) * 0.05;
                obvhs::aabb::Aabb::new(c - e, c + e)
            })
            .collect();
        let bvh = build_cwbvh(
            &boxes,
            BvhBuildParams::medium_build(),
            &mut Default::default(),
        );
        // rays toward a box (so they meet nodes), from anywhere, and axis-aligned ones
        // (infinite inverses), one with a -0.0 component; every third ray short
        let mut rays: Vec<(Vec3A, Vec3A)> = (0..200)
            .map(|_| {
                let o = Vec3A::new(r(), r(), r()) * 8.0 - 4.0;
                let target = boxes[(r() * boxes.len() as f32) as usize % boxes.len()].center();
                (o, (target - o).normalize_or(Vec3A::X))
            })
            .collect();
        for d in [
            Vec3A::X,
            Vec3A::NEG_Y,
            Vec3A::Z,
            Vec3A::new(-0.0, -1.0, 0.0),
        ] {
            rays.push((boxes[7].center() - 3.0 * d, d));
        }
        let (mut tested, mut hit) = (0u64, 0u64);
        for (k, &(o, d)) in rays.iter().enumerate() {
            let tmax = if k % 3 == 0 { 1.5 } else { f32::INFINITY };
            let ray = Ray::new(o, d, 0.0, tmax);
            let oct = bvh.new_traversal(ray.direction).oct_inv4;
            for node in &bvh.nodes {
                let ours = child_hits(node, &ray, oct);
                assert_eq!(
                    ours,
                    node.intersect_ray(&ray, oct),
                    "direction {d}, node {node:?}"
                );
                #[cfg(target_arch = "x86_64")]
                if std::arch::is_x86_feature_detected!("avx2") {
                    // SAFETY: the CPU has AVX2
                    let wide = unsafe { child_hits_avx2(node, &ray, oct) };
                    assert_eq!(wide, child_hits_in_order(node, &ray, oct), "AVX2, {d}");
                }
                tested += 1;
                hit += (ours != 0) as u64;
            }
        }
        // every ray met the nodes down to its box at least, so many masks compared were not
        // empty
        assert!(
            hit > 3 * rays.len() as u64,
            "{hit} of {tested} node tests hit"
        );
    }
}
