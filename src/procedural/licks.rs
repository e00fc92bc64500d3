//! Licks: small flames that break off near a strand's tip, trail behind
//! the hair's motion, rise and fade (procedural fire-hair, thesis §9.1).
//!
//! A lick has no state carried from frame to frame: which licks are alive
//! at time `t`, and where, follows from the strand at `t` alone, so a frame
//! is the same however the shot is split or resumed.
//!
//! Strand `s` sheds licks at `licks` per second: lick `n` (any integer) is
//! born at `t_n = (n + j_n) / licks` with a seeded jitter `j_n ∈ [0, 1)`, at
//! arc parameter `u_n ∈ [lick_start, 1)`, and lives while its age
//! `τ = t − t_n` is in `[0, lick_lifetime)`. With `X, V, T` the strand's
//! position, velocity and tangent at `u_n` now, it sits at
//!
//! ```text
//! x(τ) = X − (1 − lick_inherit)·V·τ + ½·buoyancy·τ²·ŷ
//! ```
//!
//! (it was born where the strand was, `≈ X − V·τ`, and has since moved at
//! `lick_inherit` of the hair's velocity and risen with `buoyancy`: off the
//! hair it no longer flows along it); it is a capsule from `x(τ − ℓ)` to
//! `x(τ)`, `ℓ = min(lick_stretch, τ)`, of radius `lick_radius × (1 + f)/2`
//! and strength `f²`, with `f = 1 − τ / lick_lifetime`. Its fire velocity is
//! the velocity of that motion, `lick_inherit·V + buoyancy·τ·ŷ`. (`X, V`
//! are the strand's now: the lick trails behind the hair's current motion,
//! a straight trail where the real one would curve with the hair's path.)
//!
//! ```
//! use firehair::procedural::licks::{lick_reach, strand_licks};
//! use firehair::procedural::pieces::AlongStrand;
//! use firehair::procedural::ProceduralParameters;
//! use firehair::hair::strand::Strand;
//! use glam::Vec3;
//! let s = Strand { points: vec![Vec3::ZERO, Vec3::X * 0.3], velocities: vec![Vec3::Z; 2], radius: 0.001 };
//! let p = ProceduralParameters::default();
//! let mut along = AlongStrand::default();
//! along.resample(&s, 16);
//! let mut out = Vec::new();
//! strand_licks(&along, 0, &p, 1.0, &mut out);
//! assert!(!out.is_empty());
//! for l in &out {
//!     assert!(l.strength > 0.0 && l.strength <= 1.0);
//!     assert!(l.b.distance(Vec3::X * 0.3) <= 0.3 * (1.0 - p.lick_start) + lick_reach(&p, 1.0) + 1e-5);
//! }
//! ```

use glam::Vec3;

use super::pieces::{AlongStrand, Piece};
use super::ProceduralParameters;
use crate::source::cylinders::noise_id;
use crate::tools::noise::{random01, strand_seed};

/// Salt of the licks' random streams (apart from the tube pieces' noise).
const LICK_SALT: u64 = 0x6c69_636b_7321;

/// How far a lick's path can take it from the strand point it was born at,
/// for strand speeds up to `max_speed` (m/s): its displacement over a
/// lifetime, `L·(1 − inherit)·max_speed + ½·|buoyancy|·L²`.
pub fn lick_reach(p: &ProceduralParameters, max_speed: f32) -> f32 {
    let life = p.lick_lifetime;
    life * (1.0 - p.lick_inherit) * max_speed + 0.5 * p.buoyancy.abs() * life * life
}

/// Appends the licks alive at time `t` of strand `index` (resampled in
/// `along`; none for a degenerate one) to `out`.
pub fn strand_licks(
    along: &AlongStrand,
    index: usize,
    p: &ProceduralParameters,
    t: f32,
    out: &mut Vec<Piece>,
) {
    if p.licks <= 0.0 || along.length <= 0.0 || along.points.len() < 2 {
        return;
    }
    let (rate, life) = (p.licks as f64, p.lick_lifetime as f64);
    let seed = strand_seed(p.seed ^ LICK_SALT, index);
    // Births in (t − life, t]: n from ⌊(t − life)·rate⌋ − 1 (jitter < 1).
    let first = ((t as f64 - life) * rate).floor() as i64 - 1;
    let last = (t as f64 * rate).floor() as i64;
    for n in first..=last {
        let r = |j: u64| random01(seed, (n as u64).wrapping_mul(4).wrapping_add(j));
        let born = (n as f64 + r(0) as f64) / rate;
        let age = t as f64 - born;
        if !(0.0..life).contains(&age) {
            continue;
        }
        let age = age as f32;
        let f = 1.0 - age / p.lick_lifetime;
        let u = p.lick_start + (1.0 - p.lick_start) * r(1);
        let (x, v, _) = along.at(u);
        let rel = -v * (1.0 - p.lick_inherit);
        let at = |tau: f32| x + rel * tau + Vec3::Y * (0.5 * p.buoyancy * tau * tau);
        let tail = (age - p.lick_stretch.min(age)).max(0.0);
        let radius = p.lick_radius * 0.5 * (1.0 + f);
        let vel = v * p.lick_inherit + Vec3::Y * (p.buoyancy * age);
        out.push(Piece {
            a: at(tail),
            b: at(age),
            ra: radius,
            rb: radius,
            ua: u,
            ub: u,
            va: vel,
            vb: vel,
            strength: f * f,
            noise: noise_id(p.seed ^ LICK_SALT, index, n as usize),
            instance: 0,
        });
    }
}
