//! Hand-built volumes whose scores are worked out by hand. Voxels are 1/8 m
//! (exact in binary) and every strand runs through voxel centres, so the
//! expected numbers are lattice-point counts.

use super::*;
use crate::grid::{offset_to_local, tile_origin, GridValue, Transform};

const VOX: f32 = 0.125;

/// Full tiles 0..n on each axis.
fn volume(n: IVec3) -> Topology {
    let mut topo = Topology::new(Transform::new(VOX, Vec3::ZERO));
    let mut tiles = Vec::new();
    for x in 0..n.x {
        for y in 0..n.y {
            for z in 0..n.z {
                tiles.push(IVec3::new(x, y, z));
            }
        }
    }
    topo.insert_tiles(tiles);
    topo
}

/// A field holding `f(index position)` at every voxel.
fn field<T: GridValue>(topo: &Topology, f: impl Fn(Vec3) -> T) -> Field<T> {
    let mut out = Field::new(topo, T::default());
    for (s, &c) in topo.coords().iter().enumerate() {
        for n in 0..TILE_VOXELS {
            out.tiles_mut()[s][n] = f((tile_origin(c) + offset_to_local(n)).as_vec3());
        }
    }
    out
}

/// A world-space strand through index positions.
fn strand(points: &[[f32; 3]]) -> Vec<Vec3> {
    points.iter().map(|&p| Vec3::from(p) * VOX).collect()
}

/// Temperature-only parameters with R in voxels.
fn params(r_voxels: f32) -> ScoreParameters {
    ScoreParameters {
        tube_radius: r_voxels * VOX,
        temperature_weight: 1.0,
        flame_weight: 0.0,
        reverse: false,
    }
}

/// Distance (voxels) from `p` to the segment a → b.
fn dist(p: Vec3, a: [f32; 3], b: [f32; 3]) -> f32 {
    Segment::new(a.into(), b.into())
        .unwrap()
        .distance_squared(p)
        .sqrt()
}

fn close(a: f32, b: f32, tol: f32) -> bool {
    (a - b).abs() <= tol
}

/// A capsule of E = 1 and radius 1.5 voxels around a straight strand, R = 2.5 voxels.
fn thin_tube() -> (Topology, Field<f32>, Vec<Vec3>) {
    let topo = volume(IVec3::new(8, 6, 6));
    let (a, b) = ([8.0, 24.0, 24.0], [56.0, 24.0, 24.0]);
    let t = field(&topo, |p| (dist(p, a, b) <= 1.5) as u8 as f32);
    (topo, t, strand(&[a, b]))
}

#[test]
fn a_tube_thinner_than_r_follows_is_near_and_covers() {
    let (topo, t, s) = thin_tube();
    let sc = score(&topo, Some(&t), None, None, &[s], &params(2.5));
    assert_eq!((sc.follow, sc.near, sc.cover), (1.0, 1.0, 1.0), "{sc:?}");
    assert_eq!(sc.along, 0.0, "no velocity: along 0");
    // 49 segments of the axis × 9 voxels in the disc r ≤ 1.5, plus two
    // half-balls (the 19 voxels of a ball of radius 1.5, minus its middle disc of 9, twice).
    assert_eq!(sc.voxels, 49 * 9 + (19 - 9));
    assert_eq!(sc.emission, sc.voxels as f64);
}

