//! Indirect light (light that bounced between diffuse surfaces): the light pass's second photon
//! population against known answers, and the eye pass reading it.

mod common;

use arvo::light_pass::{LightPassOptions, run_indirect};
use common::scene;
use glam::Vec3A;
use std::f64::consts::PI;

/// A closed 2 m cube of inward-facing diffuse walls of albedo `a`, a point light of 1 W/sr at
/// its centre, the camera inside looking at the z = -1 wall.
fn enclosure(a: f32, indirect: bool) -> String {
    let walls = [
        ([-1.0, 0.0, -1.0], [0.0, 0.0, 2.0], [2.0, 0.0, 0.0]),
        ([-1.0, 2.0, -1.0], [2.0, 0.0, 0.0], [0.0, 0.0, 2.0]),
        ([-1.0, 0.0, -1.0], [0.0, 2.0, 0.0], [0.0, 0.0, 2.0]),
        ([1.0, 0.0, -1.0], [0.0, 0.0, 2.0], [0.0, 2.0, 0.0]),
        ([-1.0, 0.0, -1.0], [2.0, 0.0, 0.0], [0.0, 2.0, 0.0]),
        ([-1.0, 0.0, 1.0], [0.0, 2.0, 0.0], [2.0, 0.0, 0.0]),
    ];
    let mut text = format!(
        "[render]\nwidth = 8\nheight = 8\nspp = 1\n[lightmap]\ntexel_size = 0.05\nmax_depth = 256\nindirect = {indirect}\n[camera]\nposition = [0.0, 1.0, 0.9]\nlook_at = [0.0, 1.0, -1.0]\nfov = 30.0\n[materials.wall]\ntype = \"diffuse\"\nalbedo = [{a}, {a}, {a}]\n[[lights]]\ntype = \"point\"\nposition = [0.0, 1.0, 0.0]\nintensity = [1.0, 1.0, 1.0]\n"
    );
    for (o, u, v) in walls {
        text += &format!(
            "[[shapes]]\ntype = \"quad\"\nmaterial = \"wall\"\norigin = {o:?}\nedge_u = {u:?}\nedge_v = {v:?}\n"
        );
    }
    text
}

/// The indirect light of `s` from `photons` photons of `seed` (one shard), and its ledger.
fn indirect(
    s: &arvo::scene::Scene,
    photons: u64,
    seed: u64,
) -> (arvo::lightmap::Lighting, arvo::light_pass::Ledger) {
    let opts = LightPassOptions {
        photons,
        seed,
        shard: (0, 1),
    };
    run_indirect(s, &opts, &|| {})
        .expect("indirect light asked")
        .expect("fits its budget")
}

/// The flux (W) a lighting holds in channel `c`: irradiance x area over its texels.
fn stored_flux(lighting: &arvo::lightmap::Lighting, c: usize) -> f64 {
    let areas = &lighting.layout.areas;
    let e = lighting.lightmap.irradiance(areas);
    e.iter()
        .zip(areas)
        .map(|(e, &a)| e[c] as f64 * a as f64)
        .sum()
}

#[test]
fn a_closed_enclosure_holds_the_interreflection_series() {
    // Every photon's flux reaches a wall, a of it leaves again and reaches another wall, and
    // so on: the flux arriving after the first diffuse vertex is Phi (a + a^2 + ...) =
    // Phi a / (1 - a), so with the direct part (Phi / A, the eye pass's) the walls' mean
    // irradiance is Phi / (A (1 - a)). Every photon carries the same flux along the same
    // series (all walls have albedo a), so the only noise is Russian roulette's on the tail
    // (about 10 % of one photon's total, spread over 2^18 photons: 2e-4); 2e-3 is 10 of
    // those. The depth cap (256 segments) leaves at most 0.9^234 of a photon.
    for a in [0.5f32, 0.9] {
        let s = scene(&enclosure(a, true));
        let (lighting, ledger) = indirect(&s, 1 << 18, 3);
        let (inflow, outflow) = ledger.totals();
        assert_eq!(inflow, outflow, "albedo {a}: the ledger balances exactly");
        let lm = &lighting.lightmap;
        let flux = stored_flux(&lighting, 0);
        let phi = 4.0 * PI;
        let want = phi * a as f64 / (1.0 - a as f64);
        assert!(
            (flux / want - 1.0).abs() < 2e-3,
            "albedo {a}: stored flux {flux} W, the series gives {want} W"
        );
        let w = ledger.watts(lm.quantum, lm.photons);
        assert!(
            (w.emitted / phi - 1.0).abs() < 1e-6,
            "emitted {} W",
            w.emitted
        );
        assert!(
            (w.stored / flux - 1.0).abs() < 1e-4,
            "ledger {} W",
            w.stored
        );
        // what is not stored is absorbed by the walls: Phi in all
        assert!((w.diffuse_absorbed / phi - 1.0).abs() < 2e-3);
    }
}

