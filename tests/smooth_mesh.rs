//! Smooth-shaded meshes (OBJ vertex normals) in both passes: a flat mirror mesh whose vertex
//! normals all lean by 10 degrees must reflect about the shading normal, not the face, in the
//! eye pass (what the camera sees in it) and in the light pass (where its photons land).

mod common;

use common::scene;
use glam::Vec3A;

/// Lean of the vertex normals from the face normal (degrees).
const LEAN: f32 = 10.0;

/// A square mirror mesh of side `side` centred on the origin in the plane normal to `face`
/// (z or y), its vertex normals leaning by `LEAN` toward -x (or none: `smooth` false),
/// written to a fresh directory; the scene TOML of its shape.
fn mirror_mesh(name: &str, face: char, side: f32, smooth: bool) -> (String, std::path::PathBuf) {
    let h = side / 2.0;
    let (s, c) = LEAN.to_radians().sin_cos();
    let (corners, n) = match face {
        'z' => (
            [[-h, -h, 0.0], [h, -h, 0.0], [h, h, 0.0], [-h, h, 0.0]],
            [s, 0.0, c],
        ),
        _ => (
            [[-h, 0.0, h], [h, 0.0, h], [h, 0.0, -h], [-h, 0.0, -h]],
            [-s, c, 0.0],
        ),
    };
    let mut obj = String::new();
    for v in corners {
        obj += &format!("v {} {} {}\n", v[0], v[1], v[2]);
    }
    if smooth {
        obj += &format!(
            "vn {} {} {}\nf 1//1 2//1 3//1\nf 1//1 3//1 4//1\n",
            n[0], n[1], n[2]
        );
    } else {
        obj += "f 1 2 3\nf 1 3 4\n";
    }
    let dir = common::temp_dir(name);
    let path = dir.join("mirror.obj");
    std::fs::write(&path, obj).unwrap();
    (
        format!(
            "[[shapes]]\ntype = \"mesh\"\nmaterial = \"mirror\"\nfile = \"{}\"\n",
            path.display()
        ),
        dir,
    )
}

#[test]
fn the_eye_pass_reflects_about_interpolated_vertex_normals() {
    // The camera looks straight at the mirror (z = 0) from z = 3. About the leaning normal n
    // the view ray (0, 0, -1) reflects to (sin 2a, 0, cos 2a): toward a 0.3 m emitter of
    // radiance 5 placed 2 m along it, facing back. The centre pixels then show 0.9 x 5 (the
    // reflectance times the radiance, exactly: an emitter's radiance is constant); about the
    // face normal they would look back at the camera's side and see nothing.
    let a = (2.0 * LEAN).to_radians();
    let centre = Vec3A::new(a.sin(), 0.0, a.cos()) * 2.0;
    // the emitter's edges span the plane normal to the reflected ray
    let (eu, ev) = (Vec3A::new(a.cos(), 0.0, -a.sin()) * 0.3, Vec3A::Y * 0.3);
    let origin = centre - 0.5 * (eu + ev);
    let lamp = format!(
        "[[lights]]\ntype = \"quad\"\norigin = {:?}\nedge_u = {:?}\nedge_v = {:?}\nradiance = [5.0, 5.0, 5.0]\n",
        origin.to_array(),
        ev.to_array(),
        eu.to_array()
    );
    for smooth in [true, false] {
        let (shape, dir) = mirror_mesh("smooth-eye", 'z', 1.0, smooth);
        let s = scene(&format!(
            "[render]\nwidth = 16\nheight = 16\nspp = 4\n[camera]\nposition = [0.0, 0.0, 3.0]\nlook_at = [0.0, 0.0, 0.0]\nfov = 2.0\n[materials.mirror]\ntype = \"mirror\"\nreflectance = [0.9, 0.9, 0.9]\n{shape}{lamp}"
        ));
        let img = common::render(&s);
        let _ = std::fs::remove_dir_all(&dir);
        // the 2-degree view spans 0.1 m of the mirror: every pixel's reflection meets the lamp
        for (i, p) in img.pixels.iter().enumerate() {
            let want = if smooth { 4.5 } else { 0.0 };
            assert!(
                (p.x - want).abs() < 1e-4,
                "smooth {smooth}, pixel {i}: {}, want {want}",
                p.x
            );
        }
    }
}

