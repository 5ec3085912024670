//! Hostile input through the `arvo` binary, one test per failure class found by mutating
//! scenes, meshes and lightmaps: each input is refused with exit status 2 and one line naming
//! the file and the field or line (never a panic, an abort, a long run or a non-finite image),
//! and what is written is deterministic and never left half-done.

mod common;

use common::{GOOD, arvo, temp_dir};
use std::path::{Path, PathBuf};
use std::time::{Duration, Instant};

/// Writes `text` as `name`.toml in `dir`, renders it (with `extra` flags) and returns the exit
/// status, stderr, the time it took and whether the output exists.
fn render(
    dir: &Path,
    name: &str,
    text: &str,
    extra: &[&str],
) -> (Option<i32>, String, Duration, bool) {
    let scene = dir.join(format!("{name}.toml"));
    std::fs::write(&scene, text).unwrap();
    let out = dir.join(format!("{name}.exr"));
    let mut args = vec![
        "render",
        scene.to_str().unwrap(),
        "-o",
        out.to_str().unwrap(),
    ];
    args.extend_from_slice(extra);
    let t = Instant::now();
    let o = arvo(&args);
    let err = String::from_utf8_lossy(&o.stderr).into_owned();
    (o.status.code(), err, t.elapsed(), out.exists())
}

/// Asserts a clean refusal: status 2, one line naming the scene and `what`, no output.
fn refused(dir: &Path, name: &str, text: &str, extra: &[&str], what: &str) {
    let (code, err, _, written) = render(dir, name, text, extra);
    assert_eq!(code, Some(2), "{name}: {err}");
    assert_eq!(err.trim_end().lines().count(), 1, "{name}: one line: {err}");
    assert!(
        err.contains(&format!("{name}.toml")),
        "{name} names the file: {err}"
    );
    assert!(err.contains(what), "{name}: expected {what:?} in {err}");
    assert!(!written, "{name}: nothing is written");
    // plain numbers: no Rust type names, no 300-digit decimals
    assert!(
        !err.contains("Vec3A") && !err.contains("i128"),
        "{name}: {err}"
    );
    assert!(
        err.split(|c: char| !c.is_ascii_digit())
            .all(|d| d.len() < 24),
        "{name}: {err}"
    );
}

#[test]
fn geometry_that_would_trip_the_bvh_builder_is_refused_first() {
    // each of these panicked inside obvhs (exit 101) before
    let dir = temp_dir("hostile-bvh");
    let sphere = |r: &str| {
        format!(
            "{GOOD}[[shapes]]\ntype = \"sphere\"\nmaterial = \"white\"\ncenter = [0.0, 0.0, 0.0]\nradius = {r}\n"
        )
    };
    refused(
        &dir,
        "huge_sphere",
        &sphere("1e30"),
        &[],
        "shapes[2].radius",
    );
    refused(
        &dir,
        "tiny_sphere",
        &sphere("1e-30"),
        &[],
        "shapes[2].radius",
    );
    let far = GOOD.replace("position = [1.0, 3.0, 1.0]", "position = [1.0, 3e38, 1.0]");
    refused(&dir, "far_light", &far, &[], "lights[0].position");
    let cylinder = format!(
        "{GOOD}[[shapes]]\ntype = \"cylinder\"\nmaterial = \"white\"\nbase = [1e19, 0.0, 0.0]\naxis = [0.0, 1.0, 0.0]\nradius = 1.0\nheight = 1.0\n"
    );
    refused(&dir, "far_cylinder", &cylinder, &[], "shapes[2].base");
    let sdf = format!(
        "{GOOD}[[shapes]]\ntype = \"sdf\"\nmaterial = \"glass\"\nsdf = {{ op = \"scale\", factor = [1e-20, 1e-20, 1e-20], child = {{ op = \"sphere\", radius = 0.5 }} }}\n"
    );
    refused(&dir, "tiny_sdf", &sdf, &[], "shapes[2].sdf.factor");
    std::fs::write(
        dir.join("far.obj"),
        "v 0 0 0\nv 3e38 0 0\nv 0 0 1\nf 1 2 3\n",
    )
    .unwrap();
    let mesh =
        format!("{GOOD}[[shapes]]\ntype = \"mesh\"\nmaterial = \"white\"\nfile = \"far.obj\"\n");
    refused(&dir, "far_mesh", &mesh, &[], "far.obj");
}

