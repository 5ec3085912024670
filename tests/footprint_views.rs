//! Exact pixel footprints beyond a head-on view of a flat surface: tilted and grazing views
//! weigh texels by film area (against a scanline integral over the film, clipped at the
//! surface's edge); a curved receiver (a sphere's cube-map texels, through its tangent plane's
//! chart) and a surface seen in a mirror or through a glass ball (the footprint carried along
//! the specular chain) are box filtered to first order, each against a brute-force box filter
//! of the same texels.

mod common;

use arvo::lightmap::{Irradiance, Mapping};
use arvo::scene::Scene;
use common::{scene, shown, worst};
use glam::Vec3A;

/// A 2 m quad at z = 0 (x, y in [-1, 1]) in 4 mm texels seen from `eye` toward `look`
/// (32 x 32 pixels, 15 degrees), at `spp` samples with `seed`.
fn tilted(eye: [f32; 3], look: [f32; 3], spp: u32, seed: u64) -> Scene {
    scene(&format!(
        r#"
[render]
width = 32
height = 32
spp = {spp}
seed = {seed}
[lightmap]
texel_size = 0.004
[camera]
position = {eye:?}
look_at = {look:?}
fov = 15.0
[materials.white]
type = "diffuse"
albedo = [1.0, 1.0, 1.0]
[[shapes]]
type = "quad"
material = "white"
origin = [-1.0, -1.0, 0.0]
edge_u = [2.0, 0.0, 0.0]
edge_v = [0.0, 2.0, 0.0]
"#
    ))
}

/// Stripes along y on `tilted`'s quad: row b of its 500 texel rows holds 1 + b mod 3.
fn stripe(b: i64) -> f64 {
    if (0..500).contains(&b) {
        1.0 + (b % 3) as f64
    } else {
        0.0
    }
}

/// Each pixel's film-space box filter of `value(texel row)` (rows outside 0..500 are off the
/// quad), independently of the
/// renderer's clipping: a midpoint rule over 1024 film columns per pixel, each column's
/// integral down the film exact (the film positions where the column's rays cross each
/// stripe edge, from the camera's rays in double precision).
fn scanline_box_filter(s: &Scene, value: impl Fn(i64) -> f64) -> Vec<f64> {
    let rays = s.camera.film_rays(32, 32, (0.5, 0.5));
    let o = rays.origin;
    // world y where the ray through film (x, y) meets z = 0 (infinite beyond the horizon)
    let world_y = |x: f64, y: f64| {
        let d = rays.at(x, y);
        if d.z >= 0.0 {
            f64::INFINITY
        } else {
            o.y - o.z * d.y / d.z
        }
    };
    let n = 1024;
    let mut out = vec![0.0; 32 * 32];
    for j in 0..32 {
        for i in 0..32 {
            let mut sum = 0.0;
            for k in 0..n {
                let x = i as f64 + (k as f64 + 0.5) / n as f64;
                // y(film) is monotone down a column; split [j, j + 1] at stripe edges
                let (mut y, end) = (j as f64, j as f64 + 1.0);
                while y < end {
                    let wy = world_y(x, y + 1e-12);
                    let b = ((wy + 1.0) / 0.004).floor();
                    let here = if wy.is_finite() { value(b as i64) } else { 0.0 };
                    // next film y where the world y reaches either edge of row b
                    let mut next = end;
                    for edge in [b * 0.004 - 1.0, (b + 1.0) * 0.004 - 1.0] {
                        // solve o.y - o.z (A + y B) / (C + y E) = edge for y
                        let (a, bb) = (rays.d0.y + x * rays.dx.y, rays.dy.y);
                        let (c, e) = (rays.d0.z + x * rays.dx.z, rays.dy.z);
                        let r = (o.y - edge) / o.z;
                        let t = (r * c - a) / (bb - r * e);
                        if t > y + 1e-12 && t < next {
                            next = t;
                        }
                    }
                    if !wy.is_finite() {
                        next = end;
                    }
                    sum += here * (next - y);
                    y = next;
                }
            }
            out[j * 32 + i] = sum / n as f64;
        }
    }
    out
}

/// `stripe` as a field on `s`'s quad.
fn stripes(s: &Scene) -> Irradiance {
    let patch = &s.layout.patches[0];
    let Mapping::Grid { w: 500, h: 500 } = patch.mapping else {
        panic!("500 x 500 texels expected, got {:?}", patch.mapping);
    };
    let mut field = vec![Vec3A::ZERO; s.layout.areas.len()];
    for t in 0..500 * 500 {
        field[patch.first + t] = Vec3A::splat(stripe(t as i64 / 500) as f32);
    }
    Irradiance::new(s.layout.clone(), field)
}