#[test]
fn the_eye_pass_adds_the_indirect_light_at_every_diffuse_hit() {
    // The same view with and without indirect light differs at each pixel by albedo / pi x
    // the indirect lightmap's smooth lookup where the pixel's camera ray meets the wall.
    let a = 0.5;
    let lit = scene(&enclosure(a, true));
    let opts = LightPassOptions {
        photons: 1 << 16,
        seed: 1,
        shard: (0, 1),
    };
    let with = arvo::render::two_pass(&lit, &opts, &arvo::render::Silent).unwrap();
    let indirect = with.indirect.as_ref().expect("indirect light made");
    let without =
        arvo::render::two_pass(&scene(&enclosure(a, false)), &opts, &arvo::render::Silent).unwrap();
    assert!(without.indirect.is_none());
    let e = indirect.lighting.irradiance();
    for y in 0..8 {
        for x in 0..8 {
            // one sample per pixel lands where the sampler puts it; the pixel centre's lookup
            // bounds the indirect light's change across a pixel (smooth, 0.4 m texels)
            let ray = lit.camera.ray(x as f32 + 0.5, y as f32 + 0.5, 8, 8);
            let hit = lit.accel.arrive(&ray, 0.0).expect("inside the box");
            let shape = lit.accel.shape(&hit.sh);
            let (patch, u, v) = e
                .layout()
                .coords(shape, &hit.sh.info, hit.sh.local_p, hit.front)
                .unwrap();
            let want = a as f64 / PI * e.smooth(patch, 0, u, v).x as f64;
            let i = (y * 8 + x) as usize;
            let got = (with.image.pixels[i].x - without.image.pixels[i].x) as f64;
            assert!(
                (got - want).abs() < 0.05 * want,
                "pixel ({x}, {y}): indirect adds {got}, its lookup {want}"
            );
        }
    }
}

/// A 2 x 2 m floor (albedo 0.8) under a point light 1 m up, and a black wall along its back
/// edge (0.2 m indirect texels, or adaptive ones refining them).
fn floor_and_wall(texel_size: f64, adaptive: bool) -> String {
    format!(
        "[render]\nwidth = 8\nheight = 8\n[lightmap]\ntexel_size = {texel_size}\nindirect = true\nadaptive = {adaptive}\n[camera]\nposition = [0.0, 1.0, 3.0]\nlook_at = [0.0, 0.5, 0.0]\nfov = 40.0\n[materials.white]\ntype = \"diffuse\"\nalbedo = [0.8, 0.8, 0.8]\n[materials.black]\ntype = \"diffuse\"\nalbedo = [0.0, 0.0, 0.0]\n[[shapes]]\ntype = \"quad\"\nmaterial = \"white\"\norigin = [-1.0, 0.0, -1.0]\nedge_u = [0.0, 0.0, 2.0]\nedge_v = [2.0, 0.0, 0.0]\n[[shapes]]\ntype = \"quad\"\nmaterial = \"black\"\norigin = [-1.0, 0.0, -1.0]\nedge_u = [2.0, 0.0, 0.0]\nedge_v = [0.0, 2.0, 0.0]\n[[lights]]\ntype = \"point\"\nposition = [0.0, 1.0, 0.0]\nintensity = [1.0, 1.0, 1.0]\n"
    )
}

