//! A signed-distance grid of a closed triangle mesh: the head mesh of
//! `groom.scalp = "mesh"` as a collider (see [`super::collider::HeadMesh`]).
//!
//! Built once per run: the nodes of a regular grid over the mesh's box
//! (padded) each hold the exact distance to the nearest triangle, found
//! through a bounding-volume hierarchy of the triangles, signed by the
//! angle-weighted pseudo-normal of the nearest feature (Bærentzen and Aanæs
//! 2005: face, edge or vertex), so inside is negative for any closed,
//! consistently wound mesh (one wound inward, enclosing a negative volume,
//! is turned outward first). An open mesh (a scalp patch) collides as a
//! shell: right near its outer side, ill-defined behind its rim. A query is a trilinear lookup (and its
//! gradient) of the eight nodes around the point; past the grid's box the
//! distance grows with the distance to the box.
//!
//! ```
//! use firehair::hair::mesh_sdf::MeshSdf;
//! use glam::Vec3;
//! // A unit cube, wound outward.
//! let v: Vec<Vec3> = (0..8)
//!     .map(|i| Vec3::new((i & 1) as f32, ((i >> 1) & 1) as f32, ((i >> 2) & 1) as f32))
//!     .collect();
//! let quads = [[0, 2, 3, 1], [4, 5, 7, 6], [0, 1, 5, 4], [2, 6, 7, 3], [0, 4, 6, 2], [1, 3, 7, 5]];
//! let tris: Vec<[usize; 3]> = quads
//!     .iter()
//!     .flat_map(|q| [[q[0], q[1], q[2]], [q[0], q[2], q[3]]])
//!     .collect();
//! let sdf = MeshSdf::build(&v, &tris, 32).unwrap();
//! assert!((sdf.distance(Vec3::splat(0.5)) + 0.5).abs() < 0.02);
//! assert!((sdf.distance(Vec3::new(0.5, 0.5, 1.1)) - 0.1).abs() < 0.01);
//! ```

use glam::Vec3;
use rayon::prelude::*;

/// Most grid nodes along an axis (a 2 m mesh at 64 cells: 3 cm cells).
pub const MAX_CELLS: u32 = 256;

/// A signed-distance grid (m; negative inside) in the mesh's own space.
#[derive(Debug, Clone, PartialEq)]
pub struct MeshSdf {
    /// Position of node (0, 0, 0).
    origin: Vec3,
    /// Node spacing.
    cell: f32,
    /// Nodes per axis.
    dims: [usize; 3],
    /// Node values, x fastest.
    values: Vec<f32>,
}

impl MeshSdf {
    /// The grid of `triangles` (indices into `vertices`) with `cells` cells
    /// along the box's longest side (at most [`MAX_CELLS`]); the box is
    /// padded by a tenth of that side and two cells. Degenerate triangles
    /// are left out; a mesh without any other is refused.
    pub fn build(
        vertices: &[Vec3],
        triangles: &[[usize; 3]],
        cells: u32,
    ) -> Result<Self, MeshSdfError> {
        let mesh = Mesh::new(vertices, triangles)?;
        let (lo, hi) = mesh.bounds();
        let side = (hi - lo).max_element().max(1e-6);
        if !(lo.is_finite() && hi.is_finite() && side.is_finite() && side < 1e6) {
            return Err(MeshSdfError::OutOfRange);
        }
        let cells = cells.clamp(4, MAX_CELLS) as f32;
        let cell = side / cells;
        let pad = 0.1 * side + 2.0 * cell;
        let origin = lo - Vec3::splat(pad);
        let n = ((hi - lo + Vec3::splat(2.0 * pad)) / cell)
            .ceil()
            .as_uvec3()
            + 1;
        let dims = [n.x as usize, n.y as usize, n.z as usize];
        let bvh = Bvh::new(&mesh);
        let values = (0..dims[0] * dims[1] * dims[2])
            .into_par_iter()
            .map(|k| {
                let (i, j, l) = (
                    k % dims[0],
                    (k / dims[0]) % dims[1],
                    k / (dims[0] * dims[1]),
                );
                let p = origin + Vec3::new(i as f32, j as f32, l as f32) * cell;
                bvh.signed_distance(&mesh, p)
            })
            .collect();
        Ok(MeshSdf {
            origin,
            cell,
            dims,
            values,
        })
    }

    /// Node spacing (m).
    pub fn cell(&self) -> f32 {
        self.cell
    }

    /// Bytes of the grid.
    pub fn bytes(&self) -> usize {
        self.values.len() * std::mem::size_of::<f32>()
    }

    fn node(&self, i: usize, j: usize, l: usize) -> f32 {
        self.values[i + self.dims[0] * (j + self.dims[1] * l)]
    }

