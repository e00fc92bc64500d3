//! Shredding (thesis §8.3.2, Houdini's Gas Shred): its direction and law on a
//! temperature ramp, and that the thesis' 0.02 visibly changes a small hot plume.
//! Run `cargo test --release --test pyro_shredding -- --nocapture` for the numbers.

mod pyro_common;

use firehair::grid::{Field, Transform};
use firehair::pyro::scratch::PyroScratch;
use firehair::pyro::{forces, PyroParameters, PyroSolver, PyroState};
use glam::{IVec3, Vec3};

/// Only shredding acts: no lift, noise, drag or viscosity.
fn shred_only(shredding: f32) -> PyroParameters {
    PyroParameters {
        voxel_size: 0.02,
        shredding,
        buoyancy_lift: 0.0,
        smoke_weight: 0.0,
        turbulence: 0.0,
        disturbance: 0.0,
        drag: 0.0,
        viscosity: 0.0,
        ..Default::default()
    }
}

#[test]
fn shredding_stretches_below_the_threshold_and_squashes_above() {
    let p = shred_only(0.02);
    let dx = p.voxel_size;
    let mut state = PyroState::new(Transform::new(dx, Vec3::ZERO));
    let n = 2;
    state.insert_tiles((0..n * n * n).map(|i| IVec3::new(i % n, (i / n) % n, i / (n * n)) - n / 2));
    // T = 0.5 + 5·x: ∇T = 5/m along +x, the threshold (0.5) at x = 0.
    let grad = 5.0;
    let t = state.topo.transform;
    let coords = state.topo.coords().to_vec();
    for (slot, tile) in state.temperature.tiles_mut().iter_mut().enumerate() {
        for (i, v) in tile.iter_mut().enumerate() {
            let w = t.index_to_world(
                firehair::grid::tile_origin(coords[slot]) + firehair::grid::offset_to_local(i),
            );
            *v = 0.5 + grad * w.x;
        }
    }
    let mut scratch = PyroScratch::new(&state.topo);
    let dt = 0.01;
    forces::apply(&p, &mut state, &mut scratch, dt);
    let law = forces::SHRED_FRAME_RATE * p.shredding * grad * dt;
    // Cold side (T ≈ 0): pushed down the gradient, away from the heat.
    let cold = state.vel.get(&state.topo, IVec3::new(-5, 0, 0));
    // Hot side (T ≈ 1): pushed up the gradient, into the heat.
    let hot = state.vel.get(&state.topo, IVec3::new(5, 0, 0));
    println!("shred Δu: cold side {cold:?}, hot side {hot:?}, law ±{law:.2e} m/s");
    assert!(
        (cold.x + law).abs() < 1e-3 * law,
        "stretch: {} vs −{law}",
        cold.x
    );
    assert!(
        (hot.x - law).abs() < 1e-3 * law,
        "squash: {} vs {law}",
        hot.x
    );
    assert!(cold.y.abs() + cold.z.abs() + hot.y.abs() + hot.z.abs() < 1e-3 * law);
}

/// Relative L1 difference of two fields over both containers' voxels.
fn rel_l1(a: &PyroState, fa: &Field<f32>, b: &PyroState, fb: &Field<f32>) -> f64 {
    let (mut num, mut den) = (0.0f64, 0.0f64);
    for (s, c) in a.topo.coords().iter().enumerate() {
        for (i, &v) in fa.tiles()[s].iter().enumerate() {
            let ijk = firehair::grid::tile_origin(*c) + firehair::grid::offset_to_local(i);
            num += (v - fb.get(&b.topo, ijk)).abs() as f64;
            den += v.abs() as f64;
        }
    }
    for (s, c) in b.topo.coords().iter().enumerate() {
        if a.topo.slot(*c).is_none() {
            num += fb.tiles()[s].iter().map(|v| v.abs() as f64).sum::<f64>();
        }
    }
    num / den.max(1e-30)
}

/// A small burning sphere, 1 s (24 frames), thesis settings (no strand confinement).
fn plume(shredding: f32) -> PyroState {
    let p = PyroParameters {
        voxel_size: 0.02,
        shredding,
        strand_cooling: 0.0,
        strand_dissipation: 0.0,
        ..Default::default()
    };
    let mut state = PyroState::new(Transform::new(p.voxel_size, Vec3::ZERO));
    let mut solver = PyroSolver::new(&p);
    let src = pyro_common::fuel_sphere(p.voxel_size, Vec3::ZERO, 0.06, 20.0, 1.0);
    for frame in 0..24 {
        solver
            .advance_frame(&mut state, &src, &[], frame, 1.0 / 24.0)
            .unwrap();
    }
    state
}

#[test]
fn the_thesis_shredding_visibly_changes_a_small_hot_plume() {
    let off = plume(0.0);
    let on = plume(PyroParameters::default().shredding);
    let flame = rel_l1(&off, &off.flame, &on, &on.flame);
    let temp = rel_l1(&off, &off.temperature, &on, &on.temperature);
    let total =
        |s: &PyroState| -> f64 { s.flame.tiles().iter().flatten().map(|&v| v as f64).sum() };
    let (t_off, t_on) = (total(&off), total(&on));
    println!(
        "shredding 0 → 0.02 after 1 s: flame L1 {:.1} %, temperature L1 {:.1} %, total flame {t_off:.1} → {t_on:.1}",
        100.0 * flame,
        100.0 * temp
    );
    // At least 5 % of the flame moves (the former per-second reading moved 0.06 % of the
    // default shot's). On this 6 cm ball the stretch also carries fuel away from the heat
    // before it burns, so the total flame falls too.
    assert!(flame > 0.05, "flame changed by only {:.2} %", 100.0 * flame);
    assert!(t_on < t_off, "{t_off} → {t_on}");
}
