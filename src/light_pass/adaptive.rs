//! Adaptive lightmaps' light pass: a pilot of independent photons (and, where the scene has
//! wavefronts, the beams of a coarser wavefront as points) decides each patch's quadtree of
//! texels (`lightmap::adaptive`), then the run's photons and wavefronts are shot into it.
//! The pilot's photons leave every light, also those the wavefronts stand in for: photons
//! land where the light is bright, beams wherever it lands at all (dim light included), and
//! the trees need both (on glass_ball at 65k vertices, caustic-pixel relMSE 0.012 against
//! 0.040 from beams alone and 0.129 from photons alone).

use super::texels::Texels;
use super::{BATCH, Ledger, LightPassOptions, Sources, shard_batches};
use crate::lightmap::adaptive::{self, Adaptive, PilotPoint};
use crate::lightmap::{Layout, Lighting};
use crate::scene::Scene;
use rayon::prelude::*;
use std::sync::Arc;

/// Photons of an adaptive run's pilot: a quarter of the run's, but no fewer than the run's
/// own or 65,536 (a small run's pilot could not see its caustics), and at most 16 Mi.
pub fn pilot_photons(photons: u64) -> u64 {
    photons.div_ceil(4).max(photons.min(1 << 16)).min(1 << 24)
}

/// Flag of the pilot's photon stream indices: no run's batch index reaches it, so the pilot's
/// photons are independent of every run's.
const PILOT_STREAMS: u64 = 1 << 63;

/// The light pass into adaptive texels refining `layout`: caustic photons, or (`indirect`)
/// indirect ones. A pilot (`Sources::pilot_photons` more photons, from streams of their own,
/// traced by every shard so all shards build the same trees) decides each patch's quadtree
/// (`lightmap::adaptive`); then the run's photons are shot into it. The tree does not depend
/// on them, so each texel's estimate stays unbiased, and its flux equals a fixed-texel run's
/// of the same photons exactly.
pub(super) fn run_adaptive(
    scene: &Scene,
    layout: &Layout,
    indirect: bool,
    opts: &LightPassOptions,
    adaptive: &Adaptive,
    batch_done: &(dyn Fn() + Sync),
) -> Result<(Lighting, Ledger), String> {
    let sources = Sources::new(scene, indirect, opts.photons);
    // the pilot's photons leave every light, those the wavefronts stand in for too
    let every = Sources::photons_only(scene, indirect);
    let tracer = every.tracer(layout);
    let pilot = LightPassOptions {
        photons: sources.pilot_photons(opts.photons),
        ..*opts
    };
    let refinable: Vec<bool> = layout
        .patches
        .iter()
        .map(|p| p.root_grid().is_some())
        .collect();
    let landed: Vec<Vec<PilotPoint>> = (0..pilot.photons.div_ceil(BATCH))
        .into_par_iter()
        .map(|b| {
            let mut out = Vec::new();
            tracer.batch(
                &pilot,
                b,
                PILOT_STREAMS | b,
                &mut Ledger::default(),
                &mut |l| {
                    if refinable[l.patch] {
                        out.push(PilotPoint {
                            patch: l.patch as u32,
                            u: l.u,
                            v: l.v,
                            flux: l.quanta.iter().sum(),
                            extent: 0.0,
                        });
                    }
                },
            );
            batch_done();
            out
        })
        .collect();
    let mut points = landed.concat();
    if let Some(w) = &sources.wavefronts {
        let beams = w.pilot(layout, sources.emission.quantum, &pilot);
        points.extend(beams.into_iter().filter(|p| refinable[p.patch as usize]));
    }
    // the run's photons per pilot photon; where wavefronts stand in for every light the run
    // adds no noise, as if it shot photons without end
    let scale = match sources.emission.shoots() {
        true => opts.photons as f64 / pilot.photons.max(1) as f64,
        false => f64::INFINITY,
    };
    let trees = adaptive::trees(layout, &points, scale, adaptive)?;
    let layout = layout.refine(trees)?;
    let texels = Texels::new(layout.texels());
    let mine = shard_batches(opts.photons, opts.shard);
    let ledger = sources
        .tracer(&layout)
        .shoot_into(&texels, opts, mine.clone(), batch_done);
    let lightmap = texels.into_lightmap(scene.hash, sources.emission.quantum, opts, mine);
    let layout = Arc::new(layout);
    Ok((Lighting { layout, lightmap }, ledger))
}
