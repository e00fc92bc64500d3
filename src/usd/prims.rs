//! The stage's character and camera prims: one character's colliders (or
//! the studio's body, or the head mesh) with time-sampled transforms, and
//! the matrices of poses, colliders and the camera, written into a
//! [`Layer`] by [`super::stage`].
//!
//! ```
//! use firehair::usd::camera_matrix;
//! use glam::Vec3;
//! let m = camera_matrix(Vec3::new(0.0, 1.0, 5.0), Vec3::new(0.0, 1.0, 0.0), Vec3::Y);
//! // The camera looks down its −Z: the look-at point is 5 m in front.
//! assert!(m.inverse().transform_point3(Vec3::new(0.0, 1.0, 0.0)).abs_diff_eq(Vec3::new(0.0, 0.0, -5.0), 1e-5));
//! ```

use glam::{Mat4, Quat, Vec3};

use super::usda::{Layer, Value};
use crate::body::{Body, BodySource};
use crate::files::obj::ObjData;
use crate::hair::character::{Pose, Shape};
use crate::hair::CharacterAtFrames;

/// One character's prims under `name`: its colliders posed on its clock
/// (the head as `head`'s mesh when it has one), or the studio's body.
pub(super) fn character_prims(
    l: &mut Layer,
    name: &str,
    character: &CharacterAtFrames,
    head: Option<&ObjData>,
    frames: &[u32],
) {
    l.open("def Xform", name, &[]);
    if let Some(body) = character.character().body() {
        body_prim(l, body, frames);
    }
    let poses: Vec<Vec<Shape>> = frames.iter().map(|f| character.shapes(*f)).collect();
    for (i, part) in ["Head", "Neck", "Torso"].iter().enumerate() {
        let Some(shape) = poses.first().and_then(|p| p.get(i)) else {
            continue;
        };
        if let (0, Some(obj)) = (i, head) {
            let pose = |f: u32| character.character().pose(character.time(f));
            head_mesh(l, obj, frames, &pose);
            continue;
        }
        let (kind, radius, height) = match *shape {
            Shape::Sphere { radius, .. } => ("Sphere", radius, 0.0),
            Shape::Capsule { a, b, radius } => ("Capsule", radius, (b - a).length()),
        };
        l.open(&format!("def {kind}"), part, &[]);
        l.attribute("double", "radius", &Value::Double(radius as f64));
        let r = Vec3::splat(radius);
        if kind == "Capsule" {
            l.attribute("uniform token", "axis", &Value::token("Y"));
            l.attribute("double", "height", &Value::Double(height as f64));
            let e = Vec3::new(0.0, 0.5 * height, 0.0) + r;
            l.attribute("float3[]", "extent", &Value::vec3s(&[-e, e]));
        } else {
            l.attribute("float3[]", "extent", &Value::vec3s(&[-r, r]));
        }
        let samples: Vec<(f64, Value)> = frames
            .iter()
            .zip(&poses)
            .filter_map(|(f, p)| {
                p.get(i)
                    .map(|s| (*f as f64, Value::Matrix(shape_matrix(s))))
            })
            .collect();
        transform_op(l, Transform::Samples(&samples));
        l.close();
    }
    l.close();
}

/// The transform of a prim: one matrix, or one per time code.
pub(super) enum Transform<'a> {
    Constant(Value),
    Samples(&'a [(f64, Value)]),
}

/// Writes a prim's single `xformOp:transform` and its `xformOpOrder`.
pub(super) fn transform_op(l: &mut Layer, t: Transform<'_>) {
    match t {
        Transform::Constant(m) => l.attribute("matrix4d", "xformOp:transform", &m),
        Transform::Samples(s) => l.time_samples("matrix4d", "xformOp:transform", s),
    }
    l.attribute(
        "uniform token[]",
        "xformOpOrder",
        &Value::tokens(&["xformOp:transform"]),
    );
}

/// `Body`: the studio's character. From a stage, a reference to its
/// top-level prim (the mesh and its rig, composed by the reader: skinning
/// included) under a transform from the stage's units and up axis, its
/// times shifted by `shot.frame_offset`; from an OBJ sequence, a `Mesh` with
/// its points at every frame.
fn body_prim(l: &mut Layer, body: &Body, frames: &[u32]) {
    l.open("def Xform", "Body", &[]);
    match body.source() {
        BodySource::Usd {
            file,
            root,
            units,
            frame_offset,
            ..
        } => {
            transform_op(l, Transform::Constant(Value::Matrix(units.matrix())));
            let asset = std::fs::canonicalize(file)
                .map_or_else(|_| file.clone(), |p| p.display().to_string());
            let name = root.trim_start_matches('/');
            l.open(
                "def",
                name,
                &[(
                    "prepend references",
                    Value::Reference {
                        asset,
                        prim: root.clone(),
                        offset: -(*frame_offset as f64),
                    },
                )],
            );
            l.close();
        }
        BodySource::Obj => {
            l.open("def Mesh", "Mesh", &[]);
            let topo = body.topology();
            let counts = vec![3i64; topo.triangles.len()];
            l.attribute("int[]", "faceVertexCounts", &Value::ints(&counts));
            let indices: Vec<i64> = topo.triangles.iter().flatten().map(|&i| i as i64).collect();
            l.attribute("int[]", "faceVertexIndices", &Value::ints(&indices));
            let samples: Vec<(f64, Value)> = frames
                .iter()
                .map(|&f| (f as f64, Value::vec3s(&body.frame_points(f as i64))))
                .collect();
            l.time_samples("point3f[]", "points", &samples);
            let extents: Vec<(f64, Value)> = frames
                .iter()
                .map(|&f| {
                    let p = body.frame_points(f as i64);
                    let (lo, hi) = p.iter().fold(
                        (Vec3::splat(f32::INFINITY), Vec3::splat(f32::NEG_INFINITY)),
                        |(lo, hi), v| (lo.min(*v), hi.max(*v)),
                    );
                    (f as f64, Value::vec3s(&[lo, hi]))
                })
                .collect();
            l.time_samples("float3[]", "extent", &extents);
            l.attribute("uniform token", "subdivisionScheme", &Value::token("none"));
            l.close();
        }
    }
    l.close();
}

