//! Adaptive lightmaps of random photons: flux is never lost to refinement, smooth light stays coarse, sharp
//! edges are refined, the memory budget holds, and the leaves' irradiance is unbiased.

mod common;

use arvo::light_pass::{self, LightPassOptions};
use arvo::lightmap::adaptive::{self, Adaptive};
use arvo::lightmap::quadtree::Quadtree;
use arvo::lightmap::{Layout, Lightmap};
use arvo::scene::Scene;
use common::{BALL, floor_scene, photon_scene};
use std::sync::Arc;

/// The light pass with texels `a` (None: fixed): the layout its lightmap is on, the
/// lightmap and the ledger.
fn shoot(
    s: &mut Scene,
    photons: u64,
    seed: u64,
    a: Option<Adaptive>,
) -> (Layout, Lightmap, light_pass::Ledger) {
    s.light.adaptive = a;
    let (lighting, ledger) = common::shoot(s, photons, seed, (0, 1));
    let layout = Arc::try_unwrap(lighting.layout).unwrap_or_else(|l| (*l).clone());
    (layout, lighting.lightmap, ledger)
}

fn default_adaptive() -> Adaptive {
    Adaptive::from_mb(64.0, 1.0)
}

/// Mean of `f` over the rectangle (16 x 16 midpoint rule).
fn rect_mean(r: [f64; 4], f: impl Fn(f64, f64) -> f64) -> f64 {
    let k = 16;
    let mut sum = 0.0;
    for i in 0..k {
        for j in 0..k {
            let u = r[0] + (r[2] - r[0]) * (i as f64 + 0.5) / k as f64;
            let v = r[1] + (r[3] - r[1]) * (j as f64 + 0.5) / k as f64;
            sum += f(u, v);
        }
    }
    sum / (k * k) as f64
}

/// A 0.46 m square mirror 1 m below the light, which is 1 m below the floor quad: the light
/// it reflects up is a 1.38 m square with sharp edges on the floor's back (off the dyadic
/// cell boundaries).
const MIRROR: &str = r#"
[[shapes]]
type = "quad"
material = "mirror"
origin = [-0.23, -2.0, 0.23]
edge_u = [0.46, 0.0, 0.0]
edge_v = [0.0, 0.0, -0.46]
"#;

/// The tree of the patch that holds the most flux, with the patch's first texel.
fn lit_tree<'a>(layout: &'a Layout, lm: &Lightmap) -> (&'a Quadtree, usize) {
    let flux = |p: &arvo::lightmap::Patch| -> u64 {
        lm.quanta[p.first..p.first + p.texels()]
            .iter()
            .map(|q| q[0])
            .sum()
    };
    let p = layout.patches.iter().max_by_key(|p| flux(p)).unwrap();
    (p.tree.as_ref().expect("the lit patch is adaptive"), p.first)
}

#[test]
fn refinement_never_loses_flux() {
    for (middle, y) in [(BALL, 2.0), (MIRROR, -1.0)] {
        let mut s = photon_scene(&floor_scene(0.02, middle, y));
        let (_, fixed, fixed_ledger) = shoot(&mut s, 300_000, 7, None);
        let (layout, adapted, ledger) = shoot(&mut s, 300_000, 7, Some(default_adaptive()));
        assert!(
            layout.texels() != s.layout.texels(),
            "the layout was refined"
        );
        // the same photons, landing in other texels: every quantum is still there
        let total = |lm: &Lightmap| -> [u128; 3] {
            std::array::from_fn(|c| lm.quanta.iter().map(|q| q[c] as u128).sum())
        };
        assert_eq!(total(&fixed), total(&adapted));
        assert!(total(&fixed)[0] > 0);
        assert_eq!(fixed_ledger, ledger);
        assert_eq!(fixed.photons, adapted.photons);
        let count = |lm: &Lightmap| lm.counts.iter().map(|&c| c as u64).sum::<u64>();
        assert_eq!(count(&fixed), count(&adapted));
    }
}

