//! The hostile-input harness: mutated scene files, OBJ meshes and lightmap EXRs fed to arvo in
//! process. Every case must end in an image with finite pixels or in one clean, one-line
//! rejection naming the file; a panic, a non-finite image, a run over `SLOW` or a message of
//! more than one line (or not naming the file) is a failure. Shared by `tests/fuzz.rs` (a
//! bounded run) and `tools/fuzz.rs` (long runs). The harness is deterministic in its seed.

use arvo::render::{Integrator, Lightmaps, Silent};
use rand::rngs::SmallRng;
use rand::{RngExt, SeedableRng};
use std::path::{Path, PathBuf};
use std::time::{Duration, Instant};

/// A case slower than this is a failure (the bar: nothing hangs).
pub const SLOW: Duration = Duration::from_secs(10);

/// What a run of cases found.
#[derive(Debug, Default)]
pub struct Tally {
    /// Cases run, per kind of input.
    pub scenes: usize,
    /// OBJ cases.
    pub objs: usize,
    /// Lightmap cases.
    pub lightmaps: usize,
    /// Cases that rendered (finite).
    pub rendered: usize,
    /// Cases rejected with a clean message.
    pub rejected: usize,
    /// Slowest case.
    pub slowest: Duration,
    /// What went wrong, one line each (empty: all good).
    pub failures: Vec<String>,
}

/// Numbers a mutation puts where a number was.
const SPECIALS: &[&str] = &[
    "0",
    "-1",
    "1e-45",
    "1e-20",
    "3e38",
    "-3e38",
    "1e19",
    "1e30",
    "nan",
    "inf",
    "-inf",
    "-0.0",
    "99999999999999999999",
    "4294967297",
    "0.5",
    "2",
    "1e6",
    "-1e5",
];

/// Values a mutation puts after an `=`.
const VALUES: &[&str] = &[
    "\"x\"",
    "[]",
    "[1.0, 2.0]",
    "[1e40, 0.0, 0.0]",
    "{}",
    "true",
    "-1",
    "1e400",
    "\"\"",
    "[nan, nan, nan]",
    "[0.0, 0.0, 0.0]",
    "[1e19, 1e19, 1e19]",
];

/// Type names a mutation swaps in.
const TYPES: &[&str] = &[
    "sphere",
    "quad",
    "plane",
    "box",
    "cylinder",
    "mesh",
    "sdf",
    "point",
    "spot",
    "directional",
    "diffuse",
    "mirror",
    "dielectric",
    "torus",
];

/// Keys a mutation inserts.
const KEYS: &[&str] = &[
    "radius",
    "texel_size",
    "photons",
    "spp",
    "width",
    "budget_mb",
    "noise_target",
    "adaptive",
    "intensity",
    "scale",
    "shutter",
    "aperture",
    "max_depth",
    "threshold",
    "exposure",
    "ior",
];

