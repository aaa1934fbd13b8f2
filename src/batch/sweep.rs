//! A sweep's directory is its state: `sweep.toml` (the base scenario, common overrides, the
//! design and its points), `points/NNNN.args` (the `swarf run` arguments of each point),
//! `runs/NNNN/` (each run's own directory, written by `swarf run`), `logs/run-N.log` (its
//! terminal output), `results.csv` and `plots/`. Running the same command again resumes: a
//! point whose run is complete is kept, one that is missing, failed, interrupted or lost is
//! run again.

use super::design::Point;
use crate::io::RunDir;
use std::path::{Path, PathBuf};

#[derive(Debug, thiserror::Error)]
pub enum SweepError {
    #[error("{0}")]
    Setup(String),
    #[error("{path}: {message}")]
    Io { path: String, message: String },
}

pub fn io_error(path: &Path) -> impl Fn(std::io::Error) -> SweepError + '_ {
    move |e| SweepError::Io {
        path: path.display().to_string(),
        message: crate::io::io_message(&e),
    }
}

/// Where a point stands, read from its run directory.
#[derive(Debug, Clone, PartialEq)]
pub enum PointState {
    /// Never started (or submitted and not started yet).
    Pending,
    /// `status.toml` says running, by this process id (on the machine that runs it).
    Running(u32),
    /// Complete, or stopped at `solver.max_steps` (a legitimate end).
    Done(String),
    /// Failed, interrupted, or left without an end: the reason.
    Failed(String),
    /// The point's scenario does not validate: it is never run.
    Invalid(String),
}

impl PointState {
    pub fn word(&self) -> &'static str {
        match self {
            PointState::Pending => "pending",
            PointState::Running(_) => "running",
            PointState::Done(_) => "done",
            PointState::Failed(_) => "failed",
            PointState::Invalid(_) => "invalid",
        }
    }
}

/// A sweep on disk.
#[derive(Debug, Clone)]
pub struct Sweep {
    pub dir: PathBuf,
    /// The base scenario: `builtin:NAME` or an absolute file path.
    pub scenario: String,
    /// Overrides common to every point (before the point's own).
    pub sets: Vec<String>,
    pub design: String,
    pub keys: Vec<String>,
    pub points: Vec<Point>,
    /// Per point: why its scenario is refused, if it is.
    pub invalid: Vec<Option<String>>,
    /// Extra `swarf run` flags every point gets (e.g. `--gpu`).
    pub run_flags: Vec<String>,
}

/// The base scenario as every run will name it: a file by its absolute path (runs on a
/// cluster read it through the shared filesystem), a built-in by `builtin:NAME`.
pub fn resolve_spec(spec: &str) -> Result<String, SweepError> {
    let loaded = crate::scenario::load(spec, &[]).map_err(|e| SweepError::Setup(e.to_string()))?;
    if loaded.source.starts_with("builtin:") {
        return Ok(loaded.source);
    }
    let p = Path::new(spec);
    std::fs::canonicalize(p)
        .map(|a| a.display().to_string())
        .map_err(io_error(p))
}

/// Why the scenario `spec` (resolved, [`resolve_spec`]) is refused at `point` with the
/// overrides `sets` before the point's own, if it is.
pub fn point_refused(spec: &str, sets: &[String], point: &Point) -> Option<String> {
    let mut all = sets.to_vec();
    all.extend(point.overrides());
    crate::scenario::load(spec, &all)
        .err()
        .map(|e| e.to_string())
}

