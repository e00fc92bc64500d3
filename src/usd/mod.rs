//! The shot as a USD stage. `firehair simulate` writes `DIR/<name>.usda`
//! beside the cache (`output.usd`), and `firehair usd DIR` writes it for an
//! existing cache. Lighting opens it in Solaris, Karma or Omniverse and
//! finds the fire, the strands, the character and the camera wired up.
//!
//! Layout of the stage (Y up, 1 m per unit, time code = frame number, the
//! frame rate and range of the scene):
//!
//! - `/Shot` (`Xform`, kind `assembly`, the default prim)
//!   - `Fire` (`Volume`), with `field:<grid>` relationships to one
//!     `OpenVDBAsset` per cached grid (`fieldName` = the grid's name, as
//!     Houdini's Volume LOP and Karma's pyro shader expect: `density`,
//!     `temperature`, `flame`, `heat`, `fuel`, `vel`); `filePath` is
//!     time-sampled per frame, relative to the stage; `vel` is a `float3`
//!     field with the `Vector` role hint.
//!   - `Hair` (`BasisCurves`, linear): curve vertex counts and per-vertex
//!     widths (2 × root radius × `hair.thickness_profile`) in the top
//!     layer; points, velocities and extent per frame in value clips,
//!     `DIR/<name>_usd/<name>_hair.<frame:04>.usda` (a template clip set
//!     with a manifest), so the top layer stays small on long shots.
//!   - `Character` (`Xform`; a crowd's are `Crowd/Character_01`, … in
//!     instance order, [`crate::hair::crowd`]): `Head` (`Sphere`), `Neck` and `Torso`
//!     (`Capsule`), the pyro colliders, with time-sampled transforms on the
//!     pipeline's clock. With `groom.scalp = "mesh"` the head is an `Xform`
//!     moved by the head's pose holding the OBJ as a static `Mesh` in
//!     character space (points, triangles, `subdivisionScheme = "none"`).
//!   - `Camera` (`Camera`): the render camera and its vertical field of view,
//!     time-sampled where the renders put it for a tracking shot
//!     (`render.camera_follow`).
//!
//! The `.usda` text comes from [`usda`], a small writer of our own (see its doc).
//!
//! ```no_run
//! use firehair::usd::write_stage;
//! use firehair::scene::Scene;
//! let report = write_stage(std::path::Path::new("out"), &Scene::builtin()).unwrap();
//! assert!(report.stage.ends_with("firehair.usda"));
//! ```

mod prims;
mod stage;
pub mod usda;

pub use prims::{camera_matrix, pose_matrix, shape_matrix};
pub use stage::{clip_folder, write_stage, write_stage_of_run, StageReport, UsdError, ROOT};
