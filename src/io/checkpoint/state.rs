//! The two sections of a checkpoint: the hair ([`HairCheckpoint`]: every
//! rod's state and rest shape, the root anchors, the substeps taken) and the
//! fire ([`PyroState`]: the topology's tiles in slot order with their active
//! masks, then every field's background and raw tiles, the substep count
//! that seeds the disturbance noise, and the time). Little-endian, exact
//! bits: a decoded state steps on exactly as the encoded one would have.
//!
//! ```
//! use firehair::grid::Transform;
//! use firehair::io::checkpoint::state::{decode_pyro, encode_pyro};
//! use firehair::pyro::PyroState;
//! use glam::{IVec3, Vec3};
//! let mut s = PyroState::new(Transform::new(0.1, Vec3::ZERO));
//! s.insert_tiles([IVec3::new(8, 0, 0), IVec3::ZERO]);
//! s.density.fill(0.5);
//! s.step_index = 17;
//! let bytes = encode_pyro(&s);
//! assert!(bytes.len() <= s.bytes()); // no larger than the state in memory
//! let back = decode_pyro(&bytes).unwrap();
//! assert_eq!(back.topo.coords(), s.topo.coords());
//! assert_eq!((back.density, back.step_index), (s.density, 17));
//! ```

use glam::{DQuat, DVec3, IVec3, Vec3};

use crate::grid::{Field, GridValue, Mask, Topology, Transform, TILE_VOXELS};
use crate::hair::rod::Rod;
use crate::hair::HairCheckpoint;
use crate::pyro::state::SCALAR_NAMES;
use crate::pyro::PyroState;

/// Why a checkpoint section cannot be decoded.
#[derive(Debug, Clone, PartialEq, Eq, thiserror::Error)]
pub enum DecodeError {
    /// The section ends before its values do.
    #[error("a checkpoint section is truncated")]
    Truncated,
    /// Bytes left over after the section's values.
    #[error("{0} unexpected bytes after a section")]
    Trailing(usize),
    /// A rod whose arrays do not fit together.
    #[error("a rod of the checkpoint has inconsistent lengths")]
    RodLengths,
    /// A tile listed twice.
    #[error("tile {0} appears twice in the checkpoint")]
    TileTwice(IVec3),
}

/// Appends little-endian values.
#[derive(Default)]
struct Out(Vec<u8>);

impl Out {
    fn u32(&mut self, v: u32) {
        self.0.extend_from_slice(&v.to_le_bytes());
    }
    fn u64(&mut self, v: u64) {
        self.0.extend_from_slice(&v.to_le_bytes());
    }
    fn f32(&mut self, v: f32) {
        self.0.extend_from_slice(&v.to_le_bytes());
    }
    fn f64(&mut self, v: f64) {
        self.0.extend_from_slice(&v.to_le_bytes());
    }
    fn dvec3(&mut self, v: DVec3) {
        for c in v.to_array() {
            self.f64(c);
        }
    }
    fn dquat(&mut self, q: DQuat) {
        for c in q.to_array() {
            self.f64(c);
        }
    }
    fn len(&mut self, n: usize) {
        self.u64(n as u64);
    }
    fn f64s(&mut self, v: &[f64]) {
        self.len(v.len());
        v.iter().for_each(|&x| self.f64(x));
    }
    fn dvec3s(&mut self, v: &[DVec3]) {
        self.len(v.len());
        v.iter().for_each(|&x| self.dvec3(x));
    }
    fn dquats(&mut self, v: &[DQuat]) {
        self.len(v.len());
        v.iter().for_each(|&x| self.dquat(x));
    }
}

/// Reads little-endian values; every read checks the length.
struct In<'a>(&'a [u8]);

