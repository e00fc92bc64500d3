//! What the hair and the fire collide with at one instant: a [`Collider`]
//! is a head sphere or a neck or torso capsule ([`Shape`]) moving rigidly,
//! or in its place the head mesh's signed-distance grid ([`HeadMesh`],
//! placed by a [`Pose`]) or the studio's body surface ([`SurfaceAt`]). Each
//! knows its signed distance, outward normal and velocity at any point.
//! [`super::character::Character::colliders`] makes them.
//!
//! ```
//! use firehair::hair::collider::{Collider, Shape};
//! use glam::Vec3;
//! let c = Collider {
//!     shape: Shape::Sphere { centre: Vec3::ZERO, radius: 0.5 },
//!     linear_velocity: Vec3::X,
//!     angular_velocity: Vec3::ZERO,
//!     mesh: None,
//!     surface: None,
//! };
//! assert!((c.signed_distance(Vec3::new(1.0, 0.0, 0.0)) - 0.5).abs() < 1e-6);
//! assert_eq!(c.velocity_at(Vec3::Y), Vec3::X);
//! ```

use std::sync::Arc;

use glam::{Quat, Vec3};

use super::mesh_sdf::MeshSdf;
use crate::body::SweptSurface;

/// A rigid transform: `world = translation + rotation · local`.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Pose {
    /// Rotation.
    pub rotation: Quat,
    /// Translation (m).
    pub translation: Vec3,
}

impl Pose {
    /// Maps a character-space point to world.
    pub fn point(&self, p: Vec3) -> Vec3 {
        self.translation + self.rotation * p
    }
}
/// A collider's shape in world space.
#[derive(Debug, Clone, Copy, PartialEq)]
pub enum Shape {
    /// Sphere.
    Sphere {
        /// Centre (m).
        centre: Vec3,
        /// Radius (m).
        radius: f32,
    },
    /// Capsule: the points within `radius` of segment a–b.
    Capsule {
        /// One end (m).
        a: Vec3,
        /// Other end (m).
        b: Vec3,
        /// Radius (m).
        radius: f32,
    },
}

impl Shape {
    /// The point of the shape's core nearest `p`: a sphere's centre, the
    /// closest point of a capsule's segment.
    pub fn core_point(&self, p: Vec3) -> Vec3 {
        match *self {
            Shape::Sphere { centre, .. } => centre,
            Shape::Capsule { a, b, .. } => {
                let ab = b - a;
                let t = ((p - a).dot(ab) / ab.length_squared().max(1e-20)).clamp(0.0, 1.0);
                a + ab * t
            }
        }
    }

    /// Signed distance (m) from `p` to the surface: negative inside.
    pub fn signed_distance(&self, p: Vec3) -> f32 {
        let radius = match *self {
            Shape::Sphere { radius, .. } | Shape::Capsule { radius, .. } => radius,
        };
        p.distance(self.core_point(p)) - radius
    }

    /// Outward unit normal at a point `p` on (or near) the surface.
    pub fn normal(&self, p: Vec3) -> Vec3 {
        (p - self.core_point(p)).try_normalize().unwrap_or(Vec3::Y)
    }

    /// A sphere holding the shape: centre and radius (m).
    pub fn bounding_sphere(&self) -> (Vec3, f32) {
        match *self {
            Shape::Sphere { centre, radius } => (centre, radius),
            Shape::Capsule { a, b, radius } => ((a + b) * 0.5, a.distance(b) * 0.5 + radius),
        }
    }
}

/// The head mesh at one instant: its signed-distance grid in character
/// space and the pose that puts it in the world.
#[derive(Debug, Clone, PartialEq)]
pub struct HeadMesh {
    /// The grid (character space).
    pub sdf: Arc<MeshSdf>,
    /// Character space to world.
    pub pose: Pose,
}

impl HeadMesh {
    fn local(&self, p: Vec3) -> Vec3 {
        self.pose.rotation.inverse() * (p - self.pose.translation)
    }
}

/// A moving rigid collider at one instant.
#[derive(Debug, Clone, PartialEq)]
pub struct Collider {
    /// The shape (the head sphere also when `mesh` collides in its place).
    pub shape: Shape,
    /// Velocity of the world origin carried by the rigid motion (m/s).
    pub linear_velocity: Vec3,
    /// Angular velocity (rad/s).
    pub angular_velocity: Vec3,
    /// The head mesh, which collides instead of `shape` when present.
    pub mesh: Option<HeadMesh>,
    /// The studio's body at one instant, which collides instead of `shape`
    /// (and moves with its own velocity) when present.
    pub surface: Option<SurfaceAt>,
}

