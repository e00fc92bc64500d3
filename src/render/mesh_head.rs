//! The head mesh in the render: the OBJ's triangles (character space) in a
//! bounding-volume hierarchy, traced exactly, and posed by the head's rigid
//! transform at each frame.
//!
//! The hierarchy is built once per render job: nodes are axis-aligned boxes,
//! split at the median triangle centroid along the box's longest axis down
//! to leaves of at most [`LEAF`] triangles, so its depth is about
//! `log2(n / LEAF)` and a ray visits a few tens of boxes. A ray is traced in
//! character space: `o' = R⁻¹ (o − T)`, `d' = R⁻¹ d` (a rotation keeps the
//! distance `t`), against each triangle by the Möller–Trumbore test (both
//! sides count, so a mesh wound either way is seen). The normal is the
//! vertex normals (area-weighted face normals) interpolated at the hit, turned
//! to face the ray, and rotated back to the world.
//!
//! ```
//! use firehair::files::obj::ObjData;
//! use firehair::hair::character::Pose;
//! use firehair::render::mesh_head::MeshHead;
//! use glam::{Quat, Vec3};
//! // A unit square in the z = 0 plane, facing +z.
//! let obj = ObjData::parse("v 0 0 0\nv 1 0 0\nv 1 1 0\nv 0 1 0\nf 1 2 3 4\n").unwrap();
//! let mesh = MeshHead::new(&obj.vertices, &obj.triangles).unwrap();
//! let pose = Pose { rotation: Quat::IDENTITY, translation: Vec3::new(0.0, 0.0, -2.0) };
//! let (t, n) = mesh.hit(&pose, Vec3::new(0.5, 0.5, 0.0), Vec3::NEG_Z).unwrap();
//! assert!((t - 2.0).abs() < 1e-6 && (n - Vec3::Z).length() < 1e-6);
//! ```

use glam::Vec3;

use crate::hair::character::Pose;

/// Most triangles in a leaf of the hierarchy.
pub const LEAF: usize = 4;

/// A box of the hierarchy: leaves hold `count > 0` triangles of the order
/// from `first`; inner nodes have `count == 0` and children `first` and
/// `first + 1`.
#[derive(Debug, Clone, Copy, PartialEq)]
struct Node {
    min: Vec3,
    max: Vec3,
    first: u32,
    count: u32,
}

/// A triangle mesh ready to be traced.
#[derive(Debug, Clone, PartialEq)]
pub struct MeshHead {
    vertices: Vec<Vec3>,
    normals: Vec<Vec3>,
    /// Non-degenerate triangles in the hierarchy's order.
    triangles: Vec<[u32; 3]>,
    nodes: Vec<Node>,
}

/// Why a mesh cannot be drawn as the head.
#[derive(Debug, Clone, Copy, PartialEq, Eq, thiserror::Error)]
pub enum MeshHeadError {
    /// More vertices than 32-bit indices reach.
    #[error("too many vertices")]
    TooManyVertices,
    /// A triangle (1-based) names a vertex past the last.
    #[error("triangle {0}: a vertex index is out of range")]
    NoSuchVertex(usize),
    /// Every triangle is degenerate.
    #[error("the mesh has no triangle with an area")]
    NoArea,
}

impl MeshHead {
    /// The mesh of `triangles` (indices into `vertices`), degenerate
    /// (zero-area) triangles left out. Errors: an index out of range, or
    /// no triangle with an area.
    pub fn new(vertices: &[Vec3], triangles: &[[usize; 3]]) -> Result<MeshHead, MeshHeadError> {
        if vertices.len() > u32::MAX as usize {
            return Err(MeshHeadError::TooManyVertices);
        }
        let mut normals = vec![Vec3::ZERO; vertices.len()];
        let mut kept = Vec::with_capacity(triangles.len());
        for (k, t) in triangles.iter().enumerate() {
            if t.iter().any(|&i| i >= vertices.len()) {
                return Err(MeshHeadError::NoSuchVertex(k + 1));
            }
            let [a, b, c] = t.map(|i| vertices[i]);
            let n = (b - a).cross(c - a); // length: twice the area
            if n.length_squared() == 0.0 || !n.is_finite() {
                continue;
            }
            for &i in t {
                normals[i] += n;
            }
            kept.push(t.map(|i| i as u32));
        }
        if kept.is_empty() {
            return Err(MeshHeadError::NoArea);
        }
        for n in &mut normals {
            *n = n.normalize_or_zero();
        }
        let mut mesh = MeshHead {
            vertices: vertices.to_vec(),
            normals,
            triangles: kept,
            nodes: Vec::new(),
        };
        mesh.build();
        Ok(mesh)
    }

