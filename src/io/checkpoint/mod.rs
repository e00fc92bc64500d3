//! Checkpoints: the whole simulation state after a frame, written beside
//! the cache so that `firehair simulate --resume` continues a run that was
//! killed or interrupted, with every later frame byte-identical to an
//! uninterrupted run.
//!
//! A checkpoint is `<out>/<name>.<frame:04>.checkpoint`, one compact
//! little-endian binary file:
//!
//! | bytes | what |
//! | --- | --- |
//! | 8 | magic `FHCKPT\r\n` |
//! | 4 | format version ([`FORMAT_VERSION`]) |
//! | 4 | frame |
//! | 8 | scene hash ([`crate::scene::Scene::hash`]) |
//! | 4 + n | program version (UTF-8) |
//! | 4 + n | the effective scene as JSON (to name what differs on a refused resume) |
//! | 8 + n | the hair section ([`state::encode_crowd`]) |
//! | 8 + n | the pyro section ([`state::encode_pyro`]) |
//! | 8 | checksum of every byte before it ([`Checksum`]) |
//!
//! The pyro section is the raw tiles of the topology and every field, so a
//! checkpoint is no larger than the state in memory. It is written
//! atomically ([`crate::files::atomic`]); the folder is synced before an older
//! checkpoint is removed, so a complete checkpoint always exists once the
//! first one is written.
//!
//! ```
//! use firehair::io::checkpoint::{self, Header};
//! let dir = std::env::temp_dir().join(format!("fh-ckpt-doc-{}", std::process::id()));
//! std::fs::create_dir_all(&dir).unwrap();
//! let path = dir.join(checkpoint::file_name("shot", 7));
//! let header = Header { frame: 7, scene_hash: 42, program: "1.0".into(), scene_json: "{}".into() };
//! checkpoint::write(&path, &header, b"hair", b"pyro", || Ok(())).unwrap();
//! let back = checkpoint::read(&path).unwrap();
//! assert_eq!((back.header.frame, &back.hair[..], &back.pyro[..]), (7, &b"hair"[..], &b"pyro"[..]));
//! assert_eq!(checkpoint::list(&dir, "shot"), vec![(7, path.clone())]);
//! std::fs::remove_dir_all(&dir).unwrap();
//! ```

pub mod state;

use std::io::Write;
use std::path::{Path, PathBuf};

use crate::files::atomic::{write_atomic_with, HookError, WriteError};

/// First bytes of every checkpoint.
pub const MAGIC: [u8; 8] = *b"FHCKPT\r\n";
/// Layout version; a checkpoint of another version is refused.
pub const FORMAT_VERSION: u32 = 1;

/// What a checkpoint says about itself.
#[derive(Debug, Clone, PartialEq)]
pub struct Header {
    /// The frame whose end state it holds.
    pub frame: u32,
    /// Hash of the scene that was simulated.
    pub scene_hash: u64,
    /// Version of the program that wrote it.
    pub program: String,
    /// The effective scene as JSON.
    pub scene_json: String,
}

/// A checkpoint read back: its header and the encoded sections.
#[derive(Debug, Clone)]
pub struct Checkpoint {
    /// The header.
    pub header: Header,
    /// The hair section ([`state::decode_crowd`]).
    pub hair: Vec<u8>,
    /// The pyro section ([`state::decode_pyro`]).
    pub pyro: Vec<u8>,
}

/// Why a checkpoint could not be read.
#[derive(Debug, thiserror::Error)]
#[error("{path}: {reason}")]
pub struct CheckpointError {
    /// The file.
    pub path: PathBuf,
    /// Why.
    pub reason: String,
}

/// A 64-bit checksum over a byte stream, 8 bytes at a time (fast enough to
/// run over hundreds of megabytes in a fraction of a second; it detects
/// truncation and corruption, it is not cryptographic).
#[derive(Debug, Clone)]
pub struct Checksum {
    h: u64,
    pending: [u8; 8],
    filled: usize,
    len: u64,
}

impl Default for Checksum {
    fn default() -> Self {
        Self {
            h: 0xcbf2_9ce4_8422_2325,
            pending: [0; 8],
            filled: 0,
            len: 0,
        }
    }
}

impl Checksum {
    #[inline]
    fn word(&mut self, w: u64) {
        self.h = (self.h ^ w)
            .wrapping_mul(0x9e37_79b9_7f4a_7c15)
            .rotate_left(29);
    }

