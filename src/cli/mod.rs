//! The command-line interface (clap derive). Each subcommand parses its
//! arguments here and calls into the library; only `main` exits.

pub mod allocator;
pub mod args;
pub mod child;
pub mod farm;
pub mod frames;
pub mod inspect;
pub mod merge;
pub mod out;
pub mod render;
pub mod score;
pub mod simulate;
pub mod stage_probe;
pub mod usd;
pub mod wedge;

pub use args::{Cli, Command};

use std::path::Path;

use firehair::progress::ProgressMode;
use firehair::scene::Scene;

/// A failure to report: the message and the exit code.
pub struct Failure {
    /// What to print.
    pub message: String,
    /// The exit code: 2 the user's input, 1 a run failure, 128 + n a signal.
    pub code: u8,
}

impl Failure {
    /// Bad input from the user (scene, flags, files): exit code 2.
    pub fn input(message: impl ToString) -> Self {
        Self {
            message: message.to_string(),
            code: 2,
        }
    }
    /// The run itself failed (I/O, numerical blow-up): exit code 1.
    pub fn run(message: impl ToString) -> Self {
        Self {
            message: message.to_string(),
            code: 1,
        }
    }
}

/// Loads a scene (or the built-in one) and applies `--set` overrides.
pub fn load_scene(path: Option<&Path>, overrides: &[String]) -> Result<Scene, Failure> {
    let mut scene = match path {
        Some(p) => Scene::load(p).map_err(Failure::input)?,
        None => Scene::builtin(),
    };
    for o in overrides {
        scene.apply_override(o).map_err(Failure::input)?;
    }
    Ok(scene)
}

/// The scene's name in messages: its path, or the built-in scene.
pub fn scene_name(path: Option<&Path>) -> String {
    path.map_or("<default scene>".to_string(), |p| p.display().to_string())
}

pub fn thread_pool(threads: Option<usize>) -> Result<(), Failure> {
    if let Some(n) = threads {
        let most = args::MAX_THREADS;
        if n == 0 {
            return Err(Failure::input(format!(
                "--threads must be at least 1 (allowed: 1 to {most})"
            )));
        }
        if n > most {
            return Err(Failure::input(format!(
                "--threads {n} is out of range (allowed: 1 to {most})"
            )));
        }
        rayon::ThreadPoolBuilder::new()
            .num_threads(n)
            .build_global()
            .map_err(|e| Failure::run(format!("cannot start {n} threads: {e}")))?;
    }
    Ok(())
}

pub fn progress_mode(quiet: bool) -> ProgressMode {
    if quiet {
        ProgressMode::Quiet
    } else {
        ProgressMode::Auto
    }
}
