//! How the hair stage fails ([`HairError`]): a scene it cannot set up, a
//! stop request, a file it cannot write, a step back in time, a strand that
//! blew up. Every hair file returns it, so it lives apart from them.
//!
//! ```
//! use firehair::hair::HairError;
//! let e = HairError::Backwards { from: 1.0, to: 0.5 };
//! assert_eq!(e.to_string(), "hair: cannot go back from time 1 s to 0.5 s");
//! ```

use crate::files::atomic::WriteError;
use crate::files::obj::ObjFileError;
use crate::hair::bvh::{BvhFileError, JointError};

/// Why the strands cannot be groomed.
#[derive(Debug, Clone, PartialEq, thiserror::Error)]
pub enum GroomError {
    /// `groom.mesh_group` names no group of the mesh.
    #[error("groom.mesh_group: the mesh has no group `{0}`")]
    NoGroup(String),
    /// The group has no vertex.
    #[error("groom.mesh_group: group `{0}` has no vertices")]
    EmptyGroup(String),
    /// More vertices (one strand each) than allowed.
    #[error(
        "groom.mesh_group: group `{group}` has {vertices} vertices, over {most} (one strand each)"
    )]
    LargeGroup {
        /// The group.
        group: String,
        /// Its vertices.
        vertices: usize,
        /// The most allowed.
        most: usize,
    },
    /// No face of the mesh in the scalp cap.
    #[error("groom: no mesh faces inside the scalp cap")]
    NoCapFaces,
    /// OBJ strands without a file.
    #[error("hair.source = \"obj\" needs hair.curve_file")]
    NoCurveFile,
    /// The strand's OBJ cannot be read.
    #[error("hair.curve_file: {0}")]
    CurveFile(ObjFileError),
    /// The strand's OBJ has no polyline.
    #[error("hair.curve_file: {0} has no `l` polyline")]
    NoPolyline(String),
    /// A mesh scalp without a mesh.
    #[error("groom.scalp = \"mesh\" needs groom.mesh")]
    NoMesh,
    /// The scalp mesh cannot be read.
    #[error("groom.mesh: {0}")]
    Mesh(ObjFileError),
    /// The artist's curves cannot be evaluated.
    #[error(transparent)]
    Curves(#[from] crate::body::BodyError),
    /// An artist curve of no length.
    #[error("{curves}: curve {curve} has no length")]
    NoLength {
        /// The curves, as their reader describes them.
        curves: String,
        /// The curve (from 0).
        curve: usize,
    },
    /// A body without triangles.
    #[error("the body has no triangles")]
    NoTriangles,
    /// An artist curve's root off the skin.
    #[error(
        "{curves}: curve {curve}'s root is {gap_mm:.1} mm from the body's skin at the start frame \
         (at most {most_mm:.0} mm): author the groom on the body as it is at the shot's start frame"
    )]
    RootGap {
        /// The curves, as their reader describes them.
        curves: String,
        /// The curve (from 0).
        curve: usize,
        /// The root's distance from the skin (mm).
        gap_mm: f32,
        /// The most allowed (mm).
        most_mm: f32,
    },
    /// An artist strand of fewer than two distinct points.
    #[error("the artist strand needs at least two distinct points")]
    ShortArtistStrand,
    /// Artist curves without the studio's body.
    #[error(
        "shot.groom_curves is the groom of the studio's character: the shot needs its body too \
         (shot.usd_file)"
    )]
    CurvesWithoutBody,
}

/// Why a character cannot be built from `[character]`.
#[derive(Debug, Clone, PartialEq, Eq, thiserror::Error)]
pub enum CharacterError {
    /// The neck or the torso is not two points.
    #[error("character.neck and character.torso need exactly two points")]
    NeckOrTorso,
    /// A keyframe is not seven numbers.
    #[error(
        "character.keyframes item {item}: needs 7 numbers [time, tx, ty, tz, rx, ry, rz], found {found}"
    )]
    KeyframeLength {
        /// The keyframe (1-based).
        item: usize,
        /// How many numbers it has.
        found: usize,
    },
    /// A keyframe holds a NaN or an infinity.
    #[error("character.keyframes item {0}: every number must be finite")]
    KeyframeNotFinite(usize),
    /// Keyframe times out of order.
    #[error("character.keyframes times must increase")]
    KeyframeOrder,
    /// Keyframe motion without keyframes.
    #[error("character.motion = \"keyframes\" needs character.keyframes")]
    NoKeyframes,
    /// BVH motion without a file.
    #[error("character.motion = \"bvh\" needs character.bvh_file")]
    NoBvhFile,
    /// The BVH file cannot be read or parsed.
    #[error("character.bvh_file: {0}")]
    Bvh(BvhFileError),
    /// The BVH's joint cannot be used.
    #[error("character.bvh_joint: {file}: {error}")]
    Joint {
        /// `character.bvh_file`.
        file: String,
        /// What is wrong with the joint.
        error: JointError,
    },
}

