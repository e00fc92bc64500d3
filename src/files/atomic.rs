//! Atomic file writes: data goes to a temporary file in the destination's
//! folder, is flushed to disk, and is renamed over the final name only when
//! complete; the folder is then synced so the rename itself is durable. A
//! crash, a full disk or an error mid-write never leaves a partial file
//! under the final name, and any failure removes the temporary file.
//!
//! For tests, `FIREHAIR_TEST_FAIL_WRITE=<text>` makes the write of every
//! file whose final path contains `<text>` fail as a full disk does: the
//! temporary file is cut to half its length and the error is the OS's
//! "No space left on device (os error 28)".
//!
//! ```
//! use firehair::files::atomic::write_atomic;
//! let dir = std::env::temp_dir().join(format!("fh-atomic-doc-{}", std::process::id()));
//! std::fs::create_dir_all(&dir).unwrap();
//! let path = dir.join("a.txt");
//! write_atomic(&path, |tmp| std::fs::write(tmp, b"hello")).unwrap();
//! assert_eq!(std::fs::read(&path).unwrap(), b"hello");
//! std::fs::remove_dir_all(&dir).unwrap();
//! ```

use std::fmt;
use std::path::{Path, PathBuf};

/// A failed write: which file and why.
#[derive(Debug, Clone, PartialEq, thiserror::Error)]
#[error("cannot write {}: {reason}", .path.display())]
pub struct WriteError {
    /// The final path that was not written.
    pub path: PathBuf,
    /// Why.
    pub reason: String,
}

/// What a hook between the write and the rename may fail with (tests
/// simulate a crash there; the cache writer sets the file's UUID).
pub type HookError = Box<dyn std::error::Error + Send + Sync>;

/// The temporary name used while `path` is being written: hidden, in the
/// same folder (so the rename cannot cross file systems), unique per process.
pub fn temp_path(path: &Path) -> PathBuf {
    let name = path
        .file_name()
        .map(|n| n.to_string_lossy().into_owned())
        .unwrap_or_default();
    path.with_file_name(format!(".{name}.{}.tmp", std::process::id()))
}

/// Writes `path` atomically: `write` fills the temporary file it is given;
/// on success the file is synced and renamed to `path`, on failure removed.
pub fn write_atomic<E: fmt::Display>(
    path: &Path,
    write: impl FnOnce(&Path) -> Result<(), E>,
) -> Result<(), WriteError> {
    write_atomic_with(path, write, || Ok(()))
}

/// Writes `bytes` to `path` atomically: [`write_atomic`] with the whole
/// content in hand (text files, JSON, small binaries).
pub fn write_bytes(path: &Path, bytes: impl AsRef<[u8]>) -> Result<(), WriteError> {
    write_atomic(path, |tmp| std::fs::write(tmp, bytes.as_ref()))
}

/// As [`write_atomic`], with a hook run between the write and the rename
/// (tests use it to simulate a crash at the worst moment).
pub fn write_atomic_with<E: fmt::Display>(
    path: &Path,
    write: impl FnOnce(&Path) -> Result<(), E>,
    before_rename: impl FnOnce() -> Result<(), HookError>,
) -> Result<(), WriteError> {
    let fail = |reason: String| WriteError {
        path: path.to_path_buf(),
        reason,
    };
    if let Some(dir) = path.parent().filter(|d| !d.as_os_str().is_empty()) {
        if !dir.is_dir() {
            return Err(fail(format!("folder {} does not exist", dir.display())));
        }
    }
    let tmp = temp_path(path);
    let result = write(&tmp)
        .map_err(|e| e.to_string())
        .and_then(|()| injected_failure(path, &tmp).map_err(|e| e.to_string()))
        .and_then(|()| {
            std::fs::File::open(&tmp)
                .and_then(|f| f.sync_all())
                .map_err(|e| format!("cannot flush the temporary file: {e}"))
        })
        .and_then(|()| before_rename().map_err(|e| e.to_string()))
        .and_then(|()| std::fs::rename(&tmp, path).map_err(|e| format!("cannot rename: {e}")));
    if let Err(reason) = result {
        let _ = std::fs::remove_file(&tmp);
        return Err(fail(reason));
    }
    // The rename is durable once the folder is synced. The file is complete
    // under its name either way, so a folder that cannot be synced (some
    // file systems refuse) is not an error.
    let dir = path.parent().filter(|d| !d.as_os_str().is_empty());
    if let Ok(d) = std::fs::File::open(dir.unwrap_or(Path::new("."))) {
        let _ = d.sync_all();
    }
    Ok(())
}

/// The test hook of the module docs: a full disk for paths containing
/// `FIREHAIR_TEST_FAIL_WRITE`.
fn injected_failure(path: &Path, tmp: &Path) -> std::io::Result<()> {
    let Some(pattern) = std::env::var_os("FIREHAIR_TEST_FAIL_WRITE") else {
        return Ok(());
    };
    let pattern = pattern.to_string_lossy();
    if pattern.is_empty() || !path.to_string_lossy().contains(pattern.as_ref()) {
        return Ok(());
    }
    let len = std::fs::metadata(tmp).map_or(0, |m| m.len());
    let _ = std::fs::OpenOptions::new()
        .write(true)
        .open(tmp)
        .and_then(|f| f.set_len(len / 2));
    Err(std::io::Error::from_raw_os_error(28))
}

#[cfg(test)]
mod tests {
    use super::*;

    fn scratch(name: &str) -> PathBuf {
        let d = std::env::temp_dir().join(format!("fh-atomic-{name}-{}", std::process::id()));
        std::fs::create_dir_all(&d).unwrap();
        d
    }

    #[test]
    fn failure_before_rename_leaves_nothing_under_either_name() {
        let dir = scratch("crash");
        let path = dir.join("f.vdb");
        let err = write_atomic_with(
            &path,
            |tmp| std::fs::write(tmp, b"partial"),
            || Err("simulated crash".into()),
        )
        .unwrap_err();
        assert!(err.to_string().contains("f.vdb") && err.to_string().contains("simulated crash"));
        assert!(!path.exists());
        assert!(!temp_path(&path).exists());
        std::fs::remove_dir_all(&dir).unwrap();
    }

    #[test]
    fn an_old_file_survives_a_failed_rewrite() {
        let dir = scratch("keep");
        let path = dir.join("f.txt");
        std::fs::write(&path, b"old").unwrap();
        assert!(write_atomic(&path, |_| Err::<(), _>("disk full")).is_err());
        assert_eq!(std::fs::read(&path).unwrap(), b"old");
        std::fs::remove_dir_all(&dir).unwrap();
    }

    #[test]
    fn missing_folder_is_named() {
        let err = write_atomic(Path::new("/nonexistent-fh/x.vdb"), |_| {
            Ok::<(), std::io::Error>(())
        })
        .unwrap_err();
        assert!(err.to_string().contains("does not exist"), "{err}");
    }
}
