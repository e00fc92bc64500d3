//! The shot's clock and the character at the frames of its cache. Frame F
//! holds the state at t = (F − frame_start) / fps ([`frame_time`]): the
//! start frame is the initial state at t = 0, as Houdini's `$T` and
//! Blender's scene time count from the start frame. Every stage (hair,
//! fire, the character of a render or of the USD stage) asks this one
//! function. The renderer poses the character of a cached frame with
//! [`CharacterAtFrames`], and the USD stage animates it.
//!
//! ```
//! use firehair::hair::frame_clock::frame_time;
//! use firehair::hair::{CharacterAtFrames, CharacterParameters, GroomParameters};
//! use firehair::hair::{HairParameters, HairSections};
//! // Frame 1 (the start) is t = 0, frame 25 one second later.
//! assert_eq!((frame_time(1, 24.0, 1), frame_time(1, 24.0, 25)), (0.0, 1.0));
//! let (character, groom, hair) = (
//!     CharacterParameters::default(),
//!     GroomParameters::default(),
//!     HairParameters::default(),
//! );
//! let sections = HairSections {
//!     character: &character,
//!     groom: &groom,
//!     hair: &hair,
//!     name: "shot",
//!     fps: 25.0,
//!     frame_start: 1,
//!     frame_end: 2,
//!     shot: &Default::default(),
//!     placement: Default::default(),
//! };
//! let at = CharacterAtFrames::new(sections).unwrap();
//! assert!((at.time(2) - 0.04).abs() < 1e-6);
//! assert_eq!(at.shapes(1).len(), 3);
//! ```

use super::character::Character;
use super::collider::Shape;
use super::parameters::HairSections;
use super::HairError;

/// Time (s) of frame `frame`'s state in a shot starting at `frame_start`
/// at `fps` frames per second: the start frame is t = 0.
pub fn frame_time(frame_start: u32, fps: f32, frame: u32) -> f32 {
    (frame as f64 - frame_start as f64) as f32 / fps
}

/// The character of a scene at the frames of its cache, on the pipeline's
/// clock. Only the character is built (no groom or curve files are read; a
/// BVH motion file is).
#[derive(Debug)]
pub struct CharacterAtFrames {
    character: Character,
    frame_start: u32,
    fps: f32,
    time_offset: f32,
}

impl CharacterAtFrames {
    /// The character and clock of a scene's hair `sections`.
    pub fn new(sections: HairSections) -> Result<Self, HairError> {
        Ok(Self {
            character: {
                let c = Character::new(sections.character)?.with_placement(sections.placement);
                match super::character::body_of(&sections)? {
                    Some(body) => c.with_body(body),
                    None => c,
                }
            },
            frame_start: sections.frame_start,
            fps: sections.fps,
            time_offset: 0.0,
        })
    }

    /// The character `offset` seconds ahead in its motion (a crowd's
    /// instance, [`super::crowd`]).
    pub fn with_time_offset(mut self, offset: f32) -> Self {
        self.time_offset = offset;
        self
    }

    /// The character's own time (s) at frame `frame`'s state: the frame's
    /// time plus the instance's offset.
    pub fn time(&self, frame: u32) -> f32 {
        frame_time(self.frame_start, self.fps, frame) + self.time_offset
    }

    /// The character.
    pub fn character(&self) -> &Character {
        &self.character
    }

    /// Head sphere, neck and torso capsules at frame `frame` (none for the
    /// studio's body, which is drawn as its mesh).
    pub fn shapes(&self, frame: u32) -> Vec<Shape> {
        let colliders = self.character.colliders(self.time(frame));
        colliders
            .into_iter()
            .filter(|c| !c.is_body())
            .map(|c| c.shape)
            .collect()
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::hair::{Character, CharacterParameters, GroomParameters, HairParameters};

    #[test]
    fn the_character_is_where_the_pipeline_put_it() {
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
            fps: 25.0,
            frame_start: 5,
            frame_end: 40,
            shot: &Default::default(),
            placement: Default::default(),
        };
        let c = CharacterAtFrames::new(sections).unwrap();
        // Frame 5 is the start, t = 0; frame 30 is one second later.
        assert!(c.time(5) == 0.0 && (c.time(30) - 1.0).abs() < 1e-6);
        let head = Character::new(&character).unwrap().colliders(c.time(30))[0].shape;
        assert_eq!(c.shapes(30)[0], head);
        assert_eq!(c.shapes(30).len(), 3);
    }
}
