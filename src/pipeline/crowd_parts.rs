//! A crowd split into parts and merged back (thesis §9.1, crowds): in
//! procedural mode a crowd's instances are independent, so each part
//! (`crowd.only = [first, last]`, rows from 1) runs on its own machine and
//! [`merge`] joins the parts' caches into the whole crowd's, frame by
//! frame, bit for bit what one run of the whole crowd writes.
//!
//! A part's cache ([`super::part_cache`]) holds what the merge needs rather than
//! what a renderer reads: `density`, `temperature` and `heat` as drawn (no
//! clipping, full floats), the cell-centred flow `part_vel` with its weight
//! `part_weight` and instance `part_owner` (see
//! [`crate::procedural::rasterize`]). The merge takes the largest of each
//! field and, per voxel, the strongest instance's flow: the rule the whole
//! crowd's rasterizer follows, so no sum is regrouped. It then writes each
//! frame through the same steps a run does (the MAC faces, `flame`, the
//! clip and the grids of `[output]`), with the whole crowd's scene hash,
//! and the parts' strands, in row order, as the whole crowd's hair files.
//!
//! ```no_run
//! use firehair::pipeline::crowd_parts::merge;
//! use std::path::PathBuf;
//! // Two parts of a ten-character crowd, rows 1–5 and 6–10, run apart.
//! let parts = [PathBuf::from("parts/1-5"), PathBuf::from("parts/6-10")];
//! let report = merge(&parts, std::path::Path::new("crowd")).unwrap();
//! assert_eq!(report.parts, 2);
//! ```

use std::collections::btree_map::Entry;
use std::collections::BTreeMap;
use std::path::{Path, PathBuf};

use glam::Vec3;
use rayon::prelude::*;

use super::frame_outputs::{write_scene, FrameCaches};
use super::part_cache::{part_label, PART_META};
use super::PipelineError;
use crate::control::ControlField;
use crate::grid::{tile_of, Mask, Transform, TILE_VOXELS};
use crate::hair::frame_files::{obj_path, read_sidecar, read_strands, write_hair_frame};
use crate::hair::{HairFrame, Strand};
use crate::io::vdb::{self, MetaValue, VdbError};
use crate::io::vdb::{Leaf, Leaves, VdbFile, VdbGrid};
use crate::procedural::rasterize::FireTile;
use crate::procedural::state_from_tiles;
use crate::scene::{Scene, SceneErrors};
use crate::source::FuelSource;

