//! Reads the shot's camera (`shot.camera_prim`, a `UsdGeom.Camera` of
//! `shot.usd_file`) at every shot frame: its world transform, focal length
//! and horizontal aperture, each possibly time-sampled, in shot space (the
//! stage's units and up axis applied as for the body).
//!
//! A USD camera looks down its local −Z with +Y up. The field of view is
//! the horizontal one, `2·atan(horizontalAperture / (2·focalLength))`
//! (both in the same tenths of a unit, so the units cancel), fitted to the
//! image's width: the image's own aspect sets the vertical extent, as
//! Houdini and Nuke fit a film back to a render resolution. The vertical
//! aperture, lens shifts (aperture offsets) and clipping range are not used;
//! a non-zero aperture offset or an orthographic projection is refused
//! rather than drawn wrongly. USD's fallbacks apply where a value is not
//! authored (50 and 20.955: a 24° horizontal view).
//!
//! ```
//! use firehair::body::usd_camera::CameraFrame;
//! use glam::Vec3;
//! let f = CameraFrame { position: Vec3::ZERO, forward: Vec3::NEG_Z, up: Vec3::Y, horizontal_fov: 90.0 };
//! assert!((f.vertical_fov(2.0) - 53.130_1).abs() < 1e-3); // 2·atan(tan 45° / 2)
//! ```

use std::ops::RangeInclusive;

use glam::Vec3;
use openusd::usd::TimeCode;
use openusd::{gf, sdf};

use super::parameters::ShotParameters;
use super::usd_read::{apply, local_to_world, At, OpenStage, StageUnits};
use super::BodyError;

/// USD's fallback focal length.
pub const FALLBACK_FOCAL_LENGTH: f64 = 50.0;
/// USD's fallback horizontal aperture.
pub const FALLBACK_HORIZONTAL_APERTURE: f64 = 20.955;

/// The camera at one frame, in shot space.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct CameraFrame {
    /// Eye position (m).
    pub position: Vec3,
    /// Unit view direction (the camera's −Z).
    pub forward: Vec3,
    /// Unit up direction (the camera's +Y).
    pub up: Vec3,
    /// Horizontal field of view (degrees).
    pub horizontal_fov: f32,
}

impl CameraFrame {
    /// Vertical field of view (degrees) of an image of `aspect` (width / height).
    pub fn vertical_fov(&self, aspect: f32) -> f32 {
        let half = (self.horizontal_fov.to_radians() * 0.5).tan() / aspect;
        2.0 * half.atan().to_degrees()
    }
}

/// The camera at consecutive shot frames.
#[derive(Debug, Clone, PartialEq)]
pub struct ShotCamera {
    first_frame: i64,
    frames: Vec<CameraFrame>,
    description: String,
}

impl ShotCamera {
    /// `file:prim`, for messages.
    pub fn description(&self) -> &str {
        &self.description
    }

    /// The camera at shot frame `frame`, held before the first and after
    /// the last frame read.
    pub fn at(&self, frame: i64) -> CameraFrame {
        let k = (frame - self.first_frame).clamp(0, self.frames.len() as i64 - 1);
        self.frames[k as usize]
    }
}

fn number(
    at: &At,
    prim: &openusd::usd::Prim,
    name: &str,
    t: TimeCode,
) -> Result<Option<f64>, BodyError> {
    // A text stage may hold `35` for a float: numbers are cast.
    match at.usd(name, prim.attribute(name).get_at::<sdf::Value>(t))? {
        None => Ok(None),
        Some(v) => {
            let shown: String = format!("{v:?}").chars().take(80).collect();
            v.cast::<f64>()
                .map(Some)
                .map_err(|_| at.err(format!("{name} is not a number ({shown})")))
        }
    }
}

