//! The studio's strands as curves over the shot's frames: a batch of curves
//! (one [`CurveForm`], fixed vertex counts) with its control points at every
//! frame in shot space, from a USD `BasisCurves` prim ([`super::usd_curves`])
//! or an OBJ sequence of polylines (`l` elements, one file per frame, the
//! same vertex counts in every file). They serve two modes:
//! - `shot.groom_curves`: the artist's groom, read at the rest frame; its
//!   strands are simulated by firehair's rods (thesis §8.1, "artist curves");
//! - `shot.hair_curves` / `shot.hair_obj_sequence`: hair already simulated
//!   elsewhere, which *is* the hair at every frame; the rod solver is skipped.
//!
//! Velocities come from the curves' own per-vertex velocities when they are
//! given (USD `velocities`; the JSON sidecar firehair writes beside its own
//! hair OBJs), else from the samples: central differences of the control
//! points over the neighbouring frames (one-sided at the ends of the range).
//!
//! ```
//! use firehair::body::curves::{CurveForm, CurveKind, Wrap};
//! use firehair::body::strand_curves::CurveFrames;
//! use glam::Vec3;
//! let form = CurveForm { kind: CurveKind::Linear, wrap: Wrap::Nonperiodic };
//! let at = |x: f32| vec![Vec3::new(x, 0.0, 0.0), Vec3::new(x, 1.0, 0.0)];
//! let c = CurveFrames::new(form, vec![2], 10, vec![at(0.0), at(0.1), at(0.3)], None, None, "doc".into()).unwrap();
//! let s = c.strands(11, 1, 10.0).unwrap();
//! assert_eq!(s[0].points, at(0.1));
//! assert!((s[0].velocities[0].x - 1.5).abs() < 1e-5); // (0.3 − 0.0) / (2 / 10 fps)
//! ```

use std::ops::RangeInclusive;
use std::path::Path;

use glam::Vec3;
use rayon::prelude::*;

use super::curves::{CurveForm, CurveKind, Wrap};
use super::obj_sequence::frame_path;
use super::parameters::{ShotParameters, UpAxis};
use super::{check_regular_file, in_bounds, BodyError, CurveFramesError, MAX_SAMPLED_POINTS};
use crate::files::obj::{read_text, ObjData, MAX_OBJ_BYTES};
use crate::files::strand_sidecar::{read_sidecar, Sidecar};

/// Most curves a batch may hold.
pub const MAX_CURVES: usize = 100_000;

/// A batch of curves at consecutive shot frames.
#[derive(Debug, Clone, PartialEq)]
pub struct CurveFrames {
    form: CurveForm,
    counts: Vec<usize>,
    first_frame: i64,
    /// Control points of every curve, concatenated, per frame.
    points: Vec<Vec<Vec3>>,
    /// Control-point velocities (m/s) per frame, when the source gives them.
    velocities: Option<Vec<Vec<Vec3>>>,
    /// Root radius of each curve (m), when the source gives it.
    radii: Option<Vec<f32>>,
    description: String,
}

/// One evaluated strand: the curve's polyline and the velocity of each of
/// its points.
#[derive(Debug, Clone, PartialEq)]
pub struct CurveStrand {
    /// Points, root first (shot space, m).
    pub points: Vec<Vec3>,
    /// Velocity of each point (m/s).
    pub velocities: Vec<Vec3>,
}