    /// Adds bytes.
    pub fn update(&mut self, mut bytes: &[u8]) {
        self.len += bytes.len() as u64;
        if self.filled > 0 {
            let take = (8 - self.filled).min(bytes.len());
            self.pending[self.filled..self.filled + take].copy_from_slice(&bytes[..take]);
            self.filled += take;
            bytes = &bytes[take..];
            if self.filled < 8 {
                return;
            }
            self.word(u64::from_le_bytes(self.pending));
            self.filled = 0;
        }
        let mut words = bytes.chunks_exact(8);
        for w in &mut words {
            self.word(u64::from_le_bytes(w.try_into().unwrap_or([0; 8])));
        }
        let rest = words.remainder();
        self.pending[..rest.len()].copy_from_slice(rest);
        self.filled = rest.len();
    }

    /// The checksum of everything added.
    pub fn finish(&self) -> u64 {
        let mut c = self.clone();
        if c.filled > 0 {
            let mut last = [0u8; 8];
            last[..c.filled].copy_from_slice(&c.pending[..c.filled]);
            c.word(u64::from_le_bytes(last));
        }
        c.word(c.len);
        c.h ^ (c.h >> 31)
    }
}

/// File name of the checkpoint of `frame` of the shot `name`.
pub fn file_name(name: &str, frame: u32) -> String {
    format!("{name}.{frame:04}.checkpoint")
}

fn header_bytes(header: &Header) -> Vec<u8> {
    let mut b = Vec::with_capacity(64 + header.program.len() + header.scene_json.len());
    b.extend_from_slice(&MAGIC);
    b.extend_from_slice(&FORMAT_VERSION.to_le_bytes());
    b.extend_from_slice(&header.frame.to_le_bytes());
    b.extend_from_slice(&header.scene_hash.to_le_bytes());
    for s in [&header.program, &header.scene_json] {
        b.extend_from_slice(&(s.len() as u32).to_le_bytes());
        b.extend_from_slice(s.as_bytes());
    }
    b
}

/// Writes a checkpoint atomically (`before_rename` runs once the complete
/// temporary file is synced); returns its size in bytes.
pub fn write(
    path: &Path,
    header: &Header,
    hair: &[u8],
    pyro: &[u8],
    before_rename: impl FnOnce() -> Result<(), HookError>,
) -> Result<u64, WriteError> {
    let head = header_bytes(header);
    let hair_len = (hair.len() as u64).to_le_bytes();
    let pyro_len = (pyro.len() as u64).to_le_bytes();
    let parts: [&[u8]; 5] = [&head, &hair_len, hair, &pyro_len, pyro];
    let mut sum = Checksum::default();
    for p in parts {
        sum.update(p);
    }
    let check = sum.finish().to_le_bytes();
    write_atomic_with(
        path,
        |tmp| {
            let mut f = std::io::BufWriter::with_capacity(1 << 20, std::fs::File::create(tmp)?);
            for p in parts.iter().chain([&&check[..]]) {
                f.write_all(p)?;
            }
            f.into_inner().map_err(|e| e.into_error())?.sync_all()
        },
        before_rename,
    )?;
    Ok(parts.iter().map(|p| p.len() as u64).sum::<u64>() + 8)
}

/// Why a checkpoint's layout is refused (after its magic and checksum).
#[derive(Debug, Clone, PartialEq, Eq, thiserror::Error)]
pub enum FormatError {
    /// The file ends before a field does.
    #[error("the file is truncated")]
    Truncated,
    /// A text field that is not UTF-8.
    #[error("a text field is not UTF-8")]
    NotUtf8,
    /// A section longer than memory can address.
    #[error("a section is too large")]
    TooLarge,
    /// Another format version.
    #[error("checkpoint format {0}, this build reads format {FORMAT_VERSION}")]
    Version(u32),
}

/// Reads a little-endian value off the front of a byte slice.
struct Cursor<'a> {
    bytes: &'a [u8],
}

impl<'a> Cursor<'a> {
    fn take(&mut self, n: usize) -> Result<&'a [u8], FormatError> {
        if self.bytes.len() < n {
            return Err(FormatError::Truncated);
        }
        let (a, b) = self.bytes.split_at(n);
        self.bytes = b;
        Ok(a)
    }
    fn u32(&mut self) -> Result<u32, FormatError> {
        Ok(u32::from_le_bytes(
            self.take(4)?.try_into().unwrap_or([0; 4]),
        ))
    }
    fn u64(&mut self) -> Result<u64, FormatError> {
        Ok(u64::from_le_bytes(
            self.take(8)?.try_into().unwrap_or([0; 8]),
        ))
    }
    fn string(&mut self) -> Result<String, FormatError> {
        let n = self.u32()? as usize;
        String::from_utf8(self.take(n)?.to_vec()).map_err(|_| FormatError::NotUtf8)
    }
    fn section(&mut self) -> Result<&'a [u8], FormatError> {
        let n = self.u64()?;
        self.take(usize::try_from(n).map_err(|_| FormatError::TooLarge)?)
    }
}

