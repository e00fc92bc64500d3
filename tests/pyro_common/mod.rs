//! Synthetic sources shared by the pyro integration tests.
#![allow(dead_code)]

use firehair::grid::{offset_to_local, tile_origin, Field, Transform};
use firehair::pyro::{SourceMode, Sources};
use firehair::tools::activate::{activate_box, activate_capsule, segment_distance};
use glam::Vec3;

/// A scalar set by a world-space rule over the sources' topology.
pub fn field_from(s: &Sources, rule: impl Fn(Vec3) -> f32) -> Field<f32> {
    let mut f = Field::new(&s.topo, 0.0f32);
    let t = s.topo.transform;
    let coords = s.topo.coords().to_vec();
    for (slot, tile) in f.tiles_mut().iter_mut().enumerate() {
        for (n, v) in tile.iter_mut().enumerate() {
            *v = rule(t.index_to_world(tile_origin(coords[slot]) + offset_to_local(n)));
        }
    }
    f
}

/// A smooth sphere profile: 1 at the centre, 0 beyond `radius`.
pub fn sphere(p: Vec3, centre: Vec3, radius: f32) -> f32 {
    let r = (p - centre).length() / radius;
    (1.0 - r * r).max(0.0)
}

/// A burning sphere: fuel (add, per second) and temperature (max).
pub fn fuel_sphere(
    dx: f32,
    centre: Vec3,
    radius: f32,
    fuel_rate: f32,
    temperature: f32,
) -> Sources {
    let mut s = Sources::empty(Transform::new(dx, Vec3::ZERO));
    activate_box(
        &mut s.topo,
        centre - Vec3::splat(radius),
        centre + Vec3::splat(radius),
    );
    s.fuel = Some(field_from(&s, |p| fuel_rate * sphere(p, centre, radius)));
    s.temperature = Some(field_from(&s, |p| temperature * sphere(p, centre, radius)));
    s.fuel_mode = SourceMode::Add;
    s.temperature_mode = SourceMode::Max;
    s
}

/// Adds a strand-like control capsule a–b of `radius` moving at `vel`.
pub fn with_control_capsule(mut s: Sources, a: Vec3, b: Vec3, radius: f32, vel: Vec3) -> Sources {
    let pad = s.topo.transform.voxel_size;
    activate_capsule(&mut s.topo, a, b, radius + pad);
    // Existing fields must follow the grown topology.
    for f in [&mut s.fuel, &mut s.temperature, &mut s.density]
        .into_iter()
        .flatten()
    {
        f.resize(&s.topo);
    }
    let inside = |p: Vec3| {
        if segment_distance(p, a, b) <= radius {
            1.0
        } else {
            0.0
        }
    };
    let w = field_from(&s, inside);
    let mut cv = Field::new(&s.topo, Vec3::ZERO);
    for (tv, tw) in cv.tiles_mut().iter_mut().zip(w.tiles()) {
        for (v, &wt) in tv.iter_mut().zip(tw.iter()) {
            *v = vel * wt;
        }
    }
    s.control_vel = Some(cv);
    s.control_weight = Some(w);
    s
}
