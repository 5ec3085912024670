//! Exact coverage of a patch's texels by a polygon in the patch's (u, v): what a caustic
//! wavefront's beam spreads its flux over. The polygon is cut into pieces along texel lines,
//! each cut one pass over a piece's vertices that gives both sides (Sutherland–Hodgman
//! against axis-aligned lines, shoelace areas): grids and cube faces row by row and then
//! column by column, quadtrees down from the roots the polygon meets, each inner node's
//! piece cut at its midlines into its children's. So the cost is the texels covered plus the
//! polygon's perimeter.

use super::quadtree::{Cell, Node, Quadtree};
use super::{Layout, Mapping};

/// Vertices a triangle cut to a box may hold: each of the box's four sides adds at most one
/// (and 7 keeps a polygon under 128 bytes, which moves without a call to memcpy).
const MAX_VERTICES: usize = 7;

/// A convex polygon in (u, v).
#[derive(Clone, Copy)]
struct Polygon {
    v: [(f64, f64); MAX_VERTICES],
    n: usize,
}

/// The polygon of no vertices.
const EMPTY: Polygon = Polygon {
    v: [(0.0, 0.0); MAX_VERTICES],
    n: 0,
};

impl Polygon {
    /// The triangle `t`.
    fn triangle(t: [(f64, f64); 3]) -> Polygon {
        let mut p = EMPTY;
        p.v[..3].copy_from_slice(&t);
        p.n = 3;
        p
    }

    /// Adds vertex `a` (a convex polygon cut by a line never exceeds `MAX_VERTICES`).
    #[inline]
    fn push(&mut self, a: (f64, f64)) {
        if self.n < MAX_VERTICES {
            self.v[self.n] = a;
            self.n += 1;
        }
    }

    /// The parts below (`lo`) and above (`hi`) the line `AXIS = at` (0: u, 1: v), each empty
    /// where it has no area; `b` is the polygon's bounds, which spare the cut where it lies on
    /// one side. (Out-parameters: a pair of polygons would move by memcpy calls.)
    #[inline]
    fn split<const AXIS: usize>(&self, b: [f64; 4], at: f64, lo: &mut Polygon, hi: &mut Polygon) {
        (lo.n, hi.n) = (0, 0);
        if b[AXIS + 2] <= at {
            *lo = *self;
            return;
        }
        if b[AXIS] >= at {
            *hi = *self;
            return;
        }
        let side = |p: (f64, f64)| if AXIS == 0 { p.0 - at } else { p.1 - at };
        for i in 0..self.n {
            let j = if i + 1 == self.n { 0 } else { i + 1 };
            let (a, c) = (self.v[i], self.v[j]);
            let (da, dc) = (side(a), side(c));
            if da <= 0.0 {
                lo.push(a);
            }
            if da >= 0.0 {
                hi.push(a);
            }
            if (da < 0.0 && dc > 0.0) || (da > 0.0 && dc < 0.0) {
                let t = da / (da - dc);
                let x = (a.0 + t * (c.0 - a.0), a.1 + t * (c.1 - a.1));
                lo.push(x);
                hi.push(x);
            }
        }
        for p in [lo, hi] {
            if p.n < 3 {
                p.n = 0;
            }
        }
    }

    /// The part between the lines `AXIS = lo` and `AXIS = hi`, given its bounds `b`.
    #[inline]
    fn band<const AXIS: usize>(&self, b: [f64; 4], lo: f64, hi: f64) -> Polygon {
        let (mut below, mut above, mut inside) = (EMPTY, EMPTY, EMPTY);
        self.split::<AXIS>(b, lo, &mut below, &mut above);
        if above.n > 0 {
            above.split::<AXIS>(above.bounds(), hi, &mut inside, &mut below);
        }
        inside
    }

    /// The part inside the box `r` = [u0, v0, u1, v1], given its own bounds `b` (the polygon
    /// itself where they lie in the box and off its sides: every cut would hand it on whole).
    fn within(&self, b: [f64; 4], r: [f64; 4]) -> Polygon {
        let inside =
            |a: usize| b[a] >= r[a] && b[a + 2] <= r[a + 2] && b[a + 2] > r[a] && b[a] < r[a + 2];
        if inside(0) && inside(1) {
            return *self;
        }
        let p = self.band::<0>(b, r[0], r[2]);
        match p.n {
            0 => EMPTY,
            _ => p.band::<1>(p.bounds(), r[1], r[3]),
        }
    }

    /// Unsigned area (shoelace).
    fn area(&self) -> f64 {
        let mut a = 0.0;
        for i in 0..self.n {
            let j = if i + 1 == self.n { 0 } else { i + 1 };
            let (p, q) = (self.v[i], self.v[j]);
            a += p.0 * q.1 - q.0 * p.1;
        }
        0.5 * a.abs()
    }

