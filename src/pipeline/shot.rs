//! Opening a shot's folder for a run ([`open`]): the lock (one run per
//! folder), what killed runs left behind, where the run starts (the newest
//! usable checkpoint with `--resume`, else the groom and an empty fire), an
//! earlier run of the shot set aside until this one has a frame, and then,
//! set-up having succeeded, the scene file, the run log and the checkpoints
//! of other runs cleared.
//!
//! ```no_run
//! // Inside the pipeline (private): see `simulate`, which opens the shot
//! // first and steps its frames from `start.first_frame`.
//! ```

use super::frame_outputs::write_scene;
use super::run_log::RunLog;
use super::{interrupted, previous, resume, PipelineError, SimulateOptions};
use crate::grid::Transform;
use crate::io::lock::OutputLock;
use crate::progress::Progress;
use crate::scene::Scene;

/// A shot's folder, open for a run.
pub(super) struct OpenShot {
    /// Held for the whole run.
    pub(super) lock: OutputLock,
    /// Where the run starts; its notes are already in the log's progress.
    pub(super) start: resume::Start,
    /// The earlier run, restored if this one writes no frame.
    pub(super) aside: previous::SetAside,
    /// The run log, reporting the set-up's notes.
    pub(super) run_log: RunLog,
    /// Writes the run's checkpoints.
    pub(super) checkpointer: resume::Checkpointer,
}

/// Opens `opts.out` for a run of `scene` on the fire lattice `transform`.
/// Stopped by a signal during set-up, it has written nothing of this run.
pub(super) fn open(
    scene: &Scene,
    opts: &SimulateOptions,
    transform: Transform,
) -> Result<OpenShot, PipelineError> {
    let (out, name, o) = (&opts.out, &scene.output.name, &scene.output);
    // One run per folder; what killed runs left half-written goes.
    let lock = OutputLock::acquire(out)?;
    let mut notes: Vec<String> = lock
        .stale_pid
        .map(|pid| format!("took over the lock of process {pid}, which is no longer running"))
        .into_iter()
        .collect();
    let removed = crate::io::lock::remove_stale_temporaries(out);
    if !removed.is_empty() {
        notes.push(format!(
            "removed {} temporary file(s) left by killed runs",
            removed.len()
        ));
    }
    notes.extend(previous::recover(out, name)?);
    let mut start =
        resume::start(scene, out, opts.resume, opts.hair_only, transform).map_err(|e| {
            match e.is_stop() {
                // Stopped in set-up: nothing of this run is written yet.
                true => interrupted(
                    out,
                    name,
                    crate::signals::pending().unwrap_or(crate::signals::SIGTERM),
                    crate::io::checkpoint::list(out, name).last().map(|c| c.0),
                ),
                false => e,
            }
        })?;
    notes.append(&mut start.notes);
    // An earlier run of the shot waits aside until this one has a frame.
    let aside = match start.resumed_from {
        Some(_) => previous::SetAside::none(out, name),
        None => {
            let (aside, note) = previous::SetAside::new(out, name)?;
            notes.extend(note);
            aside
        }
    };
    // The folder's old log and scene are replaced only once set-up succeeded.
    write_scene(scene, &out.join(format!("{name}.scene.toml")))?;
    let log_path = out.join(format!("{name}.log.jsonl"));
    let log = resume::open_log(&log_path, start.resumed_from)?;
    let checkpointer = resume::Checkpointer::new(scene, out, opts.hair_only);
    if start.resumed_from.is_none() {
        crate::io::checkpoint::remove_others(out, name, None);
    }
    let frames = (o.frame_end + 1).saturating_sub(start.first_frame);
    let mut run_log = RunLog::new(log, log_path, Progress::new(opts.progress, frames as u64));
    for n in &notes {
        run_log.progress.log(n);
    }
    Ok(OpenShot {
        lock,
        start,
        aside,
        run_log,
        checkpointer,
    })
}
