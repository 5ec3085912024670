//! Stored lightmaps through the `arvo` binary: shards in any order and runs of other seeds
//! merge exactly, with fixed and adaptive texels; `inspect` reads the merges; the Slurm
//! job-array recipe merges to the single run byte for byte; a lightmap of another scene, or a
//! corrupt file, is refused; the scene hash tells scenes apart by an ulp.

mod common;

use common::{GOOD, arvo, light, scenes, temp_dir};
use std::path::{Path, PathBuf};

#[test]
fn many_shards_in_any_order_and_runs_of_other_seeds_merge_exactly() {
    let dir = temp_dir("merge-many");
    let scene = dir.join("good.toml");
    std::fs::write(&scene, GOOD).unwrap();
    let path = |name: &str| dir.join(format!("{name}.exr"));
    let shoot = |name: &str, extra: &[&str]| {
        let mut args = vec!["--photons", "100000"];
        args.extend_from_slice(extra);
        let o = light(&scene, &path(name), &args);
        assert!(o.status.success(), "{}", String::from_utf8_lossy(&o.stderr));
    };
    shoot("whole", &["--seed", "4"]);
    for i in 0..3 {
        shoot(
            &format!("s{i}"),
            &["--seed", "4", "--shard", &format!("{i}/3")],
        );
    }
    // three shards, merged out of order, are the whole run byte for byte
    let merge = |inputs: &[&str], out: &str| {
        let mut args = vec!["merge".to_string()];
        args.extend(
            inputs
                .iter()
                .map(|i| path(i).to_string_lossy().into_owned()),
        );
        args.extend([
            "-o".into(),
            path(out).to_string_lossy().into_owned(),
            "--quiet".into(),
        ]);
        arvo(&args.iter().map(String::as_str).collect::<Vec<_>>())
    };
    assert!(merge(&["s2", "s0", "s1"], "merged").status.success());
    assert_eq!(
        std::fs::read(path("whole")).unwrap(),
        std::fs::read(path("merged")).unwrap()
    );
    // a run of another seed adds its photons and every texel's flux quanta exactly
    shoot("other", &["--seed", "5"]);
    assert!(merge(&["whole", "other"], "seeds").status.success());
    let read = |name: &str| arvo::lightmap::read(&path(name)).unwrap().0;
    let (a, b, sum) = (read("whole"), read("other"), read("seeds"));
    assert_eq!(sum.photons, a.photons + b.photons);
    for t in 0..sum.quanta.len() {
        for c in 0..3 {
            assert_eq!(
                sum.quanta[t][c],
                a.quanta[t][c] + b.quanta[t][c],
                "texel {t}"
            );
        }
        assert_eq!(sum.counts[t], a.counts[t] + b.counts[t]);
    }
    assert_eq!(sum.batches.len(), 2, "both seeds' streams are recorded");
    // the same photons twice are refused, naming the file and the batches
    let o = merge(&["seeds", "s1"], "twice");
    let err = String::from_utf8_lossy(&o.stderr);
    assert_eq!(o.status.code(), Some(2), "{err}");
    assert!(
        err.contains("s1.exr") && err.contains("photon batches"),
        "{err}"
    );
}

#[test]
fn light_shards_merge_to_the_single_run_and_inspect_reads_them() {
    shards_merge_to_the_single_run("shards", &[]);
}

