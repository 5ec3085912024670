//! The thin-lens camera: sharp at the focus distance, the thin-lens circle of confusion off it,
//! and the light tracer's lens importance agreeing with the camera-side integrators.

mod common;

use arvo::reference::{light_trace, path_trace};
use common::{render, scene};

/// A small spherical emitter on the view axis at distance `d` (angular radius 0.003 in
/// tangent units), seen by a thin lens of radius `r` focused at `f`.
fn point_scene(d: f32, r: f32, f: f32) -> String {
    format!(
        r#"
[render]
width = 128
height = 128
spp = 512
[camera]
model = "thin_lens"
position = [0.0, 0.0, 0.0]
look_at = [0.0, 0.0, -1.0]
fov = 20.0
aperture = {r}
focus_distance = {f}
[[lights]]
type = "sphere"
center = [0.0, 0.0, {z}]
radius = {radius}
radiance = [1000.0, 1000.0, 1000.0]
"#,
        z = -d,
        radius = 0.003 * d
    )
}

/// Radius (pixels) of the uniform disc with the image's second moment about its centroid
/// (for a disc of radius R, the mean squared radius is R^2 / 2): robust to per-pixel noise.
fn blur_radius(text: &str) -> f32 {
    let img = render(&scene(text));
    let w = img.width as usize;
    let at = |i: usize| ((i % w) as f64 + 0.5, (i / w) as f64 + 0.5);
    let sum: f64 = img.pixels.iter().map(|p| p.x as f64).sum();
    let (cx, cy) = img
        .pixels
        .iter()
        .enumerate()
        .fold((0.0, 0.0), |(x, y), (i, p)| {
            (x + at(i).0 * p.x as f64, y + at(i).1 * p.x as f64)
        });
    let (cx, cy) = (cx / sum, cy / sum);
    let m2: f64 = img
        .pixels
        .iter()
        .enumerate()
        .map(|(i, p)| ((at(i).0 - cx).powi(2) + (at(i).1 - cy).powi(2)) * p.x as f64)
        .sum::<f64>()
        / sum;
    // take out the pixel box (mean squared radius 1/6 px^2) and the emitter's own disc
    let rho = 0.003 * PIXELS_PER_TANGENT as f64;
    (2.0 * (m2 - 1.0 / 6.0) - rho * rho).max(0.0).sqrt() as f32
}

/// Pixels per unit of image-plane tangent: 128 pixels across a 20-degree field of view.
const PIXELS_PER_TANGENT: f32 = 128.0 / (2.0 * 0.176_326_98);

#[test]
fn a_point_off_focus_blurs_to_the_thin_lens_circle_of_confusion() {
    let (r, f) = (0.08f32, 2.0f32);
    for d in [1.2f32, 4.0, 8.0] {
        let want = r * (1.0 / f - 1.0 / d).abs() * PIXELS_PER_TANGENT;
        let got = blur_radius(&point_scene(d, r, f));
        assert!(
            (got - want).abs() < 0.05 * want,
            "d = {d}: blur radius {got} px, thin lens says {want} px"
        );
    }
    // at the focus distance the point stays as sharp as through a pinhole
    let focused = blur_radius(&point_scene(f, r, f));
    let pinhole = blur_radius(&point_scene(f, 0.0, f));
    assert!(
        focused < 1.0 && (focused - pinhole).abs() < 0.3,
        "focused {focused} px, pinhole {pinhole} px"
    );
}

#[test]
fn light_tracing_and_path_tracing_agree_through_a_thin_lens() {
    let text = r#"
[render]
width = 40
height = 30
[camera]
model = "thin_lens"
position = [0.0, 1.0, 0.9]
look_at = [0.0, 1.0, 0.0]
fov = 80.0
aperture = 0.05
focus_distance = 0.6
[materials.white]
type = "diffuse"
albedo = [0.7, 0.7, 0.7]
[materials.red]
type = "diffuse"
albedo = [0.7, 0.1, 0.1]
[[shapes]]
type = "box"
material = "white"
center = [0.0, 1.0, -0.2]
size = [2.0, 2.0, 2.4]
[[shapes]]
type = "box"
material = "red"
center = [0.2, 0.4, -0.4]
size = [0.4, 0.8, 0.4]
[[lights]]
type = "point"
position = [-0.3, 1.7, -0.3]
intensity = [3.0, 3.0, 3.0]
"#;
    let s = scene(text);
    let lt = light_trace(&s, 3_000_000, 1, u32::MAX, &|| {});
    let pt = path_trace(&s, 512, 2, &|| {});
    let mask: Vec<bool> = arvo::aov::render(&s)
        .kind
        .iter()
        .map(|k| *k == arvo::aov::HitKind::Diffuse)
        .collect();
    let m = arvo::metrics::compare(&lt, &pt, Some(&mask));
    // both unbiased: they must differ by no more than their own noise, measured by a second
    // independent run of each (two runs differ by twice one run's relMSE against the truth);
    // 1.3x allows the scatter of a relMSE estimated over the image's diffuse pixels
    let lt2 = light_trace(&s, 3_000_000, 3, u32::MAX, &|| {});
    let pt2 = path_trace(&s, 512, 4, &|| {});
    let noise = arvo::metrics::compare(&lt, &lt2, Some(&mask)).relmse / 2.0
        + arvo::metrics::compare(&pt, &pt2, Some(&mask)).relmse / 2.0;
    assert!(m.relmse < 1.3 * noise, "{m:?} against their noise {noise}");
    assert!((m.mean_ratio - 1.0).abs() < 0.02, "{m:?}");
}

#[test]
fn a_zero_aperture_thin_lens_is_the_pinhole() {
    let pin = render(&scene(
        &point_scene(3.0, 0.0, 2.0)
            .replace("model = \"thin_lens\"\n", "")
            .replace("aperture = 0\n", "")
            .replace("focus_distance = 2\n", ""),
    ));
    let lens = render(&scene(&point_scene(3.0, 0.0, 2.0)));
    assert_eq!(pin, lens);
}
