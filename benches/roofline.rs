//! Roofline of the default shot: how far each pyro stage and the hair step
//! are from the time this machine's memory bandwidth alone would allow.
//!
//! 1. **Bandwidth.** A copy (`b = a`) and a triad (`a = b + s·c`) over
//!    `f32` arrays of 256 MiB each (far beyond the caches), on every core,
//!    best of five; bytes counted as STREAM counts them (8 and 12 per
//!    element, no write-allocate).
//! 2. **The shot.** `firehair simulate` on the built-in default scene; per
//!    stage, the median over frames 12–48 of the log's
//!    `ns_per_voxel_substep` (wall time on all cores); for the hair step,
//!    the hair thread's time per strand vertex per substep, in the shot
//!    (it shares the cores with the fire).
//! 3. **Compulsory bytes.** What a stage must read and write of the state
//!    per active voxel per substep if every field it touches streams
//!    through memory once (f32 4 B, a velocity 12 B); the model is
//!    [`stage_bytes`], from the fields each stage reads and writes.
//! 4. **Ratio.** Measured time ÷ (compulsory bytes ÷ triad bandwidth): 1
//!    means the stage runs at the memory's speed; far above 1, its time is
//!    in arithmetic, gathers, latency or synchronisation, not in traffic.
//!
//! `cargo bench --bench roofline` prints the table (markdown).

use std::process::Command;
use std::time::Instant;

use rayon::prelude::*;

/// Elements per bandwidth array (256 MiB of f32).
const N: usize = 1 << 26;

/// Best GB/s of `f` over five runs moving `bytes`.
fn best_rate(bytes: f64, mut f: impl FnMut()) -> f64 {
    f(); // first touch
    (0..5)
        .map(|_| {
            let t = Instant::now();
            f();
            bytes / t.elapsed().as_secs_f64() / 1e9
        })
        .fold(0.0, f64::max)
}

/// Copy and triad bandwidth, GB/s, on every core of rayon's pool.
fn bandwidth() -> (f64, f64) {
    let mut a = vec![1.0f32; N];
    let mut b = vec![2.0f32; N];
    let c = vec![3.0f32; N];
    let chunk = 1 << 16;
    let copy = best_rate(8.0 * N as f64, || {
        b.par_chunks_mut(chunk)
            .zip(a.par_chunks(chunk))
            .for_each(|(b, a)| b.copy_from_slice(a));
    });
    let triad = best_rate(12.0 * N as f64, || {
        a.par_chunks_mut(chunk)
            .zip(b.par_chunks(chunk).zip(c.par_chunks(chunk)))
            .for_each(|(a, (b, c))| {
                for ((a, b), c) in a.iter_mut().zip(b).zip(c) {
                    *a = b + 0.5 * c;
                }
            });
    });
    std::hint::black_box((&a, &b));
    (copy, triad)
}

/// One frame of the run log, as far as the roofline reads it.
struct Frame {
    substeps: f64,
    active: f64,
    control_voxels: f64,
    fuel_voxels: f64,
    pressure_iterations: f64,
    hair_seconds: f64,
    ns_per_voxel_substep: serde_json::Map<String, serde_json::Value>,
}

/// Compulsory bytes per active voxel per substep of a pyro stage, for
/// `frame`'s share of source and control voxels and its CG iterations.
fn stage_bytes(stage: &str, f: &Frame) -> f64 {
    match stage {
        // Reads density, temperature, fuel and flame to find live tiles.
        "container" => 16.0,
        // On fuel-source voxels: reads the source (8), updates fuel,
        // temperature and density (24).
        "sources" => 32.0 * f.fuel_voxels / f.active,
        // Reads fuel, temperature, flame, heat, density; writes them and
        // the divergence target.
        "combustion" => 20.0 + 24.0,
        // Reads the velocity and five scalars, writes them advected.
        "advection" => 2.0 * (12.0 + 20.0),
        // Buoyancy reads temperature and density and updates the velocity;
        // vorticity confinement reads it, writes and reads the curl, and
        // updates it again.
        "forces" => 8.0 + 24.0 + 12.0 + 24.0 + 24.0,
        // On control voxels: reads the control velocity and weight,
        // updates the velocity.
        "control" => 40.0 * f.control_voxels / f.active,
        // Divergence (reads velocity and target, writes the right side),
        // per CG iteration the least traffic of the operator, the
        // preconditioner's input and output and the three vector updates
        // (52 B), the gradient update of the velocity.
        "projection" => 20.0 + 52.0 * f.pressure_iterations / f.substeps + 28.0,
        // Updates density, temperature, flame, heat and fuel, reads the
        // strand mask.
        "shaping" => 40.0 + 4.0,
        _ => f64::NAN,
    }
}