/// Why the hair stage failed.
#[derive(Debug, thiserror::Error)]
pub enum HairError {
    /// The scene cannot be simulated for a reason the hair stage itself
    /// states (a scalp given twice, a checkpoint of another crowd, …), or
    /// the crowd cannot be laid out (`CrowdError` lives beside the crowd,
    /// which names this enum, so it is carried as text).
    #[error("hair: {0}")]
    Setup(String),
    /// The character cannot be built from `[character]`.
    #[error("hair: {0}")]
    Character(#[from] CharacterError),
    /// What the shot brings (its body, its curves) cannot be read.
    #[error("hair: {0}")]
    Body(#[from] crate::body::BodyError),
    /// The strands cannot be groomed.
    #[error("hair: {0}")]
    Groom(#[from] GroomError),
    /// The groom's head mesh (`groom.mesh`) cannot be read.
    #[error("hair: groom.mesh: {0}")]
    HeadMeshFile(#[from] ObjFileError),
    /// The groom's head mesh cannot be a collider.
    #[error("hair: groom.mesh: {mesh}: {source}")]
    HeadMeshCollider {
        /// The mesh file.
        mesh: String,
        /// Why.
        source: super::mesh_sdf::MeshSdfError,
    },
    /// A stop was requested ([`crate::signals`]): the work in progress was
    /// given up.
    #[error("hair: stopped by a signal")]
    Stopped,
    /// An output file could not be written.
    #[error("hair: {0}")]
    Write(#[from] WriteError),
    /// `advance_to` was asked to go back in time.
    #[error("hair: cannot go back from time {from} s to {to} s")]
    Backwards {
        /// Current time.
        from: f32,
        /// Requested time.
        to: f32,
    },
    /// Instance `instance` (1-based, `crowd.instances` item) of a crowd failed.
    #[error("crowd.instances item {instance}: {source}")]
    Instance {
        /// Item number.
        instance: usize,
        /// What failed.
        source: Box<HairError>,
    },
    /// A strand blew up: non-finite state or a runaway vertex.
    #[error(
        "hair: strand {strand} became unstable at {time:.4} s (frame {frame}): {reason}; \
         raise hair.substeps, or lower hair.young_modulus / hair.shear_modulus, \
         hair.divisions or the character's motion speed"
    )]
    Unstable {
        /// Strand index.
        strand: usize,
        /// Frame number being computed.
        frame: u32,
        /// Simulation time (s) of the substep that failed.
        time: f64,
        /// What went wrong.
        reason: String,
    },
}

impl HairError {
    /// A scene that cannot be set up, for any error that says why.
    pub fn setup(e: impl std::fmt::Display) -> Self {
        HairError::Setup(e.to_string())
    }

    /// Whether the scene cannot be set up (the user's to fix: files,
    /// keyframes, the groom, the crowd), rather than the run failing.
    pub fn is_setup(&self) -> bool {
        matches!(
            self,
            HairError::Setup(_)
                | HairError::Character(_)
                | HairError::Body(_)
                | HairError::Groom(_)
                | HairError::HeadMeshFile(_)
                | HairError::HeadMeshCollider { .. }
        )
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn a_scene_that_cannot_be_set_up_is_the_users_and_keeps_its_message() {
        let groom = HairError::from(GroomError::NoCapFaces);
        assert!(groom.is_setup());
        assert_eq!(
            groom.to_string(),
            format!("hair: {}", GroomError::NoCapFaces)
        );
        assert!(HairError::from(CharacterError::NeckOrTorso).is_setup());
        assert!(HairError::Setup("x".into()).is_setup());
        let body = crate::body::BodyError::Stage {
            file: "shot.usda".into(),
            prim: "/Walker".into(),
            message: "no points".into(),
        };
        assert!(HairError::from(body).is_setup());
        let collider = HairError::HeadMeshCollider {
            mesh: "head.obj".into(),
            source: crate::hair::mesh_sdf::MeshSdfError::NoArea,
        };
        assert!(collider.is_setup());
        assert!(collider
            .to_string()
            .starts_with("hair: groom.mesh: head.obj: "));
        // A run that fails is not the scene's fault.
        assert!(!HairError::Stopped.is_setup());
        assert!(!HairError::Backwards { from: 1.0, to: 0.5 }.is_setup());
    }
}
