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

mod trace;

use super::tracer::Texels;
use super::{Ledger, LightPassOptions, shard_range};
use crate::geometry::Sphere;
use crate::lightmap::adaptive::PilotPoint;
use crate::lightmap::{Layout, coverage};
use crate::sampling::mix64;
use crate::scene::Scene;
use glam::DVec3;
use rayon::prelude::*;
use rustc_hash::FxHashMap;
use trace::{ABSORBED, CAPPED, DROPPED, ESCAPED, LOSSES, Landing, PRUNED, Tracer, Vertex};

/// Rows of base cells traced and deposited together (one parallel step each).
const BAND: u64 = 16;
/// Levels a triangle of the base grid is split down to where its vertices disagree. At equal
/// time a finer base grid beats deeper splits: glass_ball's caustic relMSE at 0.7 s was
/// 0.0044 with 2 levels (94k vertices traced) against 0.0076 with 3 (74k, a coarser grid).
pub const MAX_LEVELS: u32 = 2;
/// Share of a triangle's flux its vertices may disagree on (branches not all three have)
/// before it is split: smaller disagreements (faint branches crossing the pruning threshold
/// or a boundary) go to points at once.
const SPLIT_SHARE: f64 = 1e-2;
/// How far (in texels of the landing patch, where it lands) a vertex's landing may stray
/// from the midpoint of its neighbours' before the triangles there are split.
const BEND: f64 = 2.0;
/// Share of a vertex's landed flux a branch needs for its bending to count.
const BEND_SHARE: f64 = 1e-2;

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
                    let key = [(i, j), (i + 1, j), (i + 1, j + 1), (i, j + 1)]
                        .map(|(x, y)| lattice(x as u64, y));
                    let bent = bent(i, j) || bent(i + 1, j);
                    let half = |t: [usize; 3], v| Split {
                        p: t.map(|c| p[c]),
                        key: t.map(|c| key[c]),
                        v,
                        level: 0,
                        bent,
                    };
                    [half([0, 1, 2], [a, b, c]), half([0, 2, 3], [a, c, d])]
                };
                // the midpoints the band's splits need, traced once each (a midpoint is
                // shared by the triangles on both sides of its edge), a level at a time: each
                // round walks the triangles as deep as the vertices traced so far reach
                let mut mids: FxHashMap<u64, Vertex> = FxHashMap::default();
                for _ in 0..MAX_LEVELS {
                    let mut need: Vec<(u64, (f64, f64))> = (0..(end - start) * cells)
                        .into_par_iter()
                        .flat_map_iter(|k| {
                            let mut need = Vec::new();
                            for t in halves(k) {
                                run.walk(t, &mids, &mut |m| {
                                    if let Visit::Missing(key, at) = m {
                                        need.push((key, at));
                                    }
                                });
                            }
                            need
                        })
                        .collect();
                    need.sort_unstable_by_key(|m| m.0);
                    need.dedup_by_key(|m| m.0);
                    if need.is_empty() {
                        break;
                    }
                    let traced: Vec<Vertex> =
                        need.par_iter().map(|&(_, at)| run.vertex(s, at)).collect();
                    stats.vertices += traced.len() as u64;
                    mids.extend(need.into_iter().map(|m| m.0).zip(traced));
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

/// One run's wavefront state.
struct Run<'a> {
    scene: &'a Scene,
    tracer: Tracer<'a>,
    layout: &'a Layout,
    sink: Sink<'a>,
    /// Quanta per watt of flux density per unit square area, per channel (the lightmap's N
    /// over its quantum).
    scale: [f64; 3],
    world: &'a Sphere,
}

