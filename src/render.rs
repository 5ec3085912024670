//! One way to render: every integrator behind one entry point, and the two-pass recipe (light
//! pass, then the eye pass on the lighting it returns) written once, for the CLI, `compare`,
//! `sweep` and the tests alike.

use crate::error::{Error, Result};
use crate::image_io::Image;
use crate::light_pass::{self, Ledger, LightPassOptions};
use crate::lightmap::Lighting;
use crate::scene::Scene;
use crate::{eye_pass, reference, tiles};
use std::time::Instant;

/// What long work reports as it goes: a stage of `len` steps starts, steps end (from any
/// thread), the stage ends.
pub trait Progress: Sync {
    /// A stage of `len` steps counted in `unit` begins.
    fn start(&self, what: &str, len: u64, unit: &str);
    /// One step of the current stage is done.
    fn step(&self);
    /// The current stage is over.
    fn finish(&self);
}

/// Progress that reports nothing.
pub struct Silent;

impl Progress for Silent {
    fn start(&self, _: &str, _: u64, _: &str) {}
    fn step(&self) {}
    fn finish(&self) {}
}

/// Where a two-pass render's lightmap comes from.
#[derive(Clone, Debug)]
pub enum Lightmaps {
    /// A light pass of the scene's photons and seed, run now.
    Shoot,
    /// Lighting made before (e.g. read with `lightmap::read_for`), and its indirect part
    /// if one was stored (made now where the scene asks for it and none was).
    Given {
        /// The caustic lightmap.
        caustic: Box<Lighting>,
        /// The indirect light, on the scene's indirect texels.
        indirect: Option<Box<Lighting>>,
    },
    /// None: forward-only, plain raytracing without caustics.
    Off,
}

/// The rendering methods.
#[derive(Clone, Debug)]
pub enum Integrator {
    /// The eye pass on a lightmap (or none).
    TwoPass(Lightmaps),
    /// Light tracing (reference) of the scene's photon count, connecting at most
    /// `diffuse_depth` diffuse vertices of each photon to the camera.
    LightTrace {
        /// `u32::MAX`: every path; 1: only the paths two-pass models.
        diffuse_depth: u32,
    },
    /// Path tracing (reference) with next-event estimation, at the scene's spp.
    PathTrace,
}

/// A light pass that ran, with where its flux went and how long it took.
#[derive(Clone, Debug)]
pub struct LightPassReport {
    /// Flux booked per column.
    pub ledger: Ledger,
    /// Wall-clock seconds.
    pub seconds: f64,
}

/// The indirect light a render made (`scene.light.indirect`), with its pass's report.
pub struct IndirectLight {
    /// Its texels and flux.
    pub lighting: Lighting,
    /// Its photons' ledger and time.
    pub report: LightPassReport,
}

/// A rendered image and the lighting it was rendered with.
pub struct Rendered {
    /// The image.
    pub image: Image,
    /// The lighting a light pass made for this render (the caller has any it gave).
    pub lighting: Option<Lighting>,
    /// The light pass, when one ran.
    pub light_pass: Option<LightPassReport>,
    /// The indirect light, when the scene asks for it.
    pub indirect: Option<IndirectLight>,
}

/// Renders `scene` (its settings and photon budget) with `integrator`.
pub fn render(scene: &Scene, integrator: &Integrator, progress: &dyn Progress) -> Result<Rendered> {
    let s = &scene.settings;
    let tiles = tiles::tile_count(s.width, s.height);
    let image_only = |image| Rendered {
        image,
        lighting: None,
        light_pass: None,
        indirect: None,
    };
    Ok(match integrator {
        Integrator::TwoPass(Lightmaps::Shoot) => {
            let opts = LightPassOptions {
                photons: scene.light.photons,
                seed: s.seed,
                shard: (0, 1),
            };
            two_pass(scene, &opts, progress)?
        }
        Integrator::TwoPass(Lightmaps::Given { caustic, indirect }) => {
            let made = match (indirect, scene.indirect_layout.is_some()) {
                (None, true) => {
                    let opts = LightPassOptions {
                        photons: scene.light.photons,
                        seed: s.seed,
                        shard: (0, 1),
                    };
                    shoot_indirect(scene, &opts, progress)?
                }
                _ => None,
            };
            let indirect = indirect.as_deref().or(made.as_ref().map(|m| &m.lighting));
            Rendered {
                image: eye(scene, Some(caustic), indirect, progress),
                lighting: None,
                light_pass: None,
                indirect: made,
            }
        }
        Integrator::TwoPass(Lightmaps::Off) => image_only(eye(scene, None, None, progress)),
        Integrator::LightTrace { diffuse_depth } => {
            progress.start("light tracing", reference::LIGHT_TRACE_CHUNKS, "chunks");
            let image =
                reference::light_trace(scene, scene.light.photons, s.seed, *diffuse_depth, &|| {
                    progress.step()
                });
            progress.finish();
            image_only(image)
        }
        Integrator::PathTrace => {
            progress.start("path tracing", tiles, "tiles");
            let image = reference::path_trace(scene, s.spp, s.seed, &|| progress.step());
            progress.finish();
            image_only(image)
        }
    })
}

