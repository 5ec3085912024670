//! The reference integrators against each other and against two-pass, convergence with budget,
//! and stability where methods fail.

mod common;

use arvo::image_io::Image;
use arvo::light_pass::LightPassOptions;
use arvo::metrics::{Metrics, compare};
use arvo::reference::{light_trace, path_trace};
use arvo::scene::Scene;
use common::scene;
use std::time::{Duration, Instant};

fn two_pass(s: &Scene, photons: u64, seed: u64) -> Image {
    let opts = LightPassOptions {
        photons,
        seed,
        shard: (0, 1),
    };
    let r = arvo::render::two_pass(s, &opts, &arvo::render::Silent).unwrap();
    let (inflow, outflow) = r.light_pass.expect("a light pass ran").ledger.totals();
    assert_eq!(inflow, outflow, "energy balance");
    r.image
}

fn diffuse_mask(s: &Scene) -> Vec<bool> {
    arvo::aov::render(s)
        .kind
        .iter()
        .map(|k| *k == arvo::aov::HitKind::Diffuse)
        .collect()
}

fn finite(img: &Image) -> bool {
    img.pixels
        .iter()
        .all(|p| p.is_finite() && p.min_element() >= 0.0)
}

/// A white floor, a glass ball and a point light: the floor is the only diffuse surface, so it
/// cannot light itself and two-pass models every path the light tracer sees on it (but light
/// that leaves the floor, enters the ball and lands on the floor again).
const BALL: &str = r#"
[render]
width = 64
height = 48
spp = 16
[lightmap]
texel_size = 0.02
[camera]
position = [0.0, 1.6, 3.0]
look_at = [0.0, 0.2, 0.0]
fov = 45.0
[materials.floor]
type = "diffuse"
albedo = [0.8, 0.8, 0.8]
[materials.glass]
type = "dielectric"
ior = 1.5
[[shapes]]
type = "quad"
material = "floor"
origin = [-1.5, 0.0, 1.5]
edge_u = [3.0, 0.0, 0.0]
edge_v = [0.0, 0.0, -3.0]
[[shapes]]
type = "sphere"
material = "glass"
center = [0.0, 0.5, 0.0]
radius = 0.5
[[lights]]
type = "point"
position = [-0.8, 2.4, 0.6]
intensity = [6.0, 6.0, 6.0]
"#;

#[test]
fn light_tracer_and_path_tracer_agree_without_caustics() {
    // a closed diffuse box lit by a quad light: every path both can find
    let text = r#"
[render]
width = 32
height = 32
[camera]
position = [0.0, 1.0, 3.4]
look_at = [0.0, 1.0, 0.0]
fov = 40.0
[materials.white]
type = "diffuse"
albedo = [0.7, 0.7, 0.7]
[materials.red]
type = "diffuse"
albedo = [0.7, 0.1, 0.1]
[[shapes]]
type = "box"
material = "white"
center = [0.0, 1.0, 0.0]
size = [2.0, 2.0, 2.0]
[[shapes]]
type = "quad"
material = "red"
origin = [-0.99, 0.0, 0.99]
edge_u = [0.0, 0.0, -1.98]
edge_v = [0.0, 2.0, 0.0]
[[lights]]
type = "quad"
origin = [-0.3, 1.99, -0.3]
edge_u = [0.6, 0.0, 0.0]
edge_v = [0.0, 0.0, 0.6]
radiance = [10.0, 10.0, 10.0]
"#;
    // the camera sits outside the box's front face: cut it away
    let s = scene(&text.replace("type = \"box\"\nmaterial = \"white\"\ncenter = [0.0, 1.0, 0.0]\nsize = [2.0, 2.0, 2.0]", "type = \"box\"\nmaterial = \"white\"\ncenter = [0.0, 1.0, -0.2]\nsize = [2.0, 2.0, 2.4]").replace("position = [0.0, 1.0, 3.4]", "position = [0.0, 1.0, 0.9]").replace("fov = 40.0", "fov = 80.0"));
    let lt = light_trace(&s, 2_000_000, 1, u32::MAX, &|| {});
    let pt = path_trace(&s, 256, 2, &|| {});
    let mask = diffuse_mask(&s);
    let m = compare(&lt, &pt, Some(&mask));
    // both are unbiased: what separates them is their own noise, measured by a second run of
    // each (the relMSE of two independent runs is twice one run's, against the truth)
    let lt2 = light_trace(&s, 2_000_000, 3, u32::MAX, &|| {});
    let pt2 = path_trace(&s, 256, 4, &|| {});
    let noise =
        compare(&lt, &lt2, Some(&mask)).relmse / 2.0 + compare(&pt, &pt2, Some(&mask)).relmse / 2.0;
    // the estimate of a relMSE over ~1000 pixels scatters by a few percent: 1.3x the noise
    // would already be a bias of about half the noise's size
    assert!(m.relmse < 1.3 * noise, "{m:?} against their noise {noise}");
    assert!((m.mean_ratio - 1.0).abs() < 0.02, "{m:?}");
}

