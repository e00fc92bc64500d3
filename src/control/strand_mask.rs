//! The strand mask: how far each voxel lies outside the control tubes, as a
//! weight `m ∈ [0, 1]` that the pyro solver's strand confinement reads
//! (0 inside a tube, 1 away from every strand).
//!
//! A studio keeps guided fire on its guides with a mask field built from the
//! guide curves (Houdini: a *Gas Field Mask* from the curves' distance,
//! fed to the Pyro solver's cooling and dissipation fields). Here the curves
//! are the simulated strands and the distance is measured in units of the
//! control tube's own radius, so a tapered tube (thesis Fig 7.6, `tube_shape`)
//! gets a tapered mask:
//!
//! - `s(x) = min over segments  |x − c(x)| / r(u)`, with `c(x)` the nearest
//!   point of a strand segment, `u` its arc-length parameter (root 0, tip 1)
//!   and `r(u) = tube_thickness · tube_shape(u)`. Beyond the tip the nearest
//!   point is the tip itself, so the mask closes the tube with a round cap and
//!   fire leaving a tip is outside after `mask_outer − mask_inner` radii.
//! - `m(x) = smoothstep(mask_inner, mask_outer, s)`.
//!
//! The field lives on its own sparse topology, the tiles within
//! `mask_outer · r` of a segment; its background is 1 (far from every strand),
//! so a read anywhere else gives 1. Segments are binned by tile
//! ([`TileBins`]) and each tile is filled by one thread, so the result is
//! bit-identical for any thread count. A segment visits only the voxels of
//! the tile within its reach (`mask_outer` radii and a voxel), where its
//! scaled distance can be under `mask_outer`; everywhere else the mask is 1
//! whatever that distance is.
//!
//! ```
//! use firehair::control::strand_mask::strand_mask;
//! use firehair::control::ControlParameters;
//! use firehair::grid::Transform;
//! use firehair::tools::tile_bins::TileBins;
//! use glam::{IVec3, Vec3};
//! let p = ControlParameters { tube_shape: firehair::params::ramp::Ramp::constant(1.0), ..Default::default() };
//! let strands = vec![vec![Vec3::ZERO, Vec3::Y * 0.3]];
//! let (topo, m) = strand_mask(&strands, &p, Transform::new(0.01, Vec3::ZERO), &mut TileBins::new());
//! assert_eq!(m.get(&topo, IVec3::new(0, 15, 0)), 0.0); // on the strand
//! assert_eq!(m.get(&topo, IVec3::new(40, 15, 0)), 1.0); // 0.4 m away
//! ```

use glam::{IVec3, Vec2, Vec3, Vec4};
use rayon::prelude::*;

use super::ControlParameters;
use crate::grid::round::{ceil3, floor3};
use crate::grid::{tile_origin, Field, Mask, Topology, Transform, TILE_DIM, TILE_VOXELS};
use crate::tools::activate::capsule_tiles;
use crate::tools::tile_bins::TileBins;

/// One strand segment with the tube radius at its ends.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct TubeSegment {
    /// Root-side end (m).
    pub a: Vec3,
    /// Tip-side end (m).
    pub b: Vec3,
    /// Tube radius at `a` (m).
    pub ra: f32,
    /// Tube radius at `b` (m).
    pub rb: f32,
}

impl TubeSegment {
    /// How far from the segment its scaled distance can be under `outer`
    /// tube radii, with `pad` to spare (m): where it is binned and which
    /// voxels it visits.
    #[inline]
    pub fn reach(&self, outer: f32, pad: f32) -> f32 {
        outer * self.ra.max(self.rb) + pad
    }

    /// Distance from `p` to the segment in units of the tube radius at the
    /// nearest point.
    #[inline]
    pub fn scaled_distance(&self, p: Vec3) -> f32 {
        let ab = self.b - self.a;
        let t = ((p - self.a).dot(ab) / ab.length_squared().max(1e-20)).clamp(0.0, 1.0);
        let r = self.ra + (self.rb - self.ra) * t;
        p.distance(self.a + ab * t) / r.max(1e-9)
    }