impl CurveFrames {
    /// A batch whose frame 0 is shot frame `first_frame`, checked: vertex
    /// counts the form can interpolate, the same number of points at every
    /// frame, finite values, and the limits.
    pub fn new(
        form: CurveForm,
        counts: Vec<usize>,
        first_frame: i64,
        points: Vec<Vec<Vec3>>,
        velocities: Option<Vec<Vec<Vec3>>>,
        radii: Option<Vec<f32>>,
        description: String,
    ) -> Result<Self, BodyError> {
        let bad = |error: CurveFramesError| BodyError::Curves {
            curves: description.clone(),
            error,
        };
        if counts.is_empty() {
            return Err(bad(CurveFramesError::NoCurves));
        }
        if counts.len() > MAX_CURVES {
            return Err(bad(CurveFramesError::TooManyCurves {
                curves: counts.len(),
                most: MAX_CURVES,
            }));
        }
        form.check_counts(&counts).map_err(|e| bad(e.into()))?;
        let total: usize = counts.iter().sum();
        if points.is_empty() {
            return Err(bad(CurveFramesError::NoFrames));
        }
        if points.len().saturating_mul(total) > MAX_SAMPLED_POINTS {
            return Err(bad(CurveFramesError::TooManyPoints {
                frames: points.len(),
                points: total,
                most: MAX_SAMPLED_POINTS,
            }));
        }
        let check = |what: &'static str, frames: &[Vec<Vec3>]| -> Result<(), BodyError> {
            for (k, f) in frames.iter().enumerate() {
                let frame = first_frame + k as i64;
                if f.len() != total {
                    return Err(bad(CurveFramesError::TopologyChanges {
                        what,
                        frame,
                        found: f.len(),
                        vertices: total,
                    }));
                }
                if let Some(index) = f.iter().position(|p| !in_bounds(*p)) {
                    return Err(bad(CurveFramesError::OutOfBounds {
                        what,
                        index,
                        frame,
                        value: f[index],
                    }));
                }
            }
            Ok(())
        };
        check("points", &points)?;
        if let Some(v) = &velocities {
            if v.len() != points.len() {
                return Err(bad(CurveFramesError::VelocityFrames {
                    velocities: v.len(),
                    points: points.len(),
                }));
            }
            check("velocities", v)?;
        }
        if let Some(r) = &radii {
            if r.len() != counts.len() || r.iter().any(|r| !(r.is_finite() && *r >= 0.0)) {
                return Err(bad(CurveFramesError::Widths {
                    widths: r.len(),
                    curves: counts.len(),
                }));
            }
        }
        Ok(Self {
            form,
            counts,
            first_frame,
            points,
            velocities,
            radii,
            description,
        })
    }

    /// The form of the curves.
    pub fn form(&self) -> CurveForm {
        self.form
    }

    /// Curves in the batch.
    pub fn len(&self) -> usize {
        self.counts.len()
    }

    /// Whether the batch is empty (never, once built).
    pub fn is_empty(&self) -> bool {
        self.counts.is_empty()
    }

    /// `file:prim` or the OBJ pattern, for messages.
    pub fn description(&self) -> &str {
        &self.description
    }

    /// Root radius of each curve (m), when the source gives it.
    pub fn radii(&self) -> Option<&[f32]> {
        self.radii.as_deref()
    }

    /// The shot frames held.
    pub fn frames(&self) -> RangeInclusive<i64> {
        self.first_frame..=self.first_frame + self.points.len() as i64 - 1
    }

    /// Segments of the curve of `count` vertices.
    pub fn segments(&self, curve: usize) -> usize {
        self.form.segments(self.counts[curve]).unwrap_or(1)
    }

    fn index(&self, frame: i64) -> Result<usize, BodyError> {
        if !self.frames().contains(&frame) {
            return Err(BodyError::Curves {
                curves: self.description.clone(),
                error: CurveFramesError::FrameOutside {
                    frame,
                    first: *self.frames().start(),
                    last: *self.frames().end(),
                },
            });
        }
        Ok((frame - self.first_frame) as usize)
    }

    /// Control-point velocities at frame index `k`: given, else central
    /// differences over the neighbouring frames at `fps`.
    fn control_velocities(&self, k: usize, fps: f32) -> Vec<Vec3> {
        if let Some(v) = &self.velocities {
            return v[k].clone();
        }
        let last = self.points.len() - 1;
        let (a, b) = (k.saturating_sub(1), (k + 1).min(last));
        if a == b {
            return vec![Vec3::ZERO; self.points[k].len()];
        }
        let dt = (b - a) as f32 / fps;
        self.points[b]
            .iter()
            .zip(&self.points[a])
            .map(|(p, q)| (*p - *q) / dt)
            .collect()
    }

    /// Every curve at shot frame `frame` evaluated as a polyline with
    /// `per_segment` points a segment (see [`CurveForm::evaluate`]), with
    /// the velocity of each point, at a shot of `fps` frames a second.
    pub fn strands(
        &self,
        frame: i64,
        per_segment: usize,
        fps: f32,
    ) -> Result<Vec<CurveStrand>, BodyError> {
        let k = self.index(frame)?;
        let v = self.control_velocities(k, fps);
        let mut start = 0;
        let mut out = Vec::with_capacity(self.counts.len());
        for &n in &self.counts {
            let range = start..start + n;
            start += n;
            // Counts were checked at build: both evaluate.
            let points = self
                .form
                .evaluate(&self.points[k][range.clone()], per_segment)
                .unwrap_or_default();
            let velocities = self
                .form
                .evaluate(&v[range], per_segment)
                .unwrap_or_default();
            out.push(CurveStrand { points, velocities });
        }
        Ok(out)
    }
}