#[test]
fn two_pass_and_light_tracing_agree_on_diffuse_pixels_as_budgets_grow() {
    let s = common::photon_scene(BALL);
    let mask = diffuse_mask(&s);
    let reference = light_trace(&s, 16_000_000, 3, u32::MAX, &|| {});
    let errors: Vec<Metrics> = [3_000u64, 30_000, 300_000]
        .iter()
        .map(|&n| compare(&two_pass(&s, n, 4), &reference, Some(&mask)))
        .collect();
    for m in &errors {
        assert!((m.mean_ratio - 1.0).abs() < 0.03, "{errors:?}");
    }
    // falls until the reference's own noise is reached
    assert!(
        errors[1].relmse < 0.9 * errors[0].relmse && errors[2].relmse < 1.02 * errors[1].relmse,
        "{errors:?}"
    );
    // the bound at the largest budget: the 16M-photon light tracer's own noise (measured by a
    // second, independent reference: two runs differ by twice one run's relMSE; 0.0031 here)
    // plus the model's bias, which more photons do not remove (errors[1] and errors[2] agree):
    // the lightmap's blur at the caustic's sharp edge and the light that leaves the floor and
    // returns through the ball, which two-pass does not model (the 0.9 % deficit of the mean
    // ratio). That bias measured 0.0036; 0.005 allows it 40 % and fails if it doubles.
    let reference2 = light_trace(&s, 16_000_000, 13, u32::MAX, &|| {});
    let noise = compare(&reference, &reference2, Some(&mask)).relmse / 2.0;
    assert!(
        errors[2].relmse < noise + 0.005,
        "{errors:?} against the reference's noise {noise}"
    );
}

#[test]
fn every_integrators_error_falls_with_its_budget() {
    let s = common::photon_scene(BALL);
    let mask = diffuse_mask(&s);
    let falls = |name: &str, images: Vec<Image>, reference: Image| {
        let e: Vec<f64> = images
            .iter()
            .map(|i| compare(i, &reference, Some(&mask)).rmse)
            .collect();
        // Monte Carlo error falls as budget^-1/2: each 4x step halves it (0.50-0.54 measured
        // for two-pass and light tracing; path tracing's stratified samples do better, 0.36-
        // 0.58), and 64x leaves 1/8 plus the reference's own noise: sqrt((1/64 + r) / (1 + r))
        // for a reference of 1/r times the first budget, 0.13-0.14 here. Bars: 0.625 a step
        // and 0.2 overall (25 % and 45 % slack for the error estimates' own noise). Two-pass
        // is judged against a longer two-pass run, so this is its variance alone; its bias is
        // judged against light tracing elsewhere.
        for k in 0..3 {
            assert!(e[k + 1] < 0.625 * e[k], "{name}: step {k}: {e:?}");
        }
        assert!(e[3] < 0.2 * e[0], "{name}: {e:?}");
    };
    let photons = [20_000u64, 80_000, 320_000, 1_280_000];
    falls(
        "two-pass",
        photons.iter().map(|&n| two_pass(&s, n, 5)).collect(),
        two_pass(&s, 8_000_000, 6),
    );
    falls(
        "light tracing",
        photons
            .iter()
            .map(|&n| light_trace(&s, n * 4, 7, u32::MAX, &|| {}))
            .collect(),
        light_trace(&s, 20_000_000, 8, u32::MAX, &|| {}),
    );
    let spp = [1u32, 4, 16, 64];
    falls(
        "path tracing",
        spp.iter().map(|&n| path_trace(&s, n, 9, &|| {})).collect(),
        path_trace(&s, 512, 10, &|| {}),
    );
}

