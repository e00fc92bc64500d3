//! Flame pieces → the sparse procedural fire: every voxel takes, over the
//! pieces that reach it, the largest of each field, sampled at its
//! noise-displaced position (thesis §9.1: "animating noise added to the
//! deformation of geometry, then procedurally giving it heat and
//! temperature attributes").
//!
//! At voxel centre `x` the sample point is `x' = x + D(x)`, with `D` the
//! animated curl noise (Bridson et al. 2007, [`CachedCurl`]) of
//! `noise_frequency`, evolving at `noise_speed` and climbing at
//! `noise_rise`, scaled by `noise_amplitude` and never longer than twice
//! it. For a piece with nearest axis point at parameter `t` (arc parameter
//! `u`, radius `r`, distance `d` from `x'`):
//!
//! ```text
//! w = falloff(d / r) · strength                      (0 for d ≥ r)
//! c = w · max(0, 1 + 2·breakup·fbm(breakup_frequency·y + offset))
//!     y = x' with its coordinate s along the piece's axis â replaced by
//!         (s − breakup_speed·time) / breakup_stretch: streaks along the
//!         hair, sliding tip-ward
//! temperature = max over pieces of temperature · temperature_ramp(u) · c
//! heat, density: the same with their own scale and ramp
//! ```
//!
//! The velocity follows the hair where the voxel itself is, not its
//! displaced sample point (a flicker moves the flame, not the flow): with
//! `t₀`, `d₀` the nearest axis parameter and distance of `x` and `R = r_max
//! + 2·noise_amplitude` the piece's [`reach`],
//!
//! ```text
//! w_v = (1 − (d₀/R)²)² · strength                    (0 for d₀ ≥ R)
//! vel = Σ w_v·v(t₀) / Σ w_v                          (cell-centred)
//! ```
//!
//! with the sums over one crowd instance's pieces ([`Piece::instance`]):
//! where several instances reach a voxel, the one with the largest `Σ w_v`
//! gives it its velocity (the lower row on a tie). The fields take the
//! largest value and the flow its strongest instance's, so a voxel does not
//! depend on how the instances are grouped: the parts of a crowd run apart
//! merge into the whole bit for bit (`firehair merge`). Each tile keeps
//! that `Σ w_v` ([`FireTile::weight`]) and its instance ([`FireTile::owner`])
//! for the merge.
//!
//! A voxel is active where some piece reaches it (`Σ w_v > 0`), so every
//! active voxel lies within its [`reach`] of a piece's axis, and a sample
//! point displaced into a piece (at most 2·noise_amplitude) always comes
//! from one. Pieces are binned by tile ([`TileBins`]) and each tile is
//! filled by one thread in piece order, so the result is bit-identical for
//! any thread count.
//!
//! ```
//! use firehair::grid::Transform;
//! use firehair::procedural::pieces::Piece;
//! use firehair::procedural::rasterize::rasterize;
//! use firehair::procedural::ProceduralParameters;
//! use firehair::source::cylinders::NoiseId;
//! use firehair::tools::tile_bins::TileBins;
//! use glam::Vec3;
//! let p = ProceduralParameters { noise_amplitude: 0.0, breakup: 0.0, ..Default::default() };
//! let noise = NoiseId { offset: Vec3::ZERO, drift: Vec3::X };
//! let piece = Piece { a: Vec3::ZERO, b: Vec3::X * 0.1, ra: 0.02, rb: 0.02, ua: 0.0, ub: 0.0,
//!     va: Vec3::Y, vb: Vec3::Y, strength: 1.0, noise, instance: 0 };
//! let tiles = rasterize(&[piece], &p, Transform::new(0.01, Vec3::ZERO), 0.0, &mut TileBins::new());
//! let hottest = tiles.iter().flat_map(|t| t.temperature.iter()).fold(0.0f32, |m, &v| m.max(v));
//! // On the axis: temperature × temperature_ramp(0) × falloff(0).
//! assert!((hottest - p.temperature * p.temperature_ramp.eval(0.0)).abs() < 1e-6);
//! ```

use glam::{IVec3, Vec3};
use rayon::prelude::*;

use super::pieces::Piece;
use super::ProceduralParameters;
use crate::grid::{tile_origin, voxel_offset, Mask, Topology, Transform, TILE_DIM, TILE_VOXELS};
use crate::tools::activate::capsule_tiles;
use crate::tools::noise::{fbm, noise_seed, CachedCurl};
use crate::tools::tile_bins::TileBins;

/// Salt of the displacement noise's seed (apart from the breakup's).
const DISPLACEMENT_SALT: u64 = 0x6469_7370;

