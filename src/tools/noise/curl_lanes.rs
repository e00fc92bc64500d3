//! Curl noise for a run of nearby points with its three potentials side by
//! side: lane k of every `Vec4` is potential component ψₖ (lane 3 idles).
//!
//! Why in lanes (glam's `Vec4`, four `f32` in one SSE register on x86-64):
//! the control field evaluates the curl at every point of its cloud (about
//! 1,500 points a strand, three gradient noises each), the pyro turbulence
//! at every voxel, the procedural look at every sample. One potential is
//! about 200 dependent scalar operations; the three are the same operations
//! on different numbers, so they run as packed instructions, three
//! potentials for the price of one (left to itself the compiler kept plain
//! `[f32; 4]` lane loops scalar). Each lane performs exactly the scalar
//! operations of [`super::perlin_with_gradient`], in its order and without
//! fused multiply-adds, so the result is the same bits as [`super::curl`]
//! (tested below on walks that stay in a cell, cross cells and jump).
//!
//! Each potential keeps the corner gradients of the last lattice cell it
//! was asked about, stored lane-wise: consecutive points mostly fall in the
//! same cells and skip the hashing.
//!
//! ```
//! use firehair::tools::noise::{curl, CachedCurl};
//! use glam::Vec3;
//! let mut c = CachedCurl::new(7);
//! let p = Vec3::new(0.3, 1.7, -2.2);
//! assert_eq!(c.curl(p, 0.5, 2.0), curl(p, 0.5, 2.0, 7));
//! ```

use glam::{IVec3, Vec3, Vec4};

use super::{cell_gradients, potential_point, POTENTIALS};
use crate::grid::round::floor3;

/// A value and its gradient, one potential per lane.
#[derive(Clone, Copy)]
struct Sample {
    value: Vec4,
    gradient: [Vec4; 3],
}

/// [`curl`](super::curl) for a run of nearby points: each potential
/// component keeps its last noise cell. The same bits as `curl`.
#[derive(Debug, Clone)]
pub struct CachedCurl {
    seeds: [u32; 3],
    cells: [Option<IVec3>; 3],
    /// Corner gradients of each potential's cell: `[corner][axis]`, lane k
    /// for potential k.
    gradients: [[Vec4; 3]; 8],
}

impl CachedCurl {
    /// Curl noise of `seed`.
    pub fn new(seed: u32) -> Self {
        Self {
            seeds: std::array::from_fn(|k| seed ^ POTENTIALS[k].1),
            cells: [None; 3],
            gradients: [[Vec4::ZERO; 3]; 8],
        }
    }

    /// [`curl`](super::curl) at `p` (this noise's seed).
    #[inline]
    pub fn curl(&mut self, p: Vec3, time: f32, frequency: f32) -> Vec3 {
        let p = p * frequency;
        // Each potential's offset in its cell, lane-wise.
        let mut f = [[0.0f32; 4]; 3];
        for k in 0..3 {
            let q = potential_point(p, time, k);
            let b = floor3(q);
            let cell = IVec3::new(b.x as i32, b.y as i32, b.z as i32);
            if self.cells[k] != Some(cell) {
                let g = cell_gradients(cell, self.seeds[k]);
                for (corner, g) in self.gradients.iter_mut().zip(g) {
                    corner[0][k] = g.x;
                    corner[1][k] = g.y;
                    corner[2][k] = g.z;
                }
                self.cells[k] = Some(cell);
            }
            let d = q - b;
            (f[0][k], f[1][k], f[2][k]) = (d.x, d.y, d.z);
        }
        let g = blend(&f.map(Vec4::from_array), &self.gradients).gradient;
        // ψₖ's gradient is (g[0][k], g[1][k], g[2][k]):
        // (∂ψz/∂y − ∂ψy/∂z, ∂ψx/∂z − ∂ψz/∂x, ∂ψy/∂x − ∂ψx/∂y)
        Vec3::new(g[1].z - g[2].y, g[2].x - g[0].z, g[0].y - g[1].x)
    }
}

