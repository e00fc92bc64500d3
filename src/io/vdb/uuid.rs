//! A deterministic file UUID. OpenVDB stamps every file's header with a
//! random 36-character UUID (bytes 21..57: after the 8-byte magic, the
//! file format version, the library's major and minor version and the
//! grid-offsets flag), so two runs of the same scene would differ there
//! alone. The pipeline replaces it, before the file takes its final name,
//! with one derived from the scene hash and the frame: identical runs, and
//! a resumed run and an uninterrupted one, give byte-identical files, and
//! different shots or frames still get different UUIDs.
//!
//! ```
//! use firehair::io::vdb::frame_uuid;
//! let u = frame_uuid(0x1234, 7);
//! assert_eq!(u.len(), 36);
//! assert_eq!(u, frame_uuid(0x1234, 7));
//! assert_ne!(u, frame_uuid(0x1234, 8));
//! assert_eq!(&u[14..15], "4"); // version 4 layout
//! ```

use std::io::{Read, Seek, SeekFrom, Write};
use std::path::{Path, PathBuf};

/// Where the UUID sits in an OpenVDB file header.
pub const UUID_OFFSET: u64 = 21;
/// Its length (text form).
pub const UUID_LEN: usize = 36;

fn mix(mut x: u64) -> u64 {
    // splitmix64's finaliser.
    x = (x ^ (x >> 30)).wrapping_mul(0xbf58_476d_1ce4_e5b9);
    x = (x ^ (x >> 27)).wrapping_mul(0x94d0_49bb_1331_11eb);
    x ^ (x >> 31)
}

/// The UUID of frame `frame` of the shot with scene hash `seed`, in
/// OpenVDB's text form (version-4 layout, hex digits).
pub fn frame_uuid(seed: u64, frame: u32) -> String {
    let a = mix(seed ^ mix(frame as u64 + 1));
    let b = mix(a ^ 0x5bd1_e995_7f4a_7c15);
    let mut bytes = [0u8; 16];
    bytes[..8].copy_from_slice(&a.to_be_bytes());
    bytes[8..].copy_from_slice(&b.to_be_bytes());
    bytes[6] = (bytes[6] & 0x0f) | 0x40;
    bytes[8] = (bytes[8] & 0x3f) | 0x80;
    let hex: String = bytes.iter().map(|b| format!("{b:02x}")).collect();
    format!(
        "{}-{}-{}-{}-{}",
        &hex[..8],
        &hex[8..12],
        &hex[12..16],
        &hex[16..20],
        &hex[20..]
    )
}

fn looks_like_uuid(b: &[u8]) -> bool {
    b.len() == UUID_LEN
        && b.iter().enumerate().all(|(i, &c)| match i {
            8 | 13 | 18 | 23 => c == b'-',
            _ => c.is_ascii_hexdigit(),
        })
}

/// Replaces the UUID in the header of the OpenVDB file at `path` with
/// `uuid` (36 characters) and syncs the file. Refuses a file whose header
/// has no UUID where OpenVDB puts it.
pub fn set_file_uuid(path: &Path, uuid: &str) -> Result<(), UuidError> {
    if !looks_like_uuid(uuid.as_bytes()) {
        return Err(UuidError::NotAUuid(uuid.to_string()));
    }
    let path_buf = || path.to_path_buf();
    let mut f = std::fs::OpenOptions::new()
        .read(true)
        .write(true)
        .open(path)
        .map_err(|e| UuidError::Open {
            path: path_buf(),
            reason: e.to_string(),
        })?;
    let mut head = [0u8; UUID_OFFSET as usize + UUID_LEN];
    f.read_exact(&mut head).map_err(|e| UuidError::Short {
        path: path_buf(),
        reason: e.to_string(),
    })?;
    if head[..4] != [0x20, 0x42, 0x44, 0x56] || !looks_like_uuid(&head[UUID_OFFSET as usize..]) {
        return Err(UuidError::NoUuid { path: path_buf() });
    }
    f.seek(SeekFrom::Start(UUID_OFFSET))
        .and_then(|_| f.write_all(uuid.as_bytes()))
        .and_then(|_| f.sync_data())
        .map_err(|e| UuidError::Write {
            path: path_buf(),
            reason: e.to_string(),
        })
}

/// Why a file's UUID cannot be set.
#[derive(Debug, Clone, PartialEq, Eq, thiserror::Error)]
pub enum UuidError {
    /// The new UUID is not one.
    #[error("{0:?} is not a UUID")]
    NotAUuid(String),
    /// The file cannot be opened.
    #[error("cannot open {} to set its UUID: {reason}", .path.display())]
    Open {
        /// The file.
        path: PathBuf,
        /// The system's reason.
        reason: String,
    },
    /// The file is shorter than a header.
    #[error("{}: header too short: {reason}", .path.display())]
    Short {
        /// The file.
        path: PathBuf,
        /// The system's reason.
        reason: String,
    },
    /// No UUID where OpenVDB writes it.
    #[error("{}: no OpenVDB file UUID at byte {UUID_OFFSET}", .path.display())]
    NoUuid {
        /// The file.
        path: PathBuf,
    },
    /// Writing or syncing failed.
    #[error("cannot set the UUID of {}: {reason}", .path.display())]
    Write {
        /// The file.
        path: PathBuf,
        /// The system's reason.
        reason: String,
    },
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn uuid_is_patched_in_place_and_a_non_vdb_is_refused() {
        let dir = std::env::temp_dir().join(format!("fh-uuid-{}", std::process::id()));
        std::fs::create_dir_all(&dir).unwrap();
        let path = dir.join("a.vdb");
        let mut bytes = vec![0x20, 0x42, 0x44, 0x56, 0, 0, 0, 0];
        bytes.extend_from_slice(&[0; 13]);
        bytes.extend_from_slice(b"7b54f135-0970-40d3-9936-20cbdc27df1c");
        bytes.extend_from_slice(b"rest of the file");
        std::fs::write(&path, &bytes).unwrap();
        let u = frame_uuid(99, 3);
        set_file_uuid(&path, &u).unwrap();
        let after = std::fs::read(&path).unwrap();
        assert_eq!(&after[21..57], u.as_bytes());
        assert_eq!(&after[..21], &bytes[..21]);
        assert_eq!(&after[57..], b"rest of the file");
        std::fs::write(
            &path,
            b"not a vdb file at all, but long enough to hold a whole header",
        )
        .unwrap();
        assert!(set_file_uuid(&path, &u)
            .unwrap_err()
            .to_string()
            .contains("no OpenVDB"));
        std::fs::remove_dir_all(&dir).unwrap();
    }
}