/// The wall's indirect irradiance at (x, y) in `floor_and_wall`: the floor's radiosity
/// 0.8 E_d / pi carried by the point-to-point form factor, integrated over the floor by the
/// midpoint rule on 2 cm cells (a black wall sends nothing back, so no higher orders).
fn wall_irradiance(x: f64, y: f64) -> f64 {
    let floor_e = |x: f64, z: f64| {
        let r2 = x * x + 1.0 + z * z;
        1.0 / r2 * (1.0 / r2.sqrt()) // I cos / r^2, cos = 1 / r
    };
    let n = 100;
    let mut sum = 0.0;
    for i in 0..n {
        for k in 0..n {
            let (fx, fz) = (
                -1.0 + 2.0 * (i as f64 + 0.5) / n as f64,
                -1.0 + 2.0 * (k as f64 + 0.5) / n as f64,
            );
            let d = [x - fx, y, -1.0 - fz]; // floor point to wall point
            let r2 = d[0] * d[0] + d[1] * d[1] + d[2] * d[2];
            let (cos_floor, cos_wall) = (d[1] / r2.sqrt(), -d[2] / r2.sqrt());
            sum += 0.8 * floor_e(fx, fz) / PI * cos_floor * cos_wall / r2;
        }
    }
    sum * (2.0 / n as f64).powi(2)
}

/// The index of the wall's front patch in `floor_and_wall` (each quad has a front and a back).
fn wall_patch(layout: &arvo::lightmap::Layout) -> usize {
    layout
        .patches
        .iter()
        .position(|p| p.surface.contains("shapes[1]") && !p.surface.contains("back"))
        .expect("the wall's front patch")
}

#[test]
fn a_white_floor_lights_a_black_wall_as_the_form_factor_integral_says() {
    // The wall's indirect irradiance is the floor's radiosity 0.8 E_d(y) / pi carried by the
    // point-to-point form factor: E(x) = integral over the floor of 0.8 E_d(y) / pi
    // cos_y cos_x / |x - y|^2 dA_y (`wall_irradiance`). Each wall texel (0.2 m) is checked
    // against that integral averaged over the texel (midpoint rules: 2 cm on the floor, 4 x 4
    // points per texel; their error is far below the 1 to 3 % photon noise), as a z-score with
    // sigma = E / sqrt(photons in the texel); the bottom row, where the kernel is singular at
    // the corner, is left out.
    let s = scene(&floor_and_wall(0.0125, false));
    let opts = LightPassOptions {
        photons: 4_000_000,
        seed: 2,
        shard: (0, 1),
    };
    let (lighting, _) = run_indirect(&s, &opts, &|| {}).unwrap().unwrap();
    let layout = &lighting.layout;
    let e = lighting.lightmap.irradiance(&layout.areas);
    // the wall's front patch: the second shape's first patch (each quad has a front and a back)
    let wall = &layout.patches[wall_patch(layout)];
    let arvo::lightmap::Mapping::Grid { w, h } = wall.mapping else {
        panic!("a grid");
    };
    assert_eq!((w, h), (10, 10), "0.2 m indirect texels on the 2 m wall");
    let (mut z2, mut count) = (0.0, 0);
    for b in 1..h {
        for a in 0..w {
            let t = wall.first + (b * w + a) as usize;
            let mut want = 0.0;
            for sub in 0..16 {
                let x = -1.0 + 0.2 * (a as f64 + ((sub % 4) as f64 + 0.5) / 4.0);
                let y = 0.2 * (b as f64 + ((sub / 4) as f64 + 0.5) / 4.0);
                want += wall_irradiance(x, y) / 16.0;
            }
            let photons = lighting.lightmap.counts[t] as f64;
            let z = (e[t].x as f64 - want) / (want / photons.sqrt());
            assert!(
                z.abs() < 5.0,
                "wall texel ({a}, {b}): {} vs {want} ({z:.1} sigma, {photons} photons)",
                e[t].x
            );
            z2 += z * z;
            count += 1;
        }
    }
    // the mean of n squared z-scores: 1 within 3.5 sqrt(2 / n) unless something is biased
    let chi = z2 / count as f64;
    assert!(
        (chi - 1.0).abs() < 3.5 * (2.0 / count as f64).sqrt(),
        "mean z^2 {chi} over {count} texels"
    );
}

