//! Known-answer tests of the light pass's random photons and the lightmap store.

mod common;

use arvo::light_pass::{self, Ledger};
use arvo::lightmap::{self, Lightmap, Mapping};
use arvo::scene::Scene;
use common::photon_scene;
use glam::Vec3A;

fn shoot(s: &Scene, photons: u64, seed: u64, shard: (u64, u64)) -> (Lightmap, Ledger) {
    let (lighting, ledger) = common::shoot(s, photons, seed, shard);
    (lighting.lightmap, ledger)
}

/// The grid patch of the first shape, with its (w, h).
fn grid(s: &Scene, patch: usize) -> (usize, usize, usize) {
    let p = &s.layout.patches[patch];
    match p.mapping {
        Mapping::Grid { w, h } => (p.first, w as usize, h as usize),
        m => panic!("expected a grid, got {m:?}"),
    }
}

/// Mean of `f` over the square texel [x0, x0+dx] x [z0, z0+dz] (16 x 16 midpoint rule).
fn texel_mean(x0: f32, z0: f32, dx: f32, dz: f32, f: impl Fn(f32, f32) -> f32) -> f32 {
    let k = 16;
    let mut sum = 0.0;
    for i in 0..k {
        for j in 0..k {
            sum += f(
                x0 + dx * (i as f32 + 0.5) / k as f32,
                z0 + dz * (j as f32 + 0.5) / k as f32,
            );
        }
    }
    sum / (k * k) as f32
}

/// Compares lightmap patch `patch` texel by texel against an analytic irradiance `want(x, z)`
/// on the receiver quad [-1, 1]^2 (edge_u along +x from x = -1, edge_v along -z from z = +1),
/// over texels with `inside(x, z)` at all four corners: every texel within 5 sigma of its
/// photon noise, and the mean squared z-score near 1 (the noise model is right).
fn check_floor(
    s: &Scene,
    lm: &Lightmap,
    patch: usize,
    want: impl Fn(f32, f32) -> f32,
    inside: impl Fn(f32, f32) -> bool,
) -> usize {
    let e = lm.irradiance(&s.layout.areas);
    let (first, w, h) = grid(s, patch);
    let (dx, dz) = (2.0 / w as f32, 2.0 / h as f32);
    let (mut n, mut z2) = (0, 0.0);
    for j in 0..h {
        for i in 0..w {
            let (x0, z1) = (-1.0 + i as f32 * dx, 1.0 - j as f32 * dz);
            let corners = [(x0, z1), (x0 + dx, z1), (x0, z1 - dz), (x0 + dx, z1 - dz)];
            if !corners.iter().all(|&(x, z)| inside(x, z)) {
                continue;
            }
            let t = first + j * w + i;
            let expected = texel_mean(x0, z1 - dz, dx, dz, &want);
            let count = lm.counts[t] as f32;
            assert!(count > 50.0, "texel ({i}, {j}) has only {count} photons");
            let sigma = expected / count.sqrt();
            let z = (e[t].x - expected) / sigma;
            assert!(
                z.abs() < 5.0,
                "texel ({i}, {j}): E = {} vs analytic {expected} ({z:.1} sigma)",
                e[t].x
            );
            assert!(
                (e[t].y - e[t].x).abs() <= 1e-5 * e[t].x,
                "a white light must give grey irradiance"
            );
            z2 += z * z;
            n += 1;
        }
    }
    let chi = z2 / n as f32;
    assert!(
        (0.7..1.4).contains(&chi),
        "mean squared z-score {chi} over {n} texels: the noise bound is wrong"
    );
    n
}

/// The floor under a point light 2 m up with an index-1.0 ball between them, 0.1 m texels.
fn pass_through() -> String {
    common::floor_scene(0.1, common::BALL, 2.0)
}

#[test]
fn index_one_sphere_passes_point_light_irradiance_through_texel_by_texel() {
    let s = photon_scene(&pass_through());
    let (lm, _) = shoot(&s, 1 << 20, 1, (0, 1));
    // E = I cos(theta) / r^2 = I h / r^3 for the light at height h = 2 above the floor
    let want = |x: f32, z: f32| 3.0 * 2.0 / (x * x + z * z + 4.0).powf(1.5);
    // the cone toward the sphere: half-angle 30 degrees, a disc of radius 2 tan 30 on the floor
    let r_max = 2.0 * 30f32.to_radians().tan();
    let n = check_floor(&s, &lm, 0, want, |x, z| {
        (x * x + z * z).sqrt() < r_max * 0.999
    });
    assert!(n > 200, "only {n} texels compared");
}

