//! The shot as a USD stage, read back by Pixar's own reader: `simulate`
//! writes `DIR/<name>.usda`, and `tests/usd/check_stage.py` (usd-core, in
//! the virtual environment the README's test command makes) checks that
//! every field resolves to a `.vdb` holding its grid at every frame, that
//! the curves equal the OBJ strands exactly, that the time codes cover the
//! frames, and that Pixar's validators pass. Tampering with a strand after
//! the stage is written makes the same check fail. A mesh head
//! (`groom.scalp = "mesh"`) is on the stage as that OBJ, moved by the head's
//! pose, and no sphere.
//!
//! The interpreter is `$FIREHAIR_USD_PYTHON`, else `target/usd-venv/bin/python`
//! (made by `python3 -m venv --system-site-packages target/usd-venv &&
//! target/usd-venv/bin/pip install usd-core`).

mod usd_common;

use std::path::{Path, PathBuf};
use std::process::{Command, Output};

use usd_common::{run_source, usd_python};

#[allow(dead_code)]
mod common;
use common::{firehair, firehair_ok};

/// Runs the usd-core check on a stage of frames `first..=last`.
fn check(stage: &Path, first: u32, last: u32, fov: f32) -> Output {
    check_with(stage, first, last, fov, &[])
}

/// As [`check`], with more arguments for the script.
fn check_with(stage: &Path, first: u32, last: u32, fov: f32, more: &[&str]) -> Output {
    let script = Path::new(env!("CARGO_MANIFEST_DIR")).join("tests/usd/check_stage.py");
    Command::new(usd_python())
        .arg(script)
        .arg(stage)
        .args(["--first", &first.to_string(), "--last", &last.to_string()])
        .args(["--fps", "24", "--fov", &fov.to_string()])
        .args(more)
        .output()
        .unwrap()
}

fn temp(name: &str) -> PathBuf {
    let d = std::env::temp_dir().join(format!("fh-usd-{name}-{}", std::process::id()));
    let _ = std::fs::remove_dir_all(&d);
    d
}

const COARSE: [&str; 6] = [
    "--set",
    "pyro.voxel_size=0.04",
    "--set",
    "groom.strands=8",
    "--set",
    "render.fov=35",
];

#[test]
fn usd_core_reads_the_shot_as_the_cache_holds_it() {
    let dir = temp("shot");
    let d = dir.to_str().unwrap();
    let mut args = vec!["simulate", "-q", "-o", d, "--frames", "3-7"];
    args.extend(COARSE);
    firehair_ok(&args);
    let stage = dir.join("firehair.usda");
    assert!(stage.is_file(), "simulate wrote no stage");
    let c = check(&stage, 3, 7, 35.0);
    let report = String::from_utf8_lossy(&c.stdout);
    assert!(
        c.status.success(),
        "{report}{}",
        String::from_utf8_lossy(&c.stderr)
    );
    assert!(
        report.contains("checked 5 frames, 6 fields, 5 files"),
        "{report}"
    );

    // The same stage written again by `firehair usd` is the same text.
    let before = std::fs::read(&stage).unwrap();
    firehair_ok(&["usd", "-q", d]);
    assert_eq!(std::fs::read(&stage).unwrap(), before);

    // A strand moved after the stage was written: the check sees it.
    let obj = dir.join("firehair_hair.0005.obj");
    let text = std::fs::read_to_string(&obj).unwrap();
    let moved = text.replacen("\nv ", "\nv 0.25 1.5 0.5 # was: ", 1);
    assert_ne!(moved, text);
    std::fs::write(&obj, moved).unwrap();
    let c = check(&stage, 3, 7, 35.0);
    let report = String::from_utf8_lossy(&c.stdout);
    assert!(
        !c.status.success() && report.contains("differ from the OBJ"),
        "{report}"
    );
    // So does a missing frame of the fire.
    std::fs::write(&obj, text).unwrap();
    std::fs::remove_file(dir.join("firehair.0006.vdb")).unwrap();
    let c = check(&stage, 3, 7, 35.0);
    let report = String::from_utf8_lossy(&c.stdout);
    assert!(
        !c.status.success() && report.contains("frame 6"),
        "{report}"
    );
    std::fs::remove_dir_all(&dir).unwrap();
}

