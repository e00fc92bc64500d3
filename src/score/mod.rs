//! The fire-follows-hair score: numbers for "fire that reads as hair".
//!
//! The fire's emission is `E = render.temperature_weight · temperature +
//! render.flame_weight · flame`, what the preview renderer shows as flame
//! (thesis §8.4). Voxels where E is at most [`EMISSION_FLOOR`] (1e-6, the
//! cache's default `output.clip`; negative E included) count as E = 0 and
//! are left out of every sum, so the score of the live state and the score
//! read back from its cache see the same voxels and agree (to float noise,
//! also with half floats; a cache clipped above 1e-6 lacks voxels). `R =
//! control.tube_thickness` is the control tube's radius at the root. Each
//! strand's centreline is its polyline, root to tip.
//!
//! - **follow**: share of E's total within distance R of a centreline.
//! - **near**: the same within 4R; what is not near is a plume or a cloud off the hair.
//! - **cover**: share of strand arc length where E, the maximum over the
//!   nearest voxel's 3³ neighbourhood, is at least 10 % of E's 99th
//!   percentile (nearest rank over the voxels with E above the floor). The
//!   strands are sampled at the midpoints of equal pieces at most half a
//!   voxel long.
//! - **along**: E-weighted mean cosine, over the voxels within R, between the
//!   fire's cell-centred velocity *relative to the hair* (minus the strand's
//!   own velocity at the nearest centreline point, when the strands'
//!   velocities are given: [`score_moving`]) and the root-to-tip unit tangent
//!   of the nearest centreline segment (`control.reverse` flips it; of equally
//!   near segments the first, nearest the root of the first strand, counts). A
//!   voxel slower than [`STILL_SPEED`] contributes cosine 0. Relative, because
//!   on a walking or dancing character the head's motion (up to several m/s
//!   on the dance) is in the fire's world velocity too: a flame streaming down
//!   a strand of a moving head flows *along the hair* whatever the head does.
//! - **along_world**: the same with the world-frame velocity (equal to along
//!   on a still head).
//! - **emission** and **voxels**: the total of E and the number of voxels above the floor.
//!
//! Without fire every share is 0 (follow, near, cover, along) and nothing is ever NaN.
//!
//! Method: the segments are binned in a uniform hash grid
//! ([`crate::tools::segment_grid`], cells of 4R); each tile with fire takes
//! the segments that can reach it and runs a conservative octree descent
//! (8³ → 4³ → 2³ → voxels): from the distances to a block's centre, bounds
//! on every voxel's nearest distance decide "all within 4R", "none within
//! R" and so on for whole blocks, and drop the segments that cannot be any
//! voxel's nearest, so a voxel measures its distance to a handful of
//! segments only. Tiles run in parallel; sums are taken per tile and added
//! in slot order, so the result is the same for any thread count.
//!
//! ```
//! use firehair::grid::{Field, Topology, Transform};
//! use firehair::score::{score, ScoreParameters};
//! use glam::{IVec3, Vec3};
//! let mut topo = Topology::new(Transform::new(0.01, Vec3::ZERO));
//! topo.insert_tiles([IVec3::ZERO]);
//! let mut t = Field::new(&topo, 0.0f32);
//! t.set(&topo, IVec3::new(4, 4, 4), 2.0); // on the strand
//! t.set(&topo, IVec3::new(4, 0, 4), 2.0); // 4 voxels = 0.04 m off it
//! let strand = vec![Vec3::new(0.0, 0.04, 0.04), Vec3::new(0.07, 0.04, 0.04)];
//! let p = ScoreParameters { tube_radius: 0.025, temperature_weight: 1.0, flame_weight: 0.0, reverse: false };
//! let s = score(&topo, Some(&t), None, None, &[strand], &p);
//! assert_eq!((s.follow, s.near, s.voxels, s.emission), (0.5, 1.0, 2, 4.0));
//! ```

use glam::{IVec3, Vec3};
use rayon::prelude::*;
use serde::Serialize;