/// Reads and verifies a checkpoint (magic, format version, checksum).
pub fn read(path: &Path) -> Result<Checkpoint, CheckpointError> {
    let fail = |reason: String| CheckpointError {
        path: path.to_path_buf(),
        reason,
    };
    // Never blocking: a FIFO under a checkpoint's name is refused, not opened.
    let bytes = crate::files::regular::read(path).map_err(|e| fail(e.to_string()))?;
    if bytes.len() < MAGIC.len() + 8 || bytes[..MAGIC.len()] != MAGIC {
        return Err(fail("not a firehair checkpoint".into()));
    }
    let (body, check) = bytes.split_at(bytes.len() - 8);
    let mut sum = Checksum::default();
    sum.update(body);
    if sum.finish().to_le_bytes() != check {
        return Err(fail(
            "the checksum does not match (incomplete or damaged file)".into(),
        ));
    }
    let mut c = Cursor {
        bytes: &body[MAGIC.len()..],
    };
    let parse = |c: &mut Cursor| -> Result<Checkpoint, FormatError> {
        let version = c.u32()?;
        if version != FORMAT_VERSION {
            return Err(FormatError::Version(version));
        }
        let frame = c.u32()?;
        let scene_hash = c.u64()?;
        let program = c.string()?;
        let scene_json = c.string()?;
        let hair = c.section()?.to_vec();
        let pyro = c.section()?.to_vec();
        Ok(Checkpoint {
            header: Header {
                frame,
                scene_hash,
                program,
                scene_json,
            },
            hair,
            pyro,
        })
    };
    parse(&mut c).map_err(|e| fail(e.to_string()))
}

/// The checkpoints of the shot `name` in `dir`, oldest frame first.
pub fn list(dir: &Path, name: &str) -> Vec<(u32, PathBuf)> {
    let Ok(entries) = std::fs::read_dir(dir) else {
        return Vec::new();
    };
    let prefix = format!("{name}.");
    let mut out: Vec<(u32, PathBuf)> = entries
        .flatten()
        .filter_map(|e| {
            let file = e.file_name().to_string_lossy().into_owned();
            let digits = file.strip_prefix(&prefix)?.strip_suffix(".checkpoint")?;
            if digits.len() < 4 || !digits.bytes().all(|b| b.is_ascii_digit()) {
                return None;
            }
            Some((digits.parse().ok()?, e.path()))
        })
        .collect();
    out.sort();
    out
}

/// Removes every checkpoint of `name` in `dir` but the one of `keep`.
pub fn remove_others(dir: &Path, name: &str, keep: Option<u32>) {
    for (frame, path) in list(dir, name) {
        if Some(frame) != keep {
            let _ = std::fs::remove_file(path);
        }
    }
}

/// Syncs a folder, so that the renames done in it are durable.
pub fn sync_dir(dir: &Path) -> Result<(), SyncError> {
    std::fs::File::open(dir)
        .and_then(|d| d.sync_all())
        .map_err(|e| SyncError {
            dir: dir.to_path_buf(),
            reason: e.to_string(),
        })
}

/// A folder that cannot be synced.
#[derive(Debug, Clone, PartialEq, Eq, thiserror::Error)]
#[error("cannot sync {}: {reason}", .dir.display())]
pub struct SyncError {
    /// The folder.
    pub dir: PathBuf,
    /// The system's reason.
    pub reason: String,
}

/// The keys (`section.key`) whose values differ between two scenes given as
/// JSON, each as `key (A in the checkpoint, B now)`.
pub fn scene_differences(checkpoint_json: &str, now_json: &str) -> Vec<String> {
    use serde_json::Value;
    fn flatten(prefix: &str, v: &Value, out: &mut std::collections::BTreeMap<String, String>) {
        match v {
            Value::Object(m) => {
                for (k, v) in m {
                    let key = if prefix.is_empty() {
                        k.clone()
                    } else {
                        format!("{prefix}.{k}")
                    };
                    flatten(&key, v, out);
                }
            }
            other => {
                out.insert(prefix.to_string(), other.to_string());
            }
        }
    }
    let parse = |s: &str| {
        let mut m = std::collections::BTreeMap::new();
        if let Ok(v) = serde_json::from_str::<Value>(s) {
            flatten("", &v, &mut m);
        }
        m
    };
    let (a, b) = (parse(checkpoint_json), parse(now_json));
    let mut keys: Vec<&String> = a.keys().chain(b.keys()).collect();
    keys.sort();
    keys.dedup();
    let none = "(none)".to_string();
    keys.into_iter()
        .filter(|k| a.get(*k) != b.get(*k))
        .map(|k| {
            format!(
                "{k} ({} in the checkpoint, {} now)",
                a.get(k).unwrap_or(&none),
                b.get(k).unwrap_or(&none)
            )
        })
        .collect()
}

