//! The shot's USD stage, built from a cache folder: `DIR/<name>.usda` with
//! the fire, the strands, the character and the camera, so that Solaris,
//! Karma or Omniverse open the shot as it is (see the module doc of
//! [`crate::usd`] for the layout).
//!
//! ```no_run
//! use firehair::usd::write_stage;
//! use firehair::scene::Scene;
//! let report = write_stage(std::path::Path::new("out"), &Scene::builtin()).unwrap();
//! println!("{} frames in {}", report.frames, report.stage.display());
//! ```

use std::collections::BTreeMap;
use std::path::{Path, PathBuf};

use glam::Vec3;
use rayon::prelude::*;

use super::prims::{camera_matrix, character_prims, transform_op, Transform};
use super::usda::{Layer, Value};
use crate::files::atomic::{write_bytes, WriteError};
use crate::files::obj::ObjData;
use crate::hair::crowd::characters_at_frames;
use crate::hair::frame_files::{obj_path, read_sidecar, read_strands};
use crate::hair::CharacterAtFrames;
use crate::io::output::{CacheGrid, OutputParameters};
use crate::render::character::head_mesh_file;
use crate::render::shot_camera::{follow_offsets, FrameCameras};
use crate::scene::Scene;

/// The root prim (the stage's default prim).
pub const ROOT: &str = "/Shot";

