//! `firehair usd`: the scene of a cache folder, and the line that reports a
//! written stage.

use std::path::Path;

use firehair::scene::Scene;
use firehair::usd::StageReport;

use super::{out, CliError};

/// Runs `firehair usd`: the stage of the cache folder `dir`.
pub fn run(dir: &Path, name: Option<&str>, quiet: bool) -> Result<(), CliError> {
    let scene = cache_scene(dir, name)?;
    let report = firehair::usd::write_stage(dir, &scene).map_err(|e| {
        if e.is_input() {
            CliError::input(e)
        } else {
            CliError::run(e)
        }
    })?;
    if !quiet {
        out::err_line!("{}", summary(&report));
    }
    Ok(())
}

/// The effective scene `simulate` wrote into `dir`: `dir/<name>.scene.toml`
/// for `name`, or the only one there is.
pub fn cache_scene(dir: &Path, name: Option<&str>) -> Result<Scene, CliError> {
    if let Some(n) = name {
        let path = dir.join(format!("{n}.scene.toml"));
        if let Err(e) = firehair::files::regular::check(&path) {
            return Err(CliError::input(format!(
                "{}: {e} (the scene simulate writes beside a cache named `{n}`)",
                path.display()
            )));
        }
        return Scene::load(&path).map_err(CliError::input);
    }
    let names = Scene::run_names(dir).map_err(|e| {
        CliError::input(format!(
            "{}: cannot read the cache folder: {e}",
            dir.display()
        ))
    })?;
    match names.as_slice() {
        [one] => Scene::load(&dir.join(format!("{one}.scene.toml"))).map_err(CliError::input),
        [] => Err(CliError::input(format!(
            "{}: no <name>.scene.toml here (is it a folder `firehair simulate` wrote?)",
            dir.display()
        ))),
        many => Err(CliError::input(format!(
            "{}: several caches ({}); choose one with --name",
            dir.display(),
            many.join(", ")
        ))),
    }
}

/// "wrote out/firehair.usda: 48 frames (48 with fire), 12 KiB + 310 KiB of clips".
pub fn summary(r: &StageReport) -> String {
    format!(
        "wrote {}: {} frames ({} with fire), {:.0} KiB + {:.0} KiB of per-frame clips",
        r.stage.display(),
        r.frames,
        r.fire_frames,
        r.stage_bytes as f64 / 1024.0,
        r.clip_bytes as f64 / 1024.0
    )
}
