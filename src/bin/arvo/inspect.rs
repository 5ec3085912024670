//! `arvo inspect`: what a lightmap file holds, as a table or JSON, and false-colour PNGs; its
//! indirect part beside it (NAME.indirect.exr) the same way.

use crate::args::InspectArgs;
use crate::progress::say;
use arvo::lightmap::{self, inspect};
use arvo::{Error, Result};

/// `arvo inspect`: prints a row per patch; with --out, writes a PNG per patch, an atlas and a
/// page (index.html) with both.
/// The indirect part, where one lies beside the file, follows: its own table, the JSON
/// document's `indirect` field, PNGs in DIR/indirect.
pub fn run(args: &InspectArgs) -> Result<()> {
    let (lm, patches, header) = lightmap::read(&args.lightmap)?;
    let rows = inspect::summarize(&lm, &patches);
    let beside = lightmap::indirect_path(&args.lightmap);
    let indirect = match beside.exists() {
        true => Some(lightmap::read(&beside)?),
        false => None,
    };
    if args.json {
        let mut doc = inspect::json(&args.lightmap, &lm, &header, &rows);
        if let Some((lm, patches, header)) = &indirect {
            let rows = inspect::summarize(lm, patches);
            doc["indirect"] = inspect::json(&beside, lm, header, &rows);
        }
        let text = serde_json::to_string_pretty(&doc).map_err(|e| Error::Input(e.to_string()))?;
        say!("{text}");
    } else {
        say!("{}", inspect::table(&args.lightmap, &lm, &header, &rows));
        if let Some((lm, patches, header)) = &indirect {
            let rows = inspect::summarize(lm, patches);
            say!(
                "indirect part:\n{}",
                inspect::table(&beside, lm, header, &rows)
            );
        }
    }
    if let Some(dir) = &args.out {
        inspect::write_pngs(dir, &patches)?;
        let mut parts = vec![inspect::PagePart {
            kind: "caustic",
            file: &args.lightmap,
            lightmap: &lm,
            header: &header,
            rows: &rows,
            images: "",
        }];
        let indirect_rows = indirect
            .as_ref()
            .map(|(lm, p, _)| inspect::summarize(lm, p));
        if let (Some((ilm, ipatches, iheader)), Some(irows)) = (&indirect, &indirect_rows) {
            inspect::write_pngs(&dir.join("indirect"), ipatches)?;
            parts.push(inspect::PagePart {
                kind: "indirect",
                file: &beside,
                lightmap: ilm,
                header: iheader,
                rows: irows,
                images: "indirect",
            });
        }
        let title = args.lightmap.file_name().map_or_else(
            || args.lightmap.display().to_string(),
            |n| n.to_string_lossy().into_owned(),
        );
        inspect::write_page(dir, &title, &parts)?;
        if !args.json {
            say!(
                "wrote {} patch images, atlas.png and index.html to {}{}",
                patches.len(),
                dir.display(),
                if indirect.is_some() {
                    " (the indirect part's in indirect/)"
                } else {
                    ""
                }
            );
        }
    }
    Ok(())
}