#[test]
fn adaptive_indirect_texels_keep_the_flux_and_follow_the_form_factor_integral_closer() {
    // The same photons into fixed indirect texels and into adaptive ones (a pilot of its own
    // decides the trees): the flux is the same to the quantum, and the value the eye pass reads
    // (`Layout::smooth`) at 400 points of the wall above its bottom 0.2 m follows
    // `wall_irradiance` closer where the fixed texels are finer than the photons can fill,
    // as the scenes' default (indirect texels 16 x the caustic ones, here 5 cm) is, and about
    // as well where they are already coarse (0.2 m) and well filled. Measured (RMS relative
    // error): 5 cm and 200k photons, fixed 0.345 and adaptive 0.061 (31 texels against
    // 6400); 0.2 m and 1M photons, fixed 0.0505 and adaptive 0.0509.
    let run = |texel_size: f64, adaptive: bool, photons: u64| {
        let s = scene(&floor_and_wall(texel_size, adaptive));
        let opts = LightPassOptions {
            photons,
            seed: 5,
            shard: (0, 1),
        };
        let (lighting, ledger) = run_indirect(&s, &opts, &|| {}).unwrap().unwrap();
        let stored: [u64; 3] =
            std::array::from_fn(|c| lighting.lightmap.quanta.iter().map(|q| q[c]).sum::<u64>());
        let layout = &lighting.layout;
        let e = lighting.lightmap.irradiance(&layout.areas);
        let wall = wall_patch(layout);
        let mut sq = 0.0;
        for i in 0..20 {
            for k in 0..20 {
                let (u, v) = ((i as f32 + 0.5) / 20.0, 0.1 + 0.9 * (k as f32 + 0.5) / 20.0);
                let got = layout.smooth(&e, &[], wall, 0, (u, v)).x as f64;
                let want = wall_irradiance(2.0 * u as f64 - 1.0, 2.0 * v as f64);
                sq += ((got - want) / want).powi(2);
            }
        }
        (stored, ledger.totals(), (sq / 400.0).sqrt())
    };
    for (texel_size, photons, bar) in [(0.003125, 200_000, 0.5), (0.0125, 1_000_000, 1.25)] {
        let (fixed_flux, fixed_ledger, fixed_err) = run(texel_size, false, photons);
        let (flux, ledger, err) = run(texel_size, true, photons);
        assert_eq!(flux, fixed_flux, "the same photons store the same quanta");
        assert_eq!(ledger, fixed_ledger, "and book the same flows");
        assert!(
            err < bar * fixed_err,
            "{} m texels, {photons} photons: adaptive RMS relative error {err:.4}, fixed {fixed_err:.4}",
            16.0 * texel_size
        );
    }
}

#[test]
fn the_indirect_part_is_stored_beside_the_lightmap_and_merges_exactly() {
    // `light` writes NAME.indirect.exr beside NAME.exr; shards merge into the same bytes as one
    // run (both files); `render --lightmaps` then reads both and draws the image a render with
    // its own light pass draws; a merge of inputs with and without an indirect part is refused.
    let dir = common::temp_dir("indirect-files");
    let scene_path = dir.join("box.toml");
    std::fs::write(&scene_path, enclosure(0.5, true)).unwrap();
    let sc = scene_path.to_str().unwrap();
    let at = |name: &str| dir.join(name).to_str().unwrap().to_string();
    let run = common::arvo_ok;
    let n = "200000";
    run(&["light", sc, "--photons", n, "-o", &at("whole.exr"), "-q"]);
    run(&[
        "light",
        sc,
        "--photons",
        n,
        "--shard",
        "1/2",
        "-o",
        &at("s1.exr"),
        "-q",
    ]);
    run(&[
        "light",
        sc,
        "--photons",
        n,
        "--shard",
        "0/2",
        "-o",
        &at("s0.exr"),
        "-q",
    ]);
    run(&[
        "merge",
        &at("s1.exr"),
        &at("s0.exr"),
        "-o",
        &at("m.exr"),
        "-q",
    ]);
    for (a, b) in [
        ("whole.exr", "m.exr"),
        ("whole.indirect.exr", "m.indirect.exr"),
    ] {
        let (a, b) = (std::fs::read(at(a)).unwrap(), std::fs::read(at(b)).unwrap());
        assert!(a == b, "merged shards differ from one run");
    }
    run(&["render", sc, "--photons", n, "-o", &at("shot.exr"), "-q"]);
    run(&[
        "render",
        sc,
        "--lightmaps",
        &at("m.exr"),
        "-o",
        &at("read.exr"),
        "-q",
    ]);
    let (a, b) = (
        std::fs::read(at("shot.exr")).unwrap(),
        std::fs::read(at("read.exr")).unwrap(),
    );
    assert!(a == b, "the stored lightmaps draw another image");
    // inspect shows both parts
    let o = common::arvo(&["inspect", &at("m.exr"), "--json"]);
    let doc: serde_json::Value = serde_json::from_slice(&o.stdout).unwrap();
    assert_eq!(doc["kind"], "caustic");
    assert_eq!(doc["indirect"]["kind"], "indirect");
    assert_eq!(doc["indirect"]["photons"], 200000);
    std::fs::remove_file(at("s0.indirect.exr")).unwrap();
    let o = common::arvo(&["merge", &at("s1.exr"), &at("s0.exr"), "-o", &at("x.exr")]);
    assert_eq!(o.status.code(), Some(2));
    assert!(String::from_utf8_lossy(&o.stderr).contains("has no indirect part"));
    assert!(!dir.join("x.exr").exists());
    let _ = std::fs::remove_dir_all(&dir);
}

