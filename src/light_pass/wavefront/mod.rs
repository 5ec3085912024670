//! Caustic wavefronts: for each point, spot or directional light and each specular target,
//! a grid over the emission square (`Light::wavefront_point`: a triangle of the square is a
//! spherical triangle of directions, or a triangle across a directional beam, whose measure
//! is exact) whose vertices are traced deterministically through every specular branch
//! (`trace`). Where a triangle's three vertices have branches of the same signatures, each
//! common branch is a beam: its flux (the triangle's measure times the mean of its
//! vertices' flux densities) is spread over
//! the triangle its three landings make in the patch's (u, v), by exact coverage of the
//! texels (`lightmap::coverage`). Triangles whose vertices disagree are split in four (new
//! vertices traced, each once for the triangles on both sides of its edge) down to
//! `MAX_LEVELS`; below that what still disagrees is deposited at the
//! vertices' own landings, a third each. Every amount is handed out in integer quanta and
//! booked as it is, so the ledger balances to the quantum and sums do not depend on the
//! thread count. The flux is scaled by the run's photon count, the lightmap's N, so the
//! wavefront's texels read like the photons' they replace.
//!
//! Here: the sources, their grids and the band-by-band driver; `run`: one run's splits and
//! deposits; `trace`: one vertex's branches.

mod run;
mod trace;

use super::texels::Texels;
use super::{Ledger, LightPassOptions, shard_range};
use crate::geometry::Sphere;
use crate::lightmap::Layout;
use crate::lightmap::adaptive::PilotPoint;
use crate::scene::Scene;
use rayon::prelude::*;
use run::{Key, Out, Run, Split, Visit, key_of};
use rustc_hash::FxHashMap;
use trace::{Tracer, Vertex};

/// Rows of base cells traced and deposited together (one parallel step each).
const BAND: u64 = 16;
/// Levels a triangle of the base grid is split down to where its vertices disagree. At equal
/// time a finer base grid beats deeper splits: glass_ball's caustic relMSE at 0.7 s was
/// 0.0044 with 2 levels (94k vertices traced) against 0.0076 with 3 (74k, a coarser grid).
pub const MAX_LEVELS: u32 = 2;

/// One wavefront: a light and the specular target it is aimed at.
struct Source {
    /// Its place among the scene's wavefronts (it starts its branches' signatures).
    index: usize,
    light: usize,
    target: usize,
    /// Its share of the vertex budget (by flux).
    share: f64,
}

impl Source {
    /// Cells per side of its base grid when the wavefronts may trace `vertices`: half the
    /// budget goes to the base grids, the rest to the splits.
    fn cells(&self, vertices: u64) -> u64 {
        ((0.5 * vertices as f64 * self.share).sqrt() as u64)
            .saturating_sub(1)
            .max(1)
    }
}

/// The wavefronts of a scene.
pub(super) struct Wavefronts<'a> {
    scene: &'a Scene,
    sources: Vec<Source>,
    world: Sphere,
    /// The scene's vertex budget.
    pub(super) vertices: u64,
}

/// Where a wavefront run puts its flux: into texels, or (an adaptive lightmap's pilot) as
/// points at the beams' centres.
#[derive(Clone, Copy)]
enum Sink<'a> {
    Texels(&'a Texels),
    Pilot,
}

/// What a wavefront run did.
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq)]
pub struct WavefrontStats {
    /// Vertices traced.
    pub vertices: u64,
    /// Triangles deposited as beams, all branches agreeing.
    pub beams: u64,
    /// Triangles at the deepest level whose disagreeing branches went to points.
    pub mixed: u64,
}

impl WavefrontStats {
    /// Both runs' counts added.
    pub(super) fn add(self, o: WavefrontStats) -> WavefrontStats {
        WavefrontStats {
            vertices: self.vertices + o.vertices,
            beams: self.beams + o.beams,
            mixed: self.mixed + o.mixed,
        }
    }
}