    /// Signed distance (m) at `p` and its gradient (the trilinear
    /// interpolant's; outward, not normalised).
    pub fn sample(&self, p: Vec3) -> (f32, Vec3) {
        let top = Vec3::new(
            (self.dims[0] - 1) as f32,
            (self.dims[1] - 1) as f32,
            (self.dims[2] - 1) as f32,
        );
        let g = (p - self.origin) / self.cell;
        if !g.is_finite() {
            return (f32::INFINITY, Vec3::Y);
        }
        let c = g.clamp(Vec3::ZERO, top);
        let outside = (g - c) * self.cell;
        let base = c.floor().min(top - 1.0).max(Vec3::ZERO);
        let f = c - base;
        let (i, j, l) = (base.x as usize, base.y as usize, base.z as usize);
        let v = |a: usize, b: usize, d: usize| self.node(i + a, j + b, l + d);
        let (x0, x1) = (1.0 - f.x, f.x);
        let (y0, y1) = (1.0 - f.y, f.y);
        let (z0, z1) = (1.0 - f.z, f.z);
        // Along x on the four edges, then y, then z.
        let e00 = v(0, 0, 0) * x0 + v(1, 0, 0) * x1;
        let e10 = v(0, 1, 0) * x0 + v(1, 1, 0) * x1;
        let e01 = v(0, 0, 1) * x0 + v(1, 0, 1) * x1;
        let e11 = v(0, 1, 1) * x0 + v(1, 1, 1) * x1;
        let f0 = e00 * y0 + e10 * y1;
        let f1 = e01 * y0 + e11 * y1;
        let d = f0 * z0 + f1 * z1;
        let dx = |b: usize, dd: usize| v(1, b, dd) - v(0, b, dd);
        let gx = ((dx(0, 0) * y0 + dx(1, 0) * y1) * z0 + (dx(0, 1) * y0 + dx(1, 1) * y1) * z1)
            / self.cell;
        let gy = ((e10 - e00) * z0 + (e11 - e01) * z1) / self.cell;
        let gz = (f1 - f0) / self.cell;
        let grad = Vec3::new(gx, gy, gz);
        if outside == Vec3::ZERO {
            (d, grad)
        } else {
            // Past the box (which is padded to lie outside the mesh).
            (d + outside.length(), outside.normalize_or(grad))
        }
    }

    /// Signed distance (m) at `p`.
    pub fn distance(&self, p: Vec3) -> f32 {
        self.sample(p).0
    }

    /// Outward unit normal at `p` (the distance's gradient).
    pub fn normal(&self, p: Vec3) -> Vec3 {
        self.sample(p).1.try_normalize().unwrap_or(Vec3::Y)
    }
}

/// Why a mesh cannot be a collider.
#[derive(Debug, Clone, Copy, PartialEq, Eq, thiserror::Error)]
pub enum MeshSdfError {
    /// A face names a vertex past the last.
    #[error("a face refers to a vertex the file does not have")]
    NoSuchVertex,
    /// Every face is degenerate.
    #[error("no faces with area to collide with")]
    NoArea,
    /// Coordinates too large (or not finite) for the grid.
    #[error("the mesh's coordinates are out of range")]
    OutOfRange,
}

/// The triangles with what signing needs: face normals and the
/// angle-weighted pseudo-normals of vertices and edges.
struct Mesh {
    v: Vec<Vec3>,
    tris: Vec<[usize; 3]>,
    face_n: Vec<Vec3>,
    vertex_n: Vec<Vec3>,
    /// Per triangle, the pseudo-normals of its edges ab, bc, ca.
    edge_n: Vec<[Vec3; 3]>,
}

impl Mesh {
    fn new(vertices: &[Vec3], triangles: &[[usize; 3]]) -> Result<Self, MeshSdfError> {
        let mut tris = Vec::new();
        let mut face_n = Vec::new();
        for t in triangles {
            if t.iter().any(|&i| i >= vertices.len()) {
                return Err(MeshSdfError::NoSuchVertex);
            }
            let [a, b, c] = t.map(|i| vertices[i]);
            if let Some(n) = (b - a).cross(c - a).try_normalize() {
                tris.push(*t);
                face_n.push(n);
            }
        }
        if tris.is_empty() {
            return Err(MeshSdfError::NoArea);
        }
        // A closed mesh wound inward encloses a negative volume: turn it
        // outward, so that inside is inside either way.
        let volume: f32 = tris
            .iter()
            .map(|t| vertices[t[0]].dot(vertices[t[1]].cross(vertices[t[2]])))
            .sum();
        if volume < 0.0 {
            for (t, n) in tris.iter_mut().zip(&mut face_n) {
                t.swap(1, 2);
                *n = -*n;
            }
        }
        let mut vertex_n = vec![Vec3::ZERO; vertices.len()];
        let mut edges: std::collections::HashMap<(usize, usize), Vec3> = Default::default();
        for (t, n) in tris.iter().zip(&face_n) {
            for k in 0..3 {
                let (i, j, l) = (t[k], t[(k + 1) % 3], t[(k + 2) % 3]);
                let (e1, e2) = (vertices[j] - vertices[i], vertices[l] - vertices[i]);
                vertex_n[i] += *n * e1.angle_between(e2);
                *edges.entry((i.min(j), i.max(j))).or_default() += *n;
            }
        }
        let edge_n = tris
            .iter()
            .map(|t| {
                [0, 1, 2].map(|k| {
                    let (i, j) = (t[k], t[(k + 1) % 3]);
                    edges[&(i.min(j), i.max(j))]
                })
            })
            .collect();
        Ok(Mesh {
            v: vertices.to_vec(),
            tris,
            face_n,
            vertex_n,
            edge_n,
        })
    }

