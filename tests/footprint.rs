//! Exact pixel footprints: where a camera sample sees a flat diffuse surface, its lightmap term
//! is the film-space box filter of the texels over its film cell. Proven against answers
//! computed independently (texel-by-texel overlap areas in world space for head-on views, a
//! scanline integral over the film for tilted and grazing ones), on quads, planes, mesh
//! triangles and adaptive leaves; texels coarser than a cell are read by the midpoint rule;
//! hidden parts and surface edges keep the box filter. (Tilted and grazing views, curved
//! receivers and footprints after a mirror or through a glass ball: `footprint_views.rs`.)

mod common;

use arvo::lightmap::quadtree::Quadtree;
use arvo::lightmap::{Irradiance, Mapping};
use arvo::scene::Scene;
use common::{scene, shown, worst};
use glam::Vec3A;
use std::f64::consts::PI;
use std::sync::Arc;

/// Half-width (m) of the head-on view at z = 0: camera at z = 3, 15 degree field of view.
fn half_view() -> f64 {
    3.0 * 7.5f64.to_radians().tan()
}

/// A 1 m white quad at z = 0 from x = `x0` (y from -0.5) in 2 mm texels, seen head-on from
/// z = 3 through 32 x 32 pixels of 24.7 mm at `spp` samples with `seed`; `extra` adds shapes.
fn quad_scene_text(x0: f32, seed: u64, spp: u32, extra: &str) -> String {
    format!(
        r#"
[render]
width = 32
height = 32
spp = {spp}
seed = {seed}
[lightmap]
texel_size = 0.002
[camera]
position = [0.0, 0.0, 3.0]
look_at = [0.0, 0.0, 0.0]
fov = 15.0
[materials.white]
type = "diffuse"
albedo = [1.0, 1.0, 1.0]
[[shapes]]
type = "quad"
material = "white"
origin = [{x0}, -0.5, 0.0]
edge_u = [1.0, 0.0, 0.0]
edge_v = [0.0, 1.0, 0.0]
{extra}"#
    )
}

/// `quad_scene_text` as a scene.
fn fine_texel_quad(x0: f32, seed: u64, spp: u32, extra: &str) -> Scene {
    scene(&quad_scene_text(x0, seed, spp, extra))
}

/// A field on `s`'s layout of `e(texel x, texel y, texel centre's world x)` on the first
/// patch (`fine_texel_quad`'s quad, from x = `x0`), zero elsewhere.
fn quad_lightmap(s: &Scene, x0: f32, e: impl Fn(usize, usize, f32) -> f32) -> Vec<Vec3A> {
    let patch = &s.layout.patches[0];
    let Mapping::Grid { w, h } = patch.mapping else {
        panic!("the quad should have a texel grid");
    };
    let (w, h) = (w as usize, h as usize);
    (0..s.layout.areas.len())
        .map(
            |i| match i.checked_sub(patch.first).filter(|&j| j < w * h) {
                Some(j) => Vec3A::splat(e(j % w, j / w, x0 + (j % w) as f32 * 0.002 + 0.001)),
                None => Vec3A::ZERO,
            },
        )
        .collect()
}

/// Per pixel of the head-on 32 x 32 view, the exact box filter of axis-aligned world
/// rectangles `[x0, y0, x1, y1]` of constant values, summed texel by texel from their overlap
/// with each pixel's square on the plane.
fn head_on_box_filter(rects: impl Iterator<Item = ([f64; 4], f64)>) -> Vec<f64> {
    let (half, pw) = (half_view(), 2.0 * half_view() / 32.0);
    let mut sum = vec![0.0; 32 * 32];
    let span = |a: f64, b: f64| {
        let lo = ((a + half) / pw).floor().max(0.0) as usize;
        let hi = (((b + half) / pw).ceil().max(0.0) as usize).min(32);
        lo..hi
    };
    for ([x0, y0, x1, y1], value) in rects {
        for i in span(x0, x1) {
            let (px0, px1) = (-half + i as f64 * pw, -half + (i + 1) as f64 * pw);
            let ox = (x1.min(px1) - x0.max(px0)).max(0.0);
            // film rows run down from +y
            for j in span(-y1, -y0) {
                let (py1, py0) = (half - j as f64 * pw, half - (j + 1) as f64 * pw);
                let oy = (y1.min(py1) - y0.max(py0)).max(0.0);
                sum[j * 32 + i] += ox * oy * value;
            }
        }
    }
    sum.iter().map(|s| s / (pw * pw)).collect()
}

