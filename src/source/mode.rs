//! How a source field combines with the simulation's field, set per field
//! (thesis Fig 8.24, Houdini's Source Volume operations): `add`, `set`,
//! `max` or `none`.
//!
//! [`combine`] is the whole rule, one voxel at a time, with `k` the
//! caller's step weight:
//!
//! - `add`: `current + source × k`. Fuel, temperature and density sources
//!   are rates (per second), so the pyro stage passes `k = dt`. For velocity
//!   the same formula holds: with `k = dt` the source velocity acts as an
//!   acceleration (m/s²); to add the control field at the thesis' 1:1
//!   ratio once per frame pass `k = ratio`, once per substep of a frame
//!   split into `n` substeps pass `k = ratio / n`.
//! - `set`: `current + (source − current) × clamp(k, 0, 1)`, a blend toward
//!   the source read as a value; `k = 1` replaces, a coverage weight (the
//!   control field's `weight` clamped to 1) blends softly at the edges.
//! - `max`: the larger of `current` and `source` (per component for
//!   vectors); `k` is ignored.
//! - `none`: `current` unchanged (the control field's fuel and temperature).
//!
//! ```
//! use firehair::source::mode::{combine, SourceMode};
//! assert_eq!(combine(SourceMode::Add, 1.0f32, 4.0, 0.25), 2.0);
//! assert_eq!(combine(SourceMode::Set, 1.0f32, 4.0, 1.0), 4.0);
//! assert_eq!(combine(SourceMode::Max, 1.0f32, 4.0, 0.0), 4.0);
//! assert_eq!(combine(SourceMode::None, 1.0f32, 4.0, 1.0), 1.0);
//! ```

use glam::Vec3;

use crate::grid::GridValue;
use crate::param_enum;

param_enum! {
    /// How a source combines with the simulation's field.
    pub enum SourceMode {
        /// current + source × k (k = dt for rates).
        Add = "add",
        /// Blend toward the source by clamp(k, 0, 1).
        Set = "set",
        /// The larger of current and source (per component).
        Max = "max",
        /// Leave the field alone.
        None = "none",
    }
}

/// A value [`combine`] can take the maximum of.
pub trait Combinable: GridValue {
    /// Larger of two values (per component for vectors).
    fn max_value(self, other: Self) -> Self;
}

impl Combinable for f32 {
    #[inline]
    fn max_value(self, other: Self) -> Self {
        self.max(other)
    }
}

impl Combinable for Vec3 {
    #[inline]
    fn max_value(self, other: Self) -> Self {
        self.max(other)
    }
}

/// Combines one voxel's source with the current value; see the module doc.
#[inline]
pub fn combine<T: Combinable>(mode: SourceMode, current: T, source: T, k: f32) -> T {
    match mode {
        SourceMode::Add => current + source * k,
        SourceMode::Set => current + (source - current) * k.clamp(0.0, 1.0),
        SourceMode::Max => current.max_value(source),
        SourceMode::None => current,
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn each_mode_on_vectors() {
        let (c, s) = (Vec3::new(1.0, -2.0, 0.0), Vec3::new(3.0, -4.0, 1.0));
        assert_eq!(
            combine(SourceMode::Add, c, s, 0.5),
            Vec3::new(2.5, -4.0, 0.5)
        );
        assert_eq!(
            combine(SourceMode::Set, c, s, 0.5),
            Vec3::new(2.0, -3.0, 0.5)
        );
        assert_eq!(combine(SourceMode::Set, c, s, 7.0), s); // clamped to 1
        assert_eq!(
            combine(SourceMode::Max, c, s, 0.0),
            Vec3::new(3.0, -2.0, 1.0)
        );
        assert_eq!(combine(SourceMode::None, c, s, 1.0), c);
    }

    #[test]
    fn add_with_dt_integrates_a_rate() {
        // 1 unit/s for 10 steps of 0.1 s gives 1 unit.
        let v = (0..10).fold(0.0f32, |v, _| combine(SourceMode::Add, v, 1.0, 0.1));
        assert!((v - 1.0).abs() < 1e-6, "{v}");
    }
}
