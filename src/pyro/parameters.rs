//! The `[pyro]` section.

use crate::parameters;

parameters! {
    /// The fire simulation (thesis §8.3).
    section "pyro";
    pub struct PyroParameters {
        /// Edge length of one voxel.
        voxel_size: f32 = 0.01, "m", 0.0005 => 1.0;
        /// Fraction of smoke density removed per second (thesis §8.3.1 default 0.4).
        dissipation: f32 = 0.4, "1/s", 0.0 => 1.0;
        /// Shredding strength along the temperature gradient (thesis §8.3.2 default 0.02).
        shredding: f32 = 0.02, "", 0.0 => 10.0;
        /// Weight of the control field's velocity against the fire's own (thesis 1:1).
        ratio: f32 = 1.0, "", 0.0 => 100.0;
    }
}
