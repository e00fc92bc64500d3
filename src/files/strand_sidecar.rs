//! The JSON sidecar firehair writes beside each hair OBJ
//! (`X_hair.0024.json` beside `X_hair.0024.obj`): per strand its root
//! radius and the velocity of each vertex, which an OBJ cannot hold.
//!
//! ```
//! use firehair::files::strand_sidecar::read_sidecar;
//! let dir = std::env::temp_dir().join(format!("fh-sidecar-doc-{}", std::process::id()));
//! std::fs::create_dir_all(&dir).unwrap();
//! std::fs::write(dir.join("a.json"), r#"{"strands": [{"radius": 0.001, "velocities": [[1, 2, 3]]}]}"#).unwrap();
//! let side = read_sidecar(&dir.join("a.obj")).unwrap().unwrap();
//! assert_eq!(side.radii, vec![0.001]);
//! assert_eq!(side.velocities[0][0], glam::Vec3::new(1.0, 2.0, 3.0));
//! std::fs::remove_dir_all(&dir).unwrap();
//! ```

use std::path::{Path, PathBuf};

use glam::Vec3;

/// Why a sidecar cannot be read: the file and what is wrong with it.
#[derive(Debug, Clone, PartialEq, Eq, thiserror::Error)]
#[error("{}: {reason}", .path.display())]
pub struct SidecarError {
    /// The `.json` file.
    pub path: PathBuf,
    /// What is wrong.
    pub reason: String,
}

/// What the `.json` sidecar of a hair OBJ holds.
#[derive(Debug, Clone, PartialEq)]
pub struct Sidecar {
    /// Root radius of each strand (m).
    pub radii: Vec<f32>,
    /// Per strand, the velocity of each vertex (m/s).
    pub velocities: Vec<Vec<Vec3>>,
}

/// The sidecar beside a hair OBJ (`X_hair.0024.json`); `None` when there is none.
pub fn read_sidecar(obj: &Path) -> Result<Option<Sidecar>, SidecarError> {
    let path = obj.with_extension("json");
    let bad = |why: &str| SidecarError {
        path: path.clone(),
        reason: why.to_string(),
    };
    let bytes = match super::regular::read(&path) {
        Err(super::regular::RegularFileError::Missing) => return Ok(None),
        r => r.map_err(|e| bad(&e.to_string()))?,
    };
    let text = String::from_utf8(bytes).map_err(|_| bad("the file is not UTF-8 text"))?;
    let doc: serde_json::Value =
        serde_json::from_str(&text).map_err(|e| bad(&format!("not JSON: {e}")))?;
    let strands = doc["strands"]
        .as_array()
        .ok_or_else(|| bad("no `strands` list"))?;
    let mut side = Sidecar {
        radii: Vec::with_capacity(strands.len()),
        velocities: Vec::with_capacity(strands.len()),
    };
    for s in strands {
        let radius = s["radius"].as_f64().unwrap_or(0.0) as f32;
        let velocities = s["velocities"]
            .as_array()
            .ok_or_else(|| bad("a strand has no `velocities`"))?
            .iter()
            .map(|v| {
                let c = |k: usize| v.get(k).and_then(|x| x.as_f64()).map(|x| x as f32);
                match (c(0), c(1), c(2)) {
                    (Some(x), Some(y), Some(z)) => Ok(Vec3::new(x, y, z)),
                    _ => Err(bad("a velocity is not [x, y, z]")),
                }
            })
            .collect::<Result<Vec<Vec3>, SidecarError>>()?;
        side.radii.push(radius);
        side.velocities.push(velocities);
    }
    Ok(Some(side))
}