/// Why parts cannot be merged.
#[derive(Debug, thiserror::Error)]
pub enum MergeError {
    /// A part's folder has no scene of a run, or several.
    #[error("{dir}: {reason}")]
    NoRun { dir: PathBuf, reason: String },
    /// A part's scene does not load.
    #[error("{0}")]
    Scene(#[from] SceneErrors),
    /// The parts do not make one crowd.
    #[error("{dir}: {reason}")]
    Parts { dir: PathBuf, reason: String },
    /// A part's cache or hair file is missing or not one of a part.
    #[error("{path}: {reason}")]
    Cache { path: PathBuf, reason: String },
    /// A part's hair file cannot be read (the message names it).
    #[error("{0}")]
    Hair(String),
    /// A cache cannot be read or written.
    #[error(transparent)]
    Vdb(#[from] VdbError),
    /// The merged folder cannot be written.
    #[error("{path}: {reason}")]
    Write { path: PathBuf, reason: String },
}

impl MergeError {
    /// Whether the user's input is at fault (exit 2) rather than the run (1).
    pub fn is_input(&self) -> bool {
        !matches!(self, Self::Write { .. } | Self::Vdb(VdbError::Write(_)))
    }
}

/// What a merge did.
#[derive(Debug, Clone)]
pub struct MergeReport {
    /// The whole crowd's scene (the merged folder's).
    pub scene: Scene,
    /// Parts joined.
    pub parts: usize,
    /// Frames written.
    pub frames: u32,
    /// Active voxels of the last frame.
    pub active_voxels: u64,
    /// Per frame, whether its merged cache holds fire
    /// ([`crate::io::vdb::grids_hold_fire`]), for the stage to count.
    pub holds_fire: std::collections::BTreeMap<u32, bool>,
}

/// One part: its folder, scene and rows (from 1).
struct Part {
    dir: PathBuf,
    scene: Scene,
    first: u32,
    last: u32,
}

/// The run's scene in `dir` (its only `*.scene.toml`).
fn load_part(dir: &Path) -> Result<Part, MergeError> {
    let no_run = |reason: String| MergeError::NoRun {
        dir: dir.into(),
        reason,
    };
    let names = Scene::run_names(dir).map_err(|e| no_run(format!("cannot read: {e}")))?;
    let path = match &names[..] {
        [one] => dir.join(format!("{one}.scene.toml")),
        [] => return Err(no_run("no *.scene.toml: not the folder of a run".into())),
        _ => {
            return Err(no_run(
                "several *.scene.toml: the folder of more than one run".into(),
            ))
        }
    };
    let scene = Scene::load(&path)?;
    let parts = |reason: String| MergeError::Parts {
        dir: dir.into(),
        reason,
    };
    match scene.crowd.only[..] {
        [first, last] => Ok(Part {
            dir: dir.into(),
            scene,
            first,
            last,
        }),
        _ => Err(parts(
            "not a part of a crowd (its scene has no crowd.only)".into(),
        )),
    }
}

/// The whole crowd's scene, if the parts are one crowd: the same scene but
/// for `crowd.only`, their rows one after another from the first to the
/// last (sorted into that order).
fn whole_scene(parts: &mut [Part]) -> Result<Scene, MergeError> {
    parts.sort_by_key(|p| p.first);
    let without_part = |s: &Scene| {
        let mut s = s.clone();
        s.crowd.only.clear();
        s
    };
    let whole = without_part(&parts[0].scene);
    let rows = whole.crowd.instances.len() as u32;
    let mut next = 1;
    for p in parts.iter() {
        let fail = |reason: String| MergeError::Parts {
            dir: p.dir.clone(),
            reason,
        };
        if without_part(&p.scene).hash() != whole.hash() {
            return Err(fail(format!(
                "its scene differs from {}'s in more than crowd.only: the parts are not of one run",
                parts[0].dir.display()
            )));
        }
        if p.first != next {
            let why = match p.first < next {
                true => format!("rows {}-{} overlap an earlier part's", p.first, p.last),
                false => format!("rows {next}-{} are in no part", p.first - 1),
            };
            return Err(fail(why));
        }
        next = p.last + 1;
    }
    if next != rows + 1 {
        return Err(MergeError::Parts {
            dir: parts[parts.len() - 1].dir.clone(),
            reason: format!("rows {next}-{rows} of the crowd are in no part"),
        });
    }
    Ok(whole)
}

/// Merges the parts in `dirs` (each a `simulate` folder of a part of one
/// crowd) into `out`: every frame's cache and the whole crowd's scene.
pub fn merge(dirs: &[PathBuf], out: &Path) -> Result<MergeReport, MergeError> {
    let mut parts = dirs
        .iter()
        .map(|d| load_part(d))
        .collect::<Result<Vec<_>, _>>()?;
    if parts.is_empty() {
        return Err(MergeError::Parts {
            dir: out.into(),
            reason: "no parts to merge".into(),
        });
    }
    let whole = whole_scene(&mut parts)?;
    let write_err = |path: &Path, reason: String| MergeError::Write {
        path: path.into(),
        reason,
    };
    std::fs::create_dir_all(out).map_err(|e| write_err(out, e.to_string()))?;
    let o = &whole.output;
    let transform = Transform::new(whole.pyro.voxel_size, Vec3::ZERO);
    // Every part's every frame is there before anything is written.
    for frame in o.frame_start..=o.frame_end {
        for p in &parts {
            let path = p.dir.join(o.frame_file(frame));
            if !path.is_file() {
                return Err(MergeError::Cache {
                    path,
                    reason: "missing: the part has not written this frame".into(),
                });
            }
        }
    }
    // Frames are independent: merged in parallel, the first failure in
    // frame order reported.
    let job = FrameJob {
        parts: &parts,
        whole: &whole,
        caches: FrameCaches::new(&whole, out),
        out,
        transform,
    };
    let frames: Vec<u32> = (o.frame_start..=o.frame_end).collect();
    let merged: Vec<Result<(u64, bool), MergeError>> =
        frames.par_iter().map(|&f| job.merge_frame(f)).collect();
    let (mut active_voxels, mut holds_fire) = (0, std::collections::BTreeMap::new());
    for (&f, r) in frames.iter().zip(merged) {
        let burning;
        (active_voxels, burning) = r?;
        holds_fire.insert(f, burning);
    }
    let scene_path = out.join(format!("{}.scene.toml", o.name));
    write_scene(&whole, &scene_path).map_err(|e| write_err(&scene_path, e.to_string()))?;
    Ok(MergeReport {
        parts: parts.len(),
        frames: frames.len() as u32,
        active_voxels,
        holds_fire,
        scene: whole,
    })
}

/// What merging one frame reads.
struct FrameJob<'a> {
    parts: &'a [Part],
    whole: &'a Scene,
    /// As a run of the whole crowd writes them.
    caches: FrameCaches<'a>,
    out: &'a Path,
    transform: Transform,
}

impl FrameJob<'_> {
    /// Merges `frame` of every part into the whole crowd's cache and hair
    /// files; returns its active voxels and whether it holds fire.
    fn merge_frame(&self, frame: u32) -> Result<(u64, bool), MergeError> {
        let (whole, transform) = (self.whole, self.transform);
        let o = &whole.output;
        let mut tiles = BTreeMap::new();
        for p in self.parts {
            let path = p.dir.join(o.frame_file(frame));
            for t in read_part_tiles(&path, &part_label(&p.scene), transform)? {
                match tiles.entry(t.tile.to_array()) {
                    Entry::Vacant(e) => {
                        e.insert(t);
                    }
                    Entry::Occupied(mut e) => e.get_mut().merge(&t),
                }
            }
        }
        let tiles: Vec<FireTile> = tiles.into_values().collect();
        let time = frame_time(whole, frame);
        merge_hair(self.parts, self.out, &o.name, frame, time)?;
        let state = state_from_tiles(&tiles, &whole.procedural, transform, time);
        let vel = state.cell_centred_vel();
        let (control, fuel) = (ControlField::empty(transform), FuelSource::empty(transform));
        let path = self.out.join(o.frame_file(frame));
        let cannot = |e: PipelineError| MergeError::Write {
            path: path.clone(),
            reason: e.to_string(),
        };
        let caches = &self.caches;
        let (file, burning) =
            (caches.prepare(frame, &state, &vel, &[], &control, &fuel)).map_err(cannot)?;
        // As a run writes it: the same UUID, atomically, the folder synced.
        super::resume::commit_cache(file, caches.scene_hash(), frame).map_err(cannot)?;
        Ok((state.topo.active_voxels(), burning))
    }
}

