//! One hair substep of 40 strands × 64 vertices (criterion). The throughput
//! is reported in strand-vertex-substeps per second.

use criterion::{criterion_group, criterion_main, Criterion, Throughput};
use firehair::hair::kugelstadt2016_cosserat::{CosseratSolver, Rod, RodMaterial, StepEnv};
use glam::DVec3;
use rayon::prelude::*;

fn bench(c: &mut Criterion) {
    let (strands, verts) = (40usize, 64usize);
    let mat = RodMaterial {
        young_modulus: 3.5e9,
        shear_modulus: 1.3e9,
        density: 1300.0,
    };
    let mut rods: Vec<Rod> = (0..strands)
        .map(|k| {
            let pts: Vec<DVec3> = (0..verts)
                .map(|i| {
                    let u = i as f64 / (verts - 1) as f64;
                    let a = 6.0 * std::f64::consts::PI * u + k as f64;
                    DVec3::new(
                        0.02 * u * a.cos() + 0.1 * k as f64,
                        0.35 * u,
                        0.02 * u * a.sin(),
                    )
                })
                .collect();
            Rod::new(&pts, &vec![5e-4; verts], &mat, true)
        })
        .collect();
    let mut solvers = vec![CosseratSolver::default(); strands];
    let env = StepEnv {
        gravity: DVec3::new(0.0, -9.81, 0.0),
        damping: 3.0,
        ..StepEnv::default()
    };
    let mut g = c.benchmark_group("hair_step");
    g.throughput(Throughput::Elements((strands * verts) as u64));
    g.bench_function("40x64_one_substep", |b| {
        b.iter(|| {
            rods.par_iter_mut()
                .zip(solvers.par_iter_mut())
                .for_each(|(r, s)| s.step(r, &env, 1.0 / 3600.0, 1));
        })
    });
    g.finish();
}

criterion_group!(benches, bench);
criterion_main!(benches);
