//! The lane operations the advection kernels spend their time in, written
//! out in SIMD: on x86-64 a row of eight lanes is two SSE2 registers (SSE2 is
//! part of x86-64, so nothing is detected at run time); on other targets the
//! plain loops. Each is bit for bit its plain loop for every input, NaN and
//! −0 included (the tests below compare them), so results never depend on
//! the target or on which path ran.
//!
//! Why not leave it to the compiler: the plain loops vectorise or not
//! depending on what else lands in the same codegen unit. The same source of
//! the MacCormack correction compiled once with its trilinear sums in
//! packed instructions and once, after an unrelated change elsewhere in the
//! crate, in 118 scalar ones, and the real shot's advection ran 8.7 % slower.
//! Written here the vector form is what the source says.
//!
//! ```ignore
//! // (private module) acc += w·c per lane, each product rounded, then the sum:
//! let mut acc: Lanes = [1.0; LANES];
//! add_products(&mut acc, &[2.0; LANES], &[0.5; LANES]);
//! assert_eq!(acc, [2.0; LANES]);
//! ```

use super::lanes::{Lanes, LANES};

/// `acc[l] += w[l] · c[l]` (product rounded, then the sum: no fused
/// multiply-add, as in the scalar `dot`).
#[inline(always)]
pub(super) fn add_products(acc: &mut Lanes, w: &Lanes, c: &Lanes) {
    #[cfg(target_arch = "x86_64")]
    {
        use x86::*;
        for h in HALVES {
            // SAFETY (each block here): SSE and SSE2 are part of x86-64.
            let v = unsafe { _mm_add_ps(load(acc, h), _mm_mul_ps(load(w, h), load(c, h))) };
            store(acc, h, v);
        }
    }
    #[cfg(not(target_arch = "x86_64"))]
    plain::add_products(acc, w, c);
}

/// Running bounds of the lanes: `lo = if v < lo { v } else { lo }` and
/// `hi = if v > hi { v } else { hi }` (a NaN `v` leaves both alone).
#[inline(always)]
pub(super) fn widen(lo: &mut Lanes, hi: &mut Lanes, v: &Lanes) {
    #[cfg(target_arch = "x86_64")]
    {
        use x86::*;
        for h in HALVES {
            let x = load(v, h);
            // minps(a, b) is `a < b ? a : b`, maxps(a, b) `a > b ? a : b`.
            let (l, u) = unsafe { (_mm_min_ps(x, load(lo, h)), _mm_max_ps(x, load(hi, h))) };
            store(lo, h, l);
            store(hi, h, u);
        }
    }
    #[cfg(not(target_arch = "x86_64"))]
    plain::widen(lo, hi, v);
}

/// The limited MacCormack value of each lane: `corrected = hat + ½(here −
/// again)` kept in `lo..=hi`: clamped (below `lo` gives `lo`, else above
/// `hi` gives `hi`), or with `revert` replaced by `hat` when outside. A NaN
/// `corrected` stays NaN (every compare false), so the substep's check
/// catches it.
#[inline(always)]
pub(super) fn limit_lanes(
    hat: &Lanes,
    here: &Lanes,
    again: &Lanes,
    lo: &Lanes,
    hi: &Lanes,
    revert: bool,
) -> Lanes {
    #[cfg(target_arch = "x86_64")]
    {
        use x86::*;
        let mut out = [0.0; LANES];
        for h in HALVES {
            let (hat, lo, hi) = (load(hat, h), load(lo, h), load(hi, h));
            let r = unsafe {
                let d = _mm_sub_ps(load(here, h), load(again, h));
                let c = _mm_add_ps(hat, _mm_mul_ps(_mm_set1_ps(0.5), d));
                let below = _mm_cmplt_ps(c, lo);
                let above = _mm_cmpgt_ps(c, hi);
                if revert {
                    select(_mm_or_ps(below, above), hat, c)
                } else {
                    select(below, lo, select(above, hi, c))
                }
            };
            store(&mut out, h, r);
        }
        out
    }
    #[cfg(not(target_arch = "x86_64"))]
    plain::limit_lanes(hat, here, again, lo, hi, revert)
}

/// SSE2 on two halves of a row.
#[cfg(target_arch = "x86_64")]
mod x86 {
    use std::arch::x86_64::{__m128, _mm_and_ps, _mm_andnot_ps, _mm_loadu_ps, _mm_storeu_ps};
    pub(super) use std::arch::x86_64::{
        _mm_add_ps, _mm_cmpgt_ps, _mm_cmplt_ps, _mm_max_ps, _mm_min_ps, _mm_mul_ps, _mm_or_ps,
        _mm_set1_ps, _mm_sub_ps,
    };

    use super::{Lanes, LANES};

    /// The first lane of each half.
    pub(super) const HALVES: [usize; 2] = [0, LANES / 2];

    /// Lanes `h..h + 4` of `x`.
    #[inline(always)]
    pub(super) fn load(x: &Lanes, h: usize) -> __m128 {
        let q: &[f32; 4] = x[h..h + 4].try_into().expect("half");
        // SAFETY: `q` is four readable f32s; the load is unaligned.
        unsafe { _mm_loadu_ps(q.as_ptr()) }
    }

