//! The body's surface over one frame interval: its points at the interval's
//! two ends, moving linearly between them, with exact closest points,
//! signed distances and surface velocities at any instant of the interval.
//!
//! The hierarchy's boxes hold each triangle at both ends, so they hold it at
//! every instant between (a triangle whose corners move linearly stays inside
//! the hull of its six end corners): one refit per frame serves every hair
//! substep of that frame. The sign is the angle-weighted pseudo-normal of the
//! nearest feature (face, edge or vertex; Bærentzen and Aanæs 2005), so the
//! distance is negative inside a closed, outward-wound body. The velocity is
//! the corners' frame-to-frame velocity, interpolated at the closest point.
//!
//! ```
//! use std::sync::Arc;
//! use firehair::body::mesh::Topology;
//! use firehair::body::surface::SweptSurface;
//! use glam::Vec3;
//! // A tetrahedron moving +x at 1 m/s over a 0.5 s interval.
//! let topo = Topology::from_polygons(&[3, 3, 3, 3], &[0, 2, 1, 0, 1, 3, 1, 2, 3, 0, 3, 2], 4).unwrap();
//! let a = vec![Vec3::ZERO, Vec3::X, Vec3::Y, Vec3::Z];
//! let b: Vec<Vec3> = a.iter().map(|p| *p + Vec3::new(0.5, 0.0, 0.0)).collect();
//! let s = SweptSurface::new(Arc::new(topo), None, Arc::new(a), Arc::new(b), 0.5);
//! let c = s.closest(Vec3::new(0.7, 0.1, 0.1), 1.0).unwrap();
//! assert!(c.distance < 0.0); // inside at the interval's end
//! assert!((c.velocity - Vec3::X).length() < 1e-5);
//! ```

use std::sync::{Arc, OnceLock};

use glam::{Quat, Vec2, Vec3};

use super::mesh::{closest_on_triangle, Bvh, Feature, Topology, NONE};

/// The surface point nearest a query point.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Closest {
    /// The point on the surface (m).
    pub point: Vec3,
    /// Signed distance (m), negative inside.
    pub distance: f32,
    /// Outward unit normal there (from the surface toward the query point
    /// when outside).
    pub normal: Vec3,
    /// The surface's velocity there (m/s).
    pub velocity: Vec3,
    /// The triangle it lies on.
    pub triangle: u32,
    /// Its barycentric weights on that triangle.
    pub weights: Vec3,
}

/// What a solver asks of the surface at a point: exact within
/// [`SweptSurface::reach`] of it, a conservative bound farther away.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Query {
    /// Signed distance (m), negative inside: exact within the reach; beyond
    /// it a lower bound of the distance's size (at least the reach), so it
    /// never changes faster than the point moves.
    pub distance: f32,
    /// Outward unit normal (beyond the reach: up or down the vertical to the
    /// nearest crossing of the surface).
    pub normal: Vec3,
    /// The surface's velocity at the nearest point (beyond the reach: at the
    /// nearest crossing of the vertical through the point).
    pub velocity: Vec3,
}

/// Vertical lines through the body on a grid over its box, each with the
/// heights where the mid-interval surface crosses it (and the surface's
/// velocity there): the side of a point far from the surface is the parity
/// of the crossings below it.
#[derive(Debug, Clone)]
struct Columns {
    origin: Vec2,
    cell: f32,
    n: [usize; 2],
    crossings: Vec<Vec<(f32, Vec3)>>,
    reach: f32,
}

/// The body over one frame interval.
#[derive(Debug, Clone)]
pub struct SweptSurface {
    topology: Arc<Topology>,
    a: Arc<Vec<Vec3>>,
    b: Arc<Vec<Vec3>>,
    dt: f32,
    bvh: Bvh,
    columns: OnceLock<Columns>,
}

