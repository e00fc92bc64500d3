//! Bit-identical fields with 1 and 2 threads, every stage on (turbulence,
//! disturbance, shredding, sharpening, viscosity, a collider, the control field).
//! Run `cargo test --test pyro_determinism -- --nocapture`.

mod pyro_common;

use firehair::grid::Transform;
use firehair::pyro::{Collider, PyroParameters, PyroSolver, PyroState, SphereCollider};
use glam::Vec3;

fn run(threads: usize) -> (PyroState, u32) {
    let pool = rayon::ThreadPoolBuilder::new()
        .num_threads(threads)
        .build()
        .unwrap();
    pool.install(|| {
        let p = PyroParameters {
            voxel_size: 0.05,
            turbulence: 3.0,
            disturbance: 2.0,
            sharpening: 0.2,
            viscosity: 1e-4,
            ..Default::default()
        };
        let c = Vec3::splat(0.35);
        let src = pyro_common::fuel_sphere(p.voxel_size, c, 0.1, 20.0, 1.0);
        let src = pyro_common::with_control_capsule(
            src,
            c,
            c - Vec3::Y * 0.3,
            0.06,
            Vec3::new(0.3, -1.0, 0.0),
        );
        let head = SphereCollider {
            centre: c + Vec3::new(0.0, 0.3, 0.0),
            radius: 0.1,
            velocity: Vec3::new(0.2, 0.0, 0.0),
        };
        let colliders: [&dyn Collider; 1] = [&head];
        let mut state = PyroState::new(Transform::new(p.voxel_size, Vec3::ZERO));
        let mut solver = PyroSolver::new(&p);
        let mut iterations = 0;
        for frame in 0..3 {
            iterations += solver
                .advance_frame(&mut state, &src, &colliders, frame, 1.0 / 24.0)
                .unwrap()
                .pressure_iterations;
        }
        (state, iterations)
    })
}

fn bits(s: &PyroState) -> Vec<u32> {
    let mut out: Vec<u32> = s
        .vel
        .tiles()
        .iter()
        .flatten()
        .flat_map(|v| v.to_array().map(f32::to_bits))
        .collect();
    for f in s.scalars() {
        out.extend(f.tiles().iter().flatten().map(|v| v.to_bits()));
    }
    out
}

#[test]
fn one_and_two_threads_give_identical_fields() {
    let (a, ia) = run(1);
    let (b, ib) = run(2);
    println!(
        "determinism: {} tiles, {} values compared, CG iterations {ia} vs {ib}, flame total {:.6} vs {:.6}",
        a.topo.len(),
        bits(&a).len(),
        a.flame.sum(),
        b.flame.sum()
    );
    assert_eq!(a.topo.coords(), b.topo.coords());
    assert_eq!(ia, ib);
    assert!(
        bits(&a) == bits(&b),
        "fields differ between 1 and 2 threads"
    );
    assert!(a.flame.sum() > 0.0);
}
