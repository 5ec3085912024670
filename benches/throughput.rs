//! Ray throughput of the BVH (obvhs CwBvh) on arvo's scenes: primary (camera) rays, shadow
//! rays from the primary hits to the first light, and incoherent closest-hit rays (random
//! directions from the primary hits), on 1 and 2 threads. Prints Mrays/s, median of 5 runs.
//!
//! `cargo bench --bench throughput [-- SCENE.toml ... | knot_1m]` (default: glass_ball, ring,
//! glass_knot and the 1M-triangle knot).

use arvo::sampling::{stream, to_frame};
use arvo::scene::{Light, Scene};
use glam::Vec3A;
use obvhs::ray::Ray;
use rand::RngExt;
use rayon::prelude::*;
use std::time::Instant;

mod common;

const WIDTH: u32 = 1024;
const HEIGHT: u32 = 768;
const RUNS: usize = 5;

struct Batches {
    primary: Vec<Ray>,
    shadow: Vec<Ray>,
    incoherent: Vec<Ray>,
}

fn batches(scene: &Scene) -> Batches {
    let primary: Vec<Ray> = (0..HEIGHT)
        .flat_map(|y| (0..WIDTH).map(move |x| (x, y)))
        .map(|(x, y)| {
            scene
                .camera
                .ray(x as f32 + 0.5, y as f32 + 0.5, WIDTH, HEIGHT)
        })
        .collect();
    let target = match scene.lights.first() {
        Some(Light::Point { position, .. } | Light::Spot { position, .. }) => *position,
        Some(Light::Sphere { sphere, .. }) => sphere.center,
        Some(Light::Quad { quad, .. }) => quad.origin + 0.5 * (quad.edge_u + quad.edge_v),
        Some(Light::Directional { direction, .. }) => -*direction * 1e4,
        None => Vec3A::new(0.0, 1e4, 0.0),
    };
    let mut rng = stream(7, 0);
    let mut shadow = Vec::new();
    let mut incoherent = Vec::new();
    for r in &primary {
        if let Some(hit) = scene.accel.intersect(r, 0.0) {
            let sh = scene.accel.surface(r, &hit);
            let n = if r.direction.dot(sh.ng) < 0.0 {
                sh.ng
            } else {
                -sh.ng
            };
            let o = arvo::geometry::offset_origin(sh.p, n);
            let v = target - o;
            shadow.push(Ray::new(o, v.normalize(), 0.0, v.length()));
            let (u1, u2): (f32, f32) = (rng.random(), rng.random());
            let z = 1.0 - 2.0 * u1;
            let s = (1.0 - z * z).max(0.0).sqrt();
            let phi = std::f32::consts::TAU * u2;
            let d = to_frame(n, Vec3A::new(s * phi.cos(), s * phi.sin(), z));
            let o2 = arvo::geometry::offset_origin(sh.p, if d.dot(n) > 0.0 { n } else { -n });
            incoherent.push(Ray::new(o2, d, 0.0, f32::INFINITY));
        }
    }
    Batches {
        primary,
        shadow,
        incoherent,
    }
}

fn median_mrays(rays: &[Ray], threads: usize, trace: impl Fn(&Ray) -> bool + Sync) -> (f64, usize) {
    let pool = rayon::ThreadPoolBuilder::new()
        .num_threads(threads)
        .build()
        .unwrap();
    let mut rates = Vec::new();
    let mut hits = 0;
    for _ in 0..RUNS {
        let t = Instant::now();
        hits = pool.install(|| {
            rays.par_chunks(4096)
                .map(|c| c.iter().filter(|r| trace(r)).count())
                .sum()
        });
        rates.push(rays.len() as f64 / t.elapsed().as_secs_f64() / 1e6);
    }
    rates.sort_by(f64::total_cmp);
    (rates[RUNS / 2], hits)
}

fn main() {
    let scenes = common::scenes(&["glass_ball", "ring", "glass_knot", common::KNOT_1M]);
    println!("scene, rays, threads, Mrays/s (median of {RUNS}), hit fraction");
    for path in scenes {
        let t = Instant::now();
        let scene = arvo::scene::load(&path).unwrap_or_else(|e| panic!("{e}"));
        let name = path.file_stem().unwrap().to_string_lossy().into_owned();
        println!(
            "# {name}: {} primitives, loaded and BVH built in {:.2} s",
            scene.accel.len(),
            t.elapsed().as_secs_f64()
        );
        let b = batches(&scene);
        for threads in [1, 2] {
            let kinds: [(&str, &[Ray], bool); 3] = [
                ("primary", &b.primary, false),
                ("shadow", &b.shadow, true),
                ("incoherent", &b.incoherent, false),
            ];
            for (kind, rays, any_hit) in kinds {
                let (rate, hits) = if any_hit {
                    median_mrays(rays, threads, |r| scene.accel.occluded(r, 0.0))
                } else {
                    median_mrays(rays, threads, |r| scene.accel.intersect(r, 0.0).is_some())
                };
                println!(
                    "{name}, {kind} ({} rays), {threads}, {rate:.2}, {:.3}",
                    rays.len(),
                    hits as f64 / rays.len() as f64
                );
            }
        }
    }
}
