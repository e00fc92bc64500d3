//! The `[control]` section.

use crate::parameters;

parameters! {
    /// The velocity control field built around each strand (thesis §7.2, §8.2).
    section "control";
    pub struct ControlParameters {
        /// Points each strand is resampled to, by equal arc length (thesis default 1000).
        samples: u32 = 1000, "", 2 => 1_000_000;
    }
}