/// Seed scenes: every shape, light and material kind, small enough to render in milliseconds.
pub fn seed_scenes() -> Vec<String> {
    let head = "[render]\nwidth = 8\nheight = 6\nspp = 1\n[lightmap]\nphotons = 2000\ntexel_size = 0.05\n\
[camera]\nposition = [0.0, 1.0, 4.0]\nlook_at = [0.0, 0.5, 0.0]\nfov = 40.0\n\
[materials.white]\ntype = \"diffuse\"\nalbedo = [0.8, 0.8, 0.8]\n\
[materials.glass]\ntype = \"dielectric\"\nior = 1.5\nabsorption = [0.1, 0.2, 0.3]\n\
[materials.flint]\ntype = \"dielectric\"\nior = 1.6\nabbe = 30.0\n\
[materials.chrome]\ntype = \"mirror\"\nreflectance = [0.9, 0.9, 0.9]\n\
[[shapes]]\ntype = \"quad\"\nmaterial = \"white\"\norigin = [-2.0, 0.0, 2.0]\nedge_u = [4.0, 0.0, 0.0]\nedge_v = [0.0, 0.0, -4.0]\n";
    let bodies = [
        "[[shapes]]\ntype = \"sphere\"\nmaterial = \"glass\"\ncenter = [0.0, 0.5, 0.0]\nradius = 0.5\n\
[[lights]]\ntype = \"point\"\nposition = [1.0, 3.0, 1.0]\nintensity = [5.0, 5.0, 5.0]\n",
        "[[shapes]]\ntype = \"box\"\nmaterial = \"chrome\"\ncenter = [0.0, 0.5, 0.0]\nsize = [0.5, 0.5, 0.5]\nrotate = [0.0, 30.0, 0.0]\n\
[[lights]]\ntype = \"spot\"\nposition = [0.0, 3.0, 0.0]\nlook_at = [0.0, 0.0, 0.0]\nintensity = [9.0, 9.0, 9.0]\ncutoff_angle = 30.0\nbeam_width = 20.0\n",
        "[[shapes]]\ntype = \"cylinder\"\nmaterial = \"chrome\"\nbase = [0.0, 0.0, 0.0]\naxis = [0.0, 1.0, 0.0]\nradius = 0.4\nheight = 0.3\n\
[[lights]]\ntype = \"directional\"\ndirection = [0.3, -1.0, 0.1]\nirradiance = [2.0, 2.0, 2.0]\n",
        "[[shapes]]\ntype = \"sphere\"\nmaterial = \"flint\"\ncenter = [0.0, 0.5, 0.0]\nradius = 0.4\n\
[[shapes]]\ntype = \"plane\"\nmaterial = \"white\"\npoint = [0.0, 0.0, -2.0]\nnormal = [0.0, 0.0, 1.0]\n\
[[lights]]\ntype = \"sphere\"\ncenter = [0.0, 3.0, 0.0]\nradius = 0.2\nradiance = [20.0, 20.0, 20.0]\n",
        "[[shapes]]\ntype = \"sdf\"\nmaterial = \"glass\"\n[shapes.sdf]\nop = \"smooth_union\"\nradius = 0.1\n\
of = [{ op = \"translate\", offset = [0.0, 0.5, 0.0], child = { op = \"sphere\", radius = 0.3 } }, \
{ op = \"translate\", offset = [0.3, 0.6, 0.0], child = { op = \"box\", size = [0.3, 0.3, 0.3] } }]\n\
[[lights]]\ntype = \"quad\"\norigin = [-0.5, 2.5, -0.5]\nedge_u = [1.0, 0.0, 0.0]\nedge_v = [0.0, 0.0, 1.0]\nradiance = [2.0, 2.0, 2.0]\n",
        "[[shapes]]\ntype = \"mesh\"\nmaterial = \"glass\"\nfile = \"mesh.obj\"\nscale = [1.0, 1.0, 1.0]\ntranslate = [0.0, 0.2, 0.0]\n\
[[lights]]\ntype = \"point\"\nposition = [0.0, 3.0, 1.0]\nintensity = [5.0, 5.0, 5.0]\n",
        "[[shapes]]\ntype = \"sphere\"\nmaterial = \"glass\"\ncenter = [0.0, 0.5, 0.0]\nradius = 0.3\nmotion = { translate = [0.5, 0.0, 0.0] }\n\
[[lights]]\ntype = \"point\"\nposition = [1.0, 3.0, 1.0]\nintensity = [5.0, 5.0, 5.0]\n",
    ];
    let mut scenes: Vec<String> = bodies.iter().map(|b| format!("{head}{b}")).collect();
    // thin lens, shutter and adaptive texels on the first
    scenes.push(scenes[0].replace(
        "fov = 40.0\n",
        "fov = 40.0\nmodel = \"thin_lens\"\naperture = 0.05\nfocus_distance = 4.0\nshutter = [0.0, 1.0]\n",
    ).replace("texel_size = 0.05\n", "texel_size = 0.05\nadaptive = true\nbudget_mb = 4\n"));
    scenes
}