/// A body's surface at one instant of a frame interval.
#[derive(Debug, Clone)]
pub struct SurfaceAt {
    /// The surface over the interval.
    pub surface: Arc<SweptSurface>,
    /// The instant, as a fraction of the interval.
    pub s: f32,
}

impl PartialEq for SurfaceAt {
    fn eq(&self, other: &Self) -> bool {
        Arc::ptr_eq(&self.surface, &other.surface) && self.s == other.s
    }
}

impl SurfaceAt {
    /// Exact near the surface, a conservative bound far from it (see
    /// [`SweptSurface::query`]).
    fn closest(&self, p: Vec3) -> crate::body::surface::Query {
        self.surface.query(p, self.s)
    }
}

impl Collider {
    /// Signed distance (m): negative inside.
    pub fn signed_distance(&self, p: Vec3) -> f32 {
        if let Some(b) = &self.surface {
            return b.closest(p).distance;
        }
        if let Some(m) = &self.mesh {
            return m.sdf.distance(m.local(p));
        }
        self.shape.signed_distance(p)
    }

    /// Outward unit normal at `p` (the signed distance's gradient).
    pub fn normal(&self, p: Vec3) -> Vec3 {
        if let Some(b) = &self.surface {
            return b.closest(p).normal;
        }
        if let Some(m) = &self.mesh {
            return m.pose.rotation * m.sdf.normal(m.local(p));
        }
        self.shape.normal(p)
    }

    /// A sphere holding what collides (centre, radius, m), or `None` for a
    /// head mesh or the studio's body: a point well outside it is surely
    /// farther than any strand radius from the surface, with no distance to
    /// compute.
    pub fn bounding_sphere(&self) -> Option<(Vec3, f32)> {
        (self.surface.is_none() && self.mesh.is_none()).then(|| self.shape.bounding_sphere())
    }

    /// The rigid motion's velocity at `p` (m/s).
    pub fn velocity_at(&self, p: Vec3) -> Vec3 {
        if let Some(b) = &self.surface {
            return b.closest(p).velocity;
        }
        self.linear_velocity + self.angular_velocity.cross(p)
    }

    /// Signed distance and velocity at `p`, from one closest-point search
    /// for the studio's body.
    pub fn distance_velocity(&self, p: Vec3) -> (f32, Vec3) {
        if let Some(b) = &self.surface {
            let c = b.closest(p);
            return (c.distance, c.velocity);
        }
        (self.signed_distance(p), self.velocity_at(p))
    }

    /// Whether this is the studio's body (drawn as its mesh, not as `shape`).
    pub fn is_body(&self) -> bool {
        self.surface.is_some()
    }

    /// Centre of the sphere or of the capsule's segment.
    pub fn centre(&self) -> Vec3 {
        match self.shape {
            Shape::Sphere { centre, .. } => centre,
            Shape::Capsule { a, b, .. } => (a + b) * 0.5,
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn capsule_distance_and_velocity_are_rigid() {
        let c = Collider {
            shape: Shape::Capsule {
                a: Vec3::ZERO,
                b: Vec3::Y,
                radius: 0.5,
            },
            linear_velocity: Vec3::X,
            angular_velocity: Vec3::new(0.0, 0.0, 2.0),
            mesh: None,
            surface: None,
        };
        assert!((c.signed_distance(Vec3::new(1.0, 0.5, 0.0)) - 0.5).abs() < 1e-6);
        assert!((c.signed_distance(Vec3::new(0.0, 3.0, 0.0)) - 1.5).abs() < 1e-6);
        assert_eq!(c.velocity_at(Vec3::Y), Vec3::new(-1.0, 0.0, 0.0));
    }

    #[test]
    fn the_bounding_sphere_holds_the_shape_and_no_more() {
        let shapes = [
            Shape::Capsule {
                a: Vec3::new(0.1, -0.2, 0.3),
                b: Vec3::new(-0.4, 0.9, 0.2),
                radius: 0.15,
            },
            Shape::Sphere {
                centre: Vec3::new(0.0, 1.6, 0.0),
                radius: 0.11,
            },
        ];
        for shape in shapes {
            let (centre, r) = shape.bounding_sphere();
            let mut tight = f32::INFINITY;
            for i in 0..4000 {
                let t = i as f32 * 0.618;
                let dir = Vec3::new(t.sin() * (t * 0.37).cos(), (t * 0.37).sin(), t.cos());
                let p = centre + dir.normalize() * (0.01 * (i % 200) as f32);
                // Outside the sphere by s, the shape is at least s away.
                let s = p.distance(centre) - r;
                assert!(shape.signed_distance(p) >= s - 1e-5, "{shape:?} at {p}");
                tight = tight.min(shape.signed_distance(p) - s);
            }
            // Touching: some point of the shape is on the sphere.
            assert!(tight < 0.01, "{shape:?}: loose by {tight}");
        }
    }
}
