//! Adaptive lightmaps: where a pilot batch of photons says a refinable patch holds structure
//! that its texels would blur, its quadtree is split, best split first, until no split pays
//! or the memory budget is spent. Patches no photon reached keep only their root cells.
//!
//! A split of a cell into four pays when the bias it removes exceeds the noise it adds. With
//! S_i and Q_i the pilot's flux sums and sums of squared photon flux in the children
//! (S = sum S_i, Q = sum Q_i) and s = photons / pilot photons, the run's unsplit estimate errs
//! on the children by sum (mu_i - mu/4)^2 ~ s^2 (D - 3Q/4), D = sum (S_i - S/4)^2 (the pilot's
//! D less its expected noise), while splitting adds variance 3/4 s Q (the pilot is independent
//! of the run's photons). So a cell is split when D > 3/4 Q (1 + 1/s) plus `SIGNIFICANCE`
//! standard deviations of D under uniformity (sqrt(6)/4 Q), judged at the children and, for
//! structure finer than them, at the grandchildren; never for its own light below
//! `noise_target` (each child must expect 1/target^2 photons; the 2:1 balance may still split
//! a dark neighbour) nor more than `FINER` levels under the fixed texel size.
//!
//! Where most of a cell's pilot flux comes from wavefront beams finer than half the cell,
//! there is no noise to trade against: the cell is split where its children's (or
//! grandchildren's) flux spreads by more than `FINE_SPREAD` of its square.

use super::Layout;
use super::quadtree::{Cell, Quadtree};
use super::{FINER, NODE_BYTES, TEXEL_BYTES};
use rustc_hash::{FxHashMap, FxHashSet};
use std::collections::BinaryHeap;

/// Standard deviations above uniform noise a cell's spread must reach to be split.
const SIGNIFICANCE: f64 = 2.0;
/// Fewest pilot photons in a cell for its spread to be judged.
const MIN_PILOT: u64 = 4;

/// How far refinement goes.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Adaptive {
    /// Most bytes the lightmap's texels and trees may take.
    pub budget_bytes: usize,
    /// Relative noise a texel may keep: a child must expect at least 1/target^2 photons.
    pub noise_target: f64,
}

impl Adaptive {
    /// A budget of `mb` megabytes (a non-finite or negative one becomes 0, which validation
    /// refuses) and a noise target.
    pub fn from_mb(mb: f64, noise_target: f64) -> Adaptive {
        Adaptive {
            budget_bytes: if mb.is_finite() && mb > 0.0 {
                (mb * MB).min(usize::MAX as f64 / 2.0) as usize
            } else {
                0
            },
            noise_target,
        }
    }
}

/// A pilot photon's landing in a patch: (u, v) and its flux, all channels summed, in quanta;
/// or a wavefront beam's, at the centre of its landing triangle, with the triangle's extent.
#[derive(Clone, Copy, Debug)]
pub struct PilotPoint {
    /// Patch index.
    pub patch: u32,
    /// Patch coordinate.
    pub u: f32,
    /// Patch coordinate.
    pub v: f32,
    /// Flux in quanta (summed over channels).
    pub flux: u64,
    /// The larger side (in the patch's (u, v)) of the bounds of the beam it stands for; 0 for
    /// a photon.
    pub extent: f32,
}

/// A pilot point as the refiner keeps it: its place on the patch's finest judging grid
/// (`Grid::bits` levels under the roots), its flux and its extent.
#[derive(Clone, Copy, Debug)]
struct Point {
    x: u32,
    y: u32,
    flux: u64,
    extent: f32,
}

/// A refinable patch's root grid: `w` x `h` roots, the fixed texels `level` levels under
/// them, and points placed `bits` levels under them (deep enough for the 4 x 4 judging grid
/// of the deepest cell that may be split).
#[derive(Clone, Copy, Debug)]
struct Grid {
    w: u32,
    h: u32,
    level: u32,
    bits: u32,
}

impl Grid {
    /// The grid of a patch whose root grid is `(w, h, level)`.
    fn new((w, h, level): (u32, u32, u32)) -> Grid {
        Grid {
            w,
            h,
            level,
            bits: level + FINER + 2,
        }
    }

    /// Pilot point `p` placed on the grid: exactly floor(u w 2^bits), computed in f64 (an
    /// f32 times an integer under 2^29 is exact there), so shifting it down gives the cell
    /// on any coarser level exactly.
    fn place(&self, p: &PilotPoint) -> Point {
        let at = |t: f32, roots: u32| {
            let n = (roots as u64) << self.bits;
            (t as f64 * n as f64).clamp(0.0, (n - 1) as f64) as u32
        };
        Point {
            x: at(p.u, self.w),
            y: at(p.v, self.h),
            flux: p.flux,
            extent: p.extent,
        }
    }

