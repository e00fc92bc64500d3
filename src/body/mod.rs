//! The studio's own character: a deforming body mesh brought in from a USD
//! stage ([`usd_stage`]: time-sampled points, or UsdSkel skinning) or an OBJ
//! sequence ([`obj_sequence`]), in place of the built-in mannequin.
//!
//! A [`Body`] knows the mesh at every shot frame (points in shot space:
//! metres, y up) and between frames moves each point linearly, so over one
//! frame interval it is a [`SweptSurface`]: closest points, signed distances
//! and surface velocities at any instant. It serves three users:
//! - the hair, whose roots are bound to scalp triangles at the rest frame
//!   ([`Body::bind`], [`Body::anchor`]) and which collides with the surface;
//! - the fire, whose solid boundary is the surface, moving with its velocity;
//! - the renders, which trace the posed mesh.
//!
//! The rest frame is the shot's start frame (time 0), where the groom is
//! laid. [`Body::pose`] is the best rigid fit of the scalp's motion since
//! then (area-weighted mean of its triangles' turns, centroid travel): the
//! reference motion the hair's damping is measured against.
//!
//! ```no_run
//! use firehair::body::{Body, ShotParameters};
//! let shot = ShotParameters { usd_file: "scenes/usd/walker.usdc".into(), ..Default::default() };
//! let body = Body::load(&shot, 24.0, 1, 48).unwrap();
//! let (surface, s) = body.surface_at(0.5);
//! let c = surface.closest(glam::Vec3::new(0.0, 1.9, 0.4), s).unwrap();
//! assert!(c.distance > 0.0);
//! ```

pub mod curves;
mod error;
pub mod mesh;
pub mod obj_sequence;
pub mod parameters;
pub mod stage_probe;
pub mod strand_curves;
pub mod surface;
pub mod usd_camera;
pub mod usd_curves;
pub mod usd_read;
pub mod usd_stage;

use std::sync::{Arc, Mutex};

use glam::{Quat, Vec3};

use crate::files::regular::RegularFileError;
pub use error::{BodyError, CurveFramesError, ProbeError, UnreadableFile};
use openusd::gf;
use openusd::schemas::skel::SkinningResolver;

pub use parameters::{ShotParameters, UpAxis};
use stage_probe::read_stage;
pub use stage_probe::{load_camera, load_curves, read_stage_unprobed, set_stage_probe, StageProbe};
pub use surface::{Closest, SweptSurface};

use mesh::{Bvh, MeshError, Topology, NONE};

/// Most points a body mesh may have.
pub const MAX_BODY_POINTS: usize = 2_000_000;

/// Most points held for a time-sampled body or an OBJ sequence (frames ×
/// points; 12 bytes each): 50 M points are 600 MB.
pub const MAX_SAMPLED_POINTS: usize = 50_000_000;

/// Farthest a body point may be from the origin along any axis, in metres
/// (a shot within 100 km); strand curves are held to it too.
pub const MAX_COORDINATE: f32 = 1e5;

/// Whether a point is finite and within [`MAX_COORDINATE`] of the origin.
pub fn in_bounds(p: Vec3) -> bool {
    p.is_finite() && p.abs().max_element() <= MAX_COORDINATE
}

/// Frames of points and of surfaces kept ready.
const CACHE_FRAMES: usize = 4;

/// Most scalp triangles the rigid fit of [`Body::pose`] averages (evenly
/// spread over the scalp): the hair asks for the pose several times a
/// substep.
const POSE_TRIANGLES: usize = 64;

/// Refuses a path that is not a regular file (a directory, a FIFO that
/// would block the open, a device), saying what it is
/// ([`crate::files::regular::check`]).
pub(crate) fn check_regular_file(path: &str) -> Result<(), UnreadableFile> {
    match crate::files::regular::check(std::path::Path::new(path)) {
        Err(RegularFileError::Io(e)) => Err(UnreadableFile::Io(e)),
        Err(e) => Err(UnreadableFile::NotRegular(e)),
        Ok(_) => Ok(()),
    }
}

/// Where a body came from, for the output USD stage.
#[derive(Debug, Clone, PartialEq)]
pub enum BodySource {
    /// A stage: the output stage references its top-level prim `root`
    /// (the whole character, rig included), turned into shot space.
    Usd {
        /// The stage file as the scene names it.
        file: String,
        /// The top-level prim holding the body.
        root: String,
        /// The body mesh's prim.
        prim: String,
        /// The stage's units and up axis.
        units: usd_stage::StageUnits,
        /// `shot.frame_offset`.
        frame_offset: f32,
    },
    /// An OBJ sequence (USD cannot reference OBJ: its points are written).
    Obj,
}