    /// Triangles traced (the degenerate ones left out).
    pub fn triangle_count(&self) -> usize {
        self.triangles.len()
    }

    /// Corners of the mesh's bounding box (character space).
    pub fn bounds(&self) -> (Vec3, Vec3) {
        (self.nodes[0].min, self.nodes[0].max)
    }

    fn corners(&self, t: &[u32; 3]) -> [Vec3; 3] {
        t.map(|i| self.vertices[i as usize])
    }

    fn bound(&self, tris: &[[u32; 3]]) -> (Vec3, Vec3) {
        let mut lo = Vec3::splat(f32::INFINITY);
        let mut hi = Vec3::splat(f32::NEG_INFINITY);
        for t in tris {
            for p in self.corners(t) {
                lo = lo.min(p);
                hi = hi.max(p);
            }
        }
        (lo, hi)
    }

    /// Builds the hierarchy over `self.triangles`, reordering them.
    fn build(&mut self) {
        let mut tris = std::mem::take(&mut self.triangles);
        let (min, max) = self.bound(&tris);
        let mut nodes = vec![Node {
            min,
            max,
            first: 0,
            count: tris.len() as u32,
        }];
        let mut todo = vec![0usize];
        while let Some(i) = todo.pop() {
            let Node { first, count, .. } = nodes[i];
            let (first, count) = (first as usize, count as usize);
            if count <= LEAF {
                continue;
            }
            let part = &mut tris[first..first + count];
            let centroid = |t: &[u32; 3], m: &MeshHead| {
                let [a, b, c] = m.corners(t);
                a + b + c
            };
            let (mut lo, mut hi) = (Vec3::splat(f32::INFINITY), Vec3::splat(f32::NEG_INFINITY));
            for t in part.iter() {
                let c = centroid(t, self);
                lo = lo.min(c);
                hi = hi.max(c);
            }
            let ext = hi - lo;
            let axis = if ext.x >= ext.y && ext.x >= ext.z {
                0
            } else if ext.y >= ext.z {
                1
            } else {
                2
            };
            let half = count / 2;
            part.select_nth_unstable_by(half, |a, b| {
                centroid(a, self)[axis].total_cmp(&centroid(b, self)[axis])
            });
            let children = nodes.len();
            for (start, n) in [(first, half), (first + half, count - half)] {
                let (min, max) = self.bound(&tris[start..start + n]);
                nodes.push(Node {
                    min,
                    max,
                    first: start as u32,
                    count: n as u32,
                });
            }
            nodes[i] = Node {
                first: children as u32,
                count: 0,
                ..nodes[i]
            };
            todo.extend([children, children + 1]);
        }
        self.triangles = tris;
        self.nodes = nodes;
    }

    /// The first hit `t ≥ 0` of the character-space ray `o + t d` (`d`
    /// unit), with the unit normal there facing the ray.
    pub fn hit_local(&self, o: Vec3, d: Vec3) -> Option<(f32, Vec3)> {
        let inv = d.recip();
        let mut best: Option<(f32, usize, f32, f32)> = None;
        let mut stack = Vec::with_capacity(64);
        stack.push(0usize);
        while let Some(i) = stack.pop() {
            let n = self.nodes[i];
            let limit = best.map_or(f32::INFINITY, |b| b.0);
            if !slab(o, inv, n.min, n.max, limit) {
                continue;
            }
            if n.count == 0 {
                stack.extend([n.first as usize, n.first as usize + 1]);
                continue;
            }
            for k in n.first as usize..(n.first + n.count) as usize {
                if let Some((t, u, v)) = triangle(o, d, self.corners(&self.triangles[k])) {
                    // Ties go to the lower index: the same hit on any build order.
                    if best.map_or(true, |b| t < b.0 || (t == b.0 && k < b.1)) {
                        best = Some((t, k, u, v));
                    }
                }
            }
        }
        let (t, k, u, v) = best?;
        let tri = self.triangles[k];
        let [a, b, c] = self.corners(&tri);
        let mut face = (b - a).cross(c - a).normalize_or(Vec3::Y);
        if face.dot(d) > 0.0 {
            face = -face;
        }
        let [na, nb, nc] = tri.map(|i| self.normals[i as usize]);
        let mut n = (na * (1.0 - u - v) + nb * u + nc * v).normalize_or(face);
        if n.dot(face) < 0.0 {
            n = -n;
        }
        Some((t, n))
    }

