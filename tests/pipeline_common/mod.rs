//! Shared set-up of the pipeline tests: the default scene coarsened so a
//! frame of the whole pipeline takes a fraction of a second, and the
//! helpers of the tests that run the binary and signal it.

use firehair::scene::Scene;

/// Overrides that coarsen the default scene for tests.
pub const COARSE: [&str; 4] = [
    "pyro.voxel_size=0.03",
    "groom.strands=8",
    "control.samples=200",
    "pyro.max_active_voxels=400000",
];

/// The default scene, coarsened, for frames 1..=`frames`, with `extra` overrides last.
pub fn coarse_scene(frames: u32, extra: &[&str]) -> Scene {
    let mut scene = Scene::builtin();
    let range = [
        "output.frame_start=1".to_string(),
        format!("output.frame_end={frames}"),
    ];
    for s in COARSE
        .iter()
        .map(|s| s.to_string())
        .chain(range)
        .chain(extra.iter().map(|s| s.to_string()))
    {
        scene.apply_override(&s).unwrap();
    }
    scene
}

/// Lines in `dir`'s run log: the frames whose files are complete.
pub fn logged_frames(dir: &std::path::Path) -> usize {
    std::fs::read_to_string(dir.join("firehair.log.jsonl")).map_or(0, |t| t.lines().count())
}

/// Waits until `done`, failing the test after `limit` ("never {what}").
pub fn wait_until(what: &str, limit: std::time::Duration, mut done: impl FnMut() -> bool) {
    let t = std::time::Instant::now();
    while !done() {
        assert!(t.elapsed() < limit, "never {what}");
        std::thread::sleep(std::time::Duration::from_millis(10));
    }
}

/// Sends `signal` to a child process.
pub fn send(child: &std::process::Child, signal: i32) {
    // SAFETY: signalling our own child.
    assert_eq!(unsafe { libc::kill(child.id() as libc::pid_t, signal) }, 0);
}

/// A run's frame files (every cache, hair OBJ and sidecar of a folder, not
/// the log or checkpoints) by name, with their bytes.
pub fn frame_files(dir: &std::path::Path) -> std::collections::BTreeMap<String, Vec<u8>> {
    std::fs::read_dir(dir)
        .unwrap()
        .flatten()
        .map(|e| e.file_name().to_string_lossy().into_owned())
        .filter(|n| n.ends_with(".vdb") || n.ends_with(".obj") || n.ends_with(".json"))
        .map(|n| (n.clone(), std::fs::read(dir.join(&n)).unwrap()))
        .collect()
}

/// Every `.vdb` of a folder, by name, with its bytes.
pub fn vdbs(dir: &std::path::Path) -> Vec<(String, Vec<u8>)> {
    let mut v: Vec<(String, Vec<u8>)> = std::fs::read_dir(dir)
        .unwrap()
        .flatten()
        .map(|e| e.file_name().to_string_lossy().into_owned())
        .filter(|n| n.ends_with(".vdb"))
        .map(|n| (n.clone(), std::fs::read(dir.join(&n)).unwrap()))
        .collect();
    v.sort();
    v
}
