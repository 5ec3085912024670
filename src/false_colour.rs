//! False-colour maps (viridis) and a labelled colour bar, for lightmap and difference images.

/// Viridis, sampled at five stops.
const STOPS: [[f32; 3]; 5] = [
    [68.0, 1.0, 84.0],
    [59.0, 82.0, 139.0],
    [33.0, 145.0, 140.0],
    [94.0, 201.0, 98.0],
    [253.0, 231.0, 37.0],
];

/// The false colour of `v` on a log scale spanning `decades` below `peak`; black for nothing.
pub fn log_colour(v: f32, peak: f32, decades: f32) -> [u8; 3] {
    if !(v > 0.0 && peak > 0.0) {
        return [0, 0, 0];
    }
    colour_at((((v / peak).log10() + decades) / decades).clamp(0.0, 1.0))
}

/// The false colour of `v` on a linear scale from 0 to `max`.
pub fn linear_colour(v: f32, max: f32) -> [u8; 3] {
    colour_at(if max > 0.0 && v.is_finite() {
        (v / max).clamp(0.0, 1.0)
    } else {
        0.0
    })
}

/// The colour at `t` in [0, 1] of the map.
pub fn colour_at(t: f32) -> [u8; 3] {
    let x = t * (STOPS.len() - 1) as f32;
    let i = (x as usize).min(STOPS.len() - 2);
    let f = x - i as f32;
    std::array::from_fn(|c| (STOPS[i][c] * (1.0 - f) + STOPS[i + 1][c] * f).round() as u8)
}

/// `img` with a colour bar below it, labelled `low` at its left end and `high` at its right.
pub fn with_colour_bar(img: &image::RgbImage, low: &str, high: &str) -> image::RgbImage {
    const GAP: u32 = 4;
    let width = img
        .width()
        .max(text_width(low) + text_width(high) + 4 * GAP);
    let bar_top = img.height() + 2 * GAP;
    let mut out = image::RgbImage::from_pixel(width, bar_top + 40, image::Rgb([24, 24, 24]));
    image::imageops::replace(&mut out, img, 0, 0);
    for i in 0..width - 2 * GAP {
        let c = image::Rgb(colour_at(i as f32 / (width - 2 * GAP - 1) as f32));
        for j in 0..12 {
            out.put_pixel(GAP + i, bar_top + j, c);
        }
    }
    draw_text(&mut out, GAP, bar_top + 18, low);
    draw_text(&mut out, width - GAP - text_width(high), bar_top + 18, high);
    out
}

/// 3x5 glyphs for the characters the colour bar's labels use (rows top-down, 3 bits each).
fn glyph(c: char) -> [u8; 5] {
    match c {
        '0' => [7, 5, 5, 5, 7],
        '1' => [2, 6, 2, 2, 7],
        '2' => [7, 1, 7, 4, 7],
        '3' => [7, 1, 7, 1, 7],
        '4' => [5, 5, 7, 1, 1],
        '5' => [7, 4, 7, 1, 7],
        '6' => [7, 4, 7, 5, 7],
        '7' => [7, 1, 1, 1, 1],
        '8' => [7, 5, 7, 5, 7],
        '9' => [7, 5, 7, 1, 7],
        '.' => [0, 0, 0, 0, 2],
        '-' => [0, 0, 7, 0, 0],
        '+' => [0, 2, 7, 2, 0],
        'e' => [0, 7, 7, 4, 7],
        'W' => [5, 5, 5, 7, 5],
        '/' => [1, 1, 2, 4, 4],
        'm' => [0, 0, 7, 7, 5],
        'x' => [0, 5, 2, 5, 0],
        ' ' => [0; 5],
        _ => [0; 5],
    }
}

const SCALE: u32 = 3;

fn text_width(s: &str) -> u32 {
    s.chars().count() as u32 * 4 * SCALE
}

fn draw_text(img: &mut image::RgbImage, x: u32, y: u32, s: &str) {
    for (k, c) in s.chars().enumerate() {
        for (row, bits) in glyph(c).iter().enumerate() {
            for col in 0..3 {
                if bits >> (2 - col) & 1 == 1 {
                    for dy in 0..SCALE {
                        for dx in 0..SCALE {
                            let (px, py) = (
                                x + (k as u32 * 4 + col) * SCALE + dx,
                                y + row as u32 * SCALE + dy,
                            );
                            if px < img.width() && py < img.height() {
                                img.put_pixel(px, py, image::Rgb([230, 230, 230]));
                            }
                        }
                    }
                }
            }
        }
    }
}
