//! `firehair farm submit|status|wait|retry`: a wedge ([`super::wedge`]) run
//! as Slurm jobs ([`firehair::farm`]): a job array of simulations, per
//! variant a render array after its simulation, and the sheet after all.
//! With `--parts N` each variant's procedural crowd runs as N tasks of
//! consecutive rows (`crowd.only`, in `VARIANT/parts/A-B/`), and a merge
//! job per variant joins them into the variant's folder before its renders.
//! Everything a job reads or writes is under DIR, which every node must see
//! at the same path (a shared filesystem); logs go to `DIR/logs/`, batch
//! scripts to `DIR/jobs/`, the record of jobs to `DIR/farm.json`.

use std::collections::BTreeSet;
use std::path::{Path, PathBuf};
use std::time::Duration;

use clap::{Args, Subcommand};
use firehair::farm::slurm::{self, TaskState};
use firehair::farm::{render_chunks, script, FarmFile, Job, JobKind, SlurmOptions};

use super::wedge::{self, WedgeArgs};
use super::{out, CliError};

/// The farm's subcommands (parsed once: the size of `Submit` does not matter).
#[allow(clippy::large_enum_variant)]
#[derive(Debug, Subcommand)]
pub enum FarmAction {
    /// Submit a wedge to Slurm with sbatch; writes DIR/farm.json and prints the job ids.
    Submit(SubmitArgs),
    /// Each job's state (scontrol, or sacct where accounting exists).
    Status {
        /// The wedge folder.
        dir: PathBuf,
    },
    /// Block until every job has finished; exit 0 only if all completed.
    Wait {
        /// The wedge folder.
        dir: PathBuf,
    },
    /// Resubmit what failed (and what depended on it).
    Retry {
        /// The wedge folder.
        dir: PathBuf,
    },
    /// Write DIR/wedge_sheet.png (what the sheet job runs).
    #[command(hide = true)]
    Sheet {
        /// The wedge folder.
        dir: PathBuf,
    },
}

/// `farm submit`: the wedge and where it runs.
#[derive(Debug, Args)]
pub struct SubmitArgs {
    /// The wedge.
    #[command(flatten)]
    pub wedge: WedgeArgs,
    /// Slurm partition of every job.
    #[arg(long)]
    pub partition: Option<String>,
    /// Slurm account charged.
    #[arg(long)]
    pub account: Option<String>,
    /// Time limit per task, e.g. 4:00:00.
    #[arg(long)]
    pub time: Option<String>,
    /// Memory per task, e.g. 16G.
    #[arg(long)]
    pub mem: Option<String>,
    /// CPUs per simulation task (its --threads).
    #[arg(long, default_value_t = 1)]
    pub cpus: u32,
    /// Frames per render task.
    #[arg(long, default_value_t = 10)]
    pub chunk: u32,
    /// Split each variant's crowd into N tasks of consecutive rows (crowd.only), merged per
    /// variant (firehair merge) before its renders: a procedural crowd of at least N rows.
    #[arg(long, value_name = "N", default_value_t = 1)]
    pub parts: u32,
}

/// The rows of each variant's parts (`[(1, rows)]` each when not split).
fn part_ranges(plan: &wedge::Plan, parts: u32) -> Result<Vec<Vec<(u32, u32)>>, CliError> {
    plan.scenes
        .iter()
        .enumerate()
        .map(|(k, scene)| {
            let rows = scene.crowd.instances.len() as u32;
            if parts <= 1 {
                return Ok(vec![(1, rows.max(1))]);
            }
            let label = &plan.manifest.variants[k].label();
            let why = if !scene.procedural.enabled {
                Some("is not procedural (--set procedural.enabled=true)".to_string())
            } else if rows < parts {
                Some(format!("has {rows} crowd rows, fewer than the parts"))
            } else if scene.crowd.is_part() {
                Some("is already a part of a crowd (crowd.only)".to_string())
            } else {
                None
            };
            match why {
                Some(why) => Err(input(format!(
                    "--parts {parts}: variant {label} {why}; only a procedural crowd splits by \
                     instance"
                ))),
                None => Ok(firehair::farm::crowd_ranges(rows, parts)),
            }
        })
        .collect()
}

/// The folder of a part of rows `a..=b` of a variant in `folder`.
fn part_folder(folder: &Path, (a, b): (u32, u32)) -> PathBuf {
    folder.join("parts").join(format!("{a}-{b}"))
}

fn input(m: impl ToString) -> CliError {
    CliError::input(m)
}
fn fail(m: impl ToString) -> CliError {
    CliError::run(m)
}

