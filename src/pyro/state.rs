//! The pyro state: one [`Topology`] and every field on it.
//!
//! Velocity is staggered (MAC): component `x` of voxel `ijk` is the face
//! value at `(i − ½, j, k)`; the cache gets cell centres from
//! [`PyroState::cell_centred_vel`].
//!
//! Every field is laid out for `topo`'s current generation
//! ([`crate::grid::Field::layout`]): the tiles change through
//! [`PyroState::insert_tiles`] and [`PyroState::retain`], which make every
//! field follow, and a state assembled from fields read or drawn elsewhere
//! is made by [`PyroState::from_parts`], which checks they lie on its
//! topology. A field left behind panics at its next use with the topology.
//!
//! ```
//! use firehair::grid::Transform;
//! use firehair::pyro::PyroState;
//! use glam::{IVec3, Vec3};
//! let mut s = PyroState::new(Transform::new(0.1, Vec3::ZERO));
//! s.insert_tiles([IVec3::ZERO]);
//! s.vel.fill(Vec3::X);
//! assert_eq!(s.cell_centred_vel().get(&s.topo, IVec3::new(3, 3, 3)), Vec3::X);
//! assert!(s.bytes() as f64 / s.topo.active_voxels() as f64 <= 41.0);
//! assert_eq!(s.density.layout(), s.topo.generation());
//! ```

use glam::{IVec3, Vec3};

use crate::grid::{offset_to_local, Accessor, Field, GridValue, Remap, Topology, Transform};

/// Topology plus every field of the fire.
#[derive(Debug, Clone)]
pub struct PyroState {
    /// Tiles shared by every field.
    pub topo: Topology,
    /// Staggered (MAC) velocity, m/s.
    pub vel: Field<Vec3>,
    /// Smoke density.
    pub density: Field<f32>,
    /// Temperature (dimensionless, ambient 0).
    pub temperature: Field<f32>,
    /// Fuel.
    pub fuel: Field<f32>,
    /// Emissive burning field (Blender's `flame`): burned fuel, fading over the flame lifespan.
    pub flame: Field<f32>,
    /// Houdini's `heat`: 1 where fuel burns, fading over the flame lifespan.
    pub heat: Field<f32>,
    /// Divergence target of the projection (gas release), 1/s.
    pub divergence: Field<f32>,
    /// Pressure (scaled by dt/ρ, m²/s), kept to warm-start the next solve.
    pub pressure: Field<f32>,
    /// Substeps taken so far (seeds the disturbance noise).
    pub step_index: u64,
    /// Simulated time, s.
    pub time: f32,
}

/// Names of the scalar fields, in [`PyroState::scalars`] order.
pub const SCALAR_NAMES: [&str; 7] = [
    "density",
    "temperature",
    "fuel",
    "flame",
    "heat",
    "divergence",
    "pressure",
];

impl PyroState {
    /// An empty state (no tiles).
    pub fn new(transform: Transform) -> Self {
        let topo = Topology::new(transform);
        let z = Field::new(&topo, 0.0f32);
        Self {
            vel: Field::new(&topo, Vec3::ZERO),
            density: z.clone(),
            temperature: z.clone(),
            fuel: z.clone(),
            flame: z.clone(),
            heat: z.clone(),
            divergence: z.clone(),
            pressure: z,
            topo,
            step_index: 0,
            time: 0.0,
        }
    }

    /// A state at step 0, time 0, of fields built on `topo`: the velocity
    /// and the scalars in [`SCALAR_NAMES`] order. Panics unless every field
    /// is laid out for `topo` ([`Field::assert_on`]).
    #[track_caller]
    pub fn from_parts(topo: Topology, vel: Field<Vec3>, scalars: [Field<f32>; 7]) -> Self {
        vel.assert_on(&topo);
        for f in &scalars {
            f.assert_on(&topo);
        }
        let [density, temperature, fuel, flame, heat, divergence, pressure] = scalars;
        Self {
            topo,
            vel,
            density,
            temperature,
            fuel,
            flame,
            heat,
            divergence,
            pressure,
            step_index: 0,
            time: 0.0,
        }
    }

    /// Every scalar field, in [`SCALAR_NAMES`] order.
    pub fn scalars(&self) -> [&Field<f32>; 7] {
        [
            &self.density,
            &self.temperature,
            &self.fuel,
            &self.flame,
            &self.heat,
            &self.divergence,
            &self.pressure,
        ]
    }

    /// The topology beside every scalar field (writable), in [`SCALAR_NAMES`] order.
    fn scalars_mut(&mut self) -> (&Topology, [&mut Field<f32>; 7]) {
        let fields = [
            &mut self.density,
            &mut self.temperature,
            &mut self.fuel,
            &mut self.flame,
            &mut self.heat,
            &mut self.divergence,
            &mut self.pressure,
        ];
        (&self.topo, fields)
    }

    /// Allocates tiles (fully active) and grows every field; returns how many were new.
    pub fn insert_tiles(&mut self, tiles: impl IntoIterator<Item = IVec3>) -> usize {
        let n = self.topo.insert_tiles(tiles);
        self.resize_fields();
        n
    }

    /// Keeps the tiles for which `keep(slot, coord)` holds; fields follow and
    /// give back memory (capacity stays within 1/8 of the length).
    pub fn retain(&mut self, keep: impl FnMut(usize, IVec3) -> bool) -> Remap {
        let remap = self.topo.retain(keep);
        self.vel.remap(&remap);
        fit(&mut self.vel);
        for f in self.scalars_mut().1 {
            f.remap(&remap);
            fit(f);
        }
        remap
    }