impl SweptSurface {
    /// The surface moving from points `a` to points `b` over `dt` seconds.
    /// `shape` is a hierarchy over the same triangles to refit (built here
    /// from `a` when `None`).
    pub fn new(
        topology: Arc<Topology>,
        shape: Option<&Bvh>,
        a: Arc<Vec<Vec3>>,
        b: Arc<Vec<Vec3>>,
        dt: f32,
    ) -> Self {
        let tri_box = |t: u32| {
            let tri = topology.triangles[t as usize];
            let (mut lo, mut hi) = (Vec3::splat(f32::INFINITY), Vec3::splat(f32::NEG_INFINITY));
            for v in tri {
                for p in [a[v as usize], b[v as usize]] {
                    lo = lo.min(p);
                    hi = hi.max(p);
                }
            }
            (lo, hi)
        };
        let bvh = match shape {
            Some(s) => {
                let mut s = s.clone();
                s.refit(tri_box);
                s
            }
            None => {
                let boxes: Vec<_> = (0..topology.triangles.len() as u32).map(tri_box).collect();
                Bvh::build(&boxes)
            }
        };
        SweptSurface {
            topology,
            a,
            b,
            dt,
            bvh,
            columns: OnceLock::new(),
        }
    }

    /// The connectivity.
    pub fn topology(&self) -> &Topology {
        &self.topology
    }

    /// Point `v` at `s` (0 the interval's start, 1 its end).
    pub fn point(&self, v: u32, s: f32) -> Vec3 {
        let (a, b) = (self.a[v as usize], self.b[v as usize]);
        a + (b - a) * s
    }

    /// Every point at `s`.
    pub fn points(&self, s: f32) -> Vec<Vec3> {
        (0..self.a.len() as u32).map(|v| self.point(v, s)).collect()
    }

    /// Velocity of point `v` (constant over the interval).
    pub fn point_velocity(&self, v: u32) -> Vec3 {
        (self.b[v as usize] - self.a[v as usize]) / self.dt
    }

    /// Triangle `k`'s corners at `s`.
    pub fn triangle(&self, k: u32, s: f32) -> [Vec3; 3] {
        self.topology.triangles[k as usize].map(|v| self.point(v, s))
    }

    /// Triangle `k`'s unit normal at `s` (right-handed winding; zero when degenerate).
    pub fn face_normal(&self, k: u32, s: f32) -> Vec3 {
        let [a, b, c] = self.triangle(k, s);
        (b - a).cross(c - a).normalize_or_zero()
    }

    /// Triangle `k`'s frame at `s`: x along its first edge, z its normal.
    pub fn triangle_frame(&self, k: u32, s: f32) -> Quat {
        let [a, b, c] = self.triangle(k, s);
        let x = (b - a).normalize_or_zero();
        let z = (b - a).cross(c - a).normalize_or_zero();
        let y = z.cross(x);
        Quat::from_mat3(&glam::Mat3::from_cols(x, y, z)).normalize()
    }

    /// The angle-weighted pseudo-normal of vertex `v` at `s`.
    fn vertex_normal(&self, v: u32, s: f32) -> Vec3 {
        let mut n = Vec3::ZERO;
        for &k in self.topology.triangles_at(v) {
            let t = self.topology.triangles[k as usize];
            let i = t.iter().position(|&u| u == v).unwrap_or(0);
            let p = self.point(v, s);
            let e1 = (self.point(t[(i + 1) % 3], s) - p).normalize_or_zero();
            let e2 = (self.point(t[(i + 2) % 3], s) - p).normalize_or_zero();
            n += self.face_normal(k, s) * e1.dot(e2).clamp(-1.0, 1.0).acos();
        }
        n.normalize_or_zero()
    }

    /// The pseudo-normal of `feature` of triangle `k` at `s`.
    fn feature_normal(&self, k: u32, feature: Feature, s: f32) -> Vec3 {
        let face = self.face_normal(k, s);
        match feature {
            Feature::Face => face,
            Feature::Edge(e) => {
                let other = self.topology.across[k as usize][e as usize];
                if other == NONE {
                    face
                } else {
                    (face + self.face_normal(other, s)).normalize_or_zero()
                }
            }
            Feature::Vertex(i) => {
                self.vertex_normal(self.topology.triangles[k as usize][i as usize], s)
            }
        }
    }

    /// The surface point nearest `p` at `s`; `None` for a body without triangles.
    pub fn closest(&self, p: Vec3, s: f32) -> Option<Closest> {
        let (k, d2) = self.bvh.nearest(p, |k| {
            let [a, b, c] = self.triangle(k, s);
            closest_on_triangle(p, a, b, c).0.distance_squared(p)
        })?;
        Some(self.closest_on(k, d2, p, s))
    }

