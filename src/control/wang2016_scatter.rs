//! The thesis' control-field point cloud (Wang 2016, §7.2 and §8.2 steps
//! 1–9): each strand is resampled to `samples` points by equal arc length,
//! and every sample is scattered into the tube around the strand with a
//! velocity of its own.
//!
//! Scatter (the thesis' X_new, Y_new, Z_new): the displacement of point
//! number `m` is random but seeded by `m` (and the strand index), and lies
//! in the disc **perpendicular to the tangent**, uniform over its area
//! (radius `r·√ξ₁`, angle `2πξ₂`), where `r = tube_thickness ×
//! tube_shape(u)`; a further `±Δs/2` jitter along the tangent fills the
//! gaps between samples. So every point lies inside the tube.
//!
//! Density (`point_distance` = d): a sample spaced Δs from its neighbour
//! owns a tube slice of volume `π r² Δs`; it gets that volume / d³
//! scattered copies on average (integer part plus one more with the
//! fractional probability, seeded), at least 1 and at most
//! [`MAX_COPIES`], so the cloud's spacing is about d wherever the thesis'
//! 1000 samples alone would be sparser.
//!
//! Velocity: `velocity_ramp(u) × (dir × velocity_scale + noise_amplitude ×
//! curl(x_new, time × noise_speed))` (the thesis' V_new: tangent times the
//! scale plus curl noise at the new position, times the ramp) plus
//! `follow_motion × v_strand(u)`, the strand's own simulated velocity
//! (not ramped: it is the hair's real motion). `dir` is the unit tangent
//! root → tip, or tip → root with `reverse`. Ramps always run root (u = 0)
//! to tip (u = 1).
//!
//! A point carries the noise-free part, `velocity_ramp(u) × dir ×
//! velocity_scale + follow_motion × v_strand(u)`, and its ramp. The curl
//! term is added where the points are averaged, once a voxel
//! ([`VoxelNoise`], used by [`super::average_splat`]): a voxel's average of
//! `ramp × curl(x_new)` over its points is `(average ramp) ×
//! curl(centroid of its points)` up to the noise's curvature over one
//! kernel, because the noise is smooth on the scale of a kernel (features
//! of `1 / noise_frequency`, 0.125 m by default, against a kernel of about a
//! voxel). That is about 25 times fewer noise evaluations on the default
//! shot, where some 25 points reach each voxel.
//!
//! ```
//! use firehair::control::wang2016_scatter::{scatter_strand, ControlPoint, Profile, Scratch};
//! use firehair::control::ControlParameters;
//! use firehair::hair::strand::Strand;
//! use glam::Vec3;
//! let s = Strand { points: vec![Vec3::ZERO, Vec3::Y * 0.35], velocities: vec![Vec3::ZERO; 2], radius: 0.001 };
//! let p = ControlParameters { noise_amplitude: 0.0, ..Default::default() };
//! let (mut out, mut scratch) = (Vec::<ControlPoint>::new(), Scratch::default());
//! scatter_strand(&s, 0, &p, &Profile::new(&p), &mut scratch, &mut out);
//! assert!(out.len() >= 1000);
//! // Inside the tube, moving along the strand at velocity_scale.
//! assert!(out.iter().all(|q| q.pos.x.hypot(q.pos.z) <= p.tube_thickness + 1e-6));
//! assert!(out.iter().all(|q| (q.vel - Vec3::Y).length() < 1e-5));
//! ```

use glam::Vec3;

use super::ControlParameters;
use crate::grid::round::floor;
use crate::hair::strand::Strand;
use crate::tools::noise::{noise_seed, random01, strand_seed};
use crate::tools::resample::{resample, tangents};

/// Most scattered copies one sample may get (bounds memory when
/// `point_distance` is tiny).
pub const MAX_COPIES: u32 = 256;

/// One point of the cloud: where it is and the velocity it carries.
#[derive(Debug, Clone, Copy, PartialEq, Default)]
pub struct ControlPoint {
    /// World position (m).
    pub pos: Vec3,
    /// Velocity without the curl noise (m/s).
    pub vel: Vec3,
    /// The velocity ramp at the point: its curl noise is `ramp ×
    /// noise_amplitude × curl(pos)`, added per voxel ([`VoxelNoise`]).
    pub ramp: f32,
}

/// The control field's curl noise (thesis V_new's noise term), evaluated
/// per voxel where the points are averaged (module docs).
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct VoxelNoise {
    /// The noise's seed ([`noise_seed`] of the control seed).
    pub seed: u32,
    /// `noise_amplitude` (m/s).
    pub amplitude: f32,
    /// `noise_frequency` (1/m).
    pub frequency: f32,
    /// The noise's time: the shot time × `noise_speed`.
    pub time: f32,
}

impl VoxelNoise {
    /// The noise of `params` at shot time `time`; `None` when its
    /// amplitude is 0.
    pub fn of(params: &ControlParameters, time: f32) -> Option<Self> {
        (params.noise_amplitude != 0.0).then(|| Self {
            seed: noise_seed(params.seed),
            amplitude: params.noise_amplitude,
            frequency: params.noise_frequency,
            time: time * params.noise_speed,
        })
    }
}

/// Reusable per-strand buffers.
#[derive(Debug, Default, Clone)]
pub struct Scratch {
    p: Vec<Vec3>,
    v: Vec<Vec3>,
    t: Vec<Vec3>,
}

/// The tube radius and velocity ramp at each of the `samples` points of a
/// strand: sample `i` sits at `u = i / (samples − 1)` on every strand, so
/// the ramps are evaluated once a build, not once a strand.
#[derive(Debug, Clone, PartialEq)]
pub struct Profile {
    /// `(tube radius (m), velocity ramp)` at each sample.
    samples: Vec<(f32, f32)>,
}

