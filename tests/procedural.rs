//! Procedural fire-hair (thesis §9.1, `[procedural]`): the volume built
//! straight from the strands is deterministic on any thread count, lies
//! within the documented reach of its strands, honours its ramps at their
//! control points, and, run as a shot (`simulate --procedural`), writes
//! the cache a simulated shot writes and reads as hair.
//!
//! `cargo test --release --test procedural`

#[allow(dead_code)]
mod common;
#[allow(dead_code)]
mod pipeline_common;

use firehair::grid::{offset_to_local, tile_origin, Field, Topology, Transform};
use firehair::hair::strand::{HairFrame, Strand};
use firehair::params::ramp::{Interpolation, Ramp};
use firehair::procedural::licks::{lick_reach, strand_licks};
use firehair::procedural::pieces::{strand_pieces, AlongStrand, Piece};
use firehair::procedural::{ProceduralBuilder, ProceduralFire, ProceduralParameters};
use firehair::tools::activate::segment_distance;
use glam::{IVec3, Vec3};
use pipeline_common::frame_files;

/// A small head of moving strands: curved, swinging, some crossing.
fn head(time: f32) -> HairFrame {
    let strands = (0..12)
        .map(|i| {
            let a = i as f32 * 0.52;
            let root = Vec3::new(a.cos(), 1.0, a.sin()) * 0.08 + Vec3::Y * 1.6;
            let points: Vec<Vec3> = (0..16)
                .map(|k| {
                    let u = k as f32 / 15.0;
                    let swing = (time * 3.0 + a).sin() * 0.08 * u * u;
                    root + Vec3::new(
                        0.05 * u * (a + 6.0 * u).cos() + swing,
                        0.3 * u,
                        0.05 * u * (a + 6.0 * u).sin(),
                    )
                })
                .collect();
            let velocities = (0..16)
                .map(|k| {
                    let u = k as f32 / 15.0;
                    Vec3::X * ((time * 3.0 + a).cos() * 0.24 * u * u) + Vec3::Z * 0.4
                })
                .collect();
            Strand {
                points,
                velocities,
                radius: 0.001,
            }
        })
        .collect();
    HairFrame { time, strands }
}

fn lattice() -> Transform {
    Transform::new(0.01, Vec3::ZERO)
}

/// Every field of a fire, tile by tile, as bits.
fn bits(fire: &ProceduralFire) -> Vec<u32> {
    let s = &fire.state;
    let mut out: Vec<u32> = s
        .topo
        .coords()
        .iter()
        .flat_map(|c| c.to_array())
        .map(|v| v as u32)
        .collect();
    out.extend(s.topo.masks().iter().map(|m| m.count()));
    for f in [&s.temperature, &s.heat, &s.density, &s.flame, &s.fuel] {
        out.extend(f.tiles().iter().flat_map(|t| t.iter()).map(|v| v.to_bits()));
    }
    out.extend(
        s.vel
            .tiles()
            .iter()
            .flat_map(|t| t.iter())
            .flat_map(|v| v.to_array())
            .map(f32::to_bits),
    );
    out
}

fn build_on(threads: usize, frame: &HairFrame, p: &ProceduralParameters) -> ProceduralFire {
    let pool = rayon::ThreadPoolBuilder::new()
        .num_threads(threads)
        .build()
        .unwrap();
    pool.install(|| ProceduralBuilder::new().build(frame, p, lattice()))
}

#[test]
fn a_frame_is_the_same_every_time_and_on_any_thread_count() {
    let p = ProceduralParameters::default();
    let frame = head(0.7);
    let one = build_on(1, &frame, &p);
    assert!(
        one.report.active_voxels > 1000 && one.report.licks > 0,
        "{:?}",
        one.report
    );
    let reference = bits(&one);
    for threads in [2, 3, 4] {
        assert!(
            bits(&build_on(threads, &frame, &p)) == reference,
            "{threads} threads differ"
        );
    }
    // A builder reused after another frame gives the same bits (no scratch leaks in).
    let mut builder = ProceduralBuilder::new();
    builder.build(&head(0.3), &p, lattice());
    assert!(bits(&builder.build(&frame, &p, lattice())) == reference);
    // And the look moves: another time, another fire; another seed, another fire.
    assert!(bits(&build_on(2, &head(0.74), &p)) != reference);
    let other = ProceduralParameters {
        seed: 2,
        ..p.clone()
    };
    assert!(bits(&build_on(2, &frame, &other)) != reference);
}

/// Every voxel of `state` and its centre in metres.
fn voxels(topo: &Topology) -> Vec<(usize, usize, Vec3)> {
    let mut out = Vec::new();
    for (s, (c, m)) in topo.coords().iter().zip(topo.masks()).enumerate() {
        for o in m.iter_on() {
            out.push((
                s,
                o,
                topo.transform
                    .index_to_world(tile_origin(*c) + offset_to_local(o)),
            ));
        }
    }
    out
}

