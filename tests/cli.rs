//! The `arvo` binary: determinism across thread counts, and every bad-input case giving exit
//! status 2, a clear message and no output file.

mod common;

use common::temp_dir;
use std::path::{Path, PathBuf};
use std::process::{Command, Output};

fn arvo(args: &[&str]) -> Output {
    Command::new(env!("CARGO_BIN_EXE_arvo"))
        .args(args)
        .output()
        .expect("run arvo")
}

fn scenes() -> PathBuf {
    Path::new(env!("CARGO_MANIFEST_DIR")).join("scenes")
}

const GOOD: &str = r#"
[render]
width = 24
height = 16
spp = 4
[camera]
position = [0.0, 1.0, 3.0]
look_at = [0.0, 0.0, 0.0]
fov = 40.0
[materials.white]
type = "diffuse"
albedo = [0.8, 0.8, 0.8]
[materials.glass]
type = "dielectric"
ior = 1.5
[[shapes]]
type = "quad"
material = "white"
origin = [-2.0, 0.0, 2.0]
edge_u = [4.0, 0.0, 0.0]
edge_v = [0.0, 0.0, -4.0]
[[shapes]]
type = "sphere"
material = "glass"
center = [0.0, 0.5, 0.0]
radius = 0.5
[[lights]]
type = "point"
position = [1.0, 3.0, 1.0]
intensity = [5.0, 5.0, 5.0]
[[lights]]
type = "quad"
origin = [-0.5, 2.5, -0.5]
edge_u = [1.0, 0.0, 0.0]
edge_v = [0.0, 0.0, 1.0]
radiance = [2.0, 2.0, 2.0]
"#;

#[test]
fn same_scene_and_seed_give_a_bit_identical_exr_on_1_and_2_threads() {
    let dir = temp_dir("threads");
    let scene = scenes().join("cornell_glass.toml");
    let mut files = Vec::new();
    for threads in ["1", "2"] {
        let out = dir.join(format!("t{threads}.exr"));
        let o = arvo(&[
            "render",
            scene.to_str().unwrap(),
            "-o",
            out.to_str().unwrap(),
            "--threads",
            threads,
            "--width",
            "96",
            "--spp",
            "4",
            "--quiet",
        ]);
        assert!(o.status.success(), "{}", String::from_utf8_lossy(&o.stderr));
        files.push(std::fs::read(&out).unwrap());
    }
    assert!(files[0].len() > 1000);
    assert!(files[0] == files[1], "1-thread and 2-thread EXRs differ");
}

#[test]
fn renders_png_and_exr_from_a_scene_file() {
    let dir = temp_dir("formats");
    for ext in ["png", "exr"] {
        let out = dir.join(format!("g.{ext}"));
        let o = arvo(&[
            "render",
            scenes().join("glass_ball.toml").to_str().unwrap(),
            "-o",
            out.to_str().unwrap(),
            "--width",
            "64",
            "--spp",
            "1",
        ]);
        assert!(o.status.success(), "{}", String::from_utf8_lossy(&o.stderr));
        assert!(String::from_utf8_lossy(&o.stderr).contains("wrote"));
        assert!(out.metadata().unwrap().len() > 100);
    }
    let img = arvo::image_io::read_exr(&dir.join("g.exr")).unwrap();
    assert_eq!((img.width, img.height), (64, 48));
    assert!(img.pixels.iter().all(|p| p.is_finite()) && img.pixels.iter().any(|p| p.x > 0.0));
}

/// Writes `text` as a scene, renders it, and checks for exit 2, `message` and no output.
fn rejects(name: &str, text: &str, extra: &[&str], message: &str) {
    let dir = temp_dir(name);
    let scene = dir.join("scene.toml");
    std::fs::write(&scene, text).unwrap();
    let out = dir.join("out.png");
    let mut args = vec![
        "render",
        scene.to_str().unwrap(),
        "-o",
        out.to_str().unwrap(),
    ];
    args.extend_from_slice(extra);
    let o = arvo(&args);
    let err = String::from_utf8_lossy(&o.stderr);
    assert_eq!(
        o.status.code(),
        Some(2),
        "{name}: expected exit status 2, stderr: {err}"
    );
    assert!(
        err.contains(message),
        "{name}: expected {message:?} in {err:?}"
    );
    assert!(
        err.contains("scene.toml") || err.contains("out."),
        "{name}: the message should name the file: {err}"
    );
    assert!(!err.contains("panicked"), "{name}: {err}");
    let left: Vec<_> = std::fs::read_dir(&dir)
        .unwrap()
        .map(|e| e.unwrap().file_name())
        .filter(|n| n != "scene.toml")
        .collect();
    assert!(left.is_empty(), "{name}: left files behind: {left:?}");
}

#[test]
fn malformed_toml_names_line_and_column() {
    rejects(
        "syntax",
        &GOOD.replace("fov = 40.0", "fov = = 40.0"),
        &[],
        "line 9, column",
    );
    rejects(
        "type",
        &GOOD.replace("radius = 0.5", "radius = \"big\""),
        &[],
        "shapes[1].radius: line 26, column 10: invalid type: string \"big\", expected f32",
    );
    rejects(
        "unknown-field",
        &GOOD.replace("fov = 40.0", "fov = 40.0\nzoom = 2"),
        &[],
        "unknown field `zoom`",
    );
    rejects(
        "short-array",
        &GOOD.replace("intensity = [5.0, 5.0, 5.0]", "intensity = [5.0, 5.0]"),
        &[],
        "lights[0].intensity: line 30, column 13: invalid length 2, expected an array of length 3",
    );
}

