//! BVH motion capture: reads the joint hierarchy and motion of a `.bvh`
//! file and gives one named joint's world transform at any time (frames
//! interpolated linearly in translation, spherically in rotation).
//! Rotation channels apply in the order they are listed, as the format says.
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

impl Bvh {
    /// Reads a BVH file.
    pub fn load(path: &std::path::Path) -> Result<Bvh, String> {
        let text = std::fs::read_to_string(path)
            .map_err(|e| format!("cannot read {}: {e}", path.display()))?;
        Bvh::parse(&text).map_err(|e| format!("{}: {e}", path.display()))
    }

    /// Parses BVH text.
    pub fn parse(text: &str) -> Result<Bvh, String> {
        let mut tokens = text.split_whitespace().peekable();
        let mut joints: Vec<Joint> = Vec::new();
        let mut stack: Vec<Option<usize>> = Vec::new();
        let mut pending: Option<usize> = None; // the joint whose `{` comes next
        let mut channels = 0usize;
        let num = |t: Option<&str>| -> Result<f32, String> {
            t.ok_or("unexpected end of file")?
                .parse::<f32>()
                .map_err(|_| "expected a number".to_string())
        };
        while let Some(t) = tokens.next() {
            match t {
                "HIERARCHY" => {}
                "ROOT" | "JOINT" => {
                    let name = tokens.next().ok_or("a joint needs a name")?.to_string();
                    let parent = stack.last().copied().flatten();
                    joints.push(Joint {
                        name,
                        parent,
                        offset: Vec3::ZERO,
                        channels: Vec::new(),
                        first: 0,
                    });
                    pending = Some(joints.len() - 1);
                }
                "End" => {
                    tokens.next();
                    pending = None;
                }
                "{" => {
                    stack.push(pending.take());
                }
                "}" => {
                    stack.pop().ok_or("unbalanced `}`")?;
                }
                "OFFSET" => {
                    let o = Vec3::new(
                        num(tokens.next())?,
                        num(tokens.next())?,
                        num(tokens.next())?,
                    );
                    if let Some(Some(j)) = stack.last() {
                        joints[*j].offset = o;
                    }
                }
                "CHANNELS" => {
                    let n = num(tokens.next())? as usize;
                    let j = stack
                        .last()
                        .copied()
                        .flatten()
                        .ok_or("CHANNELS outside a joint")?;
                    joints[j].first = channels;
                    joints[j].channels = (0..n)
                        .filter_map(|_| tokens.next().map(str::to_string))
                        .collect();
                    channels += n;
                }
                "MOTION" => break,
                other => return Err(format!("unexpected `{other}` in HIERARCHY")),
            }
        }
        if joints.is_empty() {
            return Err("no joints".into());
        }
        let mut frames_n = 0usize;
        let mut frame_time = 0.0f32;
        while let Some(t) = tokens.peek().copied() {
            match t {
                "Frames:" => {
                    tokens.next();
                    frames_n = num(tokens.next())? as usize;
                }
                "Frame" => {
                    tokens.next();
                    tokens.next(); // "Time:"
                    frame_time = num(tokens.next())?;
                }
                _ => break,
            }
        }
        let values: Vec<f32> = tokens
            .map(|t| {
                t.parse::<f32>()
                    .map_err(|_| format!("bad motion value `{t}`"))
            })
            .collect::<Result<_, _>>()?;
        if frames_n == 0 || frame_time <= 0.0 || values.len() < frames_n * channels {
            return Err(format!(
                "MOTION needs {frames_n} frames of {channels} values and a positive frame time"
            ));
        }
        let frames = values
            .chunks(channels.max(1))
            .take(frames_n)
            .map(<[f32]>::to_vec)
            .collect();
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

    fn world_at_frame(&self, j: usize, f: usize, scale: f32) -> (Quat, Vec3) {
        let (r, p) = self.local(j, f, scale);
        match self.joints[j].parent {
            None => (r, p),
            Some(pj) => {
                let (pr, pp) = self.world_at_frame(pj, f, scale);
                (pr * r, pp + pr * p)
            }
        }
    }

    /// Duration covered by the frames (s).
    pub fn duration(&self) -> f32 {
        (self.frames.len().saturating_sub(1)) as f32 * self.frame_time
    }

    /// World rotation and position of joint `name` at time `t` (s, held
    /// outside the clip), positions multiplied by `scale` (cm → m: 0.01).
    pub fn joint_world(&self, name: &str, t: f32, scale: f32) -> Result<(Quat, Vec3), String> {
        let j = self
            .joints
            .iter()
            .position(|j| j.name == name)
            .ok_or_else(|| {
                let names: Vec<&str> = self.joints.iter().map(|j| j.name.as_str()).collect();
                format!("no joint `{name}` (joints: {})", names.join(", "))
            })?;
        let x = (t / self.frame_time).clamp(0.0, (self.frames.len() - 1) as f32);
        let f0 = x.floor() as usize;
        let f1 = (f0 + 1).min(self.frames.len() - 1);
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
            .contains("joints: A, B"));
        assert!(Bvh::parse("HIERARCHY ROOT A { OFFSET 0 0 0 CHANNELS 1 Xrotation } MOTION Frames: 2 Frame Time: 0.1 1").is_err());
    }
}
