//! Talking to Slurm through its commands: `sbatch` submits, `scontrol show
//! job` (pending, running and recently finished jobs) and `sacct` (where
//! accounting exists, for jobs the controller has forgotten) give states.
//! The parsers are pure functions of the commands' text.
//!
//! ```
//! use firehair::farm::slurm::{parse_scontrol, TaskState};
//! let text = "JobId=12 ArrayJobId=11 ArrayTaskId=1 JobName=x JobState=COMPLETED Reason=None\n";
//! let s = parse_scontrol(text);
//! assert_eq!(s[&("11".to_string(), 1)], TaskState::new("COMPLETED", "None"));
//! ```

use std::collections::HashMap;
use std::process::Command;

/// A task's state as Slurm names it, and why it waits.
#[derive(Debug, Clone, PartialEq, Eq)]
pub struct TaskState {
    /// `PENDING`, `RUNNING`, `COMPLETED`, `FAILED`, `CANCELLED`, `TIMEOUT`, …
    pub state: String,
    /// Slurm's reason, e.g. `Dependency` or `DependencyNeverSatisfied`.
    pub reason: String,
}

impl TaskState {
    /// A state and reason.
    pub fn new(state: &str, reason: &str) -> Self {
        Self {
            state: state.into(),
            reason: reason.into(),
        }
    }

    /// Still to finish (a job whose dependency failed will not run, so it is finished).
    pub fn active(&self) -> bool {
        let waiting = matches!(
            self.state.as_str(),
            "PENDING"
                | "RUNNING"
                | "CONFIGURING"
                | "COMPLETING"
                | "SUSPENDED"
                | "REQUEUED"
                | "RESIZING"
                | "SIGNALING"
                | "STAGE_OUT"
        );
        waiting && self.reason != "DependencyNeverSatisfied"
    }

    /// Finished well.
    pub fn ok(&self) -> bool {
        self.state == "COMPLETED"
    }
}

/// Task states by `(array job id, task index)`.
pub type States = HashMap<(String, usize), TaskState>;

/// Expands an array task list such as `0-3,5` or `1-7%2`.
pub fn expand_tasks(spec: &str) -> Vec<usize> {
    let spec = spec.split('%').next().unwrap_or("");
    let mut out = Vec::new();
    for part in spec.split(',') {
        let (a, b) = part.split_once('-').unwrap_or((part, part));
        if let (Ok(a), Ok(b)) = (a.trim().parse::<usize>(), b.trim().parse::<usize>()) {
            out.extend(a..=b);
        }
    }
    out
}

/// Parses `scontrol show job -o` (a line per job or array task).
pub fn parse_scontrol(text: &str) -> States {
    let mut out = States::new();
    for line in text.lines() {
        let fields: HashMap<&str, &str> = line
            .split_whitespace()
            .filter_map(|w| w.split_once('='))
            .collect();
        let (Some(state), Some(id)) = (fields.get("JobState"), fields.get("JobId")) else {
            continue;
        };
        let reason = fields.get("Reason").copied().unwrap_or("");
        let array = fields.get("ArrayJobId").copied().unwrap_or(id);
        let tasks = fields
            .get("ArrayTaskId")
            .map(|t| expand_tasks(t))
            .unwrap_or_else(|| vec![0]);
        for t in tasks {
            out.insert((array.to_string(), t), TaskState::new(state, reason));
        }
    }
    out
}

/// Parses `sacct -n -P -X -o JobID,State` (`11_1|COMPLETED`,
/// `11_[2-3]|PENDING`, `12|CANCELLED by 0`).
pub fn parse_sacct(text: &str) -> States {
    let mut out = States::new();
    for line in text.lines() {
        let Some((id, state)) = line.split_once('|') else {
            continue;
        };
        let state = state.split_whitespace().next().unwrap_or("");
        let (array, tasks) = match id.split_once('_') {
            Some((a, t)) => (a, expand_tasks(t.trim_matches(['[', ']']))),
            None => (id, vec![0]),
        };
        for t in tasks {
            out.insert((array.to_string(), t), TaskState::new(state, ""));
        }
    }
    out
}

