//! What the stage readers share: the stage's units and up axis, errors
//! about one prim ([`At`]), point arrays, and local-to-world transforms.
//!
//! ```
//! use firehair::body::usd_read::StageUnits;
//! let cm_z_up = StageUnits { meters_per_unit: 0.01, z_up: true };
//! assert_eq!(cm_z_up.to_shot([100.0, 200.0, 300.0]), glam::Vec3::new(1.0, 3.0, -2.0));
//! ```

use glam::Vec3;
use openusd::schemas::geom::{Imageable, Xformable};
use openusd::usd::{Prim, SchemaBase, SchemaKind, Stage, TimeCode};
use openusd::{gf, sdf};

use super::parameters::ShotParameters;
use super::BodyError;

/// Any prim, seen as xformable (its `xformOpOrder`, if any).
pub(crate) struct AnyXformable(pub(crate) Prim);

impl SchemaBase for AnyXformable {
    const KIND: SchemaKind = SchemaKind::AbstractTyped;
    fn prim(&self) -> &Prim {
        &self.0
    }
}
impl Imageable for AnyXformable {}
impl Xformable for AnyXformable {}

/// How stage points become shot points: scale and up axis.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct StageUnits {
    /// Metres per stage unit.
    pub meters_per_unit: f64,
    /// Whether the stage is Z up.
    pub z_up: bool,
}

impl StageUnits {
    /// The matrix taking stage points to shot points (column vectors).
    pub fn matrix(&self) -> glam::Mat4 {
        let m = self.meters_per_unit as f32;
        if self.z_up {
            glam::Mat4::from_cols(
                glam::Vec4::new(m, 0.0, 0.0, 0.0),
                glam::Vec4::new(0.0, 0.0, -m, 0.0),
                glam::Vec4::new(0.0, m, 0.0, 0.0),
                glam::Vec4::W,
            )
        } else {
            glam::Mat4::from_scale(Vec3::splat(m))
        }
    }

    /// A stage point in shot space (metres, Y up).
    pub fn to_shot(&self, p: [f64; 3]) -> Vec3 {
        let m = self.meters_per_unit;
        if self.z_up {
            Vec3::new((p[0] * m) as f32, (p[2] * m) as f32, (-p[1] * m) as f32)
        } else {
            Vec3::new((p[0] * m) as f32, (p[1] * m) as f32, (p[2] * m) as f32)
        }
    }
}

/// The reader's context: the file, and the prim errors are about.
pub(crate) struct At<'a> {
    pub(crate) file: &'a str,
    pub(crate) prim: String,
}

impl At<'_> {
    pub(crate) fn err(&self, message: impl Into<String>) -> BodyError {
        BodyError::Stage {
            file: self.file.to_string(),
            prim: self.prim.clone(),
            message: message.into(),
        }
    }
    /// A result of the USD reader (its own error type), with its error
    /// about this prim.
    pub(crate) fn usd<T, E: std::fmt::Display>(
        &self,
        what: &str,
        r: Result<T, E>,
    ) -> Result<T, BodyError> {
        r.map_err(|e| self.err(format!("{what}: {e}")))
    }
}

/// Why a stage's units cannot be read.
#[derive(Debug, Clone, PartialEq, thiserror::Error)]
pub enum StageUnitsError {
    /// The reader failed on a metadata key.
    #[error("cannot read {key}: {reason}")]
    Metadata {
        /// The key.
        key: String,
        /// The reader's reason.
        reason: String,
    },
    /// `metersPerUnit` holds something else than a number.
    #[error("metersPerUnit is not a number")]
    NotANumber,
    /// `metersPerUnit` is zero, negative or not finite.
    #[error("metersPerUnit is {0}, not a positive number")]
    NotPositive(f64),
    /// `upAxis` is neither Y nor Z.
    #[error("upAxis is {0:?}, not \"Y\" or \"Z\"")]
    UpAxis(String),
}

/// `metersPerUnit` (default 0.01, USD's fallback) and `upAxis` (default Y).
pub fn stage_units(stage: &Stage) -> Result<StageUnits, StageUnitsError> {
    let meta = |k: &str| {
        stage
            .stage_metadata(k)
            .map_err(|e| StageUnitsError::Metadata {
                key: k.to_string(),
                reason: e.to_string(),
            })
    };
    let meters_per_unit = match meta("metersPerUnit")? {
        None => 0.01,
        Some(v) => match v {
            sdf::Value::Double(d) => Some(d),
            sdf::Value::Float(f) => Some(f as f64),
            _ => None,
        }
        .ok_or(StageUnitsError::NotANumber)?,
    };
    if !(meters_per_unit.is_finite() && meters_per_unit > 0.0) {
        return Err(StageUnitsError::NotPositive(meters_per_unit));
    }
    let z_up = match meta("upAxis")?.and_then(|v| v.try_as_token()) {
        None => false,
        Some(t) => match t.as_str() {
            "Y" => false,
            "Z" => true,
            other => return Err(StageUnitsError::UpAxis(other.to_string())),
        },
    };
    Ok(StageUnits {
        meters_per_unit,
        z_up,
    })
}

