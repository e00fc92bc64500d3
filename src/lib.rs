//! # firehair
//!
//! Art-directed fire-hair: hair strands grown on an animated character are
//! simulated as elastic rods, their shape and motion become a velocity
//! control field and a fuel source, and a sparse-grid fire simulation that
//! the control field steers writes a per-frame OpenVDB cache. The method is
//! C. Wang, *Art Directed Fire-Hair Simulation*, Texas A&M, 2016.
//!
//! Data flows one way, one module per stage:
//!
//! ```text
//!  scene (TOML) ──► hair ──────────► control ──┐ (vel, steers)
//!   [output]        helix, groom,    field     │
//!   [character]     character motion,          ├──► pyro ──────────► io ──► <name>.<frame>.vdb
//!   [groom]         elastic rods ──► source ───┘    sparse solver,        <name>_hair.<frame>.obj
//!   [hair] …                         (fuel,         resizing container    render ──► EXR, PNG
//!                                     temperature)
//!
//!  grid (storage: tiles, topology, fields)   tools (algorithms over the grid)
//! ```
//!
//! Modules sit in layers; a module uses only modules of lower layers, so
//! the module graph has no cycle (checked by `tests/architecture.rs`):
//!
//! | layer | modules | what |
//! |---|---|---|
//! | 0 | [`grid`], [`files`], [`build_info`], [`progress`], [`signals`] | sparse grid storage; atomic writes, OBJ; leaf utilities |
//! | 1 | [`params`], [`tools`] | the `parameters!` kernel, ramps, source modes; algorithms on the grid |
//! | 2 | [`body`] | the studio's deforming character from USD or OBJ sequences (`[shot]`) |
//! | 3 | [`hair`] | character, groom, elastic rods |
//! | 4 | [`control`], [`source`] | the control field and the fuel source from the strands |
//! | 5 | [`pyro`] | the sparse fire solver |
//! | 6 | [`io`], [`procedural`] | the OpenVDB cache, checkpoints, the `[output]` section; fire built straight from the strands (no simulation) |
//! | 7 | [`render`], [`score`] | preview images, rendering from the cache; the fire-follows-hair score of a cache |
//! | 8 | [`scene`] | the `Scene` aggregator: scene file, `--set`, validation, reference |
//! | 9 | [`usd`], [`pipeline`], [`wedge`], [`farm`] | whole shots: the USD stage, `simulate`, wedges, the farm |
//! | 10 | `cli` (the `firehair` binary, `src/main.rs`) | commands and their flags |
//!
//! Every stage declares its own section with [`parameters!`] (the section
//! name is written once, as `Section::NAME`); only [`scene`] and the layer
//! above it see the whole [`scene::Scene`]. A stage takes the sections it
//! reads, e.g. [`hair::HairSimulation::new`] takes [`hair::HairSections`].

pub mod body;
pub mod build_info;
pub mod control;
pub mod farm;
pub mod files;
pub mod grid;
pub mod hair;
pub mod io;
pub mod params;
pub mod pipeline;
pub mod procedural;
pub mod progress;
pub mod pyro;
pub mod render;
pub mod scene;
pub mod score;
pub mod signals;
pub mod source;
pub mod tools;
pub mod usd;
pub mod wedge;