#[test]
fn forward_only_error_on_caustic_pixels_does_not_fall_while_two_pass_converges() {
    // The truth and the caustic pixels both come from an independent integrator (light
    // tracing, first diffuse vertex only: the paths two-pass models), not from two-pass, so
    // neither assertion holds by construction: forward-only stays far from the truth there
    // however many samples it takes, and two-pass gets close. Indirect light is off: this
    // truth holds only the paths two-pass then computes.
    let s = scene(&BALL.replace("[lightmap]\n", "[lightmap]\nindirect = false\n"));
    let truth = light_trace(&s, 16_000_000, 5, 1, &|| {});
    let mut flat = scene(BALL);
    flat.settings.spp = 64;
    let forward = arvo::eye_pass::render(&flat, None, &|| {});
    let caustic: Vec<bool> = truth
        .pixels
        .iter()
        .zip(&forward.pixels)
        .map(|(t, f)| t.x > 1.5 * f.x + 1e-3)
        .collect();
    assert!(caustic.iter().filter(|&&c| c).count() > 5);
    let errors: Vec<f64> = [1u32, 4, 16, 64]
        .iter()
        .map(|&spp| {
            flat.settings.spp = spp;
            compare(
                &arvo::eye_pass::render(&flat, None, &|| {}),
                &truth,
                Some(&caustic),
            )
            .relmse
        })
        .collect();
    assert!(
        errors[3] > 0.8 * errors[0],
        "forward-only does not converge: {errors:?}"
    );
    // two-pass with 2M photons on adaptive texels: its relMSE there (0.16 measured at 16 spp,
    // 0.22 at 1024: the truth's photon noise on these dim pixels and the lightmap's blur of
    // the sharp focus) stays well below forward-only's (0.96: the caustic missing); a missing
    // lightmap gives forward-only's. Fixed 2 cm texels would spread the focus, hidden behind
    // the ball, over a texel that shows beside its silhouette: relMSE 77 once the eye pass
    // integrates every pixel (1024 spp), whatever the footprint rule.
    let adaptive = scene(&BALL.replace(
        "[lightmap]\n",
        "[lightmap]\nindirect = false\nadaptive = true\n",
    ));
    let tp = compare(&two_pass(&adaptive, 2_000_000, 11), &truth, Some(&caustic)).relmse;
    assert!(
        tp < 0.5 * errors[3],
        "two-pass {tp} vs forward-only {errors:?}"
    );
}

/// Runs every method on `text` with small budgets: each must finish within `limit`, give finite
/// non-negative pixels and, for the light pass, balance its energy exactly.
fn stable(name: &str, text: &str, photons: u64) {
    let start = Instant::now();
    let s = scene(text);
    assert!(finite(&two_pass(&s, photons, 12)), "{name}: two-pass");
    assert!(
        finite(&light_trace(&s, 20_000, 13, u32::MAX, &|| {})),
        "{name}: light tracing"
    );
    assert!(
        finite(&path_trace(&s, 2, 14, &|| {})),
        "{name}: path tracing"
    );
    assert!(
        start.elapsed() < Duration::from_secs(60),
        "{name}: took {:?}",
        start.elapsed()
    );
}

#[test]
fn two_pass_stays_finite_with_few_photons_and_extreme_patches() {
    stable("10 photons", BALL, 10);
    stable(
        "1-texel patches",
        &BALL.replace("texel_size = 0.02", "texel_size = 100.0"),
        50_000,
    );
    stable(
        "very fine patches",
        &BALL.replace("texel_size = 0.02", "texel_size = 0.0001"),
        50_000,
    );
    // a patch far smaller than one texel
    let tiny = BALL.replace("[[lights]]", "[[shapes]]\ntype = \"quad\"\nmaterial = \"floor\"\norigin = [0.3, 0.001, 0.3]\nedge_u = [0.001, 0.0, 0.0]\nedge_v = [0.0, 0.0, -0.001]\n[[lights]]");
    stable(
        "patch smaller than a texel",
        &tiny.replace("texel_size = 0.02", "texel_size = 0.5"),
        50_000,
    );
}

