//! The animated character (thesis §8.5: slow catwalk, fast samba): a head
//! sphere and neck and torso capsules that move with one rigid transform,
//! from a preset (`walk`, `dance`) or Catmull-Rom keyframes.
//!
//! The pyro stage reads [`Character::colliders`]: each [`Collider`] (in
//! [`super::collider`]) knows its signed distance and its rigid velocity at
//! any point. With a head mesh
//! ([`Character::with_head_mesh`], for `groom.scalp = "mesh"`) the head
//! collider is the mesh's signed-distance grid ([`HeadMesh`]) moving with
//! the character; its `shape` stays the head sphere, which the renderer and
//! the USD stage draw.
//!
//! ```
//! use firehair::hair::character::Character;
//! use firehair::hair::CharacterParameters;
//! let c = Character::new(&CharacterParameters::default()).unwrap();
//! let cols = c.colliders(0.5);
//! assert_eq!(cols.len(), 3);
//! let head = &cols[0];
//! assert!(head.signed_distance(head.centre()) < 0.0);
//! assert!(head.velocity_at(head.centre()).length() > 0.1); // walking
//! ```

use std::sync::Arc;

use glam::{EulerRot, Quat, Vec3};

use super::bvh::Bvh;
pub use super::collider::{Collider, HeadMesh, Pose, Shape, SurfaceAt};
use super::error::CharacterError;
use super::mesh_sdf::MeshSdf;
pub use super::parameters::Placement;
use super::parameters::{CharacterParameters, HairSections, Motion};
use crate::body::{Body, BodyError};

/// `pose` placed by a crowd: `world = position + turn · pose(local)`; the
/// unplaced default leaves it exactly as it is.
pub fn place(placement: Placement, pose: Pose) -> Pose {
    if placement.is_identity() {
        return pose;
    }
    let turn = Quat::from_rotation_y(placement.heading);
    Pose {
        rotation: (turn * pose.rotation).normalize(),
        translation: placement.position + turn * pose.translation,
    }
}

/// A character with its motion.
#[derive(Debug, Clone)]
pub struct Character {
    params: CharacterParameters,
    keys: Vec<(f32, Vec3, Vec3)>,
    bvh: Option<Bvh>,
    head_mesh: Option<Arc<MeshSdf>>,
    body: Option<Arc<Body>>,
    placement: Placement,
}

/// The body of a scene's `[shot]`, read, when it brings one.
pub fn body_of(sections: &HairSections) -> Result<Option<Arc<Body>>, BodyError> {
    if !sections.shot.has_body() {
        return Ok(None);
    }
    Body::load(
        sections.shot,
        sections.fps,
        sections.frame_start,
        sections.frame_end.max(sections.frame_start),
    )
    .map(|b| Some(Arc::new(b)))
}

impl Character {
    /// Builds the character, checking the keyframes.
    pub fn new(params: &CharacterParameters) -> Result<Character, CharacterError> {
        if params.neck.len() != 2 || params.torso.len() != 2 {
            return Err(CharacterError::NeckOrTorso);
        }
        let mut keys = Vec::new();
        for (i, k) in params.keyframes.iter().enumerate() {
            if k.len() != 7 {
                return Err(CharacterError::KeyframeLength {
                    item: i + 1,
                    found: k.len(),
                });
            }
            keys.push((
                k[0],
                Vec3::new(k[1], k[2], k[3]),
                Vec3::new(k[4], k[5], k[6]),
            ));
        }
        if let Some(i) = params
            .keyframes
            .iter()
            .position(|k| !k.iter().all(|v| v.is_finite()))
        {
            return Err(CharacterError::KeyframeNotFinite(i + 1));
        }
        // Times are finite (checked above), so `>=` refuses every pair out of order.
        if keys.windows(2).any(|w| w[0].0 >= w[1].0) {
            return Err(CharacterError::KeyframeOrder);
        }
        if params.motion == Motion::Keyframes && keys.is_empty() {
            return Err(CharacterError::NoKeyframes);
        }
        let bvh = if params.motion == Motion::Bvh {
            if params.bvh_file.is_empty() {
                return Err(CharacterError::NoBvhFile);
            }
            let b =
                Bvh::load(std::path::Path::new(&params.bvh_file)).map_err(CharacterError::Bvh)?;
            b.check_joint(&params.bvh_joint, params.bvh_scale)
                .map_err(|error| CharacterError::Joint {
                    file: params.bvh_file.clone(),
                    error,
                })?;
            Some(b)
        } else {
            None
        };
        Ok(Character {
            params: params.clone(),
            keys,
            bvh,
            head_mesh: None,
            body: None,
            placement: Placement::default(),
        })
    }