#[test]
fn a_distance_field_enclosure_receives_and_passes_on_indirect_light() {
    // The enclosure's series again, with the walls a hollow distance field (a 2.4 m box minus
    // a 2 m one): its inside receives the photons and sends them on, so the flux stored after
    // the first diffuse vertex is Phi a / (1 - a), within the same 2e-3.
    let a = 0.5f32;
    let text = format!(
        "[render]\nwidth = 8\nheight = 8\n[lightmap]\ntexel_size = 0.05\nmax_depth = 256\n[camera]\nposition = [0.0, 0.0, 0.9]\nlook_at = [0.0, 0.0, -1.0]\nfov = 30.0\n[materials.wall]\ntype = \"diffuse\"\nalbedo = [{a}, {a}, {a}]\n[[lights]]\ntype = \"point\"\nposition = [0.0, 0.0, 0.0]\nintensity = [1.0, 1.0, 1.0]\n[[shapes]]\ntype = \"sdf\"\nmaterial = \"wall\"\nsdf = {{ op = \"subtraction\", from = {{ op = \"box\", size = [2.4, 2.4, 2.4] }}, remove = {{ op = \"box\", size = [2.0, 2.0, 2.0] }} }}\n"
    );
    let s = scene(&text);
    let (lighting, ledger) = indirect(&s, 1 << 17, 5);
    let (inflow, outflow) = ledger.totals();
    assert_eq!(inflow, outflow);
    let flux = stored_flux(&lighting, 0);
    let want = 4.0 * PI * a as f64 / (1.0 - a as f64);
    assert!(
        (flux / want - 1.0).abs() < 2e-3,
        "stored flux {flux} W, the series gives {want} W"
    );
}

#[test]
fn glass_and_dispersion_inside_the_enclosure_keep_the_series() {
    // A lossless dispersive glass ball beside the light inside the enclosure: glass only
    // redirects photons (Fresnel choices carry the full flux, no absorption), so every photon
    // still reaches its k-th diffuse vertex with a^(k-1) of its flux and the stored flux stays
    // Phi a / (1 - a), now through specular and spectral paths. Each photon carries one
    // wavelength weighted back to RGB, which adds noise: about 0.6 relative per photon per
    // channel, 1.2e-3 over 2^18 photons; 6e-3 is 5 of those.
    let a = 0.5f32;
    let text = enclosure(a, true).replace(
        "[[lights]]",
        "[materials.glass]\ntype = \"dielectric\"\nior = 1.5\nabbe = 20.0\n[[shapes]]\ntype = \"sphere\"\nmaterial = \"glass\"\ncenter = [0.4, 1.0, 0.0]\nradius = 0.25\n[[lights]]",
    );
    let s = scene(&text);
    assert!(s.spectral, "the glass disperses");
    let (lighting, ledger) = indirect(&s, 1 << 18, 9);
    let (inflow, outflow) = ledger.totals();
    assert_eq!(inflow, outflow);
    let want = 4.0 * PI * a as f64 / (1.0 - a as f64);
    for c in 0..3 {
        let flux = stored_flux(&lighting, c);
        assert!(
            (flux / want - 1.0).abs() < 6e-3,
            "channel {c}: stored flux {flux} W, the series gives {want} W"
        );
    }
}

