//! One run of a shot ([`Shot`]): its folder opened for the run, its frames
//! stepped, and its end.
//!
//! - [`Shot::open`]: the lock (one run per folder), what killed runs left
//!   behind, where the run starts (the newest usable checkpoint with
//!   `--resume`, else the groom and an empty fire), an earlier run of the
//!   shot set aside until this one has a frame, and then, set-up having
//!   succeeded, the scene file, the run log and the checkpoints of other
//!   runs cleared. It hands back the hair side's job.
//! - [`Shot::frames`]: each frame's inputs taken from the hair side, the
//!   fire side's frame, its log line; SIGINT and SIGTERM stop it at a frame
//!   boundary, or part-way through a frame, which is then given up.
//! - [`Shot::finish`]: the last files down, the earlier run settled, the
//!   lock released and the summary (or the stop) reported.
//!
//! ```no_run
//! // Inside the pipeline (private): `simulate` opens the shot, runs the
//! // hair side on its own thread while `frames` steps the fire, then
//! // `finish`es it.
//! ```

use std::sync::mpsc::Receiver;
use std::time::Instant;

use glam::Vec3;

use super::fire_side::{FireSide, FrameEnd};
use super::frame_outputs::{write_scene, FrameCaches, FrameRenderer};
use super::hair_side::{FrameInputs, HairJob};
use super::run_log::{memory_usage, LogLine, RunLog};
use super::{interrupted, io_err, previous, resume, PipelineError, RunSummary, SimulateOptions};
use crate::grid::Transform;
use crate::io::lock::OutputLock;
use crate::io::write_behind::WriteBehind;
use crate::progress::Progress;
use crate::pyro::PyroSolver;
use crate::scene::Scene;
use crate::signals;

/// What the hair side hands the fire side for each frame (an error ends
/// the run, a stop request stops it).
pub(super) type Handover = Result<FrameInputs, PipelineError>;

/// A shot's folder, open for a run, and the run between its frames.
pub(super) struct Shot<'a> {
    scene: &'a Scene,
    opts: &'a SimulateOptions,
    /// When the run began.
    started: Instant,
    /// Held for the whole run.
    lock: OutputLock,
    first_frame: u32,
    /// The checkpoint's frame, when resumed.
    resumed_from: Option<u32>,
    /// The earlier run, restored if this one writes no frame.
    aside: previous::SetAside,
    /// The run log, reporting the set-up's notes.
    run_log: RunLog,
    fire: FireSide<'a>,
}

impl<'a> Shot<'a> {
    /// Opens `opts.out` for a run of `scene`: the shot, and the hair
    /// side's job (which starts from the same point). Stopped by a signal
    /// during set-up, it has written nothing of this run.
    pub(super) fn open(
        scene: &'a Scene,
        opts: &'a SimulateOptions,
    ) -> Result<(Self, HairJob<'a>), PipelineError> {
        let started = Instant::now();
        let (out, name, o) = (&opts.out, &scene.output.name, &scene.output);
        std::fs::create_dir_all(out)
            .map_err(|e| io_err(out, format!("cannot create the output folder: {e}")))?;
        // The renders' camera, figure and folder, made once.
        let renderer = match opts.render {
            true => Some(FrameRenderer::new(scene, out)?),
            false => None,
        };
        // The fire lattice, shared by both sides.
        let transform = Transform::new(scene.pyro.voxel_size, Vec3::ZERO);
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
        let mut start = resume::start(scene, out, opts.resume, opts.hair_only, transform).map_err(
            |e| match e.is_stop() {
                // Stopped in set-up: nothing of this run is written yet.
                true => {
                    let newest = crate::io::checkpoint::list(out, name).last().map(|c| c.0);
                    interrupted(out, name, stop_signal(), newest)
                }
                false => e,
            },
        )?;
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
        let hair = HairJob {
            scene,
            hair: start.hair,
            hair_only: opts.hair_only,
            first_frame: start.first_frame,
            checkpoints: checkpointer.enabled(),
            transform,
        };
        let fire = FireSide {
            scene,
            out,
            solver: PyroSolver::new(&scene.pyro),
            state: start.state,
            caches: FrameCaches::new(scene, out),
            checkpointer,
            renderer,
            files: WriteBehind::default(),
            unsaved: None,
        };
        let shot = Shot {
            scene,
            opts,
            started,
            lock,
            first_frame: start.first_frame,
            resumed_from: start.resumed_from,
            aside,
            run_log,
            fire,
        };
        Ok((shot, hair))
    }

