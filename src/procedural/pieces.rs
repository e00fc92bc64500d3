//! Strands → flame pieces: the short tapered capsules the procedural volume
//! is drawn from. Each strand is resampled by equal arc length into
//! `segments` pieces (thesis Fig 7.10, as the fuel source's cylinders),
//! tapered by `radius_ramp`, each with its own breakup noise; the licks
//! ([`super::licks`]) are pieces too.
//!
//! A piece carries what the volume writes at its two ends: the arc
//! parameter `u` the ramps read, and the fire's velocity there,
//! `follow_motion × strand velocity + flow × flow_ramp(u) × tangent`.
//!
//! ```
//! use firehair::hair::strand::Strand;
//! use firehair::procedural::pieces::strand_pieces;
//! use firehair::procedural::ProceduralParameters;
//! use glam::Vec3;
//! let s = Strand { points: vec![Vec3::ZERO, Vec3::Y * 0.32], velocities: vec![Vec3::X; 2], radius: 0.001 };
//! let p = ProceduralParameters::default();
//! let (mut out, mut along) = (Vec::new(), Default::default());
//! strand_pieces(&s, 0, &p, &mut along, &mut out);
//! assert_eq!(out.len(), 16);
//! assert!((out[0].b - Vec3::Y * 0.02).length() < 1e-6);
//! // The strand's own velocity plus the flow up the strand.
//! assert!((out[0].va - Vec3::new(1.0, 1.0, 0.0)).length() < 1e-6);
//! ```

use glam::Vec3;

use super::ProceduralParameters;
use crate::hair::strand::Strand;
use crate::source::cylinders::{noise_id, NoiseId};
use crate::tools::resample::resample;

/// One tapered capsule of flame.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Piece {
    /// Root-side end (m).
    pub a: Vec3,
    /// Tip-side end (m).
    pub b: Vec3,
    /// Radius at `a` (m).
    pub ra: f32,
    /// Radius at `b` (m).
    pub rb: f32,
    /// Arc parameter of the strand at `a` (root 0, tip 1): what the ramps read.
    pub ua: f32,
    /// Arc parameter at `b`.
    pub ub: f32,
    /// Fire velocity written at `a` (m/s).
    pub va: Vec3,
    /// Fire velocity written at `b` (m/s).
    pub vb: Vec3,
    /// Multiplier of every field (1 for the tubes; a fading lick less).
    pub strength: f32,
    /// Its breakup noise.
    pub noise: NoiseId,
    /// The crowd instance whose strand it is (its row, from 0): where
    /// instances meet, a voxel's flow is the strongest one's.
    pub instance: u32,
}

impl Piece {
    /// Largest radius.
    pub fn radius(&self) -> f32 {
        self.ra.max(self.rb)
    }

    /// Whether every number is finite.
    pub fn is_finite(&self) -> bool {
        self.a.is_finite()
            && self.b.is_finite()
            && self.ra.is_finite()
            && self.rb.is_finite()
            && self.va.is_finite()
            && self.vb.is_finite()
            && self.strength.is_finite()
    }
}

/// A strand resampled by equal arc length: `segments + 1` points with the
/// strand's velocities, and its length (0 for a degenerate strand).
#[derive(Debug, Clone, Default)]
pub struct AlongStrand {
    /// Points, root first.
    pub points: Vec<Vec3>,
    /// The strand's velocity at each point.
    pub velocities: Vec<Vec3>,
    /// Arc length (m).
    pub length: f32,
}

impl AlongStrand {
    /// Resamples `strand` into `segments` equal pieces.
    pub fn resample(&mut self, strand: &Strand, segments: usize) {
        self.length = resample(
            &strand.points,
            &strand.velocities,
            segments + 1,
            &mut self.points,
            &mut self.velocities,
        );
    }

    /// Position, strand velocity and unit root → tip tangent at arc
    /// parameter `u ∈ [0, 1]` (linear between the resampled points).
    pub fn at(&self, u: f32) -> (Vec3, Vec3, Vec3) {
        let n = self.points.len() - 1;
        let x = u.clamp(0.0, 1.0) * n as f32;
        let k = (x.floor() as usize).min(n - 1);
        let t = x - k as f32;
        let (a, b) = (self.points[k], self.points[k + 1]);
        let v = self.velocities[k].lerp(self.velocities[k + 1], t);
        (a.lerp(b, t), v, (b - a).normalize_or_zero())
    }
}

/// The fire velocity at a point of the strand moving at `v` with unit
/// tangent `tangent`, arc parameter `u`.
pub fn fire_velocity(p: &ProceduralParameters, v: Vec3, tangent: Vec3, u: f32) -> Vec3 {
    v * p.follow_motion + tangent * (p.flow * p.flow_ramp.eval(u))
}

/// Pieces a strand of `vertices` points is split into: `segments`, or its
/// own segment count when that is more, so a piece never cuts the corner
/// of a curl the strand itself resolves.
pub fn piece_count(p: &ProceduralParameters, vertices: usize) -> usize {
    (p.segments.max(1) as usize).max(vertices.saturating_sub(1))
}

/// Appends strand `index`'s tube pieces to `out` (resampling it into
/// `along`, which the licks then read); a degenerate strand (under two
/// points, zero length, non-finite) adds none and leaves `along` empty.
///
/// The strand is resampled into [`piece_count`] pieces; consecutive pieces
/// share a breakup noise so that there are `segments` noises along it. The
/// velocity at a piece's ends takes the strand's tangent there (central
/// differences), so it turns smoothly from piece to piece.
pub fn strand_pieces(
    strand: &Strand,
    index: usize,
    p: &ProceduralParameters,
    along: &mut AlongStrand,
    out: &mut Vec<Piece>,
) {
    let n = piece_count(p, strand.points.len());
    along.resample(strand, n);
    if along.length <= 0.0 {
        return;
    }
    let noises = p.segments.max(1) as usize;
    let radius = |u: f32| (p.radius * p.radius_ramp.eval(u)).max(0.0);
    let pts = &along.points;
    let tangent = |k: usize| (pts[(k + 1).min(n)] - pts[k.saturating_sub(1)]).normalize_or_zero();
    for k in 0..n {
        let (ua, ub) = (k as f32 / n as f32, (k + 1) as f32 / n as f32);
        let (v0, v1) = (along.velocities[k], along.velocities[k + 1]);
        out.push(Piece {
            a: pts[k],
            b: pts[k + 1],
            ra: radius(ua),
            rb: radius(ub),
            ua,
            ub,
            va: fire_velocity(p, v0, tangent(k), ua),
            vb: fire_velocity(p, v1, tangent(k + 1), ub),
            strength: 1.0,
            noise: noise_id(p.seed, index, k * noises / n),
            instance: 0,
        });
    }
}
