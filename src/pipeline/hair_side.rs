//! The hair side of the shot: on its own thread, one frame ahead of the
//! fire, it steps the hair to each frame's time and builds that frame's
//! control field, fuel source and pyro sources from the strands, handing
//! them to the fire side over a rendezvous channel ([`hair_side`]).
//!
//! ```text
//! hair_side(job, tx):        for frame in first_frame..=frame_end:
//!     strands = hair.advance_to(frame_time(frame))
//!     control, fuel = build(strands);  sources = pyro_sources(scene, control, fuel)
//!     (procedural: fire = ProceduralBuilder::build(strands); control, fuel empty
//!      unless the cache lists them)
//!     tx.send(FrameInputs { frame, strands, sources, colliders, … })
//! ```

use std::time::Instant;

use glam::Vec3;

use super::PipelineError;
use crate::control::{ControlField, ControlFieldBuilder};
use crate::grid::{Topology, Transform};
use crate::hair::character::Collider as CharacterCollider;
use crate::hair::{Crowd, HairError, HairFrame};
use crate::io::output::CacheGrid;
use crate::params::source_mode::SourceMode;
use crate::procedural::{ProceduralBuilder, ProceduralFire};
use crate::pyro::{self, Sources};
use crate::scene::Scene;
use crate::source::{FuelSource, FuelSourceBuilder};

impl pyro::Collider for CharacterCollider {
    fn signed_distance(&self, p: Vec3) -> f32 {
        CharacterCollider::signed_distance(self, p)
    }
    fn velocity(&self, p: Vec3) -> Vec3 {
        self.velocity_at(p)
    }
    fn distance_velocity(&self, p: Vec3) -> (f32, Vec3) {
        CharacterCollider::distance_velocity(self, p)
    }
}

/// The pyro solver's inputs from the fuel source and the control field,
/// each combined by the mode the scene sets (thesis Fig 8.24).
pub fn pyro_sources(scene: &Scene, control: &ControlField, fuel: &FuelSource) -> Sources {
    let mut topo = Topology::new(fuel.topo.transform);
    topo.union(&fuel.topo);
    topo.union(&control.topo);
    if let Some((mask_topo, _)) = &control.mask {
        topo.union(mask_topo);
    }
    let f = &scene.fuel;
    // Every field is built on the sources' own topology, the union.
    let mut s = Sources::empty(fuel.topo.transform);
    s.topo = topo;
    let topo = &s.topo;
    s.fuel = Some(fuel.fuel.copied_onto(&fuel.topo, topo));
    s.temperature = Some(fuel.temperature.copied_onto(&fuel.topo, topo));
    s.density = Some(fuel.density.copied_onto(&fuel.topo, topo));
    s.vel = Some(fuel.vel.copied_onto(&fuel.topo, topo));
    s.fuel_mode = f.fuel_mode;
    s.temperature_mode = f.temperature_mode;
    s.density_mode = f.density_mode;
    s.vel_mode = f.velocity_mode;
    if scene.control.velocity_mode != SourceMode::None {
        s.control_vel = Some(control.vel.copied_onto(&control.topo, topo));
        // The weight is a kernel sum (1–3 inside a tube); the solver wants 0..1.
        let mut w = control.weight.copied_onto(&control.topo, topo);
        for t in w.tiles_mut() {
            for v in t.iter_mut() {
                *v = v.clamp(0.0, 1.0);
            }
        }
        s.control_weight = Some(w);
        s.control_mode = scene.control.velocity_mode;
    }
    if let Some((mask_topo, mask)) = &control.mask {
        s.strand_mask = Some(mask.copied_onto(mask_topo, topo));
    }
    s
}

/// What the hair side hands the fire for one frame.
pub(super) struct FrameInputs {
    pub(super) frame: u32,
    /// The strands at the end of the frame.
    pub(super) hair: HairFrame,
    /// The hair simulation's state at the end of the frame, encoded for a
    /// checkpoint (`None` without checkpoints).
    pub(super) hair_state: Option<Vec<u8>>,
    pub(super) hair_seconds: f64,
    /// `None` in a hair-only run.
    pub(super) fire: Option<FireInputs>,
}

