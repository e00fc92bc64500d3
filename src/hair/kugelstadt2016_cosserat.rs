//! Elastic rods with stretch, shear, bend and twist: position and
//! orientation based Cosserat rods (T. Kugelstadt, E. Schömer, *Position and
//! Orientation Based Cosserat Rods*, SCA 2016) solved with XPBD compliance
//! (Macklin et al. 2016) and small substeps (Macklin et al. 2019).
//!
//! A rod has vertices `x` and one orientation quaternion `q` per segment.
//! Stretch-shear: `(x₁ − x₀)/l − d₃(q) = 0` with compliance `1/(E·A·l)`.
//! Bend-twist between neighbouring segments: `Im(q̄ᵤ qᵤ₊₁) − Ω₀ = 0` with
//! compliance `l/(4·E·I)` (bend) and `l/(4·G·J)` (twist). Stiffness is
//! physical (E, G, strand radius). Each iteration solves all of a rod's
//! constraints together, a block-tridiagonal system along the chain
//! ([`super::deul2018_direct_rod`]): the rod does not stretch however many
//! vertices it has, and one iteration's fixed point has the joints' own
//! compliance `α` at any substep, so a stiff strand is as stiff as its E·I
//! says at the default substeps. (Stretch and bend solved in turn, as
//! before, settle at `α + w·h²`, w the joint's inverse rotational mass:
//! a clamped horizontal strand with ρgAL³/EI = 0.8 drooped 2.5 times the
//! elastica at 150 substeps per frame.)
//!
//! Root glue (the thesis' wireglue): vertex 0 and segment 0 have zero inverse
//! mass and follow the head. Collisions push vertices out of spheres and
//! capsules to their thickness, with Coulomb friction against the collider's
//! rigid motion. Then, if `StepEnv::max_strain` is set, a strain-limiting
//! pass ([`super::provot1995_strain_limit`]) brings every segment back within
//! `±max_strain` of its rest length, mass-weighted, before velocities are
//! taken from positions (so they follow the correction). The solver owns
//! only scratch memory; `step` borrows the rod.
//!
//! ```
//! use firehair::hair::kugelstadt2016_cosserat::{CosseratSolver, Rod, RodMaterial, StepEnv};
//! use glam::DVec3;
//! let pts: Vec<DVec3> = (0..5).map(|i| DVec3::new(0.1 * i as f64, 0.0, 0.0)).collect();
//! let mat = RodMaterial { young_modulus: 1e9, shear_modulus: 4e8, density: 1000.0 };
//! let mut rod = Rod::new(&pts, &[0.001; 5], &mat, true);
//! let mut solver = CosseratSolver::default();
//! let env = StepEnv { gravity: DVec3::new(0.0, -9.81, 0.0), ..StepEnv::default() };
//! for _ in 0..100 { solver.step(&mut rod, &env, 1e-3, 1); }
//! assert!(rod.x[4].y < 0.0 && rod.x[4].is_finite());
//! assert!((rod.x[1].distance(rod.x[0]) - 0.1).abs() < 1e-4);
//! ```

use glam::{DQuat, DVec3, Vec3};

use super::collider::Collider;
use super::deul2018_direct_rod::DirectRodSolve;
use super::provot1995_strain_limit::{limit_strain, StrainReport, SWEEPS};
pub use super::rod::{darboux, transported_frames, Rod, RodMaterial};
use super::rod::{limit, pure};

impl Rod {
    /// Refines [`Rod::make_sag_free`] on the solver's own fixed point: settles
    /// a copy under `env` for `steps` substeps, then shifts every rest
    /// Darboux vector by the groomed minus the settled one; `passes` times.
    /// Gives up part-way when a stop is requested ([`crate::signals`]; the
    /// caller then discards the rod).
    pub fn refine_sag_free(
        &mut self,
        env: &StepEnv,
        h: f64,
        iterations: u32,
        steps: u32,
        passes: u32,
    ) {
        let mut solver = CosseratSolver::default();
        refine_sag_free_rods([self], steps, passes, |[probe]| {
            solver.step(probe, env, h, iterations)
        });
    }

