//! The body's triangles: polygons fan-triangulated once, edge and vertex
//! adjacency for the sign of the distance, and a bounding-volume hierarchy
//! whose shape is built once (at the rest frame) and whose boxes are refit to
//! each frame interval.
//!
//! A hierarchy built once and refit keeps a frame's cost linear in the
//! triangles (no sort), which matters for a 50,000-vertex character; a
//! skinned body keeps its triangles' neighbourhoods, so the rest frame's
//! split stays a good one. Closest points on a triangle follow Ericson,
//! *Real-Time Collision Detection* (2005), §5.1.5, and report the feature
//! (face, edge or vertex) the point lies on, for the angle-weighted
//! pseudo-normal sign test (Bærentzen and Aanæs 2005).
//!
//! ```
//! use firehair::body::mesh::{closest_on_triangle, Feature, Topology};
//! use glam::Vec3;
//! // Two triangles of a unit square, one quad.
//! let topo = Topology::from_polygons(&[4], &[0, 1, 2, 3], 4).unwrap();
//! assert_eq!(topo.triangles, vec![[0, 1, 2], [0, 2, 3]]);
//! let (a, b, c) = (Vec3::ZERO, Vec3::X, Vec3::Y);
//! let (q, f, _) = closest_on_triangle(Vec3::new(0.2, 0.2, 1.0), a, b, c);
//! assert_eq!(f, Feature::Face);
//! assert!((q - Vec3::new(0.2, 0.2, 0.0)).length() < 1e-6);
//! ```

use glam::Vec3;

/// No triangle across an edge (a boundary edge).
pub const NONE: u32 = u32::MAX;

/// Most triangles in a leaf of the hierarchy.
pub const LEAF: usize = 4;

/// The body's connectivity, fixed for the whole shot.
#[derive(Debug, Clone, PartialEq)]
pub struct Topology {
    /// Points of the mesh.
    pub vertex_count: usize,
    /// Triangles (vertex indices), polygons fan-triangulated in order.
    pub triangles: Vec<[u32; 3]>,
    /// The first triangle of each polygon (one more entry at the end).
    pub face_triangles: Vec<u32>,
    /// Per triangle and edge `e` (vertices `e`, `e + 1`), the triangle
    /// sharing it, [`NONE`] on a boundary or a non-manifold edge.
    pub across: Vec<[u32; 3]>,
    /// Edges shared by one triangle only.
    pub boundary_edges: usize,
    /// Edges shared by more than two triangles.
    pub non_manifold_edges: usize,
    /// Triangles around each vertex, compressed rows: `vertex_tris[vertex_first[v]..vertex_first[v + 1]]`.
    vertex_first: Vec<u32>,
    vertex_tris: Vec<u32>,
}

/// Why polygons or a scalp do not make a body's surface.
#[derive(Debug, Clone, PartialEq, Eq, thiserror::Error)]
pub enum MeshError {
    /// A polygon of fewer than three vertices.
    #[error("face {face} has {n} vertices (at least 3 needed)")]
    FewVertices {
        /// The face (from 0).
        face: usize,
        /// Its vertex count.
        n: i32,
    },
    /// The counts ask for more indices than there are.
    #[error("faceVertexCounts add up to more than the {0} faceVertexIndices")]
    CountsPastIndices(usize),
    /// An index past the points.
    #[error("face {face} uses point {point}, out of range (the mesh has {points} points)")]
    PointOutOfRange {
        /// The face (from 0).
        face: usize,
        /// The index.
        point: i32,
        /// The number of points.
        points: usize,
    },
    /// The counts leave indices over.
    #[error("faceVertexCounts add up to {sum}, but there are {indices} faceVertexIndices")]
    CountsMismatch {
        /// The sum of the counts.
        sum: usize,
        /// The number of indices.
        indices: usize,
    },
    /// An empty scalp.
    #[error("the scalp has no faces")]
    NoScalpFaces,
    /// A scalp edge without exactly one face across it.
    #[error(
        "the mesh is open or non-manifold at the scalp: the edge between points {a} and {b} of \
         scalp face {face} has {across} face across it; the collider needs a closed surface there"
    )]
    OpenScalp {
        /// One end of the edge.
        a: u32,
        /// The other end.
        b: u32,
        /// The scalp face (from 0).
        face: usize,
        /// "no" or "no single".
        across: &'static str,
    },
}