/// Why Slurm cannot be used, or refused a command.
#[derive(Debug, Clone, PartialEq, Eq, thiserror::Error)]
pub enum SlurmError {
    /// A Slurm program cannot be started.
    #[error("cannot run {program}: {reason}")]
    Start {
        /// The program.
        program: String,
        /// The system's reason.
        reason: String,
    },
    /// A Slurm program failed: what it said on stderr.
    #[error("{program}: {said}")]
    Failed {
        /// The program.
        program: String,
        /// Its stderr, trimmed.
        said: String,
    },
    /// `sbatch` is not on `PATH`.
    #[error("no Slurm: sbatch is not on PATH (run the wedge locally with `firehair wedge`, or start a cluster, e.g. .ci/slurm-up.sh)")]
    NotOnPath,
    /// No controller answers `sinfo`: the first line of why.
    #[error("no Slurm: no controller answers ({0}); start slurmctld, e.g. .ci/slurm-up.sh")]
    NoController(String),
    /// `sbatch --parsable` printed something else than a job id.
    #[error("sbatch printed no job id: {0}")]
    NoJobId(String),
}

fn run(program: &str, args: &[&str]) -> Result<String, SlurmError> {
    let out = Command::new(program)
        .args(args)
        .output()
        .map_err(|e| SlurmError::Start {
            program: program.to_string(),
            reason: e.to_string(),
        })?;
    if !out.status.success() {
        let err = String::from_utf8_lossy(&out.stderr);
        return Err(SlurmError::Failed {
            program: program.to_string(),
            said: err.trim().to_string(),
        });
    }
    Ok(String::from_utf8_lossy(&out.stdout).into_owned())
}

/// Checks that Slurm is here: `sbatch` on `PATH` and a controller answering.
/// The error is one line.
pub fn available() -> Result<(), SlurmError> {
    let on_path = std::env::var_os("PATH")
        .map(|p| std::env::split_paths(&p).any(|d| d.join("sbatch").is_file()))
        .unwrap_or(false);
    if !on_path {
        return Err(SlurmError::NotOnPath);
    }
    run("sinfo", &["-h", "-o", "%P"]).map(|_| ()).map_err(|e| {
        let why = e.to_string();
        SlurmError::NoController(why.lines().next().unwrap_or("").to_string())
    })
}

/// Submits with `sbatch --parsable`; returns the job id.
pub fn sbatch(args: &[String]) -> Result<String, SlurmError> {
    let args: Vec<&str> = args.iter().map(String::as_str).collect();
    let out = run("sbatch", &args)?;
    let id = out.trim().split(';').next().unwrap_or("").to_string();
    if id.is_empty() || !id.chars().all(|c| c.is_ascii_digit()) {
        return Err(SlurmError::NoJobId(out.trim().to_string()));
    }
    Ok(id)
}

/// The states of every task of `ids`: `scontrol` for what the controller
/// still holds, `sacct` (if accounting exists) for the rest.
pub fn states(ids: &[String]) -> States {
    let mut out = States::new();
    let mut missing = Vec::new();
    for id in ids {
        match run("scontrol", &["show", "job", "-o", id]) {
            Ok(text) => out.extend(parse_scontrol(&text)),
            Err(_) => missing.push(id.clone()),
        }
    }
    if !missing.is_empty() {
        let list = missing.join(",");
        if let Ok(text) = run(
            "sacct",
            &["-n", "-P", "-X", "-o", "JobID,State", "-j", &list],
        ) {
            out.extend(parse_sacct(&text));
        }
    }
    out
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn scontrol_lines() {
        let text = "JobId=30 ArrayJobId=30 ArrayTaskId=2-3 JobName=firehair-render JobState=PENDING Reason=Dependency Dependency=afterok:29_1(unfulfilled) StdOut=/a b/c.log\n\
                    JobId=31 ArrayJobId=30 ArrayTaskId=1 JobState=RUNNING Reason=None\n\
                    JobId=40 JobName=firehair-sheet JobState=PENDING Reason=DependencyNeverSatisfied\n";
        let s = parse_scontrol(text);
        assert_eq!(s.len(), 4);
        assert!(s[&("30".into(), 2)].active());
        assert_eq!(s[&("30".into(), 3)].reason, "Dependency");
        assert!(s[&("30".into(), 1)].active());
        let sheet = &s[&("40".into(), 0)];
        assert!(!sheet.active() && !sheet.ok());
    }

    #[test]
    fn sacct_lines() {
        let s = parse_sacct("11_0|COMPLETED\n11_[2-3]|PENDING\n12|CANCELLED by 0\n");
        assert!(s[&("11".into(), 0)].ok());
        assert!(s[&("11".into(), 3)].active());
        assert_eq!(s[&("12".into(), 0)].state, "CANCELLED");
        assert_eq!(expand_tasks("0-2,5%2"), vec![0, 1, 2, 5]);
    }
}
