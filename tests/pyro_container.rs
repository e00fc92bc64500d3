//! The container grows as the fire moves and shrinks as it dies out; the
//! voxel budget stops the run or clamps it; NaN stops the run with the
//! field's name. Run `cargo test --test pyro_container -- --nocapture`.

mod pyro_common;

use firehair::grid::Transform;
use firehair::pyro::{BudgetMode, PyroError, PyroParameters, PyroSolver, PyroState, Sources};
use glam::{IVec3, Vec3};

fn params() -> PyroParameters {
    PyroParameters {
        voxel_size: 0.1,
        dissipation: 0.999,
        cooling: 10.0,
        burn_rate: 8.0,
        ignition_temperature: 0.0,
        flame_lifespan: 0.05,
        activation_threshold: 0.02,
        // A buoyant, lightly damped fire that spreads and thins out as it dies.
        buoyancy_lift: 2.0,
        drag: 0.1,
        temperature_output: 0.3,
        ..Default::default()
    }
}

#[test]
fn the_container_follows_a_moving_source_then_shrinks() {
    let p = params();
    let mut state = PyroState::new(Transform::new(p.voxel_size, Vec3::ZERO));
    let mut solver = PyroSolver::new(&p);
    let mut counts = Vec::new();
    let mut bytes = Vec::new();
    for frame in 0..22u32 {
        let sources = if frame < 8 {
            // Centred in tile (0, 0, 0), moving 0.25 m per frame along x.
            let c = Vec3::new(0.35 + 0.25 * frame as f32, 0.35, 0.35);
            pyro_common::fuel_sphere(p.voxel_size, c, 0.25, 20.0, 1.0)
        } else {
            Sources::empty(state.topo.transform)
        };
        let r = solver
            .advance_frame(&mut state, &sources, &[], frame, 1.0 / 24.0)
            .unwrap();
        counts.push(r.active_voxels);
        bytes.push(r.bytes_per_active_voxel);
        if frame == 7 {
            let bb = r.bbox.unwrap();
            println!(
                "frame 7 bounding box x {:.2} .. {:.2} m",
                bb[0][0], bb[1][0]
            );
            assert!(
                bb[1][0] > 2.1,
                "container did not follow the source: {bb:?}"
            );
        }
    }
    println!("active voxels per frame: {counts:?}");
    println!(
        "bytes per active voxel (state + scratch): max {:.2}",
        bytes.iter().cloned().fold(0.0, f64::max)
    );
    let peak = *counts.iter().max().unwrap();
    assert!(counts[7] > counts[0], "did not grow: {counts:?}");
    assert!(
        *counts.last().unwrap() * 4 < peak,
        "did not shrink: {counts:?}"
    );
    assert!(bytes.iter().all(|&b| b <= 64.0), "{bytes:?}");
}

#[test]
fn the_budget_stops_or_clamps() {
    let mut p = params();
    p.max_active_voxels = 4 * 512;
    let src = pyro_common::fuel_sphere(p.voxel_size, Vec3::ZERO, 0.25, 20.0, 1.0);
    let mut state = PyroState::new(Transform::new(p.voxel_size, Vec3::ZERO));
    let err = PyroSolver::new(&p)
        .advance_frame(&mut state, &src, &[], 3, 1.0 / 24.0)
        .unwrap_err();
    println!("budget error: {err}");
    assert!(matches!(err, PyroError::Budget { frame: 3, .. }), "{err:?}");
    p.budget_mode = BudgetMode::Clamp;
    let mut state = PyroState::new(Transform::new(p.voxel_size, Vec3::ZERO));
    let r = PyroSolver::new(&p)
        .advance_frame(&mut state, &src, &[], 0, 1.0 / 24.0)
        .unwrap();
    println!(
        "clamped container: {} active voxels (budget {})",
        r.active_voxels, p.max_active_voxels
    );
    assert!(r.active_voxels <= p.max_active_voxels && r.active_voxels > 0);
}

#[test]
fn a_nan_stops_the_run_naming_the_field() {
    let p = params();
    let mut state = PyroState::new(Transform::new(p.voxel_size, Vec3::ZERO));
    state.insert_tiles([IVec3::ZERO, IVec3::X]);
    state.fuel.fill(0.5);
    state.fuel.set(&state.topo, IVec3::new(3, 3, 3), f32::NAN);
    let none = Sources::empty(state.topo.transform);
    let err = PyroSolver::new(&p)
        .advance_frame(&mut state, &none, &[], 12, 1.0 / 24.0)
        .unwrap_err();
    println!("{err}");
    match err {
        PyroError::NonFinite {
            field,
            frame,
            substep,
            ..
        } => {
            assert_eq!((field, frame, substep), ("fuel", 12, 0));
        }
        other => panic!("{other:?}"),
    }
}