#[test]
fn a_checkerboard_seen_head_on_gives_each_pixel_its_exact_coverage_weighted_mean() {
    // 0 and 2 W/m^2 in 2 mm texels under 24.7 mm pixels: each pixel's value is the exact
    // area-weighted mean of the texels under its square (head-on, film area is plane area).
    // Float error: f32 texel values and pixels (1e-7 relative) over ~150 texels: < 1e-5.
    // Point lookups at 16 samples leave an rms of 1/12 here, at 1 sample 1/3.
    // The same for an infinite plane (its region's texel grid) and at 16 samples (the
    // samples' film cells tile the pixel, each exact).
    let plane_text = quad_scene_text(-0.5, 0, 1, "").replace(
        "type = \"quad\"\nmaterial = \"white\"\norigin = [-0.5, -0.5, 0.0]\nedge_u = [1.0, 0.0, 0.0]\nedge_v = [0.0, 1.0, 0.0]",
        "type = \"plane\"\nmaterial = \"white\"\npoint = [0.0, 0.0, 0.0]\nnormal = [0.0, 0.0, 1.0]",
    );
    assert!(plane_text.contains("plane"));
    let cases = [
        ("quad, 1 spp", fine_texel_quad(-0.5, 0, 1, "")),
        ("quad, 16 spp", fine_texel_quad(-0.5, 0, 16, "")),
        ("plane, 1 spp", scene(&plane_text)),
    ];
    for (what, s) in cases {
        let patch = &s.layout.patches[0];
        let region = patch.region.unwrap_or(arvo::geometry::Quad {
            origin: Vec3A::new(-0.5, -0.5, 0.0),
            edge_u: Vec3A::X,
            edge_v: Vec3A::Y,
        });
        let Mapping::Grid { w, h } = patch.mapping else {
            panic!("{what}: a grid patch expected");
        };
        let value = |a: u32, b: u32| if (a + b).is_multiple_of(2) { 2.0 } else { 0.0 };
        let mut field = vec![Vec3A::ZERO; s.layout.areas.len()];
        let mut rects = Vec::new();
        for b in 0..h {
            for a in 0..w {
                field[patch.first + (b * w + a) as usize] = Vec3A::splat(value(a, b));
                let at = |a: u32, b: u32| {
                    let p = region.origin
                        + region.edge_u * (a as f32 / w as f32)
                        + region.edge_v * (b as f32 / h as f32);
                    (p.x as f64, p.y as f64)
                };
                let ((xa, ya), (xb, yb)) = (at(a, b), at(a + 1, b + 1));
                let r = [xa.min(xb), ya.min(yb), xa.max(xb), ya.max(yb)];
                rects.push((r, value(a, b) as f64));
            }
        }
        let want = head_on_box_filter(rects.into_iter());
        let got = shown(&s, &Irradiance::new(s.layout.clone(), field));
        let (d, at) = worst(&got, &want);
        assert!(
            d < 1e-5,
            "{what}: pixel {at} shows {}, its texels' mean is {}",
            got[at],
            want[at]
        );
    }
}

#[test]
fn a_bright_texel_smaller_than_a_pixel_adds_exactly_its_flux_share() {
    // One 2 mm texel of 1000 W/m^2 inside pixel (16, 16), all else dark: that pixel shows
    // E A_texel / A_pixel (its flux over the pixel's footprint), every other pixel 0, at any
    // spp (the samples' cells split the texel's flux between them, exactly).
    let (col, row) = (255u32, 244u32); // x in [10, 12] mm, y in [-12, -10] mm
    for spp in [1, 4, 16] {
        let s = fine_texel_quad(-0.5, 3, spp, "");
        let field = quad_lightmap(&s, -0.5, |x, y, _| {
            if (x as u32, y as u32) == (col, row) {
                1000.0
            } else {
                0.0
            }
        });
        let got = shown(&s, &Irradiance::new(s.layout.clone(), field));
        let pw = 2.0 * half_view() / 32.0;
        let share = 1000.0 * 0.002 * 0.002 / (pw * pw);
        for (i, &g) in got.iter().enumerate() {
            let want = if i == 16 * 32 + 16 { share } else { 0.0 };
            assert!(
                (g - want).abs() < 1e-5 * share,
                "{spp} spp, pixel {i}: {g}, want {want}"
            );
        }
    }
}

