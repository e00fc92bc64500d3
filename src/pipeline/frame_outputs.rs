//! What the pipeline makes of one simulated frame besides the fire
//! itself: the cache grids in the order the scene lists them (with the
//! `vel` clip masks), the fire-follows-hair score of the frame, the preview
//! volume, the effective scene file written before the first frame, and
//! the renders' camera at every frame ([`render_cameras`]).
//!
//! ```no_run
//! // Inside the pipeline, per frame:
//! // let grids = cache_grids(scene, &state, &vel, masks.as_deref(), &control, &fuel);
//! ```

use std::path::{Path, PathBuf};

use glam::Vec3;

use super::part_cache::{self, PartFlow, PART_META};
use super::resume::{self, CheckpointJob};
use super::{io_err, PipelineError};
use crate::control::ControlField;
use crate::grid::{Field, Mask};
use crate::hair::crowd::characters_at_frames;
use crate::hair::{write_hair_frame, Collider, HairError, HairFrame};
use crate::io::output::CacheGrid;
use crate::io::vdb::{self, FileOptions, GridToWrite, MetaValue, PreparedFile};
use crate::io::write_behind::Written;
use crate::procedural::rasterize::FireTile;
use crate::pyro::PyroState;
use crate::render::character::{head_mesh_file, traced_body, Figure, FigureAtFrames};
use crate::render::shot_camera::FrameCameras;
use crate::render::Volume;
use crate::scene::Scene;
use crate::score::{self, FireHairScore};
use crate::source::FuelSource;

/// The renders' camera at every frame: the scene's, or the shot's
/// (`shot.camera_prim`), moved with the character as `render.camera_follow`
/// asks (after every instance of a crowd). `simulate --render` and
/// `firehair render` look through the same one.
pub fn render_cameras(scene: &Scene) -> Result<FrameCameras, PipelineError> {
    let o = &scene.output;
    let cameras = FrameCameras::of_shot(&scene.shot, o.fps, o.frame_start, o.frame_end)?;
    cameras
        .followed(
            &scene.render,
            || characters_at_frames(scene.hair_sections(), &scene.crowd),
            scene.character.head_centre,
            o.frame_start..=o.frame_end + 1,
        )
        .map(|c| c.dollied(&scene.render, o.frame_start, o.frame_end))
        .map_err(|e| HairError::from(e).into())
}

/// The cache grids of one frame, in the order the scene lists them.
fn cache_grids<'a>(
    scene: &Scene,
    state: &'a PyroState,
    vel: &'a Field<Vec3>,
    vel_within: Option<&'a [Mask]>,
    control: &'a ControlField,
    fuel: &'a FuelSource,
) -> Vec<GridToWrite<'a>> {
    let half = scene.output.half_float;
    let t = &state.topo;
    scene
        .output
        .grids
        .iter()
        .map(|g| {
            let grid = match g {
                CacheGrid::Density => GridToWrite::scalar("density", t, &state.density),
                CacheGrid::Temperature => GridToWrite::scalar("temperature", t, &state.temperature),
                CacheGrid::Flame => GridToWrite::scalar("flame", t, &state.flame),
                CacheGrid::Heat => GridToWrite::scalar("heat", t, &state.heat),
                CacheGrid::Fuel => GridToWrite::scalar("fuel", t, &state.fuel),
                CacheGrid::Vel => match vel_within {
                    Some(w) => GridToWrite::vector("vel", t, vel).within(w),
                    None => GridToWrite::vector("vel", t, vel),
                },
                CacheGrid::ControlVel => {
                    GridToWrite::vector("control_vel", &control.topo, &control.vel)
                }
                CacheGrid::FuelSource => {
                    GridToWrite::scalar("fuel_source", &fuel.topo, &fuel.emission)
                }
            };
            grid.half(half).clip(scene.output.clip_level())
        })
        .collect()
}

/// Where the cache's `vel` is written when it is clipped: where any of the
/// fire's scalar fields is kept (Blender clips velocity by the smoke), so
/// motion blur and re-advection find it wherever there is something to see.
fn vel_clip_masks(scene: &Scene, state: &PyroState) -> Option<Vec<Mask>> {
    let o = &scene.output;
    let clip = o
        .clip_level()
        .filter(|_| o.grids.contains(&CacheGrid::Vel))?;
    let fields = [
        &state.density,
        &state.temperature,
        &state.flame,
        &state.heat,
        &state.fuel,
    ];
    Some(vdb::clip_masks(&state.topo, &fields, clip))
}