/// What a reader hands over: the connectivity, the scalp and the motion.
#[derive(Debug)]
pub struct BodyRead {
    /// The triangles.
    pub topology: Topology,
    /// Polygons (faces) of the scalp.
    pub scalp_faces: Vec<u32>,
    /// The motion.
    pub deformer: Deformer,
    /// `file:prim`, for messages.
    pub description: String,
    /// Where it came from.
    pub source: BodySource,
}

/// A skinned mesh: rest points, influences and per-frame skinning transforms.
#[derive(Debug)]
pub struct Skinning {
    rest: Vec<gf::Vec3f>,
    resolver: SkinningResolver,
    /// Per frame, the skeleton's skinning transforms (to world).
    xforms: Vec<Vec<gf::Matrix4d>>,
    units: usd_stage::StageUnits,
}

/// How the body's points are found at a frame.
#[derive(Debug)]
pub enum Deformer {
    /// Points per frame, already in shot space.
    Points(Vec<Vec<Vec3>>),
    /// Skinned when asked for.
    Skinned(Box<Skinning>),
}

impl Deformer {
    fn frame_count(&self) -> usize {
        match self {
            Deformer::Points(f) => f.len(),
            Deformer::Skinned(s) => s.xforms.len(),
        }
    }

    fn points(&self, k: usize) -> Vec<Vec3> {
        match self {
            Deformer::Points(f) => f[k].clone(),
            Deformer::Skinned(s) => s
                .resolver
                .compute_skinned_points(&s.rest, &s.xforms[k])
                .iter()
                .map(|p| s.units.to_shot([p.x as f64, p.y as f64, p.z as f64]))
                .collect(),
        }
    }
}

/// A root bound to a scalp triangle at the rest frame.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct RootBinding {
    /// The triangle.
    pub triangle: u32,
    /// Barycentric weights on it.
    pub weights: Vec3,
    /// Distance along the triangle's normal (m).
    pub offset: f32,
    /// The root's frame in the triangle's frame.
    pub local: Quat,
}

#[derive(Debug, Default)]
struct Cache {
    points: Vec<(i64, Arc<Vec<Vec3>>)>,
    surfaces: Vec<(i64, Arc<SweptSurface>)>,
}

/// The deforming body of a shot.
#[derive(Debug)]
pub struct Body {
    topology: Arc<Topology>,
    scalp: Vec<u32>,
    deformer: Deformer,
    /// Shot frame of the deformer's frame 0.
    first_frame: i64,
    frame_start: u32,
    fps: f32,
    shape: Bvh,
    description: String,
    source: BodySource,
    /// The scalp triangles of the rigid fit.
    fit: Vec<u32>,
    /// Per fit triangle: rest frame, area, rest centroid.
    scalp_rest: Vec<(Quat, f32, Vec3)>,
    scalp_centroid: Vec3,
    cache: Mutex<Cache>,
}

impl Body {
    /// Reads the body of `shot` for shot frames `frame_start..=frame_end`
    /// at `fps`.
    pub fn load(
        shot: &ShotParameters,
        fps: f32,
        frame_start: u32,
        frame_end: u32,
    ) -> Result<Body, BodyError> {
        if !shot.usd_file.is_empty() && !shot.obj_sequence.is_empty() {
            return Err(BodyError::TwoBodies);
        }
        // A stage holds its values past its samples, so a frame either side
        // is read for the velocities there; an OBJ sequence is read for the
        // shot's frames only (its first and last are held beyond them).
        let (first, read) = if !shot.usd_file.is_empty() {
            let first = frame_start as i64 - 1;
            let read = read_stage(shot, fps, first, frame_end as i64 + 1)?;
            (first, read)
        } else {
            let first = frame_start as i64;
            (first, obj_sequence::read(shot, first..=frame_end as i64)?)
        };
        Body::new(read, first, frame_start, fps)
    }

