//! arvo: a two-pass ("backwards raytracing", Arvo 1986) renderer for caustic-heavy scenes.
//! Data flows one way: scene file -> Scene -> (light pass -> Lighting) -> eye pass -> Image;
//! the conventions every module relies on are in `docs/DESIGN.md`.

pub mod accel; // the BVH over all shapes: closest hit, any hit, surface data
pub mod aov; // per-pixel buffers of the primary hits (masks, albedo, normal, depth)
pub mod budget; // photons and spp for a wall-clock budget, from probed rates
pub mod chart; // log-log error/time charts (plotters, bundled font)
pub mod compare; // forward-only vs two-pass vs reference: heat maps, metrics, HTML page
pub mod direct_light; // irradiance from the lights through shadow rays
pub mod error; // the error type; input errors map to exit status 2
pub mod eye_pass; // Whitted recursion from the camera
pub mod false_colour; // false-colour maps and labelled colour bars
pub mod footprint; // exact film-space means of a lightmap over a camera sample's film cell
pub mod geometry; // ray-shape intersection
pub mod image_io; // EXR / PNG frames, tone mapping, atomic writes
pub mod light; // light sources: units, shadow-ray light, emission, aimed photons
pub mod light_pass; // photons from the lights through specular chains into lightmaps
pub mod lightmap; // layouts, Lighting (layout + flux), the EXR store, stored-file rules, merging
pub mod metrics; // image error metrics (RMSE, relative MSE, mean ratio)
pub mod optics; // Fresnel, Snell, reflection, Beer-Lambert
pub mod ray_differential; // how a camera ray moves with film position, through mirrors and glass
pub mod reference; // unbiased references (light tracer, path tracer) and reference images
pub mod render; // every integrator behind one entry point; the two-pass recipe
pub mod sampling; // deterministic streams, stratified samples, light sampling
pub mod scatter; // stochastic specular scattering shared by the particle tracers
pub mod scene; // scene files -> Scene
pub mod spectrum; // wavelengths for dispersive glass: CIE 1931 to RGB, Cauchy / Abbe
pub mod sweep; // accuracy against time for every method (methods as data)
pub mod tiles; // images computed in parallel over tiles

pub use error::{Error, Result};
