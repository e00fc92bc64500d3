//! How reading the studio's body fails ([`BodyError`]), with the refusals
//! of the stage probe ([`ProbeError`]) and of an input file that is not a
//! regular one ([`UnreadableFile`]). Every body file returns them, so they
//! live apart from them.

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
    /// The scene's `[shot]` keys do not fit together.
    #[error("{0}")]
    Setup(String),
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
