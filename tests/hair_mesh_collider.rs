//! The head mesh collides: with `groom.scalp = "mesh"` the strands fall
//! onto the mesh and stay outside it, where the head sphere alone lets them
//! through.
//!
//! The head is a box, 0.30 × 0.24 × 0.30 m around the head centre, whose top
//! face is 1 cm above the default head sphere (0.11 m) and whose sides are
//! 4 cm outside it. Soft strands (E = 0.1 GPa, not sag-free, so they fall)
//! rooted on the top face and combed sideways lie down on the top and hang
//! over the side. Measured over one second: the deepest vertex inside the
//! box, against the box's exact distance. `cargo test --release --test
//! hair_mesh_collider -- --nocapture` prints the numbers and the hair
//! stage's time per substep with the mesh and with the sphere.

use std::time::Instant;

use firehair::hair::parameters::Motion;
use firehair::hair::simulation::HEAD_MESH_CELLS;
use firehair::hair::{Collider, HairSimulation};
use firehair::scene::Scene;
use glam::Vec3;

mod mesh_common;

const HALF: Vec3 = Vec3::new(0.15, 0.12, 0.15);

/// Depth (m) of `p` inside the box (0 outside).
fn depth_in_box(p: Vec3, centre: Vec3) -> f32 {
    let q = (p - centre).abs() - HALF;
    if q.max_element() < 0.0 {
        -q.max_element()
    } else {
        0.0
    }
}

/// Deepest vertex inside the box over frames 1–25 (one second at 24 fps),
/// the strands' lowest tip, and the hair's seconds per substep.
fn fall(mesh_collider: bool) -> (f32, f32, f64) {
    let dir = std::env::temp_dir().join(format!(
        "firehair_mesh_collider_{}_{mesh_collider}",
        std::process::id()
    ));
    std::fs::create_dir_all(&dir).unwrap();
    let mut scene = Scene::builtin();
    let centre = scene.character.head_centre;
    scene.character.motion = Motion::Still;
    scene.groom.scalp = firehair::hair::parameters::Scalp::Mesh;
    scene.groom.mesh = mesh_common::box_obj(&dir, centre, HALF)
        .display()
        .to_string();
    scene.groom.mesh_collider = mesh_collider;
    scene.groom.strands = 6;
    scene.groom.cap_direction = Vec3::Y;
    scene.groom.cap_angle = 45.0; // the top face's two triangles
    scene.groom.comb = Vec3::X;
    scene.groom.comb_strength = 1.0;
    scene.groom.length_variation = 0.0;
    scene.hair.sag_free = false;
    scene.hair.young_modulus = 1e8;
    scene.hair.shear_modulus = 4e7;
    let mut sim = HairSimulation::new(scene.hair_sections()).unwrap();
    if mesh_collider {
        lookup_cost(&sim.character().colliders(0.0)[0]);
    }
    let (mut deepest, mut lowest) = (0.0f32, f32::INFINITY);
    let clock = Instant::now();
    for f in 1..=25 {
        let frame = sim.advance_to(sim.frame_time(f)).unwrap();
        for s in &frame.strands {
            for p in &s.points {
                assert!(p.is_finite());
                deepest = deepest.max(depth_in_box(*p, centre));
            }
            lowest = lowest.min(s.points.last().unwrap().y - centre.y);
        }
    }
    let per_substep = clock.elapsed().as_secs_f64() / (24 * sim.substeps_per_frame()) as f64;
    let _ = std::fs::remove_dir_all(&dir);
    (deepest, lowest, per_substep)
}

/// Prints the time of one signed distance and normal of the head collider,
/// as the mesh's grid and as the sphere.
fn lookup_cost(head: &Collider) {
    assert!(head.mesh.is_some(), "the head collides as the mesh");
    let sphere = Collider {
        mesh: None,
        ..head.clone()
    };
    let centre = head.centre();
    let n = 200_000;
    let time = |c: &Collider| {
        let clock = Instant::now();
        let mut sum = 0.0f32;
        for k in 0..n {
            let a = k as f32 * 0.618;
            let p = centre + 0.16 * Vec3::new(a.cos(), (0.37 * a).sin(), a.sin());
            sum += c.signed_distance(p) + c.normal(p).x;
        }
        assert!(sum.is_finite());
        clock.elapsed().as_secs_f64() * 1e9 / n as f64
    };
    let (m, s) = (time(head), time(&sphere));
    println!("one distance + normal: mesh grid {m:.0} ns, sphere {s:.0} ns");
}

#[test]
fn strands_fall_onto_the_head_mesh_and_stay_outside_it() {
    let (mesh_depth, mesh_low, mesh_cost) = fall(true);
    let (sphere_depth, sphere_low, sphere_cost) = fall(false);
    println!(
        "mesh collider: deepest {:.2} mm inside the box, lowest tip {:.3} m from the centre, \
         {:.1} µs per substep",
        mesh_depth * 1e3,
        mesh_low,
        mesh_cost * 1e6
    );
    println!(
        "sphere only:   deepest {:.2} mm inside the box, lowest tip {:.3} m from the centre, \
         {:.1} µs per substep",
        sphere_depth * 1e3,
        sphere_low,
        sphere_cost * 1e6
    );
    // The strands reached the side: they fell over the top's edge.
    assert!(mesh_low < 0.0, "the strands did not fall over the edge");
    // Flat faces are exact in the grid (the distance is linear there); the
    // box's edges are rounded by the trilinear lookup, by under half a cell.
    let cell = 2.0 * HALF.max_element() / HEAD_MESH_CELLS as f32;
    assert!(
        mesh_depth < 0.5 * cell,
        "a vertex went {mesh_depth} m into the mesh (bound {})",
        0.5 * cell
    );
    // The sphere alone lets them through the top (1 cm) or down the side (4 cm).
    assert!(
        sphere_depth > 0.008,
        "the sphere alone kept them out: {sphere_depth} m"
    );
}