#[test]
fn a_tilted_view_weights_texels_by_film_area_not_plane_area() {
    // The quad 59 degrees off head-on: a pixel's footprint is a trapezoid whose far part
    // covers more plane per film area. Each pixel must show the film-space box filter
    // (the scanline integral; midpoint error over 1024 columns < 1e-6 here), not the
    // plane-area mean (which differs by up to 1e-2 on these stripes).
    let s = tilted([0.0, -2.0, 1.2], [0.0, 0.0, 0.0], 1, 0);
    let want = scanline_box_filter(&s, stripe);
    let got = shown(&s, &stripes(&s));
    let (d, at) = worst(&got, &want);
    assert!(d < 2e-5, "pixel {at}: {}, want {}", got[at], want[at]);
}

#[test]
fn a_grazing_view_is_clipped_at_the_surface_edge_and_keeps_the_box_filter() {
    // Seen 84 degrees off the normal, the quad's far edge (y = 1) runs through a pixel row;
    // beyond it is nothing. A sample on the quad reads the exact integral over its cell's
    // part on the quad and its own texel for the rest, so over the sample positions the
    // pixel's expectation is the box filter of the stripes cut at the edge. The mean of 24
    // seeds at 16 spp must match it within 4 standard errors of that mean (from the seeds'
    // own spread) + 1e-4: a false failure about 1 in 10^4 per pixel checked.
    let (eye, look) = ([0.0, -3.0, 0.32], [0.0, 1.0, 0.0015]);
    let want = scanline_box_filter(&tilted(eye, look, 16, 0), stripe);
    let on_quad = |b: i64| (0..500).contains(&b) as i64 as f64;
    let coverage = scanline_box_filter(&tilted(eye, look, 16, 0), on_quad);
    let seeds = 24;
    let mut runs = Vec::new();
    for seed in 0..seeds {
        let s = tilted(eye, look, 16, seed);
        runs.push(shown(&s, &stripes(&s)));
    }
    let mut straddling = 0;
    for p in 0..32 * 32 {
        let mean = runs.iter().map(|r| r[p]).sum::<f64>() / seeds as f64;
        let var = runs.iter().map(|r| (r[p] - mean).powi(2)).sum::<f64>() / (seeds - 1) as f64;
        let err = (var / seeds as f64).sqrt();
        assert!(
            (mean - want[p]).abs() < 4.0 * err + 1e-4,
            "pixel {p}: mean {mean} +- {err}, box filter {}",
            want[p]
        );
        // a pixel the edge crosses: partly dark, partly lit
        straddling += (coverage[p] > 0.02 && coverage[p] < 0.98) as usize;
    }
    assert!(
        straddling >= 8,
        "only {straddling} pixels straddle the edge"
    );
}