/// The tube pieces and the licks of `frame`.
fn pieces(frame: &HairFrame, p: &ProceduralParameters) -> (Vec<Piece>, Vec<Piece>) {
    let (mut tubes, mut licks) = (Vec::new(), Vec::new());
    let mut along = AlongStrand::default();
    for (i, s) in frame.strands.iter().enumerate() {
        strand_pieces(s, i, p, &mut along, &mut tubes);
        strand_licks(&along, i, p, frame.time, &mut licks);
    }
    (tubes, licks)
}

#[test]
fn the_fire_lies_within_the_documented_reach_of_the_strands() {
    // A large displacement, so an unclamped curl noise would carry fire out.
    let p = ProceduralParameters {
        noise_amplitude: 0.03,
        noise_frequency: 30.0,
        ..Default::default()
    };
    let frame = head(0.9);
    let fire = ProceduralBuilder::new().build(&frame, &p, lattice());
    let (tubes, licks) = pieces(&frame, &p);
    assert!(!licks.is_empty());
    let max_speed = frame
        .strands
        .iter()
        .flat_map(|s| &s.velocities)
        .fold(0.0f32, |m, v| m.max(v.length()));
    let displaced = 2.0 * p.noise_amplitude;
    let ramp_max = p
        .radius_ramp
        .points()
        .iter()
        .fold(0.0f32, |m, q| m.max(q.1));
    let (mut near_tube, mut near_lick, mut far) = (0, 0, 0.0f32);
    for (s, o, x) in voxels(&fire.state.topo) {
        // Within radius + 2 × noise_amplitude of a strand's resampled axis …
        let tube = tubes
            .iter()
            .map(|c| segment_distance(x, c.a, c.b) - (p.radius * ramp_max + displaced))
            .fold(f32::INFINITY, f32::min);
        if tube < 1e-5 {
            near_tube += 1;
            continue;
        }
        // … or of a lick, born on the tip part of a strand and gone at most
        // lick_reach from it.
        let lick = licks
            .iter()
            .map(|c| segment_distance(x, c.a, c.b) - (c.radius() + displaced))
            .fold(f32::INFINITY, f32::min);
        assert!(
            lick < 1e-5,
            "voxel {x} of tile {s} offset {o} is {tube} m beyond every tube"
        );
        near_lick += 1;
        far = far.max(tube);
    }
    assert!(near_tube > 1000 && near_lick > 0, "{near_tube} {near_lick}");
    // The licks themselves stay within lick_reach of the strands' tip part.
    let tips: Vec<&[Vec3]> = frame.strands.iter().map(|s| &s.points[..]).collect();
    for l in &licks {
        let d = tips
            .iter()
            .flat_map(|pts| pts.windows(2).map(|w| segment_distance(l.b, w[0], w[1])))
            .fold(f32::INFINITY, f32::min);
        assert!(
            d <= lick_reach(&p, max_speed) + 0.01,
            "a lick {d} m from the hair"
        );
    }
    println!("{near_tube} voxels by the tubes, {near_lick} by the licks (up to {far:.3} m past the tubes)");
}

#[test]
fn the_ramps_are_honoured_at_their_control_points() {
    // A straight strand up +y on the lattice, 40 voxels long, radius 4
    // voxels; no noise, no licks, so each field is scale × ramp(u) × falloff(d / r).
    let dx = 0.01;
    let len = 40.0 * dx;
    let strand = Strand {
        points: vec![Vec3::ZERO, Vec3::Y * len],
        velocities: vec![Vec3::ZERO; 2],
        radius: 0.001,
    };
    let frame = HairFrame {
        time: 0.0,
        strands: vec![strand],
    };
    let ramp = |pts: &[(f32, f32)]| Ramp::new(Interpolation::CatmullRom, pts.to_vec());
    let p = ProceduralParameters {
        noise_amplitude: 0.0,
        breakup: 0.0,
        licks: 0.0,
        segments: 8,
        radius: 4.0 * dx,
        radius_ramp: Ramp::constant(1.0),
        temperature_ramp: ramp(&[(0.0, 0.2), (0.25, 1.0), (0.75, 0.4), (1.0, 0.9)]),
        heat_ramp: ramp(&[(0.0, 1.0), (0.5, 0.3), (1.0, 0.6)]),
        density_ramp: ramp(&[(0.0, 0.0), (0.25, 0.7), (1.0, 1.0)]),
        falloff: ramp(&[(0.0, 1.0), (0.25, 0.9), (0.5, 0.4), (1.0, 0.0)]),
        ..Default::default()
    };
    let fire = ProceduralBuilder::new().build(&frame, &p, Transform::new(dx, Vec3::ZERO));
    let s = &fire.state;
    let at = |f: &Field<f32>, x: i32, y: i32| f.get(&s.topo, IVec3::new(x, y, 0));
    let close = |got: f32, want: f32, what: &str| {
        assert!(
            (got - want).abs() <= 1e-4 * want.abs().max(1.0),
            "{what}: {got} against {want}"
        );
    };
    for (u, t) in [(0.25, 1.0), (0.75, 0.4), (1.0, 0.9)] {
        let y = (u * 40.0) as i32;
        close(
            at(&s.temperature, 0, y),
            p.temperature * t,
            &format!("temperature at u {u}"),
        );
    }
    for (u, h) in [(0.5, 0.3), (1.0, 0.6)] {
        let y = (u * 40.0) as i32;
        close(at(&s.heat, 0, y), p.heat * h, &format!("heat at u {u}"));
        close(
            at(&s.flame, 0, y),
            p.flame * p.heat * h,
            &format!("flame at u {u}"),
        );
    }
    close(at(&s.density, 0, 10), p.density * 0.7, "density at u 0.25");
    // Across the tube at u = 0.25 (temperature_ramp 1): the falloff's points.
    for (x, f) in [(1, 0.9), (2, 0.4), (4, 0.0)] {
        close(
            at(&s.temperature, x, 10),
            p.temperature * f,
            &format!("falloff at {x}/4"),
        );
    }
    // The fire flows up the strand at `flow` (the strand is still).
    let v = s.cell_centred_vel().get(&s.topo, IVec3::new(0, 20, 0));
    assert!((v - Vec3::Y * p.flow).length() < 1e-5, "{v}");
}

