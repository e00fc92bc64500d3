//! Checkpoints and `--resume` for [`super::simulate`]: where a run starts
//! (the groom and an empty fire, or the newest usable checkpoint), the log
//! kept up to that frame, the checkpoint written after a frame's files,
//! the cache's deterministic UUID, and the test-only fault points.
//!
//! A checkpoint of frame `f` holds the hair at the end of `f` (the hair
//! side encodes it when it hands frame `f` over) and the fire at the end of
//! `f`; it is written by the same background job that wrote `f`'s hair
//! files and cache, after them, so a checkpoint on disk means its frame's
//! files are complete. Files can still be damaged or deleted after the
//! run, so `--resume` checks every file of every frame a checkpoint keeps
//! ([`super::frame_check`]) and continues from the newest checkpoint before
//! the first damaged frame (from the start when none comes before it),
//! saying which frames it simulates again.
//!
//! Fault injection (tests only): `FIREHAIR_TEST_ABORT_AT=STAGE:FRAME` kills
//! the process with SIGKILL at one point of frame `FRAME`: `pyro` right
//! after its fire step (nothing of the frame written, the previous frame's
//! files possibly still being written), `cache` with its `.vdb` complete in
//! the temporary file but not renamed, `checkpoint` with the checkpoint
//! complete in the temporary file but not renamed. `stall` instead hangs
//! there, never checking for a stop (a stage that would not stop: the hard
//! stop of [`crate::signals`] must end it).
//!
//! ```no_run
//! // See tests/pipeline_resume.rs: kill a run, resume it, compare the caches.
//! ```

use std::path::{Path, PathBuf};

use crate::files::atomic::temp_path;
use crate::grid::Transform;
use crate::hair::Crowd;
use crate::io::checkpoint::{self, state, Header};
use crate::io::vdb::{self, PreparedFile};
use crate::io::write_behind::Written;
use crate::pyro::PyroState;
use crate::scene::Scene;

use super::{io_err, PipelineError};

/// Name of the fault-injection variable (tests only; see the module docs).
pub const ABORT_AT: &str = "FIREHAIR_TEST_ABORT_AT";

/// Kills the process if `ABORT_AT` names this point.
pub(super) fn fault(stage: &str, frame: u32) {
    static AT: std::sync::OnceLock<Option<(String, u32)>> = std::sync::OnceLock::new();
    let at = AT.get_or_init(|| {
        let v = std::env::var(ABORT_AT).ok()?;
        let (s, f) = v.split_once(':')?;
        Some((s.to_string(), f.trim().parse().ok()?))
    });
    if matches!(at, Some((s, f)) if s == stage && *f == frame) {
        if stage == "stall" {
            loop {
                std::thread::sleep(std::time::Duration::from_secs(1));
            }
        }
        // SAFETY: sending ourselves SIGKILL, as `kill -9` would.
        unsafe { libc::kill(libc::getpid(), libc::SIGKILL) };
        std::process::abort();
    }
}

/// The program version a checkpoint must match.
pub fn program_version() -> String {
    format!(
        "firehair {} (commit {})",
        crate::build_info::VERSION,
        crate::build_info::GIT_COMMIT
    )
}

/// Where a run starts.
pub(super) struct Start {
    /// First frame to simulate.
    pub first_frame: u32,
    pub hair: Crowd,
    pub state: PyroState,
    /// The checkpoint's frame, when resumed.
    pub resumed_from: Option<u32>,
    /// What to tell the user about it.
    pub notes: Vec<String>,
}