#[test]
fn bad_values_name_the_field_and_what_was_expected() {
    rejects(
        "negative-intensity",
        &GOOD.replace(
            "intensity = [5.0, 5.0, 5.0]",
            "intensity = [5.0, -1.0, 5.0]",
        ),
        &[],
        "lights[0].intensity: expected 3 non-negative numbers",
    );
    rejects(
        "nan",
        &GOOD.replace("radiance = [2.0, 2.0, 2.0]", "radiance = [2.0, nan, 2.0]"),
        &[],
        "lights[1].radiance: expected 3 non-negative numbers",
    );
    rejects(
        "inf",
        &GOOD.replace("center = [0.0, 0.5, 0.0]", "center = [0.0, inf, 0.0]"),
        &[],
        "shapes[1].center: expected 3 finite numbers",
    );
    rejects(
        "negative-radius",
        &GOOD.replace("radius = 0.5", "radius = -0.5"),
        &[],
        "shapes[1].radius: expected a positive number",
    );
    rejects(
        "zero-area-quad",
        &GOOD.replace("edge_v = [0.0, 0.0, -4.0]", "edge_v = [8.0, 0.0, 0.0]"),
        &[],
        "shapes[0]: edge_u and edge_v span no area",
    );
    rejects(
        "unknown-material",
        &GOOD.replace("material = \"glass\"", "material = \"glas\""),
        &[],
        "shapes[1].material: unknown material \"glas\"",
    );
    rejects(
        "albedo",
        &GOOD.replace("albedo = [0.8, 0.8, 0.8]", "albedo = [1.8, 0.8, 0.8]"),
        &[],
        "materials.white.albedo: expected 3 numbers in [0, 1]",
    );
    rejects(
        "fov",
        &GOOD.replace("fov = 40.0", "fov = 180.0"),
        &[],
        "camera.fov",
    );
    rejects(
        "huge-file",
        &GOOD
            .replace("width = 24", "width = 1000000")
            .replace("height = 16", "height = 1000000"),
        &[],
        "render.width: expected 1 to 16384 pixels",
    );
    rejects(
        "huge-flags",
        GOOD,
        &["--width", "1000000", "--height", "1000000"],
        "render.width: expected 1 to 16384 pixels",
    );
    rejects(
        "pixels",
        GOOD,
        &["--width", "16000", "--height", "16000"],
        "expected at most",
    );
    rejects("zero-spp", GOOD, &["--spp", "0"], "render.spp");
}

#[test]
fn missing_obj_and_bad_output_are_refused() {
    let mesh = "[[shapes]]\ntype = \"mesh\"\nmaterial = \"white\"\nfile = \"nowhere.obj\"\n";
    rejects(
        "missing-obj",
        &format!("{GOOD}{mesh}"),
        &[],
        "shapes[2].file: cannot read OBJ file",
    );
    let dir = temp_dir("bad-output");
    let scene = dir.join("scene.toml");
    std::fs::write(&scene, GOOD).unwrap();
    for out in [dir.join("image.jpg"), dir.join("no-such-dir").join("x.png")] {
        let o = arvo(&[
            "render",
            scene.to_str().unwrap(),
            "-o",
            out.to_str().unwrap(),
        ]);
        assert_eq!(
            o.status.code(),
            Some(2),
            "{}",
            String::from_utf8_lossy(&o.stderr)
        );
        assert!(!out.exists());
    }
    let o = arvo(&[
        "render",
        dir.join("absent.toml").to_str().unwrap(),
        "-o",
        dir.join("x.png").to_str().unwrap(),
    ]);
    assert_eq!(o.status.code(), Some(2));
    assert!(String::from_utf8_lossy(&o.stderr).contains("absent.toml: cannot read scene file"));
}

#[test]
fn degenerate_triangles_are_skipped_with_a_warning_count() {
    let dir = temp_dir("degenerate");
    let obj = "v 0 0 0\nv 1 0 0\nv 0 1 0\nv 2 0 0\nv nan 0 0\nf 1 2 3\nf 1 2 4\nf 1 2 5\nf 1 3 2\n";
    std::fs::write(dir.join("tri.obj"), obj).unwrap();
    let mesh = "[[shapes]]\ntype = \"mesh\"\nmaterial = \"white\"\nfile = \"tri.obj\"\n";
    let scene = dir.join("scene.toml");
    std::fs::write(&scene, format!("{GOOD}{mesh}")).unwrap();
    let out = dir.join("out.exr");
    let o = arvo(&[
        "render",
        scene.to_str().unwrap(),
        "-o",
        out.to_str().unwrap(),
    ]);
    let err = String::from_utf8_lossy(&o.stderr);
    assert!(o.status.success(), "{err}");
    assert!(err.contains("skipped 2 degenerate triangles"), "{err}");
    assert!(out.exists());
}

#[test]
fn help_explains_every_render_flag() {
    let o = arvo(&["render", "--help"]);
    let help = String::from_utf8_lossy(&o.stdout);
    for flag in [
        "--output",
        "--spp",
        "--width",
        "--height",
        "--seed",
        "--threads",
        "--forward-only",
        "--quiet",
        "--exposure",
    ] {
        assert!(help.contains(flag), "render --help lacks {flag}");
    }
    let o = arvo(&["--help"]);
    assert!(String::from_utf8_lossy(&o.stdout).contains("render"));
}