#[test]
fn texels_coarser_than_a_cell_are_read_by_the_midpoint_rule() {
    // 40 mm texels under 24.7 mm pixels (2.6 pixel footprints a texel at 1 spp, 10.5 cell
    // footprints at 4): the smooth (bilinear) field is read at the centre of each quarter
    // of the cell. A field linear in x (10 + 100 x W/m^2 at texel centres) is linear
    // between them, so the quarters' mean is exactly its value at the pixel's centre; a
    // point lookup at the jittered sample would be off by up to 1.2 W/m^2 (100 W/m^3 times
    // half a 24.7 mm pixel). The view spans |x| < 0.4 m, inside the outer half-texels where
    // the bilinear filter clamps.
    for spp in [1, 4] {
        let s = scene(
            &quad_scene_text(-0.5, 5, spp, "").replace("texel_size = 0.002", "texel_size = 0.04"),
        );
        let patch = &s.layout.patches[0];
        let Mapping::Grid { w, .. } = patch.mapping else {
            panic!("the quad should have a texel grid");
        };
        assert_eq!(w, 25, "40 mm texels on the 1 m quad");
        let mut field = vec![Vec3A::ZERO; s.layout.areas.len()];
        for (j, e) in field[patch.first..patch.first + patch.texels()]
            .iter_mut()
            .enumerate()
        {
            let x = -0.5 + ((j % 25) as f32 + 0.5) * 0.04;
            *e = Vec3A::splat(10.0 + 100.0 * x);
        }
        let got = shown(&s, &Irradiance::new(s.layout.clone(), field));
        let (half, pw) = (half_view(), 2.0 * half_view() / 32.0);
        let want: Vec<f64> = (0..32 * 32)
            .map(|i| 10.0 + 100.0 * (-half + ((i % 32) as f64 + 0.5) * pw))
            .collect();
        let (d, at) = worst(&got, &want);
        assert!(
            d < 1e-4,
            "{spp} spp: pixel {at} shows {}, the field at its centre is {}",
            got[at],
            want[at]
        );
    }
}

/// An OBJ square of side 0.2 m at z = 0 centred on the origin, as two triangles.
const SQUARE_OBJ: &str =
    "v -0.1 -0.1 0\nv 0.1 -0.1 0\nv 0.1 0.1 0\nv -0.1 0.1 0\nf 1 2 3\nf 1 3 4\n";

/// Area of the part of triangle `t` (xy) inside rectangle `[x0, y0, x1, y1]`, by clipping.
fn triangle_in_rect(t: [(f64, f64); 3], r: [f64; 4]) -> f64 {
    let mut poly: Vec<(f64, f64)> = t.to_vec();
    let edges: [(usize, f64, f64); 4] = [
        (0, r[0], 1.0),
        (0, r[2], -1.0),
        (1, r[1], 1.0),
        (1, r[3], -1.0),
    ];
    for (axis, c, sign) in edges {
        let inside = |p: (f64, f64)| sign * ([p.0, p.1][axis] - c) >= 0.0;
        let mut out = Vec::new();
        for k in 0..poly.len() {
            let (a, b) = (poly[k], poly[(k + 1) % poly.len()]);
            if inside(a) {
                out.push(a);
            }
            if inside(a) != inside(b) {
                let (ca, cb) = ([a.0, a.1][axis], [b.0, b.1][axis]);
                let f = (c - ca) / (cb - ca);
                out.push((a.0 + f * (b.0 - a.0), a.1 + f * (b.1 - a.1)));
            }
        }
        poly = out;
    }
    let n = poly.len();
    (0..n)
        .map(|k| poly[k].0 * poly[(k + 1) % n].1 - poly[(k + 1) % n].0 * poly[k].1)
        .sum::<f64>()
        .abs()
        / 2.0
}

