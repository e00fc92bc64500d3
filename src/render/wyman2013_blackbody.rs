//! Blackbody colour: Planck's law integrated against the CIE 1931 colour
//! matching functions, converted to linear sRGB (D65) and normalised to unit
//! luminance, so brightness comes from the flame density alone and the
//! temperature sets only the hue (hotter is whiter, then bluer).
//!
//! The matching functions are the multi-lobe Gaussian fit of C. Wyman,
//! P.-P. Sloan, P. Shirley, *Simple Analytic Approximations to the CIE XYZ
//! Color Matching Functions*, JCGT 2(2), 2013. The integral runs over
//! 380–780 nm in 5 nm steps; [`Blackbody`] tabulates it every 50 K so the
//! marcher does one lerp per sample.
//!
//! ```
//! use firehair::render::wyman2013_blackbody::blackbody_rgb;
//! let c = blackbody_rgb(1500.0);
//! assert!(c.x > c.y && c.y > c.z); // a 1500 K flame is orange-red
//! ```

use glam::{DVec3, Vec3};

/// Piecewise Gaussian with different widths left and right of the mean.
fn lobe(l: f64, mu: f64, s_left: f64, s_right: f64) -> f64 {
    let s = if l < mu { s_left } else { s_right };
    let t = (l - mu) / s;
    (-0.5 * t * t).exp()
}

/// CIE 1931 2° matching functions x̄, ȳ, z̄ at wavelength `nm` (Wyman 2013, multi-lobe fit).
pub fn cie1931(nm: f64) -> DVec3 {
    let x = 1.056 * lobe(nm, 599.8, 37.9, 31.0) + 0.362 * lobe(nm, 442.0, 16.0, 26.7)
        - 0.065 * lobe(nm, 501.1, 20.4, 26.2);
    let y = 0.821 * lobe(nm, 568.8, 46.9, 40.5) + 0.286 * lobe(nm, 530.9, 16.3, 31.1);
    let z = 1.217 * lobe(nm, 437.0, 11.8, 36.0) + 0.681 * lobe(nm, 459.0, 26.0, 13.8);
    DVec3::new(x, y, z)
}

/// Planck's spectral radiance at `nm` nanometres and `kelvin` (arbitrary scale).
pub fn planck(nm: f64, kelvin: f64) -> f64 {
    const C2: f64 = 1.438_776_877e-2; // hc/k in m·K
    let l = nm * 1e-9;
    1.0 / (l.powi(5) * ((C2 / (l * kelvin)).exp() - 1.0))
}

/// CIE XYZ → linear sRGB (D65 white).
pub fn xyz_to_srgb(c: DVec3) -> DVec3 {
    DVec3::new(
        3.2406 * c.x - 1.5372 * c.y - 0.4986 * c.z,
        -0.9689 * c.x + 1.8758 * c.y + 0.0415 * c.z,
        0.0557 * c.x - 0.2040 * c.y + 1.0570 * c.z,
    )
}

/// Linear-sRGB blackbody colour at `kelvin` with luminance 1 (negative
/// components, outside the sRGB gamut, clipped to 0). Below 400 K → black.
pub fn blackbody_rgb(kelvin: f32) -> Vec3 {
    if kelvin.is_nan() || kelvin < 400.0 {
        return Vec3::ZERO;
    }
    let t = kelvin as f64;
    let mut xyz = DVec3::ZERO;
    let mut nm = 380.0;
    while nm <= 780.0 {
        xyz += cie1931(nm) * planck(nm, t);
        nm += 5.0;
    }
    let rgb = xyz_to_srgb(xyz / xyz.y).max(DVec3::ZERO);
    // Clipping negatives raised luminance a little; restore Y = 1.
    let y = 0.2126 * rgb.x + 0.7152 * rgb.y + 0.0722 * rgb.z;
    (rgb / y).as_vec3()
}

/// [`blackbody_rgb`] tabulated from 0 to 20 000 K every 50 K.
#[derive(Debug, Clone)]
pub struct Blackbody {
    table: Vec<Vec3>,
}

const STEP_K: f32 = 50.0;
const MAX_K: f32 = 20_000.0;

impl Default for Blackbody {
    fn default() -> Self {
        let n = (MAX_K / STEP_K) as usize + 1;
        let table = (0..n).map(|i| blackbody_rgb(i as f32 * STEP_K)).collect();
        Self { table }
    }
}

impl Blackbody {
    /// Colour at `kelvin` by linear interpolation (clamped to 0–20 000 K).
    #[inline]
    pub fn rgb(&self, kelvin: f32) -> Vec3 {
        let u = (kelvin / STEP_K).clamp(0.0, (self.table.len() - 1) as f32);
        let i = (u as usize).min(self.table.len() - 2);
        let f = u - i as f32;
        self.table[i] * (1.0 - f) + self.table[i + 1] * f
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    fn chroma(c: Vec3) -> (f32, f32) {
        let s = c.x + c.y + c.z;
        (c.x / s, c.z / s)
    }

    #[test]
    fn hotter_is_whiter_then_bluer() {
        // Red share falls monotonically from 1000 K to 10 000 K while the
        // blue share (clipped to 0 for the reddest flames) never falls.
        let mut last = (1.0, 0.0);
        for k in (1000..=10_000).step_by(250) {
            let (r, b) = chroma(blackbody_rgb(k as f32));
            assert!(
                r < last.0 && b >= last.1,
                "{k} K: r {r} b {b} after {last:?}"
            );
            last = (r, b);
        }
        let (_, b3000) = chroma(blackbody_rgb(3000.0));
        let (_, b6500) = chroma(blackbody_rgb(6500.0));
        assert!(b3000 > 0.05 && b6500 > b3000 + 0.1, "{b3000} {b6500}");
    }

    #[test]
    fn d65_is_near_white_and_1000k_is_red() {
        let c = blackbody_rgb(6500.0);
        let spread = c.max_element() - c.min_element();
        assert!(spread < 0.08, "6500 K = {c}");
        let r = blackbody_rgb(1000.0);
        assert!(r.x > 3.0 * r.y && r.z < 0.01, "1000 K = {r}");
        for k in [1000.0, 3000.0, 6500.0] {
            let y = blackbody_rgb(k).dot(Vec3::new(0.2126, 0.7152, 0.0722));
            assert!((y - 1.0).abs() < 1e-4, "luminance {y} at {k}");
        }
    }

    #[test]
    fn fit_matches_cie_table_points() {
        // CIE 1931 tabulated values: ȳ(555) = 1.0, x̄(600) = 1.0622, z̄(450) = 1.7721.
        assert!((cie1931(555.0).y - 1.0).abs() < 0.03);
        assert!((cie1931(600.0).x - 1.0622).abs() < 0.03);
        assert!((cie1931(450.0).z - 1.7721).abs() < 0.06);
    }

    #[test]
    fn table_matches_direct() {
        let t = Blackbody::default();
        for k in [800.0, 1234.0, 3333.0, 6500.0] {
            assert!((t.rgb(k) - blackbody_rgb(k)).abs().max_element() < 0.02);
        }
    }
}