/// The start of a run: from the newest usable checkpoint with `resume`,
/// else from the groom and an empty fire.
pub(super) fn start(
    scene: &Scene,
    out: &Path,
    resume: bool,
    hair_only: bool,
    transform: Transform,
) -> Result<Start, PipelineError> {
    let o = &scene.output;
    let mut notes = Vec::new();
    if resume {
        if hair_only {
            return Err(PipelineError::Resume(
                "--resume continues a full run; --hair-only runs write no checkpoints".into(),
            ));
        }
        // The checkpoints that read, newest first; another scene's or
        // program's is refused before anything else is looked at.
        let mut readable = Vec::new();
        for (frame, path) in checkpoint::list(out, &o.name).into_iter().rev() {
            match checkpoint::read(&path) {
                Ok(ck) => {
                    check_matches(scene, &ck.header, &path)?;
                    if ck.header.frame != frame {
                        return Err(PipelineError::Resume(format!(
                            "--resume: {} holds frame {}, not frame {frame} as its name says; \
                             rename it {} or run without --resume to start over",
                            path.display(),
                            ck.header.frame,
                            checkpoint::file_name(&o.name, ck.header.frame),
                        )));
                    }
                    readable.push((frame, path, ck));
                }
                Err(e) => notes.push(format!("skipping {e}")),
            }
        }
        // Every frame a checkpoint keeps must be whole: the run continues
        // from the newest checkpoint before the first damaged frame.
        let newest = readable.first().map(|c| c.0);
        let damaged =
            newest.and_then(|last| super::frame_check::first_damaged(out, o, o.frame_start..=last));
        let before = damaged.as_ref().map_or(u32::MAX, |d| d.0);
        if let Some((frame, path, ck)) = readable.into_iter().find(|c| c.0 < before) {
            let frame = &frame;
            let bad = |e: String| PipelineError::Resume(format!("{}: {e}", path.display()));
            let hair = state::decode_crowd(&ck.hair).map_err(|e| bad(e.to_string()))?;
            let state = state::decode_pyro(&ck.pyro).map_err(|e| bad(e.to_string()))?;
            let grid = state.topo.transform;
            if grid != transform {
                return Err(bad(format!(
                    "its fire grid ({} m voxels at {}) is not the scene's ({} m at {})",
                    grid.voxel_size, grid.origin, transform.voxel_size, transform.origin
                )));
            }
            let hair = Crowd::from_checkpoint(scene.hair_sections(), &scene.crowd, hair)?;
            notes.push(match (&damaged, newest) {
                (Some((bad, why)), Some(last)) => format!(
                    "resuming after frame {frame}: frames {}–{last} are simulated again, as \
                     frame {bad} is damaged ({why})",
                    frame + 1
                ),
                _ => format!("resuming after frame {frame} from {}", path.display()),
            });
            return Ok(Start {
                first_frame: frame + 1,
                hair,
                state,
                resumed_from: Some(*frame),
                notes,
            });
        }
        if let (Some((bad, why)), Some(last)) = (&damaged, newest) {
            notes.push(format!(
                "resuming from the start: frames {}–{last} are simulated again, as frame {bad} \
                 is damaged ({why}) and no checkpoint comes before it",
                o.frame_start
            ));
            return fresh(scene, transform, notes);
        }
        notes.push(format!(
            "--resume: no complete checkpoint of {} in {}; starting from frame {}",
            o.name,
            out.display(),
            o.frame_start
        ));
    }
    fresh(scene, transform, notes)
}

/// The start of a run from the groom and an empty fire.
fn fresh(scene: &Scene, transform: Transform, notes: Vec<String>) -> Result<Start, PipelineError> {
    Ok(Start {
        first_frame: scene.output.frame_start,
        hair: Crowd::new(scene.hair_sections(), &scene.crowd)?,
        state: PyroState::new(transform),
        resumed_from: None,
        notes,
    })
}

/// Refuses a checkpoint of another program version or scene, naming what differs.
fn check_matches(scene: &Scene, header: &Header, path: &Path) -> Result<(), PipelineError> {
    let program = program_version();
    if header.program != program {
        return Err(PipelineError::Resume(format!(
            "--resume: {} was written by {}, this is {}; run without --resume to start over",
            path.display(),
            header.program,
            program
        )));
    }
    if header.scene_hash != scene.hash() {
        let now = serde_json::to_string(scene).unwrap_or_default();
        let mut diff = checkpoint::scene_differences(&header.scene_json, &now);
        if diff.is_empty() {
            diff.push("the scene hash".into());
        }
        return Err(PipelineError::Resume(format!(
            "--resume: {} is of another scene: {}; run without --resume to start over",
            path.display(),
            diff.join(", ")
        )));
    }
    Ok(())
}

