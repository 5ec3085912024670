//! Writing a lightmap's EXR: its blocks ZIP-compressed on the run's threads and written in
//! increasing line order, a block that repeats the one before it taking that one's bytes.

use exr::block::chunk::{Chunk, CompressedBlock, CompressedScanLineBlock};
use exr::block::{BlockIndex, UncompressedBlock};
use exr::meta::{BlockDescription, header::Header};
use exr::prelude::*;
use std::path::Path;

/// Blocks compressed at once: enough to keep the run's threads busy, few enough that the
/// uncompressed ones (16 lines of a patch image each) stay small beside the lightmap.
const BLOCKS_AT_ONCE: usize = 32;

/// Writes `image` to `tmp`, its blocks compressed on the run's threads and written in
/// increasing line order (the bytes of a sequential write, at any thread count). A block whose
/// bytes repeat those of the block before it in its layer (rows of a patch that no light
/// reached) takes that block's compressed bytes instead of compressing them again: the same
/// bytes, as ZIP compression reads nothing but the block's.
pub(super) fn write(
    image: &Image<Layers<AnyChannels<FlatSamples>>>,
    tmp: &Path,
) -> exr::error::UnitResult {
    use exr::block::writer::ChunksWriter;
    use exr::image::write::layers::{LayersWriter, WritableLayers};
    use rayon::prelude::*;
    let headers = image.write().infer_meta_data();
    let layers = image.layer_data.create_writer(&headers);
    let file = std::io::BufWriter::new(std::fs::File::create(tmp)?);
    exr::block::write(file, headers, true, |meta, chunks| {
        let mut blocks = meta.collect_ordered_block_data(|block| {
            layers.extract_uncompressed_block(&meta.headers, block)
        });
        let repeats = |before: &UncompressedBlock, block: &UncompressedBlock| {
            let (a, b) = (before.index, block.index);
            meta.headers[b.layer].blocks == BlockDescription::ScanLines
                && (a.layer, a.level, a.pixel_size) == (b.layer, b.level, b.pixel_size)
                && before.data == block.data
        };
        // the last block of the window before, and the chunk written last
        let mut before: Option<UncompressedBlock> = None;
        let mut written: Option<(BlockIndex, Chunk)> = None;
        loop {
            let window: Vec<(usize, UncompressedBlock)> =
                blocks.by_ref().take(BLOCKS_AT_ONCE).collect();
            if window.is_empty() {
                return Ok(());
            }
            let repeat: Vec<bool> = (0..window.len())
                .map(|k| {
                    let previous = if k == 0 {
                        before.as_ref()
                    } else {
                        Some(&window[k - 1].1)
                    };
                    previous.is_some_and(|p| repeats(p, &window[k].1))
                })
                .collect();
            before = window.last().map(|(_, b)| b.clone());
            // a chunk is kept for the block after it only where that one repeats it (the
            // window's last, for the next window's first)
            let kept: Vec<bool> = (1..=window.len())
                .map(|k| repeat.get(k).copied().unwrap_or(true))
                .collect();
            let at: Vec<(usize, BlockIndex)> = window.iter().map(|(i, b)| (*i, b.index)).collect();
            let compressed: Vec<Option<exr::error::Result<Chunk>>> = (window.into_par_iter())
                .zip(repeat)
                .map(|((_, block), r)| (!r).then(|| zipped(block, &meta.headers, LEVEL)))
                .collect();
            for (((i, index), chunk), keep) in at.into_iter().zip(compressed).zip(kept) {
                let chunk = match (chunk, &written) {
                    (Some(chunk), _) => chunk?,
                    (None, Some((from, chunk))) => moved(chunk, from, &index),
                    (None, None) => unreachable!("the first block repeats none"),
                };
                if keep {
                    chunks.write_chunk(i, chunk.clone())?;
                    written = Some((index, chunk));
                } else {
                    chunks.write_chunk(i, chunk)?;
                }
            }
        }
    })
}

/// `chunk`, the scan-line block at `from`, as the block at `to` of the same bytes.
fn moved(chunk: &Chunk, from: &BlockIndex, to: &BlockIndex) -> Chunk {
    let mut chunk = chunk.clone();
    if let CompressedBlock::ScanLine(block) = &mut chunk.compressed_block {
        block.y_coordinate += to.pixel_position.y() as i32 - from.pixel_position.y() as i32;
    }
    chunk
}

/// ZIP's deflate level: 1, the fastest, where exr's own writer takes 4 (glass_ball's fixed
/// texels: 11.9 MB instead of 11.3 MB, for about 0.2 s less).
const LEVEL: u8 = 1;

