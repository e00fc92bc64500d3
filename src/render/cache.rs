//! Rendering straight from the cache: read a frame's `.vdb`, build a
//! [`Volume`] from its density, temperature, flame and heat grids (and its
//! `vel` grid, when it has one, for the motion vectors), render it with the
//! character where it was at that frame, and write `<stem>.exr` and
//! `<stem>.png` beside each other.
//!
//! The scene of a cache file `DIR/X.0024.vdb` is `DIR/X.scene.toml`
//! ([`scene_file_for`]), the effective scene `simulate` writes beside it.
//! The character of frame F is posed at the frame's time,
//! [`crate::hair::frame_clock::frame_time`] (the start frame is t = 0), as
//! the pipeline simulated it ([`crate::hair::CharacterAtFrames`]).
//!
//! ```no_run
//! use firehair::render::{cache, RenderParameters};
//! use firehair::hair::CharacterAtFrames;
//! use firehair::scene::Scene;
//! let path = std::path::Path::new("out/firehair.0024.vdb");
//! assert_eq!(cache::scene_file_for(path), std::path::Path::new("out/firehair.scene.toml"));
//! let character = CharacterAtFrames::new(Scene::builtin().hair_sections()).unwrap();
//! let shapes = character.shapes(cache::frame_of(path).unwrap());
//! let img = cache::render_vdb_with_character(path, &RenderParameters::default(), &shapes).unwrap();
//! cache::write_images(&img, std::path::Path::new("render"), "firehair.0024").unwrap();
//! ```

use std::path::{Path, PathBuf};

use super::character::Figure;
use super::{
    render_with_figure_and_motion, Image, MotionParameters, RenderError, RenderParameters, Volume,
};
use crate::hair::character::Shape;
use crate::io::vdb::{self, Leaves};

/// Grids the renderer reads, by their cache names.
pub const RENDERED_GRIDS: [&str; 4] = ["density", "temperature", "flame", "heat"];

/// The vector grid of the fluid velocity (m/s) the motion vectors read.
pub const VELOCITY_GRID: &str = "vel";

