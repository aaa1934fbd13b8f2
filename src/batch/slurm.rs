//! The Slurm back end: one `sbatch` job array per submission, each task running `swarf run` on
//! its own point's directory (the same binary, through the shared filesystem). The sweep
//! follows its tasks with `squeue` (one line per array task), reads each finished task's end
//! from its run directory (never from the job state: a task that failed at launch can read as
//! COMPLETED), and resubmits failed or cancelled points as a new array, a bounded number of
//! times. Job ids go to `slurm/jobs`, so a resumed sweep first waits for tasks of its own
//! that are still queued or running instead of submitting them twice.

use super::progress::Progress;
use super::sweep::{io_error, PointState, Sweep, SweepError};
use crate::io::RunDir;
use std::collections::{BTreeMap, BTreeSet};
use std::path::Path;
use std::process::Command;
use std::time::Duration;

/// What the job script asks of the cluster.
#[derive(Debug, Clone, PartialEq, serde::Deserialize)]
#[serde(deny_unknown_fields)]
pub struct SlurmOptions {
    #[serde(default)]
    pub partition: Option<String>,
    /// `--time`, e.g. "02:00:00".
    #[serde(default)]
    pub time: Option<String>,
    #[serde(default = "one")]
    pub cpus_per_task: u32,
    #[serde(default)]
    pub gpus_per_task: u32,
    #[serde(default)]
    pub account: Option<String>,
    /// Further `#SBATCH` lines (with or without the `#SBATCH` prefix).
    #[serde(default)]
    pub extra: Vec<String>,
    /// Resubmissions of a failed or cancelled point.
    #[serde(default = "two")]
    pub retries: u32,
    /// Seconds between `squeue` polls.
    #[serde(default = "two_f")]
    pub poll_seconds: f64,
}

fn one() -> u32 {
    1
}
fn two() -> u32 {
    2
}
fn two_f() -> f64 {
    2.0
}

impl Default for SlurmOptions {
    fn default() -> Self {
        SlurmOptions {
            partition: None,
            time: None,
            cpus_per_task: 1,
            gpus_per_task: 0,
            account: None,
            extra: Vec::new(),
            retries: 2,
            poll_seconds: 2.0,
        }
    }
}

impl SlurmOptions {
    /// The `[slurm]` table of a TOML config file.
    pub fn from_file(path: &Path) -> Result<Self, SweepError> {
        let text = std::fs::read_to_string(path).map_err(io_error(path))?;
        #[derive(serde::Deserialize)]
        struct File {
            slurm: SlurmOptions,
        }
        let f: File = toml::from_str(&text).map_err(|e| SweepError::Setup(format!(
            "{}: {} (expected a [slurm] table with partition, time, cpus_per_task, gpus_per_task, account, extra, retries, poll_seconds)",
            path.display(),
            e.to_string().trim_end()
        )))?;
        f.slurm.check(&path.display().to_string())?;
        Ok(f.slurm)
    }

    pub fn check(&self, source: &str) -> Result<(), SweepError> {
        let bad = |field: &str, why: &str| {
            Err(SweepError::Setup(format!("{source}: slurm.{field}: {why}")))
        };
        if !(1..=1024).contains(&self.cpus_per_task) {
            return bad("cpus_per_task", "allowed 1 to 1024");
        }
        if self.gpus_per_task > 64 {
            return bad("gpus_per_task", "allowed 0 to 64");
        }
        if self.retries > 20 {
            return bad("retries", "allowed 0 to 20");
        }
        if !(self.poll_seconds >= 0.1 && self.poll_seconds <= 600.0) {
            return bad("poll_seconds", "allowed 0.1 to 600 s");
        }
        for l in &self.extra {
            if l.contains('\n') {
                return bad("extra", "one #SBATCH option per entry, no newlines");
            }
        }
        Ok(())
    }
}