#[test]
fn mesh_sub_triangles_are_box_filtered_exactly_within_a_triangle() {
    // A 0.2 m mesh square (two triangles, each split into 16^2 sub-triangles of 12.5 mm legs)
    // under 24.7 mm pixels, every sub-triangle its own value: a pixel whose square lies inside
    // one triangle shows the area-weighted mean of the sub-triangles under it (overlaps by
    // clipping in world space). Pixels across the diagonal or the mesh's edge read other
    // triangles' texels or none through the stand-in, so only those inside are exact.
    let dir = common::temp_dir("footprint-mesh");
    let obj = dir.join("square.obj");
    std::fs::write(&obj, SQUARE_OBJ).unwrap();
    let shape = format!(
        "[[shapes]]\ntype = \"mesh\"\nmaterial = \"white\"\nfile = \"{}\"\n",
        obj.display()
    );
    let text = quad_scene_text(-0.5, 0, 1, "").replace(
        "[[shapes]]\ntype = \"quad\"\nmaterial = \"white\"\norigin = [-0.5, -0.5, 0.0]\nedge_u = [1.0, 0.0, 0.0]\nedge_v = [0.0, 1.0, 0.0]\n",
        &shape,
    );
    assert!(text.contains("mesh"));
    let s = scene(&text);
    let patch = &s.layout.patches[0];
    let Mapping::Triangles { n, count: 2 } = patch.mapping else {
        panic!(
            "a two-triangle mesh patch expected, got {:?}",
            patch.mapping
        );
    };
    let corners = [(-0.1, -0.1), (0.1, -0.1), (0.1, 0.1), (-0.1, 0.1)];
    let triangles = [
        [corners[0], corners[1], corners[2]],
        [corners[0], corners[2], corners[3]],
    ];
    let mut field = vec![Vec3A::ZERO; s.layout.areas.len()];
    let mut subs = Vec::new();
    let row = |i: u32, len: u32| i * len - i * i.saturating_sub(1) / 2;
    for (local, t) in triangles.iter().enumerate() {
        let at = |b1: f64, b2: f64| {
            (
                t[0].0 + b1 * (t[1].0 - t[0].0) + b2 * (t[2].0 - t[0].0),
                t[0].1 + b1 * (t[1].1 - t[0].1) + b2 * (t[2].1 - t[0].1),
            )
        };
        let nf = n as f64;
        for i in 0..n {
            for j in 0..n - i {
                let (a, b) = (i as f64 / nf, j as f64 / nf);
                let (a1, b1) = (a + 1.0 / nf, b + 1.0 / nf);
                let mut cells = vec![(row(i, n) + j, [at(a, b), at(a1, b), at(a, b1)])];
                if i + j < n - 1 {
                    let upper = n * (n + 1) / 2 + row(i, n - 1) + j;
                    cells.push((upper, [at(a1, b), at(a1, b1), at(a, b1)]));
                }
                for (k, tri) in cells {
                    let v = 1.0 + ((k * 7 + local as u32 * 3) % 5) as f64;
                    field[patch.first + (local as u32 * n * n + k) as usize] =
                        Vec3A::splat(v as f32);
                    subs.push((local, tri, v));
                }
            }
        }
    }
    let got = shown(&s, &Irradiance::new(s.layout.clone(), field));
    let (half, pw) = (half_view(), 2.0 * half_view() / 32.0);
    let mut checked = 0;
    for j in 0..32 {
        for i in 0..32 {
            let r = [
                -half + i as f64 * pw,
                half - (j + 1) as f64 * pw,
                -half + (i + 1) as f64 * pw,
                half - j as f64 * pw,
            ];
            let inside =
                (0..2).find(|&l| (triangle_in_rect(triangles[l], r) - pw * pw).abs() < 1e-12);
            let Some(local) = inside else { continue };
            let want: f64 = subs
                .iter()
                .filter(|s| s.0 == local)
                .map(|(_, tri, v)| triangle_in_rect(*tri, r) * v)
                .sum::<f64>()
                / (pw * pw);
            let g = got[j * 32 + i];
            assert!(
                (g - want).abs() < 1e-5,
                "pixel ({i}, {j}): {g}, want {want}"
            );
            checked += 1;
        }
    }
    assert!(
        checked >= 8,
        "only {checked} pixels lie inside one triangle"
    );
    let _ = std::fs::remove_dir_all(&dir);
}

