//! How the hair stage fails ([`HairError`]): a scene it cannot set up, a
//! stop request, a file it cannot write, a step back in time, a strand that
//! blew up. Every hair file returns it, so it lives apart from them.
//!
//! ```
//! use firehair::hair::HairError;
//! let e = HairError::Backwards { from: 1.0, to: 0.5 };
//! assert_eq!(e.to_string(), "hair: cannot go back from time 1 s to 0.5 s");
//! ```

use crate::files::atomic::WriteError;
use crate::hair::bvh::{BvhFileError, JointError};

/// Why a character cannot be built from `[character]`.
#[derive(Debug, Clone, PartialEq, Eq, thiserror::Error)]
pub enum CharacterError {
    /// The neck or the torso is not two points.
    #[error("character.neck and character.torso need exactly two points")]
    NeckOrTorso,
    /// A keyframe is not seven numbers.
    #[error(
        "character.keyframes item {item}: needs 7 numbers [time, tx, ty, tz, rx, ry, rz], found {found}"
    )]
    KeyframeLength {
        /// The keyframe (1-based).
        item: usize,
        /// How many numbers it has.
        found: usize,
    },
    /// A keyframe holds a NaN or an infinity.
    #[error("character.keyframes item {0}: every number must be finite")]
    KeyframeNotFinite(usize),
    /// Keyframe times out of order.
    #[error("character.keyframes times must increase")]
    KeyframeOrder,
    /// Keyframe motion without keyframes.
    #[error("character.motion = \"keyframes\" needs character.keyframes")]
    NoKeyframes,
    /// BVH motion without a file.
    #[error("character.motion = \"bvh\" needs character.bvh_file")]
    NoBvhFile,
    /// The BVH file cannot be read or parsed.
    #[error("character.bvh_file: {0}")]
    Bvh(BvhFileError),
    /// The BVH's joint cannot be used.
    #[error("character.bvh_joint: {file}: {error}")]
    Joint {
        /// `character.bvh_file`.
        file: String,
        /// What is wrong with the joint.
        error: JointError,
    },
}

/// Why the hair stage failed.
#[derive(Debug, thiserror::Error)]
pub enum HairError {
    /// The scene cannot be simulated (bad file, bad keyframes, …).
    #[error("hair: {0}")]
    Setup(String),
    /// A stop was requested ([`crate::signals`]): the work in progress was
    /// given up.
    #[error("hair: stopped by a signal")]
    Stopped,
    /// An output file could not be written.
    #[error("hair: {0}")]
    Write(#[from] WriteError),
    /// `advance_to` was asked to go back in time.
    #[error("hair: cannot go back from time {from} s to {to} s")]
    Backwards {
        /// Current time.
        from: f32,
        /// Requested time.
        to: f32,
    },
    /// Instance `instance` (1-based, `crowd.instances` item) of a crowd failed.
    #[error("crowd.instances item {instance}: {source}")]
    Instance {
        /// Item number.
        instance: usize,
        /// What failed.
        source: Box<HairError>,
    },
    /// A strand blew up: non-finite state or a runaway vertex.
    #[error(
        "hair: strand {strand} became unstable at {time:.4} s (frame {frame}): {reason}; \
         raise hair.substeps, or lower hair.young_modulus / hair.shear_modulus, \
         hair.divisions or the character's motion speed"
    )]
    Unstable {
        /// Strand index.
        strand: usize,
        /// Frame number being computed.
        frame: u32,
        /// Simulation time (s) of the substep that failed.
        time: f64,
        /// What went wrong.
        reason: String,
    },
}

impl HairError {
    /// A scene that cannot be set up, for any error that says why.
    pub fn setup(e: impl std::fmt::Display) -> Self {
        HairError::Setup(e.to_string())
    }
}
