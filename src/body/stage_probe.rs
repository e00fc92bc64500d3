//! Reading a stage behind the stage probe: the [`StageProbe`] that the
//! `firehair` binary installs ([`set_stage_probe`]) checks a stage in a
//! child process before this one reads it, and a panic in the USD reader is
//! refused as a corrupt stage. The body ([`super::Body::load`]), the shot's
//! camera ([`load_camera`]) and its curves ([`load_curves`]) are read
//! through it; [`read_stage_unprobed`] is what the child process reads.
//!
//! ```no_run
//! use firehair::body::{load_camera, ShotParameters};
//! let shot = ShotParameters {
//!     usd_file: "scenes/usd/walker.usdc".into(),
//!     camera_prim: "/ShotCam".into(),
//!     ..Default::default()
//! };
//! let camera = load_camera(&shot, 24.0, 1, 48).unwrap();
//! assert!(camera.description().contains("/ShotCam"));
//! ```

use std::sync::OnceLock;

use super::{strand_curves, usd_camera, usd_curves, usd_stage};
use super::{BodyError, BodyRead, ProbeError, ShotParameters};

/// A check that a stage can be read at all, run before this process reads
/// it: the `firehair` binary installs one ([`set_stage_probe`]) that reads
/// the stage in a child process first, so a corrupt file that would crash
/// the USD reader (a panic, or an allocation of petabytes that aborts) is
/// refused instead. Its arguments are those of [`usd_stage::read`]; `Err`
/// says why the stage cannot be read.
pub type StageProbe = fn(&ShotParameters, f32, i64, i64) -> Result<(), ProbeError>;

static STAGE_PROBE: OnceLock<StageProbe> = OnceLock::new();

/// Installs the [`StageProbe`] (once; later calls are ignored).
pub fn set_stage_probe(probe: StageProbe) {
    let _ = STAGE_PROBE.set(probe);
}

/// Reads a stage's body in this process, after the probe if one is
/// installed. A panic in the reader (a corrupt file without a probe) is
/// refused as a corrupt stage.
pub(super) fn read_stage(
    shot: &ShotParameters,
    fps: f32,
    first: i64,
    last: i64,
) -> Result<BodyRead, BodyError> {
    if let Some(probe) = STAGE_PROBE.get() {
        probe(shot, fps, first, last)
            .map_err(|e| BodyError::file(&shot.usd_file, e.to_string()))?;
    }
    guarded(&shot.usd_file, || usd_stage::read(shot, fps, first..=last))
}

/// `read` with a panic in the USD reader refused as a corrupt stage.
fn guarded<T>(file: &str, read: impl FnOnce() -> Result<T, BodyError>) -> Result<T, BodyError> {
    std::panic::catch_unwind(std::panic::AssertUnwindSafe(read)).unwrap_or_else(|_| {
        Err(BodyError::file(
            file,
            "cannot read the stage: the USD reader failed on it (a corrupt file)".into(),
        ))
    })
}

/// Everything a shot reads of its stage, without the probe: the body, the
/// curves `shot.groom_curves` and `shot.hair_curves` name and the camera
/// `shot.camera_prim` (what the probe's child process reads).
pub fn read_stage_unprobed(
    shot: &ShotParameters,
    fps: f32,
    first: i64,
    last: i64,
) -> Result<(), BodyError> {
    usd_stage::read(shot, fps, first..=last)?;
    for (key, prim) in shot.stage_curves() {
        usd_curves::read(shot, prim, key, fps, first..=last)?;
    }
    if !shot.camera_prim.is_empty() {
        usd_camera::read(shot, fps, first..=last)?;
    }
    Ok(())
}

/// The shot's camera (`shot.camera_prim`) at shot frames `first..=last`,
/// read after the stage probe, as the body is.
pub fn load_camera(
    shot: &ShotParameters,
    fps: f32,
    first: i64,
    last: i64,
) -> Result<usd_camera::ShotCamera, BodyError> {
    if let Some(probe) = STAGE_PROBE.get() {
        probe(shot, fps, first, last)
            .map_err(|e| BodyError::file(&shot.usd_file, e.to_string()))?;
    }
    guarded(&shot.usd_file, || usd_camera::read(shot, fps, first..=last))
}

/// The curves of scene key `key` at shot frames `first..=last`: a prim of
/// `shot.usd_file` (read after the stage probe, as the body is) or, for
/// `shot.hair_obj_sequence`, its OBJ files.
pub fn load_curves(
    shot: &ShotParameters,
    key: &'static str,
    fps: f32,
    first: i64,
    last: i64,
) -> Result<strand_curves::CurveFrames, BodyError> {
    if key == "shot.hair_obj_sequence" {
        return strand_curves::read_obj_sequence(shot, first..=last);
    }
    let prim = match key {
        "shot.groom_curves" => &shot.groom_curves,
        _ => &shot.hair_curves,
    };
    if let Some(probe) = STAGE_PROBE.get() {
        probe(shot, fps, first, last)
            .map_err(|e| BodyError::file(&shot.usd_file, e.to_string()))?;
    }
    guarded(&shot.usd_file, || {
        usd_curves::read(shot, prim, key, fps, first..=last)
    })
}
