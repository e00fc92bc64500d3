//! The command-line interface (clap derive). Each subcommand parses its
//! arguments here and calls into the library; only `main` exits.

pub mod allocator;
pub mod args;
pub mod child;
pub mod error;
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
pub use error::CliError;

use std::path::Path;

use firehair::progress::ProgressMode;
use firehair::scene::Scene;

/// Loads a scene (or the built-in one) and applies `--set` overrides.
pub fn load_scene(path: Option<&Path>, overrides: &[String]) -> Result<Scene, CliError> {
    let mut scene = match path {
        Some(p) => Scene::load(p).map_err(CliError::input)?,
        None => Scene::builtin(),
    };
    for o in overrides {
        scene.apply_override(o).map_err(CliError::input)?;
    }
    Ok(scene)
}

/// The scene's name in messages: its path, or the built-in scene.
pub fn scene_name(path: Option<&Path>) -> String {
    path.map_or("<default scene>".to_string(), |p| p.display().to_string())
}

pub fn thread_pool(threads: Option<usize>) -> Result<(), CliError> {
    if let Some(n) = threads {
        let most = args::MAX_THREADS;
        if n == 0 {
            return Err(CliError::input(format!(
                "--threads must be at least 1 (allowed: 1 to {most})"
            )));
        }
        if n > most {
            return Err(CliError::input(format!(
                "--threads {n} is out of range (allowed: 1 to {most})"
            )));
        }
        rayon::ThreadPoolBuilder::new()
            .num_threads(n)
            .build_global()
            .map_err(|e| CliError::run(format!("cannot start {n} threads: {e}")))?;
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
