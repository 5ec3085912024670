//! Known-answer tests of the eye pass: irradiance, Fresnel, absorption, mirrors, grazing rays.

mod common;

use arvo::optics::{fresnel_dielectric, refract};
use common::{render, scene};
use glam::Vec3A;
use std::f32::consts::PI;

const QUAD_UNDER_POINT_LIGHT: &str = r#"
[render]
width = 32
height = 32
spp = 64
[camera]
position = [0.0, 0.0, 3.0]
look_at = [0.0, 0.0, 0.0]
fov = 10.0
[materials.white]
type = "diffuse"
albedo = [0.7, 0.5, 0.3]
[[shapes]]
type = "quad"
material = "white"
origin = [-2.0, -2.0, 0.0]
edge_u = [4.0, 0.0, 0.0]
edge_v = [0.0, 4.0, 0.0]
[[lights]]
type = "point"
position = [0.5, 0.3, 2.0]
intensity = [10.0, 20.0, 5.0]
"#;

#[test]
fn diffuse_quad_under_point_light_matches_albedo_over_pi_times_i_cos_over_r2() {
    let s = scene(QUAD_UNDER_POINT_LIGHT);
    let img = render(&s);
    let (albedo, intensity, light) = (
        Vec3A::new(0.7, 0.5, 0.3),
        Vec3A::new(10.0, 20.0, 5.0),
        Vec3A::new(0.5, 0.3, 2.0),
    );
    for (i, j) in [(16, 16), (0, 0), (31, 5), (7, 29), (20, 11)] {
        // the analytic radiance at the pixel centre's hit point on the z = 0 quad
        let ray = s.camera.ray(i as f32 + 0.5, j as f32 + 0.5, 32, 32);
        let p = ray.origin + ray.direction * (-ray.origin.z / ray.direction.z);
        let to_light = light - p;
        let cos = to_light.z / to_light.length();
        let want = albedo / PI * intensity * cos / to_light.length_squared();
        let got = img.at(i, j);
        let rel = ((got - want) / want).abs().max_element();
        assert!(
            rel < 1e-3,
            "pixel ({i}, {j}): got {got}, want {want}, relative error {rel}"
        );
    }
}

#[test]
fn directional_and_sphere_lights_give_their_analytic_irradiance() {
    // A quad seen head-on; a directional light at 60 degrees and a sphere light on the normal.
    let text = QUAD_UNDER_POINT_LIGHT.replace(
        "[[lights]]\ntype = \"point\"\nposition = [0.5, 0.3, 2.0]\nintensity = [10.0, 20.0, 5.0]",
        "[[lights]]\ntype = \"directional\"\ndirection = [0.0, -0.8660254, -0.5]\nirradiance = [2.0, 2.0, 2.0]\n\
         [[lights]]\ntype = \"sphere\"\ncenter = [0.0, 0.0, 40.0]\nradius = 1.0\nradiance = [100.0, 100.0, 100.0]",
    );
    let s = scene(&text.replace("spp = 64", "spp = 256"));
    let img = render(&s);
    // E_dir = 2 cos(60) = 1; E_sphere = pi L sin^2(theta_max) = pi * 100 / 1600 at the centre
    let e = 1.0 + PI * 100.0 / 1600.0;
    let want = 0.7 / PI * e;
    let got = img.at(16, 16).x;
    assert!(((got - want) / want).abs() < 1e-2, "got {got}, want {want}");
}

#[test]
fn normal_incidence_fresnel_is_the_square_of_n_minus_1_over_n_plus_1() {
    for n in [1.2f32, 1.33, 1.5, 1.9, 2.42] {
        let want = ((n - 1.0) / (n + 1.0)).powi(2);
        assert!((fresnel_dielectric(1.0, n) - want).abs() < 1e-6, "n = {n}");
        assert!(
            (fresnel_dielectric(1.0, 1.0 / n) - want).abs() < 1e-6,
            "inside, n = {n}"
        );
    }
}

#[test]
fn total_internal_reflection_beyond_the_critical_angle() {
    let n = 1.5f32;
    let critical = (1.0 / n).asin();
    for (theta, tir) in [
        (critical - 1e-3, false),
        (critical + 1e-3, true),
        (1.2, true),
        (0.3, false),
    ] {
        let d = Vec3A::new(theta.sin(), -theta.cos(), 0.0);
        let f = fresnel_dielectric(theta.cos(), 1.0 / n);
        assert_eq!(
            refract(d, Vec3A::Y, 1.0 / n).is_none(),
            tir,
            "theta {theta}"
        );
        if tir {
            assert_eq!(f, 1.0);
        } else {
            assert!(f < 1.0);
        }
    }
}

#[test]
fn absorbing_slab_transmits_fresnel_and_beer_lambert_with_all_internal_bounces() {
    // Camera -> glass slab (thickness d, absorption s) -> quad light of radiance 1, head-on.
    let (n, d, sigma) = (1.5f32, 0.2f32, 3.0f32);
    let text = format!(
        r#"
[render]
width = 8
height = 8
spp = 1
max_depth = 64
threshold = 0.0
[camera]
position = [0.0, 0.0, 3.0]
look_at = [0.0, 0.0, 0.0]
fov = 2.0
[materials.glass]
type = "dielectric"
ior = {n}
absorption = [{sigma}, 0.0, {sigma}]
[[shapes]]
type = "box"
material = "glass"
center = [0.0, 0.0, 0.0]
size = [4.0, 4.0, {d}]
[[lights]]
type = "quad"
origin = [-5.0, -5.0, -1.0]
edge_u = [10.0, 0.0, 0.0]
edge_v = [0.0, 10.0, 0.0]
radiance = [1.0, 1.0, 1.0]
"#
    );
    let img = render(&scene(&text));
    let f = ((n - 1.0) / (n + 1.0)).powi(2);
    let t = |a: f32| (1.0 - f).powi(2) * a / (1.0 - f * f * a * a);
    let want = Vec3A::new(t((-sigma * d).exp()), t(1.0), t((-sigma * d).exp()));
    let got = img.at(4, 4);
    assert!(
        ((got - want) / want).abs().max_element() < 2e-4,
        "got {got}, want {want}"
    );
}