#[test]
fn the_stage_is_optional_and_bad_folders_are_user_errors() {
    let dir = temp("opts");
    let d = dir.to_str().unwrap();
    let mut args = vec!["simulate", "-q", "-o", d, "--frames", "1-2", "--hair-only"];
    args.extend(COARSE);
    args.extend(["--set", "output.usd=false"]);
    assert!(firehair(&args).status.success());
    assert!(
        !dir.join("firehair.usda").exists(),
        "output.usd = false wrote a stage"
    );

    // A hair-only cache still has strands, character and camera (no fire samples).
    let out = firehair_ok(&["usd", d]);
    let err = String::from_utf8_lossy(&out.stderr);
    assert!(err.contains("2 frames (0 with fire)"), "{err}");

    // Two caches in one folder: the name must be chosen.
    let scene = std::fs::read_to_string(dir.join("firehair.scene.toml")).unwrap();
    let other = scene.replacen("name = \"firehair\"", "name = \"other\"", 1);
    assert_ne!(other, scene);
    std::fs::write(dir.join("other.scene.toml"), other).unwrap();
    let out = firehair(&["usd", d]);
    let err = String::from_utf8_lossy(&out.stderr);
    assert_eq!(out.status.code(), Some(2), "{err}");
    assert!(err.contains("--name") && err.contains("other"), "{err}");
    let out = firehair(&["usd", d, "--name", "other"]);
    let err = String::from_utf8_lossy(&out.stderr);
    assert_eq!(out.status.code(), Some(2), "{err}");
    assert!(err.contains("no hair files other_hair"), "{err}");
    assert!(firehair(&["usd", d, "--name", "firehair"]).status.success());

    // Not a cache folder.
    let empty = temp("empty");
    std::fs::create_dir_all(&empty).unwrap();
    let out = firehair(&["usd", empty.to_str().unwrap()]);
    assert_eq!(out.status.code(), Some(2));
    assert!(String::from_utf8_lossy(&out.stderr).contains("scene.toml"));
    std::fs::remove_dir_all(&dir).unwrap();
    std::fs::remove_dir_all(&empty).unwrap();
}

#[test]
fn a_mesh_head_is_the_obj_on_the_stage() {
    let dir = temp("mesh");
    std::fs::create_dir_all(&dir).unwrap();
    // A tall box (quads, so the stage holds their triangles) around the head
    // centre, and one triangle's corner given by a negative index.
    let obj = dir.join("head.obj");
    let mut text = String::new();
    for i in 0..8 {
        let s = |b: usize| if i >> b & 1 == 1 { 1.0 } else { -1.0 };
        text += &format!("v {} {} {}\n", 0.07 * s(0), 1.62 + 0.15 * s(1), 0.09 * s(2));
    }
    text += "f 1 3 4 2\nf 5 6 8 7\nf 1 2 6 5\nf 3 7 8 4\nf 1 5 7 3\nf 2 4 8 -3\n";
    std::fs::write(&obj, &text).unwrap();
    let (d, o) = (dir.to_str().unwrap(), obj.to_str().unwrap());
    let mesh = format!("groom.mesh={o}");
    let mut args = vec!["simulate", "-q", "-o", d, "--frames", "1-2"];
    args.extend(COARSE);
    args.extend(["--set", "groom.scalp=mesh", "--set", &mesh]);
    args.extend(["--set", "character.motion=dance"]);
    firehair_ok(&args);
    let stage = dir.join("firehair.usda");
    let head = ["--head-mesh", o];
    let c = check_with(&stage, 1, 2, 35.0, &head);
    let report = String::from_utf8_lossy(&c.stdout);
    assert!(
        c.status.success(),
        "{report}{}",
        String::from_utf8_lossy(&c.stderr)
    );
    let usda = std::fs::read_to_string(&stage).unwrap();
    assert!(usda.contains("def Xform \"Head\"") && !usda.contains("def Sphere"));

    // The check sees a mesh that is not the OBJ, and a sphere where a mesh should be.
    let moved = text.replacen("v -0.07", "v -0.08", 1);
    assert_ne!(moved, text);
    std::fs::write(&obj, moved).unwrap();
    let c = check_with(&stage, 1, 2, 35.0, &head);
    let report = String::from_utf8_lossy(&c.stdout);
    assert!(
        !c.status.success() && report.contains("points differ"),
        "{report}"
    );
    std::fs::write(&obj, &text).unwrap();
    let sphere = dir.join("sphere");
    let s = sphere.to_str().unwrap();
    let mut args = vec!["simulate", "-q", "-o", s, "--frames", "1-2"];
    args.extend(COARSE);
    assert!(firehair(&args).status.success());
    let c = check_with(&sphere.join("firehair.usda"), 1, 2, 35.0, &head);
    let report = String::from_utf8_lossy(&c.stdout);
    assert!(
        !c.status.success() && report.contains("the head is a Sphere"),
        "{report}"
    );
    std::fs::remove_dir_all(&dir).unwrap();
}