impl<'a> Wavefronts<'a> {
    /// The wavefronts `scene` asks for in a run of `photons` photons
    /// (`Scene::wavefront_vertices`), or None where it asks for none or none applies: they
    /// cover point, spot and directional lights in scenes without dispersion or motion blur.
    pub(super) fn new(scene: &'a Scene, photons: u64) -> Option<Self> {
        let vertices = scene.wavefront_vertices(photons)?;
        if scene.spectral || scene.motion_blur {
            return None;
        }
        let targets = &scene.targets;
        let world = super::emission::world_sphere(scene);
        // a light is covered where every one of its cones fits the map
        let fits = |l: &crate::scene::Light| {
            (0..targets.len()).all(|t| l.wavefront_point(targets, t, &world, (0.5, 0.5)).is_some())
        };
        let pairs: Vec<(usize, usize, f64)> = scene
            .lights
            .iter()
            .enumerate()
            .filter(|(_, l)| l.has_wavefront() && fits(l))
            .flat_map(|(i, l)| {
                (0..targets.len()).map(move |t| {
                    let f = l.reference_flux(std::slice::from_ref(&targets[t]), None);
                    (i, t, f.iter().cloned().fold(0.0, f64::max))
                })
            })
            .filter(|p| p.2 > 0.0)
            .collect();
        if pairs.is_empty() {
            return None;
        }
        let total: f64 = pairs.iter().map(|p| p.2).sum();
        let sources = pairs
            .into_iter()
            .enumerate()
            .map(|(index, (light, target, f))| Source {
                index,
                light,
                target,
                share: f / total,
            })
            .collect();
        Some(Wavefronts {
            scene,
            sources,
            world,
            vertices,
        })
    }

    /// Whether light `light`'s caustics come from wavefronts (its random photons are not shot).
    pub(super) fn covers(&self, light: usize) -> bool {
        self.sources.iter().any(|s| s.light == light)
    }

    /// Traces this shard's rows of every wavefront (`opts.shard`) into `texels` on `layout`,
    /// in quanta of `quantum`, scaled for a lightmap of `opts.photons` photons. Returns the
    /// ledger, with what was traced in its `wavefront`.
    pub(super) fn splat(
        &self,
        layout: &Layout,
        texels: &Texels,
        quantum: [f64; 3],
        opts: &LightPassOptions,
    ) -> Ledger {
        let sink = Sink::Texels(texels);
        self.trace(layout, sink, quantum, opts, self.vertices).0
    }

    /// An adaptive lightmap's pilot: the wavefronts at a quarter of the budget (at least
    /// 4096 vertices) on `layout`, each beam a point at the centre of its landing triangle
    /// with its flux (quanta of `quantum` for `opts.photons` photons, summed over channels).
    /// Every shard traces all of it, so that all build the same trees.
    pub(super) fn pilot(
        &self,
        layout: &Layout,
        quantum: [f64; 3],
        opts: &LightPassOptions,
    ) -> Vec<PilotPoint> {
        let vertices = (self.vertices / 4).max(4096);
        let whole = LightPassOptions {
            shard: (0, 1),
            ..*opts
        };
        self.trace(layout, Sink::Pilot, quantum, &whole, vertices).1
    }