impl Sweep {
    /// Take `dir` for this sweep: a new directory, or one holding the same sweep (resume).
    /// A directory holding another sweep, or other files, is refused.
    pub fn open(
        dir: &Path,
        scenario: &str,
        sets: &[String],
        design: &str,
        keys: &[String],
        points: Vec<Point>,
        run_flags: &[String],
    ) -> Result<Sweep, SweepError> {
        let scenario = resolve_spec(scenario)?;
        let invalid: Vec<Option<String>> = points
            .iter()
            .map(|p| point_refused(&scenario, sets, p))
            .collect();
        let sweep = Sweep {
            dir: dir.to_path_buf(),
            scenario,
            sets: sets.to_vec(),
            design: design.to_string(),
            keys: keys.to_vec(),
            points,
            invalid,
            run_flags: run_flags.to_vec(),
        };
        let manifest = dir.join("sweep.toml");
        let text = sweep.manifest();
        if manifest.exists() {
            let old = std::fs::read_to_string(&manifest).map_err(io_error(&manifest))?;
            if old != text {
                return Err(SweepError::Setup(format!(
                    "{}: holds another sweep (its base scenario, overrides or points differ from \
                     this command's); choose another --out, or delete the directory to start over",
                    dir.display()
                )));
            }
        } else if dir.exists() {
            let entries = std::fs::read_dir(dir).map_err(io_error(dir))?.count();
            if entries > 0 {
                return Err(SweepError::Setup(format!(
                    "{}: already holds {entries} file(s) and no sweep.toml; a sweep owns its \
                     directory: choose a new --out",
                    dir.display()
                )));
            }
        }
        for sub in ["points", "runs", "logs"] {
            let d = dir.join(sub);
            std::fs::create_dir_all(&d).map_err(io_error(&d))?;
        }
        for i in 0..sweep.points.len() {
            let path = sweep.args_path(i);
            let args = sweep.run_args(i).join("\n") + "\n";
            RunDir::write_atomic(&path, args.as_bytes()).map_err(io_error(&path))?;
        }
        if !manifest.exists() {
            RunDir::write_atomic(&manifest, text.as_bytes()).map_err(io_error(&manifest))?;
        }
        Ok(sweep)
    }

    fn manifest(&self) -> String {
        let mut t = toml::Table::new();
        t.insert("scenario".into(), self.scenario.clone().into());
        t.insert("sets".into(), self.sets.clone().into());
        t.insert("design".into(), self.design.clone().into());
        t.insert("keys".into(), self.keys.clone().into());
        t.insert("run_flags".into(), self.run_flags.clone().into());
        let points: Vec<toml::Value> = self
            .points
            .iter()
            .map(|p| {
                let row: Vec<String> = p.values.iter().map(|(_, v)| v.clone()).collect();
                row.into()
            })
            .collect();
        t.insert("points".into(), points.into());
        format!(
            "# A swarf sweep: rerun the same `swarf sweep` command to resume it.\n{}",
            toml::to_string(&t).unwrap_or_default()
        )
    }

    pub fn len(&self) -> usize {
        self.points.len()
    }

    pub fn is_empty(&self) -> bool {
        self.points.is_empty()
    }

    /// The point's run directory, `runs/NNNN`.
    pub fn run_dir(&self, i: usize) -> PathBuf {
        self.dir.join("runs").join(format!("{i:04}"))
    }

    /// The point's `summary.toml` (a finished run's results), read and parsed; the error
    /// names the file.
    pub fn summary(&self, i: usize) -> Result<toml::Table, String> {
        let path = self.run_dir(i).join("summary.toml");
        std::fs::read_to_string(&path)
            .map_err(|e| format!("{}: {e}", path.display()))?
            .parse()
            .map_err(|e| format!("{}: {e}", path.display()))
    }

    pub fn args_path(&self, i: usize) -> PathBuf {
        self.dir.join("points").join(format!("{i:04}.args"))
    }

    /// The run's terminal output (the same name under both back ends: Slurm's `%a`).
    pub fn log_path(&self, i: usize) -> PathBuf {
        self.dir.join("logs").join(format!("run-{i}.log"))
    }

    /// Written by a back end when a run ended without closing its directory (a crash, a
    /// refusal before it started, a task that left the queue): the reason.
    pub fn failed_marker(&self, i: usize) -> PathBuf {
        self.dir.join("points").join(format!("{i:04}.failed"))
    }

    /// Before point i starts (again): forget an earlier attempt's failure marker.
    pub fn clear_marker(&self, i: usize) {
        let _ = std::fs::remove_file(self.failed_marker(i));
    }

    /// After point i's run ended: if it left no end state, say why it failed.
    pub fn mark_if_unfinished(&self, i: usize, how: &str) -> Result<(), SweepError> {
        if matches!(self.state(i), PointState::Pending | PointState::Running(_)) {
            let log = std::fs::read_to_string(self.log_path(i)).unwrap_or_default();
            let last = log
                .lines()
                .rev()
                .find(|l| !l.trim().is_empty())
                .unwrap_or("no output")
                .to_string();
            let path = self.failed_marker(i);
            let text = format!("{how}; the run left no end state (last output: {last})\n");
            RunDir::write_atomic(&path, text.as_bytes()).map_err(io_error(&path))?;
        }
        Ok(())
    }

