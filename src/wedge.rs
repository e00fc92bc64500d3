//! Wedges: the same shot run once per combination of varied parameters
//! (thesis Figs 8.25–8.29 vary one parameter at a time; `--vary` may be
//! repeated for a grid). This module holds the pure part shared by
//! `firehair wedge` and `firehair farm`: parsing `--vary`, the cross product
//! of variants, each variant's folder name, validation against the scene
//! (the same checks and messages as `--set`), and the `wedge.json` manifest.
//!
//! ```
//! use firehair::wedge::{variants, Vary};
//! let a = Vary::parse("pyro.voxel_size=0.05,0.1").unwrap();
//! let b = Vary::parse("control.noise_amplitude=0,0.3").unwrap();
//! let v = variants(&[a, b]);
//! assert_eq!(v.len(), 4);
//! assert_eq!(v[1].folder(), "pyro.voxel_size-0.05__control.noise_amplitude-0.3");
//! assert_eq!(v[1].label(), "pyro.voxel_size=0.05 control.noise_amplitude=0.3");
//! ```

use std::path::{Path, PathBuf};

use serde::{Deserialize, Serialize};

use crate::files::json::JsonFileError;
use crate::scene::{Scene, SceneError};

/// Why a wedge cannot be planned, or its manifest read or written.
#[derive(Debug, Clone, PartialEq, thiserror::Error)]
pub enum WedgeError {
    /// A `--vary` that is not `section.key=V1,V2,…`.
    #[error("--vary {text}: {why}")]
    Vary {
        /// The `--vary` as given.
        text: String,
        /// What is wrong.
        why: String,
    },
    /// The cross product is larger than [`MAX_VARIANTS`].
    #[error(
        "--vary: {count} variants ({counts}), at most {MAX_VARIANTS}; vary fewer values at once"
    )]
    TooMany {
        /// The number of variants ("too many" past `usize`).
        count: String,
        /// Each `--vary`'s count, `30 × 30`.
        counts: String,
    },
    /// A variant's value the scene refuses (the message of `--set`).
    #[error(transparent)]
    Value(#[from] SceneError),
    /// A variant's folder name would be longer than [`MAX_FOLDER_NAME`].
    #[error(
        "--vary: the folder of `{label}` would be named with {bytes} bytes, more than the \
         {MAX_FOLDER_NAME} a file name may have; vary fewer keys or shorter values"
    )]
    LongFolder {
        /// The variant.
        label: String,
        /// Its folder name's length.
        bytes: usize,
    },
    /// Two variants would share a folder.
    #[error("--vary: `{first}` and `{second}` would share the folder {folder}")]
    SharedFolder {
        /// The first variant.
        first: String,
        /// The second.
        second: String,
        /// Their folder.
        folder: String,
    },
    /// A sheet frame outside the shot.
    #[error("frame {frame} is not simulated ({first}-{last})")]
    NotSimulated {
        /// The frame.
        frame: u32,
        /// The shot's first frame.
        first: u32,
        /// Its last.
        last: u32,
    },
    /// More sheet frames than [`MAX_SHEET_FRAMES`].
    #[error("{0} frames, over the limit of {MAX_SHEET_FRAMES} sheet columns")]
    SheetTooWide(u64),
    /// A sheet frame listed twice.
    #[error("frame {0} is listed twice (each frame at most once)")]
    ListedTwice(u32),
    /// `DIR/wedge.json` cannot be read or written.
    #[error(transparent)]
    Manifest(#[from] JsonFileError),
}

/// One `--vary section.key=V1,V2,…`: a key and the values it takes.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct Vary {
    /// `section.key`.
    pub key: String,
    /// The values as typed (TOML, or a bare string).
    pub values: Vec<String>,
}

