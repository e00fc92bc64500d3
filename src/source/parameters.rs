//! The `[fuel]` section.

use crate::parameters;

parameters! {
    /// The fuel source built from the strands (thesis §7.3, §8.3).
    section "fuel";
    pub struct FuelParameters {
        /// Cylinders each strand is split into.
        segments: u32 = 12, "", 1 => 10000;
    }
}
