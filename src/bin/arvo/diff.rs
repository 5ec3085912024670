//! `arvo diff A.exr B.exr [--mask M.png]`: error metrics of one image against another.

use crate::args::DiffArgs;
use crate::progress::say;
use arvo::{Error, Result, image_io};

/// `arvo diff`: the metrics of image A against reference B, as JSON.
pub fn run(args: &DiffArgs) -> Result<()> {
    let (a, b) = (image_io::read_exr(&args.a)?, image_io::read_exr(&args.b)?);
    if (a.width, a.height) != (b.width, b.height) {
        return Err(Error::input(
            &args.a,
            format!(
                "is {}x{} but {} is {}x{}",
                a.width,
                a.height,
                args.b.display(),
                b.width,
                b.height
            ),
        ));
    }
    let mask = match &args.mask {
        Some(path) => {
            let (w, h, m) = arvo::aov::read_mask(path)?;
            if (w, h) != (a.width, a.height) {
                return Err(Error::input(
                    path,
                    format!("mask is {w}x{h}, images are {}x{}", a.width, a.height),
                ));
            }
            Some(m)
        }
        None => None,
    };
    let m = arvo::metrics::compare(&a, &b, mask.as_deref());
    say!(
        "{}",
        serde_json::to_string(&m).map_err(|e| Error::Input(e.to_string()))?
    );
    Ok(())
}
