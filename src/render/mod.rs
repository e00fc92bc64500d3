//! The preview renderer: a volume ray marcher over the sparse tiles with the
//! thesis' flame shading (§6.2, §8.4) — density is smoke, temperature the
//! density of flame, heat picks the flame colour from the artist's ramp (or
//! temperature picks a blackbody colour) — writing multi-layer EXR and PNG.
//!
//! ```
//! use firehair::grid::{Field, Topology, Transform};
//! use firehair::render::{render, RenderParameters, Volume};
//! use glam::{IVec3, Vec3};
//! let mut topo = Topology::new(Transform::new(0.05, Vec3::ZERO));
//! topo.insert_tiles([IVec3::ZERO]);
//! let mut v = Volume::new(topo);
//! let mut t = Field::new(&v.topo, 0.0f32);
//! t.fill(1.0);
//! v.temperature = Some(t);
//! let p = RenderParameters { width: 16, height: 16, camera_position: Vec3::new(0.2, 0.2, 2.0),
//!     camera_look_at: Vec3::splat(0.2), ..Default::default() };
//! let img = render(&v, &p).unwrap();
//! let c = img.emission[8 * 16 + 8];
//! assert!(c.x > c.y && c.y > c.z); // 2000 K: orange
//! ```

pub mod amanatides1987_dda;
pub mod aov;
pub mod blackbody;
pub mod cache;
pub mod camera;
pub mod character;
pub mod cie1931;
pub mod df3;
pub mod font;
pub mod image;
pub mod march;
pub mod mesh_head;
pub mod parameters;
pub mod raster;
pub mod shadow;
pub mod sheet;
pub mod shot_camera;
pub mod strands;
pub mod volume;

pub use aov::MotionParameters;
pub use image::{contact_sheet, Image};
pub use march::{
    render, render_with_character, render_with_figure, render_with_figure_and_motion,
    render_with_strands,
};
pub use parameters::{RenderParameters, Shading};
pub use volume::Volume;

/// Why a render or an image write failed.
#[derive(Debug, thiserror::Error)]
pub enum RenderError {
    /// The camera cannot be built.
    #[error("render camera: {0}")]
    Camera(String),
    /// The volume's fields do not fit its topology.
    #[error("render volume: {0}")]
    Volume(String),
    /// An image cannot be built (sizes, empty list).
    #[error("image: {0}")]
    Image(String),
    /// A file could not be written.
    #[error(transparent)]
    Write(#[from] crate::files::atomic::WriteError),
}
