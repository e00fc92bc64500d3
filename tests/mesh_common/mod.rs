//! Shared geometry of the mesh-head tests: an axis-aligned box head, its
//! corners and the OBJ file of it (quads wound outward).
//!
//! ```text
//! mod mesh_common;
//! let obj = mesh_common::box_obj(&dir, centre, Vec3::new(0.07, 0.15, 0.09));
//! scene.groom.mesh = obj.display().to_string();
//! ```

#![allow(dead_code)]

use std::path::{Path, PathBuf};

use glam::Vec3;

/// The box's corners (character space), corner `i` at `centre ± half` by
/// the bits of `i` (x, y, z).
pub fn box_corners(centre: Vec3, half: Vec3) -> Vec<Vec3> {
    (0..8)
        .map(|i| {
            let s = |b: usize| if i >> b & 1 == 1 { 1.0 } else { -1.0 };
            centre + half * Vec3::new(s(0), s(1), s(2))
        })
        .collect()
}

/// Writes the box as `dir/box_head.obj` and returns its path.
pub fn box_obj(dir: &Path, centre: Vec3, half: Vec3) -> PathBuf {
    let mut text = String::new();
    for p in box_corners(centre, half) {
        text += &format!("v {} {} {}\n", p.x, p.y, p.z);
    }
    for q in [
        [1, 3, 4, 2],
        [5, 6, 8, 7],
        [1, 2, 6, 5],
        [3, 7, 8, 4],
        [1, 5, 7, 3],
        [2, 4, 8, 6],
    ] {
        text += &format!("f {} {} {} {}\n", q[0], q[1], q[2], q[3]);
    }
    let path = dir.join("box_head.obj");
    std::fs::write(&path, text).unwrap();
    path
}