/// A small OBJ with vertex normals, texture coordinates, groups and a polygon.
pub const SEED_OBJ: &str = "# a cube, one face a pentagon\nmtllib cube.mtl\no cube\n\
v -0.3 0 -0.3\nv 0.3 0 -0.3\nv 0.3 0.6 -0.3\nv -0.3 0.6 -0.3\nv -0.3 0 0.3\nv 0.3 0 0.3\nv 0.3 0.6 0.3\nv -0.3 0.6 0.3\nv 0 0.7 0\n\
vn 0 0 -1\nvn 0 0 1\nvn 0 1 0\nvt 0 0\nvt 1 0\nvt 1 1\ng sides\nusemtl glass\n\
f 1/1/1 2/2/1 3/3/1 4/1/1\nf 5//2 8//2 7//2 6//2\nf 4//3 3//3 9//3 8//3 7//3\nf 1 5 6 2\nf 2 6 7 3\nf 1 4 8 5\n";

/// A mutation of `text`: one to three random edits of its lines, numbers, values and bytes.
pub fn mutate(text: &str, rng: &mut SmallRng, words: &[&str]) -> String {
    let mut lines: Vec<String> = text.lines().map(str::to_string).collect();
    for _ in 0..rng.random_range(1..=3) {
        if lines.is_empty() {
            lines.push(String::new());
        }
        let i = rng.random_range(0..lines.len());
        match rng.random_range(0..9) {
            0 | 1 => lines[i] = replace_number(&lines[i], rng),
            2 => {
                lines.remove(i);
            }
            3 => {
                let l = lines[i].clone();
                lines.insert(i, l);
            }
            4 => {
                if let Some((k, _)) = lines[i].split_once('=') {
                    lines[i] = format!("{k}= {}", VALUES[rng.random_range(0..VALUES.len())]);
                }
            }
            5 => {
                let key = words[rng.random_range(0..words.len())];
                let v = SPECIALS[rng.random_range(0..SPECIALS.len())];
                lines.insert(i, format!("{key} = {v}"));
            }
            6 => {
                if lines[i].contains("type = ") || lines[i].contains("op = ") {
                    let t = TYPES[rng.random_range(0..TYPES.len())];
                    let key = lines[i].split('=').next().unwrap_or("type ").to_string();
                    lines[i] = format!("{key}= \"{t}\"");
                }
            }
            7 => {
                let j = rng.random_range(0..lines.len());
                lines.swap(i, j);
            }
            _ => {
                let mut b = lines[i].clone().into_bytes();
                if !b.is_empty() {
                    let k = rng.random_range(0..b.len());
                    b[k] = rng.random_range(0x20..0x7f);
                }
                lines[i] = String::from_utf8_lossy(&b).into_owned();
            }
        }
    }
    let mut out = lines.join("\n");
    out.push('\n');
    if rng.random_range(0..20) == 0 {
        let cut = rng.random_range(0..out.len().max(1));
        out.truncate(out.floor_char_boundary(cut));
    }
    out
}

/// `line` with one of its numbers replaced by a special one.
fn replace_number(line: &str, rng: &mut SmallRng) -> String {
    let starts: Vec<usize> = line
        .char_indices()
        .filter(|&(k, c)| {
            (c.is_ascii_digit() || c == '-')
                && line[..k]
                    .chars()
                    .last()
                    .is_none_or(|p| !(p.is_ascii_alphanumeric() || p == '.' || p == '_'))
        })
        .map(|(k, _)| k)
        .collect();
    if starts.is_empty() {
        return line.to_string();
    }
    let s = starts[rng.random_range(0..starts.len())];
    let len = line[s..]
        .find(|c: char| !(c.is_ascii_alphanumeric() || c == '.' || c == '-' || c == '+'))
        .unwrap_or(line.len() - s);
    let special = SPECIALS[rng.random_range(0..SPECIALS.len())];
    format!("{}{special}{}", &line[..s], &line[s + len..])
}

