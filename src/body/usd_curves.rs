//! Reads a `BasisCurves` prim of a USD stage at the shot's frames: the
//! artist's groom (`shot.groom_curves`) or hair simulated elsewhere
//! (`shot.hair_curves`). Points land in shot space as the body's do (world
//! transform, `metersPerUnit`, Z up turned to Y up); `velocities` (stage
//! units per second, UsdGeom's convention) are turned by the same linear
//! map and used when the prim's transform does not move over the shot
//! (else the velocities come from the points' motion); `widths` give the
//! root radii (one constant width, one per curve, or one per vertex).
//! Value clips (per-frame layers, as firehair's own output stage writes its
//! hair) resolve as any time sample does.
//!
//! ```no_run
//! use firehair::body::{usd_curves, ShotParameters};
//! let shot = ShotParameters { usd_file: "groom.usdc".into(), ..Default::default() };
//! let c = usd_curves::read(&shot, "/Char/Groom", "shot.groom_curves", 24.0, 1..=1).unwrap();
//! assert!(c.len() > 0);
//! ```

use std::convert::Infallible;
use std::ops::RangeInclusive;

use glam::{Mat3, Vec3};
use openusd::usd::TimeCode;
use openusd::{gf, sdf};

use super::curves::CurveForm;
use super::parameters::ShotParameters;
use super::strand_curves::CurveFrames;
use super::usd_read::{apply, int_array, local_to_world, points_of, At, OpenStage};
use super::BodyError;

/// Reads the curves at `prim` (the value of scene key `key`) at shot frames
/// `frames` of a shot at `fps`.
pub fn read(
    shot: &ShotParameters,
    prim: &str,
    key: &'static str,
    fps: f32,
    frames: RangeInclusive<i64>,
) -> Result<CurveFrames, BodyError> {
    let file = shot.usd_file.as_str();
    if file.is_empty() {
        return Err(BodyError::PrimWithoutStage {
            key,
            prim: prim.to_string(),
        });
    }
    let open = OpenStage::open(shot, key, fps)?;
    let (stage, units) = (&open.stage, open.units);
    let time_code = |f: i64| open.time_code(f);
    let at = At {
        file,
        prim: prim.to_string(),
    };
    let path = sdf::Path::new(prim).map_err(|e| at.err(format!("{key}: not a prim path: {e}")))?;
    let p = stage.prim(path);
    if !at.usd("cannot read the prim", p.is_valid())? {
        return Err(at.err(format!("no such prim in the stage ({key})")));
    }
    let ty = at.usd("cannot read the prim", p.type_name())?;
    let ty = ty.map_or("typeless prim".to_string(), |t| t.as_str().to_string());
    if ty != "BasisCurves" {
        let hint = match ty.as_str() {
            "NurbsCurves" | "HermiteCurves" => ": export the groom as BasisCurves",
            _ => "",
        };
        return Err(at.err(format!("is a {ty}, not a BasisCurves{hint}")));
    }
    let token = |name: &str| -> Result<Option<String>, BodyError> {
        let v = at.usd(name, p.attribute(name).get::<sdf::Value>())?;
        Ok(v.and_then(|v| v.try_as_token())
            .map(|t| t.as_str().to_string()))
    };
    let form = CurveForm::parse(
        token("type")?.as_deref(),
        token("basis")?.as_deref(),
        token("wrap")?.as_deref(),
    )
    .map_err(|e| at.err(e.to_string()))?;
    let first = time_code(*frames.start());
    let counts_attr = p.attribute("curveVertexCounts");
    let counts = match at.usd("curveVertexCounts", counts_attr.get::<sdf::Value>())? {
        Some(v) => int_array(&at, "curveVertexCounts", Ok::<_, Infallible>(Some(v)))?,
        None => int_array(&at, "curveVertexCounts", counts_attr.get_at(first))?,
    };
    if let Some(c) = counts.iter().find(|&&c| c < 0) {
        return Err(at.err(format!("curveVertexCounts holds {c}")));
    }
    let counts: Vec<usize> = counts.into_iter().map(|c| c as usize).collect();
    let total: usize = counts.iter().sum();
    let points_attr = p.attribute("points");
    let vel_attr = p.attribute("velocities");
    let mut points = Vec::new();
    let mut velocities = Vec::new();
    let mut matrices: Vec<gf::Matrix4d> = Vec::new();
    for f in frames.clone() {
        let t = time_code(f);
        let read_points = |name: &str, attr: &openusd::usd::Attribute| match at
            .usd(name, attr.get_at::<sdf::Value>(t))?
        {
            None => Ok(None),
            Some(v) => points_of(v)
                .map(Some)
                .ok_or_else(|| at.err(format!("{name} is not a point3f[]/vector3f[]"))),
        };
        let pts = read_points("points", &points_attr)?
            .ok_or_else(|| at.err(format!("has no points at time code {}", t.value())))?;
        if pts.len() != total {
            return Err(at.err(format!(
                "the topology changes: points at time code {} has {} entries, curveVertexCounts sums to {total}",
                t.value(),
                pts.len()
            )));
        }
        let m = local_to_world(&at, &p, t)?;
        points.push(pts.iter().map(|q| units.to_shot(apply(&m, *q))).collect());
        if let Some(v) = read_points("velocities", &vel_attr)? {
            if v.len() != total {
                return Err(at.err(format!(
                    "velocities at time code {} has {} entries for {total} points",
                    t.value(),
                    v.len()
                )));
            }
            let origin = apply(&m, [0.0; 3]);
            let turn = |d: [f64; 3]| {
                let q = apply(&m, d);
                units.to_shot([q[0] - origin[0], q[1] - origin[1], q[2] - origin[2]])
            };
            velocities.push(v.into_iter().map(turn).collect::<Vec<Vec3>>());
        }
        matrices.push(m);
    }
    // Given velocities hold in a still frame; a moving transform adds its
    // own motion, which the points' differences carry.
    let still = matrices.windows(2).all(|w| w[0] == w[1]);
    let velocities = (velocities.len() == points.len() && still).then_some(velocities);
    let scale = {
        let m = matrices.first().copied().unwrap_or(gf::Matrix4d::IDENTITY);
        let a = &m.0;
        let l = Mat3::from_cols_array(&[
            a[0] as f32,
            a[1] as f32,
            a[2] as f32,
            a[4] as f32,
            a[5] as f32,
            a[6] as f32,
            a[8] as f32,
            a[9] as f32,
            a[10] as f32,
        ]);
        l.determinant().abs().cbrt() * units.meters_per_unit as f32
    };
    let radii = widths(&at, &p, first, &counts, scale)?;
    CurveFrames::new(
        form,
        counts,
        *frames.start(),
        points,
        velocities,
        radii,
        format!("{key}: {file}: {prim}"),
    )
}

