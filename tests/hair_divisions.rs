//! Fine strands: `hair.divisions` up to its limit (128) runs at the default
//! `hair.substeps`, the same count for any vertices per strand
//! (`simulation::substeps_per_frame`), so the work grows linearly with them;
//! the finer strand moves like the 16-vertex one. `cargo test --release --test hair_divisions
//! -- --nocapture` prints the figures.

use firehair::hair::parameters::Motion;
use firehair::hair::simulation::substeps_per_frame;
use firehair::hair::HairSimulation;
use firehair::scene::Scene;
use glam::Vec3;

/// Tips in character space at frames 1..=frames of the dance, per frame and
/// strand, with `divisions` vertices per strand; and the largest segment
/// strain met.
fn dance_tips(divisions: u32, frames: u32) -> (Vec<Vec<Vec3>>, f64, u64) {
    let mut scene = Scene::builtin();
    scene.character.motion = Motion::Dance;
    scene.groom.strands = 6;
    scene.hair.divisions = divisions;
    let mut sim = HairSimulation::new(scene.hair_sections()).unwrap();
    let mut tips = Vec::new();
    let mut strain = 0.0f64;
    for f in scene.output.frame_start..scene.output.frame_start + frames {
        let t = sim.frame_time(f);
        let frame = sim.advance_to(t).unwrap().clone();
        let pose = sim.character().pose(t);
        tips.push(
            frame
                .strands
                .iter()
                .map(|s| pose.rotation.inverse() * (*s.points.last().unwrap() - pose.translation))
                .collect(),
        );
        for r in sim.rods() {
            for (w, l0) in r.x.windows(2).zip(&r.rest_length) {
                strain = strain.max((w[0].distance(w[1]) / l0 - 1.0).abs());
            }
        }
    }
    (tips, strain, sim.substeps_per_frame())
}

#[test]
fn sixty_four_divisions_dance_stably_and_swing_like_sixteen() {
    let frames = 12;
    let (fine, strain, substeps) = dance_tips(64, frames);
    let (coarse, _, coarse_substeps) = dance_tips(16, frames);
    let default = Scene::builtin().hair.substeps as u64;
    assert_eq!((coarse_substeps, substeps), (default, default));
    assert!(strain <= 0.005, "strain {strain}");
    // Tip travel from frame 1 (character space), mean over strands, and the
    // gap between the two resolutions' tips.
    let travel = |tips: &[Vec<Vec3>]| {
        let last = tips.last().unwrap();
        last.iter()
            .zip(&tips[0])
            .map(|(a, b)| a.distance(*b))
            .sum::<f32>()
            / last.len() as f32
    };
    let gap = fine
        .last()
        .unwrap()
        .iter()
        .zip(coarse.last().unwrap())
        .map(|(a, b)| a.distance(*b))
        .sum::<f32>()
        / 6.0;
    let (tf, tc) = (travel(&fine), travel(&coarse));
    println!(
        "frame {frames}: tip travel {tf:.4} m at 64 vertices ({substeps} substeps), {tc:.4} m at 16; \
         tips {gap:.4} m apart; max strain {:.4}%",
        100.0 * strain
    );
    assert!(tc > 0.05, "the dance moves the tips: {tc}");
    assert!((tf / tc - 1.0).abs() <= 0.1, "{tf} vs {tc}");
    assert!(gap <= 0.1 * tc, "gap {gap}");
}

#[test]
fn substeps_do_not_grow_with_the_vertices_and_divisions_stop_at_128() {
    let mut scene = Scene::builtin();
    let default = scene.hair.substeps as u64;
    for divisions in [3, 16, 31, 64, 128] {
        scene.hair.divisions = divisions;
        assert_eq!(substeps_per_frame(&scene.hair), default, "{divisions}");
    }
    scene.hair.substeps = 40;
    scene.hair.divisions = 31;
    assert_eq!(substeps_per_frame(&scene.hair), 40);
    assert!(scene.apply_override("hair.divisions=128").is_ok());
    let err = scene.apply_override("hair.divisions=129").unwrap_err();
    println!("{err}");
    assert!(err.to_string().contains("128"), "{err}");
}