#[test]
fn a_tube_of_radius_2r_follows_a_quarter() {
    // Cylinder of radius 8 voxels, x in 16..=48, strand x = 4..60 on its
    // axis, R = 4: follow = lattice points in a disc of radius 4 over
    // those of radius 8 (Gauss circle numbers) = 49 / 197 ≈ (R / 2R)².
    let topo = volume(IVec3::new(8, 6, 6));
    let t = field(&topo, |p| {
        let r2 = (p.y - 24.0).powi(2) + (p.z - 24.0).powi(2);
        ((16.0..=48.0).contains(&p.x) && r2 <= 64.0) as u8 as f32
    });
    let s = strand(&[[4.0, 24.0, 24.0], [60.0, 24.0, 24.0]]);
    let sc = score(&topo, Some(&t), None, None, &[s], &params(4.0));
    assert!(close(sc.follow, 49.0 / 197.0, 1e-6), "{sc:?}");
    assert!(close(sc.follow, 0.25, 0.01), "{sc:?}");
    assert_eq!(sc.near, 1.0);
    assert_eq!(sc.voxels, 33 * 197);
    // Samples whose nearest voxel is within one voxel of x = 16..48:
    // x from 14.5 to 49.5, 35 of the strand's 56 voxels of length.
    assert!(close(sc.cover, 35.0 / 56.0, 1e-6), "{sc:?}");
}

#[test]
fn a_ball_far_away_is_neither_followed_nor_near() {
    let topo = volume(IVec3::new(8, 6, 6));
    let c = Vec3::new(32.0, 12.0, 12.0);
    let t = field(&topo, |p| (p.distance_squared(c) <= 25.0) as u8 as f32);
    let s = strand(&[[8.0, 40.0, 40.0], [56.0, 40.0, 40.0]]);
    let sc = score(&topo, Some(&t), None, None, &[s], &params(2.0));
    assert_eq!((sc.follow, sc.near, sc.cover), (0.0, 0.0, 0.0), "{sc:?}");
    assert_eq!(sc.voxels, 515); // lattice points in a ball of radius 5
}

#[test]
fn a_ball_at_the_tip_covers_its_share_of_the_length() {
    // Strand x = 0..100, ball of radius 10 around the tip: a sample is
    // covered when its nearest voxel is within one of x = 90, i.e. x ≥ 88.5:
    // 11.5 of 100 voxels of length.
    let topo = volume(IVec3::new(14, 4, 4));
    let c = Vec3::new(100.0, 16.0, 16.0);
    let t = field(&topo, |p| (p.distance_squared(c) <= 100.0) as u8 as f32);
    let s = strand(&[[0.0, 16.0, 16.0], [50.0, 16.0, 16.0], [100.0, 16.0, 16.0]]);
    let sc = score(&topo, Some(&t), None, None, &[s], &params(2.0));
    assert!(close(sc.cover, 0.115, 1e-6), "{sc:?}");
}

#[test]
fn along_is_the_cosine_of_flow_and_tangent() {
    let (topo, t, s) = thin_tube();
    let strands = [s.clone()];
    let along = |v: Vec3, reverse: bool| {
        let vel = field(&topo, |_| v);
        let p = ScoreParameters {
            reverse,
            ..params(2.5)
        };
        score(&topo, Some(&t), None, Some(&vel), &strands, &p).along
    };
    assert!(close(along(Vec3::X * 2.0, false), 1.0, 1e-6));
    assert!(close(along(-Vec3::X, false), -1.0, 1e-6));
    assert!(close(along(Vec3::Y, false), 0.0, 1e-6));
    assert!(close(
        along(Vec3::new(1.0, 1.0, 0.0), false),
        0.5f32.sqrt(),
        1e-6
    ));
    assert!(close(along(Vec3::X, true), -1.0, 1e-6));
    assert!(close(along(-Vec3::X, true), 1.0, 1e-6));
    assert_eq!(along(Vec3::ZERO, false), 0.0);
    assert_eq!(along(Vec3::X * 1e-7, false), 0.0); // below STILL_SPEED
                                                   // The strand drawn tip to root reverses its tangent as well.
    let back = [s.into_iter().rev().collect::<Vec<_>>()];
    let vel = field(&topo, |_| Vec3::X);
    let sc = score(&topo, Some(&t), None, Some(&vel), &back, &params(2.5));
    assert!(close(sc.along, -1.0, 1e-6), "{sc:?}");
}

