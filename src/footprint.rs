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

/// How a film cell's points reach the chart: straight from the camera, or after mirrors and
/// glass, known to first order from the ray's differentials.
#[derive(Clone, Copy, Debug)]
pub enum Sight {
    /// Camera rays for one lens point.
    Camera(FilmRays),
    /// The hit of the ray through film point `at` moves by `dp[0]` per pixel in x and `dp[1]`
    /// in y (`ray_differential::Differential` at the hit).
    Chain {
        /// The sample's film point.
        at: (f32, f32),
        /// d hit / d x, d hit / d y (m per pixel).
        dp: [Vec3A; 2],
    },
}

/// The chart seen through `Sight`: film point -> homogeneous (U, V, W), affine.
enum Projection {
    Camera {
        rays: FilmRays,
        normal: DVec3,
        du: DVec3,
        dv: DVec3,
        /// (p0 - o) . n: the plane's offset from the camera along its normal.
        offset: f64,
        /// u and v at the camera's foot on the plane: u0 + du . (o - p0).
        u_at_origin: f64,
        v_at_origin: f64,
    },
    /// (u, v) = uv + j (x - at.0, y - at.1), W = 1; `area`: plane area per film area.
    Affine {
        at: (f64, f64),
        uv: (f64, f64),
        j: [[f64; 2]; 2],
        area: f64,
    },
}

