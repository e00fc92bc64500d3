//! `firehair score`: the fire-follows-hair score ([`firehair::score`])
//! of cached frames. A frame `DIR/X.0024.vdb` is scored from its grids
//! `temperature`, `flame` (each read when its weight in E is not 0) and
//! `vel`, against the strands in `DIR/X_hair.0024.obj`; R, the weights and
//! `reverse` come from `--scene`, else `DIR/X.scene.toml` (the effective
//! scene `simulate` writes), else the built-in scene, with `--set` on top.

use std::fmt::Write as _;
use std::path::{Path, PathBuf};

use firehair::files::regular::RegularFileError;
use firehair::grid::{Field, GridValue, Topology};
use firehair::hair::frame_files::{read_sidecar, read_strands};
use firehair::io::vdb::{self, VdbError, VdbFile};
use firehair::scene::Scene;
use firehair::score::{score_moving, FireHairScore, ScoreParameters};
use serde::Serialize;

use clap::Args;
use firehair::render::cache::{frame_of, vdb_files};

use super::frames::parse_frames;
use super::{load_scene, CliError};

/// The arguments of `firehair score`.
#[derive(Debug, Clone, Args)]
pub struct ScoreArgs {
    /// Cache folders or .vdb files.
    #[arg(required = true, value_name = "CACHE_DIR|FILE.vdb")]
    pub inputs: Vec<PathBuf>,
    /// Print JSON (per-frame numbers and the summary) instead of text.
    #[arg(long)]
    pub json: bool,
    /// Frames to score from a cache folder, "A-B" or "A".
    #[arg(long, value_name = "A-B")]
    pub frames: Option<String>,
    /// Scene for R, the weights of E and reverse (default: DIR/X.scene.toml, else built-in).
    #[arg(long, value_name = "SCENE")]
    pub scene: Option<PathBuf>,
    /// Override a scene value, e.g. --set control.tube_thickness=0.03 (repeatable).
    #[arg(long = "set", value_name = "SECTION.KEY=VALUE")]
    pub set: Vec<String>,
}

/// Runs `firehair score`: every cache file's score, as text or JSON.
pub fn run(args: ScoreArgs) -> Result<(), CliError> {
    let range = args.frames.as_deref().map(parse_frames).transpose()?;
    let explicit = (args.scene.as_deref())
        .map(|p| load_scene(Some(p), &args.set))
        .transpose()?;
    let files = cache_files(&args.inputs, range)?;
    let report = score_files(&files, explicit.as_ref(), &args.set)?;
    let text = match args.json {
        true => super::inspect::json(&report)?,
        false => text(&report),
    };
    super::inspect::print(&text)
}

/// One scored frame.
#[derive(Debug, Clone, Serialize)]
pub struct FrameScore {
    /// Frame number from the file name, if it has one.
    pub frame: Option<u32>,
    /// The `.vdb` file.
    pub file: PathBuf,
    /// The numbers.
    #[serde(flatten)]
    pub score: FireHairScore,
}

/// Minimum or mean of every number over the frames.
#[derive(Debug, Clone, Copy, Default, Serialize)]
pub struct Stats {
    /// follow.
    pub follow: f64,
    /// near.
    pub near: f64,
    /// cover.
    pub cover: f64,
    /// along (relative to the hair's motion).
    pub along: f64,
    /// along in the world frame.
    pub along_world: f64,
    /// Total of E.
    pub emission: f64,
    /// Voxels with fire.
    pub voxels: f64,
}

/// Frames, min and mean over the frames with fire.
#[derive(Debug, Clone, Serialize)]
pub struct Summary {
    /// Frames with fire (at least one voxel), which the min and mean are of.
    pub frames: usize,
    /// Smallest value of each number.
    pub min: Stats,
    /// Mean of each number.
    pub mean: Stats,
}

/// What `firehair score --json` prints.
#[derive(Debug, Clone, Serialize)]
pub struct Report {
    /// Per frame, in frame order.
    pub frames: Vec<FrameScore>,
    /// Over the frames.
    pub summary: Summary,
}

fn stats(s: &FireHairScore) -> [f64; 7] {
    [
        s.follow as f64,
        s.near as f64,
        s.cover as f64,
        s.along as f64,
        s.along_world as f64,
        s.emission,
        s.voxels as f64,
    ]
}

fn from_array(a: [f64; 7]) -> Stats {
    let [follow, near, cover, along, along_world, emission, voxels] = a;
    Stats {
        follow,
        near,
        cover,
        along,
        along_world,
        emission,
        voxels,
    }
}