#[test]
fn moving_objects_inside_the_enclosure_keep_the_series() {
    // Motion blur with indirect light: a diffuse sphere of the walls' albedo and a lossless
    // glass ball move (translate and turn) across the shutter inside the enclosure. Each
    // photon has its own time; every diffuse vertex, on a wall or on the moving sphere (whose
    // texels live in its own frame), still keeps a of the flux, so the stored flux stays
    // Phi a / (1 - a) within the static enclosure's 2e-3, and part of it lands on the mover
    // (3.1 % measured, near its 3.2 % share of the diffuse area; the bar is 1 %).
    // The two-pass image of the scene is finite and lit.
    let a = 0.5f32;
    let text = enclosure(a, true)
        .replace("[camera]\n", "[camera]\nshutter = [0.0, 1.0]\n")
        .replace(
            "[[lights]]",
            "[materials.glass]\ntype = \"dielectric\"\nior = 1.5\n[[shapes]]\ntype = \"sphere\"\nmaterial = \"glass\"\ncenter = [0.4, 1.0, 0.0]\nradius = 0.2\nmotion = { translate = [0.0, 0.4, 0.0] }\n[[shapes]]\ntype = \"sphere\"\nmaterial = \"wall\"\ncenter = [-0.4, 0.6, -0.3]\nradius = 0.25\nmotion = { translate = [0.3, 0.5, 0.0], rotate = [0.0, 90.0, 0.0] }\n[[lights]]",
        );
    let s = scene(&text);
    assert!(s.motion_blur, "the spheres move");
    let (lighting, ledger) = indirect(&s, 1 << 18, 11);
    let (inflow, outflow) = ledger.totals();
    assert_eq!(inflow, outflow);
    let want = 4.0 * PI * a as f64 / (1.0 - a as f64);
    let flux = stored_flux(&lighting, 0);
    assert!(
        (flux / want - 1.0).abs() < 2e-3,
        "stored flux {flux} W, the series gives {want} W"
    );
    let areas = &lighting.layout.areas;
    let e = lighting.lightmap.irradiance(areas);
    let on_sphere: f64 = lighting
        .layout
        .patches
        .iter()
        .filter(|p| p.surface.starts_with("shapes[1] "))
        .flat_map(|p| p.first..p.first + p.texels())
        .map(|t| e[t][0] as f64 * areas[t] as f64)
        .sum();
    assert!(
        on_sphere > 0.01 * want,
        "the moving sphere receives indirect light: {on_sphere} W"
    );
    let opts = LightPassOptions {
        photons: 100_000,
        seed: 12,
        shard: (0, 1),
    };
    let image = arvo::render::two_pass(&s, &opts, &arvo::render::Silent)
        .unwrap()
        .image;
    assert!(
        image
            .pixels
            .iter()
            .all(|p| p.is_finite() && p.min_element() >= 0.0)
    );
    assert!(
        image.pixels.iter().all(|p| p.x > 0.0),
        "every pixel sees a lit wall"
    );
}