    /// The `swarf` arguments that run point i into its own directory.
    pub fn run_args(&self, i: usize) -> Vec<String> {
        let mut a = vec!["run".to_string(), self.scenario.clone()];
        for s in self.sets.iter().chain(self.points[i].overrides().iter()) {
            a.push("--set".into());
            a.push(s.clone());
        }
        a.push("--out".into());
        a.push(absolute(&self.run_dir(i)).display().to_string());
        a.push("--quiet".into());
        a.push("--force".into());
        a.extend(self.run_flags.iter().cloned());
        a
    }

    /// Whether the sweep itself sets `solver.threads` (then a back end leaves it alone).
    pub fn sets_threads(&self) -> bool {
        self.keys.iter().any(|k| k == "solver.threads")
            || self
                .sets
                .iter()
                .any(|s| s.trim_start().starts_with("solver.threads"))
    }

    /// Where point i stands now.
    pub fn state(&self, i: usize) -> PointState {
        if let Some(why) = &self.invalid[i] {
            return PointState::Invalid(why.clone());
        }
        let status = self.run_dir(i).join("status.toml");
        let marker = std::fs::read_to_string(self.failed_marker(i)).ok();
        let Ok(text) = std::fs::read_to_string(&status) else {
            return match marker {
                Some(why) => PointState::Failed(why.trim().to_string()),
                None => PointState::Pending,
            };
        };
        let Ok(t) = text.parse::<toml::Table>() else {
            return PointState::Failed(format!("{}: unreadable", status.display()));
        };
        let get = |k: &str| t.get(k).and_then(|v| v.as_str()).unwrap_or("").to_string();
        let detail = get("detail");
        match get("state").as_str() {
            "complete" => PointState::Done("complete".into()),
            "stopped" => PointState::Done(format!("stopped: {detail}")),
            "running" => match marker {
                Some(why) => PointState::Failed(why.trim().to_string()),
                None => {
                    let pid = t.get("pid").and_then(|v| v.as_integer()).unwrap_or(0) as u32;
                    PointState::Running(pid)
                }
            },
            "interrupted" => PointState::Failed(format!("interrupted: {detail}")),
            "failed" => PointState::Failed(self.reason(i, &detail)),
            other => PointState::Failed(format!("status.toml: state \"{other}\"")),
        }
    }

    /// Why point i failed: the run's own words (status detail, or its log's last error line).
    pub fn reason(&self, i: usize, detail: &str) -> String {
        let log = std::fs::read_to_string(self.log_path(i)).unwrap_or_default();
        let from_log = log
            .lines()
            .rev()
            .find(|l| l.starts_with("error") || l.contains("the run stopped"))
            .map(str::to_string);
        match (detail.is_empty(), from_log) {
            (false, _) => detail.to_string(),
            (true, Some(l)) => l,
            (true, None) => "no reason recorded (see the log)".into(),
        }
    }

    /// The points to run now: not done (all of them with `rerun`), not invalid, and not
    /// running under a live process on this machine when `local` is set.
    pub fn todo(&self, rerun: bool, local: bool) -> Result<Vec<usize>, SweepError> {
        let mut out = Vec::new();
        for i in 0..self.len() {
            match self.state(i) {
                PointState::Invalid(_) => {}
                PointState::Done(_) if !rerun => {}
                PointState::Running(pid) if local && process_alive(pid) => {
                    return Err(SweepError::Setup(format!(
                        "{}: point {i} is being run by process {pid}; wait for it to end or stop it",
                        self.run_dir(i).display()
                    )))
                }
                _ => out.push(i),
            }
        }
        Ok(out)
    }
}

/// `path` made absolute against the working directory.
pub fn absolute(path: &Path) -> PathBuf {
    if path.is_absolute() {
        path.to_path_buf()
    } else {
        std::env::current_dir()
            .map(|d| d.join(path))
            .unwrap_or_else(|_| path.to_path_buf())
    }
}

/// Whether a process id is alive on this machine.
pub fn process_alive(pid: u32) -> bool {
    // Signal 0 checks existence and permission without sending anything.
    pid > 0 && unsafe { libc::kill(pid as libc::pid_t, 0) == 0 }
}