    /// The (x, y) of `p` on a 2^k x 2^k grid over `cell`.
    #[inline]
    fn sub_cell(&self, p: &Point, cell: Cell, k: u32) -> (usize, usize) {
        let shift = self.bits - cell.depth - k;
        let at = |x: u32, c: u32| {
            ((x >> shift).clamp(c << k, (c << k) + (1 << k) - 1) - (c << k)) as usize
        };
        (at(p.x, cell.x), at(p.y, cell.y))
    }
}

/// Share of a cell's pilot flux that beams finer than half the cell must carry for the cell
/// to be judged by its structure rather than by its photons' noise.
const FINE_SHARE: f64 = 0.5;
/// Relative spread of a cell's children's flux (D over S^2) that pays for a split where the
/// cell's light comes from beams finer than it: there is no noise to trade against.
const FINE_SPREAD: f64 = 1e-4;

/// A cell that may be split.
struct Candidate {
    priority: f64,
    patch: usize,
    cell: Cell,
}

impl PartialEq for Candidate {
    fn eq(&self, o: &Self) -> bool {
        self.cmp(o) == std::cmp::Ordering::Equal
    }
}
impl Eq for Candidate {}
impl PartialOrd for Candidate {
    fn partial_cmp(&self, o: &Self) -> Option<std::cmp::Ordering> {
        Some(self.cmp(o))
    }
}
impl Ord for Candidate {
    fn cmp(&self, o: &Self) -> std::cmp::Ordering {
        // highest priority first; ties in a fixed order of patch and cell
        self.priority
            .total_cmp(&o.priority)
            .then_with(|| (o.patch, o.cell).cmp(&(self.patch, self.cell)))
    }
}

/// Memory (bytes) of a layout's texels and trees.
pub fn bytes(layout: &Layout) -> usize {
    layout.texels() * TEXEL_BYTES
        + layout
            .patches
            .iter()
            .filter_map(|p| p.tree.as_ref())
            .map(|t| t.nodes() * NODE_BYTES)
            .sum::<usize>()
}

/// Bytes of the coarsest adaptive lightmap on `layout`: every refinable patch at its root
/// cells, the others as they are. A budget below it cannot be met.
pub fn coarsest_bytes(layout: &Layout) -> usize {
    layout
        .patches
        .iter()
        .map(|p| match p.root_grid() {
            Some((w, h, _)) => (w * h) as usize * (TEXEL_BYTES + NODE_BYTES),
            None => p.texels() * TEXEL_BYTES,
        })
        .sum()
}

/// The quadtree of every refinable patch of `layout` (None for the others) from the pilot's
/// landings, `scale` = photons of the whole run / pilot photons. Deterministic in the points'
/// order. Refused if the budget cannot hold even the coarsest adaptive lightmap.
pub fn trees(
    layout: &Layout,
    pilot: &[PilotPoint],
    scale: f64,
    opts: &Adaptive,
) -> Result<Vec<Option<Quadtree>>, String> {
    let grids: Vec<Option<Grid>> = layout
        .patches
        .iter()
        .map(|p| p.root_grid().map(Grid::new))
        .collect();
    let used = coarsest_bytes(layout);
    if used > opts.budget_bytes {
        return Err(format!(
            "a lightmap budget of {:.3} MB is below the {:.3} MB the coarsest adaptive lightmap of this scene needs",
            opts.budget_bytes as f64 / MB,
            used as f64 / MB
        ));
    }
    // best split first matters only where the budget binds: split in any order first (the
    // least set of splits that every paying split and the balance ask for does not depend on
    // the order), and best first again only if some split did not fit
    let splits = refine(layout, &grids, pilot, scale, opts, used, false)
        .or_else(|| refine(layout, &grids, pilot, scale, opts, used, true))
        .expect("a best-first refinement skips what does not fit");
    Ok(grids
        .iter()
        .zip(&splits)
        .map(|(g, s)| g.map(|g| Quadtree::from_splits(g.w, g.h, |c| s.contains(&c))))
        .collect())
}

