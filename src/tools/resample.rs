//! Resampling a strand polyline to `n` points spaced by equal arc length
//! (the thesis' Resample SOP, §8.2 step 1), carrying the vertex velocities
//! along by linear interpolation.
//!
//! ```
//! use firehair::tools::resample::resample;
//! use glam::Vec3;
//! let pts = [Vec3::ZERO, Vec3::X, Vec3::new(1.0, 1.0, 0.0)];
//! let vel = [Vec3::ZERO, Vec3::Y, Vec3::Y * 2.0];
//! let (mut p, mut v) = (Vec::new(), Vec::new());
//! let length = resample(&pts, &vel, 5, &mut p, &mut v);
//! assert_eq!(length, 2.0);
//! assert_eq!(p[2], Vec3::X); // half-way along the arc
//! assert_eq!(v[3], Vec3::Y * 1.5);
//! ```

use glam::Vec3;

/// Resamples `points` (with `velocities`, same length; missing ones count as
/// zero) into `n ≥ 2` points by equal arc length, written into `out_p` and
/// `out_v` (cleared first). Returns the polyline length; 0 (and empty
/// outputs) when the strand has under two points, zero length or a
/// non-finite coordinate.
pub fn resample(
    points: &[Vec3],
    velocities: &[Vec3],
    n: usize,
    out_p: &mut Vec<Vec3>,
    out_v: &mut Vec<Vec3>,
) -> f32 {
    out_p.clear();
    out_v.clear();
    let vel = |i: usize| velocities.get(i).copied().unwrap_or(Vec3::ZERO);
    if points.len() < 2 || n < 2 || points.iter().any(|p| !p.is_finite()) {
        return 0.0;
    }
    let length: f32 = points.windows(2).map(|w| w[0].distance(w[1])).sum();
    if !(length > 0.0 && length.is_finite()) {
        return 0.0;
    }
    let step = length / (n - 1) as f32;
    // Walk the polyline once: `seg` is the current edge, `start` its arc position.
    let (mut seg, mut start) = (0usize, 0.0f32);
    let mut seg_len = points[0].distance(points[1]);
    for i in 0..n {
        let s = if i + 1 == n { length } else { i as f32 * step };
        while seg + 2 < points.len() && start + seg_len < s {
            start += seg_len;
            seg += 1;
            seg_len = points[seg].distance(points[seg + 1]);
        }
        let t = if seg_len > 0.0 {
            ((s - start) / seg_len).clamp(0.0, 1.0)
        } else {
            0.0
        };
        out_p.push(points[seg].lerp(points[seg + 1], t));
        out_v.push(vel(seg).lerp(vel(seg + 1), t));
    }
    length
}

/// Unit tangents of a resampled polyline by central differences (one-sided
/// at the ends), written into `out` (cleared first).
pub fn tangents(points: &[Vec3], out: &mut Vec<Vec3>) {
    out.clear();
    let n = points.len();
    for i in 0..n {
        let (a, b) = (i.saturating_sub(1), (i + 1).min(n.saturating_sub(1)));
        out.push((points[b] - points[a]).normalize_or_zero());
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn spacing_is_equal_on_an_uneven_polyline() {
        let pts = [Vec3::ZERO, Vec3::X * 0.1, Vec3::X * 0.15, Vec3::X * 1.0];
        let (mut p, mut v) = (Vec::new(), Vec::new());
        let len = resample(&pts, &[], 11, &mut p, &mut v);
        assert!((len - 1.0).abs() < 1e-6);
        for (i, q) in p.iter().enumerate() {
            assert!((q.x - i as f32 * 0.1).abs() < 1e-6, "{i}: {q}");
        }
        assert_eq!(v, vec![Vec3::ZERO; 11]);
        let mut t = Vec::new();
        tangents(&p, &mut t);
        assert!(t.iter().all(|d| (*d - Vec3::X).length() < 1e-6));
    }

    #[test]
    fn degenerate_strands_give_nothing() {
        let (mut p, mut v) = (Vec::new(), Vec::new());
        assert_eq!(resample(&[Vec3::ZERO], &[], 10, &mut p, &mut v), 0.0);
        assert_eq!(resample(&[Vec3::ZERO; 3], &[], 10, &mut p, &mut v), 0.0);
        let nan = [Vec3::ZERO, Vec3::new(f32::NAN, 0.0, 0.0)];
        assert_eq!(resample(&nan, &[], 10, &mut p, &mut v), 0.0);
        assert!(p.is_empty() && v.is_empty());
    }
}
