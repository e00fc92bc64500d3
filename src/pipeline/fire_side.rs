//! The fire side of the shot: what happens to a frame once the hair side
//! hands its inputs over ([`FireSide::frame`]). In order:
//!
//! 1. the fire: built (procedural), the initial state (the start frame),
//!    or stepped one frame ([`FireStep`]);
//! 2. the score of the fire against the frame's strands;
//! 3. the cache, checked and converted ([`FrameCaches`]), and the
//!    checkpoint when one is due;
//! 4. the frame's files handed to the write-behind thread (hair files,
//!    cache, checkpoint: [`FrameFiles`]), and the previous frame's log line
//!    released once its files are down;
//! 5. the preview render (`--render`).
//!
//! A hair-only run writes the frame's hair files and nothing else.
//!
//! ```no_run
//! // Inside the pipeline (private): `simulate` calls `FireSide::frame` for
//! // each frame the hair side sends, then logs the line it returns.
//! ```

use std::path::Path;
use std::time::Instant;

use super::frame_outputs::{frame_score, FrameCaches, FrameFiles, FrameRenderer};
use super::hair_side::{FireInputs, FrameInputs};
use super::resume::{self, Checkpointer};
use super::run_log::{LogLine, RunLog};
use super::PipelineError;
use crate::hair::write_hair_frame;
use crate::io::write_behind::WriteBehind;
use crate::procedural::rasterize::FireTile;
use crate::pyro::{self, FrameReport, PyroError, PyroSolver, PyroState};
use crate::scene::Scene;

/// One frame of the fire: the start frame is the initial state at t = 0
/// (not stepped: it is empty); every later frame steps it one frame, `dt`,
/// from the previous frame's time to its own, or builds it (procedural).
struct FireStep {
    start: bool,
    frame: u32,
    dt: f32,
}

impl FireStep {
    /// The fire `state` at the end of the frame from its `fire` inputs: its
    /// report and, procedural, the tiles it was built from (the build's
    /// report goes in `line`). `None` when a signal stopped it part-way.
    fn advance(
        &self,
        solver: &mut PyroSolver,
        state: &mut PyroState,
        fire: &mut FireInputs,
        line: &mut LogLine,
    ) -> Result<Option<(FrameReport, Vec<FireTile>)>, PipelineError> {
        if let Some(built) = fire.procedural.take() {
            // Procedural fire: the frame's state is built, not stepped.
            *state = built.state;
            line.procedural = Some(built.report);
            return Ok(Some((solver.state_report(state, self.frame), built.tiles)));
        }
        if self.start {
            return Ok(Some((solver.state_report(state, self.frame), Vec::new())));
        }
        let refs: Vec<&dyn pyro::Collider> = (fire.colliders.iter())
            .map(|c| c as &dyn pyro::Collider)
            .collect();
        match solver.advance_frame(state, &fire.sources, &refs, self.frame, self.dt) {
            Err(PyroError::Stopped { .. }) => Ok(None),
            report => Ok(Some((report?, Vec::new()))),
        }
    }
}

/// How a frame on the fire side ended.
pub(super) enum FrameEnd {
    /// Its line, to log (at once in a hair-only run, else once its files
    /// are down).
    Done(Box<LogLine>),
    /// A signal stopped the fire part-way: the frame is given up.
    Stopped,
}

/// The fire side's state and what it writes with, for the whole run.
pub(super) struct FireSide<'a> {
    pub(super) scene: &'a Scene,
    pub(super) out: &'a Path,
    pub(super) solver: PyroSolver,
    /// The fire at the end of the last finished frame.
    pub(super) state: PyroState,
    pub(super) caches: FrameCaches<'a>,
    pub(super) checkpointer: Checkpointer,
    pub(super) renderer: Option<FrameRenderer>,
    /// Each frame's hair files and cache are written on a background thread
    /// while the next frame simulates (their syncs never hold up the fire).
    pub(super) files: WriteBehind<PipelineError>,
    /// The hair state of the last finished frame when it has no checkpoint
    /// yet: written if a signal stops the run before the next frame.
    pub(super) unsaved: Option<(u32, Vec<u8>)>,
}