#[test]
fn large_or_many_things_are_refused_or_loaded_in_seconds() {
    let dir = temp_dir("hostile-slow");
    // a diffuse sphere of radius 1e19 spent 95 s before its texel-count error
    let huge = format!(
        "{GOOD}[[shapes]]\ntype = \"sphere\"\nmaterial = \"white\"\ncenter = [0.0, 0.0, 0.0]\nradius = 1e19\n"
    );
    let t = Instant::now();
    refused(
        &dir,
        "huge_diffuse",
        &huge,
        &["--forward-only"],
        "shapes[2].radius",
    );
    assert!(t.elapsed() < Duration::from_secs(2), "{:?}", t.elapsed());
    // a diffuse smooth union of 1000 small spheres took 23 s (more on this machine) to load;
    // now 5-6 s alone, and over 10 s beside the other tests of this file on 2 cores: the bar
    // is 16 s, still well under the old cost
    let blobs: Vec<String> = (0..1000)
        .map(|i| {
            let (x, z) = ((i % 32) as f32 * 0.06 - 1.0, (i / 32) as f32 * 0.06 - 1.0);
            format!("{{ op = \"translate\", offset = [{x}, 0.3, {z}], child = {{ op = \"sphere\", radius = 0.02 }} }}")
        })
        .collect();
    let union = format!(
        "{GOOD}[[shapes]]\ntype = \"sdf\"\nmaterial = \"white\"\nsdf = {{ op = \"smooth_union\", radius = 0.01, of = [{}] }}\n",
        blobs.join(", ")
    );
    let (code, err, took, _) = render(&dir, "union", &union, &["--forward-only", "--width", "16"]);
    assert_eq!(code, Some(0), "{err}");
    assert!(took < Duration::from_secs(16), "{took:?}");
    // one OBJ face of 50,000 vertices took 8 s (fan slivers that every ray tests): refused
    let n = 50_000;
    let mut obj: String = (0..n)
        .map(|i| {
            let a = i as f32 / n as f32 * std::f32::consts::TAU;
            format!("v {} 0 {}\n", a.cos(), a.sin())
        })
        .collect();
    obj += &format!(
        "f {}\n",
        (1..=n).map(|i| i.to_string()).collect::<Vec<_>>().join(" ")
    );
    std::fs::write(dir.join("disc.obj"), obj).unwrap();
    let mesh =
        format!("{GOOD}[[shapes]]\ntype = \"mesh\"\nmaterial = \"white\"\nfile = \"disc.obj\"\n");
    let t = Instant::now();
    refused(
        &dir,
        "disc",
        &mesh,
        &[],
        "disc.obj, line 50001: a face of 50000 vertices",
    );
    assert!(t.elapsed() < Duration::from_secs(2), "{:?}", t.elapsed());
}

