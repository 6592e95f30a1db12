//! `glint merge PARTS... -o FULL.exr`: region EXRs assembled into the full image.

use super::args::MergeArgs;
use glint::output;

pub fn run(args: MergeArgs) -> Result<(), String> {
    if output::Format::from_path(&args.output)? != output::Format::Exr {
        return Err(format!("{}: merge writes EXR only", args.output.display()));
    }
    let r = output::merge_exr(&args.parts, &args.output)?;
    eprintln!(
        "glint: merged {} part(s) into {} ({}x{})",
        args.parts.len(),
        args.output.display(),
        r.width,
        r.height
    );
    if r.overlapping > 0 {
        super::warn(&format!(
            "{} pixel(s) covered by more than one part (the later part kept)",
            r.overlapping
        ));
    }
    Ok(())
}
