//! The pyro solver: [`PyroSolver::step`] lists the stages of one substep in
//! order (Mantaflow style); [`PyroSolver::advance_frame`] picks the substeps
//! from the CFL number and reports the frame.
//!
//! ```
//! use firehair::grid::{Field, Topology, Transform};
//! use firehair::pyro::{PyroParameters, PyroSolver, PyroState, Sources};
//! use firehair::tools::activate::activate_box;
//! use glam::Vec3;
//! let p = PyroParameters { voxel_size: 0.05, ..Default::default() };
//! let mut sources = Sources::empty(Transform::new(0.05, Vec3::ZERO));
//! activate_box(&mut sources.topo, Vec3::splat(-0.1), Vec3::splat(0.1));
//! let mut t = Field::new(&sources.topo, 0.0f32);
//! t.fill(1.0);
//! sources.temperature = Some(t);
//! let mut state = PyroState::new(sources.topo.transform);
//! let mut solver = PyroSolver::new(&p);
//! let r = solver.advance_frame(&mut state, &sources, &[], 0, 1.0 / 24.0).unwrap();
//! assert!(r.active_voxels > 0 && r.max_speed > 0.0); // hot air starts to rise
//! // Per active voxel per substep: the stage's time over the voxels stepped.
//! let per = r.ns_per_voxel_substep.advection * 1e-9;
//! let voxels = r.times.advection / per;
//! let mean = voxels / r.substeps as f64; // active voxels of a mean substep
//! assert!(mean > 0.5 * r.active_voxels as f64 && mean < 2.0 * r.active_voxels as f64);
//! ```

use std::time::Instant;

use glam::Vec3;
use serde::Serialize;

use crate::grid::neighbours::Neighbours;
use crate::grid::par::tile_max;
use crate::grid::Topology;
use crate::pyro::advection::selle2008_maccormack::{advect_scalars, advect_velocity};
use crate::pyro::apply_sources::apply_sources;
use crate::pyro::control_velocity::apply_control;
use crate::pyro::pcg_projection::{self, Projection, ProjectionReport, ProjectionScratch};
use crate::pyro::poisson::Cells;
use crate::pyro::scratch::PyroScratch;
use crate::pyro::sources::Collider;
use crate::pyro::{
    combustion, container, fedkiw2001_vorticity, forces, shaping, strand_confinement,
    PyroParameters, PyroState, SourceMode, Sources,
};

/// Why the pyro run stopped.
#[derive(Debug, Clone, PartialEq, thiserror::Error)]
pub enum PyroError {
    /// A field holds NaN or infinity.
    #[error("pyro: field `{field}` holds a non-finite value at voxel {voxel:?} (frame {frame}, substep {substep}); lower the time step (cfl) or the force strengths")]
    NonFinite {
        /// Field name.
        field: &'static str,
        /// Index-space voxel.
        voxel: [i32; 3],
        /// Frame index.
        frame: u32,
        /// Substep within the frame.
        substep: u32,
    },
    /// The container outgrew `max_active_voxels`.
    #[error("pyro: the container needs {needed} active voxels, over max_active_voxels = {budget} (frame {frame}, substep {substep}); raise it, coarsen voxel_size, shrink bbox_min/bbox_max or set budget_mode = \"clamp\"")]
    Budget {
        /// Voxels the container wanted.
        needed: u64,
        /// The budget.
        budget: u64,
        /// Frame index.
        frame: u32,
        /// Substep within the frame.
        substep: u32,
    },
    /// A stop was requested ([`crate::signals`]) before substep `substep`
    /// of frame `frame`: the state is part-way through that frame.
    #[error("pyro: stopped by a signal at frame {frame}, substep {substep}")]
    Stopped {
        /// Frame index.
        frame: u32,
        /// Substep within the frame.
        substep: u32,
    },
}

/// Wall time of each stage, seconds.
#[derive(Debug, Clone, Copy, Default, PartialEq, Serialize)]
pub struct StageTimes {
    /// Container resize.
    pub container: f64,
    /// Sources.
    pub sources: f64,
    /// Combustion.
    pub combustion: f64,
    /// Advection.
    pub advection: f64,
    /// Forces (buoyancy, vorticity, turbulence, disturbance, shredding, drag, viscosity).
    pub forces: f64,
    /// Control field guidance.
    pub control: f64,
    /// Pressure projection.
    pub projection: f64,
    /// Dissipation, cooling, sharpening.
    pub shaping: f64,
}