/// The studio's body on the stage: `scenes/usd_character.toml` writes a
/// reference to the walker's stage under a transform from its Z-up
/// centimetres; Pixar's reader composes it, skins it
/// (`tests/usd/bake_skinning.py` on our stage) and lands every point where
/// firehair simulated against it, within 1e-5 of the body's height; the
/// validators pass.
#[test]
fn a_usd_body_is_referenced_and_lands_where_it_was_simulated() {
    let dir = temp("body");
    let root = Path::new(env!("CARGO_MANIFEST_DIR"));
    let scene = root.join("scenes/usd_character.toml");
    let (d, s) = (dir.to_str().unwrap(), scene.to_str().unwrap());
    let mut args = vec!["simulate", s, "-q", "-o", d, "--frames", "1-3"];
    args.extend(COARSE);
    let out = Command::new(env!("CARGO_BIN_EXE_firehair"))
        .args(&args)
        .current_dir(root)
        .output()
        .unwrap();
    assert!(
        out.status.success(),
        "{}",
        String::from_utf8_lossy(&out.stderr)
    );
    let stage = dir.join("usd_character.usda");
    let prim = "/Shot/Character/Body/Walker/Body";
    let c = check_with(&stage, 1, 3, 35.0, &["--body", prim]);
    let report = String::from_utf8_lossy(&c.stdout);
    assert!(
        c.status.success(),
        "{report}{}",
        String::from_utf8_lossy(&c.stderr)
    );
    // Pixar's skinning of the composed body, in our stage's metres, Y up.
    let json = dir.join("baked.json");
    let script = root.join("tests/usd/bake_skinning.py");
    let b = Command::new(usd_python())
        .arg(script)
        .arg(&stage)
        .arg(prim)
        .args(["--frames", "1,2,3"])
        .arg(&json)
        .output()
        .unwrap();
    assert!(b.status.success(), "{}", String::from_utf8_lossy(&b.stderr));
    let baked: serde_json::Value =
        serde_json::from_str(&std::fs::read_to_string(&json).unwrap()).unwrap();
    assert_eq!(baked["upAxis"], "Y");
    assert_eq!(baked["metersPerUnit"], 1.0);
    std::env::set_current_dir(root).unwrap();
    let scene = firehair::scene::Scene::load(&scene).unwrap();
    let body = firehair::body::Body::load(&scene.shot, 24.0, 1, 3).unwrap();
    for f in 1..=3i64 {
        let ours = body.frame_points(f);
        let theirs = baked["frames"][f.to_string()].as_array().unwrap();
        assert_eq!(ours.len(), theirs.len());
        let worst = ours
            .iter()
            .zip(theirs)
            .map(|(p, q)| {
                let q: Vec<f32> = q
                    .as_array()
                    .unwrap()
                    .iter()
                    .map(|c| c.as_f64().unwrap() as f32)
                    .collect();
                p.distance(glam::Vec3::new(q[0], q[1], q[2]))
            })
            .fold(0.0f32, f32::max);
        assert!(
            worst <= 1.8e-5,
            "frame {f}: the stage's body is {worst:.2e} m off the simulated one"
        );
    }
    std::fs::remove_dir_all(&dir).unwrap();
}

/// The stage counts real fire: frame 1 (the state at t = 0, before any
/// fire) and a cut `.vdb` are not "with fire". The run counts the frames it
/// cached as it writes them; `usd` reads them back, to the same count.
#[test]
fn frames_with_fire_are_frames_whose_cache_burns() {
    let dir = temp("burning");
    let d = dir.to_str().unwrap();
    let mut args = vec!["simulate", "-o", d, "--frames", "1-3"];
    args.extend(COARSE);
    let run = firehair_ok(&args);
    let err = String::from_utf8_lossy(&run.stderr);
    assert!(err.contains("3 frames (2 with fire)"), "{err}");
    let out = firehair(&["usd", d]);
    let err = String::from_utf8_lossy(&out.stderr);
    assert!(err.contains("3 frames (2 with fire)"), "{err}");
    let cut = dir.join("firehair.0003.vdb");
    let bytes = std::fs::read(&cut).unwrap();
    std::fs::write(&cut, &bytes[..bytes.len() / 2]).unwrap();
    let out = firehair(&["usd", d]);
    let err = String::from_utf8_lossy(&out.stderr);
    assert!(err.contains("3 frames (1 with fire)"), "{err}");
    std::fs::remove_dir_all(&dir).unwrap();
}

