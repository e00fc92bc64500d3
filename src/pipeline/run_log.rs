//! The run log: one JSON line per finished frame in `firehair.log.jsonl`
//! (wall and stage times, voxel counts, memory, cache bytes, the pyro frame
//! report and the fire-follows-hair score), and the progress line it prints.
//!
//! ```
//! // Resident and peak resident memory of this process (0 off Linux):
//! let (rss, peak) = firehair::pipeline::memory_usage();
//! assert!(peak >= rss || peak == 0);
//! ```

use std::io::Write;
use std::path::{Path, PathBuf};

use serde::Serialize;

use super::{io_err, PipelineError, RunSummary};
use crate::io::write_behind::Written;
use crate::procedural::ProceduralReport;
use crate::progress::Progress;
use crate::pyro::FrameReport;
use crate::score::FireHairScore;

/// One line of the run log.
#[derive(Debug, Clone, Default, Serialize)]
pub(super) struct LogLine {
    pub(super) frame: u32,
    /// Wall time of the frame, s: from the end of the previous frame to the
    /// end of this one (the hair side builds the next frame meanwhile, so
    /// the stage times of a frame add up to more than this).
    pub(super) seconds: f64,
    pub(super) hair_seconds: f64,
    pub(super) control_seconds: f64,
    pub(super) fuel_seconds: f64,
    pub(super) cache_seconds: f64,
    pub(super) render_seconds: f64,
    pub(super) control_voxels: u64,
    pub(super) fuel_voxels: u64,
    pub(super) rss_bytes: u64,
    pub(super) cache_bytes: u64,
    pub(super) bytes_per_active_voxel: f64,
    /// Time to score the frame, s (part of the fire side's time).
    pub(super) score_seconds: f64,
    /// Time to encode the frame's checkpoint on the fire side, s (it is
    /// written behind, with the cache).
    pub(super) checkpoint_seconds: f64,
    #[serde(skip_serializing_if = "Option::is_none")]
    pub(super) pyro: Option<FrameReport>,
    /// The procedural build of the frame (`[procedural] enabled`); `pyro`
    /// then reports the state it built, with no substeps.
    #[serde(skip_serializing_if = "Option::is_none")]
    pub(super) procedural: Option<ProceduralReport>,
    /// How the fire follows the hair (`firehair score` reads the same from the cache).
    #[serde(skip_serializing_if = "Option::is_none")]
    pub(super) score: Option<FireHairScore>,
}

/// The run's log file, its progress line and its summary, with the line of
/// the frame whose files are still being written (logged once they are).
pub(super) struct RunLog {
    file: std::fs::File,
    path: PathBuf,
    pub(super) progress: Progress,
    pub(super) summary: RunSummary,
    pending: Option<LogLine>,
}

impl RunLog {
    /// The log `file` at `path`, reporting to `progress`.
    pub(super) fn new(file: std::fs::File, path: PathBuf, progress: Progress) -> Self {
        Self {
            file,
            path,
            progress,
            summary: RunSummary::default(),
            pending: None,
        }
    }

    /// Logs `line` now, its files `bytes` long.
    pub(super) fn emit(&mut self, line: LogLine, bytes: u64) -> Result<(), PipelineError> {
        let (file, path) = (&mut self.file, &self.path);
        emit_line(
            file,
            path,
            &mut self.progress,
            &mut self.summary,
            line,
            bytes,
        )
    }

    /// Keeps `line` until its frame's files are written ([`Self::release`]).
    pub(super) fn hold(&mut self, line: LogLine) {
        self.pending = Some(line);
    }

    /// Logs the held line if `done`, its frame's write-behind job, left its
    /// files complete; `waited` (s) is added to its cache and frame times.
    pub(super) fn release(
        &mut self,
        done: &Result<Option<Written>, PipelineError>,
        waited: f64,
    ) -> Result<(), PipelineError> {
        match (self.pending.take(), files_written(done)) {
            (Some(mut line), Some(bytes)) => {
                line.cache_seconds += waited;
                line.seconds += waited;
                self.emit(line, bytes)
            }
            _ => Ok(()),
        }
    }
}

/// The cache bytes of the frame a write-behind job wrote, when that frame's
/// files are complete: written, or written with only its checkpoint failing.
fn files_written(done: &Result<Option<Written>, PipelineError>) -> Option<u64> {
    match done {
        Ok(w) => w.as_ref().map(|w| w.bytes),
        Err(PipelineError::Checkpoint { cache_bytes, .. }) => Some(*cache_bytes),
        Err(_) => None,
    }
}

/// Writes a finished frame's log line (its cache file is on disk, `bytes`
/// long) and reports it.
fn emit_line(
    log: &mut std::fs::File,
    log_path: &Path,
    progress: &mut Progress,
    summary: &mut RunSummary,
    mut line: LogLine,
    bytes: u64,
) -> Result<(), PipelineError> {
    line.cache_bytes = bytes;
    summary.cache_bytes += bytes;
    let json = serde_json::to_string(&line).unwrap_or_default();
    writeln!(log, "{json}").map_err(|e| io_err(log_path, e))?;
    let status = match &line.pyro {
        Some(r) if line.procedural.is_some() => format!(
            "procedural, {} voxels, follow {:.2} near {:.2}, {:.2} s",
            r.active_voxels,
            line.score.map_or(0.0, |s| s.follow),
            line.score.map_or(0.0, |s| s.near),
            line.seconds
        ),
        Some(r) => format!(
            "{} substeps, {} voxels, {:.1} B/voxel, follow {:.2} near {:.2}, {:.2} s",
            r.substeps,
            r.active_voxels,
            r.bytes_per_active_voxel,
            line.score.map_or(0.0, |s| s.follow),
            line.score.map_or(0.0, |s| s.near),
            line.seconds
        ),
        None => format!("hair {:.2} s", line.seconds),
    };
    progress.frame_done(line.frame, &status);
    summary.frames += 1;
    Ok(())
}

/// The resident and peak resident memory of this process, bytes (Linux; 0 elsewhere).
pub fn memory_usage() -> (u64, u64) {
    let Ok(status) = std::fs::read_to_string("/proc/self/status") else {
        return (0, 0);
    };
    let field = |name: &str| {
        status
            .lines()
            .find_map(|l| l.strip_prefix(name))
            .and_then(|r| r.split_whitespace().next())
            .and_then(|kb| kb.parse::<u64>().ok())
            .map_or(0, |kb| kb * 1024)
    };
    (field("VmRSS:"), field("VmHWM:"))
}
