//! Reads the body from a USD stage with the pure-Rust `openusd` crate: the
//! `Mesh` prim's polygons and scalp `GeomSubset`, and its motion at every
//! shot frame, either time-sampled points (a baked cache) or UsdSkel linear
//! blend skinning (Skeleton + SkelAnimation + per-vertex joint influences).
//!
//! A composed stage is not `Send`, so everything the shot needs is read here,
//! once: the polygons, the rest points and influences, and per shot frame
//! either the points (a cache) or the skinning transforms (a rig; points are
//! skinned when a frame is asked for). Values at a frame's time code are
//! resolved by the stage (linear interpolation between samples, slerp for
//! rotations). Points land in shot space: world transform applied, then
//! `metersPerUnit` and `upAxis` (Z up turns to Y up, `(x, y, z)` →
//! `(x, z, −y)`).
//!
//! Skinning follows UsdSkel: joint-local transforms `S·R·T` (row vectors),
//! composed down the joint hierarchy into skeleton space, taken to the world
//! by the Skeleton prim's transform, times the inverse bind transforms; each
//! point, after `geomBindTransform`, is the weighted sum of its joints'
//! transforms of it. The mesh's own transform is not applied to skinned
//! points (the skeleton places them), as in Pixar's `UsdSkelBakeSkinning`.
//!
//! ```no_run
//! use firehair::body::{usd_stage, ShotParameters};
//! let shot = ShotParameters { usd_file: "walker.usdc".into(), ..Default::default() };
//! let body = usd_stage::read(&shot, 24.0, 0..=49).unwrap();
//! assert!(body.topology.triangles.len() > 0);
//! ```

use std::ops::RangeInclusive;

use glam::Vec3;
use openusd::schemas::geom::{Mesh, PointBased};
use openusd::schemas::skel::{
    AnimMapper, SkelAnimQuery, SkelBindingAPI, Skeleton, SkeletonResolver, SkinningResolver,
};
use openusd::usd::{Prim, SchemaBase, Stage, TimeCode};
use openusd::{gf, sdf};

use super::mesh::Topology;
use super::parameters::ShotParameters;
use super::usd_read::{apply, int_array, local_to_world, points_of, At, OpenStage};
pub use super::usd_read::{stage_units, StageUnits};
use super::{BodyError, BodyRead, Deformer, MAX_BODY_POINTS, MAX_SAMPLED_POINTS};

/// Reads the body of `shot.usd_file` at shot frames `frames` of a shot at
/// `fps` frames per second.
pub fn read(
    shot: &ShotParameters,
    fps: f32,
    frames: RangeInclusive<i64>,
) -> Result<BodyRead, BodyError> {
    let file = shot.usd_file.as_str();
    let file_err = |message: String| BodyError::file(file, message);
    let open = OpenStage::open(shot, "shot.usd_file", fps)?;
    let (stage, units) = (&open.stage, open.units);
    let time_code = |f: i64| open.time_code(f);
    let path = match shot.body_prim.as_str() {
        "" => find_body(stage, &shot.scalp_subset).map_err(|e| file_err(e.to_string()))?,
        p => p.to_string(),
    };
    let at = At {
        file,
        prim: path.clone(),
    };
    let sdf_path = sdf::Path::new(&path).map_err(|e| at.err(format!("not a prim path: {e}")))?;
    let prim = stage.prim(sdf_path.clone());
    if !at.usd("cannot read the prim", prim.is_valid())? {
        return Err(
            at.err("no such prim in the stage (set shot.body_prim to the body Mesh's path)")
        );
    }
    let mesh = match at.usd("cannot read the prim", Mesh::get(stage, sdf_path.clone()))? {
        Some(m) => m,
        None => {
            let ty = at.usd("cannot read the prim", prim.type_name())?;
            let ty = ty.map_or("typeless prim".to_string(), |t| t.as_str().to_string());
            return Err(at.err(format!("is a {ty}, not a Mesh")));
        }
    };
    let counts = int_array(
        &at,
        "faceVertexCounts",
        mesh.face_vertex_counts_attr().get::<sdf::Value>(),
    )?;
    let indices = int_array(
        &at,
        "faceVertexIndices",
        mesh.face_vertex_indices_attr().get::<sdf::Value>(),
    )?;
    let rest = rest_points(&at, &mesh, time_code(*frames.start()))?;
    if rest.len() > MAX_BODY_POINTS {
        return Err(at.err(format!(
            "has {} points, over the limit of {MAX_BODY_POINTS} (firehair::body::MAX_BODY_POINTS)",
            rest.len()
        )));
    }
    let topology = Topology::from_polygons(&counts, &indices, rest.len())
        .map_err(|e| at.err(e.to_string()))?;
    let scalp_faces = match scalp_primvar(
        &at,
        &prim,
        &shot.scalp_subset,
        &counts,
        &indices,
        rest.len(),
    )? {
        Some(faces) => faces,
        None => scalp_subset(&at, &prim, &shot.scalp_subset, topology.face_count())?,
    };
    let deformer = match at.usd(
        "cannot read the skeleton binding",
        SkelBindingAPI::get(stage, sdf_path.clone()),
    )? {
        Some(binding)
            if at
                .usd("skel:skeleton", binding.inherited_skeleton())?
                .is_some() =>
        {
            skinned(
                stage,
                &at,
                &binding,
                &rest,
                units,
                frames.clone().map(time_code),
            )?
        }
        _ => sampled(&at, &mesh, rest.len(), units, frames.clone().map(time_code))?,
    };
    let root = sdf_path
        .as_str()
        .split('/')
        .find(|c| !c.is_empty())
        .map_or(path.clone(), |c| format!("/{c}"));
    Ok(BodyRead {
        topology,
        scalp_faces,
        deformer,
        description: format!("{file}:{path}"),
        source: super::BodySource::Usd {
            file: file.to_string(),
            root,
            prim: path.clone(),
            units,
            frame_offset: shot.frame_offset,
        },
    })
}

