//! Caustic wavefronts against answers that need no noise: deterministic beams splatted into
//! the texels must reproduce the irradiance exactly, texel by texel.

mod common;

use arvo::light_pass::{LightPassOptions, run};
use common::scene;

/// A 2 x 2 m floor (texels `texel` m) under `light` (TOML), with `shapes` (TOML) between
/// them; wavefronts of `vertices` vertices, no indirect light.
fn floor_scene(texel: f64, vertices: u64, light: &str, materials: &str, shapes: &str) -> String {
    format!(
        "[render]\nwidth = 8\nheight = 8\n[lightmap]\ntexel_size = {texel}\nindirect = false\nwavefront = true\nwavefront_vertices = {vertices}\n[camera]\nposition = [0.0, 1.0, 3.0]\nlook_at = [0.0, 0.5, 0.0]\nfov = 40.0\n[materials.white]\ntype = \"diffuse\"\nalbedo = [0.8, 0.8, 0.8]\n{materials}\n[[shapes]]\ntype = \"quad\"\nmaterial = \"white\"\norigin = [-1.0, 0.0, -1.0]\nedge_u = [0.0, 0.0, 2.0]\nedge_v = [2.0, 0.0, 0.0]\n{shapes}\n[[lights]]\n{light}\n"
    )
}

/// A point light of 1 W/sr 2 m above the floor's centre.
const POINT_LIGHT: &str =
    "type = \"point\"\nposition = [0.0, 2.0, 0.0]\nintensity = [1.0, 1.0, 1.0]";

/// The caustic lighting of `text` with 1M photons' normalisation, its ledger checked to
/// balance to the quantum.
fn shoot_balanced(text: &str) -> arvo::lightmap::Lighting {
    let s = scene(text);
    let opts = LightPassOptions {
        photons: 1_000_000,
        seed: 1,
        shard: (0, 1),
    };
    let (lighting, ledger) = run(&s, &opts, &|| {}).unwrap();
    let (inflow, outflow) = ledger.totals();
    assert_eq!(inflow, outflow, "the ledger balances to the quantum");
    lighting
}

/// The caustic lightmap of `text` with 1M photons' normalisation: the floor's irradiance per
/// texel (row-major, x along v), its texels per side, and the ledger.
fn floor_caustic(text: &str) -> (Vec<f64>, u32, u32) {
    let lighting = shoot_balanced(text);
    let layout = &lighting.layout;
    let e = lighting.lightmap.irradiance(&layout.areas);
    let (patch, w, h) = floor(layout);
    let first = layout.patches[patch].first;
    let floor_e = (0..(w * h) as usize)
        .map(|t| e[first + t].x as f64)
        .collect();
    (floor_e, w, h)
}

/// The floor's front patch: index, and its texels per side.
fn floor(layout: &arvo::lightmap::Layout) -> (usize, u32, u32) {
    let i = layout
        .patches
        .iter()
        .position(|p| p.surface.contains("shapes[0]") && !p.surface.contains("back"))
        .expect("the floor's front patch");
    let arvo::lightmap::Mapping::Grid { w, h } = layout.patches[i].mapping else {
        panic!("a grid");
    };
    (i, w, h)
}

