//! A crowd: several characters in one shot (thesis §9.1, future work), each
//! with its own hair, placed on the ground and shifted in time, whose fire
//! shares the shot's one sparse grid.
//!
//! `[crowd] instances` lists one row per character, `[x, z, heading,
//! time_offset, seed]`. Instance `k` is the scene's `[character]`, `[groom]`
//! and `[hair]` with
//! - its **placement** ([`Placement`]): the character's whole motion turned
//!   by `heading` degrees about +y, then moved by `(x, 0, z) · spread`;
//! - its **clock**: at shot time t it is where the character would be at
//!   t + `time_offset`. Its hair is simulated from its own t = 0 (the groom,
//!   settled), so the first frame pre-rolls `time_offset` seconds of hair;
//!   an instance's strands at frame F are bit for bit those of an instance
//!   without offset at the frame `time_offset · fps` later;
//! - its **seed**: the groom's `seed` (every per-strand variation, scattered
//!   roots), so the heads differ.
//!
//! With no rows the shot is the one character of `[character]`, exactly as
//! before crowds. A frame's strands ([`HairFrame`]) are every instance's, in
//! instance order, at the shot time: what follows (control field, fuel
//! source, the procedural fire, the score, the hair OBJ) sees one head of
//! many strands. Instances are the mannequin (head sphere or head mesh);
//! the studio's body and hair simulated elsewhere are one character each.
//!
//! ```
//! use firehair::hair::crowd::{Crowd, CrowdParameters};
//! use firehair::hair::{CharacterParameters, GroomParameters, HairParameters, HairSections};
//! let (character, groom) = (CharacterParameters::default(), GroomParameters { strands: 2, ..Default::default() });
//! let hair = HairParameters { divisions: 6, ..Default::default() };
//! let sections = HairSections {
//!     character: &character, groom: &groom, hair: &hair, name: "shot", fps: 24.0,
//!     frame_start: 1, frame_end: 3, shot: &Default::default(), placement: Default::default(),
//! };
//! // Two characters 3 m apart, the second facing the other way and half a second ahead.
//! let crowd = CrowdParameters { instances: vec![vec![0.0, 0.0, 0.0, 0.0, 1.0], vec![3.0, 0.0, 180.0, 0.5, 2.0]], ..Default::default() };
//! let mut c = Crowd::new(sections, &crowd).unwrap();
//! let frame = c.advance_to(c.frame_time(2)).unwrap();
//! assert_eq!(frame.strands.len(), 4);
//! assert!(frame.strands[2].points[0].x > 2.5); // the second head's roots
//! ```

use glam::Vec3;
use rayon::prelude::*;

use super::character::Placement;
use super::collider::Collider;
pub use super::error::CrowdError;
use super::frame_clock::{frame_time, CharacterAtFrames};
use super::parameters::{GroomParameters, HairSections};
pub use super::parameters::{MAX_SEED, MAX_TIME_OFFSET};
use super::simulation::{HairCheckpoint, HairError, HairSimulation};
use super::strand::HairFrame;
use crate::parameters;

parameters! {
    /// Several characters in one shot, their fire in one grid (thesis §9.1): one row per
    /// character, each the scene's character, groom and hair, placed, shifted in time and seeded.
    section "crowd";
    pub struct CrowdParameters {
        /// One row per character, `[x, z, heading, time_offset, seed]`: its place on the ground (m,
        /// times `spread`), its heading (degrees about +y, 0 faces +z), how far ahead in its motion it
        /// is (s, 0 to 60: its hair is pre-rolled that long) and its `groom.seed` (a whole number).
        /// Empty: the one character of `[character]`.
        instances: Vec<Vec<f32>> = Vec::new(), "m, m, deg, s, -";
        /// Scale of every instance's x and z: 2 spreads the crowd over four times the area.
        spread: f32 = 1.0, "", 0.0 => 100.0;
        /// `[first, last]`: run only the instances in rows `first` to `last` (from 1), a part of
        /// the crowd that `firehair merge` joins with the other parts (procedural mode: their
        /// fire is independent). Their caches hold the sums the merge needs. Empty: every row.
        only: Vec<u32> = Vec::new(), "rows";
    }
}

/// One character of a crowd.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Instance {
    /// Where its motion is placed.
    pub placement: Placement,
    /// How far ahead in its motion it is, s.
    pub time_offset: f32,
    /// Its `groom.seed`; `None` keeps the scene's (the single character).
    pub seed: Option<u64>,
}

