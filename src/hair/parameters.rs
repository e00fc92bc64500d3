//! The `[character]`, `[groom]` and `[hair]` sections.

use crate::parameters;

parameters! {
    /// The animated character the hair grows on.
    section "character";
    pub struct CharacterParameters {
        /// Head sphere radius.
        head_radius: f32 = 0.11, "m", 0.01 => 10.0;
    }
}

parameters! {
    /// How strands are copied onto the head.
    section "groom";
    pub struct GroomParameters {
        /// Number of strands (the thesis used 20 to 40).
        strands: u32 = 30, "", 1 => 10000;
        /// Seed of every per-strand variation.
        seed: u64 = 1, "";
    }
}

parameters! {
    /// The strand shape (thesis Helix asset) and its rod dynamics.
    section "hair";
    pub struct HairParameters {
        /// Strand length from root to tip.
        length: f32 = 0.35, "m", 0.001 => 10.0;
    }
}
