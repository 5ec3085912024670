//! Writes a (p, q) torus-knot tube as an OBJ with smooth vertex normals: the 200k+ triangle
//! mesh of `scenes/glass_knot.toml` (the benchmarks' 1M-triangle knot is the same tube, finer).
//!
//! Usage: `cargo run --release --bin gen_knot -- [OUT.obj] [SEGMENTS] [SIDES]`
//! (defaults: scenes/meshes/knot.obj, 1500, 72: 216,000 triangles).

#[path = "knot_mesh.rs"]
mod knot_mesh;

fn main() -> std::io::Result<()> {
    let args: Vec<String> = std::env::args().skip(1).collect();
    let out = args
        .first()
        .map_or("scenes/meshes/knot.obj", String::as_str);
    let segments: usize = args.get(1).and_then(|s| s.parse().ok()).unwrap_or(1500);
    let sides: usize = args.get(2).and_then(|s| s.parse().ok()).unwrap_or(72);
    knot_mesh::write_knot(std::path::Path::new(out), segments, sides)?;
    eprintln!(
        "wrote {out}: {} vertices, {} triangles",
        segments * sides,
        2 * segments * sides
    );
    Ok(())
}
