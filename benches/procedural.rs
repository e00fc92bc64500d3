//! Cost of one frame of procedural fire-hair (thesis §9.1) against the
//! fire it replaces: the default shot's strands at frame 24 (simulated
//! once, outside the timing), built procedurally at the default 0.015 m
//! voxels for 30, 100 and 300 strands, beside the simulated path's control
//! field and fuel source of the same strands (the pyro step itself is in
//! `benches/pyro.rs`; the whole-shot comparison is in the README).
//!
//! `cargo bench --bench procedural`

use criterion::{criterion_group, criterion_main, BenchmarkId, Criterion};
use firehair::control::ControlFieldBuilder;
use firehair::grid::Transform;
use firehair::hair::{HairFrame, HairSimulation};
use firehair::procedural::ProceduralBuilder;
use firehair::scene::Scene;
use firehair::source::FuelSourceBuilder;
use glam::Vec3;

/// The default shot's strands at frame 24 with `strands` strands.
fn strands_at_24(strands: u32) -> (Scene, HairFrame) {
    let mut scene = Scene::builtin();
    scene.groom.strands = strands;
    let mut sim = HairSimulation::new(scene.hair_sections()).expect("default hair");
    let t = sim.frame_time(24);
    let frame = sim.advance_to(t).expect("hair steps").clone();
    (scene, frame)
}

fn bench(c: &mut Criterion) {
    let mut g = c.benchmark_group("procedural/default_shot_frame24");
    g.sample_size(10);
    g.warm_up_time(std::time::Duration::from_millis(500));
    g.measurement_time(std::time::Duration::from_secs(3));
    for strands in [30u32, 100, 300] {
        let (scene, frame) = strands_at_24(strands);
        let lattice = Transform::new(scene.pyro.voxel_size, Vec3::ZERO);
        let mut builder = ProceduralBuilder::new();
        g.bench_with_input(BenchmarkId::new("procedural", strands), &frame, |b, f| {
            b.iter(|| builder.build(f, &scene.procedural, lattice))
        });
        let (mut control, mut fuel) = (ControlFieldBuilder::new(), FuelSourceBuilder::new());
        g.bench_with_input(
            BenchmarkId::new("control_and_fuel", strands),
            &frame,
            |b, f| {
                b.iter(|| {
                    let c = control.build(f, &scene.control, lattice, f.time);
                    (c, fuel.build(f, &scene.fuel, lattice, f.time))
                })
            },
        );
    }
    g.finish();
}

criterion_group!(benches, bench);
criterion_main!(benches);