#[test]
fn smooth_light_through_an_index_one_ball_stays_coarse_and_unbiased() {
    let mut s = photon_scene(&floor_scene(0.02, BALL, 2.0));
    let fixed_area = s.layout.areas[0] as f64;
    let want = |u: f64, v: f64| {
        let (x, z) = (-1.0 + 2.0 * u, 1.0 - 2.0 * v);
        3.0 * 2.0 / (x * x + z * z + 4.0).powf(1.5)
    };
    // the photons' cone toward the ball lights a disc of radius 2 tan 30 degrees; its sharp
    // rim is refined to few photons a leaf, so the z-scores are taken inside 0.9 of it
    let r_max = 2.0 * 30f64.to_radians().tan() * 0.9;
    let radius = |r: [f64; 4]| {
        [(r[0], r[1]), (r[2], r[1]), (r[0], r[3]), (r[2], r[3])]
            .iter()
            .map(|&(u, v)| (-1.0 + 2.0 * u).hypot(1.0 - 2.0 * v))
            .fold(0.0, f64::max)
    };
    // one run has only a dozen lit leaves: the z-scores of eight independent runs (each its
    // own pilot and tree) are pooled, so the band on their mean square can be derived
    let (mut n, mut z2, mut area) = (0, 0.0, 0.0);
    for seed in 3..11 {
        let (layout, lm, _) = shoot(&mut s, 1 << 21, seed, Some(default_adaptive()));
        let tree = layout.patches[0]
            .tree
            .as_ref()
            .expect("the floor is adaptive");
        let e = lm.irradiance(&layout.areas);
        let first = layout.patches[0].first;
        for (i, c) in tree.leaf_cells().iter().enumerate() {
            let r = c.rect(tree.w, tree.h);
            if radius(r) >= r_max {
                continue;
            }
            // every lit leaf's irradiance within 5 sigma of the analytic mean over it
            let t = first + i;
            let expected = rect_mean(r, want);
            let sigma = expected / (lm.counts[t] as f64).sqrt();
            let z = (e[t].x as f64 - expected) / sigma;
            assert!(
                z.abs() < 5.0,
                "seed {seed}, leaf {c:?}: E = {} vs {expected} ({z:.1} sigma)",
                e[t].x
            );
            z2 += z * z;
            n += 1;
            area += layout.areas[t] as f64;
        }
    }
    // the mean of n squared z-scores has standard deviation sqrt(2 / n): 3.5 of them either
    // side of 1 (a false failure about once in 2000 runs of other seeds)
    assert!(n >= 60, "only {n} leaves inside the lit disc");
    let chi = z2 / n as f64;
    let band = 3.5 * (2.0 / n as f64).sqrt();
    assert!(
        (chi - 1.0).abs() < band,
        "mean squared z-score {chi} over {n} leaves (1 +- {band:.2})"
    );
    // smooth light: the disc's leaves are far coarser than the fixed texels. Derivation: a
    // cell of side L with N pilot photons under a relative gradient g has children whose
    // counts differ by +-N g L / 16, a spread D = N^2 g^2 L^2 / 64 against its uniform mean
    // 0.75 N and deviation 0.61 N; the split rule needs D above mean + 2 deviations (~2 N),
    // so N g^2 L^2 > 128. Here N = rho L^2 with rho = 2^19 pilot photons over the 4.2 m^2
    // disc (1.25e5 / m^2) and g <= 0.61 / m (E ~ (r^2 + 4)^-1.5, r <= 1.04 m): leaves stay
    // above L = (128 / (rho g^2))^(1/4) = 0.23 m, 130 fixed texels' area, where the
    // gradient alone decides. The 2:1 balance grades them down toward the finely refined
    // rim, which pulls the mean over the disc down (measured: 15 x); 3x fails if
    // the disc were refined to within two levels of the fixed texels.
    let mean = area / n as f64;
    assert!(
        mean > 3.0 * fixed_area,
        "mean leaf inside the disc {mean:.3e} m^2, fixed texel {fixed_area:.3e} m^2 ({n} leaves)"
    );
}

