//! Segment strain |l − l₀|/l₀ of the soft long hair on the fast dance
//! (`scenes/soft_long_dance.toml`, 30 strands × 16 vertices, frames 1–48),
//! read back from the strand OBJs that `firehair simulate --hair-only`
//! writes, against the groomed rest lengths; with the strain limit
//! (`hair.max_strain`, default 0.005) and without it (0). Without it the
//! worst frame reaches 0.97 % at the default 100 substeps (1.38 % at 150: a
//! tip segment squeezed), with it every frame stays within 0.5 % and the tips
//! swing as far as before.
//! `cargo test --release --test hair_strain -- --nocapture` prints the figures.

use std::path::{Path, PathBuf};
use std::process::Command;
use std::sync::OnceLock;

use firehair::hair::HairSimulation;
use firehair::scene::Scene;
use glam::{DVec3, Vec3};

const SCENE: &str = "scenes/soft_long_dance.toml";

/// The strands of one OBJ frame: the `v` lines, then one `o strandK` block
/// of two-vertex `l` segments per strand, root first.
fn read_strands(path: &Path) -> Vec<Vec<DVec3>> {
    let text = std::fs::read_to_string(path).unwrap();
    let mut verts: Vec<DVec3> = Vec::new();
    let mut strands: Vec<Vec<DVec3>> = Vec::new();
    for line in text.lines() {
        let mut it = line.split_whitespace();
        match it.next() {
            Some("v") => {
                let c: Vec<f64> = it.map(|s| s.parse().unwrap()).collect();
                verts.push(DVec3::new(c[0], c[1], c[2]));
            }
            Some("o") => strands.push(Vec::new()),
            Some("l") => {
                let ab: Vec<usize> = it.map(|s| s.parse().unwrap()).collect();
                let s = strands.last_mut().expect("a segment after an `o` line");
                if s.is_empty() {
                    s.push(verts[ab[0] - 1]);
                }
                // Segments chain: each starts where the previous one ended.
                assert_eq!(*s.last().unwrap(), verts[ab[0] - 1]);
                s.push(verts[ab[1] - 1]);
            }
            _ => {}
        }
    }
    strands
}

/// The strands of every frame 1–48 of the dance, run with extra `--set`s.
fn simulate(tag: &str, sets: &[&str]) -> Vec<Vec<Vec<DVec3>>> {
    let out: PathBuf =
        std::env::temp_dir().join(format!("fh-hair-strain-{tag}-{}", std::process::id()));
    let _ = std::fs::remove_dir_all(&out);
    let mut cmd = Command::new(env!("CARGO_BIN_EXE_firehair"));
    cmd.args([
        "simulate",
        SCENE,
        "--hair-only",
        "--frames",
        "1-48",
        "--out",
    ])
    .arg(&out);
    for s in sets {
        cmd.args(["--set", s]);
    }
    let run = cmd.output().unwrap();
    assert!(
        run.status.success(),
        "{}",
        String::from_utf8_lossy(&run.stderr)
    );
    let frames = (1..=48)
        .map(|f| read_strands(&out.join(format!("soft_long_dance_hair.{f:04}.obj"))))
        .collect();
    std::fs::remove_dir_all(&out).unwrap();
    frames
}

/// The shot with the default limit, run once for every test.
fn limited() -> &'static Vec<Vec<Vec<DVec3>>> {
    static RUN: OnceLock<Vec<Vec<Vec<DVec3>>>> = OnceLock::new();
    RUN.get_or_init(|| simulate("on", &[]))
}

/// The shot with the limit off.
fn unlimited() -> &'static Vec<Vec<Vec<DVec3>>> {
    static RUN: OnceLock<Vec<Vec<Vec<DVec3>>>> = OnceLock::new();
    RUN.get_or_init(|| simulate("off", &["hair.max_strain=0"]))
}

/// The groomed scene and its rest lengths, per strand and segment.
fn setup() -> &'static (HairSimulation, Vec<Vec<f64>>) {
    static SIM: OnceLock<(HairSimulation, Vec<Vec<f64>>)> = OnceLock::new();
    SIM.get_or_init(|| {
        let scene = Scene::load(Path::new(SCENE)).unwrap();
        let sim = HairSimulation::new(scene.hair_sections()).unwrap();
        let rest = sim.rods().iter().map(|r| r.rest_length.clone()).collect();
        (sim, rest)
    })
}

