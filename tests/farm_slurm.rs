//! `firehair farm` against a real Slurm cluster (CI starts a one-node one
//! with `.ci/slurm-up.sh`): a two-variant wedge at coarse voxels, three
//! frames, with renders, submitted, waited for and checked file by file and
//! job by job in the controller's records. Without a cluster this fails and
//! says how to start one; it never passes silently. A task stopped by
//! SIGTERM (a time limit, a preemption) is finished by `farm retry`.

use std::path::{Path, PathBuf};
use std::process::Command;

#[allow(dead_code)]
mod common;
#[allow(dead_code)]
mod pipeline_common;
use common::firehair;
use pipeline_common::frame_files;

fn text(b: &[u8]) -> String {
    String::from_utf8_lossy(b).into_owned()
}

fn slurm_answers() -> bool {
    Command::new("sinfo")
        .arg("-h")
        .output()
        .is_ok_and(|o| o.status.success())
}

/// A folder whose path has a space, as studio paths often do.
fn work_dir(name: &str) -> PathBuf {
    let d = std::env::temp_dir().join(format!("fh farm {}-{name}", std::process::id()));
    let _ = std::fs::remove_dir_all(&d);
    d
}

/// Simulates the effective scene a farm task wrote (`scene`) here, into `out`.
fn simulate_locally(scene: &Path, out: &Path) {
    let o = firehair(&[
        "--quiet",
        "simulate",
        scene.to_str().unwrap(),
        "--out",
        out.to_str().unwrap(),
    ]);
    assert!(o.status.success(), "{}", text(&o.stderr));
}

fn is_png(p: &Path) -> bool {
    std::fs::read(p).is_ok_and(|b| b.len() > 8 && &b[1..4] == b"PNG")
}

#[test]
fn two_variant_wedge_runs_as_slurm_jobs_with_renders_and_sheet() {
    assert!(
        slurm_answers(),
        "no Slurm cluster answers `sinfo`: run .ci/slurm-up.sh first (CI's .ci/run starts it)"
    );
    let dir = work_dir("wedge");
    let d = dir.to_str().unwrap();
    let out = firehair(&[
        "--quiet",
        "farm",
        "submit",
        "--vary",
        "pyro.voxel_size=0.05,0.08",
        "--out",
        d,
        "--frames",
        "1-3",
        "--render",
        "--chunk",
        "2",
        "--set",
        "render.width=160",
        "--set",
        "render.height=120",
    ]);
    assert!(out.status.success(), "submit: {}", text(&out.stderr));
    let printed = text(&out.stdout);
    let names: Vec<&str> = printed
        .lines()
        .map(|l| l.split(' ').next().unwrap())
        .collect();
    assert_eq!(
        names,
        ["simulate", "render-v0", "render-v1", "sheet"],
        "{printed}"
    );

    let wait = firehair(&["--quiet", "farm", "wait", d]);
    assert!(wait.status.success(), "wait: {}", text(&wait.stderr));

    let folders = ["pyro.voxel_size-0.05", "pyro.voxel_size-0.08"];
    for f in folders {
        let f = dir.join(f);
        assert!(f.join("firehair.scene.toml").is_file());
        for frame in 1..=3 {
            assert!(
                f.join(format!("firehair.{frame:04}.vdb")).is_file(),
                "{}",
                f.display()
            );
            assert!(is_png(&f.join(format!("render/firehair.{frame:04}.png"))));
            assert!(f.join(format!("render/firehair.{frame:04}.exr")).is_file());
        }
    }
    assert!(is_png(&dir.join("wedge_sheet.png")));

    // The work ran as Slurm jobs: every id of farm.json is in the
    // controller's records with every task COMPLETED, and each task's log
    // was written by a batch script that Slurm started under that job.
    let farm: serde_json::Value =
        serde_json::from_str(&std::fs::read_to_string(dir.join("farm.json")).unwrap()).unwrap();
    let jobs = farm["jobs"].as_array().unwrap();
    assert_eq!(jobs.len(), 4);
    let tasks_per_job = [2, 2, 2, 1];
    for (job, tasks) in jobs.iter().zip(tasks_per_job) {
        let id = job["id"].as_str().unwrap();
        assert!(id.parse::<u64>().is_ok(), "job id {id}");
        let show = Command::new("scontrol")
            .args(["show", "job", "-o", id])
            .output()
            .unwrap();
        let show = text(&show.stdout);
        let completed = show
            .lines()
            .filter(|l| l.contains(" JobState=COMPLETED "))
            .count();
        assert_eq!(completed, tasks, "job {id}: {show}");
        assert!(show.contains(&format!("ArrayJobId={id} ")), "{show}");
        for log in job["logs"].as_array().unwrap() {
            let log = std::fs::read_to_string(log.as_str().unwrap()).unwrap();
            assert!(log.contains("firehair farm: job "), "{log}");
        }
    }
    // Renders waited for their simulation task, the sheet for everything.
    assert_eq!(
        jobs[1]["after"][0].as_str().unwrap(),
        format!("{}_0", jobs[0]["id"].as_str().unwrap())
    );
    assert_eq!(jobs[3]["after"].as_array().unwrap().len(), 3);

    let status = firehair(&["farm", "status", d]);
    let status = text(&status.stdout);
    assert_eq!(status.lines().count(), 7, "{status}");
    assert!(
        status.lines().all(|l| l.contains(": COMPLETED: ")),
        "{status}"
    );
    let retry = firehair(&["farm", "retry", d]);
    assert!(text(&retry.stdout).contains("nothing to retry"));
}