impl Summary {
    /// Min and mean over the `frames` with fire (zeros when none has): a
    /// frame without fire, such as the shot's start frame (the initial
    /// state at t = 0), has nothing to score.
    pub fn of(frames: &[FrameScore]) -> Summary {
        let lit: Vec<&FrameScore> = frames.iter().filter(|f| f.score.voxels > 0).collect();
        let n = lit.len();
        let (mut min, mut sum) = ([f64::INFINITY; 7], [0.0f64; 7]);
        for f in lit {
            for (k, v) in stats(&f.score).into_iter().enumerate() {
                min[k] = min[k].min(v);
                sum[k] += v;
            }
        }
        if n == 0 {
            min = [0.0; 7];
        }
        Summary {
            frames: n,
            min: from_array(min),
            mean: from_array(sum.map(|s| if n > 0 { s / n as f64 } else { 0.0 })),
        }
    }
}

/// The `.vdb` files named, folders expanded (filtered by the inclusive
/// frame range, sorted by frame).
pub fn cache_files(
    inputs: &[PathBuf],
    frames: Option<(u32, u32)>,
) -> Result<Vec<PathBuf>, CliError> {
    let mut out = Vec::new();
    for input in inputs {
        if !input.is_dir() {
            match firehair::files::regular::check(input) {
                Err(RegularFileError::Missing) => {
                    let m = format!("{}: no such file or folder", input.display());
                    return Err(CliError::input(m));
                }
                Err(e) => return Err(CliError::input(format!("{}: {e}", input.display()))),
                Ok(_) => {}
            }
            out.push(input.clone());
            continue;
        }
        let files = vdb_files(input, |frame| match (frames, frame) {
            (Some((a, b)), Some(f)) => (a..=b).contains(&f),
            (Some(_), None) => false,
            (None, _) => true,
        })
        .map_err(CliError::input)?;
        if files.is_empty() {
            let which = frames.map_or(String::new(), |(a, b)| format!(" of frames {a}-{b}"));
            return Err(CliError::input(format!(
                "{}: no .vdb files{which} to score",
                input.display()
            )));
        }
        out.extend(files);
    }
    Ok(out)
}

/// `X` and the frame text of `DIR/X.0024.vdb` (`X.vdb`: no frame).
fn name_and_frame(path: &Path) -> (String, Option<String>) {
    let stem = path
        .file_stem()
        .map(|s| s.to_string_lossy().into_owned())
        .unwrap_or_default();
    match stem.rsplit_once('.') {
        Some((name, frame)) if !frame.is_empty() && frame.bytes().all(|b| b.is_ascii_digit()) => {
            (name.to_string(), Some(frame.to_string()))
        }
        _ => (stem, None),
    }
}

/// The strand OBJ beside a cache file: `X.0024.vdb` → `X_hair.0024.obj`.
pub fn strands_file(vdb: &Path) -> PathBuf {
    let (name, frame) = name_and_frame(vdb);
    let file = match frame {
        Some(f) => format!("{name}_hair.{f}.obj"),
        None => format!("{name}_hair.obj"),
    };
    vdb.with_file_name(file)
}

/// The effective scene `simulate` wrote beside a cache file: `DIR/X.scene.toml`.
pub fn scene_file(vdb: &Path) -> PathBuf {
    vdb.with_file_name(format!("{}.scene.toml", name_and_frame(vdb).0))
}

/// A grid of the file as a field on its own topology, or an error naming both.
fn grid<T: GridValue>(
    file: &VdbFile,
    name: &str,
    why: &str,
    convert: impl Fn(&vdb::VdbGrid) -> Result<(Topology, Field<T>), VdbError>,
) -> Result<(Topology, Field<T>), CliError> {
    let g = file.grid(name).ok_or_else(|| {
        CliError::input(format!(
            "{}: no `{name}` grid ({why}; add \"{name}\" to output.grids)",
            file.path.display()
        ))
    })?;
    convert(g).map_err(|e| CliError::input(format!("{}: {e}", file.path.display())))
}

/// Scores one cache file against its strands.
pub fn score_file(path: &Path, p: &ScoreParameters) -> Result<FireHairScore, CliError> {
    let obj = strands_file(path);
    let strands = read_strands(&obj).map_err(CliError::input)?;
    let velocities = read_sidecar(&obj)
        .map_err(CliError::input)?
        .map(|s| s.velocities);
    let file = vdb::read(path).map_err(CliError::input)?;
    let scalar = |name: &str, why: &str| grid(&file, name, why, |g| g.to_scalar_field());
    let temperature = (p.temperature_weight != 0.0)
        .then(|| scalar("temperature", "render.temperature_weight is not 0"))
        .transpose()?;
    let flame = (p.flame_weight != 0.0)
        .then(|| scalar("flame", "render.flame_weight is not 0"))
        .transpose()?;
    let vel = grid(&file, "vel", "`along` needs the velocity", |g| {
        g.to_vector_field()
    })?;
    // One topology holding every grid's leaves.
    let mut topo = Topology::new(vel.0.transform);
    let parts = [
        temperature.as_ref().map(|t| &t.0),
        flame.as_ref().map(|f| &f.0),
    ];
    for t in parts.into_iter().flatten().chain([&vel.0]) {
        if t.transform != topo.transform {
            return Err(CliError::input(format!(
                "{}: the grids have different transforms ({:?} and {:?})",
                path.display(),
                t.transform,
                topo.transform
            )));
        }
        topo.union(t);
    }
    let onto =
        |g: &Option<(Topology, Field<f32>)>| g.as_ref().map(|(t, f)| f.copied_onto(t, &topo));
    let (temperature, flame) = (onto(&temperature), onto(&flame));
    let vel = vel.1.copied_onto(&vel.0, &topo);
    Ok(score_moving(
        &topo,
        temperature.as_ref(),
        flame.as_ref(),
        Some(&vel),
        &strands,
        velocities.as_deref(),
        p,
    ))
}