#[test]
fn diffuse_bounces_follow_the_shading_normal() {
    // The enclosure's walls as OBJ meshes whose vertex normals all lean 60 degrees from the
    // face (toward each wall's first edge). A diffuse bounce is cosine-distributed about the
    // shading normal, as the eye pass and the references shade, and what that sends below
    // the geometric surface is absorbed: for a cosine lobe tilted by t that is (1 - cos t) / 2
    // of it (the projected disc outside the ellipse of semi-axis cos t), so each bounce keeps
    // a' = a (1 + cos t) / 2 and the stored flux is Phi a' / (1 - a'): 1.5 Phi for a = 0.8,
    // against 4 Phi about the face normal. Per photon the kills add a relative spread of
    // 0.8, 1.6e-3 over 2^18 photons; the bar is 5 of those.
    let (a, lean) = (0.8f32, 60f32.to_radians());
    let walls = [
        ([-1.0f32, 0.0, -1.0], [0.0f32, 0.0, 2.0], [2.0f32, 0.0, 0.0]),
        ([-1.0, 2.0, -1.0], [2.0, 0.0, 0.0], [0.0, 0.0, 2.0]),
        ([-1.0, 0.0, -1.0], [0.0, 2.0, 0.0], [0.0, 0.0, 2.0]),
        ([1.0, 0.0, -1.0], [0.0, 0.0, 2.0], [0.0, 2.0, 0.0]),
        ([-1.0, 0.0, -1.0], [2.0, 0.0, 0.0], [0.0, 2.0, 0.0]),
        ([-1.0, 0.0, 1.0], [0.0, 2.0, 0.0], [2.0, 0.0, 0.0]),
    ];
    let dir = common::temp_dir("leaning-walls");
    let mut text = enclosure(a, true);
    text.truncate(text.find("[[shapes]]").expect("the walls follow the light"));
    for (i, (o, u, v)) in walls.into_iter().enumerate() {
        let (o, u, v) = (Vec3A::from(o), Vec3A::from(u), Vec3A::from(v));
        let n = u.cross(v).normalize() * lean.cos() + u.normalize() * lean.sin();
        let mut obj = String::new();
        for p in [o, o + u, o + u + v, o + v] {
            obj += &format!("v {} {} {}\n", p.x, p.y, p.z);
        }
        obj += &format!(
            "vn {} {} {}\nf 1//1 2//1 3//1\nf 1//1 3//1 4//1\n",
            n.x, n.y, n.z
        );
        let path = dir.join(format!("wall{i}.obj"));
        std::fs::write(&path, obj).unwrap();
        text += &format!(
            "[[shapes]]\ntype = \"mesh\"\nmaterial = \"wall\"\nfile = \"{}\"\n",
            path.display()
        );
    }
    let s = scene(&text);
    let (lighting, ledger) = indirect(&s, 1 << 18, 13);
    let (inflow, outflow) = ledger.totals();
    assert_eq!(inflow, outflow);
    let kept = a as f64 * (1.0 + lean.cos() as f64) / 2.0;
    let want = 4.0 * PI * kept / (1.0 - kept);
    let flux = stored_flux(&lighting, 0);
    assert!(
        (flux / want - 1.0).abs() < 8e-3,
        "stored flux {flux} W, the leaning series gives {want} W"
    );
    let _ = std::fs::remove_dir_all(&dir);
}

#[test]
fn aimed_indirect_photons_merge_from_shards_exactly() {
    // a point light over an open floor aims its indirect photons at less than the whole
    // sphere, so a run traces fewer than it was asked for; its shards still merge into the
    // same bytes as one run
    let text = floor_and_wall(0.05, true);
    let s = scene(&text);
    let n = 300_000;
    let traced = arvo::light_pass::indirect_photons(&s, n);
    assert!(
        traced < n * 3 / 4 && traced > n / 4,
        "{traced} of {n} traced"
    );
    let dir = common::temp_dir("aimed-shards");
    let scene_path = dir.join("floor.toml");
    std::fs::write(&scene_path, text).unwrap();
    let sc = scene_path.to_str().unwrap();
    let at = |name: &str| dir.join(name).to_str().unwrap().to_string();
    let run = common::arvo_ok;
    let photons = n.to_string();
    run(&[
        "light",
        sc,
        "--photons",
        &photons,
        "-o",
        &at("whole.exr"),
        "-q",
    ]);
    let mut parts = Vec::new();
    for i in 0..3 {
        let (shard, out) = (format!("{i}/3"), at(&format!("s{i}.exr")));
        run(&[
            "light",
            sc,
            "--photons",
            &photons,
            "--shard",
            &shard,
            "-o",
            &out,
            "-q",
        ]);
        parts.push(out);
    }
    let mut merge = vec!["merge"];
    merge.extend(parts.iter().map(String::as_str));
    let merged = at("m.exr");
    merge.extend(["-o", &merged, "-q"]);
    run(&merge);
    let read = |name: &str| std::fs::read(at(name)).unwrap();
    assert!(
        read("whole.indirect.exr") == read("m.indirect.exr"),
        "merged shards differ"
    );
    assert!(
        read("whole.exr") == read("m.exr"),
        "merged caustic shards differ"
    );
}
