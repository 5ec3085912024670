//! What the benchmarks share: the scenes they run on.

use std::path::PathBuf;

/// The scene files named on the command line (`cargo bench --bench NAME -- SCENE.toml ...`),
/// or else `defaults` (names of example scenes).
pub fn scenes(defaults: &[&str]) -> Vec<PathBuf> {
    let root = std::path::Path::new(env!("CARGO_MANIFEST_DIR"));
    let args: Vec<PathBuf> = std::env::args()
        .skip(1)
        .filter(|a| a.ends_with(".toml"))
        .map(Into::into)
        .collect();
    if args.is_empty() {
        defaults
            .iter()
            .map(|s| root.join(format!("scenes/{s}.toml")))
            .collect()
    } else {
        args
    }
}