    /// The character as the studio's `body`: it replaces the mannequin's
    /// shapes and motion (the hair rides the body's scalp).
    pub fn with_body(mut self, body: Arc<Body>) -> Self {
        self.body = Some(body);
        self
    }

    /// The character placed by a crowd (the studio's body is not placed:
    /// it is in shot space).
    pub fn with_placement(mut self, placement: Placement) -> Self {
        self.placement = placement;
        self
    }

    /// Where a crowd placed the character.
    pub fn placement(&self) -> Placement {
        self.placement
    }

    /// The studio's body, if the shot brings one.
    pub fn body(&self) -> Option<&Arc<Body>> {
        self.body.as_ref()
    }

    /// The character with `sdf` (character space) as its head collider in
    /// place of the head sphere.
    pub fn with_head_mesh(mut self, sdf: Arc<MeshSdf>) -> Self {
        self.head_mesh = Some(sdf);
        self
    }

    /// The head mesh's grid, if the head collides as a mesh.
    pub fn head_mesh(&self) -> Option<&Arc<MeshSdf>> {
        self.head_mesh.as_ref()
    }

    /// The parameters.
    pub fn parameters(&self) -> &CharacterParameters {
        &self.params
    }

    /// Translation and Euler angles (rad: pitch x, yaw y, roll z) at `t`.
    fn channels(&self, t: f32) -> (Vec3, Vec3) {
        use std::f32::consts::TAU;
        match self.params.motion {
            Motion::Still => (Vec3::ZERO, Vec3::ZERO),
            Motion::Walk => {
                // A catwalk gait cycle of 1.1 s: two steps bob, one cycle sways.
                let f = 1.0 / 1.1;
                let ph = TAU * f * t;
                let tr = Vec3::new(
                    0.025 * ph.sin(),
                    0.02 * (2.0 * ph).sin(),
                    self.params.walk_speed * t,
                );
                let rot = Vec3::new(0.03 * (2.0 * ph).sin(), 0.08 * ph.sin(), 0.04 * ph.cos());
                (tr, rot)
            }
            Motion::Dance => {
                // Samba-like: 2 Hz bounce, 1 Hz sway, a slow spin and a fast
                // yaw whip (peak ≈ 0.6 + 0.65·2π·1.1 ≈ 5 rad/s).
                let ph = TAU * t;
                let tr = Vec3::new(
                    0.08 * ph.sin(),
                    0.05 * (2.0 * ph).sin(),
                    0.05 * (0.5 * ph).sin(),
                );
                let rot = Vec3::new(
                    0.12 * (2.0 * ph + 0.4).sin(),
                    0.6 * t + 0.65 * (1.1 * ph).sin(),
                    0.18 * (ph + 0.5).sin(),
                );
                (tr, rot)
            }
            Motion::Keyframes => self.keyframe_channels(t),
            Motion::Bvh => (Vec3::ZERO, Vec3::ZERO),
        }
    }

    fn keyframe_channels(&self, t: f32) -> (Vec3, Vec3) {
        let k = &self.keys;
        let deg = |v: Vec3| v * std::f32::consts::PI / 180.0;
        if k.is_empty() {
            return (Vec3::ZERO, Vec3::ZERO);
        }
        // A NaN time holds the first key.
        if t.is_nan() || t <= k[0].0 || k.len() == 1 {
            return (k[0].1, deg(k[0].2));
        }
        let last = k.len() - 1;
        if t >= k[last].0 {
            return (k[last].1, deg(k[last].2));
        }
        let i = (k.partition_point(|q| q.0 <= t).max(1) - 1).min(last - 1);
        let (t0, t1) = (k[i].0, k[i + 1].0);
        let s = (t - t0) / (t1 - t0);
        // Non-uniform Catmull-Rom tangents (per unit of s), held at the ends.
        let tangent = |j: usize, ch: &dyn Fn(usize) -> Vec3| {
            let (a, b) = (j.saturating_sub(1), (j + 1).min(last));
            if a == j || b == j {
                return Vec3::ZERO;
            }
            (ch(b) - ch(a)) * ((t1 - t0) / (k[b].0 - k[a].0))
        };
        let hermite = |ch: &dyn Fn(usize) -> Vec3| {
            let (m0, m1) = (tangent(i, ch), tangent(i + 1, ch));
            let (s2, s3) = (s * s, s * s * s);
            ch(i) * (2.0 * s3 - 3.0 * s2 + 1.0)
                + m0 * (s3 - 2.0 * s2 + s)
                + ch(i + 1) * (-2.0 * s3 + 3.0 * s2)
                + m1 * (s3 - s2)
        };
        (hermite(&|j| k[j].1), deg(hermite(&|j| k[j].2)))
    }

