//! The `[render]` section.

use crate::parameters;

parameters! {
    /// The preview render (thesis §6.2, §8.4).
    section "render";
    pub struct RenderParameters {
        /// Image width.
        width: u32 = 640, "px", 16 => 16384;
        /// Image height.
        height: u32 = 360, "px", 16 => 16384;
    }
}
