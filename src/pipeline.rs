//! The whole shot, frame by frame: hair → control field and fuel source →
//! pyro → cache (and optionally preview renders). This is what
//! `firehair simulate` runs; data flows one way through the stages. With
//! `[procedural] enabled` ([`crate::procedural`]) the hair side builds each
//! frame's fire straight from the strands instead, and the fire side takes
//! that state as it would a simulated one.
//!
//! Per frame it writes, atomically, `<out>/<name>.<frame:04>.vdb` (the grids
//! `output.grids` names), `<out>/<name>_hair.<frame:04>.obj` with its
//! velocity sidecar, and one JSON line in `<out>/<name>.log.jsonl` (time per
//! stage, active voxels, bytes per active voxel, resident memory, pressure
//! iterations and residual, max speed, substeps, and the fire-follows-hair
//! [`score`](crate::score) of the frame's fire and strands). Before
//! the first frame it writes the effective scene, every value with the
//! defaults filled in, to `<out>/<name>.scene.toml`.
//!
//! A run holds the folder's lock ([`crate::io::lock`]), removes the
//! temporary files killed runs left there, and after each frame (every
//! `output.checkpoint_every`) writes a checkpoint ([`crate::io::checkpoint`])
//! from which [`SimulateOptions::resume`] continues; SIGINT and SIGTERM
//! ([`crate::signals`]) stop it at the next frame boundary. An earlier run
//! of the shot in the folder waits in `<out>/.previous/` until this run's
//! first frame is complete (`previous`).
//!
//! Two sides run at once: the hair side (hair → control field and fuel
//! source → pyro sources) works one frame ahead on its own thread while
//! the fire side simulates and caches the current frame. Neither depends on
//! the other's timing, so the results are the same as one after the other.
//!
//! ```no_run
//! use firehair::pipeline::{simulate, SimulateOptions};
//! use firehair::scene::Scene;
//! let mut scene = Scene::builtin();
//! scene.output.frame_end = 3;
//! let summary = simulate(&scene, &SimulateOptions::new("out")).unwrap();
//! println!("{} frames", summary.frames);
//! ```

use std::path::{Path, PathBuf};

use serde::Serialize;

use crate::hair::HairError;
use crate::io::vdb::VdbError;
use crate::progress::ProgressMode;
use crate::pyro::PyroError;
use crate::render::RenderError;
use crate::scene::Scene;

pub mod crowd_parts;
mod fire_side;
mod frame_check;
mod frame_outputs;
mod hair_side;
pub mod part_cache;
mod previous;
mod resume;
mod resume_point;
mod run_log;
mod shot;

pub use frame_outputs::render_cameras;
use hair_side::hair_side;
pub use hair_side::pyro_sources;
pub use resume::{program_version, ABORT_AT};
pub use resume_point::{resume_point, ResumePoint};
pub use run_log::memory_usage;
use shot::Shot;

/// How `simulate` runs.
#[derive(Debug, Clone)]
pub struct SimulateOptions {
    /// Output folder (created if missing).
    pub out: PathBuf,
    /// Simulate and write only the hair.
    pub hair_only: bool,
    /// Render a preview EXR and PNG of every frame into `<out>/render`.
    pub render: bool,
    /// Progress display.
    pub progress: ProgressMode,
    /// Continue from the newest checkpoint in `out` whose frames (all from
    /// the start up to it) have whole files (refused if it is of another
    /// scene or program version).
    pub resume: bool,
}

impl SimulateOptions {
    /// Full simulation into `out`, progress shown automatically.
    pub fn new(out: impl Into<PathBuf>) -> Self {
        Self {
            out: out.into(),
            hair_only: false,
            render: false,
            progress: ProgressMode::Auto,
            resume: false,
        }
    }
}