impl<'a> In<'a> {
    fn take<const N: usize>(&mut self) -> Result<[u8; N], DecodeError> {
        if self.0.len() < N {
            return Err(DecodeError::Truncated);
        }
        let (a, b) = self.0.split_at(N);
        self.0 = b;
        Ok(a.try_into().unwrap_or([0; N]))
    }
    fn u32(&mut self) -> Result<u32, DecodeError> {
        self.take().map(u32::from_le_bytes)
    }
    fn u64(&mut self) -> Result<u64, DecodeError> {
        self.take().map(u64::from_le_bytes)
    }
    fn i32(&mut self) -> Result<i32, DecodeError> {
        self.take().map(i32::from_le_bytes)
    }
    fn f32(&mut self) -> Result<f32, DecodeError> {
        self.take().map(f32::from_le_bytes)
    }
    fn f64(&mut self) -> Result<f64, DecodeError> {
        self.take().map(f64::from_le_bytes)
    }
    fn dvec3(&mut self) -> Result<DVec3, DecodeError> {
        Ok(DVec3::new(self.f64()?, self.f64()?, self.f64()?))
    }
    fn dquat(&mut self) -> Result<DQuat, DecodeError> {
        Ok(DQuat::from_xyzw(
            self.f64()?,
            self.f64()?,
            self.f64()?,
            self.f64()?,
        ))
    }
    /// A count of items of at least `item` bytes each (checked against what is left).
    fn len(&mut self, item: usize) -> Result<usize, DecodeError> {
        let n = self.u64()?;
        if n.saturating_mul(item as u64) > self.0.len() as u64 {
            return Err(DecodeError::Truncated);
        }
        Ok(n as usize)
    }
    fn vec<T>(
        &mut self,
        item: usize,
        f: impl Fn(&mut Self) -> Result<T, DecodeError>,
    ) -> Result<Vec<T>, DecodeError> {
        let n = self.len(item)?;
        (0..n).map(|_| f(self)).collect()
    }
    fn end(&self) -> Result<(), DecodeError> {
        if self.0.is_empty() {
            Ok(())
        } else {
            Err(DecodeError::Trailing(self.0.len()))
        }
    }
}

/// The hair section.
pub fn encode_hair(h: &HairCheckpoint) -> Vec<u8> {
    let mut o = Out::default();
    o.u64(h.steps_done);
    o.len(h.rods.len());
    for (rod, (pos, frame)) in h.rods.iter().zip(&h.roots) {
        o.dvec3(*pos);
        o.dquat(*frame);
        o.dvec3s(&rod.x);
        o.dvec3s(&rod.v);
        o.f64s(&rod.mass);
        o.f64s(&rod.inv_mass);
        o.f64s(&rod.radius);
        o.dquats(&rod.q);
        o.dvec3s(&rod.omega);
        o.f64s(&rod.inv_qmass);
        o.f64s(&rod.rest_length);
        o.dvec3s(&rod.rest_darboux);
        o.f64s(&rod.stretch_compliance);
        o.dvec3s(&rod.bend_compliance);
        match rod.root_frame {
            Some(q) => {
                o.u32(1);
                o.dquat(q);
            }
            None => o.u32(0),
        }
        o.dvec3(rod.root_rest);
        o.dvec3(rod.root_compliance);
    }
    o.0
}

/// Reads the hair section back.
pub fn decode_hair(bytes: &[u8]) -> Result<HairCheckpoint, DecodeError> {
    let mut i = In(bytes);
    let steps_done = i.u64()?;
    let n = i.len(56)?;
    let (mut rods, mut roots) = (Vec::with_capacity(n), Vec::with_capacity(n));
    for _ in 0..n {
        roots.push((i.dvec3()?, i.dquat()?));
        let rod = Rod {
            x: i.vec(24, In::dvec3)?,
            v: i.vec(24, In::dvec3)?,
            mass: i.vec(8, In::f64)?,
            inv_mass: i.vec(8, In::f64)?,
            radius: i.vec(8, In::f64)?,
            q: i.vec(32, In::dquat)?,
            omega: i.vec(24, In::dvec3)?,
            inv_qmass: i.vec(8, In::f64)?,
            rest_length: i.vec(8, In::f64)?,
            rest_darboux: i.vec(24, In::dvec3)?,
            stretch_compliance: i.vec(8, In::f64)?,
            bend_compliance: i.vec(24, In::dvec3)?,
            root_frame: match i.u32()? {
                0 => None,
                _ => Some(i.dquat()?),
            },
            root_rest: i.dvec3()?,
            root_compliance: i.dvec3()?,
        };
        let n = rod.x.len();
        if rod.v.len() != n || rod.q.len() + 1 != n.max(1) || rod.omega.len() != rod.q.len() {
            return Err(DecodeError::RodLengths);
        }
        rods.push(rod);
    }
    i.end()?;
    Ok(HairCheckpoint {
        rods,
        roots,
        steps_done,
    })
}