    /// The rigid transform at `t` (s): rotation about the pivot, then
    /// translation, then the crowd's [`Placement`].
    pub fn pose(&self, t: f32) -> Pose {
        let pose = self.own_pose(t);
        match self.body {
            Some(_) => pose,
            None => place(self.placement, pose),
        }
    }

    /// The motion's own transform at `t`, unplaced.
    fn own_pose(&self, t: f32) -> Pose {
        if let Some(body) = &self.body {
            let (rotation, translation) = body.pose(t);
            return Pose {
                rotation,
                translation,
            };
        }
        if let Some(b) = &self.bvh {
            // The joint's motion relative to its first frame.
            let (name, scale) = (&self.params.bvh_joint, self.params.bvh_scale);
            let first = b
                .joint_world(name, 0.0, scale)
                .unwrap_or((Quat::IDENTITY, Vec3::ZERO));
            let now = b.joint_world(name, t, scale).unwrap_or(first);
            let rotation = (now.0 * first.0.inverse()).normalize();
            return Pose {
                rotation,
                translation: now.1 - rotation * first.1,
            };
        }
        let (tr, e) = self.channels(t);
        let rotation = Quat::from_euler(EulerRot::YXZ, e.y, e.x, e.z);
        let pivot = self.params.pivot;
        Pose {
            rotation,
            translation: tr + pivot - rotation * pivot,
        }
    }

    /// Linear velocity of the world origin and angular velocity at `t`, by
    /// central differences of the pose.
    pub fn velocity(&self, t: f32) -> (Vec3, Vec3) {
        let dt = 1e-3;
        let (a, b) = (self.pose(t - dt), self.pose(t + dt));
        let mut dq = b.rotation * a.rotation.inverse();
        if dq.w < 0.0 {
            dq = -dq;
        }
        let omega = Vec3::new(dq.x, dq.y, dq.z) * (2.0 / (2.0 * dt));
        // Velocity of the material point at the world origin: v(p) = v0 + ω × p.
        let mid = self.pose(t);
        let vp = (b.translation - a.translation) / (2.0 * dt); // velocity of the point mapped from local origin
        let v0 = vp - omega.cross(mid.translation);
        (v0, omega)
    }

