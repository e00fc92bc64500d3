//! A mesh head is drawn as the mesh: with `groom.scalp = "mesh"` the
//! render's head is the OBJ, posed with the head, not the head sphere.
//!
//! The head is a tall box, 0.14 × 0.30 × 0.18 m around the head centre,
//! seen head-on from 1.5 m with nothing else in the frame (neck and torso
//! moved out of it, no fire). Its silhouette's edges along the middle row and
//! column, read from the character layer's coverage (four sub-pixel rays,
//! so to a quarter pixel), are where the box's corners project by the
//! pinhole formula, within half a pixel; the head sphere's (0.11 m radius)
//! are over 8 px away. Keyframed a second later (+0.1 m in x, yawed 90°)
//! the silhouette has moved and turned with the head.
//!
//! ```text
//! cargo test --release --test render_mesh_head
//! ```

use std::path::{Path, PathBuf};

use firehair::grid::{Topology, Transform};
use firehair::hair::parameters::{Motion, Scalp};
use firehair::render::character::FigureAtFrames;
use firehair::render::{render_with_figure, Image, Volume};
use firehair::scene::Scene;
use glam::{EulerRot, Quat, Vec3};

mod mesh_common;

const HALF: Vec3 = Vec3::new(0.07, 0.15, 0.09);
const SIZE: u32 = 200;
const EYE: Vec3 = Vec3::new(0.0, 1.62, 1.5);
const FOV: f32 = 30.0;

fn temp(name: &str) -> PathBuf {
    let d = std::env::temp_dir().join(format!("fh-meshhead-{name}-{}", std::process::id()));
    let _ = std::fs::remove_dir_all(&d);
    std::fs::create_dir_all(&d).unwrap();
    d
}

/// The scene: the camera on the head, only the head drawn, keyframes that
/// move the head +0.1 m in x and yaw it 90° over one second.
fn scene(mesh: Option<&Path>) -> Scene {
    let mut s = Scene::builtin();
    if let Some(m) = mesh {
        s.groom.scalp = Scalp::Mesh;
        s.groom.mesh = m.display().to_string();
    }
    let c = &mut s.character;
    // Neck and torso far below the frame.
    c.neck = vec![Vec3::new(0.0, -10.0, 0.0), Vec3::new(0.0, -9.9, 0.0)];
    c.torso = vec![Vec3::new(0.0, -12.0, 0.0), Vec3::new(0.0, -11.0, 0.0)];
    c.motion = Motion::Keyframes;
    c.keyframes = vec![
        vec![0.0, 0.0, 0.0, 0.0, 0.0, 0.0, 0.0],
        vec![1.0, 0.1, 0.0, 0.0, 0.0, 90.0, 0.0],
    ];
    let r = &mut s.render;
    (r.width, r.height, r.fov) = (SIZE, SIZE, FOV);
    r.camera_position = EYE;
    r.camera_look_at = Vec3::new(0.0, 1.62, 0.0);
    s
}

/// The character layer of frame `frame`.
fn render(s: &Scene, frame: u32) -> Image {
    let figures = FigureAtFrames::new(s.hair_sections(), &s.crowd).unwrap();
    let volume = Volume::new(Topology::new(Transform::new(0.05, Vec3::ZERO)));
    render_with_figure(&volume, &s.render, &figures.figure(frame)).unwrap()
}

/// Image position (px) of a world point, by the pinhole formula.
fn project(p: Vec3) -> (f32, f32) {
    let scale = 0.5 * SIZE as f32 / (0.5 * FOV.to_radians()).tan();
    let depth = EYE.z - p.z;
    let h = 0.5 * SIZE as f32;
    (
        h + (p.x - EYE.x) / depth * scale,
        h - (p.y - EYE.y) / depth * scale,
    )
}

/// The covered span's edges along a line of coverages: the first covered
/// pixel's index plus its uncovered part, the last's plus its coverage.
fn edges(w: &[f32]) -> (f32, f32) {
    let first = w.iter().position(|&c| c > 0.0).expect("nothing covered");
    let last = w.iter().rposition(|&c| c > 0.0).unwrap();
    (first as f32 + 1.0 - w[first], last as f32 + w[last])
}

fn row(img: &Image, y: u32) -> Vec<f32> {
    (0..SIZE)
        .map(|x| img.character[(y * SIZE + x) as usize].w)
        .collect()
}

fn column(img: &Image, x: u32) -> Vec<f32> {
    (0..SIZE)
        .map(|y| img.character[(y * SIZE + x) as usize].w)
        .collect()
}

/// The box's projected extent at a pose: (min x, max x, min y, max y) px.
/// Its vertical and horizontal edges project to vertical and horizontal
/// lines, so the middle row and column span the corners' extremes.
fn footprint(rotation: Quat, translation: Vec3, centre: Vec3) -> (f32, f32, f32, f32) {
    let pivot = Scene::builtin().character.pivot;
    let mut e = (
        f32::INFINITY,
        f32::NEG_INFINITY,
        f32::INFINITY,
        f32::NEG_INFINITY,
    );
    for c in mesh_common::box_corners(centre, HALF) {
        let (x, y) = project(translation + pivot + rotation * (c - pivot));
        e = (e.0.min(x), e.1.max(x), e.2.min(y), e.3.max(y));
    }
    e
}

