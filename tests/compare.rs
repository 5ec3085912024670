//! `arvo compare` and `arvo sweep` end to end; the compare page in a real headless browser.

mod common;

use common::{arvo, temp_dir};
use std::path::Path;
use std::process::Command;

fn scene() -> String {
    Path::new(env!("CARGO_MANIFEST_DIR"))
        .join("scenes/glass_ball.toml")
        .to_string_lossy()
        .into_owned()
}

/// Headless Chromium's DOM of `page` after its scripts ran, or None when no browser is installed.
fn dump_dom(page: &Path, hash: &str, profile: &Path) -> Option<String> {
    let chromium = ["chromium", "chromium-browser"].into_iter().find(|b| {
        Command::new(b)
            .arg("--version")
            .output()
            .is_ok_and(|o| o.status.success())
    })?;
    let url = format!("file://{}#{hash}", page.display());
    let out = Command::new(chromium)
        .args([
            "--headless",
            "--no-sandbox",
            "--disable-gpu",
            "--disable-quic",
            "--no-first-run",
            "--disable-background-networking",
            "--disable-component-update",
            "--disable-sync",
            "--virtual-time-budget=3000",
        ])
        .arg(format!("--user-data-dir={}", profile.display()))
        .args(["--dump-dom", &url])
        .output()
        .expect("run chromium");
    assert!(
        out.status.success(),
        "chromium failed: {}",
        String::from_utf8_lossy(&out.stderr)
    );
    Some(String::from_utf8_lossy(&out.stdout).into_owned())
}

#[test]
fn compare_writes_images_metrics_and_a_page_whose_wipe_slider_works() {
    let dir = temp_dir("compare");
    let out = dir.join("cmp");
    let o = arvo(&[
        "compare",
        &scene(),
        "--out",
        out.to_str().unwrap(),
        "--width",
        "64",
        "--reference-photons",
        "2000000",
        "--photons",
        "100000",
        "--quiet",
    ]);
    assert!(o.status.success(), "{}", String::from_utf8_lossy(&o.stderr));
    for f in [
        "forward.exr",
        "twopass.exr",
        "reference.exr",
        "forward.png",
        "twopass.png",
        "reference.png",
        "diff_abs_forward.png",
        "diff_abs_twopass.png",
        "diff_rel_forward.png",
        "diff_rel_twopass.png",
        "metrics.json",
        "index.html",
    ] {
        assert!(out.join(f).is_file(), "missing {f}");
    }
    let m: serde_json::Value =
        serde_json::from_str(&std::fs::read_to_string(out.join("metrics.json")).unwrap()).unwrap();
    for method in ["forward_only", "two_pass"] {
        for key in ["rmse", "relmse", "mean_ratio", "pixels"] {
            assert!(
                m[method]["diffuse"][key].is_number(),
                "{method}.diffuse.{key} in {m}"
            );
        }
    }
    // the caustic makes two-pass closer to the reference than forward-only
    assert!(
        m["two_pass"]["diffuse"]["rmse"].as_f64() < m["forward_only"]["diffuse"]["rmse"].as_f64()
    );
    let html = std::fs::read_to_string(out.join("index.html")).unwrap();
    assert!(
        !html.contains("src=\"http") && !html.contains("src=\"/"),
        "the page must be self-contained"
    );
    let page = out.join("index.html");
    let Some(dom) = dump_dom(&page, "wipe=25", &dir.join("profile-a")) else {
        // CI must check the page: .ci/run installs chromium and sets CI
        assert!(
            std::env::var_os("CI").is_none(),
            "CI is set but no chromium runs here: the compare page's browser check cannot be made (apt-get install chromium)"
        );
        eprintln!("skipped the browser check: no chromium installed (apt-get install chromium)");
        return;
    };
    // all 9 images decoded, the slider's input event moved the wipe to 25 %
    assert!(
        dom.contains("data-loaded=\"9/9\""),
        "images did not all load: {}",
        &dom[..dom.len().min(400)]
    );
    assert!(dom.contains("inset(0% 75% 0% 0%)"), "wipe not at 25 %");
    let dom = dump_dom(&page, "wipe=80&method=forward", &dir.join("profile-b")).unwrap();
    assert!(dom.contains("inset(0% 20% 0% 0%)"), "wipe not at 80 %");
    assert!(dom.contains(">80%<"));
}