impl FireSide<'_> {
    /// Frame `frame` from the hair side's `inputs` (see the module doc).
    /// `run_log` logs the previous frame once its files are down.
    pub(super) fn frame(
        &mut self,
        frame: u32,
        inputs: FrameInputs,
        run_log: &mut RunLog,
    ) -> Result<FrameEnd, PipelineError> {
        let (scene, o) = (self.scene, &self.scene.output);
        let mut line = LogLine {
            frame,
            hair_seconds: inputs.hair_seconds,
            ..Default::default()
        };
        let Some(mut fire) = inputs.fire else {
            let clock = Instant::now();
            write_hair_frame(self.out, &o.name, frame, &inputs.hair)?;
            line.hair_seconds += clock.elapsed().as_secs_f64();
            return Ok(FrameEnd::Done(Box::new(line)));
        };
        line.control_seconds = fire.control_seconds;
        line.fuel_seconds = fire.fuel_seconds;
        line.control_voxels = fire.control.topo.active_voxels();
        line.fuel_voxels = fire.fuel.topo.active_voxels();
        // 1. The fire.
        let step = FireStep {
            start: frame == o.frame_start,
            frame,
            dt: 1.0 / o.fps,
        };
        let stepped = step.advance(&mut self.solver, &mut self.state, &mut fire, &mut line)?;
        let Some((report, part_tiles)) = stepped else {
            // The fire is part-way through this frame: the last frame's
            // state is gone, so no checkpoint of it (resume goes back to
            // the newest one).
            self.unsaved = None;
            return Ok(FrameEnd::Stopped);
        };
        drop(fire.sources);
        resume::fault("pyro", frame);
        resume::fault("stall", frame);

        // 2. The score.
        let clock = Instant::now();
        let state = &self.state;
        let vel = state.cell_centred_vel();
        let score_clock = Instant::now();
        line.score = Some(frame_score(scene, state, &vel, &inputs.hair));
        line.score_seconds = score_clock.elapsed().as_secs_f64();
        // 3. The cache and the checkpoint.
        let (control, fuel) = (&fire.control, &fire.fuel);
        let (file, burning) =
            (self.caches).prepare(frame, state, &vel, &part_tiles, control, fuel)?;
        run_log.summary.holds_fire.insert(frame, burning);
        let checkpoint_clock = Instant::now();
        let checkpoint = match inputs.hair_state {
            Some(h) if self.checkpointer.due(frame) => Some(self.checkpointer.job(frame, h, state)),
            other => {
                self.unsaved = other.map(|h| (frame, h));
                None
            }
        };
        line.checkpoint_seconds = checkpoint_clock.elapsed().as_secs_f64();
        // 4. The previous frame's files finished while this one was
        // simulated; this frame's hair files and cache, then its
        // checkpoint, are written (each atomically and synced) off the
        // simulation's path, and the previous frame's line follows once its
        // files are complete (a failed job's error first).
        let files = FrameFiles {
            dir: self.out.to_path_buf(),
            name: o.name.clone(),
            frame,
            scene_hash: self.caches.scene_hash(),
        };
        let done = self
            .files
            .submit_job(files.job(inputs.hair, file, checkpoint));
        let logged = run_log.release(&done, 0.0);
        done?;
        logged?;
        line.cache_seconds =
            clock.elapsed().as_secs_f64() - line.score_seconds - line.checkpoint_seconds;
        // 5. The preview.
        if let Some(r) = &self.renderer {
            let clock = Instant::now();
            r.render(scene, frame, state, &vel, &fire.colliders)?;
            line.render_seconds = clock.elapsed().as_secs_f64();
        }
        line.bytes_per_active_voxel = report.bytes_per_active_voxel;
        let most = &mut run_log.summary.max_active_voxels;
        *most = (*most).max(report.active_voxels);
        line.pyro = Some(report);
        Ok(FrameEnd::Done(Box::new(line)))
    }
}
