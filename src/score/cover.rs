//! The "cover" share of the fire-follows-hair score: how much of the strands'
//! length has fire at it. The threshold is a share ([`super::COVER_SHARE`])
//! of E's [`super::COVER_PERCENTILE`] (nearest rank over the voxels with fire,
//! by a radix select); a strand sample is covered when the 3³ neighbourhood
//! of its nearest voxel reaches it. Strands are sampled at the midpoints of
//! equal pieces at most half a voxel long.
//!
//! ```ignore
//! // (private module) 99th percentile of the positive values, then the share:
//! let t = percentile(&e, voxels_with_fire, 0.99).map(|v| 0.1 * v);
//! let share = t.map_or(0.0, |t| cover(&topo, &e, &strands, t));
//! ```

use glam::{IVec3, Vec3};
use rayon::prelude::*;

use crate::grid::{Accessor, Field, Topology};

/// Cover samples along one segment at most (pathological input only).
const MAX_SAMPLES: usize = 1 << 16;

/// The `q` quantile (nearest rank) of the positive values of `e`, of which
/// there are `count`: a radix select, histogram of the top bits (positive
/// floats order as their bits) then an exact selection in one bin.
pub(super) fn percentile(e: &Field<f32>, count: u64, q: f64) -> Option<f32> {
    if count == 0 {
        return None;
    }
    const BINS: usize = 1 << 12;
    let key = |v: f32| (v.to_bits() >> 19) as usize; // < 0x7F8 << 1 for finite v > 0
    let hist = e
        .tiles()
        .par_iter()
        .with_min_len(32)
        .fold(
            || vec![0u64; BINS],
            |mut h, t| {
                for &v in t.iter().filter(|&&v| v > 0.0) {
                    h[key(v)] += 1;
                }
                h
            },
        )
        .reduce(
            || vec![0u64; BINS],
            |mut a, b| {
                a.iter_mut().zip(b).for_each(|(x, y)| *x += y);
                a
            },
        );
    let rank = ((q * count as f64).ceil() as u64).clamp(1, count) - 1;
    let mut before = 0u64;
    let bin = hist.iter().position(|&c| {
        let inside = rank < before + c;
        if !inside {
            before += c;
        }
        inside
    })?;
    let mut values: Vec<f32> = e
        .tiles()
        .par_iter()
        .flat_map_iter(|t| t.iter().copied().filter(move |&v| v > 0.0 && key(v) == bin))
        .collect();
    let k = (rank - before) as usize;
    if k >= values.len() {
        return None;
    }
    Some(*values.select_nth_unstable_by(k, f32::total_cmp).1)
}

/// Share of strand length whose nearest voxel's 3³ neighbourhood holds E ≥ `threshold`.
pub(super) fn cover<S: AsRef<[Vec3]> + Sync>(
    topo: &Topology,
    e: &Field<f32>,
    strands: &[S],
    threshold: f32,
) -> f32 {
    let tr = &topo.transform;
    let per_strand: Vec<(f64, f64)> = strands
        .par_iter()
        .map(|s| {
            let mut acc = Accessor::new(topo, e);
            let (mut covered, mut length) = (0.0f64, 0.0f64);
            for w in s.as_ref().windows(2) {
                let (a, b) = (tr.world_to_index(w[0]), tr.world_to_index(w[1]));
                let len = a.distance(b);
                if !(len > 0.0 && len.is_finite()) {
                    continue;
                }
                let n = ((2.0 * len).ceil() as usize).clamp(1, MAX_SAMPLES);
                let piece = len as f64 / n as f64;
                length += len as f64;
                for i in 0..n {
                    let c = a.lerp(b, (i as f32 + 0.5) / n as f32).round().as_ivec3();
                    if neighbourhood_reaches(&mut acc, c, threshold) {
                        covered += piece;
                    }
                }
            }
            (covered, length)
        })
        .collect();
    let (covered, length) = per_strand
        .iter()
        .fold((0.0, 0.0), |(c, l), &(a, b)| (c + a, l + b));
    if length > 0.0 {
        (covered / length).clamp(0.0, 1.0) as f32
    } else {
        0.0
    }
}

/// Whether E reaches `threshold` anywhere in the 3³ voxels around `c`.
fn neighbourhood_reaches(acc: &mut Accessor<'_, f32>, c: IVec3, threshold: f32) -> bool {
    for x in -1..=1 {
        for y in -1..=1 {
            for z in -1..=1 {
                if acc.get(c + IVec3::new(x, y, z)) >= threshold {
                    return true;
                }
            }
        }
    }
    false
}
