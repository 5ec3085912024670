//! The helper programs in `tools/`: `mean_exr` joins a reference rendered in parts into their
//! pixel-by-pixel mean, and refuses parts of different sizes (naming the file, writing
//! nothing).

mod common;

use arvo::image_io::{Image, read_exr, write};
use common::temp_dir;
use glam::Vec3A;
use std::path::Path;

/// Runs `mean_exr` with `args`.
fn mean_exr(args: &[&Path]) -> std::process::Output {
    std::process::Command::new(env!("CARGO_BIN_EXE_mean_exr"))
        .args(args)
        .output()
        .expect("run mean_exr")
}

/// A `w` x `h` image whose pixel i is `f(i)`.
fn image(w: u32, h: u32, f: impl Fn(usize) -> Vec3A) -> Image {
    let mut img = Image::new(w, h);
    for (i, p) in img.pixels.iter_mut().enumerate() {
        *p = f(i);
    }
    img
}

#[test]
fn mean_exr_averages_its_parts_pixel_by_pixel() {
    let dir = temp_dir("mean-exr");
    // values whose means are exact in f32, different per pixel and channel
    let parts = [1.0f32, 2.0, 6.0].map(|k| {
        image(3, 2, move |i| {
            Vec3A::new(k * i as f32, k + 0.5 * i as f32, 8.0 - k)
        })
    });
    let paths: Vec<_> = (0..3).map(|i| dir.join(format!("part{i}.exr"))).collect();
    for (part, path) in parts.iter().zip(&paths) {
        write(part, path, 0.0).unwrap();
    }
    let out = dir.join("mean.exr");
    let mut args = vec![out.as_path()];
    args.extend(paths.iter().map(|p| p.as_path()));
    let o = mean_exr(&args);
    assert!(o.status.success(), "{}", String::from_utf8_lossy(&o.stderr));
    let mean = read_exr(&out).unwrap();
    assert_eq!((mean.width, mean.height), (3, 2));
    for (i, p) in mean.pixels.iter().enumerate() {
        // the parts' k are 1, 2 and 6: mean 3
        let want = Vec3A::new(3.0 * i as f32, 3.0 + 0.5 * i as f32, 5.0);
        assert_eq!(*p, want, "pixel {i}");
    }
}

#[test]
fn mean_exr_refuses_parts_of_different_sizes_and_writes_nothing() {
    let dir = temp_dir("mean-exr-sizes");
    let (a, b) = (dir.join("a.exr"), dir.join("b.exr"));
    write(&image(4, 3, |_| Vec3A::ONE), &a, 0.0).unwrap();
    write(&image(3, 4, |_| Vec3A::ONE), &b, 0.0).unwrap();
    let out = dir.join("mean.exr");
    let o = mean_exr(&[&out, &a, &b]);
    assert_eq!(o.status.code(), Some(2));
    let err = String::from_utf8_lossy(&o.stderr);
    assert!(
        err.contains("b.exr") && err.contains("3 x 4") && err.contains("4 x 3"),
        "{err}"
    );
    assert!(!out.exists(), "a partial mean was written");
    // an output that is not EXR, and a part that is not an image, are refused alike
    let png = dir.join("mean.png");
    let o = mean_exr(&[&png, &a]);
    assert_eq!(o.status.code(), Some(2));
    assert!(String::from_utf8_lossy(&o.stderr).contains(".exr"));
    let bogus = dir.join("bogus.exr");
    std::fs::write(&bogus, b"not an image").unwrap();
    let o = mean_exr(&[&out, &a, &bogus]);
    assert_eq!(o.status.code(), Some(2));
    assert!(String::from_utf8_lossy(&o.stderr).contains("bogus.exr"));
    assert!(!out.exists() && !png.exists());
}
