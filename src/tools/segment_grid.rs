//! Line segments binned into a uniform hash grid, so a query box finds the
//! few segments that can lie near it (the broad phase of a nearest-segment
//! search; Ericson, *Real-Time Collision Detection*, 2005, §7.1).
//!
//! Each segment is clipped to a bounding box (nothing outside it is ever
//! queried), cut into pieces no longer than a cell, and each piece is
//! entered in every cell its bounding box touches. A query returns, sorted
//! and without repeats, every segment with a point inside the query box:
//! the cell holding that point lists the piece containing it.
//!
//! ```
//! use firehair::tools::segment_grid::{Segment, SegmentGrid};
//! use glam::Vec3;
//! let segs = [
//!     Segment::new(Vec3::ZERO, Vec3::new(10.0, 0.0, 0.0)).unwrap(),
//!     Segment::new(Vec3::new(0.0, 50.0, 0.0), Vec3::new(0.0, 60.0, 0.0)).unwrap(),
//! ];
//! let grid = SegmentGrid::build(&segs, 4.0, (Vec3::splat(-100.0), Vec3::splat(100.0)));
//! let mut found = Vec::new();
//! grid.query(Vec3::new(3.0, -1.0, -1.0), Vec3::new(5.0, 1.0, 1.0), &mut found);
//! assert_eq!(found, vec![0]);
//! assert!((segs[0].distance_squared(Vec3::new(5.0, 3.0, 0.0)) - 9.0).abs() < 1e-6);
//! ```

use glam::{IVec3, Vec3};
use hashbrown::HashMap;

/// Pieces one segment is cut into at most (a segment longer than this many
/// cells gets longer pieces, so pathological input stays bounded).
const MAX_PIECES: usize = 1 << 16;

/// A segment `a → a + d` with its unit direction.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Segment {
    /// Start point.
    pub a: Vec3,
    /// End minus start.
    pub d: Vec3,
    /// 1 / |d|².
    pub inv_len2: f32,
    /// d / |d|.
    pub tangent: Vec3,
}

impl Segment {
    /// The segment from `a` to `b`; `None` when it has zero length or a
    /// non-finite coordinate.
    pub fn new(a: Vec3, b: Vec3) -> Option<Segment> {
        let d = b - a;
        let l2 = d.length_squared();
        if !(a.is_finite() && b.is_finite() && l2 > 0.0 && l2.is_finite()) {
            return None;
        }
        Some(Segment {
            a,
            d,
            inv_len2: 1.0 / l2,
            tangent: d / l2.sqrt(),
        })
    }

    /// Squared distance from `p` to the nearest point of the segment.
    #[inline(always)]
    pub fn distance_squared(&self, p: Vec3) -> f32 {
        let ap = p - self.a;
        let t = (ap.dot(self.d) * self.inv_len2).clamp(0.0, 1.0);
        (ap - self.d * t).length_squared()
    }

    /// The parameter interval (within 0..=1) of the part inside the box
    /// `lo..=hi` (Liang–Barsky slab clipping), if any.
    pub fn clip(&self, lo: Vec3, hi: Vec3) -> Option<(f32, f32)> {
        let (mut t0, mut t1) = (0.0f32, 1.0f32);
        for k in 0..3 {
            let (a, d) = (self.a[k], self.d[k]);
            if d == 0.0 {
                if a < lo[k] || a > hi[k] {
                    return None;
                }
                continue;
            }
            let (u, v) = ((lo[k] - a) / d, (hi[k] - a) / d);
            t0 = t0.max(u.min(v));
            t1 = t1.min(u.max(v));
        }
        (t0 <= t1).then_some((t0, t1))
    }
}

/// Segment indices per occupied cell.
#[derive(Debug, Default)]
pub struct SegmentGrid {
    cell: f32,
    cells: HashMap<IVec3, (u32, u32)>,
    items: Vec<u32>,
}

impl SegmentGrid {
    /// Bins `segments` in cells of edge `cell` (> 0), keeping only their
    /// parts inside `bounds` (min, max corner).
    pub fn build(segments: &[Segment], cell: f32, bounds: (Vec3, Vec3)) -> SegmentGrid {
        let cell = if cell > 0.0 && cell.is_finite() {
            cell
        } else {
            1.0
        };
        let to_cell = |p: Vec3| (p / cell).floor().as_ivec3();
        let mut pairs: Vec<(IVec3, u32)> = Vec::new();
        for (i, s) in segments.iter().enumerate() {
            let Some((t0, t1)) = s.clip(bounds.0, bounds.1) else {
                continue;
            };
            let length = s.d.length() * (t1 - t0);
            let pieces = ((length / cell).ceil() as usize).clamp(1, MAX_PIECES);
            for k in 0..pieces {
                let u0 = t0 + (t1 - t0) * k as f32 / pieces as f32;
                let u1 = t0 + (t1 - t0) * (k + 1) as f32 / pieces as f32;
                let (p0, p1) = (s.a + s.d * u0, s.a + s.d * u1);
                let (c0, c1) = (to_cell(p0.min(p1)), to_cell(p0.max(p1)));
                for x in c0.x..=c1.x {
                    for y in c0.y..=c1.y {
                        for z in c0.z..=c1.z {
                            pairs.push((IVec3::new(x, y, z), i as u32));
                        }
                    }
                }
            }
        }
        pairs.sort_unstable_by_key(|&(c, i)| (c.to_array(), i));
        pairs.dedup();
        let mut grid = SegmentGrid {
            cell,
            cells: HashMap::new(),
            items: Vec::with_capacity(pairs.len()),
        };
        let mut start = 0;
        for (n, &(c, i)) in pairs.iter().enumerate() {
            grid.items.push(i);
            if pairs.get(n + 1).map_or(true, |next| next.0 != c) {
                grid.cells.insert(c, (start, n as u32 + 1));
                start = n as u32 + 1;
            }
        }
        grid
    }