#[test]
fn a_procedural_shot_writes_the_simulated_shots_cache_and_reads_as_hair() {
    let out = std::env::temp_dir().join(format!("firehair_procedural_{}", std::process::id()));
    let _ = std::fs::remove_dir_all(&out);
    let o = out.to_str().unwrap();
    let run = common::firehair(&[
        "simulate",
        "--procedural",
        "-q",
        "-o",
        o,
        "--frames",
        "1-16",
    ]);
    assert!(
        run.status.success(),
        "{}",
        String::from_utf8_lossy(&run.stderr)
    );
    // The cache holds the simulated shot's grids, the fire in them.
    let file = out.join("firehair.0016.vdb");
    let cache = firehair::io::vdb::read(&file).expect("the cache reads");
    let names: Vec<&str> = cache.grids.iter().map(|g| g.name.as_str()).collect();
    for g in ["density", "temperature", "flame", "heat", "fuel", "vel"] {
        assert!(names.contains(&g), "{g} missing from {names:?}");
    }
    // The log reports the procedural build and the score.
    let log = std::fs::read_to_string(out.join("firehair.log.jsonl")).unwrap();
    let last: serde_json::Value = serde_json::from_str(log.lines().last().unwrap()).unwrap();
    assert!(
        last["procedural"]["active_voxels"].as_u64().unwrap() > 1000,
        "{last}"
    );
    assert_eq!(last["pyro"]["substeps"], 0);
    // Read as hair: the score from the cache, frames 12-16.
    let scored = common::firehair(&["score", o, "--frames", "12-16", "--json"]);
    assert!(
        scored.status.success(),
        "{}",
        String::from_utf8_lossy(&scored.stderr)
    );
    let doc: serde_json::Value = serde_json::from_slice(&scored.stdout).unwrap();
    println!("{doc}");
    let mean = |k: &str| doc["summary"]["mean"][k].as_f64().unwrap();
    assert!(mean("follow") >= 0.9 && mean("near") >= 0.99, "{doc}");
    assert!(mean("cover") >= 0.9 && mean("along") >= 0.8, "{doc}");
    let _ = std::fs::remove_dir_all(&out);
}

#[test]
fn a_killed_procedural_run_resumes_to_the_same_files() {
    use std::os::unix::process::ExitStatusExt;
    let scratch = |tag: &str| {
        let d =
            std::env::temp_dir().join(format!("firehair_procedural_{tag}_{}", std::process::id()));
        let _ = std::fs::remove_dir_all(&d);
        d
    };
    let run = |out: &std::path::Path, extra: &[&str], abort: Option<&str>| {
        let mut cmd = std::process::Command::new(env!("CARGO_BIN_EXE_firehair"));
        cmd.args(["-q", "simulate", "--procedural", "--frames", "1-10", "-o"])
            .arg(out);
        cmd.args(["--set", "groom.strands=12"]).args(extra);
        cmd.env_remove("FIREHAIR_TEST_ABORT_AT");
        if let Some(a) = abort {
            cmd.env("FIREHAIR_TEST_ABORT_AT", a);
        }
        cmd.output().unwrap()
    };
    let whole = scratch("whole");
    assert!(run(&whole, &[], None).status.success());
    let killed = scratch("killed");
    // Killed after frame 6's fire is built (the point the pyro step would be).
    let o = run(&killed, &[], Some("pyro:6"));
    assert_eq!(o.status.signal(), Some(9), "{:?}", o.status);
    let o = run(&killed, &["--resume"], None);
    assert!(o.status.success(), "{}", String::from_utf8_lossy(&o.stderr));
    let (a, b) = (frame_files(&whole), frame_files(&killed));
    assert_eq!(a.len(), 30);
    assert_eq!(a.keys().collect::<Vec<_>>(), b.keys().collect::<Vec<_>>());
    for (name, bytes) in &a {
        assert!(b[name] == *bytes, "{name} differs after the resume");
    }
    let _ = std::fs::remove_dir_all(&whole);
    let _ = std::fs::remove_dir_all(&killed);
}
