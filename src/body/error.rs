//! How reading the studio's body fails ([`BodyError`]), with why a batch of
//! curves cannot be strands ([`CurveFramesError`]), the refusals of the
//! stage probe ([`ProbeError`]) and of an input file that is not a regular
//! one ([`UnreadableFile`]). Every body file returns them, so they
//! live apart from them.

use glam::Vec3;

use super::curves::CurveError;
use super::MAX_COORDINATE;
use crate::files::regular::RegularFileError;

/// Why a body cannot be read: always the user's input.
#[derive(Debug, Clone, PartialEq, thiserror::Error)]
pub enum BodyError {
    /// Something about one prim of the stage.
    #[error("shot.usd_file: {file}: {prim}: {message}")]
    Stage {
        /// The stage file.
        file: String,
        /// The prim path.
        prim: String,
        /// What is wrong.
        message: String,
    },
    /// A whole file (missing, unreadable, corrupt), or an OBJ of the sequence.
    #[error("{key}: {file}: {message}")]
    File {
        /// The scene key naming the file.
        key: &'static str,
        /// The file.
        file: String,
        /// What is wrong.
        message: String,
    },
    /// `shot.usd_file` and `shot.obj_sequence` both name a body.
    #[error("shot.usd_file and shot.obj_sequence both name a body: set one")]
    TwoBodies,
    /// A reader found the body at no frame.
    #[error("{body}: no frames")]
    NoFrames {
        /// The body, as its reader describes it (`file:prim`, or the OBJ pattern).
        body: String,
    },
    /// A key names a prim of `shot.usd_file`, which is not set.
    #[error("{key} = {prim:?} names a prim of shot.usd_file, which is not set")]
    PrimWithoutStage {
        /// The scene key (`shot.camera_prim`, `shot.hair_curves`, …).
        key: &'static str,
        /// The prim it names.
        prim: String,
    },
    /// An OBJ sequence shifted by a fraction of a frame.
    #[error("shot.frame_offset = {offset}: an OBJ sequence needs a whole number of frames")]
    FractionalOffset {
        /// `shot.frame_offset`.
        offset: f32,
    },
    /// A batch of curves cannot be strands.
    #[error("{curves}: {error}")]
    Curves {
        /// The curves, as their reader describes them (`file:prim`, or the
        /// OBJ pattern).
        curves: String,
        /// What is wrong.
        error: CurveFramesError,
    },
}

impl BodyError {
    pub(crate) fn file(file: &str, message: String) -> BodyError {
        BodyError::File {
            key: "shot.usd_file",
            file: file.to_string(),
            message,
        }
    }
}

/// Why a batch of curves ([`CurveFrames`](super::strand_curves::CurveFrames))
/// cannot be strands; [`BodyError::Curves`] names the batch.
#[derive(Debug, Clone, PartialEq, thiserror::Error)]
pub enum CurveFramesError {
    /// No curve at all.
    #[error("holds no curves")]
    NoCurves,
    /// More curves than allowed.
    #[error(
        "holds {curves} curves, over the limit of {most} (firehair::body::strand_curves::MAX_CURVES)"
    )]
    TooManyCurves {
        /// The curves held.
        curves: usize,
        /// The most allowed.
        most: usize,
    },
    /// A vertex count the curves' form cannot interpolate.
    #[error(transparent)]
    Counts(#[from] CurveError),
    /// No frame at all.
    #[error("has no frames")]
    NoFrames,
    /// More points over the frames than may be held.
    #[error(
        "{frames} frames of {points} points exceed the limit of {most} cached points: shorten the \
         frame range"
    )]
    TooManyPoints {
        /// Frames read.
        frames: usize,
        /// Curve vertices a frame.
        points: usize,
        /// The most points held.
        most: usize,
    },
    /// A frame with another number of points (or velocities) than the curves' vertices.
    #[error(
        "the topology changes: frame {frame} has {found} {what} for {vertices} curve vertices"
    )]
    TopologyChanges {
        /// `points` or `velocities`.
        what: &'static str,
        /// The shot frame.
        frame: i64,
        /// How many it has.
        found: usize,
        /// The curves' vertices.
        vertices: usize,
    },
    /// A point (or velocity) not finite or too far from the origin.
    #[error(
        "{what} {index} at frame {frame} is {value}: not finite or over the limit of \
         {MAX_COORDINATE} (firehair::body::MAX_COORDINATE)"
    )]
    OutOfBounds {
        /// `points` or `velocities`.
        what: &'static str,
        /// Which one (from 0).
        index: usize,
        /// The shot frame.
        frame: i64,
        /// Its value.
        value: Vec3,
    },
    /// Velocities at another number of frames than the points.
    #[error("velocities at {velocities} frames, points at {points}")]
    VelocityFrames {
        /// Frames of velocities.
        velocities: usize,
        /// Frames of points.
        points: usize,
    },
    /// Widths that are not one finite non-negative number a curve.
    #[error("{widths} widths for {curves} curves, or a width not a finite non-negative number")]
    Widths {
        /// Widths given.
        widths: usize,
        /// Curves held.
        curves: usize,
    },
    /// A frame asked for that was not read.
    #[error("frame {frame} is outside the frames read ({first}..={last})")]
    FrameOutside {
        /// The shot frame asked for.
        frame: i64,
        /// The first frame read.
        first: i64,
        /// The last frame read.
        last: i64,
    },
}