#[test]
fn flat_mirror_gives_the_mirror_image_lights_irradiance_times_reflectance() {
    // Light 1 m above a mirror (reflectance 0.8) at y = 0; the receiver (the floor quad of the
    // helper, moved to y = 2 and facing down) sees the image light at y = -1, 3 m below it.
    let text = r#"
[lightmap]
texel_size = 0.1
[camera]
position = [0.0, 1.0, 5.0]
look_at = [0.0, 0.0, 0.0]
fov = 40.0
[materials.paper]
type = "diffuse"
albedo = [0.5, 0.5, 0.5]
[materials.mirror]
type = "mirror"
reflectance = [0.8, 0.8, 0.8]
[[shapes]]
type = "quad"
material = "paper"
origin = [-1.0, 2.0, 1.0]
edge_u = [2.0, 0.0, 0.0]
edge_v = [0.0, 0.0, -2.0]
[[shapes]]
type = "quad"
material = "mirror"
origin = [-1.5, 0.0, 1.5]
edge_u = [3.0, 0.0, 0.0]
edge_v = [0.0, 0.0, -3.0]
[[lights]]
type = "point"
position = [0.0, 1.0, 0.0]
intensity = [5.0, 5.0, 5.0]
"#;
    let s = photon_scene(text);
    let (lm, ledger) = shoot(&s, 1 << 22, 2, (0, 1));
    let want = |x: f32, z: f32| 0.8 * 5.0 * 3.0 / (x * x + z * z + 9.0).powf(1.5);
    // the receiver's normal (edge_u x edge_v) points up, away from the mirror: its back side
    let n = check_floor(&s, &lm, 1, want, |_, _| true);
    assert!(
        lm.counts[grid(&s, 0).0..grid(&s, 1).0]
            .iter()
            .all(|&c| c == 0),
        "no light on the receiver's top"
    );
    assert_eq!(n, 400);
    let (inflow, outflow) = ledger.totals();
    assert_eq!(inflow, outflow);
}

#[test]
fn energy_balance_holds_exactly_and_emission_matches_the_cone_flux() {
    let text = r#"
[lightmap]
texel_size = 0.05
max_depth = 12
[camera]
position = [0.0, 1.0, 5.0]
look_at = [0.0, 0.0, 0.0]
fov = 40.0
[materials.floor]
type = "diffuse"
albedo = [0.5, 0.5, 0.5]
[materials.tinted]
type = "dielectric"
ior = 1.6
absorption = [0.5, 2.0, 6.0]
[materials.gold]
type = "mirror"
reflectance = [0.9, 0.7, 0.3]
[[shapes]]
type = "quad"
material = "floor"
origin = [-3.0, 0.0, 3.0]
edge_u = [6.0, 0.0, 0.0]
edge_v = [0.0, 0.0, -6.0]
[[shapes]]
type = "sphere"
material = "tinted"
center = [0.0, 0.6, 0.0]
radius = 0.5
[[shapes]]
type = "box"
material = "tinted"
center = [0.9, 0.4, 0.3]
size = [0.4, 0.8, 0.4]
rotate = [0.0, 30.0, 0.0]
[[shapes]]
type = "cylinder"
material = "gold"
base = [-1.0, 0.0, 0.0]
radius = 0.4
height = 0.5
[[lights]]
type = "point"
position = [0.5, 3.0, 1.0]
intensity = [4.0, 3.0, 2.0]
[[lights]]
type = "directional"
direction = [0.3, -1.0, -0.2]
irradiance = [1.0, 1.0, 1.0]
[[lights]]
type = "quad"
origin = [-0.5, 2.5, -0.5]
edge_u = [1.0, 0.0, 0.0]
edge_v = [0.0, 0.0, 1.0]
radiance = [2.0, 2.0, 2.0]
"#;
    let s = photon_scene(text);
    let (lm, ledger) = shoot(&s, 300_000, 3, (0, 1));
    let (inflow, outflow) = ledger.totals();
    let rel = (inflow as f64 - outflow as f64).abs() / inflow as f64;
    assert!(rel < 1e-6, "in {inflow}, out {outflow}");
    let sum = |a: &[u128; 3]| a.iter().sum::<u128>();
    for (name, column) in [
        ("deposited", &ledger.deposited),
        ("absorbed", &ledger.absorbed),
        ("escaped", &ledger.escaped),
        ("dropped", &ledger.dropped),
    ] {
        assert!(
            sum(column) > 0,
            "nothing {name}: the scene should exercise every path"
        );
    }
    // the deposits in the lightmap are the ledger's
    let stored: [u128; 3] = std::array::from_fn(|c| lm.quanta.iter().map(|q| q[c] as u128).sum());
    assert_eq!(stored, ledger.deposited);

    // a single point light and a single sphere target: every photon carries I * cone solid angle
    let s = photon_scene(&pass_through());
    let (lm, ledger) = shoot(&s, 100_000, 4, (0, 1));
    let omega = 2.0 * std::f64::consts::PI * (1.0 - 0.75f64.sqrt());
    let emitted = ledger.emitted[0] as f64 * lm.quantum[0] / lm.photons as f64;
    assert!(
        (emitted - 3.0 * omega).abs() / (3.0 * omega) < 1e-6,
        "{emitted} vs {}",
        3.0 * omega
    );
    assert_eq!(ledger.totals().0, ledger.totals().1);
}