/// The score of the fire after a frame against that frame's strands, from
/// the voxels the cache keeps (see [`score`]).
pub(super) fn frame_score(
    scene: &Scene,
    state: &PyroState,
    vel: &Field<Vec3>,
    hair: &HairFrame,
) -> FireHairScore {
    let strands: Vec<&[Vec3]> = hair.strands.iter().map(|s| s.points.as_slice()).collect();
    let motion: Vec<&[Vec3]> = hair
        .strands
        .iter()
        .map(|s| s.velocities.as_slice())
        .collect();
    score::score_moving(
        &state.topo,
        Some(&state.temperature),
        Some(&state.flame),
        Some(vel),
        &strands,
        Some(&motion),
        &scene.score_parameters(),
    )
}

/// Writes the effective scene (every value, defaults filled in) atomically:
/// what `firehair scene --from` prints, so the run can be repeated and a
/// cache's readers know its parameters.
pub(super) fn write_scene(scene: &Scene, path: &Path) -> Result<(), PipelineError> {
    let text = format!(
        "# The effective scene of this run, written by `firehair simulate`.\n{}",
        crate::scene::reference::commented_scene(scene)
    );
    crate::files::atomic::write_bytes(path, &text).map_err(|e| io_err(path, e.reason))
}

/// The preview volume of the current fire state.
fn preview_volume(state: &PyroState, vel: &Field<Vec3>) -> Volume {
    let mut v = Volume::new(state.topo.clone());
    v.vel = Some(vel.clone());
    v.density = Some(state.density.clone());
    v.temperature = Some(state.temperature.clone());
    v.flame = Some(state.flame.clone());
    v.heat = Some(state.heat.clone());
    v
}

/// What `simulate --render` draws each frame with: the camera at every
/// frame, the character's mesh head (read and prepared once) and the folder.
pub(super) struct FrameRenderer {
    cameras: FrameCameras,
    head_mesh: Option<FigureAtFrames>,
    dir: PathBuf,
}

impl FrameRenderer {
    /// The renderer of `scene`'s frames into `out/render/` (made here).
    pub(super) fn new(scene: &Scene, out: &Path) -> Result<Self, PipelineError> {
        let dir = out.join("render");
        std::fs::create_dir_all(&dir).map_err(|e| io_err(&dir, e))?;
        // The renders' camera: the scene's, or the shot's, at every frame.
        let cameras = render_cameras(scene)?;
        // A mesh head is drawn as its mesh.
        let head_mesh = match head_mesh_file(&scene.groom) {
            Some(_) => Some(FigureAtFrames::new(scene.hair_sections(), &scene.crowd)?),
            None => None,
        };
        Ok(Self {
            cameras,
            head_mesh,
            dir,
        })
    }

    /// Renders `frame` of the fire `state` (cell-centred velocity `vel`,
    /// for motion blur) with the character where the fire's `colliders`
    /// were (they list the head first; a mesh head is drawn as the mesh)
    /// into `render/<name>.<frame>.exr` and `.png`.
    pub(super) fn render(
        &self,
        scene: &Scene,
        frame: u32,
        state: &PyroState,
        vel: &Field<Vec3>,
        colliders: &[Collider],
    ) -> Result<(), PipelineError> {
        let figure = match &self.head_mesh {
            // The same poses, each head sphere drawn as the mesh.
            Some(f) => f.figure(frame),
            None => Figure {
                shapes: (colliders.iter())
                    .filter(|c| !c.is_body())
                    .map(|c| c.shape)
                    .collect(),
                heads: Vec::new(),
                body: colliders.iter().find_map(|c| {
                    let b = c.surface.as_ref()?;
                    traced_body(&b.surface.points(b.s), b.surface.topology())
                }),
            },
        };
        let volume = preview_volume(state, vel);
        let params = self.cameras.params_at(&scene.render, frame);
        let motion = self
            .cameras
            .motion_at(&scene.render, frame, scene.output.fps)?;
        let img = crate::render::render_with_figure_and_motion(&volume, &params, &figure, &motion)?;
        let stem = format!("{}.{frame:04}", scene.output.name);
        crate::render::cache::write_images(&img, &self.dir, &stem)?;
        Ok(())
    }
}