const KEY: &str = "shot.hair_obj_sequence";

/// Reads `shot.hair_obj_sequence` for shot frames `frames`: every file's
/// polylines, root first, as linear curves (with velocities and radii from
/// firehair's JSON sidecars when every frame has one).
pub fn read_obj_sequence(
    shot: &ShotParameters,
    frames: RangeInclusive<i64>,
) -> Result<CurveFrames, BodyError> {
    let pattern = shot.hair_obj_sequence.as_str();
    let offset = shot.frame_offset;
    if offset.fract() != 0.0 {
        return Err(BodyError::FractionalOffset { offset });
    }
    let err = |file: &str, message: String| BodyError::File {
        key: KEY,
        file: file.to_string(),
        message,
    };
    let first = *frames.start();
    let paths: Vec<String> = frames
        .map(|f| frame_path(pattern, f + offset as i64).map_err(|e| err(pattern, e.to_string())))
        .collect::<Result<_, _>>()?;
    let to_shot = |p: Vec3| {
        let p = p * shot.obj_scale;
        match shot.obj_up_axis {
            UpAxis::Y => p,
            UpAxis::Z => Vec3::new(p.x, p.z, -p.y),
        }
    };
    type Frame = (Vec<usize>, Vec<Vec3>, Option<(Vec<f32>, Vec<Vec3>)>);
    let read = |path: &String| -> Result<Frame, BodyError> {
        check_regular_file(path).map_err(|e| err(path, e.to_string()))?;
        let text =
            read_text(Path::new(path), MAX_OBJ_BYTES).map_err(|e| err(path, e.to_string()))?;
        let obj = ObjData::parse(&text).map_err(|e| err(path, e.to_string()))?;
        let lines = obj.polylines();
        if lines.is_empty() {
            return Err(err(path, "has no `l` polylines (the strands)".into()));
        }
        let counts: Vec<usize> = lines.iter().map(|l| l.len()).collect();
        let points: Vec<Vec3> = lines
            .iter()
            .flatten()
            .map(|&i| to_shot(obj.vertices[i]))
            .collect();
        let side = read_sidecar(Path::new(path)).map_err(|e| err(path, e.to_string()))?;
        let side = match side {
            Some(Sidecar {
                radii,
                velocities: v,
            }) => {
                if v.len() != counts.len() || v.iter().zip(&counts).any(|(v, n)| v.len() != *n) {
                    return Err(err(
                        path,
                        "its JSON sidecar's velocities do not match the polylines".into(),
                    ));
                }
                let scale = |r: f32| r * shot.obj_scale;
                Some((
                    radii.into_iter().map(scale).collect(),
                    v.into_iter().flatten().map(to_shot).collect(),
                ))
            }
            None => None,
        };
        Ok((counts, points, side))
    };
    // Read in parallel, but report the first bad file in frame order (a
    // parallel collect into a Result returns whichever error came first).
    let results: Vec<Result<Frame, BodyError>> = paths.par_iter().map(read).collect();
    let read_all: Vec<Frame> = results.into_iter().collect::<Result<_, _>>()?;
    let counts = read_all[0].0.clone();
    if let Some(k) = read_all.iter().position(|f| f.0 != counts) {
        return Err(err(
            &paths[k],
            format!(
                "the topology changes: {} polylines of {} vertices, the first file {} of {}",
                read_all[k].0.len(),
                read_all[k].0.iter().sum::<usize>(),
                counts.len(),
                counts.iter().sum::<usize>()
            ),
        ));
    }
    let all_sidecars = read_all.iter().all(|f| f.2.is_some());
    let radii = all_sidecars.then(|| {
        read_all[0]
            .2
            .as_ref()
            .map(|s| s.0.clone())
            .unwrap_or_default()
    });
    let mut points = Vec::with_capacity(read_all.len());
    let mut velocities = Vec::with_capacity(read_all.len());
    for (_, p, side) in read_all {
        points.push(p);
        if let Some((_, v)) = side {
            velocities.push(v);
        }
    }
    let linear = CurveForm {
        kind: CurveKind::Linear,
        wrap: Wrap::Nonperiodic,
    };
    CurveFrames::new(
        linear,
        counts,
        first,
        points,
        all_sidecars.then_some(velocities),
        radii,
        format!("{KEY}: {pattern}"),
    )
}

