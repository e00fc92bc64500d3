//! The fire fuel source made from the strands (thesis §7.3, §8.3).
//!
//! Stage 2b: strands → small cylinders with their own animated noise →
//! sparse fuel, temperature, density and velocity sources.

pub mod parameters;

pub mod mode;

pub use parameters::{FuelMode, FuelParameters};
