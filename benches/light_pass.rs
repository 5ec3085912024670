//! Light-pass throughput on arvo's scenes: caustic photons per second with fixed and with
//! adaptive texels (the adaptive pilot's photons counted in the time, not in the rate), and
//! the wavefront light pass's time and traced vertices per second where wavefronts apply by
//! default at its 262,144 vertices (not on the knots: too many triangles), on 1 and 2
//! threads; medians of 5 runs. For the stochastic runs it also prints the rays a photon
//! casts and the scene's incoherent rays/s (`throughput`'s, on as many threads), and from
//! them the rays' share of a photon's time: rays a photon x photons/s / rays/s. The rays are
//! not the photons' own (they leave the camera's hits in random directions), so the share is
//! an estimate; the adaptive runs' share leaves out their pilots' rays (in their time, not in
//! the ledger's count), so it runs low there.
//!
//! `cargo bench --bench light_pass [-- SCENE.toml ... | knot_1m]` (default: glass_ball, ring,
//! glass_knot and the 1M-triangle knot).

use arvo::light_pass::{LightPassOptions, run};
use arvo::lightmap::adaptive::Adaptive;
use arvo::scene::{DEFAULT_BUDGET_MB, DEFAULT_NOISE_TARGET, Scene, Wavefront};
use std::time::Instant;

mod common;

use common::RUNS;
/// Photons of each stochastic run.
const PHOTONS: u64 = 2_000_000;
/// Vertex budget of each wavefront run.
const VERTICES: u64 = 1 << 18;

/// How the light pass deposits.
#[derive(Clone, Copy)]
enum Mode {
    Fixed,
    Adaptive,
    Wavefront,
}

/// Sets `scene` up for `mode` (caustic photons only: `run` shoots no indirect light).
fn configure(scene: &mut Scene, mode: Mode) {
    let adaptive = Adaptive::from_mb(DEFAULT_BUDGET_MB, DEFAULT_NOISE_TARGET);
    (scene.light.adaptive, scene.light.wavefront) = match mode {
        Mode::Fixed => (None, Wavefront::Off),
        Mode::Adaptive => (Some(adaptive), Wavefront::Off),
        Mode::Wavefront => (Some(adaptive), Wavefront::Auto),
    };
    scene.light.wavefront_vertices = Some(VERTICES);
}

/// Median seconds of `RUNS` light passes of `scene` on `threads` threads, the last run's
/// traced wavefront vertices and the rays its photons cast.
fn median_seconds(scene: &Scene, photons: u64, threads: usize) -> (f64, u64, u64) {
    let pool = rayon::ThreadPoolBuilder::new()
        .num_threads(threads)
        .build()
        .unwrap();
    let opts = LightPassOptions {
        photons,
        seed: 1,
        shard: (0, 1),
    };
    let mut seconds = Vec::new();
    let (mut vertices, mut rays) = (0, 0);
    for _ in 0..RUNS {
        let t = Instant::now();
        let (_, ledger) = pool
            .install(|| run(scene, &opts, &|| {}))
            .unwrap_or_else(|e| panic!("{e}"));
        seconds.push(t.elapsed().as_secs_f64());
        (vertices, rays) = (ledger.wavefront.vertices, ledger.rays);
    }
    seconds.sort_by(f64::total_cmp);
    (seconds[RUNS / 2], vertices, rays)
}

fn main() {
    let scenes = common::scenes(&["glass_ball", "ring", "glass_knot", common::KNOT_1M]);
    println!(
        "scene, mode, threads, seconds (median of {RUNS}), rate, rays a photon, incoherent rays/s, rays' share"
    );
    for path in scenes {
        let mut scene = arvo::scene::load(&path).unwrap_or_else(|e| panic!("{e}"));
        let name = path.file_stem().unwrap().to_string_lossy().into_owned();
        let (_, _, incoherent) = common::rays(&scene);
        for threads in [1, 2] {
            let (mrays, _) = common::median_mrays(&incoherent, threads, |r| {
                scene.accel.intersect(r, 0.0).is_some()
            });
            for (mode, label) in [
                (Mode::Fixed, "fixed texels"),
                (Mode::Adaptive, "adaptive texels"),
                (Mode::Wavefront, "wavefront"),
            ] {
                configure(&mut scene, mode);
                let photons = match mode {
                    Mode::Wavefront => 4 * VERTICES,
                    _ => PHOTONS,
                };
                if matches!(mode, Mode::Wavefront) && scene.wavefront_vertices(photons).is_none() {
                    let why = "not by default: too many triangles";
                    println!("{name}, {label}, {threads}, -, {why}");
                    continue;
                }
                let (secs, vertices, rays) = median_seconds(&scene, photons, threads);
                let rate = match mode {
                    Mode::Wavefront => format!("{:.3} M vertices/s", vertices as f64 / secs / 1e6),
                    _ => {
                        let mphotons = photons as f64 / secs / 1e6;
                        let per = rays as f64 / photons as f64;
                        let share = 100.0 * per * mphotons / mrays;
                        format!("{mphotons:.2} M photons/s, {per:.2}, {mrays:.2} M/s, {share:.0} %")
                    }
                };
                println!("{name}, {label}, {threads}, {secs:.3}, {rate}");
            }
        }
    }
}
