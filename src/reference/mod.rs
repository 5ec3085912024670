//! Unbiased reference integrators that need no lightmap, so arvo's accuracy is measured
//! against something that is not the method itself.
//!
//! - The **light tracer** follows photons from every light through every kind of bounce and
//!   connects each diffuse vertex to the camera. It converges to the truth for diffuse surfaces
//!   seen directly, caustics included; it cannot show anything seen through glass or in a mirror
//!   (a pinhole camera cannot be hit by a specular path), nor the lights themselves.
//! - The **path tracer** follows camera paths with next-event estimation at diffuse vertices.
//!   It never finds a point or directional light's caustic (light through glass or off a mirror
//!   onto a diffuse surface), and finds area lights' caustics only by chance, slowly.

pub mod images;
mod light_tracer;
mod path_tracer;

pub use light_tracer::{CHUNKS as LIGHT_TRACE_CHUNKS, light_trace};
pub use path_tracer::path_trace;

/// Most bounces of a reference path (Russian roulette ends most much earlier).
pub const MAX_BOUNCES: u32 = 64;

/// Paths start Russian roulette after this many bounces.
pub const ROULETTE_AFTER: u32 = 3;