#[test]
fn adaptive_shards_merge_to_the_single_run_and_render_as_it() {
    let dir = shards_merge_to_the_single_run("adaptive-shards", &["--adaptive"]);
    let (_, patches, _) = arvo::lightmap::read(&dir.join("merged.exr")).unwrap();
    assert!(
        patches[0].meta.tree.is_some(),
        "the floor has adaptive texels"
    );
    // the stored adaptive lightmap renders exactly as the run that made it
    let scene = dir.join("scene.toml");
    let (direct, stored) = (dir.join("direct.exr"), dir.join("stored.exr"));
    for (out, extra) in [
        (
            &direct,
            vec!["--adaptive", "--photons", "100000", "--seed", "5"],
        ),
        (
            &stored,
            vec![
                "--seed",
                "5",
                "--lightmaps",
                dir.join("whole.exr").to_str().unwrap(),
            ],
        ),
    ] {
        let mut args = vec![
            "render",
            scene.to_str().unwrap(),
            "-o",
            out.to_str().unwrap(),
            "-q",
        ];
        args.extend(extra);
        let o = arvo(&args);
        assert!(o.status.success(), "{}", String::from_utf8_lossy(&o.stderr));
    }
    let (a, b) = (
        arvo::image_io::read_exr(&direct).unwrap(),
        arvo::image_io::read_exr(&stored).unwrap(),
    );
    assert_eq!(a.pixels, b.pixels);
    // a fixed lightmap does not merge with an adaptive one
    let fixed = dir.join("fixed.exr");
    let o = light(&scene, &fixed, &["--photons", "100000", "--seed", "9"]);
    assert!(o.status.success());
    let o = arvo(&[
        "merge",
        fixed.to_str().unwrap(),
        dir.join("a.exr").to_str().unwrap(),
        "-o",
        dir.join("mixed.exr").to_str().unwrap(),
    ]);
    assert_eq!(o.status.code(), Some(2));
    assert!(String::from_utf8_lossy(&o.stderr).contains("adaptive texels differ"));
    assert!(!dir.join("mixed.exr").exists());
    // --fixed-texels overrides a scene's adaptive = true
    let example = scenes().join("glass_ball.toml");
    for (flag, adaptive) in [("--fixed-texels", false), ("--seed=3", true)] {
        let out = dir.join(format!("example{adaptive}.exr"));
        let o = light(&example, &out, &["--photons", "20000", flag]);
        assert!(o.status.success(), "{}", String::from_utf8_lossy(&o.stderr));
        let (_, patches, _) = arvo::lightmap::read(&out).unwrap();
        assert_eq!(
            patches.iter().any(|p| p.meta.tree.is_some()),
            adaptive,
            "{flag}"
        );
    }
    // budgets: none at all, and one below the coarsest adaptive lightmap, are refused
    for (budget, message) in [("0", "lightmap.budget_mb"), ("0.000001", "below the")] {
        let o = light(&scene, &dir.join("b.exr"), &["--lightmap-budget", budget]);
        let err = String::from_utf8_lossy(&o.stderr);
        assert_eq!(o.status.code(), Some(2), "{err}");
        assert!(err.contains(message), "{budget}: {err}");
    }
}

/// Shoots `GOOD` whole and as two shards (with `flags`), merges the shards, checks the merge
/// equals the whole run and that `inspect` reads it; returns the directory.
fn shards_merge_to_the_single_run(name: &str, flags: &[&str]) -> PathBuf {
    let dir = temp_dir(name);
    let scene = dir.join("scene.toml");
    std::fs::write(&scene, GOOD).unwrap();
    let (whole, a, b, merged) = (
        dir.join("whole.exr"),
        dir.join("a.exr"),
        dir.join("b.exr"),
        dir.join("merged.exr"),
    );
    for (out, shard) in [(&whole, None), (&a, Some("0/2")), (&b, Some("1/2"))] {
        let mut extra: Vec<&str> = match shard {
            Some(s) => vec!["--photons", "100000", "--seed", "5", "--shard", s],
            None => vec!["--photons", "100000", "--seed", "5"],
        };
        extra.extend_from_slice(flags);
        let o = light(&scene, out, &extra);
        assert!(o.status.success(), "{}", String::from_utf8_lossy(&o.stderr));
    }
    let o = arvo(&[
        "merge",
        a.to_str().unwrap(),
        b.to_str().unwrap(),
        "-o",
        merged.to_str().unwrap(),
        "--quiet",
    ]);
    assert!(o.status.success(), "{}", String::from_utf8_lossy(&o.stderr));
    let (lw, pw, _) = arvo::lightmap::read(&whole).unwrap();
    let (lm, pm, _) = arvo::lightmap::read(&merged).unwrap();
    assert_eq!(lw, lm);
    for (x, y) in pw.iter().zip(&pm) {
        assert_eq!(x.meta, y.meta);
        assert!(
            x.irradiance
                .iter()
                .zip(&y.irradiance)
                .all(|(p, q)| p.to_array().map(f32::to_bits) == q.to_array().map(f32::to_bits))
        );
    }
    // merging a shard with itself repeats photons: refused
    let o = arvo(&[
        "merge",
        a.to_str().unwrap(),
        a.to_str().unwrap(),
        "-o",
        dir.join("twice.exr").to_str().unwrap(),
    ]);
    assert_eq!(o.status.code(), Some(2));
    assert!(String::from_utf8_lossy(&o.stderr).contains("not independent"));

    let o = arvo(&[
        "inspect",
        merged.to_str().unwrap(),
        "--json",
        "--out",
        dir.join("pngs").to_str().unwrap(),
    ]);
    assert!(o.status.success(), "{}", String::from_utf8_lossy(&o.stderr));
    let doc: serde_json::Value = serde_json::from_slice(&o.stdout).unwrap();
    assert_eq!(doc["photons"], 100000);
    let patches = doc["patches"].as_array().unwrap();
    assert_eq!(
        patches.len(),
        2,
        "one diffuse surface, the floor quad, two sides: {patches:?}"
    );
    assert_eq!(patches[0]["surface"], "shapes[0] quad, front");
    assert_eq!(patches[1]["surface"], "shapes[0] quad, back");
    assert_eq!(
        patches[1]["photons"], 0,
        "nothing lights the floor from below"
    );
    assert!(dir.join("pngs/atlas.png").exists() && dir.join("pngs/patch_00000.png").exists());
    let o = arvo(&["inspect", merged.to_str().unwrap()]);
    assert!(String::from_utf8_lossy(&o.stdout).contains("shapes[0] quad"));
    dir
}