/// Why no one body mesh is found by its scalp subset.
#[derive(Debug, Clone, PartialEq, Eq, thiserror::Error)]
pub enum FindBodyError {
    /// The stage cannot be walked.
    #[error("cannot read the stage: {0}")]
    Read(String),
    /// No mesh has the subset.
    #[error(
        "no Mesh has a `{subset}` subset (meshes: {meshes}); set shot.body_prim and shot.scalp_subset"
    )]
    None {
        /// The subset's name.
        subset: String,
        /// The stage's meshes, or "none".
        meshes: String,
    },
    /// Several meshes have it.
    #[error("{count} meshes have a `{subset}` subset ({meshes}); set shot.body_prim")]
    Several {
        /// How many.
        count: usize,
        /// The subset's name.
        subset: String,
        /// Those meshes.
        meshes: String,
    },
}

/// The one `Mesh` with a child subset named `subset`.
fn find_body(stage: &Stage, subset: &str) -> Result<String, FindBodyError> {
    let mut meshes = Vec::new();
    stage
        .traverse(openusd::usd::PrimPredicate::DEFAULT, |p| {
            meshes.push(p.clone())
        })
        .map_err(|e| FindBodyError::Read(e.to_string()))?;
    meshes.retain(|p| matches!(Mesh::get(stage, p.clone()), Ok(Some(_))));
    let with: Vec<&sdf::Path> = meshes
        .iter()
        .filter(|p| {
            p.append_path(subset)
                .is_ok_and(|s| stage.prim(s).is_valid().unwrap_or(false))
        })
        .collect();
    match with.as_slice() {
        [one] => Ok(one.as_str().to_string()),
        [] => Err(FindBodyError::None {
            subset: subset.to_string(),
            meshes: match meshes.is_empty() {
                true => "none".to_string(),
                false => meshes
                    .iter()
                    .map(|p| p.as_str())
                    .collect::<Vec<_>>()
                    .join(", "),
            },
        }),
        many => Err(FindBodyError::Several {
            count: many.len(),
            subset: subset.to_string(),
            meshes: many
                .iter()
                .map(|p| p.as_str())
                .collect::<Vec<_>>()
                .join(", "),
        }),
    }
}

