//! `arvo merge`: lightmaps of one scene added into one file.

use crate::args::MergeArgs;
use crate::check_output_dir;
use arvo::{Result, lightmap};

/// `arvo merge`: adds the input lightmaps exactly and writes the sum.
pub fn run(args: &MergeArgs) -> Result<()> {
    check_output_dir(&args.output)?;
    let lm = lightmap::merge_files(&args.inputs, &args.output)?;
    if !args.quiet {
        eprintln!(
            "wrote {} ({} photons from {} files)",
            args.output.display(),
            lm.photons,
            args.inputs.len()
        );
    }
    Ok(())
}
