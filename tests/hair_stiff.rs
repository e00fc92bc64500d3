//! Stiff hair is as stiff as its stiffness says, at the settings users run:
//! one straight strand groomed horizontally out of the side of a still head,
//! no sag-free rest, the default substeps and 1 iteration, settled 3 s
//! through `firehair simulate --hair-only` from a scene file; its tip droop
//! in the last frame's strand OBJ is the elastica's within 5 %, for
//! Γ = ρgAL³/(EI) = 0.8, 2, 5 and 10 (the keratin default strand has
//! Γ ≈ 2.5), and for the material of the `stiff_short_walk` look (Γ ≈ 0.14)
//! run from the look's own scene file; and at 64 vertices a strand, at the
//! same substeps, for the same Γ.
//!
//! `cargo test --release --test hair_stiff -- --nocapture` prints the droops.

use std::path::{Path, PathBuf};
use std::process::Command;

mod hair_common;
use hair_common::elastica_droop;

const DENSITY: f64 = 1300.0;
const GRAVITY: f64 = 9.81;

/// Overrides that groom one straight strand horizontally (+x) out of the
/// head's side, on a still character, without sag-free rest, the strand's
/// thickness uniform, 3 s (frames 1–73 at 24 fps).
const HORIZONTAL: [&str; 13] = [
    "character.motion=\"still\"",
    "groom.strands=1",
    "groom.cap_direction=[1.0, 0.0, 0.0]",
    "groom.cap_angle=0.0",
    "groom.comb=[1.0, 0.0, 0.0]",
    "groom.comb_strength=1.0",
    "groom.length_variation=0.0",
    "hair.turns=0.0",
    "hair.radius=0.0",
    "hair.sag_free=false",
    "hair.thickness_profile={ interpolation = \"linear\", points = [[0.0, 1.0], [1.0, 1.0]] }",
    "output.fps=24.0",
    "output.frame_start=1",
];

fn bin() -> &'static str {
    env!("CARGO_BIN_EXE_firehair")
}

/// Runs `scene` with the horizontal groom and `extra` overrides; returns
/// the settled strand's vertices, root first.
fn settle(tag: &str, scene: &Path, extra: &[String]) -> Vec<[f64; 3]> {
    let out = std::env::temp_dir().join(format!("firehair_stiff_{tag}_{}", std::process::id()));
    let _ = std::fs::remove_dir_all(&out);
    let mut cmd = Command::new(bin());
    cmd.arg("simulate").arg(scene);
    cmd.args(["--out", out.to_str().unwrap(), "--frames", "1-73"]);
    cmd.args(["--hair-only", "-q"]);
    for s in HORIZONTAL
        .iter()
        .map(|s| s.to_string())
        .chain(extra.iter().cloned())
    {
        cmd.args(["--set", &s]);
    }
    let st = cmd.status().expect("firehair runs");
    assert!(st.success(), "{tag}: simulate failed");
    let name = std::fs::read_dir(&out)
        .unwrap()
        .filter_map(|e| e.ok().map(|e| e.file_name().to_string_lossy().into_owned()))
        .find(|n| n.ends_with("_hair.0073.obj"))
        .expect("frame 73's strand OBJ");
    let text = std::fs::read_to_string(out.join(name)).unwrap();
    let _ = std::fs::remove_dir_all(&out);
    text.lines()
        .filter_map(|l| l.strip_prefix("v "))
        .map(|l| {
            let v: Vec<f64> = l.split_whitespace().map(|x| x.parse().unwrap()).collect();
            [v[0], v[1], v[2]]
        })
        .collect()
}

/// Γ = ρgAL³/(EI) = 4ρgL³/(E r²) of a round strand.
fn gamma_of(length: f64, thickness: f64, young: f64) -> f64 {
    4.0 * DENSITY * GRAVITY * length.powi(3) / (young * thickness * thickness)
}

