//! Exact pixel footprints: the film-space box filter of a lightmap's piecewise-constant texels
//! over a camera sample's film cell, where the cell sees a patch through a chart
//! (`Layout::chart`).
//!
//! For one lens point a camera ray's direction D is affine in film position, and a chart's
//! (u, v) is affine on its plane, so with W = 1/t (t: where the ray meets the plane, in units
//! of D) the homogeneous (U, V, W) = W (u, v, 1) are affine in film position too: a texel edge
//! u = k/n (U - k/n W = 0) is a straight line on the film. Clipping the cell's square against
//! those lines (Sutherland–Hodgman, rows then columns, or down a quadtree) and taking the
//! pieces' shoelace areas on the film gives each texel's exact share of the box filter,
//! perspective included, with no subdivision. Where W <= 0 (behind the camera, beyond the
//! horizon) the domain's own half-planes (0 <= U <= W) cut the polygon away.

use crate::lightmap::quadtree::{Node, Quadtree};
use crate::lightmap::{Chart, Domain, Layout, Mapping};
use crate::scene::FilmRays;
use glam::{DVec3, Vec3A};

/// Vertices a clipped polygon may hold: a texel's piece is the square cell cut by the domain
/// (at most 4 edges), one rectangle (4) and a mesh sub-triangle's diagonal (1), and no clip of
/// a convex polygon against a half-plane adds more than one vertex.
const MAX_VERTICES: usize = 16;

/// Sub-cells per side of a film cell, each tested for visibility with one ray.
pub const VISIBILITY_SIDE: u32 = 2;
/// Corners per side of a film cell's sub-cells.
const GRID: usize = VISIBILITY_SIDE as usize + 1;
/// Sub-cells of a film cell.
const SUB_CELLS: usize = (VISIBILITY_SIDE * VISIBILITY_SIDE) as usize;

/// The half-planes k . (U, V, W) >= 0 of the unit square: 0 <= u, v <= 1.
const SQUARE: [[f64; 3]; 4] = [
    [1.0, 0.0, 0.0],
    [-1.0, 0.0, 1.0],
    [0.0, 1.0, 0.0],
    [0.0, -1.0, 1.0],
];
/// The half-planes of the barycentric triangle: u, v >= 0, u + v <= 1.
const TRIANGLE: [[f64; 3]; 3] = [[1.0, 0.0, 0.0], [0.0, 1.0, 0.0], [-1.0, -1.0, 1.0]];

/// A convex polygon on the film: each vertex is (x, y, U, V, W), film position (pixels) and
/// the chart's homogeneous coordinates there, all affine in film position so that clipping
/// interpolates them exactly.
#[derive(Clone, Copy)]
struct Polygon {
    v: [[f64; 5]; MAX_VERTICES],
    n: usize,
}

impl Polygon {
    const EMPTY: Polygon = Polygon {
        v: [[0.0; 5]; MAX_VERTICES],
        n: 0,
    };

    fn push(&mut self, p: [f64; 5]) {
        debug_assert!(self.n < MAX_VERTICES, "clipped polygon overflow");
        if self.n < MAX_VERTICES {
            self.v[self.n] = p;
            self.n += 1;
        }
    }

    /// The part where k . (U, V, W) >= 0. A vertex on the line is kept once and no
    /// crossing is made there, so clips against lines through vertices add no duplicates.
    fn clip(&self, k: [f64; 3]) -> Polygon {
        let side = |p: &[f64; 5]| k[0] * p[2] + k[1] * p[3] + k[2] * p[4];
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
        out
    }

    /// The part with lo <= u <= hi (`axis` 0) or lo <= v <= hi (`axis` 1).
    fn band(&self, axis: usize, lo: f64, hi: f64) -> Polygon {
        let (mut above, mut below) = ([0.0; 3], [0.0; 3]);
        (above[axis], above[2]) = (1.0, -lo);
        (below[axis], below[2]) = (-1.0, hi);
        self.clip(above).clip(below)
    }

    /// Film area (pixels^2), by the shoelace formula.
    fn area(&self) -> f64 {
        let mut twice = 0.0;
        for i in 0..self.n {
            let (a, b) = (self.v[i], self.v[(i + 1) % self.n]);
            twice += a[0] * b[1] - b[0] * a[1];
        }
        0.5 * twice.abs()
    }