#[test]
fn a_lightmap_of_another_scene_or_a_corrupt_file_is_refused() {
    let dir = temp_dir("refuse");
    let scene = dir.join("scene.toml");
    std::fs::write(&scene, GOOD).unwrap();
    let lm = dir.join("lm.exr");
    assert!(light(&scene, &lm, &["--photons", "20000"]).status.success());
    let other = dir.join("other.toml");
    std::fs::write(&other, GOOD.replace("radius = 0.5", "radius = 0.45")).unwrap();
    let out = dir.join("x.png");
    let o = arvo(&[
        "render",
        other.to_str().unwrap(),
        "-o",
        out.to_str().unwrap(),
        "--lightmaps",
        lm.to_str().unwrap(),
    ]);
    assert_eq!(o.status.code(), Some(2));
    assert!(String::from_utf8_lossy(&o.stderr).contains("made for another scene"));
    assert!(!out.exists());
    // --force accepts it when the layout still fits
    let o = arvo(&[
        "render",
        other.to_str().unwrap(),
        "-o",
        out.to_str().unwrap(),
        "--lightmaps",
        lm.to_str().unwrap(),
        "--force",
        "--quiet",
    ]);
    assert!(o.status.success(), "{}", String::from_utf8_lossy(&o.stderr));
    // merging lightmaps of different scenes
    let lm2 = dir.join("lm2.exr");
    assert!(
        light(&other, &lm2, &["--photons", "20000", "--seed", "3"])
            .status
            .success()
    );
    let o = arvo(&[
        "merge",
        lm.to_str().unwrap(),
        lm2.to_str().unwrap(),
        "-o",
        dir.join("m.exr").to_str().unwrap(),
    ]);
    assert_eq!(o.status.code(), Some(2));
    assert!(String::from_utf8_lossy(&o.stderr).contains("different scenes"));
    // truncated, garbage and foreign files
    let bytes = std::fs::read(&lm).unwrap();
    let truncated = dir.join("truncated.exr");
    std::fs::write(&truncated, &bytes[..bytes.len() / 2]).unwrap();
    let garbage = dir.join("garbage.exr");
    std::fs::write(&garbage, b"not an exr at all").unwrap();
    let frame = dir.join("frame.exr");
    assert!(
        arvo(&[
            "render",
            scene.to_str().unwrap(),
            "-o",
            frame.to_str().unwrap(),
            "--forward-only",
            "--quiet"
        ])
        .status
        .success()
    );
    for bad in [&truncated, &garbage, &frame, &dir.join("missing.exr")] {
        let o = arvo(&["inspect", bad.to_str().unwrap()]);
        let err = String::from_utf8_lossy(&o.stderr);
        assert_eq!(o.status.code(), Some(2), "{}: {err}", bad.display());
        assert!(
            err.contains(bad.file_name().unwrap().to_str().unwrap()) && !err.contains("panicked"),
            "{err}"
        );
        let o = arvo(&[
            "render",
            scene.to_str().unwrap(),
            "-o",
            out.to_str().unwrap(),
            "--lightmaps",
            bad.to_str().unwrap(),
        ]);
        assert_eq!(o.status.code(), Some(2));
    }
}