/// Root radius of each curve from `widths` (diameters), scaled by `scale`.
fn widths(
    at: &At,
    p: &openusd::usd::Prim,
    t: TimeCode,
    counts: &[usize],
    scale: f32,
) -> Result<Option<Vec<f32>>, BodyError> {
    let attr = p.attribute("widths");
    let w: Vec<f32> = match at.usd("widths", attr.get_at::<sdf::Value>(t))? {
        None => return Ok(None),
        Some(sdf::Value::FloatVec(v)) => v,
        Some(sdf::Value::DoubleVec(v)) => v.into_iter().map(|x| x as f32).collect(),
        Some(sdf::Value::HalfVec(v)) => v.into_iter().map(|x| x.to_f32()).collect(),
        Some(sdf::Value::IntVec(v)) => v.into_iter().map(|x| x as f32).collect(),
        Some(sdf::Value::Int64Vec(v)) => v.into_iter().map(|x| x as f32).collect(),
        Some(_) => return Err(at.err("widths is not a float[]")),
    };
    let total: usize = counts.iter().sum();
    let radius = |x: f32| 0.5 * x * scale;
    let roots: Vec<f32> = if w.len() == 1 {
        vec![radius(w[0]); counts.len()]
    } else if w.len() == counts.len() {
        w.into_iter().map(radius).collect()
    } else if w.len() == total {
        let mut start = 0;
        counts
            .iter()
            .map(|&n| {
                let r = radius(w[start]);
                start += n;
                r
            })
            .collect()
    } else {
        return Err(at.err(format!(
            "widths has {} values for {} curves of {total} vertices (one, one per curve, or one per vertex)",
            w.len(),
            counts.len()
        )));
    };
    if roots.iter().any(|r| !(r.is_finite() && *r >= 0.0)) {
        return Err(at.err("widths holds a negative or non-finite width"));
    }
    Ok(Some(roots))
}
