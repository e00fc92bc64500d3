//! Groom: copies the authored strand onto root points on the head (thesis
//! §8.1), in character space. Roots lie on the head sphere inside a scalp
//! cap (a golden-angle spiral, rotated by the seed) or on an OBJ mesh
//! (a named group's vertices, or area-weighted random points on faces inside
//! the cap). Each strand leaves along its root normal bent toward `comb`,
//! with seeded, bounded variation of length, turns, phase and radius.
//!
//! ```
//! use firehair::hair::groom::sphere_roots;
//! use glam::Vec3;
//! let roots = sphere_roots(Vec3::ZERO, 1.0, Vec3::Y, 60.0, 10, 1);
//! assert_eq!(roots.len(), 10);
//! assert!(roots.iter().all(|r| (r.position.length() - 1.0).abs() < 1e-5 && r.normal.y >= 0.49));
//! ```

use glam::{Quat, Vec3};

use super::error::GroomError;
use super::helix::{arc_length, artist_strand, helix, resample, HelixShape};
use super::mesh_shape::MeshShape;
use super::parameters::{CurveLength, GroomParameters, HairParameters, Scalp, StrandSource};
use crate::body::curves::CurveKind;
use crate::body::strand_curves::CurveFrames;
use crate::body::Body;
use crate::files::obj::ObjData;
use crate::tools::noise::random01;

/// A root point on the scalp (character space).
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Root {
    /// Position (m).
    pub position: Vec3,
    /// Outward unit normal.
    pub normal: Vec3,
}

/// One groomed strand in character space, root first.
#[derive(Debug, Clone, PartialEq)]
pub struct GroomedStrand {
    /// Vertices (m).
    pub points: Vec<Vec3>,
    /// The root it grows from.
    pub root: Root,
}

/// `count` roots on a sphere inside the cap of half-angle `cap_deg` around `dir`.
pub fn sphere_roots(
    centre: Vec3,
    radius: f32,
    dir: Vec3,
    cap_deg: f32,
    count: u32,
    seed: u64,
) -> Vec<Root> {
    let axis = dir.try_normalize().unwrap_or(Vec3::Y);
    let to_axis = Quat::from_rotation_arc(Vec3::Y, axis);
    let cos_cap = cap_deg.to_radians().cos();
    let golden = std::f32::consts::PI * (3.0 - 5.0f32.sqrt());
    let spin = std::f32::consts::TAU * random01(seed, 0);
    (0..count)
        .map(|i| {
            let c = 1.0 - (1.0 - cos_cap) * (i as f32 + 0.5) / count as f32;
            let s = (1.0 - c * c).max(0.0).sqrt();
            let phi = spin + golden * i as f32;
            let n = to_axis * Vec3::new(s * phi.cos(), c, s * phi.sin());
            Root {
                position: centre + n * radius,
                normal: n,
            }
        })
        .collect()
}

/// Most roots a mesh group may give (as many as `groom.strands` allows).
pub const MAX_MESH_ROOTS: usize = 10_000;