/// Writes the strands of every part's hair files at `frame`, in row
/// order, as the whole crowd's (its OBJ and sidecar, as a run writes them).
fn merge_hair(
    parts: &[Part],
    out: &Path,
    name: &str,
    frame: u32,
    time: f32,
) -> Result<(), MergeError> {
    let mut all = HairFrame {
        time,
        strands: Vec::new(),
    };
    for p in parts {
        let obj = obj_path(&p.dir, name, frame);
        let bad = |reason: String| MergeError::Cache {
            path: obj.clone(),
            reason,
        };
        // The readers' messages name the file.
        let points = read_strands(&obj).map_err(|e| MergeError::Hair(e.to_string()))?;
        let side = read_sidecar(&obj)
            .map_err(|e| MergeError::Hair(e.to_string()))?
            .ok_or_else(|| bad("no sidecar (.json) beside it: not a run's hair".into()))?;
        if side.radii.len() != points.len() {
            return Err(bad(format!(
                "{} strands, its sidecar {}",
                points.len(),
                side.radii.len()
            )));
        }
        let strands = (points.into_iter().zip(side.radii).zip(side.velocities)).map(
            |((points, radius), velocities)| Strand {
                points,
                velocities,
                radius,
            },
        );
        all.strands.extend(strands);
    }
    write_hair_frame(out, name, frame, &all).map_err(|e| MergeError::Write {
        path: obj_path(out, name, frame),
        reason: e.to_string(),
    })
}