    /// [`Self::refine_sag_free`] of two rods at once, each exactly as
    /// alone: their settling substeps go through
    /// [`CosseratSolver::step_pair`].
    pub fn refine_sag_free_pair(
        (a, env_a): (&mut Rod, &StepEnv),
        (b, env_b): (&mut Rod, &StepEnv),
        h: f64,
        iterations: u32,
        steps: u32,
        passes: u32,
    ) {
        let (mut solver_a, mut solver_b) = (CosseratSolver::default(), CosseratSolver::default());
        refine_sag_free_rods([a, b], steps, passes, |[probe_a, probe_b]| {
            CosseratSolver::step_pair(
                (&mut solver_a, probe_a, env_a),
                (&mut solver_b, probe_b, env_b),
                h,
                iterations,
            )
        });
    }
}

/// The passes of [`Rod::refine_sag_free`] for `N` rods: each pass settles
/// a copy of every rod for `steps` calls of `step` (one substep of all the
/// copies), then corrects each rod's rest shape from its copy. Gives up
/// when a stop is requested.
fn refine_sag_free_rods<const N: usize>(
    mut rods: [&mut Rod; N],
    steps: u32,
    passes: u32,
    mut step: impl FnMut([&mut Rod; N]),
) {
    let targets = rods.each_ref().map(|rod| SagTarget::of(rod));
    for _ in 0..passes {
        let mut probes = rods.each_ref().map(|rod| (*rod).clone());
        for _ in 0..steps {
            if crate::signals::stop_requested() {
                return;
            }
            step(probes.each_mut());
        }
        for ((target, rod), probe) in targets.iter().zip(rods.iter_mut()).zip(&probes) {
            target.correct(rod, probe);
        }
    }
}

/// The groomed shape a sag-free refinement restores: the rod's Darboux
/// vectors (and its root's) before it settles.
struct SagTarget {
    groomed: Vec<DVec3>,
    root: Option<DVec3>,
}

impl SagTarget {
    fn of(rod: &Rod) -> Self {
        Self {
            groomed: rod.q.windows(2).map(|w| darboux(w[0], w[1])).collect(),
            root: rod
                .root_frame
                .zip(rod.q.first())
                .map(|(r, q)| darboux(r, *q)),
        }
    }

    /// Shifts `rod`'s rest Darboux vectors by the groomed minus those of
    /// `probe`, the rod settled (at most 0.05 a pass).
    fn correct(&self, rod: &mut Rod, probe: &Rod) {
        for (u, w) in probe.q.windows(2).enumerate() {
            let settled = darboux(w[0], w[1]);
            rod.rest_darboux[u] =
                limit(rod.rest_darboux[u] + (self.groomed[u] - settled).clamp_length_max(0.05));
        }
        if let (Some(g), Some(r)) = (self.root, probe.root_frame) {
            rod.root_rest =
                limit(rod.root_rest + (g - darboux(r, probe.q[0])).clamp_length_max(0.05));
        }
    }
}

/// The world a substep sees.
#[derive(Debug, Clone, Default)]
pub struct StepEnv<'a> {
    /// Gravity (m/s²).
    pub gravity: DVec3,
    /// Wind velocity (m/s).
    pub wind: DVec3,
    /// Air drag rate toward the wind (1/s).
    pub drag: f64,
    /// Damping rate of motion relative to the reference rigid motion (1/s).
    pub damping: f64,
    /// Friction coefficient.
    pub friction: f64,
    /// Colliders at the end of the substep.
    pub colliders: &'a [Collider],
    /// Root target at the end of the substep (position, segment-0 orientation).
    pub root: Option<(DVec3, DQuat)>,
    /// Reference rigid motion for damping: (linear velocity of the origin, angular velocity).
    pub reference: (DVec3, DVec3),
    /// Segment strain limit `|l − l₀|/l₀` enforced after the solve and the
    /// collisions ([`super::provot1995_strain_limit`]); 0 = off.
    pub max_strain: f64,
}