/// The hair section of a run ([`crate::hair::Crowd`]): the number of
/// characters (u64), then each one's [`encode_hair`] after its byte length
/// (u64), in instance order.
pub fn encode_crowd(hair: &[HairCheckpoint]) -> Vec<u8> {
    let mut o = Out::default();
    o.len(hair.len());
    for one in hair {
        let bytes = encode_hair(one);
        o.len(bytes.len());
        o.0.extend_from_slice(&bytes);
    }
    o.0
}

/// Reads [`encode_crowd`]'s section.
pub fn decode_crowd(bytes: &[u8]) -> Result<Vec<HairCheckpoint>, DecodeError> {
    let mut i = In(bytes);
    let n = i.len(8)?;
    let mut out = Vec::with_capacity(n);
    for _ in 0..n {
        let len = i.len(1)?;
        let (one, rest) = i.0.split_at(len);
        out.push(decode_hair(one)?);
        i.0 = rest;
    }
    i.end()?;
    Ok(out)
}

/// Appends `values`, `SIZE` bytes each as `bytes` lays them out: one resize
/// and a tight loop, not a push per number (a frame's state is about a
/// million numbers, encoded on the fire's path every checkpoint).
fn put_values<T: Copy, const SIZE: usize>(o: &mut Out, values: &[T], bytes: fn(T) -> [u8; SIZE]) {
    let start = o.0.len();
    o.0.resize(start + values.len() * SIZE, 0);
    for (dst, &v) in o.0[start..].chunks_exact_mut(SIZE).zip(values) {
        dst.copy_from_slice(&bytes(v));
    }
}

fn put_field<T: GridValue, const SIZE: usize>(
    o: &mut Out,
    f: &Field<T>,
    bytes: fn(T) -> [u8; SIZE],
) {
    put_values(o, &[f.background], bytes);
    for t in f.tiles() {
        put_values(o, &t[..], bytes);
    }
}

/// A `Vec3` as a checkpoint holds it: x, y, z, little-endian.
fn vec3_bytes(v: Vec3) -> [u8; 12] {
    let mut b = [0; 12];
    for (d, c) in b.chunks_exact_mut(4).zip(v.to_array()) {
        d.copy_from_slice(&c.to_le_bytes());
    }
    b
}

fn get_field<'a, T: GridValue>(
    i: &mut In<'a>,
    topo: &Topology,
    get: impl Fn(&mut In<'a>) -> Result<T, DecodeError>,
) -> Result<Field<T>, DecodeError> {
    let mut f = Field::new(topo, get(i)?);
    for t in f.tiles_mut() {
        for v in t.iter_mut() {
            *v = get(i)?;
        }
    }
    Ok(f)
}

fn put_vec3(o: &mut Out, v: Vec3) {
    o.0.extend_from_slice(&vec3_bytes(v));
}

fn get_vec3(i: &mut In) -> Result<Vec3, DecodeError> {
    Ok(Vec3::new(i.f32()?, i.f32()?, i.f32()?))
}

/// The pyro section.
pub fn encode_pyro(s: &PyroState) -> Vec<u8> {
    let topo = &s.topo;
    let tiles = topo.len();
    let mut o = Out(Vec::with_capacity(
        64 + tiles * (12 + 64 + 40 * TILE_VOXELS),
    ));
    o.f32(topo.transform.voxel_size);
    put_vec3(&mut o, topo.transform.origin);
    o.u64(s.step_index);
    o.f32(s.time);
    o.len(tiles);
    for (c, m) in topo.coords().iter().zip(topo.masks()) {
        for k in c.to_array() {
            o.0.extend_from_slice(&k.to_le_bytes());
        }
        for w in m.0 {
            o.u64(w);
        }
    }
    put_field(&mut o, &s.vel, vec3_bytes);
    for f in s.scalars() {
        put_field(&mut o, f, f32::to_le_bytes);
    }
    o.0
}

