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

mod polygon;
mod projection;
mod texels;

pub use projection::Sight;

use crate::lightmap::{Chart, Domain, Layout, Mapping};
use glam::{DVec3, Vec3A};
use polygon::{Polygon, SQUARE, TRIANGLE};
use projection::Projection;
use texels::integrate;

/// Sub-cells per side of a film cell, each tested for visibility with one ray.
pub const VISIBILITY_SIDE: u32 = 2;
/// Corners per side of a film cell's sub-cells.
const GRID: usize = VISIBILITY_SIDE as usize + 1;
/// Sub-cells of a film cell.
const SUB_CELLS: usize = (VISIBILITY_SIDE * VISIBILITY_SIDE) as usize;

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
                self.domain
                    .iter()
                    .fold(square, |p, &k| p.clip(k).into_owned())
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
