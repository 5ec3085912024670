//! Materials from an OBJ's MTL library (`material = "mtl"`): each must give exactly what the
//! same material written in the scene file gives, and what arvo does not use is named.

mod common;

use common::{scene, temp_dir};

/// A 2 x 2 m quad (two triangles, "Quad") and an icosphere-like UV sphere of radius 0.3 at
/// 0.8 m ("Ball"), written with `mtl` as their library into `dir`; returns the OBJ's path.
fn write_obj(dir: &std::path::Path, mtl: &str) -> std::path::PathBuf {
    let mut obj = String::from(
        "mtllib lib.mtl\ng quad\nusemtl Quad\nv -1 0 -1\nv 1 0 -1\nv 1 0 1\nv -1 0 1\nf 1 4 3\nf 1 3 2\ng ball\nusemtl Ball\n",
    );
    let (nu, nv) = (32, 16);
    for i in 0..=nv {
        let th = std::f64::consts::PI * i as f64 / nv as f64;
        for j in 0..nu {
            let ph = std::f64::consts::TAU * j as f64 / nu as f64;
            obj += &format!(
                "v {} {} {}\n",
                0.3 * th.sin() * ph.cos(),
                0.8 + 0.3 * th.cos(),
                0.3 * th.sin() * ph.sin()
            );
        }
    }
    let at = |i: usize, j: usize| 5 + i * nu + j % nu;
    for i in 0..nv {
        for j in 0..nu {
            if i > 0 {
                obj += &format!("f {} {} {}\n", at(i, j), at(i, j + 1), at(i + 1, j + 1));
            }
            if i < nv - 1 {
                obj += &format!("f {} {} {}\n", at(i, j), at(i + 1, j + 1), at(i + 1, j));
            }
        }
    }
    std::fs::write(dir.join("lib.mtl"), mtl).unwrap();
    let path = dir.join("model.obj");
    std::fs::write(&path, obj).unwrap();
    path
}

/// The scene around the model: a point light 2 m up, and `materials` (TOML) for `material`.
fn scene_text(obj: &std::path::Path, material: &str, materials: &str) -> String {
    format!(
        "[render]\nwidth = 24\nheight = 24\nspp = 1\n[lightmap]\ntexel_size = 0.02\nindirect = false\n[camera]\nposition = [0.0, 2.5, 2.5]\nlook_at = [0.0, 0.0, 0.0]\nfov = 40.0\n{materials}\n[[shapes]]\ntype = \"mesh\"\nmaterial = \"{material}\"\nfile = {:?}\n[[lights]]\ntype = \"point\"\nposition = [0.0, 2.0, 0.0]\nintensity = [1.0, 1.0, 1.0]\n",
        obj.display().to_string()
    )
}

const MTL: &str = "# as a modelling tool writes it\nnewmtl Quad\nNs 10\nKa 1 1 1\nKd 0.5 0.25 0.125\nKs 0 0 0\nillum 2\nmap_Kd albedo.png\n\nnewmtl Ball\nKd 0 0 0\nKs 1 1 1\nNi 1.5\nd 0.0\nillum 7\nKe 0 0 0\n";

#[test]
fn mtl_materials_render_as_the_same_materials_written_in_the_scene() {
    // the quad's Kd and the ball's glass (illum 7, Ni 1.5) from the MTL, against a scene
    // file that names the same materials for each part (two OBJ shapes stand for the two
    // groups): the same caustic flux to the quantum and the same image bytes
    let dir = temp_dir("mtl");
    let obj = write_obj(&dir, MTL);
    let from_mtl = common::photon_scene(&scene_text(&obj, "mtl", ""));
    // the same geometry split by hand: each group as its own OBJ with a scene material
    let text = std::fs::read_to_string(&obj).unwrap();
    let ball_at = text.find("g ball").unwrap();
    let quad_obj = dir.join("quad.obj");
    std::fs::write(&quad_obj, &text[..ball_at]).unwrap();
    let mut ball = text[..text.find("g quad").unwrap()].to_string();
    ball += &text[text.find("v -1 0 -1").unwrap()..text.find("f 1 4 3").unwrap()];
    ball += &text[ball_at..];
    let ball_obj = dir.join("ball.obj");
    std::fs::write(&ball_obj, ball).unwrap();
    let by_hand = common::photon_scene(&format!(
        "{}[[shapes]]\ntype = \"mesh\"\nmaterial = \"glass\"\nfile = {:?}\n",
        scene_text(
            &quad_obj,
            "white",
            "[materials.white]\ntype = \"diffuse\"\nalbedo = [0.5, 0.25, 0.125]\n[materials.glass]\ntype = \"dielectric\"\nior = 1.5\n"
        ),
        ball_obj.display().to_string()
    ));
    let (a, a_ledger) = common::shoot(&from_mtl, 200_000, 1, (0, 1));
    let (b, b_ledger) = common::shoot(&by_hand, 200_000, 1, (0, 1));
    assert!(a_ledger.deposited[0] > 0, "the glass ball throws a caustic");
    assert_eq!(a_ledger.totals(), b_ledger.totals());
    // every photon takes the same path: the caustic flux is the same to the quantum (the one
    // mesh object's texels are laid out over all its triangles, so they are not compared
    // texel by texel), and the direct light gives the same image bytes
    assert_eq!(a_ledger.deposited, b_ledger.deposited);
    let flux =
        |l: &arvo::lightmap::Lighting| l.lightmap.quanta.iter().map(|q| q[0] as u128).sum::<u128>();
    assert_eq!(flux(&a), flux(&b));
    assert!(
        common::render(&from_mtl).pixels == common::render(&by_hand).pixels,
        "the same forward-only image"
    );
}

#[test]
fn unsupported_mtl_statements_are_named_by_file_and_line_and_scene_materials_override() {
    let dir = temp_dir("mtl-warn");
    let obj = write_obj(&dir, MTL);
    let s = scene(&scene_text(&obj, "mtl", ""));
    let lib = dir.join("lib.mtl").display().to_string();
    for (line, key) in [(8, "map_Kd"), (16, "Ke")] {
        let want = format!("{lib}:{line}: MTL statement `{key}` is not supported");
        assert!(
            s.warnings.iter().any(|w| w.contains(&want)),
            "{want} in {:?}",
            s.warnings
        );
    }
    assert_eq!(
        s.warnings
            .iter()
            .filter(|w| w.contains("MTL statement"))
            .count(),
        2
    );
    // a scene material named as the MTL's overrides it: the ball becomes a mirror
    let mirror = scene(&scene_text(
        &obj,
        "mtl",
        "[materials.Ball]\ntype = \"mirror\"\nreflectance = [0.9, 0.9, 0.9]\n",
    ));
    assert!(
        mirror
            .materials
            .iter()
            .any(|m| matches!(m, arvo::scene::Material::Mirror { .. }))
    );
    assert!(
        !mirror
            .materials
            .iter()
            .any(|m| matches!(m, arvo::scene::Material::Dielectric { .. }))
    );
}