#[test]
fn ball_lens_focuses_a_parallel_beam_at_n_r_over_2_n_minus_1() {
    // n = 1.5, R = 0.5: f = 0.75 from the centre
    let peak = |d: f32| {
        let text = format!(
            r#"
[lightmap]
texel_size = 0.004
[camera]
position = [0.0, 1.0, 5.0]
look_at = [0.0, 0.0, 0.0]
fov = 40.0
[materials.screen]
type = "diffuse"
albedo = [0.5, 0.5, 0.5]
[materials.glass]
type = "dielectric"
ior = 1.5
[[shapes]]
type = "quad"
material = "screen"
origin = [-0.2, {y}, 0.2]
edge_u = [0.4, 0.0, 0.0]
edge_v = [0.0, 0.0, -0.4]
[[shapes]]
type = "sphere"
material = "glass"
center = [0.0, 0.0, 0.0]
radius = 0.5
[[lights]]
type = "directional"
direction = [0.0, -1.0, 0.0]
irradiance = [1.0, 1.0, 1.0]
"#,
            y = -d
        );
        let s = photon_scene(&text);
        let (lm, _) = shoot(&s, 1 << 20, 5, (0, 1));
        lm.irradiance(&s.layout.areas)
            .iter()
            .map(|e| e.x)
            .fold(0.0, f32::max)
    };
    let distances = [0.6, 0.68, 0.75, 0.85, 0.95];
    let peaks: Vec<f32> = distances.iter().map(|&d| peak(d)).collect();
    let best = (0..peaks.len())
        .max_by(|&a, &b| peaks[a].total_cmp(&peaks[b]))
        .unwrap();
    assert_eq!(
        distances[best], 0.75,
        "peak irradiance by distance: {peaks:?}"
    );
    assert!(
        peaks[best] > 100.0,
        "a focus concentrates a 1 W/m^2 beam: {peaks:?}"
    );
}

#[test]
fn shards_merge_into_exactly_the_single_run() {
    let s = photon_scene(&pass_through());
    let photons = 5 * light_pass::BATCH + 123;
    let (whole, _) = shoot(&s, photons, 9, (0, 1));
    let (mut a, _) = shoot(&s, photons, 9, (0, 2));
    let (b, _) = shoot(&s, photons, 9, (1, 2));
    assert!(a.photons > 0 && b.photons > 0 && a.quanta != b.quanta);
    a.merge(&b).unwrap();
    assert_eq!(a, whole);
    // the same photons twice are refused; another seed adds
    assert!(a.merge(&b).is_err());
    let (c, _) = shoot(&s, photons, 10, (0, 1));
    let mut d = whole.clone();
    d.merge(&c).unwrap();
    assert_eq!(d.photons, 2 * photons);
    // a lightmap of another scene is refused
    let (other, _) = shoot(
        &photon_scene(&pass_through().replace("radius = 0.5", "radius = 0.4")),
        photons,
        9,
        (0, 1),
    );
    assert!(d.merge(&other).unwrap_err().contains("different scenes"));
}

#[test]
fn stored_and_reloaded_lightmap_renders_a_bit_identical_image() {
    let s = photon_scene(&pass_through());
    let (lm, _) = shoot(&s, 200_000, 11, (0, 1));
    let dir = common::temp_dir("store");
    let path = dir.join("lm.exr");
    lightmap::write(&path, &lm, &s.layout).unwrap();
    let (back, patches, header) = lightmap::read(&path).unwrap();
    assert_eq!(back, lm);
    assert_eq!(patches.len(), s.layout.patches.len());
    assert_eq!(header.texel_size, s.layout.texel_size);
    let e1 = lm.irradiance(&s.layout.areas);
    let e2 = back.irradiance(&s.layout.areas);
    let a = common::render_with(&s, e1);
    let b = common::render_with(&s, e2);
    assert!(
        a.pixels
            .iter()
            .zip(&b.pixels)
            .all(|(p, q)| p.to_array().map(f32::to_bits) == q.to_array().map(f32::to_bits))
    );
    let caustic_free = arvo::eye_pass::render(&s, None, &|| {});
    let sum = |img: &arvo::image_io::Image| img.pixels.iter().map(|p| p.x as f64).sum::<f64>();
    assert!(
        sum(&a) > 1.05 * sum(&caustic_free),
        "the lightmap should add the light the sphere passes on"
    );
}

