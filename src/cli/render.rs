//! `firehair render`: preview images of cache folders or `.vdb` files, with
//! the character of each cache's scene, and a labelled sheet of several
//! caches side by side (thesis Fig 8.31: a column per cache, a row per frame).
//!
//! Each cache file's scene is `--scene` when given, else the effective scene
//! `simulate` wrote beside it (`DIR/X.scene.toml` for `DIR/X.0024.vdb`), else
//! the built-in default; `--set` applies to whichever is used.

use std::collections::{BTreeSet, HashMap};
use std::path::{Path, PathBuf};

use firehair::pipeline::render_cameras;
use firehair::progress::{Progress, ProgressMode};
use firehair::render::cache::{self, cache_name, frame_of, scene_file_for, CacheRenderError};
use firehair::render::character::{Figure, FigureAtFrames};
use firehair::render::sheet::{labelled_sheet, Raster, SheetCell};
use firehair::render::shot_camera::FrameCameras;
use firehair::render::{contact_sheet, MotionParameters, RenderError, RenderParameters};
use firehair::scene::Scene;

use clap::Args;

use super::frames::parse_frame_list;
use super::{progress_mode, thread_pool, CliError};

/// The arguments of `firehair render`.
#[derive(Debug, Clone, Args)]
pub struct RenderArgs {
    /// Cache folders or .vdb files.
    #[arg(required = true, value_name = "INPUT")]
    pub inputs: Vec<PathBuf>,
    /// Scene whose [render] and [character] sections are used for every input
    /// (default: each cache's own DIR/<name>.scene.toml, else built-in).
    #[arg(long)]
    pub scene: Option<PathBuf>,
    /// Frames to render: "A-B", "A", or a list such as "24,48" or "1-12,24".
    #[arg(long, value_name = "LIST")]
    pub frames: Option<String>,
    /// Output folder for the images.
    #[arg(long, short, default_value = "render")]
    pub out: PathBuf,
    /// Also write a labelled sheet PNG here: a column per cache, a row per frame.
    #[arg(long, value_name = "FILE.png")]
    pub sheet: Option<PathBuf>,
    /// Override a scene value, e.g. --set render.width=1280 (repeatable).
    #[arg(long = "set", value_name = "SECTION.KEY=VALUE")]
    pub set: Vec<String>,
    /// Worker threads (default: all cores).
    #[arg(long, value_name = "N")]
    pub threads: Option<usize>,
}

/// Runs `firehair render`, a sheet cell labelled by `label`: bad input (a
/// missing folder, a bad scene, colliding outputs) exits 2, a failed read,
/// render or write 1.
pub fn run(
    args: &RenderArgs,
    label: &dyn Fn(&Path, u32) -> String,
    quiet: bool,
) -> Result<(), CliError> {
    let ranges = args.frames.as_deref().map(parse_frame_list).transpose()?;
    thread_pool(args.threads)?;
    render(&RenderJob {
        inputs: &args.inputs,
        frames: ranges.as_deref(),
        scene: args.scene.as_deref(),
        overrides: &args.set,
        out: &args.out,
        sheet: args.sheet.as_deref(),
        label,
        mode: progress_mode(quiet),
    })
}

/// What to render and where.
pub struct RenderJob<'a> {
    /// Cache folders or `.vdb` files.
    pub inputs: &'a [PathBuf],
    /// Inclusive frame ranges to render (all frames when `None`).
    pub frames: Option<&'a [(u32, u32)]>,
    /// `--scene`: one scene for every cache instead of each one's own.
    pub scene: Option<&'a Path>,
    /// `--set` overrides, applied to every scene.
    pub overrides: &'a [String],
    /// Output folder of the per-frame images.
    pub out: &'a Path,
    /// Where to write the labelled sheet, if anywhere.
    pub sheet: Option<&'a Path>,
    /// The label of a sheet cell from its cache file and frame.
    pub label: &'a dyn Fn(&Path, u32) -> String,
    /// Progress display.
    pub mode: ProgressMode,
}

/// The label of a sheet cell until the caller passes another: the cache's
/// name, then its frame.
pub fn default_label(file: &Path, frame: u32) -> String {
    format!("{}\nframe {frame}", cache_name(file))
}

