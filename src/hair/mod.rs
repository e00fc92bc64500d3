//! Hair: strands authored like the thesis' Helix asset (§7.1, §8.1), groomed
//! onto an animated character (§8.5) and simulated as elastic rods (the
//! thesis' Wire Solver, here Cosserat rods stepped as Kugelstadt & Schömer
//! 2016 and solved directly as Deul et al. 2018).
//!
//! Stage 1 of the pipeline; its output (strand positions and velocities per
//! frame, [`HairFrame`]) feeds the control field and the fuel source, and
//! [`Character::colliders`] gives the pyro stage the moving body.
//!
//! - [`helix`]: strand authoring; [`groom`]: roots and copies;
//! - [`character`]: motion; [`collider`]: the shapes it collides as at one
//!   instant; [`mesh_sdf`] and [`mesh_shape`]: a head mesh as a collider,
//!   and whether it is closed and wound outward;
//! - [`kugelstadt2016_cosserat`]: the rod solver;
//! - [`provot1995_strain_limit`]: the strain-limiting pass after it;
//! - [`simulation`]: [`HairSimulation`], the driver and per-frame output;
//! - [`crowd`]: [`Crowd`], several placed, time-shifted characters
//!   (`[crowd]`), their strands one frame;
//! - [`frame_files`]: reading the per-frame output back.

pub mod block_tridiagonal;
pub mod bvh;
pub mod character;
pub mod collider;
pub mod crowd;
pub mod deul2018_direct_rod;
pub mod error;
pub mod frame_clock;
pub mod frame_files;
pub mod given;
pub mod groom;
pub mod helix;
pub mod kugelstadt2016_cosserat;
pub mod mesh_sdf;
pub mod mesh_shape;
pub mod parameters;
pub mod provot1995_strain_limit;
pub mod rod;
pub mod rod_health;
pub mod simulation;
pub mod strand;

pub use character::{Character, Placement};
pub use collider::Collider;
pub use crowd::{Crowd, CrowdParameters};
pub use frame_clock::CharacterAtFrames;
pub use frame_files::write_hair_frame;
pub use parameters::{CharacterParameters, GroomParameters, HairParameters, HairSections};
pub use simulation::{HairCheckpoint, HairError, HairSimulation};
pub use strand::{HairFrame, Strand};
