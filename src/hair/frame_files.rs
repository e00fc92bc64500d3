//! Reading back the per-frame hair files the pipeline writes
//! ([`write_hair_frame`]): the strands of
//! `<name>_hair.<frame:04>.obj` as polylines, root first, and the sidecar
//! `<name>_hair.<frame:04>.json` beside it (per strand its root radius and
//! per-vertex velocities). `firehair score` and the USD stage read the
//! cache's hair through these.
//!
//! ```
//! use firehair::hair::frame_files::{read_sidecar, read_strands};
//! use firehair::hair::{write_hair_frame, HairFrame, Strand};
//! use glam::Vec3;
//! let dir = std::env::temp_dir().join(format!("fh-frame-files-doc-{}", std::process::id()));
//! std::fs::create_dir_all(&dir).unwrap();
//! let strand = Strand { points: vec![Vec3::ZERO, Vec3::Y], velocities: vec![Vec3::X; 2], radius: 0.001 };
//! write_hair_frame(&dir, "shot", 3, &HairFrame { time: 0.1, strands: vec![strand] }).unwrap();
//! let obj = dir.join("shot_hair.0003.obj");
//! assert_eq!(read_strands(&obj).unwrap(), vec![vec![Vec3::ZERO, Vec3::Y]]);
//! let side = read_sidecar(&obj).unwrap().unwrap();
//! assert_eq!((side.radii, side.velocities), (vec![0.001], vec![vec![Vec3::X; 2]]));
//! std::fs::remove_dir_all(&dir).unwrap();
//! ```

use std::path::{Path, PathBuf};

use glam::Vec3;

use super::error::HairError;
use super::strand::HairFrame;
use crate::files::atomic::write_bytes;
use crate::files::obj::{write_strands, ObjData, ObjFileError};
use crate::files::regular::RegularFileError;
pub use crate::files::strand_sidecar::{read_sidecar, Sidecar};

/// The hair OBJ of frame `frame` of cache `name` in `dir`.
pub fn obj_path(dir: &Path, name: &str, frame: u32) -> PathBuf {
    dir.join(format!("{name}_hair.{frame:04}.obj"))
}

/// Why a frame's strands cannot be read.
#[derive(Debug, Clone, PartialEq, Eq, thiserror::Error)]
pub enum StrandsError {
    /// No regular file there.
    #[error("{}: {reason} (the strands)", .path.display())]
    NotAFile {
        /// The OBJ.
        path: PathBuf,
        /// What is there instead.
        reason: RegularFileError,
    },
    /// The OBJ cannot be read or parsed.
    #[error(transparent)]
    Obj(#[from] ObjFileError),
}

/// Every strand of an OBJ as a polyline, root first (the order the hair
/// writer emits its two-vertex segments in).
pub fn read_strands(path: &Path) -> Result<Vec<Vec<Vec3>>, StrandsError> {
    if let Err(reason) = crate::files::regular::check(path) {
        let path = path.to_path_buf();
        return Err(StrandsError::NotAFile { path, reason });
    }
    let obj = ObjData::load(path)?;
    Ok(obj
        .polylines()
        .into_iter()
        .map(|l| l.into_iter().map(|i| obj.vertices[i]).collect())
        .collect())
}

/// Writes `state` as frame `frame` of the shot `name`:
/// `<dir>/<name>_hair.<frame:04>.obj` and its velocity sidecar `.json`
/// (format in the module doc), each atomically.
pub fn write_hair_frame(
    dir: &Path,
    name: &str,
    frame: u32,
    state: &HairFrame,
) -> Result<(), HairError> {
    // A NaN is caught here, never written.
    for (strand, s) in state.strands.iter().enumerate() {
        let n = s.points.len();
        let bad = s
            .points
            .iter()
            .chain(&s.velocities)
            .position(|p| !p.is_finite());
        let reason = match bad {
            Some(i) if i < n => format!("vertex {i} is not finite"),
            Some(i) => format!("the velocity of vertex {} is not finite", i - n),
            None if !s.radius.is_finite() => "its radius is not finite".to_string(),
            None => continue,
        };
        return Err(HairError::Unstable {
            strand,
            frame,
            time: state.time as f64,
            reason,
        });
    }
    let stem = format!("{name}_hair.{frame:04}");
    let pts: Vec<Vec<Vec3>> = state.strands.iter().map(|s| s.points.clone()).collect();
    write_strands(&dir.join(format!("{stem}.obj")), &pts)?;
    let json = serde_json::json!({
        "frame": frame,
        "time": state.time,
        "strands": state.strands.iter().map(|s| serde_json::json!({
            "radius": s.radius,
            "velocities": s.velocities.iter().map(|v| [v.x, v.y, v.z]).collect::<Vec<_>>(),
        })).collect::<Vec<_>>(),
    });
    let text = json.to_string();
    write_bytes(&dir.join(format!("{stem}.json")), &text)?;
    Ok(())
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn bad_sidecars_name_the_file() {
        let dir = std::env::temp_dir().join(format!("fh-frame-files-{}", std::process::id()));
        std::fs::create_dir_all(&dir).unwrap();
        let obj = dir.join("a_hair.0001.obj");
        assert!(read_strands(&obj)
            .unwrap_err()
            .to_string()
            .contains("a_hair.0001.obj"));
        assert_eq!(read_sidecar(&obj), Ok(None));
        std::fs::write(
            dir.join("a_hair.0001.json"),
            "{\"strands\": [{\"velocities\": [[1, 2]]}]}",
        )
        .unwrap();
        let e = read_sidecar(&obj).unwrap_err().to_string();
        assert!(
            e.contains("a_hair.0001.json") && e.contains("[x, y, z]"),
            "{e}"
        );
        std::fs::write(dir.join("a_hair.0001.json"), "nope").unwrap();
        let e = read_sidecar(&obj).unwrap_err();
        assert!(e.reason.starts_with("not JSON"), "{e}");
        std::fs::remove_dir_all(&dir).unwrap();
    }
}