#[test]
fn the_weights_make_e_as_stated() {
    // Temperature 2 in the thin tube, flame 3 in a far ball, temperature −5
    // in another far ball (negative: no fire).
    let (topo, tube, s) = thin_tube();
    let far = Vec3::new(32.0, 8.0, 8.0);
    let other = Vec3::new(32.0, 40.0, 8.0);
    let t = field(&topo, |p| {
        if p.distance_squared(other) <= 9.0 {
            -5.0
        } else {
            2.0 * tube.get(&topo, p.as_ivec3())
        }
    });
    let f = field(&topo, |p| {
        3.0 * (p.distance_squared(far) <= 25.0) as u8 as f32
    });
    let tube_voxels = (49 * 9 + 10) as f64;
    let (a, b) = (2.0 * tube_voxels, 3.0 * 515.0);
    let strands = [s];
    let run = |tw: f32, fw: f32| {
        let p = ScoreParameters {
            temperature_weight: tw,
            flame_weight: fw,
            ..params(2.5)
        };
        score(&topo, Some(&t), Some(&f), None, &strands, &p)
    };
    let only_t = run(1.0, 0.0);
    assert_eq!((only_t.follow, only_t.emission), (1.0, a), "{only_t:?}");
    let only_f = run(0.0, 1.0);
    assert_eq!((only_f.follow, only_f.near, only_f.emission), (0.0, 0.0, b));
    let both = run(1.0, 2.0);
    assert!(
        close(both.follow, (a / (a + 2.0 * b)) as f32, 1e-6),
        "{both:?}"
    );
    assert_eq!(both.emission, a + 2.0 * b);
    assert_eq!(both.voxels, 49 * 9 + 10 + 515);
    // Flame −1 where temperature is 2: E = 2 − 2 = 0 there, no fire.
    let cancel = field(&topo, |p| -(tube.get(&topo, p.as_ivec3())));
    let p = ScoreParameters {
        flame_weight: 2.0,
        ..params(2.5)
    };
    let none = score(&topo, Some(&t), Some(&cancel), None, &strands, &p);
    assert_eq!(none, FireHairScore::default());
}

#[test]
fn no_fire_or_no_strands_gives_zeros_never_nan() {
    let (topo, t, s) = thin_tube();
    let empty = Field::new(&topo, 0.0f32);
    let sc = score(
        &topo,
        Some(&empty),
        None,
        None,
        std::slice::from_ref(&s),
        &params(2.5),
    );
    assert_eq!(sc, FireHairScore::default());
    let sc = score(
        &Topology::new(topo.transform),
        None,
        None,
        None,
        &[s],
        &params(2.5),
    );
    assert_eq!(sc, FireHairScore::default());
    let none: [Vec<Vec3>; 0] = [];
    let sc = score(&topo, Some(&t), None, None, &none, &params(2.5));
    assert_eq!(
        (sc.follow, sc.near, sc.cover, sc.along),
        (0.0, 0.0, 0.0, 0.0)
    );
    assert!(sc.emission > 0.0);
    // Degenerate strands and a zero radius are handled, not NaN.
    let odd = [
        vec![Vec3::ONE],
        vec![Vec3::ONE, Vec3::ONE],
        vec![Vec3::ZERO, Vec3::splat(f32::NAN)],
    ];
    let sc = score(&topo, Some(&t), None, None, &odd, &params(0.0));
    assert!(
        sc.follow == 0.0 && sc.cover == 0.0 && !sc.near.is_nan(),
        "{sc:?}"
    );
}

#[test]
fn inactive_voxels_are_ignored() {
    let (mut topo, mut t, s) = thin_tube();
    let before = score(
        &topo,
        Some(&t),
        None,
        None,
        std::slice::from_ref(&s),
        &params(2.5),
    );
    let far = IVec3::new(60, 4, 4);
    t.set(&topo, far, 1e6);
    let slot = topo.slot(crate::grid::tile_of(far)).unwrap();
    topo.mask_mut(slot)
        .set(crate::grid::voxel_offset(far), false);
    assert_eq!(
        score(&topo, Some(&t), None, None, &[s], &params(2.5)),
        before
    );
}