impl Topology {
    /// The triangles of polygons given as USD's `faceVertexCounts` and
    /// `faceVertexIndices` over `vertex_count` points. Errors: a polygon of
    /// fewer than three vertices, an index out of range, counts that do not
    /// add up to the indices.
    pub fn from_polygons(
        counts: &[i32],
        indices: &[i32],
        vertex_count: usize,
    ) -> Result<Topology, MeshError> {
        let mut triangles = Vec::new();
        let mut face_triangles = Vec::with_capacity(counts.len() + 1);
        let mut at = 0usize;
        for (f, &n) in counts.iter().enumerate() {
            face_triangles.push(triangles.len() as u32);
            if n < 3 {
                return Err(MeshError::FewVertices { face: f, n });
            }
            let n = n as usize;
            let Some(poly) = indices.get(at..at + n) else {
                return Err(MeshError::CountsPastIndices(indices.len()));
            };
            if let Some(&bad) = poly.iter().find(|&&i| i < 0 || i as usize >= vertex_count) {
                return Err(MeshError::PointOutOfRange {
                    face: f,
                    point: bad,
                    points: vertex_count,
                });
            }
            for k in 1..n - 1 {
                triangles.push([poly[0] as u32, poly[k] as u32, poly[k + 1] as u32]);
            }
            at += n;
        }
        if at != indices.len() {
            return Err(MeshError::CountsMismatch {
                sum: at,
                indices: indices.len(),
            });
        }
        face_triangles.push(triangles.len() as u32);
        Ok(Self::from_triangles(
            triangles,
            face_triangles,
            vertex_count,
        ))
    }

    /// Connectivity of `triangles` (already checked to index `vertex_count` points).
    pub fn from_triangles(
        triangles: Vec<[u32; 3]>,
        face_triangles: Vec<u32>,
        vertex_count: usize,
    ) -> Topology {
        let mut edges: Vec<(u32, u32, u32, u8)> = Vec::with_capacity(triangles.len() * 3);
        for (k, t) in triangles.iter().enumerate() {
            for e in 0..3 {
                let (a, b) = (t[e], t[(e + 1) % 3]);
                edges.push((a.min(b), a.max(b), k as u32, e as u8));
            }
        }
        edges.sort_unstable();
        let mut across = vec![[NONE; 3]; triangles.len()];
        let (mut boundary_edges, mut non_manifold_edges) = (0, 0);
        let mut i = 0;
        while i < edges.len() {
            let mut j = i + 1;
            while j < edges.len() && edges[j].0 == edges[i].0 && edges[j].1 == edges[i].1 {
                j += 1;
            }
            match j - i {
                1 => boundary_edges += 1,
                2 => {
                    let (p, q) = (edges[i], edges[i + 1]);
                    across[p.2 as usize][p.3 as usize] = q.2;
                    across[q.2 as usize][q.3 as usize] = p.2;
                }
                _ => non_manifold_edges += 1,
            }
            i = j;
        }
        let mut vertex_first = vec![0u32; vertex_count + 1];
        for t in &triangles {
            for &v in t {
                vertex_first[v as usize + 1] += 1;
            }
        }
        for v in 0..vertex_count {
            vertex_first[v + 1] += vertex_first[v];
        }
        let mut fill = vertex_first.clone();
        let mut vertex_tris = vec![0u32; triangles.len() * 3];
        for (k, t) in triangles.iter().enumerate() {
            for &v in t {
                vertex_tris[fill[v as usize] as usize] = k as u32;
                fill[v as usize] += 1;
            }
        }
        Topology {
            vertex_count,
            triangles,
            face_triangles,
            across,
            boundary_edges,
            non_manifold_edges,
            vertex_first,
            vertex_tris,
        }
    }

    /// The triangles of polygon `face`.
    pub fn triangles_of_face(&self, face: usize) -> std::ops::Range<usize> {
        self.face_triangles[face] as usize..self.face_triangles[face + 1] as usize
    }

    /// Number of polygons.
    pub fn face_count(&self) -> usize {
        self.face_triangles.len() - 1
    }

    /// The triangles around vertex `v`.
    pub fn triangles_at(&self, v: u32) -> &[u32] {
        let v = v as usize;
        &self.vertex_tris[self.vertex_first[v] as usize..self.vertex_first[v + 1] as usize]
    }
}