/// Opens the run log: emptied for a new run, or kept up to the frame of
/// the checkpoint (later lines dropped) and appended to when resumed.
pub(super) fn open_log(
    path: &Path,
    resumed_from: Option<u32>,
) -> Result<std::fs::File, PipelineError> {
    let Some(last) = resumed_from else {
        return std::fs::File::create(path).map_err(|e| io_err(path, e));
    };
    let old = std::fs::read_to_string(path).unwrap_or_default();
    let kept: String = old
        .lines()
        .filter(|l| {
            serde_json::from_str::<serde_json::Value>(l)
                .ok()
                .and_then(|v| v.get("frame")?.as_u64())
                .is_some_and(|f| f <= last as u64)
        })
        .map(|l| format!("{l}\n"))
        .collect();
    crate::files::atomic::write_bytes(path, &kept).map_err(|e| io_err(path, e.reason))?;
    std::fs::OpenOptions::new()
        .append(true)
        .open(path)
        .map_err(|e| io_err(path, e))
}

/// Writes a frame's cache: the file's UUID is made deterministic (see
/// [`vdb::frame_uuid`]) before the rename, and the folder synced after it.
pub(super) fn commit_cache(
    file: PreparedFile,
    scene_hash: u64,
    frame: u32,
) -> Result<Written, PipelineError> {
    let path = file.path().to_path_buf();
    let tmp = temp_path(&path);
    let uuid = vdb::frame_uuid(scene_hash, frame);
    file.commit_with(|| {
        vdb::set_file_uuid(&tmp, &uuid)?;
        fault("cache", frame);
        Ok(())
    })?;
    if let Some(dir) = path.parent().filter(|d| !d.as_os_str().is_empty()) {
        checkpoint::sync_dir(dir).map_err(|e| io_err(&path, e))?;
    }
    let bytes = std::fs::metadata(&path).map_or(0, |m| m.len());
    Ok(Written { path, bytes })
}

/// What every checkpoint of a run shares.
pub(super) struct Checkpointer {
    dir: PathBuf,
    name: String,
    every: u32,
    frame_start: u32,
    frame_end: u32,
    scene_hash: u64,
    program: String,
    scene_json: String,
}

/// One checkpoint to write, its state already encoded.
pub(super) struct CheckpointJob {
    dir: PathBuf,
    name: String,
    header: Header,
    hair: Vec<u8>,
    pyro: Vec<u8>,
}

impl Checkpointer {
    pub fn new(scene: &Scene, dir: &Path, hair_only: bool) -> Self {
        let o = &scene.output;
        Self {
            dir: dir.to_path_buf(),
            name: o.name.clone(),
            every: if hair_only { 0 } else { o.checkpoint_every },
            frame_start: o.frame_start,
            frame_end: o.frame_end,
            scene_hash: scene.hash(),
            program: program_version(),
            scene_json: serde_json::to_string(scene).unwrap_or_default(),
        }
    }

    /// Whether checkpoints are written at all.
    pub fn enabled(&self) -> bool {
        self.every > 0
    }

    /// Whether frame `frame` gets a checkpoint (every `every` frames and the last).
    pub fn due(&self, frame: u32) -> bool {
        self.every > 0
            && ((frame - self.frame_start + 1) % self.every == 0 || frame == self.frame_end)
    }

    /// The checkpoint of `frame`: `hair` as the hair side encoded it, the
    /// fire encoded now (the state moves on with the next frame).
    pub fn job(&self, frame: u32, hair: Vec<u8>, fire: &PyroState) -> CheckpointJob {
        CheckpointJob {
            dir: self.dir.clone(),
            name: self.name.clone(),
            header: Header {
                frame,
                scene_hash: self.scene_hash,
                program: self.program.clone(),
                scene_json: self.scene_json.clone(),
            },
            hair,
            pyro: state::encode_pyro(fire),
        }
    }
}

impl CheckpointJob {
    /// Writes it atomically, syncs the folder, then removes the older checkpoints.
    pub fn write(self) -> Result<u64, PipelineError> {
        let frame = self.header.frame;
        let path = self.dir.join(checkpoint::file_name(&self.name, frame));
        let bytes = checkpoint::write(&path, &self.header, &self.hair, &self.pyro, || {
            fault("checkpoint", frame);
            Ok(())
        })
        .map_err(|e| io_err(&path, e.reason))?;
        checkpoint::sync_dir(&self.dir).map_err(|e| io_err(&path, e))?;
        checkpoint::remove_others(&self.dir, &self.name, Some(frame));
        Ok(bytes)
    }
}
