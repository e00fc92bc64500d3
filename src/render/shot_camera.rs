//! The camera the renders look through at each frame: the scene's one
//! `[render]` camera, or the studio's own (`shot.camera_prim`, a
//! `UsdGeom.Camera` read by [`crate::body::usd_camera`]) where the shot
//! names one, so the fire is drawn from the plate's camera and its motion
//! vectors carry the camera's move.
//!
//! A shot camera frame becomes the `[render]` keys it replaces: the
//! position, a look-at point one metre down the view, the up direction and
//! the vertical field of view that the horizontal one gives at the image's
//! aspect. Every other `[render]` key still applies.
//!
//! `render.camera_follow` makes either a tracking shot
//! ([`FrameCameras::following`]): the camera and its look-at point move by
//! `camera_follow` times the head's travel over the ground since the start
//! frame ([`follow_offsets`]), so a walk stays in the frame up close.
//!
//! ```
//! use firehair::render::shot_camera::FrameCameras;
//! use firehair::render::RenderParameters;
//! let still = FrameCameras::still();
//! let p = RenderParameters::default();
//! assert_eq!(still.params_at(&p, 12), p); // the scene's camera
//! ```

use std::sync::Arc;

use glam::Vec3;

use super::camera::Camera;
use super::{MotionParameters, RenderError, RenderParameters};
use crate::body::usd_camera::ShotCamera;
use crate::body::{load_camera, BodyError, ShotParameters};
use crate::hair::CharacterAtFrames;
use crate::params::ramp::Ramp;

/// The camera's move of a tracking shot from frame `first` on: offset `k`
/// is frame `first + k`'s.
#[derive(Debug, Clone, PartialEq)]
struct Follow {
    first: u32,
    offsets: Vec<Vec3>,
}

/// A dolly (`render.camera_dolly`) over frames `first..=last`.
#[derive(Debug, Clone, PartialEq)]
struct Dolly {
    first: u32,
    last: u32,
    ramp: Ramp,
}

/// The renders' camera at every frame.
#[derive(Debug, Clone, Default)]
pub struct FrameCameras {
    shot: Option<Arc<ShotCamera>>,
    follow: Option<Arc<Follow>>,
    dolly: Option<Arc<Dolly>>,
}

/// The dolly `ramp` (`render.camera_dolly`) at `frame` of a shot of frames
/// `first..=last`: the fraction of its distance to the look-at point the
/// camera keeps.
fn dolly_at(ramp: &Ramp, first: u32, last: u32, frame: u32) -> f32 {
    let u = match last > first {
        true => frame.saturating_sub(first) as f32 / (last - first) as f32,
        false => 0.0,
    };
    ramp.eval(u.clamp(0.0, 1.0))
}

/// The camera at `position` moved toward (or away from) `look_at` to
/// `dolly` of its distance (`position` itself, to the bit, at 1).
fn dollied(position: Vec3, look_at: Vec3, dolly: f32) -> Vec3 {
    match dolly == 1.0 {
        true => position,
        false => look_at + (position - look_at) * dolly,
    }
}

/// How far a tracking camera moves at each of `frames`: `follow` times the
/// ground travel (x and z) of the mean head of `characters` (its centre
/// `head_centre` in character space) since the first of `frames`.
pub fn follow_offsets(
    characters: &[CharacterAtFrames],
    head_centre: Vec3,
    follow: f32,
    frames: std::ops::RangeInclusive<u32>,
) -> Vec<Vec3> {
    let head = |f: u32| {
        let sum: Vec3 = (characters.iter())
            .map(|c| c.character().pose(c.time(f)).point(head_centre))
            .sum();
        sum / characters.len().max(1) as f32
    };
    let start = head(*frames.start());
    frames
        .map(|f| {
            let d = (head(f) - start) * follow;
            Vec3::new(d.x, 0.0, d.z)
        })
        .collect()
}

impl FrameCameras {
    /// The scene's `[render]` camera at every frame.
    pub fn still() -> Self {
        Self {
            shot: None,
            follow: None,
            dolly: None,
        }
    }