#[test]
fn adaptive_leaves_are_box_filtered_exactly() {
    // The quad's texels replaced by an uneven quadtree (leaves of 1.95 mm to 0.49 mm, each
    // its own value): each pixel shows the area-weighted mean of the leaves under its square.
    let s = fine_texel_quad(-0.5, 0, 1, "");
    let (w, h, level) = s.layout.patches[0].root_grid().expect("a refinable quad");
    let tree = Quadtree::from_splits(w, h, |c| {
        c.depth < level || (c.depth < level + 2 && (c.x * 3 + c.y * 5 + c.depth) % 4 != 0)
    });
    let mut trees = vec![None; s.layout.patches.len()];
    trees[0] = Some(tree.clone());
    let layout = Arc::new(s.layout.refine(trees).unwrap());
    let patch = &layout.patches[0];
    let mut field = vec![Vec3A::ZERO; layout.areas.len()];
    let mut rects = Vec::new();
    for (t, cell) in tree.leaf_cells().into_iter().enumerate() {
        let v = 1.0 + (t % 4) as f64;
        field[patch.first + t] = Vec3A::splat(v as f32);
        let [u0, v0, u1, v1] = cell.rect(w, h);
        rects.push(([u0 - 0.5, v0 - 0.5, u1 - 0.5, v1 - 0.5], v));
    }
    assert!(
        tree.depth() > level,
        "the tree should go below the fixed texels"
    );
    let want = head_on_box_filter(rects.into_iter());
    let got = shown(&s, &Irradiance::new(layout.clone(), field));
    let (d, at) = worst(&got, &want);
    assert!(d < 1e-5, "pixel {at}: {}, want {}", got[at], want[at]);
}

#[test]
fn lightmap_behind_a_silhouette_is_not_averaged_into_a_pixel() {
    // A black card at z = 1 hides the quad's x < 7.5 mm part (an edge inside a film cell, not
    // on a cell boundary). Light stored where the camera cannot see (texels 1.5 mm or more
    // behind the silhouette) must not change the image, though film cells straddle the
    // card's edge: a quarter-cell whose visibility ray is blocked stands in with the sample's
    // own texel, and a visible quarter reaches at most half its width (1.5 mm) behind it.
    let s = fine_texel_quad(
        -0.5,
        0,
        16,
        r#"
[materials.black]
type = "diffuse"
albedo = [0.0, 0.0, 0.0]
[[shapes]]
type = "quad"
material = "black"
origin = [-1.0, -1.0, 1.0]
edge_u = [1.005, 0.0, 0.0]
edge_v = [0.0, 2.0, 0.0]
"#,
    );
    let render = |hidden: f32| {
        let field = quad_lightmap(&s, -0.5, |_, _, x| if x < 0.0055 { hidden } else { 1.0 });
        common::render_with(&s, field)
    };
    let (dark, bright) = (render(1.0), render(100.0));
    assert!(
        dark.pixels.iter().any(|p| p.x > 0.3),
        "the visible half should be lit"
    );
    for (i, (a, b)) in dark.pixels.iter().zip(&bright.pixels).enumerate() {
        assert_eq!(a, b, "pixel {i} sees light stored behind the card");
    }
}

#[test]
fn footprints_keep_the_box_filter_at_a_surface_edge() {
    // A quad whose left edge x_e cuts a pixel column inside a film cell, its first column of
    // 2 mm texels at 50 W/m^2, the rest at 1. The mean over seeds of each pixel must be the
    // integral of those texels over the part of the pixel the quad covers / pi: samples off
    // the quad add nothing, and one on it reads its cell's part on the quad exactly and its
    // own texel for the rest, which over the sample positions is the box filter. Averaging
    // only the parts on the quad (no stand-in) would make the cut pixels several % too dark.
    let x_e = 0.008;
    let seeds = 48;
    let mut mean = vec![0.0f64; 32];
    for seed in 0..seeds {
        let sc = fine_texel_quad(x_e, seed, 16, "");
        let field = quad_lightmap(&sc, x_e, |x, _, _| if x == 0 { 50.0 } else { 1.0 });
        let img = common::render_with(&sc, field);
        for (i, p) in img.pixels.iter().enumerate() {
            mean[i % 32] += p.x as f64 * PI / (32 * seeds) as f64;
        }
    }
    let (half, w) = (half_view(), 2.0 * half_view() / 32.0);
    let (xe, x1) = (x_e as f64, x_e as f64 + 0.002);
    for (col, &got) in mean.iter().enumerate().take(19).skip(15) {
        let (a, b) = (-half + col as f64 * w, -half + (col + 1) as f64 * w);
        let bright = (b.min(x1) - a.max(xe)).max(0.0);
        let rest = (b - a.max(x1)).max(0.0);
        let want = (50.0 * bright + rest) / w;
        assert!(
            (got - want).abs() < 1e-2 * want.max(1.0),
            "column {col}: mean irradiance {got}, want {want}"
        );
    }
}