/// Shot time of `frame` (the start frame is 0), as the hair side takes it.
fn frame_time(scene: &Scene, frame: u32) -> f32 {
    crate::hair::frame_clock::frame_time(scene.output.frame_start, scene.output.fps, frame)
}

/// The fire tiles of a part's cache at `path`, checked to be the part
/// `label` on the lattice of `transform`.
fn read_part_tiles(
    path: &Path,
    label: &str,
    transform: Transform,
) -> Result<Vec<FireTile>, MergeError> {
    let bad = |reason: String| MergeError::Cache {
        path: path.into(),
        reason,
    };
    let file = vdb::read(path)?;
    match file.meta(PART_META) {
        Some(MetaValue::Str(s)) if s == label => {}
        Some(other) => {
            return Err(bad(format!(
                "{PART_META} is {other:?}, not \"{label}\": another run's cache"
            )))
        }
        None => return Err(bad(format!("no {PART_META}: not a part's cache"))),
    }
    let scalar = |name: &str| -> Result<&Vec<Leaf<f32>>, MergeError> {
        let g = (file.grid(name)).ok_or_else(|| bad(format!("no grid \"{name}\"")))?;
        check_lattice(&file, g, transform)?;
        match &g.leaves {
            Leaves::Scalar(l) => Ok(l),
            _ => Err(bad(format!("grid \"{name}\" is not a float grid"))),
        }
    };
    let (density, temperature, heat) =
        (scalar("density")?, scalar("temperature")?, scalar("heat")?);
    let (weight, owner) = (scalar("part_weight")?, scalar("part_owner")?);
    let vel = match file.grid("part_vel").map(|g| &g.leaves) {
        Some(Leaves::Vector(l)) => l,
        _ => return Err(bad("no vector grid \"part_vel\"".into())),
    };
    let n = density.len();
    if [
        temperature.len(),
        heat.len(),
        weight.len(),
        owner.len(),
        vel.len(),
    ] != [n; 5]
    {
        return Err(bad("its grids hold different tiles".into()));
    }
    let mut tiles = Vec::with_capacity(n);
    for i in 0..n {
        let origin = density[i].origin;
        let same = [&temperature[i], &heat[i], &weight[i], &owner[i]]
            .iter()
            .all(|l| l.origin == origin && l.mask == density[i].mask)
            && vel[i].origin == origin
            && vel[i].mask == density[i].mask;
        if !same {
            return Err(bad(format!("its grids differ at the tile at {origin}")));
        }
        let mut t = FireTile::empty(tile_of(origin));
        t.mask = density[i].mask;
        *t.density = *density[i].values;
        *t.temperature = *temperature[i].values;
        *t.heat = *heat[i].values;
        *t.vel = *vel[i].values;
        *t.weight = *weight[i].values;
        for o in 0..TILE_VOXELS {
            t.owner[o] = owner[i].values[o] as u32;
        }
        if t.mask == Mask::EMPTY {
            continue;
        }
        tiles.push(t);
    }
    Ok(tiles)
}

/// Refuses grid `g` of `file` unless it lies on the lattice of `transform`.
fn check_lattice(file: &VdbFile, g: &VdbGrid, transform: Transform) -> Result<(), MergeError> {
    let bad = |reason: String| MergeError::Cache {
        path: file.path.clone(),
        reason,
    };
    let t = g.transform().map_err(|e| bad(e.to_string()))?;
    match t == transform {
        true => Ok(()),
        false => Err(bad(format!(
            "grid \"{}\" of {} is on another lattice than the scene's",
            g.name,
            file.path.display()
        ))),
    }
}