/// Runs one farm subcommand.
pub fn run(action: FarmAction, quiet: bool) -> Result<(), CliError> {
    match action {
        FarmAction::Submit(args) => submit(args),
        FarmAction::Status { dir } => {
            slurm::available().map_err(input)?;
            let farm = FarmFile::load(&dir).map_err(input)?;
            for r in rows(&farm) {
                if !out::out_line!("{}", describe(&farm, &r)) {
                    break;
                }
            }
            Ok(())
        }
        FarmAction::Wait { dir } => wait(&dir, quiet),
        FarmAction::Retry { dir } => retry(&dir),
        FarmAction::Sheet { dir } => {
            let path = wedge::write_sheet(&dir)?;
            if !quiet {
                out::err_line!("sheet: {}", path.display());
            }
            Ok(())
        }
    }
}

fn absolute(p: &Path) -> Result<PathBuf, CliError> {
    std::path::absolute(p).map_err(|e| input(format!("{}: {e}", p.display())))
}

fn submit(mut args: SubmitArgs) -> Result<(), CliError> {
    args.wedge.out = absolute(&args.wedge.out)?;
    if let Some(s) = &args.wedge.scene {
        args.wedge.scene = Some(absolute(s)?);
    }
    let plan = wedge::plan(&args.wedge)?;
    let ranges = part_ranges(&plan, args.parts)?;
    let parts = args.parts.max(1) as usize;
    slurm::available().map_err(input)?;
    let dir = args.wedge.out.clone();
    if FarmFile::path(&dir).exists() {
        return Err(input(format!(
            "{}: already submitted here (use `firehair farm retry`, or another --out)",
            FarmFile::path(&dir).display()
        )));
    }
    wedge::write_plan(&plan, &dir)?;
    let exe = std::env::current_exe()
        .and_then(|p| p.canonicalize())
        .map_err(|e| fail(format!("cannot find firehair: {e}")))?
        .display()
        .to_string();
    let logs = dir.join("logs");
    for d in [&logs, &dir.join("jobs")] {
        std::fs::create_dir_all(d).map_err(|e| fail(format!("{}: {e}", d.display())))?;
    }
    let mut farm = FarmFile {
        variants: plan.manifest.variants.iter().map(|v| v.label()).collect(),
        folders: plan.folders.clone(),
        slurm: SlurmOptions {
            partition: args.partition,
            account: args.account,
            time: args.time,
            mem: args.mem,
            cpus: args.cpus,
        },
        jobs: Vec::new(),
        parts,
    };
    let with_exe = |rest: Vec<String>| std::iter::once(exe.clone()).chain(rest).collect();
    let mut sims = Vec::new();
    for (k, rows) in ranges.iter().enumerate() {
        for &range in rows {
            // A resubmitted task continues from its last complete frame
            // (`--resume` starts over when there is no checkpoint yet).
            let folder = &plan.folders[k];
            let part = part_folder(folder, range);
            let out = if parts > 1 { &part } else { folder };
            let mut a = wedge::simulate_args(&plan, k, out, false);
            if parts > 1 {
                a.extend([
                    "--set".into(),
                    format!("crowd.only=[{}, {}]", range.0, range.1),
                ]);
            }
            a.push("--resume".into());
            sims.push(with_exe(a));
        }
    }
    let sim = Job::new("simulate", JobKind::Simulate, None, sims, &logs);
    let outcome = (|| {
        let sim = submit_job(&mut farm, &dir, sim, None, Vec::new())?;
        let mut all = vec![sim.id.clone()];
        // What each variant's renders wait for: its simulation, or its merge.
        let mut done: Vec<String> = (0..plan.folders.len()).map(|k| sim.task_id(k)).collect();
        if parts > 1 {
            for (k, rows) in ranges.iter().enumerate() {
                let mut a = vec!["--quiet".to_string(), "merge".into()];
                a.extend(
                    rows.iter()
                        .map(|&r| part_folder(&plan.folders[k], r).display().to_string()),
                );
                a.extend(["--out".into(), plan.folders[k].display().to_string()]);
                let job = Job::new(
                    &format!("merge-v{k}"),
                    JobKind::Merge,
                    Some(k),
                    vec![with_exe(a)],
                    &logs,
                );
                let after = (0..parts).map(|p| sim.task_id(k * parts + p)).collect();
                let job = submit_job(&mut farm, &dir, job, None, after)?;
                done[k] = job.task_id(0);
                all.push(job.id);
            }
        }
        if args.wedge.render {
            let (first, last) = plan.manifest.frames;
            for (k, folder) in plan.folders.iter().enumerate() {
                let f = folder.display().to_string();
                let chunks = render_chunks(first, last, args.chunk)
                    .into_iter()
                    .map(|(a, b)| {
                        let out = folder.join("render").display().to_string();
                        let frames = format!("{a}-{b}");
                        with_exe(
                            ["--quiet", "render", &f, "--frames", &frames, "--out", &out]
                                .map(String::from)
                                .to_vec(),
                        )
                    })
                    .collect();
                let job = Job::new(
                    &format!("render-v{k}"),
                    JobKind::Render,
                    Some(k),
                    chunks,
                    &logs,
                );
                let job = submit_job(&mut farm, &dir, job, None, vec![done[k].clone()])?;
                all.push(job.id);
            }
        }
        let d = dir.display().to_string();
        let sheet = vec![with_exe(
            ["--quiet", "farm", "sheet", &d].map(String::from).to_vec(),
        )];
        let sheet = Job::new("sheet", JobKind::Sheet, None, sheet, &logs);
        submit_job(&mut farm, &dir, sheet, None, all)?;
        Ok::<_, CliError>(())
    })();
    farm.save(&dir).map_err(fail)?;
    outcome?;
    print_jobs(&farm.jobs);
    Ok(())
}