#[test]
fn the_percentile_is_the_nearest_rank() {
    let mut topo = Topology::new(Transform::new(1.0, Vec3::ZERO));
    topo.insert_tiles([IVec3::ZERO, IVec3::X]);
    let mut e = Field::new(&topo, 0.0f32);
    // 1..=1000 spread over both tiles, in a scrambled order.
    for k in 0..1000usize {
        let i = (k * 389) % 1024;
        e.tiles_mut()[i / 512][i % 512] = (k + 1) as f32;
    }
    assert_eq!(percentile(&e, 1000, 0.99), Some(990.0));
    assert_eq!(percentile(&e, 1000, 0.5), Some(500.0));
    assert_eq!(percentile(&e, 1000, 1.0), Some(1000.0));
    assert_eq!(percentile(&e, 1000, 0.0), Some(1.0));
    assert_eq!(percentile(&e, 0, 0.99), None);
}

/// A messy scene: curly strands, blobs of fire, a swirling flow.
fn messy() -> (Topology, Field<f32>, Field<Vec3>, Vec<Vec<Vec3>>) {
    let topo = volume(IVec3::new(6, 6, 6));
    let blobs = [
        (Vec3::new(20.0, 20.0, 20.0), 9.0),
        (Vec3::new(30.0, 14.0, 26.0), 6.0),
        (Vec3::new(12.0, 34.0, 30.0), 12.0),
    ];
    let t = field(&topo, |p| {
        blobs
            .iter()
            .map(|&(c, r)| (1.0 - p.distance(c) / r).max(0.0))
            .sum::<f32>()
            * (1.0 + 0.3 * (p.x * 0.7).sin())
    });
    let vel = field(&topo, |p| {
        Vec3::new(
            (p.y * 0.3).sin(),
            (p.z * 0.2).cos(),
            (p.x * 0.5).sin() - 0.2,
        )
    });
    let strands = (0..12)
        .map(|k| {
            let k = k as f32;
            (0..14)
                .map(|i| {
                    let u = i as f32;
                    let p = Vec3::new(
                        10.0 + 2.0 * k + 1.7 * u,
                        12.0 + 8.0 * (0.4 * u + k).sin() + k,
                        16.0 + 6.0 * (0.3 * u * k).cos(),
                    );
                    p * VOX
                })
                .collect()
        })
        .collect();
    (topo, t, vel, strands)
}

/// Every voxel against every segment.
fn brute_force(
    topo: &Topology,
    t: &Field<f32>,
    vel: &Field<Vec3>,
    strands: &[Vec<Vec3>],
    r: f32,
) -> (f64, f64, f64, f64) {
    let p = params(r);
    let segs: Vec<Segment> = strands
        .iter()
        .flat_map(|s| s.windows(2))
        .filter_map(|w| Segment::new(w[0] / VOX, w[1] / VOX))
        .collect();
    let (mut total, mut near, mut follow, mut along) = (0.0, 0.0, 0.0, 0.0);
    for (slot, &c) in topo.coords().iter().enumerate() {
        for n in 0..TILE_VOXELS {
            let e = p.emission(t.tiles()[slot][n], 0.0) as f64;
            if e == 0.0 {
                continue;
            }
            let q = (tile_origin(c) + offset_to_local(n)).as_vec3();
            let (mut best, mut arg) = (f32::INFINITY, 0);
            for (i, s) in segs.iter().enumerate() {
                let d2 = s.distance_squared(q);
                if d2 < best {
                    (best, arg) = (d2, i);
                }
            }
            total += e;
            if best <= (4.0 * r) * (4.0 * r) {
                near += e;
            }
            if best <= r * r {
                follow += e;
                along += e * cosine(vel.tiles()[slot][n], segs[arg].tangent) as f64;
            }
        }
    }
    (near / total, follow / total, along / follow, total)
}