    /// `self` moved as `render.camera_follow` asks, after the head of
    /// `characters` (the crowd's instances, or the one character) over
    /// frames `frames` (the start frame first); unchanged at 0.
    pub fn followed<E>(
        self,
        params: &RenderParameters,
        characters: impl FnOnce() -> Result<Vec<CharacterAtFrames>, E>,
        head_centre: Vec3,
        frames: std::ops::RangeInclusive<u32>,
    ) -> Result<Self, E> {
        if params.camera_follow == 0.0 {
            return Ok(self);
        }
        let first = *frames.start();
        let offsets = follow_offsets(&characters()?, head_centre, params.camera_follow, frames);
        Ok(self.following(first, offsets))
    }

    /// The cameras moved by `offsets`, the move at frames `first`,
    /// `first + 1`, … ([`follow_offsets`]; held past the last).
    pub fn following(mut self, first: u32, offsets: Vec<Vec3>) -> Self {
        self.follow = (!offsets.is_empty()).then(|| Arc::new(Follow { first, offsets }));
        self
    }

    /// The shot's camera when `shot.camera_prim` names one (read for frames
    /// `frame_start..=frame_end + 1`, the last for the motion vectors), else
    /// the scene's.
    pub fn of_shot(
        shot: &ShotParameters,
        fps: f32,
        frame_start: u32,
        frame_end: u32,
    ) -> Result<Self, BodyError> {
        if shot.camera_prim.is_empty() {
            return Ok(Self::still());
        }
        let camera = load_camera(
            shot,
            fps,
            frame_start as i64,
            frame_end.max(frame_start) as i64 + 1,
        )?;
        Ok(Self {
            shot: Some(Arc::new(camera)),
            follow: None,
            dolly: None,
        })
    }

    /// `self` with `params.camera_dolly` over frames `first..=last` (none
    /// when the ramp holds the camera where it is).
    pub fn dollied(mut self, params: &RenderParameters, first: u32, last: u32) -> Self {
        let still = params.camera_dolly == Ramp::constant(1.0);
        self.dolly = (!still).then(|| {
            Arc::new(Dolly {
                first,
                last,
                ramp: params.camera_dolly.clone(),
            })
        });
        self
    }

    /// Whether the camera moves from frame to frame (the shot's, a
    /// tracking one or a dolly).
    pub fn moves(&self) -> bool {
        self.shot.is_some() || self.follow.is_some() || self.dolly.is_some()
    }

    /// Whether the camera is the shot's.
    pub fn is_shot(&self) -> bool {
        self.shot.is_some()
    }

    /// `base` with the camera of frame `frame`.
    pub fn params_at(&self, base: &RenderParameters, frame: u32) -> RenderParameters {
        let mut p = match &self.shot {
            None => base.clone(),
            Some(shot) => {
                let c = shot.at(frame as i64);
                RenderParameters {
                    camera_position: c.position,
                    camera_look_at: c.position + c.forward,
                    camera_up: c.up,
                    fov: c.vertical_fov(base.width as f32 / base.height as f32),
                    ..base.clone()
                }
            }
        };
        if let Some(f) = &self.follow {
            let k = (frame.saturating_sub(f.first) as usize).min(f.offsets.len() - 1);
            p.camera_position += f.offsets[k];
            p.camera_look_at += f.offsets[k];
        }
        if let Some(d) = &self.dolly {
            let k = dolly_at(&d.ramp, d.first, d.last, frame);
            p.camera_position = dollied(p.camera_position, p.camera_look_at, k);
        }
        p
    }