    /// The closest point of `p` on triangle `k`, `d2` its squared distance.
    fn closest_on(&self, k: u32, d2: f32, p: Vec3, s: f32) -> Closest {
        let [a, b, c] = self.triangle(k, s);
        let (q, feature, w) = closest_on_triangle(p, a, b, c);
        let n = self.feature_normal(k, feature, s);
        let d = d2.sqrt();
        let off = p - q;
        let sign = if off.dot(n) < 0.0 { -1.0 } else { 1.0 };
        let normal = if d > 1e-7 { off / d * sign } else { n };
        let t = self.topology.triangles[k as usize];
        let velocity = self.point_velocity(t[0]) * w.x
            + self.point_velocity(t[1]) * w.y
            + self.point_velocity(t[2]) * w.z;
        Closest {
            point: q,
            distance: sign * d,
            normal,
            velocity,
            triangle: k,
            weights: w,
        }
    }

    /// The distance within which [`Self::query`] is exact: the column
    /// spacing's reach plus half the interval's largest point motion, so a
    /// point farther from the surface than this is on the same side of it
    /// as the nearest column line at its height, at any instant.
    pub fn reach(&self) -> f32 {
        self.columns().reach
    }

    /// The surface at `p` at `s`, for solvers that ask everywhere (the
    /// fire's cells): exact near the surface, cheap far from it (where an
    /// exact search would visit most of the body).
    pub fn query(&self, p: Vec3, s: f32) -> Query {
        let cols = self.columns();
        let r = cols.reach;
        let near = self.bvh.nearest_within(p, r * r, |k| {
            let [a, b, c] = self.triangle(k, s);
            closest_on_triangle(p, a, b, c).0.distance_squared(p)
        });
        if let Some((k, d2)) = near {
            let c = self.closest_on(k, d2, p, s);
            return Query {
                distance: c.distance,
                normal: c.normal,
                velocity: c.velocity,
            };
        }
        let (lo, hi) = self.bvh.bounds();
        let outside_box = (lo - p).max(p - hi).max(Vec3::ZERO).length();
        let column = ((Vec2::new(p.x, p.z) - cols.origin) / cols.cell).round();
        let hits = (column.x >= 0.0
            && column.y >= 0.0
            && (column.x as usize) < cols.n[0]
            && (column.y as usize) < cols.n[1])
            .then(|| &cols.crossings[column.x as usize * cols.n[1] + column.y as usize]);
        let below = hits.map_or(0, |h| h.partition_point(|c| c.0 < p.y));
        let inside = below % 2 == 1;
        // The nearest crossing up or down the vertical.
        let nearest = hits.and_then(|h| {
            let up = h.get(below).map(|c| (c.0 - p.y, c.1, Vec3::Y));
            let down = below
                .checked_sub(1)
                .map(|i| (p.y - h[i].0, h[i].1, Vec3::NEG_Y));
            match (up, down) {
                (Some(u), Some(d)) => Some(if u.0 <= d.0 { u } else { d }),
                (u, d) => u.or(d),
            }
        });
        let (velocity, towards) = nearest.map_or((Vec3::ZERO, Vec3::Y), |n| (n.1, n.2));
        if inside {
            Query {
                distance: -r,
                normal: -towards,
                velocity,
            }
        } else {
            Query {
                distance: r.max(outside_box),
                normal: -towards,
                velocity,
            }
        }
    }

    fn columns(&self) -> &Columns {
        self.columns.get_or_init(|| self.build_columns())
    }