/// Where on a triangle a closest point lies.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Feature {
    /// Inside the face.
    Face,
    /// On edge `e` (vertices `e` and `e + 1`).
    Edge(u8),
    /// At vertex `v`.
    Vertex(u8),
}

/// The point of triangle `abc` nearest `p`, the feature it lies on and its
/// barycentric weights `(wa, wb, wc)`.
pub fn closest_on_triangle(p: Vec3, a: Vec3, b: Vec3, c: Vec3) -> (Vec3, Feature, Vec3) {
    let (ab, ac, ap) = (b - a, c - a, p - a);
    let (d1, d2) = (ab.dot(ap), ac.dot(ap));
    if d1 <= 0.0 && d2 <= 0.0 {
        return (a, Feature::Vertex(0), Vec3::X);
    }
    let bp = p - b;
    let (d3, d4) = (ab.dot(bp), ac.dot(bp));
    if d3 >= 0.0 && d4 <= d3 {
        return (b, Feature::Vertex(1), Vec3::Y);
    }
    let vc = d1 * d4 - d3 * d2;
    if vc <= 0.0 && d1 >= 0.0 && d3 <= 0.0 {
        let v = d1 / (d1 - d3);
        return (a + ab * v, Feature::Edge(0), Vec3::new(1.0 - v, v, 0.0));
    }
    let cp = p - c;
    let (d5, d6) = (ab.dot(cp), ac.dot(cp));
    if d6 >= 0.0 && d5 <= d6 {
        return (c, Feature::Vertex(2), Vec3::Z);
    }
    let vb = d5 * d2 - d1 * d6;
    if vb <= 0.0 && d2 >= 0.0 && d6 <= 0.0 {
        let w = d2 / (d2 - d6);
        return (a + ac * w, Feature::Edge(2), Vec3::new(1.0 - w, 0.0, w));
    }
    let va = d3 * d6 - d5 * d4;
    if va <= 0.0 && (d4 - d3) >= 0.0 && (d5 - d6) >= 0.0 {
        let w = (d4 - d3) / ((d4 - d3) + (d5 - d6));
        return (
            b + (c - b) * w,
            Feature::Edge(1),
            Vec3::new(0.0, 1.0 - w, w),
        );
    }
    let denom = 1.0 / (va + vb + vc);
    let (v, w) = (vb * denom, vc * denom);
    if !(v.is_finite() && w.is_finite()) {
        // A degenerate triangle: its first vertex.
        return (a, Feature::Vertex(0), Vec3::X);
    }
    (
        a + ab * v + ac * w,
        Feature::Face,
        Vec3::new(1.0 - v - w, v, w),
    )
}

/// A box of the hierarchy: leaves hold `count > 0` triangles of the order
/// from `first`; inner nodes have `count == 0` and children `first`, `first + 1`.
#[derive(Debug, Clone, Copy, PartialEq)]
struct Node {
    min: Vec3,
    max: Vec3,
    first: u32,
    count: u32,
}

/// A bounding-volume hierarchy over triangles whose boxes can be refit.
#[derive(Debug, Clone, PartialEq)]
pub struct Bvh {
    nodes: Vec<Node>,
    /// Triangle indices in leaf order.
    order: Vec<u32>,
}