impl Vary {
    /// Parses `section.key=V1,V2,…`. Commas inside `[…]`, `{…}` or quotes
    /// belong to the value, so `hair.x=[1,2],[3,4]` has two values.
    pub fn parse(text: &str) -> Result<Vary, WedgeError> {
        let bad = |why: &str| WedgeError::Vary {
            text: text.to_string(),
            why: why.to_string(),
        };
        let (key, raw) = text
            .split_once('=')
            .ok_or_else(|| bad("expected section.key=V1,V2,…"))?;
        let key = key.trim();
        if !key.contains('.') {
            return Err(bad(&format!("`{key}` is not section.key")));
        }
        let mut values = Vec::new();
        let (mut depth, mut quote, mut cur) = (0i32, None::<char>, String::new());
        for c in raw.chars() {
            match (quote, c) {
                (Some(q), c) if c == q => quote = None,
                (Some(_), _) => {}
                (None, '"' | '\'') => quote = Some(c),
                (None, '[' | '{') => depth += 1,
                (None, ']' | '}') => depth -= 1,
                (None, ',') if depth == 0 => {
                    values.push(std::mem::take(&mut cur).trim().to_string());
                    continue;
                }
                _ => {}
            }
            cur.push(c);
        }
        values.push(cur.trim().to_string());
        if values.iter().any(String::is_empty) {
            return Err(bad("a value is empty"));
        }
        Ok(Vary {
            key: key.to_string(),
            values,
        })
    }
}

/// One variant: a value for every varied key, in `--vary` order.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct Variant {
    /// `(section.key, value)` pairs.
    pub values: Vec<(String, String)>,
}

impl Variant {
    /// The `--set` assignments of this variant.
    pub fn assignments(&self) -> Vec<String> {
        self.values
            .iter()
            .map(|(k, v)| format!("{k}={v}"))
            .collect()
    }

    /// The folder name: `section.key-value` joined by `__`; characters
    /// other than letters, digits, `.`, `-` and `+` become `_`.
    pub fn folder(&self) -> String {
        let clean = |s: &str| -> String {
            s.chars()
                .map(|c| match c {
                    c if c.is_ascii_alphanumeric() => c,
                    '.' | '-' | '+' => c,
                    _ => '_',
                })
                .collect()
        };
        self.values
            .iter()
            .map(|(k, v)| format!("{}-{}", clean(k), clean(v)))
            .collect::<Vec<_>>()
            .join("__")
    }

    /// The sheet label: `section.key=value` separated by spaces.
    pub fn label(&self) -> String {
        self.assignments().join(" ")
    }
}

/// Most variants a wedge may have: each is a whole simulation, and the
/// plan holds every variant's scene.
pub const MAX_VARIANTS: usize = 1000;

/// Longest variant folder name, bytes (a file name's limit on common file systems).
pub const MAX_FOLDER_NAME: usize = 255;

/// Refuses `--vary` lists whose cross product has more than
/// [`MAX_VARIANTS`] variants, before any is made.
pub fn check_count(varies: &[Vary]) -> Result<(), WedgeError> {
    let n = varies
        .iter()
        .fold(1usize, |n, v| n.saturating_mul(v.values.len()));
    if n > MAX_VARIANTS {
        let counts: Vec<String> = varies.iter().map(|v| v.values.len().to_string()).collect();
        return Err(WedgeError::TooMany {
            count: match n {
                usize::MAX => "too many".to_string(),
                n => n.to_string(),
            },
            counts: counts.join(" × "),
        });
    }
    Ok(())
}

/// The cross product of the values, the first `--vary` varying slowest.
/// No `--vary` gives one variant with no values.
pub fn variants(varies: &[Vary]) -> Vec<Variant> {
    let mut out = vec![Variant { values: Vec::new() }];
    for vary in varies {
        out = out
            .iter()
            .flat_map(|v| {
                vary.values.iter().map(move |value| {
                    let mut next = v.clone();
                    next.values.push((vary.key.clone(), value.clone()));
                    next
                })
            })
            .collect();
    }
    out
}

/// Each variant's effective scene: `base` with its values applied, checked
/// exactly as `--set` checks (the error names the assignment, the key and the
/// allowed range). Fails on the first bad value, when a folder name would be
/// longer than a file name may be ([`MAX_FOLDER_NAME`] bytes), or when two
/// variants would share a folder.
pub fn variant_scenes(base: &Scene, variants: &[Variant]) -> Result<Vec<Scene>, WedgeError> {
    let mut folders = std::collections::HashMap::new();
    let mut scenes = Vec::new();
    for v in variants {
        let mut scene = base.clone();
        for a in v.assignments() {
            scene.apply_override(&a)?;
        }
        let folder = v.folder();
        if folder.len() > MAX_FOLDER_NAME {
            return Err(WedgeError::LongFolder {
                label: v.label(),
                bytes: folder.len(),
            });
        }
        if let Some(other) = folders.insert(folder, v.label()) {
            return Err(WedgeError::SharedFolder {
                first: other,
                second: v.label(),
                folder: v.folder(),
            });
        }
        scenes.push(scene);
    }
    Ok(scenes)
}