/// The job-array script for `sweep`, run by every task.
pub fn script(sweep: &Sweep, opts: &SlurmOptions, exe: &Path) -> String {
    let dir = super::sweep::absolute(&sweep.dir);
    let name = dir
        .file_name()
        .map_or("sweep".into(), |n| n.to_string_lossy().into_owned());
    let mut s = String::from("#!/bin/bash\n");
    s.push_str(&format!("#SBATCH --job-name=swarf-{name}\n"));
    s.push_str(&format!(
        "#SBATCH --output={}/logs/run-%a.log\n",
        dir.display()
    ));
    s.push_str(&format!("#SBATCH --cpus-per-task={}\n", opts.cpus_per_task));
    if let Some(t) = &opts.time {
        s.push_str(&format!("#SBATCH --time={t}\n"));
    }
    if let Some(p) = &opts.partition {
        s.push_str(&format!("#SBATCH --partition={p}\n"));
    }
    if let Some(a) = &opts.account {
        s.push_str(&format!("#SBATCH --account={a}\n"));
    }
    if opts.gpus_per_task > 0 {
        s.push_str(&format!("#SBATCH --gpus-per-task={}\n", opts.gpus_per_task));
    }
    for l in &opts.extra {
        let l = l.trim();
        if l.starts_with("#SBATCH") {
            s.push_str(&format!("{l}\n"));
        } else {
            s.push_str(&format!("#SBATCH {l}\n"));
        }
    }
    s.push_str(&format!(
        "set -eu\n\
         # One task, one point: its arguments are points/NNNN.args, one per line.\n\
         i=$(printf '%04d' \"$SLURM_ARRAY_TASK_ID\")\n\
         mapfile -t args < \"{dir}/points/$i.args\"\n\
         exec \"{exe}\" \"${{args[@]}}\"{threads}\n",
        dir = dir.display(),
        exe = exe.display(),
        threads = if sweep.sets_threads() {
            ""
        } else {
            " --set solver.threads=\"${SLURM_CPUS_PER_TASK:-1}\""
        }
    ));
    s
}

fn slurm_missing(name: &str, e: &std::io::Error) -> SweepError {
    SweepError::Setup(format!(
        "{name}: {e}: the Slurm back end needs the Slurm client commands (sbatch, squeue) on \
         PATH and a running controller (Debian: apt-get install slurm-client; see docs/batch.md)"
    ))
}

/// Submit `points` as one array; returns the job id.
fn submit(sweep: &Sweep, points: &[usize]) -> Result<String, SweepError> {
    let script = sweep.dir.join("slurm").join("array.sh");
    let list: Vec<String> = points.iter().map(|i| i.to_string()).collect();
    for &i in points {
        sweep.clear_marker(i);
    }
    let out = Command::new("sbatch")
        .arg("--parsable")
        .arg(format!("--array={}", list.join(",")))
        .arg(&script)
        .output()
        .map_err(|e| slurm_missing("sbatch", &e))?;
    if !out.status.success() {
        return Err(SweepError::Setup(format!(
            "sbatch {}: {}",
            script.display(),
            String::from_utf8_lossy(&out.stderr).trim()
        )));
    }
    let text = String::from_utf8_lossy(&out.stdout);
    let id = text.trim().split(';').next().unwrap_or("").to_string();
    if id.is_empty() || !id.chars().all(|c| c.is_ascii_digit()) {
        return Err(SweepError::Setup(format!(
            "sbatch printed no job id: {text:?}"
        )));
    }
    let jobs = sweep.dir.join("slurm").join("jobs");
    let mut all = std::fs::read_to_string(&jobs).unwrap_or_default();
    all.push_str(&format!("{id} {}\n", list.join(",")));
    RunDir::write_atomic(&jobs, all.as_bytes()).map_err(io_error(&jobs))?;
    Ok(id)
}

/// The array tasks of `jobs` that are still queued or running: point index → job id.
fn queued(jobs: &BTreeSet<String>) -> Result<BTreeMap<usize, String>, SweepError> {
    let mut out = BTreeMap::new();
    if jobs.is_empty() {
        return Ok(out);
    }
    let list: Vec<&str> = jobs.iter().map(String::as_str).collect();
    let res = Command::new("squeue")
        .args(["-h", "-r", "-o", "%A %K %T", "-j", &list.join(",")])
        .output()
        .map_err(|e| slurm_missing("squeue", &e))?;
    // squeue refuses job ids it has forgotten ("Invalid job id"): those are finished.
    let text = String::from_utf8_lossy(&res.stdout);
    for line in text.lines() {
        let mut w = line.split_whitespace();
        let (Some(job), Some(task), Some(state)) = (w.next(), w.next(), w.next()) else {
            continue;
        };
        let Ok(task) = task.parse::<usize>() else {
            continue;
        };
        let ended = matches!(
            state,
            "COMPLETED"
                | "FAILED"
                | "CANCELLED"
                | "TIMEOUT"
                | "NODE_FAIL"
                | "OUT_OF_MEMORY"
                | "PREEMPTED"
                | "BOOT_FAIL"
                | "DEADLINE"
        );
        if !ended {
            out.insert(task, job.to_string());
        }
    }
    if !res.status.success() && out.is_empty() {
        let err = String::from_utf8_lossy(&res.stderr);
        if !err.contains("Invalid job id") {
            return Err(SweepError::Setup(format!("squeue: {}", err.trim())));
        }
    }
    Ok(out)
}

