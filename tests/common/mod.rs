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