/// The mesh's points as authored (default, else at `t`).
fn rest_points(at: &At, mesh: &Mesh, t: TimeCode) -> Result<Vec<[f64; 3]>, BodyError> {
    let attr = mesh.points_attr();
    let v = match at.usd("points", attr.get::<sdf::Value>())? {
        Some(v) => v,
        None => at
            .usd("points", attr.get_at::<sdf::Value>(t))?
            .ok_or_else(|| at.err("has no points"))?,
    };
    let pts = points_of(v).ok_or_else(|| at.err("points is not a point3f[]"))?;
    if let Some(i) = pts.iter().position(|p| !p.iter().all(|c| c.is_finite())) {
        return Err(at.err(format!("point {i} is not finite")));
    }
    Ok(pts)
}

/// Faces marked by the primvar `primvars:<name>` when the mesh has one
/// instead of a subset: per face (`uniform`), a value over ½; per point
/// (`vertex`, `varying`), every point of the face over ½.
fn scalp_primvar(
    at: &At,
    mesh: &Prim,
    name: &str,
    counts: &[i32],
    indices: &[i32],
    points: usize,
) -> Result<Option<Vec<u32>>, BodyError> {
    let attr = mesh.attribute(format!("primvars:{name}").as_str());
    let Some(value) = at.usd("cannot read the scalp primvar", attr.get::<sdf::Value>())? else {
        return Ok(None);
    };
    let pv = format!("primvars:{name}");
    let values: Vec<f64> = match value {
        sdf::Value::FloatVec(v) => v.into_iter().map(f64::from).collect(),
        sdf::Value::DoubleVec(v) => v,
        sdf::Value::HalfVec(v) => v.into_iter().map(|h| h.to_f64()).collect(),
        sdf::Value::IntVec(v) => v.into_iter().map(f64::from).collect(),
        sdf::Value::BoolVec(v) => v.into_iter().map(|b| b as u8 as f64).collect(),
        _ => return Err(at.err(format!("{pv} is not a float, int or bool array"))),
    };
    let interpolation = at
        .usd(&pv, attr.get_metadata::<sdf::Value>("interpolation"))?
        .and_then(|v| v.try_as_token())
        .map_or("constant".to_string(), |t| t.as_str().to_string());
    let mut faces = Vec::new();
    match interpolation.as_str() {
        "uniform" => {
            if values.len() != counts.len() {
                return Err(at.err(format!(
                    "{pv} has {} values for {} faces",
                    values.len(),
                    counts.len()
                )));
            }
            faces.extend((0..counts.len() as u32).filter(|&f| values[f as usize] > 0.5));
        }
        "vertex" | "varying" => {
            if values.len() != points {
                return Err(at.err(format!(
                    "{pv} has {} values for {points} points",
                    values.len()
                )));
            }
            let mut start = 0usize;
            for (f, &n) in counts.iter().enumerate() {
                let poly = &indices[start..start + n.max(0) as usize];
                if poly.iter().all(|&v| values[v as usize] > 0.5) {
                    faces.push(f as u32);
                }
                start += n.max(0) as usize;
            }
        }
        other => {
            return Err(at.err(format!(
                "{pv} is {other:?}: a scalp primvar is per face (uniform) or per point (vertex)"
            )))
        }
    }
    if faces.is_empty() {
        return Err(at.err(format!(
            "{pv} marks no face (values over 0.5 are the scalp)"
        )));
    }
    Ok(Some(faces))
}

/// Face indices of the subset `name` (a face `GeomSubset` child of the mesh).
fn scalp_subset(at: &At, mesh: &Prim, name: &str, faces: usize) -> Result<Vec<u32>, BodyError> {
    let path = mesh
        .path()
        .append_path(name)
        .map_err(|e| at.err(format!("shot.scalp_subset `{name}`: {e}")))?;
    let sub = mesh.stage().prim(path.clone());
    let at = At {
        file: at.file,
        prim: path.as_str().to_string(),
    };
    if !at.usd("cannot read the subset", sub.is_valid())? {
        return Err(at.err("no such GeomSubset: the scalp faces are a face GeomSubset under the body mesh (shot.scalp_subset)"));
    }
    let ty = at.usd("cannot read the subset", sub.type_name())?;
    if ty.as_ref().map(|t| t.as_str()) != Some("GeomSubset") {
        return Err(at.err(format!(
            "is a {}, not a GeomSubset",
            ty.map_or("typeless prim".to_string(), |t| t.as_str().to_string())
        )));
    }
    let element = at.usd(
        "elementType",
        sub.attribute("elementType").get::<sdf::Value>(),
    )?;
    if let Some(t) = element.and_then(|v| v.try_as_token()) {
        if t.as_str() != "face" {
            return Err(at.err(format!(
                "elementType is {:?}; the scalp needs a face subset",
                t.as_str()
            )));
        }
    }
    let idx = int_array(&at, "indices", sub.attribute("indices").get::<sdf::Value>())?;
    if idx.is_empty() {
        return Err(at.err("holds no faces"));
    }
    let mut out = Vec::with_capacity(idx.len());
    for &i in &idx {
        if i < 0 || i as usize >= faces {
            return Err(at.err(format!(
                "face index {i} is out of range (the mesh has {faces} faces)"
            )));
        }
        out.push(i as u32);
    }
    out.sort_unstable();
    out.dedup();
    Ok(out)
}

