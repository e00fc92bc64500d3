//! The preview renderer: a volume ray marcher over the cache with the
//! thesis' flame shading (§6.2, §8.4), writing EXR and PNG.

pub mod parameters;

pub use parameters::RenderParameters;
