//! Point cloud → sparse averaged velocity field (the thesis' Fluid Source
//! SOP with its "sample distance", §8.2): every voxel gets the weighted
//! AVERAGE of the velocities of the points within `h` of its centre, so
//! where the tubes of two strands overlap their velocities average
//! instead of adding.
//!
//! Kernel `w(d) = (1 − d²/h²)²` for `d < h`, zero beyond, so the field is
//! exactly zero farther than `h` from every point. `vel = Σ w·v / Σ w`
//! and `weight = Σ w` are both returned; the weight tells the consumer
//! how well covered a voxel is (it is about the number of points within
//! `h`, so it grows with the cloud density).
//!
//! Parallel and deterministic: runs of consecutive points are binned by
//! tile ([`crate::tools::tile_bins::TileRuns`]), each tile gathers its
//! points in point order on one thread, so the bits do not depend on the
//! thread count. Cost: one pass over the points for binning plus, per
//! point, the voxels of its kernel box (`(2h/dx + 1)³` at most): for `h`
//! of at most a voxel (the default) the 2 × 2 × 2 block from the point's
//! voxel, its distances four at a time (`splat_block`, which says why).
//!
//! The curl noise ([`VoxelNoise`]) is added per voxel, at the centroid of
//! the points it sees, from two more sums: `Σ w·ramp` and `Σ w·(q − ijk)`.
//!
//! ```
//! use firehair::control::average_splat::splat_average;
//! use firehair::tools::tile_bins::TileRuns;
//! use firehair::control::wang2016_scatter::ControlPoint;
//! use firehair::grid::Transform;
//! use glam::{BVec4A, IVec3, Vec3, Vec4};
//! let pts = [
//!     ControlPoint { pos: Vec3::ZERO, vel: Vec3::X, ramp: 1.0 },
//!     ControlPoint { pos: Vec3::new(0.0, 0.05, 0.0), vel: Vec3::Y, ramp: 1.0 },
//! ];
//! let f = splat_average(&pts, Transform::new(0.1, Vec3::ZERO), 0.1, None, &mut TileRuns::new());
//! // Voxel (0,0,0) sees both points, the nearer one (0 m) with more weight than the other (0.05 m).
//! let v = f.vel.get(&f.topo, IVec3::ZERO);
//! assert!(v.x > v.y && v.y > 0.0 && (v.length() - 1.0).abs() < 0.3);
//! assert_eq!(f.weight.get(&f.topo, IVec3::new(3, 0, 0)), 0.0);
//! ```

use glam::{BVec4A, IVec3, Vec3, Vec4};
use rayon::prelude::*;

use super::wang2016_scatter::{ControlPoint, VoxelNoise};
use super::ControlField;
use crate::grid::round::{ceil3_i32, floor3_i32, floor_i32};
use crate::grid::{
    offset_to_local, tile_of, tile_origin, Field, Mask, Topology, Transform, TILE_DIM, TILE_VOXELS,
};
use crate::tools::noise::CachedCurl;
use crate::tools::tile_bins::TileRuns;

/// Smallest kernel radius in voxels: half the voxel diagonal, so every
/// point reaches the voxel centre nearest to it.
pub const MIN_RADIUS_VOXELS: f32 = 0.8661;

/// The kernel radius (m) actually used for a requested sample distance.
pub fn kernel_radius(sample_distance: f32, voxel_size: f32) -> f32 {
    sample_distance.max(MIN_RADIUS_VOXELS * voxel_size)
}