/// Roots on a mesh: the vertices of `group`, or (empty group) `count`
/// area-weighted random points on faces whose direction from `centre` lies in the cap.
pub fn mesh_roots(
    obj: &ObjData,
    group: &str,
    centre: Vec3,
    dir: Vec3,
    cap_deg: f32,
    count: u32,
    seed: u64,
) -> Result<Vec<Root>, GroomError> {
    // Area-weighted vertex normals.
    let mut vn = vec![Vec3::ZERO; obj.vertices.len()];
    for t in &obj.triangles {
        let [a, b, c] = t.map(|i| obj.vertices[i]);
        let n = (b - a).cross(c - a);
        for &i in t {
            vn[i] += n;
        }
    }
    let vnormal = |i: usize| {
        vn[i].try_normalize().unwrap_or_else(|| {
            (obj.vertices[i] - centre)
                .try_normalize()
                .unwrap_or(Vec3::Y)
        })
    };
    if !group.is_empty() {
        let g = obj
            .group(group)
            .ok_or_else(|| GroomError::NoGroup(group.to_string()))?;
        if g.is_empty() {
            return Err(GroomError::EmptyGroup(group.to_string()));
        }
        if g.len() > MAX_MESH_ROOTS {
            return Err(GroomError::LargeGroup {
                group: group.to_string(),
                vertices: g.len(),
                most: MAX_MESH_ROOTS,
            });
        }
        return Ok(g
            .iter()
            .map(|&i| Root {
                position: obj.vertices[i],
                normal: vnormal(i),
            })
            .collect());
    }
    let axis = dir.try_normalize().unwrap_or(Vec3::Y);
    let cos_cap = cap_deg.to_radians().cos();
    let mut tris = Vec::new();
    let mut cum = Vec::new();
    let mut total = 0.0f32;
    for t in &obj.triangles {
        let [a, b, c] = t.map(|i| obj.vertices[i]);
        let mid = (a + b + c) / 3.0;
        if (mid - centre)
            .try_normalize()
            .is_some_and(|d| d.dot(axis) >= cos_cap)
        {
            total += 0.5 * (b - a).cross(c - a).length();
            tris.push(*t);
            cum.push(total);
        }
    }
    if total.is_nan() || total <= 0.0 {
        return Err(GroomError::NoCapFaces);
    }
    Ok(area_picks(&cum, count, seed)
        .map(|(k, u, v)| {
            let [a, b, c] = tris[k];
            let (pa, pb, pc) = (obj.vertices[a], obj.vertices[b], obj.vertices[c]);
            let n = (vnormal(a) * (1.0 - u - v) + vnormal(b) * u + vnormal(c) * v)
                .try_normalize()
                .unwrap_or(Vec3::Y);
            Root {
                position: pa + (pb - pa) * u + (pc - pa) * v,
                normal: n,
            }
        })
        .collect())
}

/// A value varied by ± `fraction` with a seeded uniform number.
fn vary(base: f32, fraction: f32, seed: u64, index: u64) -> f32 {
    base * (1.0 + fraction * (2.0 * random01(seed, index) - 1.0))
}

/// The artist strand of a non-helix source, in the strand frame (axis +z).
fn artist_points(hair: &HairParameters) -> Result<Option<Vec<Vec3>>, GroomError> {
    let pts = match hair.source {
        StrandSource::Helix => return Ok(None),
        StrandSource::Points => hair.curve_points.clone(),
        StrandSource::Obj => {
            if hair.curve_file.is_empty() {
                return Err(GroomError::NoCurveFile);
            }
            let obj = ObjData::load(std::path::Path::new(&hair.curve_file))
                .map_err(GroomError::CurveFile)?;
            let first = (obj.polylines().into_iter().next())
                .ok_or_else(|| GroomError::NoPolyline(hair.curve_file.clone()))?;
            first.iter().map(|&i| obj.vertices[i]).collect()
        }
    };
    Ok(Some(pts))
}

/// Least cosine between a strand's leaving direction and its root normal.
const MIN_LEAVE: f32 = 0.2;

/// Grooms every strand (character space), deterministic for the seed.
pub fn groom(
    groom: &GroomParameters,
    hair: &HairParameters,
    head_centre: Vec3,
    head_radius: f32,
) -> Result<Vec<GroomedStrand>, GroomError> {
    groom_checked(groom, hair, head_centre, head_radius).map(|(strands, _)| strands)
}