/// Bytes of one hair vertex's state read and written per substep: position
/// and velocity (f64 ×3 each), a segment's rotation (4 f64) and angular
/// velocity (3 f64), each read and written once.
const HAIR_BYTES_PER_VERTEX: f64 = 2.0 * (48.0 + 56.0);

fn median(mut v: Vec<f64>) -> f64 {
    v.sort_by(|a, b| a.total_cmp(b));
    v[v.len() / 2]
}

fn run_shot() -> (Vec<Frame>, u64, u64) {
    let out = std::env::temp_dir().join(format!("firehair_roofline_{}", std::process::id()));
    let _ = std::fs::remove_dir_all(&out);
    let status = Command::new(env!("CARGO_BIN_EXE_firehair"))
        .args(["simulate", "-q", "-o"])
        .arg(&out)
        .status()
        .expect("firehair runs");
    assert!(status.success(), "the default shot failed");
    let log = std::fs::read_to_string(out.join("firehair.log.jsonl")).unwrap();
    let scene = firehair::scene::Scene::builtin();
    let _ = std::fs::remove_dir_all(&out);
    let frames = log
        .lines()
        .filter_map(|l| serde_json::from_str::<serde_json::Value>(l).ok())
        .filter(|v| v["frame"].as_u64().is_some_and(|f| (12..=48).contains(&f)))
        .map(|v| {
            let p = &v["pyro"];
            Frame {
                substeps: p["substeps"].as_f64().unwrap(),
                active: p["active_voxels"].as_f64().unwrap(),
                control_voxels: v["control_voxels"].as_f64().unwrap(),
                fuel_voxels: v["fuel_voxels"].as_f64().unwrap(),
                pressure_iterations: p["pressure_iterations"].as_f64().unwrap(),
                hair_seconds: v["hair_seconds"].as_f64().unwrap(),
                ns_per_voxel_substep: p["ns_per_voxel_substep"].as_object().unwrap().clone(),
            }
        })
        .filter(|f| f.substeps > 0.0 && f.active > 0.0)
        .collect();
    let hair = &scene.hair;
    (
        frames,
        scene.groom.strands as u64 * hair.divisions as u64,
        hair.substeps as u64,
    )
}

fn main() {
    // `cargo bench` passes `--bench`; a filter or `--list` from the harness
    // is not ours to honour, and `cargo test --benches` must stay quick.
    if std::env::args().any(|a| a == "--list") || !std::env::args().any(|a| a == "--bench") {
        return;
    }
    let (copy, triad) = bandwidth();
    println!(
        "memory bandwidth, {} threads: copy {copy:.1} GB/s, triad {triad:.1} GB/s\n",
        rayon::current_num_threads()
    );
    let (frames, vertices, hair_substeps) = run_shot();
    println!("| stage | measured ns per voxel-substep | compulsory B per voxel-substep | at triad bandwidth, ns | measured ÷ bandwidth-bound |");
    println!("|---|---|---|---|---|");
    let stages = [
        "container",
        "sources",
        "combustion",
        "advection",
        "forces",
        "control",
        "projection",
        "shaping",
    ];
    let (mut total_ns, mut total_bytes) = (0.0, 0.0);
    for s in stages {
        let ns = median(
            frames
                .iter()
                .map(|f| f.ns_per_voxel_substep[s].as_f64().unwrap())
                .collect(),
        );
        let bytes = median(frames.iter().map(|f| stage_bytes(s, f)).collect());
        let bound = bytes / triad; // B ÷ GB/s = ns
        total_ns += ns;
        total_bytes += bytes;
        println!(
            "| {s} | {ns:.0} | {bytes:.1} | {bound:.2} | {:.0}× |",
            ns / bound
        );
    }
    let bound = total_bytes / triad;
    println!(
        "| **pyro** | {total_ns:.0} | {total_bytes:.0} | {bound:.1} | {:.0}× |",
        total_ns / bound
    );
    let hair_ns = median(
        frames
            .iter()
            .map(|f| 1e9 * f.hair_seconds / (vertices * hair_substeps) as f64)
            .collect(),
    );
    let bound = HAIR_BYTES_PER_VERTEX / triad;
    println!(
        "| hair step (per vertex-substep) | {hair_ns:.0} | {HAIR_BYTES_PER_VERTEX:.0} | {bound:.1} | {:.0}× |",
        hair_ns / bound
    );
}
