//! The cache of a part of a crowd (`crowd.only`): what
//! [`super::crowd_parts::merge`] needs rather than what a renderer reads.
//! `density`, `temperature` and `heat` as drawn (no clipping, full
//! floats), the cell-centred flow `part_vel` with its weight `part_weight`
//! and instance `part_owner`, and the file metadata [`PART_META`] naming
//! the part.
//!
//! ```
//! use firehair::pipeline::part_cache::PART_META;
//! assert_eq!(PART_META, "firehair_crowd_part");
//! ```

use glam::Vec3;

use crate::grid::Field;
use crate::io::vdb::GridToWrite;
use crate::procedural::rasterize::FireTile;
use crate::pyro::PyroState;
use crate::scene::Scene;

/// File metadata naming the part a cache is of: `"first-last of rows"`.
pub const PART_META: &str = "firehair_crowd_part";

/// The flow of a part's fire on its state's tiles: cell-centred velocity,
/// its weight and its instance (as a float: rows are far below 2²⁴).
pub(super) struct PartFlow {
    vel: Field<Vec3>,
    weight: Field<f32>,
    owner: Field<f32>,
}

impl PartFlow {
    /// The flow of `tiles`, laid out on `state`'s tiles.
    pub(super) fn new(state: &PyroState, tiles: &[FireTile]) -> Self {
        let topo = &state.topo;
        let mut flow = Self {
            vel: Field::new(topo, Vec3::ZERO),
            weight: Field::new(topo, 0.0),
            owner: Field::new(topo, 0.0),
        };
        for t in tiles {
            let s = topo.slot(t.tile).expect("the state's tile");
            flow.vel.tiles_mut()[s] = *t.vel;
            flow.weight.tiles_mut()[s] = *t.weight;
            flow.owner.tiles_mut()[s] = t.owner.map(|k| k as f32);
        }
        flow
    }
}

/// The grids of a part's cache (see the module doc).
pub(super) fn part_grids<'a>(state: &'a PyroState, flow: &'a PartFlow) -> Vec<GridToWrite<'a>> {
    let t = &state.topo;
    // Full floats, unclipped: the merge must see what was drawn.
    vec![
        GridToWrite::scalar("density", t, &state.density).half(false),
        GridToWrite::scalar("temperature", t, &state.temperature).half(false),
        GridToWrite::scalar("heat", t, &state.heat).half(false),
        GridToWrite::vector("part_vel", t, &flow.vel).half(false),
        GridToWrite::scalar("part_weight", t, &flow.weight).half(false),
        GridToWrite::scalar("part_owner", t, &flow.owner).half(false),
    ]
}

/// The [`PART_META`] value of `scene`'s part.
pub(super) fn part_label(scene: &Scene) -> String {
    let rows = scene.crowd.instances.len();
    match scene.crowd.only[..] {
        [first, last] => format!("{first}-{last} of {rows}"),
        _ => format!("1-{rows} of {rows}"),
    }
}