/// Scratch memory for [`CosseratSolver::step`].
#[derive(Debug, Clone, Default)]
pub struct CosseratSolver {
    x_old: Vec<DVec3>,
    q_old: Vec<DQuat>,
    direct: DirectRodSolve,
    strain: StrainReport,
    /// Each collider's bounding sphere for this substep (see [`Self::collide`]).
    bounds: Vec<Option<(Vec3, f32)>>,
}

/// Sum of two quaternions as 4-vectors (a step in the embedding space).
fn add_q(a: DQuat, b: DQuat) -> DQuat {
    DQuat::from_xyzw(a.x + b.x, a.y + b.y, a.z + b.z, a.w + b.w)
}

impl CosseratSolver {
    /// What the strain limit found and did in the last [`Self::step`] (its
    /// `worst` is the strain the solve and collisions left; all 0 when off).
    pub fn strain_report(&self) -> StrainReport {
        self.strain
    }

    /// Advances `rod` by one substep of `h` seconds with `iterations`
    /// constraint iterations.
    pub fn step(&mut self, rod: &mut Rod, env: &StepEnv, h: f64, iterations: u32) {
        if self.predict(rod, env, h) {
            self.solve_and_finish(rod, env, h, iterations);
        }
    }

    /// The substep after [`Self::predict`], for one strand alone.
    fn solve_and_finish(&mut self, rod: &mut Rod, env: &StepEnv, h: f64, iterations: u32) {
        for _ in 0..iterations.max(1) {
            self.direct.iterate(rod, h);
        }
        self.finish(rod, env, h);
    }

    /// [`Self::step`] of two strands at once, each exactly as alone: their
    /// direct solves run side by side ([`DirectRodSolve::iterate_pair`]),
    /// so one strand's chain of pivots overlaps the other's.
    pub fn step_pair(
        (a, rod_a, env_a): (&mut Self, &mut Rod, &StepEnv),
        (b, rod_b, env_b): (&mut Self, &mut Rod, &StepEnv),
        h: f64,
        iterations: u32,
    ) {
        let (go_a, go_b) = (a.predict(rod_a, env_a, h), b.predict(rod_b, env_b, h));
        if !(go_a && go_b) {
            // At most one strand to solve: each on its own.
            for (s, rod, env, go) in [(a, rod_a, env_a, go_a), (b, rod_b, env_b, go_b)] {
                if go {
                    s.solve_and_finish(rod, env, h, iterations);
                }
            }
            return;
        }
        for _ in 0..iterations.max(1) {
            DirectRodSolve::iterate_pair((&mut a.direct, rod_a), (&mut b.direct, rod_b), h);
        }
        a.finish(rod_a, env_a, h);
        b.finish(rod_b, env_b, h);
    }

    /// The substep up to the constraint solve: the prediction and the root.
    /// False (nothing to solve, the substep is done) for a rod of one vertex.
    fn predict(&mut self, rod: &mut Rod, env: &StepEnv, h: f64) -> bool {
        let n = rod.x.len();
        let m = rod.q.len();
        self.strain = StrainReport::default();
        if n < 2 {
            return false;
        }
        self.x_old.clear();
        self.x_old.extend_from_slice(&rod.x);
        self.q_old.clear();
        self.q_old.extend_from_slice(&rod.q);
        // Predict: gravity and implicit drag toward the wind.
        for i in 0..n {
            if rod.inv_mass[i] > 0.0 {
                let v = (rod.v[i] + h * (env.gravity + env.drag * env.wind)) / (1.0 + h * env.drag);
                rod.v[i] = v;
                rod.x[i] += h * v;
            }
        }
        for j in 0..m {
            if rod.inv_qmass[j] > 0.0 {
                let dq = pure(rod.omega[j]) * rod.q[j] * (0.5 * h);
                rod.q[j] = add_q(rod.q[j], dq).normalize();
            }
        }
        if let Some((p, q)) = env.root {
            if rod.inv_mass[0] == 0.0 {
                rod.x[0] = p;
            }
            if rod.root_frame.is_some() {
                rod.root_frame = Some(q);
            }
        }
        self.direct.reset(m);
        true
    }

