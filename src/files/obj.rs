//! Wavefront OBJ: reading artist curves and head meshes, writing strands.
//!
//! Reading keeps `v`, `l` (polylines; consecutive `l` elements that share an
//! end vertex are joined into one chain, so two-vertex segments read back as
//! one strand), `f` (polygons, fan-triangulated) and `g`/`o` group names.
//! Writing emits every strand as two-vertex `l` segments, because Blender
//! 3.4's OBJ importer keeps only the first two vertices of a longer `l`.
//!
//! ```
//! use firehair::files::obj::ObjData;
//! let obj = ObjData::parse("v 0 0 0\nv 0 1 0\nv 0 2 0\nl 1 2\nl 2 3\n").unwrap();
//! assert_eq!(obj.polylines(), vec![vec![0, 1, 2]]);
//! let text = firehair::files::obj::strands_to_obj(&[obj.vertices.clone()]);
//! assert_eq!(text.lines().filter(|l| l.starts_with("l ")).count(), 2);
//! ```

use std::fmt::Write as _;
use std::path::Path;

use glam::Vec3;

use crate::files::atomic::{write_bytes, WriteError};
use crate::files::regular::RegularFileError;

/// Largest OBJ file read (curves and head meshes), bytes.
pub const MAX_OBJ_BYTES: u64 = 64 << 20;

/// Most vertices (and, separately, elements) an OBJ file may hold.
pub const MAX_OBJ_ITEMS: usize = 4 << 20;

/// Reads a UTF-8 text file of at most `limit` bytes. A longer file (or one
/// that grows while read) is refused after reading `limit + 1` bytes, so
/// memory stays bounded; the message names the limit (not the
/// path: callers add it). A directory, FIFO or device is refused by what
/// it is ([`super::regular::open`]), without blocking.
pub fn read_text(path: &Path, limit: u64) -> Result<String, TextError> {
    use std::io::Read as _;
    let file = super::regular::open(path)?;
    let mut bytes = Vec::new();
    file.take(limit + 1)
        .read_to_end(&mut bytes)
        .map_err(|e| TextError::Io(e.to_string()))?;
    if bytes.len() as u64 > limit {
        return Err(TextError::TooLarge { mib: limit >> 20 });
    }
    String::from_utf8(bytes).map_err(|_| TextError::NotUtf8)
}

/// Why a text file cannot be read (the messages do not name the path:
/// callers add it).
#[derive(Debug, Clone, PartialEq, Eq, thiserror::Error)]
pub enum TextError {
    /// Not a regular file, or it cannot be opened.
    #[error(transparent)]
    Open(#[from] RegularFileError),
    /// Reading it failed.
    #[error("{0}")]
    Io(String),
    /// Over the limit.
    #[error("the file is larger than {mib} MiB, the most allowed")]
    TooLarge {
        /// The limit, in MiB.
        mib: u64,
    },
    /// Not UTF-8.
    #[error("the file is not UTF-8 text")]
    NotUtf8,
}

/// An OBJ parse error: where (1-based line and column, in characters) and
/// what is wrong. [`ObjData::load`] puts the file in front: `m.obj:12:5: …`.
#[derive(Debug, Clone, PartialEq, Eq, thiserror::Error)]
#[error("line {line}, column {column}: {message}")]
pub struct ObjError {
    /// 1-based line.
    pub line: usize,
    /// 1-based column, in characters.
    pub column: usize,
    /// What is wrong.
    pub message: String,
}

/// Why an OBJ file cannot be loaded.
#[derive(Debug, Clone, PartialEq, Eq, thiserror::Error)]
pub enum ObjFileError {
    /// The file cannot be read.
    #[error("cannot read {}: {reason}", .path.display())]
    Read {
        /// The file.
        path: std::path::PathBuf,
        /// Why.
        reason: TextError,
    },
    /// Its text is not valid OBJ: `file:line:column: what`.
    #[error("{}:{}:{}: {}", .path.display(), .error.line, .error.column, .error.message)]
    Parse {
        /// The file.
        path: std::path::PathBuf,
        /// Where and what.
        error: ObjError,
    },
}

/// The 1-based column (in characters) of `word`, a slice of `line`.
fn column_of(line: &str, word: &str) -> usize {
    let at = (word.as_ptr() as usize).saturating_sub(line.as_ptr() as usize);
    line.get(..at).map_or(0, |s| s.chars().count()) + 1
}

/// The parts of an OBJ file the hair stage uses.
#[derive(Debug, Clone, Default, PartialEq)]
pub struct ObjData {
    /// Vertex positions.
    pub vertices: Vec<Vec3>,
    /// Each `l` element's vertex indices (0-based).
    pub lines: Vec<Vec<usize>>,
    /// Triangles (0-based vertex indices).
    pub triangles: Vec<[usize; 3]>,
    /// Group name → vertices used by its faces and lines (sorted, unique).
    pub groups: Vec<(String, Vec<usize>)>,
    /// Per triangle, the group (index into `groups`) of the face it came
    /// from, `None` before the first `g`/`o`.
    pub triangle_groups: Vec<Option<usize>>,
}

impl ObjData {
    /// Reads an OBJ file.
    pub fn load(path: &Path) -> Result<ObjData, ObjFileError> {
        let text = read_text(path, MAX_OBJ_BYTES).map_err(|reason| ObjFileError::Read {
            path: path.to_path_buf(),
            reason,
        })?;
        ObjData::parse(&text).map_err(|error| ObjFileError::Parse {
            path: path.to_path_buf(),
            error,
        })
    }

