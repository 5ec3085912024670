//! Long hostile-input runs: `cargo run --release --bin fuzz -- [CASES] [SEED]` feeds CASES
//! mutated scene files (and a fifth as many OBJ and lightmap cases) to arvo in process and
//! prints the tally; exits 1 if any case panicked, produced non-finite pixels, ran over 10 s or
//! was rejected unclearly. The bounded run in `tests/fuzz.rs` uses the same harness.

#[path = "harness.rs"]
mod harness;

fn main() -> std::process::ExitCode {
    let mut args = std::env::args().skip(1);
    let cases: usize = args.next().and_then(|a| a.parse().ok()).unwrap_or(100_000);
    let seed: u64 = args.next().and_then(|a| a.parse().ok()).unwrap_or(1);
    let dir = std::env::temp_dir().join(format!("arvo-fuzz-{}", std::process::id()));
    std::fs::create_dir_all(&dir).expect("a temporary directory");
    let start = std::time::Instant::now();
    let t = harness::run(&dir, seed, (cases, cases / 5, cases / 5), &|m| {
        eprintln!("{m}")
    });
    let _ = std::fs::remove_dir_all(&dir);
    println!(
        "{} scene, {} OBJ and {} lightmap cases in {:.0} s: {} rendered, {} rejected cleanly, slowest {:.2} s, {} failures",
        t.scenes,
        t.objs,
        t.lightmaps,
        start.elapsed().as_secs_f64(),
        t.rendered,
        t.rejected,
        t.slowest.as_secs_f64(),
        t.failures.len()
    );
    for f in t.failures.iter().take(50) {
        println!("  {f}");
    }
    if t.failures.is_empty() {
        std::process::ExitCode::SUCCESS
    } else {
        std::process::ExitCode::FAILURE
    }
}