#[test]
fn the_light_pass_reflects_about_interpolated_vertex_normals() {
    // A point light 1 m above a 0.4 m horizontal mirror (y = 0) whose normals lean toward -x;
    // photons reflect about the leaning normal to a ceiling at y = 3. The flux-weighted mean x
    // of the ceiling's lightmap must be where those reflections land on average (integrated
    // here over the mirror, weighted by the light's irradiance on it), about -1.1 m; about
    // the face normal it would be 0. Tolerance: photon noise on the mean (spread 0.3 m over
    // about 10^6 photons: 3e-4) and the 1 cm texels' rounding (a few 1e-3) are far below 0.02.
    let (shape, dir) = mirror_mesh("smooth-light", 'y', 0.4, true);
    let s = scene(&format!(
        "[render]\nwidth = 8\nheight = 8\n[lightmap]\ntexel_size = 0.01\n[camera]\nposition = [0.0, 1.5, 5.0]\nlook_at = [0.0, 1.5, 0.0]\nfov = 40.0\n[materials.mirror]\ntype = \"mirror\"\n[materials.white]\ntype = \"diffuse\"\nalbedo = [1.0, 1.0, 1.0]\n[[shapes]]\ntype = \"quad\"\nmaterial = \"white\"\norigin = [-4.0, 3.0, -4.0]\nedge_u = [8.0, 0.0, 0.0]\nedge_v = [0.0, 0.0, 8.0]\n{shape}[[lights]]\ntype = \"point\"\nposition = [0.0, 1.0, 0.0]\nintensity = [1.0, 1.0, 1.0]\n"
    ));
    let _ = std::fs::remove_dir_all(&dir);
    let (lighting, _) = common::shoot(&s, 1 << 20, 1, (0, 1));
    let e = lighting.irradiance();
    let layout = &lighting.layout;
    // the ceiling's front patch is its first; texel (a, b) of its grid has centre x
    // -4 + 8 (a + 0.5) / w, irradiance e x area its flux
    let patch = &layout.patches[0];
    let arvo::lightmap::Mapping::Grid { w, h } = patch.mapping else {
        panic!("the ceiling should be a grid");
    };
    let (mut flux, mut moment) = (0.0f64, 0.0f64);
    for b in 0..h {
        for a in 0..w {
            let t = patch.first + (b * w + a) as usize;
            let phi = e.texels()[t].x as f64 * layout.areas[t] as f64;
            flux += phi;
            moment += phi * (-4.0 + 8.0 * (a as f64 + 0.5) / w as f64);
        }
    }
    assert!(flux > 0.0, "no light reached the ceiling");
    let got = moment / flux;
    // the expected mean: each mirror point p gets irradiance I cos / r^2 from the light at
    // (0, 1, 0) and sends it along d reflected about n to y = 3
    let (sn, cn) = LEAN.to_radians().sin_cos();
    let n = glam::DVec3::new(-sn as f64, cn as f64, 0.0);
    let (k, mut wsum, mut xsum) = (400, 0.0, 0.0);
    for i in 0..k {
        for j in 0..k {
            let p = glam::DVec3::new(
                -0.2 + 0.4 * (i as f64 + 0.5) / k as f64,
                0.0,
                -0.2 + 0.4 * (j as f64 + 0.5) / k as f64,
            );
            let to = p - glam::DVec3::new(0.0, 1.0, 0.0);
            let d = to.normalize();
            let irradiance = (-d.y) / to.length_squared();
            let r = d - 2.0 * d.dot(n) * n;
            let x = p.x + r.x * (3.0 - p.y) / r.y;
            if r.y > 0.0 && x.abs() < 4.0 {
                wsum += irradiance;
                xsum += irradiance * x;
            }
        }
    }
    let want = xsum / wsum;
    assert!(
        want < -1.0,
        "the expected spot should lie well off centre: {want}"
    );
    assert!(
        (got - want).abs() < 0.02,
        "ceiling flux centroid x = {got}, reflections about the vertex normals land at {want}"
    );
}
