//! The character in the render: the head (the sphere, or the scene's head
//! mesh, [`super::mesh_head`]) and the neck and torso capsules ([`Shape`])
//! ray-traced exactly and drawn as a dark Lambert surface (albedo
//! `character_color`, light from `light_direction` plus `character_ambient`)
//! that hides the fire behind it. A [`Figure`] is what one frame draws;
//! [`FigureAtFrames`] poses it at a cache's frames, its mesh loaded once.
//!
//! Ray–sphere: the smaller root of `|o + t d − c|² = r²`. Ray–capsule: the
//! capsule is the union of a cylinder of radius `r` around segment a–b and
//! the spheres of radius `r` at a and b, so its first hit is the nearest of
//! the cylinder's entry where it lies between the ends and the two spheres'
//! entries (the closed form of I. Quilez, *Capsule – intersection*, 2013,
//! split into its parts so a ray along the axis needs no special case).
//! Only entries at `t ≥ 0` count: a camera inside a shape does not see it.
//!
//! Coverage is found from four rotated-grid sub-pixel rays (the shapes are
//! cheap), so the silhouette is anti-aliased while the fire uses the pixel's
//! centre ray, which the marcher stops at the centre ray's hit.
//!
//! ```
//! use firehair::hair::character::Shape;
//! use firehair::render::character::first_hit;
//! use glam::Vec3;
//! let head = Shape::Sphere { centre: Vec3::new(0.0, 0.0, -5.0), radius: 1.0 };
//! let hit = first_hit(&[head], Vec3::ZERO, Vec3::NEG_Z).unwrap();
//! assert!((hit.t - 4.0).abs() < 1e-5 && hit.normal == Vec3::Z);
//! ```

use std::path::Path;

use glam::{Vec3, Vec4};

use super::camera::Camera;
use super::mesh_head::{MeshHead, MeshHeadError};
use super::RenderParameters;
use crate::body::mesh::Topology;
use crate::files::obj::{ObjData, ObjFileError};
use crate::hair::character::{Pose, Shape};
use crate::hair::crowd::{characters_at_frames, CrowdError};
use crate::hair::parameters::Scalp;
use crate::hair::{CharacterAtFrames, CrowdParameters, GroomParameters, HairSections};

/// Where a ray first meets the character.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Hit {
    /// Distance along the (unit) ray, m.
    pub t: f32,
    /// Outward unit normal at the hit.
    pub normal: Vec3,
}

/// Entry distance `t ≥ 0` of the ray `o + t d` (`d` unit) into a sphere.
pub fn ray_sphere(o: Vec3, d: Vec3, centre: Vec3, radius: f32) -> Option<f32> {
    let oc = o - centre;
    let b = oc.dot(d);
    let c = oc.length_squared() - radius * radius;
    let h = b * b - c;
    if h < 0.0 {
        return None;
    }
    let t = -b - h.sqrt();
    (t >= 0.0).then_some(t)
}

/// Entry distance `t ≥ 0` of the ray `o + t d` (`d` unit) into the capsule
/// of radius `radius` around segment `a`–`b`.
pub fn ray_capsule(o: Vec3, d: Vec3, a: Vec3, b: Vec3, radius: f32) -> Option<f32> {
    let ba = b - a;
    let baba = ba.length_squared();
    let mut best = ray_sphere(o, d, a, radius);
    let mut keep = |t: Option<f32>| {
        if let Some(t) = t {
            if best.map_or(true, |b| t < b) {
                best = Some(t);
            }
        }
    };
    keep(ray_sphere(o, d, b, radius));
    if baba > 1e-12 {
        // Infinite cylinder: |(oa + t d) − ((oa + t d)·ba) ba / |ba|²|² = r², times |ba|².
        let oa = o - a;
        let bard = ba.dot(d);
        let baoa = ba.dot(oa);
        let qa = baba - bard * bard;
        let qb = baba * oa.dot(d) - baoa * bard;
        let qc = baba * oa.length_squared() - baoa * baoa - radius * radius * baba;
        let h = qb * qb - qa * qc;
        if qa > 1e-12 && h >= 0.0 {
            let t = (-qb - h.sqrt()) / qa;
            let y = baoa + t * bard; // projection on the axis, times |ba|
            if t >= 0.0 && y > 0.0 && y < baba {
                keep(Some(t));
            }
        }
    }
    best
}