/// Scores every file: the scene is `explicit` if given, else the one
/// beside each file, else the built-in one, with `overrides` on top.
pub fn score_files(
    files: &[PathBuf],
    explicit: Option<&Scene>,
    overrides: &[String],
) -> Result<Report, CliError> {
    let mut frames = Vec::new();
    let mut scenes: Vec<(PathBuf, ScoreParameters)> = Vec::new();
    for f in files {
        let params = match explicit {
            Some(s) => s.score_parameters(),
            None => {
                let path = scene_file(f);
                match scenes.iter().find(|(p, _)| *p == path) {
                    Some((_, params)) => *params,
                    None => {
                        let mut scene = if path.is_file() {
                            Scene::load(&path).map_err(CliError::input)?
                        } else {
                            Scene::builtin()
                        };
                        for o in overrides {
                            scene.apply_override(o).map_err(CliError::input)?;
                        }
                        let params = scene.score_parameters();
                        scenes.push((path, params));
                        params
                    }
                }
            }
        };
        frames.push(FrameScore {
            frame: frame_of(f),
            file: f.clone(),
            score: score_file(f, &params)?,
        });
    }
    let summary = Summary::of(&frames);
    Ok(Report { frames, summary })
}

/// The label of a cell of `render --sheet` (thesis Fig 8.31): the cache's
/// name and frame, then its score (scene beside the cache), or why there is
/// none.
pub fn sheet_label(file: &Path, frame: u32) -> String {
    let head = super::render::default_label(file, frame).replace('\n', " ");
    match score_files(&[file.to_path_buf()], None, &[]) {
        Ok(r) => {
            let s = &r.frames[0].score;
            format!(
                "{head}\nfollow {:.2} near {:.2}\ncover {:.2} along {:.2}",
                s.follow, s.near, s.cover, s.along
            )
        }
        Err(_) => format!("{head}\nno score (no strands or vel)"),
    }
}

/// The report as text: a line per frame, then the minimum and the mean.
pub fn text(r: &Report) -> String {
    let mut s =
        String::from("frame   follow   near  cover   along  along_world     emission     voxels\n");
    let row = |s: &mut String, label: &str, v: [f64; 7]| {
        let _ = writeln!(
            s,
            "{label:>5}  {:7.4}  {:5.3}  {:5.3}  {:6.3}  {:11.3}  {:11.4e}  {:9.0}",
            v[0], v[1], v[2], v[3], v[4], v[5], v[6]
        );
    };
    for f in &r.frames {
        let label = f.frame.map_or_else(|| "-".to_string(), |n| n.to_string());
        row(&mut s, &label, stats(&f.score));
    }
    let st = |x: &Stats| {
        [
            x.follow,
            x.near,
            x.cover,
            x.along,
            x.along_world,
            x.emission,
            x.voxels,
        ]
    };
    row(&mut s, "min", st(&r.summary.min));
    row(&mut s, "mean", st(&r.summary.mean));
    s
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn files_beside_a_frame() {
        let v = Path::new("out/shot.0024.vdb");
        assert_eq!(strands_file(v), Path::new("out/shot_hair.0024.obj"));
        assert_eq!(scene_file(v), Path::new("out/shot.scene.toml"));
        let v = Path::new("a.b.vdb");
        assert_eq!(strands_file(v), Path::new("a.b_hair.obj"));
        assert_eq!(scene_file(v), Path::new("a.b.scene.toml"));
    }

    #[test]
    fn summary_is_min_and_mean() {
        let f = |follow: f32, voxels: u64| FrameScore {
            frame: None,
            file: PathBuf::new(),
            score: FireHairScore {
                follow,
                voxels,
                ..Default::default()
            },
        };
        // The frame without fire (the start frame's initial state) is left out.
        let s = Summary::of(&[f(0.0, 0), f(0.2, 10), f(0.6, 30)]);
        assert_eq!((s.frames, s.min.voxels, s.mean.voxels), (2, 10.0, 20.0));
        assert!((s.min.follow - 0.2).abs() < 1e-6 && (s.mean.follow - 0.4).abs() < 1e-6);
        assert_eq!(Summary::of(&[]).min.follow, 0.0);
    }
}