    /// The body of a reader's result whose frame 0 is shot frame `first_frame`.
    pub fn new(
        read: BodyRead,
        first_frame: i64,
        frame_start: u32,
        fps: f32,
    ) -> Result<Body, BodyError> {
        let BodyRead {
            topology,
            scalp_faces,
            deformer,
            description,
            source,
        } = read;
        if deformer.frame_count() == 0 {
            return Err(BodyError::NoFrames { body: description });
        }
        let setup = |message: String| match &source {
            BodySource::Usd { file, prim, .. } => BodyError::Stage {
                file: file.clone(),
                prim: prim.clone(),
                message,
            },
            BodySource::Obj => BodyError::File {
                key: "shot.obj_sequence",
                file: description.clone(),
                message,
            },
        };
        let mut scalp = Vec::new();
        for &f in &scalp_faces {
            scalp.extend(topology.triangles_of_face(f as usize).map(|k| k as u32));
        }
        check_scalp(&topology, &scalp).map_err(|e| setup(e.to_string()))?;
        // Finite but absurd points (a corrupt value of 1e30) overflow every
        // squared distance: refused for every frame the shot reads.
        for k in 0..deformer.frame_count() {
            let points = deformer.points(k);
            if let Some((i, p)) = points.iter().enumerate().find(|(_, p)| !in_bounds(**p)) {
                return Err(setup(format!(
                    "at shot frame {}, point {i} is at {p} m: over the limit of {MAX_COORDINATE} m \
                     from the origin (firehair::body::MAX_COORDINATE)",
                    first_frame + k as i64
                )));
            }
        }
        let topology = Arc::new(topology);
        let rest_index =
            (frame_start as i64 - first_frame).clamp(0, deformer.frame_count() as i64 - 1);
        let rest = deformer.points(rest_index as usize);
        let boxes: Vec<_> = topology
            .triangles
            .iter()
            .map(|t| {
                let [a, b, c] = t.map(|v| rest[v as usize]);
                (a.min(b).min(c), a.max(b).max(c))
            })
            .collect();
        let shape = Bvh::build(&boxes);
        let rest = Arc::new(rest);
        let still = SweptSurface::new(
            topology.clone(),
            Some(&shape),
            rest.clone(),
            rest.clone(),
            1.0,
        );
        let stride = scalp.len().div_ceil(POSE_TRIANGLES).max(1);
        let fit: Vec<u32> = scalp.iter().step_by(stride).copied().collect();
        let mut scalp_rest = Vec::with_capacity(fit.len());
        let (mut sum, mut area_sum) = (Vec3::ZERO, 0.0f32);
        for &k in &fit {
            let [a, b, c] = still.triangle(k, 0.0);
            let area = 0.5 * (b - a).cross(c - a).length();
            let centre = (a + b + c) / 3.0;
            scalp_rest.push((still.triangle_frame(k, 0.0), area, centre));
            sum += centre * area;
            area_sum += area;
        }
        if area_sum.is_nan() || area_sum <= 0.0 {
            return Err(setup("the scalp faces have no area".into()));
        }
        Ok(Body {
            topology,
            scalp,
            fit,
            deformer,
            first_frame,
            frame_start,
            fps,
            shape,
            description,
            source,
            scalp_rest,
            scalp_centroid: sum / area_sum,
            cache: Mutex::new(Cache::default()),
        })
    }

    /// `file:prim` (or the OBJ pattern), for messages.
    pub fn description(&self) -> &str {
        &self.description
    }

    /// Where the body came from.
    pub fn source(&self) -> &BodySource {
        &self.source
    }

    /// The connectivity.
    pub fn topology(&self) -> &Arc<Topology> {
        &self.topology
    }

    /// The scalp's triangles.
    pub fn scalp_triangles(&self) -> &[u32] {
        &self.scalp
    }

    /// The points at shot frame `frame` (held before the first and after
    /// the last frame read).
    pub fn frame_points(&self, frame: i64) -> Arc<Vec<Vec3>> {
        let k = (frame - self.first_frame).clamp(0, self.deformer.frame_count() as i64 - 1);
        let mut cache = self.cache.lock().unwrap_or_else(|e| e.into_inner());
        if let Some((_, p)) = cache.points.iter().find(|(f, _)| *f == k) {
            return p.clone();
        }
        let p = Arc::new(self.deformer.points(k as usize));
        if cache.points.len() >= CACHE_FRAMES {
            cache.points.remove(0);
        }
        cache.points.push((k, p.clone()));
        p
    }

    /// The surface over the frame interval holding time `t` (s) and the
    /// fraction `s` of that interval at `t`: an instant on a frame is the end
    /// of the interval leading to it (time 0, the start of the first).
    pub fn surface_at(&self, t: f32) -> (Arc<SweptSurface>, f32) {
        let x = t as f64 * self.fps as f64;
        let i0 = if x <= 0.0 {
            x.floor() as i64
        } else {
            x.ceil() as i64 - 1
        };
        let s = (x - i0 as f64) as f32;
        let f0 = self.frame_start as i64 + i0;
        {
            let cache = self.cache.lock().unwrap_or_else(|e| e.into_inner());
            if let Some((_, sf)) = cache.surfaces.iter().find(|(f, _)| *f == f0) {
                return (sf.clone(), s);
            }
        }
        let (a, b) = (self.frame_points(f0), self.frame_points(f0 + 1));
        let sf = Arc::new(SweptSurface::new(
            self.topology.clone(),
            Some(&self.shape),
            a,
            b,
            1.0 / self.fps,
        ));
        let mut cache = self.cache.lock().unwrap_or_else(|e| e.into_inner());
        if cache.surfaces.len() >= CACHE_FRAMES {
            cache.surfaces.remove(0);
        }
        cache.surfaces.push((f0, sf.clone()));
        (sf, s)
    }

