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

use glam::Vec3;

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

#[inline]
fn lattice_hash(x: i32, y: i32, z: i32, seed: u32) -> u32 {
    hash32(hash32(hash32(hash32(seed) ^ x as u32) ^ y as u32) ^ z as u32)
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

/// Gradient noise at `p`, in about [−1, 1], zero at lattice points.
pub fn perlin(p: Vec3, seed: u32) -> f32 {
    let b = p.floor();
    let f = p - b;
    let (ix, iy, iz) = (b.x as i32, b.y as i32, b.z as i32);
    let u = Vec3::new(fade(f.x), fade(f.y), fade(f.z));
    let corner = |dx: i32, dy: i32, dz: i32| {
        let g = GRADIENTS[(lattice_hash(ix + dx, iy + dy, iz + dz, seed) % 12) as usize];
        g.dot(f - Vec3::new(dx as f32, dy as f32, dz as f32))
    };
    let lerp = |a: f32, b: f32, t: f32| a + (b - a) * t;
    let x00 = lerp(corner(0, 0, 0), corner(1, 0, 0), u.x);
    let x10 = lerp(corner(0, 1, 0), corner(1, 1, 0), u.x);
    let x01 = lerp(corner(0, 0, 1), corner(1, 0, 1), u.x);
    let x11 = lerp(corner(0, 1, 1), corner(1, 1, 1), u.x);
    lerp(lerp(x00, x10, u.y), lerp(x01, x11, u.y), u.z)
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

/// A vector potential of three decorrelated noises, animated by `time`
/// (the fourth dimension is folded in as a drift of the sample point).
fn potential(p: Vec3, time: f32, seed: u32) -> Vec3 {
    let drift = Vec3::new(0.0, time, 0.5 * time);
    Vec3::new(
        perlin(p + drift, seed),
        perlin(p + drift + Vec3::new(31.4, 17.3, 5.9), seed ^ 0x5bd1_e995),
        perlin(p + drift + Vec3::new(-12.7, 43.1, 27.3), seed ^ 0x1b87_3593),
    )
}

/// Divergence-free curl noise ∇×ψ at world point `p` (frequency in 1/m),
/// by central differences of the potential. Magnitude is about 1.
pub fn curl(p: Vec3, time: f32, frequency: f32, seed: u32) -> Vec3 {
    let q = p * frequency;
    let e = 1e-3;
    let d = |axis: Vec3| {
        (potential(q + axis * e, time, seed) - potential(q - axis * e, time, seed)) / (2.0 * e)
    };
    let (dx, dy, dz) = (d(Vec3::X), d(Vec3::Y), d(Vec3::Z));
    // (∂ψz/∂y − ∂ψy/∂z, ∂ψx/∂z − ∂ψz/∂x, ∂ψy/∂x − ∂ψx/∂y)
    Vec3::new(dy.z - dz.y, dz.x - dx.z, dx.y - dy.x)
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

    #[test]
    fn curl_noise_is_divergence_free() {
        let h = 1e-2;
        for i in 0..20 {
            let p = Vec3::new(0.31 * i as f32, 0.17 * i as f32 - 1.0, 0.05 * i as f32);
            let div = (curl(p + Vec3::X * h, 0.3, 2.0, 5).x - curl(p - Vec3::X * h, 0.3, 2.0, 5).x
                + curl(p + Vec3::Y * h, 0.3, 2.0, 5).y
                - curl(p - Vec3::Y * h, 0.3, 2.0, 5).y
                + curl(p + Vec3::Z * h, 0.3, 2.0, 5).z
                - curl(p - Vec3::Z * h, 0.3, 2.0, 5).z)
                / (2.0 * h);
            let mag = curl(p, 0.3, 2.0, 5).length();
            assert!(div.abs() < 0.05 * mag.max(1.0) * 2.0, "div {div} at {p}");
        }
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
