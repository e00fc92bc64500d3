//! Procedural noise: 3-D gradient (Perlin) noise, fractal sums of it, and
//! curl noise (Bridson, Hourihan & Nordenstam 2007, "Curl-noise for
//! procedural fluid flow"), the turbulence the thesis adds to the control
//! field (§7.2) and the pyro solver adds as turbulence.
//!
//! Deterministic: the same seed gives the same field on every machine.
//!
//! ```
//! use firehair::tools::noise::{curl, perlin};
//! use glam::Vec3;
//! let p = Vec3::new(0.3, 1.7, -2.2);
//! assert_eq!(perlin(p, 7), perlin(p, 7));
//! assert!(perlin(p, 7).abs() <= 1.0);
//! assert!(curl(p, 0.0, 1.0, 7).is_finite());
//! ```

mod curl_lanes;

use glam::{IVec3, Vec3};

use crate::grid::round::floor3;
pub use curl_lanes::CachedCurl;

/// A 32-bit integer hash (lowbias32 by C. Wellons), for lattice gradients and seeded randoms.
#[inline]
pub fn hash32(mut x: u32) -> u32 {
    x ^= x >> 16;
    x = x.wrapping_mul(0x7feb_352d);
    x ^= x >> 15;
    x = x.wrapping_mul(0x846c_a68b);
    x ^= x >> 16;
    x
}

/// A deterministic uniform random number in [0, 1) from a seed and an index
/// (the thesis' `random(point number)`).
#[inline]
pub fn random01(seed: u64, index: u64) -> f32 {
    let h = hash32(
        hash32((seed as u32) ^ hash32((seed >> 32) as u32))
            ^ hash32(index as u32)
            ^ hash32((index >> 32) as u32).rotate_left(7),
    );
    (h >> 8) as f32 / (1u32 << 24) as f32
}

/// The 12 edge directions of a cube, Perlin's improved-noise gradients.
const GRADIENTS: [Vec3; 12] = [
    Vec3::new(1.0, 1.0, 0.0),
    Vec3::new(-1.0, 1.0, 0.0),
    Vec3::new(1.0, -1.0, 0.0),
    Vec3::new(-1.0, -1.0, 0.0),
    Vec3::new(1.0, 0.0, 1.0),
    Vec3::new(-1.0, 0.0, 1.0),
    Vec3::new(1.0, 0.0, -1.0),
    Vec3::new(-1.0, 0.0, -1.0),
    Vec3::new(0.0, 1.0, 1.0),
    Vec3::new(0.0, -1.0, 1.0),
    Vec3::new(0.0, 1.0, -1.0),
    Vec3::new(0.0, -1.0, -1.0),
];

#[inline]
fn fade(t: f32) -> f32 {
    t * t * t * (t * (t * 6.0 - 15.0) + 10.0)
}

/// d fade / dt = 30 t² (t − 1)².
#[inline]
fn fade_derivative(t: f32) -> f32 {
    30.0 * t * t * (t - 1.0) * (t - 1.0)
}

/// A value and its gradient, interpolated as one along `axis`: `a + (b −
/// a) t` and its derivative by the product rule, `dt` being ∂t/∂axis (t
/// depends on that coordinate only).
///
/// The other two gradient components get no `0·(b − a)` term: adding that
/// ±0 changes nothing, because no component here is ever −0 (corner
/// gradients are +0 or ±1, t ≥ 0, and a sum is −0 only when both terms
/// are), so skipping it gives the same bits for fewer operations.
#[inline]
fn lerp_with_gradient(a: (f32, Vec3), b: (f32, Vec3), t: f32, dt: f32, axis: usize) -> (f32, Vec3) {
    let mut g = a.1 + (b.1 - a.1) * t;
    g[axis] += dt * (b.0 - a.0);
    (a.0 + (b.0 - a.0) * t, g)
}

/// Gradient noise at `p`, in about [−1, 1], zero at lattice points.
#[inline]
pub fn perlin(p: Vec3, seed: u32) -> f32 {
    perlin_with_gradient(p, seed).0
}

/// [`perlin`] and its analytic gradient ∇n at `p` (the value is the same
/// bits as `perlin`'s). Each corner contributes `g·(f − d)`, whose gradient
/// is `g`; the trilinear blend by the quintic fade adds the fade's slope.
pub fn perlin_with_gradient(p: Vec3, seed: u32) -> (f32, Vec3) {
    let b = floor3(p);
    let cell = IVec3::new(b.x as i32, b.y as i32, b.z as i32);
    blend_with_gradient(p - b, &cell_gradients(cell, seed))
}