    fn build_columns(&self) -> Columns {
        let (lo, hi) = self.bvh.bounds();
        let size = (hi - lo).max(Vec3::splat(1e-6));
        // 5 mm apart on a person (an exact search visits the triangles
        // within the reach: its cost grows with the reach squared), finer
        // on a small body, at most 1024 lines a side.
        let cell = 0.005f32
            .min(size.x.max(size.z) / 64.0)
            .max(size.x.max(size.z) / 1023.0)
            .max(1e-6);
        let n = [
            (size.x / cell).ceil() as usize + 1,
            (size.z / cell).ceil() as usize + 1,
        ];
        let origin = Vec2::new(lo.x, lo.z);
        // An irrational nudge keeps lines off shared edges and vertices, so
        // no crossing is counted twice or missed.
        let nudge = Vec2::new(0.000_731, 0.000_417) * cell;
        let mut crossings: Vec<Vec<(f32, Vec3)>> = vec![Vec::new(); n[0] * n[1]];
        let mut motion = 0.0f32;
        for v in 0..self.a.len() {
            motion = motion.max(self.a[v].distance(self.b[v]));
        }
        for (k, t) in self.topology.triangles.iter().enumerate() {
            let [a, b, c] = self.triangle(k as u32, 0.5);
            let (pa, pb, pc) = (
                Vec2::new(a.x, a.z),
                Vec2::new(b.x, b.z),
                Vec2::new(c.x, c.z),
            );
            let area = (pb - pa).perp_dot(pc - pa);
            if area.abs() < 1e-12 {
                continue;
            }
            let (tlo, thi) = (pa.min(pb).min(pc), pa.max(pb).max(pc));
            let i0 = (((tlo.x - origin.x) / cell).floor().max(0.0)) as usize;
            let j0 = (((tlo.y - origin.y) / cell).floor().max(0.0)) as usize;
            let i1 = (((thi.x - origin.x) / cell).ceil() as usize).min(n[0] - 1);
            let j1 = (((thi.y - origin.y) / cell).ceil() as usize).min(n[1] - 1);
            let vel = t.map(|v| self.point_velocity(v));
            for i in i0..=i1 {
                for j in j0..=j1 {
                    let q = origin + Vec2::new(i as f32, j as f32) * cell + nudge;
                    let wb = (q - pa).perp_dot(pc - pa) / area;
                    let wc = (pb - pa).perp_dot(q - pa) / area;
                    let wa = 1.0 - wb - wc;
                    if wa < 0.0 || wb < 0.0 || wc < 0.0 {
                        continue;
                    }
                    let y = a.y * wa + b.y * wb + c.y * wc;
                    crossings[i * n[1] + j].push((y, vel[0] * wa + vel[1] * wb + vel[2] * wc));
                }
            }
        }
        for c in &mut crossings {
            c.sort_by(|p, q| p.0.total_cmp(&q.0));
        }
        Columns {
            origin: origin + nudge,
            cell,
            n,
            crossings,
            // The line is at most half a diagonal away, the surface moves at
            // most half the interval's motion from its middle, and a cell
            // of margin.
            reach: cell * (0.5 * std::f32::consts::SQRT_2 + 1.0) + 0.5 * motion,
        }
    }