impl CrowdParameters {
    /// Row `i` checked: five finite numbers, the offset and seed in range.
    pub fn check_row(row: &[f32], i: usize) -> Result<(), CrowdError> {
        let item = i + 1;
        if row.len() != 5 {
            let found = row.len();
            return Err(CrowdError::RowLength { item, found });
        }
        if let Some(&value) = row.iter().find(|v| !v.is_finite()) {
            return Err(CrowdError::NotFinite { item, value });
        }
        let (offset, seed) = (row[3], row[4]);
        if !(0.0..=MAX_TIME_OFFSET).contains(&offset) {
            return Err(CrowdError::TimeOffset { item, offset });
        }
        if !(0.0..=MAX_SEED).contains(&seed) || seed.fract() != 0.0 {
            return Err(CrowdError::Seed { item, seed });
        }
        Ok(())
    }

    /// Every row checked ([`Self::check_row`]).
    pub fn check(&self) -> Result<(), CrowdError> {
        (self.instances.iter().enumerate()).try_for_each(|(i, r)| Self::check_row(r, i))
    }

    /// `only` checked against the rows: empty, or `[first, last]` with
    /// 1 ≤ first ≤ last ≤ the number of rows.
    pub fn check_only(&self) -> Result<(), CrowdError> {
        let rows = self.instances.len();
        match self.only[..] {
            [] => Ok(()),
            _ if rows == 0 => Err(CrowdError::PartWithoutRows),
            [first, last] if 1 <= first && first <= last && last as usize <= rows => Ok(()),
            [first, last] => Err(CrowdError::NotARange { first, last, rows }),
            _ => Err(CrowdError::OnlyLength {
                found: self.only.len(),
                rows,
            }),
        }
    }

    /// Whether this run is a part of a crowd (`only` set).
    pub fn is_part(&self) -> bool {
        !self.only.is_empty()
    }

    /// The instances this run simulates, with their index in the rows
    /// (from 0): every one, or those `only` names.
    pub fn selected(&self) -> Result<Vec<(u32, Instance)>, CrowdError> {
        self.check_only()?;
        let all = self.instances()?;
        let range = match self.only[..] {
            [first, last] => (first - 1) as usize..last as usize,
            _ => 0..all.len(),
        };
        Ok(all
            .into_iter()
            .enumerate()
            .filter(|(k, _)| range.contains(k))
            .map(|(k, i)| (k as u32, i))
            .collect())
    }

    /// Whether the shot is a crowd (any row), not the single character.
    pub fn is_crowd(&self) -> bool {
        !self.instances.is_empty()
    }

    /// The instances, in order: the rows, or the single character unplaced.
    pub fn instances(&self) -> Result<Vec<Instance>, CrowdError> {
        self.check()?;
        if !self.is_crowd() {
            return Ok(vec![Instance {
                placement: Placement::default(),
                time_offset: 0.0,
                seed: None,
            }]);
        }
        Ok(self
            .instances
            .iter()
            .map(|r| Instance {
                placement: Placement {
                    position: Vec3::new(r[0], 0.0, r[1]) * self.spread,
                    heading: r[2].to_radians(),
                },
                time_offset: r[3],
                seed: Some(r[4] as u64),
            })
            .collect())
    }
}

/// Why `sections` cannot be a crowd: the studio's body (and the hair
/// simulated on it elsewhere) is one character, in shot space.
pub fn refuse_shot(sections: &HairSections) -> Result<(), CrowdError> {
    match sections.shot.has_body() {
        true => Err(CrowdError::ShotBody),
        false => Ok(()),
    }
}

/// Instance `k`'s groom: the scene's, with its seed.
fn groom_of(groom: &GroomParameters, instance: &Instance) -> GroomParameters {
    GroomParameters {
        seed: instance.seed.unwrap_or(groom.seed),
        ..groom.clone()
    }
}

/// The characters of a crowd at the frames of its cache (render, USD):
/// one per instance, placed and on its own clock.
pub fn characters_at_frames(
    sections: HairSections,
    crowd: &CrowdParameters,
) -> Result<Vec<CharacterAtFrames>, CrowdError> {
    if crowd.is_crowd() {
        refuse_shot(&sections)?;
    }
    crowd
        .selected()?
        .iter()
        .map(|(_, i)| {
            let c = CharacterAtFrames::new(HairSections {
                placement: i.placement,
                ..sections
            })
            .map_err(|e| CrowdError::Character(Box::new(e)))?;
            Ok(c.with_time_offset(i.time_offset))
        })
        .collect()
}

/// One character of the crowd and its hair.
#[derive(Debug, Clone)]
struct Member {
    hair: HairSimulation,
    time_offset: f32,
    /// Its row in `crowd.instances` (from 0).
    index: u32,
}