#[test]
fn a_sharp_caustic_edge_is_refined_and_the_flat_inside_is_not() {
    let mut s = photon_scene(&floor_scene(0.05, MIRROR, -1.0));
    let (layout, lm, _) = shoot(&mut s, 1 << 22, 4, Some(default_adaptive()));
    let (tree, _) = lit_tree(&layout, &lm);
    let fixed_side = 0.05;
    // the lit square is |x|, |z| < 0.69 (mirror edge 0.23 m at 1 m from the image light,
    // receiver at 3 m); leaves that straddle its edge against those well inside it
    let (mut edge, mut inside) = (Vec::new(), Vec::new());
    for c in tree.leaf_cells() {
        let r = c.rect(tree.w, tree.h);
        let (x0, x1) = (-1.0 + 2.0 * r[0], -1.0 + 2.0 * r[2]);
        let (z0, z1) = (1.0 - 2.0 * r[3], 1.0 - 2.0 * r[1]);
        let side = x1 - x0;
        let lit = |x: f64, z: f64| x.abs() < 0.69 && z.abs() < 0.69;
        let corners = [lit(x0, z0), lit(x1, z0), lit(x0, z1), lit(x1, z1)];
        if corners.iter().any(|&l| l) && !corners.iter().all(|&l| l) {
            edge.push(side);
        } else if x0.abs().max(x1.abs()).max(z0.abs()).max(z1.abs()) < 0.5 {
            inside.push(side);
        }
    }
    let fine = edge.iter().filter(|&&s| s <= fixed_side / 2.0).count();
    assert!(
        fine * 10 >= edge.len() * 9,
        "of {} leaves that straddle the edge only {fine} are under half a fixed texel ({fixed_side} m)",
        edge.len()
    );
    // the smooth inside stays far coarser. Derivation as in the disc test above: the inside's
    // irradiance falls 10 % over 0.5 m (g <= 0.3 / m) under rho = 2^20 pilot photons over the
    // 1.9 m^2 square (5.5e5 / m^2), so only leaves under (128 / (rho g^2))^(1/4) = 0.23 m
    // would split for the gradient; edge leaves are at most 0.025 m (checked above). The 2:1
    // balance lets sizes double per neighbour from the edge, so leaves 0.19 m or more inside
    // it may be 0.1 to 0.2 m: 4 to 8x the edge's (measured: 6.0 x); 4x fails if
    // the inside were refined like the edge.
    let mean = |v: &[f64]| v.iter().sum::<f64>() / v.len() as f64;
    let (mean_inside, mean_edge) = (mean(&inside), mean(&edge));
    assert!(
        mean_inside > 4.0 * mean_edge,
        "leaves inside the square average {mean_inside} m ({} leaves), on the edge {mean_edge} m",
        inside.len()
    );
}

#[test]
fn the_memory_budget_is_respected() {
    let mut s = photon_scene(&floor_scene(0.02, MIRROR, -1.0));
    let (free, _, _) = shoot(&mut s, 1 << 20, 5, Some(default_adaptive()));
    let unbounded = adaptive::bytes(&free);
    for budget in [unbounded / 2, unbounded / 8] {
        let a = Adaptive {
            budget_bytes: budget,
            noise_target: 1.0,
        };
        let (layout, lm, _) = shoot(&mut s, 1 << 20, 5, Some(a));
        let used = adaptive::bytes(&layout);
        assert!(
            used <= budget,
            "{used} bytes used of a {budget}-byte budget"
        );
        assert!(
            used > budget / 2,
            "{used} bytes of {budget}: the budget should be spent"
        );
        assert_eq!(lm.quanta.len(), layout.texels());
    }
    // a budget below the root cells is refused, with the sizes
    s.light.adaptive = Some(Adaptive {
        budget_bytes: 64,
        noise_target: 1.0,
    });
    let opts = LightPassOptions {
        photons: 1000,
        seed: 1,
        shard: (0, 1),
    };
    let err = light_pass::run(&s, &opts, &|| {}).unwrap_err();
    assert!(err.contains("below the"), "{err}");
}

#[test]
fn adaptive_lightmaps_do_not_depend_on_the_thread_count() {
    let mut s = photon_scene(&floor_scene(0.02, MIRROR, -1.0));
    s.light.adaptive = Some(default_adaptive());
    let opts = LightPassOptions {
        photons: 400_000,
        seed: 11,
        shard: (0, 1),
    };
    let on = |threads: usize| {
        let pool = rayon::ThreadPoolBuilder::new()
            .num_threads(threads)
            .build()
            .unwrap();
        pool.install(|| light_pass::run(&s, &opts, &|| {}).unwrap().0)
    };
    let (a, b) = (on(1), on(2));
    let (la, lb) = (&a.layout, &b.layout);
    assert_eq!(a.lightmap, b.lightmap);
    assert_eq!(la.areas, lb.areas);
    for (p, q) in la.patches.iter().zip(&lb.patches) {
        assert_eq!(p.tree, q.tree);
    }
}