/// `block` compressed as exr's ZIP does (bytes split into even and odd halves, each byte
/// stored as its difference to the one before, then zlib), at deflate `level`; raw where that
/// would not be smaller. Other compressions, tiles and big-endian machines go to exr.
fn zipped(block: UncompressedBlock, headers: &[Header], level: u8) -> exr::error::Result<Chunk> {
    let header = &headers[block.index.layer];
    let zip = header.compression == Compression::ZIP16 || header.compression == Compression::ZIP1;
    if !zip || header.blocks != BlockDescription::ScanLines || cfg!(target_endian = "big") {
        return block.compress_to_chunk(headers);
    }
    let raw = block.data;
    let mut packed = Vec::with_capacity(raw.len());
    packed.extend(raw.iter().step_by(2));
    packed.extend(raw.iter().skip(1).step_by(2));
    let mut previous = packed.first().copied().unwrap_or(0);
    for b in packed.iter_mut().skip(1) {
        let sample = *b;
        *b = sample.wrapping_sub(previous).wrapping_add(128);
        previous = sample;
    }
    let compressed = miniz_oxide::deflate::compress_to_vec_zlib(&packed, level);
    let y = block.index.pixel_position.y() as i32 + header.own_attributes.layer_position.y();
    Ok(Chunk {
        layer_index: block.index.layer,
        compressed_block: CompressedBlock::ScanLine(CompressedScanLineBlock {
            y_coordinate: y,
            compressed_pixels_le: if compressed.len() < raw.len() {
                compressed
            } else {
                raw
            },
        }),
    })
}

#[cfg(test)]
mod tests {
    use super::*;

    /// A layer of `h` lines, 40 pixels wide: an f32 and a u32 channel, zero but for the
    /// lines `lit` (a pattern there, and a u32 count).
    fn image(h: usize, lit: std::ops::Range<usize>) -> Image<Layers<AnyChannels<FlatSamples>>> {
        let w = 40;
        let value = |i: usize| match lit.contains(&(i / w)) {
            true => (i * 7919 % 1013) as f32 * 0.37,
            false => 0.0,
        };
        let f: Vec<f32> = (0..w * h).map(value).collect();
        let n: Vec<u32> = (0..w * h).map(|i| value(i) as u32).collect();
        let channels = vec![
            AnyChannel::new("R", FlatSamples::F32(f)),
            AnyChannel::new("count", FlatSamples::U32(n)),
        ];
        let layer = Layer::new(
            (w, h),
            LayerAttributes::named("patch_00000"),
            Encoding::SMALL_LOSSLESS,
            AnyChannels::sort(SmallVec::from_vec(channels)),
        );
        Image::from_layers(
            ImageAttributes::new(IntegerBounds::from_dimensions((w, h))),
            vec![layer],
        )
    }

    #[test]
    fn zip_at_level_four_is_exrs_own_zip() {
        use exr::image::write::layers::{LayersWriter, WritableLayers};
        let image = image(100, 20..37);
        let headers = image.write().infer_meta_data();
        let layers = image.layer_data.create_writer(&headers);
        let meta = exr::meta::MetaData {
            requirements: exr::meta::MetaData::validate(&headers, true).unwrap(),
            headers,
        };
        let blocks = meta.collect_ordered_block_data(|block| {
            layers.extract_uncompressed_block(&meta.headers, block)
        });
        let mut lit = 0;
        for (_, block) in blocks {
            lit += block.data.iter().any(|&b| b != 0) as usize;
            let ours = zipped(block.clone(), &meta.headers, 4).unwrap();
            let theirs = block.compress_to_chunk(&meta.headers).unwrap();
            assert_eq!(format!("{ours:?}"), format!("{theirs:?}"));
        }
        // blocks of light and of zeros were both compared
        assert!(lit >= 2, "{lit} blocks with light");
    }

    #[test]
    fn repeated_blocks_read_back_in_their_places() {
        // 16-line blocks: zeros (repeated), light on lines 40-52, zeros again, a short last one
        let image = image(150, 40..53);
        let dir = std::env::temp_dir().join(format!("arvo_zip_{}", std::process::id()));
        std::fs::create_dir_all(&dir).unwrap();
        let path = dir.join("layers.exr");
        write(&image, &path).unwrap();
        let read = exr::prelude::read()
            .no_deep_data()
            .largest_resolution_level()
            .all_channels()
            .all_layers()
            .all_attributes()
            .from_file(&path)
            .unwrap();
        // each block states its own first line, repeats too (the offsets alone would not tell)
        let file = std::io::BufReader::new(std::fs::File::open(&path).unwrap());
        let lines: Vec<i32> = (exr::block::read(file, true)
            .unwrap()
            .all_chunks(true)
            .unwrap())
        .map(|chunk| match chunk.unwrap().compressed_block {
            CompressedBlock::ScanLine(block) => block.y_coordinate,
            other => panic!("not a scan-line block: {other:?}"),
        })
        .collect();
        assert_eq!(lines, (0..150).step_by(16).collect::<Vec<i32>>());
        std::fs::remove_dir_all(&dir).unwrap();
        let (wrote, read) = (
            &image.layer_data[0].channel_data,
            &read.layer_data[0].channel_data,
        );
        for (a, b) in wrote.list.iter().zip(&read.list) {
            assert_eq!(a.name, b.name);
            assert_eq!(
                format!("{:?}", a.sample_data),
                format!("{:?}", b.sample_data)
            );
        }
    }
}