/// The gradients of the eight corners of lattice cell `c`, in (x, y, z)
/// bit order: corner hash hash32(hash32(hash32(hash32(seed) ^ x) ^ y) ^ z),
/// its x and y stages shared by the corners.
fn cell_gradients(c: IVec3, seed: u32) -> [Vec3; 8] {
    let hs = hash32(seed);
    let hx = [hash32(hs ^ c.x as u32), hash32(hs ^ (c.x + 1) as u32)];
    let hxy: [u32; 4] = std::array::from_fn(|n| hash32(hx[n >> 1] ^ (c.y + (n & 1) as i32) as u32));
    std::array::from_fn(|n| {
        let h = hash32(hxy[n >> 1] ^ (c.z + (n & 1) as i32) as u32);
        GRADIENTS[(h % 12) as usize]
    })
}

/// Noise value and gradient at offset `f` (each axis in [0, 1)) inside a
/// cell with corner gradients `g`.
#[inline]
fn blend_with_gradient(f: Vec3, g: &[Vec3; 8]) -> (f32, Vec3) {
    let u = Vec3::new(fade(f.x), fade(f.y), fade(f.z));
    let du = Vec3::new(
        fade_derivative(f.x),
        fade_derivative(f.y),
        fade_derivative(f.z),
    );
    let corner = |dx: usize, dy: usize, dz: usize| {
        let g = g[dx << 2 | dy << 1 | dz];
        (g.dot(f - Vec3::new(dx as f32, dy as f32, dz as f32)), g)
    };
    let x00 = lerp_with_gradient(corner(0, 0, 0), corner(1, 0, 0), u.x, du.x, 0);
    let x10 = lerp_with_gradient(corner(0, 1, 0), corner(1, 1, 0), u.x, du.x, 0);
    let x01 = lerp_with_gradient(corner(0, 0, 1), corner(1, 0, 1), u.x, du.x, 0);
    let x11 = lerp_with_gradient(corner(0, 1, 1), corner(1, 1, 1), u.x, du.x, 0);
    let y0 = lerp_with_gradient(x00, x10, u.y, du.y, 1);
    let y1 = lerp_with_gradient(x01, x11, u.y, du.y, 1);
    lerp_with_gradient(y0, y1, u.z, du.z, 2)
}

/// Fractal sum of `octaves` of noise, each at double frequency and half amplitude.
pub fn fbm(p: Vec3, seed: u32, octaves: u32) -> f32 {
    let (mut sum, mut amp, mut freq, mut norm) = (0.0, 1.0, 1.0, 0.0);
    for o in 0..octaves.max(1) {
        sum += amp * perlin(p * freq, seed.wrapping_add(o * 0x9e37));
        norm += amp;
        amp *= 0.5;
        freq *= 2.0;
    }
    sum / norm
}

/// The vector potential ψ is three decorrelated noises: the offset of each
/// component's sample point and the change to its seed.
const POTENTIALS: [(Vec3, u32); 3] = [
    (Vec3::ZERO, 0),
    (Vec3::new(31.4, 17.3, 5.9), 0x5bd1_e995),
    (Vec3::new(-12.7, 43.1, 27.3), 0x1b87_3593),
];

/// Position of potential component `k`'s sample for noise-space point `p`,
/// animated by `time` (the fourth dimension is folded in as a drift of the
/// sample point). The first component has no offset: adding a zero one
/// would turn −0.0 into +0.0.
#[inline]
fn potential_point(p: Vec3, time: f32, k: usize) -> Vec3 {
    let q = p + Vec3::new(0.0, time, 0.5 * time);
    if k == 0 {
        q
    } else {
        q + POTENTIALS[k].0
    }
}

/// Divergence-free curl noise ∇×ψ at world point `p` (frequency in 1/m),
/// from the potential's analytic gradients (three noise evaluations),
/// derivatives taken in noise space. Magnitude is about 1.
///
/// The readable form; [`CachedCurl`] is the same bits for a run of nearby
/// points, its three potentials side by side in lanes.
pub fn curl(p: Vec3, time: f32, frequency: f32, seed: u32) -> Vec3 {
    let p = p * frequency;
    let [gx, gy, gz]: [Vec3; 3] = std::array::from_fn(|k| {
        perlin_with_gradient(potential_point(p, time, k), seed ^ POTENTIALS[k].1).1
    });
    // (∂ψz/∂y − ∂ψy/∂z, ∂ψx/∂z − ∂ψz/∂x, ∂ψy/∂x − ∂ψx/∂y)
    Vec3::new(gz.y - gy.z, gx.z - gz.x, gy.x - gx.y)
}

/// Seed of strand `strand`'s random stream (for [`random01`]), shared by
/// the control-field scatter and the fuel cylinders.
pub fn strand_seed(seed: u64, strand: usize) -> u64 {
    seed ^ (strand as u64 + 1).wrapping_mul(0x9e37_79b9_7f4a_7c15)
}

