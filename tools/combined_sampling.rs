//! The lecture's combined-sampling claim, measured: for antialiasing + depth of field + motion
//! blur together, N joint samples per pixel (arvo's stratified sampler: one draw of film
//! position, lens point and time per sample, each dimension pair stratified in its own random
//! order) against the full product grid (4x4 film x 4x4 lens x 10 times = 2560 rays, and a
//! 2x2 x 2x2 x 4 = 64-ray one), by RMS error against a 16384-joint-sample reference.
//! The integrand is primary visibility: each ray returns the albedo (or radiance) of what it
//! hits in motion_ball's geometry, seen through a thin lens.
//!
//! Usage: `cargo run --release --bin combined_sampling`

use arvo::sampling::{LENS_DIM, PixelSampler, WAVELENGTH_TIME_DIM, stream};
use arvo::scene::{Material, Scene};
use rand::RngExt;
use rayon::prelude::*;
use std::time::Instant;

const W: u32 = 48;
const H: u32 = 30;

/// What a primary ray at film point `f`, lens point `l` and shutter fraction `t` sees.
fn value(s: &Scene, f: (f32, f32), l: (f32, f32), t: f32) -> f32 {
    let ray = s.camera.ray_through_lens(f.0, f.1, W, H, l);
    match s
        .accel
        .arrive(&ray, t)
        .map(|a| s.materials[a.sh.info.material as usize])
    {
        Some(Material::Diffuse { albedo }) => albedo.element_sum() / 3.0,
        Some(Material::Dielectric { .. } | Material::Mirror { .. }) => 1.0,
        _ => 0.0,
    }
}

/// Per-pixel means of `n` joint samples.
fn joint(s: &Scene, n: u32, seed: u64) -> Vec<f32> {
    (0..W * H)
        .into_par_iter()
        .map(|i| {
            let (x, y) = (i % W, i / W);
            let mut smp = PixelSampler::new(stream(seed, i as u64), n);
            (0..n)
                .map(|k| {
                    let (jx, jy) = smp.get_2d(k, 0);
                    let lens = smp.get_2d(k, LENS_DIM);
                    let t = smp.get_2d(k, WAVELENGTH_TIME_DIM).1;
                    value(s, (x as f32 + jx, y as f32 + jy), lens, t)
                })
                .sum::<f32>()
                / n as f32
        })
        .collect()
}

/// Per-pixel means over the full product of jittered strata: a x a film, b x b lens, c times.
fn product(s: &Scene, (a, b, c): (u32, u32, u32), seed: u64) -> Vec<f32> {
    (0..W * H)
        .into_par_iter()
        .map(|i| {
            let (x, y) = (i % W, i / W);
            let mut rng = stream(seed, i as u64);
            let mut sum = 0.0;
            for fi in 0..a * a {
                for li in 0..b * b {
                    for ti in 0..c {
                        let mut jit =
                            |cell: u32, n: u32| (cell as f32 + rng.random::<f32>()) / n as f32;
                        let f = (x as f32 + jit(fi % a, a), y as f32 + jit(fi / a, a));
                        let l = (jit(li % b, b), jit(li / b, b));
                        sum += value(s, f, l, jit(ti, c));
                    }
                }
            }
            sum / (a * a * b * b * c) as f32
        })
        .collect()
}

fn rmse(a: &[f32], b: &[f32]) -> f64 {
    (a.iter()
        .zip(b)
        .map(|(x, y)| ((x - y) as f64).powi(2))
        .sum::<f64>()
        / a.len() as f64)
        .sqrt()
}

fn main() {
    let path = std::path::Path::new(env!("CARGO_MANIFEST_DIR")).join("scenes/motion_ball.toml");
    let text = std::fs::read_to_string(&path).expect("scene").replace(
        "fov = 42.0",
        "fov = 42.0\nmodel = \"thin_lens\"\naperture = 0.08\nfocus_distance = 2.5",
    );
    let scene = arvo::scene::parse(&text, &path).unwrap_or_else(|e| panic!("{e}"));
    assert!(scene.motion_blur && scene.camera.lens_radius > 0.0);
    let t = Instant::now();
    let reference = joint(&scene, 16384, 99);
    println!(
        "reference: 16384 joint samples per pixel, {W}x{H}, in {:.1} s",
        t.elapsed().as_secs_f64()
    );
    println!("estimator, rays per pixel, RMSE (median of 3 seeds)");
    let median3 = |f: &dyn Fn(u64) -> f64| {
        let mut v: Vec<f64> = (1..=3).map(f).collect();
        v.sort_by(f64::total_cmp);
        v[1]
    };
    for n in [16u32, 64, 256, 2560] {
        println!(
            "joint stratified, {n}, {:.5}",
            median3(&|seed| rmse(&joint(&scene, n, seed), &reference))
        );
    }
    for (grid, label) in [
        ((2, 2, 4), "product 2x2 film x 2x2 lens x 4 times"),
        ((4, 4, 10), "product 4x4 film x 4x4 lens x 10 times"),
    ] {
        let n = grid.0 * grid.0 * grid.1 * grid.1 * grid.2;
        println!(
            "{label}, {n}, {:.5}",
            median3(&|seed| rmse(&product(&scene, grid, seed), &reference))
        );
    }
}
