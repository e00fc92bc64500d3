//! The farm: a wedge run as Slurm jobs. Slurm schedules; this module only
//! describes the jobs, writes their batch scripts ([`script`]) and reads
//! their states back ([`slurm`]).
//!
//! A submission is one job array of simulations (task `k` simulates variant
//! `k`: a simulation stays on one machine, its frames follow one another),
//! per variant with `--render` a job array rendering chunks of its frames
//! after (`afterok`) that variant's simulation task, and the sheet job after
//! all of them. [`FarmFile`] (`DIR/farm.json`) records every job: its Slurm
//! id, the tasks it ran, each task's command and log file. A retry appends
//! jobs; a task's current job is the last one that ran it.
//!
//! A procedural crowd can be split by instance ([`FarmFile::parts`] > 1):
//! the simulation array then has a task per part of each variant (task
//! `k · parts + p` runs rows [`crowd_ranges`]`[p]` of variant `k` with
//! `crowd.only`), and per variant a merge job joins its parts
//! (`firehair merge`) before its renders.
//!
//! ```
//! use firehair::farm::{crowd_ranges, render_chunks};
//! assert_eq!(render_chunks(1, 5, 2), vec![(1, 2), (3, 4), (5, 5)]);
//! assert_eq!(crowd_ranges(10, 3), vec![(1, 4), (5, 7), (8, 10)]);
//! ```

pub mod script;
pub mod slurm;

use std::path::{Path, PathBuf};

use serde::{Deserialize, Serialize};

/// What a job does.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize, Deserialize)]
pub enum JobKind {
    /// One simulation per variant (per part of it when a crowd is split).
    Simulate,
    /// The merge of one variant's parts.
    Merge,
    /// Chunks of one variant's frames.
    Render,
    /// The wedge sheet.
    Sheet,
}

/// Where jobs run and what each task may use.
#[derive(Debug, Clone, Default, PartialEq, Serialize, Deserialize)]
pub struct SlurmOptions {
    /// `--partition`.
    pub partition: Option<String>,
    /// `--account`.
    pub account: Option<String>,
    /// `--time` per task, e.g. `4:00:00`.
    pub time: Option<String>,
    /// `--mem` per task, e.g. `16G`.
    pub mem: Option<String>,
    /// CPUs of a simulation task (renders and the sheet take one).
    pub cpus: u32,
}

impl SlurmOptions {
    /// `--cpus-per-task` of a job of this kind.
    pub fn cpus_for(&self, kind: JobKind) -> u32 {
        match kind {
            JobKind::Simulate => self.cpus.max(1),
            _ => 1,
        }
    }
}

/// One submitted (or to be submitted) job array.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct Job {
    /// Unique within the farm folder: `simulate`, `render-v<k>`, `sheet`.
    pub name: String,
    /// What it does.
    pub kind: JobKind,
    /// The variant it renders.
    pub variant: Option<usize>,
    /// Slurm's job id (empty until submitted).
    pub id: String,
    /// The array task indices this submission ran.
    pub tasks: Vec<usize>,
    /// Every task's command (argv), by task index.
    pub commands: Vec<Vec<String>>,
    /// Every task's log file, by task index.
    pub logs: Vec<PathBuf>,
    /// The log path with `{task}` for the task index.
    pub log_pattern: String,
    /// Job ids this submission waited for (`afterok`).
    pub after: Vec<String>,
}

impl Job {
    /// A job of `commands`, logging to `logs/<name>.<task>.log`.
    pub fn new(
        name: &str,
        kind: JobKind,
        variant: Option<usize>,
        commands: Vec<Vec<String>>,
        logs: &Path,
    ) -> Job {
        let pattern = logs
            .join(format!("{name}.{{task}}.log"))
            .display()
            .to_string();
        Job {
            name: name.into(),
            kind,
            variant,
            id: String::new(),
            tasks: (0..commands.len()).collect(),
            logs: (0..commands.len())
                .map(|i| PathBuf::from(pattern.replace("{task}", &i.to_string())))
                .collect(),
            commands,
            log_pattern: pattern,
            after: Vec::new(),
        }
    }

    /// The Slurm id of one task: `<id>_<task>`.
    pub fn task_id(&self, task: usize) -> String {
        format!("{}_{task}", self.id)
    }
}

