//! Helpers shared by the integration tests.
#![allow(dead_code)]

use arvo::image_io::Image;
use arvo::scene::Scene;
use std::path::Path;

/// Builds a scene from TOML text (panics with the error message on bad input).
pub fn scene(text: &str) -> Scene {
    arvo::scene::parse(text, Path::new("test.toml")).unwrap_or_else(|e| panic!("{e}"))
}

/// A scene from TOML text with random photons for every light: for tests of the photon
/// estimator (by default wavefronts stand in for the photons of point, spot and directional
/// lights wherever they resolve the specular geometry).
pub fn photon_scene(text: &str) -> Scene {
    let mut s = scene(text);
    s.light.wavefront = arvo::scene::Wavefront::Off;
    s
}

/// Renders without progress reporting.
pub fn render(scene: &Scene) -> Image {
    arvo::eye_pass::render(scene, None, &|| {})
}

/// The example scenes' folder, `scenes/`.
pub fn scenes() -> std::path::PathBuf {
    Path::new(env!("CARGO_MANIFEST_DIR")).join("scenes")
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

/// Runs the `arvo` binary with `args`, failing the test (with its errors) where it fails.
pub fn arvo_ok(args: &[&str]) {
    let o = arvo(args);
    assert!(
        o.status.success(),
        "{args:?}: {}",
        String::from_utf8_lossy(&o.stderr)
    );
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

/// The worst absolute difference between two per-pixel lists, and where.
pub fn worst(got: &[f64], want: &[f64]) -> (f64, usize) {
    got.iter()
        .zip(want)
        .map(|(a, b)| (a - b).abs())
        .enumerate()
        .fold(
            (0.0, 0),
            |(m, at), (i, d)| if d > m { (d, i) } else { (m, at) },
        )
}

/// The irradiance each pixel of `s`'s eye pass shows from `e` (red channel x pi: white albedo,
/// no lights).
pub fn shown(s: &Scene, e: &arvo::lightmap::Irradiance) -> Vec<f64> {
    let img = arvo::eye_pass::render(s, Some(e), &|| {});
    img.pixels
        .iter()
        .map(|p| p.x as f64 * std::f64::consts::PI)
        .collect()
}

/// The eye pass on `field`, one irradiance per texel of the scene's own layout.
pub fn render_with(s: &Scene, field: Vec<glam::Vec3A>) -> Image {
    let e = arvo::lightmap::Irradiance::new(s.layout.clone(), field);
    arvo::eye_pass::render(s, Some(&e), &|| {})
}

/// A 2 x 2 m floor quad (u along +x from x = -1, v along -z from z = 1) under a point light
/// 2 m up, with `middle` (shape TOML) between them.
pub fn floor_scene(texel: f32, middle: &str, light_y: f32) -> String {
    format!(
        r#"
[lightmap]
texel_size = {texel}
[camera]
position = [0.0, 1.0, 5.0]
look_at = [0.0, 0.0, 0.0]
fov = 40.0
[materials.floor]
type = "diffuse"
albedo = [0.5, 0.5, 0.5]
[materials.air_glass]
type = "dielectric"
ior = 1.0
[materials.mirror]
type = "mirror"
reflectance = [0.8, 0.8, 0.8]
[[shapes]]
type = "quad"
material = "floor"
origin = [-1.0, 0.0, 1.0]
edge_u = [2.0, 0.0, 0.0]
edge_v = [0.0, 0.0, -2.0]
{middle}
[[lights]]
type = "point"
position = [0.0, {light_y}, 0.0]
intensity = [3.0, 3.0, 3.0]
"#
    )
}

/// An index-1.0 ball: the light passes through unchanged (smooth irradiance I h / r^3).
pub const BALL: &str = r#"
[[shapes]]
type = "sphere"
material = "air_glass"
center = [0.0, 1.0, 0.0]
radius = 0.5
"#;

/// A small valid scene: a diffuse floor, a glass ball, a point light and a quad light.
pub const GOOD: &str = r#"
[render]
width = 24
height = 16
spp = 4
[camera]
position = [0.0, 1.0, 3.0]
look_at = [0.0, 0.0, 0.0]
fov = 40.0
[materials.white]
type = "diffuse"
albedo = [0.8, 0.8, 0.8]
[materials.glass]
type = "dielectric"
ior = 1.5
[[shapes]]
type = "quad"
material = "white"
origin = [-2.0, 0.0, 2.0]
edge_u = [4.0, 0.0, 0.0]
edge_v = [0.0, 0.0, -4.0]
[[shapes]]
type = "sphere"
material = "glass"
center = [0.0, 0.5, 0.0]
radius = 0.5
[[lights]]
type = "point"
position = [1.0, 3.0, 1.0]
intensity = [5.0, 5.0, 5.0]
[[lights]]
type = "quad"
origin = [-0.5, 2.5, -0.5]
edge_u = [1.0, 0.0, 0.0]
edge_v = [0.0, 0.0, 1.0]
radiance = [2.0, 2.0, 2.0]
"#;

/// Runs `arvo light` on `scene` into `out` with extra flags.
pub fn light(scene: &Path, out: &Path, extra: &[&str]) -> std::process::Output {
    let mut args = vec![
        "light",
        scene.to_str().unwrap(),
        "-o",
        out.to_str().unwrap(),
        "--quiet",
    ];
    args.extend_from_slice(extra);
    arvo(&args)
}
