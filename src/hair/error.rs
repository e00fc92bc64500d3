//! How the hair stage fails ([`HairError`]): a scene it cannot set up, a
//! stop request, a file it cannot write, a step back in time, a strand that
//! blew up; with the errors it is set up from (the groom's, the
//! character's, the given hair's, the crowd's). Every hair file returns
//! them, so they live apart from them (the crowd's [`CrowdError`] too: it
//! and [`HairError`] hold each other, and a file of its own would loop).
//!
//! ```
//! use firehair::hair::HairError;
//! let e = HairError::Backwards { from: 1.0, to: 0.5 };
//! assert_eq!(e.to_string(), "hair: cannot go back from time 1 s to 0.5 s");
//! ```

use super::parameters::{MAX_SEED, MAX_TIME_OFFSET};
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

/// Why the hair simulated elsewhere (`shot.hair_curves`,
/// `shot.hair_obj_sequence`) cannot be the shot's hair.
#[derive(Debug, Clone, PartialEq, Eq, thiserror::Error)]
pub enum GivenHairError {
    /// Asked to load given hair when the shot names none.
    #[error("the shot names no given hair")]
    NoneNamed,
    /// Both keys give the hair.
    #[error("shot.hair_curves and shot.hair_obj_sequence both give the hair: set one")]
    Twice,
    /// A groom to simulate and hair simulated elsewhere.
    #[error(
        "shot.groom_curves is a groom for firehair to simulate and {key} is hair simulated \
         elsewhere: set one"
    )]
    AndGroom {
        /// The key that gives the hair.
        key: &'static str,
    },
    /// Given hair without the body it was simulated on.
    #[error(
        "{key} is hair simulated on the studio's character: the shot needs that body too \
         (shot.usd_file or shot.obj_sequence)"
    )]
    WithoutBody {
        /// The key that gives the hair.
        key: &'static str,
    },
}

/// Why `[crowd]` cannot be used: a row, `crowd.only`, a `[shot]` body, or
/// an instance's character.
#[derive(Debug, thiserror::Error)]
pub enum CrowdError {
    /// An instance's character cannot be set up.
    #[error(transparent)]
    Character(Box<HairError>),
    /// A row that is not five numbers.
    #[error("item {item}: needs 5 numbers [x, z, heading, time_offset, seed], found {found}")]
    RowLength {
        /// The row (1-based).
        item: usize,
        /// How many numbers it has.
        found: usize,
    },
    /// A row with a NaN or an infinity.
    #[error("item {item}: {value} is not a finite number")]
    NotFinite {
        /// The row (1-based).
        item: usize,
        /// The value.
        value: f32,
    },
    /// A time offset out of range.
    #[error("item {item}: time_offset {offset} s (allowed: 0 to {MAX_TIME_OFFSET} s)")]
    TimeOffset {
        /// The row (1-based).
        item: usize,
        /// The offset.
        offset: f32,
    },
    /// A seed out of range or not whole.
    #[error("item {item}: seed {seed} (allowed: a whole number from 0 to {MAX_SEED})")]
    Seed {
        /// The row (1-based).
        item: usize,
        /// The seed.
        seed: f32,
    },
    /// `crowd.only` without rows.
    #[error("needs crowd.instances: a part of a crowd is some of its rows")]
    PartWithoutRows,
    /// `crowd.only` not a range of the rows.
    #[error(
        "[{first}, {last}] is not a range of the rows (allowed: 1 <= first <= last <= {rows})"
    )]
    NotARange {
        /// First row.
        first: u32,
        /// Last row.
        last: u32,
        /// The number of rows.
        rows: usize,
    },
    /// `crowd.only` not two numbers.
    #[error("needs 2 numbers [first, last], found {found} (allowed: rows 1 to {rows})")]
    OnlyLength {
        /// How many numbers it has.
        found: usize,
        /// The number of rows.
        rows: usize,
    },
    /// A crowd of the studio's body.
    #[error(
        "instances are the mannequin character: a [shot] body (and hair \
         simulated on it) is one character in shot space; leave crowd.instances empty"
    )]
    ShotBody,
}

