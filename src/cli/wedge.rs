//! `firehair wedge`: one shot run once per combination of `--vary` values
//! ([`firehair::wedge`]), each variant in its own folder `DIR/<values>/` with
//! its effective scene beside its cache, run locally as many at once as the
//! cores allow (the cores shared between them), then `DIR/wedge_sheet.png`:
//! a row per variant, a column per chosen frame, each cell labelled with the
//! variant's values and its fire-follows-hair score.
//!
//! Each variant runs as `firehair simulate DIR/<values>/<name>.scene.toml
//! --out DIR/<values>`, the same command a farm task runs, with its output in
//! `DIR/<values>/simulate.log`.

use std::path::{Path, PathBuf};
use std::process::{Command, Stdio};
use std::sync::atomic::{AtomicUsize, Ordering};
use std::sync::Mutex;
use std::time::Instant;

use clap::Args;
use firehair::render::cache::render_vdb_with_figure;
use firehair::render::character::{Figure, FigureAtFrames};
use firehair::render::sheet::{labelled_sheet, Raster, SheetCell};
use firehair::scene::{reference, Scene};
use firehair::wedge::{self, Manifest, Variant, Vary};

use super::{out, CliError};

/// The arguments of `firehair wedge` (also the wedge part of `farm submit`).
#[derive(Debug, Clone, Args)]
pub struct WedgeArgs {
    /// Scene file (TOML). Omit to run the built-in default scene.
    pub scene: Option<PathBuf>,
    /// A parameter and the values it takes, e.g. --vary control.noise_amplitude=0,0.3,0.6
    /// (repeatable: the variants are every combination).
    #[arg(long, value_name = "SECTION.KEY=V1,V2")]
    pub vary: Vec<String>,
    /// The wedge folder: one subfolder per variant, named after its values.
    #[arg(long, short)]
    pub out: PathBuf,
    /// Frames to simulate, "A-B" or "A"; overrides output.frame_start and output.frame_end.
    #[arg(long, value_name = "A-B")]
    pub frames: Option<String>,
    /// Frames shown as the sheet's columns, e.g. "24,48" (default: first, middle, last); each
    /// frame once, within the simulated frames, at most 64.
    #[arg(long, value_name = "LIST")]
    pub sheet_frames: Option<String>,
    /// Also render a preview EXR and PNG of every frame (into DIR/<values>/render).
    #[arg(long)]
    pub render: bool,
    /// Override a scene value for every variant (repeatable; same validation as the file).
    #[arg(long = "set", value_name = "SECTION.KEY=VALUE")]
    pub set: Vec<String>,
}

/// `firehair wedge`: the wedge, and whether to resume it.
#[derive(Debug, Clone, Args)]
pub struct WedgeCommand {
    /// The wedge.
    #[command(flatten)]
    pub wedge: WedgeArgs,
    /// Finish a stopped wedge: every variant continues from its newest
    /// checkpoint (finished ones are kept). Give the same scene, --vary,
    /// --set and --frames as the stopped run (its message prints the command).
    #[arg(long)]
    pub resume: bool,
}

/// A planned wedge: its manifest and every variant's scene and folder.
pub struct Plan {
    /// What `DIR/wedge.json` holds.
    pub manifest: Manifest,
    /// Each variant's effective scene.
    pub scenes: Vec<Scene>,
    /// Each variant's folder.
    pub folders: Vec<PathBuf>,
}

impl Plan {
    /// A variant's scene file, beside its cache.
    pub fn scene_file(&self, k: usize) -> PathBuf {
        self.folders[k].join(format!("{}.scene.toml", self.manifest.name))
    }
}