impl StageTimes {
    fn add(&mut self, o: &StageTimes) {
        self.container += o.container;
        self.sources += o.sources;
        self.combustion += o.combustion;
        self.advection += o.advection;
        self.forces += o.forces;
        self.control += o.control;
        self.projection += o.projection;
        self.shaping += o.shaping;
    }

    /// Every stage's time multiplied by `k`.
    fn scaled(&self, k: f64) -> StageTimes {
        StageTimes {
            container: self.container * k,
            sources: self.sources * k,
            combustion: self.combustion * k,
            advection: self.advection * k,
            forces: self.forces * k,
            control: self.control * k,
            projection: self.projection * k,
            shaping: self.shaping * k,
        }
    }
}

/// What one substep did.
#[derive(Debug, Clone, Copy, Default, PartialEq, Serialize)]
pub struct StepReport {
    /// Time step, s.
    pub dt: f32,
    /// Tiles after the container resize.
    pub active_tiles: usize,
    /// Active voxels after the resize.
    pub active_voxels: u64,
    /// Pressure solve.
    pub pressure: ProjectionReport,
    /// Largest speed after the step, m/s.
    pub max_speed: f32,
    /// Fuel burned (sum over voxels).
    pub fuel_burned: f64,
    /// Stage times.
    pub times: StageTimes,
}

/// What one frame did (serialised into the run log).
#[derive(Debug, Clone, Default, PartialEq, Serialize)]
pub struct FrameReport {
    /// Frame index.
    pub frame: u32,
    /// Substeps taken.
    pub substeps: u32,
    /// Substep length, s.
    pub dt: f32,
    /// Tiles at the end of the frame.
    pub active_tiles: usize,
    /// Active voxels at the end of the frame.
    pub active_voxels: u64,
    /// Bytes of the state (fields + topology) plus the solver's scratch, per active voxel.
    pub bytes_per_active_voxel: f64,
    /// Bytes of the state.
    pub state_bytes: usize,
    /// Bytes of the solver's scratch.
    pub scratch_bytes: usize,
    /// World bounding box (voxel centres) of the container.
    pub bbox: Option<[[f32; 3]; 2]>,
    /// Stage times summed over the substeps.
    pub times: StageTimes,
    /// Each stage's time per active voxel per substep, in nanoseconds: its
    /// time over the sum of the substeps' active voxels (wall time on all
    /// cores, so the figures of a 2-core run are half a core's).
    pub ns_per_voxel_substep: StageTimes,
    /// CG iterations summed over the substeps.
    pub pressure_iterations: u32,
    /// Largest CG iteration count of a substep.
    pub pressure_iterations_max: u32,
    /// Largest final relative residual of a substep.
    pub pressure_residual: f32,
    /// Largest speed at the end of the frame, m/s.
    pub max_speed: f32,
}

/// The pyro solver. Owns only scratch memory; the state is borrowed.
#[derive(Debug, Clone)]
pub struct PyroSolver {
    params: PyroParameters,
    /// Resize the container before each substep (off: the region is fixed).
    pub resize_container: bool,
    scratch: PyroScratch,
    neighbours: Neighbours,
    cells: Cells,
    projection: ProjectionScratch,
    frame: u32,
    substep: u32,
}

impl PyroSolver {
    /// A solver for these parameters.
    pub fn new(params: &PyroParameters) -> Self {
        let empty = Topology::new(crate::grid::Transform::new(params.voxel_size, Vec3::ZERO));
        Self {
            params: params.clone(),
            resize_container: true,
            scratch: PyroScratch::new(&empty),
            neighbours: Neighbours::default(),
            cells: Cells::default(),
            projection: ProjectionScratch::default(),
            frame: 0,
            substep: 0,
        }
    }

    /// The parameters in use.
    pub fn params(&self) -> &PyroParameters {
        &self.params
    }

    /// Bytes of scratch held.
    pub fn scratch_bytes(&self) -> usize {
        self.scratch.bytes()
            + self.neighbours.bytes()
            + self.cells.bytes()
            + self.projection.bytes()
    }

