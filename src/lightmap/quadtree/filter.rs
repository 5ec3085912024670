//! Reading a per-leaf field at a point: within a level bilinear between the centres of the
//! level's virtual grid, never across a refinement boundary (`filtered`), or carried across
//! one (`smooth`).

use super::{LEAF, Quadtree};
use glam::Vec3A;

impl Quadtree {
    /// Value of a per-leaf `field` at (u, v): bilinear between the centres of a virtual grid
    /// at the level of the leaf holding (u, v), each centre reading the leaf under it if that
    /// leaf is of the same level and the own leaf's value if not (clamped at the patch edges).
    /// So light is interpolated within a level but never carried across a refinement
    /// boundary, which the refinement put where the light changes. Where the tree is uniform
    /// this is the fixed grid's filter.
    #[inline]
    pub fn filtered(&self, field: &[Vec3A], u: f32, v: f32) -> Vec3A {
        let own = self.descend(u, v);
        self.bilinear(field, u, v, own, Edge::Clamp, |_, _, cu, cv| {
            let (slot, d) = self.descend(cu, cv);
            self.leaf_value(field, if d == own.1 { slot } else { own.0 })
        })
    }

    /// Value of a per-leaf `field` at (u, v) for light that is smooth everywhere (indirect
    /// light): bilinear between the centres of a virtual grid at the own leaf's level as in
    /// `filtered`, but carried across refinement boundaries: a centre in finer leaves reads
    /// their mean, and one in a coarser leaf reads that leaf's own interpolation there, so a
    /// field linear across a boundary is reproduced on both sides of it. Toward the patch's
    /// edges the field is extended linearly from the last two centres (`Edge::Extend`).
    #[inline]
    pub fn smooth(&self, field: &[Vec3A], u: f32, v: f32) -> Vec3A {
        self.smooth_from(field, u, v, self.descend(u, v))
    }

    /// `smooth` at (u, v) with the leaf `own` holding it (and its level) found.
    fn smooth_from(&self, field: &[Vec3A], u: f32, v: f32, own: (usize, u32)) -> Vec3A {
        self.bilinear(field, u, v, own, Edge::Extend, |_, _, cu, cv| {
            self.smooth_corner(field, cu, cv, own.1)
        })
    }

    /// What `smooth` reads at the centre (cu, cv) of a cell of level `depth`'s virtual grid:
    /// the mean of the finer leaves there, or a coarser leaf's own interpolation.
    fn smooth_corner(&self, field: &[Vec3A], cu: f32, cv: f32, depth: u32) -> Vec3A {
        match self.descend_to(cu, cv, depth) {
            (slot, d) if d < depth => self.smooth_from(field, cu, cv, (slot, d)),
            (slot, _) => self.mean(field, slot),
        }
    }

    /// Every value `smooth` reads at the corners of its bilinear on `field` (each level's
    /// virtual grid centres, down to the deepest leaves), or None where that would be more
    /// than `CORNERS_PER_LEAF` values a leaf (at least `MIN_CORNERS`, at most `MAX_CORNERS`).
    pub fn smooth_corners(&self, field: &[Vec3A]) -> Option<SmoothCorners> {
        let deepest = self.depth();
        let cells = |d: u32| ((self.w as usize) << d) * ((self.h as usize) << d);
        let most = (CORNERS_PER_LEAF * self.leaves()).clamp(MIN_CORNERS, MAX_CORNERS);
        if (0..=deepest).map(cells).sum::<usize>() > most {
            return None;
        }
        let levels = (0..=deepest)
            .map(|d| {
                let (nw, nh) = (self.w << d, self.h << d);
                (0..nw * nh)
                    .map(|k| {
                        let (x, y) = (k % nw, k / nw);
                        let (cu, cv) = ((x as f32 + 0.5) / nw as f32, (y as f32 + 0.5) / nh as f32);
                        self.smooth_corner(field, cu, cv, d)
                    })
                    .collect()
            })
            .collect();
        Some(SmoothCorners(levels))
    }

    /// `smooth` on the field whose corner values `corners` holds: the same value, with one
    /// descent (the own leaf's) instead of one per corner and those corners' own.
    #[inline]
    pub fn smooth_with(&self, field: &[Vec3A], corners: &SmoothCorners, u: f32, v: f32) -> Vec3A {
        let own = self.descend(u, v);
        let level = &corners.0[own.1 as usize];
        let nw = self.w << own.1;
        self.bilinear(field, u, v, own, Edge::Extend, |x, y, _, _| {
            level[(y * nw + x) as usize]
        })
    }

    /// The field's value at leaf node `slot`.
    #[inline]
    fn leaf_value(&self, field: &[Vec3A], slot: usize) -> Vec3A {
        field[(self.nodes[slot] & !LEAF) as usize]
    }

