//! The hair stage's driver: grooms the strands onto the character, turns
//! each into a Cosserat rod ([`super::kugelstadt2016_cosserat`]) and steps
//! them with the character's motion, frame by frame.
//!
//! Frame `f` is at time `(f − frame_start) / fps`
//! ([`crate::hair::frame_clock::frame_time`]): the start frame is the groom (after
//! its sag-free settle) at time 0. Each frame is [`substeps_per_frame`] solver substeps, for
//! strands of any number of vertices. Strands are
//! independent, so they are stepped in parallel with bit-identical results
//! for any thread count.
//!
//! Output per frame (see [`HairSimulation::write_frame`]):
//! - `<dir>/<name>_hair.<frame:04>.obj`: the strands as two-vertex `l`
//!   segments (one `o strandK` per strand, vertices root first);
//! - `<dir>/<name>_hair.<frame:04>.json`: the velocity sidecar,
//!   `{"frame": f, "time": s, "strands": [{"radius": m, "velocities": [[vx, vy, vz], …]}, …]}`,
//!   metres per second, one entry per OBJ vertex in the same order.
//!
//! ```
//! use firehair::hair::{HairSimulation, HairSections};
//! use firehair::hair::{CharacterParameters, GroomParameters, HairParameters};
//! let groom = GroomParameters { strands: 2, ..Default::default() };
//! let hair = HairParameters { divisions: 8, ..Default::default() };
//! let character = CharacterParameters::default();
//! let sections = HairSections {
//!     character: &character,
//!     groom: &groom,
//!     hair: &hair,
//!     name: "shot",
//!     fps: 24.0,
//!     frame_start: 1,
//!     frame_end: 2,
//!     shot: &Default::default(),
//!     placement: Default::default(),
//! };
//! let mut sim = HairSimulation::new(sections).unwrap();
//! let t = sim.frame_time(2);
//! let frame = sim.advance_to(t).unwrap();
//! assert_eq!(frame.strands.len(), 2);
//! assert!((frame.time - 1.0 / 24.0).abs() < 1e-6);
//! ```

use std::path::Path;
use std::sync::Arc;

use glam::{DQuat, DVec3};
use rayon::prelude::*;

use super::character::Character;
pub use super::error::HairError;
use super::error::{GivenHairError, GroomError};
use super::frame_files::write_hair_frame;
use super::given::{given_key, GivenHair};
use super::groom::{groom, groom_body, groom_curves};
use super::kugelstadt2016_cosserat::{CosseratSolver, StepEnv};
use super::mesh_sdf::MeshSdf;
use super::parameters::{HairParameters, HairSections, Scalp};
use super::rod::{Rod, RodMaterial};
pub use super::rod_health::{
    drape_out, rod_instability, MAX_HAIR_REACH, MAX_HAIR_SPEED, MAX_SOLVE_STRAIN,
};
use super::strand::{HairFrame, Strand};
use crate::body::{Body, RootBinding};
use crate::files::obj::ObjData;

/// How long each sag-free pass settles a strand (s), with the head still and
/// damping 40/s. 0.2 s leaves the default groom as still as 0.4 s did: held
/// still for 48 frames its tips drift 0.019 mm with either (0.048 mm at
/// 0.15 s), and a run's start takes half as long.
const SAG_FREE_SETTLE_SECONDS: f64 = 0.2;

/// Why the substep just taken made a strand unstable, if it did: the solve
/// moved a segment by more than [`MAX_SOLVE_STRAIN`] (which the strain
/// limit would hide), or the rod's state is unhealthy.
fn substep_failure(solver: &CosseratSolver, rod: &Rod) -> Option<String> {
    let strain = solver.strain_report();
    if strain.worst > MAX_SOLVE_STRAIN {
        return Some(format!(
            "the rod solve changed segment {} by {:.0}% of its length in one substep \
             (the strain limit would hide it)",
            strain.worst_segment,
            100.0 * strain.worst
        ));
    }
    rod_instability(rod)
}

/// Solver substeps per frame: `hair.substeps`, whatever the vertices per
/// strand, so the hair stage's work grows linearly with `hair.divisions`.
///
/// Until the direct rod solve, the rule was `substeps · (segments / 15)²`:
/// the solver that took stretch and bend in turn had a fixed point that bends
/// with compliance `α + w·h²`, and `w·h²/α ∝ h²/l⁴` for segment length `l`,
/// so finer strands needed `h ∝ l²` to stay stable and stiff (the cube of the
/// vertices in work: 74× at 64 vertices, 607× at 128). The direct solve
/// ([`super::deul2018_direct_rod`]) meets every constraint of the rod
/// together with the physical compliance `α` at any substep. Measured at the
/// default substeps: a clamped 64-vertex strand droops like the elastica
/// within 0.5 % for Γ 0.8–10 (`tests/hair_stiff.rs`); every shipped look runs
/// stably at 64 and 128 vertices; the 64-vertex dance swings like the
/// 16-vertex one (`tests/hair_divisions.rs`); and a 64-vertex strand costs
/// 3.4–3.8 times a 16-vertex one.
pub fn substeps_per_frame(hp: &HairParameters) -> u64 {
    hp.substeps.max(1) as u64
}