#[test]
fn without_slurm_submit_says_so_in_one_line_and_exits_2() {
    let dir = work_dir("none");
    let out = Command::new(env!("CARGO_BIN_EXE_firehair"))
        .args([
            "farm",
            "submit",
            "--vary",
            "pyro.voxel_size=0.05,0.08",
            "--out",
        ])
        .arg(&dir)
        .env("PATH", "/nonexistent")
        .output()
        .unwrap();
    assert_eq!(out.status.code(), Some(2));
    let err = text(&out.stderr);
    assert_eq!(err.lines().count(), 1, "{err}");
    assert!(err.contains("no Slurm: sbatch is not on PATH"), "{err}");
    assert!(!dir.exists(), "nothing written without Slurm");
}

/// Preemption: Slurm sends SIGTERM at a job's time limit and when it
/// preempts it (here `scancel --full --signal=TERM`, as the controller
/// would). The task stops at its next check with its finished frames and
/// checkpoint on disk and fails; `farm retry` resubmits it with `--resume`,
/// and the shot ends with the caches of an uninterrupted local run.
#[test]
fn a_task_stopped_by_sigterm_is_resumed_by_farm_retry_to_identical_caches() {
    assert!(
        slurm_answers(),
        "no Slurm cluster answers `sinfo`: run .ci/slurm-up.sh first (CI's .ci/run starts it)"
    );
    let dir = work_dir("preempt");
    let d = dir.to_str().unwrap();
    let mut args = vec![
        "--quiet",
        "farm",
        "submit",
        "--vary",
        "control.noise_amplitude=0.3",
        "--out",
        d,
        "--frames",
        "1-16",
    ];
    let sets = [
        "pyro.voxel_size=0.03",
        "groom.strands=8",
        "control.samples=200",
        "pyro.max_active_voxels=400000",
    ];
    for s in &sets {
        args.extend(["--set", s]);
    }
    let out = firehair(&args);
    assert!(out.status.success(), "submit: {}", text(&out.stderr));
    let farm: serde_json::Value =
        serde_json::from_str(&std::fs::read_to_string(dir.join("farm.json")).unwrap()).unwrap();
    let sim = farm["jobs"][0]["id"].as_str().unwrap().to_string();
    let variant = dir.join("control.noise_amplitude-0.3");
    let logged = || {
        std::fs::read_to_string(variant.join("firehair.log.jsonl")).map_or(0, |t| t.lines().count())
    };
    let t = std::time::Instant::now();
    while logged() < 3 {
        assert!(t.elapsed().as_secs() < 300, "the task never got going");
        std::thread::sleep(std::time::Duration::from_millis(20));
    }
    let cancel = Command::new("scancel")
        .args(["--full", "--signal=TERM", &sim])
        .output()
        .unwrap();
    assert!(cancel.status.success(), "{}", text(&cancel.stderr));
    let wait = firehair(&["--quiet", "farm", "wait", d]);
    let e = text(&wait.stderr);
    assert_eq!(wait.status.code(), Some(1), "the stopped task fails: {e}");
    let kept = logged();
    assert!((3..16).contains(&kept), "stopped part-way: {kept} frames");
    let task_log = farm["jobs"][0]["logs"][0].as_str().unwrap();
    let said = std::fs::read_to_string(task_log).unwrap();
    assert!(
        said.contains("interrupted by SIGTERM after frame"),
        "{said}"
    );
    let log_lines = || -> Vec<String> {
        let t = std::fs::read_to_string(variant.join("firehair.log.jsonl")).unwrap();
        t.lines().map(String::from).collect()
    };
    let before = log_lines();

    let retry = firehair(&["farm", "retry", d]);
    assert!(retry.status.success(), "retry: {}", text(&retry.stderr));
    let wait = firehair(&["--quiet", "farm", "wait", d]);
    assert!(wait.status.success(), "wait: {}", text(&wait.stderr));
    // Resumed, not redone: the frames kept keep their log lines (their
    // timings), and the rest follow.
    let after = log_lines();
    assert_eq!(after.len(), 16);
    assert!(
        after[..kept] == before[..],
        "the retry simulated the kept frames again"
    );

    let whole = work_dir("preempt-whole");
    simulate_locally(&variant.join("firehair.scene.toml"), &whole);
    for f in 1..=16 {
        let name = format!("firehair.{f:04}.vdb");
        let (a, b) = (
            std::fs::read(variant.join(&name)).unwrap(),
            std::fs::read(whole.join(&name)).unwrap(),
        );
        assert!(a == b, "frame {f}: the resumed farm cache differs");
    }
    let _ = std::fs::remove_dir_all(&dir);
    let _ = std::fs::remove_dir_all(&whole);
}