/// Checks everything (scene, `--set`, every `--vary` value) before anything
/// is written; errors are the user's (exit 2).
pub fn plan(args: &WedgeArgs) -> Result<Plan, CliError> {
    let mut base = match &args.scene {
        Some(p) => Scene::load(p).map_err(CliError::input)?,
        None => Scene::builtin(),
    };
    for o in &args.set {
        base.apply_override(o).map_err(CliError::input)?;
    }
    if let Some(f) = &args.frames {
        let (a, b) = super::frames::parse_frames(f)?;
        base.output.frame_start = a;
        base.output.frame_end = b;
    }
    let (first, last) = (base.output.frame_start, base.output.frame_end);
    if last < first {
        return Err(CliError::input(format!(
            "output.frame_end ({last}) comes before output.frame_start ({first})"
        )));
    }
    let vary = args
        .vary
        .iter()
        .map(|v| Vary::parse(v))
        .collect::<Result<Vec<_>, _>>()
        .map_err(CliError::input)?;
    for (i, v) in vary.iter().enumerate() {
        if vary[..i].iter().any(|u| u.key == v.key) {
            return Err(CliError::input(format!(
                "--vary {}: {} is varied twice; give all its values in one --vary",
                args.vary[i], v.key
            )));
        }
    }
    wedge::check_count(&vary).map_err(CliError::input)?;
    let variants = wedge::variants(&vary);
    let scenes = wedge::variant_scenes(&base, &variants).map_err(CliError::input)?;
    let name = base.output.name.clone();
    if let Some(s) = scenes.iter().find(|s| s.output.name != name) {
        return Err(CliError::input(format!(
            "--vary output.name: every variant keeps the cache name `{name}` (got `{}`); the folder tells them apart",
            s.output.name
        )));
    }
    let sheet_frames = match &args.sheet_frames {
        Some(list) => {
            let ranges = super::frames::parse_frame_list(list)?;
            wedge::sheet_frames(&ranges, first, last)
                .map_err(|e| CliError::input(format!("--sheet-frames {list}: {e}")))?
        }
        None => wedge::default_sheet_frames(first, last),
    };
    let names: Vec<String> = variants.iter().map(Variant::folder).collect();
    if let Some((i, n)) = names
        .iter()
        .enumerate()
        .find(|(i, n)| names[..*i].contains(n))
    {
        return Err(CliError::input(format!(
            "--vary: variants {} and {} share the folder {n}; give each value once",
            names.iter().position(|m| m == n).unwrap_or(0) + 1,
            i + 1
        )));
    }
    let folders = names.iter().map(|n| args.out.join(n)).collect();
    Ok(Plan {
        manifest: Manifest {
            vary,
            variants,
            name,
            frames: (first, last),
            sheet_frames,
        },
        scenes,
        folders,
    })
}

/// Creates the folders and writes `DIR/wedge.json` and every variant's scene.
pub fn write_plan(plan: &Plan, dir: &Path) -> Result<(), CliError> {
    for (k, folder) in plan.folders.iter().enumerate() {
        std::fs::create_dir_all(folder).map_err(|e| {
            CliError::run(format!(
                "{}: cannot create the folder: {e}",
                folder.display()
            ))
        })?;
        let path = plan.scene_file(k);
        let text = scene_text(&plan.scenes[k]);
        firehair::files::atomic::write_bytes(&path, &text)
            .map_err(|e| CliError::run(format!("{}: {}", path.display(), e.reason)))?;
    }
    plan.manifest.save(dir).map_err(CliError::run)
}

/// The arguments after `firehair` that simulate variant `k` into `out`
/// (its folder, or a part's; threads added by the caller).
pub fn simulate_args(plan: &Plan, k: usize, out: &Path, render: bool) -> Vec<String> {
    let mut a = vec![
        "--quiet".to_string(),
        "simulate".into(),
        plan.scene_file(k).display().to_string(),
        "--out".into(),
        out.display().to_string(),
    ];
    if render {
        a.push("--render".into());
    }
    a
}

/// How one variant's run ended.
enum Ending {
    Done,
    /// Stopped by a signal; the last line its run printed.
    Stopped(String),
    Failed(String),
}