/// Cells of the head mesh's signed-distance grid along the mesh's longest
/// side (a 0.25 m head: 4 mm cells).
pub const HEAD_MESH_CELLS: u32 = 64;

/// The character of `scene`; with `groom.scalp = "mesh"` (and
/// `groom.mesh_collider`) its head collides as the mesh's signed-distance
/// grid instead of the head sphere.
pub fn character_of(sections: &HairSections) -> Result<Character, HairError> {
    let character = Character::new(sections.character)?.with_placement(sections.placement);
    if let Some(body) = super::character::body_of(sections)? {
        if sections.groom.scalp == Scalp::Mesh {
            return Err(HairError::MeshScalpWithBody);
        }
        return Ok(character.with_body(body));
    }
    let g = sections.groom;
    // Without a mesh file the groom reports what is missing.
    if g.scalp != Scalp::Mesh || !g.mesh_collider || g.mesh.is_empty() {
        return Ok(character);
    }
    let obj = ObjData::load(Path::new(&g.mesh))?;
    let sdf = MeshSdf::build(&obj.vertices, &obj.triangles, HEAD_MESH_CELLS).map_err(|source| {
        HairError::HeadMeshCollider {
            mesh: g.mesh.clone(),
            source,
        }
    })?;
    Ok(character.with_head_mesh(Arc::new(sdf)))
}

/// The given hair of the shot, if it names one; it needs the body it was
/// simulated on.
fn given_of(
    sections: &HairSections,
    character: &Character,
) -> Result<Option<GivenHair>, HairError> {
    let Some(key) = given_key(sections) else {
        return Ok(None);
    };
    if character.body().is_none() {
        return Err(GivenHairError::WithoutBody { key }.into());
    }
    GivenHair::load(sections).map(Some)
}

/// With a body, each root (rest position and frame) bound to its triangle.
fn bindings_of(character: &Character, roots: &[(DVec3, DQuat)]) -> Option<Vec<RootBinding>> {
    let body = character.body()?;
    Some(
        roots
            .iter()
            .map(|(p, q)| body.bind(p.as_vec3(), q.as_quat()))
            .collect(),
    )
}

/// The evolving state of a [`HairSimulation`], for checkpoints.
#[derive(Debug, Clone, PartialEq)]
pub struct HairCheckpoint {
    /// Every rod, state and rest shape.
    pub rods: Vec<Rod>,
    /// Root position and root frame in character space, per strand.
    pub roots: Vec<(DVec3, DQuat)>,
    /// Substeps taken since time 0.
    pub steps_done: u64,
}

/// The hair simulation of one scene.
#[derive(Debug, Clone)]
pub struct HairSimulation {
    params: HairParameters,
    character: Character,
    rods: Vec<Rod>,
    solvers: Vec<CosseratSolver>,
    /// Root position and root frame in character space, per strand.
    roots: Vec<(DVec3, DQuat)>,
    /// With a body, each root bound to its scalp triangle (from `roots`).
    bindings: Option<Vec<RootBinding>>,
    /// Hair simulated elsewhere: the strands of every frame, no rods.
    given: Option<Arc<GivenHair>>,
    name: String,
    fps: f64,
    frame_start: u32,
    h: f64,
    substeps: u64,
    steps_done: u64,
    frame: HairFrame,
}