impl Profile {
    /// The profile of `params` (`samples`, `tube_thickness`, `tube_shape`,
    /// `velocity_ramp`).
    pub fn new(params: &ControlParameters) -> Self {
        let n = params.samples.max(2) as usize;
        let samples = (0..n)
            .map(|i| {
                let u = i as f32 / (n - 1) as f32;
                let r = (params.tube_thickness * params.tube_shape.eval(u)).max(0.0);
                (r, params.velocity_ramp.eval(u))
            })
            .collect();
        Self { samples }
    }
}

/// Appends strand `index`'s scattered points to `out`, without their curl
/// noise ([`VoxelNoise`] adds it per voxel); `profile` is
/// [`Profile::new`]`(params)`. A strand with under two
/// points, zero length or non-finite coordinates adds nothing.
pub fn scatter_strand(
    strand: &Strand,
    index: usize,
    params: &ControlParameters,
    profile: &Profile,
    scratch: &mut Scratch,
    out: &mut Vec<ControlPoint>,
) {
    let n = profile.samples.len();
    let length = resample(
        &strand.points,
        &strand.velocities,
        n,
        &mut scratch.p,
        &mut scratch.v,
    );
    if length <= 0.0 {
        return;
    }
    tangents(&scratch.p, &mut scratch.t);
    let ds = length / (n - 1) as f32;
    let seed = strand_seed(params.seed, index);
    let d3 = params.point_distance.max(1e-6).powi(3);
    let sign = if params.reverse { -1.0 } else { 1.0 };
    let mut m: u64 = 0; // point number within the strand
    for i in 0..n {
        if crate::signals::stop_requested() {
            return; // given up: the caller discards the field
        }
        let (x, t) = (scratch.p[i], scratch.t[i]);
        let (r, ramp) = profile.samples[i];
        let vel = t * (sign * params.velocity_scale) * ramp + scratch.v[i] * params.follow_motion;
        let (e1, e2) = t.any_orthonormal_pair();
        // Expected copies π r² Δs / d³: integer part + a seeded extra one.
        let expected = (std::f32::consts::PI * r * r * ds / d3).min(MAX_COPIES as f32);
        let whole = floor(expected);
        let extra = random01(seed, 4 * i as u64 + 0x1000_0000_0000) < expected - whole;
        let copies = ((whole as u32) + extra as u32).clamp(1, MAX_COPIES);
        for _ in 0..copies {
            let (x1, x2, x3) = (
                random01(seed, 4 * m),
                random01(seed, 4 * m + 1),
                random01(seed, 4 * m + 2),
            );
            let (sin, cos) = (std::f32::consts::TAU * x2).sin_cos();
            let rho = r * x1.sqrt();
            let along = if copies > 1 { (x3 - 0.5) * ds } else { 0.0 };
            let pos = x + (e1 * cos + e2 * sin) * rho + t * along;
            out.push(ControlPoint { pos, vel, ramp });
            m += 1;
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    /// The points of [`strand`] as strand `index`.
    fn scatter(p: &ControlParameters, index: usize) -> Vec<ControlPoint> {
        let (mut out, mut scratch) = (Vec::new(), Scratch::default());
        scatter_strand(
            &strand(),
            index,
            p,
            &Profile::new(p),
            &mut scratch,
            &mut out,
        );
        out
    }

    fn strand() -> Strand {
        Strand {
            points: vec![Vec3::ZERO, Vec3::X * 0.2],
            velocities: vec![Vec3::ZERO, Vec3::Z],
            radius: 0.001,
        }
    }

    #[test]
    fn displacement_is_perpendicular_and_fills_the_disc() {
        let p = ControlParameters {
            samples: 100,
            point_distance: 1.0, // one copy per sample: no along-tangent jitter
            noise_amplitude: 0.0,
            ..Default::default()
        };
        let out = scatter(&p, 3);
        assert_eq!(out.len(), 100);
        let mut mean_r2 = 0.0;
        for (i, q) in out.iter().enumerate() {
            let u = i as f32 / 99.0;
            assert!((q.pos.x - 0.2 * u).abs() < 1e-6, "not perpendicular at {i}");
            let r = p.tube_thickness * p.tube_shape.eval(u);
            let rho = q.pos.y.hypot(q.pos.z);
            assert!(rho <= r * (1.0 + 1e-5));
            mean_r2 += (rho / r).powi(2) / 100.0;
            // Tangent speed plus the strand's own velocity, interpolated.
            assert!((q.vel - (Vec3::X + Vec3::Z * u)).length() < 1e-5);
        }
        // Uniform over the disc: E[(ρ/r)²] = 1/2.
        assert!((mean_r2 - 0.5).abs() < 0.08, "{mean_r2}");
    }

    #[test]
    fn point_distance_sets_the_density() {
        let p = ControlParameters {
            samples: 200,
            point_distance: 0.004,
            tube_thickness: 0.02,
            tube_shape: crate::params::ramp::Ramp::constant(1.0),
            noise_amplitude: 0.0,
            ..Default::default()
        };
        let out = scatter(&p, 0);
        // Tube volume / d³ = π 0.02² 0.2 / 0.004³ ≈ 3927 points.
        let expect = std::f32::consts::PI * 0.02f32.powi(2) * 0.2 / 0.004f32.powi(3);
        let got = out.len() as f32;
        assert!((got / expect - 1.0).abs() < 0.05, "{got} vs {expect}");
    }
}