/// A frame's control field, fuel source, the pyro sources combined from
/// them and the character's colliders.
pub(super) struct FireInputs {
    pub(super) control: ControlField,
    pub(super) fuel: FuelSource,
    pub(super) sources: Sources,
    pub(super) colliders: Vec<CharacterCollider>,
    pub(super) control_seconds: f64,
    pub(super) fuel_seconds: f64,
    /// The frame's fire built from the strands (`[procedural] enabled`);
    /// the control field, fuel source and sources are then empty unless
    /// the cache lists `control_vel` or `fuel_source`.
    pub(super) procedural: Option<ProceduralFire>,
}

/// The hair side's builders, each owning its scratch memory.
#[derive(Default)]
struct Builders {
    control: ControlFieldBuilder,
    fuel: FuelSourceBuilder,
    procedural: ProceduralBuilder,
}

impl Builders {
    /// The fire side's inputs of the strands `strands` at time `t` (the
    /// colliders are the caller's); `layout` says whose strands they are
    /// ([`Crowd::layout`]).
    fn build(
        &mut self,
        scene: &Scene,
        strands: &HairFrame,
        layout: &[(u32, usize)],
        transform: Transform,
        t: f32,
    ) -> FireInputs {
        let procedural = scene.procedural.enabled;
        let grids = &scene.output.grids;
        let clock = Instant::now();
        let control = match !procedural || grids.contains(&CacheGrid::ControlVel) {
            true => self.control.build(strands, &scene.control, transform, t),
            false => ControlField::empty(transform),
        };
        let control_seconds = clock.elapsed().as_secs_f64();
        let clock = Instant::now();
        let fuel = match !procedural || grids.contains(&CacheGrid::FuelSource) {
            true => self.fuel.build(strands, &scene.fuel, transform, t),
            false => FuelSource::empty(transform),
        };
        let fuel_seconds = clock.elapsed().as_secs_f64();
        FireInputs {
            sources: match procedural {
                false => pyro_sources(scene, &control, &fuel),
                true => Sources::empty(transform),
            },
            procedural: procedural.then(|| {
                (self.procedural).build_crowd(strands, layout, &scene.procedural, transform)
            }),
            colliders: Vec::new(),
            control,
            fuel,
            control_seconds,
            fuel_seconds,
        }
    }
}

/// What the hair side is asked to do: `transform` is the fire side's, so
/// both sides agree; it starts at `first_frame`.
pub(super) struct HairJob<'a> {
    pub(super) scene: &'a Scene,
    /// The hair at the start.
    pub(super) hair: Crowd,
    pub(super) hair_only: bool,
    pub(super) first_frame: u32,
    pub(super) checkpoints: bool,
    pub(super) transform: Transform,
}

/// The hair side of the shot, in frame order: steps the hair to the end of
/// each frame and builds that frame's sources from the strands. Stops after
/// the first error (which it hands on) or when the fire side hangs up.
/// Frame `f` is the state at [`Crowd::frame_time`]`(f)`, the start
/// frame the groom at t = 0. Stops early on SIGINT/SIGTERM.
pub(super) fn hair_side(
    job: HairJob<'_>,
    to_fire: std::sync::mpsc::SyncSender<Result<FrameInputs, PipelineError>>,
) {
    let HairJob {
        scene,
        mut hair,
        hair_only,
        first_frame,
        checkpoints,
        transform,
    } = job;
    let o = &scene.output;
    let mut builders = Builders::default();
    for frame in first_frame..=o.frame_end {
        if crate::signals::pending().is_some() {
            return;
        }
        let t = hair.frame_time(frame);
        let mut one_frame = || -> Result<FrameInputs, PipelineError> {
            let clock = Instant::now();
            let strands = hair.advance_to(t)?.clone();
            let hair_seconds = clock.elapsed().as_secs_f64();
            let layout = hair.layout();
            let fire = (!hair_only).then(|| builders.build(scene, &strands, &layout, transform, t));
            let fire = fire.map(|mut f| {
                f.colliders = hair.colliders(t);
                f
            });
            if crate::signals::stop_requested() {
                // The builders may have given their work up part-way.
                return Err(HairError::Stopped.into());
            }
            let hair_state = checkpoints
                .then(|| crate::io::checkpoint::state::encode_crowd(&hair.checkpoint_state()));
            Ok(FrameInputs {
                frame,
                hair: strands,
                hair_state,
                hair_seconds,
                fire,
            })
        };
        let inputs = one_frame();
        let failed = inputs.is_err();
        if to_fire.send(inputs).is_err() || failed {
            return;
        }
    }
}