    fn resize_fields(&mut self) {
        self.vel.resize(&self.topo);
        fit(&mut self.vel);
        let (topo, fields) = self.scalars_mut();
        for f in fields {
            f.resize(topo);
            fit(f);
        }
    }

    /// Bytes held by the topology and every field.
    pub fn bytes(&self) -> usize {
        self.topo.bytes()
            + self.vel.bytes()
            + self.scalars().iter().map(|f| f.bytes()).sum::<usize>()
    }

    /// Velocity at voxel centres (mean of the two faces on each axis).
    pub fn cell_centred_vel(&self) -> Field<Vec3> {
        let mut out = Field::new(&self.topo, Vec3::ZERO);
        let (topo, vel) = (&self.topo, &self.vel);
        crate::grid::par::par_tiles(topo, &mut out, |_, origin, tile| {
            let mut acc = Accessor::new(topo, vel);
            for (n, o) in tile.iter_mut().enumerate() {
                *o = centre_velocity(&mut acc, origin + offset_to_local(n));
            }
        });
        out
    }

    /// First non-finite field, as (name, voxel).
    pub fn find_non_finite(&self) -> Option<(&'static str, IVec3)> {
        let at = |(s, o): (usize, usize)| {
            crate::grid::tile_origin(self.topo.coords()[s]) + offset_to_local(o)
        };
        // One pass over the tiles flags those with a bad value in any
        // field; only they are searched, field by field in the order the
        // error names them, lowest slot first.
        use rayon::prelude::*;
        let scalars = self.scalars();
        let bad: Vec<usize> = (0..self.topo.len())
            .into_par_iter()
            .filter(|&s| {
                !self.vel.tile_is_finite(s) || scalars.iter().any(|f| !f.tile_is_finite(s))
            })
            .collect();
        if bad.is_empty() {
            return None;
        }
        let first =
            |f: &dyn Fn(usize) -> Option<usize>| bad.iter().find_map(|&s| f(s).map(|o| (s, o)));
        if let Some(p) = first(&|s| self.vel.first_non_finite_in(s)) {
            return Some(("vel", at(p)));
        }
        for (name, f) in SCALAR_NAMES.iter().zip(scalars) {
            if let Some(p) = first(&|s| f.first_non_finite_in(s)) {
                return Some((name, at(p)));
            }
        }
        None
    }
}

/// Cell-centred velocity of voxel `ijk` from a MAC field.
#[inline]
pub fn centre_velocity(acc: &mut Accessor<'_, Vec3>, ijk: IVec3) -> Vec3 {
    let c = acc.get(ijk);
    Vec3::new(
        0.5 * (c.x + acc.get(ijk + IVec3::X).x),
        0.5 * (c.y + acc.get(ijk + IVec3::Y).y),
        0.5 * (c.z + acc.get(ijk + IVec3::Z).z),
    )
}

/// Cell-centred velocity at block index `i` of a padded copy of the MAC
/// velocity (the mean of the two faces on each axis).
#[inline]
pub fn block_centre_velocity(b: &crate::grid::block::Block<Vec3>, i: usize) -> Vec3 {
    use crate::grid::block::STRIDE;
    let c = b.at(i);
    Vec3::new(
        0.5 * (c.x + b.at(i + STRIDE[0]).x),
        0.5 * (c.y + b.at(i + STRIDE[1]).y),
        0.5 * (c.z + b.at(i + STRIDE[2]).z),
    )
}

/// Trims a field whose capacity exceeds its length by more than 1/8
/// (retiring tiles keeps a `Vec`'s capacity), so memory follows the active
/// region.
pub(crate) fn fit<T: GridValue>(f: &mut Field<T>) {
    let cap = f.bytes() / std::mem::size_of::<crate::grid::field::Tile<T>>();
    if cap > f.len() + f.len() / 8 + 1 {
        f.shrink_to_fit();
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    fn parts(topo: &Topology) -> (Field<Vec3>, [Field<f32>; 7]) {
        let vel = Field::new(topo, Vec3::ZERO);
        (vel, std::array::from_fn(|_| Field::new(topo, 0.0)))
    }

    #[test]
    fn insert_and_retain_keep_every_field_on_the_topology() {
        let mut s = PyroState::new(Transform::new(0.1, Vec3::ZERO));
        s.insert_tiles([IVec3::ZERO, IVec3::X, IVec3::Y]);
        s.retain(|_, c| c != IVec3::X);
        s.insert_tiles([IVec3::Z]);
        let g = s.topo.generation();
        assert_eq!(s.vel.layout(), g);
        assert!(s.scalars().iter().all(|f| f.layout() == g));
        let (vel, scalars) = parts(&s.topo);
        PyroState::from_parts(s.topo.clone(), vel, scalars);
    }

    #[test]
    #[should_panic(expected = "field laid out for topology generation")]
    fn from_parts_refuses_a_field_of_another_topology() {
        let mut topo = Topology::new(Transform::new(0.1, Vec3::ZERO));
        topo.insert_tiles([IVec3::ZERO]);
        let (vel, mut scalars) = parts(&topo);
        let mut other = topo.clone();
        other.insert_tiles([IVec3::X]);
        scalars[3] = Field::new(&other, 0.0);
        PyroState::from_parts(topo, vel, scalars);
    }
}