/// Per frame, every segment's strain, as read and less what writing the
/// OBJ in f32 can add: each coordinate is rounded by at most |c|·ε/2
/// (ε = `f32::EPSILON`), so a length by at most √3·|c|ₘₐₓ·ε, |c|ₘₐₓ the
/// segment's largest coordinate (8e-6 of a 2.7 cm segment 2 m up).
fn strains(frames: &[Vec<Vec<DVec3>>], rest: &[Vec<f64>]) -> (Vec<Vec<f64>>, Vec<Vec<f64>>) {
    frames
        .iter()
        .map(|strands| {
            assert_eq!(strands.len(), rest.len());
            strands
                .iter()
                .zip(rest)
                .flat_map(|(s, r)| {
                    assert_eq!(s.len(), r.len() + 1);
                    s.windows(2).zip(r).map(|(w, l0)| {
                        let c = w[0].abs().max(w[1].abs()).max_element();
                        let rounding = 3f64.sqrt() * c * f32::EPSILON as f64 / l0;
                        let e = (w[0].distance(w[1]) / l0 - 1.0).abs();
                        (e, (e - rounding).max(0.0))
                    })
                })
                .unzip()
        })
        .unzip()
}

/// (worst frame's max, 99th percentile over all segments and frames).
fn summary(strain: &[Vec<f64>]) -> (f64, f64) {
    let max = strain.iter().flatten().copied().fold(0.0, f64::max);
    let mut all: Vec<f64> = strain.iter().flatten().copied().collect();
    all.sort_by(f64::total_cmp);
    let p99 = all[((all.len() - 1) as f64 * 0.99).round() as usize];
    (max, p99)
}

#[test]
fn every_frame_of_the_dance_keeps_its_segments_within_max_strain() {
    let (_, rest) = setup();
    let (read, s) = strains(limited(), rest);
    let (max, p99) = summary(&read);
    println!(
        "max_strain 0.005: worst frame {:.4}%, p99 {:.4}%",
        100.0 * max,
        100.0 * p99
    );
    for (f, frame) in s.iter().enumerate() {
        let worst = frame.iter().copied().fold(0.0, f64::max);
        assert!(worst <= 0.005, "frame {}: strain {worst}", f + 1);
    }
    // The limit is reached (the pass is what holds it there).
    assert!(summary(&s).0 > 0.0049, "max {max}");
}

#[test]
fn without_the_limit_the_dance_stretches_past_it() {
    let (_, rest) = setup();
    let (read, s) = strains(unlimited(), rest);
    let (max, p99) = summary(&read);
    println!(
        "max_strain 0: worst frame {:.4}%, p99 {:.4}%",
        100.0 * max,
        100.0 * p99
    );
    let over = s.iter().filter(|f| f.iter().any(|&e| e > 0.005)).count();
    println!("max_strain 0: {over} of 48 frames above 0.5%");
    // Well past the limit (1.5 times it), so the limit has work to do.
    assert!(max > 0.0075, "max {max}");
}

/// Tip positions in character space (the head's rigid motion removed),
/// per frame and strand.
fn tips(frames: &[Vec<Vec<DVec3>>], sim: &HairSimulation) -> Vec<Vec<Vec3>> {
    frames
        .iter()
        .enumerate()
        .map(|(k, strands)| {
            let pose = sim.character().pose(sim.frame_time(k as u32 + 1));
            strands
                .iter()
                .map(|s| {
                    let w = s.last().unwrap().as_vec3();
                    pose.rotation.inverse() * (w - pose.translation)
                })
                .collect()
        })
        .collect()
}

/// Mean over strands of (largest tip displacement from frame 1, tip path length).
fn swing(tips: &[Vec<Vec3>]) -> (f32, f32) {
    let n = tips[0].len();
    let (mut reach, mut path) = (0.0f32, 0.0f32);
    for k in 0..n {
        reach += tips
            .iter()
            .map(|t| t[k].distance(tips[0][k]))
            .fold(0.0f32, f32::max);
        path += tips
            .windows(2)
            .map(|w| w[1][k].distance(w[0][k]))
            .sum::<f32>();
    }
    (reach / n as f32, path / n as f32)
}

#[test]
fn the_limit_keeps_the_tips_swinging() {
    let (sim, _) = setup();
    let (on, off) = (tips(limited(), sim), tips(unlimited(), sim));
    let ((reach_on, path_on), (reach_off, path_off)) = (swing(&on), swing(&off));
    println!(
        "tip reach {reach_on:.4} m (off {reach_off:.4} m), tip path {path_on:.4} m (off {path_off:.4} m)"
    );
    // The head whips fling the tips by tens of centimetres.
    assert!(reach_off > 0.2, "reach {reach_off}");
    // The motion is chaotic (a 0.1 % change of damping moves the tips of
    // frame 48 by 18 cm on average, as the pass does), so the look is
    // compared by how far and how much the tips move over the shot.
    assert!((reach_on / reach_off - 1.0).abs() <= 0.05);
    assert!((path_on / path_off - 1.0).abs() <= 0.05);
}
