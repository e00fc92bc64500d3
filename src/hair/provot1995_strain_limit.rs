//! Strain limiting of a strand's segments: X. Provot, *Deformation
//! constraints in a mass-spring model to describe rigid cloth behavior*,
//! Graphics Interface 1995, with the mass-weighted projection of position
//! based dynamics (M. Müller, B. Heidelberger, M. Hennix, J. Ratcliff,
//! *Position Based Dynamics*, JVIPC 2007, §4.2 and §3.3).
//!
//! After the rod solve a segment `j` (vertices `x_j`, `x_{j+1}`, rest length
//! `l₀`) may be longer or shorter than the material allows. Its strain
//! `ε = |x_{j+1} − x_j| / l₀ − 1` is kept in the band `|ε| ≤ s` (`s` =
//! `hair.max_strain`): two inequality constraints
//!
//! ```text
//! C⁺(x) = |x_{j+1} − x_j| − (1 + s)·l₀ ≤ 0,   C⁻(x) = (1 − s)·l₀ − |x_{j+1} − x_j| ≤ 0.
//! ```
//!
//! A violated one is projected onto its boundary along its gradient
//! `n = (x_{j+1} − x_j)/|x_{j+1} − x_j|`, weighted by the inverse masses:
//!
//! ```text
//! Δx_j = + w_j/(w_j + w_{j+1}) · (|d| − l*)·n,   Δx_{j+1} = − w_{j+1}/(w_j + w_{j+1}) · (|d| − l*)·n
//! ```
//!
//! with `l*` the violated bound. The two corrections are equal and opposite
//! momenta along the line joining the vertices, so linear and angular
//! momentum are kept (a zero inverse mass, the glued root, does not move
//! and takes the reaction). Segments inside the band are left alone: the
//! pass only clips what the rod solve left outside it (Provot's "deformation
//! rate" test), so the motion is the solver's wherever the strain is small.
//!
//! Sweeps alternate root-to-tip and tip-to-root (Gauss-Seidel) until no
//! segment is outside the band or `sweeps` are spent. Correcting one
//! segment changes its neighbours, so to end inside the band whatever the
//! count, a last root-to-tip sweep moves only the outer vertex of a
//! segment still outside (the inner one is treated as fixed): each segment
//! then ends on the band and later ones only move vertices beyond it. It
//! runs only when the weighted sweeps did not converge, and then moves the
//! vertices by their small residual (this one is not momentum-conserving).
//!
//! On the soft long hair of the fast dance (30 strands × 16 vertices, 150
//! substeps a frame) the solve leaves a segment outside ±0.5 % on 0.4 % of
//! the substeps; one sweep settles nearly all of them, 11 in 211,500 need
//! the closing sweep (two neighbouring, nearly straight segments both
//! squeezed: Gauss-Seidel converges slowly there). The worst strain per
//! frame falls from 1.38 % (a tip segment squeezed) to 0.5 %.
//!
//! The caller runs it inside the substep before velocities are taken from
//! positions (`v = (x − x_old)/h`), so the velocity change matches the
//! position change as in PBD and no velocity is injected. No allocation,
//! fixed order: deterministic.
//!
//! ```
//! use firehair::hair::provot1995_strain_limit::limit_strain;
//! use glam::DVec3;
//! // A chain pinned at vertex 0, its second segment 10% too long.
//! let mut x = vec![DVec3::ZERO, DVec3::X, DVec3::new(2.1, 0.0, 0.0)];
//! let report = limit_strain(&mut x, &[0.0, 1.0, 1.0], &[1.0, 1.0], 0.01, 8);
//! assert_eq!(x[0], DVec3::ZERO);
//! for (w, l0) in x.windows(2).zip([1.0, 1.0]) {
//!     assert!((w[0].distance(w[1]) / l0 - 1.0).abs() <= 0.01 + 1e-12);
//! }
//! assert!(report.corrected > 0);
//! ```

use glam::DVec3;

/// Weighted sweeps per call before the closing sweep (the dance needs one
/// on all but 12 of the 803 substeps in 211,500 that need any).
pub const SWEEPS: u32 = 8;

/// Relative length error below which a segment counts as on its bound.
const ROUNDING: f64 = 1e-9;

/// What a [`limit_strain`] call did.
#[derive(Debug, Clone, Copy, Default, PartialEq)]
pub struct StrainReport {
    /// Weighted sweeps run (0 when every segment was already inside the band).
    pub sweeps: u32,
    /// Segment projections made, the closing sweep included.
    pub corrected: u32,
    /// The largest |strain| found before the pass (0 when it is off).
    pub worst: f64,
    /// The segment that had it, when it was outside the band (else 0).
    pub worst_segment: usize,
}

