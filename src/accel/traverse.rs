//! Closest-hit and any-hit traversal of an obvhs `CwBvh`: obvhs's own `traverse!` loop (so the
//! nodes and primitives are visited in its order, and every hit is the one its traversal
//! finds), with a faster test of a node's eight quantized child boxes: their bytes widened to
//! floats by SSE2 unpacks, eight at a time, where obvhs converts them one by one.

use glam::{UVec2, Vec3A};
use obvhs::{cwbvh::CwBvh, cwbvh::node::CwBvhNode, ray::Ray};

/// The nearest hit (t, primitive index in BVH order) of `ray` among the primitives `hit`
/// measures (infinite where one misses), or None.
#[inline]
pub(super) fn closest<P>(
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
        fetched_hits(bvh, prims, node, &ray, state.oct_inv4),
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

/// Whether `ray` meets any of the primitives `hit` measures nearer than its `tmax`.
#[inline]
pub(super) fn any<P>(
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
            fetched_hits(bvh, prims, node, &ray, state.oct_inv4),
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

/// `child_hits`, after asking the CPU to fetch what the hit children hold: an inner child's
/// node, a leaf's primitives in `prims` (BVH order). The traversal visits them a few steps
/// later, so their cache misses overlap the tests in between instead of stalling each step.
#[inline(always)]
fn fetched_hits<P>(bvh: &CwBvh, prims: &[P], node: &CwBvhNode, ray: &Ray, oct_inv4: u32) -> u32 {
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

/// `child_hits`, and the mask of the hit children in the node's own order (bit i: child i).
#[cfg(target_arch = "x86_64")]
#[inline(always)]
fn child_hits_in_order(node: &CwBvhNode, ray: &Ray, oct_inv4: u32) -> (u32, u32) {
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
    // SAFETY: these intrinsics need SSE2 alone, which every x86-64 target has
    unsafe {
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
        let in_order = mask(nx.0, ny.0, nz.0, fx.0, fy.0, fz.0)
            | mask(nx.1, ny.1, nz.1, fx.1, fy.1, fz.1) << 4;
        let (child_bits, bit_index) = node.get_child_and_index_bits(oct_inv4);
        let (mut hits, mut met) = (0, in_order);
        while met != 0 {
            let c = 8 * met.trailing_zeros();
            hits |= ((child_bits >> c) as u32 & 0xff) << ((bit_index >> c) as u32 & 0xff);
            met &= met - 1;
        }
        (hits, in_order)
    }
}

/// `child_hits` where there is no SSE2: obvhs's own test, and no children to prefetch.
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