    /// The box holding the surface over the whole interval.
    pub fn bounds(&self) -> (Vec3, Vec3) {
        self.bvh.bounds()
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    /// A closed, outward-wound UV sphere of radius `r` about `c`.
    pub(crate) fn sphere(c: Vec3, r: f32, n: u32) -> (Topology, Vec<Vec3>) {
        let mut pts = vec![c + Vec3::Y * r];
        for j in 1..n {
            let th = std::f32::consts::PI * j as f32 / n as f32;
            for i in 0..2 * n {
                let ph = std::f32::consts::PI * i as f32 / n as f32;
                pts.push(c + Vec3::new(th.sin() * ph.cos(), th.cos(), -th.sin() * ph.sin()) * r);
            }
        }
        pts.push(c - Vec3::Y * r);
        let ring = |j: u32, i: u32| 1 + (j - 1) * 2 * n + i % (2 * n);
        let (mut counts, mut idx) = (Vec::new(), Vec::new());
        for i in 0..2 * n {
            counts.push(3);
            idx.extend([0, ring(1, i), ring(1, i + 1)]);
        }
        for j in 1..n - 1 {
            for i in 0..2 * n {
                counts.push(4);
                idx.extend([
                    ring(j, i),
                    ring(j + 1, i),
                    ring(j + 1, i + 1),
                    ring(j, i + 1),
                ]);
            }
        }
        let last = pts.len() as u32 - 1;
        for i in 0..2 * n {
            counts.push(3);
            idx.extend([last, ring(n - 1, i + 1), ring(n - 1, i)]);
        }
        let idx: Vec<i32> = idx.into_iter().map(|v| v as i32).collect();
        (
            Topology::from_polygons(&counts, &idx, pts.len()).unwrap(),
            pts,
        )
    }

    #[test]
    fn sphere_distance_sign_and_velocity() {
        let (topo, a) = sphere(Vec3::ZERO, 1.0, 24);
        assert_eq!((topo.boundary_edges, topo.non_manifold_edges), (0, 0));
        let b: Vec<Vec3> = a.iter().map(|p| *p * 1.5 + Vec3::Z).collect();
        let s = SweptSurface::new(Arc::new(topo), None, Arc::new(a), Arc::new(b), 0.5);
        for i in 0..100 {
            let f = i as f32;
            let dir = Vec3::new((f * 0.7).sin(), (f * 1.3).cos(), (f * 0.29).sin()).normalize();
            for (r, want_sign) in [(0.5f32, -1.0f32), (1.3, 1.0)] {
                // At s = 0 the unit sphere.
                let c = s.closest(dir * r, 0.0).unwrap();
                assert_eq!(c.distance.signum(), want_sign, "r {r} dir {dir}");
                assert!(
                    (c.distance - (r - 1.0)).abs() < 0.02,
                    "{} vs {}",
                    c.distance,
                    r - 1.0
                );
                assert!(c.normal.dot(dir) > 0.99);
                // Velocity of a point on the sphere: (0.5 p + z) / 0.5 s.
                let want = (c.point * 0.5 + Vec3::Z) / 0.5;
                assert!((c.velocity - want).length() < 1e-4);
            }
            // Halfway: radius 1.25 about z/2.
            let c = s.closest(Vec3::Z * 0.5 + dir * 1.0, 0.5).unwrap();
            assert!((c.distance + 0.25).abs() < 0.02, "{}", c.distance);
        }
    }

    #[test]
    fn query_is_exact_near_and_a_bound_with_the_right_side_far() {
        let (topo, a) = sphere(Vec3::new(0.0, 1.6, 0.0), 0.12, 32);
        let b: Vec<Vec3> = a.iter().map(|p| *p + Vec3::new(0.0, 0.01, 0.03)).collect();
        let sf = SweptSurface::new(Arc::new(topo), None, Arc::new(a), Arc::new(b), 1.0 / 24.0);
        let r = sf.reach();
        assert!(r > 0.0 && r < 0.05, "reach {r}");
        let (mut near, mut far) = (0, 0);
        for i in 0..2000 {
            let f = i as f32;
            let dir = Vec3::new((f * 0.37).sin(), (f * 0.53).cos(), (f * 0.71).sin());
            // Every other point within 2 cm of the surface, the rest anywhere.
            let radius = if i % 2 == 0 {
                0.12 + 0.02 * (f * 0.91).sin()
            } else {
                0.25 * (f * 0.13).cos().abs()
            };
            let p = Vec3::new(0.0, 1.6, 0.0) + dir.normalize() * radius;
            let s = (f * 0.1).fract();
            let exact = sf.closest(p, s).unwrap();
            let q = sf.query(p, s);
            assert_eq!(q.distance < 0.0, exact.distance < 0.0, "side at {p}");
            if exact.distance.abs() < r {
                assert_eq!(q.distance, exact.distance);
                assert_eq!(q.velocity, exact.velocity);
                near += 1;
            } else {
                assert!(
                    q.distance.abs() <= exact.distance.abs() + 1e-6,
                    "not a bound at {p}"
                );
                assert!(q.distance.abs() >= r);
                far += 1;
            }
        }
        assert!(near > 100 && far > 100, "{near} near, {far} far");
    }

    #[test]
    fn triangle_frame_turns_with_the_triangle() {
        let (topo, a) = sphere(Vec3::ZERO, 1.0, 8);
        let rot = Quat::from_rotation_y(0.7);
        let b: Vec<Vec3> = a.iter().map(|p| rot * *p).collect();
        let s = SweptSurface::new(Arc::new(topo), None, Arc::new(a), Arc::new(b), 1.0);
        for k in 0..20 {
            let (q0, q1) = (s.triangle_frame(k, 0.0), s.triangle_frame(k, 1.0));
            assert!((q1 * q0.inverse()).angle_between(rot) < 1e-4);
        }
    }
}