impl HairSimulation {
    /// Grooms and prepares the strands of a scene's hair `sections`.
    pub fn new(sections: HairSections) -> Result<Self, HairError> {
        let character = character_of(&sections)?;
        if let Some(given) = given_of(&sections, &character)? {
            return Ok(Self::of_given(sections, character, given, 0));
        }
        let hp = sections.hair;
        let strands = match character.body() {
            Some(body) if !sections.shot.groom_curves.is_empty() => {
                let curves = crate::body::load_curves(
                    sections.shot,
                    "shot.groom_curves",
                    sections.fps,
                    body.rest_frame(),
                    body.rest_frame(),
                )?;
                groom_curves(&curves, hp, body, sections.fps)
            }
            None if !sections.shot.groom_curves.is_empty() => Err(GroomError::CurvesWithoutBody),
            Some(body) => groom_body(sections.groom, hp, body),
            None => groom(
                sections.groom,
                hp,
                sections.character.head_centre,
                sections.character.head_radius,
            ),
        }?;
        let fps = sections.fps as f64;
        let substeps = substeps_per_frame(hp);
        let h = 1.0 / (fps * substeps as f64);
        let pose = character.pose(0.0);
        let mat = RodMaterial {
            young_modulus: hp.young_modulus as f64,
            shear_modulus: hp.shear_modulus as f64,
            density: hp.density as f64,
        };
        let rot = pose.rotation.as_dquat();
        let colliders0 = character.colliders(0.0);
        // Strands settle independently: in parallel, collected in strand order.
        let mut settling: Vec<(Rod, StepEnv)> = strands
            .par_iter()
            .map(|s| {
                let n = s.points.len();
                let radius: Vec<f64> = (0..n)
                    .map(|i| {
                        (hp.thickness * hp.thickness_profile.eval(i as f32 / (n - 1).max(1) as f32))
                            as f64
                    })
                    .collect();
                let mut world: Vec<DVec3> =
                    s.points.iter().map(|p| pose.point(*p).as_dvec3()).collect();
                drape_out(&mut world, &radius, &colliders0);
                let mut rod = Rod::new(&world, &radius, &mat, true);
                if hp.sag_free {
                    rod.make_sag_free(hp.gravity.as_dvec3());
                }
                // Settle with the head still and strong damping (the fixed
                // point does not depend on damping), then correct the rest.
                let env = StepEnv {
                    gravity: hp.gravity.as_dvec3(),
                    damping: 40.0,
                    root: Some((world[0], rod.root_frame.unwrap_or(DQuat::IDENTITY))),
                    ..StepEnv::default()
                };
                (rod, env)
            })
            .collect();
        if hp.sag_free {
            // Two strands a task, their settling substeps side by side.
            let steps = (SAG_FREE_SETTLE_SECONDS / h) as u32;
            let (iterations, passes) = (hp.iterations, hp.sag_free_passes);
            settling.par_chunks_mut(2).for_each(|pair| match pair {
                [(a, env_a), (b, env_b)] => {
                    Rod::refine_sag_free_pair((a, env_a), (b, env_b), h, iterations, steps, passes)
                }
                [(a, env)] => a.refine_sag_free(env, h, iterations, steps, passes),
                _ => {}
            });
        }
        let (roots, rods): (Vec<(DVec3, DQuat)>, Vec<Rod>) = (strands.iter().zip(settling))
            .map(|(s, (rod, _))| {
                let frame = rod.root_frame.unwrap_or(DQuat::IDENTITY);
                ((s.points[0].as_dvec3(), rot.conjugate() * frame), rod)
            })
            .unzip();
        if crate::signals::stop_requested() {
            return Err(HairError::Stopped); // the settling was given up
        }
        let solvers = vec![CosseratSolver::default(); rods.len()];
        let bindings = bindings_of(&character, &roots);
        let mut sim = HairSimulation {
            params: hp.clone(),
            character,
            rods,
            solvers,
            roots,
            bindings,
            given: None,
            name: sections.name.to_string(),
            fps,
            frame_start: sections.frame_start,
            h,
            substeps,
            steps_done: 0,
            frame: HairFrame {
                time: 0.0,
                strands: Vec::new(),
            },
        };
        sim.frame = sim.snapshot();
        Ok(sim)
    }

    /// What evolves from frame to frame (what a checkpoint keeps): the
    /// rods, their root anchors and the substeps taken. The solvers hold
    /// only scratch, and the rest follows from the scene.
    pub fn checkpoint_state(&self) -> HairCheckpoint {
        HairCheckpoint {
            rods: self.rods.clone(),
            roots: self.roots.clone(),
            steps_done: self.steps_done,
        }
    }

