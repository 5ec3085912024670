//! The `arvo` binary: determinism across thread counts, and every bad-input case giving exit
//! status 2, a clear message and no output file; every example scene loading and rendering.
//! (Stored lightmaps' shards, merges and refusals: `lightmap_files.rs`.)

mod common;

use common::{GOOD, arvo, scenes, temp_dir};

#[test]
fn same_scene_and_seed_give_a_bit_identical_exr_on_any_thread_count() {
    // 1, 2, and counts that divide neither the tiles nor the photon batches evenly
    let dir = temp_dir("threads");
    let scene = scenes().join("cornell_glass.toml");
    let mut files = Vec::new();
    for threads in ["1", "2", "3", "7"] {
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
            "--photons",
            "300000",
            "--quiet",
        ]);
        assert!(o.status.success(), "{}", String::from_utf8_lossy(&o.stderr));
        files.push(std::fs::read(&out).unwrap());
    }
    assert!(files[0].len() > 1000);
    for (k, f) in files.iter().enumerate().skip(1) {
        assert!(*f == files[0], "EXR {k} differs from the 1-thread one");
    }
}

#[test]
fn same_scene_and_seed_give_byte_identical_lightmaps_on_any_thread_count() {
    // the lightmap's blocks are compressed in parallel and must still land in one order
    let dir = temp_dir("threads_light");
    let scene = scenes().join("glass_ball.toml");
    let files: Vec<Vec<u8>> = ["1", "3"]
        .iter()
        .map(|threads| {
            let out = dir.join(format!("t{threads}.exr"));
            let o = arvo(&[
                "light",
                scene.to_str().unwrap(),
                "-o",
                out.to_str().unwrap(),
                "--threads",
                threads,
                "--photons",
                "200000",
                "--fixed-texels",
                "--no-indirect",
                "--quiet",
            ]);
            assert!(o.status.success(), "{}", String::from_utf8_lossy(&o.stderr));
            std::fs::read(&out).unwrap()
        })
        .collect();
    assert!(files[0].len() > 100_000, "{} bytes", files[0].len());
    assert!(
        files[1] == files[0],
        "the lightmaps of 1 and 3 threads differ"
    );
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
    // the PNG is the same render tone-mapped: each byte is exactly tone_map of the EXR's
    // radiance at the scene's exposure (0), pixel for pixel
    let png = image::open(dir.join("g.png")).unwrap().to_rgb8();
    assert_eq!(png.dimensions(), (64, 48));
    for (x, y, p) in png.enumerate_pixels() {
        let want = img
            .at(x, y)
            .to_array()
            .map(|v| arvo::image_io::tone_map(v, 0.0));
        assert_eq!(p.0, want, "pixel ({x}, {y})");
    }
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
        "shapes[1].radius: line 26, column 10: invalid type: string \"big\", expected a number",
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
fn help_explains_every_flag_of_every_command() {
    // clap lists every flag it knows whether or not it has a doc comment: the check is that
    // each one (and each argument) comes with a sentence, in every command's --help
    for command in [
        "render", "light", "inspect", "merge", "diff", "compare", "sweep",
    ] {
        let o = arvo(&[command, "--help"]);
        assert!(o.status.success());
        let help = String::from_utf8_lossy(&o.stdout);
        let lines: Vec<&str> = help.lines().collect();
        let mut entries = 0;
        for (k, line) in lines.iter().enumerate() {
            let t = line.trim_start();
            // flags (`-o, --output <OUTPUT>`) and arguments (`<SCENE>`), not the `- value: ...`
            // lines that list an enum's possible values
            let flag = t.starts_with("--") || t.starts_with('-') && !t.starts_with("- ");
            let is_entry = line.starts_with("  ") && (flag || t.starts_with('<'));
            if !is_entry {
                continue;
            }
            entries += 1;
            // the description follows on the same line or on the next, indented further
            let (name, rest) = t.split_once("  ").unwrap_or((t, ""));
            let text = if rest.trim().is_empty() {
                lines.get(k + 1).map_or("", |l| l.trim())
            } else {
                rest.trim()
            };
            assert!(
                text.split_whitespace().count() >= 2 && !text.starts_with('-'),
                "arvo {command} --help: {name} has no description"
            );
        }
        assert!(
            entries >= 3,
            "arvo {command} --help lists {entries} entries"
        );
    }
    let o = arvo(&["--help"]);
    let top = String::from_utf8_lossy(&o.stdout);
    for command in [
        "render", "light", "inspect", "merge", "diff", "compare", "sweep",
    ] {
        assert!(top.contains(command), "arvo --help lacks {command}");
    }
}

#[test]
fn two_pass_is_the_default_and_forward_only_lacks_the_caustic() {
    let dir = temp_dir("modes");
    let scene = scenes().join("glass_ball.toml");
    let (two, fwd) = (dir.join("two.exr"), dir.join("fwd.exr"));
    for (out, extra) in [
        (&two, vec!["--photons", "300000"]),
        (&fwd, vec!["--forward-only"]),
    ] {
        let mut args = vec![
            "render",
            scene.to_str().unwrap(),
            "-o",
            out.to_str().unwrap(),
            "--width",
            "160",
            "--spp",
            "4",
            "--quiet",
        ];
        args.extend(extra);
        assert!(arvo(&args).status.success());
    }
    let (a, b) = (
        arvo::image_io::read_exr(&two).unwrap(),
        arvo::image_io::read_exr(&fwd).unwrap(),
    );
    // the brightest pixel of the two-pass image is the caustic, far above anything forward-only
    // shows. Derivation: forward-only's brightest floor is under the light, I / h^2 = 12 / 2.6^2
    // = 1.8 W/m^2. The ball intercepts I pi R^2 / d^2 = 1.45 W (d = 2.55 m), about 1.3 W of
    // it transmitted, and the floor lies near its focus (1.5 R behind the centre), so the
    // caustic holds that flux in a spot of a few cm: tens of W/m^2 even averaged over a
    // 160-px pixel (about 2 cm on the floor). 3x leaves a wide margin (measured: 29 x)
    // for photon noise at 300k photons, and fails if the caustic is not drawn.
    let peak = |img: &arvo::image_io::Image| img.pixels.iter().map(|p| p.x).fold(0.0, f32::max);
    assert!(
        peak(&a) > 3.0 * peak(&b),
        "two-pass peak {} vs forward-only {}",
        peak(&a),
        peak(&b)
    );
    let darker = a
        .pixels
        .iter()
        .zip(&b.pixels)
        .filter(|(p, q)| p.x < q.x * 0.999)
        .count();
    assert_eq!(darker, 0, "the lightmap only adds light");
}

#[test]
fn diff_prints_the_metrics_as_json_and_refuses_mismatched_sizes() {
    let dir = temp_dir("diff");
    let scene = scenes().join("glass_ball.toml");
    let (a, b, small) = (dir.join("a.exr"), dir.join("b.exr"), dir.join("small.exr"));
    for (out, seed, width) in [(&a, "1", "48"), (&b, "2", "48"), (&small, "1", "32")] {
        let o = arvo(&[
            "render",
            scene.to_str().unwrap(),
            "-o",
            out.to_str().unwrap(),
            "--width",
            width,
            "--spp",
            "1",
            "--seed",
            seed,
            "--forward-only",
            "--quiet",
            "--aov",
            dir.join("aov").to_str().unwrap(),
        ]);
        assert!(o.status.success(), "{}", String::from_utf8_lossy(&o.stderr));
    }
    let mask = dir.join("aov/mask_diffuse.png");
    let o = arvo(&["diff", a.to_str().unwrap(), b.to_str().unwrap()]);
    let all: serde_json::Value = serde_json::from_slice(&o.stdout).unwrap();
    assert!(
        all["rmse"].as_f64().unwrap() > 0.0
            && (all["mean_ratio"].as_f64().unwrap() - 1.0).abs() < 0.05
    );
    assert_eq!(all["pixels"], 48 * 36);
    // the JSON is the library's metrics of the same two images, to the printed digits
    let want = arvo::metrics::compare(
        &arvo::image_io::read_exr(&a).unwrap(),
        &arvo::image_io::read_exr(&b).unwrap(),
        None,
    );
    let close = |key: &str, v: f64| {
        let got = all[key].as_f64().unwrap();
        assert!(
            (got - v).abs() <= 1e-9 * v.abs().max(1.0),
            "{key}: {got} vs {v}"
        );
    };
    close("rmse", want.rmse);
    close("relmse", want.relmse);
    close("mean_ratio", want.mean_ratio);
    let o = arvo(&["diff", a.to_str().unwrap(), a.to_str().unwrap()]);
    let same: serde_json::Value = serde_json::from_slice(&o.stdout).unwrap();
    assert_eq!(
        (
            same["rmse"].as_f64(),
            same["relmse"].as_f64(),
            same["mean_ratio"].as_f64()
        ),
        (Some(0.0), Some(0.0), Some(1.0))
    );
    // the 32-pixel render wrote the last mask: it does not fit the 48-pixel images
    let o = arvo(&[
        "diff",
        a.to_str().unwrap(),
        b.to_str().unwrap(),
        "--mask",
        mask.to_str().unwrap(),
    ]);
    assert_eq!(o.status.code(), Some(2));
    let o = arvo(&["diff", a.to_str().unwrap(), small.to_str().unwrap()]);
    assert_eq!(o.status.code(), Some(2));
    assert!(String::from_utf8_lossy(&o.stderr).contains("48x36"));
}

#[test]
fn every_example_scene_loads_and_renders_two_pass() {
    // Each scene in scenes/ (the ones the README and scenes/README.md show) loads and gives a
    // finite, non-black two-pass thumbnail (40 px wide, 1 spp, 20k photons) with the energy
    // ledger balanced: an example that stops loading after a format change fails here.
    let mut seen = 0;
    for entry in std::fs::read_dir(scenes()).unwrap() {
        let path = entry.unwrap().path();
        if path.extension().is_none_or(|e| e != "toml") {
            continue;
        }
        let overrides = arvo::scene::Overrides {
            width: Some(40),
            spp: Some(1),
            ..Default::default()
        };
        let s = arvo::scene::load_with(&path, &overrides)
            .unwrap_or_else(|e| panic!("{}: {e}", path.display()));
        let opts = arvo::light_pass::LightPassOptions {
            photons: 20_000,
            seed: 1,
            shard: (0, 1),
        };
        let r = arvo::render::two_pass(&s, &opts, &arvo::render::Silent).unwrap();
        let (inflow, outflow) = r.light_pass.expect("a light pass ran").ledger.totals();
        assert_eq!(inflow, outflow, "{}: energy balance", path.display());
        let px = &r.image.pixels;
        assert!(
            px.iter().all(|p| p.is_finite() && p.min_element() >= 0.0),
            "{}: a non-finite or negative pixel",
            path.display()
        );
        assert!(
            px.iter().any(|p| p.max_element() > 0.0),
            "{}: black",
            path.display()
        );
        seen += 1;
    }
    assert!(seen >= 12, "{seen} example scenes");
}

#[test]
fn a_time_budget_reports_its_choice_and_the_choice_makes_the_same_image() {
    // render --seconds picks photons, spp and light samples from probes and prints them; the
    // same flags given by hand must give the same bytes (the probes leave no trace). The
    // wall time is checked loosely (4x the budget: tests share the machine); how close it
    // lands is tools/time_budget.sh's to measure.
    let dir = temp_dir("seconds");
    for name in ["glass_ball", "cornell_glass"] {
        let scene = scenes().join(format!("{name}.toml"));
        let budgeted = dir.join(format!("{name}_t.exr"));
        let common = ["--width", "160"];
        let started = std::time::Instant::now();
        let mut args = vec![
            "render",
            scene.to_str().unwrap(),
            "-o",
            budgeted.to_str().unwrap(),
            "--seconds",
            "0.5",
        ];
        args.extend(common);
        let o = arvo(&args);
        let took = started.elapsed().as_secs_f64();
        let err = String::from_utf8_lossy(&o.stderr);
        assert!(o.status.success(), "{name}: {err}");
        assert!(took < 2.0, "{name}: --seconds 0.5 took {took:.2} s");
        let chose = err
            .lines()
            .find(|l| l.starts_with("--seconds 0.5: chose "))
            .unwrap_or_else(|| panic!("{name}: no choice reported: {err}"));
        let flag = |f: &str| {
            let rest =
                &chose[chose.find(f).unwrap_or_else(|| panic!("{f} in {chose}")) + f.len()..];
            rest.split_whitespace().next().unwrap().to_string()
        };
        let (photons, spp, light) = (flag("--photons "), flag("--spp "), flag("--light-samples "));
        let by_hand = dir.join(format!("{name}_h.exr"));
        let mut args = vec![
            "render",
            scene.to_str().unwrap(),
            "-o",
            by_hand.to_str().unwrap(),
            "--photons",
            &photons,
            "--spp",
            &spp,
            "--light-samples",
            &light,
            "--quiet",
        ];
        // a budget too short for wavefronts says so, and the same image needs it said again
        if chose.contains(" --no-wavefront") {
            args.push("--no-wavefront");
        }
        args.extend(common);
        assert!(arvo(&args).status.success());
        assert!(
            std::fs::read(&budgeted).unwrap() == std::fs::read(&by_hand).unwrap(),
            "{name}: {chose} made by hand differs"
        );
    }
}
