//! The film-area-weighted sum of a patch's texels under a polygon: rows and columns of grids
//! and cube faces, quadtree leaves, and mesh sub-triangles.

use super::polygon::Polygon;
use crate::lightmap::quadtree::{Node, Quadtree};
use crate::lightmap::{Chart, Layout, Mapping};
use glam::{DVec3, Vec3A};

/// Sum over the texels of `chart`'s patch under `poly` of film area x value.
pub(super) fn integrate(layout: &Layout, field: &[Vec3A], chart: &Chart, poly: &Polygon) -> DVec3 {
    let patch = &layout.patches[chart.patch];
    let texels = &field[patch.first..];
    let value = |t: usize| texels[t].as_dvec3();
    let mut sum = DVec3::ZERO;
    if let Some(tree) = &patch.tree {
        strips(poly, 1, tree.h, |row, band| {
            strips(band, 0, tree.w, |col, piece| {
                let root = (row * tree.w + col) as usize;
                descend(
                    tree,
                    root,
                    cell_rect(col, row, tree.w, tree.h),
                    piece,
                    &mut |t, a| sum += a * value(t),
                );
            })
        });
        return sum;
    }
    match patch.mapping {
        Mapping::Grid { w, h } | Mapping::CubeFace { n: w @ h } => {
            strips(poly, 1, h, |row, band| {
                strips(band, 0, w, |col, piece| {
                    sum += piece.area() * value((row * w + col) as usize)
                })
            });
        }
        Mapping::Triangles { n, .. } => {
            let first = (chart.local * n * n) as usize;
            let (nn, lower_cells) = (n as f64, (n * (n + 1) / 2) as usize);
            let row = |i: u32, len: u32| (i * len - i * i.saturating_sub(1) / 2) as usize;
            strips(poly, 0, n, |i, band| {
                strips(band, 1, n, |j, piece| {
                    if i + j > n - 1 {
                        return;
                    }
                    // b1 + b2 <= (i + j + 1) / n: the lower sub-triangle; above: the upper one
                    let s = (i + j + 1) as f64 / nn;
                    let lower = piece.clip([-1.0, -1.0, s]);
                    sum += lower.area() * value(first + row(i, n) + j as usize);
                    if i + j < n - 1 {
                        let upper = piece.clip([1.0, 1.0, -s]);
                        let t = first + lower_cells + row(i, n - 1) + j as usize;
                        sum += upper.area() * value(t);
                    }
                })
            });
        }
    }
    sum
}

/// Calls `f(k, piece)` for every band k/n <= u < (k+1)/n (`axis` 0; v for 1) that `poly`
/// reaches, with `poly`'s part in it.
fn strips(poly: &Polygon, axis: usize, n: u32, mut f: impl FnMut(u32, &Polygon)) {
    let (lo, hi) = poly.range(axis);
    let nf = n as f64;
    let first = ((lo * nf) as u32).min(n - 1);
    let last = ((hi * nf).ceil() as u32).clamp(first + 1, n);
    for k in first..last {
        let piece = poly.band(axis, k as f64 / nf, (k + 1) as f64 / nf);
        if piece.n >= 3 {
            f(k, &piece);
        }
    }
}

/// (u0, v0, u1, v1) of root cell (x, y) of a `w` x `h` grid.
fn cell_rect(x: u32, y: u32, w: u32, h: u32) -> [f64; 4] {
    let (w, h) = (w as f64, h as f64);
    [
        x as f64 / w,
        y as f64 / h,
        (x + 1) as f64 / w,
        (y + 1) as f64 / h,
    ]
}

/// Calls `leaf(texel, area)` for the leaves under `node` (covering `rect`) that `poly` (inside
/// `rect`) overlaps: each inner node's piece is cut at its midlines into its children's (where
/// it lies within one child, it goes down whole).
fn descend(
    tree: &Quadtree,
    node: usize,
    rect: [f64; 4],
    poly: &Polygon,
    leaf: &mut impl FnMut(usize, f64),
) {
    match tree.node(node) {
        Node::Leaf(t) => leaf(t, poly.area()),
        Node::Inner(first) => {
            let [u0, v0, u1, v1] = rect;
            let (um, vm) = (0.5 * (u0 + u1), 0.5 * (v0 + v1));
            let mut cuts = [Polygon::EMPTY; 4];
            let [below, above, left_cut, right_cut] = &mut cuts;
            let (lower, upper) = poly.split(1, vm, below, above);
            for (y, (band, lo, hi)) in [(lower, v0, vm), (upper, vm, v1)].into_iter().enumerate() {
                if band.n < 3 {
                    continue;
                }
                let (left, right) = band.split(0, um, left_cut, right_cut);
                for (x, (piece, l, r)) in [(left, u0, um), (right, um, u1)].into_iter().enumerate()
                {
                    if piece.n >= 3 {
                        descend(tree, first + x + 2 * y, [l, lo, r, hi], piece, leaf);
                    }
                }
            }
        }
    }
}