#[test]
fn a_mirror_shows_the_mirrored_scene_times_its_reflectance() {
    // Scene A: a mirror at z = 0 fills the view; a lit quad behind the camera faces it.
    // Scene B: no mirror; the quad and the light reflected through z = 0.
    let world = |mirror: bool, z: f32| {
        format!(
            r#"
[render]
width = 48
height = 48
spp = 4
[camera]
position = [0.0, 0.0, 4.0]
look_at = [0.0, 0.0, 0.0]
fov = 30.0
[materials.paint]
type = "diffuse"
albedo = [0.9, 0.6, 0.3]
[materials.mirror]
type = "mirror"
reflectance = [0.5, 0.8, 1.0]
[[shapes]]
type = "quad"
material = "paint"
origin = [-2.0, -1.2, {qz}]
edge_u = [4.0, 0.0, 0.0]
edge_v = [0.6, 3.0, 0.0]
[[lights]]
type = "point"
position = [0.5, 0.5, {lz}]
intensity = [3.0, 3.0, 3.0]
{m}
"#,
            qz = 6.0 * z,
            lz = 5.0 * z,
            m = if mirror {
                "[[shapes]]\ntype = \"quad\"\nmaterial = \"mirror\"\norigin = [-3.0, -3.0, 0.0]\nedge_u = [6.0, 0.0, 0.0]\nedge_v = [0.0, 6.0, 0.0]"
            } else {
                ""
            }
        )
    };
    let a = render(&scene(&world(true, 1.0)));
    let b = render(&scene(&world(false, -1.0)));
    let r = Vec3A::new(0.5, 0.8, 1.0);
    let lit = b.pixels.iter().filter(|p| p.max_element() > 0.0).count();
    assert!(
        lit > a.pixels.len() / 4,
        "the mirrored quad should fill part of the view ({lit} pixels)"
    );
    let matching = a
        .pixels
        .iter()
        .zip(&b.pixels)
        .filter(|(pa, pb)| (**pa - r * **pb).abs().max_element() <= 1e-4 * pb.max_element() + 1e-7)
        .count();
    assert!(
        matching as f32 >= 0.99 * a.pixels.len() as f32,
        "{matching} of {} pixels match",
        a.pixels.len()
    );
    let mean = |img: &arvo::image_io::Image, w: Vec3A| {
        img.pixels.iter().map(|p| *p * w).sum::<Vec3A>() / img.pixels.len() as f32
    };
    assert!(
        (mean(&a, Vec3A::ONE) - mean(&b, r)).abs().max_element() < 1e-4 * mean(&b, r).max_element()
    );
}

#[test]
fn rays_grazing_a_plane_give_no_nan_and_the_analytic_radiance() {
    for eye_height in [0.0f32, 1e-6, 1e-3] {
        let text = format!(
            r#"
[render]
width = 40
height = 20
spp = 4
[camera]
position = [0.0, {eye_height}, 0.0]
look_at = [0.0, {eye_height}, -10.0]
fov = 60.0
[materials.grey]
type = "diffuse"
albedo = [0.5, 0.5, 0.5]
[materials.glass]
type = "dielectric"
ior = 1.5
[[shapes]]
type = "plane"
material = "grey"
point = [0.0, 0.0, 0.0]
normal = [0.0, 1.0, 0.0]
[[shapes]]
type = "box"
material = "glass"
center = [0.0, 0.0, -5.0]
size = [1.0, 1.0, 1.0]
[[lights]]
type = "point"
position = [0.0, 2.0, -3.0]
intensity = [5.0, 5.0, 5.0]
"#
        );
        let img = render(&scene(&text));
        assert!(
            img.pixels.iter().all(|p| p.is_finite()),
            "eye height {eye_height}: non-finite pixel"
        );
        if eye_height == 0.0 {
            continue; // the eye in the plane sees it edge-on only: nothing to compare
        }
        // where the plane is seen at 3 degrees or more (hits within 20 eye heights), every
        // pixel is albedo / pi * I cos / r^2 of its centre's hit point: the footprint is then
        // under 1 cm, 3 m from the light, so the box filter differs from the centre value by
        // well under 1e-3 relative (second order); 64 samples leave nothing else to average, and
        // 5e-3 allows for the f32 hit point at grazing incidence
        let mut s = scene(&text.replace("spp = 4", "spp = 64"));
        s.settings.spp = 64;
        let img = render(&s);
        let light = Vec3A::new(0.0, 2.0, -3.0);
        let mut checked = 0;
        for j in 0..20 {
            for i in 0..40 {
                let ray = s.camera.ray(i as f32 + 0.5, j as f32 + 0.5, 40, 20);
                let t = -ray.origin.y / ray.direction.y;
                if !(t > 0.0 && t * ray.direction.length() < 20.0 * eye_height) {
                    continue;
                }
                let p = ray.origin + ray.direction * t;
                let to_light = light - p;
                let want = 0.5 / PI * 5.0 * to_light.y / to_light.length().powi(3);
                let got = img.at(i, j).x;
                assert!(
                    (got / want - 1.0).abs() < 5e-3,
                    "eye height {eye_height}, pixel ({i}, {j}): got {got}, want {want}"
                );
                checked += 1;
            }
        }
        assert!(
            checked > 100,
            "eye height {eye_height}: {checked} pixels checked"
        );
    }
}
