//! The fire on the studio's character treats the moving body as a solid:
//! its boundary is the skinned surface, moving with the skin's velocity. On
//! the walker (`scenes/usd_character.toml`), the fluid velocity the cache
//! holds in voxels more than two voxels under the surface equals the skin's
//! velocity there (the nearest surface point's frame-to-frame motion): the
//! mean difference is a small fraction of the walking speed. With the body
//! taken out of the fire's colliders the fluid there moves on its own and
//! the check fails.
//!
//! ```text
//! cargo test --release --test body_fire
//! ```

use std::path::Path;

use firehair::body::Body;
use firehair::io::vdb::{self, Leaves};
use firehair::pipeline::{simulate, SimulateOptions};
use firehair::progress::ProgressMode;
use firehair::scene::Scene;
use glam::{IVec3, Vec3};

/// Mean |fluid − skin| velocity (m/s) and mean skin speed over the cached
/// voxels more than two voxels inside the body, frames 2..=last, and how
/// many voxels that was.
fn inside_velocity(out: &Path, scene: &Scene, body: &Body, last: u32) -> (f64, f64, usize) {
    let (mut diff, mut speed, mut n) = (0.0f64, 0.0f64, 0usize);
    let h = scene.pyro.voxel_size;
    for frame in 2..=last {
        let f = vdb::read(&out.join(scene.output.frame_file(frame))).unwrap();
        let g = f.grids.iter().find(|g| g.name == "vel").unwrap();
        let t = (frame - scene.output.frame_start) as f32 / scene.output.fps;
        let (sf, s) = body.surface_at(t);
        let Leaves::Vector(leaves) = &g.leaves else {
            panic!("vel is a vector grid")
        };
        for l in leaves {
            for i in l.mask.iter_on() {
                // OpenVDB's leaf order: x slowest, z fastest.
                let ijk =
                    l.origin + IVec3::new((i >> 6) as i32, ((i >> 3) & 7) as i32, (i & 7) as i32);
                let m = &g.index_to_world;
                let w = |r: usize| {
                    (m[r][0] * ijk.x as f64
                        + m[r][1] * ijk.y as f64
                        + m[r][2] * ijk.z as f64
                        + m[r][3]) as f32
                };
                let p = Vec3::new(w(0), w(1), w(2));
                let c = sf.closest(p, s).unwrap();
                if c.distance < -2.0 * h {
                    diff += (l.values[i] - c.velocity).length() as f64;
                    speed += c.velocity.length() as f64;
                    n += 1;
                }
            }
        }
    }
    (diff / n.max(1) as f64, speed / n.max(1) as f64, n)
}

#[test]
fn the_fire_moves_with_the_body_inside_it() {
    let root = Path::new(env!("CARGO_MANIFEST_DIR"));
    std::env::set_current_dir(root).unwrap();
    let mut scene = Scene::load(&root.join("scenes/usd_character.toml")).unwrap();
    for s in [
        "pyro.voxel_size=0.02",
        "groom.strands=12",
        "output.frame_end=8",
    ] {
        scene.apply_override(s).unwrap();
    }
    let out = std::env::temp_dir().join(format!("fh-body-fire-{}", std::process::id()));
    let _ = std::fs::remove_dir_all(&out);
    let mut opts = SimulateOptions::new(&out);
    opts.progress = ProgressMode::Quiet;
    simulate(&scene, &opts).unwrap();
    let body = Body::load(&scene.shot, scene.output.fps, 1, 8).unwrap();
    let (diff, speed, n) = inside_velocity(&out, &scene, &body, 8);
    eprintln!(
        "{n} voxels inside the body: fluid differs from the skin by {diff:.4} m/s on average \
         (skin speed {speed:.3} m/s)"
    );
    assert!(
        n >= 100,
        "only {n} cached voxels inside the body: the check sees nothing"
    );
    assert!(speed > 0.5, "the skin moves at {speed} m/s: not a walk");
    assert!(
        diff < 0.05 * speed,
        "the fluid inside the body moves {diff:.3} m/s off the skin"
    );
    std::fs::remove_dir_all(&out).unwrap();
}
