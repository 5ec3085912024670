//! Exact coverage of a patch's texels by a polygon in the patch's (u, v): what a caustic
//! wavefront's beam spreads its flux over. Grids and cube faces are clipped row by row and
//! then column by column, quadtrees node by node (Sutherland–Hodgman against axis-aligned
//! lines, shoelace areas), so the cost is the texels covered plus the polygon's perimeter.

use super::{Layout, Mapping};

/// Vertices a clipped triangle may hold: each of the four sides of a box adds at most one.
const MAX_VERTICES: usize = 8;

/// A convex polygon in (u, v).
#[derive(Clone, Copy)]
struct Polygon {
    v: [(f64, f64); MAX_VERTICES],
    n: usize,
}

impl Polygon {
    /// The triangle `t`.
    fn triangle(t: [(f64, f64); 3]) -> Polygon {
        let mut v = [(0.0, 0.0); MAX_VERTICES];
        v[..3].copy_from_slice(&t);
        Polygon { v, n: 3 }
    }

    /// The part on the kept side of the line `AXIS = at` (0: u, 1: v; `ABOVE`: keep the
    /// coordinates >= at).
    #[inline]
    fn clip<const AXIS: usize, const ABOVE: bool>(&self, at: f64) -> Polygon {
        let side = |p: (f64, f64)| {
            let x = if AXIS == 0 { p.0 } else { p.1 };
            if ABOVE { x - at } else { at - x }
        };
        let mut out = Polygon {
            v: [(0.0, 0.0); MAX_VERTICES],
            n: 0,
        };
        for i in 0..self.n {
            let j = if i + 1 == self.n { 0 } else { i + 1 };
            let (a, b) = (self.v[i], self.v[j]);
            let (da, db) = (side(a), side(b));
            if da >= 0.0 && out.n < MAX_VERTICES {
                out.v[out.n] = a;
                out.n += 1;
            }
            if ((da > 0.0 && db < 0.0) || (da < 0.0 && db > 0.0)) && out.n < MAX_VERTICES {
                let t = da / (da - db);
                out.v[out.n] = (a.0 + t * (b.0 - a.0), a.1 + t * (b.1 - a.1));
                out.n += 1;
            }
        }
        if out.n < 3 {
            out.n = 0;
        }
        out
    }

    /// The part between the lines `AXIS = lo` and `AXIS = hi`; itself where its bounds `b`
    /// lie between them already (clipping would keep every vertex as it is).
    #[inline]
    fn band<const AXIS: usize>(&self, b: [f64; 4], lo: f64, hi: f64) -> Polygon {
        if b[AXIS] >= lo && b[AXIS + 2] <= hi {
            *self
        } else {
            self.clip::<AXIS, true>(lo).clip::<AXIS, false>(hi)
        }
    }

    /// The part inside the box `r` = [u0, v0, u1, v1], given its own bounds `b`.
    fn within(&self, b: [f64; 4], r: [f64; 4]) -> Polygon {
        let p = self.band::<0>(b, r[0], r[2]);
        p.clip::<1, true>(r[1]).clip::<1, false>(r[3])
    }

    /// Unsigned area (shoelace).
    fn area(&self) -> f64 {
        let mut a = 0.0;
        for i in 0..self.n {
            let (p, q) = (self.v[i], self.v[(i + 1) % self.n]);
            a += p.0 * q.1 - q.0 * p.1;
        }
        0.5 * a.abs()
    }

    /// The (u, v) bounds: [u0, v0, u1, v1].
    fn bounds(&self) -> [f64; 4] {
        self.v[..self.n].iter().fold(
            [
                f64::INFINITY,
                f64::INFINITY,
                f64::NEG_INFINITY,
                f64::NEG_INFINITY,
            ],
            |b, p| [b[0].min(p.0), b[1].min(p.1), b[2].max(p.0), b[3].max(p.1)],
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
    let (w, h) = match p.mapping {
        _ if p.tree.is_some() => (1, 1),
        Mapping::Grid { w, h } => (w, h),
        Mapping::CubeFace { n } => (n, n),
        Mapping::Triangles { .. } => return false,
    };
    let whole = Polygon::triangle(tri);
    let poly = whole.band::<0>(whole.bounds(), 0.0, 1.0);
    let poly = poly.band::<1>(poly.bounds(), 0.0, 1.0);
    if poly.n == 0 {
        return true;
    }
    let b = poly.bounds();
    let inside = |r: [f64; 4]| b[0] >= r[0] && b[2] <= r[2] && b[1] >= r[1] && b[3] <= r[3];
    if let Some(tree) = &p.tree {
        // most beams lie in one leaf; else only the leaves the bounds meet are clipped
        let centre = (0.5 * (b[0] + b[2]) as f32, 0.5 * (b[1] + b[3]) as f32);
        let (leaf, r) = tree.leaf_rect(centre.0, centre.1);
        if inside(r) {
            out.push((p.first + leaf, poly.area()));
            return true;
        }
        tree.visit_near(b, |r, leaf| {
            let meets = b[0] < r[2] && b[2] > r[0] && b[1] < r[3] && b[3] > r[1];
            if let (true, Some(l)) = (meets, leaf) {
                let area = if inside(r) {
                    poly.area()
                } else {
                    poly.within(b, r).area()
                };
                if area > 0.0 {
                    out.push((p.first + l, area));
                }
            }
            meets
        });
        return true;
    }
    let index = |x: f64, n: u32| ((x * n as f64).floor().max(0.0) as u32).min(n - 1);
    for y in index(b[1], h)..=index(b[3], h) {
        let row = poly.band::<1>(b, y as f64 / h as f64, (y + 1) as f64 / h as f64);
        if row.n == 0 {
            continue;
        }
        let rb = row.bounds();
        for x in index(rb[0], w)..=index(rb[2], w) {
            let piece = row.band::<0>(rb, x as f64 / w as f64, (x + 1) as f64 / w as f64);
            if piece.n > 0 {
                out.push((p.first + (y * w + x) as usize, piece.area()));
            }
        }
    }
    true
}

#[cfg(test)]
mod tests {
    use super::*;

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