#[test]
fn curved_receivers_are_box_filtered_to_first_order() {
    // A white sphere (r = 0.5 m, cube-map texels of about 3 mm) head-on under 27 mm pixels, at
    // 1 spp. Its footprints use the tangent plane's first-order chart. A uniform field must
    // come back exactly (the pieces and stand-ins weigh 1 in all, across cube-face edges
    // and at the silhouette). A field varying texel by texel must be close to the pixels'
    // box filter, computed by 128^2 stratified camera rays per pixel through the scene's own
    // intersection and lookup: within a fifth of the error a point lookup would leave (the
    // texel values' spread within each pixel). The brute force's own error (~0.01) and the
    // tangent plane's (footprint^2 / 2r, under a tenth of a texel here) are below that.
    let text = r#"
[render]
width = 32
height = 32
spp = 1
[lightmap]
texel_size = 0.003
[camera]
position = [0.0, 0.0, 3.0]
look_at = [0.0, 0.0, 0.0]
fov = 20.0
[materials.white]
type = "diffuse"
albedo = [1.0, 1.0, 1.0]
[[shapes]]
type = "sphere"
material = "white"
center = [0.0, 0.0, 0.0]
radius = 0.5
"#;
    let s = scene(text);
    let n = s.layout.areas.len();
    let uniform = shown(
        &s,
        &Irradiance::new(s.layout.clone(), vec![Vec3A::splat(2.0); n]),
    );
    let sphere_pixels: Vec<usize> = (0..32 * 32).filter(|&p| uniform[p] > 0.0).collect();
    assert!(sphere_pixels.len() > 300);
    for &p in &sphere_pixels {
        // silhouette pixels are partly background (0): only full ones show 2 exactly
        assert!(uniform[p] < 2.0 + 1e-5, "pixel {p}: {}", uniform[p]);
    }
    let value = |t: usize| 1.0 + ((t * 7) % 3) as f32;
    let field: Vec<Vec3A> = (0..n).map(|t| Vec3A::splat(value(t))).collect();
    let got = shown(&s, &Irradiance::new(s.layout.clone(), field));
    let k = 128;
    let (mut err2, mut spread2, mut count) = (0.0, 0.0, 0);
    for &p in &sphere_pixels {
        let (i, j) = ((p % 32) as f32, (p / 32) as f32);
        let (mut sum, mut sum2, mut all_hit) = (0.0, 0.0, true);
        for a in 0..k {
            for b in 0..k {
                let (x, y) = (
                    i + (a as f32 + 0.5) / k as f32,
                    j + (b as f32 + 0.5) / k as f32,
                );
                let ray = s.camera.ray(x, y, 32, 32);
                let Some(hit) = s.accel.arrive(&ray, 0.0) else {
                    all_hit = false;
                    continue;
                };
                let shape = s.accel.shape(&hit.sh);
                let (patch, u, v) = s
                    .layout
                    .coords(shape, &hit.sh.info, hit.sh.local_p, hit.front)
                    .expect("the sphere has patches");
                let e = value(s.layout.texel(patch, 0, u, v)) as f64;
                (sum, sum2) = (sum + e, sum2 + e * e);
            }
        }
        if !all_hit {
            continue; // the silhouette: the chart has no answer for the background part
        }
        let m = (k * k) as f64;
        let (mean, var) = (sum / m, sum2 / m - (sum / m).powi(2));
        err2 += (got[p] - mean).powi(2);
        spread2 += var;
        count += 1;
    }
    let (rms, point) = (
        (err2 / count as f64).sqrt(),
        (spread2 / count as f64).sqrt(),
    );
    assert!(count > 300, "{count} pixels inside the silhouette");
    assert!(
        rms < 0.2 * point,
        "footprint rms {rms} against the box filter; a point lookup's {point}"
    );
}

/// A camera at z = 3 looking down -z at 32 x 32 pixels with `fov`, `extra` shapes and
/// materials, and a white 4 mm-texel quad from `origin` along `edge_u`, `edge_v`; the
/// eye pass cuts branches below weight 0.05 (no Fresnel reflections, only the main chain).
fn chain_scene(
    fov: f32,
    extra: &str,
    origin: [f32; 3],
    edge_u: [f32; 3],
    edge_v: [f32; 3],
) -> Scene {
    scene(&format!(
        r#"
[render]
width = 32
height = 32
spp = 1
threshold = 0.05
[lightmap]
texel_size = 0.004
[camera]
position = [0.0, 0.0, 3.0]
look_at = [0.0, 0.0, 0.0]
fov = {fov}
[materials.white]
type = "diffuse"
albedo = [1.0, 1.0, 1.0]
[[shapes]]
type = "quad"
material = "white"
origin = {origin:?}
edge_u = {edge_u:?}
edge_v = {edge_v:?}
{extra}"#
    ))
}

/// Per pixel in `pixels`: the brute-force box filter of `value(texel)` over the pixel, by
/// 64^2 stratified camera rays followed through mirrors and refractions (`optics`) to the
/// diffuse quad, and the spread of the values under the pixel (a point lookup's rms error).
fn chain_box_filter(s: &Scene, pixels: &[usize], value: impl Fn(usize) -> f64) -> Vec<(f64, f64)> {
    use arvo::optics::{reflect, refract};
    use arvo::scene::Material;
    let k = 64;
    pixels
        .iter()
        .map(|&p| {
            let (i, j) = ((p % 32) as f32, (p / 32) as f32);
            let (mut sum, mut sum2) = (0.0, 0.0);
            for a in 0..k {
                for b in 0..k {
                    let (x, y) = (
                        i + (a as f32 + 0.5) / k as f32,
                        j + (b as f32 + 0.5) / k as f32,
                    );
                    let mut ray = s.camera.ray(x, y, 32, 32);
                    let e = loop {
                        let hit = s
                            .accel
                            .arrive(&ray, 0.0)
                            .expect("every ray reaches the quad");
                        let (p, n) = (hit.sh.p, hit.ns);
                        let d = match s.materials[hit.sh.info.material as usize] {
                            Material::Mirror { .. } => reflect(ray.direction, n),
                            Material::Dielectric { ior, .. } => {
                                let eta = if hit.front { ior } else { 1.0 / ior };
                                refract(ray.direction, n, eta).expect("no total reflection")
                            }
                            _ => {
                                let shape = s.accel.shape(&hit.sh);
                                let (patch, u, v) =
                                    s.layout.coords(shape, &hit.sh.info, p, hit.front).unwrap();
                                break value(s.layout.texel(patch, 0, u, v));
                            }
                        };
                        let side = if d.dot(hit.ng) > 0.0 { hit.ng } else { -hit.ng };
                        ray = obvhs::ray::Ray::new(p + 1e-4 * side, d, 0.0, f32::INFINITY);
                    };
                    (sum, sum2) = (sum + e, sum2 + e * e);
                }
            }
            let m = (k * k) as f64;
            (sum / m, (sum2 / m - (sum / m).powi(2)).max(0.0).sqrt())
        })
        .collect()
}