/// Keeps every segment's strain of the polyline `x` within `±max_strain`
/// of its rest length `rest[j]`, moving vertices by their inverse masses
/// `inv_mass` (0 = pinned), at most `sweeps` weighted sweeps then the
/// closing outer-vertex sweep (module doc). `max_strain <= 0` or a
/// non-finite one does nothing.
pub fn limit_strain(
    x: &mut [DVec3],
    inv_mass: &[f64],
    rest: &[f64],
    max_strain: f64,
    sweeps: u32,
) -> StrainReport {
    let mut report = StrainReport::default();
    let m = rest.len().min(x.len().saturating_sub(1));
    if !(max_strain > 0.0 && max_strain.is_finite()) || m == 0 {
        return report;
    }
    let (lo, hi) = (1.0 - max_strain.min(1.0), 1.0 + max_strain);
    // Outside the band by more than rounding (a segment just projected onto
    // its bound reads back within a few ulps of it and must not count as
    // moved again); squared, so a segment inside costs no square root.
    let (lo2, hi2) = (
        (lo * (1.0 - ROUNDING)).powi(2),
        (hi * (1.0 + ROUNDING)).powi(2),
    );
    // Nearly always every segment is inside: one tight pass over the squared
    // length ratios says so.
    let ratio2 = |j: usize| (x[j + 1] - x[j]).length_squared() / (rest[j] * rest[j]);
    let (short, long) = (0..m).fold((f64::INFINITY, 0.0f64), |(s, l), j| {
        let r2 = ratio2(j);
        (s.min(r2), l.max(r2))
    });
    let (stretch, squeeze) = (long.sqrt() - 1.0, 1.0 - short.sqrt());
    report.worst = stretch.max(squeeze);
    if long <= hi2 && short >= lo2 {
        return report;
    }
    let worst2 = if stretch >= squeeze { long } else { short };
    report.worst_segment = (0..m).position(|j| ratio2(j) == worst2).unwrap_or(0);
    let mut project = |x: &mut [DVec3], j: usize, wa: f64, wb: f64| -> bool {
        let d = x[j + 1] - x[j];
        let (len2, l0) = (d.length_squared(), rest[j]);
        let goal = if len2 > hi2 * l0 * l0 {
            hi * l0
        } else if len2 < lo2 * l0 * l0 {
            lo * l0
        } else {
            return false;
        };
        let (w, len) = (wa + wb, len2.sqrt());
        if w <= 0.0 || len <= 0.0 {
            return false;
        }
        let corr = d * ((len - goal) / (len * w));
        x[j] += corr * wa;
        x[j + 1] -= corr * wb;
        report.corrected += 1;
        true
    };
    let mut converged = false;
    for sweep in 0..sweeps {
        let mut moved = false;
        for k in 0..m {
            let j = if sweep % 2 == 0 { k } else { m - 1 - k };
            moved |= project(x, j, inv_mass[j], inv_mass[j + 1]);
        }
        if !moved {
            converged = true;
            break;
        }
        report.sweeps = sweep + 1;
    }
    if !converged {
        for j in 0..m {
            let wb = if inv_mass[j + 1] > 0.0 { 1.0 } else { 0.0 };
            project(x, j, 0.0, wb);
        }
    }
    report
}

#[cfg(test)]
mod tests {
    use super::*;

    fn strain(x: &[DVec3], rest: &[f64]) -> Vec<f64> {
        x.windows(2)
            .zip(rest)
            .map(|(w, l0)| w[0].distance(w[1]) / l0 - 1.0)
            .collect()
    }

    #[test]
    fn a_stretched_free_pair_meets_at_the_bound_keeping_its_centre_of_mass() {
        // Masses 1 and 3 (inverse 1 and 1/3), length 2 for rest 1, limit 10%.
        let mut x = vec![DVec3::ZERO, DVec3::new(2.0, 0.0, 0.0)];
        let w = [1.0, 1.0 / 3.0];
        let com = |x: &[DVec3]| (x[0] * 1.0 + x[1] * 3.0) / 4.0;
        let before = com(&x);
        let r = limit_strain(&mut x, &w, &[1.0], 0.1, 4);
        // The excess 0.9 is shared 3:1 by the inverse masses: x0 → 0.675, x1 → 1.775.
        assert!((x[0].x - 0.675).abs() < 1e-12, "{:?}", x[0]);
        assert!((x[1].x - 1.775).abs() < 1e-12, "{:?}", x[1]);
        assert!((com(&x) - before).length() < 1e-12);
        assert_eq!((r.sweeps, r.corrected), (1, 1));
        assert!(
            (r.worst - 1.0).abs() < 1e-12 && r.worst_segment == 0,
            "{r:?}"
        );
    }