#[test]
fn an_index_one_sphere_passes_the_point_lights_irradiance_texel_by_texel() {
    // Light through a sphere of index 1 goes straight on with nothing reflected, so under it
    // the floor's caustic lightmap holds the light's own irradiance, I cos / r^2. Each texel
    // (5 cm) well inside the sphere's footprint (its rim falls 0.63 m from the centre; texels
    // within 0.5 m are checked) is compared with that averaged over the texel (8 x 8 midpoint
    // rule): exact to 1e-3, with no photon noise to hide behind.
    let text = floor_scene(
        0.05,
        1 << 20,
        POINT_LIGHT,
        "[materials.air]\ntype = \"dielectric\"\nior = 1.0\n",
        "[[shapes]]\ntype = \"sphere\"\nmaterial = \"air\"\ncenter = [0.0, 1.0, 0.0]\nradius = 0.3\n",
    );
    let (e, w, h) = floor_caustic(&text);
    let (mut worst, mut checked) = (0f64, 0);
    for y in 0..h {
        for x in 0..w {
            // u runs along z, v along x
            let centre = |a: u32, n: u32| -1.0 + 2.0 * (a as f64 + 0.5) / n as f64;
            let (z, xw) = (centre(x, w), centre(y, h));
            if (z * z + xw * xw).sqrt() > 0.5 {
                continue;
            }
            let mut want = 0.0;
            for k in 0..64 {
                let dz = 2.0 / w as f64 * (((k % 8) as f64 + 0.5) / 8.0 - 0.5);
                let dx = 2.0 / h as f64 * (((k / 8) as f64 + 0.5) / 8.0 - 0.5);
                let r2 = (xw + dx).powi(2) + 4.0 + (z + dz).powi(2);
                want += 2.0 / r2.sqrt() / r2 / 64.0; // I cos / r^2, cos = 2 / r
            }
            let got = e[(y * w + x) as usize];
            worst = worst.max((got / want - 1.0).abs());
            checked += 1;
        }
    }
    assert!(checked > 300, "{checked} texels checked");
    assert!(
        worst < 1e-3,
        "worst relative error {worst:.2e} over {checked} texels"
    );
}

#[test]
fn a_glass_slab_passes_the_fresnel_transmitted_beam_shifted_by_its_offset() {
    // A 1 m square slab of glass (n = 1.5, 0.1 m thick) 1 m above the floor under a
    // directional beam of 1 W/m^2: every internal reflection is traced, so under the slab the
    // floor's caustic irradiance is E cos t (1 - R)^2 (1 + R^2 + R^4 + ...) = E cos t (1 - R) /
    // (1 + R), with R the Fresnel reflectance at the angle t (the same at both faces). Tilted
    // 30 degrees the transmitted beam keeps its width but is shifted along x, by the height
    // (1.1 m) times tan t less the slab's lateral offset: texels whose centres lie 5 cm or more
    // inside that shifted square are checked, exact to 1e-3.
    for tilt in [0.0f64, 30.0] {
        let t = tilt.to_radians();
        let light = format!(
            "type = \"directional\"\ndirection = [{}, {}, 0.0]\nirradiance = [1.0, 1.0, 1.0]",
            t.sin(),
            -t.cos()
        );
        let text = floor_scene(
            0.05,
            1 << 16,
            &light,
            "[materials.glass]\ntype = \"dielectric\"\nior = 1.5\n",
            "[[shapes]]\ntype = \"box\"\nmaterial = \"glass\"\ncenter = [0.0, 1.05, 0.0]\nsize = [1.0, 0.1, 1.0]\n",
        );
        let (e, w, h) = floor_caustic(&text);
        let (c, n) = (t.cos(), 1.5f64);
        let sin_t = t.sin() / n;
        let cos_t = (1.0 - sin_t * sin_t).sqrt();
        let (rs, rp) = (
            ((c - n * cos_t) / (c + n * cos_t)).powi(2),
            ((cos_t - n * c) / (cos_t + n * c)).powi(2),
        );
        let r = 0.5 * (rs + rp);
        let want = c * (1.0 - r) / (1.0 + r);
        let (offset, fall) = (0.1 * sin_t / cos_t, t.tan());
        // (and the floor ends at x = 1: texels by its edge take points from split beams)
        let (lo, hi) = (-0.5 + offset + fall + 2.0 * offset, (0.5 + fall).min(1.0));
        let (mut worst, mut checked) = (0f64, 0);
        for y in 0..h {
            for x in 0..w {
                let centre = |a: u32, n: u32| -1.0 + 2.0 * (a as f64 + 0.5) / n as f64;
                let (z, xw) = (centre(x, w), centre(y, h));
                if xw < lo + 0.05 || xw > hi - 0.05 || z.abs() > 0.45 {
                    continue;
                }
                let err = (e[(y * w + x) as usize] / want - 1.0).abs();
                worst = worst.max(err);
                checked += 1;
            }
        }
        assert!(checked > 250, "{tilt} degrees: {checked} texels checked");
        assert!(
            worst < 1e-3,
            "{tilt} degrees: worst relative error {worst:.2e} over {checked} texels (want {want:.6})"
        );
    }
}