    /// Steps the shot's frames, each from the inputs the hair side sends
    /// `from_hair` (in frame order). `Ok(Some(signal))` when a signal
    /// stopped it; returning hangs up on the hair side, which stops at its
    /// next hand-over.
    pub(super) fn frames(
        &mut self,
        from_hair: Receiver<Handover>,
    ) -> Result<Option<i32>, PipelineError> {
        let mut clock = Instant::now();
        for frame in self.first_frame..=self.scene.output.frame_end {
            // 1. An earlier run of the shot goes once this one has a frame.
            if self.run_log.summary.frames > 0 {
                self.aside.discard();
            }
            // 2. The frame's hair, control field and sources.
            let Some(inputs) = self.handed_over(&from_hair, frame)? else {
                return self.stopped();
            };
            // 3. Its fire, score, cache and checkpoint (written behind).
            let line = match self.fire.frame(frame, inputs, &mut self.run_log)? {
                FrameEnd::Done(line) => *line,
                FrameEnd::Stopped => return self.stopped(),
            };
            // 4. Its log line.
            self.record(line, &mut clock)?;
        }
        Ok(None)
    }

    /// Frame `frame`'s inputs from the hair side; `None` when a signal
    /// stops the run before or while they are made.
    fn handed_over(
        &self,
        from_hair: &Receiver<Handover>,
        frame: u32,
    ) -> Result<Option<FrameInputs>, PipelineError> {
        if signals::stop_requested() {
            return Ok(None);
        }
        match from_hair.recv() {
            // The hair side gave the frame up (the fire is untouched).
            Ok(Err(e)) if e.is_stop() => Ok(None),
            Ok(inputs) => {
                let inputs = inputs?;
                debug_assert_eq!(inputs.frame, frame);
                Ok(Some(inputs))
            }
            Err(_) if signals::stop_requested() => Ok(None),
            Err(_) => Err(io_err(
                &self.opts.out,
                format!("the hair stage stopped before frame {frame}"),
            )),
        }
    }

    /// Logs a finished frame's `line` (at once in a hair-only run, else
    /// once its files are down), with the memory now and the wall time
    /// since `clock`, which restarts.
    fn record(&mut self, mut line: LogLine, clock: &mut Instant) -> Result<(), PipelineError> {
        let (rss, peak) = memory_usage();
        line.rss_bytes = rss;
        let summary = &mut self.run_log.summary;
        summary.peak_rss_bytes = summary.peak_rss_bytes.max(peak);
        line.seconds = clock.elapsed().as_secs_f64();
        *clock = Instant::now();
        if line.pyro.is_some() {
            // Logged once its cache file is on disk.
            self.run_log.hold(line);
            return Ok(());
        }
        self.run_log.emit(line, 0)
    }

    /// A signal stopped the run: the last finished frame, if it has no
    /// checkpoint yet (the fire is still at its end), gets one once its
    /// files are down.
    fn stopped(&mut self) -> Result<Option<i32>, PipelineError> {
        let signal = stop_signal();
        let fire = &mut self.fire;
        if let Some((last, hair_state)) = fire.unsaved.take() {
            let written = fire.files.wait();
            self.run_log.release(&written, 0.0)?;
            written?;
            fire.checkpointer
                .job(last, hair_state, &fire.state)
                .write()?;
        }
        Ok(Some(signal))
    }

    /// Ends the run that [`frames`](Self::frames) stepped to `stopped`:
    /// the last files in flight (also after a failed frame: the frames
    /// before it are complete and logged, nothing is left half-written),
    /// the earlier run discarded or restored, then the lock released.
    pub(super) fn finish(
        self,
        stopped: Result<Option<i32>, PipelineError>,
    ) -> Result<RunSummary, PipelineError> {
        let Shot {
            scene,
            opts,
            started,
            lock,
            first_frame,
            resumed_from,
            mut aside,
            mut run_log,
            mut fire,
        } = self;
        let clock = Instant::now();
        let last = fire.files.wait();
        run_log.release(&last, clock.elapsed().as_secs_f64())?;
        let mut summary = std::mem::take(&mut run_log.summary);
        aside.settle(summary.frames > 0)?;
        let stopped = stopped?;
        last?;
        let out = &opts.out;
        if let Some(signal) = stopped {
            run_log.progress.clear();
            let done = (summary.frames > 0).then(|| first_frame + summary.frames - 1);
            let name = &scene.output.name;
            return Err(interrupted(out, name, signal, done.or(resumed_from)));
        }
        drop(lock);
        summary.seconds = started.elapsed().as_secs_f64();
        run_log.progress.finish(&format!(
            "simulated {} frame(s) in {:.1} s into {}; peak memory {:.0} MiB",
            summary.frames,
            summary.seconds,
            out.display(),
            summary.peak_rss_bytes as f64 / (1 << 20) as f64
        ));
        Ok(summary)
    }
}

/// The signal a stop was asked for (SIGTERM when it has gone).
fn stop_signal() -> i32 {
    signals::pending().unwrap_or(signals::SIGTERM)
}