/// Runs the wedge locally. With `resume`, every
/// variant continues from its newest checkpoint (a finished one is kept as
/// it is); the wedge must be the one planned in `DIR` before.
///
/// SIGINT or SIGTERM stops it: the signal is passed on to the running
/// variants, which stop at their next check keeping every finished frame; no
/// further variant starts; the message lists what finished and how to resume
/// (exit 130 or 143).
pub fn run(args: &WedgeArgs, resume: bool, quiet: bool) -> Result<(), CliError> {
    let plan = plan(args)?;
    if resume {
        same_wedge(&plan, &args.out)?;
    }
    write_plan(&plan, &args.out)?;
    let exe =
        std::env::current_exe().map_err(|e| CliError::run(format!("cannot find firehair: {e}")))?;
    firehair::signals::install().map_err(CliError::run)?;
    let cores = std::thread::available_parallelism().map_or(1, |n| n.get());
    let n = plan.folders.len();
    let (at_once, threads) = wedge::local_slots(n, cores);
    if !quiet {
        out::err_line!(
            "wedge: {n} variant(s) into {}, {at_once} at once with {threads} thread(s) each",
            args.out.display()
        );
    }
    let next = AtomicUsize::new(0);
    let endings: Mutex<Vec<Option<Ending>>> = Mutex::new((0..n).map(|_| None).collect());
    let start = Instant::now();
    std::thread::scope(|s| {
        for _ in 0..at_once {
            s.spawn(|| loop {
                if firehair::signals::stop_requested() {
                    return; // no further variant starts
                }
                let k = next.fetch_add(1, Ordering::SeqCst);
                if k >= n {
                    return;
                }
                let ending = run_variant(&exe, &plan, k, args.render, threads, resume);
                if matches!(ending, Ending::Done) && !quiet {
                    out::err_line!(
                        "wedge: {}: done ({:.1} s)",
                        plan.manifest.variants[k].label(),
                        start.elapsed().as_secs_f64()
                    );
                }
                if let Ok(mut e) = endings.lock() {
                    e[k] = Some(ending);
                }
            });
        }
    });
    let endings = endings.into_inner().unwrap_or_default();
    if let Some(signal) = firehair::signals::pending() {
        let message = stopped_message(&plan, &endings, signal, &resume_command(args));
        return Err(CliError::stopped(signal, message));
    }
    let failures: Vec<String> = endings
        .iter()
        .flatten()
        .filter_map(|e| match e {
            Ending::Failed(m) | Ending::Stopped(m) => Some(m.clone()),
            Ending::Done => None,
        })
        .collect();
    if !failures.is_empty() {
        return Err(CliError::run(failures.join("\n")));
    }
    let sheet = write_sheet(&args.out)?;
    if !quiet {
        out::err_line!(
            "wedge: {n} variant(s) in {:.1} s; sheet {}",
            start.elapsed().as_secs_f64(),
            sheet.display()
        );
    }
    Ok(())
}

/// Runs variant `k`'s simulation as a child process that stops with the wedge.
fn run_variant(
    exe: &Path,
    plan: &Plan,
    k: usize,
    render: bool,
    threads: usize,
    resume: bool,
) -> Ending {
    let label = plan.manifest.variants[k].label();
    let log = plan.folders[k].join("simulate.log");
    let status = std::fs::File::create(&log)
        .and_then(|f| Ok((f.try_clone()?, f)))
        .and_then(|(out, err)| {
            let mut cmd = Command::new(exe);
            cmd.args(simulate_args(plan, k, &plan.folders[k], render))
                .args(["--threads", &threads.to_string()])
                .args(resume.then_some("--resume"))
                .stdin(Stdio::null())
                .stdout(out)
                .stderr(err);
            super::child::run(cmd)
        });
    match status {
        Ok(st) if st.success() => Ending::Done,
        Ok(st) if super::child::stopped(&st) => {
            let said = std::fs::read_to_string(&log).unwrap_or_default();
            let last = said.lines().rev().find(|l| !l.trim().is_empty());
            let what = last
                .and_then(|l| l.strip_prefix("error: ").or(Some(l)))
                .map(|l| l.split(';').next().unwrap_or(l).trim().to_string())
                .unwrap_or_else(|| format!("stopped ({st})"));
            Ending::Stopped(format!("{label}: {what}"))
        }
        Ok(st) => Ending::Failed(format!(
            "{label}: simulate failed ({st}); see {}",
            log.display()
        )),
        Err(e) => Ending::Failed(format!("{label}: cannot run simulate: {e}")),
    }
}

/// What a stopped wedge says: what finished, what stopped, what never
/// started, and the command that finishes it.
fn stopped_message(plan: &Plan, endings: &[Option<Ending>], signal: i32, again: &str) -> String {
    let (mut done, mut stopped, mut never) = (Vec::new(), Vec::new(), Vec::new());
    for (k, e) in endings.iter().enumerate() {
        match e {
            Some(Ending::Done) => done.push(plan.manifest.variants[k].label()),
            Some(Ending::Stopped(m) | Ending::Failed(m)) => stopped.push(m.clone()),
            None => never.push(plan.manifest.variants[k].label()),
        }
    }
    let mut lines = vec![format!(
        "wedge stopped by {}: {} of {} variant(s) finished",
        firehair::signals::name(signal),
        done.len(),
        endings.len()
    )];
    for (what, v) in [
        ("finished", done),
        ("stopped", stopped),
        ("not started", never),
    ] {
        if !v.is_empty() {
            lines.push(format!("  {what}: {}", v.join("; ")));
        }
    }
    lines.push(format!("resume with: {again}"));
    lines.join("\n")
}