    /// Parses OBJ text; errors name the line and column.
    pub fn parse(text: &str) -> Result<ObjData, ObjError> {
        let mut obj = ObjData::default();
        let mut current: Option<usize> = None;
        let mut group_index = std::collections::HashMap::new();
        for (n, raw) in text.lines().enumerate() {
            let line = raw.split('#').next().unwrap_or("").trim();
            let mut it = line.split_whitespace();
            let Some(tag) = it.next() else { continue };
            let err_at = |word: &str, m: &str| ObjError {
                line: n + 1,
                column: column_of(raw, word),
                message: m.to_string(),
            };
            let err = |m: &str| err_at(tag, m);
            match tag {
                "v" => {
                    let c: Vec<f32> = it
                        .take(3)
                        .map(|s| match s.parse::<f32>() {
                            Ok(x) if x.is_finite() => Ok(x),
                            Ok(_) => Err(err_at(s, "a vertex coordinate is not a finite number")),
                            Err(_) => Err(err_at(s, "bad vertex number")),
                        })
                        .collect::<Result<_, _>>()?;
                    if c.len() < 3 {
                        return Err(err("a vertex needs x y z"));
                    }
                    if obj.vertices.len() >= MAX_OBJ_ITEMS {
                        return Err(err(&format!("more than {MAX_OBJ_ITEMS} vertices")));
                    }
                    obj.vertices.push(Vec3::new(c[0], c[1], c[2]));
                }
                "l" | "f" => {
                    let count = obj.vertices.len() as i64;
                    let idx: Vec<usize> = it
                        .map(|s| {
                            let first = s.split('/').next().unwrap_or("");
                            let i: i64 = first.parse().map_err(|_| err_at(s, "bad index"))?;
                            let i = if i < 0 { count + i } else { i - 1 };
                            if i < 0 || i >= count {
                                return Err(err_at(s, "index out of range"));
                            }
                            Ok(i as usize)
                        })
                        .collect::<Result<_, _>>()?;
                    if obj.lines.len() + obj.triangles.len() + idx.len() > MAX_OBJ_ITEMS {
                        return Err(err(&format!("more than {MAX_OBJ_ITEMS} elements")));
                    }
                    if let Some(g) = current {
                        obj.groups[g].1.extend(idx.iter().copied());
                    }
                    if tag == "l" {
                        if idx.len() >= 2 {
                            obj.lines.push(idx);
                        }
                    } else {
                        for k in 1..idx.len().saturating_sub(1) {
                            obj.triangles.push([idx[0], idx[k], idx[k + 1]]);
                            obj.triangle_groups.push(current);
                        }
                    }
                }
                "g" | "o" => {
                    let name = it.collect::<Vec<_>>().join(" ");
                    let next = obj.groups.len();
                    let i = *group_index.entry(name.clone()).or_insert(next);
                    if i == next {
                        obj.groups.push((name, Vec::new()));
                    }
                    current = Some(i);
                }
                _ => {}
            }
        }
        for g in &mut obj.groups {
            g.1.sort_unstable();
            g.1.dedup();
        }
        Ok(obj)
    }