#[test]
fn two_pass_fills_the_shadow_of_a_pass_through_sphere_with_the_direct_light() {
    // With index 1.0 the sphere changes nothing: two-pass must equal a render without it
    // (where shadow rays see the light directly) on the floor under the sphere.
    let with = photon_scene(&pass_through());
    let (lm, _) = shoot(&with, 1 << 21, 12, (0, 1));
    let e = lm.irradiance(&with.layout.areas);
    let a = common::render_with(&with, e.clone());
    let without = photon_scene(&pass_through().replace(
        "material = \"air_glass\"\ncenter = [0.0, 1.0, 0.0]\nradius = 0.5",
        "material = \"floor\"\ncenter = [0.0, -5.0, 0.0]\nradius = 0.1",
    ));
    let b = arvo::eye_pass::render(&without, None, &|| {});
    // pixels that see the floor within 0.45 m of the point under the sphere
    let mut ratios = Vec::new();
    for y in 0..a.height {
        for x in 0..a.width {
            let ray = with
                .camera
                .ray(x as f32 + 0.5, y as f32 + 0.5, a.width, a.height);
            let p = ray.origin - ray.direction * (ray.origin.y / ray.direction.y);
            if ray.direction.y < 0.0 && p.x * p.x + p.z * p.z < 0.45 * 0.45 {
                ratios.push(a.at(x, y).x / b.at(x, y).x);
            }
        }
    }
    assert!(ratios.len() > 1000, "{} pixels", ratios.len());
    ratios.sort_by(f32::total_cmp);
    let median = ratios[ratios.len() / 2];
    assert!(
        (median - 1.0).abs() < 0.05,
        "median two-pass / direct ratio {median} over {} pixels",
        ratios.len()
    );
}

#[test]
fn specular_planes_and_lightless_scenes() {
    // a mirror plane (a wall beside the floor) is a target: its reflection lands on the floor
    let text = pass_through()
        .replace("type = \"sphere\"\nmaterial = \"air_glass\"\ncenter = [0.0, 1.0, 0.0]\nradius = 0.5", "type = \"plane\"\nmaterial = \"silver\"\npoint = [2.0, 0.0, 0.0]\nnormal = [-1.0, 0.0, 0.0]")
        .replace("[materials.air_glass]\ntype = \"dielectric\"\nior = 1.0", "[materials.silver]\ntype = \"mirror\"");
    let s = photon_scene(&text);
    assert_eq!(s.targets.len(), 1);
    let (lm, ledger) = shoot(&s, 100_000, 13, (0, 1));
    assert!(ledger.deposited.iter().sum::<u128>() > 0 && lm.counts.iter().any(|&c| c > 0));
    // without lights the light pass shoots nothing and panics on nothing
    let lit = pass_through();
    let dark = photon_scene(&lit[..lit.find("[[lights]]").expect("a light")]);
    assert!(dark.lights.is_empty());
    let (lm, ledger) = shoot(&dark, 50_000, 14, (0, 1));
    assert_eq!(ledger, Ledger::default());
    assert!(lm.quanta.iter().all(|q| *q == [0; 3]));
}

#[test]
fn texels_beyond_the_budget_coarsen_with_a_warning() {
    // 1 mm texels on the 2 m floor would be 2 x 2000^2 = 8M texels, over the 6 Mi budget: the
    // size grows until the layout fits, and the scene says so
    let s = photon_scene(&common::floor_scene(0.001, common::BALL, 2.0));
    assert!(s.layout.texels() <= 6 << 20, "{} texels", s.layout.texels());
    assert!(s.layout.texel_size > 0.001, "{}", s.layout.texel_size);
    let warning = s
        .warnings
        .iter()
        .find(|w| w.contains("lightmap.texel_size"));
    let w = warning.unwrap_or_else(|| panic!("no coarsening warning in {:?}", s.warnings));
    assert!(
        w.contains(&format!("using {:.4} m", s.layout.texel_size)),
        "{w}"
    );
    // and a size that fits is kept, silently
    let fits = photon_scene(&common::floor_scene(0.01, common::BALL, 2.0));
    assert_eq!(fits.layout.texel_size, 0.01);
    assert!(fits.warnings.iter().all(|w| !w.contains("texel_size")));
}

