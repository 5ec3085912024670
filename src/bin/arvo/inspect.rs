//! `arvo inspect`: what a lightmap file holds, as a table or JSON, and false-colour PNGs.

use crate::args::InspectArgs;
use crate::progress::say;
use arvo::lightmap::{self, inspect};
use arvo::{Error, Result};

/// `arvo inspect`: prints a row per patch; with --out, writes a PNG per patch and an atlas.
pub fn run(args: &InspectArgs) -> Result<()> {
    let (lm, patches, header) = lightmap::read(&args.lightmap)?;
    let rows = inspect::summarize(&lm, &patches);
    if args.json {
        let doc = inspect::json(&args.lightmap, &lm, &header, &rows);
        let text = serde_json::to_string_pretty(&doc).map_err(|e| Error::Input(e.to_string()))?;
        say!("{text}");
    } else {
        say!("{}", inspect::table(&args.lightmap, &lm, &header, &rows));
        let beside = lightmap::indirect_path(&args.lightmap);
        if beside.exists() {
            let (lm, patches, header) = lightmap::read(&beside)?;
            let rows = inspect::summarize(&lm, &patches);
            say!(
                "indirect part:\n{}",
                inspect::table(&beside, &lm, &header, &rows)
            );
        }
    }
    if let Some(dir) = &args.out {
        inspect::write_pngs(dir, &patches)?;
        if !args.json {
            say!(
                "wrote {} patch images and atlas.png to {}",
                patches.len(),
                dir.display()
            );
        }
    }
    Ok(())
}