    /// The substep after the constraint solve: collisions, the strain limit
    /// and the velocities.
    fn finish(&mut self, rod: &mut Rod, env: &StepEnv, h: f64) {
        let (n, m) = (rod.x.len(), rod.q.len());
        self.collide(rod, env, h);
        // Strain limiting before velocities are taken, so they follow it.
        self.strain = limit_strain(
            &mut rod.x,
            &rod.inv_mass,
            &rod.rest_length,
            env.max_strain,
            SWEEPS,
        );
        // Velocities from positions, then damping relative to the reference motion.
        let decay = (-env.damping * h).exp();
        let (v0, w0) = env.reference;
        for i in 0..n {
            let v = (rod.x[i] - self.x_old[i]) / h;
            let vr = v0 + w0.cross(rod.x[i]);
            rod.v[i] = if rod.inv_mass[i] > 0.0 {
                vr + (v - vr) * decay
            } else {
                v
            };
        }
        for j in 0..m {
            let mut d = rod.q[j] * self.q_old[j].conjugate();
            if d.w < 0.0 {
                d = -d;
            }
            let w = DVec3::new(d.x, d.y, d.z) * (2.0 / h);
            rod.omega[j] = if rod.inv_qmass[j] > 0.0 {
                w0 + (w - w0) * decay
            } else {
                w
            };
        }
    }

