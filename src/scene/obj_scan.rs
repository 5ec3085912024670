//! A line-by-line check of an OBJ file before tobj parses it, so a bad file is refused with
//! the line at fault: numbers that are not numbers, face indices out of range, faces too large
//! to triangulate well, and `mtllib` files that are not small regular files.

use std::path::Path;

/// Most vertices of one polygon: a fan of more slivers than this makes every ray that meets
/// the polygon test them all.
pub const MAX_FACE_VERTICES: usize = 1024;

/// Largest material library accepted (bytes).
pub const MAX_MTL_BYTES: u64 = 16 << 20;

/// Checks `text`, the OBJ at `path`; the error names the file and line.
pub fn scan(path: &Path, text: &str) -> Result<(), String> {
    let at = |line: usize, what: String| format!("{}, line {line}: {what}", path.display());
    let (mut positions, mut normals, mut texcoords) = (0i64, 0i64, 0i64);
    // the first face line whose largest index each kind reaches, checked once all are read
    let mut faces: Vec<(usize, i64, i64, i64)> = Vec::new();
    for (k, raw) in text.lines().enumerate() {
        let line = k + 1;
        let mut words = raw.split_whitespace();
        let Some(key) = words.next() else { continue };
        let rest: Vec<&str> = words.collect();
        match key {
            "v" | "vn" => {
                let ok = rest.len() >= 3 && rest[..3].iter().all(|w| w.parse::<f32>().is_ok());
                // (nan and inf parse: their triangles are skipped as degenerate, with a warning)
                if !ok {
                    return Err(at(line, format!("expected 3 numbers after {key}")));
                }
                if key == "v" {
                    positions += 1;
                } else {
                    normals += 1;
                }
            }
            "vt" => texcoords += 1,
            "f" => {
                if rest.len() < 3 {
                    return Err(at(line, "a face needs at least 3 vertices".into()));
                }
                if rest.len() > MAX_FACE_VERTICES {
                    return Err(at(
                        line,
                        format!(
                            "a face of {} vertices; at most {MAX_FACE_VERTICES} are supported (split it into smaller polygons)",
                            rest.len()
                        ),
                    ));
                }
                let mut most = (0i64, 0i64, 0i64);
                for w in &rest {
                    let mut parts = w.split('/');
                    let mut index = |count: i64| -> Result<i64, String> {
                        match parts.next() {
                            None | Some("") => Ok(0),
                            Some(p) => {
                                let i: i64 = p.parse().map_err(|_| {
                                    at(line, format!("face vertex {w:?}: expected v, v/vt, v//vn or v/vt/vn indices"))
                                })?;
                                // negative indices count back from the last one read so far
                                let absolute = if i < 0 { count + 1 + i } else { i };
                                if absolute < 1 {
                                    return Err(at(
                                        line,
                                        format!("face vertex {w:?}: index {i} refers to no vertex"),
                                    ));
                                }
                                Ok(absolute)
                            }
                        }
                    };
                    let (v, t, n) = (index(positions)?, index(texcoords)?, index(normals)?);
                    if v == 0 {
                        return Err(at(line, format!("face vertex {w:?} has no position index")));
                    }
                    most = (most.0.max(v), most.1.max(t), most.2.max(n));
                }
                faces.push((line, most.0, most.1, most.2));
            }
            "mtllib" => {
                for name in &rest {
                    check_mtl(&path.parent().unwrap_or(Path::new(".")).join(name))
                        .map_err(|m| at(line, m))?;
                }
            }
            _ => {}
        }
    }
    for (line, v, t, n) in faces {
        for (what, i, count) in [
            ("position", v, positions),
            ("texture", t, texcoords),
            ("normal", n, normals),
        ] {
            if i > count {
                return Err(at(
                    line,
                    format!("{what} index {i} is out of range: the file has {count}"),
                ));
            }
        }
    }
    Ok(())
}

/// A material library must be a regular file of at most `MAX_MTL_BYTES` (a missing one is
/// left to tobj, which goes on without materials).
fn check_mtl(mtl: &Path) -> Result<(), String> {
    let Ok(meta) = std::fs::metadata(mtl) else {
        return Ok(());
    };
    if !meta.is_file() {
        return Err(format!("mtllib {} is not a regular file", mtl.display()));
    }
    if meta.len() > MAX_MTL_BYTES {
        return Err(format!(
            "mtllib {} has {} bytes; at most {MAX_MTL_BYTES} are read",
            mtl.display(),
            meta.len()
        ));
    }
    Ok(())
}
