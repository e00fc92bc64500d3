//! Hair: strands authored like the thesis' Helix asset (§7.1, §8.1), groomed
//! onto an animated character and simulated as elastic rods.
//!
//! Stage 1 of the pipeline; its output (strand positions and velocities per
//! frame) feeds the control field and the fuel source.

pub mod character;
pub mod groom;
pub mod helix;
pub mod kugelstadt2016_cosserat;
pub mod parameters;
pub mod strand;

pub use parameters::{CharacterParameters, GroomParameters, HairParameters};
