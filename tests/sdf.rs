//! Distance fields: sphere tracing against analytic answers, CSG identities, termination on
//! parallel and grazing rays, no stepping through thin warped walls, caustics like the
//! analytic shape's.

mod common;

use arvo::geometry::{SdfNode, SdfTree, Shape, Sphere};
use common::{render, scene};
use glam::Vec3A;
use obvhs::ray::Ray;
use rand::{RngExt, SeedableRng, rngs::SmallRng};

fn rays(n: usize, seed: u64) -> Vec<Ray> {
    let mut rng = SmallRng::seed_from_u64(seed);
    (0..n)
        .map(|_| {
            let o = Vec3A::new(
                rng.random_range(-2.0..2.0),
                rng.random_range(-2.0..2.0),
                3.0,
            );
            let target = Vec3A::new(
                rng.random_range(-1.2..1.2),
                rng.random_range(-1.2..1.2),
                rng.random_range(-0.5..0.5),
            );
            Ray::new(o, (target - o).normalize(), 0.0, f32::INFINITY)
        })
        .collect()
}

#[test]
fn sdf_sphere_hits_where_the_analytic_sphere_does() {
    let sdf = SdfTree::new(vec![SdfNode::Sphere { radius: 0.8 }], 0);
    let exact = Shape::Sphere(Sphere {
        center: Vec3A::ZERO,
        radius: 0.8,
    });
    let shear = arvo::geometry::RayShear::new(&rays(1, 0)[0]);
    let mut hits = 0;
    for r in rays(20_000, 1) {
        let (a, b) = (sdf.intersect(&r), exact.intersect(&r, &shear));
        assert_eq!(
            a.is_finite(),
            b.is_finite(),
            "one hits, the other misses: {a} vs {b}"
        );
        if b.is_finite() {
            hits += 1;
            assert!((a - b).abs() <= 1e-4 * b, "{a} vs {b}");
            // from inside (refraction), the exit point too
            let inside = Ray::new(
                r.origin + r.direction * (b + 1e-3),
                r.direction,
                0.0,
                f32::INFINITY,
            );
            let (ai, bi) = (sdf.intersect(&inside), exact.intersect(&inside, &shear));
            assert!((ai - bi).abs() <= 1e-4 * (b + bi), "exit {ai} vs {bi}");
        }
    }
    assert!(hits > 5000);
}

const GLASS_BALL: &str = r#"
[render]
width = 64
height = 48
spp = 16
[lightmap]
texel_size = 0.02
[camera]
position = [0.0, 1.5, 3.0]
look_at = [0.0, 0.4, 0.0]
fov = 40.0
[materials.floor]
type = "diffuse"
albedo = [0.8, 0.8, 0.8]
[materials.glass]
type = "dielectric"
ior = 1.5
[[shapes]]
type = "quad"
material = "floor"
origin = [-2.0, 0.0, 2.0]
edge_u = [4.0, 0.0, 0.0]
edge_v = [0.0, 0.0, -4.0]
[[lights]]
type = "point"
position = [-0.5, 2.5, 0.5]
intensity = [6.0, 6.0, 6.0]
"#;

fn ball(analytic: bool) -> String {
    let shape = if analytic {
        "[[shapes]]\ntype = \"sphere\"\nmaterial = \"glass\"\ncenter = [0.0, 0.5, 0.0]\nradius = 0.5"
    } else {
        "[[shapes]]\ntype = \"sdf\"\nmaterial = \"glass\"\nsdf = { op = \"translate\", offset = [0.0, 0.5, 0.0], child = { op = \"sphere\", radius = 0.5 } }"
    };
    format!("{GLASS_BALL}{shape}\n")
}

#[test]
fn sdf_glass_ball_renders_and_casts_the_analytic_balls_caustic() {
    let (a, b) = (scene(&ball(true)), scene(&ball(false)));
    let m = arvo::metrics::compare(&render(&b), &render(&a), None);
    assert!(
        m.relmse < 1e-3 && (m.mean_ratio - 1.0).abs() < 1e-3,
        "{m:?}"
    );
    let shoot = |s: &arvo::scene::Scene| common::shoot(s, 1_000_000, 3, (0, 1)).0.lightmap;
    let (la, lb) = (shoot(&a), shoot(&b));
    let (ea, eb) = (
        la.irradiance(&a.layout.areas),
        lb.irradiance(&b.layout.areas),
    );
    let flux = |e: &[Vec3A], s: &arvo::scene::Scene| {
        e.iter()
            .zip(&s.layout.areas)
            .map(|(v, &ar)| v.x as f64 * ar as f64)
            .sum::<f64>()
    };
    assert!((flux(&eb, &b) / flux(&ea, &a) - 1.0).abs() < 0.01);
    // texel by texel, within the photon noise: relative L2 difference of the caustic
    let (num, den) = ea.iter().zip(&eb).fold((0.0, 0.0), |(n, d), (x, y)| {
        (n + ((x.x - y.x) as f64).powi(2), d + (x.x as f64).powi(2))
    });
    assert!(
        (num / den).sqrt() < 0.05,
        "lightmaps differ by {:.3} (relative L2)",
        (num / den).sqrt()
    );
}