#[test]
fn adaptive_trees_are_two_to_one_balanced() {
    // leaves that share an edge differ by at most one level, on a tree the mirror's sharp
    // caustic edge refines deeply (3 levels below the fixed texels)
    let mut s = photon_scene(&floor_scene(0.05, MIRROR, -1.0));
    let (layout, lm, _) = shoot(&mut s, 1 << 22, 4, Some(default_adaptive()));
    let (tree, _) = lit_tree(&layout, &lm);
    let leaves: Vec<([f64; 4], u32)> = tree
        .leaf_cells()
        .into_iter()
        .map(|c| (c.rect(tree.w, tree.h), c.depth))
        .collect();
    assert!(
        leaves.iter().map(|l| l.1).max() >= Some(2),
        "refined at all"
    );
    let mut pairs = 0;
    for (i, (a, da)) in leaves.iter().enumerate() {
        for (b, db) in &leaves[i + 1..] {
            // they share an edge: touching on one axis, overlapping with length on the other
            let touch_x = a[2] == b[0] || b[2] == a[0];
            let touch_y = a[3] == b[1] || b[3] == a[1];
            let overlap_y = a[1].max(b[1]) < a[3].min(b[3]);
            let overlap_x = a[0].max(b[0]) < a[2].min(b[2]);
            if (touch_x && overlap_y) || (touch_y && overlap_x) {
                pairs += 1;
                assert!(
                    da.abs_diff(*db) <= 1,
                    "neighbours at depths {da} and {db}: {a:?} {b:?}"
                );
            }
        }
    }
    assert!(pairs > 100, "{pairs} neighbouring pairs");
}

#[test]
fn a_noise_target_keeps_every_lit_split_above_its_photon_floor() {
    // noise target F: no cell is split for its own light into children of fewer than 1/F^2
    // expected photons on average. With F = 0.1 (100 each, 400 for the four) the run's own
    // photons in any four lit sibling leaves stay above 300 (5 sigma of Poisson noise below
    // 400); dark siblings come only from the 2:1 balance, which splits a neighbour whatever it
    // holds. The default target splits much further, into lit groups with fewer.
    let mut s = photon_scene(&floor_scene(0.05, MIRROR, -1.0));
    let lit_sibling_sums = |s: &mut Scene, target: f64| -> Vec<u64> {
        let (layout, lm, _) = shoot(s, 1 << 20, 4, Some(Adaptive::from_mb(64.0, target)));
        let (tree, first) = lit_tree(&layout, &lm);
        let mut groups: std::collections::BTreeMap<(u32, u32, u32), (u32, u64)> =
            Default::default();
        for (k, c) in tree
            .leaf_cells()
            .iter()
            .enumerate()
            .filter(|(_, c)| c.depth > 0)
        {
            let g = groups.entry((c.depth, c.x / 2, c.y / 2)).or_default();
            (g.0, g.1) = (g.0 + 1, g.1 + lm.counts[first + k] as u64);
        }
        groups
            .values()
            .filter(|g| g.0 == 4 && g.1 > 0)
            .map(|g| g.1)
            .collect()
    };
    let strict = lit_sibling_sums(&mut s, 0.1);
    let loose = lit_sibling_sums(&mut s, 1.0);
    assert!(
        strict.len() > 20,
        "the caustic edge is still refined: {strict:?}"
    );
    let least = strict.iter().min().copied().unwrap_or(0);
    assert!(
        least >= 300,
        "four lit siblings with {least} photons under a target of 0.1"
    );
    let thin = loose.iter().filter(|&&c| c < 300).count();
    assert!(
        loose.len() > 3 * strict.len() && thin > loose.len() / 4,
        "target 1 splits further: {} lit groups, {thin} under 300, against {}",
        loose.len(),
        strict.len()
    );
}