    /// [`Self::scaled_distance`] of the eight points `(x, y, z[k])` (the
    /// voxels of a tile row along z, as two lanes of four), the same bits
    /// lane by lane: each lane does the scalar operations in their order.
    #[inline]
    pub fn scaled_distance_row(&self, xy: Vec2, z: &[Vec4; 2]) -> [Vec4; 2] {
        let ab = self.b - self.a;
        let len2 = ab.length_squared().max(1e-20);
        let (ex, ey) = (xy.x - self.a.x, xy.y - self.a.y);
        // (p − a)·ab in glam's order, (x·x′ + y·y′) + z·z′.
        let xy_dot = ex * ab.x + ey * ab.y;
        z.map(|z| {
            let q = (Vec4::splat(xy_dot) + (z - self.a.z) * ab.z) / len2;
            // f32::clamp(0, 1), −0 kept as it is.
            let t = Vec4::select(q.cmplt(Vec4::ZERO), Vec4::ZERO, q);
            let t = Vec4::select(t.cmpgt(Vec4::ONE), Vec4::ONE, t);
            let r = self.ra + (self.rb - self.ra) * t;
            let (cx, cy, cz) = (
                self.a.x + ab.x * t,
                self.a.y + ab.y * t,
                self.a.z + ab.z * t,
            );
            let (dx, dy, dz) = (xy.x - cx, xy.y - cy, z - cz);
            (dx * dx + dy * dy + dz * dz).sqrt() / r.max(Vec4::splat(1e-9))
        })
    }
}

/// Smoothstep from 0 at `e0` to 1 at `e1` (a step at `e0` when `e1 ≤ e0`).
#[inline]
pub fn smoothstep(e0: f32, e1: f32, x: f32) -> f32 {
    if e1 <= e0 {
        return if x < e0 { 0.0 } else { 1.0 };
    }
    let t = ((x - e0) / (e1 - e0)).clamp(0.0, 1.0);
    t * t * (3.0 - 2.0 * t)
}

/// The tube segments of polylines (root first), radii from the control
/// parameters by arc length. Degenerate strands give none.
pub fn tube_segments<S: AsRef<[Vec3]>>(strands: &[S], p: &ControlParameters) -> Vec<TubeSegment> {
    let mut out = Vec::new();
    for s in strands {
        let s = s.as_ref();
        if s.len() < 2 || s.iter().any(|q| !q.is_finite()) {
            continue;
        }
        let total: f32 = s.windows(2).map(|w| w[0].distance(w[1])).sum();
        if total <= 0.0 {
            continue;
        }
        let radius = |u: f32| (p.tube_thickness * p.tube_shape.eval(u)).max(0.0);
        let mut arc = 0.0;
        for w in s.windows(2) {
            let len = w[0].distance(w[1]);
            let (u0, u1) = (arc / total, (arc + len) / total);
            arc += len;
            if len <= 0.0 {
                continue;
            }
            out.push(TubeSegment {
                a: w[0],
                b: w[1],
                ra: radius(u0),
                rb: radius(u1),
            });
        }
    }
    out
}