#[test]
fn wavefronts_give_the_same_bytes_at_any_thread_count_and_their_shards_merge_exactly() {
    // A glass ball's caustic from wavefronts (the point light is covered: no photons) at 1 and
    // 2 threads, and as three shards merged: the same quanta in every texel, and the same
    // ledger. A random part stays for the sphere light beside it, which wavefronts do not
    // cover, so the merge also adds photons.
    let text = floor_scene(
        0.02,
        1 << 14,
        &format!(
            "{POINT_LIGHT}\n[[lights]]\ntype = \"sphere\"\ncenter = [0.6, 1.6, 0.0]\nradius = 0.05\nradiance = [3.0, 3.0, 3.0]"
        ),
        "[materials.glass]\ntype = \"dielectric\"\nior = 1.5\n",
        "[[shapes]]\ntype = \"sphere\"\nmaterial = \"glass\"\ncenter = [0.0, 0.8, 0.0]\nradius = 0.3\n",
    );
    let s = scene(&text);
    let shoot = |threads: usize, shard: (u64, u64)| {
        let pool = rayon::ThreadPoolBuilder::new()
            .num_threads(threads)
            .build()
            .unwrap();
        pool.install(|| common::shoot(&s, 100_000, 3, shard))
    };
    let (one, one_ledger) = shoot(1, (0, 1));
    let (two, two_ledger) = shoot(2, (0, 1));
    assert_eq!(one.lightmap, two.lightmap, "1 and 2 threads");
    assert_eq!(one_ledger, two_ledger);
    let (inflow, outflow) = one_ledger.totals();
    assert_eq!(inflow, outflow, "the ledger balances to the quantum");
    assert!(
        one_ledger.deposited.iter().all(|&d| d > 0),
        "a caustic landed"
    );
    let mut merged = shoot(2, (0, 3)).0.lightmap;
    for i in 1..3 {
        merged.merge(&shoot(1, (i, 3)).0.lightmap).unwrap();
    }
    assert_eq!(merged, one.lightmap, "three shards merged");
}

/// Unpolarised Fresnel reflectance for light meeting a surface at `cos_i` going from index 1
/// into index `n` (or out again at the refracted angle: the same value).
fn fresnel(cos_i: f64, n: f64) -> f64 {
    let sin_t = (1.0 - cos_i * cos_i).sqrt() / n;
    let cos_t = (1.0 - sin_t * sin_t).sqrt();
    let rs = ((cos_i - n * cos_t) / (cos_i + n * cos_t)).powi(2);
    let rp = ((cos_t - n * cos_i) / (cos_t + n * cos_i)).powi(2);
    0.5 * (rs + rp)
}

/// Share of the circle of radius `r` about the floor's centre that lies on the 2 x 2 m floor.
fn on_floor(r: f64) -> f64 {
    if r <= 1.0 {
        1.0
    } else if r >= 2f64.sqrt() {
        0.0
    } else {
        1.0 - 4.0 / std::f64::consts::PI * (1.0 / r).acos()
    }
}

