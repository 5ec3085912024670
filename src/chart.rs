//! Log-log charts of error against time (plotters), as SVG and PNG, with a bundled font
//! (DejaVu Sans, `src/chart/DejaVuSans.LICENSE`) so no system font is needed.

use crate::error::{Error, Result};
use plotters::coord::Shift;
use plotters::prelude::*;
use std::path::Path;
use std::sync::Once;

static FONT: &[u8] = include_bytes!("chart/DejaVuSans.ttf");

/// One curve: a name and its (x, y) points, both positive.
pub struct Curve {
    /// Legend text.
    pub name: String,
    /// Points in drawing order.
    pub points: Vec<(f64, f64)>,
}

fn register_font() {
    static ONCE: Once = Once::new();
    ONCE.call_once(|| {
        let _ = plotters::style::register_font("sans-serif", FontStyle::Normal, FONT);
    });
}

fn draw<DB: DrawingBackend>(
    area: DrawingArea<DB, Shift>,
    title: &str,
    x_label: &str,
    y_label: &str,
    curves: &[Curve],
) -> std::result::Result<(), String> {
    let e = |err: DrawingAreaErrorKind<DB::ErrorType>| err.to_string();
    let all = || {
        curves
            .iter()
            .flat_map(|c| c.points.iter().copied())
            .filter(|p| p.0 > 0.0 && p.1 > 0.0 && p.0.is_finite() && p.1.is_finite())
    };
    let (x0, x1) = all().fold((f64::MAX, f64::MIN), |(a, b), p| (a.min(p.0), b.max(p.0)));
    let (y0, y1) = all().fold((f64::MAX, f64::MIN), |(a, b), p| (a.min(p.1), b.max(p.1)));
    if x0 > x1 {
        return Err("no positive points to chart".into());
    }
    area.fill(&WHITE).map_err(e)?;
    let mut chart = ChartBuilder::on(&area)
        .caption(title, ("sans-serif", 22))
        .margin(14)
        .x_label_area_size(44)
        .y_label_area_size(70)
        .build_cartesian_2d(
            (x0 / 1.5..x1 * 1.5).log_scale(),
            (y0 / 1.5..y1 * 1.5).log_scale(),
        )
        .map_err(e)?;
    chart
        .configure_mesh()
        .x_desc(x_label)
        .y_desc(y_label)
        .x_label_formatter(&|v| tick(*v))
        .y_label_formatter(&|v| tick(*v))
        .label_style(("sans-serif", 14))
        .draw()
        .map_err(e)?;
    for (i, c) in curves.iter().enumerate() {
        let colour = Palette99::pick(i).to_rgba();
        let pts: Vec<(f64, f64)> = c
            .points
            .iter()
            .copied()
            .filter(|p| p.0 > 0.0 && p.1 > 0.0)
            .collect();
        chart
            .draw_series(LineSeries::new(pts.clone(), colour.stroke_width(2)))
            .map_err(e)?
            .label(c.name.as_str())
            .legend(move |(x, y)| {
                PathElement::new(vec![(x, y), (x + 20, y)], colour.stroke_width(2))
            });
        chart
            .draw_series(pts.iter().map(|&p| Circle::new(p, 3, colour.filled())))
            .map_err(e)?;
    }
    chart
        .configure_series_labels()
        .position(SeriesLabelPosition::UpperRight)
        .label_font(("sans-serif", 14))
        .background_style(WHITE.mix(0.85))
        .border_style(BLACK)
        .draw()
        .map_err(e)?;
    area.present().map_err(e)
}

/// Writes the chart as `stem.svg` and `stem.png` (960 x 640) in `dir`.
pub fn write(
    dir: &Path,
    stem: &str,
    title: &str,
    x_label: &str,
    y_label: &str,
    curves: &[Curve],
) -> Result<()> {
    register_font();
    let (w, h) = (960u32, 640u32);
    let svg_path = dir.join(format!("{stem}.svg"));
    let mut svg = String::new();
    draw(
        SVGBackend::with_string(&mut svg, (w, h)).into_drawing_area(),
        title,
        x_label,
        y_label,
        curves,
    )
    .map_err(|m| Error::Encode {
        path: svg_path.clone(),
        message: m,
    })?;
    crate::image_io::write_atomically(&svg_path, |tmp| {
        std::fs::write(tmp, &svg).map_err(|e| Error::io(&svg_path, e))
    })?;
    let png_path = dir.join(format!("{stem}.png"));
    let mut buf = vec![0u8; (w * h * 3) as usize];
    draw(
        BitMapBackend::with_buffer(&mut buf, (w, h)).into_drawing_area(),
        title,
        x_label,
        y_label,
        curves,
    )
    .map_err(|m| Error::Encode {
        path: png_path.clone(),
        message: m,
    })?;
    let img = image::RgbImage::from_raw(w, h, buf).ok_or_else(|| Error::Encode {
        path: png_path.clone(),
        message: "bad buffer".into(),
    })?;
    crate::image_io::write_atomically(&png_path, |tmp| {
        img.save_with_format(tmp, image::ImageFormat::Png)
            .map_err(|e| Error::Encode {
                path: png_path.clone(),
                message: e.to_string(),
            })
    })
}

/// A tick's label: at most 3 significant digits and no float noise (a log axis's tick at
/// 0.30000000000000004 reads 0.3).
fn tick(v: f64) -> String {
    if v == 0.0 || !v.is_finite() {
        return format!("{v}");
    }
    let digits = (2 - v.abs().log10().floor() as i32).max(0) as usize;
    let s = format!("{v:.digits$}");
    match s.contains('.') {
        true => s.trim_end_matches('0').trim_end_matches('.').to_string(),
        false => s,
    }
}

#[cfg(test)]
mod tests {
    #[test]
    fn ticks_read_as_written() {
        let t = super::tick;
        assert_eq!(t(0.1 + 0.2), "0.3");
        assert_eq!(t(0.0001), "0.0001");
        assert_eq!(t(2.5), "2.5");
        assert_eq!(t(10.0), "10");
        assert_eq!(t(1234567.0), "1234567");
        assert_eq!(t(0.000123456), "0.000123");
    }
}
