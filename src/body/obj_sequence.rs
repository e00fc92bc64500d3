//! Reads the body from an OBJ sequence, one file per frame with the same
//! topology: what every Blender (and every other package) can export.
//!
//! `#` characters in `shot.obj_sequence` stand for the zero-padded frame
//! number (`body.####.obj` reads `body.0012.obj` at frame 12): frame `f`
//! reads file number `f + frame_offset`. Points are scaled by `obj_scale`
//! and turned upright from `obj_up_axis`. The scalp is the faces of the OBJ
//! group (`g` or `o`) named `scalp_subset` in the first file. Blender's
//! exporter numbers an animation's files without padding (`body1.obj`,
//! `body12.obj`): a single `#` (`body#.obj`) reads those. Every file of
//! the shot is read and checked at load, in parallel: a missing file or a
//! topology change is an error before anything is simulated.
//!
//! ```
//! use firehair::body::obj_sequence::frame_path;
//! assert_eq!(frame_path("walk/body.####.obj", 12).unwrap(), "walk/body.0012.obj");
//! assert_eq!(frame_path("b#.obj", -3).unwrap(), "b-3.obj");
//! assert!(frame_path("body.obj", 1).is_err());
//! ```

use std::ops::RangeInclusive;
use std::path::Path;

use glam::Vec3;
use rayon::prelude::*;

use super::mesh::Topology;
use super::parameters::{ShotParameters, UpAxis};
use super::{
    check_regular_file, BodyError, BodyRead, Deformer, MAX_BODY_POINTS, MAX_SAMPLED_POINTS,
};
use crate::files::obj::{read_text, ObjData, MAX_OBJ_BYTES};

const KEY: &str = "shot.obj_sequence";

/// Why an OBJ sequence's pattern or scalp group cannot be used.
#[derive(Debug, Clone, PartialEq, Eq, thiserror::Error)]
pub enum SequenceError {
    /// A pattern without `#`.
    #[error("`{0}` has no `#` for the frame number (body.####.obj)")]
    NoFrameNumber(String),
    /// No group of the scalp's name.
    #[error("has no group `{0}` (the scalp faces: `g {0}` before them; shot.scalp_subset)")]
    NoGroup(String),
    /// The scalp's group has no faces.
    #[error("group `{0}` holds no faces")]
    EmptyGroup(String),
}

/// The file of frame number `n`: the last run of `#` replaced by `n`,
/// zero-padded to the run's length.
pub fn frame_path(pattern: &str, n: i64) -> Result<String, SequenceError> {
    let end = pattern
        .rfind('#')
        .ok_or_else(|| SequenceError::NoFrameNumber(pattern.to_string()))?
        + 1;
    let start = pattern[..end].trim_end_matches('#').len();
    let width = end - start;
    let number = if n < 0 {
        format!("-{:0w$}", -n, w = width.saturating_sub(1))
    } else {
        format!("{n:0width$}")
    };
    Ok(format!("{}{number}{}", &pattern[..start], &pattern[end..]))
}