/// Why a run stopped.
#[derive(Debug, thiserror::Error)]
pub enum PipelineError {
    /// The output folder or log could not be made.
    #[error("{path}: {reason}")]
    Output {
        /// The path.
        path: PathBuf,
        /// Why.
        reason: String,
    },
    /// The hair stage failed.
    #[error(transparent)]
    Hair(#[from] HairError),
    /// The fire simulation failed (non-finite values, budget).
    #[error(transparent)]
    Pyro(#[from] PyroError),
    /// A cache file could not be written.
    #[error(transparent)]
    Cache(#[from] VdbError),
    /// A preview render failed.
    #[error(transparent)]
    Render(#[from] RenderError),
    /// The previews' figure of a mesh head cannot be made (the mesh is the
    /// user's).
    #[error("hair: {0}")]
    Figure(#[from] crate::render::character::FigureError),
    /// Another run holds the output folder.
    #[error(transparent)]
    Locked(#[from] crate::io::lock::LockError),
    /// What the shot brings (its camera) cannot be read.
    #[error(transparent)]
    Shot(#[from] crate::body::BodyError),
    /// `--resume` cannot continue from what is in the folder.
    #[error("{0}")]
    Resume(String),
    /// A frame's checkpoint could not be written; the frame's own files
    /// (cache, hair OBJ and sidecar) are complete, and logged.
    #[error(
        "{source}; frames up to {frame} are complete on disk and logged, \
             and --resume continues from the newest checkpoint before it"
    )]
    Checkpoint {
        /// The frame.
        frame: u32,
        /// Bytes of its cache.
        cache_bytes: u64,
        /// Why the checkpoint failed.
        source: Box<PipelineError>,
    },
    /// SIGINT or SIGTERM stopped the run at a frame boundary; every
    /// finished frame is on disk.
    #[error("stopped by {} after frame {}", crate::signals::name(*signal),
        last_frame.map_or("none".to_string(), |f| f.to_string()))]
    Interrupted {
        /// The signal.
        signal: i32,
        /// The last frame whose files are complete.
        last_frame: Option<u32>,
        /// The frame of the newest checkpoint, where `--resume` continues.
        checkpoint: Option<u32>,
    },
}

/// What a whole run did.
#[derive(Debug, Clone, Default, Serialize)]
pub struct RunSummary {
    /// Frames simulated.
    pub frames: u32,
    /// Wall time, s.
    pub seconds: f64,
    /// Largest resident memory seen, bytes.
    pub peak_rss_bytes: u64,
    /// Bytes of `.vdb` written.
    pub cache_bytes: u64,
    /// Largest active voxel count of a frame.
    pub max_active_voxels: u64,
    /// Per frame this run cached, whether its cache holds fire
    /// ([`crate::io::vdb::holds_fire`]), for the shot's stage to count
    /// without reading them back.
    #[serde(skip)]
    pub holds_fire: std::collections::BTreeMap<u32, bool>,
}

impl PipelineError {
    /// Whether a stage gave its work up for a stop request ([`crate::signals`]).
    pub fn is_stop(&self) -> bool {
        matches!(
            self,
            PipelineError::Hair(HairError::Stopped)
                | PipelineError::Pyro(PyroError::Stopped { .. })
        )
    }
}

/// The run was stopped by `signal`; `last_frame` is the last frame
/// whose files are complete.
fn interrupted(out: &Path, name: &str, signal: i32, last_frame: Option<u32>) -> PipelineError {
    PipelineError::Interrupted {
        signal,
        last_frame,
        checkpoint: crate::io::checkpoint::list(out, name).last().map(|c| c.0),
    }
}

fn io_err(path: &Path, e: impl ToString) -> PipelineError {
    PipelineError::Output {
        path: path.to_path_buf(),
        reason: e.to_string(),
    }
}

/// Runs the shot. Memory follows the active region, not the frame count:
/// each frame's sources and cache buffers are dropped before the next.
pub fn simulate(scene: &Scene, opts: &SimulateOptions) -> Result<RunSummary, PipelineError> {
    // 1. The shot's folder: its lock, where the run starts, its log.
    let (mut shot, hair) = Shot::open(scene, opts)?;
    // 2. The frames. The hair side runs one frame ahead on its own thread:
    // hair, control field and fuel source of frame f + 1 are built while
    // the fire of frame f simulates (they do not depend on the fire),
    // filling the moments the fire leaves a core idle. A rendezvous channel
    // keeps it one frame ahead; a failed or stopped frame hangs up on it.
    let stopped = std::thread::scope(|threads| {
        let (to_fire, from_hair) = std::sync::mpsc::sync_channel(0);
        threads.spawn(move || hair_side(hair, to_fire));
        shot.frames(from_hair)
    });
    // 3. The end: the last files down, the earlier run settled, the summary.
    shot.finish(stopped)
}