#[test]
fn hard_optical_configurations_finish_without_nan() {
    let light_inside = BALL.replace("position = [-0.8, 2.4, 0.6]", "position = [0.0, 0.5, 0.1]");
    stable("light inside glass", &light_inside, 50_000);
    let nested = BALL.replace("[[lights]]", "[[shapes]]\ntype = \"sphere\"\nmaterial = \"glass\"\ncenter = [0.0, 0.5, 0.0]\nradius = 0.3\n[[shapes]]\ntype = \"sphere\"\nmaterial = \"glass\"\ncenter = [0.0, 0.5, 0.0]\nradius = 0.15\n[[lights]]");
    stable("nested glass spheres", &nested, 50_000);
    // a diamond-like box with the light inside: most photons are trapped by total internal
    // reflection until the depth cap or roulette ends them
    let trap = BALL.replace("ior = 1.5", "ior = 2.4").replace("type = \"sphere\"\nmaterial = \"glass\"\ncenter = [0.0, 0.5, 0.0]\nradius = 0.5", "type = \"box\"\nmaterial = \"glass\"\ncenter = [0.0, 0.5, 0.0]\nsize = [0.8, 0.8, 0.8]").replace("position = [-0.8, 2.4, 0.6]", "position = [0.05, 0.55, 0.02]");
    stable("light-trapping glass", &trap, 50_000);
    let grazing = BALL.replace(
        "position = [-0.8, 2.4, 0.6]",
        "position = [-6.0, 0.05, 0.0]",
    );
    stable("grazing receiver", &grazing, 50_000);
}

#[test]
fn references_are_deterministic_at_any_thread_count() {
    let s = scene(BALL);
    let run = |threads: usize| {
        let pool = rayon::ThreadPoolBuilder::new()
            .num_threads(threads)
            .build()
            .unwrap();
        pool.install(|| {
            (
                light_trace(&s, 300_000, 21, u32::MAX, &|| {}),
                path_trace(&s, 4, 22, &|| {}),
            )
        })
    };
    let bits = |img: &Image| {
        img.pixels
            .iter()
            .flat_map(|p| p.to_array().map(f32::to_bits))
            .collect::<Vec<u32>>()
    };
    let (a, b) = (run(1), run(2));
    assert_eq!(
        bits(&a.0),
        bits(&b.0),
        "light tracing differs between 1 and 2 threads"
    );
    assert_eq!(
        bits(&a.1),
        bits(&b.1),
        "path tracing differs between 1 and 2 threads"
    );
    assert!(a.0.pixels.iter().any(|p| p.x > 0.0));
}

#[test]
fn aov_buffers_describe_the_primary_hits() {
    let s = scene(BALL);
    let aov = arvo::aov::render(&s);
    let n = (s.settings.width * s.settings.height) as usize;
    assert_eq!(aov.kind.len(), n);
    let count = |k| aov.kind.iter().filter(|&&x| x == k).count();
    use arvo::aov::HitKind::*;
    assert!(
        count(Diffuse) > n / 3 && count(Specular) > n / 20 && count(None) > 0 && count(Mixed) > 0,
        "{} {} {} {}",
        count(Diffuse),
        count(Specular),
        count(None),
        count(Mixed)
    );
    for i in 0..n {
        match aov.kind[i] {
            Diffuse => {
                assert_eq!(aov.object[i], 0.0, "only the floor is diffuse");
                assert!((aov.albedo.pixels[i] - glam::Vec3A::splat(0.8)).length() < 1e-6);
                assert!(
                    (aov.normal.pixels[i].length() - 1.0).abs() < 1e-4
                        && aov.depth.pixels[i].x > 0.0
                );
            }
            Specular => assert_eq!(aov.object[i], 1.0),
            None => assert_eq!(aov.object[i], -1.0),
            Mixed => {}
        }
    }
    // no diffuse pixel touches a specular or empty one (nothing leaks in between the rays)
    let (w, h) = (s.settings.width as usize, s.settings.height as usize);
    for y in 1..h - 1 {
        for x in 1..w - 1 {
            if aov.kind[y * w + x] == Diffuse {
                for (dx, dy) in [
                    (0, 1),
                    (1, 0),
                    (1, 1),
                    (2, 0),
                    (0, 2),
                    (2, 2),
                    (2, 1),
                    (1, 2),
                ] {
                    let k = aov.kind[(y + dy - 1) * w + x + dx - 1];
                    assert!(k == Diffuse || k == Mixed, "{k:?} beside a diffuse pixel");
                }
            }
        }
    }
    let dir = common::temp_dir("aov");
    arvo::aov::write(&aov, &dir).unwrap();
    let (w, h, mask) = arvo::aov::read_mask(&dir.join("mask_diffuse.png")).unwrap();
    assert_eq!((w, h), (s.settings.width, s.settings.height));
    assert_eq!(mask.iter().filter(|&&m| m).count(), count(Diffuse));
}