/// A mesh moved by time-sampled points (or not at all) and its transform.
fn sampled(
    at: &At,
    mesh: &Mesh,
    n: usize,
    units: StageUnits,
    times: impl Iterator<Item = TimeCode>,
) -> Result<Deformer, BodyError> {
    let attr = mesh.points_attr();
    if let Some(samples) = at.usd("points", attr.time_samples())? {
        for (t, v) in &samples {
            let len = points_of(v.clone()).map(|p| p.len());
            if len != Some(n) {
                return Err(at.err(format!(
                    "the topology changes: points at time code {t} has {} entries, the mesh {n}",
                    len.map_or("no point3f".to_string(), |l| l.to_string())
                )));
            }
        }
    }
    let times: Vec<TimeCode> = times.collect();
    if times.len().saturating_mul(n) > MAX_SAMPLED_POINTS {
        return Err(at.err(format!(
            "{} frames of {n} points exceed the limit of {MAX_SAMPLED_POINTS} cached points \
             (firehair::body::MAX_SAMPLED_POINTS): shorten the frame range or bind the mesh to a skeleton",
            times.len()
        )));
    }
    let mut frames = Vec::with_capacity(times.len());
    for t in times {
        let v = at
            .usd("points", attr.get_at::<sdf::Value>(t))?
            .ok_or_else(|| at.err("has no points"))?;
        let pts = points_of(v).ok_or_else(|| at.err("points is not a point3f[]"))?;
        if pts.len() != n {
            return Err(at.err(format!(
                "the topology changes: points at time code {} has {} entries, the mesh {n}",
                t.value(),
                pts.len()
            )));
        }
        let m = local_to_world(at, mesh.prim(), t)?;
        let world: Vec<Vec3> = pts.iter().map(|p| units.to_shot(apply(&m, *p))).collect();
        if let Some(i) = world.iter().position(|p| !p.is_finite()) {
            return Err(at.err(format!(
                "point {i} is not finite at time code {}",
                t.value()
            )));
        }
        frames.push(world);
    }
    Ok(Deformer::Points(frames))
}

