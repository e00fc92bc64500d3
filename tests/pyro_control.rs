//! Control: strands hanging down below a fuel source (a downward control
//! capsule) pull the flame below the source at ratio 1 (thesis 1:1); with
//! ratio 0 buoyancy carries it above. Also the `direction` guide mode.
//! Run `cargo test --test pyro_control -- --nocapture` for the numbers.

mod pyro_common;

use firehair::grid::Transform;
use firehair::pyro::container::centroid;
use firehair::pyro::{GuideMode, PyroParameters, PyroSolver, PyroState};
use glam::Vec3;

const SOURCE: Vec3 = Vec3::new(0.35, 0.75, 0.35);

fn flame_centroid_y(ratio: f32, mode: GuideMode) -> (f32, u64) {
    let p = PyroParameters {
        voxel_size: 0.05,
        ratio,
        guide_mode: mode,
        buoyancy_lift: 4.0,
        ..Default::default()
    };
    let src = pyro_common::fuel_sphere(p.voxel_size, SOURCE, 0.1, 20.0, 1.0);
    // A strand-like capsule hanging 0.5 m down from the source, moving down at 1 m/s.
    let src = pyro_common::with_control_capsule(
        src,
        SOURCE,
        SOURCE - Vec3::new(0.0, 0.5, 0.0),
        0.08,
        Vec3::new(0.0, -1.0, 0.0),
    );
    let mut state = PyroState::new(Transform::new(p.voxel_size, Vec3::ZERO));
    let mut solver = PyroSolver::new(&p);
    let mut voxels = 0;
    for frame in 0..6 {
        voxels = solver
            .advance_frame(&mut state, &src, &[], frame, 1.0 / 24.0)
            .unwrap()
            .active_voxels;
    }
    (centroid(&state.topo, &state.flame).unwrap().y, voxels)
}

#[test]
fn a_downward_control_field_pulls_the_flame_below_the_source() {
    let (with, v1) = flame_centroid_y(1.0, GuideMode::Add);
    let (without, v0) = flame_centroid_y(0.0, GuideMode::Add);
    println!(
        "flame centroid y after 6 frames, source at y = {:.2}: ratio 1 → {with:.3} m ({v1} voxels), ratio 0 → {without:.3} m ({v0} voxels)",
        SOURCE.y
    );
    assert!(with < SOURCE.y, "ratio 1 left the flame at {with}");
    assert!(without > SOURCE.y, "ratio 0 put the flame at {without}");
}

#[test]
fn direction_mode_turns_the_flame_without_adding_speed() {
    let (dir, _) = flame_centroid_y(1.0, GuideMode::Direction);
    let (free, _) = flame_centroid_y(0.0, GuideMode::Add);
    println!(
        "direction mode: flame centroid y {dir:.3} m vs free {free:.3} m (source {:.2})",
        SOURCE.y
    );
    assert!(
        dir < free,
        "direction mode did not turn the flame down: {dir} vs {free}"
    );
}