    /// Largest speed of the state (face vectors), m/s.
    pub fn max_speed(state: &PyroState) -> f32 {
        let v = &state.vel;
        tile_max(&state.topo, |s, _| {
            v.tiles()[s].iter().fold(0.0f32, |m, u| m.max(u.length()))
        })
    }

    /// Advances one frame of `frame_dt` seconds in CFL-chosen substeps.
    pub fn advance_frame(
        &mut self,
        state: &mut PyroState,
        sources: &Sources,
        colliders: &[&dyn Collider],
        frame_index: u32,
        frame_dt: f32,
    ) -> Result<FrameReport, PyroError> {
        let p = &self.params;
        let dx = state.topo.transform.voxel_size;
        // The control pulls the fire toward the strands' velocity (drag keeps
        // it from summing up frame after frame), so the faster of the two
        // sets the CFL, as Mantaflow takes its step from the current speed.
        let control_speed = sources.control_vel.as_ref().map_or(0.0, |c| {
            c.tiles()
                .iter()
                .flat_map(|t| t.iter())
                .fold(0.0f32, |m, u| m.max(u.length()))
        });
        let speed = Self::max_speed(state).max(p.ratio * control_speed);
        let (lo, hi) = (p.min_substeps.min(p.max_substeps), p.max_substeps);
        let wanted = if speed > 0.0 {
            (frame_dt * speed / (p.cfl * dx)).ceil() as u32
        } else {
            1
        };
        let substeps = wanted.clamp(lo, hi);
        let dt = frame_dt / substeps as f32;
        let mut report = FrameReport {
            frame: frame_index,
            substeps,
            dt,
            ..Default::default()
        };
        self.frame = frame_index;
        // The substeps run on a worker thread of the current rayon pool: their
        // hundreds of parallel loops then start in place, instead of each
        // handing its work to the pool and putting the calling thread to
        // sleep until it is done (a futex wake-up per loop).
        let mut voxel_substeps = 0u64;
        rayon::scope(|_| -> Result<(), PyroError> {
            for k in 0..substeps {
                self.substep = k;
                if crate::signals::stop_requested() {
                    return Err(PyroError::Stopped {
                        frame: frame_index,
                        substep: k,
                    });
                }
                let s = self.step(state, sources, colliders, dt)?;
                report.times.add(&s.times);
                voxel_substeps += s.active_voxels;
                report.pressure_iterations += s.pressure.iterations;
                report.pressure_iterations_max =
                    report.pressure_iterations_max.max(s.pressure.iterations);
                report.pressure_residual = report.pressure_residual.max(s.pressure.residual);
                report.max_speed = s.max_speed;
            }
            Ok(())
        })?;
        if voxel_substeps > 0 {
            report.ns_per_voxel_substep = report.times.scaled(1e9 / voxel_substeps as f64);
        }
        self.fill_state(&mut report, state);
        Ok(report)
    }

    /// The report of `state` as frame `frame_index` without stepping it (no
    /// substeps): the shot's start frame, its initial state at t = 0.
    pub fn state_report(&self, state: &PyroState, frame_index: u32) -> FrameReport {
        let mut report = FrameReport {
            frame: frame_index,
            max_speed: Self::max_speed(state),
            ..Default::default()
        };
        self.fill_state(&mut report, state);
        report
    }

    /// The report's fields that describe the state at the end of the frame.
    fn fill_state(&self, report: &mut FrameReport, state: &PyroState) {
        report.active_tiles = state.topo.len();
        report.active_voxels = state.topo.active_voxels();
        report.state_bytes = state.bytes();
        report.scratch_bytes = self.scratch_bytes();
        report.bytes_per_active_voxel = if report.active_voxels > 0 {
            (report.state_bytes + report.scratch_bytes) as f64 / report.active_voxels as f64
        } else {
            0.0
        };
        report.bbox = state
            .topo
            .world_bbox()
            .map(|(a, b)| [a.to_array(), b.to_array()]);
    }