/// What a wedge folder holds, written to `DIR/wedge.json` before anything
/// runs: the variants, their folders, the frames and the sheet's frames.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct Manifest {
    /// The varied keys and values.
    pub vary: Vec<Vary>,
    /// Every variant, in row order.
    pub variants: Vec<Variant>,
    /// The cache name (`output.name`) in every folder.
    pub name: String,
    /// First and last frame simulated.
    pub frames: (u32, u32),
    /// The frames shown on the sheet, its columns.
    pub sheet_frames: Vec<u32>,
}

impl Manifest {
    /// The manifest's path in a wedge folder.
    pub fn path(dir: &Path) -> PathBuf {
        dir.join("wedge.json")
    }

    /// Reads `DIR/wedge.json`.
    pub fn load(dir: &Path) -> Result<Manifest, JsonFileError> {
        crate::files::json::load(&Self::path(dir), "cannot read the wedge manifest")
    }

    /// Writes `DIR/wedge.json` atomically.
    pub fn save(&self, dir: &Path) -> Result<(), JsonFileError> {
        crate::files::json::save(&Self::path(dir), self)
    }
}

/// The sheet's default columns: the first simulated frame, the middle and
/// the last (fewer when the range is shorter). The start frame is the
/// initial state at t = 0, with no fire yet, so the sheet begins one frame
/// later when there is one.
pub fn default_sheet_frames(first: u32, last: u32) -> Vec<u32> {
    let start = if last > first { first + 1 } else { first };
    let mut f = vec![start, start + (last - start) / 2, last];
    f.dedup();
    f
}

/// Most columns of a sheet (`--sheet-frames`): a sheet of 1,000 columns
/// took longer to render than the wedge it showed.
pub const MAX_SHEET_FRAMES: usize = 64;

/// The sheet's columns from inclusive frame ranges (`--sheet-frames
/// 2,12-14`), in the order given. Refused: a frame outside the shot's
/// `first..=last`, more than [`MAX_SHEET_FRAMES`] columns, a frame listed
/// twice. The message names the frame; the caller adds the flag.
pub fn sheet_frames(ranges: &[(u32, u32)], first: u32, last: u32) -> Result<Vec<u32>, WedgeError> {
    for &(a, b) in ranges {
        if let Some(frame) = [a, b].into_iter().find(|x| !(first..=last).contains(x)) {
            return Err(WedgeError::NotSimulated { frame, first, last });
        }
    }
    let count: u64 = ranges.iter().map(|&(a, b)| u64::from(b - a) + 1).sum();
    if count > MAX_SHEET_FRAMES as u64 {
        return Err(WedgeError::SheetTooWide(count));
    }
    let mut frames: Vec<u32> = Vec::with_capacity(count as usize);
    for &(a, b) in ranges {
        for f in a..=b {
            if frames.contains(&f) {
                return Err(WedgeError::ListedTwice(f));
            }
            frames.push(f);
        }
    }
    Ok(frames)
}