/// As [`groom`], with the warnings for the user about the inputs: a head
/// mesh that is open or wound inward ([`MeshShape::warning`]), one line
/// each. The library prints nothing; set-up checks pass them on.
pub fn groom_checked(
    groom: &GroomParameters,
    hair: &HairParameters,
    head_centre: Vec3,
    head_radius: f32,
) -> Result<(Vec<GroomedStrand>, Vec<String>), GroomError> {
    let mut warnings = Vec::new();
    let roots = match groom.scalp {
        Scalp::Sphere => sphere_roots(
            head_centre,
            head_radius,
            groom.cap_direction,
            groom.cap_angle,
            groom.strands,
            groom.seed,
        ),
        Scalp::Mesh => {
            if groom.mesh.is_empty() {
                return Err(GroomError::NoMesh);
            }
            let obj = ObjData::load(std::path::Path::new(&groom.mesh)).map_err(GroomError::Mesh)?;
            let shape = MeshShape::of(&obj.vertices, &obj.triangles);
            warnings.extend(shape.warning(&groom.mesh, groom.mesh_collider));
            mesh_roots(
                &obj,
                &groom.mesh_group,
                head_centre,
                groom.cap_direction,
                groom.cap_angle,
                groom.strands,
                groom.seed,
            )?
        }
    };
    Ok((groom_roots(groom, hair, &roots)?, warnings))
}

/// `count` seeded, area-weighted points on triangles whose cumulative
/// areas are `cum` (the last is the total): each the triangle's place in
/// the list and barycentric `(u, v)` uniform over it.
fn area_picks(cum: &[f32], count: u32, seed: u64) -> impl Iterator<Item = (usize, f32, f32)> + '_ {
    let total = cum.last().copied().unwrap_or(0.0);
    (0..count as u64).map(move |i| {
        let pick = random01(seed, 3 * i) * total;
        let k = cum.partition_point(|&c| c < pick).min(cum.len() - 1);
        let (mut u, mut v) = (random01(seed, 3 * i + 1), random01(seed, 3 * i + 2));
        if u + v > 1.0 {
            (u, v) = (1.0 - u, 1.0 - v);
        }
        (k, u, v)
    })
}

/// `count` roots scattered over the body's scalp triangles at the rest
/// frame, area-weighted and seeded, each with the smoothed vertex normal
/// there (shot space).
pub fn body_roots(body: &Body, count: u32, seed: u64) -> Vec<Root> {
    let rest = body.frame_points(body.rest_frame());
    let normals = body.rest_normals();
    let topo = body.topology();
    let mut cum = Vec::with_capacity(body.scalp_triangles().len());
    let mut total = 0.0f32;
    for &k in body.scalp_triangles() {
        let [a, b, c] = topo.triangles[k as usize].map(|v| rest[v as usize]);
        total += 0.5 * (b - a).cross(c - a).length();
        cum.push(total);
    }
    let tris = body.scalp_triangles();
    area_picks(&cum, count, seed)
        .map(|(k, u, v)| {
            let t = topo.triangles[tris[k] as usize];
            let [pa, pb, pc] = t.map(|v| rest[v as usize]);
            let [na, nb, nc] = t.map(|v| normals[v as usize]);
            let face = (pb - pa).cross(pc - pa).normalize_or_zero();
            let n = (na * (1.0 - u - v) + nb * u + nc * v)
                .try_normalize()
                .unwrap_or(face);
            Root {
                position: pa + (pb - pa) * u + (pc - pa) * v,
                normal: n,
            }
        })
        .collect()
}

/// Grooms every strand on the body's scalp (shot space, at the rest frame).
pub fn groom_body(
    groom: &GroomParameters,
    hair: &HairParameters,
    body: &Body,
) -> Result<Vec<GroomedStrand>, GroomError> {
    groom_roots(groom, hair, &body_roots(body, groom.strands, groom.seed))
}

/// Farthest an artist curve's root may be from the body's skin at the
/// start frame (m).
pub const MAX_ROOT_GAP: f32 = 0.01;