/// The split cells of every patch's tree (see `trees`), with `used` bytes taken already:
/// candidates best first (`best_first`, skipping splits that do not fit the budget), or in
/// any order, giving up (None) at the first split that does not fit.
fn refine(
    layout: &Layout,
    grids: &[Option<Grid>],
    pilot: &[PilotPoint],
    scale: f64,
    opts: &Adaptive,
    mut used: usize,
    best_first: bool,
) -> Option<Vec<FxHashSet<Cell>>> {
    let mut points: Vec<Vec<Point>> = vec![Vec::new(); layout.patches.len()];
    let mut roots: Vec<Vec<u32>> = vec![Vec::new(); layout.patches.len()];
    for p in pilot {
        if let Some(g) = &grids[p.patch as usize] {
            points[p.patch as usize].push(g.place(p));
            let root = cell_index(p.v, g.h) * g.w + cell_index(p.u, g.w);
            roots[p.patch as usize].push(root);
        }
    }
    let mut r = Refiner {
        grids,
        areas: layout
            .patches
            .iter()
            .map(|p| {
                layout.areas[p.first..p.first + p.texels()]
                    .iter()
                    .map(|&a| a as f64)
                    .sum()
            })
            .collect(),
        judge: Judge {
            scale,
            min_photons: 1.0 / opts.noise_target.powi(2),
        },
        ranges: vec![FxHashMap::default(); layout.patches.len()],
        splits: vec![FxHashSet::default(); layout.patches.len()],
        queue: match best_first {
            true => Queue::Best(BinaryHeap::new()),
            false => Queue::Any(Vec::new()),
        },
        points,
        scratch: Vec::new(),
    };
    for (patch, g) in grids.iter().enumerate() {
        let Some(Grid { w, h, .. }) = *g else {
            continue;
        };
        let mut starts = vec![0; (w * h) as usize + 1];
        let root_of = |i: usize, _: &Point| roots[patch][i] as usize;
        bucket(&mut r.points[patch], root_of, &mut starts, &mut r.scratch);
        let roots: Vec<(u32, std::ops::Range<usize>)> = (0..(w * h) as usize)
            .filter(|&r| starts[r + 1] > starts[r])
            .map(|r| (r as u32, starts[r]..starts[r + 1]))
            .collect();
        for (root, range) in roots {
            let cell = Cell {
                depth: 0,
                x: root % w,
                y: root / w,
            };
            r.ranges[patch].insert(cell, range);
            r.consider(patch, cell);
        }
    }
    const SPLIT_BYTES: usize = 3 * TEXEL_BYTES + 4 * NODE_BYTES;
    let mut needed = Vec::new();
    while let Some(c) = r.queue.pop() {
        if r.splits[c.patch].contains(&c.cell) {
            continue;
        }
        needed.clear();
        r.balanced_closure(c.patch, c.cell, &mut needed);
        if used + needed.len() * SPLIT_BYTES > opts.budget_bytes {
            if !best_first {
                return None;
            }
            continue; // a split that needs fewer balancing splits may still fit
        }
        used += needed.len() * SPLIT_BYTES;
        for &cell in &needed {
            r.split(c.patch, cell);
        }
    }
    Some(r.splits)
}

/// Cells that may be split, best first or in any order.
enum Queue {
    Best(BinaryHeap<Candidate>),
    Any(Vec<Candidate>),
}

impl Queue {
    fn push(&mut self, c: Candidate) {
        match self {
            Queue::Best(h) => h.push(c),
            Queue::Any(v) => v.push(c),
        }
    }

    fn pop(&mut self) -> Option<Candidate> {
        match self {
            Queue::Best(h) => h.pop(),
            Queue::Any(v) => v.pop(),
        }
    }
}

/// The refinement in progress.
struct Refiner<'a> {
    /// Root grid of each patch (None: not refinable).
    grids: &'a [Option<Grid>],
    /// Area (m^2) of each patch.
    areas: Vec<f64>,
    judge: Judge,
    /// Pilot points of each patch, each leaf's contiguous.
    points: Vec<Vec<Point>>,
    /// Each leaf's points.
    ranges: Vec<FxHashMap<Cell, std::ops::Range<usize>>>,
    /// Split cells of each patch.
    splits: Vec<FxHashSet<Cell>>,
    queue: Queue,
    /// Room for a bucketing's copy of the points.
    scratch: Vec<Point>,
}