#[test]
fn sweep_writes_csv_json_and_charts() {
    let dir = temp_dir("sweep");
    let out = dir.join("sw");
    let o = arvo(&[
        "sweep",
        &scene(),
        "--out",
        out.to_str().unwrap(),
        "--width",
        "48",
        "--max-seconds",
        "0.05",
        "--reference-photons",
        "500000",
        "--quiet",
    ]);
    assert!(o.status.success(), "{}", String::from_utf8_lossy(&o.stderr));
    let csv = std::fs::read_to_string(out.join("sweep.csv")).unwrap();
    let methods: std::collections::BTreeSet<&str> = csv
        .lines()
        .skip(1)
        .map(|l| l.split(',').next().unwrap())
        .collect();
    assert!(
        methods.contains("forward-only")
            && methods.contains("light tracing")
            && methods.contains("path tracing")
    );
    assert_eq!(
        methods.iter().filter(|m| m.starts_with("two-pass")).count(),
        6,
        "three fixed lightmap resolutions, wavefronts, the adaptive one and time budgets: {methods:?}"
    );
    assert!(methods.contains("two-pass (adaptive)") && methods.contains("two-pass (wavefront)"));
    // the time-budget curve's first run (250 ms) ends near its budget: probes, light pass
    // and eye pass within 2 s even on a busy machine
    let first = csv
        .lines()
        .find(|l| l.starts_with("two-pass (--seconds),250,ms,"))
        .expect("the time-budget curve's first run");
    let seconds: f64 = first.split(',').nth(3).unwrap().parse().unwrap();
    assert!(seconds > 0.0 && seconds < 2.0, "{first}");
    let json: serde_json::Value =
        serde_json::from_str(&std::fs::read_to_string(out.join("sweep.json")).unwrap()).unwrap();
    assert!(json["runs"].as_array().unwrap().len() >= 8);
    // adaptive against the best fixed resolution at its photon counts
    let rows = json["adaptive_vs_fixed"].as_array().unwrap();
    assert!(!rows.is_empty());
    for r in rows {
        let ratio = r["adaptive_bytes"].as_f64().unwrap() / r["fixed_bytes"].as_f64().unwrap();
        assert!((r["memory_ratio"].as_f64().unwrap() - ratio).abs() < 1e-9);
    }
    for f in [
        "chart.svg",
        "chart.png",
        "chart_caustic.svg",
        "chart_caustic.png",
        "chart_photons.svg",
        "chart_memory.png",
    ] {
        assert!(out.join(f).metadata().unwrap().len() > 1000, "{f}");
    }
    assert!(
        std::fs::read_to_string(out.join("chart.svg"))
            .unwrap()
            .contains("light tracing")
    );
}

#[test]
fn every_rendering_command_takes_the_same_image_options() {
    // render, compare and sweep all accept --width --height --spp --light-samples --seed
    // --exposure and the lightmap flags, with the same meaning: each writes 24 x 16 images
    let dir = temp_dir("image-options");
    let scene = scene();
    let image = [
        "--width",
        "24",
        "--height",
        "16",
        "--spp",
        "2",
        "--light-samples",
        "4",
        "--seed",
        "3",
        "--exposure",
        "0.5",
        "--fixed-texels",
        "--quiet",
    ];
    let size = |p: &std::path::Path| {
        let img = arvo::image_io::read_exr(p).unwrap_or_else(|e| panic!("{}: {e}", p.display()));
        (img.width, img.height)
    };
    let out = dir.join("r.exr");
    let mut args = vec![
        "render",
        &scene,
        "-o",
        out.to_str().unwrap(),
        "--photons",
        "20000",
    ];
    args.extend(image);
    let o = arvo(&args);
    assert!(
        o.status.success(),
        "render: {}",
        String::from_utf8_lossy(&o.stderr)
    );
    assert_eq!(size(&out), (24, 16));
    let cmp = dir.join("cmp");
    let mut args = vec![
        "compare",
        &scene,
        "--out",
        cmp.to_str().unwrap(),
        "--photons",
        "20000",
        "--reference-photons",
        "100000",
    ];
    args.extend(image);
    let o = arvo(&args);
    assert!(
        o.status.success(),
        "compare: {}",
        String::from_utf8_lossy(&o.stderr)
    );
    assert_eq!(size(&cmp.join("twopass.exr")), (24, 16));
    // the same seed gives compare's two-pass render the bytes render wrote
    assert_eq!(
        std::fs::read(cmp.join("twopass.exr")).unwrap(),
        std::fs::read(&out).unwrap(),
        "render and compare's two-pass image at the same options"
    );
    let sw = dir.join("sw");
    let mut args = vec![
        "sweep",
        &scene,
        "--out",
        sw.to_str().unwrap(),
        "--max-seconds",
        "0.01",
        "--two-pass-only",
        "--reference-photons",
        "100000",
    ];
    // the lightmap flags reach every curve: with --no-indirect the sweep's two-pass scenes
    // have no indirect light (glass_ball asks for it), so it judges them against the model
    args.extend(
        image
            .iter()
            .filter(|a| **a != "--fixed-texels" && **a != "--quiet"),
    );
    args.push("--no-indirect");
    let o = arvo(&args);
    let log = String::from_utf8_lossy(&o.stderr);
    assert!(o.status.success(), "sweep: {log}");
    assert_eq!(size(&sw.join("truth.exr")), (24, 16));
    assert!(log.contains("caustic pixels"), "{log}");
    assert!(!log.contains("indirect light on"), "{log}");
}

