//! Images computed pixel by pixel in parallel over square tiles.

use crate::image_io::Image;
use glam::Vec3A;
use rayon::prelude::*;

/// Side of the square tiles an image is split into for the thread pool.
pub const TILE: u32 = 32;

/// Number of tiles of a `width` x `height` image (the unit of progress).
pub fn tile_count(width: u32, height: u32) -> u64 {
    width.div_ceil(TILE) as u64 * height.div_ceil(TILE) as u64
}

/// The image whose pixel (x, y) is `pixel(x, y)`, computed in parallel; `tile_done` is called
/// once per finished tile. Deterministic when `pixel` is: tiles only split the work.
pub fn render(
    width: u32,
    height: u32,
    tile_done: &(dyn Fn() + Sync),
    pixel: impl Fn(u32, u32) -> Vec3A + Sync,
) -> Image {
    let tiles: Vec<(u32, u32)> = (0..height.div_ceil(TILE))
        .flat_map(|ty| (0..width.div_ceil(TILE)).map(move |tx| (tx, ty)))
        .collect();
    let done: Vec<Vec<Vec3A>> = tiles
        .par_iter()
        .map(|&(tx, ty)| {
            let mut out = Vec::with_capacity((TILE * TILE) as usize);
            for y in ty * TILE..((ty + 1) * TILE).min(height) {
                for x in tx * TILE..((tx + 1) * TILE).min(width) {
                    out.push(pixel(x, y));
                }
            }
            tile_done();
            out
        })
        .collect();
    let mut image = Image::new(width, height);
    for (&(tx, ty), px) in tiles.iter().zip(&done) {
        let tw = ((tx + 1) * TILE).min(width) - tx * TILE;
        for (k, &v) in px.iter().enumerate() {
            let (x, y) = (tx * TILE + k as u32 % tw, ty * TILE + k as u32 / tw);
            image.pixels[(y * width + x) as usize] = v;
        }
    }
    image
}