pub(crate) fn int_array<E: std::fmt::Display>(
    at: &At,
    name: &str,
    v: Result<Option<sdf::Value>, E>,
) -> Result<Vec<i32>, BodyError> {
    match at.usd(name, v)? {
        Some(sdf::Value::IntVec(v)) => Ok(v),
        Some(other) => Err(at.err(
            format!("{name} is not an int[] ({other:?})")
                .chars()
                .take(200)
                .collect::<String>(),
        )),
        None => Err(at.err(format!("has no {name}"))),
    }
}

/// Points of a `point3f[]`/`float3[]`/`double3[]` value.
pub(crate) fn points_of(v: sdf::Value) -> Option<Vec<[f64; 3]>> {
    Some(match v {
        sdf::Value::Vec3fVec(p) => p
            .iter()
            .map(|q| [q.x as f64, q.y as f64, q.z as f64])
            .collect(),
        sdf::Value::Vec3dVec(p) => p.iter().map(|q| [q.x, q.y, q.z]).collect(),
        sdf::Value::Vec3hVec(p) => p
            .iter()
            .map(|q| [q.x.to_f64(), q.y.to_f64(), q.z.to_f64()])
            .collect(),
        _ => return None,
    })
}

/// Local-to-world of `prim` at `t` (row vectors: `p · M`).
pub(crate) fn local_to_world(at: &At, prim: &Prim, t: TimeCode) -> Result<gf::Matrix4d, BodyError> {
    let mut m = gf::Matrix4d::IDENTITY;
    let mut path = Some(prim.path().clone());
    while let Some(p) = path {
        if p == sdf::Path::abs_root() {
            break;
        }
        let x = AnyXformable(prim.stage().prim(p.clone()));
        m = m * at.usd("cannot read a transform", x.local_to_parent_transform(t))?;
        if at.usd("cannot read a transform", x.resets_xform_stack())? {
            break;
        }
        path = p.parent();
    }
    Ok(m)
}

pub(crate) fn apply(m: &gf::Matrix4d, p: [f64; 3]) -> [f64; 3] {
    let a = &m.0;
    let w = p[0] * a[3] + p[1] * a[7] + p[2] * a[11] + a[15];
    let w = if w != 0.0 { w } else { 1.0 };
    [
        (p[0] * a[0] + p[1] * a[4] + p[2] * a[8] + a[12]) / w,
        (p[0] * a[1] + p[1] * a[5] + p[2] * a[9] + a[13]) / w,
        (p[0] * a[2] + p[1] * a[6] + p[2] * a[10] + a[14]) / w,
    ]
}

/// `shot.usd_file` opened for reading at the shot's frames: its units and
/// the time code of each shot frame. Errors name scene key `key`.
pub(crate) struct OpenStage {
    pub(crate) stage: Stage,
    pub(crate) units: StageUnits,
    /// Time codes per shot frame.
    codes_per_frame: f64,
    frame_offset: f64,
}

impl OpenStage {
    pub(crate) fn open(
        shot: &ShotParameters,
        key: &'static str,
        fps: f32,
    ) -> Result<Self, BodyError> {
        let file = shot.usd_file.as_str();
        let file_err = |message: String| BodyError::File {
            key,
            file: file.to_string(),
            message,
        };
        super::check_regular_file(file).map_err(|e| file_err(e.to_string()))?;
        let stage =
            Stage::open(file).map_err(|e| file_err(format!("cannot read the stage: {e:#}")))?;
        let units = stage_units(&stage).map_err(|e| file_err(e.to_string()))?;
        let tcps = stage.time_codes_per_second();
        if !(tcps.is_finite() && tcps > 0.0) {
            return Err(file_err(format!("timeCodesPerSecond is {tcps}")));
        }
        Ok(Self {
            stage,
            units,
            codes_per_frame: tcps / fps as f64,
            frame_offset: shot.frame_offset as f64,
        })
    }

    /// The time code of shot frame `f`: `(f + frame_offset) · timeCodesPerSecond / fps`.
    pub(crate) fn time_code(&self, f: i64) -> TimeCode {
        TimeCode::new((f as f64 + self.frame_offset) * self.codes_per_frame)
    }
}
