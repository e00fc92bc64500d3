//! Hair simulated elsewhere (`shot.hair_curves`, `shot.hair_obj_sequence`):
//! a groom already simulated in Houdini, Maya or Blender *is* the hair.
//! Firehair's rod solver is skipped; each frame's strands are the curves at
//! that frame, evaluated as polylines ([`crate::body::curves`]), with their
//! velocities (given, else from the frames) and radii (given, else
//! `hair.thickness` at the root). The control field and the fuel are built
//! from them as from simulated strands.
//!
//! Linear curves keep their vertices; cubic curves are evaluated at enough
//! points a segment that the shortest curve gets `hair.divisions` points.
//!
//! ```no_run
//! use firehair::hair::given::GivenHair;
//! # fn sections() -> firehair::hair::HairSections<'static> { unimplemented!() }
//! let hair = GivenHair::load(&sections()).unwrap();
//! let frame = hair.frame_at(0.5).unwrap();
//! assert_eq!(frame.strands.len(), hair.strand_count());
//! ```

use super::error::{GivenHairError, HairError};
use super::parameters::HairSections;
use super::strand::{HairFrame, Strand};
use crate::body::curves::CurveKind;
use crate::body::load_curves;
use crate::body::strand_curves::CurveFrames;

/// The hair of a shot, given at every frame.
#[derive(Debug, Clone)]
pub struct GivenHair {
    curves: CurveFrames,
    per_segment: usize,
    radius: f32,
    fps: f32,
    frame_start: u32,
}

/// The scene key that names the given hair, if any.
pub fn given_key(sections: &HairSections) -> Option<&'static str> {
    if !sections.shot.hair_curves.is_empty() {
        Some("shot.hair_curves")
    } else if !sections.shot.hair_obj_sequence.is_empty() {
        Some("shot.hair_obj_sequence")
    } else {
        None
    }
}

impl GivenHair {
    /// Reads the given hair over the shot's frames (a frame either side for
    /// a stage, whose values hold past its samples, so the velocities at the
    /// ends are central differences too).
    pub fn load(sections: &HairSections) -> Result<Self, HairError> {
        let shot = sections.shot;
        let key = given_key(sections).ok_or(GivenHairError::NoneNamed)?;
        if !shot.hair_curves.is_empty() && !shot.hair_obj_sequence.is_empty() {
            return Err(GivenHairError::Twice.into());
        }
        if !shot.groom_curves.is_empty() {
            return Err(GivenHairError::AndGroom { key }.into());
        }
        let (start, end) = (
            sections.frame_start as i64,
            sections.frame_end.max(sections.frame_start) as i64,
        );
        let (first, last) = if key == "shot.hair_curves" {
            (start - 1, end + 1)
        } else {
            (start, end)
        };
        let curves = load_curves(shot, key, sections.fps, first, last)?;
        let shortest = (0..curves.len())
            .map(|c| curves.segments(c))
            .min()
            .unwrap_or(1);
        let per_segment = match curves.form().kind {
            CurveKind::Linear => 1,
            CurveKind::Cubic(_) => (sections.hair.divisions as usize - 1)
                .div_ceil(shortest.max(1))
                .max(1),
        };
        let hp = sections.hair;
        Ok(Self {
            curves,
            per_segment,
            radius: hp.thickness * hp.thickness_profile.eval(0.0),
            fps: sections.fps,
            frame_start: sections.frame_start,
        })
    }

    /// Strands per frame.
    pub fn strand_count(&self) -> usize {
        self.curves.len()
    }

    /// The hair at `time` (s from the start frame): the curves of the
    /// nearest frame.
    pub fn frame_at(&self, time: f32) -> Result<HairFrame, HairError> {
        let frame = self.frame_start as i64 + (time as f64 * self.fps as f64).round() as i64;
        let strands = self.curves.strands(frame, self.per_segment, self.fps)?;
        let radii = self.curves.radii();
        Ok(HairFrame {
            time,
            strands: strands
                .into_iter()
                .enumerate()
                .map(|(i, s)| Strand {
                    points: s.points,
                    velocities: s.velocities,
                    radius: radii.map_or(self.radius, |r| r[i]),
                })
                .collect(),
        })
    }
}
