//! The studio's character per frame (criterion): a 50,000-vertex skinned
//! walker (`scenes/usd/make_walker.py --density=3.5`, made once into
//! `target/bench/walker50k.usdc` with the usd-core of `target/usd-venv`),
//! read and skinned. Reported per frame:
//! - `read_72_frames`: opening the stage and reading the mesh, influences and
//!   72 frames of skinning transforms, divided by 72 in the note;
//! - `skin_one_frame`: linear blend skinning of one frame into shot space;
//! - `surface_one_interval`: one frame interval's surface (two frames'
//!   points, the hierarchy refit), what each hair frame and fire frame use;
//! - `closest_point`: one exact closest-point search against it;
//! - `query`: what the fire's cells ask at the same points (exact near the
//!   surface, a bound and the side farther away).
//!
//! ```text
//! cargo bench --bench body
//! ```

use std::path::{Path, PathBuf};
use std::process::Command;

use criterion::{criterion_group, criterion_main, Criterion};
use firehair::body::{Body, ShotParameters};
use glam::Vec3;

fn walker50k() -> Option<PathBuf> {
    let root = Path::new(env!("CARGO_MANIFEST_DIR"));
    let out = root.join("target/bench/walker50k.usdc");
    if out.is_file() {
        return Some(out);
    }
    std::fs::create_dir_all(out.parent()?).ok()?;
    let python = root.join("target/usd-venv/bin/python");
    let ok = Command::new(python)
        .arg(root.join("scenes/usd/make_walker.py"))
        .arg(&out)
        .arg("--density=3.5")
        .status()
        .ok()?
        .success();
    ok.then_some(out)
}

fn bench(c: &mut Criterion) {
    let Some(file) = walker50k() else {
        eprintln!("body bench: no target/usd-venv with usd-core to build the 50k walker; skipped");
        return;
    };
    let shot = ShotParameters {
        usd_file: file.display().to_string(),
        ..Default::default()
    };
    let body = Body::load(&shot, 24.0, 1, 72).unwrap();
    eprintln!(
        "body bench: {} points, {} triangles",
        body.topology().vertex_count,
        body.topology().triangles.len()
    );
    let mut g = c.benchmark_group("body");
    g.sample_size(10);
    g.bench_function("read_72_frames", |b| {
        b.iter(|| Body::load(&shot, 24.0, 1, 72).unwrap())
    });
    g.sample_size(30);
    let mut f = 0i64;
    g.bench_function("skin_one_frame", |b| {
        b.iter(|| {
            // A new frame each time: past the cache of a few frames.
            f = (f + 5) % 70;
            body.frame_points(f + 1)
        })
    });
    let mut t = 0u32;
    g.bench_function("surface_one_interval", |b| {
        b.iter(|| {
            t = (t + 7) % 60;
            body.surface_at(t as f32 / 24.0 + 0.5 / 24.0)
        })
    });
    let (surface, s) = body.surface_at(0.5);
    let mut k = 0u32;
    g.bench_function("closest_point", |b| {
        b.iter(|| {
            k = k.wrapping_add(1);
            let a = k as f32 * 0.618;
            let p = Vec3::new(
                0.15 * a.cos(),
                1.6 + 0.1 * (a * 0.7).sin(),
                0.4 + 0.15 * a.sin(),
            );
            surface.closest(p, s)
        })
    });
    // The fire's cells ask everywhere around the head, inside the body too.
    let mut k = 0u32;
    g.bench_function("query", |b| {
        b.iter(|| {
            k = k.wrapping_add(1);
            let a = k as f32 * 0.618;
            let p = Vec3::new(
                0.15 * a.cos(),
                1.6 + 0.1 * (a * 0.7).sin(),
                0.4 + 0.15 * a.sin(),
            );
            surface.query(p, s)
        })
    });
    g.finish();
}

criterion_group!(benches, bench);
criterion_main!(benches);
