//! What the benchmarks share: the scenes they run on, the 1M-triangle knot among them.

#[path = "../../tools/knot_mesh.rs"]
mod knot_mesh;

use std::path::{Path, PathBuf};

/// Name that stands for the 1M-triangle knot: glass_knot's scene with its tube 1,008,000
/// triangles fine, written under `target/` on first use.
pub const KNOT_1M: &str = "knot_1m";

/// The scenes named on the command line (`cargo bench --bench NAME -- SCENE.toml ...`, or
/// `knot_1m`), or else `defaults` (names of example scenes, or `knot_1m`).
pub fn scenes(defaults: &[&str]) -> Vec<PathBuf> {
    let root = Path::new(env!("CARGO_MANIFEST_DIR"));
    let named: Vec<String> = std::env::args()
        .skip(1)
        .filter(|a| a.ends_with(".toml") || a == KNOT_1M)
        .collect();
    let resolve = |s: &str| match s {
        KNOT_1M => knot_1m(root),
        _ if s.ends_with(".toml") => PathBuf::from(s),
        _ => root.join(format!("scenes/{s}.toml")),
    };
    if named.is_empty() {
        defaults.iter().map(|s| resolve(s)).collect()
    } else {
        named.iter().map(|s| resolve(s)).collect()
    }
}

/// The 1M-triangle knot's scene file under `target/bench/`: glass_knot's scene, written anew
/// each time, and its mesh, written unless it is there already.
fn knot_1m(root: &Path) -> PathBuf {
    let dir = root.join("target/bench").join(KNOT_1M);
    let (scene, mesh) = (dir.join(format!("{KNOT_1M}.toml")), dir.join("knot.obj"));
    if !mesh.is_file() {
        // written beside and renamed, so an interrupted run leaves no partial mesh
        let part = dir.join("knot.obj.part");
        knot_mesh::write_knot(&part, 3500, 144).unwrap_or_else(|e| panic!("{part:?}: {e}"));
        std::fs::rename(&part, &mesh).unwrap_or_else(|e| panic!("{mesh:?}: {e}"));
    }
    let text = std::fs::read_to_string(root.join("scenes/glass_knot.toml"))
        .expect("scenes/glass_knot.toml");
    assert!(
        text.contains("meshes/knot.obj"),
        "glass_knot.toml no longer names its mesh"
    );
    std::fs::write(&scene, text.replace("meshes/knot.obj", "knot.obj"))
        .unwrap_or_else(|e| panic!("{scene:?}: {e}"));
    scene
}