#[test]
fn a_ball_lens_under_a_parallel_beam_lands_the_flux_meridional_optics_predicts() {
    // A glass ball (n = 1.5, radius 0.3 m, centre 0.8 m up) under a beam of 1 W/m^2 going
    // straight down, every branch traced (threshold 0). An independent integrator follows a
    // ray of impact parameter b in its meridional plane with circle geometry: the outer
    // reflection (Fresnel R), and after refraction each internal reflection (R) with a
    // refracted exit (1 - R) at every internal hit. Each exit going down lands at radius
    // |x| on the floor, of which `on_floor` is on the 2 x 2 m quad; the flux is
    // E 2 pi b db times the branch weight, summed over 400k steps of the entry angle.
    // The floor's caustic flux from wavefronts must agree to 1e-3. Measured: 2.4e-4 at 2^18
    // vertices (with 3 split levels 3.0e-4, and 6.2e-4 at 2^16; the ball's rim, where the
    // beams are split, sets it).
    let n = 1.5f64;
    let (radius, centre) = (0.3f64, 0.8f64);
    let text = floor_scene(
        0.05,
        1 << 18,
        "type = \"directional\"\ndirection = [0.0, -1.0, 0.0]\nirradiance = [1.0, 1.0, 1.0]",
        "[materials.glass]\ntype = \"dielectric\"\nior = 1.5\n",
        "[[shapes]]\ntype = \"sphere\"\nmaterial = \"glass\"\ncenter = [0.0, 0.8, 0.0]\nradius = 0.3\n",
    )
    .replace("[render]\n", "[render]\nthreshold = 0.0\n");
    let lighting = shoot_balanced(&text);
    let lm = &lighting.lightmap;
    let got: f64 =
        lm.quanta.iter().map(|q| q[0] as f64).sum::<f64>() * lm.quantum[0] / lm.photons as f64;
    // where a 2D ray from p along d lands on the floor (y = 0), or None going up
    let land = |p: [f64; 2], d: [f64; 2]| (d[1] < 0.0).then(|| (p[0] - p[1] / d[1] * d[0]).abs());
    let dot = |a: [f64; 2], b: [f64; 2]| a[0] * b[0] + a[1] * b[1];
    let along = |a: [f64; 2], k: f64, b: [f64; 2]| [a[0] + k * b[0], a[1] + k * b[1]];
    let reflect = |d: [f64; 2], m: [f64; 2]| along(d, -2.0 * dot(d, m), m);
    // refraction by relative index eta through a normal m facing against d
    let refract = |d: [f64; 2], m: [f64; 2], eta: f64| {
        let cos = -dot(d, m);
        let k = (1.0 - eta * eta * (1.0 - cos * cos)).max(0.0);
        along([eta * d[0], eta * d[1]], eta * cos - k.sqrt(), m)
    };
    let c = [0.0, centre];
    let normal = |p: [f64; 2]| [(p[0] - c[0]) / radius, (p[1] - c[1]) / radius];
    let steps = 400_000;
    let dtheta = std::f64::consts::FRAC_PI_2 / steps as f64;
    let mut want = 0.0;
    for i in 0..steps {
        let theta = (i as f64 + 0.5) * dtheta; // entry angle: b = R sin theta
        let b = radius * theta.sin();
        let ring = 2.0 * std::f64::consts::PI * b * radius * theta.cos() * dtheta;
        let r = fresnel(theta.cos(), n); // the same at every hit (the chords keep the angle)
        let (mut p, d0) = ([b, centre + radius * theta.cos()], [0.0, -1.0]);
        let mut sum = land(p, reflect(d0, normal(p))).map_or(0.0, |x| r * on_floor(x));
        let mut d = refract(d0, normal(p), 1.0 / n);
        let mut weight = 1.0 - r;
        for _ in 0..64 {
            p = along(p, -2.0 * dot([p[0] - c[0], p[1] - c[1]], d), d); // the chord's far end
            let m = normal(p);
            let len = dot(m, m).sqrt(); // keep the chords on the circle
            let m = [m[0] / len, m[1] / len];
            p = along(c, radius, m);
            let out = refract(d, [-m[0], -m[1]], n);
            sum += weight * (1.0 - r) * land(p, out).map_or(0.0, on_floor);
            weight *= r;
            d = reflect(d, m);
            let len = dot(d, d).sqrt();
            d = [d[0] / len, d[1] / len];
        }
        want += ring * sum;
    }
    assert!(
        (got / want - 1.0).abs() < 1e-3,
        "floor caustic flux {got:.6} W, meridional optics {want:.6} W"
    );
}