    fn bounds(&self) -> (Vec3, Vec3) {
        let pts = self.tris.iter().flatten().map(|&i| self.v[i]);
        pts.fold((Vec3::INFINITY, Vec3::NEG_INFINITY), |(lo, hi), p| {
            (lo.min(p), hi.max(p))
        })
    }

    /// Squared distance from `p` to triangle `t` and the pseudo-normal of
    /// the nearest feature.
    fn closest(&self, t: usize, p: Vec3) -> (f32, Vec3, Vec3) {
        let [ia, ib, ic] = self.tris[t];
        let (a, b, c) = (self.v[ia], self.v[ib], self.v[ic]);
        // Ericson, Real-Time Collision Detection §5.1.5, with the feature kept.
        let (ab, ac, ap) = (b - a, c - a, p - a);
        let (d1, d2) = (ab.dot(ap), ac.dot(ap));
        let vn = &self.vertex_n;
        let en = &self.edge_n[t];
        let (q, n) = if d1 <= 0.0 && d2 <= 0.0 {
            (a, vn[ia])
        } else {
            let bp = p - b;
            let (d3, d4) = (ab.dot(bp), ac.dot(bp));
            let cp = p - c;
            let (d5, d6) = (ab.dot(cp), ac.dot(cp));
            let vc = d1 * d4 - d3 * d2;
            let vb = d5 * d2 - d1 * d6;
            let va = d3 * d6 - d5 * d4;
            if d3 >= 0.0 && d4 <= d3 {
                (b, vn[ib])
            } else if d6 >= 0.0 && d5 <= d6 {
                (c, vn[ic])
            } else if vc <= 0.0 && d1 >= 0.0 && d3 <= 0.0 {
                (a + ab * (d1 / (d1 - d3)), en[0])
            } else if vb <= 0.0 && d2 >= 0.0 && d6 <= 0.0 {
                (a + ac * (d2 / (d2 - d6)), en[2])
            } else if va <= 0.0 && (d4 - d3) >= 0.0 && (d5 - d6) >= 0.0 {
                let w = (d4 - d3) / ((d4 - d3) + (d5 - d6));
                (b + (c - b) * w, en[1])
            } else {
                let s = 1.0 / (va + vb + vc);
                (a + ab * (vb * s) + ac * (vc * s), self.face_n[t])
            }
        };
        (p.distance_squared(q), q, n)
    }
}

/// A node of the triangle hierarchy: a box and either two children or a
/// run of triangles.
struct Node {
    lo: Vec3,
    hi: Vec3,
    /// The children (`a`, `b`) or the leaf's range of `order` (`a..b`).
    a: u32,
    b: u32,
    leaf: bool,
}

/// Bounding-volume hierarchy of the triangles (median splits).
struct Bvh {
    nodes: Vec<Node>,
    order: Vec<u32>,
}

/// Triangles per leaf.
const LEAF: usize = 4;

impl Bvh {
    fn new(mesh: &Mesh) -> Self {
        let mut order: Vec<u32> = (0..mesh.tris.len() as u32).collect();
        let centroid = |t: u32| {
            let [a, b, c] = mesh.tris[t as usize].map(|i| mesh.v[i]);
            (a + b + c) / 3.0
        };
        let mut nodes = Vec::new();
        let mut stack = vec![(0usize, order.len(), usize::MAX, false)];
        while let Some((start, end, parent, right)) = stack.pop() {
            let (mut lo, mut hi) = (Vec3::INFINITY, Vec3::NEG_INFINITY);
            for &t in &order[start..end] {
                for i in mesh.tris[t as usize] {
                    lo = lo.min(mesh.v[i]);
                    hi = hi.max(mesh.v[i]);
                }
            }
            let id = nodes.len() as u32;
            if parent != usize::MAX {
                let p: &mut Node = &mut nodes[parent];
                if right {
                    p.b = id;
                } else {
                    p.a = id;
                }
            }
            let leaf = end - start <= LEAF;
            nodes.push(Node {
                lo,
                hi,
                a: start as u32,
                b: end as u32,
                leaf,
            });
            if !leaf {
                let axis = (hi - lo).max_position();
                let mid = (start + end) / 2;
                order[start..end].select_nth_unstable_by(mid - start, |&x, &y| {
                    centroid(x)[axis].total_cmp(&centroid(y)[axis])
                });
                stack.push((start, mid, id as usize, false));
                stack.push((mid, end, id as usize, true));
            }
        }
        Bvh { nodes, order }
    }