/// One filled tile of the procedural fire.
#[derive(Debug, Clone, PartialEq)]
pub struct FireTile {
    /// Tile coordinate.
    pub tile: IVec3,
    /// Voxels some piece reaches.
    pub mask: Mask,
    /// Temperature.
    pub temperature: Box<[f32; TILE_VOXELS]>,
    /// Heat.
    pub heat: Box<[f32; TILE_VOXELS]>,
    /// Smoke density.
    pub density: Box<[f32; TILE_VOXELS]>,
    /// Cell-centred fire velocity (m/s).
    pub vel: Box<[Vec3; TILE_VOXELS]>,
    /// `Σ w_v` of the instance that gives the velocity (0 outside `mask`).
    pub weight: Box<[f32; TILE_VOXELS]>,
    /// That instance (its row, from 0).
    pub owner: Box<[u32; TILE_VOXELS]>,
}

impl FireTile {
    /// An empty tile at `tile`.
    pub fn empty(tile: IVec3) -> Self {
        Self {
            tile,
            mask: Mask::EMPTY,
            temperature: Box::new([0.0; TILE_VOXELS]),
            heat: Box::new([0.0; TILE_VOXELS]),
            density: Box::new([0.0; TILE_VOXELS]),
            vel: Box::new([Vec3::ZERO; TILE_VOXELS]),
            weight: Box::new([0.0; TILE_VOXELS]),
            owner: Box::new([0; TILE_VOXELS]),
        }
    }

    /// Voxel `o`'s flow from `instance`, of weight `w` and velocity `vel`,
    /// if it is stronger than the one the voxel has (ties go to the lower
    /// instance): the rule that makes the result independent of grouping.
    #[inline]
    pub fn offer_flow(&mut self, o: usize, w: f32, vel: Vec3, instance: u32) {
        let (held, by) = (self.weight[o], self.owner[o]);
        let stronger = w > held || (w == held && instance < by);
        if w > 0.0 && (!self.mask.get(o) || stronger) {
            self.mask.set(o, true);
            self.weight[o] = w;
            self.vel[o] = vel;
            self.owner[o] = instance;
        }
    }

    /// Takes `other` (the same tile) in: the largest of each field, the
    /// stronger flow per voxel.
    pub fn merge(&mut self, other: &FireTile) {
        for o in 0..TILE_VOXELS {
            self.temperature[o] = self.temperature[o].max(other.temperature[o]);
            self.heat[o] = self.heat[o].max(other.heat[o]);
            self.density[o] = self.density[o].max(other.density[o]);
            if other.mask.get(o) {
                self.offer_flow(o, other.weight[o], other.vel[o], other.owner[o]);
            }
        }
    }
}

/// How far from a piece's axis it can reach a voxel centre (m): its largest
/// radius plus the longest displacement, 2 × `noise_amplitude`.
pub fn reach(piece: &Piece, p: &ProceduralParameters) -> f32 {
    piece.radius() + 2.0 * p.noise_amplitude
}

/// The noise displacement `D(x)` of world point `x` at `time` (see the
/// module doc); at most 2 × `noise_amplitude` long.
#[inline]
pub fn displacement(curl: &mut CachedCurl, x: Vec3, p: &ProceduralParameters, time: f32) -> Vec3 {
    let amp = p.noise_amplitude;
    if amp == 0.0 {
        return Vec3::ZERO;
    }
    let q = x - Vec3::Y * (p.noise_rise * time);
    let d = curl.curl(q, p.noise_speed * time, p.noise_frequency) * amp;
    let (len, cap) = (d.length(), 2.0 * amp);
    if len > cap {
        d * (cap / len)
    } else {
        d
    }
}

/// Rasterizes `pieces` on the lattice of `transform` at `time` (s, animates
/// the noise). Returns the reached tiles sorted by coordinate; nothing if a
/// stop was requested part-way ([`crate::signals`]).
pub fn rasterize(
    pieces: &[Piece],
    p: &ProceduralParameters,
    transform: Transform,
    time: f32,
    bins: &mut TileBins,
) -> Vec<FireTile> {
    let dx = transform.voxel_size;
    if !(dx > 0.0 && dx.is_finite()) {
        return Vec::new();
    }
    let empty = Topology::new(transform);
    bins.build(pieces.len(), |i, out| {
        let c = &pieces[i];
        if c.is_finite() && c.a.abs().max(c.b.abs()).max_element() / dx < 1e9 {
            out.extend(capsule_tiles(&empty, c.a, c.b, reach(c, p) + dx));
        }
    });
    let tiles: Vec<Option<FireTile>> = (0..bins.len())
        .into_par_iter()
        .map(|b| {
            if crate::signals::stop_requested() {
                return None;
            }
            fill_tile(pieces, bins.tiles()[b], bins.items(b), p, transform, time)
        })
        .collect();
    match crate::signals::stop_requested() {
        true => Vec::new(),
        false => tiles.into_iter().flatten().collect(),
    }
}