#[test]
fn diffuse_seen_in_a_mirror_or_through_glass_is_box_filtered_to_first_order() {
    // At 1 spp, the lightmap term of a pixel seen after a mirror (tilted 30 degrees, flat:
    // the differentials are exact to first order in the pixel) or through a glass ball
    // (curved: the ball's normal turns across the footprint) must be close to the brute-force
    // box filter of the texels, normalised by what a uniform field shows (the chain's
    // reflectance and Fresnel factors), measured against the error a point lookup would
    // leave (the texel values' spread under each pixel, 0.82): the mirror within 2 % of it
    // (0.5 % measured: the perspective change across a pixel, and the brute force's own
    // noise), the ball within 10 % (3.5 %: its curvature across the footprint). On the ball
    // only pixels within half its radius of its centre count, where first order holds.
    let mirror = chain_scene(
        15.0,
        r#"
[materials.mirror]
type = "mirror"
reflectance = [1.0, 1.0, 1.0]
[[shapes]]
type = "quad"
material = "mirror"
origin = [-0.6928, -0.8, 0.4]
edge_u = [1.3856, 0.0, -0.8]
edge_v = [0.0, 1.6, 0.0]
"#,
        [2.0, -1.5, -1.0],
        [0.0, 0.0, 4.0],
        [0.0, 3.0, 0.0],
    );
    let ball = chain_scene(
        25.0,
        r#"
[materials.glass]
type = "dielectric"
ior = 1.5
[[shapes]]
type = "sphere"
material = "glass"
center = [0.0, 0.0, 0.0]
radius = 0.5
"#,
        [-1.5, -1.5, -1.5],
        [3.0, 0.0, 0.0],
        [0.0, 3.0, 0.0],
    );
    let central = |p: usize| {
        let (x, y) = ((p % 32) as f64 - 15.5, (p / 32) as f64 - 15.5);
        // the ball's radius on the film: asin(0.5 / 3) over the half field of view, x 16
        let r = (0.5f64 / 3.0).asin() / 12.5f64.to_radians() * 16.0;
        (x * x + y * y).sqrt() < 0.5 * r
    };
    for (what, s, keep, bar) in [
        (
            "mirror",
            mirror,
            &(|_| true) as &dyn Fn(usize) -> bool,
            0.02,
        ),
        ("glass ball", ball, &central, 0.1),
    ] {
        let n = s.layout.areas.len();
        let value = |t: usize| 1.0 + ((t * 7) % 3) as f64;
        let weight = shown(&s, &Irradiance::new(s.layout.clone(), vec![Vec3A::ONE; n]));
        let field = (0..n).map(|t| Vec3A::splat(value(t) as f32)).collect();
        let got = shown(&s, &Irradiance::new(s.layout.clone(), field));
        let pixels: Vec<usize> = (0..32 * 32).filter(|&p| keep(p)).collect();
        assert!(
            pixels.iter().all(|&p| weight[p] > 0.5),
            "{what}: every pixel sees the quad"
        );
        let truth = chain_box_filter(&s, &pixels, value);
        let (mut err2, mut spread2) = (0.0, 0.0);
        for (&p, (mean, spread)) in pixels.iter().zip(&truth) {
            err2 += (got[p] / weight[p] - mean).powi(2);
            spread2 += spread * spread;
        }
        let (rms, point) = (
            (err2 / pixels.len() as f64).sqrt(),
            (spread2 / pixels.len() as f64).sqrt(),
        );
        assert!(pixels.len() > 80, "{what}: {} pixels", pixels.len());
        assert!(
            rms < bar * point,
            "{what}: footprint rms {rms} against the box filter; a point lookup's {point}"
        );
    }
}