/// Both passes: the light pass of `opts` (adaptive if the scene asks, with the indirect
/// light beside it), then the eye pass on the lighting it returns.
pub fn two_pass(
    scene: &Scene,
    opts: &LightPassOptions,
    progress: &dyn Progress,
) -> Result<Rendered> {
    let ((lighting, light_pass), indirect) = shoot_both(scene, opts, progress)?;
    Ok(Rendered {
        image: eye(
            scene,
            Some(&lighting),
            indirect.as_ref().map(|i| &i.lighting),
            progress,
        ),
        lighting: Some(lighting),
        light_pass: Some(light_pass),
        indirect,
    })
}

/// The light pass of `opts` (adaptive if the scene asks) and the indirect light beside it,
/// run at once as one stage of `progress`: each fills the cores the other leaves idle (the
/// caustic pass builds its adaptive trees on one thread). Each report times its own pass
/// from when it began; the two overlap, so their sum is not the stage's wall time. Where
/// one fails the other still runs to its end (the caustic pass's error is the one returned).
pub fn shoot_both(
    scene: &Scene,
    opts: &LightPassOptions,
    progress: &dyn Progress,
) -> Result<((Lighting, LightPassReport), Option<IndirectLight>)> {
    let batches = light_pass::traced_batches(scene, opts.photons, false, opts.shard)
        + match scene.indirect_layout {
            Some(_) => light_pass::traced_batches(scene, opts.photons, true, opts.shard),
            None => 0,
        };
    progress.start("light pass", batches, "photon batches");
    let step = || progress.step();
    let (caustic, indirect) = rayon::join(
        || caustic_light(scene, opts, &step),
        || indirect_light(scene, opts, &step),
    );
    progress.finish();
    Ok((caustic?, indirect?))
}

/// The indirect light of `opts`'s photons where the scene asks for it (None where it does
/// not), reported to `progress`; fails only when adaptive texels do not fit their budget.
pub fn shoot_indirect(
    scene: &Scene,
    opts: &LightPassOptions,
    progress: &dyn Progress,
) -> Result<Option<IndirectLight>> {
    if scene.indirect_layout.is_none() {
        return Ok(None);
    }
    let batches = light_pass::traced_batches(scene, opts.photons, true, opts.shard);
    progress.start("indirect light", batches, "photon batches");
    let made = indirect_light(scene, opts, &|| progress.step());
    progress.finish();
    made
}

/// `shoot_indirect`'s work, calling `step` after each batch.
fn indirect_light(
    scene: &Scene,
    opts: &LightPassOptions,
    step: &(dyn Fn() + Sync),
) -> Result<Option<IndirectLight>> {
    let start = Instant::now();
    let Some(made) = light_pass::run_indirect(scene, opts, step) else {
        return Ok(None);
    };
    let (lighting, ledger) =
        made.map_err(|m| Error::Input(format!("adaptive lightmap (indirect part): {m}")))?;
    let seconds = start.elapsed().as_secs_f64();
    Ok(Some(IndirectLight {
        lighting,
        report: LightPassReport { ledger, seconds },
    }))
}

/// The light pass of `opts` (adaptive if the scene asks), reported to `progress`.
pub fn shoot(
    scene: &Scene,
    opts: &LightPassOptions,
    progress: &dyn Progress,
) -> Result<(Lighting, LightPassReport)> {
    let batches = light_pass::traced_batches(scene, opts.photons, false, opts.shard);
    progress.start("light pass", batches, "photon batches");
    let made = caustic_light(scene, opts, &|| progress.step());
    progress.finish();
    made
}

/// `shoot`'s work, calling `step` after each batch.
fn caustic_light(
    scene: &Scene,
    opts: &LightPassOptions,
    step: &(dyn Fn() + Sync),
) -> Result<(Lighting, LightPassReport)> {
    let start = Instant::now();
    let (lighting, ledger) = light_pass::run(scene, opts, step)
        .map_err(|m| Error::Input(format!("adaptive lightmap: {m}")))?;
    let seconds = start.elapsed().as_secs_f64();
    Ok((lighting, LightPassReport { ledger, seconds }))
}

/// The eye pass with `lighting`'s irradiance (and `indirect`'s added), or forward-only.
fn eye(
    scene: &Scene,
    lighting: Option<&Lighting>,
    indirect: Option<&Lighting>,
    progress: &dyn Progress,
) -> Image {
    let s = &scene.settings;
    let irradiance = lighting.map(|l| match indirect {
        Some(i) => l.irradiance().with_indirect(i.irradiance()),
        None => l.irradiance(),
    });
    progress.start("rendering", tiles::tile_count(s.width, s.height), "tiles");
    let image = eye_pass::render(scene, irradiance.as_ref(), &|| progress.step());
    progress.finish();
    image
}