/// Why the [`StageProbe`](super::StageProbe) refused a stage.
#[derive(Debug, Clone, PartialEq, thiserror::Error)]
pub enum ProbeError {
    /// The check could not be started.
    #[error("cannot start the stage check: {0}")]
    Start(String),
    /// Reading the stage took longer than the check allows.
    #[error("cannot read the stage: reading it took over {0} s (a corrupt file?)")]
    TimedOut(u64),
    /// The check's own process could not be watched.
    #[error("cannot check the stage: {0}")]
    Check(String),
    /// The reader crashed (a panic, an abort, or out of its memory).
    #[error(
        "cannot read the stage: the USD reader crashed on it (a corrupt file, or one over \
         {memory_gib} GiB of memory)"
    )]
    Crashed {
        /// The memory the check allows, in GiB.
        memory_gib: u64,
    },
}

/// Why an input file of the body cannot be read (the caller names it).
#[derive(Debug, Clone, PartialEq, thiserror::Error)]
pub enum UnreadableFile {
    /// The system refused it.
    #[error("cannot read: {0}")]
    Io(String),
    /// Not a regular file (a folder, a FIFO, a device; or nothing there).
    #[error(transparent)]
    NotRegular(RegularFileError),
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn the_typed_shot_errors_keep_their_text() {
        let curves = |error| BodyError::Curves {
            curves: "hair.usda:/Groom".into(),
            error,
        };
        let cases = [
            (
                BodyError::TwoBodies,
                "shot.usd_file and shot.obj_sequence both name a body: set one",
            ),
            (
                BodyError::NoFrames {
                    body: "walk.usda:/Body".into(),
                },
                "walk.usda:/Body: no frames",
            ),
            (
                BodyError::PrimWithoutStage {
                    key: "shot.camera_prim",
                    prim: "/Cam".into(),
                },
                "shot.camera_prim = \"/Cam\" names a prim of shot.usd_file, which is not set",
            ),
            (
                BodyError::FractionalOffset { offset: 0.5 },
                "shot.frame_offset = 0.5: an OBJ sequence needs a whole number of frames",
            ),
            (
                curves(CurveFramesError::TooManyPoints {
                    frames: 3,
                    points: 10,
                    most: 20,
                }),
                "hair.usda:/Groom: 3 frames of 10 points exceed the limit of 20 cached points: \
                 shorten the frame range",
            ),
            (
                curves(CurveFramesError::OutOfBounds {
                    what: "points",
                    index: 4,
                    frame: 7,
                    value: Vec3::new(f32::INFINITY, 0.0, 1.5),
                }),
                "hair.usda:/Groom: points 4 at frame 7 is [inf, 0, 1.5]: not finite or over the \
                 limit of 100000 (firehair::body::MAX_COORDINATE)",
            ),
            (
                curves(CurveFramesError::FrameOutside {
                    frame: 9,
                    first: 0,
                    last: 5,
                }),
                "hair.usda:/Groom: frame 9 is outside the frames read (0..=5)",
            ),
        ];
        for (e, text) in cases {
            assert_eq!(e.to_string(), text);
        }
    }
}