impl Run<'_> {
    /// The traced vertex at (u, v) of source `s`'s emission square.
    fn vertex(&self, s: &Source, at: (f64, f64)) -> Vertex {
        let light = &self.scene.lights[s.light];
        let Some(point) = light.wavefront_point(&self.scene.targets, s.target, self.world, at)
        else {
            return Vertex::default();
        };
        let mut vertex = match point.ray {
            Some((ray, flux, m)) => {
                let sig = mix64((s.index as u64) << 8 | m.min(255) as u64);
                self.tracer.vertex(ray, DVec3::from_array(flux), sig)
            }
            None => Vertex::default(),
        };
        vertex.at = point.at;
        vertex
    }

    /// Whether a branch that vertices `a` and `b` share lands, at the vertex `m` halfway
    /// between them, further from the midpoint of their landings than `BEND` texels of its
    /// patch where it lands: the map from the emission square to the patch bends there
    /// (toward a focus or a fold), and uniform beams would blur it. Faint branches (under
    /// `BEND_SHARE` of the vertex's landed flux) do not count. Never in an adaptive
    /// lightmap's pilot: its beams tell the trees where light lands and how much, and bends
    /// only sharpen the run's own beams (on glass_ball, judging them in the pilot too took a
    /// fifth of the light pass and changed caustic relMSE by under 2 %).
    fn bends(&self, a: &Vertex, b: &Vertex, m: &Vertex) -> bool {
        if let Sink::Pilot = self.sink {
            return false;
        }
        let landed: f64 = m.landings.iter().map(|l| l.flux.max_element()).sum();
        m.landings.iter().any(|l| {
            let (Some(x), Some(y)) = (a.find(l.sig), b.find(l.sig)) else {
                return false;
            };
            let du = l.u as f64 - 0.5 * (x.u as f64 + y.u as f64);
            let dv = l.v as f64 - 0.5 * (x.v as f64 + y.v as f64);
            l.flux.max_element() > BEND_SHARE * landed && du.hypot(dv) > BEND * self.texel_at(l)
        })
    }

    /// The side (in the patch's (u, v), the shorter one) of the texel that landing `l`
    /// falls in: its grid's, or its adaptive tree's leaf there.
    fn texel_at(&self, l: &Landing) -> f64 {
        let p = &self.layout.patches[l.patch];
        if let Some(tree) = &p.tree {
            let (_, r) = tree.leaf_rect(l.u, l.v);
            return (r[2] - r[0]).min(r[3] - r[1]);
        }
        let n = match p.mapping {
            crate::lightmap::Mapping::Grid { w, h } => w.max(h),
            crate::lightmap::Mapping::CubeFace { n }
            | crate::lightmap::Mapping::Triangles { n, .. } => n,
        };
        1.0 / n as f64
    }

    /// Walks triangle `t` of a source's square down to `MAX_LEVELS`, split where its
    /// vertices disagree or where the landing map bends, with the midpoints `mids` holds:
    /// `visit` gets each triangle it ends at (its vertices and whether they agree), and
    /// before one it ends at for want of midpoints, those missing.
    fn walk<'v>(
        &self,
        t: Split<'v>,
        mids: &'v FxHashMap<u64, Vertex>,
        visit: &mut impl FnMut(Visit<'v>),
    ) {
        let Split {
            p,
            key,
            v,
            level,
            bent,
        } = t;
        let agree = v[0].agrees(v[1]) && v[0].agrees(v[2]);
        let split = bent || (!agree && disagreement(v) > SPLIT_SHARE);
        if split && level < MAX_LEVELS {
            let mid = |a: (f64, f64), b: (f64, f64)| (0.5 * (a.0 + b.0), 0.5 * (a.1 + b.1));
            let m = [mid(p[0], p[1]), mid(p[1], p[2]), mid(p[2], p[0])];
            let mk = [(0, 1), (1, 2), (2, 0)].map(|(a, b)| halfway(key[a], key[b]));
            if let [Some(m0), Some(m1), Some(m2)] = mk.map(|k| mids.get(&k)) {
                let bent = self.bends(v[0], v[1], m0)
                    || self.bends(v[1], v[2], m1)
                    || self.bends(v[2], v[0], m2);
                let children = [
                    ([p[0], m[0], m[2]], [key[0], mk[0], mk[2]], [v[0], m0, m2]),
                    ([m[0], p[1], m[1]], [mk[0], key[1], mk[1]], [m0, v[1], m1]),
                    ([m[2], m[1], p[2]], [mk[2], mk[1], key[2]], [m2, m1, v[2]]),
                    ([m[0], m[1], m[2]], [mk[0], mk[1], mk[2]], [m0, m1, m2]),
                ];
                for (p, key, v) in children {
                    let level = level + 1;
                    self.walk(
                        Split {
                            p,
                            key,
                            v,
                            level,
                            bent,
                        },
                        mids,
                        visit,
                    );
                }
                return;
            }
            for (k, at) in mk.into_iter().zip(m) {
                if !mids.contains_key(&k) {
                    visit(Visit::Missing(k, at));
                }
            }
        }
        visit(Visit::Leaf(v, agree));
    }

    /// Hands out the flux of the triangle whose vertices are `v` (on `light`'s wavefront):
    /// beams for the branches all three share, points at the others' landings, the rest to
    /// the ledger's losses. Each piece is rounded to quanta on its own and booked as it is
    /// handed out, so the ledger balances exactly (the rounding moves less than a quantum,
    /// 2^-30 of a photon's flux, per piece).
    fn deposit(&self, light: &crate::scene::Light, v: [&Vertex; 3], out: &mut Out) {
        let ledger = &mut out.ledger;
        let measure = light.wavefront_measure(v[0].at, v[1].at, v[2].at);
        // quanta per unit of a vertex's flux density: a third of the triangle each
        let k: [f64; 3] = self.scale.map(|s| s * measure / 3.0);
        let quanta = |x: DVec3, f: f64| -> [u64; 3] {
            [x.x * k[0], x.y * k[1], x.z * k[2]].map(|q| super::ledger::quanta(q * f))
        };
        let book = |column: &mut [u128; 3], emitted: &mut [u128; 3], q: [u64; 3]| {
            Ledger::book(column, q);
            Ledger::book(emitted, q);
        };
        for c in 0..LOSSES {
            let q = quanta(v[0].lost[c] + v[1].lost[c] + v[2].lost[c], 1.0);
            let column = match c {
                ABSORBED => &mut ledger.absorbed,
                ESCAPED => &mut ledger.escaped,
                DROPPED => &mut ledger.dropped,
                PRUNED => &mut ledger.pruned,
                CAPPED => &mut ledger.capped,
                _ => unreachable!("five loss columns"),
            };
            book(column, &mut ledger.emitted, q);
        }
        PIECES.with_borrow_mut(|pieces| {
            for (t, vt) in v.iter().enumerate() {
                for l in &vt.landings {
                    let others = [(t + 1) % 3, (t + 2) % 3].map(|o| v[o].find(l.sig));
                    match others {
                        // a beam, handed out once, from the first vertex
                        [Some(a), Some(b)] if t == 0 => {
                            let ls = [l, a, b];
                            let flux = l.flux + a.flux + b.flux;
                            let tri = ls.map(|l| (l.u as f64, l.v as f64));
                            let centre = (
                                ((tri[0].0 + tri[1].0 + tri[2].0) / 3.0) as f32,
                                ((tri[0].1 + tri[1].1 + tri[2].1) / 3.0) as f32,
                            );
                            if let Sink::Pilot = self.sink {
                                let q = quanta(flux, 1.0);
                                let extent = |a: usize| {
                                    let x = tri.map(|p| if a == 0 { p.0 } else { p.1 });
                                    x[0].max(x[1]).max(x[2]) - x[0].min(x[1]).min(x[2])
                                };
                                out.points.push(PilotPoint {
                                    patch: l.patch as u32,
                                    u: centre.0,
                                    v: centre.1,
                                    flux: q.iter().sum(),
                                    extent: extent(0).max(extent(1)) as f32,
                                });
                                book(&mut ledger.deposited, &mut ledger.emitted, q);
                                continue;
                            }
                            let covered = coverage::cover(self.layout, l.patch, tri, pieces);
                            let mut total: f64 = pieces.iter().map(|p| p.1).sum();
                            if !covered || total.is_nan() || total <= 1e-24 {
                                let at = self.layout.texel(l.patch, l.local, centre.0, centre.1);
                                pieces.clear();
                                pieces.push((at, 1.0));
                                total = 1.0;
                            }
                            // booked once for the beam: the same sums as piece by piece
                            let mut handed = [0u128; 3];
                            for &(texel, area) in pieces.iter() {
                                let q = quanta(flux, area / total);
                                if let Sink::Texels(texels) = self.sink {
                                    texels.deposit(texel, q);
                                }
                                for (h, q) in handed.iter_mut().zip(q) {
                                    *h += q as u128;
                                }
                            }
                            for (c, h) in handed.into_iter().enumerate() {
                                ledger.deposited[c] += h;
                                ledger.emitted[c] += h;
                            }
                        }
                        [Some(_), Some(_)] => {}
                        // a branch not all three have: at its own landing, a third
                        _ => {
                            let q = quanta(l.flux, 1.0);
                            match self.sink {
                                Sink::Texels(texels) => {
                                    texels.deposit(self.layout.texel(l.patch, l.local, l.u, l.v), q)
                                }
                                Sink::Pilot => out.points.push(PilotPoint {
                                    patch: l.patch as u32,
                                    u: l.u,
                                    v: l.v,
                                    flux: q.iter().sum(),
                                    extent: 0.0,
                                }),
                            }
                            book(&mut ledger.deposited, &mut ledger.emitted, q);
                        }
                    }
                }
            }
        });
    }
}

