//! BVH motion capture: reads the joint hierarchy and motion of a `.bvh`
//! file and gives one named joint's world transform at any time (frames
//! interpolated linearly in translation, spherically in rotation).
//! Rotation channels apply in the order they are listed, as the format says.
//! The motion holds one frame a line with one value per channel; every
//! error names its line and column ([`BvhError`], read by [`parse`]).
//!
//! ```
//! use firehair::hair::bvh::Bvh;
//! let text = "HIERARCHY\nROOT Hips\n{\n OFFSET 0 0 0\n CHANNELS 6 Xposition Yposition Zposition Zrotation Xrotation Yrotation\n \
//!   JOINT Head\n {\n  OFFSET 0 10 0\n  CHANNELS 3 Zrotation Xrotation Yrotation\n  End Site\n  {\n   OFFSET 0 5 0\n  }\n }\n}\n\
//!   MOTION\nFrames: 2\nFrame Time: 0.5\n0 0 0 0 0 0 0 0 0\n10 0 0 0 0 0 0 0 0\n";
//! let bvh = Bvh::parse(text).unwrap();
//! let (rot, pos) = bvh.joint_world("Head", 0.25, 1.0).unwrap();
//! assert!((pos - glam::Vec3::new(5.0, 10.0, 0.0)).length() < 1e-5);
//! assert!(rot.angle_between(glam::Quat::IDENTITY) < 1e-6);
//! ```

use glam::{Quat, Vec3};

mod parse;

pub use parse::BvhError;

/// Why a BVH file cannot be loaded.
#[derive(Debug, Clone, PartialEq, Eq, thiserror::Error)]
pub enum BvhFileError {
    /// The file cannot be read.
    #[error("cannot read {}: {reason}", .path.display())]
    Read {
        /// The file.
        path: std::path::PathBuf,
        /// Why.
        reason: crate::files::obj::TextError,
    },
    /// Its text is not valid BVH: `file:line:column: what`.
    #[error("{}:{error}", .path.display())]
    Parse {
        /// The file.
        path: std::path::PathBuf,
        /// Where and what.
        error: BvhError,
    },
}

/// Why a joint of a BVH cannot be used.
#[derive(Debug, Clone, PartialEq, Eq, thiserror::Error)]
pub enum JointError {
    /// No joint of that name (the first 20 joints are listed).
    #[error("no joint `{name}` (joints: {joints})")]
    Missing {
        /// The name asked for.
        name: String,
        /// The joints there are, `A, B, …`.
        joints: String,
    },
    /// The joint's world transform overflows in a frame.
    #[error("joint `{name}` has a non-finite position or rotation in frame {frame}")]
    NotFinite {
        /// The joint.
        name: String,
        /// The frame (1-based).
        frame: usize,
    },
}
use parse::{hierarchy, motion_header, motion_rows, Hierarchy, Tokens};

/// One joint of the hierarchy.
#[derive(Debug, Clone, PartialEq)]
struct Joint {
    name: String,
    parent: Option<usize>,
    offset: Vec3,
    /// Channel names, and the index of the first in a frame's values.
    channels: Vec<String>,
    first: usize,
}

/// A parsed BVH file.
#[derive(Debug, Clone, PartialEq)]
pub struct Bvh {
    joints: Vec<Joint>,
    frames: Vec<Vec<f32>>,
    frame_time: f32,
}

/// Largest BVH file read, bytes.
pub const MAX_BVH_BYTES: u64 = 64 << 20;
/// Most joints of a hierarchy.
pub const MAX_JOINTS: usize = 4096;
/// Deepest nesting of joints (real skeletons have a few tens of levels).
pub const MAX_DEPTH: usize = 256;
/// Most frames of the motion (over 13 minutes at 120 fps).
pub const MAX_FRAMES: usize = 100_000;
/// The channel names a joint may list (at most one of each).
const CHANNEL_NAMES: [&str; 6] = [
    "Xposition",
    "Yposition",
    "Zposition",
    "Xrotation",
    "Yrotation",
    "Zrotation",
];

impl Bvh {
    /// Reads a BVH file; errors are `path:line:column: what is wrong`.
    pub fn load(path: &std::path::Path) -> Result<Bvh, BvhFileError> {
        let text = crate::files::obj::read_text(path, MAX_BVH_BYTES).map_err(|reason| {
            BvhFileError::Read {
                path: path.to_path_buf(),
                reason,
            }
        })?;
        Bvh::parse(&text).map_err(|error| BvhFileError::Parse {
            path: path.to_path_buf(),
            error,
        })
    }