/// Writes the job's script, submits `tasks` (all when `None`) after
/// `after`, records it in `farm`, and returns it.
fn submit_job(
    farm: &mut FarmFile,
    dir: &Path,
    mut job: Job,
    tasks: Option<Vec<usize>>,
    after: Vec<String>,
) -> Result<Job, CliError> {
    if let Some(t) = tasks {
        job.tasks = t;
    }
    job.after = after;
    let path = dir.join("jobs").join(format!("{}.sh", job.name));
    let text = script::batch_script(&job);
    firehair::files::atomic::write_bytes(&path, &text)
        .map_err(|e| fail(format!("{}: {}", path.display(), e.reason)))?;
    let args = script::sbatch_args(
        &job,
        &job.tasks,
        &job.after,
        &farm.slurm,
        &path.display().to_string(),
    );
    job.id = slurm::sbatch(&args).map_err(fail)?;
    farm.jobs.push(job.clone());
    Ok(job)
}

/// A task of the farm and its state (`None`: Slurm no longer knows it).
struct Row {
    job: usize,
    task: usize,
    state: Option<TaskState>,
}

fn rows(farm: &FarmFile) -> Vec<Row> {
    let ids: Vec<String> = farm
        .jobs
        .iter()
        .map(|j| j.id.clone())
        .collect::<BTreeSet<_>>()
        .into_iter()
        .collect();
    let states = slurm::states(&ids);
    farm.current_tasks()
        .into_iter()
        .map(|(job, task)| Row {
            job,
            task,
            state: states.get(&(farm.jobs[job].id.clone(), task)).cloned(),
        })
        .collect()
}

fn describe(farm: &FarmFile, r: &Row) -> String {
    let j = &farm.jobs[r.job];
    let parts = farm.parts.max(1);
    let what = match (j.kind, j.variant) {
        (JobKind::Simulate, _) if parts > 1 => format!(
            "{} part {} of {parts}",
            farm.variants[r.task / parts],
            r.task % parts + 1
        ),
        (JobKind::Simulate, _) => farm.variants[r.task].clone(),
        (JobKind::Merge, Some(v)) => format!("{} merge of {parts} parts", farm.variants[v]),
        (JobKind::Render, Some(v)) => {
            format!("{} frames {}", farm.variants[v], j.commands[r.task][5])
        }
        _ => "wedge_sheet.png".into(),
    };
    let state = match &r.state {
        Some(s) if s.reason == "DependencyNeverSatisfied" => {
            "NOT RUN (its dependency failed)".into()
        }
        Some(s) => s.state.clone(),
        None => "UNKNOWN (no longer known to Slurm)".into(),
    };
    format!(
        "{} {}: {state}: {} task {}: {what}; log {}",
        j.name,
        j.task_id(r.task),
        j.name,
        r.task,
        j.logs[r.task].display()
    )
}

fn wait(dir: &Path, quiet: bool) -> Result<(), CliError> {
    slurm::available().map_err(input)?;
    let farm = FarmFile::load(dir).map_err(input)?;
    let mut last = String::new();
    let rows = loop {
        let rows = rows(&farm);
        let active = rows
            .iter()
            .filter(|r| r.state.as_ref().is_some_and(TaskState::active))
            .count();
        let done = rows
            .iter()
            .filter(|r| r.state.as_ref().is_some_and(TaskState::ok))
            .count();
        let line = format!(
            "farm: {done}/{} task(s) completed, {active} pending or running",
            rows.len()
        );
        if !quiet && line != last {
            out::err_line!("{line}");
            last = line;
        }
        if active == 0 {
            break rows;
        }
        std::thread::sleep(Duration::from_secs(2));
    };
    let failed: Vec<String> = rows
        .iter()
        .filter(|r| !r.state.as_ref().is_some_and(TaskState::ok))
        .map(|r| describe(&farm, r))
        .collect();
    match failed.is_empty() {
        true => Ok(()),
        false => Err(fail(format!(
            "{} task(s) did not complete (`firehair farm retry {}` resubmits them):\n{}",
            failed.len(),
            dir.display(),
            failed.join("\n")
        ))),
    }
}

