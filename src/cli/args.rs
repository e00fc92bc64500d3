//! Arguments of every subcommand, with the help text users read.

use std::path::PathBuf;

use clap::{Parser, Subcommand};

/// firehair: art-directed fire-hair. Hair strands on an animated character
/// steer a sparse-grid fire simulation; the result is a per-frame OpenVDB
/// cache that Houdini, Blender and compositors load, plus preview renders.
///
/// Method: C. Wang, "Art Directed Fire-Hair Simulation", Texas A&M, 2016.
#[derive(Debug, Parser)]
#[command(name = "firehair", version = crate_version(), long_version = long_version(), propagate_version = true)]
pub struct Cli {
    /// Show nothing on stderr but errors.
    #[arg(long, short, global = true)]
    pub quiet: bool,
    /// What to do.
    #[command(subcommand)]
    pub command: Command,
}

fn crate_version() -> &'static str {
    firehair::build_info::VERSION
}

fn long_version() -> &'static str {
    static TEXT: std::sync::OnceLock<String> = std::sync::OnceLock::new();
    TEXT.get_or_init(firehair::build_info::long_version)
}

/// The subcommands.
#[derive(Debug, Subcommand)]
pub enum Command {
    /// Reads a [shot] stage's body and exits 0, or 2 with the error: the
    /// check `simulate`, `render` and `usd` run in a child process before
    /// reading a stage themselves, so a file that crashes the USD reader is
    /// refused.
    #[command(hide = true)]
    ProbeStage(super::stage_probe::ProbeArgs),
    /// Simulate a shot: hair, control field and fuel, fire; write one .vdb per frame.
    ///
    /// Writes DIR/<name>.<frame:04>.vdb (grids chosen by output.grids),
    /// DIR/<name>_hair.<frame:04>.obj with a velocity sidecar, and
    /// DIR/<name>.log.jsonl with per-frame timings and memory. Without SCENE
    /// the built-in default scene runs (print it with `firehair scene`).
    ///
    /// One run per folder: a second run into DIR is refused with the first
    /// one's process id (DIR/.firehair.lock; a lock left by a dead run is
    /// taken over). After each frame the whole state is checkpointed beside
    /// the cache; SIGINT or SIGTERM (Ctrl-C) stops the run within a second or
    /// two (the frame in progress is given up), keeps every finished frame,
    /// prints how to resume and exits 130 or 143; a second signal stops it at
    /// once, still removing the lock and temporary files. --resume continues
    /// from the newest checkpoint whose frames' files are all whole (damaged
    /// frames are simulated again).
    ///
    /// An earlier run of the same output.name in DIR is moved into
    /// DIR/.previous/ first, deleted once this run's first frame is
    /// complete, and put back if this run stops before that.
    Simulate(super::simulate::SimulateArgs),
    /// Describe .vdb files: grids, classes, value types, active voxels, ranges, bounds, metadata.
    ///
    /// Every file's layout is checked before OpenVDB reads it (masks, lengths, value blocks):
    /// a cut or corrupt file is refused as "truncated or corrupt: ..." (exit code 2). A grid
    /// that would take more than 512 MiB in memory once read (MAX_GRID_BYTES: its leaves,
    /// active tiles counted as the leaves they split into, node tables), or a file whose
    /// grids together would take more than 1 GiB (MAX_FILE_BYTES), is refused the same way,
    /// naming the grid and both numbers. render and score read files alike.
    Inspect(super::inspect::InspectArgs),
    /// Print the default scene with every parameter commented (meaning, unit, range, default).
    Scene {
        /// Print the parameter reference as Markdown tables instead.
        #[arg(long)]
        markdown: bool,
        /// Print this scene file's effective values (defaults filled in) instead of the default scene.
        #[arg(long, value_name = "SCENE")]
        from: Option<PathBuf>,
    },
    /// Render preview images (multi-layer EXR and sRGB PNG) of caches, with the character.
    ///
    /// Each cache file DIR/X.<frame>.vdb is rendered with the scene --scene,
    /// else DIR/X.scene.toml (written by simulate), else the built-in one.
    /// Several inputs write into OUT/<input name>/; with --sheet they are laid
    /// side by side, e.g. `firehair render A B C D --frames 24,48 --sheet fig.png`
    /// (a column per cache, a row per frame, thesis Fig 8.31).
    ///
    /// Files are read as `inspect` reads them: a corrupt file, a grid over 512 MiB in
    /// memory (MAX_GRID_BYTES) or a file over 1 GiB (MAX_FILE_BYTES) is refused (exit code 2)
    /// before OpenVDB allocates it.
    Render(super::render::RenderArgs),
    /// Score how well the fire of a cache follows its hair (follow, near, cover, along).
    ///
    /// For each frame DIR/X.<frame>.vdb: E = render.temperature_weight × temperature +
    /// render.flame_weight × flame (what the preview shows as flame; E at most 1e-6, the
    /// cache's default clip, counts as none) is measured against the strands of
    /// DIR/X_hair.<frame>.obj, with R = control.tube_thickness. follow: share of E within R
    /// of a strand; near: share within 4R (the rest is plume or cloud off the hair); cover:
    /// share of strand length with E at least 10% of E's 99th percentile in the nearest
    /// voxel's 3x3x3 neighbourhood; along: E-weighted mean cosine, within R, of the fire's
    /// velocity (grid vel) and the strand's root-to-tip tangent (flipped by control.reverse).
    /// Without fire every share is 0. The scene is --scene, else DIR/X.scene.toml (written by
    /// simulate), else the built-in one. Prints a line per frame and the min and mean over
    /// the frames.
    Score(super::score::ScoreArgs),
    /// Merge the parts of a procedural crowd, each run apart, into the whole crowd's caches.
    ///
    /// A part is a simulate folder of the crowd's scene with crowd.only = [first, last] (rows
    /// from 1) in procedural mode: its caches hold density, temperature and heat as drawn and
    /// the flow with its weight and instance (part_vel, part_weight, part_owner). Given every
    /// part, each covering the rows after the one before, the merge writes OUT/<name>.<frame>.vdb
    /// for every frame of the shot, bit for bit the cache one run of the whole crowd writes
    /// (each field the largest, each voxel's flow its strongest instance's, then the grids,
    /// clip and half floats of [output]), the parts' strands in row order as its hair files
    /// OUT/<name>_hair.<frame>.obj and .json, and OUT/<name>.scene.toml, the whole crowd's scene:
    /// render and score take the folder as a run's. Parts that are not of one scene, overlap,
    /// leave rows out or miss a frame are refused (exit 2).
    Merge {
        /// The parts' folders, in any order.
        #[arg(required = true, value_name = "PART_DIR")]
        parts: Vec<PathBuf>,
        /// Folder of the merged caches.
        #[arg(long, short, value_name = "DIR")]
        out: PathBuf,
    },
    /// Write the shot of a cache folder as a USD stage, DIR/<name>.usda.
    ///
    /// The stage (Y up, metres, time code = frame) holds the fire as a Volume with one
    /// OpenVDBAsset field per cached grid (file paths per frame, relative to the stage), the
    /// strands as linear BasisCurves (per-frame points and velocities in value clips under
    /// DIR/<name>_usd/), the character's head, neck and torso with their motion, and the render
    /// camera. The scene is the cache's DIR/<name>.scene.toml (written by simulate, which also
    /// writes the stage itself unless output.usd = false).
    Usd {
        /// Cache folder.
        #[arg(value_name = "DIR")]
        dir: PathBuf,
        /// The cache's name (output.name) when the folder holds several.
        #[arg(long)]
        name: Option<String>,
    },
    /// Run a wedge: the shot once per combination of --vary values, each in DIR/<values>/,
    /// then DIR/wedge_sheet.png (a row per variant, a column per chosen frame, with scores).
    ///
    /// Variants run as many at once as there are cores, sharing them. A --vary value the
    /// scene would refuse fails before anything runs, with the same message as --set.
    ///
    /// SIGINT or SIGTERM stops the running variants at their next check (every finished
    /// frame kept) and starts no more; --resume finishes the wedge.
    Wedge(super::wedge::WedgeCommand),
    /// Run a wedge on a Slurm cluster: submit, status, wait, retry (DIR/farm.json).
    ///
    /// A job array of simulations (one task per variant), per variant a render array over
    /// chunks of frames after its simulation (afterok), and the sheet job after all of them.
    /// DIR must be on a filesystem every node sees at the same path.
    Farm {
        /// What to do.
        #[command(subcommand)]
        action: super::farm::FarmAction,
    },
}

/// Most worker threads `--threads` accepts.
pub const MAX_THREADS: usize = 1024;

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn cli_is_well_formed() {
        use clap::CommandFactory;
        Cli::command().debug_assert();
    }
}