#[test]
fn wavefronts_into_adaptive_texels_give_each_leaf_its_exact_irradiance() {
    // The index-1 sphere again, with adaptive texels: a coarser wavefront's beams, as points,
    // decide the trees, and the run's beams are spread over the leaves by exact coverage.
    // Each leaf inside the footprint (its whole rect within 0.5 m of the centre) must hold
    // I cos / r^2 averaged over its rect (8 x 8 midpoint rule), to 1e-3, whatever its size.
    let text = floor_scene(
        0.05,
        1 << 20,
        POINT_LIGHT,
        "[materials.air]\ntype = \"dielectric\"\nior = 1.0\n",
        "[[shapes]]\ntype = \"sphere\"\nmaterial = \"air\"\ncenter = [0.0, 1.0, 0.0]\nradius = 0.3\n",
    )
    .replace("[lightmap]\n", "[lightmap]\nadaptive = true\n");
    let lighting = shoot_balanced(&text);
    let layout = &lighting.layout;
    let e = lighting.lightmap.irradiance(&layout.areas);
    let (patch, _, _) = floor(layout);
    let p = &layout.patches[patch];
    let tree = p.tree.as_ref().expect("an adaptive floor");
    let (w, h) = (tree.w, tree.h);
    let (mut worst, mut checked, mut depths) = (0f64, 0, std::collections::BTreeSet::new());
    for (i, cell) in tree.leaf_cells().iter().enumerate() {
        let r = cell.rect(w, h); // u0, v0, u1, v1; z = -1 + 2u, x = -1 + 2v
        let corners = [(r[0], r[1]), (r[2], r[1]), (r[0], r[3]), (r[2], r[3])];
        if corners
            .iter()
            .any(|&(u, v)| ((2.0 * u - 1.0).powi(2) + (2.0 * v - 1.0).powi(2)).sqrt() > 0.5)
        {
            continue;
        }
        let mut want = 0.0;
        for k in 0..64 {
            let u = r[0] + (r[2] - r[0]) * ((k % 8) as f64 + 0.5) / 8.0;
            let v = r[1] + (r[3] - r[1]) * ((k / 8) as f64 + 0.5) / 8.0;
            let r2 = (2.0 * u - 1.0).powi(2) + 4.0 + (2.0 * v - 1.0).powi(2);
            want += 2.0 / r2.sqrt() / r2 / 64.0;
        }
        worst = worst.max((e[p.first + i].x as f64 / want - 1.0).abs());
        checked += 1;
        depths.insert(cell.depth);
    }
    assert!(checked > 50, "{checked} leaves checked");
    assert!(
        worst < 1e-3,
        "worst relative error {worst:.2e} over {checked} leaves of depths {depths:?}"
    );
}

