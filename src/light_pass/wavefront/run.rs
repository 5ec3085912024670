//! One wavefront run's triangles: each split where its vertices disagree or the landing map
//! bends (`Run::walk`), and the flux of the triangles it ends at handed out as beams over
//! their landing triangles' texels, or as points (`Run::deposit`).

use super::trace::{ABSORBED, CAPPED, DROPPED, ESCAPED, LOSSES, Landing, PRUNED, Tracer, Vertex};
use super::{MAX_LEVELS, Sink, Source, WavefrontStats};
use crate::geometry::Sphere;
use crate::light_pass::Ledger;
use crate::lightmap::adaptive::PilotPoint;
use crate::lightmap::{Layout, coverage};
use crate::sampling::mix64;
use crate::scene::Scene;
use glam::DVec3;
use rustc_hash::FxHashMap;

/// Share of a triangle's flux its vertices may disagree on (branches not all three have)
/// before it is split: smaller disagreements (faint branches crossing the pruning threshold
/// or a boundary) go to points at once.
const SPLIT_SHARE: f64 = 1e-2;
/// How far (in texels of the landing patch, where it lands) a vertex's landing may stray
/// from the midpoint of its neighbours' before the triangles there are split.
const BEND: f64 = 2.0;
/// Share of a vertex's landed flux a branch needs for its bending to count.
const BEND_SHARE: f64 = 1e-2;

/// One run's wavefront state.
pub(super) struct Run<'a> {
    pub(super) scene: &'a Scene,
    pub(super) tracer: Tracer<'a>,
    pub(super) layout: &'a Layout,
    pub(super) sink: Sink<'a>,
    /// Quanta per watt of flux density per unit square area, per channel (the lightmap's N
    /// over its quantum).
    pub(super) scale: [f64; 3],
    pub(super) world: &'a Sphere,
}

impl Run<'_> {
    /// The traced vertex at (u, v) of source `s`'s emission square.
    pub(super) fn vertex(&self, s: &Source, at: (f64, f64)) -> Vertex {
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
    pub(super) fn bends(&self, a: &Vertex, b: &Vertex, m: &Vertex) -> bool {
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
    pub(super) fn walk<'v>(
        &self,
        t: Split<'v>,
        mids: &'v FxHashMap<Key, Vertex>,
        visit: &mut impl FnMut(Visit<'v>),
    ) {
        let Split { p, v, level, bent } = t;
        let agree = v[0].agrees(v[1]) && v[0].agrees(v[2]);
        let split = bent || (!agree && disagreement(v) > SPLIT_SHARE);
        if split && level < MAX_LEVELS {
            let mid = |a: (f64, f64), b: (f64, f64)| (0.5 * (a.0 + b.0), 0.5 * (a.1 + b.1));
            let m = [mid(p[0], p[1]), mid(p[1], p[2]), mid(p[2], p[0])];
            if let [Some(m0), Some(m1), Some(m2)] = m.map(|at| mids.get(&key_of(at))) {
                let bent = self.bends(v[0], v[1], m0)
                    || self.bends(v[1], v[2], m1)
                    || self.bends(v[2], v[0], m2);
                let children = [
                    ([p[0], m[0], m[2]], [v[0], m0, m2]),
                    ([m[0], p[1], m[1]], [m0, v[1], m1]),
                    ([m[2], m[1], p[2]], [m2, m1, v[2]]),
                    ([m[0], m[1], m[2]], [m0, m1, m2]),
                ];
                for (p, v) in children {
                    let level = level + 1;
                    self.walk(Split { p, v, level, bent }, mids, visit);
                }
                return;
            }
            for at in m {
                if !mids.contains_key(&key_of(at)) {
                    visit(Visit::Missing(at));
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
    pub(super) fn deposit(&self, light: &crate::scene::Light, v: [&Vertex; 3], out: &mut Out) {
        let ledger = &mut out.ledger;
        let measure = light.wavefront_measure(v[0].at, v[1].at, v[2].at);
        // quanta per unit of a vertex's flux density: a third of the triangle each
        let k: [f64; 3] = self.scale.map(|s| s * measure / 3.0);
        let quanta = |x: DVec3, f: f64| -> [u64; 3] {
            [x.x * k[0], x.y * k[1], x.z * k[2]].map(|q| crate::light_pass::ledger::quanta(q * f))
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

/// A triangle of a source's square on its way down the splits: its corners and their
/// vertices, its level and whether the landing map bends around it.
pub(super) struct Split<'v> {
    pub(super) p: [(f64, f64); 3],
    pub(super) v: [&'v Vertex; 3],
    pub(super) level: u32,
    pub(super) bent: bool,
}

/// What `Run::walk` tells its visitor.
pub(super) enum Visit<'v> {
    /// A triangle it ends at: its vertices, and whether their branches agree.
    Leaf([&'v Vertex; 3], bool),
    /// A midpoint it lacked (its place on the square).
    Missing((f64, f64)),
}

/// What names a vertex of a source's square: the bits of its coordinates. Base corners come
/// from one expression (`i / n`), and a split's midpoint from its edge's ends alone
/// (`0.5 (a + b)`, the same for both orders), so every triangle that shares a vertex names it
/// alike.
pub(super) type Key = u128;

/// The key of the point `p` of the square.
pub(super) fn key_of(p: (f64, f64)) -> Key {
    (p.0.to_bits() as u128) << 64 | p.1.to_bits() as u128
}

/// What one cell's triangles handed out.
#[derive(Default)]
pub(super) struct Out {
    pub(super) ledger: Ledger,
    pub(super) stats: WavefrontStats,
    pub(super) points: Vec<PilotPoint>,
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
