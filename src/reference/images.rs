//! The reference images and pixel masks that `compare` and `sweep` judge methods by: a given
//! image or a light-traced one (the truth: every path; the model: only the paths two-pass
//! computes), the diffuse-primary pixels and the caustic pixels.

use super::light_trace;
use crate::aov::{self, HitKind};
use crate::error::{Error, Result};
use crate::image_io::Image;
use crate::scene::Scene;

/// Mixed into the scene's seed for the references' photons, so they are independent of the
/// methods they judge.
const REFERENCE_SALT: u64 = 0x5eed;

/// Which light paths a light-traced reference holds.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum Paths {
    /// Every path: the truth.
    All,
    /// Only light leaving the first diffuse vertex (L S* D E): the model two-pass computes.
    Model,
}

/// `given` (checked to be the scene's size; `what` names it in the error), or a light tracing
/// of `photons` photons of `paths`; with how it was made. `log` hears of a light tracing and
/// `progress` follows it.
pub fn reference(
    scene: &Scene,
    given: Option<&Image>,
    what: &str,
    photons: u64,
    paths: Paths,
    log: &dyn Fn(&str),
    progress: &dyn crate::render::Progress,
) -> Result<(Image, String)> {
    let s = &scene.settings;
    match given {
        Some(r) if (r.width, r.height) != (s.width, s.height) => Err(Error::Input(format!(
            "{what} is {}x{}, the scene renders {}x{}",
            r.width, r.height, s.width, s.height
        ))),
        Some(r) => Ok((r.clone(), "given".to_string())),
        None => {
            let depth = match paths {
                Paths::All => u32::MAX,
                Paths::Model => 1,
            };
            let only = if paths == Paths::Model {
                ", first diffuse vertex only"
            } else {
                ""
            };
            log(&format!("{what}: light tracing {photons} photons{only}"));
            progress.start(what, super::LIGHT_TRACE_CHUNKS, "chunks");
            let image = light_trace(scene, photons, s.seed ^ REFERENCE_SALT, depth, &|| {
                progress.step()
            });
            progress.finish();
            Ok((image, format!("light tracing, {photons} photons")))
        }
    }
}

/// The pixels whose camera rays first hit a diffuse surface (what a light tracer sees).
pub fn diffuse_mask(scene: &Scene) -> Vec<bool> {
    aov::render(scene)
        .kind
        .iter()
        .map(|k| *k == HitKind::Diffuse)
        .collect()
}

/// The caustic pixels: diffuse pixels where `model` holds clearly more (1.5x) than
/// forward-only raytracing of `scene` at 64 spp sees.
pub fn caustic_mask(scene: &mut Scene, diffuse: &[bool], model: &Image) -> Vec<bool> {
    let spp = std::mem::replace(&mut scene.settings.spp, 64);
    let forward = crate::eye_pass::render(scene, None, &|| {});
    scene.settings.spp = spp;
    (0..diffuse.len())
        .map(|i| {
            diffuse[i]
                && model.pixels[i].max_element() > 1.5 * forward.pixels[i].max_element() + 1e-6
        })
        .collect()
}