/// Reads `shot.camera_prim` at shot frames `frames` of a shot at `fps`.
pub fn read(
    shot: &ShotParameters,
    fps: f32,
    frames: RangeInclusive<i64>,
) -> Result<ShotCamera, BodyError> {
    let file = shot.usd_file.as_str();
    let prim = shot.camera_prim.as_str();
    if file.is_empty() {
        return Err(BodyError::PrimWithoutStage {
            key: "shot.camera_prim",
            prim: prim.to_string(),
        });
    }
    let open = OpenStage::open(shot, "shot.camera_prim", fps)?;
    let (stage, units) = (&open.stage, open.units);
    let at = At {
        file,
        prim: prim.to_string(),
    };
    let path = sdf::Path::new(prim)
        .map_err(|e| at.err(format!("shot.camera_prim: not a prim path: {e}")))?;
    let p = stage.prim(path);
    if !at.usd("cannot read the prim", p.is_valid())? {
        return Err(at.err("no such prim in the stage (shot.camera_prim)"));
    }
    let ty = at.usd("cannot read the prim", p.type_name())?;
    let ty = ty.map_or("typeless prim".to_string(), |t| t.as_str().to_string());
    if ty != "Camera" {
        return Err(at.err(format!("is a {ty}, not a Camera")));
    }
    let projection = at
        .usd("projection", p.attribute("projection").get::<sdf::Value>())?
        .and_then(|v| v.try_as_token())
        .map_or("perspective".to_string(), |t| t.as_str().to_string());
    if projection != "perspective" {
        return Err(at.err(format!(
            "projection is {projection:?}: the renders draw perspective cameras only"
        )));
    }
    let mut out = Vec::new();
    for f in frames.clone() {
        let t = open.time_code(f);
        for offset in ["horizontalApertureOffset", "verticalApertureOffset"] {
            if number(&at, &p, offset, t)?.is_some_and(|o| o != 0.0) {
                return Err(at.err(format!(
                    "{offset} is not 0 at time code {}: lens shifts are not drawn",
                    t.value()
                )));
            }
        }
        let focal = number(&at, &p, "focalLength", t)?.unwrap_or(FALLBACK_FOCAL_LENGTH);
        let aperture =
            number(&at, &p, "horizontalAperture", t)?.unwrap_or(FALLBACK_HORIZONTAL_APERTURE);
        if !(focal.is_finite() && focal > 0.0 && aperture.is_finite() && aperture > 0.0) {
            return Err(at.err(format!(
                "focalLength {focal} and horizontalAperture {aperture} at time code {} must be positive",
                t.value()
            )));
        }
        let horizontal_fov = (2.0 * (aperture / (2.0 * focal)).atan()).to_degrees() as f32;
        if !(1.0..=170.0).contains(&horizontal_fov) {
            return Err(at.err(format!(
                "a {horizontal_fov:.2}° horizontal view at time code {} (focalLength {focal}, horizontalAperture {aperture}) is outside 1° to 170°",
                t.value()
            )));
        }
        let m = local_to_world(&at, &p, t)?;
        out.push(frame_of(&at, &m, units, horizontal_fov, t)?);
    }
    Ok(ShotCamera {
        first_frame: *frames.start(),
        frames: out,
        description: format!("{file}:{prim}"),
    })
}

/// The camera of world transform `m` (row vectors) in shot space.
fn frame_of(
    at: &At,
    m: &gf::Matrix4d,
    units: StageUnits,
    horizontal_fov: f32,
    t: TimeCode,
) -> Result<CameraFrame, BodyError> {
    let origin = apply(m, [0.0; 3]);
    let direction = |d: [f64; 3]| {
        let q = apply(m, d);
        units
            .to_shot([q[0] - origin[0], q[1] - origin[1], q[2] - origin[2]])
            .try_normalize()
    };
    let position = units.to_shot(origin);
    match (direction([0.0, 0.0, -1.0]), direction([0.0, 1.0, 0.0])) {
        (Some(forward), Some(up)) if position.is_finite() && forward.cross(up).length() > 1e-3 => {
            Ok(CameraFrame {
                position,
                forward,
                up,
                horizontal_fov,
            })
        }
        _ => Err(at.err(format!(
            "its transform at time code {} is degenerate (no view direction and up)",
            t.value()
        ))),
    }
}
