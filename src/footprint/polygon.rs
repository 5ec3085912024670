//! Convex polygons on the film carrying a chart's homogeneous (U, V, W): Sutherland–Hodgman
//! clipping against half-planes in (U, V, W), bands of u or v, and shoelace areas.

use std::borrow::Cow;

/// Vertices a clipped polygon may hold: a texel's piece is the square cell cut by the domain
/// (at most 4 edges), one rectangle (4) and a mesh sub-triangle's diagonal (1), and no clip of
/// a convex polygon against a half-plane adds more than one vertex.
const MAX_VERTICES: usize = 16;

/// The half-planes k . (U, V, W) >= 0 of the unit square: 0 <= u, v <= 1.
pub(super) const SQUARE: [[f64; 3]; 4] = [
    [1.0, 0.0, 0.0],
    [-1.0, 0.0, 1.0],
    [0.0, 1.0, 0.0],
    [0.0, -1.0, 1.0],
];
/// The half-planes of the barycentric triangle: u, v >= 0, u + v <= 1.
pub(super) const TRIANGLE: [[f64; 3]; 3] = [[1.0, 0.0, 0.0], [0.0, 1.0, 0.0], [-1.0, -1.0, 1.0]];

/// A convex polygon on the film: each vertex is (x, y, U, V, W), film position (pixels) and
/// the chart's homogeneous coordinates there, all affine in film position so that clipping
/// interpolates them exactly.
#[derive(Clone, Copy)]
pub(super) struct Polygon {
    pub(super) v: [[f64; 5]; MAX_VERTICES],
    pub(super) n: usize,
}

impl Polygon {
    pub(super) const EMPTY: Polygon = Polygon {
        v: [[0.0; 5]; MAX_VERTICES],
        n: 0,
    };

    pub(super) fn push(&mut self, p: [f64; 5]) {
        debug_assert!(self.n < MAX_VERTICES, "clipped polygon overflow");
        if self.n < MAX_VERTICES {
            self.v[self.n] = p;
            self.n += 1;
        }
    }