/// Checks the settled strand is straight out along +x at the root and its
/// tip droop over its length is the elastica's for `gamma` within 5 %.
fn check(tag: &str, pts: &[[f64; 3]], length: f64, gamma: f64, vertices: usize) -> f64 {
    assert_eq!(
        pts.len(),
        vertices,
        "{tag}: one strand of {vertices} vertices"
    );
    let (root, tip) = (pts[0], pts[vertices - 1]);
    assert!(
        (root[0] - 0.11).abs() < 1e-4 && tip[0] > root[0] && tip[2].abs() < 1e-3,
        "{tag}: the strand does not leave the head's side along +x: {root:?} → {tip:?}"
    );
    let droop = (root[1] - tip[1]) / length;
    let reference = elastica_droop(gamma);
    let err = (droop - reference) / reference;
    println!(
        "{tag:>18}: Γ = {gamma:5.2}, tip droop {droop:.4} L, elastica {reference:.4} L, error {:+.2}%",
        100.0 * err
    );
    err
}

/// Settles the default strand (0.35 m, 0.5 mm radius) with E chosen for
/// each Γ, from a scene file of its own, at `vertices` per strand; returns
/// the droop errors.
fn droop_errors(vertices: usize) -> Vec<(f64, f64)> {
    let dir = std::env::temp_dir().join(format!(
        "firehair_stiff_scene_{vertices}_{}",
        std::process::id()
    ));
    std::fs::create_dir_all(&dir).unwrap();
    let (length, thickness) = (0.35f64, 0.0005f64);
    let mut errors = Vec::new();
    for gamma in [0.8f64, 2.0, 5.0, 10.0] {
        let young = gamma_of(length, thickness, 1.0) / gamma;
        let scene = dir.join(format!("stiff_{gamma}.toml"));
        let text = format!(
            "[output]\nname = \"stiff\"\n\n[hair]\nlength = {length}\nthickness = {thickness}\n\
             young_modulus = {young:e}\nshear_modulus = {:e}\ndensity = {DENSITY}\n\
             divisions = {vertices}\n",
            young / 2.7
        );
        std::fs::write(&scene, text).unwrap();
        let pts = settle(&format!("g{gamma}_{vertices}"), &scene, &[]);
        let tag = format!("Γ = {gamma}, {vertices} vertices");
        errors.push((gamma, check(&tag, &pts, length, gamma, vertices)));
    }
    let _ = std::fs::remove_dir_all(&dir);
    errors
}

fn assert_within_five_percent(errors: &[(f64, f64)], what: &str) {
    for (gamma, err) in errors {
        assert!(
            err.abs() <= 0.05,
            "{what}, Γ = {gamma}: droop off the elastica by {:.1}%",
            100.0 * err
        );
    }
}

#[test]
fn a_horizontal_strand_droops_like_the_elastica_at_the_default_substeps() {
    let root = PathBuf::from(env!("CARGO_MANIFEST_DIR"));
    let mut errors = droop_errors(16);
    // The stiff look's own strand: its scene file, its material and damping.
    let look = root.join("scenes/stiff_short_walk.toml");
    let table: toml::Table = std::fs::read_to_string(&look).unwrap().parse().unwrap();
    let hair = table["hair"].as_table().unwrap();
    let f = |k: &str| hair[k].as_float().unwrap();
    let (length, thickness, young) = (f("length"), f("thickness"), f("young_modulus"));
    let gamma = gamma_of(length, thickness, young);
    let pts = settle("look", &look, &[format!("hair.density={DENSITY}")]);
    errors.push((gamma, check("stiff_short_walk", &pts, length, gamma, 16)));
    assert_within_five_percent(&errors, "16 vertices");
}

/// A finer strand, as a studio groom from USD brings (30–100 points a
/// curve), at the pipeline's own settings: the same droops at 64 vertices.
#[test]
fn a_64_vertex_strand_droops_like_the_elastica_too() {
    assert_within_five_percent(&droop_errors(64), "64 vertices");
}
