//! The hair-driven velocity control field (thesis §7.2, §8.2).
//!
//! Stage 2a: strands → resampled, scattered point cloud with velocities →
//! sparse `vel` field that steers the fire along the hair.

pub mod parameters;

pub use parameters::ControlParameters;