/// The hair of every character of a shot, stepped together.
#[derive(Debug, Clone)]
pub struct Crowd {
    members: Vec<Member>,
    frame_start: u32,
    fps: f32,
    /// With several characters, their strands together (one character's
    /// frame is its simulation's).
    frame: HairFrame,
    /// Whether the shot lists instances (a crowd, or a part of one, even of
    /// one row): its frame then takes the shot's time, whatever the
    /// members' clocks.
    rows: bool,
}

impl Crowd {
    /// Grooms every instance of `crowd` (the single character when it lists none).
    pub fn new(sections: HairSections, crowd: &CrowdParameters) -> Result<Self, HairError> {
        Self::build(sections, crowd, HairSimulation::new)
    }

    /// The crowd of `states` (one per instance, from [`Self::checkpoint_state`]).
    pub fn from_checkpoint(
        sections: HairSections,
        crowd: &CrowdParameters,
        states: Vec<HairCheckpoint>,
    ) -> Result<Self, HairError> {
        let scene = crowd.selected()?.len();
        let held = states.len();
        if held != scene {
            return Err(HairError::CheckpointCharacters { held, scene });
        }
        let mut states = states.into_iter();
        Self::build(sections, crowd, |s| {
            // `build` asks once per instance, and there are as many states.
            let state = states.next().ok_or(HairError::NoCheckpointState)?;
            HairSimulation::from_checkpoint(s, state)
        })
    }

    fn build(
        sections: HairSections,
        crowd: &CrowdParameters,
        mut make: impl FnMut(HairSections) -> Result<HairSimulation, HairError>,
    ) -> Result<Self, HairError> {
        if crowd.is_crowd() {
            refuse_shot(&sections)?;
        }
        let mut members = Vec::new();
        for (index, instance) in crowd.selected()? {
            let groom = groom_of(sections.groom, &instance);
            let hair = make(HairSections {
                groom: &groom,
                placement: instance.placement,
                ..sections
            })?;
            members.push(Member {
                hair,
                time_offset: instance.time_offset,
                index,
            });
        }
        Ok(Self {
            members,
            frame_start: sections.frame_start,
            fps: sections.fps,
            frame: HairFrame::default(),
            rows: crowd.is_crowd(),
        })
    }

    /// Time (s) of a frame number on the shot's clock: the start frame is t = 0.
    pub fn frame_time(&self, frame: u32) -> f32 {
        frame_time(self.frame_start, self.fps, frame)
    }

    /// Steps every character's hair to shot time `time` (each on its own
    /// clock, in parallel) and returns every strand there, instance by
    /// instance, at time `time`: exactly, so every part of a crowd draws its
    /// fire at the same instant. A failure names the first failing instance
    /// in order. The single character's frame is its simulation's own,
    /// uncopied.
    pub fn advance_to(&mut self, time: f32) -> Result<&HairFrame, HairError> {
        if !self.rows && self.members.len() == 1 {
            let one = &mut self.members[0];
            return one.hair.advance_to(time + one.time_offset);
        }
        let results: Vec<Result<(), HairError>> = self
            .members
            .par_iter_mut()
            .map(|m| m.hair.advance_to(time + m.time_offset).map(|_| ()))
            .collect();
        for (k, r) in results.into_iter().enumerate() {
            r.map_err(|e| HairError::Instance {
                instance: self.members[k].index as usize + 1,
                source: Box::new(e),
            })?;
        }
        self.gather(time);
        Ok(&self.frame)
    }

    /// The crowd's frame at shot time `time`: every member's strands.
    fn gather(&mut self, time: f32) {
        self.frame.strands.clear();
        self.frame.time = time;
        for m in &self.members {
            self.frame.strands.extend(m.hair.frame().strands);
        }
    }

    /// Whose strands the frame holds, in its order: each member's row in
    /// `crowd.instances` (from 0) and its number of strands.
    pub fn layout(&self) -> Vec<(u32, usize)> {
        (self.members.iter())
            .map(|m| (m.index, m.hair.strand_count()))
            .collect()
    }

    /// Every character's colliders at shot time `t`, instance by instance.
    pub fn colliders(&self, t: f32) -> Vec<Collider> {
        (self.members.iter())
            .flat_map(|m| m.hair.character().colliders(t + m.time_offset))
            .collect()
    }

    /// Every instance's hair state, in order, for a checkpoint.
    pub fn checkpoint_state(&self) -> Vec<HairCheckpoint> {
        self.members
            .iter()
            .map(|m| m.hair.checkpoint_state())
            .collect()
    }
}
