//! Ray throughput of the BVH (obvhs CwBvh) on arvo's scenes: primary (camera) rays, shadow
//! rays from the primary hits to the first light, and incoherent closest-hit rays (random
//! directions from the primary hits), on 1 and 2 threads. Prints Mrays/s, median of 5 runs.
//!
//! `cargo bench --bench throughput [-- SCENE.toml ... | knot_1m]` (default: glass_ball, ring,
//! glass_knot and the 1M-triangle knot).

use obvhs::ray::Ray;
use std::time::Instant;

mod common;

fn main() {
    let scenes = common::scenes(&["glass_ball", "ring", "glass_knot", common::KNOT_1M]);
    println!(
        "scene, rays, threads, Mrays/s (median of {}), hit fraction",
        common::RUNS
    );
    for path in scenes {
        let t = Instant::now();
        let scene = arvo::scene::load(&path).unwrap_or_else(|e| panic!("{e}"));
        let name = path.file_stem().unwrap().to_string_lossy().into_owned();
        println!(
            "# {name}: {} primitives, loaded and BVH built in {:.2} s",
            scene.accel.len(),
            t.elapsed().as_secs_f64()
        );
        let (primary, shadow, incoherent) = common::rays(&scene);
        for threads in [1, 2] {
            let kinds: [(&str, &[Ray], bool); 3] = [
                ("primary", &primary, false),
                ("shadow", &shadow, true),
                ("incoherent", &incoherent, false),
            ];
            for (kind, rays, any_hit) in kinds {
                let (rate, hits) = if any_hit {
                    common::median_mrays(rays, threads, |r| scene.accel.occluded(r, 0.0))
                } else {
                    common::median_mrays(rays, threads, |r| scene.accel.intersect(r, 0.0).is_some())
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
