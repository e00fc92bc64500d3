//! Whether the files of a finished frame are whole, for `--resume`: the
//! frame's `.vdb` must pass the reader's layout check ([`vdb::read`]:
//! masks, lengths and value blocks that fit the file), its hair `.obj` must
//! parse, and the velocity sidecar `.json` beside it must parse and hold
//! as many strands, and per strand as many velocities, as the OBJ has
//! strands and vertices.
//!
//! ```no_run
//! // Inside the pipeline: the first damaged frame of 1..=5 of shot "firehair".
//! // let bad = first_damaged(out, &scene.output, 1..=5);
//! // assert_eq!(bad, Some((5, "firehair.0005.vdb: truncated or corrupt: …".into())));
//! ```

use std::path::Path;

use crate::hair::frame_files::{obj_path, read_sidecar, read_strands};
use crate::io::output::OutputParameters;
use crate::io::vdb::{self, VdbError};

/// The first frame of `frames` with a missing or damaged file, and what is
/// wrong with it ("firehair.0005.vdb: truncated or corrupt: …").
pub(super) fn first_damaged(
    out: &Path,
    o: &OutputParameters,
    frames: std::ops::RangeInclusive<u32>,
) -> Option<(u32, String)> {
    frames
        .into_iter()
        .find_map(|f| frame_damage(out, o, f).map(|why| (f, why)))
}

/// What is wrong with frame `frame`'s files, if anything.
fn frame_damage(out: &Path, o: &OutputParameters, frame: u32) -> Option<String> {
    let file_name = |p: &Path| {
        p.file_name()
            .map_or_else(String::new, |n| n.to_string_lossy().into_owned())
    };
    let cache = out.join(o.frame_file(frame));
    if !cache.is_file() {
        return Some(format!("{}: missing", file_name(&cache)));
    }
    if let Err(e) = vdb::read(&cache) {
        let reason = match e {
            VdbError::Read { reason, .. } => reason,
            e => e.to_string(),
        };
        return Some(format!("{}: {reason}", file_name(&cache)));
    }
    let obj = obj_path(out, &o.name, frame);
    let side = obj.with_extension("json");
    if !obj.is_file() {
        return Some(format!("{}: missing", file_name(&obj)));
    }
    let strands = match read_strands(&obj) {
        Ok(s) => s,
        Err(e) => {
            return Some(format!(
                "{}: {}",
                file_name(&obj),
                strip(&e.to_string(), &obj)
            ))
        }
    };
    let sidecar = match read_sidecar(&obj) {
        Ok(Some(s)) => s,
        Ok(None) => return Some(format!("{}: missing", file_name(&side))),
        Err(e) => {
            return Some(format!(
                "{}: {}",
                file_name(&side),
                strip(&e.to_string(), &side)
            ))
        }
    };
    let counts_match = sidecar.radii.len() == strands.len()
        && sidecar.velocities.len() == strands.len()
        && sidecar
            .velocities
            .iter()
            .zip(&strands)
            .all(|(v, s)| v.len() == s.len());
    if !counts_match {
        let vertices: usize = strands.iter().map(Vec::len).sum();
        let velocities: usize = sidecar.velocities.iter().map(Vec::len).sum();
        return Some(format!(
            "{} holds {} strand(s) of {vertices} vertices, {} {} strand(s) of {velocities} \
             velocities",
            file_name(&obj),
            strands.len(),
            file_name(&side),
            sidecar.velocities.len()
        ));
    }
    None
}

/// `message` without a leading "`path`: " (the caller names the file).
fn strip(message: &str, path: &Path) -> String {
    let prefix = format!("{}: ", path.display());
    message.strip_prefix(&prefix).unwrap_or(message).to_string()
}
