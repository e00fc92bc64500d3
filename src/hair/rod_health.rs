//! A rod's health and its start: when a strand counts as unstable (a
//! non-finite value, a runaway vertex, a solve that diverged), and how a
//! groomed strand is moved out of the body before its first step.
//!
//! ```
//! use firehair::hair::rod_health::drape_out;
//! use glam::DVec3;
//! let mut p = vec![DVec3::ZERO, DVec3::Y];
//! drape_out(&mut p, &[0.001; 2], &[]); // nothing to collide with: unchanged
//! assert_eq!(p[1], DVec3::Y);
//! ```

use glam::DVec3;

use super::collider::Collider;
use super::rod::Rod;

/// Speed (m/s) above which a hair vertex counts as a runaway.
pub const MAX_HAIR_SPEED: f64 = 1000.0;
/// Distance from the root, in strand lengths, beyond which a vertex is a runaway.
pub const MAX_HAIR_REACH: f64 = 10.0;
/// Segment strain |l − l₀|/l₀ the rod solve may leave in one substep, before
/// the strain limit (`hair.max_strain`) clips it. Every substep starts inside
/// the limit, so more means the solve diverged, which the limit would
/// otherwise hide (the strand stays bounded but flails: frames turned
/// 170° from their segments). Healthy shots stay below 0.08, even at
/// E = 1 kPa; diverging ones reach 5 to 30 within a frame.
pub const MAX_SOLVE_STRAIN: f64 = 0.5;

/// Why `rod` is unstable, if it is: a non-finite value, a vertex farther
/// than [`MAX_HAIR_REACH`] strand lengths from the root or faster than
/// [`MAX_HAIR_SPEED`].
pub fn rod_instability(rod: &Rod) -> Option<String> {
    let len: f64 = rod.rest_length.iter().sum();
    let root = rod.x.first().copied().unwrap_or(DVec3::ZERO);
    for (i, (x, v)) in rod.x.iter().zip(&rod.v).enumerate() {
        if !x.is_finite() || !v.is_finite() {
            return Some(format!("vertex {i} is not finite"));
        }
        let d = x.distance(root);
        if d > MAX_HAIR_REACH * len {
            return Some(format!(
                "vertex {i} is {d:.3} m from its root (strand length {len:.3} m)"
            ));
        }
        let s = v.length();
        if s > MAX_HAIR_SPEED {
            return Some(format!("vertex {i} moves at {s:.1} m/s"));
        }
    }
    if rod.q.iter().any(|q| !q.is_finite()) {
        return Some("a segment orientation is not finite".into());
    }
    None
}

/// Moves a groomed strand out of the colliders, keeping its segment
/// lengths: each vertex past the root is pushed to its thickness outside
/// every collider, then put back at its segment length from the previous
/// one (follow the leader), a few sweeps. A strand that starts inside the
/// body would otherwise be shot out by the first collision response.
pub fn drape_out(points: &mut [DVec3], radius: &[f64], colliders: &[Collider]) {
    let rest: Vec<f64> = points.windows(2).map(|w| w[0].distance(w[1])).collect();
    for _ in 0..8 {
        let mut moved = false;
        for i in 1..points.len() {
            let mut p = points[i];
            for c in colliders {
                let depth = 1.5 * radius[i] - c.signed_distance(p.as_vec3()) as f64;
                if depth > 0.0 {
                    p += c.normal(p.as_vec3()).as_dvec3() * depth;
                    moved = true;
                }
            }
            let d = (p - points[i - 1]).try_normalize().unwrap_or(DVec3::Y);
            points[i] = points[i - 1] + d * rest[i - 1];
        }
        if !moved {
            break;
        }
    }
}
