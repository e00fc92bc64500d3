//! `firehair merge`: the parts of a procedural crowd, each run apart
//! (`crowd.only`), joined into the whole crowd's folder
//! ([`firehair::pipeline::crowd_parts::merge`]), then its USD stage as
//! `simulate` writes it.

use std::path::{Path, PathBuf};

use firehair::pipeline::crowd_parts::merge;

use super::{out, CliError};

/// Merges `parts` into `out`: exit 2 when the parts are not one crowd, 1
/// when the folder cannot be written.
pub fn run(parts: &[PathBuf], out: &Path, quiet: bool) -> Result<(), CliError> {
    let report = merge(parts, out).map_err(|e| match e.is_input() {
        true => CliError::input(e),
        false => CliError::run(e),
    })?;
    if !quiet {
        out::err_line!(
            "merged {} parts: {} frames in {} ({} active voxels in the last)",
            report.parts,
            report.frames,
            out.display(),
            report.active_voxels
        );
    }
    if report.scene.output.usd {
        let (scene, fire) = (&report.scene, &report.holds_fire);
        let stage = firehair::usd::write_stage_of_run(out, scene, fire).map_err(CliError::run)?;
        if !quiet {
            out::err_line!("{}", super::usd::summary(&stage));
        }
    }
    Ok(())
}
