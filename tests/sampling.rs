//! Stochastic sampling against geometry: antialiasing converges to a pixel's analytic coverage
//! of a straight edge, an area light's penumbra has the width similar triangles give, and
//! `render.light_samples` brings an area light's irradiance to its closed form at one spp.

mod common;

use arvo::image_io::Image;
use common::{render, scene};
use glam::Vec3A;

/// Area of the unit pixel square at (i, j) on the side `a x + b y + c >= 0` of a line.
fn coverage(i: u32, j: u32, (a, b, c): (f64, f64, f64)) -> f64 {
    let side = |p: (f64, f64)| a * p.0 + b * p.1 + c;
    let square = [
        (i as f64, j as f64),
        (i as f64 + 1.0, j as f64),
        (i as f64 + 1.0, j as f64 + 1.0),
        (i as f64, j as f64 + 1.0),
    ];
    let mut poly = Vec::new();
    for k in 0..4 {
        let (p, q) = (square[k], square[(k + 1) % 4]);
        let (sp, sq) = (side(p), side(q));
        if sp >= 0.0 {
            poly.push(p);
        }
        if (sp >= 0.0) != (sq >= 0.0) {
            let t = sp / (sp - sq);
            poly.push((p.0 + t * (q.0 - p.0), p.1 + t * (q.1 - p.1)));
        }
    }
    let n = poly.len();
    (0..n)
        .map(|k| poly[k].0 * poly[(k + 1) % n].1 - poly[(k + 1) % n].0 * poly[k].1)
        .sum::<f64>()
        .abs()
        / 2.0
}

/// A 32 x 32 view of an emitting quad (radiance 1) whose edge runs along the film line through
/// film points (4, 0) and (25, 32); the quad covers the film to the line's right.
fn edge_view(spp: u32) -> Image {
    let t = 20f64.to_radians().tan(); // fov 40 degrees
    let world = |fx: f64, fy: f64| {
        [
            (2.0 * fx / 32.0 - 1.0) * t,
            (1.0 - 2.0 * fy / 32.0) * t,
            -1.0,
        ]
    };
    let (p, q) = (world(4.0, 0.0), world(25.0, 32.0));
    let along = [q[0] - p[0], q[1] - p[1], 0.0];
    let start = [p[0] - 3.0 * along[0], p[1] - 3.0 * along[1], -1.0];
    let text = format!(
        r#"
[render]
width = 32
height = 32
spp = {spp}
[camera]
position = [0.0, 0.0, 0.0]
look_at = [0.0, 0.0, -1.0]
fov = 40.0
[[lights]]
type = "quad"
origin = [{}, {}, -1.0]
edge_u = [{}, {}, 0.0]
edge_v = [5.0, 0.0, 0.0]
radiance = [1.0, 1.0, 1.0]
"#,
        start[0],
        start[1],
        7.0 * along[0],
        7.0 * along[1]
    );
    render(&scene(&text))
}

#[test]
fn antialiasing_converges_to_the_analytic_edge_coverage() {
    // the line through (4, 0) and (25, 32) in film pixels; the emitter is on its right
    let line = (32.0, -21.0, -128.0);
    let err = |img: &Image| {
        let mut worst: f64 = 0.0;
        let mut sum = 0.0;
        for j in 0..32 {
            for i in 0..32 {
                let e = (img.at(i, j).x as f64 - coverage(i, j, line)).abs();
                worst = worst.max(e);
                sum += e;
            }
        }
        (worst, sum / 1024.0)
    };
    let (_, m16) = err(&edge_view(16));
    let (w256, m256) = err(&edge_view(256));
    assert!(w256 < 0.03, "worst pixel off by {w256} at 256 spp");
    assert!(
        m256 < 0.35 * m16,
        "mean error {m16} at 16 spp, {m256} at 256 spp"
    );
    // the edge crosses every row: coverage takes fractional values there
    assert!(
        edge_view(64)
            .pixels
            .iter()
            .filter(|p| p.x > 0.05 && p.x < 0.95)
            .count()
            >= 32
    );
}