/// The nearest hit of the ray `o + t d` (`d` unit) with any of `shapes`.
pub fn first_hit(shapes: &[Shape], o: Vec3, d: Vec3) -> Option<Hit> {
    let mut best: Option<(f32, &Shape)> = None;
    for s in shapes {
        let t = match *s {
            Shape::Sphere { centre, radius } => ray_sphere(o, d, centre, radius),
            Shape::Capsule { a, b, radius } => ray_capsule(o, d, a, b, radius),
        };
        if let Some(t) = t {
            if best.map_or(true, |(b, _)| t < b) {
                best = Some((t, s));
            }
        }
    }
    best.map(|(t, s)| Hit {
        t,
        normal: s.normal(o + d * t),
    })
}

/// The character as one frame draws it: the analytic shapes and, for a mesh
/// head, the mesh placed by the head's pose (the head sphere then left out).
#[derive(Debug, Clone, Default)]
pub struct Figure<'a> {
    /// Spheres and capsules (world space).
    pub shapes: Vec<Shape>,
    /// The head mesh (character space) and the pose that puts it in the
    /// world, once per character (a crowd has several).
    pub heads: Vec<(&'a MeshHead, Pose)>,
    /// The studio's body at this frame (shot space).
    pub body: Option<MeshHead>,
}

impl Figure<'_> {
    /// The figure of `shapes` alone.
    pub fn of_shapes(shapes: &[Shape]) -> Figure<'static> {
        Figure {
            shapes: shapes.to_vec(),
            heads: Vec::new(),
            body: None,
        }
    }

    /// Whether there is nothing to draw.
    pub fn is_empty(&self) -> bool {
        self.shapes.is_empty() && self.heads.is_empty() && self.body.is_none()
    }

    /// The nearest hit of the ray `o + t d` (`d` unit) with the shapes or the mesh.
    pub fn first_hit(&self, o: Vec3, d: Vec3) -> Option<Hit> {
        let mut best = first_hit(&self.shapes, o, d);
        for (mesh, pose) in &self.heads {
            if let Some((t, normal)) = mesh.hit(pose, o, d) {
                if best.map_or(true, |b| t < b.t) {
                    best = Some(Hit { t, normal });
                }
            }
        }
        if let Some(mesh) = &self.body {
            if let Some((t, normal)) = mesh.hit_local(o, d) {
                if best.map_or(true, |b| t < b.t) {
                    best = Some(Hit { t, normal });
                }
            }
        }
        best
    }
}

/// The OBJ file the render and the USD stage draw as the head: `groom.mesh`
/// when `groom.scalp = "mesh"` (the hair grows on it, whether or not it
/// also collides), else none (the head sphere).
pub fn head_mesh_file(groom: &GroomParameters) -> Option<&Path> {
    (groom.scalp == Scalp::Mesh && !groom.mesh.is_empty()).then(|| Path::new(&groom.mesh))
}