    /// Parses BVH text. Bounded: at most [`MAX_JOINTS`] joints nested at
    /// most [`MAX_DEPTH`] deep, six known channels a joint, [`MAX_FRAMES`]
    /// frames, every number finite. The motion holds one frame a line
    /// (values may follow `Frame Time:` on its line), each with exactly one
    /// value per channel, and exactly as many frames as `Frames:` says.
    pub fn parse(text: &str) -> Result<Bvh, BvhError> {
        let mut tokens = Tokens::new(text);
        let Hierarchy { joints, channels } = hierarchy(&mut tokens)?;
        let (frames_n, frame_time, header) = motion_header(&mut tokens)?;
        let values = motion_rows(&mut tokens, frames_n, channels, header)?;
        let frames = values.chunks(channels).map(<[f32]>::to_vec).collect();
        Ok(Bvh {
            joints,
            frames,
            frame_time,
        })
    }
    /// Local transform of joint `j` in frame `f`.
    fn local(&self, j: usize, f: usize, scale: f32) -> (Quat, Vec3) {
        let joint = &self.joints[j];
        let vals = &self.frames[f];
        let mut pos = joint.offset * scale;
        let mut rot = Quat::IDENTITY;
        for (k, ch) in joint.channels.iter().enumerate() {
            let v = vals.get(joint.first + k).copied().unwrap_or(0.0);
            match ch.as_str() {
                "Xposition" => pos.x = v * scale + joint.offset.x * scale,
                "Yposition" => pos.y = v * scale + joint.offset.y * scale,
                "Zposition" => pos.z = v * scale + joint.offset.z * scale,
                "Xrotation" => rot *= Quat::from_rotation_x(v.to_radians()),
                "Yrotation" => rot *= Quat::from_rotation_y(v.to_radians()),
                "Zrotation" => rot *= Quat::from_rotation_z(v.to_radians()),
                _ => {}
            }
        }
        (rot, pos)
    }

    /// World transform of joint `j` in frame `f`: its chain of parents
    /// composed root first, without recursion.
    fn world_at_frame(&self, j: usize, f: usize, scale: f32) -> (Quat, Vec3) {
        let mut chain = vec![j];
        while let Some(p) = self.joints[*chain.last().expect("not empty")].parent {
            chain.push(p);
        }
        chain
            .iter()
            .rev()
            .fold((Quat::IDENTITY, Vec3::ZERO), |(pr, pp), &k| {
                let (r, p) = self.local(k, f, scale);
                (pr * r, pp + pr * p)
            })
    }

    fn joint_index(&self, name: &str) -> Result<usize, JointError> {
        self.joints
            .iter()
            .position(|j| j.name == name)
            .ok_or_else(|| {
                let names: Vec<&str> = self.joints.iter().map(|j| j.name.as_str()).collect();
                let shown = names.len().min(20);
                let more = if names.len() > shown { ", …" } else { "" };
                JointError::Missing {
                    name: name.to_string(),
                    joints: format!("{}{more}", names[..shown].join(", ")),
                }
            })
    }

    /// Checks that joint `name` has a finite world transform in every frame
    /// (offsets and motion values are finite, but their sums can overflow).
    pub fn check_joint(&self, name: &str, scale: f32) -> Result<(), JointError> {
        let j = self.joint_index(name)?;
        for f in 0..self.frames.len() {
            let (r, p) = self.world_at_frame(j, f, scale);
            if !(r.is_finite() && p.is_finite()) {
                return Err(JointError::NotFinite {
                    name: name.to_string(),
                    frame: f + 1,
                });
            }
        }
        Ok(())
    }

    /// The joints' names, in file order.
    pub fn joint_names(&self) -> Vec<&str> {
        self.joints.iter().map(|j| j.name.as_str()).collect()
    }

    /// Duration covered by the frames (s).
    pub fn duration(&self) -> f32 {
        (self.frames.len().saturating_sub(1)) as f32 * self.frame_time
    }