    /// The distance from `p` to the mesh, negative where the nearest
    /// feature's pseudo-normal faces away from `p`.
    fn signed_distance(&self, mesh: &Mesh, p: Vec3) -> f32 {
        let mut best = (f32::INFINITY, p, Vec3::Y);
        let mut stack = vec![0u32];
        while let Some(id) = stack.pop() {
            let n = &self.nodes[id as usize];
            let gap = (n.lo - p).max(p - n.hi).max(Vec3::ZERO);
            if gap.length_squared() >= best.0 {
                continue;
            }
            if n.leaf {
                for &t in &self.order[n.a as usize..n.b as usize] {
                    let c = mesh.closest(t as usize, p);
                    if c.0 < best.0 {
                        best = c;
                    }
                }
            } else {
                // Nearer child last, so it is searched first.
                let centre = |k: u32| {
                    let c = &self.nodes[k as usize];
                    p.distance_squared((c.lo + c.hi) * 0.5)
                };
                let (near, far) = if centre(n.a) <= centre(n.b) {
                    (n.a, n.b)
                } else {
                    (n.b, n.a)
                };
                stack.push(far);
                stack.push(near);
            }
        }
        let d = best.0.sqrt();
        if (p - best.1).dot(best.2) < 0.0 {
            -d
        } else {
            d
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    /// A UV sphere of `radius`, wound outward.
    pub(crate) fn uv_sphere(
        radius: f32,
        rings: usize,
        segments: usize,
    ) -> (Vec<Vec3>, Vec<[usize; 3]>) {
        let mut v = vec![Vec3::new(0.0, radius, 0.0)];
        for r in 1..rings {
            let th = std::f32::consts::PI * r as f32 / rings as f32;
            for s in 0..segments {
                let ph = std::f32::consts::TAU * s as f32 / segments as f32;
                v.push(radius * Vec3::new(th.sin() * ph.cos(), th.cos(), th.sin() * ph.sin()));
            }
        }
        v.push(Vec3::new(0.0, -radius, 0.0));
        let at = |r: usize, s: usize| 1 + (r - 1) * segments + s % segments;
        let mut t = Vec::new();
        for s in 0..segments {
            t.push([0, at(1, s + 1), at(1, s)]);
            t.push([v.len() - 1, at(rings - 1, s), at(rings - 1, s + 1)]);
            for r in 1..rings - 1 {
                t.push([at(r, s), at(r, s + 1), at(r + 1, s)]);
                t.push([at(r, s + 1), at(r + 1, s + 1), at(r + 1, s)]);
            }
        }
        (v, t)
    }

    #[test]
    fn a_sphere_mesh_reads_as_a_sphere() {
        let (v, t) = uv_sphere(1.0, 24, 48);
        let sdf = MeshSdf::build(&v, &t, 48).unwrap();
        // The faceted sphere is up to 1 − cos(π/24) ≈ 0.009 inside the round one.
        for p in [
            Vec3::ZERO,
            Vec3::new(0.3, -0.2, 0.1),
            Vec3::new(0.0, 1.05, 0.0),
            Vec3::new(0.7, 0.7, 0.1),
            Vec3::new(-1.3, 0.0, 0.2),
            Vec3::new(4.0, 0.0, 0.0),
        ] {
            let d = sdf.distance(p);
            assert!((d - (p.length() - 1.0)).abs() < 0.03, "{p}: {d}");
            if p.length() > 0.5 {
                assert!(sdf.normal(p).dot(p.normalize()) > 0.98, "{p}");
            }
        }
        // Wound inward, the same sphere reads the same.
        let inward: Vec<[usize; 3]> = t.iter().map(|&[a, b, c]| [a, c, b]).collect();
        let flipped = MeshSdf::build(&v, &inward, 48).unwrap();
        assert_eq!(flipped.dims, sdf.dims);
        let worst = (flipped.values.iter().zip(&sdf.values))
            .map(|(a, b)| (a - b).abs())
            .fold(0.0f32, f32::max);
        assert!(worst < 1e-5, "{worst}");
        // Degenerate input is refused, not a panic.
        assert!(MeshSdf::build(&v, &[[0, 0, 0]], 16).is_err());
        assert!(MeshSdf::build(&v, &[[0, 1, 9999]], 16).is_err());
    }
}