impl Bvh {
    /// The hierarchy of the triangles with boxes `boxes`, split at the
    /// median centroid along the longest axis.
    pub fn build(boxes: &[(Vec3, Vec3)]) -> Bvh {
        let mut order: Vec<u32> = (0..boxes.len() as u32).collect();
        let mut nodes = vec![Node {
            min: Vec3::ZERO,
            max: Vec3::ZERO,
            first: 0,
            count: boxes.len() as u32,
        }];
        // Children are pushed after their parent, so refitting backwards
        // sees children first.
        let mut stack = vec![(0usize, 0usize, boxes.len())];
        while let Some((node, lo, hi)) = stack.pop() {
            let (mut bmin, mut bmax) = (Vec3::splat(f32::INFINITY), Vec3::splat(f32::NEG_INFINITY));
            for &t in &order[lo..hi] {
                let c = (boxes[t as usize].0 + boxes[t as usize].1) * 0.5;
                bmin = bmin.min(c);
                bmax = bmax.max(c);
            }
            if hi - lo <= LEAF {
                nodes[node] = Node {
                    min: Vec3::ZERO,
                    max: Vec3::ZERO,
                    first: lo as u32,
                    count: (hi - lo) as u32,
                };
                continue;
            }
            let ext = bmax - bmin;
            let axis = if ext.x >= ext.y && ext.x >= ext.z {
                0
            } else if ext.y >= ext.z {
                1
            } else {
                2
            };
            let mid = (lo + hi) / 2;
            let key = |t: &u32| {
                let b = boxes[*t as usize];
                (b.0[axis] + b.1[axis]) * 0.5
            };
            order[lo..hi].select_nth_unstable_by(mid - lo, |p, q| key(p).total_cmp(&key(q)));
            let first = nodes.len();
            nodes[node] = Node {
                min: Vec3::ZERO,
                max: Vec3::ZERO,
                first: first as u32,
                count: 0,
            };
            nodes.push(nodes[node]);
            nodes.push(nodes[node]);
            stack.push((first, lo, mid));
            stack.push((first + 1, mid, hi));
        }
        let mut bvh = Bvh { nodes, order };
        bvh.refit(|t| boxes[t as usize]);
        bvh
    }

    /// Recomputes every box from the triangles' boxes `tri_box`.
    pub fn refit(&mut self, tri_box: impl Fn(u32) -> (Vec3, Vec3)) {
        if self.order.is_empty() {
            return;
        }
        for k in (0..self.nodes.len()).rev() {
            let n = self.nodes[k];
            let (mut lo, mut hi) = (Vec3::splat(f32::INFINITY), Vec3::splat(f32::NEG_INFINITY));
            if n.count > 0 {
                for &t in &self.order[n.first as usize..(n.first + n.count) as usize] {
                    let (a, b) = tri_box(t);
                    lo = lo.min(a);
                    hi = hi.max(b);
                }
            } else {
                for c in [n.first as usize, n.first as usize + 1] {
                    lo = lo.min(self.nodes[c].min);
                    hi = hi.max(self.nodes[c].max);
                }
            }
            self.nodes[k].min = lo;
            self.nodes[k].max = hi;
        }
    }

    /// The whole hierarchy's box.
    pub fn bounds(&self) -> (Vec3, Vec3) {
        if self.order.is_empty() {
            return (Vec3::ZERO, Vec3::ZERO);
        }
        (self.nodes[0].min, self.nodes[0].max)
    }

    /// The triangle that minimises `dist2(t)` (a squared distance from the
    /// query point that is at least the squared distance to the triangle's
    /// box), and that minimum, visiting nearer boxes first. `None` for no
    /// triangles.
    pub fn nearest(&self, p: Vec3, dist2: impl FnMut(u32) -> f32) -> Option<(u32, f32)> {
        self.nearest_within(p, f32::INFINITY, dist2)
    }