/// How many variants run at once on `cores` cores, and the threads each
/// gets: as many at once as there are cores (at most one per variant),
/// the cores shared evenly between them.
pub fn local_slots(variants: usize, cores: usize) -> (usize, usize) {
    let cores = cores.max(1);
    let at_once = variants.clamp(1, cores);
    (at_once, (cores / at_once).max(1))
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn vary_parsing() {
        let v = Vary::parse("hair.color=[1,2],[3, 4]").unwrap();
        assert_eq!(v.values, vec!["[1,2]", "[3, 4]"]);
        let v = Vary::parse("output.name= a , \"b,c\"").unwrap();
        assert_eq!(v.values, vec!["a", "\"b,c\""]);
        assert!(Vary::parse("pyro.voxel_size").is_err());
        assert!(Vary::parse("voxel_size=1,2").is_err());
        assert!(Vary::parse("pyro.voxel_size=1,,2").is_err());
    }

    #[test]
    fn cross_product_order_and_names() {
        let a = Vary::parse("a.x=1,2,3").unwrap();
        let b = Vary::parse("b.y=p q,r").unwrap();
        let v = variants(&[a, b]);
        let names: Vec<_> = v.iter().map(Variant::folder).collect();
        assert_eq!(
            names,
            [
                "a.x-1__b.y-p_q",
                "a.x-1__b.y-r",
                "a.x-2__b.y-p_q",
                "a.x-2__b.y-r",
                "a.x-3__b.y-p_q",
                "a.x-3__b.y-r"
            ]
        );
        assert_eq!(variants(&[]).len(), 1);
    }

    #[test]
    fn validation_uses_the_set_message() {
        let base = Scene::builtin();
        let v = variants(&[Vary::parse("pyro.voxel_size=0.05,-1").unwrap()]);
        let set_error = base
            .clone()
            .apply_override("pyro.voxel_size=-1")
            .unwrap_err()
            .to_string();
        assert_eq!(
            variant_scenes(&base, &v).unwrap_err().to_string(),
            set_error
        );
        let ok = variant_scenes(&base, &v[..1]).unwrap();
        assert_eq!(ok[0].pyro.voxel_size, 0.05);
        let clash = variants(&[Vary::parse("output.name=a b,a_b").unwrap()]);
        assert!(variant_scenes(&base, &clash)
            .unwrap_err()
            .to_string()
            .contains("share the folder"));
        let long =
            variants(&[Vary::parse(&format!("hair.curve_file={}", "a".repeat(250))).unwrap()]);
        let err = variant_scenes(&base, &long).unwrap_err().to_string();
        assert!(err.contains("266 bytes, more than the 255"), "{err}");
    }

    #[test]
    fn too_many_variants_are_refused_before_they_are_made() {
        let many: Vec<String> = (0..30).map(|i| i.to_string()).collect();
        let v = Vary::parse(&format!("a.x={}", many.join(","))).unwrap();
        assert!(check_count(&[v.clone(), v.clone()]).is_ok());
        let err = check_count(&[v.clone(), v.clone(), v])
            .unwrap_err()
            .to_string();
        assert!(err.contains("27000 variants (30 × 30 × 30)"), "{err}");
    }

    #[test]
    fn slots_and_sheet_frames() {
        assert_eq!(local_slots(4, 2), (2, 1));
        assert_eq!(local_slots(1, 8), (1, 8));
        assert_eq!(local_slots(3, 8), (3, 2));
        assert_eq!(default_sheet_frames(1, 48), vec![2, 25, 48]);
        assert_eq!(default_sheet_frames(1, 2), vec![2]);
        assert_eq!(default_sheet_frames(1, 3), vec![2, 3]);
        assert_eq!(default_sheet_frames(5, 5), vec![5]);
    }

    #[test]
    fn sheet_frames_are_in_the_shot_unique_and_few() {
        assert_eq!(
            sheet_frames(&[(24, 24), (2, 4)], 1, 48),
            Ok(vec![24, 2, 3, 4])
        );
        // Duplicates were kept (a column twice) and there was no cap before.
        assert_eq!(
            sheet_frames(&[(2, 5), (4, 4)], 1, 48),
            Err(WedgeError::ListedTwice(4))
        );
        assert_eq!(
            sheet_frames(&[(3, 3), (3, 3)], 1, 48),
            Err(WedgeError::ListedTwice(3))
        );
        assert_eq!(
            sheet_frames(&[(1, 1000)], 1, 1000),
            Err(WedgeError::SheetTooWide(1000))
        );
        let wide = vec![(0, 99_999); 100_000];
        assert!(sheet_frames(&wide, 0, 99_999)
            .unwrap_err()
            .to_string()
            .contains("over the limit"));
        assert_eq!(sheet_frames(&[(1, 64)], 1, 64).map(|f| f.len()), Ok(64));
        assert_eq!(
            sheet_frames(&[(40, 50)], 1, 48),
            Err(WedgeError::NotSimulated {
                frame: 50,
                first: 1,
                last: 48
            })
        );
        assert_eq!(
            sheet_frames(&[(0, 2)], 1, 48),
            Err(WedgeError::NotSimulated {
                frame: 0,
                first: 1,
                last: 48
            })
        );
    }
}