    /// Smallest and largest u (`axis` 0) or v (1) over the vertices, within [0, 1].
    fn range(&self, axis: usize) -> (f64, f64) {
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
    fn centre(&self) -> (f64, f64) {
        let n = self.n.max(1) as f64;
        let (sx, sy) = self.v[..self.n]
            .iter()
            .fold((0.0, 0.0), |(x, y), p| (x + p[0], y + p[1]));
        (sx / n, sy / n)
    }
}

/// The chart seen through the camera: film point -> homogeneous (U, V, W), affine.
struct Projection {
    rays: FilmRays,
    normal: DVec3,
    du: DVec3,
    dv: DVec3,
    /// (p0 - o) . n: the plane's offset from the camera along its normal.
    offset: f64,
    /// u and v at the camera's foot on the plane: u0 + du . (o - p0).
    u_at_origin: f64,
    v_at_origin: f64,
}

impl Projection {
    fn new(chart: &Chart, rays: FilmRays) -> Option<Projection> {
        let (p0, normal) = (chart.origin.as_dvec3(), chart.normal.as_dvec3());
        let (du, dv) = (chart.du.as_dvec3(), chart.dv.as_dvec3());
        let offset = (p0 - rays.origin).dot(normal);
        // a camera in the plane sees it edge-on: no area
        (offset.abs() > 1e-9).then(|| Projection {
            rays,
            normal,
            du,
            dv,
            offset,
            u_at_origin: chart.uv.0 as f64 + du.dot(rays.origin - p0),
            v_at_origin: chart.uv.1 as f64 + dv.dot(rays.origin - p0),
        })
    }

    /// (x, y, U, V, W) at film point (x, y).
    fn vertex(&self, x: f64, y: f64) -> [f64; 5] {
        let d = self.rays.at(x, y);
        let w = d.dot(self.normal) / self.offset;
        // u = u_at_origin + t du . d with t = 1 / W
        [
            x,
            y,
            self.u_at_origin * w + self.du.dot(d),
            self.v_at_origin * w + self.dv.dot(d),
            w,
        ]
    }

    /// The axis-aligned film rectangle at (x, y), `w` x `h` pixels.
    fn rect(&self, x: f64, y: f64, w: f64, h: f64) -> Polygon {
        let mut p = Polygon::EMPTY;
        for (cx, cy) in [(x, y), (x + w, y), (x + w, y + h), (x, y + h)] {
            p.push(self.vertex(cx, cy));
        }
        p
    }