    /// Writes lanes `h..h + 4` of `x`.
    #[inline(always)]
    pub(super) fn store(x: &mut Lanes, h: usize, v: __m128) {
        let q: &mut [f32; 4] = (&mut x[h..h + 4]).try_into().expect("half");
        // SAFETY: `q` is four writable f32s; the store is unaligned.
        unsafe { _mm_storeu_ps(q.as_mut_ptr(), v) }
    }

    /// Per lane `m ? a : b` (`m` all ones or all zeros, from a compare).
    #[inline(always)]
    pub(super) fn select(m: __m128, a: __m128, b: __m128) -> __m128 {
        // SAFETY: SSE is part of x86-64.
        unsafe { _mm_or_ps(_mm_and_ps(m, a), _mm_andnot_ps(m, b)) }
    }
}

/// The plain loops: the reference the SIMD forms equal bit for bit, and the
/// code on targets without them.
#[cfg_attr(target_arch = "x86_64", allow(dead_code))]
mod plain {
    use super::{Lanes, LANES};

    #[inline(always)]
    pub(super) fn add_products(acc: &mut Lanes, w: &Lanes, c: &Lanes) {
        for l in 0..LANES {
            acc[l] += w[l] * c[l];
        }
    }

    #[inline(always)]
    pub(super) fn widen(lo: &mut Lanes, hi: &mut Lanes, v: &Lanes) {
        for l in 0..LANES {
            lo[l] = if v[l] < lo[l] { v[l] } else { lo[l] };
            hi[l] = if v[l] > hi[l] { v[l] } else { hi[l] };
        }
    }

    #[inline(always)]
    pub(super) fn limit_lanes(
        hat: &Lanes,
        here: &Lanes,
        again: &Lanes,
        lo: &Lanes,
        hi: &Lanes,
        revert: bool,
    ) -> Lanes {
        std::array::from_fn(|l| {
            let corrected = hat[l] + 0.5 * (here[l] - again[l]);
            let (lo, hi) = (lo[l], hi[l]);
            if revert {
                if corrected < lo || corrected > hi {
                    hat[l]
                } else {
                    corrected
                }
            } else if corrected < lo {
                lo
            } else if corrected > hi {
                hi
            } else {
                corrected
            }
        })
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    /// Values that trip up min/max and selects: signed zeros, NaNs of both
    /// signs, infinities, subnormals, ordinary numbers.
    const AWKWARD: [f32; 14] = [
        0.0,
        -0.0,
        f32::NAN,
        -f32::NAN,
        f32::INFINITY,
        f32::NEG_INFINITY,
        1e-40,
        -1e-40,
        1.0,
        -1.0,
        0.5,
        3.25,
        -7.5,
        1e30,
    ];

    /// Row `n` of a deterministic walk through [`AWKWARD`].
    fn row(n: usize, stride: usize) -> Lanes {
        std::array::from_fn(|l| AWKWARD[(n * stride + l * 5 + n / 3) % AWKWARD.len()])
    }

    fn bits(x: &Lanes) -> [u32; LANES] {
        x.map(f32::to_bits)
    }

    #[test]
    fn simd_equals_the_plain_loops_bit_for_bit() {
        for n in 0..400 {
            let (a, b, c, d, e) = (row(n, 1), row(n, 3), row(n, 7), row(n, 11), row(n, 13));

            let (mut fast, mut slow) = (a, a);
            add_products(&mut fast, &b, &c);
            plain::add_products(&mut slow, &b, &c);
            assert_eq!(bits(&fast), bits(&slow), "add_products {a:?} {b:?} {c:?}");

            let (mut lo, mut hi, mut plo, mut phi) = (a, b, a, b);
            widen(&mut lo, &mut hi, &c);
            plain::widen(&mut plo, &mut phi, &c);
            assert_eq!((bits(&lo), bits(&hi)), (bits(&plo), bits(&phi)), "widen");

            for revert in [false, true] {
                let fast = limit_lanes(&a, &b, &c, &d, &e, revert);
                let slow = plain::limit_lanes(&a, &b, &c, &d, &e, revert);
                assert_eq!(
                    bits(&fast),
                    bits(&slow),
                    "limit {revert} {a:?} {b:?} {c:?} {d:?} {e:?}"
                );
            }
        }
    }

    #[test]
    fn limit_lanes_clamps_or_reverts() {
        let (hat, here, again) = ([1.0; LANES], [3.0; LANES], [1.0; LANES]); // corrected 2
        let (lo, hi) = ([0.0; LANES], [1.5; LANES]);
        assert_eq!(
            limit_lanes(&hat, &here, &again, &lo, &hi, false),
            [1.5; LANES]
        );
        assert_eq!(
            limit_lanes(&hat, &here, &again, &lo, &hi, true),
            [1.0; LANES]
        );
        let wide = [4.0; LANES];
        assert_eq!(
            limit_lanes(&hat, &here, &again, &lo, &wide, false),
            [2.0; LANES]
        );
        // The module's example.
        let mut acc: Lanes = [1.0; LANES];
        add_products(&mut acc, &[2.0; LANES], &[0.5; LANES]);
        assert_eq!(acc, [2.0; LANES]);
    }
}