    /// Pushes vertices out of the colliders to their thickness, with friction.
    ///
    /// Penetration that already existed at the start of the substep is
    /// resolved without adding velocity (the start position is moved out
    /// too): a strand groomed or dragged deep into the body is pushed out,
    /// not shot out at depth / h.
    fn collide(&mut self, rod: &mut Rod, env: &StepEnv, h: f64) {
        self.bounds.clear();
        self.bounds
            .extend(env.colliders.iter().map(Collider::bounding_sphere));
        for i in 1..rod.x.len() {
            if rod.inv_mass[i] == 0.0 {
                continue;
            }
            for (c, bound) in env.colliders.iter().zip(&self.bounds) {
                let p = rod.x[i];
                let pf = p.as_vec3();
                if let Some((centre, r)) = *bound {
                    // Surely out of reach: the distance below would give a
                    // depth under 0 (the margin covers its f32 rounding).
                    let reach = (r + rod.radius[i] as f32) * 1.001 + 1e-4;
                    if pf.distance_squared(centre) > reach * reach {
                        continue;
                    }
                }
                let depth = rod.radius[i] - c.signed_distance(pf) as f64;
                if depth <= 0.0 {
                    continue;
                }
                let nrm = c.normal(pf).as_dvec3();
                let mut p = p + nrm * depth;
                // Coulomb friction on the displacement relative to the collider.
                let rel = (p - self.x_old[i]) - c.velocity_at(p.as_vec3()).as_dvec3() * h;
                let tang = rel - nrm * rel.dot(nrm);
                let tl = tang.length();
                if tl > 0.0 {
                    p -= tang * (env.friction * depth / tl).min(1.0);
                }
                rod.x[i] = p;
                let old = self.x_old[i].as_vec3();
                let old_depth = rod.radius[i] - c.signed_distance(old) as f64;
                if old_depth > 0.0 {
                    self.x_old[i] += c.normal(old).as_dvec3() * old_depth.min(depth);
                }
            }
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn frames_follow_the_tangent_and_darboux_is_zero_when_straight() {
        let pts = [DVec3::ZERO, DVec3::X, DVec3::new(1.0, 1.0, 0.0)];
        let q = transported_frames(&pts);
        assert!((q[0] * DVec3::Z - DVec3::X).length() < 1e-6);
        assert!((q[1] * DVec3::Z - DVec3::Y).length() < 1e-6);
        let d = darboux(q[0], q[1]);
        // A 90° bend: |Im| = sin 45°, perpendicular to d3.
        assert!((d.length() - std::f64::consts::FRAC_1_SQRT_2).abs() < 1e-5);
        assert!(d.z.abs() < 1e-6);
        assert_eq!(darboux(q[0], q[0]), DVec3::ZERO);
    }

    #[test]
    fn a_vertex_within_its_radius_of_a_collider_is_pushed_out() {
        use crate::hair::collider::Shape;
        let (big, r) = (0.1f32, 0.001);
        let shapes = [
            Shape::Sphere {
                centre: Vec3::ZERO,
                radius: big,
            },
            Shape::Capsule {
                a: Vec3::new(0.0, 0.0, -0.3),
                b: Vec3::new(0.0, 0.0, 0.3),
                radius: big,
            },
        ];
        for shape in shapes {
            let cols = [Collider {
                shape,
                linear_velocity: Vec3::ZERO,
                angular_velocity: Vec3::ZERO,
                mesh: None,
                surface: None,
            }];
            // A strand lying on the surface, its tip half its radius too deep.
            let y = big as f64 + 0.5 * r;
            let pts = [DVec3::new(-0.004, y, 0.0), DVec3::new(0.0, y, 0.0)];
            let mat = RodMaterial {
                young_modulus: 1e9,
                shear_modulus: 4e8,
                density: 1000.0,
            };
            let mut rod = Rod::new(&pts, &[r; 2], &mat, true);
            let env = StepEnv {
                colliders: &cols,
                ..StepEnv::default()
            };
            CosseratSolver::default().step(&mut rod, &env, 1e-3, 1);
            let gap = cols[0].signed_distance(rod.x[1].as_vec3()) as f64 - r;
            assert!(gap.abs() < 1e-6, "{shape:?}: gap {gap}");
        }
    }

    #[test]
    fn an_unloaded_rod_stays_at_rest() {
        let pts: Vec<DVec3> = (0..10)
            .map(|i| DVec3::new(0.01 * i as f64, 0.002 * (i * i) as f64, 0.0))
            .collect();
        let mat = RodMaterial {
            young_modulus: 1e9,
            shear_modulus: 4e8,
            density: 1000.0,
        };
        let mut rod = Rod::new(&pts, &[0.001; 10], &mat, true);
        let mut s = CosseratSolver::default();
        for _ in 0..200 {
            s.step(&mut rod, &StepEnv::default(), 1e-3, 1);
        }
        let err = rod
            .x
            .iter()
            .zip(&pts)
            .map(|(a, b)| a.distance(*b))
            .fold(0.0f64, f64::max);
        assert!(err < 1e-6, "drift {err}");
    }

    #[test]
    fn two_rods_refined_side_by_side_are_each_rod_refined_alone() {
        // Two curved strands of different lengths under gravity, their
        // roots clamped where they are.
        let mat = RodMaterial {
            young_modulus: 1e9,
            shear_modulus: 4e8,
            density: 1000.0,
        };
        let rod = |n: usize, bend: f64| {
            let pts: Vec<DVec3> = (0..n)
                .map(|i| DVec3::new(0.01 * i as f64, bend * (i * i) as f64, 0.0))
                .collect();
            let mut rod = Rod::new(&pts, &vec![0.001; n], &mat, true);
            rod.make_sag_free(DVec3::new(0.0, -9.81, 0.0));
            let env = StepEnv {
                gravity: DVec3::new(0.0, -9.81, 0.0),
                damping: 40.0,
                root: Some((pts[0], rod.root_frame.unwrap_or(DQuat::IDENTITY))),
                ..StepEnv::default()
            };
            (rod, env)
        };
        let ((mut a, env_a), (mut b, env_b)) = (rod(12, 0.002), rod(7, -0.003));
        let (mut alone_a, mut alone_b) = (a.clone(), b.clone());
        alone_a.refine_sag_free(&env_a, 1e-3, 2, 40, 2);
        alone_b.refine_sag_free(&env_b, 1e-3, 2, 40, 2);
        Rod::refine_sag_free_pair((&mut a, &env_a), (&mut b, &env_b), 1e-3, 2, 40, 2);
        for (pair, alone) in [(&a, &alone_a), (&b, &alone_b)] {
            assert_eq!(pair.rest_darboux, alone.rest_darboux);
            assert_eq!(pair.root_rest, alone.root_rest);
        }
        // The refinement did something.
        assert_ne!(a.rest_darboux, rod(12, 0.002).0.rest_darboux);
    }
}