/// The stage's camera position at frames 1–6 as usd-core computes it (and
/// what it printed).
fn staged_camera(dir: &Path, stage: &Path) -> (Vec<glam::Vec3>, String) {
    let text = run_source(
        &dir.join("read_camera"),
        "import sys\nfrom pxr import Usd, UsdGeom\n\
         s = Usd.Stage.Open(sys.argv[1])\n\
         c = UsdGeom.Xformable(s.GetPrimAtPath('/Shot/Camera'))\n\
         for f in range(1, 7):\n    print(*c.ComputeLocalToWorldTransform(f).ExtractTranslation())\n",
        &[stage.to_str().unwrap()],
    );
    let staged: Vec<glam::Vec3> = text
        .lines()
        .map(|l| {
            let v: Vec<f32> = l.split_whitespace().map(|x| x.parse().unwrap()).collect();
            glam::Vec3::new(v[0], v[1], v[2])
        })
        .collect();
    assert_eq!(staged.len(), 6, "{text}");
    (staged, text)
}

/// Each of `staged` (frames 1, 2, …) is where the renders put the camera.
fn assert_at_the_renders_camera(
    staged: &[glam::Vec3],
    cams: &firehair::render::shot_camera::FrameCameras,
    render: &firehair::render::RenderParameters,
) {
    for (k, p) in staged.iter().enumerate() {
        let want = cams.params_at(render, k as u32 + 1).camera_position;
        assert!(
            p.distance(want) < 1e-4,
            "frame {}: stage {p}, renders {want}",
            k + 1
        );
    }
}

/// A tracking camera (`render.camera_follow`) is time-sampled on the stage
/// where the renders put it at every frame.
#[test]
fn a_tracking_camera_is_sampled_where_the_renders_put_it() {
    use firehair::hair::crowd::characters_at_frames;
    use firehair::render::shot_camera::FrameCameras;
    let dir = temp("tracking");
    let root = Path::new(env!("CARGO_MANIFEST_DIR"));
    let scene_file = root.join("scenes/stiff_short_walk.toml");
    let (d, s) = (dir.to_str().unwrap(), scene_file.to_str().unwrap());
    let mut args = vec!["simulate", s, "-q", "-o", d, "--frames", "1-6"];
    args.extend(COARSE);
    firehair_ok(&args);
    let stage = dir.join("stiff_short_walk.usda");
    let (staged, text) = staged_camera(&dir, &stage);
    let scene = firehair::scene::Scene::load(&scene_file).unwrap();
    assert_eq!(scene.render.camera_follow, 1.0);
    let o = &scene.output;
    let cams = FrameCameras::still()
        .followed(
            &scene.render,
            || characters_at_frames(scene.hair_sections(), &scene.crowd),
            scene.character.head_centre,
            o.frame_start..=o.frame_end + 1,
        )
        .unwrap();
    assert_at_the_renders_camera(&staged, &cams, &scene.render);
    // The walk moved it (0.8 m/s for 5 frames at 24 fps).
    assert!(
        (staged[5].z - staged[0].z - 0.8 * 5.0 / 24.0).abs() < 0.02,
        "{text}"
    );
    std::fs::remove_dir_all(&dir).unwrap();
}

/// A dolly (`render.camera_dolly`) is time-sampled on the stage where the
/// renders put the camera, and moves it along its view.
#[test]
fn a_dolly_is_sampled_where_the_renders_put_it() {
    use firehair::render::shot_camera::FrameCameras;
    let dir = temp("dolly");
    let d = dir.to_str().unwrap();
    let dolly =
        "render.camera_dolly={ interpolation = \"linear\", points = [[0.0, 1.0], [1.0, 0.5]] }";
    let mut args = vec!["simulate", "-q", "-o", d, "--frames", "1-6", "--set", dolly];
    args.extend(COARSE);
    firehair_ok(&args);
    let stage = dir.join("firehair.usda");
    let (staged, _) = staged_camera(&dir, &stage);
    let scene = firehair::scene::Scene::load(&dir.join("firehair.scene.toml")).unwrap();
    let o = &scene.output;
    let cams = FrameCameras::still().dollied(&scene.render, o.frame_start, o.frame_end);
    assert_at_the_renders_camera(&staged, &cams, &scene.render);
    // Halfway to its look-at point by the last frame.
    let r = &scene.render;
    let (first, last) = (
        staged[0].distance(r.camera_look_at),
        staged[5].distance(r.camera_look_at),
    );
    assert!((last / first - 0.5).abs() < 1e-3, "{first} -> {last}");
    std::fs::remove_dir_all(&dir).unwrap();
}