/// The strand mask of `strands` (polylines, root first) on the lattice of
/// `transform`: its topology (tiles within `mask_outer` tube radii of a
/// segment, voxels with `m < 1` active) and the field (background 1).
pub fn strand_mask<S: AsRef<[Vec3]>>(
    strands: &[S],
    p: &ControlParameters,
    transform: Transform,
    bins: &mut TileBins,
) -> (Topology, Field<f32>) {
    let segments = tube_segments(strands, p);
    let (inner, outer) = (p.mask_inner, p.mask_outer.max(p.mask_inner));
    let mut topo = Topology::new(transform);
    let dx = transform.voxel_size;
    if segments.is_empty() || !(dx > 0.0 && dx.is_finite()) {
        return (topo.clone(), Field::new(&topo, 1.0));
    }
    bins.build(segments.len(), |i, out| {
        let s = &segments[i];
        let reach = s.reach(outer, dx);
        out.extend(capsule_tiles(&topo, s.a, s.b, reach));
    });
    let tiles: Vec<(IVec3, Mask, Box<[f32; TILE_VOXELS]>)> = (0..bins.len())
        .into_par_iter()
        .filter_map(|b| {
            if crate::signals::stop_requested() {
                return None; // given up: the caller discards the mask
            }
            let tile = bins.tiles()[b];
            let origin = tile_origin(tile);
            // Each segment visits only the voxels of its reach box: beyond it
            // its scaled distance is over `outer`, where the mask is 1 anyway.
            let mut nearest = [f32::INFINITY; TILE_VOXELS];
            // World coordinates of the tile's voxel planes: voxel
            // (k, k, k) of the tile's centre, axis by axis.
            let planes: [Vec3; 8] =
                std::array::from_fn(|k| transform.index_to_world(origin + IVec3::splat(k as i32)));
            let (xs, ys, z) = (
                planes.map(|p| p.x),
                planes.map(|p| p.y),
                planes.map(|p| p.z),
            );
            let zs = [Vec4::from_slice(&z[..4]), Vec4::from_slice(&z[4..])];
            for &i in bins.items(b) {
                let seg = &segments[i as usize];
                let reach = seg.reach(outer, dx);
                let lo = transform.world_to_index(seg.a.min(seg.b) - Vec3::splat(reach));
                let hi = transform.world_to_index(seg.a.max(seg.b) + Vec3::splat(reach));
                let lo = (floor3(lo).as_ivec3() - origin).max(IVec3::ZERO);
                let hi = (ceil3(hi).as_ivec3() - origin).min(IVec3::splat(TILE_DIM - 1));
                // Whole rows along z, eight voxels in two lanes of four: a
                // voxel of the row outside the box gets the segment's true
                // distance, over `outer` there, so its mask is 1 either way.
                for x in lo.x..=hi.x {
                    for y in lo.y..=hi.y {
                        let n = ((x << 6) | (y << 3)) as usize;
                        let row =
                            seg.scaled_distance_row(Vec2::new(xs[x as usize], ys[y as usize]), &zs);
                        for (h, d) in row.iter().enumerate() {
                            let m = &mut nearest[n + 4 * h..n + 4 * h + 4];
                            let m4 = Vec4::from_slice(m).min(*d);
                            m4.write_to_slice(m);
                        }
                    }
                }
            }
            let mut values = Box::new([1.0f32; TILE_VOXELS]);
            let mut mask = Mask::EMPTY;
            for (n, (v, s)) in values.iter_mut().zip(&nearest).enumerate() {
                *v = smoothstep(inner, outer, *s);
                if *v < 1.0 {
                    mask.set(n, true);
                }
            }
            (mask.count() > 0).then_some((tile, mask, values))
        })
        .collect();
    topo.insert_tiles_masked(tiles.iter().map(|(t, m, _)| (*t, *m)));
    let mut field = Field::new(&topo, 1.0f32);
    for (t, _, values) in &tiles {
        let s = topo.slot(*t).expect("tile was just inserted");
        field.tiles_mut()[s] = **values;
    }
    (topo, field)
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::params::ramp::Ramp;

    fn params() -> ControlParameters {
        ControlParameters {
            tube_thickness: 0.02,
            tube_shape: Ramp::constant(1.0),
            mask_inner: 1.0,
            mask_outer: 2.0,
            ..Default::default()
        }
    }

    #[test]
    fn the_mask_is_zero_in_the_tube_and_one_beyond_the_outer_radius() {
        let t = Transform::new(0.005, Vec3::ZERO);
        let strands = vec![vec![Vec3::ZERO, Vec3::Y * 0.2]];
        let (topo, m) = strand_mask(&strands, &params(), t, &mut TileBins::new());
        // Radial distance in voxels of 5 mm: tube radius 4 voxels, outer 8.
        for (x, want) in [(0, 0.0), (3, 0.0), (4, 0.0), (6, 0.5), (8, 1.0), (30, 1.0)] {
            let got = m.get(&topo, IVec3::new(x, 20, 0));
            assert!((got - want).abs() < 1e-5, "x = {x}: {got} vs {want}");
        }
        // Beyond the tip (y = 0.2 m = 40 voxels) the cap closes the tube.
        assert_eq!(m.get(&topo, IVec3::new(0, 44, 0)), 0.0);
        assert!((m.get(&topo, IVec3::new(0, 46, 0)) - 0.5).abs() < 1e-5);
        assert_eq!(m.get(&topo, IVec3::new(0, 48, 0)), 1.0);
    }

    #[test]
    fn row_distances_are_the_scalar_ones_bit_for_bit() {
        let mut h = 0x2545_f491u32;
        let mut r = || {
            h ^= h << 13;
            h ^= h >> 17;
            h ^= h << 5;
            (h >> 8) as f32 / (1u32 << 24) as f32 - 0.5
        };
        for i in 0..2000 {
            let a = Vec3::new(r(), r(), r());
            // Some segments of zero length, some along z, the rest anywhere.
            let b = match i % 4 {
                0 => a,
                1 => a + Vec3::Z * r(),
                _ => a + Vec3::new(r(), r(), r()) * 0.1,
            };
            let seg = TubeSegment {
                a,
                b,
                ra: 0.02 + 0.01 * r(),
                rb: if i % 3 == 0 { 0.0 } else { 0.015 },
            };
            let (x, y) = (r() * 0.2, r() * 0.2);
            let z: [f32; 8] = std::array::from_fn(|k| a.z + (k as f32 - 3.5) * 0.013 * r());
            let row = seg.scaled_distance_row(
                Vec2::new(x, y),
                &[Vec4::from_slice(&z[..4]), Vec4::from_slice(&z[4..])],
            );
            for k in 0..8 {
                let want = seg.scaled_distance(Vec3::new(x, y, z[k]));
                assert_eq!(
                    row[k / 4][k % 4].to_bits(),
                    want.to_bits(),
                    "{seg:?} lane {k}"
                );
            }
        }
    }

    #[test]
    fn a_tapered_tube_gives_a_tapered_mask() {
        let p = ControlParameters {
            tube_shape: Ramp::new(
                crate::params::ramp::Interpolation::Linear,
                vec![(0.0, 1.0), (1.0, 0.5)],
            ),
            ..params()
        };
        let seg = tube_segments(&[vec![Vec3::ZERO, Vec3::X]], &p)[0];
        assert!((seg.scaled_distance(Vec3::new(0.0, 0.02, 0.0)) - 1.0).abs() < 1e-5);
        assert!((seg.scaled_distance(Vec3::new(1.0, 0.02, 0.0)) - 2.0).abs() < 1e-5);
    }

    #[test]
    fn reach_boxes_give_the_mask_of_every_segment_at_every_voxel() {
        // Curly, crossing, tapered strands on a coarse lattice, so segments
        // share tiles and reach boxes cut tiles at every side.
        let p = ControlParameters {
            tube_shape: Ramp::new(
                crate::params::ramp::Interpolation::Linear,
                vec![(0.0, 1.0), (1.0, 0.4)],
            ),
            ..params()
        };
        let strands: Vec<Vec<Vec3>> = (0..12)
            .map(|i| {
                (0..16)
                    .map(|k| {
                        let a = 0.7 * k as f32 + i as f32;
                        Vec3::new(
                            0.02 * i as f32 + 0.03 * a.cos(),
                            -0.02 * k as f32,
                            0.03 * a.sin(),
                        )
                    })
                    .collect()
            })
            .collect();
        let t = Transform::new(0.007, Vec3::new(0.001, -0.002, 0.003));
        let (topo, m) = strand_mask(&strands, &p, t, &mut TileBins::new());
        let segments = tube_segments(&strands, &p);
        // Every voxel of a box around the strands and their reach, inside
        // the mask's tiles or not (a read off them gives the background 1).
        let pts = strands.iter().flatten();
        let lo = pts.clone().fold(Vec3::INFINITY, |a, &b| a.min(b)) - Vec3::splat(0.05);
        let hi = pts.fold(Vec3::NEG_INFINITY, |a, &b| a.max(b)) + Vec3::splat(0.05);
        let (lo, hi) = (t.world_to_voxel(lo), t.world_to_voxel(hi));
        let mut inside = 0;
        for x in lo.x..=hi.x {
            for y in lo.y..=hi.y {
                for z in lo.z..=hi.z {
                    let ijk = IVec3::new(x, y, z);
                    let w = t.index_to_world(ijk);
                    let s = segments
                        .iter()
                        .map(|g| g.scaled_distance(w))
                        .fold(f32::INFINITY, f32::min);
                    let want = smoothstep(p.mask_inner, p.mask_outer, s);
                    assert_eq!(m.get(&topo, ijk).to_bits(), want.to_bits(), "{ijk}");
                    inside += usize::from(want < 1.0);
                }
            }
        }
        assert!(inside > 1000, "{inside} voxels under the mask");
        assert_eq!(topo.active_voxels(), inside as u64);
    }

    #[test]
    fn the_same_mask_on_any_thread_count() {
        let strands: Vec<Vec<Vec3>> = (0..8)
            .map(|i| {
                (0..10)
                    .map(|k| Vec3::new(i as f32 * 0.03, k as f32 * 0.02, (k as f32).sin() * 0.01))
                    .collect()
            })
            .collect();
        let t = Transform::new(0.01, Vec3::ZERO);
        let run = |n| {
            let pool = rayon::ThreadPoolBuilder::new()
                .num_threads(n)
                .build()
                .unwrap();
            pool.install(|| strand_mask(&strands, &params(), t, &mut TileBins::new()))
        };
        let ((t1, m1), (t2, m2)) = (run(1), run(2));
        assert_eq!(t1.coords(), t2.coords());
        assert_eq!(m1.tiles(), m2.tiles());
    }
}