    /// The mean of the field over node `slot`'s cell: its leaf's value, or its children's mean.
    fn mean(&self, field: &[Vec3A], slot: usize) -> Vec3A {
        let node = self.nodes[slot];
        if node & LEAF != 0 {
            return field[(node & !LEAF) as usize];
        }
        (0..4)
            .map(|q| self.mean(field, (node + q) as usize))
            .sum::<Vec3A>()
            * 0.25
    }

    /// `filtered` at each of `points` into `out`: points near each other (a film cell's
    /// quarters) share their descents, each node found once.
    pub fn filtered_near(&self, field: &[Vec3A], points: &[(f32, f32)], out: &mut [Vec3A]) {
        // descents already made: the centre they were made at -> (node, its level)
        let mut seen = [((0.0f32, 0.0f32), (0usize, 0u32)); 16];
        let mut known = 0;
        let mut last: Option<(u32, u32, (usize, u32))> = None;
        for (&(u, v), out) in points.iter().zip(out) {
            // the own leaf: the last one again if (u, v) is in its cell at its level
            let own = match last {
                Some((ox, oy, own)) if self.level_cell(u, v, own.1) == (ox, oy) => own,
                _ => self.descend(u, v),
            };
            let (ox, oy) = self.level_cell(u, v, own.1);
            last = Some((ox, oy, own));
            *out = self.bilinear(field, u, v, own, Edge::Clamp, |_, _, cu, cv| {
                let found = match seen[..known].iter().find(|s| s.0 == (cu, cv)) {
                    Some((_, found)) => *found,
                    None => {
                        let found = self.descend(cu, cv);
                        if known < seen.len() {
                            seen[known] = ((cu, cv), found);
                            known += 1;
                        }
                        found
                    }
                };
                self.leaf_value(field, if found.1 == own.1 { found.0 } else { own.0 })
            });
        }
    }

    /// The cell holding (u, v) on the virtual grid of level `depth`.
    #[inline]
    pub(super) fn level_cell(&self, u: f32, v: f32, depth: u32) -> (u32, u32) {
        let cell = |x: f32, n: u32| ((x.max(0.0) * n as f32) as u32).min(n - 1);
        (cell(u, self.w << depth), cell(v, self.h << depth))
    }

    /// Bilinear at (u, v) between the centres of the virtual grid at the level of its own
    /// leaf `(own, depth)`, `corner(x, y, u, v)` giving the value at another centre (its
    /// indices on that grid and its coordinates); `edge` says what happens beyond the
    /// outermost centres.
    #[inline(always)]
    fn bilinear(
        &self,
        field: &[Vec3A],
        u: f32,
        v: f32,
        (own, depth): (usize, u32),
        edge: Edge,
        mut corner: impl FnMut(u32, u32, f32, f32) -> Vec3A,
    ) -> Vec3A {
        let (nw, nh) = (self.w << depth, self.h << depth);
        let ((x0, x1, tx), (y0, y1, ty)) = (edge.centres(u, nw), edge.centres(v, nh));
        // the own leaf's cell at this level is one of the four corners: no descent for it
        let (ox, oy) = self.level_cell(u, v, depth);
        let mut at = |x: u32, y: u32| {
            if (x, y) == (ox, oy) {
                return self.leaf_value(field, own);
            }
            corner(
                x,
                y,
                (x as f32 + 0.5) / nw as f32,
                (y as f32 + 0.5) / nh as f32,
            )
        };
        let top = at(x0, y0) * (1.0 - tx) + at(x1, y0) * tx;
        let bottom = at(x0, y1) * (1.0 - tx) + at(x1, y1) * tx;
        edge.finish(top * (1.0 - ty) + bottom * ty)
    }
}

/// Corner values a tree's leaf may cost in `Quadtree::smooth_corners` (an indirect tree of
/// 342 leaves 6 levels deep needs 96 a leaf: 32,766 values, 0.5 MB)...
const CORNERS_PER_LEAF: usize = 128;
/// ... but a small tree may take this many ...
const MIN_CORNERS: usize = 1 << 16;
/// ... and no tree more than this many (16 MB).
const MAX_CORNERS: usize = 1 << 20;

/// The values a tree's smooth filter reads at its corners, level by level (row-major on each
/// level's virtual grid), for one field (`Quadtree::smooth_corners`).
#[derive(Clone, Debug)]
pub struct SmoothCorners(Vec<Vec<Vec3A>>);

/// What bilinear interpolation between cell centres does beyond the outermost centres.
#[derive(Clone, Copy, Debug, PartialEq)]
pub enum Edge {
    /// Holds the outermost centre's value (light that may end sharply at an edge: caustics).
    Clamp,
    /// Extends the line through the last two centres, kept non-negative (smooth light, whose
    /// slope toward an edge a clamp would flatten into a bias).
    Extend,
}