    /// One substep of `dt` seconds: every stage of the solver, in order.
    pub fn step(
        &mut self,
        state: &mut PyroState,
        sources: &Sources,
        colliders: &[&dyn Collider],
        dt: f32,
    ) -> Result<StepReport, PyroError> {
        let mut times = StageTimes::default();
        let mut clock = Instant::now();
        let mut lap = |slot: &mut f64| {
            let now = Instant::now();
            *slot += (now - clock).as_secs_f64();
            clock = now;
        };
        let p = self.params.clone();
        let k = dt / state.topo.transform.voxel_size;

        // 0. Container: activate around matter and sources, retire dead tiles.
        if self.resize_container {
            let wanted =
                container::plan(&p, state, sources, dt).map_err(|e| PyroError::Budget {
                    needed: e.0,
                    budget: e.1,
                    frame: self.frame,
                    substep: self.substep,
                })?;
            container::apply(state, &wanted);
        }
        self.prepare(&state.topo, colliders);
        lap(&mut times.container);

        // 1. Sources: fuel, temperature, density, velocity, each by its mode
        //    (none outside the world box).
        apply_sources(state, sources, dt);
        container::clip_to_box(&p, state);
        lap(&mut times.sources);

        // 2. Combustion: burn hot fuel into heat, flame, soot and expansion.
        let fuel_burned = combustion::combust(&p, state, dt);
        lap(&mut times.combustion);

        // 3. Advection of every field (MacCormack with clamping).
        advect_scalars(
            &state.topo,
            &state.vel,
            &mut [
                &mut state.density,
                &mut state.temperature,
                &mut state.fuel,
                &mut state.flame,
                &mut state.heat,
            ],
            &mut self.scratch,
            k,
            p.advection,
        );
        advect_velocity(
            &state.topo,
            &mut state.vel,
            &mut self.scratch,
            k,
            p.advection,
        );
        lap(&mut times.advection);

        // 4. Forces: buoyancy, turbulence, disturbance, shredding, drag,
        //    viscosity; vorticity confinement.
        forces::apply(&p, state, &mut self.scratch, dt);
        fedkiw2001_vorticity::confine(
            &state.topo,
            &mut state.vel,
            &mut self.scratch,
            p.vorticity,
            dt,
        );
        lap(&mut times.forces);

        // 5. Control field: the strands' velocity steers the fire at `ratio`
        //    (`add`, `max`; `set` comes after the projection, 6b).
        let guide_after_projection = sources.control_mode == SourceMode::Set;
        if !guide_after_projection {
            apply_control(&p, state, sources, &mut self.scratch, dt);
        }
        lap(&mut times.control);

        // 6. Pressure projection to the gas-release divergence target.
        let solve = Projection {
            topo: &state.topo,
            neighbours: &self.neighbours,
            cells: &self.cells,
            colliders,
            target: &state.divergence,
            tolerance: p.pressure_tolerance,
            max_iterations: p.pressure_max_iterations,
            preconditioner: p.pressure_preconditioner,
        };
        let pressure = pcg_projection::project(
            &solve,
            &mut state.vel,
            &mut state.pressure,
            &mut self.scratch,
            &mut self.projection,
        );
        lap(&mut times.projection);

        // 6b. Guided transport (`set`): inside the tubes the fire moves at the
        //     strands' velocity; the next projection sees it as the fire's own.
        if guide_after_projection {
            apply_control(&p, state, sources, &mut self.scratch, dt);
            lap(&mut times.control);
        }

        // 7. Shaping: dissipation, cooling, sharpening; strand confinement
        //    (fire off the hair cools and dies).
        shaping::shape(&p, state, self.scratch.scalar(), dt);
        strand_confinement::confine(&p, state, sources, self.scratch.scalar(), dt);
        // Nothing moved past the world box stays there.
        container::clip_to_box(&p, state);
        lap(&mut times.shaping);

        state.step_index += 1;
        state.time += dt;
        if let Some((field, voxel)) = state.find_non_finite() {
            return Err(PyroError::NonFinite {
                field,
                voxel: voxel.to_array(),
                frame: self.frame,
                substep: self.substep,
            });
        }
        Ok(StepReport {
            dt,
            active_tiles: state.topo.len(),
            active_voxels: state.topo.active_voxels(),
            pressure,
            max_speed: Self::max_speed(state),
            fuel_burned,
            times,
        })
    }

    /// Fits the scratch, neighbour table and cell masks to the topology.
    fn prepare(&mut self, topo: &Topology, colliders: &[&dyn Collider]) {
        self.scratch.fit_to(topo);
        self.neighbours = Neighbours::new(topo);
        self.cells = Cells::classify(topo, &self.neighbours, colliders);
    }
}
