//! Whether a cache holds fire: an active voxel of its `temperature` or
//! `flame` grid above zero (what the preview draws as flame). Asked of a
//! file on disk ([`holds_fire`]) or of the grids about to be written
//! ([`grids_hold_fire`]), which gives the same answer without reading the
//! file back: a run knows it of the frames it wrote.
//!
//! ```
//! use firehair::grid::{Field, Topology, Transform};
//! use firehair::io::vdb::{self, FileOptions, GridToWrite};
//! use glam::{IVec3, Vec3};
//! let mut topo = Topology::new(Transform::new(0.05, Vec3::ZERO));
//! topo.insert_tiles([IVec3::ZERO]);
//! let mut t = Field::new(&topo, 0.0f32);
//! t.set(&topo, IVec3::new(1, 2, 3), 0.5);
//! let grids = [GridToWrite::scalar("temperature", &topo, &t)];
//! assert!(vdb::grids_hold_fire(&grids));
//! let dir = std::env::temp_dir().join(format!("fh-fire-doc-{}", std::process::id()));
//! std::fs::create_dir_all(&dir).unwrap();
//! let path = dir.join("fire.0001.vdb");
//! vdb::write(&path, &grids, &FileOptions::new(1, 24.0, "abc123")).unwrap();
//! assert!(vdb::holds_fire(&path));
//! std::fs::remove_dir_all(&dir).unwrap();
//! ```

use std::path::Path;

use super::clip::kept;
use super::read::Leaves;
use super::{GridData, GridToWrite};

/// The grids whose positive values are fire.
const FIRE_GRIDS: [&str; 2] = ["temperature", "flame"];

/// The largest float a half rounds to zero (round to nearest even): 2⁻²⁵,
/// half the smallest positive half.
const HALF_ZERO: f32 = 2.980_232_2e-8;

/// Whether a cache file reads whole and holds fire. A cut or garbage file
/// holds none.
pub fn holds_fire(path: &Path) -> bool {
    // Only the two grids looked at are read (the whole file is checked).
    let Ok(file) = super::read::read_grids(path, &FIRE_GRIDS) else {
        return false;
    };
    file.grids.iter().any(|g| match &g.leaves {
        Leaves::Scalar(l) if FIRE_GRIDS.contains(&g.name.as_str()) => l
            .iter()
            .any(|leaf| leaf.mask.iter_on().any(|n| leaf.values[n] > 0.0)),
        _ => false,
    })
}

/// Whether `grids`, written, make a file that [`holds_fire`]: a voxel
/// they write active (the topology's masks, `within`, the clip) whose
/// stored value (half-rounded when `half`) is above zero, in the first
/// grid named `temperature` or `flame` (the one a reader finds).
pub fn grids_hold_fire(grids: &[GridToWrite]) -> bool {
    FIRE_GRIDS.iter().any(|name| {
        let Some(g) = grids.iter().find(|g| g.name == *name) else {
            return false;
        };
        let GridData::Scalar(f) = g.data else {
            return false;
        };
        // The smallest stored value above zero.
        let above = if g.half { HALF_ZERO } else { 0.0 };
        let slots = g.topology.masks().iter().enumerate();
        slots.into_iter().any(|(slot, mask)| {
            let mask = match g.within {
                Some(w) => mask.intersection(&w[slot]),
                None => *mask,
            };
            let tile = &f.tiles()[slot];
            let mask = g.clip.map_or(mask, |c| kept(tile, f.background, c, &mask));
            let fire = mask.iter_on().any(|n| tile[n] > above);
            fire
        })
    })
}

#[cfg(test)]
mod tests {
    use glam::{IVec3, Vec3};

    use super::*;
    use crate::grid::{Field, Topology, Transform};
    use crate::io::vdb::{write, FileOptions};

    /// Both answers for `grids`, the second from the file they make.
    fn both(grids: &[GridToWrite]) -> (bool, bool) {
        let dir = std::env::temp_dir().join(format!("fh-fire-test-{}", std::process::id()));
        std::fs::create_dir_all(&dir).unwrap();
        let path = dir.join(format!("f.{:08x}.vdb", rand_tag(grids)));
        write(&path, grids, &FileOptions::new(1, 24.0, "abc")).unwrap();
        let on_disk = holds_fire(&path);
        std::fs::remove_file(&path).unwrap();
        (grids_hold_fire(grids), on_disk)
    }

    /// A file name of its own for each call (tests run in parallel).
    fn rand_tag(grids: &[GridToWrite]) -> u32 {
        use std::sync::atomic::{AtomicU32, Ordering};
        static N: AtomicU32 = AtomicU32::new(0);
        N.fetch_add(1, Ordering::Relaxed) ^ (grids.len() as u32) << 24
    }

    #[test]
    fn the_grids_tell_what_their_file_will() {
        let mut topo = Topology::new(Transform::new(0.1, Vec3::ZERO));
        topo.insert_tiles([IVec3::ZERO, IVec3::X]);
        let at = IVec3::new(9, 1, 2);
        let field = |v: f32| {
            let mut f = Field::new(&topo, 0.0f32);
            f.set(&topo, at, v);
            f
        };
        let (warm, tiny, cold, faint) = (field(0.5), field(1e-8), field(-0.5), field(4e-8));
        let density = field(1.0);
        let cases: Vec<(Vec<GridToWrite>, bool)> = vec![
            (vec![GridToWrite::scalar("temperature", &topo, &warm)], true),
            (vec![GridToWrite::scalar("flame", &topo, &warm)], true),
            // Only temperature and flame are fire.
            (vec![GridToWrite::scalar("density", &topo, &density)], false),
            (
                vec![GridToWrite::scalar("temperature", &topo, &cold)],
                false,
            ),
            // Below half precision: stored as zero; in full floats it stays.
            (vec![GridToWrite::scalar("flame", &topo, &tiny)], false),
            (
                vec![GridToWrite::scalar("flame", &topo, &tiny).half(false)],
                true,
            ),
            (vec![GridToWrite::scalar("flame", &topo, &faint)], true),
            // Clipped away.
            (
                vec![GridToWrite::scalar("flame", &topo, &warm).clip(Some(0.6))],
                false,
            ),
            (
                vec![GridToWrite::scalar("flame", &topo, &warm).clip(Some(0.4))],
                true,
            ),
            // Either grid is enough.
            (
                vec![
                    GridToWrite::scalar("temperature", &topo, &cold),
                    GridToWrite::scalar("flame", &topo, &warm),
                ],
                true,
            ),
        ];
        for (k, (grids, want)) in cases.iter().enumerate() {
            assert_eq!(both(grids), (*want, *want), "case {k}");
        }
        // Outside `within`, a voxel is written inactive.
        let none = vec![crate::grid::Mask::EMPTY; 2];
        let grids = [GridToWrite::scalar("temperature", &topo, &warm).within(&none)];
        assert_eq!(both(&grids), (false, false));
        // Outside the topology's masks nothing is written.
        let mut masked = topo.clone();
        let slot = masked.slot(IVec3::X).unwrap();
        masked
            .mask_mut(slot)
            .set(crate::grid::voxel_offset(at), false);
        let grids = [GridToWrite::scalar("temperature", &masked, &warm)];
        assert_eq!(both(&grids), (false, false));
    }
}