/// How a run's frames become cache files: the scene's grids, clip and
/// compression, or a crowd part's grids ([`part_cache::part_grids`]),
/// with the scene's hash.
pub(super) struct FrameCaches<'a> {
    scene: &'a Scene,
    out: &'a Path,
    scene_hash: u64,
}

impl<'a> FrameCaches<'a> {
    /// The caches of `scene`'s run in `out`.
    pub(super) fn new(scene: &'a Scene, out: &'a Path) -> Self {
        let scene_hash = scene.hash();
        Self {
            scene,
            out,
            scene_hash,
        }
    }

    /// The scene's hash, written in every cache (its UUID is made from it).
    pub(super) fn scene_hash(&self) -> u64 {
        self.scene_hash
    }

    /// Frame `frame`'s cache of the fire `state` (cell-centred velocity
    /// `vel`; `tiles`, the procedural fire it was built from, for a part of
    /// a crowd), checked and converted, ready to be written, and whether
    /// it holds fire ([`vdb::grids_hold_fire`]).
    pub(super) fn prepare(
        &self,
        frame: u32,
        state: &PyroState,
        vel: &Field<Vec3>,
        tiles: &[FireTile],
        control: &ControlField,
        fuel: &FuelSource,
    ) -> Result<(PreparedFile, bool), PipelineError> {
        let (scene, o) = (self.scene, &self.scene.output);
        let hash = format!("{:016x}", self.scene_hash);
        let mut options = FileOptions::new(frame, o.fps, &hash);
        options.compression = o.compression;
        let path = self.out.join(o.frame_file(frame));
        if scene.crowd.is_part() {
            // A part of a crowd keeps what the merge needs.
            let flow = PartFlow::new(state, tiles);
            let label = part_cache::part_label(scene);
            (options.metadata).push((PART_META.into(), MetaValue::Str(label)));
            let grids = part_cache::part_grids(state, &flow);
            let fire = vdb::grids_hold_fire(&grids);
            return Ok((vdb::prepare(&path, &grids, &options)?, fire));
        }
        let within = vel_clip_masks(scene, state);
        let grids = cache_grids(scene, state, vel, within.as_deref(), control, fuel);
        let fire = vdb::grids_hold_fire(&grids);
        Ok((vdb::prepare(&path, &grids, &options)?, fire))
    }
}

/// Where a frame's files go: its hair OBJ and sidecar and its cache (at
/// once), then its checkpoint, off the simulation's path.
pub(super) struct FrameFiles {
    pub(super) dir: PathBuf,
    pub(super) name: String,
    pub(super) frame: u32,
    pub(super) scene_hash: u64,
}

impl FrameFiles {
    /// The write-behind job of the frame's strands `hair`, its prepared
    /// cache `file` and its `checkpoint` (when one is due): each written
    /// atomically and synced; a failure of either the hair files or the
    /// cache removes the other, so a frame is all there or not at all.
    pub(super) fn job(
        self,
        hair: HairFrame,
        file: PreparedFile,
        checkpoint: Option<CheckpointJob>,
    ) -> impl FnOnce() -> Result<Written, PipelineError> + Send {
        move || {
            let Self {
                dir,
                name,
                frame,
                scene_hash,
            } = self;
            let own = ["obj", "json"].map(|x| dir.join(format!("{name}_hair.{frame:04}.{x}")));
            // The hair files and the cache are independent: written at once
            // (their syncs overlap), the checkpoint after both.
            let (hair_done, cache_done) = std::thread::scope(|s| {
                let hair_files = s.spawn(|| write_hair_frame(&dir, &name, frame, &hair));
                let cache = resume::commit_cache(file, scene_hash, frame);
                let hair = hair_files
                    .join()
                    .unwrap_or_else(|panic| std::panic::resume_unwind(panic));
                (hair, cache)
            });
            // A frame is all there or not at all: a failed cache removes the
            // hair files, failed hair files remove the cache just written.
            let mut written_files = own.to_vec();
            if let (Err(_), Ok(cache)) = (&hair_done, &cache_done) {
                written_files.push(cache.path.clone());
            }
            let done = hair_done.map_err(PipelineError::from).and(cache_done);
            let written = crate::io::write_behind::or_remove(done, &written_files)?;
            if let Some(c) = checkpoint {
                c.write().map_err(|e| PipelineError::Checkpoint {
                    frame,
                    cache_bytes: written.bytes,
                    source: Box::new(e),
                })?;
            }
            Ok(written)
        }
    }
}