/// Runs `f`, timing it; a panic becomes `Err(message)`.
fn guarded<T>(f: impl FnOnce() -> T + std::panic::UnwindSafe) -> (Result<T, String>, Duration) {
    let t = Instant::now();
    let r = std::panic::catch_unwind(f).map_err(|p| {
        p.downcast_ref::<&str>()
            .map(|s| s.to_string())
            .or_else(|| p.downcast_ref::<String>().cloned())
            .unwrap_or_default()
    });
    (r, t.elapsed())
}

/// Loads the scene at `path` and renders it small, two-pass, as the CLI would: Ok(true) for a
/// finite image, Ok(false) for a non-finite one, Err(message) for a rejection.
fn render_scene(path: &Path) -> Result<bool, String> {
    let scene = arvo::scene::load_with(path, &arvo::scene::Overrides::default())
        .map_err(|e| e.to_string())?;
    let mut scene = scene;
    // small whatever the file says: the run checks robustness, not the image
    scene.settings.width = scene.settings.width.min(8);
    scene.settings.height = scene.settings.height.min(6);
    scene.settings.spp = scene.settings.spp.min(2);
    scene.light.photons = scene.light.photons.min(2000);
    let r = arvo::render::render(&scene, &Integrator::TwoPass(Lightmaps::Shoot), &Silent)
        .map_err(|e| e.to_string())?;
    Ok(r.image.pixels.iter().all(|p| p.is_finite()))
}

/// Books one case's outcome; `file` is what a rejection must name.
fn book(
    tally: &mut Tally,
    what: &str,
    file: &Path,
    r: Result<Result<bool, String>, String>,
    t: Duration,
) {
    tally.slowest = tally.slowest.max(t);
    if t > SLOW {
        tally
            .failures
            .push(format!("{what}: took {:.1} s", t.as_secs_f64()));
    }
    match r {
        Err(panic) => tally.failures.push(format!("{what}: panic: {panic}")),
        Ok(Ok(true)) => tally.rendered += 1,
        Ok(Ok(false)) => tally.failures.push(format!("{what}: non-finite pixels")),
        Ok(Err(m)) => {
            tally.rejected += 1;
            let named = m.contains(&file.display().to_string());
            if m.lines().count() != 1 || !named || m.len() > 400 {
                tally
                    .failures
                    .push(format!("{what}: unclear rejection: {m:?}"));
            }
        }
    }
}