#[test]
fn the_descent_agrees_with_testing_every_segment() {
    let (topo, t, vel, strands) = messy();
    for r in [0.25f32, 0.6, 2.5, 5.0] {
        let sc = score(&topo, Some(&t), None, Some(&vel), &strands, &params(r));
        let (near, follow, along, total) = brute_force(&topo, &t, &vel, &strands, r);
        println!("R {r}: {sc:?}");
        assert!(
            close(sc.near, near as f32, 1e-6),
            "R {r}: {} vs {near}",
            sc.near
        );
        assert!(
            close(sc.follow, follow as f32, 1e-6),
            "R {r}: {} vs {follow}",
            sc.follow
        );
        assert!(
            close(sc.along, along as f32, 1e-6),
            "R {r}: {} vs {along}",
            sc.along
        );
        assert!((sc.emission - total).abs() <= 1e-9 * total);
        // Not trivially 0 or 1: the scene tests something.
        assert!(
            sc.follow > 0.001 && sc.near < 0.999 && sc.along.abs() > 0.01,
            "{sc:?}"
        );
    }
}

#[test]
fn the_score_is_the_same_for_any_thread_count() {
    let (topo, t, vel, strands) = messy();
    // Values over twelve orders of magnitude: any change in the order of
    // the sums shows in the last bits.
    let t = field(&topo, |p| {
        t.get(&topo, p.as_ivec3()) * 10f32.powi((p.x + 3.0 * p.y + 7.0 * p.z) as i32 % 13 - 6)
    });
    let run = |threads: usize| {
        rayon::ThreadPoolBuilder::new()
            .num_threads(threads)
            .build()
            .unwrap()
            .install(|| score(&topo, Some(&t), None, Some(&vel), &strands, &params(2.5)))
    };
    let one = run(1);
    assert_eq!(one, run(2));
    assert_eq!(one, run(5));
}

#[test]
fn along_is_measured_relative_to_the_moving_hair() {
    let (topo, t, s) = thin_tube();
    let strands = [s.clone()];
    // The hair moves sideways at 3 m/s; the fire moves with it and streams
    // along it at 1 m/s: along the hair exactly, though its world velocity
    // is mostly sideways (cos = 1/√10).
    let motion = [vec![Vec3::Y * 3.0; s.len()]];
    let vel = field(&topo, |_| Vec3::Y * 3.0 + Vec3::X);
    let p = params(2.5);
    let sc = score_moving(
        &topo,
        Some(&t),
        None,
        Some(&vel),
        &strands,
        Some(&motion),
        &p,
    );
    assert!(close(sc.along, 1.0, 1e-6), "{sc:?}");
    assert!(close(sc.along_world, 0.1f32.sqrt(), 1e-6), "{sc:?}");
    // The hair's velocity is interpolated along a segment: a strand whose
    // root is still and whose tip moves at 2 m/s moves at 1 m/s halfway.
    let n = s.len();
    let ramp = [(0..n)
        .map(|k| Vec3::Y * 2.0 * k as f32 / (n - 1) as f32)
        .collect::<Vec<_>>()];
    let two = [vec![s[0], s[n - 1]]];
    let ramp2 = [vec![ramp[0][0], ramp[0][n - 1]]];
    let a = score_moving(&topo, Some(&t), None, Some(&vel), &strands, Some(&ramp), &p);
    let b = score_moving(&topo, Some(&t), None, Some(&vel), &two, Some(&ramp2), &p);
    assert!(close(a.along, b.along, 1e-5), "{a:?} vs {b:?}");
    assert!(a.along < 1.0 && a.along > sc.along_world);
    // Without velocities, or with a mismatched count, along is the world one.
    let bad = [vec![Vec3::ZERO; 1]];
    let w = score_moving(&topo, Some(&t), None, Some(&vel), &strands, Some(&bad), &p);
    assert_eq!(w.along, w.along_world);
    assert_eq!(
        score(&topo, Some(&t), None, Some(&vel), &strands, &p).along,
        w.along
    );
}
