//! Dispersion: the prism's deviation per wavelength follows Snell's law with the material's
//! index, white light stays white through non-dispersive glass, and scenes without dispersion
//! stay RGB.

mod common;

use arvo::scene::Material;
use common::{render, scene};
use glam::Vec3A;
use obvhs::ray::Ray;

#[test]
fn prism_deviation_per_wavelength_follows_snell() {
    let s = arvo::scene::load(
        &std::path::Path::new(env!("CARGO_MANIFEST_DIR")).join("scenes/prism.toml"),
    )
    .unwrap();
    assert!(s.spectral);
    let (ior, cauchy) = s
        .materials
        .iter()
        .find_map(|m| match *m {
            Material::Dielectric { ior, cauchy, .. } => Some((ior, cauchy)),
            _ => None,
        })
        .unwrap();
    // a ray in the prism's cross-section plane (z = 0) onto its left face, traced through the
    // renderer's own geometry and scattering with the Fresnel choice forced to refraction
    // near minimum deviation (about 27 degrees upward onto the left face), so no wavelength
    // is totally reflected at the second face
    let d0 = Vec3A::new(1.0, 0.5, 0.0).normalize();
    let origin = Vec3A::new(-0.15, 1.26, 0.0) - d0 * 0.5;
    for lambda in [450.0f32, 650.0] {
        let n = Material::ior_at(ior, cauchy, Some(lambda));
        let mut ray = Ray::new(origin, d0, 0.0, f32::INFINITY);
        for _ in 0..2 {
            let a = s.accel.arrive(&ray, 0.0).expect("the ray meets the prism");
            let m = &s.materials[a.sh.info.material as usize];
            let b = arvo::scatter::specular(
                m,
                &a,
                ray.direction,
                1.0 - 1e-7,
                Some(lambda),
                arvo::scatter::Transport::Flux,
            )
            .unwrap();
            ray = Ray::new(
                arvo::geometry::offset_origin(a.sh.p, -a.ng),
                b.dir,
                0.0,
                f32::INFINITY,
            );
        }
        // analytic: faces at +-60 degrees (normals (-sin 60, cos 60) and (sin 60, cos 60) in xy)
        let snell = |d: Vec3A, normal: Vec3A, eta: f32| {
            let cos_i = -d.dot(normal);
            let k = 1.0 - (1.0 - cos_i * cos_i) / (eta * eta);
            d / eta + (cos_i / eta - k.sqrt()) * normal
        };
        let (s60, c60) = (60f32.to_radians().sin(), 60f32.to_radians().cos());
        let inside = snell(d0, Vec3A::new(-s60, c60, 0.0), n);
        let out = snell(inside.normalize(), -Vec3A::new(s60, c60, 0.0), 1.0 / n).normalize();
        assert!(
            (ray.direction - out).length() < 1e-4,
            "lambda {lambda}: traced {} vs Snell {out}",
            ray.direction
        );
    }
}

/// A white floor lit by a point light through a non-dispersive glass ball; `extra` may add a
/// dispersive object far away, which makes the whole scene spectral.
fn ball(extra: &str) -> String {
    format!(
        r#"
[render]
width = 48
height = 36
spp = 64
[lightmap]
texel_size = 0.02
photons = 1000000
[camera]
position = [0.0, 2.0, 2.0]
look_at = [0.0, 0.0, 0.0]
fov = 50.0
[materials.floor]
type = "diffuse"
albedo = [0.8, 0.8, 0.8]
[materials.glass]
type = "dielectric"
ior = 1.5
[materials.flint]
type = "dielectric"
ior = 1.62
abbe = 20.0
[[shapes]]
type = "quad"
material = "floor"
origin = [-2.0, 0.0, 2.0]
edge_u = [4.0, 0.0, 0.0]
edge_v = [0.0, 0.0, -4.0]
[[shapes]]
type = "sphere"
material = "glass"
center = [0.0, 0.4, 0.0]
radius = 0.3
[[lights]]
type = "point"
position = [0.3, 2.0, 0.3]
intensity = [4.0, 4.0, 4.0]
{extra}
"#
    )
}

#[test]
fn white_light_through_non_dispersive_glass_stays_white() {
    let far_prism = "[[shapes]]\ntype = \"sphere\"\nmaterial = \"flint\"\ncenter = [30.0, 0.5, -30.0]\nradius = 0.1";
    let spectral = scene(&ball(far_prism));
    assert!(spectral.spectral);
    let (lighting, _) = common::shoot(&spectral, 1_000_000, 1, (0, 1));
    let e = lighting.lightmap.irradiance(&spectral.layout.areas);
    let img = arvo::eye_pass::render(&spectral, Some(&lighting.irradiance()), &|| {});
    let rgb = scene(&ball(""));
    assert!(!rgb.spectral);
    let (lighting2, _) = common::shoot(&rgb, 1_000_000, 1, (0, 1));
    let reference = arvo::eye_pass::render(&rgb, Some(&lighting2.irradiance()), &|| {});
    // no colour fringes: over the image, and over the caustic's texels, channels agree
    let mean = img.pixels.iter().sum::<Vec3A>() / img.pixels.len() as f32;
    assert!(
        (mean.x - mean.z).abs() < 0.02 * mean.y && (mean.x - mean.y).abs() < 0.02 * mean.y,
        "mean colour {mean}"
    );
    let caustic: Vec3A = e
        .iter()
        .zip(&spectral.layout.areas)
        .map(|(v, &a)| *v * a)
        .sum();
    assert!(
        (caustic.x - caustic.z).abs() < 0.02 * caustic.y,
        "caustic flux {caustic}"
    );
    // and the spectral image is the RGB one, within its colour noise
    let m = arvo::metrics::compare(&img, &reference, None);
    assert!((m.mean_ratio - 1.0).abs() < 0.01, "{m:?}");
}

#[test]
fn a_scene_without_dispersive_shapes_stays_on_the_rgb_path() {
    // the flint material is defined but no shape uses it: no wavelengths, and the image is
    // bit for bit the one of the scene without that material
    let s = scene(&ball(""));
    assert!(!s.spectral);
    let without = scene(&ball("").replace(
        "[materials.flint]\ntype = \"dielectric\"\nior = 1.62\nabbe = 20.0\n",
        "",
    ));
    assert_eq!(without.materials.len() + 1, s.materials.len());
    assert_eq!(render(&s), render(&without));
}
