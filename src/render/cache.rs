//! Rendering straight from the cache: read a frame's `.vdb`, build a
//! [`Volume`] from its density, temperature, flame and heat grids, render,
//! and write `<stem>.exr` and `<stem>.png` beside each other.
//!
//! ```no_run
//! use firehair::render::{cache, RenderParameters};
//! let img = cache::render_vdb(std::path::Path::new("out/firehair.0024.vdb"), &RenderParameters::default()).unwrap();
//! cache::write_images(&img, std::path::Path::new("render"), "firehair.0024").unwrap();
//! ```

use std::path::{Path, PathBuf};

use super::{render, Image, RenderError, RenderParameters, Volume};
use crate::io::vdb::{self, Leaves};

/// Grids the renderer reads, by their cache names.
pub const RENDERED_GRIDS: [&str; 4] = ["density", "temperature", "flame", "heat"];

/// Why a cached frame could not be rendered.
#[derive(Debug, thiserror::Error)]
pub enum CacheRenderError {
    /// The file could not be read.
    #[error(transparent)]
    Read(#[from] vdb::VdbError),
    /// The file holds none of the grids the renderer reads.
    #[error("{0}: no density, temperature, flame or heat grid to render")]
    NothingToRender(PathBuf),
    /// Rendering or writing failed.
    #[error(transparent)]
    Render(#[from] RenderError),
}

/// Loads the renderable grids of a `.vdb` file into one volume.
pub fn load_volume(path: &Path) -> Result<Volume, CacheRenderError> {
    let file = vdb::read(path)?;
    let mut grids = Vec::new();
    for g in &file.grids {
        if RENDERED_GRIDS.contains(&g.name.as_str()) && matches!(g.leaves, Leaves::Scalar(_)) {
            let (topo, field) = g.to_scalar_field()?;
            grids.push((g.name.clone(), topo, field));
        }
    }
    if grids.is_empty() {
        return Err(CacheRenderError::NothingToRender(path.to_path_buf()));
    }
    Ok(Volume::from_grids(grids)?)
}

/// Renders one cached frame.
pub fn render_vdb(path: &Path, params: &RenderParameters) -> Result<Image, CacheRenderError> {
    let volume = load_volume(path)?;
    Ok(render(&volume, params)?)
}

/// Writes `dir/<stem>.exr` (layers) and `dir/<stem>.png` (sRGB beauty); returns both paths.
pub fn write_images(img: &Image, dir: &Path, stem: &str) -> Result<[PathBuf; 2], RenderError> {
    let exr = dir.join(format!("{stem}.exr"));
    let png = dir.join(format!("{stem}.png"));
    img.write_exr(&exr)?;
    img.write_png(&png)?;
    Ok([exr, png])
}