#[test]
fn the_silhouette_is_the_box_not_the_sphere() {
    let dir = temp("still");
    let centre = Scene::builtin().character.head_centre;
    let s = scene(Some(&mesh_common::box_obj(&dir, centre, HALF)));
    let start = s.output.frame_start;
    let img = render(&s, start);
    let (x0, x1, y0, y1) = footprint(Quat::IDENTITY, Vec3::ZERO, centre);
    let (l, r) = edges(&row(&img, SIZE / 2));
    let (t, b) = edges(&column(&img, SIZE / 2));
    println!("box: x {l:.2}–{r:.2} (want {x0:.2}–{x1:.2}), y {t:.2}–{b:.2} (want {y0:.2}–{y1:.2})");
    for (got, want) in [(l, x0), (r, x1), (t, y0), (b, y1)] {
        assert!(
            (got - want).abs() < 0.5,
            "edge at {got} px, the box's at {want}"
        );
    }
    // The whole silhouette's area is the front face's (the sides are hidden).
    let area: f32 = img.character.iter().map(|c| c.w).sum();
    let want = (x1 - x0) * (y1 - y0);
    assert!((area / want - 1.0).abs() < 0.02, "{area} px² vs {want}");

    // The head sphere of the same scene is another shape: 55 px across.
    let sphere = render(&scene(None), start);
    let (sl, sr) = edges(&row(&sphere, SIZE / 2));
    let (st, sb) = edges(&column(&sphere, SIZE / 2));
    println!("sphere: x {sl:.2}–{sr:.2}, y {st:.2}–{sb:.2}");
    assert!((sr - sl) - (r - l) > 15.0 && (b - t) - (sb - st) > 20.0);
    std::fs::remove_dir_all(&dir).unwrap();
}

#[test]
fn the_mesh_moves_with_the_keyframed_head() {
    let dir = temp("moving");
    let centre = Scene::builtin().character.head_centre;
    let s = scene(Some(&mesh_common::box_obj(&dir, centre, HALF)));
    // One second after the start: +0.1 m in x, yawed 90° about the pivot.
    let frame = s.output.frame_start + s.output.fps as u32;
    let img = render(&s, frame);
    let yaw = Quat::from_euler(EulerRot::YXZ, 90f32.to_radians(), 0.0, 0.0);
    let (x0, x1, y0, y1) = footprint(yaw, Vec3::new(0.1, 0.0, 0.0), centre);
    let (l, r) = edges(&row(&img, SIZE / 2));
    let mid = ((x0 + x1) * 0.5) as u32;
    let (t, b) = edges(&column(&img, mid));
    println!(
        "moved box: x {l:.2}–{r:.2} (want {x0:.2}–{x1:.2}), y {t:.2}–{b:.2} (want {y0:.2}–{y1:.2})"
    );
    for (got, want) in [(l, x0), (r, x1), (t, y0), (b, y1)] {
        assert!(
            (got - want).abs() < 0.5,
            "edge at {got} px, the box's at {want}"
        );
    }
    // Unmoved, the box would span 100 ± 18.5 px: the turn widened it, the
    // move shifted it right.
    let still = footprint(Quat::IDENTITY, Vec3::ZERO, centre);
    assert!(l > still.0 + 15.0 && (r - l) > (still.1 - still.0) + 8.0);
    std::fs::remove_dir_all(&dir).unwrap();
}

/// `firehair simulate --render` draws the same mesh head: the start frame's
/// preview (no fire yet) has the box's silhouette in its character layer.
#[test]
fn simulate_render_draws_the_mesh_head() {
    use firehair::pipeline::{simulate, SimulateOptions};
    use firehair::progress::ProgressMode;
    let dir = temp("simulate");
    let centre = Scene::builtin().character.head_centre;
    let mut s = scene(Some(&mesh_common::box_obj(&dir, centre, HALF)));
    s.output.frame_end = s.output.frame_start;
    s.pyro.voxel_size = 0.04;
    let mut opts = SimulateOptions::new(dir.join("out"));
    opts.render = true;
    opts.progress = ProgressMode::Quiet;
    simulate(&s, &opts).unwrap();
    let exr = dir.join(format!(
        "out/render/{}.{:04}.exr",
        s.output.name, s.output.frame_start
    ));
    let back = exr::prelude::read_all_flat_layers_from_file(&exr).unwrap();
    let layer = &back.layer_data[0];
    let alpha = layer
        .channel_data
        .list
        .iter()
        .find(|c| c.name.to_string() == "character.A")
        .expect("a character layer");
    let w: Vec<f32> = alpha.sample_data.values_as_f32().collect();
    let img_row: Vec<f32> = (0..SIZE)
        .map(|x| w[(SIZE / 2 * SIZE + x) as usize])
        .collect();
    let img_col: Vec<f32> = (0..SIZE)
        .map(|y| w[(y * SIZE + SIZE / 2) as usize])
        .collect();
    let (x0, x1, y0, y1) = footprint(Quat::IDENTITY, Vec3::ZERO, centre);
    let ((l, r), (t, b)) = (edges(&img_row), edges(&img_col));
    println!("simulate --render: x {l:.2}–{r:.2} (want {x0:.2}–{x1:.2}), y {t:.2}–{b:.2}");
    for (got, want) in [(l, x0), (r, x1), (t, y0), (b, y1)] {
        // The EXR stores half floats: coverage to about 1e-3.
        assert!(
            (got - want).abs() < 0.5,
            "edge at {got} px, the box's at {want}"
        );
    }
    std::fs::remove_dir_all(&dir).unwrap();
}