impl Projection {
    fn new(chart: &Chart, sight: Sight) -> Option<Projection> {
        let (p0, normal) = (chart.origin.as_dvec3(), chart.normal.as_dvec3());
        let (du, dv) = (chart.du.as_dvec3(), chart.dv.as_dvec3());
        let rays = match sight {
            Sight::Camera(rays) => rays,
            Sight::Chain { at, dp } => {
                // a grazing hit on the way leaves no usable first-order footprint
                if !dp.iter().all(|d| d.is_finite()) {
                    return None;
                }
                let dp = dp.map(|d| d.as_dvec3());
                return Some(Projection::Affine {
                    at: (at.0 as f64, at.1 as f64),
                    uv: (chart.uv.0 as f64, chart.uv.1 as f64),
                    j: [
                        [du.dot(dp[0]), du.dot(dp[1])],
                        [dv.dot(dp[0]), dv.dot(dp[1])],
                    ],
                    area: dp[0].cross(dp[1]).length(),
                });
            }
        };
        let offset = (p0 - rays.origin).dot(normal);
        // a camera in the plane sees it edge-on: no area
        (offset.abs() > 1e-9).then(|| Projection::Camera {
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
        match self {
            Projection::Camera {
                rays,
                normal,
                du,
                dv,
                offset,
                u_at_origin,
                v_at_origin,
            } => {
                let d = rays.at(x, y);
                let w = d.dot(*normal) / offset;
                // u = u_at_origin + t du . d with t = 1 / W
                [
                    x,
                    y,
                    u_at_origin * w + du.dot(d),
                    v_at_origin * w + dv.dot(d),
                    w,
                ]
            }
            Projection::Affine { at, uv, j, .. } => {
                let (dx, dy) = (x - at.0, y - at.1);
                [
                    x,
                    y,
                    uv.0 + j[0][0] * dx + j[0][1] * dy,
                    uv.1 + j[1][0] * dx + j[1][1] * dy,
                    1.0,
                ]
            }
        }
    }

    /// The world area of the texel under film point (cx, cy) over the plane area of a film
    /// cell of side `side` there (the projection's Jacobian at that point); 0 where the point
    /// is beyond the plane's horizon.
    fn texels_per_cell(
        &self,
        layout: &Layout,
        chart: &Chart,
        (cx, cy): (f64, f64),
        side: f64,
    ) -> f64 {
        let c = self.vertex(cx, cy);
        if c[4] <= 0.0 {
            return 0.0;
        }
        let per_film = match self {
            Projection::Camera {
                rays,
                normal,
                offset,
                ..
            } => {
                // X = o + offset d / (d . n): |dX/dx x dX/dy| = offset^2 |(dx x dy) . d| / |d . n|^3
                let d = rays.at(cx, cy);
                offset * offset * rays.dx.cross(rays.dy).dot(d).abs() / d.dot(*normal).abs().powi(3)
            }
            Projection::Affine { area, .. } => *area,
        };
        let (u, v) = ((c[2] / c[4]).clamp(0.0, 1.0), (c[3] / c[4]).clamp(0.0, 1.0));
        let texel = layout.texel(chart.patch, chart.local, u as f32, v as f32);
        layout.areas[texel] as f64 / (per_film * side * side)
    }

    /// The axis-aligned film rectangle at (x, y), `w` x `h` pixels.
    fn rect(&self, x: f64, y: f64, w: f64, h: f64) -> Polygon {
        let mut p = Polygon::EMPTY;
        for (cx, cy) in [(x, y), (x + w, y), (x + w, y + h), (x, y + h)] {
            p.push(self.vertex(cx, cy));
        }
        p
    }

    /// The ray origin, unit direction and distance to the plane at film point (x, y), for
    /// camera rays; None after a chain (its visibility is not tested).
    fn sight(&self, x: f64, y: f64) -> Option<(Vec3A, Vec3A, f32)> {
        let Projection::Camera {
            rays,
            normal,
            offset,
            ..
        } = self
        else {
            return None;
        };
        let d = rays.at(x, y);
        let t = offset / d.dot(*normal);
        let len = d.length();
        Some((
            rays.origin.as_vec3a(),
            (d / len).as_vec3a(),
            (t * len) as f32,
        ))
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

/// After a chain of mirrors or glass, footprints covering more than 1 / this many texels
/// fall back to the lookup at the hit: the first-order footprint is poor there (near a
/// lens's rim or a fold) and would cost a scan of that many texels.
pub const CHAIN_LIMIT: f64 = 1.0 / 256.0;

/// The film-space mean over `cell` of what a sample there reads of `field` on `chart`'s
/// patch (the sample's own hit: `chart.uv`), seen through `sight`.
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
/// After a chain (`Sight::Chain`) the footprint is first order and its visibility is not
/// tested (every part counts as seen).
pub fn mean(
    layout: &Layout,
    field: &[Vec3A],
    chart: &Chart,
    sight: Sight,
    cell: Cell,
    mut seen: impl FnMut(Vec3A, Vec3A, f32) -> bool,
) -> Vec3A {
    let (u, v) = chart.uv;
    let smooth = |u: f32, v: f32| layout.filtered(field, chart.patch, chart.local, u, v);
    let Some(proj) = Projection::new(chart, sight) else {
        return smooth(u, v);
    };
    let side = cell.side as f64;
    let (x0, y0) = (cell.x as f64, cell.y as f64);
    let centre = (x0 + 0.5 * side, y0 + 0.5 * side);
    // the rule is chosen per cell, not per sample, so it keeps the expectation over the pixel
    let coarseness = proj.texels_per_cell(layout, chart, centre, side);
    let chained = matches!(sight, Sight::Chain { .. });
    if coarseness.is_nan() || coarseness >= MIDPOINT_LIMIT || (chained && coarseness < CHAIN_LIMIT)
    {
        return smooth(u, v);
    }
    integrate_cell(layout, field, chart, &proj, cell, coarseness, &mut seen)
}

/// `mean`'s integral over the cell where a footprint rule applies (`coarseness` below
/// `MIDPOINT_LIMIT`), kept out of line so that the common single lookup stays small.
#[inline(never)]
fn integrate_cell(
    layout: &Layout,
    field: &[Vec3A],
    chart: &Chart,
    proj: &Projection,
    cell: Cell,
    coarseness: f64,
    mut seen: impl FnMut(Vec3A, Vec3A, f32) -> bool,
) -> Vec3A {
    let (u, v) = chart.uv;
    let smooth = |u: f32, v: f32| layout.filtered(field, chart.patch, chart.local, u, v);
    let side = cell.side as f64;
    let (x0, y0) = (cell.x as f64, cell.y as f64);
    let whole = proj.rect(x0, y0, side, side);
    // the sub-cells' corners, row by row
    let sub = side / VISIBILITY_SIDE as f64;
    let corners: [[f64; 5]; GRID * GRID] = std::array::from_fn(|i| {
        let (cx, cy) = ((i % GRID) as f64, (i / GRID) as f64);
        proj.vertex(x0 + cx * sub, y0 + cy * sub)
    });
    let cells = SubCells {
        proj,
        corners: &corners,
        sub,
        domain: match chart.domain {
            Domain::Square => &SQUARE[..],
            Domain::Triangle => &TRIANGLE[..],
        },
    };
    // a cell over texels that all hold one value (most of a caustic lightmap is dark) reads it
    if let Some(value) = uniform(layout, field, chart, &whole) {
        return value;
    }
    let (sum, own_area, own) = if coarseness >= 1.0 {
        let mut own = None;
        let mut own_smooth = || *own.get_or_insert_with(|| smooth(u, v).as_dvec3());
        let (sum, own_area) = cells.midpoints(layout, field, chart, &mut own_smooth, &mut seen);
        let own = if own_area > 0.0 {
            own_smooth()
        } else {
            DVec3::ZERO
        };
        (sum, own_area, own)
    } else {
        let own = field[layout.texel(chart.patch, chart.local, u, v)].as_dvec3();
        // the cell's image is convex: with its corners inside the domain, no sub-cell needs
        // clipping
        let inside = whole.v[..whole.n].iter().all(|p| cells.on_domain(p));
        let (sum, own_area) = cells.texels(layout, field, chart, inside, own, &mut seen);
        (sum, own_area, own)
    };
    ((sum + own_area * own) / (side * side)).as_vec3a()
}

/// The one value every texel of a grid patch holds under `whole` (the cell's image) and the
/// ring of texels around it (which the bilinear field also reads), if they all agree and are
/// at most 64; None otherwise and on adaptive or mesh patches. Then every rule, and every
/// stand-in, gives that value.
fn uniform(layout: &Layout, field: &[Vec3A], chart: &Chart, whole: &Polygon) -> Option<Vec3A> {
    let patch = &layout.patches[chart.patch];
    let (w, h) = match (&patch.tree, patch.mapping) {
        (None, Mapping::Grid { w, h }) => (w, h),
        (None, Mapping::CubeFace { n }) => (n, n),
        _ => return None,
    };
    if whole.v[..whole.n].iter().any(|p| p[4] <= 0.0) {
        return None;
    }
    let span = |axis: usize, n: u32| {
        let (lo, hi) = whole.range(axis);
        let first = ((lo * n as f64) as u32).saturating_sub(1);
        let last = ((hi * n as f64) as u32 + 1).min(n - 1);
        first..last + 1
    };
    let (cols, rows) = (span(0, w), span(1, h));
    if cols.len() * rows.len() > 64 {
        return None;
    }
    let texels = &field[patch.first..];
    let value = texels[(rows.start * w + cols.start) as usize];
    rows.flat_map(|r| cols.clone().map(move |c| (r * w + c) as usize))
        .all(|t| texels[t] == value)
        .then_some(value)
}

/// Whether a sub-cell's mean `value` is the stand-in `own` to within rounding: then whether
/// it is seen changes nothing, and no visibility ray is cast for it (most of a lightmap is
/// dark or smooth).
fn stands_in(value: DVec3, own: DVec3) -> bool {
    (value - own).abs().max_element() <= 1e-6 * (value.abs() + own.abs()).max_element()
}

/// A film cell's `VISIBILITY_SIDE`^2 sub-cells seen through a projection.
struct SubCells<'a> {
    proj: &'a Projection,
    /// The sub-cells' corners, row by row.
    corners: &'a [[f64; 5]; GRID * GRID],
    /// Side of a sub-cell (pixels).
    sub: f64,
    /// The patch's domain as half-planes.
    domain: &'a [[f64; 3]],
}

impl SubCells<'_> {
    /// Whether film vertex `p` is strictly inside the patch's domain.
    fn on_domain(&self, p: &[f64; 5]) -> bool {
        self.domain
            .iter()
            .all(|k| k[0] * p[2] + k[1] * p[3] + k[2] * p[4] > 0.0)
    }

    /// The top-left corner of sub-cell `i`, as an index into `corners`.
    fn corner(i: usize) -> usize {
        (i / VISIBILITY_SIDE as usize) * GRID + i % VISIBILITY_SIDE as usize
    }

    /// Whether film point (x, y) is seen: `seen` for camera rays, always after a chain.
    fn visible(&self, x: f64, y: f64, seen: &mut impl FnMut(Vec3A, Vec3A, f32) -> bool) -> bool {
        self.proj
            .sight(x, y)
            .is_none_or(|(o, d, dist)| seen(o, d, dist))
    }

    /// The midpoint rule: film area x the smooth field at each sub-cell's centre that is on
    /// the patch and seen (no ray where the value is the stand-in `own()` anyway), summed, and
    /// the film area of the other sub-cells.
    fn midpoints(
        &self,
        layout: &Layout,
        field: &[Vec3A],
        chart: &Chart,
        own: &mut impl FnMut() -> DVec3,
        seen: &mut impl FnMut(Vec3A, Vec3A, f32) -> bool,
    ) -> (DVec3, f64) {
        let area = self.sub * self.sub;
        let mut on = [((0.0f32, 0.0f32), (0.0, 0.0)); SUB_CELLS];
        let (mut n, mut own_area) = (0, 0.0);
        for i in 0..SUB_CELLS {
            let c = self.corners[Self::corner(i)];
            let (cx, cy) = (c[0] + 0.5 * self.sub, c[1] + 0.5 * self.sub);
            let p = self.proj.vertex(cx, cy);
            if self.on_domain(&p) {
                on[n] = (((p[2] / p[4]) as f32, (p[3] / p[4]) as f32), (cx, cy));
                n += 1;
            } else {
                own_area += area;
            }
        }
        let points: [(f32, f32); SUB_CELLS] = std::array::from_fn(|i| on[i].0);
        let mut values = [Vec3A::ZERO; SUB_CELLS];
        layout.filtered_near(field, chart.patch, chart.local, &points[..n], &mut values);
        let mut sum = DVec3::ZERO;
        for (value, &(_, (cx, cy))) in values.iter().zip(&on[..n]) {
            let value = value.as_dvec3();
            if self.proj.sight(cx, cy).is_none()
                || stands_in(value, own())
                || self.visible(cx, cy, seen)
            {
                sum += area * value;
            } else {
                own_area += area;
            }
        }
        (sum, own_area)
    }

    /// Film area x value of the texels under each sub-cell's part on the patch, where seen (no
    /// ray where its mean is the stand-in `own` anyway), summed, and the film area of the rest
    /// (off the patch or hidden). `inside`: the whole cell is on the patch.
    fn texels(
        &self,
        layout: &Layout,
        field: &[Vec3A],
        chart: &Chart,
        inside: bool,
        own: DVec3,
        seen: &mut impl FnMut(Vec3A, Vec3A, f32) -> bool,
    ) -> (DVec3, f64) {
        let area = self.sub * self.sub;
        let (mut sum, mut own_area) = (DVec3::ZERO, 0.0);
        for i in 0..SUB_CELLS {
            let c = Self::corner(i);
            let mut square = Polygon::EMPTY;
            for k in [c, c + 1, c + GRID + 1, c + GRID] {
                square.push(self.corners[k]);
            }
            let on = if inside {
                square
            } else {
                self.domain.iter().fold(square, |p, &k| p.clip(k))
            };
            let covered = if inside { area } else { on.area() };
            if covered <= 0.0 {
                own_area += area;
                continue;
            }
            let part = integrate(layout, field, chart, &on);
            let (cx, cy) = on.centre();
            if !stands_in(part / covered, own) && !self.visible(cx, cy, seen) {
                own_area += area;
                continue;
            }
            sum += part;
            own_area += (area - covered).max(0.0);
        }
        (sum, own_area)
    }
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