use crate::grid::{Field, Topology, TILE_VOXELS};
use crate::tools::segment_grid::{Segment, SegmentGrid};

mod cover;
use cover::{cover, percentile};

/// E at most this counts as no fire (the cache's default `output.clip`).
pub const EMISSION_FLOOR: f32 = 1e-6;
/// "near" is within this many tube radii.
pub const NEAR_RADII: f32 = 4.0;
/// "cover" asks for this share of E's [`COVER_PERCENTILE`].
pub const COVER_SHARE: f32 = 0.1;
/// The percentile "cover" is measured against.
pub const COVER_PERCENTILE: f64 = 0.99;
/// Speeds at most this (m/s) have no direction: cosine 0.
pub const STILL_SPEED: f32 = 1e-6;
/// Slack of the block bounds, voxels: far above f32 rounding of distances.
const SLACK: f32 = 0.01;

/// What the score needs from a scene (derived from it, not a scene section;
/// `Scene::score_parameters` reads it off a scene).
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct ScoreParameters {
    /// R: the control tube's radius at the root, m (`control.tube_thickness`).
    pub tube_radius: f32,
    /// Weight of temperature in E (`render.temperature_weight`).
    pub temperature_weight: f32,
    /// Weight of flame in E (`render.flame_weight`).
    pub flame_weight: f32,
    /// Tangents point tip → root (`control.reverse`).
    pub reverse: bool,
}

impl ScoreParameters {
    /// E of one voxel: 0 at or below [`EMISSION_FLOOR`] and where not finite.
    #[inline]
    pub fn emission(&self, temperature: f32, flame: f32) -> f32 {
        let e = self.temperature_weight * temperature + self.flame_weight * flame;
        if e > EMISSION_FLOOR && e < f32::INFINITY {
            e
        } else {
            0.0
        }
    }
}

/// The score of one frame (see the module documentation).
#[derive(Serialize, Clone, Copy, Debug, Default, PartialEq)]
pub struct FireHairScore {
    /// Share of E within R of a strand, 0..=1.
    pub follow: f32,
    /// Share of E within 4R of a strand, 0..=1.
    pub near: f32,
    /// Share of strand length with fire at it, 0..=1.
    pub cover: f32,
    /// E-weighted mean cosine of the velocity relative to the hair and the
    /// strand tangent within R, −1..=1.
    pub along: f32,
    /// The same with the world-frame velocity, −1..=1.
    pub along_world: f32,
    /// Total of E over the voxels.
    pub emission: f64,
    /// Voxels with E above the floor.
    pub voxels: u64,
}

/// Scores the fire on `topo` (the fields must be on it; a missing field
/// counts as 0, a missing velocity gives `along` 0) against `strands`
/// (world-space polylines, root first), whose own motion is unknown: `along`
/// is then the world-frame `along_world`.
pub fn score<S: AsRef<[Vec3]> + Sync>(
    topo: &Topology,
    temperature: Option<&Field<f32>>,
    flame: Option<&Field<f32>>,
    vel: Option<&Field<Vec3>>,
    strands: &[S],
    p: &ScoreParameters,
) -> FireHairScore {
    score_moving::<S, S>(topo, temperature, flame, vel, strands, None, p)
}

