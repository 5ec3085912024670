//! Which obvhs layout and build preset serve arvo best, measured rather than guessed: CwBvh and
//! Bvh2 at several build presets, each with arvo's watertight triangle test and with obvhs's
//! Möller–Trumbore `RtTriangle` (not watertight), on a triangle mesh (default: the 216k-triangle
//! knot of glass_knot.toml). Single thread, Mrays/s, median of 5, plus build times.
//!
//! `cargo bench --bench layouts [-- MESH.obj]`

use arvo::geometry::{RayShear, Triangle as WtTriangle};
use arvo::sampling::{stream, uniform_sphere};
use glam::Vec3A;
use obvhs::{
    BvhBuildParams,
    bvh2::builder::build_bvh2_from_tris,
    cwbvh::builder::build_cwbvh_from_tris,
    ray::{Ray, RayHit},
    rt_triangle::RtTriangle,
    triangle::Triangle,
};
use rand::RngExt;
use std::time::{Duration, Instant};

/// A BVH's closest-hit traversal with a primitive intersector.
type Traverse<'a> = dyn Fn(Ray, &mut dyn FnMut(&Ray, usize) -> f32) -> bool + 'a;

fn median(mut v: Vec<f64>) -> f64 {
    v.sort_by(f64::total_cmp);
    v[v.len() / 2]
}

/// Median single-thread Mrays/s of `trace` over `rays`.
fn rate(rays: &[Ray], trace: impl Fn(&Ray) -> bool) -> f64 {
    median(
        (0..5)
            .map(|_| {
                let t = Instant::now();
                let hits = rays.iter().filter(|r| trace(r)).count();
                std::hint::black_box(hits);
                rays.len() as f64 / t.elapsed().as_secs_f64() / 1e6
            })
            .collect(),
    )
}

fn main() {
    let root = std::path::Path::new(env!("CARGO_MANIFEST_DIR"));
    let path = std::env::args()
        .skip(1)
        .find(|a| a.ends_with(".obj"))
        .map_or(root.join("scenes/meshes/knot.obj"), Into::into);
    let mesh = arvo::scene::load_obj(&path, glam::Affine3A::IDENTITY, false).expect("mesh");
    let tris: Vec<Triangle> = mesh
        .triangles
        .iter()
        .map(|t| Triangle {
            v0: t.v0,
            v1: t.v1,
            v2: t.v2,
        })
        .collect();
    // camera rays at the mesh from outside its bounds, and incoherent rays from its surface
    let (lo, hi) = tris.iter().fold(
        (Vec3A::splat(f32::MAX), Vec3A::splat(f32::MIN)),
        |(a, b), t| {
            (
                a.min(t.v0.min(t.v1).min(t.v2)),
                b.max(t.v0.max(t.v1).max(t.v2)),
            )
        },
    );
    let (c, r) = ((lo + hi) * 0.5, (hi - lo).length() * 0.5);
    let cam = arvo::scene::Camera::look_at(
        c + Vec3A::new(0.3, 0.8, 2.0).normalize() * 2.2 * r,
        c,
        Vec3A::Y,
        50.0,
    )
    .unwrap();
    let primary: Vec<Ray> = (0..768u32)
        .flat_map(|y| (0..1024u32).map(move |x| (x, y)))
        .map(|(x, y)| cam.ray(x as f32 + 0.5, y as f32 + 0.5, 1024, 768))
        .collect();
    let mut rng = stream(3, 0);
    let incoherent: Vec<Ray> = (0..1_000_000)
        .map(|_| {
            let t = &tris[rng.random_range(0..tris.len())];
            let (a, b): (f32, f32) = (rng.random(), rng.random());
            let (a, b) = if a + b > 1.0 {
                (1.0 - a, 1.0 - b)
            } else {
                (a, b)
            };
            let p = t.v0 + (t.v1 - t.v0) * a + (t.v2 - t.v0) * b;
            let d = uniform_sphere((rng.random(), rng.random()));
            let n = (t.v1 - t.v0).cross(t.v2 - t.v0).normalize();
            Ray::new(
                arvo::geometry::offset_origin(p, if d.dot(n) > 0.0 { n } else { -n }),
                d,
                0.0,
                f32::INFINITY,
            )
        })
        .collect();
    println!(
        "{}: {} triangles; {} primary and {} incoherent rays, 1 thread, Mrays/s (median of 5)",
        path.display(),
        tris.len(),
        primary.len(),
        incoherent.len()
    );
    println!(
        "layout, preset, build s, watertight primary, watertight incoherent, RtTriangle primary, RtTriangle incoherent"
    );
    let presets: [(&str, BvhBuildParams); 4] = [
        ("fastest", BvhBuildParams::fastest_build()),
        ("fast", BvhBuildParams::fast_build()),
        ("medium", BvhBuildParams::medium_build()),
        ("slow", BvhBuildParams::slow_build()),
    ];
    let report = |label: String, build: f64, order: &[u32], traverse: &Traverse| {
        let wt: Vec<WtTriangle> = order.iter().map(|&i| mesh.triangles[i as usize]).collect();
        let rt: Vec<RtTriangle> = order
            .iter()
            .map(|&i| RtTriangle::from(&tris[i as usize]))
            .collect();
        let trace_wt = |r: &Ray| {
            let s = RayShear::new(r);
            traverse(*r, &mut |ray, i| {
                wt[i].intersect(ray, &s).map_or(f32::INFINITY, |h| h.0)
            })
        };
        let trace_rt = |r: &Ray| traverse(*r, &mut |ray, i| rt[i].intersect(ray));
        println!(
            "{label}, {build:.3}, {:.2}, {:.2}, {:.2}, {:.2}",
            rate(&primary, trace_wt),
            rate(&incoherent, trace_wt),
            rate(&primary, trace_rt),
            rate(&incoherent, trace_rt)
        );
    };
    for (name, params) in presets {
        let t = Instant::now();
        let bvh = build_cwbvh_from_tris(&tris, params, &mut Duration::default());
        report(
            format!("CwBvh, {name}"),
            t.elapsed().as_secs_f64(),
            &bvh.primitive_indices,
            &|r, f| bvh.ray_traverse(r, &mut RayHit::none(), f),
        );
    }
    let t = Instant::now();
    let bvh = build_bvh2_from_tris(
        &tris,
        BvhBuildParams::medium_build(),
        &mut Duration::default(),
    );
    report(
        "Bvh2, medium".into(),
        t.elapsed().as_secs_f64(),
        &bvh.primitive_indices,
        &|r, f| bvh.ray_traverse(r, &mut RayHit::none(), f),
    );
}