/// A procedural crowd split by instance (`--parts 2`): each variant's rows
/// run as two tasks, a merge job per variant joins them before its renders.
/// The first submission's tasks are all killed at frame 2; `farm retry`
/// resumes the parts and runs the merges and renders, and every merged
/// cache and hair file is byte for byte a single local run's of the whole
/// crowd.
#[test]
fn a_crowd_split_by_instance_merges_on_the_cluster_to_the_single_runs_files() {
    assert!(
        slurm_answers(),
        "no Slurm cluster answers `sinfo`: run .ci/slurm-up.sh first (CI's .ci/run starts it)"
    );
    let dir = work_dir("crowd");
    let d = dir.to_str().unwrap();
    let crowd =
        "crowd.instances=[[-0.1, 0, 10, 0, 1], [0.1, 0, -5, 0.35, 2], [0, 0.2, 40, 0.7, 3]]";
    let mut args = vec!["--quiet", "farm", "submit", "--vary", "procedural.seed=1,2"];
    args.extend(["--parts", "2", "--out", d, "--frames", "1-3", "--render"]);
    for s in [
        crowd,
        "procedural.enabled=true",
        "groom.strands=6",
        "render.width=160",
        "render.height=120",
    ] {
        args.extend(["--set", s]);
    }
    let out = Command::new(env!("CARGO_BIN_EXE_firehair"))
        .args(&args)
        .env(firehair::pipeline::ABORT_AT, "pyro:2")
        .output()
        .unwrap();
    assert!(out.status.success(), "submit: {}", text(&out.stderr));
    let printed = text(&out.stdout);
    let names: Vec<&str> = printed
        .lines()
        .map(|l| l.split(' ').next().unwrap())
        .collect();
    assert_eq!(
        names,
        [
            "simulate",
            "merge-v0",
            "merge-v1",
            "render-v0",
            "render-v1",
            "sheet"
        ],
        "{printed}"
    );
    let farm: serde_json::Value =
        serde_json::from_str(&std::fs::read_to_string(dir.join("farm.json")).unwrap()).unwrap();
    let jobs = farm["jobs"].as_array().unwrap();
    let sim = jobs[0]["id"].as_str().unwrap();
    assert_eq!(jobs[0]["tasks"].as_array().unwrap().len(), 4);
    // Variant 1's merge waits for its two parts, its renders for the merge.
    let after = |j: usize| -> Vec<String> {
        (jobs[j]["after"].as_array().unwrap().iter())
            .map(|a| a.as_str().unwrap().to_string())
            .collect()
    };
    assert_eq!(after(2), [format!("{sim}_2"), format!("{sim}_3")]);
    assert_eq!(after(4), [format!("{}_0", jobs[2]["id"].as_str().unwrap())]);

    let wait = firehair(&["--quiet", "farm", "wait", d]);
    assert_eq!(wait.status.code(), Some(1), "{}", text(&wait.stderr));
    let retry = firehair(&["farm", "retry", d]);
    assert!(retry.status.success(), "retry: {}", text(&retry.stderr));
    let again = text(&retry.stdout);
    for name in [
        "simulate",
        "merge-v0",
        "merge-v1",
        "render-v0",
        "render-v1",
        "sheet",
    ] {
        assert!(again.contains(name), "{again}");
    }
    let wait = firehair(&["--quiet", "farm", "wait", d]);
    assert!(wait.status.success(), "wait: {}", text(&wait.stderr));
    assert!(is_png(&dir.join("wedge_sheet.png")));

    for variant in ["procedural.seed-1", "procedural.seed-2"] {
        let merged = dir.join(variant);
        let local = dir.join(format!("{variant}-local"));
        simulate_locally(&merged.join("firehair.scene.toml"), &local);
        // Every cache, hair OBJ and sidecar.
        let (a, b) = (frame_files(&local), frame_files(&merged));
        assert_eq!(a.len(), 9, "{variant}");
        assert_eq!(a.keys().collect::<Vec<_>>(), b.keys().collect::<Vec<_>>());
        for (name, bytes) in &a {
            assert!(
                b[name] == *bytes,
                "{variant}/{name} differs from the single run's"
            );
        }
        assert!(is_png(&merged.join("render/firehair.0003.png")));
    }
    let _ = std::fs::remove_dir_all(&dir);
}