/// As [`score`], with each strand vertex's velocity (`strand_velocities[i][k]`
/// of vertex k of strand i, m/s): `along` is measured relative to the hair.
pub fn score_moving<S: AsRef<[Vec3]> + Sync, V: AsRef<[Vec3]> + Sync>(
    topo: &Topology,
    temperature: Option<&Field<f32>>,
    flame: Option<&Field<f32>>,
    vel: Option<&Field<Vec3>>,
    strands: &[S],
    strand_velocities: Option<&[V]>,
    p: &ScoreParameters,
) -> FireHairScore {
    let e = emission_field(topo, temperature, flame, p);
    let tr = &topo.transform;
    let r = if p.tube_radius > 0.0 && p.tube_radius < f32::INFINITY {
        p.tube_radius / tr.voxel_size
    } else {
        0.0
    };
    let r = if r.is_finite() { r } else { 0.0 };
    let ctx_r4 = NEAR_RADII * r;
    let sign = if p.reverse { -1.0 } else { 1.0 };
    let mut segments: Vec<Segment> = Vec::new();
    // The hair's velocity at each segment's ends (zero when unknown).
    let mut motion: Vec<(Vec3, Vec3)> = Vec::new();
    for (i, s) in strands.iter().enumerate() {
        let s = s.as_ref();
        let v = strand_velocities
            .and_then(|v| v.get(i))
            .map(|v| v.as_ref())
            .filter(|v| v.len() == s.len());
        for k in 0..s.len().saturating_sub(1) {
            let Some(mut seg) = Segment::new(tr.world_to_index(s[k]), tr.world_to_index(s[k + 1]))
            else {
                continue;
            };
            seg.tangent *= sign;
            segments.push(seg);
            motion.push(v.map_or((Vec3::ZERO, Vec3::ZERO), |v| (v[k], v[k + 1])));
        }
    }
    let reach = ctx_r4 + 2.0 * SLACK;
    let grid = match topo.index_bbox() {
        Some((lo, hi)) => SegmentGrid::build(
            &segments,
            ctx_r4.max(4.0),
            (
                lo.as_vec3() - Vec3::splat(reach + 1.0),
                hi.as_vec3() + Vec3::splat(reach + 1.0),
            ),
        ),
        None => SegmentGrid::default(),
    };
    let ctx = Context {
        topo,
        grid: &grid,
        reach,
        segments: &segments,
        motion: &motion,
        r,
        r2: r * r,
        r4: ctx_r4,
        r4_2: ctx_r4 * ctx_r4,
    };
    let sums: Vec<TileSums> = (0..topo.len())
        .into_par_iter()
        .map_init(Scratch::default, |scratch, slot| {
            let tile_vel = vel.and_then(|v| v.tiles().get(slot));
            tile_score(&ctx, slot, &e.tiles()[slot], tile_vel, scratch)
        })
        .collect();
    let mut total = TileSums::default();
    for s in &sums {
        total.emission += s.emission;
        total.near += s.near;
        total.follow += s.follow;
        total.along += s.along;
        total.along_world += s.along_world;
        total.voxels += s.voxels;
    }
    let share = |part: f64, whole: f64| {
        if whole > 0.0 {
            (part / whole).clamp(-1.0, 1.0) as f32
        } else {
            0.0
        }
    };
    let threshold = percentile(&e, total.voxels, COVER_PERCENTILE).map(|v| COVER_SHARE * v);
    FireHairScore {
        follow: share(total.follow, total.emission),
        near: share(total.near, total.emission),
        cover: threshold.map_or(0.0, |t| cover(topo, &e, strands, t)),
        along: share(total.along, total.follow),
        along_world: share(total.along_world, total.follow),
        emission: total.emission,
        voxels: total.voxels,
    }
}

/// E on every active voxel of `topo` (0 elsewhere).
fn emission_field(
    topo: &Topology,
    temperature: Option<&Field<f32>>,
    flame: Option<&Field<f32>>,
    p: &ScoreParameters,
) -> Field<f32> {
    let mut e = Field::new(topo, 0.0f32);
    let masks = topo.masks();
    e.tiles_mut()
        .par_iter_mut()
        .enumerate()
        .for_each(|(slot, out)| {
            let t = temperature.and_then(|f| f.tiles().get(slot));
            let f = flame.and_then(|f| f.tiles().get(slot));
            let mask = &masks[slot];
            for (n, o) in out.iter_mut().enumerate() {
                if mask.get(n) {
                    *o = p.emission(t.map_or(0.0, |t| t[n]), f.map_or(0.0, |f| f[n]));
                }
            }
        });
    e
}