    /// The simulation of a scene's hair `sections` continued from `state`
    /// (see [`Self::checkpoint_state`]); it steps on exactly as the one that
    /// saved it would have.
    pub fn from_checkpoint(
        sections: HairSections,
        state: HairCheckpoint,
    ) -> Result<Self, HairError> {
        let character = character_of(&sections)?;
        if let Some(given) = given_of(&sections, &character)? {
            return Ok(Self::of_given(sections, character, given, state.steps_done));
        }
        if state.rods.len() != state.roots.len() {
            return Err(HairError::CheckpointRoots {
                rods: state.rods.len(),
                roots: state.roots.len(),
            });
        }
        let fps = sections.fps as f64;
        let substeps = substeps_per_frame(sections.hair);
        let bindings = bindings_of(&character, &state.roots);
        let mut sim = HairSimulation {
            params: sections.hair.clone(),
            character,
            solvers: vec![CosseratSolver::default(); state.rods.len()],
            rods: state.rods,
            roots: state.roots,
            bindings,
            given: None,
            name: sections.name.to_string(),
            fps,
            frame_start: sections.frame_start,
            h: 1.0 / (fps * substeps as f64),
            substeps,
            steps_done: state.steps_done,
            frame: HairFrame {
                time: 0.0,
                strands: Vec::new(),
            },
        };
        sim.frame = sim.snapshot();
        Ok(sim)
    }

    /// The simulation of given hair: no rods, the frames are the curves'.
    fn of_given(
        sections: HairSections,
        character: Character,
        given: GivenHair,
        steps_done: u64,
    ) -> Self {
        let fps = sections.fps as f64;
        let substeps = substeps_per_frame(sections.hair);
        let time = (steps_done as f64 / (fps * substeps as f64)) as f32;
        // Frames were checked at load: the start frame's curves exist.
        let frame = given.frame_at(time).unwrap_or(HairFrame {
            time,
            strands: Vec::new(),
        });
        HairSimulation {
            params: sections.hair.clone(),
            character,
            rods: Vec::new(),
            solvers: Vec::new(),
            roots: Vec::new(),
            bindings: None,
            given: Some(Arc::new(given)),
            name: sections.name.to_string(),
            fps,
            frame_start: sections.frame_start,
            h: 1.0 / (fps * substeps as f64),
            substeps,
            steps_done,
            frame,
        }
    }

    /// Whether the hair is given (simulated elsewhere), not simulated here.
    pub fn is_given(&self) -> bool {
        self.given.is_some()
    }

    /// Solver substeps per frame, [`substeps_per_frame`] of the parameters.
    pub fn substeps_per_frame(&self) -> u64 {
        self.substeps
    }

    /// Time (s) of a frame number: [`crate::hair::frame_clock::frame_time`],
    /// so the start frame is the groom at t = 0.
    pub fn frame_time(&self, frame: u32) -> f32 {
        crate::hair::frame_clock::frame_time(self.frame_start, self.fps as f32, frame)
    }

    /// The character the hair grows on.
    pub fn character(&self) -> &Character {
        &self.character
    }

    /// With a body, each strand's root binding to its scalp triangle.
    pub fn root_bindings(&self) -> Option<&[RootBinding]> {
        self.bindings.as_deref()
    }

    /// The rods (read-only), for diagnostics.
    pub fn rods(&self) -> &[Rod] {
        &self.rods
    }

    /// Simulation time reached (s).
    pub fn time(&self) -> f64 {
        self.steps_done as f64 * self.h
    }

    /// Strands in the current state.
    pub fn strand_count(&self) -> usize {
        self.frame.strands.len()
    }

    /// The current state.
    pub fn frame(&self) -> HairFrame {
        self.frame.clone()
    }

    /// Steps until `time` (rounded to whole substeps) and returns the state there.
    pub fn advance_to(&mut self, time: f32) -> Result<&HairFrame, HairError> {
        let target = (time as f64 / self.h).round().max(0.0) as u64;
        if target < self.steps_done {
            return Err(HairError::Backwards {
                from: self.time() as f32,
                to: time,
            });
        }
        if let Some(given) = &self.given {
            self.steps_done = target;
            self.frame = given.frame_at(self.time() as f32)?;
            return Ok(&self.frame);
        }
        self.substeps(target - self.steps_done)?;
        self.frame = self.snapshot();
        Ok(&self.frame)
    }