#[test]
fn a_material_library_that_is_no_regular_file_is_refused_with_its_line() {
    // `mtllib /dev/zero` ended in "memory allocation of 8589934592 bytes failed" (exit 134)
    let dir = temp_dir("hostile-mtl");
    std::fs::write(
        dir.join("zero.obj"),
        "# a triangle\nmtllib /dev/zero\nv 0 0 0\nv 1 0 0\nv 0 0 1\nf 1 2 3\n",
    )
    .unwrap();
    let mesh =
        format!("{GOOD}[[shapes]]\ntype = \"mesh\"\nmaterial = \"white\"\nfile = \"zero.obj\"\n");
    refused(
        &dir,
        "zero",
        &mesh,
        &[],
        "zero.obj, line 2: mtllib /dev/zero is not a regular file",
    );
    // and OBJ parse errors name their line
    std::fs::write(
        dir.join("bad.obj"),
        "v 0 0 0\nv 1 0 zero\nv 0 0 1\nf 1 2 3\n",
    )
    .unwrap();
    let mesh =
        format!("{GOOD}[[shapes]]\ntype = \"mesh\"\nmaterial = \"white\"\nfile = \"bad.obj\"\n");
    refused(
        &dir,
        "bad",
        &mesh,
        &[],
        "bad.obj, line 2: expected 3 numbers after v",
    );
    std::fs::write(
        dir.join("index.obj"),
        "v 0 0 0\nv 1 0 0\nv 0 0 1\nf 1 2 7\n",
    )
    .unwrap();
    let mesh =
        format!("{GOOD}[[shapes]]\ntype = \"mesh\"\nmaterial = \"white\"\nfile = \"index.obj\"\n");
    refused(
        &dir,
        "index",
        &mesh,
        &[],
        "index.obj, line 4: position index 7 is out of range",
    );
}

#[test]
fn lights_that_would_overflow_the_image_are_refused_and_no_non_finite_image_is_written() {
    // both exited 0 with non-finite pixels before
    let dir = temp_dir("hostile-inf");
    let quad = GOOD.replace("edge_u = [1.0, 0.0, 0.0]", "edge_u = [1e19, 0.0, 0.0]");
    refused(&dir, "wide_light", &quad, &[], "lights[1].edge_u");
    let hot = GOOD.replace(
        "intensity = [5.0, 5.0, 5.0]",
        "intensity = [3e38, 3e38, 3e38]",
    );
    refused(&dir, "hot_light", &hot, &[], "lights[0].intensity");
    // whatever else overflows, the writer refuses a non-finite image and leaves nothing
    let mut img = arvo::image_io::Image::new(2, 2);
    img.pixels[3] = glam::Vec3A::new(f32::INFINITY, 0.0, 0.0);
    let out = dir.join("nan.exr");
    let err = arvo::image_io::write(&img, &out, 0.0)
        .unwrap_err()
        .to_string();
    assert!(
        err.contains("1 pixels are not finite (the first at x 1, y 1)"),
        "{err}"
    );
    assert!(!out.exists());
}

#[test]
fn adaptive_numbers_are_checked_even_when_the_scene_is_not_adaptive() {
    // all four passed before when the scene was not adaptive, even with --adaptive
    let dir = temp_dir("hostile-adaptive");
    for (i, (line, field)) in [
        ("budget_mb = nan", "lightmap.budget_mb"),
        ("budget_mb = 1e-9", "lightmap.budget_mb"),
        ("noise_target = 1.0001", "lightmap.noise_target"),
        ("noise_target = 1e-45", "lightmap.noise_target"),
    ]
    .into_iter()
    .enumerate()
    {
        let text = format!("[lightmap]\n{line}\n{GOOD}");
        for flags in [&[][..], &["--adaptive"][..]] {
            refused(&dir, &format!("adaptive{i}"), &text, flags, field);
        }
    }
    // a budget below the coarsest adaptive lightmap names the field and the flag
    refused(
        &dir,
        "budget",
        GOOD,
        &["--lightmap-budget", "0.000001"],
        "lightmap.budget_mb (--lightmap-budget)",
    );
}

/// Shoots a lightmap of `GOOD` into `dir/name.exr` with `extra` flags.
fn light(dir: &Path, name: &str, extra: &[&str]) -> PathBuf {
    let scene = dir.join("good.toml");
    std::fs::write(&scene, GOOD).unwrap();
    let out = dir.join(format!("{name}.exr"));
    let o = common::light(&scene, &out, &[&["--photons", "40000"], extra].concat());
    assert!(o.status.success(), "{}", String::from_utf8_lossy(&o.stderr));
    out
}