/// Runs `scenes` scene cases, `objs` OBJ cases and `lightmaps` lightmap cases from `seed` in
/// `dir`, reporting every `report` cases to `log`.
pub fn run(
    dir: &Path,
    seed: u64,
    (scenes, objs, lightmaps): (usize, usize, usize),
    log: &dyn Fn(&str),
) -> Tally {
    let hook = std::panic::take_hook();
    std::panic::set_hook(Box::new(|_| {}));
    let mut tally = Tally::default();
    let mut rng = SmallRng::seed_from_u64(seed);
    let seeds = seed_scenes();
    std::fs::write(dir.join("mesh.obj"), SEED_OBJ).expect("write the seed mesh");
    std::fs::write(dir.join("cube.mtl"), "newmtl glass\nKd 1 1 1\n").expect("write the mtl");
    let scene_path = dir.join("case.toml");
    for k in 0..scenes {
        let text = mutate(&seeds[k % seeds.len()], &mut rng, KEYS);
        std::fs::write(&scene_path, &text).expect("write a case");
        let (r, t) = guarded(|| render_scene(&scene_path));
        book(
            &mut tally,
            &format!("scene case {k} ({seed})"),
            &scene_path,
            r,
            t,
        );
        tally.scenes += 1;
        progress(k, scenes, "scene", log);
    }
    let mesh_scene = dir.join("mesh_case.toml");
    std::fs::write(&mesh_scene, seeds[5].replace("mesh.obj", "case.obj")).expect("write");
    let obj = dir.join("case.obj");
    let obj_words = [
        "v",
        "vn",
        "vt",
        "f",
        "mtllib /dev/zero",
        "mtllib .",
        "g",
        "o",
        "s 1",
        "usemtl x",
    ];
    for k in 0..objs {
        std::fs::write(&obj, mutate(SEED_OBJ, &mut rng, &obj_words)).expect("write a case");
        let (r, t) = guarded(|| render_scene(&mesh_scene));
        book(
            &mut tally,
            &format!("obj case {k} ({seed})"),
            &mesh_scene,
            r,
            t,
        );
        tally.objs += 1;
        progress(k, objs, "obj", log);
    }
    let lm = dir.join("case.exr");
    let lm_scene: PathBuf = dir.join("lm_scene.toml");
    if lightmaps > 0 {
        std::fs::write(&lm_scene, &seeds[7]).expect("write");
        let base = base_lightmap(&lm_scene, &dir.join("base.exr"));
        for k in 0..lightmaps {
            let mut bytes = base.clone();
            match rng.random_range(0..3) {
                0 => {
                    for _ in 0..rng.random_range(1..4) {
                        let i = rng.random_range(0..bytes.len());
                        bytes[i] ^= 1 << rng.random_range(0..8);
                    }
                }
                1 => bytes.truncate(rng.random_range(0..bytes.len())),
                _ => {
                    let i = rng.random_range(0..bytes.len().saturating_sub(8));
                    let v: u64 = rng.random();
                    bytes[i..i + 8].copy_from_slice(&v.to_le_bytes());
                }
            }
            std::fs::write(&lm, &bytes).expect("write a case");
            let (r, t) = guarded(|| render_with_lightmap(&lm_scene, &lm));
            book(
                &mut tally,
                &format!("lightmap case {k} ({seed})"),
                &lm,
                r,
                t,
            );
            tally.lightmaps += 1;
            progress(k, lightmaps, "lightmap", log);
        }
    }
    std::panic::set_hook(hook);
    tally
}

/// Reports every 1000th case.
fn progress(k: usize, n: usize, what: &str, log: &dyn Fn(&str)) {
    if (k + 1).is_multiple_of(1000) || k + 1 == n {
        log(&format!("{what} cases: {}/{n}", k + 1));
    }
}

/// The bytes of a lightmap of the scene at `scene`, written to `path`.
fn base_lightmap(scene: &Path, path: &Path) -> Vec<u8> {
    let s = arvo::scene::load(scene).expect("the seed scene loads");
    let opts = arvo::light_pass::LightPassOptions {
        photons: 20_000,
        seed: 1,
        shard: (0, 1),
    };
    let (lighting, _) = arvo::light_pass::run(&s, &opts, &|| {}).expect("light pass");
    arvo::lightmap::write(path, &lighting.lightmap, &lighting.layout).expect("write");
    std::fs::read(path).expect("read back")
}

/// Renders the scene at `scene` small with the lightmap at `lm`, as `render --lightmaps` would.
fn render_with_lightmap(scene: &Path, lm: &Path) -> Result<bool, String> {
    let mut s = arvo::scene::load(scene).map_err(|e| e.to_string())?;
    (s.settings.width, s.settings.height, s.settings.spp) = (8, 6, 1);
    let lighting =
        arvo::lightmap::read_for(lm, &s.layout, s.hash, false, false).map_err(|e| e.to_string())?;
    let r = arvo::render::render(
        &s,
        &Integrator::TwoPass(Lightmaps::Given {
            caustic: Box::new(lighting),
            indirect: None,
        }),
        &Silent,
    )
    .map_err(|e| e.to_string())?;
    Ok(r.image.pixels.iter().all(|p| p.is_finite()))
}