/// The command that resumes this wedge.
fn resume_command(args: &WedgeArgs) -> String {
    use firehair::farm::script::quote;
    let mut words = vec!["firehair".to_string(), "wedge".to_string()];
    words.extend(args.scene.iter().map(|p| quote(&p.to_string_lossy())));
    for v in &args.vary {
        words.extend(["--vary".to_string(), quote(v)]);
    }
    words.extend(["--out".to_string(), quote(&args.out.to_string_lossy())]);
    if let Some(f) = &args.frames {
        words.extend(["--frames".to_string(), quote(f)]);
    }
    if let Some(f) = &args.sheet_frames {
        words.extend(["--sheet-frames".to_string(), quote(f)]);
    }
    if args.render {
        words.push("--render".into());
    }
    for s in &args.set {
        words.extend(["--set".to_string(), quote(s)]);
    }
    words.push("--resume".into());
    words.join(" ")
}

/// A wedge resumes only into the folder it was planned in, with the same
/// variants and the same effective scenes.
fn same_wedge(plan: &Plan, dir: &Path) -> Result<(), CliError> {
    let again = "run it without --resume to start over";
    let before = Manifest::load(dir).map_err(|e| {
        CliError::input(format!(
            "--resume: {} holds no wedge to resume ({e}); {again}",
            dir.display()
        ))
    })?;
    if before != plan.manifest {
        return Err(CliError::input(format!(
            "--resume: the wedge in {} was planned with other --vary values, frames or sheet frames; {again}",
            dir.display()
        )));
    }
    for (k, v) in plan.manifest.variants.iter().enumerate() {
        let file = plan.scene_file(k);
        // The variant's run rewrites the file with its effective scene: the
        // same scene, in the run's own words.
        let same = Scene::load(&file).is_ok_and(|s| s.hash() == plan.scenes[k].hash());
        if !same {
            return Err(CliError::input(format!(
                "--resume: variant {}'s scene differs from {} (another scene or --set); {again}",
                v.label(),
                file.display()
            )));
        }
    }
    Ok(())
}

/// What a variant's scene file holds.
fn scene_text(scene: &Scene) -> String {
    format!(
        "# The effective scene of this wedge variant, written by `firehair wedge`.\n{}",
        reference::commented_scene(scene)
    )
}

/// Writes `DIR/wedge_sheet.png` from `DIR/wedge.json` and the variants'
/// caches: a row per variant, a column per sheet frame, each cell labelled
/// with the variant's values, the frame and the score. Returns its path.
pub fn write_sheet(dir: &Path) -> Result<PathBuf, CliError> {
    let m = Manifest::load(dir).map_err(CliError::run)?;
    let mut rows = Vec::new();
    for v in &m.variants {
        let folder = dir.join(v.folder());
        let scene_file = folder.join(format!("{}.scene.toml", m.name));
        let scene = Scene::load(&scene_file).map_err(CliError::run)?;
        let character = match scene.render.character {
            true => Some(
                FigureAtFrames::new(scene.hair_sections(), &scene.crowd).map_err(CliError::run)?,
            ),
            false => None,
        };
        let mut row = Vec::new();
        for &frame in &m.sheet_frames {
            let file = folder.join(scene.output.frame_file(frame));
            let figure = character
                .as_ref()
                .map_or(Figure::default(), |c| c.figure(frame));
            let cell = match render_vdb_with_figure(&file, &scene.render, &figure) {
                Ok(img) => {
                    let score = super::score::sheet_label(&file, frame);
                    let score = score.split_once('\n').map_or("", |(_, s)| s);
                    let small = img.downscale((scene.render.width / 320).max(1));
                    SheetCell {
                        image: Some(Raster::from_image(&small)),
                        label: format!("{}\nframe {frame}\n{score}", v.label()),
                    }
                }
                Err(e) => SheetCell {
                    image: None,
                    label: format!("{}\nframe {frame}: {e}", v.label()),
                },
            };
            row.push(cell);
        }
        rows.push(row);
    }
    let path = dir.join("wedge_sheet.png");
    let sheet = labelled_sheet(&rows).map_err(CliError::run)?;
    sheet.write_png(&path).map_err(CliError::run)?;
    Ok(path)
}