/// One tile from the pieces `items` that may reach it (in piece order).
fn fill_tile(
    pieces: &[Piece],
    tile: IVec3,
    items: &[u32],
    p: &ProceduralParameters,
    transform: Transform,
    time: f32,
) -> Option<FireTile> {
    let origin = tile_origin(tile);
    // The displaced sample point of a voxel, made the first time a piece
    // reaches it (the same value whichever piece asks first).
    let mut curl = CachedCurl::new(noise_seed(p.seed ^ DISPLACEMENT_SALT));
    let mut sample = [Vec3::ZERO; TILE_VOXELS];
    let mut sampled = Mask::EMPTY;
    let mut sample_at = |o: usize, l: IVec3| {
        if !sampled.get(o) {
            let x = transform.index_to_world(origin + l);
            sample[o] = x + displacement(&mut curl, x, p, time);
            sampled.set(o, true);
        }
        sample[o]
    };
    let bseed = noise_seed(p.seed);
    let breakup = |c: &Piece, q: Vec3| {
        if p.breakup == 0.0 {
            return 1.0;
        }
        // Along the piece's axis the pattern is `breakup_stretch` times
        // longer and slides tip-ward at `breakup_speed`.
        let axis = (c.b - c.a).normalize_or_zero();
        let along = q.dot(axis);
        let slid = (along - p.breakup_speed * time) / p.breakup_stretch;
        let q = (q + axis * (slid - along)) * p.breakup_frequency + c.noise.offset;
        (1.0 + 2.0 * p.breakup * fbm(q, bseed, 2)).max(0.0)
    };
    let mut out = FireTile::empty(tile);
    // Σ w_v and Σ w_v·v over the pieces of one instance so far.
    let mut wsum = [0.0f32; TILE_VOXELS];
    let mut vsum = [Vec3::ZERO; TILE_VOXELS];
    let mut instance = items.first().map(|&i| pieces[i as usize].instance);
    let top = IVec3::splat(TILE_DIM - 1);
    for &i in items {
        let c = &pieces[i as usize];
        if instance != Some(c.instance) {
            offer_flows(&mut out, &mut wsum, &mut vsum, instance);
            instance = Some(c.instance);
        }
        let r = reach(c, p);
        let lo = transform.world_to_index(c.a.min(c.b) - Vec3::splat(r));
        let hi = transform.world_to_index(c.a.max(c.b) + Vec3::splat(r));
        let lo = (lo.floor().as_ivec3() - origin).max(IVec3::ZERO);
        let hi = (hi.ceil().as_ivec3() - origin).min(top);
        let ab = c.b - c.a;
        let len2 = ab.length_squared();
        let reach = reach(c, p);
        let nearest = |c: &Piece, x: Vec3| match len2 > 0.0 {
            true => ((x - c.a).dot(ab) / len2).clamp(0.0, 1.0),
            false => 0.0,
        };
        for x in lo.x..=hi.x {
            for y in lo.y..=hi.y {
                for z in lo.z..=hi.z {
                    let l = IVec3::new(x, y, z);
                    let o = voxel_offset(l);
                    // The velocity, from the voxel itself over the widened tube.
                    let x0 = transform.index_to_world(origin + l);
                    let t0 = nearest(c, x0);
                    let s2 = x0.distance_squared(c.a + ab * t0) / (reach * reach);
                    if s2.is_nan() || s2 >= 1.0 {
                        // Nothing displaced into the piece either.
                        continue;
                    }
                    let wv = (1.0 - s2) * (1.0 - s2) * c.strength;
                    wsum[o] += wv;
                    vsum[o] += c.va.lerp(c.vb, t0) * wv;
                    // The fields, at the displaced sample point.
                    let q = sample_at(o, l);
                    let t = nearest(c, q);
                    let radius = c.ra + (c.rb - c.ra) * t;
                    let d2 = q.distance_squared(c.a + ab * t);
                    if d2.is_nan() || d2 >= radius * radius {
                        continue;
                    }
                    let w = p.falloff.eval(d2.sqrt() / radius).max(0.0) * c.strength;
                    let e = w * breakup(c, q);
                    if e > 0.0 {
                        let u = c.ua + (c.ub - c.ua) * t;
                        let at = |v: &mut f32, scale: f32, ramp: &crate::params::ramp::Ramp| {
                            *v = v.max(scale * ramp.eval(u).max(0.0) * e);
                        };
                        at(&mut out.temperature[o], p.temperature, &p.temperature_ramp);
                        at(&mut out.heat[o], p.heat, &p.heat_ramp);
                        at(&mut out.density[o], p.density, &p.density_ramp);
                    }
                }
            }
        }
    }
    offer_flows(&mut out, &mut wsum, &mut vsum, instance);
    (!out.mask.is_empty()).then_some(out)
}