#[cfg(test)]
mod tests {
    use super::*;

    fn linear() -> CurveForm {
        CurveForm {
            kind: CurveKind::Linear,
            wrap: Wrap::Nonperiodic,
        }
    }

    #[test]
    fn velocities_are_given_or_differenced_and_frames_are_checked() {
        let at = |y: f32| vec![Vec3::new(0.0, y, 0.0), Vec3::new(1.0, y, 0.0)];
        let c = CurveFrames::new(
            linear(),
            vec![2],
            5,
            vec![at(0.0), at(1.0), at(3.0)],
            None,
            None,
            "t".into(),
        )
        .unwrap();
        // fps 2: one-sided at the ends, central inside.
        assert_eq!(c.strands(5, 1, 2.0).unwrap()[0].velocities[0].y, 2.0);
        assert_eq!(c.strands(6, 1, 2.0).unwrap()[0].velocities[1].y, 3.0);
        assert_eq!(c.strands(7, 1, 2.0).unwrap()[0].velocities[0].y, 4.0);
        assert!(c
            .strands(8, 1, 2.0)
            .unwrap_err()
            .to_string()
            .contains("outside"));
        let given = CurveFrames::new(
            linear(),
            vec![2],
            5,
            vec![at(0.0)],
            Some(vec![vec![Vec3::X; 2]]),
            Some(vec![0.001]),
            "t".into(),
        )
        .unwrap();
        assert_eq!(
            given.strands(5, 1, 24.0).unwrap()[0].velocities,
            vec![Vec3::X; 2]
        );
        let e = CurveFrames::new(
            linear(),
            vec![2],
            0,
            vec![at(0.0), vec![Vec3::ZERO]],
            None,
            None,
            "t".into(),
        )
        .unwrap_err()
        .to_string();
        assert!(
            e.contains("the topology changes: frame 1 has 1 points"),
            "{e}"
        );
        let e = CurveFrames::new(
            linear(),
            vec![1],
            0,
            vec![vec![Vec3::ZERO]],
            None,
            None,
            "t".into(),
        )
        .unwrap_err()
        .to_string();
        assert!(e.contains("curve 0 has 1 vertices"), "{e}");
    }
}
