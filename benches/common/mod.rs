//! What the benchmarks share: the scenes they run on, the 1M-triangle knot among them.

#[path = "../../tools/knot_mesh.rs"]
mod knot_mesh;

use arvo::sampling::{stream, to_frame, uniform_sphere};
use arvo::scene::{Light, Scene};
use glam::Vec3A;
use obvhs::ray::Ray;
use rand::RngExt;
use rayon::prelude::*;
use std::path::{Path, PathBuf};
use std::time::Instant;

/// Name that stands for the 1M-triangle knot: glass_knot's scene with its tube 1,008,000
/// triangles fine, written under `target/` on first use.
pub const KNOT_1M: &str = "knot_1m";

/// The scenes named on the command line (`cargo bench --bench NAME -- SCENE.toml ...`, or
/// `knot_1m`), or else `defaults` (names of example scenes, or `knot_1m`).
pub fn scenes(defaults: &[&str]) -> Vec<PathBuf> {
    let root = Path::new(env!("CARGO_MANIFEST_DIR"));
    let named: Vec<String> = std::env::args()
        .skip(1)
        .filter(|a| a.ends_with(".toml") || a == KNOT_1M)
        .collect();
    let resolve = |s: &str| match s {
        KNOT_1M => knot_1m(root),
        _ if s.ends_with(".toml") => PathBuf::from(s),
        _ => root.join(format!("scenes/{s}.toml")),
    };
    if named.is_empty() {
        defaults.iter().map(|s| resolve(s)).collect()
    } else {
        named.iter().map(|s| resolve(s)).collect()
    }
}

/// The 1M-triangle knot's scene file under `target/bench/`: glass_knot's scene, written anew
/// each time, and its mesh, written unless it is there already.
fn knot_1m(root: &Path) -> PathBuf {
    let dir = root.join("target/bench").join(KNOT_1M);
    let (scene, mesh) = (dir.join(format!("{KNOT_1M}.toml")), dir.join("knot.obj"));
    if !mesh.is_file() {
        // written beside and renamed, so an interrupted run leaves no partial mesh
        let part = dir.join("knot.obj.part");
        knot_mesh::write_knot(&part, 3500, 144).unwrap_or_else(|e| panic!("{part:?}: {e}"));
        std::fs::rename(&part, &mesh).unwrap_or_else(|e| panic!("{mesh:?}: {e}"));
    }
    let text = std::fs::read_to_string(root.join("scenes/glass_knot.toml"))
        .expect("scenes/glass_knot.toml");
    assert!(
        text.contains("meshes/knot.obj"),
        "glass_knot.toml no longer names its mesh"
    );
    std::fs::write(&scene, text.replace("meshes/knot.obj", "knot.obj"))
        .unwrap_or_else(|e| panic!("{scene:?}: {e}"));
    scene
}

/// Camera rays across.
const WIDTH: u32 = 1024;
/// Camera rays down.
const HEIGHT: u32 = 768;
/// Runs each figure is the median of.
pub const RUNS: usize = 5;

/// `scene`'s rays the ray benchmark times: camera rays (one a pixel), shadow rays from their
/// hits to the first light, and incoherent rays from their hits into uniform random
/// directions.
pub fn rays(scene: &Scene) -> (Vec<Ray>, Vec<Ray>, Vec<Ray>) {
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
            let d = to_frame(n, uniform_sphere((rng.random(), rng.random())));
            let o2 = arvo::geometry::offset_origin(sh.p, if d.dot(n) > 0.0 { n } else { -n });
            incoherent.push(Ray::new(o2, d, 0.0, f32::INFINITY));
        }
    }
    (primary, shadow, incoherent)
}

/// Median Mrays/s of `RUNS` passes of `trace` over `rays` on `threads` threads, and the
/// rays it found a hit for.
pub fn median_mrays(
    rays: &[Ray],
    threads: usize,
    trace: impl Fn(&Ray) -> bool + Sync,
) -> (f64, usize) {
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