/// Why a scene's figure cannot be drawn.
#[derive(Debug, thiserror::Error)]
pub enum FigureError {
    /// The head mesh cannot be read.
    #[error("groom.mesh: {0}")]
    MeshFile(#[from] ObjFileError),
    /// The head mesh cannot be drawn.
    #[error("groom.mesh: {mesh}: {error}")]
    Mesh {
        /// The mesh file.
        mesh: String,
        /// Why.
        error: MeshHeadError,
    },
    /// The characters (the crowd's instances) cannot be set up.
    #[error(transparent)]
    Characters(#[from] CrowdError),
}

/// The character of a scene at the frames of its cache, as the render draws
/// it: [`CharacterAtFrames`] (one per instance of a crowd) and, for a mesh
/// head, the traced mesh.
#[derive(Debug)]
pub struct FigureAtFrames {
    at: Vec<CharacterAtFrames>,
    head: Option<MeshHead>,
}

impl FigureAtFrames {
    /// The character (or every character of `crowd`) of a scene's hair
    /// `sections`, its head mesh read and prepared once.
    pub fn new(sections: HairSections, crowd: &CrowdParameters) -> Result<Self, FigureError> {
        let head = match head_mesh_file(sections.groom) {
            Some(path) => {
                let obj = ObjData::load(path)?;
                Some(
                    MeshHead::new(&obj.vertices, &obj.triangles).map_err(|error| {
                        FigureError::Mesh {
                            mesh: path.display().to_string(),
                            error,
                        }
                    })?,
                )
            }
            None => None,
        };
        Ok(Self {
            at: characters_at_frames(sections, crowd)?,
            head,
        })
    }

    /// The (first) character and its clock.
    pub fn character(&self) -> &CharacterAtFrames {
        &self.at[0]
    }

    /// The head mesh, when the head is one.
    pub fn head_mesh(&self) -> Option<&MeshHead> {
        self.head.as_ref()
    }

    /// What frame `frame` draws: each character's head sphere (or the mesh
    /// at the frame's pose), neck and torso.
    pub fn figure(&self, frame: u32) -> Figure<'_> {
        if let Some(body) = self.at[0].character().body() {
            return Figure {
                shapes: Vec::new(),
                heads: Vec::new(),
                body: traced_body(&body.frame_points(frame as i64), body.topology()),
            };
        }
        let mut figure = Figure::default();
        for at in &self.at {
            let mut shapes = at.shapes(frame);
            if let Some(m) = &self.head {
                // The colliders list the head sphere first.
                shapes.remove(0);
                figure.heads.push((m, at.character().pose(at.time(frame))));
            }
            figure.shapes.extend(shapes);
        }
        figure
    }
}

/// The studio's body with `points` (shot space) ready to be traced; `None`
/// only for a body without a triangle with an area, which reading refuses.
pub fn traced_body(points: &[Vec3], topology: &Topology) -> Option<MeshHead> {
    let tris: Vec<[usize; 3]> = topology
        .triangles
        .iter()
        .map(|t| t.map(|v| v as usize))
        .collect();
    MeshHead::new(points, &tris).ok()
}

/// Radiance of the character's surface with normal `n`: albedo ×
/// light colour × (max(0, n·l) + ambient).
pub fn shade(p: &RenderParameters, n: Vec3) -> Vec3 {
    let l = p.light_direction.normalize_or_zero();
    p.character_color * p.light_color * (n.dot(l).max(0.0) + p.character_ambient)
}

/// Rotated-grid sub-pixel offsets (pixels from the pixel's corner).
const SUBPIXELS: [(f32, f32); 4] = [
    (0.375, 0.125),
    (0.875, 0.375),
    (0.625, 0.875),
    (0.125, 0.625),
];

/// One pixel of the character: the centre ray's hit (where the fire's march
/// stops) and the layer's premultiplied RGBA (coverage of four sub-pixel rays).
pub fn pixel(
    cam: &Camera,
    p: &RenderParameters,
    figure: &Figure,
    x: u32,
    y: u32,
) -> (Option<Hit>, Vec4) {
    pixel_with_hits(cam, p, figure, x, y, |_| {})
}

/// As [`pixel`], also handing each sub-pixel ray's hit point (world) to
/// `hit`, in a fixed order (the depth and motion layers, [`super::aov`]).
pub fn pixel_with_hits(
    cam: &Camera,
    p: &RenderParameters,
    figure: &Figure,
    x: u32,
    y: u32,
    mut hit: impl FnMut(Vec3),
) -> (Option<Hit>, Vec4) {
    let (fx, fy) = (x as f32, y as f32);
    let centre = figure.first_hit(cam.position, cam.direction(fx + 0.5, fy + 0.5));
    let mut sum = Vec4::ZERO;
    for (sx, sy) in SUBPIXELS {
        let d = cam.direction(fx + sx, fy + sy);
        if let Some(h) = figure.first_hit(cam.position, d) {
            sum += shade(p, h.normal).extend(1.0);
            hit(cam.position + d * h.t);
        }
    }
    (centre, sum / SUBPIXELS.len() as f32)
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn sphere_hit_at_the_analytic_distance() {
        // Centre 3 m away and 0.6 m off the ray: t = 3·cos − sqrt(r² − (3·sin)²) with sin = 0.2.
        let c = Vec3::new(0.6, 0.0, -3.0 * (1.0f32 - 0.04).sqrt());
        let t = ray_sphere(Vec3::ZERO, Vec3::NEG_Z, c, 1.0).unwrap();
        let want = 3.0 * 0.96f32.sqrt() - (1.0f32 - 0.36).sqrt();
        assert!((t - want).abs() < 1e-5, "{t} vs {want}");
        assert_eq!(ray_sphere(Vec3::ZERO, Vec3::Z, c, 1.0), None); // behind the camera
        assert_eq!(ray_sphere(Vec3::ZERO, Vec3::NEG_Z, c * 2.0, 1.0), None); // misses
    }

    #[test]
    fn capsule_hits_its_side_and_its_caps() {
        let (a, b) = (Vec3::new(0.0, -1.0, -5.0), Vec3::new(0.0, 1.0, -5.0));
        let o = Vec3::ZERO;
        // Side: the cylinder's surface at z = −4.5.
        let t = ray_capsule(o, Vec3::NEG_Z, a, b, 0.5).unwrap();
        assert!((t - 4.5).abs() < 1e-5, "{t}");
        // Along the axis from above: the cap at y = 1.5.
        let t = ray_capsule(Vec3::new(0.0, 4.0, -5.0), Vec3::NEG_Y, a, b, 0.5).unwrap();
        assert!((t - 2.5).abs() < 1e-5, "{t}");
        // Aimed just above the top end: only the cap sphere is hit.
        let d = (Vec3::new(0.0, 1.2, -5.0) - o).normalize();
        let t = ray_capsule(o, d, a, b, 0.5).unwrap();
        let want = ray_sphere(o, d, b, 0.5).unwrap();
        assert!((t - want).abs() < 1e-5);
        let h = first_hit(&[Shape::Capsule { a, b, radius: 0.5 }], o, d).unwrap();
        assert!((h.normal.length() - 1.0).abs() < 1e-5 && h.normal.y > 0.0 && h.normal.z > 0.0);
        assert_eq!(ray_capsule(o, Vec3::X, a, b, 0.5), None);
    }

    #[test]
    fn nearest_shape_wins_and_lambert_shading() {
        let near = Shape::Sphere {
            centre: Vec3::new(0.0, 0.0, -3.0),
            radius: 0.5,
        };
        let far = Shape::Sphere {
            centre: Vec3::new(0.0, 0.0, -6.0),
            radius: 2.0,
        };
        let h = first_hit(&[far, near], Vec3::ZERO, Vec3::NEG_Z).unwrap();
        assert!((h.t - 2.5).abs() < 1e-5);
        let p = RenderParameters {
            character_color: Vec3::splat(0.1),
            character_ambient: 0.25,
            light_direction: Vec3::Z * 3.0,
            ..Default::default()
        };
        assert!(
            (shade(&p, Vec3::Z) - Vec3::splat(0.125))
                .abs()
                .max_element()
                < 1e-6
        );
        assert!(
            (shade(&p, Vec3::NEG_Z) - Vec3::splat(0.025))
                .abs()
                .max_element()
                < 1e-6
        );
    }
}