/// Renders `GOOD` with the lightmap `lm`: exit status and stderr.
fn render_with(dir: &Path, lm: &Path) -> (Option<i32>, String) {
    let scene = dir.join("good.toml");
    let out = dir.join("with.exr");
    let o = arvo(&[
        "render",
        scene.to_str().unwrap(),
        "-o",
        out.to_str().unwrap(),
        "--lightmaps",
        lm.to_str().unwrap(),
    ]);
    (
        o.status.code(),
        String::from_utf8_lossy(&o.stderr).into_owned(),
    )
}

#[test]
fn tampered_lightmaps_are_refused() {
    let dir = temp_dir("hostile-lightmap");
    let lm = light(&dir, "lm", &[]);
    let bytes = std::fs::read(&lm).unwrap();
    let edit = |name: &str, f: &dyn Fn(&mut Vec<u8>)| {
        let mut b = bytes.clone();
        f(&mut b);
        let p = dir.join(name);
        std::fs::write(&p, b).unwrap();
        p
    };
    let find = |s: &[u8]| {
        bytes
            .windows(s.len())
            .position(|w| w == s)
            .expect("present")
    };
    // the photon count edited to 1 (same length): the image was 77x brighter
    let at = find(b"photons=40000");
    let fewer = edit("fewer.exr", &|b| {
        b[at..at + 13].copy_from_slice(b"photons=00001")
    });
    // one header byte flipped (the compression): 2e12 photons, 9e7x brighter
    let c = find(b"compression") + "compression".len() + 1 + "compression".len() + 4;
    let flipped = edit("flipped.exr", &|b| b[c] ^= 1);
    for (p, what) in [
        (fewer, "checksum does not match"),
        (flipped, "not a valid arvo lightmap"),
    ] {
        let (code, err) = render_with(&dir, &p);
        assert_eq!(code, Some(2), "{err}");
        assert!(
            err.contains(what) && err.contains(p.to_str().unwrap()),
            "{err}"
        );
    }
    // a consistent file (checksum and all) whose quantum would overflow: refused by its sums
    let (mut lm_data, patches, _) = arvo::lightmap::read(&lm).unwrap();
    lm_data.quantum = [1e308; 3];
    let metas: Vec<_> = patches.iter().map(|p| p.meta.clone()).collect();
    let areas: Vec<f32> = patches.iter().flat_map(|p| p.areas.clone()).collect();
    let hot = dir.join("hot.exr");
    arvo::lightmap::write_patches(&hot, &lm_data, &metas, &areas, 0.05).unwrap();
    let (code, err) = render_with(&dir, &hot);
    assert_eq!(code, Some(2), "{err}");
    assert!(err.contains("quantum"), "{err}");
    // a merge input with a NaN texel size is blamed, not the output
    let (lm_data, _, _) = arvo::lightmap::read(&lm).unwrap();
    let nan = dir.join("nan.exr");
    arvo::lightmap::write_patches(&nan, &lm_data, &metas, &areas, f32::NAN).unwrap();
    let out = dir.join("merged.exr");
    let o = arvo(&[
        "merge",
        lm.to_str().unwrap(),
        nan.to_str().unwrap(),
        "-o",
        out.to_str().unwrap(),
    ]);
    let err = String::from_utf8_lossy(&o.stderr);
    assert_eq!(o.status.code(), Some(2), "{err}");
    assert!(
        err.contains("nan.exr") && err.contains("texel_size"),
        "{err}"
    );
    assert!(!out.exists());
}