fn tree(nodes: Vec<SdfNode>) -> SdfTree {
    let root = nodes.len() - 1;
    SdfTree::new(nodes, root)
}

#[test]
fn csg_identities_hold() {
    let s = |r: f32| SdfNode::Sphere { radius: r };
    let a = tree(vec![s(0.7)]);
    let union = tree(vec![s(0.7), s(0.7), SdfNode::Union(0, 1)]);
    let minus = tree(vec![s(0.7), s(0.7), SdfNode::Subtraction(0, 1)]);
    let half = tree(vec![
        s(0.7),
        SdfNode::Plane {
            normal: Vec3A::Y,
            offset: 0.0,
        },
        SdfNode::Intersection(0, 1),
    ]);
    for r in rays(5000, 4) {
        assert_eq!(union.intersect(&r), a.intersect(&r), "A union A is A");
        assert!(minus.intersect(&r).is_infinite(), "A minus A is empty");
        let t = half.intersect(&r);
        if t.is_finite() {
            let p = r.origin + r.direction * t;
            assert!(
                p.y <= 1e-4 && p.length() <= 0.7 + 1e-4,
                "clipped hit at {p}"
            );
        }
        // from above, rays aimed into the lower half of the sphere meet the cut face at y = 0
        let down = Ray::new(
            Vec3A::new(r.origin.x * 0.1, 2.0, r.origin.y * 0.1),
            Vec3A::NEG_Y,
            0.0,
            f32::INFINITY,
        );
        if (down.origin.x.powi(2) + down.origin.z.powi(2)).sqrt() < 0.6 {
            assert!((half.intersect(&down) - 2.0).abs() < 1e-4);
        }
    }
}

#[test]
fn parallel_and_grazing_rays_terminate_without_nan() {
    let plane = tree(vec![SdfNode::Plane {
        normal: Vec3A::Y,
        offset: 0.0,
    }]);
    let parallel = Ray::new(Vec3A::new(0.0, 1e-3, 0.0), Vec3A::X, 0.0, f32::INFINITY);
    let t = plane.intersect(&parallel);
    assert!(!t.is_nan() && t.is_infinite());
    let torus = tree(vec![SdfNode::Torus {
        major: 1.0,
        minor: 0.25,
    }]);
    for k in 0..2000 {
        // rays skimming the top of the tube, just above and just below y = 0.25
        let y = 0.25 + (k as f32 - 1000.0) * 2e-6;
        let r = Ray::new(
            Vec3A::new(-3.0, y, (k % 7) as f32 * 0.1),
            Vec3A::X,
            0.0,
            f32::INFINITY,
        );
        let t = torus.intersect(&r);
        assert!(!t.is_nan());
        if t.is_finite() {
            assert!(torus.eval(r.origin + r.direction * t).abs() < 1e-4);
        }
        // the analytic answer: the ray at height y meets the tube where its outer rim of
        // radius R + a, a = sqrt(r^2 - y^2), crosses the line z = z0, at x = -sqrt((R+a)^2 - z0^2)
        let z0 = r.origin.z as f64;
        let a2 = 0.25f64.powi(2) - (y as f64).powi(2);
        let depth = (0.25 - y as f64).abs();
        if depth < 2e-5 {
            continue; // within the tolerance of the tangent: hit or miss are both right
        }
        let hit = (a2 > 0.0)
            .then(|| (1.0 + a2.sqrt()).powi(2) - z0 * z0)
            .filter(|&q| q > 0.0);
        match hit {
            None => assert!(
                t.is_infinite(),
                "y {y}, z {z0}: hit at {t} where nothing is"
            ),
            Some(q) => {
                let want = 3.0 - q.sqrt();
                // the march stops within 5e-6 of the surface in field value; at grazing incidence
                // the ray meets the surface at a cosine of about a / r, so along the ray that is
                // 5e-6 r / a (allowed 20x, and 1e-5 for f32 positions)
                let tol = 1e-4 * 0.25 / a2.sqrt() + 1e-5;
                assert!(
                    (t as f64 - want).abs() < tol,
                    "y {y}, z {z0}: hit at {t}, analytic {want} (tolerance {tol:.1e})"
                );
            }
        }
    }
}