/// The `.vdb` files to render, sorted by frame, filtered by inclusive ranges.
pub fn cache_files(input: &Path, frames: Option<&[(u32, u32)]>) -> Result<Vec<PathBuf>, CliError> {
    if input.is_file() {
        return Ok(vec![input.to_path_buf()]);
    }
    // Neither a file nor a folder: say what it is (a FIFO, a device, nothing).
    if !input.is_dir() {
        let e = firehair::files::regular::check(input).err();
        let why = e.map_or("cannot be read".to_string(), |e| e.to_string());
        return Err(CliError::input(format!("{}: {why}", input.display())));
    }
    let files = cache::vdb_files(input, |frame| match (frames, frame) {
        (Some(ranges), Some(f)) => ranges.iter().any(|&(a, b)| (a..=b).contains(&f)),
        (Some(_), None) => false,
        (None, _) => true,
    })
    .map_err(CliError::input)?;
    if files.is_empty() {
        let m = format!("{}: no .vdb files to render", input.display());
        return Err(CliError::input(m));
    }
    Ok(files)
}

/// A cache's render settings: its scene's `[render]`, its character and its
/// frame rate (the motion vectors; the scene's camera holds still).
struct Look {
    params: RenderParameters,
    character: Option<FigureAtFrames>,
    fps: f32,
    cameras: FrameCameras,
}

/// Finds and loads each cache file's scene once.
struct Looks<'a> {
    job: &'a RenderJob<'a>,
    by_scene: HashMap<PathBuf, Look>,
}

impl Looks<'_> {
    fn look(&mut self, file: &Path, progress: &mut Progress) -> Result<&Look, CliError> {
        let own = scene_file_for(file);
        let key = match self.job.scene {
            Some(s) => s.to_path_buf(),
            None if own.is_file() => own.clone(),
            None => PathBuf::new(), // the built-in scene
        };
        if !self.by_scene.contains_key(&key) {
            let mut scene = if key.as_os_str().is_empty() {
                progress.log(&format!(
                    "{}: not found, the built-in default scene sets the camera and character",
                    own.display()
                ));
                Scene::builtin()
            } else {
                Scene::load(&key).map_err(CliError::input)?
            };
            for o in self.job.overrides {
                scene.apply_override(o).map_err(CliError::input)?;
            }
            let character = match scene.render.character {
                true => Some(
                    FigureAtFrames::new(scene.hair_sections(), &scene.crowd).map_err(|e| {
                        CliError::input(format!("{}: the character: {e}", key.display()))
                    })?,
                ),
                false => None,
            };
            MotionParameters::at_fps(scene.output.fps)
                .map_err(|e| CliError::input(format!("{}: {e}", key.display())))?;
            let o = &scene.output;
            let cameras = render_cameras(&scene)
                .map_err(|e| CliError::input(format!("{}: {e}", key.display())))?;
            let look = Look {
                fps: o.fps,
                cameras,
                params: scene.render,
                character,
            };
            self.by_scene.insert(key.clone(), look);
        }
        Ok(&self.by_scene[&key])
    }
}

/// The character of a look at a file's frame (none without a frame number).
fn figure<'a>(look: &'a Look, file: &Path) -> Figure<'a> {
    match (&look.character, frame_of(file)) {
        (Some(c), Some(frame)) => c.figure(frame),
        _ => Figure::default(),
    }
}

/// A folder name for each input's images when there are several: its last
/// path component (a file's stem), which must differ between inputs.
fn image_folders(job: &RenderJob<'_>) -> Result<Vec<PathBuf>, CliError> {
    if job.inputs.len() == 1 {
        return Ok(vec![job.out.to_path_buf()]);
    }
    let mut seen = HashMap::new();
    let mut out = Vec::new();
    for input in job.inputs {
        let name = match input.is_file() {
            true => input.file_stem(),
            false => input.file_name(),
        }
        .map(|n| n.to_string_lossy().into_owned())
        .unwrap_or_else(|| "cache".into());
        if let Some(other) = seen.insert(name.clone(), input) {
            return Err(CliError::input(format!(
                "{} and {} would both write their images to {}: give the inputs different names",
                other.display(),
                input.display(),
                job.out.join(&name).display()
            )));
        }
        out.push(job.out.join(name));
    }
    Ok(out)
}

/// One sheet column: a cache (a name within an input) and its frames.
struct Column {
    name: String,
    frames: HashMap<u32, (PathBuf, Raster)>,
}