/// Rasterizes `points` with kernel radius `sample_distance` (raised to
/// [`kernel_radius`]) onto the lattice of `transform`, adding `noise` per
/// voxel at the centroid of the points reaching it, scaled by their
/// average ramp (see [`VoxelNoise`]). Non-finite points are skipped.
/// Tiles are allocated only where some voxel gets a weight.
pub fn splat_average(
    points: &[ControlPoint],
    transform: Transform,
    sample_distance: f32,
    noise: Option<&VoxelNoise>,
    bins: &mut TileRuns,
) -> ControlField {
    let mut topo = Topology::new(transform);
    let dx = transform.voxel_size;
    if !(dx > 0.0 && dx.is_finite()) {
        let (vel, weight) = (Field::new(&topo, Vec3::ZERO), Field::new(&topo, 0.0));
        return ControlField {
            topo,
            vel,
            weight,
            mask: None,
        };
    }
    let h = kernel_radius(sample_distance, dx) / dx; // index units
    let index_pos: Vec<Vec3> = points
        .par_iter()
        .map(|p| transform.world_to_index(p.pos))
        .collect();
    bins.build(points.len(), |i| {
        let q = index_pos[i];
        if !(q.is_finite() && points[i].vel.is_finite()) || q.abs().max_element() > 1e9 {
            return None;
        }
        let (lo, hi) = kernel_box(q, h);
        Some((tile_of(lo), tile_of(hi)))
    });
    let tiles: Vec<Option<TileOut>> = (0..bins.len())
        .into_par_iter()
        .map(|b| {
            if crate::signals::stop_requested() {
                return None;
            }
            let tile = bins.tiles()[b];
            let items = bins.runs(b).flatten();
            let sums = splat_tile(tile, h, items.map(|i| (index_pos[i], &points[i])), noise);
            sums.finish(tile, transform, noise)
        })
        .collect();
    // Given up part-way: an empty field (the caller discards it).
    let tiles: Vec<TileOut> = match crate::signals::stop_requested() {
        true => Vec::new(),
        false => tiles.into_iter().flatten().collect(),
    };
    topo.insert_tiles_masked(tiles.iter().map(|t| (t.0, t.1)));
    let mut vel = Field::new(&topo, Vec3::ZERO);
    let mut weight = Field::new(&topo, 0.0f32);
    for (tile, _, w, v) in &tiles {
        // Bins are sorted by coordinate, as topology slots are.
        let s = topo.slot(*tile).expect("tile was just inserted");
        weight.tiles_mut()[s] = **w;
        vel.tiles_mut()[s] = **v;
    }
    ControlField {
        topo,
        vel,
        weight,
        mask: None,
    }
}

/// A finished tile: coordinate, voxels with weight, weights, velocities.
type TileOut = (
    IVec3,
    Mask,
    Box<[f32; TILE_VOXELS]>,
    Box<[Vec3; TILE_VOXELS]>,
);

/// The voxels a point at index-space `q` may reach with kernel radius `h`
/// (index units): the box `[⌈q − h⌉, ⌊q + h⌋]`.
#[inline]
fn kernel_box(q: Vec3, h: f32) -> (IVec3, IVec3) {
    (
        ceil3_i32(q - Vec3::splat(h)),
        floor3_i32(q + Vec3::splat(h)),
    )
}

/// One tile's kernel sums, voxel by voxel.
struct TileSums {
    /// `(Σ w, Σ w·v)`.
    vel: Box<[Vec4; TILE_VOXELS]>,
    /// With noise: `(Σ w·ramp, Σ w·(q − ijk))` (the centroid's offset from
    /// the voxel, index units).
    noise: Option<Box<[Vec4; TILE_VOXELS]>>,
}

/// The kernel sums of `tile` over `points` (index-space position and
/// point, in point order), with kernel radius `h` (index units).
fn splat_tile<'a>(
    tile: IVec3,
    h: f32,
    points: impl Iterator<Item = (Vec3, &'a ControlPoint)>,
    noise: Option<&VoxelNoise>,
) -> TileSums {
    let mut sums = TileSums {
        vel: Box::new([Vec4::ZERO; TILE_VOXELS]),
        noise: noise.map(|_| Box::new([Vec4::ZERO; TILE_VOXELS])),
    };
    let vel = &mut *sums.vel;
    match (&mut sums.noise, h <= 1.0) {
        (None, true) => splat_block::<false>(tile, h, points, vel, &mut []),
        (None, false) => splat_box::<false>(tile, h, points, vel, &mut []),
        (Some(n), true) => splat_block::<true>(tile, h, points, vel, &mut **n),
        (Some(n), false) => splat_box::<true>(tile, h, points, vel, &mut **n),
    }
    sums
}

/// A point's kernel weight `(1 − d²/h²)²` at squared distance `d2`, 0 at
/// `h` and beyond.
#[inline(always)]
fn kernel(d2: f32, h2: f32) -> f32 {
    let k = if d2 < h2 { 1.0 - d2 / h2 } else { 0.0 };
    k * k
}