/// The first sign change of the field along `r` by tiny fixed steps (brute force).
fn brute_first_hit(t: &SdfTree, r: &Ray, end: f32) -> Option<f32> {
    let step = 2e-4;
    let mut prev = t.eval(r.origin);
    let mut s = 0.0;
    while s < end {
        s += step;
        let v = t.eval(r.origin + r.direction * s);
        if (v < 0.0) != (prev < 0.0) {
            return Some(s);
        }
        prev = v;
    }
    None
}

#[test]
fn twisted_and_bent_thin_walls_are_never_stepped_through() {
    // a 1 cm wall, strongly twisted about y and bent along x
    let wall = || {
        vec![SdfNode::Box {
            half: Vec3A::new(0.6, 0.6, 0.005),
        }]
    };
    let mut twisted = wall();
    twisted.push(SdfNode::Twist {
        child: 0,
        rate: 2.5,
    });
    let mut bent = wall();
    bent.push(SdfNode::Bend {
        child: 0,
        rate: 1.2,
    });
    let mut rng = SmallRng::seed_from_u64(5);
    for t in [tree(twisted), tree(bent)] {
        let mut crossings = 0;
        for _ in 0..600 {
            let o = Vec3A::new(
                rng.random_range(-1.0..1.0),
                rng.random_range(-1.0..1.0),
                2.0,
            );
            let target = Vec3A::new(
                rng.random_range(-0.6..0.6),
                rng.random_range(-0.6..0.6),
                rng.random_range(-0.3..0.3),
            );
            let r = Ray::new(o, (target - o).normalize(), 0.0, f32::INFINITY);
            if let Some(first) = brute_first_hit(&t, &r, 4.0) {
                crossings += 1;
                let got = t.intersect(&r);
                assert!(
                    got <= first + 1e-3,
                    "stepped through the wall: traced {got}, first crossing {first}"
                );
                assert!(got >= first - 2e-3, "hit before the wall: {got} vs {first}");
            }
        }
        assert!(crossings > 100);
    }
}

#[test]
fn a_diffuse_distance_field_receives_the_analytic_caustic() {
    // the pass-through case: a sphere of index 1.0 between a point light and a diffuse SDF slab
    let text = r#"
[lightmap]
texel_size = 0.1
[camera]
position = [0.0, 1.0, 5.0]
look_at = [0.0, 0.0, 0.0]
fov = 40.0
[materials.floor]
type = "diffuse"
albedo = [0.5, 0.5, 0.5]
[materials.air_glass]
type = "dielectric"
ior = 1.0
[[shapes]]
type = "sdf"
material = "floor"
sdf = { op = "translate", offset = [0.0, -0.05, 0.0], child = { op = "box", size = [2.0, 0.1, 2.0] } }
[[shapes]]
type = "sphere"
material = "air_glass"
center = [0.0, 1.0, 0.0]
radius = 0.5
[[lights]]
type = "point"
position = [0.0, 2.0, 0.0]
intensity = [3.0, 3.0, 3.0]
"#;
    let s = common::photon_scene(text);
    let lm = common::shoot(&s, 1 << 20, 6, (0, 1)).0.lightmap;
    let e = lm.irradiance(&s.layout.areas);
    // the +y chart (face 2) spans z (u) and x (v) over the (padded) bounds, about [-1, 1]
    let p = &s.layout.patches[2];
    assert!(p.surface.contains("+y chart"), "{}", p.surface);
    let arvo::lightmap::Mapping::Grid { w, h } = p.mapping else {
        panic!()
    };
    let (du, dv) = (2.0 / w as f32, 2.0 / h as f32);
    let want = |x: f32, z: f32| 3.0 * 2.0 / (x * x + z * z + 4.0).powf(1.5);
    let r_max = 2.0 * 30f32.to_radians().tan() * 0.999;
    let (mut n, mut z2) = (0, 0.0);
    for j in 0..h {
        for i in 0..w {
            let (z0, x0) = (-1.0 + i as f32 * du, -1.0 + j as f32 * dv);
            if [(x0, z0), (x0 + dv, z0), (x0, z0 + du), (x0 + dv, z0 + du)]
                .iter()
                .any(|(x, z)| (x * x + z * z).sqrt() >= r_max)
            {
                continue;
            }
            let k = 16;
            let expected = (0..k * k)
                .map(|q| {
                    want(
                        x0 + dv * ((q / k) as f32 + 0.5) / k as f32,
                        z0 + du * ((q % k) as f32 + 0.5) / k as f32,
                    )
                })
                .sum::<f32>()
                / (k * k) as f32;
            let t = p.first + (j * w + i) as usize;
            let sigma = expected / (lm.counts[t] as f32).sqrt();
            let z = (e[t].x - expected) / sigma;
            assert!(z.abs() < 5.0, "texel ({i}, {j}): {} vs {expected}", e[t].x);
            z2 += z * z;
            n += 1;
        }
    }
    assert!(
        n > 200 && (0.7..1.4).contains(&(z2 / n as f32)),
        "{n} texels, mean squared z {}",
        z2 / n as f32
    );
}