/// The artist's groom (`shot.groom_curves`, thesis §8.1's artist curves) at
/// the rest frame: each curve evaluated ([`crate::body::curves`]) and
/// resampled to `hair.divisions` vertices equally spaced in arc length,
/// root first, its root on the body's skin (within [`MAX_ROOT_GAP`]) with
/// the skin's normal there.
pub fn groom_curves(
    curves: &CurveFrames,
    hair: &HairParameters,
    body: &Body,
    fps: f32,
) -> Result<Vec<GroomedStrand>, GroomError> {
    let n = hair.divisions as usize;
    let shortest = (0..curves.len())
        .map(|c| curves.segments(c))
        .min()
        .unwrap_or(1);
    let per_segment = match curves.form().kind {
        CurveKind::Linear => 1,
        CurveKind::Cubic(_) => (4 * n).div_ceil(shortest.max(1)),
    };
    let strands = curves.strands(body.rest_frame(), per_segment, fps)?;
    let (surface, s) = body.surface_at(0.0);
    strands
        .iter()
        .enumerate()
        .map(|(i, c)| {
            let length = arc_length(&c.points);
            if length.is_nan() || length <= 0.0 {
                return Err(GroomError::NoLength {
                    curves: curves.description().to_string(),
                    curve: i,
                });
            }
            let points = resample(&c.points, n);
            let on = surface
                .closest(points[0], s)
                .ok_or(GroomError::NoTriangles)?;
            if on.distance.abs() > MAX_ROOT_GAP {
                return Err(GroomError::RootGap {
                    curves: curves.description().to_string(),
                    curve: i,
                    gap_mm: 1000.0 * on.distance.abs(),
                    most_mm: 1000.0 * MAX_ROOT_GAP,
                });
            }
            Ok(GroomedStrand {
                root: Root {
                    position: points[0],
                    normal: surface.face_normal(on.triangle, s),
                },
                points,
            })
        })
        .collect()
}