/// Adds a point's weight `k` at voxel `o`: `(k, k·v)` to `vel` and, with
/// `NOISE`, `(k·ramp, −k·e)` to `noise`, `e` the voxel's offset from the
/// point. A voxel with `k = 0` gets zeros, which change no sum.
#[inline(always)]
fn add<const NOISE: bool>(
    vel: &mut [Vec4; TILE_VOXELS],
    noise: &mut [Vec4],
    o: usize,
    k: f32,
    point: &ControlPoint,
    e: Vec3,
) {
    let o = o & (TILE_VOXELS - 1);
    vel[o] += Vec4::new(1.0, point.vel.x, point.vel.y, point.vel.z) * k;
    if NOISE {
        noise[o] += Vec4::new(point.ramp, -e.x, -e.y, -e.z) * k;
    }
}

/// [`splat_tile`] for any kernel radius: each point visits the voxels of
/// its kernel box in the tile. With `NOISE`, `noise` is a full tile.
#[inline(always)]
fn splat_box<'a, const NOISE: bool>(
    tile: IVec3,
    h: f32,
    points: impl Iterator<Item = (Vec3, &'a ControlPoint)>,
    vel: &mut [Vec4; TILE_VOXELS],
    noise: &mut [Vec4],
) {
    let origin = tile_origin(tile);
    let top = origin + IVec3::splat(TILE_DIM - 1);
    let h2 = h * h;
    for (q, point) in points {
        let (lo, hi) = kernel_box(q, h);
        let (lo, hi) = (lo.max(origin), hi.min(top));
        // d² = (x − qx)² + (y − qy)² + (z − qz)², summed in that order.
        for x in lo.x..=hi.x {
            let ex = x as f32 - q.x;
            for y in lo.y..=hi.y {
                let ey = y as f32 - q.y;
                let exy = ex * ex + ey * ey;
                let row = (((x & 7) << 6) | ((y & 7) << 3)) as usize;
                for z in lo.z..=hi.z {
                    let ez = z as f32 - q.z;
                    let k = kernel(exy + ez * ez, h2);
                    let e = Vec3::new(ex, ey, ez);
                    add::<NOISE>(vel, noise, row | (z & 7) as usize, k, point, e);
                }
            }
        }
    }
}

/// [`splat_box`] for a kernel radius of at most one voxel, the same sums:
/// a point's kernel box then lies in the 2 × 2 × 2 voxels from `⌊q⌋`, whose
/// distances are taken four at a time. Corners outside the box or the tile
/// get weight 0 (and an offset wrapped into the tile, where they add
/// zeros).
///
/// Why by hand: the box loop's bounds change from point to point (one or
/// two voxels an axis), so most of its instructions were loop control and
/// a branch per voxel the predictor loses; here every point does the same
/// straight-line work. Tested bit for bit against [`splat_box`]
/// (`the_block_splat_is_the_box_splat_bit_for_bit`).
#[inline(always)]
fn splat_block<'a, const NOISE: bool>(
    tile: IVec3,
    h: f32,
    points: impl Iterator<Item = (Vec3, &'a ControlPoint)>,
    vel: &mut [Vec4; TILE_VOXELS],
    noise: &mut [Vec4],
) {
    let origin = tile_origin(tile);
    let top = origin + IVec3::splat(TILE_DIM - 1);
    let h2 = Vec4::splat(h * h);
    // Per axis: the two candidates' offsets from the point and whether
    // each is in the kernel box and the tile. `b ≥ ⌈q − h⌉` is `b ≥ q − h`
    // for a whole `b` (and `b + 1 ≤ ⌊q + h⌋` likewise); `b + 1 ≥ ⌈q − h⌉`
    // and `b ≤ ⌊q + h⌋` always hold.
    let axis = |q: f32, lo: i32, hi: i32| {
        let b = floor_i32(q);
        let (b0, b1) = (b as f32, (b + 1) as f32);
        let ok0 = b0 >= q - h && lo <= b && b <= hi;
        let ok1 = b1 <= q + h && lo <= b + 1 && b < hi;
        (b, [b0 - q, b1 - q], [ok0, ok1])
    };
    for (q, point) in points {
        let ((bx, ex, okx), (by, ey, oky), (bz, ez, okz)) = (
            axis(q.x, origin.x, top.x),
            axis(q.y, origin.y, top.y),
            axis(q.z, origin.z, top.z),
        );
        let b = IVec3::new(bx, by, bz);
        // Lanes (y, z) = (0, 0), (0, 1), (1, 0), (1, 1).
        let (y2, z2) = (ey.map(|e| e * e), ez.map(|e| e * e));
        let ey2 = Vec4::new(y2[0], y2[0], y2[1], y2[1]);
        let ez2 = Vec4::new(z2[0], z2[1], z2[0], z2[1]);
        let okyz = BVec4A::new(
            oky[0] & okz[0],
            oky[0] & okz[1],
            oky[1] & okz[0],
            oky[1] & okz[1],
        );
        for i in 0..2 {
            let d2 = (Vec4::splat(ex[i] * ex[i]) + ey2) + ez2;
            let inside = d2.cmplt(h2) & okyz & BVec4A::splat(okx[i]);
            let k = Vec4::select(inside, Vec4::ONE - d2 / h2, Vec4::ZERO);
            let k = (k * k).to_array();
            let x = b.x + i as i32;
            for (lane, k) in k.into_iter().enumerate() {
                let (y, z) = (b.y + (lane >> 1) as i32, b.z + (lane & 1) as i32);
                let o = (((x & 7) << 6) | ((y & 7) << 3) | (z & 7)) as usize;
                let e = Vec3::new(ex[i], ey[lane >> 1], ez[lane & 1]);
                add::<NOISE>(vel, noise, o, k, point, e);
            }
        }
    }
}