impl Refiner<'_> {
    /// Queues leaf `cell` if splitting it pays.
    fn consider(&mut self, patch: usize, cell: Cell) {
        let Some(grid) = self.grids[patch] else {
            return;
        };
        let Some(range) = self.ranges[patch].get(&cell) else {
            return;
        };
        if cell.depth >= grid.level + FINER {
            return;
        }
        let pts = &self.points[patch][range.clone()];
        if let Some(priority) = self.judge.priority(pts, cell, &grid, self.areas[patch]) {
            self.queue.push(Candidate {
                priority,
                patch,
                cell,
            });
        }
    }

    /// Splits leaf `cell`: its points go to its children, which are considered in turn.
    fn split(&mut self, patch: usize, cell: Cell) {
        let Some(grid) = self.grids[patch] else {
            return;
        };
        self.splits[patch].insert(cell);
        if let Some(range) = self.ranges[patch].remove(&cell) {
            let start = range.start;
            let pts = &mut self.points[patch][range];
            let child = |_: usize, p: &Point| {
                let (x, y) = grid.sub_cell(p, cell, 1);
                x + 2 * y
            };
            let mut starts = [0; 5];
            bucket(pts, child, &mut starts, &mut self.scratch);
            for (q, c) in cell.children().into_iter().enumerate() {
                if starts[q + 1] > starts[q] {
                    self.ranges[patch].insert(c, start + starts[q]..start + starts[q + 1]);
                }
            }
        }
        for c in cell.children() {
            self.consider(patch, c);
        }
    }

    /// The cells to split, parents first, so that splitting `cell` keeps the tree balanced:
    /// no leaf beside (or diagonal to) another more than one level deeper, so texels grade
    /// from a sharp feature to the coarse surroundings and the filter (`Quadtree::filtered`,
    /// which interpolates within a level) keeps working next to it.
    fn balanced_closure(&self, patch: usize, cell: Cell, out: &mut Vec<Cell>) {
        if self.splits[patch].contains(&cell) || out.contains(&cell) {
            return;
        }
        let Some(Grid { w, h, .. }) = self.grids[patch] else {
            return;
        };
        if cell.depth > 0 {
            let (nw, nh) = ((w as i64) << cell.depth, (h as i64) << cell.depth);
            for dy in -1..=1i64 {
                for dx in -1..=1i64 {
                    let (x, y) = (cell.x as i64 + dx, cell.y as i64 + dy);
                    if (dx, dy) != (0, 0) && (0..nw).contains(&x) && (0..nh).contains(&y) {
                        let parent = Cell {
                            depth: cell.depth - 1,
                            x: (x / 2) as u32,
                            y: (y / 2) as u32,
                        };
                        self.balanced_closure(patch, parent, out);
                    }
                }
            }
        }
        out.push(cell);
    }
}

const MB: f64 = (1 << 20) as f64;

/// Orders `pts` by `key` (of each point's index and the point; below `starts.len() - 1`),
/// keeping the order of equal keys (a counting sort: the points are many, the keys few),
/// copying through `scratch`; `starts` gets where each key's points start, and their end
/// last.
fn bucket<T: Copy>(
    pts: &mut [T],
    key: impl Fn(usize, &T) -> usize,
    starts: &mut [usize],
    scratch: &mut Vec<T>,
) {
    starts.fill(0);
    for (i, p) in pts.iter().enumerate() {
        starts[key(i, p) + 1] += 1;
    }
    for b in 1..starts.len() {
        starts[b] += starts[b - 1];
    }
    scratch.clear();
    scratch.extend_from_slice(pts);
    // each key's next place, kept in its start: afterwards each start holds the key's end
    for (i, p) in scratch.iter().enumerate() {
        let k = key(i, p);
        pts[starts[k]] = *p;
        starts[k] += 1;
    }
    starts.copy_within(..starts.len() - 1, 1);
    starts[0] = 0;
}

/// Root cell (or cell on any level, with `n` cells) holding coordinate `x`.
fn cell_index(x: f32, n: u32) -> u32 {
    ((x * n as f32).max(0.0) as u32).min(n - 1)
}

/// The split rule.
struct Judge {
    scale: f64,
    min_photons: f64,
}