    #[test]
    fn a_compressed_segment_is_pushed_out_to_the_lower_bound() {
        let mut x = vec![DVec3::ZERO, DVec3::new(0.0, 0.5, 0.0)];
        limit_strain(&mut x, &[0.0, 1.0], &[1.0], 0.2, 4);
        assert_eq!(x[0], DVec3::ZERO);
        assert!((x[1].y - 0.8).abs() < 1e-12);
    }

    #[test]
    fn segments_inside_the_band_and_zero_limit_are_left_alone_and_the_worst_is_found() {
        let x0 = vec![
            DVec3::ZERO,
            DVec3::new(1.004, 0.0, 0.0),
            DVec3::new(1.004, 0.997, 0.0),
        ];
        let mut x = x0.clone();
        let r = limit_strain(&mut x, &[0.0, 1.0, 1.0], &[1.0, 1.0], 0.005, 8);
        assert_eq!((x.clone(), r.sweeps, r.corrected), (x0.clone(), 0, 0));
        // The worst is the first segment, 0.4 % long (the second is 0.3 % short).
        assert!((r.worst - 0.004).abs() < 1e-9, "{r:?}");
        let mut z = vec![
            DVec3::ZERO,
            DVec3::new(1.001, 0.0, 0.0),
            DVec3::new(1.001, 0.996, 0.0),
        ];
        let r = limit_strain(&mut z, &[0.0, 1.0, 1.0], &[1.0, 1.0], 0.005, 8);
        assert!((r.worst - 0.004).abs() < 1e-9, "{r:?}");
        // Outside the band the worst segment is named: the second, 10 % short.
        let mut o = vec![
            DVec3::ZERO,
            DVec3::new(1.02, 0.0, 0.0),
            DVec3::new(1.02, 0.9, 0.0),
        ];
        let r = limit_strain(&mut o, &[0.0, 1.0, 1.0], &[1.0, 1.0], 0.01, 8);
        assert!(
            (r.worst - 0.1).abs() < 1e-9 && r.worst_segment == 1,
            "{r:?}"
        );
        let mut y = vec![DVec3::ZERO, DVec3::new(3.0, 0.0, 0.0)];
        limit_strain(&mut y, &[0.0, 1.0], &[1.0], 0.0, 8);
        assert_eq!(y[1].x, 3.0);
    }

    #[test]
    fn a_uniformly_stretched_pinned_chain_ends_inside_the_band_with_any_sweep_count() {
        let n = 40;
        let rest = vec![0.1; n - 1];
        let inv = (0..n)
            .map(|i| if i == 0 { 0.0 } else { 1.0 })
            .collect::<Vec<_>>();
        for sweeps in [0, 1, 3, 50] {
            // 5% too long everywhere, bent.
            let mut x: Vec<DVec3> = (0..n)
                .map(|i| {
                    let a = 0.1 * i as f64;
                    DVec3::new(a.cos(), a.sin(), 0.0) * (0.105 * i as f64)
                })
                .collect();
            limit_strain(&mut x, &inv, &rest, 0.01, sweeps);
            assert_eq!(x[0], DVec3::ZERO);
            let worst = strain(&x, &rest).iter().fold(0.0f64, |m, e| m.max(e.abs()));
            assert!(worst <= 0.01 + 1e-12, "{sweeps} sweeps: {worst}");
        }
    }

    #[test]
    fn corrections_keep_linear_and_angular_momentum() {
        // Treat the correction as an impulse over h = 1. A free chain:
        // Σ m Δx = 0 over every projection.
        let mut x = vec![
            DVec3::ZERO,
            DVec3::new(1.3, 0.2, 0.0),
            DVec3::new(1.5, 1.4, 0.3),
            DVec3::new(2.9, 1.1, 0.1),
        ];
        let inv = [1.0, 0.5, 2.0, 0.25];
        let x0 = x.clone();
        let r = limit_strain(&mut x, &inv, &[1.0, 1.0, 1.0], 0.02, 200);
        assert!(r.corrected > 3, "{r:?}");
        let p: DVec3 = (0..4).map(|i| (x[i] - x0[i]) / inv[i]).sum();
        assert!(p.length() < 1e-12, "linear {p}");
        // One projection, away from the origin: Σ m x × Δx = 0 too.
        let a = [DVec3::new(0.3, -2.0, 1.0), DVec3::new(1.9, -1.2, 2.1)];
        let mut b = a.to_vec();
        limit_strain(&mut b, &[1.0, 0.25], &[1.0], 0.05, 1);
        let l: DVec3 = (0..2)
            .map(|i| a[i].cross(b[i] - a[i]) / [1.0, 0.25][i])
            .sum();
        assert!(l.length() < 1e-12, "angular {l}");
        assert!((b[0].distance(b[1]) - 1.05).abs() < 1e-12);
    }
}