    /// The motion parameters of frame `frame` at `fps`: the next frame's
    /// camera when the camera moves (the shot's, or a tracking one).
    pub fn motion_at(
        &self,
        base: &RenderParameters,
        frame: u32,
        fps: f32,
    ) -> Result<MotionParameters, RenderError> {
        let motion = MotionParameters::at_fps(fps)?;
        if !self.moves() {
            return Ok(motion);
        }
        let next = Camera::new(&self.params_at(base, frame + 1))?;
        Ok(motion.with_next_camera(next))
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::hair::{CharacterParameters, GroomParameters, HairParameters, HairSections};

    #[test]
    fn a_dolly_moves_the_camera_along_its_view_by_the_ramp() {
        use crate::params::ramp::Interpolation;
        let p = RenderParameters {
            camera_position: Vec3::new(0.0, 1.8, 2.0),
            camera_look_at: Vec3::new(0.0, 1.8, 0.0),
            // Held at 1 to frame 11 (u = 0.25 of 1..=41), in to 0.8 by frame 21 (u = 0.5).
            camera_dolly: Ramp::new(
                Interpolation::Linear,
                vec![(0.0, 1.0), (0.25, 1.0), (0.5, 0.8), (1.0, 0.8)],
            ),
            ..Default::default()
        };
        let cams = FrameCameras::still().dollied(&p, 1, 41);
        let at = |f: u32| cams.params_at(&p, f);
        assert_eq!(at(1), p);
        assert_eq!(at(11).camera_position, p.camera_position);
        let z = |f: u32| at(f).camera_position.z;
        assert!((z(16) - 1.8).abs() < 1e-5, "{}", z(16));
        assert!((z(21) - 1.6).abs() < 1e-5 && (z(41) - 1.6).abs() < 1e-5);
        // Only the position moves, along the view.
        assert_eq!(at(30).camera_look_at, p.camera_look_at);
        assert_eq!(at(30).camera_position.x, 0.0);
        assert_eq!(at(30).camera_position.y, 1.8);
        // A moving camera gives the motion vectors the next frame's camera.
        assert!(cams.motion_at(&p, 16, 24.0).is_ok());
        // The constant 1 is no dolly at all.
        let still = FrameCameras::still().dollied(&RenderParameters::default(), 1, 41);
        assert!(still.dolly.is_none());
    }

    #[test]
    fn a_tracking_camera_keeps_a_walking_head_in_its_place() {
        let character = CharacterParameters {
            walk_speed: 1.0,
            ..Default::default()
        };
        let (groom, hair) = (GroomParameters::default(), HairParameters::default());
        let sections = HairSections {
            character: &character,
            groom: &groom,
            hair: &hair,
            name: "shot",
            fps: 24.0,
            frame_start: 1,
            frame_end: 49,
            shot: &Default::default(),
            placement: Default::default(),
        };
        let at =
            || Ok::<_, crate::hair::HairError>(vec![CharacterAtFrames::new(sections).unwrap()]);
        let base = RenderParameters {
            camera_position: Vec3::new(1.5, 1.6, 0.0),
            camera_look_at: Vec3::new(0.0, 1.6, 0.0),
            ..Default::default()
        };
        let head = |f: u32| {
            let c = &at().unwrap()[0];
            c.character().pose(c.time(f)).point(character.head_centre)
        };
        let pixel = |follow: f32, f: u32| {
            let p = RenderParameters {
                camera_follow: follow,
                ..base.clone()
            };
            let cams = FrameCameras::still()
                .followed(&p, at, character.head_centre, 1..=49)
                .unwrap();
            let (x, y, _) = Camera::new(&cams.params_at(&p, f))
                .unwrap()
                .project(head(f))
                .unwrap();
            (x, y)
        };
        // Two seconds of walking at 1 m/s along +z.
        assert!((head(49).z - head(1).z - 2.0).abs() < 0.05);
        // Fixed, the head crosses a third of the image; followed, it keeps
        // its place but for the bob and sway (a few pixels).
        let (still0, still1) = (pixel(0.0, 1), pixel(0.0, 49));
        assert!((still1.0 - still0.0).abs() > base.width as f32 / 3.0);
        let (track0, track1) = (pixel(1.0, 1), pixel(1.0, 49));
        assert!((track1.0 - track0.0).abs() < 8.0 && (track1.1 - track0.1).abs() < 8.0);
        // Half a follow moves the camera half as far.
        let half = FrameCameras::still()
            .followed(
                &RenderParameters {
                    camera_follow: 0.5,
                    ..base.clone()
                },
                at,
                character.head_centre,
                1..=49,
            )
            .unwrap()
            .params_at(&base, 49);
        let moved = half.camera_position - base.camera_position;
        assert!((moved.z - 0.5 * (head(49).z - head(1).z)).abs() < 1e-4 && moved.y == 0.0);
        // Past the frames it was given, the move holds.
        let full = RenderParameters {
            camera_follow: 1.0,
            ..base.clone()
        };
        let cams = FrameCameras::still()
            .followed(&full, at, character.head_centre, 1..=49)
            .unwrap();
        assert_eq!(cams.params_at(&full, 80), cams.params_at(&full, 49));
        assert_ne!(cams.params_at(&full, 49), full);
    }
}