    /// The first hit of the world ray `o + t d` (`d` unit) with the mesh
    /// placed by `pose`: its distance and world normal facing the ray.
    pub fn hit(&self, pose: &Pose, o: Vec3, d: Vec3) -> Option<(f32, Vec3)> {
        let inv = pose.rotation.inverse();
        let (t, n) = self.hit_local(inv * (o - pose.translation), inv * d)?;
        Some((t, pose.rotation * n))
    }
}

/// Whether the ray `o + t d` (`inv = 1 / d`) meets the box at some `t` in
/// `[0, limit]`.
fn slab(o: Vec3, inv: Vec3, min: Vec3, max: Vec3, limit: f32) -> bool {
    let (mut near, mut far) = (0.0f32, limit);
    for k in 0..3 {
        if inv[k].is_infinite() {
            // Parallel to this axis' planes: inside the slab or never.
            if o[k] < min[k] || o[k] > max[k] {
                return false;
            }
            continue;
        }
        let (a, b) = ((min[k] - o[k]) * inv[k], (max[k] - o[k]) * inv[k]);
        near = near.max(a.min(b));
        far = far.min(a.max(b));
    }
    near <= far
}

/// Möller–Trumbore: `(t, u, v)` of the ray's hit with the triangle at
/// `t ≥ 0`, `u, v` the barycentric weights of its second and third corners.
fn triangle(o: Vec3, d: Vec3, [a, b, c]: [Vec3; 3]) -> Option<(f32, f32, f32)> {
    let (e1, e2) = (b - a, c - a);
    let p = d.cross(e2);
    let det = e1.dot(p);
    if det.abs() < 1e-12 {
        return None;
    }
    let f = 1.0 / det;
    let s = o - a;
    let u = f * s.dot(p);
    if !(0.0..=1.0).contains(&u) {
        return None;
    }
    let q = s.cross(e1);
    let v = f * d.dot(q);
    if v < 0.0 || u + v > 1.0 {
        return None;
    }
    let t = f * e2.dot(q);
    (t >= 0.0).then_some((t, u, v))
}

#[cfg(test)]
mod tests {
    use super::*;
    use glam::Quat;

    /// A closed box of half-sizes `h` around `c`, wound outward.
    fn cuboid(c: Vec3, h: Vec3) -> (Vec<Vec3>, Vec<[usize; 3]>) {
        let v: Vec<Vec3> = (0..8)
            .map(|i| {
                let s = Vec3::new(
                    if i & 1 == 0 { -1.0 } else { 1.0 },
                    if i & 2 == 0 { -1.0 } else { 1.0 },
                    if i & 4 == 0 { -1.0 } else { 1.0 },
                );
                c + s * h
            })
            .collect();
        let quads = [
            [0, 2, 3, 1], // −z
            [4, 5, 7, 6], // +z
            [0, 1, 5, 4], // −y
            [2, 6, 7, 3], // +y
            [0, 4, 6, 2], // −x
            [1, 3, 7, 5], // +x
        ];
        let t = quads
            .iter()
            .flat_map(|q| [[q[0], q[1], q[2]], [q[0], q[2], q[3]]])
            .collect();
        (v, t)
    }

