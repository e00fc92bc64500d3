//! Reads a `[shot]` stage in a child process before firehair reads it: the
//! pure-Rust USD reader can crash on a corrupt `.usdc` (a panic on an
//! out-of-range index, or an abort on an allocation of petabytes, which no
//! handler can catch), and the command line must refuse such a file as the
//! user's error (exit 2) instead. The child is this binary's hidden
//! `probe-stage` command, capped at 4 GiB of address space and 120 s; it
//! reads the body exactly as the run will. A child that fails cleanly (exit
//! 2) lets the run read the stage and report the precise error itself.
//!
//! ```text
//! firehair probe-stage STAGE --prim /Walker/Body --subset scalp --offset 0 --fps 24 --first 0 --last 49
//! ```

use std::process::{Command, Stdio};
use std::time::{Duration, Instant};

use clap::Args;
use firehair::body::{self, ProbeError, ShotParameters};

use super::CliError;

/// Address space allowed to the child (bytes).
const CHILD_MEMORY: u64 = 4 << 30;
/// Time allowed to the child.
const CHILD_TIME: Duration = Duration::from_secs(120);

/// Installs the probe for every stage this process reads.
pub fn install() {
    body::set_stage_probe(probe);
}

fn probe(shot: &ShotParameters, fps: f32, first: i64, last: i64) -> Result<(), ProbeError> {
    let start = |e: std::io::Error| ProbeError::Start(e.to_string());
    let exe = std::env::current_exe().map_err(start)?;
    let mut cmd = Command::new(exe);
    cmd.arg("probe-stage")
        .arg(&shot.usd_file)
        .args(["--prim", &shot.body_prim])
        .args(["--subset", &shot.scalp_subset])
        .args(["--offset", &shot.frame_offset.to_string()])
        .args(["--groom-curves", &shot.groom_curves])
        .args(["--hair-curves", &shot.hair_curves])
        .args(["--camera", &shot.camera_prim])
        .args(["--fps", &fps.to_string()])
        .args(["--first", &first.to_string(), "--last", &last.to_string()])
        .stdin(Stdio::null())
        .stdout(Stdio::null())
        .stderr(Stdio::null());
    #[cfg(unix)]
    {
        use std::os::unix::process::CommandExt;
        // SAFETY: setrlimit is async-signal-safe, and nothing else runs
        // between fork and exec.
        unsafe {
            cmd.pre_exec(|| {
                let lim = libc::rlimit {
                    rlim_cur: CHILD_MEMORY as libc::rlim_t,
                    rlim_max: CHILD_MEMORY as libc::rlim_t,
                };
                libc::setrlimit(libc::RLIMIT_AS, &lim);
                Ok(())
            });
        }
    }
    let mut child = cmd.spawn().map_err(start)?;
    let start = Instant::now();
    let status = loop {
        match child.try_wait() {
            Ok(Some(s)) => break s,
            Ok(None) if start.elapsed() > CHILD_TIME => {
                let _ = child.kill();
                let _ = child.wait();
                return Err(ProbeError::TimedOut(CHILD_TIME.as_secs()));
            }
            Ok(None) => std::thread::sleep(Duration::from_millis(5)),
            Err(e) => return Err(ProbeError::Check(e.to_string())),
        }
    };
    match status.code() {
        Some(0) | Some(2) => Ok(()),
        _ => Err(ProbeError::Crashed {
            memory_gib: CHILD_MEMORY >> 30,
        }),
    }
}

/// The arguments of the hidden `firehair probe-stage`.
#[derive(Debug, Clone, Args)]
pub struct ProbeArgs {
    /// The stage.
    pub file: String,
    /// `shot.body_prim`.
    #[arg(long, default_value = "")]
    pub prim: String,
    /// `shot.scalp_subset`.
    #[arg(long, default_value = "scalp")]
    pub subset: String,
    /// `shot.frame_offset`.
    #[arg(long, default_value_t = 0.0, allow_hyphen_values = true)]
    pub offset: f32,
    /// `shot.groom_curves`.
    #[arg(long, default_value = "")]
    pub groom_curves: String,
    /// `shot.hair_curves`.
    #[arg(long, default_value = "")]
    pub hair_curves: String,
    /// `shot.camera_prim`.
    #[arg(long, default_value = "")]
    pub camera: String,
    /// `output.fps`.
    #[arg(long, default_value_t = 24.0)]
    pub fps: f32,
    /// First shot frame read.
    #[arg(long, allow_hyphen_values = true)]
    pub first: i64,
    /// Last shot frame read.
    #[arg(long, allow_hyphen_values = true)]
    pub last: i64,
}

/// The child: reads the body and exits 0, or 2 with the error.
pub fn run(a: ProbeArgs) -> Result<(), CliError> {
    let shot = ShotParameters {
        usd_file: a.file,
        body_prim: a.prim,
        scalp_subset: a.subset,
        frame_offset: a.offset,
        groom_curves: a.groom_curves,
        hair_curves: a.hair_curves,
        camera_prim: a.camera,
        ..Default::default()
    };
    body::read_stage_unprobed(&shot, a.fps, a.first, a.last).map_err(CliError::input)
}
