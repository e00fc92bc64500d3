//! Algorithms over the sparse grid, one per file (as OpenVDB's `tools/`).
//!
//! - [`sample`]: trilinear sampling, cell-centred and staggered (MAC).
//! - [`activate`]: allocate the tiles a world-space box or capsule touches.
//! - [`dilate`]: grow the active region by voxels or by whole tiles.
//! - [`noise`]: gradient noise (with analytic gradient), fractal and curl
//!   noise, seeded randoms.
//! - [`resample`]: equal-arc-length resampling of a strand polyline.
//! - [`tile_bins`]: items binned by the tiles they touch, for
//!   thread-count-independent rasterizing.
//! - [`prune`]: retire tiles whose fields are all below a threshold.
//! - [`segment_grid`]: line segments binned in a uniform hash grid.

pub mod activate;
pub mod dilate;
pub mod noise;
pub mod prune;
pub mod resample;
pub mod sample;
pub mod segment_grid;
pub mod tile_bins;
