//! The sparse pyro (fire) solver in a dynamically resizing container,
//! steered by the control field.
//!
//! Stage 3: sources → combustion → advection → forces → control field →
//! projection → shaping, per substep.

pub mod parameters;

pub use parameters::PyroParameters;
