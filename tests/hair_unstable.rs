//! The hair driver's stability guard: a setting known to blow up returns
//! `HairError::Unstable` naming the strand, time and reason, instead of
//! writing garbage strands.

use firehair::hair::{HairError, HairSimulation};
use firehair::scene::Scene;

#[test]
fn a_blowing_up_strand_is_reported_not_written() {
    let mut scene = Scene::builtin();
    scene.groom.strands = 30;
    // Too few substeps for the default stiffness (40 per frame diverges).
    scene.hair.substeps = 40;
    let mut sim = HairSimulation::new(&scene).unwrap();
    let t = sim.frame_time(scene.output.frame_start + 3);
    match sim.advance_to(t) {
        Err(HairError::Unstable {
            strand,
            time,
            reason,
            ..
        }) => {
            assert!(strand < 30);
            assert!(time > 0.0 && time <= t as f64 + 1e-9, "time {time}");
            assert!(!reason.is_empty());
        }
        Err(e) => panic!("wrong error {e}"),
        Ok(f) => {
            let max = f
                .strands
                .iter()
                .flat_map(|s| s.points.iter())
                .map(|p| p.length())
                .fold(0.0f32, f32::max);
            panic!("expected Unstable, got a frame (max |x| = {max} m)")
        }
    }
}