    /// `count` substeps of every strand; fails at the first substep where a
    /// strand became unstable. Strands only meet the body, never each other,
    /// so each strand runs all its substeps in one parallel task (one rayon
    /// pass per call, not two per substep); the body's pose and colliders
    /// are found once per substep for all strands.
    fn substeps(&mut self, count: u64) -> Result<(), HairError> {
        let h = self.h;
        let p = &self.params;
        let iterations = p.iterations;
        // Per substep: colliders, reference motion and pose at its end,
        // and with a body every root where the skin carries it.
        let bodies: Vec<_> = (1..=count)
            .take_while(|_| !crate::signals::stop_requested())
            .map(|k| {
                let t1 = ((self.steps_done + k) as f64 * h) as f32;
                let (v0, w0) = self.character.velocity(t1);
                let pose = self.character.pose(t1);
                let colliders = self.character.colliders(t1);
                let anchors = self.bindings.as_ref().map(|b| {
                    let on = colliders[0].surface.as_ref().expect("a body's collider");
                    b.iter()
                        .map(|b| {
                            let (p, q) = Body::anchor(&on.surface, on.s, b);
                            (p.as_dvec3(), q.as_dquat())
                        })
                        .collect::<Vec<_>>()
                });
                (
                    colliders,
                    (v0.as_dvec3(), w0.as_dvec3()),
                    pose.rotation.as_dquat(),
                    pose.translation.as_dvec3(),
                    anchors,
                )
            })
            .collect();
        // Strands go in pairs, their rod solves side by side
        // (`CosseratSolver::step_pair`); each strand's values are its own.
        let pairs: Vec<[Option<(u64, String)>; 2]> = self
            .rods
            .par_chunks_mut(2)
            .zip(self.solvers.par_chunks_mut(2))
            .zip(self.roots.par_chunks(2))
            .enumerate()
            .map(|(pair, ((rods, solvers), roots))| {
                let mut failed: [Option<(u64, String)>; 2] = [None, None];
                for (k, (colliders, reference, rot, tr, anchors)) in bodies.iter().enumerate() {
                    if crate::signals::stop_requested() {
                        return [None, None]; // given up below
                    }
                    let env = |i: usize| {
                        let (pos, frame) = roots[i];
                        let root = match anchors {
                            Some(a) => a[2 * pair + i],
                            None => (*tr + *rot * pos, (*rot * frame).normalize()),
                        };
                        StepEnv {
                            gravity: p.gravity.as_dvec3(),
                            wind: p.wind.as_dvec3(),
                            drag: p.drag as f64,
                            damping: p.damping as f64,
                            friction: p.friction as f64,
                            colliders,
                            root: Some(root),
                            reference: *reference,
                            max_strain: p.max_strain as f64,
                        }
                    };
                    let live = [0, 1].map(|i| i < rods.len() && failed[i].is_none());
                    match (&mut *rods, &mut *solvers, live) {
                        ([ra, rb], [sa, sb], [true, true]) => CosseratSolver::step_pair(
                            (sa, ra, &env(0)),
                            (sb, rb, &env(1)),
                            h,
                            iterations,
                        ),
                        _ => {
                            for i in (0..2).filter(|&i| live[i]) {
                                solvers[i].step(&mut rods[i], &env(i), h, iterations);
                            }
                        }
                    }
                    for i in (0..2).filter(|&i| live[i]) {
                        failed[i] = substep_failure(&solvers[i], &rods[i]).map(|r| (k as u64, r));
                    }
                    if !(0..rods.len()).any(|i| failed[i].is_none()) {
                        break;
                    }
                }
                failed
            })
            .collect();
        let failures: Vec<Option<(u64, String)>> =
            pairs.into_iter().flatten().take(self.rods.len()).collect();
        if crate::signals::stop_requested() {
            // The strands stopped at different substeps: the state is given up.
            return Err(HairError::Stopped);
        }
        // The earliest unstable substep, the lowest strand there (deterministic).
        let first = failures
            .into_iter()
            .enumerate()
            .filter_map(|(strand, f)| f.map(|(k, reason)| (k, strand, reason)))
            .min_by_key(|&(k, strand, _)| (k, strand));
        match first {
            None => {
                self.steps_done += count;
                Ok(())
            }
            Some((k, strand, reason)) => {
                self.steps_done += k + 1;
                let time = self.time();
                // Substeps (k − 1)·n + 1 ..= k·n lead from frame start + k − 1
                // to frame start + k (whole substeps: no rounding of the time).
                let frame = self.frame_start + self.steps_done.div_ceil(self.substeps) as u32;
                Err(HairError::Unstable {
                    strand,
                    frame,
                    time,
                    reason,
                })
            }
        }
    }

    fn snapshot(&self) -> HairFrame {
        HairFrame {
            time: self.time() as f32,
            strands: self
                .rods
                .iter()
                .map(|r| Strand {
                    points: r.x.iter().map(|p| p.as_vec3()).collect(),
                    velocities: r.v.iter().map(|v| v.as_vec3()).collect(),
                    radius: r.radius.first().copied().unwrap_or(0.0) as f32,
                })
                .collect(),
        }
    }

    /// Writes the current state as `<dir>/<name>_hair.<frame:04>.obj` and its
    /// velocity sidecar `.json` (format in the module doc), atomically.
    pub fn write_frame(&self, dir: &Path, frame: u32) -> Result<(), HairError> {
        write_hair_frame(dir, &self.name, frame, &self.frame)
    }
}
