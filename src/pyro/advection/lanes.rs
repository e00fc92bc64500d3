//! Rows as lanes: the eight voxels along z at one tile-local (x, y) are
//! contiguous in a tile and in a padded block, so the advection kernels work
//! on them as one `[f32; 8]`: the loops here the compiler vectorises, the
//! hot sums, bounds and limiter are written out in `simd`. The lane-wise
//! floor here is bit for bit the scalar one for every input.
//!
//! ```ignore
//! // (private module: the kernels' own building blocks)
//! let x: Lanes = [-0.5, 2.5, 0.0, -0.0, 7.9, -7.9, f32::NAN, 3e9];
//! assert_eq!(floor_lanes(&x), [-1, 2, 0, 0, 7, -8, 0, i32::MAX]);
//! ```

use glam::IVec3;

/// Lanes of a row: the eight voxels along z at one local (x, y).
pub(super) const LANES: usize = 8;
/// One value per voxel of a row.
pub(super) type Lanes = [f32; LANES];

/// ⌊x⌋ without a libm call: the scalar reference of [`floor_lanes`].
#[cfg(test)]
pub(super) fn floor_i(x: f32) -> i32 {
    let t = x as i32;
    // Wrapping: below −2³¹ the saturated −2³¹ steps to 2³¹−1, as release
    // builds always did (such a cell is outside every block anyway).
    t.wrapping_sub((x < t as f32) as i32)
}

/// 2³¹: lanes of at least this magnitude saturate.
const TWO_31: f32 = 2_147_483_648.0;

/// [`floor_i`] of each lane, in a form that vectorises (`x as i32`
/// saturates lane by lane in scalar code): lanes inside the i32 range
/// truncate plainly, the others take the saturated value (0 for NaN, all
/// its compares being false); the results are [`floor_i`]'s for every input.
#[inline(always)]
pub(super) fn floor_lanes(x: &Lanes) -> [i32; LANES] {
    let mut t = [0; LANES];
    for (t, &v) in t.iter_mut().zip(x) {
        let c = if v.abs() < TWO_31 { v } else { 0.0 };
        // SAFETY: `c` is finite with |c| < 2³¹, so it truncates to a
        // representable i32.
        let inner = unsafe { c.to_int_unchecked::<i32>() };
        let high = if v >= TWO_31 { i32::MAX } else { 0 };
        let low = if v <= -TWO_31 { i32::MIN } else { 0 };
        *t = inner | high | low;
    }
    let mut out = [0; LANES];
    for ((o, &t), &v) in out.iter_mut().zip(&t).zip(x) {
        *o = t.wrapping_sub((v < t as f32) as i32);
    }
    out
}

/// Lane-wise product `(x · y) · z`.
#[inline(always)]
pub(super) fn mul3(x: &Lanes, y: &Lanes, z: &Lanes) -> Lanes {
    let mut out = [0.0; LANES];
    for l in 0..LANES {
        out[l] = x[l] * y[l] * z[l];
    }
    out
}

/// The start value of `Iterator::sum` for `f32`, so lane sums are the
/// scalar `dot` of the row cells bit for bit (its sign matters when every
/// product is −0).
#[inline(always)]
pub(super) fn sum_start() -> f32 {
    std::iter::empty::<f32>().sum()
}

/// Tile-local positions of the row at local (x, y) per axis.
#[inline(always)]
pub(super) fn row_position(l: IVec3) -> [Lanes; 3] {
    [
        [l.x as f32; LANES],
        [l.y as f32; LANES],
        std::array::from_fn(|z| z as f32),
    ]
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn floor_lanes_equals_floor_i_everywhere() {
        let xs = [
            0.0,
            -0.0,
            -0.5,
            2.5,
            -7.0,
            1e-30,
            -1e-30,
            8388607.5,
            -8388609.0,
            2_147_483_520.0,
            2_147_483_648.0,
            -2_147_483_648.0,
            -2_147_483_904.0,
            3e9,
            -3e9,
            f32::MAX,
            f32::MIN,
            f32::INFINITY,
            f32::NEG_INFINITY,
            f32::NAN,
            -f32::NAN,
            -1.75,
            7.999_999_5,
            -2.000_000_2,
        ];
        for chunk in xs.chunks(LANES) {
            let mut x = [0.0; LANES];
            x[..chunk.len()].copy_from_slice(chunk);
            assert_eq!(floor_lanes(&x), x.map(floor_i), "{x:?}");
        }
        assert_eq!([floor_i(-0.5), floor_i(2.5), floor_i(f32::NAN)], [-1, 2, 0]);
    }

    #[test]
    fn row_position_and_products() {
        let p = row_position(IVec3::new(3, 5, 0));
        assert_eq!(p[0], [3.0; LANES]);
        assert_eq!(p[1], [5.0; LANES]);
        assert_eq!(p[2], [0.0, 1.0, 2.0, 3.0, 4.0, 5.0, 6.0, 7.0]);
        assert_eq!(mul3(&p[0], &p[1], &p[2])[7], 105.0);
        let minus_zero: f32 = [-0.0f32].iter().sum();
        assert_eq!((sum_start() + -0.0).to_bits(), minus_zero.to_bits());
        // The module's example.
        let x: Lanes = [-0.5, 2.5, 0.0, -0.0, 7.9, -7.9, f32::NAN, 3e9];
        assert_eq!(floor_lanes(&x), [-1, 2, 0, 0, 7, -8, 0, i32::MAX]);
    }
}