/// `DIR/farm.json`.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct FarmFile {
    /// Every variant's label (`section.key=value …`), in task order.
    pub variants: Vec<String>,
    /// Every variant's folder.
    pub folders: Vec<PathBuf>,
    /// Slurm options every job was submitted with.
    pub slurm: SlurmOptions,
    /// Submitted jobs, oldest first (retries appended).
    pub jobs: Vec<Job>,
    /// Parts each variant's crowd is split into (1: not split).
    #[serde(default = "one_part")]
    pub parts: usize,
}

fn one_part() -> usize {
    1
}

impl FarmFile {
    /// `DIR/farm.json`.
    pub fn path(dir: &Path) -> PathBuf {
        dir.join("farm.json")
    }

    /// Reads `DIR/farm.json`.
    pub fn load(dir: &Path) -> Result<FarmFile, crate::files::json::JsonFileError> {
        crate::files::json::load(&Self::path(dir), "no farm submission here")
    }

    /// Writes `DIR/farm.json` atomically.
    pub fn save(&self, dir: &Path) -> Result<(), crate::files::json::JsonFileError> {
        crate::files::json::save(&Self::path(dir), self)
    }

    /// Each `(job name, task)` with the index in `jobs` of the last job that ran it.
    pub fn current_tasks(&self) -> Vec<(usize, usize)> {
        let mut seen = std::collections::BTreeMap::new();
        for (j, job) in self.jobs.iter().enumerate() {
            for &t in &job.tasks {
                seen.insert((job.name.clone(), t), j);
            }
        }
        let mut out: Vec<(usize, usize)> = seen.into_iter().map(|((_, t), j)| (j, t)).collect();
        out.sort();
        out
    }
}

/// Rows `1..=rows` of a crowd in `parts` runs of consecutive rows, as even
/// as they go (the first ones one longer), inclusive, from 1.
pub fn crowd_ranges(rows: u32, parts: u32) -> Vec<(u32, u32)> {
    let parts = parts.clamp(1, rows.max(1));
    let (each, extra) = (rows / parts, rows % parts);
    let mut first = 1;
    (0..parts)
        .map(|p| {
            let n = each + u32::from(p < extra);
            let range = (first, first + n - 1);
            first += n;
            range
        })
        .collect()
}

/// Inclusive frame chunks of at most `size` frames covering `first..=last`.
pub fn render_chunks(first: u32, last: u32, size: u32) -> Vec<(u32, u32)> {
    let size = size.max(1);
    let mut out = Vec::new();
    let mut a = first;
    while a <= last {
        let b = (a + size - 1).min(last);
        out.push((a, b));
        a = b + 1;
    }
    out
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn crowd_ranges_cover_the_rows_in_order() {
        for rows in 1..30 {
            for parts in 1..=rows {
                let r = crowd_ranges(rows, parts);
                assert_eq!(r.len(), parts as usize);
                assert_eq!(r[0].0, 1);
                assert_eq!(r[r.len() - 1].1, rows);
                assert!(r.windows(2).all(|w| w[1].0 == w[0].1 + 1));
                let sizes: Vec<u32> = r.iter().map(|(a, b)| b - a + 1).collect();
                assert!(sizes.iter().max().unwrap() - sizes.iter().min().unwrap() <= 1);
            }
        }
    }

    #[test]
    fn chunks_cover_the_range() {
        assert_eq!(render_chunks(1, 3, 10), vec![(1, 3)]);
        assert_eq!(render_chunks(1, 4, 2), vec![(1, 2), (3, 4)]);
        assert_eq!(render_chunks(7, 7, 0), vec![(7, 7)]);
    }

    #[test]
    fn a_retry_replaces_only_its_tasks() {
        let logs = Path::new("/f/logs");
        let mut sim = Job::new("simulate", JobKind::Simulate, None, vec![vec![]; 3], logs);
        sim.id = "10".into();
        assert_eq!(sim.logs[2], Path::new("/f/logs/simulate.2.log"));
        assert_eq!(sim.task_id(2), "10_2");
        let mut again = sim.clone();
        again.id = "20".into();
        again.tasks = vec![1];
        let f = FarmFile {
            variants: vec![],
            folders: vec![],
            slurm: SlurmOptions::default(),
            jobs: vec![sim, again],
            parts: 1,
        };
        assert_eq!(f.current_tasks(), vec![(0, 0), (0, 2), (1, 1)]);
    }
}