    #[test]
    fn a_box_is_hit_on_its_faces_and_missed_beside_them() {
        let (v, t) = cuboid(Vec3::new(0.0, 0.0, -5.0), Vec3::new(0.1, 0.4, 0.2));
        let m = MeshHead::new(&v, &t).unwrap();
        let (t0, n) = m.hit_local(Vec3::ZERO, Vec3::NEG_Z).unwrap();
        assert!((t0 - 4.8).abs() < 1e-5, "{t0}");
        assert!(n.dot(Vec3::Z) > 0.5); // smooth normals lean toward the corners
        assert!(m
            .hit_local(Vec3::new(0.0, 0.39, 0.0), Vec3::NEG_Z)
            .is_some());
        assert!(m
            .hit_local(Vec3::new(0.0, 0.41, 0.0), Vec3::NEG_Z)
            .is_none());
        assert!(m
            .hit_local(Vec3::new(0.11, 0.0, 0.0), Vec3::NEG_Z)
            .is_none());
        assert!(m.hit_local(Vec3::ZERO, Vec3::Z).is_none()); // behind
                                                             // From inside, the far wall faces the ray.
        let (t1, n) = m.hit_local(Vec3::new(0.0, 0.0, -5.0), Vec3::X).unwrap();
        assert!((t1 - 0.1).abs() < 1e-6 && n.x < 0.0);
    }

    #[test]
    fn many_triangles_trace_as_the_brute_force_does() {
        // A bumpy sheet of 2 × 40 × 40 triangles: the hierarchy gives the
        // nearest of all the triangle tests.
        let n = 41;
        let v: Vec<Vec3> = (0..n * n)
            .map(|i| {
                let (x, y) = ((i % n) as f32 / 40.0, (i / n) as f32 / 40.0);
                Vec3::new(x, y, 0.05 * (9.0 * x).sin() * (7.0 * y).cos())
            })
            .collect();
        let mut t = Vec::new();
        for y in 0..n - 1 {
            for x in 0..n - 1 {
                let i = y * n + x;
                t.extend([[i, i + 1, i + n + 1], [i, i + n + 1, i + n]]);
            }
        }
        let m = MeshHead::new(&v, &t).unwrap();
        assert!(m.nodes.len() > 100 && m.triangle_count() == t.len());
        for k in 0..200 {
            let (x, y) = ((k % 20) as f32 / 19.0, (k / 20) as f32 / 9.0);
            let o = Vec3::new(x, y, 1.0);
            let d = Vec3::new(0.1 * (k as f32).sin(), 0.1 * (k as f32).cos(), -1.0).normalize();
            let brute = t
                .iter()
                .filter_map(|tri| triangle(o, d, tri.map(|i| v[i])).map(|h| h.0))
                .fold(f32::INFINITY, f32::min);
            let got = m.hit_local(o, d).map_or(f32::INFINITY, |h| h.0);
            assert_eq!(got, brute, "ray {k}");
        }
    }

    #[test]
    fn the_pose_moves_and_turns_the_mesh() {
        let (v, t) = cuboid(Vec3::ZERO, Vec3::new(0.5, 0.1, 0.1));
        let m = MeshHead::new(&v, &t).unwrap();
        // Turned 90° about z the long side stands along y, moved 3 m down −z.
        let pose = Pose {
            rotation: Quat::from_rotation_z(std::f32::consts::FRAC_PI_2),
            translation: Vec3::new(0.0, 0.0, -3.0),
        };
        let hit = |x: f32, y: f32| m.hit(&pose, Vec3::new(x, y, 0.0), Vec3::NEG_Z);
        let (t0, n) = hit(0.0, 0.45).unwrap();
        assert!((t0 - 2.9).abs() < 1e-5 && n.z > 0.5, "{t0} {n}");
        assert!(hit(0.45, 0.0).is_none());
    }

    #[test]
    fn bad_meshes_are_refused() {
        let v = [Vec3::ZERO, Vec3::X, Vec3::Y];
        assert_eq!(
            MeshHead::new(&v, &[[0, 1, 3]]).unwrap_err().to_string(),
            "triangle 1: a vertex index is out of range"
        );
        assert_eq!(
            MeshHead::new(&v, &[[0, 1, 1]]).unwrap_err(),
            MeshHeadError::NoArea
        );
        assert!(MeshHead::new(&v, &[]).is_err());
    }
}
