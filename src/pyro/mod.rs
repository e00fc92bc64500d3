//! The sparse pyro (fire) solver in a dynamically resizing container,
//! steered by the control field.
//!
//! Stage 3: sources → combustion → advection → forces → control field →
//! projection → shaping, per substep (see [`PyroSolver::step`]).
//!
//! Velocity is staggered (MAC): each component sits on the faces it flows
//! through, so divergence and pressure gradient are exact two-point
//! differences and the projection has no checkerboard null space (a
//! collocated grid needs a wide stencil or a filter). The cache and the
//! renderer get cell centres from [`PyroState::cell_centred_vel`].
//!
//! Projection: conjugate gradients ([`pcg_projection`]) on the Poisson
//! problem of [`poisson`] (cells, diagonal, divergence, operator), preconditioned by a
//! multigrid V-cycle (MGPCG, McAdams et al. 2010,
//! [`mcadams2010_multigrid`]) or, selectable, block-Jacobi tile incomplete
//! Cholesky or Jacobi.
//!
//! Memory per allocated voxel (the log's [`FrameReport::bytes_per_active_voxel`]
//! divides the same bytes by the active voxels): state = vel 12 + density,
//! temperature, fuel, flame, heat, divergence, pressure 7×4 = 40 bytes; the
//! solver's scratch is four f32 fields (16 bytes) reused by every stage
//! ([`scratch::PyroScratch`]: advection's backtraced values and corrections,
//! the CG vectors, the force buffers), plus the CG diagonal as bytes (1), per-tile masks and
//! neighbour slots (<0.5 byte/voxel), plus the multigrid's coarse levels
//! (1.7 byte/voxel): ≈ 59.2 bytes while the fields are fitted.
//!
//! ```
//! use firehair::grid::Transform;
//! use firehair::pyro::{PyroParameters, PyroSolver, PyroState, Sources};
//! use glam::Vec3;
//! let params = PyroParameters { voxel_size: 0.1, ..Default::default() };
//! let mut solver = PyroSolver::new(&params);
//! let mut state = PyroState::new(Transform::new(0.1, Vec3::ZERO));
//! let sources = Sources::empty(state.topo.transform);
//! let report = solver.advance_frame(&mut state, &sources, &[], 0, 1.0 / 24.0).unwrap();
//! assert_eq!(report.active_voxels, 0); // nothing burns, nothing is allocated
//! ```

pub mod advection;
mod apply_sources;
pub mod combustion;
pub mod container;
mod control_velocity;
pub mod fedkiw2001_vorticity;
pub mod forces;
pub mod mcadams2010_multigrid;
pub mod parameters;
pub mod pcg_projection;
pub mod poisson;
mod pressure_gradient;
pub mod scratch;
pub mod shaping;
pub mod solver;
pub mod sources;
pub mod state;
pub mod strand_confinement;

pub use parameters::{BudgetMode, GuideMode, Preconditioner, PyroParameters, Scheme};
pub use solver::{FrameReport, PyroError, PyroSolver, StageTimes, StepReport};
pub use sources::{CapsuleCollider, Collider, SourceMode, Sources, SphereCollider};
pub use state::PyroState;