#[test]
fn a_sphere_lights_penumbra_matches_similar_triangles() {
    // light of radius R at height H; an opaque half-plane at height h with its edge at x = 0
    let (r, big_h, h) = (0.2f32, 3.0f32, 1.0f32);
    let text = format!(
        r#"
[camera]
position = [0.0, 5.0, 5.0]
look_at = [0.0, 0.0, 0.0]
fov = 40.0
[materials.grey]
type = "diffuse"
albedo = [0.5, 0.5, 0.5]
[[shapes]]
type = "quad"
material = "grey"
origin = [-5.0, 0.0, 5.0]
edge_u = [10.0, 0.0, 0.0]
edge_v = [0.0, 0.0, -10.0]
[[shapes]]
type = "quad"
material = "grey"
origin = [0.0, {h}, 5.0]
edge_u = [5.0, 0.0, 0.0]
edge_v = [0.0, 0.0, -10.0]
[[lights]]
type = "sphere"
center = [0.0, {big_h}, 0.0]
radius = {r}
radiance = [10.0, 10.0, 10.0]
"#
    );
    let occluded = scene(&text);
    let free = scene(&text.replace(
        &format!("origin = [0.0, {h}, 5.0]"),
        "origin = [0.0, -1.0, 5.0]",
    ));
    use rand::RngExt;
    // irradiance on the floor at x, from the same 64 x 64 stratified light samples in both scenes
    let e = |s: &arvo::scene::Scene, x: f32| {
        let p = Vec3A::new(x, 0.0, 0.0);
        let mut rng = arvo::sampling::stream(1, 2);
        (0..4096)
            .map(|k| {
                arvo::direct_light::irradiance(s, p, (Vec3A::Y, Vec3A::Y), 0.0, 1, |_, _| {
                    (
                        ((k / 64) as f32 + rng.random::<f32>()) / 64.0,
                        ((k % 64) as f32 + rng.random::<f32>()) / 64.0,
                    )
                })
                .x
            })
            .sum::<f32>()
    };
    // the visible fraction of the light falls from 1 to 0 across the penumbra
    let xs: Vec<f32> = (0..=400).map(|k| -0.4 + 0.8 * k as f32 / 400.0).collect();
    let fraction: Vec<f32> = xs.iter().map(|&x| e(&occluded, x) / e(&free, x)).collect();
    let first_below = |level: f32| xs[fraction.iter().position(|&f| f < level).unwrap()];
    let width = first_below(0.005) - first_below(0.995);
    // similar triangles through the edge: the light's diameter, scaled by h / (H - h)
    let want = 2.0 * r * h / (big_h - h);
    assert!(
        (width - want).abs() < 0.1 * want,
        "penumbra {width} m, similar triangles {want} m"
    );
    assert!(
        (first_below(0.5)).abs() < 0.02,
        "the half-shadow sits under the edge"
    );
}

/// Irradiance (per unit radiance) at a point a height `h` below a corner of a parallel
/// rectangle of sides `a` x `b`: pi x the form factor to it.
fn corner_irradiance(a: f64, b: f64, h: f64) -> f64 {
    let (x, y) = (a / h, b / h);
    let (sx, sy) = ((1.0 + x * x).sqrt(), (1.0 + y * y).sqrt());
    0.5 * (x / sx * (y / sx).atan() + y / sy * (x / sy).atan())
}

#[test]
fn light_samples_bring_an_area_lights_irradiance_to_its_closed_form_at_one_spp() {
    // A 4 m square light (radiance 1) 2 m above a white floor; the camera sees a 7 cm patch
    // under its centre, where E varies by under 1e-3. At 1 spp, render.light_samples shadow
    // rays per pixel, stratified over the light, give each pixel the closed-form irradiance
    // (four corner rectangles) to within their noise; one ray per pixel leaves tens of percent
    // (the light's corners send a tenth of what its centre does).
    let text = |samples: u32| {
        format!(
            r#"
[render]
width = 8
height = 8
spp = 1
light_samples = {samples}
seed = 5
[camera]
position = [0.0, 1.0, 0.0]
look_at = [0.0, 0.0, 0.0]
up = [0.0, 0.0, -1.0]
fov = 4.0
[materials.white]
type = "diffuse"
albedo = [1.0, 1.0, 1.0]
[[shapes]]
type = "quad"
material = "white"
origin = [-4.0, 0.0, 4.0]
edge_u = [8.0, 0.0, 0.0]
edge_v = [0.0, 0.0, -8.0]
[[lights]]
type = "quad"
origin = [-2.0, 2.0, -2.0]
edge_u = [4.0, 0.0, 0.0]
edge_v = [0.0, 0.0, 4.0]
radiance = [1.0, 1.0, 1.0]
"#
        )
    };
    let want = 4.0 * corner_irradiance(2.0, 2.0, 2.0);
    let rms = |samples: u32| {
        let img = render(&scene(&text(samples)));
        let e: Vec<f64> = img
            .pixels
            .iter()
            .map(|p| p.x as f64 * std::f64::consts::PI)
            .collect();
        let n = e.len() as f64;
        let mean = e.iter().sum::<f64>() / n;
        let rms = (e.iter().map(|v| (v / want - 1.0).powi(2)).sum::<f64>() / n).sqrt();
        (mean / want - 1.0, rms)
    };
    let (bias_many, rms_many) = rms(1024);
    let (bias_one, rms_one) = rms(1);
    // 1024 stratified rays: relative noise ~1e-3 per pixel, the mean over 64 pixels tighter
    assert!(
        rms_many < 5e-3 && bias_many.abs() < 2e-3,
        "1024 rays: rms {rms_many:.2e}, mean off by {bias_many:.2e}"
    );
    assert!(
        rms_one > 0.05,
        "one ray: rms {rms_one:.3} should show the noise"
    );
    assert!(bias_one.abs() < 0.1, "one ray: mean off by {bias_one:.3}");
}
