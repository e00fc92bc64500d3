//! Memory follows the active region, not the frame count: over a short shot
//! the run log's active voxel count and resident memory change with the
//! fire, and the solver's bytes per active voxel stay within 64.

use firehair::pipeline::{simulate, SimulateOptions};
use firehair::progress::ProgressMode;

mod pipeline_common;

const FRAMES: usize = 6;

#[test]
fn memory_tracks_the_active_region() {
    let scene = pipeline_common::coarse_scene(FRAMES as u32, &[]);
    let out = std::env::temp_dir().join(format!("fh-container-{}", std::process::id()));
    let _ = std::fs::remove_dir_all(&out);
    let mut opts = SimulateOptions::new(&out);
    opts.progress = ProgressMode::Quiet;
    simulate(&scene, &opts).unwrap();
    let log =
        std::fs::read_to_string(out.join(format!("{}.log.jsonl", scene.output.name))).unwrap();
    let lines: Vec<serde_json::Value> = log
        .lines()
        .map(|l| serde_json::from_str(l).unwrap())
        .collect();
    assert_eq!(lines.len(), FRAMES);
    let mut rows = Vec::new();
    for l in &lines {
        let voxels = l["pyro"]["active_voxels"].as_u64().unwrap();
        let rss = l["rss_bytes"].as_u64().unwrap();
        let bpv = l["bytes_per_active_voxel"].as_f64().unwrap();
        println!(
            "frame {}: {voxels} active voxels, rss {:.1} MiB, {bpv:.1} B/active voxel",
            l["frame"],
            rss as f64 / (1u64 << 20) as f64
        );
        assert!(
            bpv > 0.0 && bpv <= 64.0,
            "frame {}: {bpv} B/voxel",
            l["frame"]
        );
        rows.push((voxels, rss));
    }
    let (v0, r0) = rows[0];
    let (vn, rn) = rows[FRAMES - 1];
    assert!(
        rows.iter().any(|r| r.0 != v0),
        "active voxels never change: {rows:?}"
    );
    assert!(
        rows.iter().any(|r| r.1 != r0),
        "rss never changes: {rows:?}"
    );
    // Growth in resident memory is bounded by the growth of the fire: the
    // state at 64 B/voxel, twice over for allocator slack and the cache
    // buffers, plus a fixed 32 MiB (first-use code pages, thread stacks).
    let allowed = vn.saturating_sub(v0) as f64 * 64.0 * 3.0 + 32.0 * (1u64 << 20) as f64;
    let grown = rn as f64 - r0 as f64;
    println!(
        "rss grew {:.1} MiB over {FRAMES} frames while active voxels went {v0} -> {vn} (allowed {:.1} MiB)",
        grown / (1u64 << 20) as f64,
        allowed / (1u64 << 20) as f64
    );
    assert!(grown <= allowed, "rss grew {grown} B, allowed {allowed} B");
    std::fs::remove_dir_all(&out).unwrap();
}