impl TileSums {
    /// The tile's averages: `Σ w·v / Σ w`, plus the noise at the centroid
    /// `ijk + Σ w·(q − ijk) / Σ w` times the average ramp `Σ w·ramp / Σ w`.
    /// `None` when no voxel has a weight.
    fn finish(
        self,
        tile: IVec3,
        transform: Transform,
        noise: Option<&VoxelNoise>,
    ) -> Option<TileOut> {
        let origin = tile_origin(tile);
        // Voxels in tile order lie close together: the noise keeps its cell.
        let mut noise =
            (noise.zip(self.noise.as_deref())).map(|(n, sums)| (n, sums, CachedCurl::new(n.seed)));
        let mut mask = Mask::EMPTY;
        let mut weight = Box::new([0.0f32; TILE_VOXELS]);
        let mut vel = Box::new([Vec3::ZERO; TILE_VOXELS]);
        for o in 0..TILE_VOXELS {
            let [w, vx, vy, vz] = self.vel[o].to_array();
            weight[o] = w;
            if w <= 0.0 {
                continue;
            }
            vel[o] = Vec3::new(vx, vy, vz) / w;
            mask.set(o, true);
            if let Some((n, sums, curl)) = &mut noise {
                let [ramp, ox, oy, oz] = sums[o].to_array();
                let local = (origin + offset_to_local(o)).as_vec3();
                let at = transform.index_to_world_f(local + Vec3::new(ox, oy, oz) / w);
                vel[o] += curl.curl(at, n.time, n.frequency) * (n.amplitude * (ramp / w));
            }
        }
        (!mask.is_empty()).then_some((tile, mask, weight, vel))
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn averages_not_sums_and_stays_inside_the_kernel() {
        let t = Transform::new(0.01, Vec3::ZERO);
        // Two points at the same place, same velocity: the average is that velocity.
        let p = ControlPoint {
            pos: Vec3::new(0.002, 0.001, 0.0),
            vel: Vec3::new(0.5, 0.0, -1.0),
            ramp: 1.0,
        };
        let f = splat_average(&[p, p], t, 0.02, None, &mut TileRuns::new());
        let mut active = 0;
        for (s, &c) in f.topo.coords().iter().enumerate() {
            for o in f.topo.masks()[s].iter_on() {
                let ijk = tile_origin(c) + offset_to_local(o);
                let d = t.index_to_world(ijk).distance(p.pos);
                assert!(d < 0.02, "voxel {ijk} at {d} m is outside the kernel");
                assert!((f.vel.tiles()[s][o] - p.vel).length() < 1e-6);
                active += 1;
            }
        }
        // Voxels within 2 voxels of a point near the origin: about 4/3 π 2³ ≈ 33.
        assert!((25..=40).contains(&active), "{active}");
        // A point skipped when not finite; a tiny kernel still reaches the nearest voxel.
        let nan = ControlPoint {
            pos: Vec3::NAN,
            vel: Vec3::X,
            ramp: 1.0,
        };
        let f = splat_average(&[nan, p], t, 0.0, None, &mut TileRuns::new());
        assert!(f.weight.get(&f.topo, IVec3::ZERO) > 0.0);
        assert_eq!(f.topo.len(), 1);
    }

    /// The largest difference (m/s) between the per-voxel noise and the
    /// average of each point's own noise over the kernel, for a slab of
    /// points (ramp rising along x) with curl noise of `frequency`.
    fn noise_error(frequency: f32) -> f32 {
        let t = Transform::new(0.01, Vec3::ZERO);
        let noise = VoxelNoise {
            seed: 7,
            amplitude: 0.3,
            frequency,
            time: 0.4,
        };
        // 12 × 6 × 6 voxels, 20 points a voxel: the slab's faces give
        // voxels whose points all lie on one side.
        let points: Vec<ControlPoint> = (0..12 * 6 * 6 * 20u64)
            .map(|m| {
                let r = |k| crate::tools::noise::random01(3, 3 * m + k);
                let pos = Vec3::new(0.12 * r(0), 0.06 * r(1), 0.06 * r(2));
                let ramp = 0.5 + 4.0 * pos.x;
                ControlPoint {
                    pos,
                    vel: Vec3::X,
                    ramp,
                }
            })
            .collect();
        let h = 0.013;
        let f = splat_average(&points, t, h, Some(&noise), &mut TileRuns::new());
        let mut curl = CachedCurl::new(noise.seed);
        let mut worst = 0.0f32;
        for (s, &c) in f.topo.coords().iter().enumerate() {
            for o in f.topo.masks()[s].iter_on() {
                let x = t.index_to_world(tile_origin(c) + offset_to_local(o));
                let (mut w, mut v) = (0.0, Vec3::ZERO);
                for p in &points {
                    let d2 = (p.pos - x).length_squared() / (h * h);
                    if d2 < 1.0 {
                        let k = (1.0 - d2) * (1.0 - d2);
                        let n = curl.curl(p.pos, noise.time, frequency) * noise.amplitude;
                        w += k;
                        v += (p.vel + n * p.ramp) * k;
                    }
                }
                worst = worst.max((f.vel.tiles()[s][o] - v / w).length());
            }
        }
        worst
    }

    #[test]
    fn the_noise_per_voxel_is_the_average_of_the_points_noise() {
        // The difference is the noise's curvature over a kernel, so it grows
        // with the square of the frequency: 0.4 % of the 0.3 m/s amplitude
        // at 2 /m, 6.5 % at the shipped 8 /m (measured 1.2e-3 and 0.019).
        let (low, shipped) = (noise_error(2.0), noise_error(8.0));
        assert!(low < 1.5e-3, "{low}");
        assert!(shipped < 0.025, "{shipped}");
    }

    #[test]
    fn the_block_splat_is_the_box_splat_bit_for_bit() {
        // Points around a tile corner (so blocks straddle tiles), at kernel
        // radii up to one voxel, with and without the noise sums.
        let points: Vec<(Vec3, ControlPoint)> = (0..3000u64)
            .map(|m| {
                let r = |k| crate::tools::noise::random01(5, 4 * m + k);
                let q = Vec3::new(r(0), r(1), r(2)) * 4.0 + Vec3::splat(6.0);
                let vel = Vec3::new(r(3) - 0.5, 1.0, -r(0));
                (
                    q,
                    ControlPoint {
                        pos: q,
                        vel,
                        ramp: r(1),
                    },
                )
            })
            .collect();
        for h in [0.3, 0.5, 0.8661, 1.0] {
            for tile in [IVec3::ZERO, IVec3::X, IVec3::ONE] {
                let mut box_sums = ([Vec4::ZERO; TILE_VOXELS], [Vec4::ZERO; TILE_VOXELS]);
                let mut block_sums = box_sums;
                let pts = || points.iter().map(|(q, p)| (*q, p));
                splat_box::<true>(tile, h, pts(), &mut box_sums.0, &mut box_sums.1);
                splat_block::<true>(tile, h, pts(), &mut block_sums.0, &mut block_sums.1);
                let bits = |a: &[Vec4; TILE_VOXELS]| -> Vec<[u32; 4]> {
                    a.iter().map(|v| v.to_array().map(f32::to_bits)).collect()
                };
                assert_eq!(bits(&box_sums.0), bits(&block_sums.0), "h {h} tile {tile}");
                assert_eq!(bits(&box_sums.1), bits(&block_sums.1), "h {h} tile {tile}");
                assert!(box_sums.0.iter().any(|v| v.x > 0.0), "h {h} tile {tile}");
            }
        }
    }
}