/// Why no stage was written.
#[derive(Debug, thiserror::Error)]
pub enum UsdError {
    /// The folder holds no hair file of the shot's frames.
    #[error("{}: no hair files {name}_hair.NNNN.obj for frames {first}-{last} (run `firehair simulate` first)", .dir.display())]
    NoHair {
        /// The cache folder.
        dir: PathBuf,
        /// The cache's name.
        name: String,
        /// The shot's first frame.
        first: u32,
        /// The shot's last frame.
        last: u32,
    },
    /// A frame's strands have another vertex count than the first frame's.
    #[error("{}: the strands changed their vertex count from frame {first}", .path.display())]
    VertexCount {
        /// The frame's hair file.
        path: PathBuf,
        /// The first frame on the stage.
        first: u32,
    },
    /// A hair file cannot be read.
    #[error(transparent)]
    Strands(#[from] crate::hair::frame_files::StrandsError),
    /// A hair file's velocity sidecar cannot be read.
    #[error(transparent)]
    Sidecar(#[from] crate::files::strand_sidecar::SidecarError),
    /// The crowd's characters cannot be placed.
    #[error(transparent)]
    Crowd(#[from] crate::hair::crowd::CrowdError),
    /// The groom's head mesh cannot be read.
    #[error("groom.mesh: {0}")]
    HeadMesh(#[from] crate::files::obj::ObjFileError),
    /// A stage file could not be written.
    #[error(transparent)]
    Write(#[from] WriteError),
}

impl UsdError {
    /// Whether the cache folder or the scene is at fault (the user's to
    /// fix), not the writing of the stage.
    pub fn is_input(&self) -> bool {
        !matches!(self, UsdError::Write(_))
    }
}

/// What [`write_stage`] wrote.
#[derive(Debug, Clone, PartialEq)]
pub struct StageReport {
    /// The top layer, `DIR/<name>.usda`.
    pub stage: PathBuf,
    /// Frames on the stage (those with a hair OBJ).
    pub frames: u32,
    /// Frames whose `.vdb` reads whole and holds fire (a temperature or
    /// flame voxel above zero; [`crate::io::vdb::holds_fire`]).
    pub fire_frames: u32,
    /// Bytes of the top layer.
    pub stage_bytes: u64,
    /// Bytes of the per-frame clip layers and the manifest together.
    pub clip_bytes: u64,
}

/// One frame's strands as the stage holds them.
struct HairSample {
    points: Vec<Vec3>,
    velocities: Vec<Vec3>,
    extent: [Vec3; 2],
}

/// The folder of the per-frame layers, relative to the stage.
pub fn clip_folder(name: &str) -> String {
    format!("{name}_usd")
}

/// Writes `dir/<name>.usda` and its per-frame layers for the cache `scene`
/// wrote into `dir` (`scene` is the run's effective scene).
pub fn write_stage(dir: &Path, scene: &Scene) -> Result<StageReport, UsdError> {
    write_stage_of_run(dir, scene, &BTreeMap::new())
}

/// [`write_stage`] after a run that knows, per frame it cached, whether
/// the cache holds fire (`holds_fire`): those frames are counted without
/// reading them back, the others (from an earlier run) are read.
pub fn write_stage_of_run(
    dir: &Path,
    scene: &Scene,
    holds_fire: &BTreeMap<u32, bool>,
) -> Result<StageReport, UsdError> {
    let o = &scene.output;
    let name = &o.name;
    let frames: Vec<u32> = (o.frame_start..=o.frame_end)
        .filter(|f| obj_path(dir, name, *f).is_file())
        .collect();
    let (Some(&first), Some(&last)) = (frames.first(), frames.last()) else {
        return Err(UsdError::NoHair {
            dir: dir.to_path_buf(),
            name: name.clone(),
            first: o.frame_start,
            last: o.frame_end,
        });
    };
    let clips = dir.join(clip_folder(name));
    std::fs::create_dir_all(&clips).map_err(|e| WriteError {
        path: clips.clone(),
        reason: e.to_string(),
    })?;

    // The strands: per-frame layers (value clips) keep the top layer small.
    let widths = strand_widths(dir, name, first, scene)?;
    let counts: Vec<i64> = widths.iter().map(|w| w.len() as i64).collect();
    let vertices = counts.iter().sum::<i64>() as usize;
    // Each frame's clip is read, made and written on its own, frames in
    // parallel (reading the hair files and syncing the clips is most of the
    // stage's time); the first failure in frame order is the one reported.
    let written: Vec<Result<u64, UsdError>> = frames
        .par_iter()
        .map(|&f| {
            let s = hair_sample(dir, name, f, &widths)?;
            if s.points.len() != vertices {
                return Err(UsdError::VertexCount {
                    path: obj_path(dir, name, f),
                    first,
                });
            }
            let text = hair_clip(f, &s);
            write_bytes(&clips.join(format!("{name}_hair.{f:04}.usda")), &text)?;
            Ok(text.len() as u64)
        })
        .collect();
    let mut clip_bytes = 0;
    for bytes in written {
        clip_bytes += bytes?;
    }
    let manifest = hair_manifest();
    clip_bytes += manifest.len() as u64;
    write_bytes(&clips.join(format!("{name}_hair.manifest.usda")), &manifest)?;

    let characters = characters_at_frames(scene.hair_sections(), &scene.crowd)?;
    let head = head_mesh_file(&scene.groom)
        .map(ObjData::load)
        .transpose()?;
    let fire_frames: Vec<u32> = frames
        .iter()
        .copied()
        .filter(|f| dir.join(o.frame_file(*f)).is_file())
        .collect();
    let top = top_layer(
        scene,
        (first, last),
        &fire_frames,
        &counts,
        &widths.concat(),
        (&characters, head.as_ref()),
        &frames,
    );
    let stage = dir.join(format!("{name}.usda"));
    write_bytes(&stage, &top)?;
    Ok(StageReport {
        stage,
        frames: frames.len() as u32,
        fire_frames: fire_frames
            .par_iter()
            .filter(|f| match holds_fire.get(f) {
                Some(&known) => known,
                None => crate::io::vdb::holds_fire(&dir.join(o.frame_file(**f))),
            })
            .count() as u32,
        stage_bytes: top.len() as u64,
        clip_bytes,
    })
}

/// Per strand, the width (2 × radius) at each vertex: the root radius of the
/// sidecar times `hair.thickness_profile` from root (0) to tip (1).
fn strand_widths(
    dir: &Path,
    name: &str,
    frame: u32,
    scene: &Scene,
) -> Result<Vec<Vec<f32>>, UsdError> {
    let obj = obj_path(dir, name, frame);
    let strands = read_strands(&obj)?;
    let radii = read_sidecar(&obj)?.map(|s| s.radii).unwrap_or_default();
    let profile = &scene.hair.thickness_profile;
    Ok(strands
        .iter()
        .enumerate()
        .map(|(k, s)| {
            let root = radii.get(k).copied().unwrap_or(scene.hair.thickness);
            let n = s.len().max(2) - 1;
            (0..s.len())
                .map(|i| 2.0 * root * profile.eval(i as f32 / n as f32))
                .collect()
        })
        .collect())
}

fn hair_sample(
    dir: &Path,
    name: &str,
    frame: u32,
    widths: &[Vec<f32>],
) -> Result<HairSample, UsdError> {
    let obj = obj_path(dir, name, frame);
    let strands = read_strands(&obj)?;
    let velocities = read_sidecar(&obj)?.map(|s| s.velocities);
    let points: Vec<Vec3> = strands.concat();
    let velocities = match velocities {
        Some(v) if v.iter().map(Vec::len).sum::<usize>() == points.len() => v.concat(),
        _ => vec![Vec3::ZERO; points.len()],
    };
    let half = widths.iter().flatten().fold(0.0f32, |m, w| m.max(0.5 * w));
    let lo = points.iter().fold(Vec3::INFINITY, |m, p| m.min(*p)) - Vec3::splat(half);
    let hi = points.iter().fold(Vec3::NEG_INFINITY, |m, p| m.max(*p)) + Vec3::splat(half);
    Ok(HairSample {
        points,
        velocities,
        extent: [lo, hi],
    })
}

/// The per-frame layer of the strands: their points, velocities and extent at `frame`.
fn hair_clip(frame: u32, s: &HairSample) -> String {
    let mut l = Layer::new(&[]);
    l.open("over", "Shot", &[]);
    l.open("over", "Hair", &[]);
    let t = frame as f64;
    l.time_samples("point3f[]", "points", &[(t, Value::vec3s(&s.points))]);
    l.time_samples(
        "vector3f[]",
        "velocities",
        &[(t, Value::vec3s(&s.velocities))],
    );
    l.time_samples("float3[]", "extent", &[(t, Value::vec3s(&s.extent))]);
    l.finish()
}

/// The clips' manifest: the attributes the clips animate.
fn hair_manifest() -> String {
    let mut l = Layer::new(&[]);
    l.open("over", "Shot", &[]);
    l.open("over", "Hair", &[]);
    l.declare("point3f[]", "points");
    l.declare("vector3f[]", "velocities");
    l.declare("float3[]", "extent");
    l.finish()
}

/// The OpenVDB grid class and USD field data type of a cache grid.
fn field_kind(g: CacheGrid) -> (&'static str, &'static str) {
    match g {
        CacheGrid::Vel | CacheGrid::ControlVel => ("unknown", "float3"),
        _ => ("fogVolume", "float"),
    }
}

fn top_layer(
    scene: &Scene,
    (first, last): (u32, u32),
    fire_frames: &[u32],
    counts: &[i64],
    widths: &[f32],
    (characters, head): (&[CharacterAtFrames], Option<&ObjData>),
    frames: &[u32],
) -> String {
    let o = &scene.output;
    let fps = o.fps as f64;
    let mut l = Layer::new(&[
        ("defaultPrim", Value::token("Shot")),
        (
            "doc",
            Value::token(&format!(
                "firehair shot `{}`: fire (OpenVDB), strands, character and camera",
                o.name
            )),
        ),
        ("endTimeCode", Value::Double(last as f64)),
        ("framesPerSecond", Value::Double(fps)),
        ("metersPerUnit", Value::Double(1.0)),
        ("startTimeCode", Value::Double(first as f64)),
        ("timeCodesPerSecond", Value::Double(fps)),
        ("upAxis", Value::token("Y")),
    ]);
    l.open("def Xform", "Shot", &[("kind", Value::token("assembly"))]);
    fire_prims(&mut l, scene, fire_frames);
    hair_prim(&mut l, o, counts, widths, frames);
    // The character: the colliders, posed on the pipeline's clock, or the
    // studio's body; a crowd's characters one by one under `Crowd`.
    match characters {
        [one] => character_prims(&mut l, "Character", one, head, frames),
        many => {
            l.open("def Xform", "Crowd", &[]);
            for (k, c) in many.iter().enumerate() {
                character_prims(&mut l, &format!("Character_{:02}", k + 1), c, head, frames);
            }
            l.close();
        }
    }
    camera_prim(&mut l, scene, characters, frames);
    l.finish()
}

/// The fire: one OpenVDB field per cached grid, its file per frame.
fn fire_prims(l: &mut Layer, scene: &Scene, fire_frames: &[u32]) {
    let o = &scene.output;
    l.open("def Volume", "Fire", &[]);
    let p = &scene.pyro;
    l.attribute(
        "float3[]",
        "extent",
        &Value::vec3s(&[p.bbox_min, p.bbox_max]),
    );
    for g in &o.grids {
        let n = g.as_str();
        l.relationship(&format!("field:{n}"), &format!("{ROOT}/Fire/{n}"));
    }
    for g in &o.grids {
        let n = g.as_str();
        let (class, ty) = field_kind(*g);
        l.open("def OpenVDBAsset", n, &[]);
        l.attribute("token", "fieldName", &Value::token(n));
        l.attribute("token", "fieldClass", &Value::token(class));
        l.attribute("token", "fieldDataType", &Value::token(ty));
        if ty == "float3" {
            l.attribute("token", "vectorDataRoleHint", &Value::token("Vector"));
        }
        let samples: Vec<(f64, Value)> = fire_frames
            .iter()
            .map(|f| (*f as f64, Value::Asset(format!("./{}", o.frame_file(*f)))))
            .collect();
        l.time_samples("asset", "filePath", &samples);
        l.close();
    }
    l.close();
}

/// The strands: static topology and widths here, motion in the clips.
fn hair_prim(l: &mut Layer, o: &OutputParameters, counts: &[i64], widths: &[f32], frames: &[u32]) {
    let clip = |what: &str| format!("./{}/{}_hair.{what}.usda", clip_folder(&o.name), o.name);
    // Explicit clips (one asset per frame, active from its frame on); a
    // template path would also do, but tools that gather a stage's assets
    // cannot resolve the template itself.
    let clips = Value::Dict(vec![(
        "dictionary".into(),
        "default".into(),
        Value::Dict(vec![
            (
                "double2[]".into(),
                "active".into(),
                clip_pairs(frames, true),
            ),
            (
                "asset[]".into(),
                "assetPaths".into(),
                Value::Array(
                    frames
                        .iter()
                        .map(|f| Value::Asset(clip(&format!("{f:04}"))))
                        .collect(),
                ),
            ),
            (
                "asset".into(),
                "manifestAssetPath".into(),
                Value::Asset(clip("manifest")),
            ),
            (
                "string".into(),
                "primPath".into(),
                Value::token(&format!("{ROOT}/Hair")),
            ),
            (
                "double2[]".into(),
                "times".into(),
                clip_pairs(frames, false),
            ),
        ]),
    )]);
    l.open("def BasisCurves", "Hair", &[("clips", clips)]);
    l.attribute("uniform token", "type", &Value::token("linear"));
    l.attribute("uniform token", "wrap", &Value::token("nonperiodic"));
    l.attribute("int[]", "curveVertexCounts", &Value::ints(counts));
    l.attribute_with(
        "float[]",
        "widths",
        &Value::floats(widths),
        &[("interpolation", Value::token("vertex"))],
    );
    l.close();
}

/// The render camera: still, or sampled where the renders put it.
fn camera_prim(l: &mut Layer, scene: &Scene, characters: &[CharacterAtFrames], frames: &[u32]) {
    let o = &scene.output;
    let r = &scene.render;
    let focal = 50.0f32;
    let vertical = 2.0 * focal * (0.5 * r.fov.to_radians()).tan();
    l.open("def Camera", "Camera", &[]);
    l.attribute("token", "projection", &Value::token("perspective"));
    l.attribute("float", "focalLength", &Value::Float(focal));
    l.attribute("float", "verticalAperture", &Value::Float(vertical));
    l.attribute(
        "float",
        "horizontalAperture",
        &Value::Float(vertical * r.width as f32 / r.height.max(1) as f32),
    );
    l.attribute("float2", "clippingRange", &Value::Float2([0.01, 1000.0]));
    // A tracking camera (`render.camera_follow`) or a dolly
    // (`render.camera_dolly`): sampled where the renders put it, by the
    // renders' own cameras.
    let start = o.frame_start;
    let end = frames.last().map_or(start, |&f| f.max(start));
    let follow = match r.camera_follow > 0.0 {
        true => follow_offsets(
            characters,
            scene.character.head_centre,
            r.camera_follow,
            start..=end,
        ),
        false => Vec::new(),
    };
    let cameras = FrameCameras::still()
        .following(start, follow)
        .dollied(r, start, o.frame_end);
    let matrix = |f: u32| {
        let p = cameras.params_at(r, f);
        Value::Matrix(camera_matrix(
            p.camera_position,
            p.camera_look_at,
            p.camera_up,
        ))
    };
    match cameras.moves() && !frames.is_empty() {
        true => {
            let samples: Vec<(f64, Value)> =
                frames.iter().map(|&f| (f as f64, matrix(f))).collect();
            transform_op(l, Transform::Samples(&samples));
        }
        false => transform_op(l, Transform::Constant(matrix(start))),
    }
    l.close();
}

/// A clip set's `active` pairs (frame, clip index) or `times` pairs (stage
/// frame, clip frame): each frame's clip holds that frame's samples.
fn clip_pairs(frames: &[u32], active: bool) -> Value {
    Value::Array(
        frames
            .iter()
            .enumerate()
            .map(|(i, f)| Value::Double2([*f as f64, if active { i as f64 } else { *f as f64 }]))
            .collect(),
    )
}