/// For each texel of the diffuse floor at y = 0 that a 400 x 400 grid of points over [-1, 1]^2
/// finds by casting rays down onto it through the scene's own BVH and lightmap lookup (so any
/// patch mapping will do): the mean of `want(x, z)` over its points, their number and their
/// largest distance from the axis.
fn texel_means(
    s: &Scene,
    want: impl Fn(f32, f32) -> f32,
) -> std::collections::BTreeMap<usize, (f64, usize, f32)> {
    let mut out: std::collections::BTreeMap<usize, (f64, usize, f32)> = Default::default();
    let k = 400;
    for j in 0..k {
        for i in 0..k {
            let x = -1.0 + 2.0 * (i as f32 + 0.5) / k as f32;
            let z = -1.0 + 2.0 * (j as f32 + 0.5) / k as f32;
            // from just above the floor (the ball above never intervenes), straight down: -Y has
            // -0.0 components, which made obvhs miss flat boxes before `positive_zeros`
            let ray = obvhs::ray::Ray::new(Vec3A::new(x, 1e-3, z), -Vec3A::Y, 0.0, 1.0);
            let Some(hit) = s.accel.intersect(&ray, 0.0) else {
                continue;
            };
            let sh = s.accel.surface(&ray, &hit);
            let shape = s.accel.shape(&sh);
            let Some((patch, u, v)) = s.layout.coords(shape, &sh.info, sh.local_p, true) else {
                continue;
            };
            let e = out
                .entry(s.layout.texel(patch, sh.info.local, u, v))
                .or_default();
            *e = (e.0 + want(x, z) as f64, e.1 + 1, e.2.max(x.hypot(z)));
        }
    }
    for e in out.values_mut() {
        e.0 /= e.1 as f64;
    }
    out
}

#[test]
fn per_triangle_mesh_lightmaps_hold_the_analytic_irradiance() {
    // the floor as an OBJ of two triangles, each split into n^2 sub-triangle texels, under the
    // index-1.0 ball and point light: each texel inside the lit disc within 5 sigma of
    // I h / r^3 averaged over it, and the mean squared z-score within 3.5 sqrt(2 / n) of 1
    let dir = common::temp_dir("mesh-lightmap");
    let obj = "v -1 0 1\nv 1 0 1\nv 1 0 -1\nv -1 0 -1\nf 1 2 3\nf 1 3 4\n";
    std::fs::write(dir.join("floor.obj"), obj).unwrap();
    let text = pass_through().replace(
        "[[shapes]]\ntype = \"quad\"\nmaterial = \"floor\"\norigin = [-1.0, 0.0, 1.0]\nedge_u = [2.0, 0.0, 0.0]\nedge_v = [0.0, 0.0, -2.0]",
        "[[shapes]]\ntype = \"mesh\"\nmaterial = \"floor\"\nfile = \"floor.obj\"",
    );
    assert!(text.contains("floor.obj"));
    let mut s = arvo::scene::parse(&text, &dir.join("scene.toml")).unwrap();
    s.light.wavefront = arvo::scene::Wavefront::Off;
    let p = &s.layout.patches[0];
    let Mapping::Triangles { n, count } = p.mapping else {
        panic!("a mesh patch, got {:?}", p.mapping)
    };
    assert_eq!(count, 2);
    assert!(n >= 4, "0.1 m texels split each 2.8 m^2 triangle: n = {n}");
    let (lm, _) = shoot(&s, 1 << 21, 5, (0, 1));
    let e = lm.irradiance(&s.layout.areas);
    let want = |x: f32, z: f32| 3.0 * 2.0 / (x * x + z * z + 4.0).powf(1.5);
    // the cone toward the ball lights a disc of radius 2 tan 30 degrees
    let r_max = 2.0 * 30f32.to_radians().tan() * 0.98;
    let (mut checked, mut z2) = (0, 0.0);
    for (t, (mean, points, r)) in texel_means(&s, want) {
        if r > r_max || points < 20 {
            continue;
        }
        let z = (e[t].x as f64 - mean) / (mean / (lm.counts[t] as f64).sqrt());
        assert!(
            z.abs() < 5.0,
            "texel {t}: {} vs {mean} ({z:.1} sigma)",
            e[t].x
        );
        z2 += z * z;
        checked += 1;
    }
    assert!(checked > 50, "{checked} texels");
    let chi = z2 / checked as f64;
    let band = 3.5 * (2.0 / checked as f64).sqrt();
    assert!(
        (chi - 1.0).abs() < band,
        "mean squared z {chi} over {checked} texels"
    );
}