#[test]
fn the_same_photons_give_the_same_lightmap_bytes() {
    // header attributes came in hash-map order: two identical runs differed
    let dir = temp_dir("hostile-bytes");
    let (a, b) = (light(&dir, "a", &[]), light(&dir, "b", &["--threads", "1"]));
    assert_eq!(std::fs::read(&a).unwrap(), std::fs::read(&b).unwrap());
    let s1 = light(&dir, "s1", &["--shard", "1/2"]);
    let s0 = light(&dir, "s0", &["--shard", "0/2"]);
    let merged = dir.join("merged.exr");
    let o = arvo(&[
        "merge",
        s1.to_str().unwrap(),
        s0.to_str().unwrap(),
        "-o",
        merged.to_str().unwrap(),
        "--quiet",
    ]);
    assert!(o.status.success());
    assert_eq!(std::fs::read(&a).unwrap(), std::fs::read(&merged).unwrap());
}

#[test]
fn an_interrupted_write_leaves_no_temporary_file() {
    // SIGTERM while a large EXR was being written left .NAME.PID.tmp behind (6 of 6 tries)
    let dir = temp_dir("hostile-signal");
    let scene = dir.join("good.toml");
    std::fs::write(&scene, GOOD).unwrap();
    for signal in ["-TERM", "-INT"] {
        let out = dir.join("big.exr");
        let mut child = std::process::Command::new(env!("CARGO_BIN_EXE_arvo"))
            .args([
                "render",
                scene.to_str().unwrap(),
                "-o",
                out.to_str().unwrap(),
            ])
            .args([
                "--width",
                "6000",
                "--height",
                "4000",
                "--spp",
                "1",
                "--forward-only",
                "--quiet",
            ])
            .spawn()
            .unwrap();
        let tmp = dir.join(format!(".big.exr.{}.tmp", child.id()));
        let t = Instant::now();
        while !tmp.exists() && t.elapsed() < Duration::from_secs(60) {
            std::thread::sleep(Duration::from_millis(2));
        }
        assert!(tmp.exists(), "the write began");
        let kill = std::process::Command::new("kill")
            .args([signal, &child.id().to_string()])
            .status()
            .unwrap();
        assert!(kill.success());
        let status = child.wait().unwrap();
        assert!(!tmp.exists(), "{signal}: the temporary file is gone");
        // the write may just have finished: then the output is whole, else absent
        if status.code() == Some(130) {
            assert!(!out.exists(), "{signal}: no output after the interruption");
        }
        let _ = std::fs::remove_file(&out);
    }
}

#[test]
fn messages_name_the_field_in_plain_words() {
    let dir = temp_dir("hostile-messages");
    let dup = GOOD.replace("spp = 4\n", "spp = 4\nspp = 5\n");
    refused(
        &dir,
        "dup",
        &dup,
        &[],
        "render.spp: line 6, column 1: duplicate key",
    );
    let big = GOOD.replace("width = 24", "width = 99999999999999999999");
    refused(
        &dir,
        "big",
        &big,
        &[],
        "render.width: line 3, column 9: 99999999999999999999 is out of range",
    );
    let text = GOOD.replace("height = 16", "height = \"tall\"");
    refused(
        &dir,
        "tall",
        &text,
        &[],
        "render.height: line 4, column 10: invalid type: string \"tall\"",
    );
    let denormal = GOOD.replace("ior = 1.5", "ior = 1e-45");
    refused(
        &dir,
        "denormal",
        &denormal,
        &[],
        "materials.glass.ior: expected a positive number from 1.000e-6 to 100000, got 1.401e-45",
    );
    let inf = GOOD.replace("position = [1.0, 3.0, 1.0]", "position = [inf, 3.0, 1.0]");
    refused(&dir, "inf", &inf, &[], "got [inf, 3, 1]");
    // a direction of large but finite numbers is a direction
    let sun = format!(
        "{GOOD}[[lights]]\ntype = \"directional\"\ndirection = [1e30, -1e30, 0.0]\nirradiance = [1.0, 1.0, 1.0]\n"
    );
    let (code, err, _, _) = render(&dir, "sun", &sun, &["--forward-only"]);
    assert_eq!(code, Some(0), "{err}");
}