    /// The ray origin, unit direction and distance to the plane at film point (x, y).
    fn sight(&self, x: f64, y: f64) -> (Vec3A, Vec3A, f32) {
        let d = self.rays.at(x, y);
        let t = self.offset / d.dot(self.normal);
        let len = d.length();
        (
            self.rays.origin.as_vec3a(),
            (d / len).as_vec3a(),
            (t * len) as f32,
        )
    }
}

/// A camera sample's film cell: its top-left corner and side (film pixels).
#[derive(Clone, Copy, Debug)]
pub struct Cell {
    /// Left edge.
    pub x: f32,
    /// Top edge.
    pub y: f32,
    /// Side.
    pub side: f32,
}

/// How much coarser than a film cell's footprint a texel may be and still be read at the
/// cell's sub-cell centres: coarser ones vary little across the cell, and one lookup serves.
pub const MIDPOINT_LIMIT: f64 = 16.0;

/// The film-space mean over `cell` of what a sample there reads of `field` on `chart`'s
/// patch (the sample's own hit: `chart.uv`), seen with `rays`.
///
/// Where the texels are finer than the cell, each of the cell's `VISIBILITY_SIDE`^2
/// sub-cells adds the piecewise-constant texels its part on the patch covers, weighted by
/// their exact film areas, when `seen` (the ray origin, unit direction and distance to the
/// plane at a point of that part) says the patch is visible there; the sample's own texel
/// stands in for the rest: parts off the patch and hidden ones. As a sample lands on the
/// patch with probability (its visible film area / the cell's) and its texel is then the
/// texels' mean over that area, the expectation stays the box filter over the cell.
/// Where they are coarser (up to `MIDPOINT_LIMIT` times the footprint), the smooth
/// (bilinear) field is read at each sub-cell's centre (the midpoint rule), with the sample's
/// own smooth lookup standing in the same way; coarser still, the sample's own lookup alone.
pub fn mean(
    layout: &Layout,
    field: &[Vec3A],
    chart: &Chart,
    rays: FilmRays,
    cell: Cell,
    mut seen: impl FnMut(Vec3A, Vec3A, f32) -> bool,
) -> Vec3A {
    let (u, v) = chart.uv;
    let smooth = |u: f32, v: f32| layout.filtered(field, chart.patch, chart.local, u, v);
    let Some(proj) = Projection::new(chart, rays) else {
        return smooth(u, v);
    };
    let side = cell.side as f64;
    let (x0, y0) = (cell.x as f64, cell.y as f64);
    let whole = proj.rect(x0, y0, side, side);
    let domain = match chart.domain {
        Domain::Square => &SQUARE[..],
        Domain::Triangle => &TRIANGLE[..],
    };
    let on_domain = |p: &[f64; 5]| {
        domain
            .iter()
            .all(|k| k[0] * p[2] + k[1] * p[3] + k[2] * p[4] > 0.0)
    };
    let coarseness = texels_per_cell(layout, chart, &whole);
    if coarseness >= MIDPOINT_LIMIT {
        return smooth(u, v);
    }
    // the sub-cells' corners, row by row
    let sub = side / VISIBILITY_SIDE as f64;
    let corners: [[f64; 5]; GRID * GRID] = std::array::from_fn(|i| {
        let (cx, cy) = ((i % GRID) as f64, (i / GRID) as f64);
        proj.vertex(x0 + cx * sub, y0 + cy * sub)
    });
    let quad = |c: [usize; 4]| {
        let mut p = Polygon::EMPTY;
        for i in c {
            p.push(corners[i]);
        }
        p
    };
    // the cell's image is convex: with its corners inside the domain, no sub-cell needs clipping
    let inside = whole.v[..whole.n].iter().all(on_domain);
    let sub_area = sub * sub;
    let (mut sum, mut own_area) = (DVec3::ZERO, 0.0);
    for i in 0..SUB_CELLS {
        let c = (i / VISIBILITY_SIDE as usize) * GRID + i % VISIBILITY_SIDE as usize;
        if coarseness >= 1.0 {
            // the midpoint rule: the sub-cell's centre, where it is on the patch and seen
            let (cx, cy) = (corners[c][0] + 0.5 * sub, corners[c][1] + 0.5 * sub);
            let p = proj.vertex(cx, cy);
            let (o, d, dist) = proj.sight(cx, cy);
            if on_domain(&p) && seen(o, d, dist) {
                let (pu, pv) = ((p[2] / p[4]) as f32, (p[3] / p[4]) as f32);
                sum += sub_area * smooth(pu, pv).as_dvec3();
            } else {
                own_area += sub_area;
            }
            continue;
        }
        let square = quad([c, c + 1, c + GRID + 1, c + GRID]);
        let on = if inside {
            square
        } else {
            domain.iter().fold(square, |p, &k| p.clip(k))
        };
        let covered = if inside { sub_area } else { on.area() };
        if covered <= 0.0 {
            own_area += sub_area;
            continue;
        }
        let (cx, cy) = on.centre();
        let (o, d, dist) = proj.sight(cx, cy);
        if !seen(o, d, dist) {
            own_area += sub_area;
            continue;
        }
        sum += integrate(layout, field, chart, &on);
        own_area += (sub_area - covered).max(0.0);
    }
    let own = if own_area <= 0.0 {
        DVec3::ZERO
    } else if coarseness >= 1.0 {
        smooth(u, v).as_dvec3()
    } else {
        field[layout.texel(chart.patch, chart.local, u, v)].as_dvec3()
    };
    ((sum + own_area * own) / (side * side)).as_vec3a()
}

/// The (u, v) area of the texel under the centre of film cell `whole` over the cell's
/// footprint; 0 where the cell reaches the plane's horizon. The choice of rule it drives is
/// made per cell, not per sample, so it keeps the expectation over the pixel.
fn texels_per_cell(layout: &Layout, chart: &Chart, whole: &Polygon) -> f64 {
    let corners = &whole.v[..whole.n];
    if corners.iter().any(|p| p[4] <= 0.0) {
        return 0.0;
    }
    let uv = |p: &[f64; 5]| (p[2] / p[4], p[3] / p[4]);
    let mut twice = 0.0;
    let (mut cu, mut cv) = (0.0, 0.0);
    for i in 0..corners.len() {
        let ((ax, ay), (bx, by)) = (uv(&corners[i]), uv(&corners[(i + 1) % corners.len()]));
        twice += ax * by - bx * ay;
        (cu, cv) = (cu + 0.25 * ax, cv + 0.25 * ay);
    }
    let (cu, cv) = (cu.clamp(0.0, 1.0) as f32, cv.clamp(0.0, 1.0) as f32);
    let texel = layout.texel(chart.patch, chart.local, cu, cv);
    // world area -> (u, v) area on the chart's plane
    let per_area = chart.du.cross(chart.dv).dot(chart.normal).abs() as f64;
    layout.areas[texel] as f64 * per_area / (0.5 * twice.abs())
}

/// Sum over the texels of `chart`'s patch under `poly` of film area x value.
fn integrate(layout: &Layout, field: &[Vec3A], chart: &Chart, poly: &Polygon) -> DVec3 {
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
/// `rect`) overlaps.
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
            for (y, (lo, hi)) in [(v0, vm), (vm, v1)].into_iter().enumerate() {
                let band = poly.band(1, lo, hi);
                if band.n < 3 {
                    continue;
                }
                for (x, (l, r)) in [(u0, um), (um, u1)].into_iter().enumerate() {
                    let piece = band.band(0, l, r);
                    if piece.n >= 3 {
                        let child = [l, lo, r, hi];
                        descend(tree, first + x + 2 * y, child, &piece, leaf);
                    }
                }
            }
        }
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