    /// As [`Self::nearest`], among the triangles nearer than `max2`
    /// (squared): `None` when there is none.
    pub fn nearest_within(
        &self,
        p: Vec3,
        max2: f32,
        mut dist2: impl FnMut(u32) -> f32,
    ) -> Option<(u32, f32)> {
        if self.order.is_empty() {
            return None;
        }
        let box2 = |n: &Node| {
            let d = (n.min - p).max(p - n.max).max(Vec3::ZERO);
            d.length_squared()
        };
        let mut best = (NONE, max2);
        let mut stack: Vec<(u32, f32)> = Vec::with_capacity(64);
        stack.push((0, box2(&self.nodes[0])));
        while let Some((k, d)) = stack.pop() {
            if d >= best.1 {
                continue;
            }
            let n = self.nodes[k as usize];
            if n.count > 0 {
                for &t in &self.order[n.first as usize..(n.first + n.count) as usize] {
                    let e = dist2(t);
                    if e < best.1 || (e == best.1 && t < best.0) {
                        best = (t, e);
                    }
                }
                continue;
            }
            let (l, r) = (n.first, n.first + 1);
            let (dl, dr) = (box2(&self.nodes[l as usize]), box2(&self.nodes[r as usize]));
            // The nearer child is popped first.
            if dl <= dr {
                stack.push((r, dr));
                stack.push((l, dl));
            } else {
                stack.push((l, dl));
                stack.push((r, dr));
            }
        }
        (best.0 != NONE).then_some(best)
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn closest_point_matches_brute_force_sampling() {
        let (a, b, c) = (
            Vec3::new(0.1, -0.2, 0.0),
            Vec3::new(1.3, 0.1, 0.2),
            Vec3::new(0.4, 0.9, -0.3),
        );
        for i in 0..200 {
            let f = i as f32;
            let p = Vec3::new(
                (f * 0.37).sin() * 2.0,
                (f * 0.71).cos() * 2.0,
                (f * 0.13).sin(),
            );
            let (q, _, w) = closest_on_triangle(p, a, b, c);
            assert!((a * w.x + b * w.y + c * w.z - q).length() < 1e-5);
            let mut brute = f32::INFINITY;
            for u in 0..=100 {
                for v in 0..=(100 - u) {
                    let (u, v) = (u as f32 / 100.0, v as f32 / 100.0);
                    brute = brute.min(p.distance(a + (b - a) * u + (c - a) * v));
                }
            }
            let d = p.distance(q);
            assert!(d <= brute + 1e-5 && d > brute - 0.02, "{d} vs {brute}");
        }
    }

    #[test]
    fn adjacency_of_a_closed_tetrahedron() {
        let t = Topology::from_polygons(&[3, 3, 3, 3], &[0, 2, 1, 0, 1, 3, 1, 2, 3, 0, 3, 2], 4)
            .unwrap();
        assert_eq!(t.boundary_edges, 0);
        assert_eq!(t.non_manifold_edges, 0);
        assert!(t.across.iter().flatten().all(|&k| k != NONE));
        assert_eq!(t.triangles_at(0).len(), 3);
        let open = Topology::from_polygons(&[3, 3], &[0, 1, 2, 0, 2, 3], 4).unwrap();
        assert_eq!(open.boundary_edges, 4);
    }

    #[test]
    fn bad_polygons_are_refused() {
        assert!(Topology::from_polygons(&[2], &[0, 1], 3)
            .unwrap_err()
            .to_string()
            .contains("face 0 has 2"));
        assert!(Topology::from_polygons(&[3], &[0, 1, 5], 3)
            .unwrap_err()
            .to_string()
            .contains("point 5"));
        assert!(Topology::from_polygons(&[3], &[0, 1, 2, 0], 3)
            .unwrap_err()
            .to_string()
            .contains("add up to 3"));
        assert!(Topology::from_polygons(&[4], &[0, 1, 2], 3)
            .unwrap_err()
            .to_string()
            .contains("more than"));
    }

    #[test]
    fn nearest_equals_the_brute_force_minimum() {
        // A 20 x 20 grid of little triangles, queried from scattered points.
        let mut pts = Vec::new();
        for j in 0..21 {
            for i in 0..21 {
                let (x, z) = (i as f32 * 0.05, j as f32 * 0.05);
                pts.push(Vec3::new(
                    x,
                    (x * 7.0).sin() * 0.03 + (z * 5.0).cos() * 0.02,
                    z,
                ));
            }
        }
        let mut tris = Vec::new();
        for j in 0..20u32 {
            for i in 0..20u32 {
                let v = j * 21 + i;
                tris.push([v, v + 1, v + 22]);
                tris.push([v, v + 22, v + 21]);
            }
        }
        let boxes: Vec<_> = tris
            .iter()
            .map(|t| {
                let [a, b, c] = t.map(|v| pts[v as usize]);
                (a.min(b).min(c), a.max(b).max(c))
            })
            .collect();
        let bvh = Bvh::build(&boxes);
        let d2 = |p: Vec3, t: u32| {
            let [a, b, c] = tris[t as usize].map(|v| pts[v as usize]);
            closest_on_triangle(p, a, b, c).0.distance_squared(p)
        };
        for i in 0..300 {
            let f = i as f32;
            let p = Vec3::new(
                0.5 + (f * 0.31).sin() * 0.7,
                (f * 0.17).cos() * 0.3,
                0.5 + (f * 0.23).sin() * 0.7,
            );
            let (t, e) = bvh.nearest(p, |t| d2(p, t)).unwrap();
            let brute = (0..tris.len() as u32)
                .map(|t| d2(p, t))
                .fold(f32::INFINITY, f32::min);
            assert_eq!(e, brute, "query {i}: triangle {t}");
        }
    }
}