/// The sweep's jobs recorded by earlier submissions.
fn recorded_jobs(sweep: &Sweep) -> BTreeSet<String> {
    std::fs::read_to_string(sweep.dir.join("slurm").join("jobs"))
        .unwrap_or_default()
        .lines()
        .filter_map(|l| l.split_whitespace().next().map(str::to_string))
        .collect()
}

/// Run points `todo` through Slurm and follow them to the end.
pub fn run(
    sweep: &Sweep,
    todo: &[usize],
    exe: &Path,
    opts: &SlurmOptions,
    progress: &Progress,
) -> Result<(), SweepError> {
    let dir = sweep.dir.join("slurm");
    std::fs::create_dir_all(&dir).map_err(io_error(&dir))?;
    let path = dir.join("array.sh");
    RunDir::write_atomic(&path, script(sweep, opts, exe).as_bytes()).map_err(io_error(&path))?;
    let mut jobs = recorded_jobs(sweep);
    // Tasks of an earlier submission still in the queue are followed, not submitted again.
    let mut active: BTreeMap<usize, String> = queued(&jobs)?;
    let fresh: Vec<usize> = todo
        .iter()
        .copied()
        .filter(|i| !active.contains_key(i))
        .collect();
    let mut attempts: BTreeMap<usize, u32> = BTreeMap::new();
    if !fresh.is_empty() {
        let id = submit(sweep, &fresh)?;
        for &i in &fresh {
            active.insert(i, id.clone());
            *attempts.entry(i).or_default() += 1;
        }
        jobs.insert(id);
    }
    let poll = Duration::from_secs_f64(opts.poll_seconds);
    let mut gave_up: Vec<usize> = Vec::new();
    while !active.is_empty() {
        if crate::run::interrupted() {
            let ids: Vec<String> = jobs.iter().cloned().collect();
            let _ = Command::new("scancel").args(&ids).status();
            return Err(SweepError::Setup(format!(
                "interrupted: cancelled the sweep's jobs ({}); run the same command again to resume {}",
                ids.join(", "),
                sweep.dir.display()
            )));
        }
        std::thread::sleep(poll);
        let now = queued(&jobs)?;
        let finished: Vec<usize> = active
            .keys()
            .copied()
            .filter(|i| !now.contains_key(i))
            .collect();
        let mut again = Vec::new();
        for i in finished {
            let job = active.remove(&i).unwrap_or_default();
            sweep.mark_if_unfinished(i, &format!("Slurm task {job}_{i} left the queue"))?;
            if let PointState::Failed(_) = sweep.state(i) {
                if attempts.get(&i).copied().unwrap_or(1) <= opts.retries {
                    again.push(i);
                } else {
                    gave_up.push(i);
                }
            }
        }
        if !again.is_empty() {
            let id = submit(sweep, &again)?;
            for &i in &again {
                active.insert(i, id.clone());
                *attempts.entry(i).or_default() += 1;
            }
            jobs.insert(id);
        }
        let note = format!(
            " · Slurm jobs {}",
            jobs.iter().cloned().collect::<Vec<_>>().join(",")
        );
        progress.update(sweep, &note);
    }
    if !gave_up.is_empty() {
        eprintln!(
            "swarf sweep: points {gave_up:?} failed {} time(s) and were not resubmitted again",
            opts.retries + 1
        );
    }
    Ok(())
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn the_config_table_is_read_and_checked() {
        let dir = crate::io::scratch_dir::ScratchDir::new("slurmcfg");
        let f = dir.join("cluster.toml");
        std::fs::write(
            &f,
            "[slurm]\npartition = \"gpu\"\ntime = \"01:00:00\"\ncpus_per_task = 4\ngpus_per_task = 1\nextra = [\"--mem=8G\", \"#SBATCH --qos=short\"]\n",
        )
        .unwrap();
        let o = SlurmOptions::from_file(&f).unwrap();
        assert_eq!(o.partition.as_deref(), Some("gpu"));
        assert_eq!((o.cpus_per_task, o.gpus_per_task, o.retries), (4, 1, 2));
        std::fs::write(&f, "[slurm]\ncpus_per_task = 0\n").unwrap();
        let e = SlurmOptions::from_file(&f).unwrap_err().to_string();
        assert!(
            e.contains("slurm.cpus_per_task") && e.contains("1 to 1024"),
            "{e}"
        );
        std::fs::write(&f, "[slurm]\npartitoin = \"x\"\n").unwrap();
        let e = SlurmOptions::from_file(&f).unwrap_err().to_string();
        assert!(e.contains("partitoin"), "{e}");
    }
}
