//! Shared set-up of the pipeline tests: the default scene coarsened so a
//! frame of the whole pipeline takes a fraction of a second.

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