/// The scalar noise's `fade`, lane-wise: t³ (t (6t − 15) + 10).
#[inline(always)]
fn fade(t: Vec4) -> Vec4 {
    t * t * t * (t * (t * 6.0 - 15.0) + 10.0)
}

/// The scalar noise's `fade_derivative`, lane-wise: 30 t² (t − 1)².
#[inline(always)]
fn fade_derivative(t: Vec4) -> Vec4 {
    30.0 * t * t * (t - 1.0) * (t - 1.0)
}

/// The scalar noise's `lerp_with_gradient`, lane-wise: `a + (b − a) t`
/// for the value and each gradient component, plus the fade's slope
/// `dt · (b − a)` on `axis`.
#[inline(always)]
fn lerp(a: &Sample, b: &Sample, t: Vec4, dt: Vec4, axis: usize) -> Sample {
    let mut gradient = [0, 1, 2].map(|c| a.gradient[c] + (b.gradient[c] - a.gradient[c]) * t);
    gradient[axis] += dt * (b.value - a.value);
    Sample {
        value: a.value + (b.value - a.value) * t,
        gradient,
    }
}

/// The scalar noise's `blend_with_gradient`, lane-wise: offsets `f`
/// (`[axis]`) in cells with corner gradients `g`.
#[inline(always)]
fn blend(f: &[Vec4; 3], g: &[[Vec4; 3]; 8]) -> Sample {
    let u = f.map(fade);
    let du = f.map(fade_derivative);
    let corner = |dx: usize, dy: usize, dz: usize| {
        let g = &g[dx << 2 | dy << 1 | dz];
        let o = [dx as f32, dy as f32, dz as f32];
        // g · (f − o), in glam's order: (x·x′ + y·y′) + z·z′.
        let value = g[0] * (f[0] - o[0]) + g[1] * (f[1] - o[1]) + g[2] * (f[2] - o[2]);
        Sample {
            value,
            gradient: *g,
        }
    };
    let x00 = lerp(&corner(0, 0, 0), &corner(1, 0, 0), u[0], du[0], 0);
    let x10 = lerp(&corner(0, 1, 0), &corner(1, 1, 0), u[0], du[0], 0);
    let x01 = lerp(&corner(0, 0, 1), &corner(1, 0, 1), u[0], du[0], 0);
    let x11 = lerp(&corner(0, 1, 1), &corner(1, 1, 1), u[0], du[0], 0);
    let y0 = lerp(&x00, &x10, u[1], du[1], 1);
    let y1 = lerp(&x01, &x11, u[1], du[1], 1);
    lerp(&y0, &y1, u[2], du[2], 2)
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::tools::noise::curl;

    #[test]
    fn lanes_are_the_same_bits_as_the_scalar_curl() {
        for seed in [0xdead_beef, 0, 7] {
            let mut cached = CachedCurl::new(seed);
            // A walk that stays in cells, crosses them, goes back and jumps,
            // with negative coordinates and points on lattice planes.
            for i in 0..6000 {
                let t = i as f32;
                let p = Vec3::new(
                    (t * 0.013).sin() * 3.0,
                    t * 0.0021 - 2.0,
                    if i % 7 == 0 {
                        -0.0
                    } else {
                        (t * 0.7).cos() * 0.01
                    },
                ) + Vec3::splat(if i % 500 == 0 { 40.0 } else { 0.0 });
                let (time, freq) = if i % 3 == 0 {
                    (0.0, 1.0)
                } else {
                    (0.01 * t, 8.0)
                };
                let a = curl(p, time, freq, seed);
                let b = cached.curl(p, time, freq);
                assert_eq!(
                    a.to_array().map(f32::to_bits),
                    b.to_array().map(f32::to_bits),
                    "{p} seed {seed}"
                );
            }
        }
    }
}
