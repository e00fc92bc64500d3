//! One Cosserat rod's state and rest shape ([`Rod`]), its material and
//! the geometry both rod solvers share: parallel-transported frames, Darboux
//! vectors, the bend-twist error and the joints' compliance. The storage of
//! the hair stage's rods; the algorithms that step them are
//! [`super::kugelstadt2016_cosserat`] (the substep) and
//! [`super::deul2018_direct_rod`] (its constraint solve).
//!
//! ```
//! use firehair::hair::rod::{Rod, RodMaterial};
//! use glam::DVec3;
//! let pts: Vec<DVec3> = (0..4).map(|i| DVec3::new(0.1 * i as f64, 0.0, 0.0)).collect();
//! let mat = RodMaterial { young_modulus: 1e9, shear_modulus: 4e8, density: 1000.0 };
//! let rod = Rod::new(&pts, &[0.001; 4], &mat, true);
//! assert_eq!((rod.x.len(), rod.q.len()), (4, 3));
//! assert!((rod.rest_length[0] - 0.1).abs() < 1e-12);
//! ```

use glam::{DQuat, DVec3};

/// Material constants of a rod.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct RodMaterial {
    /// Young's modulus (Pa): stretch E·A and bend E·I.
    pub young_modulus: f64,
    /// Shear modulus (Pa): twist G·J.
    pub shear_modulus: f64,
    /// Density (kg/m³).
    pub density: f64,
}

/// One rod's state and rest shape.
#[derive(Debug, Clone, PartialEq)]
pub struct Rod {
    /// Vertex positions (m).
    pub x: Vec<DVec3>,
    /// Vertex velocities (m/s).
    pub v: Vec<DVec3>,
    /// Vertex masses (kg).
    pub mass: Vec<f64>,
    /// Inverse masses (0 = kinematic).
    pub inv_mass: Vec<f64>,
    /// Thickness radius per vertex (m).
    pub radius: Vec<f64>,
    /// Segment orientations; `d₃ = q·ẑ` is the segment's tangent.
    pub q: Vec<DQuat>,
    /// Segment angular velocities (rad/s, world).
    pub omega: Vec<DVec3>,
    /// Inverse of the quaternion's 4-D mass `4·I` (0 = kinematic).
    pub inv_qmass: Vec<f64>,
    /// Rest segment lengths (m).
    pub rest_length: Vec<f64>,
    /// Rest Darboux vectors `Im(q̄ᵤ qᵤ₊₁)` per joint.
    pub rest_darboux: Vec<DVec3>,
    /// Stretch-shear compliance per segment (1/(E·A·l), 1/N·m⁻¹).
    pub stretch_compliance: Vec<f64>,
    /// Bend (x, y) and twist (z) compliance per joint; infinite = free.
    pub bend_compliance: Vec<DVec3>,
    /// The glued root's kinematic frame: an extra bend-twist joint between
    /// it and segment 0 (half a segment long) clamps the root in orientation.
    pub root_frame: Option<DQuat>,
    /// Rest Darboux vector of the root joint.
    pub root_rest: DVec3,
    /// Compliance of the root joint.
    pub root_compliance: DVec3,
}

/// Segment frames along a polyline by parallel transport, starting from
/// the frame that rotates ẑ onto the first segment.
pub fn transported_frames(points: &[DVec3]) -> Vec<DQuat> {
    let mut out: Vec<DQuat> = Vec::with_capacity(points.len().saturating_sub(1));
    for w in points.windows(2) {
        let t = (w[1] - w[0]).try_normalize().unwrap_or(DVec3::Z);
        let q = match out.last() {
            None => DQuat::from_rotation_arc(DVec3::Z, t),
            Some(prev) => (DQuat::from_rotation_arc(*prev * DVec3::Z, t) * *prev).normalize(),
        };
        out.push(q);
    }
    out
}

/// The Darboux vector of two frames, `Im(q̄ₐ q_b)`.
pub fn darboux(a: DQuat, b: DQuat) -> DVec3 {
    let d = a.conjugate() * b;
    DVec3::new(d.x, d.y, d.z)
}