/// One tile's sums.
#[derive(Debug, Default, Clone, Copy)]
struct TileSums {
    emission: f64,
    near: f64,
    follow: f64,
    /// Σ E·cos over the voxels within R (velocity relative to the hair).
    along: f64,
    /// Σ E·cos with the world-frame velocity.
    along_world: f64,
    voxels: u64,
}

/// Candidate segments and their distances, one per octree level.
#[derive(Debug, Default)]
struct Level {
    ids: Vec<u32>,
    dist: Vec<f32>,
}

/// Per-job scratch.
#[derive(Debug, Default)]
struct Scratch {
    candidates: Vec<u32>,
    levels: [Level; 3],
}

/// What every tile reads.
struct Context<'a> {
    topo: &'a Topology,
    /// The segments binned for range queries.
    grid: &'a SegmentGrid,
    /// How far beyond a tile a segment may matter, voxels.
    reach: f32,
    segments: &'a [Segment],
    /// The hair's velocity at each segment's ends, m/s.
    motion: &'a [(Vec3, Vec3)],
    /// R, 4R and their squares, voxels.
    r: f32,
    r2: f32,
    r4: f32,
    r4_2: f32,
}

/// A tile's E and velocity, where it sits, and its running sums.
struct TileData<'a> {
    e: &'a [f32; TILE_VOXELS],
    vel: Option<&'a [Vec3; TILE_VOXELS]>,
    origin: IVec3,
    sums: TileSums,
}

#[inline]
fn leaf_index(l: IVec3) -> usize {
    ((l.x << 6) | (l.y << 3) | l.z) as usize
}

/// Σ E over the block of edge `size` at local corner `lo`.
fn block_sum(e: &[f32; TILE_VOXELS], lo: IVec3, size: i32) -> f64 {
    let mut s = 0.0f64;
    for x in lo.x..lo.x + size {
        for y in lo.y..lo.y + size {
            for z in lo.z..lo.z + size {
                s += e[leaf_index(IVec3::new(x, y, z))] as f64;
            }
        }
    }
    s
}

/// The sums of tile `slot`, whose E is `e` and velocity `vel`.
fn tile_score(
    ctx: &Context<'_>,
    slot: usize,
    e: &[f32; TILE_VOXELS],
    vel: Option<&[Vec3; TILE_VOXELS]>,
    scratch: &mut Scratch,
) -> TileSums {
    let (grid, reach) = (ctx.grid, ctx.reach);
    let origin = crate::grid::tile_origin(ctx.topo.coords()[slot]);
    let mut t = TileData {
        e,
        vel,
        origin,
        sums: TileSums::default(),
    };
    t.sums.emission = block_sum(e, IVec3::ZERO, 8);
    t.sums.voxels = e.iter().filter(|&&v| v > 0.0).count() as u64;
    if t.sums.voxels == 0 {
        return t.sums;
    }
    let lo = origin.as_vec3() - Vec3::splat(reach);
    let hi = origin.as_vec3() + Vec3::splat(7.0 + reach);
    grid.query(lo, hi, &mut scratch.candidates);
    if !scratch.candidates.is_empty() {
        let Scratch { candidates, levels } = scratch;
        let whole = Node {
            lo: IVec3::ZERO,
            size: 8,
            near_known: false,
            follow_possible: true,
        };
        block(ctx, &mut t, whole, candidates, levels);
    }
    t.sums
}

/// A block of the octree descent: edge `size` (8, 4 or 2) at local corner
/// `lo`, and what its parent knows of it. `near_known`: every voxel of it is
/// within 4R (and already counted as near). `follow_possible`: some voxel
/// may be within R.
#[derive(Debug, Clone, Copy)]
struct Node {
    lo: IVec3,
    size: i32,
    near_known: bool,
    follow_possible: bool,
}

