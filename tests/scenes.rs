//! Every scene under `scenes/` parses and runs two coarse frames of the
//! whole pipeline through the library, after the start frame (the initial
//! state at t = 0: the grids, no fire yet): one `.vdb` per frame holding the
//! scene's grids with finite values and some fire, and the hair OBJ with
//! every strand's vertices.

use std::path::{Path, PathBuf};

use firehair::io::vdb::{self, Leaves};
use firehair::pipeline::{simulate, SimulateOptions};
use firehair::progress::ProgressMode;
use firehair::scene::Scene;

/// Coarse enough for seconds per frame, fine enough for a fire to start.
const COARSE: &[&str] = &[
    "pyro.voxel_size=0.03",
    "groom.strands=8",
    "control.samples=200",
    "output.frame_start=1",
    "output.frame_end=3",
    // A blown-up run fails fast instead of allocating gigabytes.
    "pyro.max_active_voxels=400000",
];

const GRIDS: [&str; 6] = ["density", "temperature", "flame", "heat", "fuel", "vel"];

fn scene_files() -> Vec<PathBuf> {
    let dir = Path::new(env!("CARGO_MANIFEST_DIR")).join("scenes");
    let mut files: Vec<PathBuf> = std::fs::read_dir(dir)
        .unwrap()
        .map(|e| e.unwrap().path())
        .filter(|p| p.extension().is_some_and(|e| e == "toml"))
        .collect();
    files.sort();
    files
}

/// Largest magnitude of a grid; panics on a non-finite value.
fn max_abs(g: &vdb::VdbGrid) -> f32 {
    let mut m = 0.0f32;
    match &g.leaves {
        Leaves::Scalar(ls) => {
            for l in ls {
                for i in l.mask.iter_on() {
                    let v = l.values[i];
                    assert!(v.is_finite(), "{}: {v} at leaf {:?}", g.name, l.origin);
                    m = m.max(v.abs());
                }
            }
        }
        Leaves::Vector(ls) => {
            for l in ls {
                for i in l.mask.iter_on() {
                    let v = l.values[i];
                    assert!(v.is_finite(), "{}: {v} at leaf {:?}", g.name, l.origin);
                    m = m.max(v.length());
                }
            }
        }
        Leaves::Unsupported => panic!("{}: unsupported value type", g.name),
    }
    m
}

#[test]
fn every_scene_runs_two_coarse_frames() {
    let files = scene_files();
    assert!(
        files.len() >= 5,
        "expected default + four thesis looks, found {files:?}"
    );
    for file in files {
        let clock = std::time::Instant::now();
        let mut scene = Scene::load(&file).unwrap_or_else(|e| panic!("{}: {e}", file.display()));
        for s in COARSE {
            scene.apply_override(s).unwrap();
        }
        let stem = file.file_stem().unwrap().to_string_lossy().into_owned();
        let out = std::env::temp_dir().join(format!("fh-scenes-{}-{stem}", std::process::id()));
        let _ = std::fs::remove_dir_all(&out);
        let mut opts = SimulateOptions::new(&out);
        opts.progress = ProgressMode::Quiet;
        let summary = simulate(&scene, &opts).unwrap_or_else(|e| panic!("{stem}: {e}"));
        assert_eq!(summary.frames, 3);
        assert_eq!(
            scene.output.grids.len(),
            GRIDS.len(),
            "{stem} changes output.grids"
        );
        let name = &scene.output.name;
        for frame in 1..=3 {
            let path = out.join(scene.output.frame_file(frame));
            let f = vdb::read(&path).unwrap_or_else(|e| panic!("{stem}: {e}"));
            let mut names: Vec<&str> = f.grids.iter().map(|g| g.name.as_str()).collect();
            names.sort();
            let mut want = GRIDS.to_vec();
            want.sort();
            assert_eq!(names, want, "{stem} frame {frame}");
            let maxes: Vec<(String, f32)> = f
                .grids
                .iter()
                .map(|g| (g.name.clone(), max_abs(g)))
                .collect();
            println!("{stem} frame {frame}: max {maxes:?}");
            let temperature = maxes.iter().find(|(n, _)| n == "temperature").unwrap().1;
            if frame == 1 {
                assert_eq!(temperature, 0.0, "{stem}: fire before the first step");
            } else {
                assert!(temperature > 0.0, "{stem} frame {frame}: no fire");
            }

            let obj = out.join(format!("{name}_hair.{frame:04}.obj"));
            let text = std::fs::read_to_string(&obj).unwrap_or_else(|e| panic!("{obj:?}: {e}"));
            let vertices = text.lines().filter(|l| l.starts_with("v ")).count();
            // An artist's groom from the stage has its own count of strands.
            let strands = match scene.shot.groom_curves.is_empty() {
                true => scene.groom.strands as usize,
                false => {
                    let f = scene.output.frame_start as i64;
                    firehair::body::load_curves(&scene.shot, "shot.groom_curves", 24.0, f, f)
                        .unwrap()
                        .len()
                }
            };
            // A crowd has every instance's strands.
            let heads = scene.crowd.instances.len().max(1);
            let want = heads * strands * scene.hair.divisions as usize;
            assert_eq!(vertices, want, "{stem} frame {frame}: hair OBJ vertices");
        }
        println!(
            "{stem}: 2 frames in {:.1} s, {} max active voxels, {} cache bytes",
            clock.elapsed().as_secs_f64(),
            summary.max_active_voxels,
            summary.cache_bytes
        );
        std::fs::remove_dir_all(&out).unwrap();
    }
}