/// Reads the sequence for shot frames `frames`.
pub fn read(shot: &ShotParameters, frames: RangeInclusive<i64>) -> Result<BodyRead, BodyError> {
    let pattern = shot.obj_sequence.as_str();
    let offset = shot.frame_offset;
    if offset.fract() != 0.0 {
        return Err(BodyError::FractionalOffset { offset });
    }
    let err = |file: &str, message: String| BodyError::File {
        key: KEY,
        file: file.to_string(),
        message,
    };
    let numbers: Vec<i64> = frames.map(|f| f + offset as i64).collect();
    let paths: Vec<String> = numbers
        .iter()
        .map(|&n| frame_path(pattern, n).map_err(|e| err(pattern, e.to_string())))
        .collect::<Result<_, _>>()?;
    let load = |path: &String| -> Result<ObjData, BodyError> {
        check_regular_file(path).map_err(|e| err(path, e.to_string()))?;
        let text =
            read_text(Path::new(path), MAX_OBJ_BYTES).map_err(|e| err(path, e.to_string()))?;
        ObjData::parse(&text).map_err(|e| err(path, e.to_string()))
    };
    let first = load(&paths[0])?;
    let n = first.vertices.len();
    if n > MAX_BODY_POINTS {
        return Err(err(
            &paths[0],
            format!("has {n} points, over the limit of {MAX_BODY_POINTS}"),
        ));
    }
    if paths.len().saturating_mul(n) > MAX_SAMPLED_POINTS {
        return Err(err(
            pattern,
            format!(
                "{} frames of {n} points exceed the limit of {MAX_SAMPLED_POINTS} cached points: shorten the frame range",
                paths.len()
            ),
        ));
    }
    let tris: Vec<[u32; 3]> = first
        .triangles
        .iter()
        .map(|t| t.map(|v| v as u32))
        .collect();
    if tris.is_empty() {
        return Err(err(&paths[0], "has no faces".into()));
    }
    let scalp_faces =
        scalp_faces(&first, &shot.scalp_subset).map_err(|e| err(&paths[0], e.to_string()))?;
    let faces: Vec<u32> = (0..=tris.len() as u32).collect();
    let topology = Topology::from_triangles(tris, faces, n);
    let to_shot = |p: Vec3| {
        let p = p * shot.obj_scale;
        match shot.obj_up_axis {
            UpAxis::Y => p,
            UpAxis::Z => Vec3::new(p.x, p.z, -p.y),
        }
    };
    let frames: Vec<Vec<Vec3>> = paths
        .par_iter()
        .enumerate()
        .map(|(k, path)| {
            let obj = if k == 0 { first.clone() } else { load(path)? };
            if obj.vertices.len() != n || obj.triangles != first.triangles {
                return Err(err(
                    path,
                    format!(
                        "the topology changes: {} points and {} triangles, but {} has {n} and {}",
                        obj.vertices.len(),
                        obj.triangles.len(),
                        paths[0],
                        first.triangles.len()
                    ),
                ));
            }
            Ok(obj.vertices.iter().map(|p| to_shot(*p)).collect())
        })
        .collect::<Vec<Result<_, _>>>()
        .into_iter()
        // The first bad file in frame order, whatever the thread count.
        .collect::<Result<_, _>>()?;
    Ok(BodyRead {
        topology,
        scalp_faces,
        deformer: Deformer::Points(frames),
        description: pattern.to_string(),
        source: super::BodySource::Obj,
    })
}

/// Triangles of the faces written under the group `name` (`g name` or
/// `o name`; Blender's OBJ exporter writes a vertex group as `g` before the
/// faces it holds).
fn scalp_faces(obj: &ObjData, name: &str) -> Result<Vec<u32>, SequenceError> {
    let group = (obj.groups.iter().position(|(g, _)| g == name))
        .ok_or_else(|| SequenceError::NoGroup(name.to_string()))?;
    let faces: Vec<u32> = obj
        .triangle_groups
        .iter()
        .enumerate()
        .filter(|(_, g)| **g == Some(group))
        .map(|(k, _)| k as u32)
        .collect();
    if faces.is_empty() {
        return Err(SequenceError::EmptyGroup(name.to_string()));
    }
    Ok(faces)
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn a_changing_topology_or_missing_frame_is_refused() {
        let dir = std::env::temp_dir().join(format!("fh-objseq-{}", std::process::id()));
        std::fs::create_dir_all(&dir).unwrap();
        let tet = |dx: f32, extra: bool| {
            let mut s = format!("v {dx} 0 0\nv {} 0 0\nv {dx} 1 0\nv {dx} 0 1\n", dx + 1.0);
            if extra {
                s.push_str("v 5 5 5\n");
            }
            s.push_str("f 1 3 2\nf 1 2 4\ng scalp\nf 2 3 4\ng rest\nf 1 4 3\n");
            s
        };
        for f in 0..4 {
            std::fs::write(
                dir.join(format!("b.{f:04}.obj")),
                tet(f as f32 * 0.1, f == 3),
            )
            .unwrap();
        }
        let shot = ShotParameters {
            obj_sequence: dir.join("b.####.obj").display().to_string(),
            obj_scale: 0.01,
            obj_up_axis: UpAxis::Z,
            ..Default::default()
        };
        let body = read(&shot, 0..=2).unwrap();
        assert_eq!(body.scalp_faces, vec![2]);
        let Deformer::Points(frames) = &body.deformer else {
            panic!()
        };
        // Z up, centimetres: (x, y, z) → (x, z, −y) / 100.
        assert_eq!(frames[1][3], Vec3::new(0.001, 0.01, 0.0));
        let e = read(&shot, 0..=3).unwrap_err().to_string();
        assert!(
            e.contains("b.0003.obj") && e.contains("topology changes"),
            "{e}"
        );
        std::fs::remove_file(dir.join("b.0001.obj")).unwrap();
        let e = read(&shot, 0..=3).unwrap_err().to_string();
        assert!(e.contains("b.0001.obj: no such file"), "{e}");
        std::fs::remove_dir_all(&dir).unwrap();
    }
}