/// Renders every input's files to `<folder>/<stem>.exr|png` (the output
/// folder, or one subfolder per input when there are several), a contact
/// sheet per input of several frames, and the labelled sheet if asked.
pub fn render(job: &RenderJob<'_>) -> Result<(), CliError> {
    let mut inputs = Vec::new();
    for input in job.inputs {
        inputs.push(cache_files(input, job.frames)?);
    }
    let folders = image_folders(job)?;
    let total = inputs.iter().map(Vec::len).sum::<usize>();
    let mut progress = Progress::new(job.mode, total as u64);
    let mut looks = Looks {
        job,
        by_scene: HashMap::new(),
    };
    let mut columns: Vec<Column> = Vec::new();
    for (files, folder) in inputs.iter().zip(&folders) {
        std::fs::create_dir_all(folder).map_err(|e| {
            CliError::run(format!(
                "{}: cannot create the output folder: {e}",
                folder.display()
            ))
        })?;
        let first_column = columns.len();
        let mut thumbs = Vec::new();
        for f in files {
            let look = looks.look(f, &mut progress)?;
            let frame = frame_of(f).unwrap_or(0);
            let params = look.cameras.params_at(&look.params, frame);
            let motion = look
                .cameras
                .motion_at(&look.params, frame, look.fps)
                .map_err(|e| CliError::input(format!("{}: {e}", f.display())))?;
            let img =
                cache::render_vdb_with_figure_and_motion(f, &params, &figure(look, f), &motion)
                    .map_err(|e| {
                        match e {
                            // A broken or unsupported cache file is bad input, and
                            // so is a camera the scene or `--set` cannot build (as
                            // for `simulate`, which checks it before the run).
                            CacheRenderError::Read(_)
                            | CacheRenderError::Unsupported { .. }
                            | CacheRenderError::Render(RenderError::Camera(_)) => {
                                CliError::input(e)
                            }
                            _ => CliError::run(e),
                        }
                    })?;
            let stem = f
                .file_stem()
                .map(|s| s.to_string_lossy().into_owned())
                .unwrap_or_else(|| "frame".into());
            let [exr, _png] = cache::write_images(&img, folder, &stem).map_err(CliError::run)?;
            progress.frame_done(frame, &format!("wrote {}", exr.display()));
            if job.sheet.is_some() {
                let name = cache_name(f);
                let at = match columns[first_column..].iter().position(|c| c.name == name) {
                    Some(k) => first_column + k,
                    None => {
                        columns.push(Column {
                            name,
                            frames: HashMap::new(),
                        });
                        columns.len() - 1
                    }
                };
                let cell = (f.clone(), Raster::from_image(&img));
                columns[at].frames.insert(frame, cell);
            }
            if files.len() > 1 {
                // Thumbnails about 320 px wide keep the sheet readable at a glance.
                thumbs.push(img.downscale((look.params.width / 320).max(1)));
            }
        }
        if thumbs.len() > 1 {
            let cols = (thumbs.len() as f64).sqrt().ceil() as u32;
            let sheet = contact_sheet(&thumbs, cols).map_err(CliError::run)?;
            let path = folder.join("contact_sheet.png");
            sheet.write_png(&path).map_err(CliError::run)?;
            progress.log(&format!("contact sheet: {}", path.display()));
        }
    }
    if let Some(path) = job.sheet {
        write_sheet(&columns, job.label, path)?;
        progress.log(&format!(
            "sheet of {} cache(s): {}",
            columns.len(),
            path.display()
        ));
    }
    progress.finish(&format!(
        "rendered {total} frame(s) into {}",
        job.out.display()
    ));
    Ok(())
}

/// Lays the columns out with a row per frame any of them has.
fn write_sheet(
    columns: &[Column],
    label: &dyn Fn(&Path, u32) -> String,
    path: &Path,
) -> Result<(), CliError> {
    let frames: BTreeSet<u32> = columns
        .iter()
        .flat_map(|c| c.frames.keys().copied())
        .collect();
    let rows: Vec<Vec<SheetCell>> = frames
        .iter()
        .map(|&frame| {
            columns
                .iter()
                .map(|c| match c.frames.get(&frame) {
                    Some((file, raster)) => SheetCell {
                        image: Some(raster.clone()),
                        label: label(file, frame),
                    },
                    None => SheetCell {
                        image: None,
                        label: format!("{}\nno frame {frame}", c.name),
                    },
                })
                .collect()
        })
        .collect();
    let sheet = labelled_sheet(&rows).map_err(CliError::run)?;
    sheet.write_png(path).map_err(CliError::run)
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn frame_numbers_come_from_the_name() {
        assert_eq!(frame_of(Path::new("out/firehair.0024.vdb")), Some(24));
        assert_eq!(frame_of(Path::new("out/shot.vdb")), None);
        assert_eq!(
            default_label(Path::new("out/soft_long_dance.0024.vdb"), 24),
            "soft_long_dance\nframe 24"
        );
    }
}