/// A mesh skinned by a skeleton: the influences checked, and the skinning
/// transforms of every frame.
fn skinned(
    stage: &Stage,
    at: &At,
    binding: &SkelBindingAPI,
    rest: &[[f64; 3]],
    units: StageUnits,
    times: impl Iterator<Item = TimeCode>,
) -> Result<Deformer, BodyError> {
    let skel_path = at
        .usd("skel:skeleton", binding.inherited_skeleton())?
        .ok_or_else(|| at.err("has no skel:skeleton"))?;
    let skel_at = At {
        file: at.file,
        prim: skel_path.as_str().to_string(),
    };
    let skel = skel_at
        .usd(
            "cannot read the skeleton",
            Skeleton::get(stage, skel_path.clone()),
        )?
        .ok_or_else(|| skel_at.err("skel:skeleton does not point at a Skeleton"))?;
    let resolver = skel_at.usd(
        "cannot read the skeleton",
        SkeletonResolver::from_skeleton(&skel),
    )?;
    let joints = resolver.joint_order().to_vec();
    let nj = joints.len();
    if nj == 0 {
        return Err(skel_at.err("has no joints"));
    }
    if resolver.joint_world_bind_transforms().len() != nj {
        return Err(skel_at.err(format!(
            "bindTransforms has {} entries for {nj} joints",
            resolver.joint_world_bind_transforms().len()
        )));
    }
    let skinning = at.usd(
        "cannot read the joint influences",
        SkinningResolver::from_binding(binding, &joints),
    )?;
    if skinning.is_rigidly_deformed() {
        return Err(at.err(
            "its joint influences are constant (rigid binding): bind the points per vertex, or bake the motion to time-sampled points",
        ));
    }
    check_influences(at, binding, rest.len(), skinning.joint_order_len())?;
    let anim = match at.usd("skel:animationSource", binding.inherited_animation_source())? {
        Some(p) => {
            let anim_at = At {
                file: at.file,
                prim: p.as_str().to_string(),
            };
            Some(
                anim_at
                    .usd("cannot read the animation", SkelAnimQuery::new(stage, p))?
                    .ok_or_else(|| {
                        anim_at.err("skel:animationSource is not a SkelAnimation with joints")
                    })?,
            )
        }
        None => None,
    };
    let rest_local = resolver.rest_pose_local().to_vec();
    if rest_local.len() != nj && anim.is_none() {
        return Err(skel_at.err(format!(
            "restTransforms has {} entries for {nj} joints",
            rest_local.len()
        )));
    }
    let mapper = anim
        .as_ref()
        .map(|a| AnimMapper::new(a.joint_order(), &joints));
    let mut xforms = Vec::new();
    for t in times {
        let local: Vec<gf::Matrix4d> = match (&anim, &mapper) {
            (Some(a), Some(m)) => {
                let l = at.usd(
                    "cannot evaluate the animation",
                    a.compute_joint_local_transforms(stage, t),
                )?;
                (0..nj)
                    .map(|j| match m.source_index(j) {
                        Some(i) if i < l.len() => l[i],
                        _ => rest_local.get(j).copied().unwrap_or(gf::Matrix4d::IDENTITY),
                    })
                    .collect()
            }
            _ => rest_local.clone(),
        };
        let l2w = local_to_world(&skel_at, skel.prim(), t)?;
        xforms.push(resolver.compute_skinning_transforms_from_local(&local, l2w));
    }
    Ok(Deformer::Skinned(Box::new(super::Skinning {
        rest: rest
            .iter()
            .map(|p| gf::vec3f(p[0] as f32, p[1] as f32, p[2] as f32))
            .collect(),
        resolver: skinning,
        xforms,
        units,
    })))
}

/// Joint indices in range and weights summing to one, per vertex.
fn check_influences(
    at: &At,
    binding: &SkelBindingAPI,
    points: usize,
    joints: usize,
) -> Result<(), BodyError> {
    let n = at.usd("elementSize", binding.elements_per_element())?;
    if n < 1 {
        return Err(at.err(format!("primvars:skel:jointIndices elementSize is {n}")));
    }
    let n = n as usize;
    let idx = at.usd("primvars:skel:jointIndices", binding.joint_indices())?;
    let w = at.usd("primvars:skel:jointWeights", binding.joint_weights())?;
    if idx.len() != points * n || w.len() != points * n {
        return Err(at.err(format!(
            "primvars:skel:jointIndices has {} and jointWeights {} entries; {points} points × elementSize {n} = {} needed",
            idx.len(),
            w.len(),
            points * n
        )));
    }
    for v in 0..points {
        let slots = v * n..(v + 1) * n;
        if let Some(&j) = idx[slots.clone()]
            .iter()
            .find(|&&j| j < 0 || j as usize >= joints)
        {
            return Err(at.err(format!(
                "primvars:skel:jointIndices: point {v} uses joint {j}, out of range (0 to {})",
                joints - 1
            )));
        }
        let sum: f32 = w[slots.clone()].iter().sum();
        if (sum - 1.0).abs().is_nan()
            || (sum - 1.0).abs() > 1e-3
            || w[slots].iter().any(|x| !x.is_finite() || *x < 0.0)
        {
            return Err(at.err(format!(
                "primvars:skel:jointWeights: point {v}'s weights sum to {sum}, not 1 (normalise the weights)"
            )));
        }
    }
    Ok(())
}
