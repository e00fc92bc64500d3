//! Pyro solver benches, reported per active voxel (criterion throughput in
//! elements = active voxels): MacCormack advection of one scalar and of the
//! MAC velocity, the padded-block gather they use per tile, the pressure
//! projection, and one full substep.
//! Run `cargo bench --bench pyro`.

use criterion::{criterion_group, criterion_main, Criterion, Throughput};
use firehair::grid::block::{Block, TileRing};
use firehair::grid::neighbours::Neighbours;
use firehair::grid::{offset_to_local, tile_origin, Field, Transform};
use firehair::pyro::advection::selle2008_maccormack::{
    advect_scalar, advect_scalars, advect_velocity,
};
use firehair::pyro::pcg_projection::{project, Preconditioner, Projection, ProjectionScratch};
use firehair::pyro::poisson::Cells;
use firehair::pyro::scratch::PyroScratch;
use firehair::pyro::{PyroParameters, PyroSolver, PyroState, Scheme, Sources};
use glam::{IVec3, Vec3};

/// A 4×4×4-tile block (32 768 voxels) with a swirl and a hot, smoky, fuelled blob.
fn state() -> PyroState {
    let dx = 0.05;
    let mut s = PyroState::new(Transform::new(dx, Vec3::ZERO));
    s.insert_tiles((0..64).map(|i| IVec3::new(i % 4, (i / 4) % 4, i / 16)));
    let coords = s.topo.coords().to_vec();
    let c = Vec3::splat(16.0);
    for (slot, &tc) in coords.iter().enumerate() {
        for n in 0..512 {
            let ijk = tile_origin(tc) + offset_to_local(n);
            let d = ijk.as_vec3() - c;
            let blob = (-d.length_squared() / 40.0).exp();
            s.vel.tiles_mut()[slot][n] = Vec3::new(-d.y, d.x, 0.3 * d.z) * 0.02;
            s.density.tiles_mut()[slot][n] = blob;
            s.temperature.tiles_mut()[slot][n] = blob;
            s.fuel.tiles_mut()[slot][n] = blob;
        }
    }
    s
}

fn benches(c: &mut Criterion) {
    let base = state();
    let voxels = base.topo.active_voxels();
    let mut g = c.benchmark_group("pyro");
    g.throughput(Throughput::Elements(voxels));
    g.sample_size(10);

    g.bench_function("advect_scalar_maccormack", |b| {
        let s = base.clone();
        let mut out = s.density.clone();
        let mut tmp = s.density.clone();
        b.iter(|| {
            advect_scalar(
                &s.topo,
                &s.vel,
                &s.density,
                &mut out,
                &mut tmp,
                1.0,
                Scheme::MacCormack,
            )
        })
    });
    g.bench_function("advect_five_scalars_fused_maccormack", |b| {
        let mut s = base.clone();
        let mut scratch = PyroScratch::copies(&s.density);
        b.iter(|| {
            advect_scalars(
                &s.topo,
                &s.vel,
                &mut [
                    &mut s.density,
                    &mut s.temperature,
                    &mut s.fuel,
                    &mut s.flame,
                    &mut s.heat,
                ],
                &mut scratch,
                1.0,
                Scheme::MacCormack,
            )
        })
    });
    g.bench_function("block_refill_velocity", |b| {
        // One padded velocity block per tile, as each advection pass does.
        let s = base.clone();
        let mut block = Block::filled(Vec3::ZERO);
        b.iter(|| {
            for &c in s.topo.coords() {
                block.refill(&TileRing::new(&s.topo, c), &s.vel);
                std::hint::black_box(&block);
            }
        })
    });
    g.bench_function("advect_velocity_maccormack", |b| {
        let mut s = base.clone();
        let mut scratch = PyroScratch::copies(&s.density);
        b.iter(|| advect_velocity(&s.topo, &mut s.vel, &mut scratch, 0.5, Scheme::MacCormack))
    });
    for (name, pre) in [
        ("projection_pcg_jacobi", Preconditioner::Jacobi),
        ("projection_pcg_tile_cholesky", Preconditioner::TileCholesky),
        ("projection_mgpcg", Preconditioner::Multigrid),
    ] {
        g.bench_function(name, |b| {
            let s = base.clone();
            let nb = Neighbours::new(&s.topo);
            let cells = Cells::classify(&s.topo, &nb, &[]);
            let mut scratch = PyroScratch::copies(&s.density);
            let mut work = ProjectionScratch::default();
            b.iter(|| {
                let mut vel = s.vel.clone();
                let mut p = Field::new(&s.topo, 0.0f32); // cold start: worst case
                let mut target = s.divergence.clone();
                target.fill(0.0);
                let solve = Projection {
                    topo: &s.topo,
                    neighbours: &nb,
                    cells: &cells,
                    colliders: &[],
                    target: &target,
                    tolerance: 1e-4,
                    max_iterations: 1000,
                    preconditioner: pre,
                };
                project(&solve, &mut vel, &mut p, &mut scratch, &mut work)
            })
        });
    }
    g.bench_function("full_step", |b| {
        let params = PyroParameters {
            voxel_size: 0.05,
            ..Default::default()
        };
        let mut solver = PyroSolver::new(&params);
        solver.resize_container = false;
        let sources = Sources::empty(base.topo.transform);
        b.iter_batched(
            || base.clone(),
            |mut s| solver.step(&mut s, &sources, &[], 1.0 / 48.0).unwrap(),
            criterion::BatchSize::LargeInput,
        )
    });
    g.finish();
}

criterion_group!(pyro, benches);
criterion_main!(pyro);