impl Judge {
    /// The priority of splitting `cell` with pilot points `pts`, or None if it does not pay.
    fn priority(&self, pts: &[Point], cell: Cell, grid: &Grid, patch_area: f64) -> Option<f64> {
        if (pts.len() as u64) < MIN_PILOT {
            return None;
        }
        let r = cell.rect(grid.w, grid.h);
        let child_area = 0.25 * patch_area * (r[2] - r[0]) * (r[3] - r[1]);
        // a run without noise loses nothing to finer texels: lit cells go down to the fixed
        // texels at least
        if self.scale == f64::INFINITY && cell.depth < grid.level {
            let s: f64 = pts.iter().map(|p| p.flux as f64).sum();
            return (s > 0.0).then(|| s / child_area.max(f64::MIN_POSITIVE));
        }
        let (mut s16, mut q_sum) = ([0f64; 16], 0f64);
        for p in pts {
            let (gx, gy) = grid.sub_cell(p, cell, 2);
            s16[gy * 4 + gx] += p.flux as f64;
            q_sum += (p.flux as f64).powi(2);
        }
        let s: f64 = s16.iter().sum();
        if s <= 0.0 {
            return None;
        }
        let s4: [f64; 4] = std::array::from_fn(|q| {
            let (cx, cy) = (2 * (q % 2), 2 * (q / 2));
            s16[cy * 4 + cx]
                + s16[cy * 4 + cx + 1]
                + s16[(cy + 1) * 4 + cx]
                + s16[(cy + 1) * 4 + cx + 1]
        });
        let spread = |sums: &[f64]| {
            let mean = s / sums.len() as f64;
            sums.iter().map(|x| (x - mean).powi(2)).sum::<f64>()
        };
        // light from beams finer than half the cell: split where it is not uniform
        let half = 0.5 * (r[2] - r[0]).min(r[3] - r[1]);
        let fine: f64 = pts
            .iter()
            .filter(|p| p.extent > 0.0 && (p.extent as f64) < half)
            .map(|p| p.flux as f64)
            .sum();
        if fine > FINE_SHARE * s {
            let d = spread(&s4).max(spread(&s16) / 4.0);
            return (d > FINE_SPREAD * s * s).then(|| d / child_area.max(f64::MIN_POSITIVE));
        }
        if self.scale * s * s / q_sum < 4.0 * self.min_photons {
            return None;
        }
        let noise = 1.0 + 1.0 / self.scale;
        // D's mean and standard deviation under uniformity, over Q: (k-1)/k and sqrt(2(k-1))/k
        let gain = |d: f64, k: f64| {
            let (mean, sd) = ((k - 1.0) / k * q_sum, (2.0 * (k - 1.0)).sqrt() / k * q_sum);
            (d > mean * noise + SIGNIFICANCE * sd).then_some(d - mean * noise)
        };
        let best = match (gain(spread(&s4), 4.0), gain(spread(&s16), 16.0)) {
            (None, None) => return None,
            (a, b) => a.unwrap_or(0.0).max(b.unwrap_or(0.0) / 4.0),
        };
        Some(best / child_area.max(f64::MIN_POSITIVE))
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    /// The grid of a patch of one root cell.
    const ONE_ROOT: Grid = Grid {
        w: 1,
        h: 1,
        level: 0,
        bits: FINER + 2,
    };

    /// An n x n lattice of beams of extent `extent` over the unit root cell, flux `f(u)`.
    fn beams(n: usize, extent: f32, f: impl Fn(f32) -> u64) -> Vec<Point> {
        (0..n * n)
            .map(|k| {
                let at = |i: usize| (i as f32 + 0.5) / n as f32;
                let (u, v) = (at(k % n), at(k / n));
                let p = PilotPoint {
                    patch: 0,
                    u,
                    v,
                    flux: f(u),
                    extent,
                };
                ONE_ROOT.place(&p)
            })
            .collect()
    }

    #[test]
    fn fine_beams_split_a_cell_where_their_light_changes_and_nowhere_else() {
        let judge = Judge {
            scale: 1.0,
            min_photons: 1.0,
        };
        let root = Cell {
            depth: 0,
            x: 0,
            y: 0,
        };
        let split = |pts: &[Point]| judge.priority(pts, root, &ONE_ROOT, 1.0).is_some();
        let edge = |u: f32| if u < 0.3 { 1000 } else { 10 };
        assert!(!split(&beams(32, 1.0 / 32.0, |_| 100)), "uniform light");
        assert!(split(&beams(32, 1.0 / 32.0, edge)), "an edge");
        // a ramp of 0.5 % across the cell is uniform enough
        let ramp = |u: f32| 100_000 + (500.0 * u) as u64;
        assert!(!split(&beams(32, 1.0 / 32.0, ramp)), "a faint ramp");
        // 16 beams draw the edge exactly: split; as photons (or beams as wide as the cell)
        // the same 16 points are too few to tell an edge from noise
        assert!(split(&beams(4, 0.25, edge)), "an edge from 16 fine beams");
        assert!(!split(&beams(4, 0.0, edge)), "16 photons");
        assert!(!split(&beams(4, 1.0, edge)), "16 wide beams");
    }
}
