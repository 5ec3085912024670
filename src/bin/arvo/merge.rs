//! `arvo merge`: lightmaps of one scene added into one file.

use crate::args::MergeArgs;
use crate::check_output_dir;
use arvo::{Error, Result, lightmap};

/// `arvo merge`: adds the input lightmaps exactly and writes the sum.
pub fn run(args: &MergeArgs) -> Result<()> {
    check_output_dir(&args.output)?;
    // the indirect parts beside the inputs merge the same way, when every input has one
    let beside: Vec<_> = args
        .inputs
        .iter()
        .map(|p| lightmap::indirect_path(p))
        .collect();
    let with = beside.iter().filter(|p| p.exists()).count();
    if with != 0 && with != beside.len() {
        // an input that is itself unreadable is the first thing to say
        for input in &args.inputs {
            lightmap::read(input)?;
        }
        let missing = args.inputs.iter().zip(&beside).find(|(_, b)| !b.exists());
        let (input, _) = missing.expect("some input lacks its indirect part");
        return Err(Error::input(
            input,
            format!(
                "has no indirect part ({}) while {with} other inputs have one: merge lightmaps made with the same [lightmap] indirect",
                lightmap::indirect_path(input).display()
            ),
        ));
    }
    let bars = crate::progress::Bars::new(args.quiet);
    let lm = lightmap::merge_files(&args.inputs, &args.output, &bars)?;
    if with > 0 {
        lightmap::merge_files(&beside, &lightmap::indirect_path(&args.output), &bars)?;
    }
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