impl Edge {
    /// The two centres (indices of `n` cells across [0, 1]) that interpolate coordinate `t`,
    /// and the weight of the second.
    #[inline(always)]
    pub fn centres(self, t: f32, n: u32) -> (u32, u32, f32) {
        let f = t.clamp(0.0, 1.0) * n as f32 - 0.5;
        match self {
            Edge::Extend if n >= 2 => {
                let i = (f.floor() as i64).clamp(0, n as i64 - 2) as u32;
                (i, i + 1, f - i as f32)
            }
            _ => {
                let f = f.clamp(0.0, (n - 1) as f32);
                let i = f as u32;
                (i, (i + 1).min(n - 1), f - i as f32)
            }
        }
    }

    /// The interpolated value, kept non-negative where extended.
    #[inline(always)]
    pub fn finish(self, value: Vec3A) -> Vec3A {
        match self {
            Edge::Clamp => value,
            Edge::Extend => value.max(Vec3A::ZERO),
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn the_filter_is_bilinear_within_a_level_and_stops_at_refinement_boundaries() {
        let t = Quadtree::from_splits(1, 1, |c| c.depth < 2);
        let cells = t.leaf_cells();
        // a field linear in u: the filter reproduces it between the centres
        let field: Vec<Vec3A> = cells
            .iter()
            .map(|c| Vec3A::splat((c.x as f32 + 0.5) / 4.0))
            .collect();
        for u in [0.2f32, 0.4, 0.55, 0.8] {
            let e = t.filtered(&field, u, 0.3).x;
            assert!((e - u).abs() < 1e-5, "{u}: {e}");
        }
        // a bright finer cell beside coarse dark leaves: none of its light crosses over
        let t = Quadtree::from_splits(2, 1, |c| c.depth == 0 && c.x == 1);
        let cells = t.leaf_cells();
        let field: Vec<Vec3A> = cells
            .iter()
            .map(|c| Vec3A::splat(if c.depth == 1 && c.x == 2 { 100.0 } else { 0.0 }))
            .collect();
        for u in [0.1f32, 0.3, 0.49] {
            assert_eq!(t.filtered(&field, u, 0.3).x, 0.0, "{u}");
        }
        // within the finer level it is interpolated
        let e = t.filtered(&field, 0.74, 0.25).x;
        assert!(e > 0.0 && e < 100.0, "{e}");
    }

    #[test]
    fn the_smooth_filter_carries_a_linear_field_across_refinement_boundaries() {
        // leaves of three levels (a root beside a level-2 leaf) holding the means of a field
        // linear in u and v
        let t = Quadtree::from_splits(2, 2, |c| {
            matches!((c.depth, c.x, c.y), (0, 1, 0) | (0, 1, 1) | (1, 2, 1))
        });
        let f = |u: f32, v: f32| 1.0 + 2.0 * u - 0.5 * v;
        let field: Vec<Vec3A> = t
            .leaf_cells()
            .iter()
            .map(|c| {
                let r = c.rect(t.w, t.h);
                Vec3A::splat(f(0.5 * (r[0] + r[2]) as f32, 0.5 * (r[1] + r[3]) as f32))
            })
            .collect();
        let (mut worst, mut worst_filtered) = (0f32, 0f32);
        for i in 0..=40 {
            for k in 0..=40 {
                let (u, v) = (i as f32 / 40.0, k as f32 / 40.0);
                worst = worst.max((t.smooth(&field, u, v).x - f(u, v)).abs());
                worst_filtered = worst_filtered.max((t.filtered(&field, u, v).x - f(u, v)).abs());
            }
        }
        // edges included (extended linearly); the level-bound filter misses by a coarse
        // leaf's slope
        assert!(worst < 1e-5, "smooth misses the linear field by {worst}");
        assert!(worst_filtered > 0.1, "{worst_filtered}");
    }

    #[test]
    fn smooth_corners_read_what_the_smooth_filter_reads() {
        // leaves of depths 0 to 3, a field that is far from linear: every reading through the
        // table is the recursive filter's, to the bit
        let t = Quadtree::from_splits(3, 2, |c| {
            c.depth < 3 && (c.x * 7 + c.y * 3 + c.depth) % 4 != 1
        });
        let field: Vec<Vec3A> = (0..t.leaves())
            .map(|i| Vec3A::new((i * 37 % 11) as f32, (i * i % 7) as f32 + 0.5, i as f32))
            .collect();
        let corners = t
            .smooth_corners(&field)
            .expect("a small tree's corners fit");
        assert!(t.leaf_cells().iter().any(|c| c.depth == 3));
        for i in 0..=60 {
            for k in 0..=60 {
                let (u, v) = (i as f32 / 60.0, k as f32 / 60.0);
                let (want, got) = (
                    t.smooth(&field, u, v),
                    t.smooth_with(&field, &corners, u, v),
                );
                assert_eq!(
                    want.to_array().map(f32::to_bits),
                    got.to_array().map(f32::to_bits),
                    "({u}, {v})"
                );
            }
        }
    }
}
