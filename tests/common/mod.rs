//! Helpers shared by the integration tests.
#![allow(dead_code)]

use arvo::image_io::Image;
use arvo::scene::Scene;
use std::path::Path;

/// Builds a scene from TOML text (panics with the error message on bad input).
pub fn scene(text: &str) -> Scene {
    arvo::scene::parse(text, Path::new("test.toml")).unwrap_or_else(|e| panic!("{e}"))
}

/// Renders without progress reporting.
pub fn render(scene: &Scene) -> Image {
    arvo::eye_pass::render(scene, None, &|| {})
}

/// A fresh empty directory under the system temp dir.
pub fn temp_dir(name: &str) -> std::path::PathBuf {
    let dir = std::env::temp_dir().join(format!("arvo-test-{name}-{}", std::process::id()));
    let _ = std::fs::remove_dir_all(&dir);
    std::fs::create_dir_all(&dir).unwrap();
    dir
}

/// Runs the `arvo` binary with `args`.
pub fn arvo(args: &[&str]) -> std::process::Output {
    std::process::Command::new(env!("CARGO_BIN_EXE_arvo"))
        .args(args)
        .output()
        .expect("run arvo")
}

/// The light pass of `photons` photons from `seed` (shard `shard`), as the scene asks (fixed or
/// adaptive texels): the lighting and where the flux went.
pub fn shoot(
    s: &Scene,
    photons: u64,
    seed: u64,
    shard: (u64, u64),
) -> (arvo::lightmap::Lighting, arvo::light_pass::Ledger) {
    let opts = arvo::light_pass::LightPassOptions {
        photons,
        seed,
        shard,
    };
    arvo::light_pass::run(s, &opts, &|| {}).unwrap_or_else(|e| panic!("{e}"))
}

/// The eye pass on `field`, one irradiance per texel of the scene's own layout.
pub fn render_with(s: &Scene, field: Vec<glam::Vec3A>) -> Image {
    let e = arvo::lightmap::Irradiance::new(s.layout.clone(), field);
    arvo::eye_pass::render(s, Some(&e), &|| {})
}
