//! `firehair simulate`: the scene (or the built-in one) with `--set` and
//! `--frames`, checked, then [`firehair::pipeline::simulate`] into `--out`,
//! then the USD stage. A signal's stop is one plain line that prints the
//! command to resume (exit 130 or 143); set-up errors are the user's (exit
//! 2), run failures exit 1.
//!
//! ```text
//! firehair simulate shot.toml -o out --frames 1-48 --set pyro.voxel_size=0.01
//! ```

use std::path::{Path, PathBuf};

use clap::Args;
use firehair::pipeline::{simulate, PipelineError, SimulateOptions};

use super::frames::parse_frames;
use super::{load_scene, out, progress_mode, scene_name, thread_pool, CliError};

/// The arguments of `firehair simulate`.
#[derive(Debug, Clone, Args)]
pub struct SimulateArgs {
    /// Scene file (TOML). Omit to run the built-in default scene.
    pub scene: Option<PathBuf>,
    /// Output folder (created if missing).
    #[arg(long, short, default_value = "out")]
    pub out: PathBuf,
    /// Frames to simulate, "A-B" or "A"; overrides output.frame_start and output.frame_end.
    #[arg(long, value_name = "A-B")]
    pub frames: Option<String>,
    /// Worker threads (default: all cores). Results are identical for any count.
    #[arg(long, value_name = "N")]
    pub threads: Option<usize>,
    /// Override a scene value, e.g. --set pyro.dissipation=0.3 (repeatable; same validation as the file).
    #[arg(long = "set", value_name = "SECTION.KEY=VALUE")]
    pub set: Vec<String>,
    /// Simulate and write only the hair (fast look development).
    #[arg(long)]
    pub hair_only: bool,
    /// Build the fire procedurally from the strands instead of simulating it (thesis §9.1;
    /// the scene's [procedural] section, as --set procedural.enabled=true): look development
    /// in seconds, and crowds.
    #[arg(long)]
    pub procedural: bool,
    /// Also render a preview EXR and PNG of every frame as it is written.
    #[arg(long)]
    pub render: bool,
    /// Continue the run in DIR from its newest checkpoint (DIR/<name>.<frame>.checkpoint,
    /// written every output.checkpoint_every frames) whose frame's files are complete;
    /// refused if the scene or firehair's version differs. The frames written are
    /// byte-identical to an uninterrupted run's.
    #[arg(long)]
    pub resume: bool,
}

/// Runs `firehair simulate`.
pub fn run(args: SimulateArgs, quiet: bool) -> Result<(), CliError> {
    let SimulateArgs {
        scene: scene_path,
        out,
        frames,
        threads,
        mut set,
        hair_only,
        procedural,
        render,
        resume,
    } = args;
    let flags = Flags { procedural, render };
    let again = resume_command(scene_path.as_deref(), &out, frames.as_deref(), &set, flags);
    if procedural {
        set.push("procedural.enabled=true".to_string());
    }
    let mut scene = load_scene(scene_path.as_deref(), &set)?;
    if let Some(f) = &frames {
        let (a, b) = parse_frames(f)?;
        if a > scene.output.frame_start && !resume && !quiet {
            out::err_line!(
                "note: --frames {f} starts the shot at frame {a}: the hair starts from its \
                 groom and the fire from nothing (frames {}-{} are not simulated first)",
                scene.output.frame_start,
                a - 1
            );
        }
        scene.output.frame_start = a;
        scene.output.frame_end = b;
    }
    let file = scene_name(scene_path.as_deref());
    scene.validate(&file).map_err(CliError::input)?;
    // The pool first: checking the inputs already runs parallel work.
    thread_pool(threads)?;
    let warnings = scene.check_inputs(&file).map_err(CliError::input)?;
    if !quiet {
        for w in &warnings {
            out::err_line!("warning: {w}");
        }
    }
    let options = SimulateOptions {
        out,
        hair_only,
        render,
        progress: progress_mode(quiet),
        resume,
    };
    firehair::signals::install().map_err(CliError::run)?;
    let summary = simulate(&scene, &options).map_err(|e| match e {
        PipelineError::Interrupted {
            signal,
            last_frame,
            checkpoint,
        } => {
            let after = last_frame.map_or("before the first frame".to_string(), |f| {
                format!("after frame {f}")
            });
            let how = match checkpoint {
                Some(_) => format!("resume with: {again} --resume"),
                None => format!("no checkpoint was written; run again with: {again}"),
            };
            let name = firehair::signals::name(signal);
            CliError::stopped(signal, format!("interrupted by {name} {after}; {how}"))
        }
        // The scene cannot be set up (files, keyframes), the folder is
        // in use or the checkpoint is another run's: the user's to fix.
        e if matches!(&e, PipelineError::Hair(h) if h.is_setup()) => CliError::input(e),
        e @ (PipelineError::Locked(_)
        | PipelineError::Shot(_)
        | PipelineError::Resume(_)
        | PipelineError::Figure(_)) => CliError::input(e),
        e => CliError::run(e),
    })?;
    if scene.output.usd {
        let (out, fire) = (&options.out, &summary.holds_fire);
        let report = firehair::usd::write_stage_of_run(out, &scene, fire).map_err(CliError::run)?;
        if !quiet {
            out::err_line!("{}", super::usd::summary(&report));
        }
    }
    Ok(())
}

/// The switches of a run that its resume command repeats.
#[derive(Debug, Clone, Copy)]
struct Flags {
    procedural: bool,
    render: bool,
}

/// The `simulate` command line that continues this run (without `--resume`).
fn resume_command(
    scene: Option<&Path>,
    out: &Path,
    frames: Option<&str>,
    set: &[String],
    flags: Flags,
) -> String {
    let quote = firehair::farm::script::quote;
    let mut words = vec!["firehair".to_string(), "simulate".to_string()];
    words.extend(scene.map(|p| quote(&p.to_string_lossy())));
    words.extend(["-o".to_string(), quote(&out.to_string_lossy())]);
    if let Some(f) = frames {
        words.extend(["--frames".to_string(), quote(f)]);
    }
    for s in set {
        words.extend(["--set".to_string(), quote(s)]);
    }
    if flags.procedural {
        words.push("--procedural".into());
    }
    if flags.render {
        words.push("--render".into());
    }
    words.join(" ")
}