    /// Cell edge length.
    pub fn cell(&self) -> f32 {
        self.cell
    }

    /// No segment binned.
    pub fn is_empty(&self) -> bool {
        self.items.is_empty()
    }

    /// Writes into `out` (cleared first), ascending and without repeats, the
    /// segments with a binned point in the box `lo..=hi` (and perhaps a few
    /// more from the same cells).
    pub fn query(&self, lo: Vec3, hi: Vec3, out: &mut Vec<u32>) {
        out.clear();
        if self.items.is_empty() {
            return;
        }
        let c0 = (lo / self.cell).floor().as_ivec3();
        let c1 = (hi / self.cell).floor().as_ivec3();
        for x in c0.x..=c1.x {
            for y in c0.y..=c1.y {
                for z in c0.z..=c1.z {
                    if let Some(&(a, b)) = self.cells.get(&IVec3::new(x, y, z)) {
                        out.extend_from_slice(&self.items[a as usize..b as usize]);
                    }
                }
            }
        }
        out.sort_unstable();
        out.dedup();
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn degenerate_segments_are_refused() {
        assert!(Segment::new(Vec3::ONE, Vec3::ONE).is_none());
        assert!(Segment::new(Vec3::ZERO, Vec3::new(f32::NAN, 0.0, 0.0)).is_none());
        let s = Segment::new(Vec3::ZERO, Vec3::new(2.0, 0.0, 0.0)).unwrap();
        assert_eq!(s.tangent, Vec3::X);
        // Beyond either end the distance is to the end point.
        assert_eq!(s.distance_squared(Vec3::new(-3.0, 4.0, 0.0)), 25.0);
        assert_eq!(s.distance_squared(Vec3::new(5.0, 0.0, 4.0)), 25.0);
        assert_eq!(s.distance_squared(Vec3::new(1.0, 0.0, 4.0)), 16.0);
    }

    #[test]
    fn clipping_keeps_the_part_inside() {
        let s = Segment::new(Vec3::new(-10.0, 0.0, 0.0), Vec3::new(10.0, 0.0, 0.0)).unwrap();
        assert_eq!(
            s.clip(Vec3::splat(-5.0), Vec3::splat(5.0)),
            Some((0.25, 0.75))
        );
        assert_eq!(s.clip(Vec3::splat(11.0), Vec3::splat(12.0)), None);
        // Parallel to a slab and outside it.
        assert_eq!(s.clip(Vec3::new(-1.0, 1.0, -1.0), Vec3::splat(2.0)), None);
    }

    #[test]
    fn every_segment_with_a_point_in_the_box_is_found() {
        // A long diagonal segment spans many cells; a query anywhere along
        // it finds it, and a query off it finds nothing.
        let segs = [
            Segment::new(Vec3::ZERO, Vec3::splat(40.0)).unwrap(),
            Segment::new(Vec3::new(0.0, 40.0, 0.0), Vec3::new(1.0, 40.0, 0.0)).unwrap(),
        ];
        let grid = SegmentGrid::build(&segs, 3.0, (Vec3::splat(-1.0), Vec3::splat(41.0)));
        let mut out = Vec::new();
        for t in [0.5f32, 7.3, 19.9, 33.0, 39.5] {
            grid.query(Vec3::splat(t - 0.1), Vec3::splat(t + 0.1), &mut out);
            assert_eq!(out, vec![0], "at {t}");
        }
        grid.query(
            Vec3::new(30.0, 0.0, 0.0),
            Vec3::new(31.0, 1.0, 1.0),
            &mut out,
        );
        assert!(out.is_empty(), "{out:?}");
        grid.query(Vec3::splat(-1.0), Vec3::splat(41.0), &mut out);
        assert_eq!(out, vec![0, 1]);
        // Outside the bounds nothing is binned.
        let clipped = SegmentGrid::build(&segs, 3.0, (Vec3::splat(-1.0), Vec3::splat(10.0)));
        clipped.query(Vec3::splat(30.0), Vec3::splat(31.0), &mut out);
        assert!(out.is_empty());
    }
}
