//! The solver's scalar scratch: four `f32` fields on the state's topology
//! that the stages of a substep borrow in turn, each under the names of
//! what it keeps there: advection's backtraced values and corrections
//! ([`AdvectFields`]), the forces', viscosity's, vorticity's and control's
//! vector by component ([`PyroScratch::components_mut`]), the CG vectors of
//! the projection ([`CgFields`]), and one field for shaping and strand
//! confinement ([`PyroScratch::scalar`]).
//!
//! Advection swaps its results into the state, so the four buffers move
//! between the state's fields and the scratch; they all live on the state's
//! topology ([`PyroScratch::fit_to`] lays them out for it each substep).
//!
//! ```
//! use firehair::grid::{Topology, Transform};
//! use firehair::pyro::scratch::{CgFields, PyroScratch};
//! use glam::{IVec3, Vec3};
//! let mut topo = Topology::new(Transform::new(0.1, Vec3::ZERO));
//! let mut scratch = PyroScratch::new(&topo);
//! topo.insert_tiles([IVec3::ZERO]);
//! scratch.fit_to(&topo);
//! let CgFields { residual, product, .. } = scratch.cg();
//! residual.fill(1.0);
//! product.fill(2.0);
//! let [x, _, _] = scratch.components(); // the residual's field, by another name
//! assert_eq!(x.get(&topo, IVec3::ZERO), 1.0);
//! assert_eq!(scratch.bytes(), 4 * 512 * 4);
//! ```

use crate::grid::{Field, Topology};
use crate::pyro::state::fit;

/// Four scalar fields of scratch. Each stage takes them through the view
/// that names its roles; which buffer a role uses is fixed here.
#[derive(Debug, Clone)]
pub struct PyroScratch {
    a: Field<f32>,
    b: Field<f32>,
    c: Field<f32>,
    d: Field<f32>,
}

/// Advection's four fields ([`crate::pyro::advection::selle2008_maccormack`]):
/// the backward pass writes φ̂ of up to three lattices into `hat`, and the
/// MacCormack correction the first φⁿ⁺¹ into `next` (semi-Lagrangian, with
/// nothing to correct, takes a fourth lattice's φ̂ there). As a value is
/// spent or swapped into the state its field takes the next role; the code
/// names each role as it goes.
pub struct AdvectFields<'a> {
    /// φ̂ of the first three lattices of a group.
    pub hat: [&'a mut Field<f32>; 3],
    /// The first corrected value (a fourth φ̂ in a semi-Lagrangian group).
    pub next: &'a mut Field<f32>,
}

/// The conjugate-gradient vectors of the pressure projection
/// ([`crate::pyro::pcg_projection::project`]).
pub struct CgFields<'a> {
    /// r = b − A·p.
    pub residual: &'a mut Field<f32>,
    /// d, the search direction (the previous one until it is updated).
    pub direction: &'a mut Field<f32>,
    /// z = M⁻¹·r, the preconditioned residual.
    pub preconditioned: &'a mut Field<f32>,
    /// A·d, the operator applied to the direction.
    pub product: &'a mut Field<f32>,
}

impl PyroScratch {
    /// Four fields of zeros on `topo`.
    pub fn new(topo: &Topology) -> Self {
        let z = || Field::new(topo, 0.0);
        Self {
            a: z(),
            b: z(),
            c: z(),
            d: z(),
        }
    }

    /// Four copies of `f`: scratch that holds some other values, as it does
    /// after a stage (none of them may reach the next stage's result).
    pub fn copies(f: &Field<f32>) -> Self {
        Self {
            a: f.clone(),
            b: f.clone(),
            c: f.clone(),
            d: f.clone(),
        }
    }

    /// Lays the four fields out for `topo`, keeping their buffers (their
    /// values are stale: each stage writes a field before it reads it) and
    /// trimming capacity beyond 1/8 of the length.
    pub fn fit_to(&mut self, topo: &Topology) {
        for f in [&mut self.a, &mut self.b, &mut self.c, &mut self.d] {
            f.reuse_for(topo);
            fit(f);
        }
    }

    /// Bytes held by the four fields.
    pub fn bytes(&self) -> usize {
        [&self.a, &self.b, &self.c, &self.d]
            .iter()
            .map(|f| f.bytes())
            .sum()
    }

    /// Advection's view.
    pub fn advection(&mut self) -> AdvectFields<'_> {
        AdvectFields {
            hat: [&mut self.a, &mut self.b, &mut self.c],
            next: &mut self.d,
        }
    }

    /// A vector quantity by component (x, y, z), writable: the forces'
    /// centre force, viscosity's diffused velocity, vorticity's ω, the
    /// control's turned velocity.
    pub fn components_mut(&mut self) -> [&mut Field<f32>; 3] {
        [&mut self.a, &mut self.b, &mut self.c]
    }

    /// The components of [`components_mut`](Self::components_mut), to read.
    pub fn components(&self) -> [&Field<f32>; 3] {
        [&self.a, &self.b, &self.c]
    }

    /// The projection's view.
    pub fn cg(&mut self) -> CgFields<'_> {
        CgFields {
            residual: &mut self.a,
            direction: &mut self.b,
            preconditioned: &mut self.c,
            product: &mut self.d,
        }
    }

    /// One scalar field: shaping's sharpened copy, strand confinement's
    /// mask on the state's voxels.
    pub fn scalar(&mut self) -> &mut Field<f32> {
        &mut self.a
    }
}