    /// `splat` or `pilot` at a budget of `vertices`.
    fn trace(
        &self,
        layout: &Layout,
        sink: Sink,
        quantum: [f64; 3],
        opts: &LightPassOptions,
        vertices: u64,
    ) -> (Ledger, Vec<PilotPoint>) {
        let run = Run {
            scene: self.scene,
            tracer: Tracer {
                scene: self.scene,
                layout,
            },
            layout,
            sink,
            scale: [0, 1, 2].map(|c| opts.photons as f64 / quantum[c]),
            world: &self.world,
        };
        let mut ledger = Ledger::default();
        let mut stats = WavefrontStats::default();
        let mut points = Vec::new();
        for s in &self.sources {
            let cells = s.cells(vertices);
            let rows = shard_range(cells, opts.shard);
            let (r0, r1) = (rows.start, rows.end);
            if r0 >= r1 {
                continue;
            }
            let n = cells as f64;
            let width = cells + 1;
            // vertex rows `js`, traced in parallel
            let trace_rows = |js: std::ops::Range<u64>| -> Vec<Vec<Vertex>> {
                let flat: Vec<Vertex> = (js.start * width..js.end * width)
                    .into_par_iter()
                    .map(|k| run.vertex(s, ((k % width) as f64 / n, (k / width) as f64 / n)))
                    .collect();
                let mut rows = Vec::new();
                let mut flat = flat.into_iter();
                for _ in js {
                    rows.push(flat.by_ref().take(width as usize).collect());
                }
                rows
            };
            // rows `base..`: from the row before the shard's first (so that every shard
            // judges bends alike), in bands of `BAND` rows of cells
            let mut base = r0.saturating_sub(1);
            let mut rows = trace_rows(base..r0 + 1);
            stats.vertices += rows.len() as u64 * width;
            for start in (r0..r1).step_by(BAND as usize) {
                let end = (start + BAND).min(r1);
                let more = trace_rows(base + rows.len() as u64..end + 1);
                stats.vertices += more.len() as u64 * width;
                rows.extend(more);
                let at = |j: u64| &rows[(j - base) as usize];
                // where the landing map bends at each vertex of the band's lower rows, from
                // its neighbours along the row and across it (once per vertex)
                let bends: Vec<bool> = (0..(end - start) * width)
                    .into_par_iter()
                    .map(|k| {
                        let (i, j) = ((k % width) as usize, start + k / width);
                        let along = i > 0
                            && i < cells as usize
                            && run.bends(&at(j)[i - 1], &at(j)[i + 1], &at(j)[i]);
                        along || (j > 0 && run.bends(&at(j - 1)[i], &at(j + 1)[i], &at(j)[i]))
                    })
                    .collect();
                let bent = |i: usize, j: u64| bends[((j - start) * width) as usize + i];
                // cell k's two triangles, unsplit (bent where the map bends at the cell's
                // lower corners)
                let halves = |k: u64| {
                    let (i, j) = ((k % cells) as usize, start + k / cells);
                    let (x0, x1) = (i as f64 / n, (i + 1) as f64 / n);
                    let (y0, y1) = (j as f64 / n, (j + 1) as f64 / n);
                    let (lower, upper) = (at(j), at(j + 1));
                    let (a, b, c, d) = (&lower[i], &lower[i + 1], &upper[i + 1], &upper[i]);
                    let p = [(x0, y0), (x1, y0), (x1, y1), (x0, y1)];
                    let bent = bent(i, j) || bent(i + 1, j);
                    let half = |t: [usize; 3], v| Split {
                        p: t.map(|c| p[c]),
                        v,
                        level: 0,
                        bent,
                    };
                    [half([0, 1, 2], [a, b, c]), half([0, 2, 3], [a, c, d])]
                };
                // the midpoints the band's splits need, traced once each (a midpoint is
                // shared by the triangles on both sides of its edge), a level at a time: each
                // round walks the triangles as deep as the vertices traced so far reach
                let mut mids: FxHashMap<Key, Vertex> = FxHashMap::default();
                for _ in 0..MAX_LEVELS {
                    let mut need: Vec<(f64, f64)> = (0..(end - start) * cells)
                        .into_par_iter()
                        .flat_map_iter(|k| {
                            let mut need = Vec::new();
                            for t in halves(k) {
                                run.walk(t, &mids, &mut |m| {
                                    if let Visit::Missing(at) = m {
                                        need.push(at);
                                    }
                                });
                            }
                            need
                        })
                        .collect();
                    need.sort_unstable_by_key(|&at| key_of(at));
                    need.dedup_by_key(|&mut at| key_of(at));
                    if need.is_empty() {
                        break;
                    }
                    let traced: Vec<Vertex> =
                        need.par_iter().map(|&at| run.vertex(s, at)).collect();
                    stats.vertices += traced.len() as u64;
                    mids.extend(need.into_iter().map(key_of).zip(traced));
                }
                let (l, st, pts) = (0..(end - start) * cells)
                    .into_par_iter()
                    .map(|k| {
                        let mut out = Out::default();
                        for t in halves(k) {
                            run.walk(t, &mids, &mut |m| match m {
                                Visit::Leaf(v, agree) => {
                                    match agree {
                                        true => out.stats.beams += 1,
                                        false => out.stats.mixed += 1,
                                    }
                                    run.deposit(&run.scene.lights[s.light], v, &mut out);
                                }
                                // the rounds above traced every midpoint a split needs
                                Visit::Missing(..) => debug_assert!(false, "a midpoint untraced"),
                            });
                        }
                        (out.ledger, out.stats, out.points)
                    })
                    .reduce(
                        || (Ledger::default(), WavefrontStats::default(), Vec::new()),
                        |mut a, b| {
                            a.2.extend(b.2);
                            (a.0.add(b.0), a.1.add(b.1), a.2)
                        },
                    );
                ledger = ledger.add(l);
                stats = stats.add(st);
                points.extend(pts);
                // the next band needs rows from its first's predecessor on
                let keep = end - 1;
                rows.drain(..(keep - base) as usize);
                base = keep;
            }
        }
        ledger.wavefront = stats;
        (ledger, points)
    }
}