/// Reads the pyro section back: the same tiles in the same slots.
pub fn decode_pyro(bytes: &[u8]) -> Result<PyroState, DecodeError> {
    let mut i = In(bytes);
    let voxel_size = i.f32()?;
    let origin = get_vec3(&mut i)?;
    let step_index = i.u64()?;
    let time = i.f32()?;
    let tiles = i.len(12 + 64)?;
    let mut topo = Topology::new(Transform::new(voxel_size, origin));
    for slot in 0..tiles {
        let c = IVec3::new(i.i32()?, i.i32()?, i.i32()?);
        let mut m = [0u64; 8];
        for w in &mut m {
            *w = i.u64()?;
        }
        // One at a time: each new tile takes the next slot.
        topo.insert_tiles_masked([(c, Mask(m))]);
        if topo.len() != slot + 1 {
            return Err(DecodeError::TileTwice(c));
        }
    }
    let vel = get_field(&mut i, &topo, get_vec3)?;
    let mut scalars = Vec::with_capacity(SCALAR_NAMES.len());
    for _ in SCALAR_NAMES {
        scalars.push(get_field(&mut i, &topo, In::f32)?);
    }
    i.end()?;
    let scalars = scalars.try_into().expect("one field per scalar name");
    let mut s = PyroState::from_parts(topo, vel, scalars);
    s.step_index = step_index;
    s.time = time;
    Ok(s)
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::hair::{CharacterParameters, GroomParameters, HairParameters};
    use crate::hair::{HairSections, HairSimulation};

    #[test]
    fn pyro_state_round_trips_bit_for_bit_in_slot_order() {
        let mut s = PyroState::new(Transform::new(0.05, Vec3::new(0.0, 1.0, 0.0)));
        // Inserted out of order and partly retired: slots are not sorted.
        s.insert_tiles([IVec3::new(16, 0, 0), IVec3::ZERO, IVec3::new(0, 8, 0)]);
        s.retain(|_, c| c != IVec3::ZERO);
        s.insert_tiles([IVec3::new(-8, 0, 0)]);
        s.topo.mask_mut(1).set(5, false);
        let t = s.topo.clone();
        s.vel.set(
            &t,
            IVec3::new(17, 1, 2),
            Vec3::new(1.0, -2.0, f32::MIN_POSITIVE),
        );
        s.pressure.set(&t, IVec3::new(-3, 4, 5), -0.125);
        s.heat.background = 0.5;
        s.step_index = 99;
        s.time = 1.25;
        let back = decode_pyro(&encode_pyro(&s)).unwrap();
        assert_eq!(back.topo.coords(), s.topo.coords());
        assert_eq!(back.topo.masks(), s.topo.masks());
        assert_eq!(back.topo.transform, s.topo.transform);
        assert_eq!(back.vel, s.vel);
        for (a, b) in back.scalars().iter().zip(s.scalars()) {
            assert_eq!(*a, b);
        }
        assert_eq!(back.topo.slot(IVec3::new(-8, 0, 0)), Some(2));
        assert_eq!((back.step_index, back.time), (99, 1.25));
        let bytes = encode_pyro(&s);
        assert!(decode_pyro(&bytes[..bytes.len() - 1]).is_err());
    }

    #[test]
    fn hair_resumed_from_a_checkpoint_steps_on_identically() {
        let character = CharacterParameters::default();
        let groom = GroomParameters {
            strands: 3,
            ..Default::default()
        };
        let hair = HairParameters {
            divisions: 8,
            ..Default::default()
        };
        let sections = HairSections {
            character: &character,
            groom: &groom,
            hair: &hair,
            name: "shot",
            fps: 24.0,
            frame_start: 1,
            frame_end: 4,
            shot: &Default::default(),
            placement: Default::default(),
        };
        let mut a = HairSimulation::new(sections).unwrap();
        a.advance_to(a.frame_time(2)).unwrap();
        let saved = decode_hair(&encode_hair(&a.checkpoint_state())).unwrap();
        assert_eq!(saved, a.checkpoint_state());
        let mut b = HairSimulation::from_checkpoint(sections, saved).unwrap();
        let ta = a.advance_to(a.frame_time(4)).unwrap().clone();
        let tb = b.advance_to(b.frame_time(4)).unwrap().clone();
        assert_eq!(ta.time, tb.time);
        for (x, y) in ta.strands.iter().zip(&tb.strands) {
            assert_eq!(x.points, y.points);
            assert_eq!(x.velocities, y.velocities);
        }
        assert!(decode_hair(&[1, 2, 3]).is_err());
    }
}
