//! Cost of building the control field and the fuel source for a head of
//! 40 hanging helical strands 0.35 m long on a 0.01 m lattice, against
//! `samples` (250, 500, 1000, 2000). `one_point_per_sample` is the
//! thesis' setup (no extra scattered copies), where the cost should grow
//! linearly with samples; `default_density` scatters extra copies to reach
//! `point_distance`, so its cost is set by the tube volume and barely
//! depends on samples until samples alone are denser.
//! `default_shot_strands` builds the default scene's control field at its
//! 0.015 m voxels for 30, 100 and 300 strands.
//!
//! `cargo bench --bench control_field`

use criterion::{criterion_group, criterion_main, BenchmarkId, Criterion, Throughput};
use firehair::control::{ControlFieldBuilder, ControlParameters};
use firehair::grid::Transform;
use firehair::hair::strand::{HairFrame, Strand};
use firehair::source::{FuelParameters, FuelSourceBuilder};
use glam::Vec3;

fn head(strands: usize) -> HairFrame {
    let golden = std::f32::consts::PI * (3.0 - 5f32.sqrt());
    let strands = (0..strands)
        .map(|i| {
            // Roots spread over the upper half of a 0.11 m head.
            let z = 1.0 - (i as f32 + 0.5) / strands as f32;
            let (s, c) = (golden * i as f32).sin_cos();
            let rho = (1.0 - z * z).sqrt();
            let root = Vec3::new(rho * c, z, rho * s) * 0.11;
            let points: Vec<Vec3> = (0..60)
                .map(|k| {
                    let u = k as f32 / 59.0;
                    let a = u * 3.0 * std::f32::consts::TAU + i as f32;
                    root + Vec3::new(0.02 * u * a.cos(), -0.35 * u, 0.02 * u * a.sin())
                })
                .collect();
            Strand {
                velocities: vec![Vec3::new(0.3, 0.0, 0.0); points.len()],
                points,
                radius: 0.001,
            }
        })
        .collect();
    HairFrame { time: 0.0, strands }
}

fn bench(c: &mut Criterion) {
    let frame = head(40);
    let lattice = Transform::new(0.01, Vec3::ZERO);
    let mut builder = ControlFieldBuilder::new();
    let cases = [
        ("one_point_per_sample", 1.0, 0.06),
        ("default_density", 0.007, 0.06),
        ("default_density_no_noise", 0.007, 0.0),
    ];
    for (name, point_distance, noise_amplitude) in cases {
        let mut g = c.benchmark_group(format!("control_field/{name}"));
        g.sample_size(10);
        g.warm_up_time(std::time::Duration::from_millis(500));
        g.measurement_time(std::time::Duration::from_secs(3));
        for samples in [250u32, 500, 1000, 2000] {
            let p = ControlParameters {
                samples,
                point_distance,
                noise_amplitude,
                ..Default::default()
            };
            builder.build(&frame, &p, lattice, 0.0);
            g.throughput(Throughput::Elements(builder.points().len() as u64));
            g.bench_with_input(BenchmarkId::from_parameter(samples), &p, |b, p| {
                b.iter(|| builder.build(&frame, p, lattice, 0.0))
            });
        }
        g.finish();
    }
    // The default shot's settings (0.015 m voxels) for a groom of 30 to
    // 300 strands: the cost per frame the hair side pays at that groom.
    let shot = firehair::scene::Scene::builtin();
    let lattice = Transform::new(shot.pyro.voxel_size, Vec3::ZERO);
    let mut g = c.benchmark_group("control_field/default_shot_strands");
    g.sample_size(10);
    g.warm_up_time(std::time::Duration::from_millis(500));
    g.measurement_time(std::time::Duration::from_secs(3));
    for strands in [30usize, 100, 300] {
        let frame = head(strands);
        g.throughput(Throughput::Elements(strands as u64));
        g.bench_with_input(BenchmarkId::from_parameter(strands), &frame, |b, frame| {
            b.iter(|| builder.build(frame, &shot.control, lattice, 0.0))
        });
    }
    g.finish();
    let mut g = c.benchmark_group("fuel_source");
    g.sample_size(10);
    let mut fuel = FuelSourceBuilder::new();
    g.bench_function("40_strands_12_segments", |b| {
        b.iter(|| fuel.build(&frame, &FuelParameters::default(), lattice, 0.0))
    });
    g.finish();
}

criterion_group!(benches, bench);
criterion_main!(benches);