    /// The (u, v) bounds: [u0, v0, u1, v1]. (By plain comparisons with the running bound
    /// first, one instruction each: they drop a NaN vertex as `f64::min` does, which costs
    /// four more.)
    fn bounds(&self) -> [f64; 4] {
        let (lower, upper) = (
            |a: f64, b: f64| if b < a { b } else { a },
            |a: f64, b: f64| if b > a { b } else { a },
        );
        self.v[..self.n].iter().fold(
            [
                f64::INFINITY,
                f64::INFINITY,
                f64::NEG_INFINITY,
                f64::NEG_INFINITY,
            ],
            |b, p| {
                [
                    lower(b[0], p.0),
                    lower(b[1], p.1),
                    upper(b[2], p.0),
                    upper(b[3], p.1),
                ]
            },
        )
    }
}

/// The texels of patch `patch` that the triangle `tri` (patch (u, v), either orientation)
/// covers, with the area of each piece in (u, v) units, into `out` (cleared first). False
/// where the patch's texels are neither a grid nor a quadtree (mesh sub-triangles): the
/// caller deposits at points there. A triangle outside the patch, or of no area, covers
/// nothing.
pub fn cover(
    layout: &Layout,
    patch: usize,
    tri: [(f64, f64); 3],
    out: &mut Vec<(usize, f64)>,
) -> bool {
    out.clear();
    let p = &layout.patches[patch];
    let grid = match p.mapping {
        Mapping::Grid { w, h } => Some((w, h)),
        Mapping::CubeFace { n } => Some((n, n)),
        Mapping::Triangles { .. } => None,
    };
    let whole = Polygon::triangle(tri);
    let poly = whole.within(whole.bounds(), [0.0, 0.0, 1.0, 1.0]);
    match (&p.tree, grid) {
        (None, None) => return false,
        _ if poly.n == 0 => {}
        (Some(tree), _) => cover_tree(tree, p.first, &poly, out),
        (None, Some(grid)) => cover_grid(grid, p.first, &poly, out),
    }
    true
}

/// The texels of a `w` x `h` grid (from `first` on) that `poly` (within the patch) covers,
/// with their areas: row by row, then column by column.
fn cover_grid((w, h): (u32, u32), first: usize, poly: &Polygon, out: &mut Vec<(usize, f64)>) {
    strips::<1>(poly, h, |y, row| {
        strips::<0>(row, w, |x, piece| {
            out.push((first + (y * w + x) as usize, piece.area()))
        })
    });
}

/// Cuts `poly` at the lines `AXIS = i / n` between its bounds, handing each of the `n`
/// strips it meets (their index and piece) to `each`: each cut takes its piece off what is
/// left, and the last strip takes the rest.
fn strips<const AXIS: usize>(poly: &Polygon, n: u32, mut each: impl FnMut(u32, &Polygon)) {
    let b = poly.bounds();
    let index = |x: f64| ((x * n as f64).floor().max(0.0) as u32).min(n - 1);
    let (i0, i1) = (index(b[AXIS]), index(b[AXIS + 2]));
    let (mut rest, mut piece, mut beyond) = (*poly, EMPTY, EMPTY);
    for i in i0..=i1 {
        if i == i1 {
            piece = rest;
        } else {
            let at = (i + 1) as f64 / n as f64;
            rest.split::<AXIS>(rest.bounds(), at, &mut piece, &mut beyond);
            rest = beyond;
        }
        if piece.n > 0 {
            each(i, &piece);
        }
    }
}

/// The leaves of `tree` (texels from `first` on) that `poly` (within the patch) covers,
/// with their areas: the roots its bounds meet, row by row, each down to its leaves.
fn cover_tree(tree: &Quadtree, first: usize, poly: &Polygon, out: &mut Vec<(usize, f64)>) {
    let b = poly.bounds();
    let range = |lo: f64, hi: f64, n: u32| {
        let at = |x: f64| ((x * n as f64).floor().max(0.0) as u32).min(n - 1);
        at(lo)..=at(hi)
    };
    for y in range(b[1], b[3], tree.h) {
        for x in range(b[0], b[2], tree.w) {
            let cell = Cell { depth: 0, x, y };
            let piece = poly.within(b, cell.rect(tree.w, tree.h));
            descend(tree, first, (y * tree.w + x) as usize, cell, &piece, out);
        }
    }
}