#[test]
fn the_slurm_job_array_recipe_merges_to_the_single_run_byte_for_byte() {
    // tools/slurm/'s scripts run here as Slurm would run them: three array tasks at once, each
    // with SLURM_ARRAY_TASK_ID (from 1, as `--array=1-3` numbers them), _MIN and _COUNT set,
    // then the merge-and-render job. The merged lightmap and its indirect part must be the
    // bytes of one `arvo light` of the same photons and seed, and the image must exist.
    let dir = temp_dir("slurm");
    let root = Path::new(env!("CARGO_MANIFEST_DIR"));
    let scene = scenes().join("glass_ball.toml");
    let out = dir.join("run");
    let job = |script: &str, task: Option<u32>| {
        let mut c = std::process::Command::new("bash");
        c.arg(root.join("tools/slurm").join(script))
            .env("ARVO", env!("CARGO_BIN_EXE_arvo"))
            .env("SCENE", &scene)
            .env("OUT", &out)
            .env("PHOTONS", "300000")
            .env("SEED", "5")
            .env("IMAGE", "image.png")
            .env("SLURM_CPUS_PER_TASK", "1");
        if let Some(t) = task {
            c.env("SLURM_ARRAY_TASK_ID", t.to_string())
                .env("SLURM_ARRAY_TASK_MIN", "1")
                .env("SLURM_ARRAY_TASK_COUNT", "3");
        }
        c
    };
    let tasks: Vec<_> = (1..=3)
        .map(|t| {
            job("light-array.sbatch", Some(t))
                .spawn()
                .expect("bash runs the array task")
        })
        .collect();
    for mut t in tasks {
        assert!(t.wait().unwrap().success(), "an array task failed");
    }
    let o = job("merge-render.sbatch", None).output().unwrap();
    assert!(
        o.status.success(),
        "merge job: {}",
        String::from_utf8_lossy(&o.stderr)
    );
    let whole = dir.join("whole.exr");
    let o = light(&scene, &whole, &["--photons", "300000", "--seed", "5"]);
    assert!(o.status.success(), "{}", String::from_utf8_lossy(&o.stderr));
    for (merged, single) in [
        (out.join("light.exr"), whole.clone()),
        (
            out.join("light.indirect.exr"),
            dir.join("whole.indirect.exr"),
        ),
    ] {
        assert!(
            std::fs::read(&merged).unwrap() == std::fs::read(&single).unwrap(),
            "{} differs from {}",
            merged.display(),
            single.display()
        );
    }
    assert!(out.join("image.png").exists());
}

#[test]
fn the_scene_hash_tells_apart_an_ulp_a_corner_normal_and_a_material() {
    // a glass triangle with corner normals over GOOD's floor: the hash is the same for the
    // same scene, and changes with one ulp of a vertex, with one corner normal, with the
    // triangle's material (another glass of the same make) and with one ulp of the sphere's
    // radius
    let dir = temp_dir("scene-hash");
    let obj = |x0: &str, n0: &str| {
        format!(
            "v {x0} 1 0\nv 0.5 1 0\nv 0 1 0.5\nvn {n0} 1 0\nvn 0 1 0\nvn 0 1 0\nf 1//1 2//2 3//3\n"
        )
    };
    let hash = |name: &str, x0: &str, n0: &str, material: &str, scene: &str| {
        std::fs::write(dir.join(format!("{name}.obj")), obj(x0, n0)).unwrap();
        let mesh = format!(
            "[[shapes]]\ntype = \"mesh\"\nmaterial = \"{material}\"\nfile = \"{name}.obj\"\n"
        );
        let path = dir.join(format!("{name}.toml"));
        std::fs::write(&path, format!("{scene}{mesh}")).unwrap();
        arvo::scene::load(&path)
            .unwrap_or_else(|e| panic!("{e}"))
            .hash
    };
    // a second glass, the same as the first: only the triangle's material index changes
    let good = format!("{GOOD}[materials.glass2]\ntype = \"dielectric\"\nior = 1.5\n");
    let good = good.as_str();
    let base = hash("base", "0.25", "0", "glass", good);
    assert_eq!(hash("again", "0.25", "0", "glass", good), base);
    let ulp = f32::from_bits(0.25f32.to_bits() + 1).to_string();
    let changed = [
        hash("ulp", &ulp, "0", "glass", good),
        hash("normal", "0.25", "0.125", "glass", good),
        hash("material", "0.25", "0", "glass2", good),
        hash(
            "radius",
            "0.25",
            "0",
            "glass",
            &good.replace("radius = 0.5", "radius = 0.50000006"),
        ),
    ];
    for (what, h) in ["vertex ulp", "normal", "material", "radius ulp"]
        .iter()
        .zip(changed)
    {
        assert_ne!(h, base, "{what}");
    }
}