/// A triangle of a source's square on its way down the splits: its corners, their lattice
/// keys (`lattice`) and vertices, its level and whether the landing map bends around it.
struct Split<'v> {
    p: [(f64, f64); 3],
    key: [u64; 3],
    v: [&'v Vertex; 3],
    level: u32,
    bent: bool,
}

/// What `Run::walk` tells its visitor.
enum Visit<'v> {
    /// A triangle it ends at: its vertices, and whether their branches agree.
    Leaf([&'v Vertex; 3], bool),
    /// A midpoint it lacked (its lattice key and place on the square).
    Missing(u64, (f64, f64)),
}

/// The key of base vertex (i, j) on the lattice of the deepest splits (2^MAX_LEVELS points
/// per base cell and side), which names every vertex a split may trace.
fn lattice(i: u64, j: u64) -> u64 {
    (i << MAX_LEVELS) << 32 | j << MAX_LEVELS
}

/// The key of the lattice point halfway between keys `a` and `b` (of a triangle's edge,
/// whose ends are an even number of lattice steps apart).
fn halfway(a: u64, b: u64) -> u64 {
    let half = |x: u64, y: u64| (x + y) / 2;
    half(a >> 32, b >> 32) << 32 | half(a & 0xffff_ffff, b & 0xffff_ffff)
}

/// What one cell's triangles handed out.
#[derive(Default)]
struct Out {
    ledger: Ledger,
    stats: WavefrontStats,
    points: Vec<PilotPoint>,
}

thread_local! {
    /// The texels a beam covers, reused from beam to beam.
    static PIECES: std::cell::RefCell<Vec<(usize, f64)>> = const { std::cell::RefCell::new(Vec::new()) };
}

/// The share of the flux of vertices `v` carried by branches that not all three have.
fn disagreement(v: [&Vertex; 3]) -> f64 {
    let (mut odd, mut all) = (0.0, 0.0);
    for t in 0..3 {
        for l in &v[t].landings {
            let shared = (0..3).all(|o| o == t || v[o].find(l.sig).is_some());
            if !shared {
                odd += l.flux.max_element();
            }
            all += l.flux.max_element();
        }
        all += v[t].lost.iter().map(|x| x.max_element()).sum::<f64>();
    }
    if all > 0.0 { odd / all } else { 0.0 }
}