#[test]
fn off_centre_repetition_and_strong_warps_are_never_stepped_through() {
    let mut rng = SmallRng::seed_from_u64(9);
    // a capsule reaching a whole period to the side, repeated every 0.3 m along x
    let repeated = tree(vec![
        SdfNode::Capsule {
            a: Vec3A::ZERO,
            b: Vec3A::new(0.3, 0.0, 0.0),
            radius: 0.05,
        },
        SdfNode::Repeat {
            child: 0,
            period: Vec3A::new(0.3, 0.0, 0.0),
            count: Some([3, 0, 0]),
        },
    ]);
    // a bent long bar, and a sphere twisted about a distant axis
    let bent = tree(vec![
        SdfNode::Box {
            half: Vec3A::new(1.0, 0.05, 0.05),
        },
        SdfNode::Bend {
            child: 0,
            rate: 0.5,
        },
    ]);
    let twisted = tree(vec![
        SdfNode::Sphere { radius: 0.2 },
        SdfNode::Transform {
            child: 0,
            inverse: glam::Affine3A::from_translation(glam::Vec3::new(-0.6, 0.0, 0.0)),
            scale: 1.0,
        },
        SdfNode::Twist {
            child: 1,
            rate: 3.0,
        },
    ]);
    for t in [repeated, bent, twisted] {
        let mut crossings = 0;
        for _ in 0..400 {
            let o = Vec3A::new(
                rng.random_range(-1.2..1.2),
                1.5,
                rng.random_range(-0.3..0.3),
            );
            let target = Vec3A::new(
                rng.random_range(-1.2..1.2),
                rng.random_range(-0.6..0.2),
                rng.random_range(-0.1..0.1),
            );
            let r = Ray::new(o, (target - o).normalize(), 0.0, f32::INFINITY);
            if let Some(first) = brute_first_hit(&t, &r, 4.0) {
                crossings += 1;
                let got = t.intersect(&r);
                assert!(
                    got <= first + 1e-3 && got >= first - 2e-3,
                    "traced {got}, first crossing {first}"
                );
            }
        }
        assert!(crossings > 30, "{crossings}");
    }
}

#[test]
fn degenerate_and_huge_fields_stay_well_behaved() {
    // a capsule with a == b is a sphere
    let c = tree(vec![SdfNode::Capsule {
        a: Vec3A::ZERO,
        b: Vec3A::ZERO,
        radius: 0.5,
    }]);
    assert!((c.eval(Vec3A::new(2.0, 0.0, 0.0)) - 1.5).abs() < 1e-6);
    // a union of 5000 spheres evaluates without a deep recursion
    let blobs: Vec<String> = (0..5000).map(|i| format!("{{ op = \"translate\", offset = [{}, 0.0, 0.0], child = {{ op = \"sphere\", radius = 0.01 }} }}", i as f32 * 0.03)).collect();
    let text = format!(
        "{GLASS_BALL}[[shapes]]\ntype = \"sdf\"\nmaterial = \"glass\"\nsdf = {{ op = \"union\", of = [{}] }}\n",
        blobs.join(", ")
    );
    let s = scene(&text);
    // traced on a 256 KiB stack: a left-deep chain of 5000 unions would overflow it
    let hit = std::thread::Builder::new()
        .stack_size(256 << 10)
        .spawn(move || {
            s.accel
                .intersect(
                    &Ray::new(Vec3A::new(30.0, 3.0, 0.0), Vec3A::NEG_Y, 0.0, f32::INFINITY),
                    0.0,
                )
                .map(|h| h.t)
        })
        .unwrap()
        .join()
        .unwrap();
    assert!(hit.is_some_and(|t| (t - 2.99).abs() < 1e-3), "{hit:?}");
}