    /// Chains of `l` elements: an element continues the previous chain when
    /// it starts where that chain ends.
    pub fn polylines(&self) -> Vec<Vec<usize>> {
        let mut out: Vec<Vec<usize>> = Vec::new();
        for l in &self.lines {
            match out.last_mut() {
                Some(chain) if chain.last() == l.first() => chain.extend(&l[1..]),
                _ => out.push(l.clone()),
            }
        }
        out
    }

    /// The vertices of a named group.
    pub fn group(&self, name: &str) -> Option<&[usize]> {
        self.groups
            .iter()
            .find(|g| g.0 == name)
            .map(|g| g.1.as_slice())
    }
}

/// Strands as OBJ text: all vertices, then two-vertex `l` segments.
pub fn strands_to_obj(strands: &[Vec<Vec3>]) -> String {
    let mut s = String::from("# firehair strands: two-vertex l segments, root first\n");
    for st in strands {
        for p in st {
            let _ = writeln!(s, "v {} {} {}", p.x, p.y, p.z);
        }
    }
    let mut base = 1;
    for (k, st) in strands.iter().enumerate() {
        let _ = writeln!(s, "o strand{k}");
        for i in 0..st.len().saturating_sub(1) {
            let _ = writeln!(s, "l {} {}", base + i, base + i + 1);
        }
        base += st.len();
    }
    s
}

/// Writes strands as OBJ, atomically.
pub fn write_strands(path: &Path, strands: &[Vec<Vec3>]) -> Result<(), WriteError> {
    let text = strands_to_obj(strands);
    write_bytes(path, &text)
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn groups_faces_and_errors() {
        let text = "o head\nv 0 0 0\nv 1 0 0\nv 0 1 0\nv 1 1 0\nf 1 2 4 3\ng roots\nl 1 2\n";
        let o = ObjData::parse(text).unwrap();
        assert_eq!(o.triangles, vec![[0, 1, 3], [0, 3, 2]]);
        assert_eq!(o.group("roots"), Some(&[0usize, 1][..]));
        assert_eq!(o.group("head").map(|g| g.len()), Some(4));
        let e = ObjData::parse("v 0 0 0\nl 1 5\n").unwrap_err();
        assert_eq!((e.line, e.column), (2, 5), "{e}");
        assert_eq!(e.to_string(), "line 2, column 5: index out of range");
        let e = ObjData::parse("v 0 0 0\n  v 1 x 0\n").unwrap_err();
        assert_eq!((e.line, e.column), (2, 7), "{e}");
        let e = ObjData::parse("v 0 0\n").unwrap_err();
        assert_eq!(
            (e.line, e.column, &e.message[..]),
            (1, 1, "a vertex needs x y z")
        );
    }

    #[test]
    fn load_puts_the_file_before_the_line_and_column() {
        let dir = std::env::temp_dir().join(format!("fh-obj-load-{}", std::process::id()));
        std::fs::create_dir_all(&dir).unwrap();
        let path = dir.join("m.obj");
        std::fs::write(&path, "v 0 0 0\nf 1 1 9\n").unwrap();
        let e = ObjData::load(&path).unwrap_err().to_string();
        assert_eq!(e, format!("{}:2:7: index out of range", path.display()));
        let e = ObjData::load(&dir.join("none.obj"))
            .unwrap_err()
            .to_string();
        assert!(
            e.starts_with("cannot read ") && e.ends_with("none.obj: no such file"),
            "{e}"
        );
        let _ = std::fs::remove_dir_all(&dir);
    }

    #[test]
    fn written_strands_read_back() {
        let s = vec![vec![Vec3::ZERO, Vec3::X, Vec3::Y], vec![Vec3::Z, Vec3::ONE]];
        let o = ObjData::parse(&strands_to_obj(&s)).unwrap();
        let lines = o.polylines();
        assert_eq!(lines, vec![vec![0, 1, 2], vec![3, 4]]);
        assert_eq!(o.vertices[4], Vec3::ONE);
    }
}