fn retry(dir: &Path) -> Result<(), CliError> {
    slurm::available().map_err(input)?;
    let mut farm = FarmFile::load(dir).map_err(input)?;
    let rows = rows(&farm);
    if rows
        .iter()
        .any(|r| r.state.as_ref().is_some_and(TaskState::active))
    {
        return Err(input(format!(
            "{}: jobs are still pending or running; `firehair farm wait {}` first",
            dir.display(),
            dir.display()
        )));
    }
    let failed = |name: &str| -> Vec<usize> {
        rows.iter()
            .filter(|r| {
                farm.jobs[r.job].name == name && !r.state.as_ref().is_some_and(TaskState::ok)
            })
            .map(|r| r.task)
            .collect()
    };
    let latest = |name: &str| farm.jobs.iter().rev().find(|j| j.name == name).cloned();
    let parts = farm.parts.max(1);
    let sims = failed("simulate");
    // A variant whose simulation (any of its parts) runs again.
    let sim_failed = |v: usize| sims.iter().any(|&t| t / parts == v);
    let variants = farm.folders.len();
    let merges: Vec<(Job, Vec<usize>)> = (0..variants)
        .filter_map(|v| latest(&format!("merge-v{v}")).map(|j| (j, v)))
        .map(|(j, v)| {
            let tasks = match sim_failed(v) {
                true => vec![0],
                false => failed(&j.name),
            };
            (j, tasks)
        })
        .collect();
    let remerged = |v: usize| (merges.iter()).any(|(j, t)| j.variant == Some(v) && !t.is_empty());
    let sheet_failed = !failed("sheet").is_empty();
    let renders: Vec<(Job, Vec<usize>)> = (0..variants)
        .filter_map(|v| latest(&format!("render-v{v}")).map(|j| (j, v)))
        .map(|(j, v)| {
            let tasks = match (parts == 1 && sim_failed(v)) || remerged(v) {
                true => (0..j.commands.len()).collect(),
                false => failed(&j.name),
            };
            (j, tasks)
        })
        .collect();
    let sim_job = latest("simulate").ok_or_else(|| input("farm.json has no simulation job"))?;
    let sheet_job = latest("sheet").ok_or_else(|| input("farm.json has no sheet job"))?;
    let before = farm.jobs.len();
    let outcome = (|| {
        let mut new_ids = Vec::new();
        let sim = match sims.is_empty() {
            true => None,
            false => Some(submit_job(
                &mut farm,
                dir,
                sim_job,
                Some(sims.clone()),
                Vec::new(),
            )?),
        };
        new_ids.extend(sim.iter().map(|s| s.id.clone()));
        // What each variant's renders wait for, where it runs again.
        let mut done: Vec<Option<String>> = (0..variants)
            .map(|v| match (&sim, parts) {
                (Some(s), 1) if sim_failed(v) => Some(s.task_id(v)),
                _ => None,
            })
            .collect();
        for (job, tasks) in merges {
            let Some(v) = job.variant.filter(|_| !tasks.is_empty()) else {
                continue;
            };
            let after = match &sim {
                Some(s) => (sims.iter())
                    .filter(|&&t| t / parts == v)
                    .map(|&t| s.task_id(t))
                    .collect(),
                None => Vec::new(),
            };
            let job = submit_job(&mut farm, dir, job, Some(tasks), after)?;
            done[v] = Some(job.task_id(0));
            new_ids.push(job.id);
        }
        for (job, tasks) in renders {
            if tasks.is_empty() {
                continue;
            }
            let after = job
                .variant
                .and_then(|v| done[v].clone())
                .into_iter()
                .collect();
            new_ids.push(submit_job(&mut farm, dir, job, Some(tasks), after)?.id);
        }
        if sheet_failed || !new_ids.is_empty() {
            submit_job(&mut farm, dir, sheet_job, Some(vec![0]), new_ids)?;
        }
        Ok::<_, CliError>(())
    })();
    farm.save(dir).map_err(fail)?;
    outcome?;
    if farm.jobs.len() == before {
        out::out_line!("nothing to retry: every task completed");
    }
    print_jobs(&farm.jobs[before..]);
    Ok(())
}

/// One line per submitted job: name, Slurm id and its task ids.
fn print_jobs(jobs: &[Job]) {
    for j in jobs {
        let open = out::out_line!(
            "{} {} (tasks {})",
            j.name,
            j.id,
            script::array_spec(&j.tasks)
        );
        if !open {
            break;
        }
    }
}
