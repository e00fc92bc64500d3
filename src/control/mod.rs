//! The hair-driven velocity control field (thesis §7.2, §8.2, Fig 8.16).
//!
//! Stage 2a: strands → resampled, scattered point cloud with velocities
//! ([`wang2016_scatter`]) → sparse averaged `vel` field
//! ([`average_splat`]) that steers the fire along the hair. The field is
//! rebuilt from the current strands on every call and allocates tiles only
//! where it is non-zero.
//!
//! Cost (so the pyro stage can choose to call it per substep or per
//! frame): linear in the number of scattered points — `samples` per strand,
//! more when `point_distance` asks for a denser cloud — with two parts:
//! the scatter and the splat (8 voxels tested per point, the 2 × 2 × 2
//! block around it, at the default `sample_distance`), plus one curl-noise
//! evaluation per voxel of the field (skipped when `noise_amplitude = 0`):
//! the noise is added where the points are averaged, at the centroid of
//! the points a voxel sees ([`wang2016_scatter::VoxelNoise`]), about 20
//! points a voxel on the default shot. `benches/control_field.rs` measures
//! it.
//!
//! ```
//! use firehair::control::{ControlFieldBuilder, ControlParameters};
//! use firehair::grid::Transform;
//! use firehair::hair::strand::{HairFrame, Strand};
//! use glam::{IVec3, Vec3};
//! let strand = Strand {
//!     points: vec![Vec3::ZERO, Vec3::Y * 0.35],
//!     velocities: vec![Vec3::ZERO; 2],
//!     radius: 0.001,
//! };
//! let frame = HairFrame { time: 0.0, strands: vec![strand] };
//! let params = ControlParameters { noise_amplitude: 0.0, ..Default::default() };
//! let mut builder = ControlFieldBuilder::new();
//! let field = builder.build(&frame, &params, Transform::new(0.01, Vec3::ZERO), 0.0);
//! // On the strand the field points up it, at velocity_scale.
//! let v = field.vel.get(&field.topo, IVec3::new(0, 10, 0));
//! assert!((v - Vec3::Y).length() < 1e-5);
//! // Far away it is zero and no tile exists there.
//! assert_eq!(field.vel.get(&field.topo, IVec3::new(20, 10, 0)), Vec3::ZERO);
//! ```

pub mod average_splat;
pub mod parameters;
pub mod strand_mask;
pub mod wang2016_scatter;

use glam::Vec3;
use rayon::prelude::*;

pub use parameters::ControlParameters;

use crate::grid::{Field, Topology, Transform};
use crate::hair::strand::HairFrame;
use crate::tools::tile_bins::{TileBins, TileRuns};
use wang2016_scatter::{scatter_strand, ControlPoint, Profile, Scratch, VoxelNoise};

/// The control field on its own sparse topology (the pyro lattice).
#[derive(Debug, Clone)]
pub struct ControlField {
    /// Tiles where the field is non-zero (active mask = voxels with weight).
    pub topo: Topology,
    /// Average velocity of the points reaching each voxel (m/s): the
    /// `control_vel` debug grid.
    pub vel: Field<Vec3>,
    /// Sum of kernel weights of those points (0 outside the tubes).
    pub weight: Field<f32>,
    /// The strand mask ([`strand_mask`]): 0 in the tubes, 1 away from every
    /// strand, on its own topology (background 1).
    pub mask: Option<(Topology, Field<f32>)>,
}

impl ControlField {
    /// A field with no tiles (no strands) on the lattice of `transform`.
    pub fn empty(transform: Transform) -> Self {
        let topo = Topology::new(transform);
        Self {
            vel: Field::new(&topo, Vec3::ZERO),
            weight: Field::new(&topo, 0.0),
            mask: None,
            topo,
        }
    }
}

/// Builds control fields, owning the scratch memory reused between calls.
#[derive(Debug, Default)]
pub struct ControlFieldBuilder {
    per_strand: Vec<Vec<ControlPoint>>,
    scratch: Vec<Scratch>,
    points: Vec<ControlPoint>,
    bins: TileBins,
    runs: TileRuns,
}

impl ControlFieldBuilder {
    /// A builder with empty scratch memory.
    pub fn new() -> Self {
        Self::default()
    }

    /// The control field of `frame`'s strands at `time` (s, animates the
    /// curl noise) on the lattice of `transform`. Strands with under two
    /// points, zero length or non-finite coordinates contribute nothing.
    pub fn build(
        &mut self,
        frame: &HairFrame,
        params: &ControlParameters,
        transform: Transform,
        time: f32,
    ) -> ControlField {
        let n = frame.strands.len();
        let profile = Profile::new(params);
        self.per_strand.resize_with(n, Vec::new);
        self.scratch.resize_with(n, Scratch::default);
        self.per_strand
            .par_iter_mut()
            .zip(self.scratch.par_iter_mut())
            .zip(frame.strands.par_iter().enumerate())
            .for_each(|((out, scratch), (i, strand))| {
                out.clear();
                scatter_strand(strand, i, params, &profile, scratch, out);
            });
        self.points.clear();
        for s in &self.per_strand {
            self.points.extend_from_slice(s);
        }
        let mut field = average_splat::splat_average(
            &self.points,
            transform,
            params.sample_distance,
            VoxelNoise::of(params, time).as_ref(),
            &mut self.runs,
        );
        let polylines: Vec<&[Vec3]> = frame.strands.iter().map(|s| s.points.as_slice()).collect();
        field.mask = Some(strand_mask::strand_mask(
            &polylines,
            params,
            transform,
            &mut self.bins,
        ));
        field
    }

    /// The point cloud of the last build, strand by strand (for display
    /// and tests).
    pub fn points(&self) -> &[ControlPoint] {
        &self.points
    }
}