/// Why a cached frame could not be rendered.
#[derive(Debug, thiserror::Error)]
pub enum CacheRenderError {
    /// The file could not be read.
    #[error(transparent)]
    Read(#[from] vdb::VdbError),
    /// A grid the renderer reads has a transform it cannot sample (rotated,
    /// sheared, non-cubic or frustum): refused rather than drawn axis-aligned.
    #[error("{}: {reason}", path.display())]
    Unsupported {
        /// The file.
        path: PathBuf,
        /// Which grid and why.
        reason: String,
    },
    /// The file holds none of the grids the renderer reads.
    #[error("{0}: no density, temperature, flame or heat grid to render")]
    NothingToRender(PathBuf),
    /// Rendering or writing failed.
    #[error(transparent)]
    Render(#[from] RenderError),
}

/// Loads the renderable grids of a `.vdb` file into one volume, with the
/// velocity of the vector grid `vel` when the file has one (resampled onto
/// the scalar grids' voxels when its voxel size differs; a transform the
/// renderer cannot sample is refused, as for the scalar grids).
pub fn load_volume(path: &Path) -> Result<Volume, CacheRenderError> {
    let file = vdb::read(path)?;
    let unsupported = |reason: String| CacheRenderError::Unsupported {
        path: path.to_path_buf(),
        reason,
    };
    let mut grids = Vec::new();
    let mut vel = None;
    for g in &file.grids {
        let scalar =
            RENDERED_GRIDS.contains(&g.name.as_str()) && matches!(g.leaves, Leaves::Scalar(_));
        let vector = g.name == VELOCITY_GRID && matches!(g.leaves, Leaves::Vector(_));
        if scalar || vector {
            g.transform().map_err(|e| unsupported(e.to_string()))?;
        }
        if scalar {
            let (topo, field) = g.to_scalar_field()?;
            grids.push((g.name.clone(), topo, field));
        } else if vector && vel.is_none() {
            vel = Some(g.to_vector_field()?);
        }
    }
    if grids.is_empty() {
        return Err(CacheRenderError::NothingToRender(path.to_path_buf()));
    }
    let mut volume = Volume::from_grids(grids)?;
    if let Some((topo, field)) = vel {
        volume
            .set_vel(&topo, field)
            .map_err(|e| unsupported(e.to_string()))?;
    }
    Ok(volume)
}

/// Renders one cached frame (the volume alone).
pub fn render_vdb(path: &Path, params: &RenderParameters) -> Result<Image, CacheRenderError> {
    render_vdb_with_character(path, params, &[])
}

/// Renders one cached frame with the character's `shapes` (see
/// [`super::render_with_character`]).
pub fn render_vdb_with_character(
    path: &Path,
    params: &RenderParameters,
    shapes: &[Shape],
) -> Result<Image, CacheRenderError> {
    render_vdb_with_figure(path, params, &Figure::of_shapes(shapes))
}

/// Renders one cached frame with the character as a [`Figure`] (see
/// [`super::render_with_figure`]; a mesh head from
/// [`super::character::FigureAtFrames`]).
pub fn render_vdb_with_figure(
    path: &Path,
    params: &RenderParameters,
    figure: &Figure,
) -> Result<Image, CacheRenderError> {
    render_vdb_with_figure_and_motion(path, params, figure, &MotionParameters::default())
}

/// As [`render_vdb_with_figure`], with the motion vectors of `motion` (the
/// frame rate and the next frame's camera, see
/// [`super::render_with_figure_and_motion`]).
pub fn render_vdb_with_figure_and_motion(
    path: &Path,
    params: &RenderParameters,
    figure: &Figure,
    motion: &MotionParameters,
) -> Result<Image, CacheRenderError> {
    let volume = load_volume(path)?;
    Ok(render_with_figure_and_motion(
        &volume, params, figure, motion,
    )?)
}

/// The `.vdb` files of a cache folder whose frame number (`None` without
/// one) `keep` accepts, sorted by frame, then path.
pub fn vdb_files(
    dir: &Path,
    keep: impl Fn(Option<u32>) -> bool,
) -> Result<Vec<PathBuf>, CacheDirError> {
    let entries = std::fs::read_dir(dir).map_err(|e| CacheDirError {
        dir: dir.to_path_buf(),
        reason: e.to_string(),
    })?;
    let mut files: Vec<PathBuf> = entries
        .filter_map(|e| e.ok().map(|e| e.path()))
        .filter(|p| p.extension().is_some_and(|x| x == "vdb"))
        .filter(|p| keep(frame_of(p)))
        .collect();
    files.sort_by_key(|p| (frame_of(p), p.clone()));
    Ok(files)
}

/// A cache folder that cannot be listed.
#[derive(Debug, Clone, PartialEq, Eq, thiserror::Error)]
#[error("{}: cannot read the cache folder: {reason}", .dir.display())]
pub struct CacheDirError {
    /// The folder.
    pub dir: PathBuf,
    /// The system's reason.
    pub reason: String,
}

/// The frame number of `<name>.<frame>.vdb`, if the name has one.
pub fn frame_of(path: &Path) -> Option<u32> {
    let stem = path.file_stem()?.to_str()?;
    let (_, frame) = stem.rsplit_once('.')?;
    frame.parse().ok()
}

/// The cache's name: `X` of `X.0024.vdb` (the whole stem without a frame number).
pub fn cache_name(path: &Path) -> String {
    let stem = path
        .file_stem()
        .map(|s| s.to_string_lossy().into_owned())
        .unwrap_or_default();
    match (frame_of(path), stem.rsplit_once('.')) {
        (Some(_), Some((name, _))) => name.to_string(),
        _ => stem,
    }
}

/// The effective scene `simulate` writes beside a cache: `DIR/X.scene.toml`
/// for `DIR/X.0024.vdb`.
pub fn scene_file_for(path: &Path) -> PathBuf {
    let dir = path.parent().unwrap_or(Path::new(""));
    dir.join(format!("{}.scene.toml", cache_name(path)))
}

/// Writes `dir/<stem>.exr` (layers) and `dir/<stem>.png` (sRGB beauty); returns both paths.
pub fn write_images(img: &Image, dir: &Path, stem: &str) -> Result<[PathBuf; 2], RenderError> {
    let exr = dir.join(format!("{stem}.exr"));
    let png = dir.join(format!("{stem}.png"));
    img.write_exr(&exr)?;
    img.write_png(&png)?;
    Ok([exr, png])
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn names_frames_and_scene_files() {
        let p = Path::new("out/soft_long_dance.0024.vdb");
        assert_eq!(frame_of(p), Some(24));
        assert_eq!(cache_name(p), "soft_long_dance");
        assert_eq!(
            scene_file_for(p),
            Path::new("out/soft_long_dance.scene.toml")
        );
        let q = Path::new("shot.vdb");
        assert_eq!((frame_of(q), cache_name(q)), (None, "shot".to_string()));
        assert_eq!(scene_file_for(q), Path::new("shot.scene.toml"));
        assert_eq!(cache_name(Path::new("a.b.0003.vdb")), "a.b");
    }
}
