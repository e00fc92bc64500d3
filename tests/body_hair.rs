//! Hair on the studio's character (`scenes/usd_character.toml`, the skinned
//! walker): every root stays on the skinned surface and turns with its
//! triangle at every frame, and no hair vertex goes into the moving body.
//! The surface here is found by brute force over every triangle of the
//! body's points at the frame, independently of the hierarchy the
//! simulation queries.
//!
//! ```text
//! cargo test --release --test body_hair
//! ```

use std::path::Path;

use firehair::body::mesh::closest_on_triangle;
use firehair::hair::HairSimulation;
use firehair::scene::Scene;
use glam::{DQuat, Mat3, Quat, Vec3};

/// Distance from `p` to the mesh, the triangle it is nearest, and whether
/// `p` is outside (by that triangle's normal side).
fn nearest(p: Vec3, pts: &[Vec3], tris: &[[u32; 3]]) -> (f32, usize, bool) {
    let mut best = (f32::INFINITY, 0usize, true);
    for (k, t) in tris.iter().enumerate() {
        let [a, b, c] = t.map(|v| pts[v as usize]);
        let (q, _, _) = closest_on_triangle(p, a, b, c);
        let d = q.distance(p);
        if d < best.0 {
            let n = (b - a).cross(c - a);
            best = (d, k, (p - q).dot(n) >= 0.0);
        }
    }
    best
}

fn frame_of(pts: &[Vec3], t: [u32; 3]) -> Quat {
    let [a, b, c] = t.map(|v| pts[v as usize]);
    let x = (b - a).normalize();
    let z = (b - a).cross(c - a).normalize();
    Quat::from_mat3(&Mat3::from_cols(x, z.cross(x), z))
}

#[test]
fn roots_ride_the_skin_and_hair_stays_outside_the_body() {
    let root = Path::new(env!("CARGO_MANIFEST_DIR"));
    std::env::set_current_dir(root).unwrap();
    let mut scene = Scene::load(&root.join("scenes/usd_character.toml")).unwrap();
    scene.output.frame_end = 24;
    scene.groom.strands = 12;
    let mut sim = HairSimulation::new(scene.hair_sections()).unwrap();
    let body = sim.character().body().expect("the shot's body").clone();
    let tris = body.topology().triangles.clone();
    let mut rest_turn: Vec<Option<(usize, DQuat)>> = vec![None; 12];
    let (mut worst_root, mut worst_turn, mut least_clearance) = (0.0f32, 0.0f64, f32::INFINITY);
    for f in 1..=24u32 {
        let t = sim.frame_time(f);
        sim.advance_to(t).unwrap();
        let pts = body.frame_points(f as i64);
        for (i, rod) in sim.rods().iter().enumerate() {
            let root = rod.x[0].as_vec3();
            let (d, _, _) = nearest(root, &pts, &tris);
            worst_root = worst_root.max(d);
            // The root's frame in its triangle's frame is what it was at rest.
            let k = sim.root_bindings().expect("bound roots")[i].triangle as usize;
            let frame = rod.root_frame.expect("glued roots");
            let rel = frame_of(&pts, tris[k]).as_dquat().conjugate() * frame;
            match rest_turn[i] {
                None => rest_turn[i] = Some((k, rel)),
                Some((_, r0)) => {
                    // 2 asin |v| of the difference: well conditioned near 0
                    // (2 acos of a dot product of f32-rounded frames is not).
                    let d = r0.conjugate() * rel;
                    let angle = 2.0 * glam::DVec3::new(d.x, d.y, d.z).length().min(1.0).asin();
                    worst_turn = worst_turn.max(angle);
                }
            }
            for (j, p) in rod.x.iter().enumerate().skip(1) {
                let (d, _, outside) = nearest(p.as_vec3(), &pts, &tris);
                let signed = if outside { d } else { -d };
                // Clearance beyond the vertex's own thickness.
                least_clearance = least_clearance.min(signed - rod.radius[j] as f32 + 3e-4);
            }
        }
    }
    eprintln!(
        "worst root off the skin {worst_root:.2e} m, worst turn {worst_turn:.2e} rad, \
         least clearance beyond 0.3 mm {least_clearance:.2e} m"
    );
    assert!(worst_root <= 1e-5, "a root left the skin by {worst_root:.2e} m");
    assert!(worst_turn <= 1e-3, "a root turned {worst_turn:.2e} rad against its triangle");
    assert!(
        least_clearance >= 0.0,
        "a hair vertex came within {:.2e} m of the body, under 0.3 mm beyond its thickness",
        least_clearance - 3e-4
    );
}