#[test]
fn the_inspect_page_opens_offline_and_shows_every_patch_of_both_parts() {
    let dir = temp_dir("inspect-page");
    let lm = dir.join("lm.exr");
    let o = arvo(&[
        "light",
        &scene(),
        "-o",
        lm.to_str().unwrap(),
        "--photons",
        "50000",
        "--quiet",
    ]);
    assert!(o.status.success(), "{}", String::from_utf8_lossy(&o.stderr));
    let out = dir.join("insp");
    let o = arvo(&[
        "inspect",
        lm.to_str().unwrap(),
        "--out",
        out.to_str().unwrap(),
        "--json",
    ]);
    assert!(o.status.success(), "{}", String::from_utf8_lossy(&o.stderr));
    let doc: serde_json::Value = serde_json::from_slice(&o.stdout).unwrap();
    let patches = doc["patches"].as_array().unwrap().len()
        + doc["indirect"]["patches"].as_array().unwrap().len();
    let html = std::fs::read_to_string(out.join("index.html")).unwrap();
    assert!(
        !html.contains("src=\"patch_") && !html.contains("http"),
        "the page must be self-contained"
    );
    assert_eq!(
        html.matches("<tr class=\"patch\">").count(),
        patches,
        "a row per patch"
    );
    assert!(html.contains("<h2>caustic part</h2>") && html.contains("<h2>indirect part</h2>"));
    let page = out.join("index.html");
    let Some(dom) = dump_dom(&page, "zoom=1", &dir.join("profile")) else {
        assert!(
            std::env::var_os("CI").is_none(),
            "CI is set but no chromium runs here: the inspect page's browser check cannot be made"
        );
        eprintln!("skipped the browser check: no chromium installed");
        return;
    };
    // every image decoded (two atlases, a thumbnail per patch, the zoomed one), no script
    // error, and the zoom opened on patch 1 through its click handler
    let images = 2 + patches + 1;
    assert!(
        dom.contains(&format!("data-loaded=\"{images}/{images}\"")),
        "{}",
        &dom[..dom.len().min(300)]
    );
    assert!(dom.contains("data-errors=\"0\""));
    assert!(dom.contains("id=\"zoom\" class=\"open\"") && dom.contains("caustic patch 1, large"));
}

#[test]
fn a_time_budget_run_of_a_sweep_leaves_the_scene_as_it_found_it() {
    // a short budget falls back to random photons (--no-wavefront) for its own run; the
    // sweep's next, longer budget must start from the scene's own wavefront setting again
    let mut s = common::scene(&common::floor_scene(0.05, common::BALL, 2.0));
    let before = s.light;
    assert_eq!(before.wavefront, arvo::scene::Wavefront::Auto);
    let (image, _) = arvo::sweep::Method::TimeBudget
        .render(&mut s, 250, 1)
        .unwrap_or_else(|e| panic!("{e}"));
    assert!(!image.pixels.is_empty());
    assert_eq!(s.light, before);
}

#[test]
fn a_short_time_budget_drops_default_wavefronts_but_not_asked_for_ones() {
    let text = common::floor_scene(0.05, common::BALL, 2.0);
    let choose = |s: &mut arvo::scene::Scene| {
        arvo::budget::choose(s, true, (None, None), 0.25, std::time::Instant::now())
            .unwrap_or_else(|e| panic!("{e}"))
    };
    let mut auto = common::scene(&text);
    assert!(
        choose(&mut auto).photons_only,
        "the default gives way to photons"
    );
    let mut asked = common::scene(&text);
    asked.light.wavefront = arvo::scene::Wavefront::On;
    assert!(!choose(&mut asked).photons_only, "--wavefront is kept");
}