    /// Head sphere (or head mesh), neck capsule, torso capsule at `t`, with
    /// their rigid velocities.
    pub fn colliders(&self, t: f32) -> Vec<Collider> {
        if let Some(body) = &self.body {
            let (surface, s) = body.surface_at(t);
            let (centre, _) = surface.bounds();
            // The surface carries its own velocity: no rigid one.
            return vec![Collider {
                shape: Shape::Sphere {
                    centre,
                    radius: 0.0,
                },
                linear_velocity: Vec3::ZERO,
                angular_velocity: Vec3::ZERO,
                mesh: None,
                surface: Some(SurfaceAt { surface, s }),
            }];
        }
        let (linear_velocity, angular_velocity) = self.velocity(t);
        let pose = self.pose(t);
        let p = &self.params;
        let shapes = [
            Shape::Sphere {
                centre: pose.point(p.head_centre),
                radius: p.head_radius,
            },
            Shape::Capsule {
                a: pose.point(p.neck[0]),
                b: pose.point(p.neck[1]),
                radius: p.neck_radius,
            },
            Shape::Capsule {
                a: pose.point(p.torso[0]),
                b: pose.point(p.torso[1]),
                radius: p.torso_radius,
            },
        ];
        let head = self.head_mesh.as_ref().map(|sdf| HeadMesh {
            sdf: sdf.clone(),
            pose,
        });
        shapes
            .into_iter()
            .enumerate()
            .map(|(k, shape)| Collider {
                shape,
                linear_velocity,
                angular_velocity,
                mesh: if k == 0 { head.clone() } else { None },
                surface: None,
            })
            .collect()
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    fn ch(motion: Motion) -> Character {
        Character::new(&CharacterParameters {
            motion,
            ..Default::default()
        })
        .unwrap()
    }

    #[test]
    fn collider_velocity_matches_finite_difference_of_points() {
        let c = ch(Motion::Dance);
        let p_local = c.params.head_centre + Vec3::new(0.0, 0.11, 0.0);
        let t = 0.73;
        let h = 1e-3;
        let fd = (c.pose(t + h).point(p_local) - c.pose(t - h).point(p_local)) / (2.0 * h);
        let v = c.colliders(t)[0].velocity_at(c.pose(t).point(p_local));
        assert!(
            (fd - v).length() < 2e-3 * fd.length().max(1.0),
            "{fd} vs {v}"
        );
    }

    #[test]
    fn dance_whips_the_head_faster_than_walk() {
        let peak = |c: &Character| {
            (0..200)
                .map(|i| c.velocity(i as f32 * 0.01).1.length())
                .fold(0.0f32, f32::max)
        };
        let (w, d) = (peak(&ch(Motion::Walk)), peak(&ch(Motion::Dance)));
        assert!(d >= 3.0, "dance peak angular speed {d}");
        assert!(w < 1.0, "walk peak angular speed {w}");
    }

    #[test]
    fn bvh_joint_drives_the_head() {
        let dir = std::env::temp_dir().join(format!("fh-bvh-{}", std::process::id()));
        std::fs::create_dir_all(&dir).unwrap();
        let path = dir.join("m.bvh");
        std::fs::write(
            &path,
            "HIERARCHY ROOT Hips { OFFSET 0 100 0 CHANNELS 6 Xposition Yposition Zposition Zrotation Xrotation Yrotation \
             JOINT Head { OFFSET 0 60 0 CHANNELS 3 Zrotation Xrotation Yrotation End Site { OFFSET 0 10 0 } } } \
             MOTION Frames: 3 Frame Time: 0.5\n0 0 0 0 0 0 0 0 0\n50 0 0 0 0 0 0 0 0\n50 0 0 0 0 90 0 0 0\n",
        )
        .unwrap();
        let p = CharacterParameters {
            motion: Motion::Bvh,
            bvh_file: path.display().to_string(),
            ..Default::default()
        };
        let c = Character::new(&p).unwrap();
        let head = p.head_centre;
        assert!((c.pose(0.0).point(head) - head).length() < 1e-5);
        // Frame 1: the hips moved 50 cm along x.
        assert!((c.pose(0.5).point(head) - (head + Vec3::new(0.5, 0.0, 0.0))).length() < 1e-5);
        // Frame 2: the hips also yawed 90°: x turns to −z.
        let r = c.pose(1.0).rotation;
        assert!(
            (r * Vec3::X - Vec3::new(0.0, 0.0, -1.0)).length() < 1e-5,
            "{}",
            r * Vec3::X
        );
        let bad = CharacterParameters {
            bvh_joint: "Neck".into(),
            ..p
        };
        assert!(Character::new(&bad)
            .unwrap_err()
            .to_string()
            .contains("bvh_joint"));
        std::fs::remove_dir_all(&dir).unwrap();
    }

    #[test]
    fn keyframes_interpolate_and_hold() {
        let mut p = CharacterParameters {
            motion: Motion::Keyframes,
            ..Default::default()
        };
        p.keyframes = vec![
            vec![0.0, 0.0, 0.0, 0.0, 0.0, 0.0, 0.0],
            vec![1.0, 1.0, 0.0, 0.0, 0.0, 90.0, 0.0],
        ];
        let c = Character::new(&p).unwrap();
        let (tr, rot) = c.channels(0.5);
        assert!((tr.x - 0.5).abs() < 1e-6 && (rot.y - std::f32::consts::FRAC_PI_4).abs() < 1e-6);
        assert_eq!(c.channels(5.0).0, Vec3::X);
        p.keyframes = vec![vec![0.0, 1.0]];
        assert!(Character::new(&p)
            .unwrap_err()
            .to_string()
            .contains("7 numbers"));
    }

    #[test]
    fn non_finite_keyframes_are_refused() {
        // A NaN time passed the "times must increase" test and panicked in the lookup.
        let mut p = CharacterParameters {
            motion: Motion::Keyframes,
            ..Default::default()
        };
        p.keyframes = vec![vec![0.0; 7], vec![f32::NAN, 1.0, 0.0, 0.0, 0.0, 0.0, 0.0]];
        assert!(Character::new(&p)
            .unwrap_err()
            .to_string()
            .contains("item 2"));
        p.keyframes = vec![
            vec![0.0; 7],
            vec![1.0, f32::INFINITY, 0.0, 0.0, 0.0, 0.0, 0.0],
        ];
        assert!(Character::new(&p)
            .unwrap_err()
            .to_string()
            .contains("finite"));
        p.keyframes = vec![vec![0.0; 7], vec![0.0; 7]];
        assert!(Character::new(&p)
            .unwrap_err()
            .to_string()
            .contains("increase"));
        p.keyframes.clear();
        assert_eq!(Character::new(&p).unwrap_err(), CharacterError::NoKeyframes);
    }
}
