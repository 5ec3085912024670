//! What a sweep writes: `sweep.csv`, `sweep.json`, the references and caustic mask it used, and
//! log-log charts.

use super::{Run, Sweep, curves};
use crate::error::{Error, Result};
use std::path::Path;

/// Writes `sweep.csv`, `sweep.json`, `chart.svg` and `chart.png` (relative MSE against the
/// truth on diffuse pixels, against time) and `chart_caustic.*` (against the model on caustic
/// pixels) into `dir`.
pub fn write(sweep: &Sweep, dir: &Path, title: &str) -> Result<()> {
    std::fs::create_dir_all(dir).map_err(|e| Error::io(dir, e))?;
    crate::image_io::write(&sweep.truth, &dir.join("truth.exr"), 0.0)?;
    crate::image_io::write(&sweep.model, &dir.join("model.exr"), 0.0)?;
    crate::aov::write_mask(&sweep.caustic, sweep.width, &dir.join("mask_caustic.png"))?;
    let mut csv = String::from("method,budget,unit,seconds,lightmap_bytes");
    for reference in ["truth", "model"] {
        for region in ["diffuse", "caustic"] {
            for m in ["rmse", "relmse", "mean_ratio"] {
                csv += &format!(",{reference}_{region}_{m}");
            }
        }
    }
    csv.push('\n');
    for r in &sweep.runs {
        csv += &format!(
            "{},{},{},{:.4},{}",
            r.method, r.budget, r.unit, r.seconds, r.lightmap_bytes
        );
        for e in [&r.truth, &r.model] {
            for m in [&e.diffuse, &e.caustic] {
                csv += &format!(",{:.6e},{:.6e},{:.5}", m.rmse, m.relmse, m.mean_ratio);
            }
        }
        csv.push('\n');
    }
    let csv_path = dir.join("sweep.csv");
    crate::image_io::write_atomically(&csv_path, |tmp| {
        std::fs::write(tmp, &csv).map_err(|e| Error::io(&csv_path, e))
    })?;
    let json = serde_json::to_string_pretty(sweep).map_err(|e| Error::Input(e.to_string()))?;
    let json_path = dir.join("sweep.json");
    crate::image_io::write_atomically(&json_path, |tmp| {
        std::fs::write(tmp, &json).map_err(|e| Error::io(&json_path, e))
    })?;
    type Pick = fn(&Run) -> (f64, f64);
    let charts: [(&str, &str, &str, &str, Pick); 4] = [
        (
            "chart",
            "error on diffuse pixels vs the truth",
            "wall-clock seconds (whole render)",
            "relative MSE",
            |r| (r.seconds, r.truth.diffuse.relmse),
        ),
        (
            "chart_caustic",
            "error on caustic pixels vs the model",
            "wall-clock seconds (whole render)",
            "relative MSE",
            |r| (r.seconds, r.model.caustic.relmse),
        ),
        (
            "chart_photons",
            "two-pass error on caustic pixels vs the model",
            "photons",
            "relative MSE",
            |r| (r.budget as f64, r.model.caustic.relmse),
        ),
        (
            "chart_memory",
            "two-pass lightmap memory",
            "photons",
            "lightmap MB",
            |r| (r.budget as f64, r.lightmap_bytes as f64 / (1 << 20) as f64),
        ),
    ];
    for (stem, what, x, y, pick) in charts {
        let two_pass_only = stem == "chart_photons" || stem == "chart_memory";
        let curves: Vec<crate::chart::Curve> = curves(&sweep.runs)
            .into_iter()
            .filter(|kind| !two_pass_only || kind.counts_light())
            .map(|kind| crate::chart::Curve {
                points: sweep
                    .runs
                    .iter()
                    .filter(|r| r.kind == kind)
                    .map(pick)
                    .collect(),
                name: kind.name(),
            })
            .collect();
        crate::chart::write(dir, stem, &format!("{title}: {what}"), x, y, &curves)?;
    }
    Ok(())
}
