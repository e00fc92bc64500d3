//! Preview render speed: 640×360 of a volume the size of a head of fire
//! (0.6 m cube at 0.01 m voxels, noisy density, temperature and flame).
//!
//! Run: `cargo bench --bench render`

use criterion::{criterion_group, criterion_main, Criterion};
use firehair::grid::{Field, Topology, Transform};
use firehair::render::{render, RenderParameters, Volume};
use firehair::tools::noise::fbm;
use glam::{IVec3, Vec3};

/// A flame-like column: noisy density narrowing upward, a hot core.
fn head_of_fire() -> Volume {
    let mut topo = Topology::new(Transform::new(0.01, Vec3::ZERO));
    let tiles: Vec<IVec3> = (-4..4)
        .flat_map(|x| (0..8).flat_map(move |y| (-4..4).map(move |z| IVec3::new(x, y, z))))
        .collect();
    topo.insert_tiles(tiles);
    let mut d = Field::new(&topo, 0.0f32);
    let mut t = Field::new(&topo, 0.0f32);
    for x in -30..30 {
        for y in 0..60 {
            for z in -30..30 {
                let ijk = IVec3::new(x, y, z);
                let p = topo.transform.index_to_world(ijk);
                let r = Vec3::new(p.x, 0.0, p.z).length();
                let radius = 0.25 * (1.0 - p.y / 0.7);
                let n = 0.5 + 0.5 * fbm(p * 12.0, 7, 3);
                let shape = (1.0 - r / radius).clamp(0.0, 1.0);
                d.set(&topo, ijk, shape * n);
                t.set(&topo, ijk, (shape * 2.0 - 0.6).max(0.0) * n);
            }
        }
    }
    let mut v = Volume::new(topo);
    v.density = Some(d);
    v.temperature = Some(t);
    v
}

fn bench(c: &mut Criterion) {
    let v = head_of_fire();
    let p = RenderParameters::default();
    let mut g = c.benchmark_group("render");
    g.sample_size(10);
    g.bench_function("preview_640x360_head_of_fire", |b| {
        b.iter(|| render(&v, &p).unwrap())
    });
    g.finish();
}

criterion_group!(benches, bench);
criterion_main!(benches);