/// One instance's flow (its sums `wsum`, `vsum`, then cleared) offered to
/// every voxel of `out`.
fn offer_flows(
    out: &mut FireTile,
    wsum: &mut [f32; TILE_VOXELS],
    vsum: &mut [Vec3; TILE_VOXELS],
    instance: Option<u32>,
) {
    let Some(instance) = instance else { return };
    for o in 0..TILE_VOXELS {
        let w = std::mem::take(&mut wsum[o]);
        let v = std::mem::take(&mut vsum[o]);
        if w > 0.0 {
            out.offer_flow(o, w, v / w, instance);
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::source::cylinders::NoiseId;
    use std::collections::BTreeMap;

    /// Three instances' pieces crossing one another (voxels reached by
    /// two or three of them), each instance's pieces together.
    fn crossing() -> Vec<Piece> {
        let mut out = Vec::new();
        for k in 0..3u32 {
            let turn = k as f32 * 0.9;
            for j in 0..4 {
                let a = Vec3::new(turn.cos(), 0.3 * j as f32, turn.sin()) * 0.04;
                let b = a + Vec3::new(-turn.sin(), 1.0, turn.cos()) * 0.03;
                out.push(Piece {
                    a,
                    b,
                    ra: 0.015,
                    rb: 0.01,
                    ua: j as f32 / 4.0,
                    ub: (j + 1) as f32 / 4.0,
                    va: Vec3::new(k as f32, 1.0, 0.3),
                    vb: Vec3::new(-(k as f32), 0.5, 0.1),
                    strength: 1.0 - 0.2 * j as f32,
                    noise: NoiseId {
                        offset: Vec3::splat(k as f32 * 10.0 + j as f32),
                        drift: Vec3::Y,
                    },
                    instance: k,
                });
            }
        }
        out
    }

    fn by_tile(tiles: Vec<FireTile>) -> BTreeMap<[i32; 3], FireTile> {
        tiles.into_iter().map(|t| (t.tile.to_array(), t)).collect()
    }

    #[test]
    fn any_grouping_of_the_instances_merges_into_the_whole_bit_for_bit() {
        let p = ProceduralParameters::default();
        let transform = Transform::new(0.004, Vec3::ZERO);
        let pieces = crossing();
        let whole = rasterize(&pieces, &p, transform, 0.3, &mut TileBins::new());
        // The instances meet: some voxels are reached by more than one.
        let reached = |k: u32| {
            let own: Vec<Piece> = pieces.iter().copied().filter(|c| c.instance == k).collect();
            by_tile(rasterize(&own, &p, transform, 0.3, &mut TileBins::new()))
        };
        let (a, b) = (reached(0), reached(1));
        let shared = (a.iter())
            .filter_map(|(c, t)| b.get(c).map(|u| (t, u)))
            .map(|(t, u)| {
                (0..TILE_VOXELS)
                    .filter(|&o| t.mask.get(o) && u.mask.get(o))
                    .count()
            })
            .sum::<usize>();
        assert!(shared > 100, "{shared} voxels shared");
        // Parts {0}, {1, 2}, and {2}, {0, 1} in either order of merging.
        for parts in [
            vec![vec![0], vec![1, 2]],
            vec![vec![2], vec![0, 1]],
            vec![vec![1], vec![2], vec![0]],
        ] {
            let mut merged: BTreeMap<[i32; 3], FireTile> = BTreeMap::new();
            for part in &parts {
                let own: Vec<Piece> = (pieces.iter().copied())
                    .filter(|c| part.contains(&c.instance))
                    .collect();
                for t in rasterize(&own, &p, transform, 0.3, &mut TileBins::new()) {
                    match merged.get_mut(&t.tile.to_array()) {
                        Some(m) => m.merge(&t),
                        None => {
                            merged.insert(t.tile.to_array(), t);
                        }
                    }
                }
            }
            let merged: Vec<FireTile> = merged.into_values().collect();
            assert_eq!(merged.len(), whole.len(), "{parts:?}");
            for (m, w) in merged.iter().zip(&whole) {
                assert!(m == w, "{parts:?}: tile {} differs", w.tile);
            }
        }
        // Each voxel's flow is its strongest instance's.
        let owners: std::collections::BTreeSet<u32> =
            whole.iter().flat_map(|t| t.owner.iter().copied()).collect();
        assert_eq!(owners.len(), 3);
    }
}
