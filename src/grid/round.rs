//! Floor and ceil of `f32`, the same bits as `f32::floor` and `f32::ceil`
//! without their library call.
//!
//! The lattice rounds every sample point to its cell: a point of the control
//! field's cloud to its kernel box, a noise sample to its lattice cell, a
//! segment's reach to its voxels. On x86-64's baseline (SSE2, which has no
//! `roundss`) `f32::floor` is a call into libm's `floorf`: about a tenth of
//! the control field's time went to those calls. These are a truncation and
//! a compare, inlined, so they also vectorise inside lane loops.
//!
//! They return exactly what the standard ones do for every input: the sign
//! of a zero result (`floor(-0.0) = -0.0`, `ceil(-0.5) = -0.0`), NaN and
//! infinities, and values of 2²³ and more, which are whole already.
//!
//! Where the result is wanted as an integer (a voxel index), [`floor_i32`]
//! and [`ceil_i32`] skip the float result: the same integers as
//! `floor(x) as i32`, in a truncation, a compare and a subtract.
//!
//! ```
//! use firehair::grid::round::{ceil, ceil_i32, floor, floor_i32};
//! assert_eq!(floor_i32(-0.5), -1);
//! assert_eq!(ceil_i32(-0.5), 0);
//! assert_eq!(floor(-0.5), -1.0);
//! assert_eq!(ceil(-0.5).to_bits(), (-0.0f32).to_bits());
//! assert_eq!(floor(2.75), 2.0);
//! ```

use glam::{IVec3, Vec3};

/// 2²³: from here on every `f32` is a whole number.
const WHOLE: f32 = 8_388_608.0;

/// `x.floor()`, bit for bit.
#[inline(always)]
pub fn floor(x: f32) -> f32 {
    if x.abs() < WHOLE {
        // |x| < 2²³: the truncation is exact and fits an i32.
        let t = (x as i32) as f32;
        let f = if t > x { t - 1.0 } else { t };
        // A non-zero floor has x's sign; a zero one is +0 for x ≥ +0 and
        // −0 for x = −0 only.
        f.copysign(x)
    } else {
        x
    }
}

/// `x.ceil()`, bit for bit.
#[inline(always)]
pub fn ceil(x: f32) -> f32 {
    if x.abs() < WHOLE {
        let t = (x as i32) as f32;
        let c = if t < x { t + 1.0 } else { t };
        // A zero ceil is −0 for x in (−1, −0], +0 for x = +0.
        c.copysign(x)
    } else {
        x
    }
}

/// `floor(x) as i32` (saturating, NaN to 0, as `as` does).
#[inline(always)]
pub fn floor_i32(x: f32) -> i32 {
    let t = x as i32;
    // Beyond ±2³¹ `t` saturates and stays there.
    t.saturating_sub(((t as f32) > x) as i32)
}

/// `ceil(x) as i32` (saturating, NaN to 0, as `as` does).
#[inline(always)]
pub fn ceil_i32(x: f32) -> i32 {
    let t = x as i32;
    t.saturating_add(((t as f32) < x) as i32)
}

/// [`floor_i32`] of each component.
#[inline(always)]
pub fn floor3_i32(v: Vec3) -> IVec3 {
    IVec3::new(floor_i32(v.x), floor_i32(v.y), floor_i32(v.z))
}

/// [`ceil_i32`] of each component.
#[inline(always)]
pub fn ceil3_i32(v: Vec3) -> IVec3 {
    IVec3::new(ceil_i32(v.x), ceil_i32(v.y), ceil_i32(v.z))
}

/// [`floor`] of each component.
#[inline(always)]
pub fn floor3(v: Vec3) -> Vec3 {
    Vec3::new(floor(v.x), floor(v.y), floor(v.z))
}

/// [`ceil`] of each component.
#[inline(always)]
pub fn ceil3(v: Vec3) -> Vec3 {
    Vec3::new(ceil(v.x), ceil(v.y), ceil(v.z))
}

#[cfg(test)]
mod tests {
    use super::*;

    fn cases() -> Vec<f32> {
        let mut xs = vec![
            0.0,
            -0.0,
            0.5,
            -0.5,
            1.0,
            -1.0,
            -1.0e-30,
            1.0e-30,
            f32::MIN_POSITIVE,
            -f32::MIN_POSITIVE,
            2.999_999_8,
            -2.999_999_8,
            8_388_607.5,
            -8_388_607.5,
            8_388_608.0,
            -8_388_609.0,
            2_147_483_648.0,
            -3.0e9,
            f32::MAX,
            f32::MIN,
            f32::INFINITY,
            f32::NEG_INFINITY,
        ];
        // A sweep through many magnitudes, fractions and signs.
        let mut h = 0x1234_5678u32;
        for _ in 0..200_000 {
            h ^= h << 13;
            h ^= h >> 17;
            h ^= h << 5;
            xs.push(f32::from_bits(h));
            let scale = [1.0, 100.0, 1.0e5, 1.0e7][(h % 4) as usize];
            xs.push(((h >> 8) as f32 / (1u32 << 24) as f32 - 0.5) * scale);
        }
        xs
    }

    #[test]
    fn floor_and_ceil_are_the_standard_ones_bit_for_bit() {
        for x in cases() {
            if x.is_nan() {
                assert!(floor(x).is_nan() && ceil(x).is_nan());
                assert_eq!((floor_i32(x), ceil_i32(x)), (0, 0));
                continue;
            }
            assert_eq!(floor(x).to_bits(), x.floor().to_bits(), "floor {x:e}");
            assert_eq!(ceil(x).to_bits(), x.ceil().to_bits(), "ceil {x:e}");
            assert_eq!(floor_i32(x), x.floor() as i32, "floor_i32 {x:e}");
            assert_eq!(ceil_i32(x), x.ceil() as i32, "ceil_i32 {x:e}");
        }
        let v = Vec3::new(-0.25, 3.5, -0.0);
        assert_eq!(floor3_i32(v), floor3(v).as_ivec3());
        assert_eq!(ceil3_i32(v), ceil3(v).as_ivec3());
        assert_eq!(
            floor3(v).to_array().map(f32::to_bits),
            v.floor().to_array().map(f32::to_bits)
        );
        assert_eq!(
            ceil3(v).to_array().map(f32::to_bits),
            v.ceil().to_array().map(f32::to_bits)
        );
    }
}