#[test]
fn a_parabolic_mirror_mesh_focuses_the_beam_into_the_texels_at_its_focus() {
    // A paraboloid mirror y = r^2 / 4f (f = 0.5 m, aperture 0.4 m; an OBJ mesh of 24 rings
    // of 48 vertices with the surface's own vertex normals, reflectance 0.9) under a
    // directional beam of 1 W/m^2 along its axis. A 10.5 cm diffuse card faces down at the
    // focal plane (21 x 21 texels of 5 mm, the focus in the middle of the centre one). Every
    // ray the mirror catches reflects through the focus, so the 3 x 3 texels around it hold
    // the reflectance times the beam's flux over the mirror's aperture (its 48-gon) less the
    // card's own shadow, exact to 1e-3, and the rest of the card next to nothing.
    let (f, a, rings, segments) = (0.5f64, 0.4f64, 24usize, 48usize);
    let mut obj = String::from("v 0 0 0\nvn 0 1 0\n");
    for i in 1..=rings {
        let r = a * i as f64 / rings as f64;
        for j in 0..segments {
            let phi = 2.0 * std::f64::consts::PI * j as f64 / segments as f64;
            let (x, z) = (r * phi.cos(), r * phi.sin());
            let n = glam::DVec3::new(-x / (2.0 * f), 1.0, -z / (2.0 * f)).normalize();
            obj += &format!(
                "v {x} {} {z}\nvn {} {} {}\n",
                r * r / (4.0 * f),
                n.x,
                n.y,
                n.z
            );
        }
    }
    // vertex k of ring i (1-based in the OBJ; ring 0 is the apex)
    let at = |i: usize, j: usize| {
        if i == 0 {
            1
        } else {
            2 + (i - 1) * segments + j % segments
        }
    };
    for i in 0..rings {
        for j in 0..segments {
            let (a0, b0, a1, b1) = (at(i, j), at(i, j + 1), at(i + 1, j), at(i + 1, j + 1));
            obj += &format!("f {a0}//{a0} {a1}//{a1} {b1}//{b1}\n");
            if i > 0 {
                obj += &format!("f {a0}//{a0} {b1}//{b1} {b0}//{b0}\n");
            }
        }
    }
    let dir = common::temp_dir("parabolic-mirror");
    let path = dir.join("paraboloid.obj");
    std::fs::write(&path, obj).unwrap();
    let card = 0.105;
    let text = format!(
        "[render]\nwidth = 8\nheight = 8\n[lightmap]\ntexel_size = 0.005\nindirect = false\nwavefront = true\nwavefront_vertices = {}\n[camera]\nposition = [0.0, 1.0, 3.0]\nlook_at = [0.0, 0.3, 0.0]\nfov = 40.0\n[materials.white]\ntype = \"diffuse\"\nalbedo = [0.8, 0.8, 0.8]\n[materials.mirror]\ntype = \"mirror\"\nreflectance = [0.9, 0.9, 0.9]\n[[shapes]]\ntype = \"quad\"\nmaterial = \"white\"\norigin = [{h}, {f}, {m}]\nedge_u = [{c}, 0.0, 0.0]\nedge_v = [0.0, 0.0, {c}]\n[[shapes]]\ntype = \"mesh\"\nmaterial = \"mirror\"\nfile = \"{}\"\n[[lights]]\ntype = \"directional\"\ndirection = [0.0, -1.0, 0.0]\nirradiance = [1.0, 1.0, 1.0]\n",
        1 << 20,
        path.display(),
        h = -card / 2.0,
        m = -card / 2.0,
        c = card,
    );
    let lighting = shoot_balanced(&text);
    let layout = &lighting.layout;
    let e = lighting.lightmap.irradiance(&layout.areas);
    // the card's side that faces the mirror: the one that received light
    let flux = |p: &arvo::lightmap::Patch| -> Vec<f64> {
        (0..p.texels())
            .map(|t| e[p.first + t].x as f64 * layout.areas[p.first + t] as f64)
            .collect()
    };
    let lit = layout
        .patches
        .iter()
        .filter(|p| p.surface.contains("shapes[0]"))
        .map(flux)
        .max_by(|x, y| x.iter().sum::<f64>().total_cmp(&y.iter().sum::<f64>()))
        .expect("the card's patches");
    assert_eq!(lit.len(), 21 * 21);
    let aperture =
        0.5 * segments as f64 * a * a * (2.0 * std::f64::consts::PI / segments as f64).sin();
    let want = 0.9 * (aperture - card * card);
    let focus: f64 = (9..12)
        .flat_map(|y| (9..12).map(move |x| y * 21 + x))
        .map(|t| lit[t])
        .sum();
    let rest = lit.iter().sum::<f64>() - focus;
    assert!(
        (focus / want - 1.0).abs() < 1e-3,
        "focus texels {focus:.6} W against {want:.6} W ({:+.2e})",
        focus / want - 1.0
    );
    assert!(rest < 1e-3 * want, "{rest:.3e} W outside the focus texels");
}