    /// The part where k . (U, V, W) >= 0. A vertex on the line is kept once and no
    /// crossing is made there, so clips against lines through vertices add no duplicates.
    /// Borrowed where the part is the polygon itself or nothing, as the cut would make it.
    pub(super) fn clip(&self, k: [f64; 3]) -> Cow<'_, Polygon> {
        let side = |p: &[f64; 5]| k[0] * p[2] + k[1] * p[3] + k[2] * p[4];
        // no vertex on the far side: every one is kept and none is made; none on the near
        // side and fewer than 3 on the line: too few are kept for an area
        let (mut near, mut on, mut far) = (false, 0, false);
        for p in &self.v[..self.n] {
            let s = side(p);
            if s > 0.0 {
                near = true;
            } else if s == 0.0 {
                on += 1;
            } else {
                far = true;
            }
        }
        if self.n < 3 || (!near && on < 3) {
            return Cow::Borrowed(&Polygon::EMPTY);
        }
        if !far {
            return Cow::Borrowed(self);
        }
        let mut out = Polygon::EMPTY;
        for i in 0..self.n {
            let (a, b) = (self.v[i], self.v[(i + 1) % self.n]);
            let (da, db) = (side(&a), side(&b));
            if da >= 0.0 {
                out.push(a);
            }
            if (da > 0.0 && db < 0.0) || (da < 0.0 && db > 0.0) {
                let t = da / (da - db);
                out.push(std::array::from_fn(|j| a[j] + t * (b[j] - a[j])));
            }
        }
        if out.n < 3 {
            out.n = 0;
        }
        Cow::Owned(out)
    }

    /// The part with lo <= u <= hi (`axis` 0) or lo <= v <= hi (`axis` 1).
    pub(super) fn band(&self, axis: usize, lo: f64, hi: f64) -> Cow<'_, Polygon> {
        let (mut above, mut below) = ([0.0; 3], [0.0; 3]);
        (above[axis], above[2]) = (1.0, -lo);
        (below[axis], below[2]) = (-1.0, hi);
        match self.clip(above) {
            Cow::Borrowed(p) => p.clip(below),
            Cow::Owned(p) => Cow::Owned(p.clip(below).into_owned()),
        }
    }

    /// The parts with u <= at and u >= at (`axis` 0; v for 1), cut in one pass over the
    /// vertices: a vertex on the line goes to both, a crossing is made once for both. Each is
    /// the polygon itself where it lies on that side, nothing where it lies on the other, or
    /// else cut into `lo` or `hi` (so that no polygon is moved).
    pub(super) fn split<'a>(
        &'a self,
        axis: usize,
        at: f64,
        lo: &'a mut Polygon,
        hi: &'a mut Polygon,
    ) -> (&'a Polygon, &'a Polygon) {
        let side = |p: &[f64; 5]| p[2 + axis] - at * p[4];
        let (mut below, mut above) = (false, false);
        for p in &self.v[..self.n] {
            let s = side(p);
            below |= s < 0.0;
            above |= s > 0.0;
        }
        const EMPTY: &Polygon = &Polygon::EMPTY;
        match (below, above) {
            _ if self.n < 3 => return (EMPTY, EMPTY),
            (false, false) => return (EMPTY, EMPTY),
            (true, false) => return (self, EMPTY),
            (false, true) => return (EMPTY, self),
            (true, true) => {}
        }
        (lo.n, hi.n) = (0, 0);
        for i in 0..self.n {
            let (a, b) = (self.v[i], self.v[(i + 1) % self.n]);
            let (da, db) = (side(&a), side(&b));
            if da <= 0.0 {
                lo.push(a);
            }
            if da >= 0.0 {
                hi.push(a);
            }
            if (da > 0.0 && db < 0.0) || (da < 0.0 && db > 0.0) {
                let t = da / (da - db);
                let x = std::array::from_fn(|j| a[j] + t * (b[j] - a[j]));
                lo.push(x);
                hi.push(x);
            }
        }
        for p in [&mut *lo, &mut *hi] {
            if p.n < 3 {
                p.n = 0;
            }
        }
        (lo, hi)
    }

    /// Film area (pixels^2), by the shoelace formula.
    pub(super) fn area(&self) -> f64 {
        let mut twice = 0.0;
        for i in 0..self.n {
            let (a, b) = (self.v[i], self.v[(i + 1) % self.n]);
            twice += a[0] * b[1] - b[0] * a[1];
        }
        0.5 * twice.abs()
    }

    /// Smallest and largest u (`axis` 0) or v (1) over the vertices, within [0, 1].
    pub(super) fn range(&self, axis: usize) -> (f64, f64) {
        let (mut lo, mut hi) = (1.0f64, 0.0f64);
        for p in &self.v[..self.n] {
            let c = if p[4] > 0.0 {
                (p[2 + axis] / p[4]).clamp(0.0, 1.0)
            } else {
                // at the horizon (only where the domain cut the polygon to a point there)
                0.5
            };
            (lo, hi) = (lo.min(c), hi.max(c));
        }
        (lo, hi)
    }

    /// The vertices' mean: a point inside (the polygon is convex).
    pub(super) fn centre(&self) -> (f64, f64) {
        let n = self.n.max(1) as f64;
        let (sx, sy) = self.v[..self.n]
            .iter()
            .fold((0.0, 0.0), |(x, y), p| (x + p[0], y + p[1]));
        (sx / n, sy / n)
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    /// The film square [0, 1]^2 with (U, V, W) = (x, y, 1): a fronto-parallel chart.
    fn unit() -> Polygon {
        let mut p = Polygon::EMPTY;
        for (x, y) in [(0.0, 0.0), (1.0, 0.0), (1.0, 1.0), (0.0, 1.0)] {
            p.push([x, y, x, y, 1.0]);
        }
        p
    }

    #[test]
    fn bands_and_diagonals_split_the_area_exactly() {
        let p = unit();
        assert_eq!(p.area(), 1.0);
        let band = p.band(0, 0.25, 0.75);
        assert!((band.area() - 0.5).abs() < 1e-15);
        // the two halves of the diagonal u + v = 1 share it: no vertex twice
        let (lower, upper) = (p.clip([-1.0, -1.0, 1.0]), p.clip([1.0, 1.0, -1.0]));
        assert_eq!((lower.n, upper.n), (3, 3));
        assert!((lower.area() - 0.5).abs() < 1e-15 && (upper.area() - 0.5).abs() < 1e-15);
        // a line through a vertex and outside the square leaves it whole
        assert_eq!(p.clip([1.0, 0.0, 0.0]).n, 4);
        assert_eq!(p.clip([-1.0, 0.0, -0.5]).n, 0);
    }

    #[test]
    fn perspective_bands_have_the_film_area_of_their_preimage() {
        // W = 1 + x: u = x / (1 + x) on the film square; the band u <= 1/3 is x <= 1/2
        let mut p = Polygon::EMPTY;
        for (x, y) in [(0.0, 0.0), (1.0, 0.0), (1.0, 1.0), (0.0, 1.0)] {
            p.push([x, y, x, y, 1.0 + x]);
        }
        let band = p.band(0, 0.0, 1.0 / 3.0);
        assert!((band.area() - 0.5).abs() < 1e-12, "{}", band.area());
        assert_eq!(p.range(0), (0.0, 0.5));
    }
}