/// A 64-bit scene seed folded to the 32 bits the noise takes.
pub fn noise_seed(seed: u64) -> u32 {
    hash32(seed as u32) ^ hash32((seed >> 32) as u32 ^ 0x68e3_1da4)
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn perlin_is_zero_on_lattice_and_bounded() {
        assert_eq!(perlin(Vec3::new(3.0, -2.0, 5.0), 1), 0.0);
        let mut max = 0.0f32;
        for i in 0..2000 {
            let p = Vec3::new(i as f32 * 0.137, i as f32 * 0.071, i as f32 * 0.029);
            max = max.max(perlin(p, 3).abs());
        }
        assert!(max <= 1.0 && max > 0.3, "{max}");
    }

    /// Central-difference gradient of `perlin` (step `e`).
    fn numeric_gradient(p: Vec3, seed: u32, e: f32) -> Vec3 {
        let d = |a: Vec3| (perlin(p + a * e, seed) - perlin(p - a * e, seed)) / (2.0 * e);
        Vec3::new(d(Vec3::X), d(Vec3::Y), d(Vec3::Z))
    }

    #[test]
    fn blend_is_the_same_bits_as_the_full_vector_lerp() {
        // The blend with every gradient component given its (zero-slope)
        // product-rule term, as a Vec3 lerp would.
        fn lerp(a: (f32, Vec3), b: (f32, Vec3), t: f32, dt: Vec3) -> (f32, Vec3) {
            let d = b.0 - a.0;
            (a.0 + d * t, a.1 + (b.1 - a.1) * t + dt * d)
        }
        for i in 0..20000u32 {
            let p = Vec3::new(
                (i as f32 * 0.0137).sin() * 7.0,
                i as f32 * 0.0011 - 5.0,
                (i % 97) as f32 * 0.25 - 12.0, // lands on lattice planes too
            );
            let b = p.floor();
            let g = cell_gradients(IVec3::new(b.x as i32, b.y as i32, b.z as i32), i % 5);
            let f = p - b;
            let u = Vec3::new(fade(f.x), fade(f.y), fade(f.z));
            let du = Vec3::new(
                fade_derivative(f.x),
                fade_derivative(f.y),
                fade_derivative(f.z),
            );
            let c = |n: usize| {
                let o = Vec3::new((n >> 2) as f32, (n >> 1 & 1) as f32, (n & 1) as f32);
                (g[n].dot(f - o), g[n])
            };
            let (ux, uy, uz) = (Vec3::X * du.x, Vec3::Y * du.y, Vec3::Z * du.z);
            let y0 = lerp(
                lerp(c(0), c(4), u.x, ux),
                lerp(c(2), c(6), u.x, ux),
                u.y,
                uy,
            );
            let y1 = lerp(
                lerp(c(1), c(5), u.x, ux),
                lerp(c(3), c(7), u.x, ux),
                u.y,
                uy,
            );
            let want = lerp(y0, y1, u.z, uz);
            let got = blend_with_gradient(f, &g);
            assert_eq!(got.0.to_bits(), want.0.to_bits(), "{p}");
            assert_eq!(
                got.1.to_array().map(f32::to_bits),
                want.1.to_array().map(f32::to_bits),
                "{p}"
            );
        }
    }

    #[test]
    fn analytic_gradient_matches_central_differences() {
        let mut worst = 0.0f32;
        for i in 0..500 {
            let p = Vec3::new(0.137 * i as f32 - 3.0, 0.071 * i as f32, -0.029 * i as f32);
            let (n, g) = perlin_with_gradient(p, 11);
            assert_eq!(n.to_bits(), perlin(p, 11).to_bits());
            worst = worst.max((g - numeric_gradient(p, 11, 1e-3)).length());
        }
        assert!(worst < 1e-3 * 4.0, "worst gradient error {worst}");
    }

    #[test]
    fn curl_noise_is_divergence_free() {
        // div(curl) by central differences of the analytic curl: O(h²)
        // truncation only, so it shrinks with h.
        let div = |p: Vec3, h: f32| {
            let c = |a: Vec3| curl(p + a * h, 0.3, 2.0, 5) - curl(p - a * h, 0.3, 2.0, 5);
            (c(Vec3::X).x + c(Vec3::Y).y + c(Vec3::Z).z) / (2.0 * h)
        };
        let mut worst = 0.0f32;
        for i in 0..50 {
            let p = Vec3::new(0.31 * i as f32, 0.17 * i as f32 - 1.0, 0.05 * i as f32);
            let mag = curl(p, 0.3, 2.0, 5).length().max(1.0);
            worst = worst.max(div(p, 2e-3).abs() / mag);
        }
        assert!(worst < 1e-2, "relative divergence {worst}");
    }

    #[test]
    fn random01_is_deterministic_uniform() {
        let n = 10000;
        let mean: f32 = (0..n).map(|i| random01(9, i)).sum::<f32>() / n as f32;
        assert!((mean - 0.5).abs() < 0.01, "{mean}");
        assert_eq!(random01(9, 5), random01(9, 5));
        assert_ne!(random01(9, 5), random01(10, 5));
    }
}
