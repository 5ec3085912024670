//! A bounded hostile-input run (see `tools/fuzz/harness.rs`): mutated scene files, OBJ meshes
//! and lightmap files, every one ending in a finite image or one clean line naming the file;
//! no panic, no non-finite pixel, nothing over 10 s. `cargo run --release --bin fuzz` runs
//! longer.

#[path = "../tools/fuzz/harness.rs"]
mod harness;

mod common;

#[test]
fn mutated_scenes_meshes_and_lightmaps_fail_cleanly_or_render() {
    let dir = common::temp_dir("fuzz");
    let t = harness::run(&dir, 7, (1500, 400, 400), &|_| {});
    eprintln!(
        "{} scene, {} OBJ, {} lightmap cases: {} rendered, {} rejected, slowest {:.2} s",
        t.scenes,
        t.objs,
        t.lightmaps,
        t.rendered,
        t.rejected,
        t.slowest.as_secs_f64()
    );
    assert!(t.failures.is_empty(), "{:#?}", t.failures);
    // the cases reach both ends: some mutations still render, most are refused
    assert!(t.rendered > 50 && t.rejected > 500, "{t:?}");
}
