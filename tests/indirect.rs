//! Indirect light (light that bounced between diffuse surfaces): the light pass's second photon
//! population against known answers, and the eye pass reading it.

mod common;

use arvo::light_pass::{LightPassOptions, run_indirect};
use common::scene;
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
        let opts = LightPassOptions {
            photons: 1 << 18,
            seed: 3,
            shard: (0, 1),
        };
        let (lighting, ledger) = run_indirect(&s, &opts, &|| {}).expect("indirect light asked");
        let (inflow, outflow) = ledger.totals();
        assert_eq!(inflow, outflow, "albedo {a}: the ledger balances exactly");
        let lm = &lighting.lightmap;
        let e = lm.irradiance(&lighting.layout.areas);
        let flux: f64 = e
            .iter()
            .zip(&lighting.layout.areas)
            .map(|(e, &area)| e.x as f64 * area as f64)
            .sum();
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
            let want = a as f64 / PI * e.layout().filtered(e.texels(), patch, 0, u, v).x as f64;
            let i = (y * 8 + x) as usize;
            let got = (with.image.pixels[i].x - without.image.pixels[i].x) as f64;
            assert!(
                (got - want).abs() < 0.05 * want,
                "pixel ({x}, {y}): indirect adds {got}, its lookup {want}"
            );
        }
    }
}