/// Hands the piece `poly` (within the cell of node `node` of `tree`) to the leaves under the
/// node: each inner node's piece is cut at its cell's midlines into its four children's.
/// Where the piece lies within one child, the cuts would hand it on whole, so it goes down
/// to the child uncut.
fn descend(
    tree: &Quadtree,
    first: usize,
    mut node: usize,
    mut cell: Cell,
    poly: &Polygon,
    out: &mut Vec<(usize, f64)>,
) {
    if poly.n == 0 {
        return;
    }
    let leaf = |texel: usize, out: &mut Vec<(usize, f64)>| {
        let area = poly.area();
        if area > 0.0 {
            out.push((first + texel, area));
        }
    };
    // most pieces reach a leaf at once, and a leaf needs no bounds
    if let Node::Leaf(texel) = tree.node(node) {
        return leaf(texel, out);
    }
    let b = poly.bounds();
    loop {
        let children = match tree.node(node) {
            Node::Leaf(texel) => return leaf(texel, out),
            Node::Inner(children) => children,
        };
        let r = cell.rect(tree.w, tree.h);
        let (mu, mv) = (0.5 * (r[0] + r[2]), 0.5 * (r[1] + r[3]));
        // the side of a midline the piece lies on, as `Polygon::split` decides it
        let side = |lo: f64, hi: f64, at: f64| match () {
            _ if hi <= at => Some(0),
            _ if lo >= at => Some(1),
            _ => None,
        };
        if let (Some(x), Some(y)) = (side(b[0], b[2], mu), side(b[1], b[3], mv)) {
            // (the child made in registers: picked from `children()`'s array, its words
            // were read back wider than they were written, and the load stalled)
            node = children + x + 2 * y;
            cell = cell.child(x + 2 * y);
            continue;
        }
        let (mut left, mut right) = (EMPTY, EMPTY);
        poly.split::<0>(b, mu, &mut left, &mut right);
        let [mut c00, mut c01, mut c10, mut c11] = [EMPTY; 4];
        if left.n > 0 {
            left.split::<1>(left.bounds(), mv, &mut c00, &mut c01);
        }
        if right.n > 0 {
            right.split::<1>(right.bounds(), mv, &mut c10, &mut c11);
        }
        for (q, piece) in [&c00, &c10, &c01, &c11].into_iter().enumerate() {
            if piece.n > 0 {
                descend(tree, first, children + q, cell.child(q), piece, out);
            }
        }
        return;
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn a_tree_hands_each_leaf_the_triangles_exact_overlap() {
        // leaves of depths 0 to 3 over 3 x 2 roots: each leaf's piece, cut down the tree,
        // is the triangle clipped to the leaf's rect directly
        let tree = Quadtree::from_splits(3, 2, |c| c.depth < 3 && (c.x + 2 * c.y) % 3 != 1);
        let tri = Polygon::triangle([(0.13, 0.21), (0.87, 0.34), (0.41, 0.95)]);
        let mut out = Vec::new();
        cover_tree(&tree, 10, &tri, &mut out);
        let cells = tree.leaf_cells();
        let mut want = vec![0.0; cells.len()];
        for (l, c) in cells.iter().enumerate() {
            want[l] = tri.within(tri.bounds(), c.rect(3, 2)).area();
        }
        let mut got = vec![0.0; cells.len()];
        for &(t, a) in &out {
            got[t - 10] += a;
        }
        assert!(cells.iter().map(|c| c.depth).max() == Some(3));
        for (l, (g, w)) in got.iter().zip(&want).enumerate() {
            assert!((g - w).abs() < 1e-12, "leaf {l}: {g} against {w}");
        }
        let sum: f64 = got.iter().sum();
        assert!(
            (sum - tri.area()).abs() < 1e-12,
            "{sum} against {}",
            tri.area()
        );
    }

    #[test]
    fn a_grid_hands_each_texel_the_triangles_exact_overlap() {
        let tri = Polygon::triangle([(0.13, 0.21), (0.87, 0.34), (0.41, 0.95)]);
        let (w, h) = (5u32, 7u32);
        let mut out = Vec::new();
        cover_grid((w, h), 0, &tri, &mut out);
        let mut got = vec![0.0; (w * h) as usize];
        for &(t, a) in &out {
            got[t] += a;
        }
        for (t, g) in got.iter().enumerate() {
            let (x, y) = (t as u32 % w, t as u32 / w);
            let r = [x, y, x + 1, y + 1].map(|k| k as f64);
            let r = [
                r[0] / w as f64,
                r[1] / h as f64,
                r[2] / w as f64,
                r[3] / h as f64,
            ];
            let want = tri.within(tri.bounds(), r).area();
            assert!((g - want).abs() < 1e-12, "texel {t}: {g} against {want}");
        }
    }

    #[test]
    fn pieces_of_a_clipped_triangle_add_up_to_its_area() {
        let tri = Polygon::triangle([(0.13, 0.21), (0.87, 0.34), (0.41, 0.95)]);
        let whole = tri.area();
        let mut sum = 0.0;
        for y in 0..7 {
            for x in 0..5 {
                let r = [
                    x as f64 / 5.0,
                    y as f64 / 7.0,
                    (x + 1) as f64 / 5.0,
                    (y + 1) as f64 / 7.0,
                ];
                sum += tri.within(tri.bounds(), r).area();
            }
        }
        assert!(
            (sum - whole).abs() < 1e-12 * whole.max(1.0),
            "{sum} vs {whole}"
        );
    }
}