impl Rod {
    /// A rod at rest in the shape `points` with per-vertex thickness `radius`.
    /// Vertex 0 is kinematic; `glued` adds a kinematic root frame joined
    /// elastically to segment 0 (a clamped root), otherwise the root is a hinge.
    pub fn new(points: &[DVec3], radius: &[f64], mat: &RodMaterial, glued: bool) -> Rod {
        let n = points.len();
        let q = transported_frames(points);
        let m = q.len();
        let mut mass = vec![0.0f64; n];
        let mut qmass = vec![0.0f64; m];
        let mut rest_length = Vec::with_capacity(m);
        let mut stretch_compliance = Vec::with_capacity(m);
        let mut seg_bend = Vec::with_capacity(m);
        for j in 0..m {
            let l = points[j].distance(points[j + 1]).max(1e-9);
            let r = 0.5 * (radius[j] + radius[j + 1]);
            let area = std::f64::consts::PI * r * r;
            let seg_mass = mat.density * area * l;
            mass[j] += 0.5 * seg_mass;
            mass[j + 1] += 0.5 * seg_mass;
            // Rotational inertia of the segment about a perpendicular axis.
            qmass[j] = 4.0 * seg_mass * (r * r / 4.0 + l * l / 12.0);
            rest_length.push(l);
            stretch_compliance.push(1.0 / (mat.young_modulus * area * l).max(1e-30));
            let i_b = std::f64::consts::PI * r.powi(4) / 4.0;
            seg_bend.push((mat.young_modulus * i_b, mat.shear_modulus * 2.0 * i_b));
        }
        let rest_darboux = q.windows(2).map(|w| darboux(w[0], w[1])).collect();
        let root_compliance = match seg_bend.first() {
            Some(&(ei, gj)) if glued => joint_compliance(0.5 * rest_length[0], ei, gj),
            _ => DVec3::INFINITY,
        };
        let bend_compliance = (0..m.saturating_sub(1))
            .map(|u| {
                let l = 0.5 * (rest_length[u] + rest_length[u + 1]);
                let ei = 0.5 * (seg_bend[u].0 + seg_bend[u + 1].0);
                let gj = 0.5 * (seg_bend[u].1 + seg_bend[u + 1].1);
                joint_compliance(l, ei, gj)
            })
            .collect();
        let mut inv_mass: Vec<f64> = mass
            .iter()
            .map(|&m| if m > 0.0 { 1.0 / m } else { 0.0 })
            .collect();
        let inv_qmass: Vec<f64> = qmass
            .iter()
            .map(|&m| if m > 0.0 { 1.0 / m } else { 0.0 })
            .collect();
        if n > 0 {
            inv_mass[0] = 0.0;
        }
        let root_frame = if glued { q.first().copied() } else { None };
        Rod {
            x: points.to_vec(),
            v: vec![DVec3::ZERO; n],
            mass,
            inv_mass,
            radius: radius.to_vec(),
            omega: vec![DVec3::ZERO; m],
            q,
            inv_qmass,
            rest_length,
            rest_darboux,
            stretch_compliance,
            bend_compliance,
            root_frame,
            root_rest: DVec3::ZERO,
            root_compliance,
        }
    }

    /// Sag-free rest shape: changes the rest Darboux vectors so that the
    /// current shape is the equilibrium under `gravity` (the solver's fixed
    /// point has the joints' own compliance `α`). The torque each joint
    /// must carry is the weight moment of everything beyond it.
    pub fn make_sag_free(&mut self, gravity: DVec3) {
        let n = self.x.len();
        if n < 3 {
            return;
        }
        // Suffix sums of weight and of weight moment about the origin.
        let mut w_sum = DVec3::ZERO;
        let mut m_sum = DVec3::ZERO; // Σ x_k × m_k g
        for u in (0..self.q.len().saturating_sub(1)).rev() {
            let k = u + 2; // vertices beyond joint u (which sits at vertex u + 1)
            let f = gravity * self.mass[k];
            w_sum += f;
            m_sum += self.x[k].cross(f);
            let pivot = self.x[u + 1];
            let tau = -(m_sum - pivot.cross(w_sum)); // torque of joint u on segment u+1
            let t =
                self.q[u].conjugate() * DQuat::from_xyzw(tau.x, tau.y, tau.z, 0.0) * self.q[u + 1];
            let c = -2.0 * self.bend_compliance[u] * DVec3::new(t.x, t.y, t.z);
            let c = DVec3::select(self.bend_compliance[u].is_finite_mask(), c, DVec3::ZERO);
            self.rest_darboux[u] = limit(darboux(self.q[u], self.q[u + 1]) - c);
        }
        if let Some(rf) = self.root_frame {
            let f = gravity * self.mass[1];
            w_sum += f;
            m_sum += self.x[1].cross(f);
            let tau = -(m_sum - self.x[0].cross(w_sum));
            let t = rf.conjugate() * pure(tau) * self.q[0];
            let c = -2.0 * self.root_compliance * DVec3::new(t.x, t.y, t.z);
            let c = DVec3::select(self.root_compliance.is_finite_mask(), c, DVec3::ZERO);
            self.root_rest = limit(darboux(rf, self.q[0]) - c);
        }
    }
}

/// A rest Darboux vector is `Im` of a unit quaternion: keep it below a
/// half-turn bend so an extreme sag-free load cannot ask for the impossible.
pub(super) fn limit(d: DVec3) -> DVec3 {
    d.clamp_length_max(0.7)
}

/// `Im(q̄ₐ q_b) − Ω₀`, with the rest taken on the same side of the double
/// cover as the current relative rotation (q and −q are one rotation): the
/// rest quaternion is `(Ω₀, √(1 − |Ω₀|²))` and its sign follows the 4-D dot.
pub(super) fn bend_error(a: DQuat, b: DQuat, rest: DVec3) -> DVec3 {
    let d = a.conjugate() * b;
    let rw = (1.0 - rest.length_squared()).max(0.0).sqrt();
    let dot = d.w * rw + d.x * rest.x + d.y * rest.y + d.z * rest.z;
    let rest = if dot < 0.0 { -rest } else { rest };
    DVec3::new(d.x, d.y, d.z) - rest
}

/// `v` as a pure quaternion (zero real part).
pub(super) fn pure(v: DVec3) -> DQuat {
    DQuat::from_xyzw(v.x, v.y, v.z, 0.0)
}

/// Bend-twist compliance of a joint spanning arc length `l` with bending
/// stiffness `ei` and torsional stiffness `gj` (infinite where a stiffness is zero).
pub(super) fn joint_compliance(l: f64, ei: f64, gj: f64) -> DVec3 {
    let c = |k: f64| {
        if k > 0.0 {
            l / (4.0 * k)
        } else {
            f64::INFINITY
        }
    };
    DVec3::new(c(ei), c(ei), c(gj))
}