/// Why the hair stage failed.
#[derive(Debug, thiserror::Error)]
pub enum HairError {
    /// `groom.scalp = "mesh"` and a `[shot]` body both give the head.
    #[error(
        "hair: groom.scalp = \"mesh\" and a [shot] body both give the head: the hair grows on \
         the body's scalp (shot.scalp_subset); leave groom.scalp at \"sphere\""
    )]
    MeshScalpWithBody,
    /// The hair simulated elsewhere cannot be the shot's.
    #[error("hair: {0}")]
    Given(#[from] GivenHairError),
    /// `[crowd]` cannot be laid out (a row, `crowd.only`, a `[shot]` body).
    #[error("hair: {0}")]
    Crowd(#[from] CrowdError),
    /// A checkpoint whose rods and roots differ in number.
    #[error("hair: checkpoint holds {rods} rods but {roots} roots")]
    CheckpointRoots {
        /// Rods held.
        rods: usize,
        /// Roots held.
        roots: usize,
    },
    /// A checkpoint of another number of characters than the scene's crowd.
    #[error("hair: the checkpoint holds {held} characters' hair, the scene has {scene}")]
    CheckpointCharacters {
        /// Characters' hair held.
        held: usize,
        /// Characters the scene runs.
        scene: usize,
    },
    /// A crowd rebuilt from a checkpoint asked for more states than it
    /// holds (not expected: the counts are checked first).
    #[error("hair: no state")]
    NoCheckpointState,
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
    /// Whether the scene cannot be set up (the user's to fix: files,
    /// keyframes, the groom, the crowd), rather than the run failing.
    pub fn is_setup(&self) -> bool {
        if let HairError::Crowd(CrowdError::Character(e)) = self {
            return e.is_setup();
        }
        matches!(
            self,
            HairError::MeshScalpWithBody
                | HairError::Given(_)
                | HairError::Crowd(_)
                | HairError::CheckpointRoots { .. }
                | HairError::CheckpointCharacters { .. }
                | HairError::NoCheckpointState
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

    #[test]
    fn the_typed_setup_errors_keep_their_text_and_are_the_users() {
        let cases = [
            (
                HairError::MeshScalpWithBody,
                "hair: groom.scalp = \"mesh\" and a [shot] body both give the head: the hair \
                 grows on the body's scalp (shot.scalp_subset); leave groom.scalp at \"sphere\"",
            ),
            (
                GivenHairError::AndGroom {
                    key: "shot.hair_obj_sequence",
                }
                .into(),
                "hair: shot.groom_curves is a groom for firehair to simulate and \
                 shot.hair_obj_sequence is hair simulated elsewhere: set one",
            ),
            (
                GivenHairError::WithoutBody {
                    key: "shot.hair_curves",
                }
                .into(),
                "hair: shot.hair_curves is hair simulated on the studio's character: the shot \
                 needs that body too (shot.usd_file or shot.obj_sequence)",
            ),
            (
                HairError::CheckpointRoots { rods: 3, roots: 2 },
                "hair: checkpoint holds 3 rods but 2 roots",
            ),
            (
                HairError::CheckpointCharacters { held: 1, scene: 2 },
                "hair: the checkpoint holds 1 characters' hair, the scene has 2",
            ),
            (
                crate::body::BodyError::TwoBodies.into(),
                "hair: shot.usd_file and shot.obj_sequence both name a body: set one",
            ),
            (
                CrowdError::RowLength { item: 2, found: 4 }.into(),
                "hair: item 2: needs 5 numbers [x, z, heading, time_offset, seed], found 4",
            ),
            (
                CrowdError::TimeOffset {
                    item: 1,
                    offset: 61.0,
                }
                .into(),
                "hair: item 1: time_offset 61 s (allowed: 0 to 60 s)",
            ),
        ];
        for (e, text) in cases {
            assert_eq!(e.to_string(), text);
            assert!(e.is_setup(), "{e}");
        }
        // A crowd's instance that failed to run is not the scene's fault.
        let stopped = HairError::from(CrowdError::Character(Box::new(HairError::Stopped)));
        assert!(!stopped.is_setup());
    }
}
