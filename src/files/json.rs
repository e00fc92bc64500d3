//! Small JSON records kept beside a run (the wedge manifest, the farm
//! submission): read whole, written whole and atomically
//! ([`super::atomic::write_bytes`]); errors name the file.
//!
//! ```no_run
//! use firehair::files::json;
//! let p = std::path::Path::new("out/record.json");
//! json::save(p, &vec![1, 2, 3]).unwrap();
//! let back: Vec<i32> = json::load(p, "no record here").unwrap();
//! assert_eq!(back, [1, 2, 3]);
//! ```

use std::path::{Path, PathBuf};

use serde::{de::DeserializeOwned, Serialize};

/// Why a JSON record cannot be read or written.
#[derive(Debug, Clone, PartialEq, Eq, thiserror::Error)]
pub enum JsonFileError {
    /// The file cannot be read: what its absence means, and the system's reason.
    #[error("{}: {missing}: {reason}", .path.display())]
    Read {
        /// The file.
        path: PathBuf,
        /// What a missing file means (the caller's words).
        missing: String,
        /// Why.
        reason: String,
    },
    /// The file is not the JSON expected.
    #[error("{}: {reason}", .path.display())]
    Parse {
        /// The file.
        path: PathBuf,
        /// The parser's reason.
        reason: String,
    },
    /// The value cannot be put into JSON.
    #[error("{0}")]
    Format(String),
    /// The file cannot be written.
    #[error("{}: {reason}", .path.display())]
    Write {
        /// The file.
        path: PathBuf,
        /// Why.
        reason: String,
    },
}

/// Reads `path` as JSON; a file that cannot be read is
/// `"<path>: <missing>: <OS error>"`, one that does not parse `"<path>: <error>"`.
pub fn load<T: DeserializeOwned>(path: &Path, missing: &str) -> Result<T, JsonFileError> {
    let fail = |reason: String| JsonFileError::Read {
        path: path.to_path_buf(),
        missing: missing.to_string(),
        reason,
    };
    let bytes = super::regular::read(path).map_err(|e| fail(e.to_string()))?;
    let text = String::from_utf8(bytes).map_err(|_| fail("the file is not UTF-8 text".into()))?;
    serde_json::from_str(&text).map_err(|e| JsonFileError::Parse {
        path: path.to_path_buf(),
        reason: e.to_string(),
    })
}

/// Writes `value` to `path` as pretty JSON, atomically.
pub fn save<T: Serialize>(path: &Path, value: &T) -> Result<(), JsonFileError> {
    let text =
        serde_json::to_string_pretty(value).map_err(|e| JsonFileError::Format(e.to_string()))?;
    super::atomic::write_bytes(path, &text).map_err(|e| JsonFileError::Write {
        path: path.to_path_buf(),
        reason: e.reason,
    })
}