/// `Head` as an `Xform` moved by the head's pose at each frame, holding the
/// OBJ as a static `Mesh` in character space (its triangles as the loader
/// reads them: polygons fan-triangulated).
fn head_mesh(l: &mut Layer, obj: &ObjData, frames: &[u32], pose: &dyn Fn(u32) -> Pose) {
    l.open("def Xform", "Head", &[]);
    let samples: Vec<(f64, Value)> = frames
        .iter()
        .map(|&f| (f as f64, Value::Matrix(pose_matrix(&pose(f)))))
        .collect();
    transform_op(l, Transform::Samples(&samples));
    l.open("def Mesh", "Mesh", &[]);
    let (lo, hi) = obj.vertices.iter().fold(
        (Vec3::splat(f32::INFINITY), Vec3::splat(f32::NEG_INFINITY)),
        |(lo, hi), v| (lo.min(*v), hi.max(*v)),
    );
    let (lo, hi) = if obj.vertices.is_empty() {
        (Vec3::ZERO, Vec3::ZERO)
    } else {
        (lo, hi)
    };
    l.attribute("float3[]", "extent", &Value::vec3s(&[lo, hi]));
    let counts = vec![3i64; obj.triangles.len()];
    l.attribute("int[]", "faceVertexCounts", &Value::ints(&counts));
    let indices: Vec<i64> = obj.triangles.iter().flatten().map(|&i| i as i64).collect();
    l.attribute("int[]", "faceVertexIndices", &Value::ints(&indices));
    l.attribute("point3f[]", "points", &Value::vec3s(&obj.vertices));
    l.attribute("uniform token", "subdivisionScheme", &Value::token("none"));
    l.close();
    l.close();
}

/// The local-to-world matrix of a rigid pose.
pub fn pose_matrix(p: &Pose) -> Mat4 {
    Mat4::from_rotation_translation(p.rotation, p.translation)
}

/// The local-to-world matrix of a collider: a sphere moved to its centre, a
/// capsule (local axis Y, centred) rotated onto a → b and moved to its middle.
pub fn shape_matrix(s: &Shape) -> Mat4 {
    match *s {
        Shape::Sphere { centre, .. } => Mat4::from_translation(centre),
        Shape::Capsule { a, b, .. } => {
            let d = (b - a).normalize_or(Vec3::Y);
            Mat4::from_rotation_translation(Quat::from_rotation_arc(Vec3::Y, d), 0.5 * (a + b))
        }
    }
}

/// A USD camera's local-to-world matrix: it looks down its −Z with +Y up.
pub fn camera_matrix(position: Vec3, look_at: Vec3, up: Vec3) -> Mat4 {
    let forward = (look_at - position).normalize_or(Vec3::NEG_Z);
    let right = forward.cross(up).normalize_or(Vec3::X);
    let up = right.cross(forward);
    Mat4::from_cols(
        right.extend(0.0),
        up.extend(0.0),
        (-forward).extend(0.0),
        position.extend(1.0),
    )
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn capsules_stand_on_their_segment() {
        let (a, b) = (Vec3::new(1.0, 0.0, 0.0), Vec3::new(1.0, 0.0, 2.0));
        let m = shape_matrix(&Shape::Capsule { a, b, radius: 0.1 });
        // The capsule's local ends (0, ±height/2, 0) land on a and b.
        assert!((m.transform_point3(Vec3::new(0.0, -1.0, 0.0)) - a).length() < 1e-6);
        assert!((m.transform_point3(Vec3::new(0.0, 1.0, 0.0)) - b).length() < 1e-6);
        let s = shape_matrix(&Shape::Sphere {
            centre: Vec3::ONE,
            radius: 1.0,
        });
        assert_eq!(s.transform_point3(Vec3::ZERO), Vec3::ONE);
    }

    #[test]
    fn the_camera_looks_down_its_minus_z() {
        let m = camera_matrix(Vec3::new(0.0, 1.0, 5.0), Vec3::new(0.0, 1.0, 0.0), Vec3::Y);
        assert!((m.transform_vector3(Vec3::NEG_Z) - Vec3::NEG_Z).length() < 1e-6);
        assert!((m.transform_vector3(Vec3::Y) - Vec3::Y).length() < 1e-6);
        assert_eq!(m.transform_point3(Vec3::ZERO), Vec3::new(0.0, 1.0, 5.0));
        let side = camera_matrix(Vec3::ZERO, Vec3::X, Vec3::Y);
        assert!((side.transform_vector3(Vec3::NEG_Z) - Vec3::X).length() < 1e-6);
    }
}
