//! Spot lights against their known answer in every integrator that sees them: full intensity
//! inside `beam_width`, falling linearly in angle to zero at `cutoff_angle`
//! (`docs/DESIGN.md`), so E = I f(theta) cos / r^2 on the floor below. Direct light is checked
//! point by point (exact), the light pass texel by texel (photon noise), the light tracer
//! pixel by pixel (photon noise).

mod common;

use common::scene;
use glam::Vec3A;

/// A spot 2 m above the floor quad [-1, 1]^2 pointing straight down (beam 10, cutoff 20
/// degrees) with `middle` (shapes) between them, 0.1 m texels.
fn spot_scene(middle: &str) -> String {
    common::floor_scene(0.1, middle, 2.0).replace(
        "[[lights]]\ntype = \"point\"\nposition = [0.0, 2, 0.0]\nintensity = [3.0, 3.0, 3.0]",
        "[[lights]]\ntype = \"spot\"\nposition = [0.0, 2.0, 0.0]\nlook_at = [0.0, 0.0, 0.0]\nintensity = [3.0, 3.0, 3.0]\nbeam_width = 10.0\ncutoff_angle = 20.0",
    )
}

/// The analytic irradiance at floor point (x, z): I f(theta) h / r^3.
fn want(x: f32, z: f32) -> f32 {
    let rho = (x * x + z * z).sqrt();
    let theta = rho.atan2(2.0).to_degrees();
    let f = ((20.0 - theta) / 10.0).clamp(0.0, 1.0);
    3.0 * f * 2.0 / (rho * rho + 4.0).powf(1.5)
}

#[test]
fn direct_light_from_a_spot_falls_off_linearly_in_angle() {
    let s = scene(&spot_scene(""));
    assert!(matches!(s.lights[0], arvo::scene::Light::Spot { .. }));
    // exact but for f32 rounding: 1e-4 relative, and 1e-6 absolute where it is dark
    for k in 0..=200 {
        let x = 0.9 * k as f32 / 200.0;
        let p = Vec3A::new(x, 0.0, 0.3 * x);
        let e =
            arvo::direct_light::irradiance(&s, p, (Vec3A::Y, Vec3A::Y), 0.0, 1, |_, _| (0.5, 0.5))
                .x;
        let w = want(p.x, p.z);
        assert!((e - w).abs() <= 1e-4 * w + 1e-6, "at {p}: {e} vs {w}");
    }
}

#[test]
fn the_light_pass_carries_a_spots_falloff_through_glass() {
    // an index-1.0 ball passes the light unchanged: the lightmap must hold I f cos / r^2
    let s = common::photon_scene(&spot_scene(common::BALL));
    let (lighting, _) = common::shoot(&s, 1 << 21, 3, (0, 1));
    let e = lighting.lightmap.irradiance(&s.layout.areas);
    let p = &s.layout.patches[0];
    let arvo::lightmap::Mapping::Grid { w, h } = p.mapping else {
        panic!("a grid")
    };
    let (dx, dz) = (2.0 / w as f32, 2.0 / h as f32);
    // texels wholly inside 0.98 of the cutoff circle (2 tan 20 = 0.728 m): each within 5 sigma
    // of its photon noise; the mean squared z-score near 1
    let (mut n, mut z2) = (0, 0.0);
    for j in 0..h as usize {
        for i in 0..w as usize {
            let (x0, z1) = (-1.0 + i as f32 * dx, 1.0 - j as f32 * dz);
            let far = [(x0, z1), (x0 + dx, z1), (x0, z1 - dz), (x0 + dx, z1 - dz)]
                .iter()
                .any(|&(x, z)| (x * x + z * z).sqrt() > 0.98 * 0.728);
            if far {
                continue;
            }
            let k = 16;
            let mean = (0..k * k)
                .map(|q| {
                    let x = x0 + dx * ((q % k) as f32 + 0.5) / k as f32;
                    let z = z1 - dz * ((q / k) as f32 + 0.5) / k as f32;
                    want(x, z)
                })
                .sum::<f32>()
                / (k * k) as f32;
            let t = p.first + j * w as usize + i;
            let count = lighting.lightmap.counts[t] as f32;
            let z = (e[t].x - mean) / (mean / count.sqrt());
            assert!(
                z.abs() < 5.0,
                "texel ({i}, {j}): {} vs {mean} ({z:.1} sigma)",
                e[t].x
            );
            z2 += z * z;
            n += 1;
        }
    }
    assert!(n > 100, "{n} texels");
    let chi = z2 / n as f32;
    assert!(
        (0.7..1.4).contains(&chi),
        "mean squared z-score {chi} over {n} texels"
    );
}

#[test]
fn the_light_tracer_sees_a_spots_falloff() {
    // Looking straight down at the floor, each pixel's radiance is albedo / pi x E at its hit
    // point (the box filter of a function close to linear across the 9 cm pixel). The spot's
    // 1.1 W fall on about 240 of the 576 pixels: 8M photons give some 30k splats a pixel,
    // 0.6 % relative noise, so 5 % per pixel is over 8 sigma and 1 % on the mean over 3.
    let text = spot_scene("")
        .replace("position = [0.0, 1.0, 5.0]", "position = [0.0, 3.0, 0.001]")
        .replace("fov = 40.0", "fov = 40.0\nup = [0.0, 0.0, -1.0]");
    let mut s = scene(&text);
    (s.settings.width, s.settings.height) = (24, 24);
    let img = arvo::reference::light_trace(&s, 8_000_000, 9, u32::MAX, &|| {});
    let (mut n, mut got, mut wanted) = (0, 0.0f64, 0.0f64);
    for j in 0..24 {
        for i in 0..24 {
            let ray = s.camera.ray(i as f32 + 0.5, j as f32 + 0.5, 24, 24);
            let p = ray.origin + ray.direction * (-ray.origin.y / ray.direction.y);
            let theta = (p.x * p.x + p.z * p.z).sqrt().atan2(2.0).to_degrees();
            // clear of the kinks at 10 and 20 degrees, of the dark outside and the quad's edge
            if p.x.abs() > 0.95 || p.z.abs() > 0.95 || theta > 18.5 || (theta - 10.0).abs() < 1.5 {
                continue;
            }
            let radiance = 0.5 / std::f32::consts::PI * want(p.x, p.z);
            let v = img.at(i, j).x;
            assert!(
                (v / radiance - 1.0).abs() < 0.05,
                "pixel ({i}, {j}) at {theta:.1} deg: {v} vs {radiance}"
            );
            (got, wanted, n) = (got + v as f64, wanted + radiance as f64, n + 1);
        }
    }
    assert!(n > 60, "{n} pixels");
    assert!(
        (got / wanted - 1.0).abs() < 0.01,
        "mean ratio {}",
        got / wanted
    );
}