/// One block of the descent, with the segments that may matter to it.
fn block(ctx: &Context<'_>, t: &mut TileData<'_>, node: Node, input: &[u32], levels: &mut [Level]) {
    let Node {
        lo,
        size,
        near_known,
        follow_possible,
    } = node;
    let Some((level, deeper)) = levels.split_first_mut() else {
        return;
    };
    let half = (size - 1) as f32 * 0.5;
    let centre = (t.origin + lo).as_vec3() + Vec3::splat(half);
    let h = half * 3f32.sqrt() + SLACK;
    level.dist.clear();
    let mut dmin = f32::INFINITY;
    for &i in input {
        let d = ctx.segments[i as usize].distance_squared(centre).sqrt();
        level.dist.push(d);
        dmin = dmin.min(d);
    }
    // Every voxel's nearest distance lies in [dmin − h, dmin + h].
    if !near_known && dmin - h > ctx.r4 {
        return;
    }
    let near_all = near_known || dmin + h <= ctx.r4;
    // A segment farther than `bound` from every voxel is no voxel's
    // nearest within R (nor, unless near is open, within 4R).
    let bound = if near_all {
        (dmin + h).min(ctx.r)
    } else {
        ctx.r4
    };
    level.ids.clear();
    let mut follow = false;
    for (&i, &d) in input.iter().zip(&level.dist) {
        if d - h <= bound {
            level.ids.push(i);
        }
        follow |= d - h <= (dmin + h).min(ctx.r);
    }
    let follow = follow && follow_possible;
    if near_all && !near_known {
        t.sums.near += block_sum(t.e, lo, size);
    }
    if near_all && !follow {
        return;
    }
    let ids = &level.ids[..];
    let step = size / 2;
    for c in 0..8 {
        let child = lo + IVec3::new(c >> 2, (c >> 1) & 1, c & 1) * step;
        if step == 1 {
            voxel(ctx, t, child, ids, near_all, follow);
        } else if block_sum(t.e, child, step) > 0.0 {
            let node = Node {
                lo: child,
                size: step,
                near_known: near_all,
                follow_possible: follow,
            };
            block(ctx, t, node, ids, deeper);
        }
    }
}

/// One voxel at local `l`: its nearest segment among `ids` (ascending, so
/// the first of equally near ones wins).
fn voxel(
    ctx: &Context<'_>,
    t: &mut TileData<'_>,
    l: IVec3,
    ids: &[u32],
    near_known: bool,
    follow_possible: bool,
) {
    let n = leaf_index(l);
    let e = t.e[n];
    if e <= 0.0 {
        return;
    }
    let p = (t.origin + l).as_vec3();
    if !follow_possible {
        // Only whether any segment is within 4R.
        if !near_known
            && ids
                .iter()
                .any(|&i| ctx.segments[i as usize].distance_squared(p) <= ctx.r4_2)
        {
            t.sums.near += e as f64;
        }
        return;
    }
    let (mut best, mut arg) = (f32::INFINITY, u32::MAX);
    for &i in ids {
        let d2 = ctx.segments[i as usize].distance_squared(p);
        if d2 < best {
            (best, arg) = (d2, i);
        }
    }
    if !near_known && best <= ctx.r4_2 {
        t.sums.near += e as f64;
    }
    if best <= ctx.r2 {
        t.sums.follow += e as f64;
        if let Some(v) = t.vel {
            let seg = &ctx.segments[arg as usize];
            let (va, vb) = ctx.motion[arg as usize];
            let u = ((p - seg.a).dot(seg.d) * seg.inv_len2).clamp(0.0, 1.0);
            let hair = va + (vb - va) * u;
            t.sums.along += e as f64 * cosine(v[n] - hair, seg.tangent) as f64;
            t.sums.along_world += e as f64 * cosine(v[n], seg.tangent) as f64;
        }
    }
}

/// Cosine between a velocity and a unit tangent; 0 when (nearly) still.
#[inline]
fn cosine(v: Vec3, tangent: Vec3) -> f32 {
    let speed = v.length();
    if speed > STILL_SPEED && speed < f32::INFINITY {
        (v.dot(tangent) / speed).clamp(-1.0, 1.0)
    } else {
        0.0
    }
}

#[cfg(test)]
mod tests;