    /// World rotation and position of joint `name` at time `t` (s, held
    /// outside the clip), positions multiplied by `scale` (cm → m: 0.01).
    pub fn joint_world(&self, name: &str, t: f32, scale: f32) -> Result<(Quat, Vec3), JointError> {
        let j = self.joint_index(name)?;
        let last = self.frames.len().saturating_sub(1);
        let x = (t / self.frame_time).clamp(0.0, last as f32);
        let x = if x.is_nan() { 0.0 } else { x };
        let f0 = (x.floor() as usize).min(last);
        let f1 = (f0 + 1).min(last);
        let s = x - f0 as f32;
        let (r0, p0) = self.world_at_frame(j, f0, scale);
        let (r1, p1) = self.world_at_frame(j, f1, scale);
        Ok((r0.slerp(r1, s).normalize(), p0.lerp(p1, s)))
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn child_rotation_composes_with_parent() {
        let text = "HIERARCHY ROOT A { OFFSET 0 0 0 CHANNELS 3 Zrotation Xrotation Yrotation \
            JOINT B { OFFSET 1 0 0 CHANNELS 3 Zrotation Xrotation Yrotation End Site { OFFSET 1 0 0 } } } \
            MOTION Frames: 1 Frame Time: 0.1 90 0 0 0 0 0";
        let b = Bvh::parse(text).unwrap();
        // A turns 90° about z: B's offset (1, 0, 0) lands on (0, 1, 0).
        let (r, p) = b.joint_world("B", 0.0, 1.0).unwrap();
        assert!((p - Vec3::Y).length() < 1e-5, "{p}");
        assert!((r * Vec3::X - Vec3::Y).length() < 1e-5);
        assert!(b
            .joint_world("C", 0.0, 1.0)
            .unwrap_err()
            .to_string()
            .contains("joints: A, B"));
        assert!(Bvh::parse("HIERARCHY ROOT A { OFFSET 0 0 0 CHANNELS 1 Xrotation } MOTION Frames: 2 Frame Time: 0.1 1").is_err());
    }

    const MOTION: &str = "MOTION Frames: 1 Frame Time: 0.1 0 0 0";

    fn one_joint(channels: &str, motion: &str) -> Result<Bvh, BvhError> {
        let text = format!("HIERARCHY ROOT A {{ OFFSET 0 0 0 {channels} }} {motion}");
        Bvh::parse(&text)
    }

    #[test]
    fn a_hierarchy_without_channels_is_refused() {
        // Panicked in joint_world (no frame to read) before.
        let e = one_joint("", "MOTION Frames: 1 Frame Time: 0.1")
            .unwrap_err()
            .to_string();
        assert!(e.contains("no joint has CHANNELS"), "{e}");
    }

    #[test]
    fn channel_and_frame_counts_are_bounded() {
        // `CHANNELS 1e30` read 1e30 as usize::MAX channel names (a hang).
        let e = one_joint("CHANNELS 1e30 Xrotation", MOTION)
            .unwrap_err()
            .to_string();
        assert!(
            e.contains("CHANNELS count: `1e30` is not a whole number"),
            "{e}"
        );
        let e = one_joint("CHANNELS 7 Xrotation", MOTION)
            .unwrap_err()
            .to_string();
        assert!(e.contains("over the limit of 6"), "{e}");
        let e = one_joint("CHANNELS 1 Wrotation", MOTION)
            .unwrap_err()
            .to_string();
        assert!(e.contains("`Wrotation` is not one of"), "{e}");
        let e = one_joint(
            "CHANNELS 3 Xrotation Yrotation Zrotation",
            "MOTION Frames: 99999999999 Frame Time: 0.1 0 0 0",
        )
        .unwrap_err()
        .to_string();
        assert!(e.contains("Frames"), "{e}");
        assert!(one_joint("CHANNELS 3 Xrotation Yrotation Zrotation", MOTION).is_ok());
    }

    #[test]
    fn non_finite_numbers_are_refused() {
        let ch = "CHANNELS 3 Xrotation Yrotation Zrotation";
        for motion in [
            "MOTION Frames: 1 Frame Time: nan 0 0 0",
            "MOTION Frames: 1 Frame Time: inf 0 0 0",
            "MOTION Frames: 1 Frame Time: 0.1 0 NaN 0",
            "MOTION Frames: 1 Frame Time: 0.1 0 1e39 0",
        ] {
            assert!(one_joint(ch, motion).is_err(), "{motion}");
        }
        assert!(one_joint(&format!("{ch} OFFSET nan 0 0"), MOTION).is_err());
    }

    #[test]
    fn deep_nesting_is_refused_and_world_transforms_do_not_recurse() {
        // 10,000 nested joints overflowed the stack before.
        let deep = |n: usize| {
            let mut t = String::from("HIERARCHY ");
            for i in 0..n {
                t += &format!(
                    "{} J{i} {{ OFFSET 0 1 0 CHANNELS 1 Xrotation ",
                    ["ROOT", "JOINT"][(i > 0) as usize]
                );
            }
            t += &"} ".repeat(n);
            t += &format!("MOTION Frames: 1 Frame Time: 0.1 {}", "0 ".repeat(n));
            t
        };
        let e = Bvh::parse(&deep(10_000)).unwrap_err().to_string();
        assert!(e.contains("nested more than 256 deep"), "{e}");
        let b = Bvh::parse(&deep(MAX_DEPTH)).unwrap();
        let (_, p) = b
            .joint_world(&format!("J{}", MAX_DEPTH - 1), 0.0, 1.0)
            .unwrap();
        assert_eq!(p, Vec3::new(0.0, MAX_DEPTH as f32, 0.0));
        assert!(b.check_joint("J5", 1.0).is_ok());
    }

    #[test]
    fn overflowing_sums_are_caught_by_check_joint() {
        let b = Bvh::parse(
            "HIERARCHY ROOT A { OFFSET 3e38 0 0 CHANNELS 1 Xposition JOINT B { OFFSET 3e38 0 0 \
             CHANNELS 1 Xrotation } } MOTION Frames: 1 Frame Time: 0.1 3e38 0",
        )
        .unwrap();
        let e = b.check_joint("B", 1.0).unwrap_err();
        assert_eq!(
            e,
            JointError::NotFinite {
                name: "B".into(),
                frame: 1
            }
        );
        assert!(e.to_string().contains("non-finite"), "{e}");
    }
}
