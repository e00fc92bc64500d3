//! Strands → fuel cylinders (thesis §7.3, §8.3, Fig 7.10): each strand is
//! resampled by equal arc length into `segments` straight cylinders,
//! tapered by the radius ramp, each carrying the strand's velocity at its
//! ends and the identity of the animated noise that breaks up its
//! emission.
//!
//! In `segments` mode every cylinder has its own noise (own seed offset and
//! own drift direction), so emission is not one pattern sliding one way;
//! in `whole` mode the cylinders of a strand chain into one tube with one
//! noise (the thesis' first approach, kept for comparison). Both modes use
//! the same geometry, so they differ only in the noise.
//!
//! ```
//! use firehair::hair::strand::Strand;
//! use firehair::source::cylinders::strand_cylinders;
//! use firehair::source::FuelParameters;
//! use glam::Vec3;
//! let s = Strand { points: vec![Vec3::ZERO, Vec3::Y * 0.3], velocities: vec![Vec3::ZERO; 2], radius: 0.001 };
//! let mut out = Vec::new();
//! strand_cylinders(&s, 0, &FuelParameters::default(), &mut out);
//! assert_eq!(out.len(), 12);
//! assert!((out[0].b - Vec3::Y * 0.025).length() < 1e-6);
//! assert_ne!(out[0].noise.offset, out[1].noise.offset);
//! ```

use glam::Vec3;

use super::{FuelMode, FuelParameters};
use crate::tools::noise::random01;
use crate::tools::resample::resample;

/// The animated noise of one cylinder: a lattice offset (decorrelates it
/// from its neighbours) and a unit drift direction.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct NoiseId {
    /// Offset added to the noise coordinate.
    pub offset: Vec3,
    /// Unit direction the pattern drifts along.
    pub drift: Vec3,
}

/// One tapered fuel cylinder with rounded ends (a capsule).
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Cylinder {
    /// Root-side end (m).
    pub a: Vec3,
    /// Tip-side end (m).
    pub b: Vec3,
    /// Radius at `a` (m).
    pub ra: f32,
    /// Radius at `b` (m).
    pub rb: f32,
    /// Strand velocity at `a` (m/s).
    pub va: Vec3,
    /// Strand velocity at `b` (m/s).
    pub vb: Vec3,
    /// Its noise.
    pub noise: NoiseId,
}

/// The noise of cylinder `k` of strand `strand`.
pub fn noise_id(seed: u64, strand: usize, k: usize) -> NoiseId {
    let s = crate::tools::noise::strand_seed(seed, strand);
    let r = |j: u64| random01(s, 8 * k as u64 + j);
    let offset = Vec3::new(r(0), r(1), r(2)) * 1000.0;
    // Uniform direction on the sphere.
    let z = 2.0 * r(3) - 1.0;
    let (sin, cos) = (std::f32::consts::TAU * r(4)).sin_cos();
    let rho = (1.0 - z * z).max(0.0).sqrt();
    NoiseId {
        offset,
        drift: Vec3::new(rho * cos, rho * sin, z),
    }
}

/// Appends strand `index`'s cylinders to `out`; a degenerate strand (under
/// two points, zero length, non-finite) adds none.
pub fn strand_cylinders(
    strand: &crate::hair::strand::Strand,
    index: usize,
    params: &FuelParameters,
    out: &mut Vec<Cylinder>,
) {
    let n = params.segments.max(1) as usize;
    let (mut p, mut v) = (Vec::new(), Vec::new());
    if resample(&strand.points, &strand.velocities, n + 1, &mut p, &mut v) <= 0.0 {
        return;
    }
    let radius = |u: f32| (params.radius * params.radius_ramp.eval(u)).max(0.0);
    for k in 0..n {
        let (u0, u1) = (k as f32 / n as f32, (k + 1) as f32 / n as f32);
        let id = match params.mode {
            FuelMode::Segments => k,
            FuelMode::Whole => 0,
        };
        out.push(Cylinder {
            a: p[k],
            b: p[k + 1],
            ra: radius(u0),
            rb: radius(u1),
            va: v[k],
            vb: v[k + 1],
            noise: noise_id(params.seed, index, id),
        });
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::hair::strand::Strand;

    #[test]
    fn whole_mode_shares_one_noise_and_radii_follow_the_ramp() {
        let s = Strand {
            points: vec![Vec3::ZERO, Vec3::X * 0.5, Vec3::X],
            velocities: vec![Vec3::ZERO, Vec3::Y, Vec3::Y * 2.0],
            radius: 0.001,
        };
        let p = FuelParameters {
            segments: 4,
            mode: FuelMode::Whole,
            ..Default::default()
        };
        let mut out = Vec::new();
        strand_cylinders(&s, 2, &p, &mut out);
        assert_eq!(out.len(), 4);
        assert!(out.iter().all(|c| c.noise == out[0].noise));
        // Default ramp 1 → 0.5: radius 0.015 at the root, 0.0075 at the tip.
        assert!((out[0].ra - 0.015).abs() < 1e-7 && (out[3].rb - 0.0075).abs() < 1e-7);
        assert!((out[1].vb - Vec3::Y).length() < 1e-6);
        assert!((out[0].noise.drift.length() - 1.0).abs() < 1e-5);
    }
}