#[cfg(test)]
mod tests {
    use super::*;

    fn scratch(tag: &str) -> PathBuf {
        let d = std::env::temp_dir().join(format!("fh-ckpt-{tag}-{}", std::process::id()));
        let _ = std::fs::remove_dir_all(&d);
        std::fs::create_dir_all(&d).unwrap();
        d
    }

    fn header() -> Header {
        Header {
            frame: 3,
            scene_hash: 0xabcd,
            program: "0.1.0".into(),
            scene_json: r#"{"pyro":{"voxel_size":0.03}}"#.into(),
        }
    }

    #[test]
    fn checksum_is_the_same_in_any_chunking_and_sees_one_bit() {
        let data: Vec<u8> = (0..1000u32).map(|i| (i * 7 % 251) as u8).collect();
        let mut whole = Checksum::default();
        whole.update(&data);
        let mut parts = Checksum::default();
        for c in data.chunks(13) {
            parts.update(c);
        }
        assert_eq!(whole.finish(), parts.finish());
        let mut flipped = data.clone();
        flipped[500] ^= 4;
        let mut other = Checksum::default();
        other.update(&flipped);
        assert_ne!(whole.finish(), other.finish());
        // A trailing zero byte changes it too (the length is mixed in).
        let mut longer = Checksum::default();
        longer.update(&data);
        longer.update(&[0]);
        assert_ne!(whole.finish(), longer.finish());
    }

    #[test]
    fn a_damaged_or_truncated_checkpoint_is_refused() {
        let dir = scratch("damage");
        let path = dir.join(file_name("s", 3));
        let size = write(&path, &header(), &[1, 2, 3], &[9; 100], || Ok(())).unwrap();
        assert_eq!(size, std::fs::metadata(&path).unwrap().len());
        let good = std::fs::read(&path).unwrap();
        let back = read(&path).unwrap();
        assert_eq!(back.header, header());
        assert_eq!((back.hair, back.pyro), (vec![1, 2, 3], vec![9; 100]));

        let mut bad = good.clone();
        bad[good.len() / 2] ^= 1;
        std::fs::write(&path, &bad).unwrap();
        let err = read(&path).unwrap_err().to_string();
        assert!(err.contains("checksum"), "{err}");

        std::fs::write(&path, &good[..good.len() - 20]).unwrap();
        assert!(read(&path).is_err());
        std::fs::write(&path, b"hello").unwrap();
        assert!(read(&path)
            .unwrap_err()
            .to_string()
            .contains("not a firehair"));
        std::fs::remove_dir_all(&dir).unwrap();
    }

    #[test]
    fn listing_finds_frames_in_order_and_ignores_other_files() {
        let dir = scratch("list");
        for f in [
            "s.0012.checkpoint",
            "s.0003.checkpoint",
            "s.0004.vdb",
            "t.0001.checkpoint",
        ] {
            std::fs::write(dir.join(f), b"x").unwrap();
        }
        std::fs::write(dir.join(".s.0013.checkpoint.77.tmp"), b"x").unwrap();
        let frames: Vec<u32> = list(&dir, "s").into_iter().map(|(f, _)| f).collect();
        assert_eq!(frames, vec![3, 12]);
        remove_others(&dir, "s", Some(12));
        let frames: Vec<u32> = list(&dir, "s").into_iter().map(|(f, _)| f).collect();
        assert_eq!(frames, vec![12]);
        assert!(dir.join("t.0001.checkpoint").exists());
        std::fs::remove_dir_all(&dir).unwrap();
    }

    #[test]
    fn differences_name_each_key() {
        let a = r#"{"pyro":{"voxel_size":0.03,"cfl":1.0},"output":{"name":"x"}}"#;
        let b = r#"{"pyro":{"voxel_size":0.05,"cfl":1.0},"output":{"name":"x"}}"#;
        assert_eq!(
            scene_differences(a, b),
            vec!["pyro.voxel_size (0.03 in the checkpoint, 0.05 now)".to_string()]
        );
        assert!(scene_differences(a, a).is_empty());
    }
}