    /// Every point at time `t`.
    pub fn points_at(&self, t: f32) -> Vec<Vec3> {
        let (sf, s) = self.surface_at(t);
        sf.points(s)
    }

    /// The scalp's rigid motion since the rest frame at `t`: `(rotation,
    /// translation)` with `world = translation + rotation · rest`.
    pub fn pose(&self, t: f32) -> (Quat, Vec3) {
        let (sf, s) = self.surface_at(t);
        let mut q = glam::Vec4::ZERO;
        let (mut centre, mut area_sum) = (Vec3::ZERO, 0.0);
        let mut first: Option<glam::Vec4> = None;
        for (&k, &(rest, area, _)) in self.fit.iter().zip(&self.scalp_rest) {
            let turn = sf.triangle_frame(k, s) * rest.inverse();
            let mut v = glam::Vec4::from(turn);
            let f = *first.get_or_insert(v);
            if v.dot(f) < 0.0 {
                v = -v;
            }
            q += v * area;
            let [a, b, c] = sf.triangle(k, s);
            centre += (a + b + c) / 3.0 * area;
            area_sum += area;
        }
        let rotation = Quat::from_vec4(q).normalize();
        let rotation = if rotation.is_finite() {
            rotation
        } else {
            Quat::IDENTITY
        };
        let centre = centre / area_sum;
        (rotation, centre - rotation * self.scalp_centroid)
    }

    /// Binds a root at `p` with frame `frame` (rest frame, shot space) to
    /// the nearest scalp-side triangle of the body.
    pub fn bind(&self, p: Vec3, frame: Quat) -> RootBinding {
        let (sf, s) = self.surface_at(0.0);
        let c = sf
            .closest(p, s)
            .expect("a body has triangles (checked at load)");
        let n = sf.face_normal(c.triangle, s);
        RootBinding {
            triangle: c.triangle,
            weights: c.weights,
            offset: (p - c.point).dot(n),
            local: sf.triangle_frame(c.triangle, s).inverse() * frame,
        }
    }

    /// Where a bound root is on `surface` at `s`: its position and frame.
    pub fn anchor(surface: &SweptSurface, s: f32, b: &RootBinding) -> (Vec3, Quat) {
        let [p0, p1, p2] = surface.triangle(b.triangle, s);
        let n = surface.face_normal(b.triangle, s);
        let p = p0 * b.weights.x + p1 * b.weights.y + p2 * b.weights.z + n * b.offset;
        (
            p,
            (surface.triangle_frame(b.triangle, s) * b.local).normalize(),
        )
    }

    /// The shot frame of the rest pose: the start frame, time 0.
    pub fn rest_frame(&self) -> i64 {
        self.frame_start as i64
    }

    /// The rest frame's vertex normals (area-weighted), for grooming.
    pub fn rest_normals(&self) -> Vec<Vec3> {
        let rest = self.frame_points(self.rest_frame());
        let mut n = vec![Vec3::ZERO; rest.len()];
        for t in &self.topology.triangles {
            let [a, b, c] = t.map(|v| rest[v as usize]);
            let f = (b - a).cross(c - a);
            for &v in t {
                n[v as usize] += f;
            }
        }
        n.iter().map(|v| v.normalize_or_zero()).collect()
    }
}

/// The scalp must be a manifold patch on a body closed around it: every
/// edge of a scalp triangle has exactly one triangle across it.
fn check_scalp(topology: &Topology, scalp: &[u32]) -> Result<(), MeshError> {
    if scalp.is_empty() {
        return Err(MeshError::NoScalpFaces);
    }
    for &k in scalp {
        if let Some(e) = topology.across[k as usize].iter().position(|&o| o == NONE) {
            let t = topology.triangles[k as usize];
            let face = topology.face_triangles.partition_point(|&f| f <= k) - 1;
            return Err(MeshError::OpenScalp {
                a: t[e],
                b: t[(e + 1) % 3],
                face,
                across: if topology.non_manifold_edges > 0 {
                    "no single"
                } else {
                    "no"
                },
            });
        }
    }
    Ok(())
}