/// Copies the strand onto `roots`.
fn groom_roots(
    groom: &GroomParameters,
    hair: &HairParameters,
    roots: &[Root],
) -> Result<Vec<GroomedStrand>, GroomError> {
    let artist = artist_points(hair)?;
    // The length every strand is varied around: `hair.length`, or an artist
    // curve's own arc length when it is kept.
    let base_length = match (&artist, hair.curve_length) {
        (Some(p), CurveLength::Keep) => arc_length(p),
        _ => hair.length,
    };
    let n = hair.divisions as usize;
    let comb = groom.comb.try_normalize();
    let seed = groom.seed.wrapping_add(0x9e37_79b9);
    roots
        .iter()
        .enumerate()
        .map(|(i, root)| {
            let k = 8 * i as u64;
            let length = vary(base_length, groom.length_variation, seed, k);
            let local = match &artist {
                None => {
                    let shape = HelixShape {
                        turns: vary(hair.turns, groom.turns_variation, seed, k + 1),
                        radius: vary(hair.radius, groom.radius_variation, seed, k + 2),
                        length,
                        divisions: hair.divisions,
                        phase: std::f32::consts::TAU
                            * groom.phase_variation
                            * random01(seed, k + 3),
                    };
                    helix(&shape, &hair.profile)
                }
                Some(p) => artist_strand(p, length, n).ok_or(GroomError::ShortArtistStrand)?,
            };
            // The leaving direction: the normal bent toward the comb.
            // A comb pointing into the head would grow the strand inside the
            // skull: only its tangential part counts there, and the strand
            // always leaves at least slightly outward.
            let dir = match comb {
                Some(c) => {
                    let n = root.normal;
                    let c = if c.dot(n) < 0.0 {
                        (c - n * c.dot(n))
                            .try_normalize()
                            .unwrap_or_else(|| n.any_orthonormal_vector())
                    } else {
                        c
                    };
                    let d = n.lerp(c, groom.comb_strength).try_normalize().unwrap_or(n);
                    let out = d.dot(n);
                    if out < MIN_LEAVE {
                        (d + n * (MIN_LEAVE - out)).try_normalize().unwrap_or(n)
                    } else {
                        d
                    }
                }
                None => root.normal,
            };
            let rot = Quat::from_rotation_arc(Vec3::Z, dir);
            Ok(GroomedStrand {
                points: local.iter().map(|p| root.position + rot * *p).collect(),
                root: *root,
            })
        })
        .collect()
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn groom_is_seeded_bounded_and_leaves_along_the_comb() {
        let g = GroomParameters::default();
        let h = HairParameters::default();
        let a = groom(&g, &h, Vec3::ZERO, 0.1).unwrap();
        let b = groom(&g, &h, Vec3::ZERO, 0.1).unwrap();
        assert_eq!(a, b);
        assert_eq!(a.len(), 30);
        for s in &a {
            assert_eq!(s.points[0], s.root.position);
            // Axis length within the variation bound (arc ≥ axis).
            let axis = s.points.last().unwrap().distance(s.points[0]);
            assert!(
                axis <= h.length * 1.2 + 2.0 * h.radius * 1.2 + 1e-4,
                "{axis}"
            );
            let d = (s.points[1] - s.points[0]).normalize();
            assert!(d.dot(s.root.normal) > 0.0);
        }
        let c = groom(&GroomParameters { seed: 2, ..g }, &h, Vec3::ZERO, 0.1).unwrap();
        assert_ne!(a, c);
    }

    #[test]
    fn artist_curves_are_scaled_to_length_or_keep_their_own() {
        // A 0.7 m curve (0.4 m up, 0.3 m across), no length variation.
        let g = GroomParameters {
            strands: 3,
            length_variation: 0.0,
            ..Default::default()
        };
        let mut h = HairParameters {
            source: StrandSource::Points,
            curve_points: vec![
                Vec3::ZERO,
                Vec3::new(0.0, 0.0, 0.4),
                Vec3::new(0.3, 0.0, 0.4),
            ],
            ..Default::default()
        };
        let lengths = |h: &HairParameters| -> Vec<f32> {
            groom(&g, h, Vec3::ZERO, 0.1)
                .unwrap()
                .iter()
                .map(|s| arc_length(&s.points))
                .collect()
        };
        assert_eq!(h.curve_length, CurveLength::Scale);
        // Resampling cuts the corner, so arcs come out a little short.
        for l in lengths(&h) {
            assert!((l - h.length).abs() < 0.02 * h.length, "scaled: {l}");
        }
        h.curve_length = CurveLength::Keep;
        for l in lengths(&h) {
            assert!((l - 0.7).abs() < 0.02 * 0.7, "kept: {l}");
        }
        // Variation still varies the kept length per strand, within its bound.
        let varied = groom(
            &GroomParameters {
                length_variation: 0.2,
                ..g.clone()
            },
            &h,
            Vec3::ZERO,
            0.1,
        )
        .unwrap();
        for s in &varied {
            let l = arc_length(&s.points);
            assert!((0.7 * 0.8 * 0.98..=0.7 * 1.2).contains(&l), "{l}");
        }
    }

    #[test]
    fn mesh_roots_from_group_and_scatter() {
        let obj = ObjData::parse(
            "v -1 1 -1\nv 1 1 -1\nv 1 1 1\nv -1 1 1\ng top\nf 1 2 3 4\ng bottom\nv 0 -1 0\nv 1 -1 0\nv 0 -1 1\nf 5 6 7\n",
        )
        .unwrap();
        let r = mesh_roots(&obj, "top", Vec3::ZERO, Vec3::Y, 90.0, 5, 1).unwrap();
        assert_eq!(r.len(), 4);
        let s = mesh_roots(&obj, "", Vec3::ZERO, Vec3::Y, 45.0, 20, 3).unwrap();
        assert_eq!(s.len(), 20);
        assert!(s
            .iter()
            .all(|r| (r.position.y - 1.0).abs() < 1e-6 && r.normal.y.abs() > 0.99));
        assert!(mesh_roots(&obj, "nope", Vec3::ZERO, Vec3::Y, 45.0, 2, 1).is_err());
    }
}
