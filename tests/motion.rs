//! Motion blur: a moving strip covers each pixel for the fraction of the shutter geometry
//! says, and a zero-length shutter gives the static image exactly.

mod common;

use common::{render, scene};

/// A white strip (x in [-w/2, w/2], 1 m tall, facing the camera at z = 0) moving by `dx` over
/// the shutter, in front of a black void, lit head-on by a directional light of 1 W/m^2.
fn strip(width: f32, dx: f32, shutter: f32) -> String {
    format!(
        r#"
[render]
width = 64
height = 16
spp = 1024
[camera]
position = [0.0, 0.0, 4.0]
look_at = [0.0, 0.0, 0.0]
fov = 40.0
shutter = [0.0, {shutter}]
[materials.white]
type = "diffuse"
albedo = [1.0, 1.0, 1.0]
[[shapes]]
type = "quad"
material = "white"
origin = [{x0}, -0.5, 0.0]
edge_u = [{width}, 0.0, 0.0]
edge_v = [0.0, 1.0, 0.0]
motion = {{ translate = [{dx}, 0.0, 0.0] }}
[[lights]]
type = "directional"
direction = [0.0, 0.0, -1.0]
irradiance = [1.0, 1.0, 1.0]
"#,
        x0 = -width / 2.0
    )
}

#[test]
fn a_moving_strip_covers_each_pixel_for_its_share_of_the_shutter() {
    // width 0.2 m moving 0.8 m to the right: points between x = 0.1 and x = 0.7 see it for
    // 0.2 / 0.8 of the shutter; the strip's radiance is albedo / pi x E = 1 / pi
    let img = render(&scene(&strip(0.2, 0.8, 1.0)));
    let cam = 2.0 * 4.0 * 20f32.to_radians().tan(); // metres across the film at z = 0
    let column = |x: f32| ((x / cam + 0.5) * 64.0) as u32;
    let want = 0.25 / std::f32::consts::PI;
    for x in [0.15f32, 0.3, 0.45, 0.6] {
        let got = img.at(column(x), 8).x;
        // 32 x 32 strata: the two strata the strip enters and leaves in leave ~2 % noise
        assert!((got - want).abs() < 0.06 * want, "x = {x}: {got} vs {want}");
    }
    // the strip is never at x = -0.3 or x = 1.0
    assert_eq!(img.at(column(-0.3), 8).x, 0.0);
    assert_eq!(img.at(column(1.0), 8).x, 0.0);
}

#[test]
fn a_zero_length_shutter_gives_the_static_image() {
    let moving_closed = scene(&strip(0.2, 0.8, 0.0));
    assert!(!moving_closed.motion_blur);
    let still =
        scene(&strip(0.2, 0.8, 0.0).replace("motion = { translate = [0.8, 0.0, 0.0] }\n", ""));
    assert_eq!(render(&moving_closed), render(&still));
    // and the two-pass lightmap of a static scene does not change either
    let (a, _) = common::shoot(&moving_closed, 10_000, 1, (0, 1));
    let (b, _) = common::shoot(&still, 10_000, 1, (0, 1));
    assert_eq!(a.lightmap.quanta, b.lightmap.quanta);
}

#[test]
fn moving_glass_smears_its_caustic_over_the_shutter() {
    let path = std::path::Path::new(env!("CARGO_MANIFEST_DIR")).join("scenes/motion_ball.toml");
    let s = arvo::scene::load(&path).unwrap();
    assert!(s.motion_blur);
    let (lighting, ledger) = common::shoot(&s, 400_000, 2, (0, 1));
    let lm = lighting.lightmap;
    assert_eq!(ledger.totals().0, ledger.totals().1);
    // the floor texels the caustic reaches span the ball's 1.2 m of travel, not its 0.8 m width
    let floor = &s.layout.patches[0];
    let arvo::lightmap::Mapping::Grid { w, h } = floor.mapping else {
        panic!()
    };
    let e = lm.irradiance(&s.layout.areas);
    let peak = e[floor.first..floor.first + (w * h) as usize]
        .iter()
        .map(|v| v.x)
        .fold(0.0, f32::max);
    let lit: Vec<u32> = (0..w * h)
        .filter(|&t| e[floor.first + t as usize].x > 0.3 * peak)
        .map(|t| t % w)
        .collect();
    let span = (lit.iter().max().unwrap() - lit.iter().min().unwrap()) as f32 * 8.0 / w as f32;
    assert!(span > 1.0, "the bright caustic spans {span} m");
}

#[test]
fn half_turns_and_more_over_the_shutter_are_refused() {
    let text = strip(0.2, 0.8, 1.0).replace(
        "motion = { translate = [0.8, 0.0, 0.0] }",
        "motion = { rotate = [0.0, 200.0, 0.0] }",
    );
    let err = arvo::scene::parse(&text, std::path::Path::new("spin.toml"))
        .err()
        .expect("refused")
        .to_string();
    assert!(
        err.contains("shapes[0].motion.rotate: expected less than 180 degrees"),
        "{err}"
    );
}

#[test]
fn shadow_rays_and_camera_rays_see_moving_shapes_alike() {
    // Any-hit (shadow rays) and closest-hit queries of the same ray at the same shutter time
    // must agree on whether something lies within its length, moving shapes included: rays
    // from floor points toward the light, through the rolling ball's swept bounds.
    let s = arvo::scene::load(std::path::Path::new(concat!(
        env!("CARGO_MANIFEST_DIR"),
        "/scenes/motion_ball.toml"
    )))
    .unwrap();
    let light = glam::Vec3A::new(-0.8, 2.8, 1.0);
    let (mut blocked, mut disagree) = (0, 0);
    for i in 0..200 {
        for j in 0..20 {
            let p = glam::Vec3A::new(
                -1.5 + 3.0 * i as f32 / 200.0,
                1e-3,
                -1.0 + 2.0 * j as f32 / 20.0,
            );
            let time = ((i * 7 + j * 13) % 17) as f32 / 16.0;
            let to = light - p;
            let dist = to.length();
            let ray = obvhs::ray::Ray::new(p, to / dist, 0.0, dist);
            let any = s.accel.occluded(&ray, time);
            let near = s.accel.arrive(&ray, time).is_some_and(|a| a.t < dist);
            blocked += near as usize;
            disagree += (any != near) as usize;
        }
    }
    assert!(blocked > 50, "only {blocked} rays blocked");
    assert_eq!(
        disagree, 0,
        "{disagree} of 4000 rays: any-hit and closest-hit disagree ({blocked} blocked)"
    );
}
