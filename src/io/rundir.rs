//! A run directory: owned by one run at a time, its files carrying a `.partial` suffix until
//! the run ends.
//!
//! States, recorded in `status.toml` (see the README, "The output directory"):
//! - `running`: written when the run starts; the files end in `.partial` and the directory's
//!   lock (`.swarf-lock`) is held. A `running` directory whose lock is free was killed
//!   (SIGKILL, power loss): its `.partial` files are what it had written.
//! - `complete`: the run reached its end time; every file has its final name.
//! - `stopped`: the run reached `solver.max_steps` before its end time;
//! - `interrupted`: SIGINT or SIGTERM ended it after the step in progress;
//! - `failed`: a numerical fault stopped it.
//!
//! In the last three every file is renamed with `-incomplete` before its extension
//! (`steps-incomplete.csv`, `particles_0003-incomplete.vtu`), so that nothing looks complete
//! that is not. A run refuses a directory that another run holds, and one that already holds
//! files unless asked to clear what swarf wrote there (`--force`).

use std::fs::File;
use std::path::{Path, PathBuf};

#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum RunStatus {
    Complete,
    /// Stopped at `solver.max_steps` before the end time.
    Stopped,
    /// Ended by SIGINT or SIGTERM.
    Interrupted,
    /// Stopped by a numerical fault.
    Failed,
}

impl RunStatus {
    /// The word in `status.toml`.
    pub fn state(self) -> &'static str {
        match self {
            RunStatus::Complete => "complete",
            RunStatus::Stopped => "stopped",
            RunStatus::Interrupted => "interrupted",
            RunStatus::Failed => "failed",
        }
    }
}

/// Why a run cannot have a directory.
#[derive(Debug, thiserror::Error)]
pub enum RunDirError {
    #[error("{dir}: exists and is not a directory; --out must name a directory (new, or one swarf wrote)")]
    NotADirectory { dir: String },
    #[error("{dir}: another swarf run is writing into it ({holder}); wait for it to end or choose another --out")]
    Locked { dir: String, holder: String },
    #[error("{dir}: already holds {count} file(s) ({shown}); a run owns its directory: choose a new --out, or pass --force to clear what swarf wrote there first")]
    NotEmpty {
        dir: String,
        count: usize,
        shown: String,
    },
    #[error("{dir}: {message}")]
    Io { dir: String, message: String },
}

/// The lock file's name inside a run directory.
pub const LOCK_FILE: &str = ".swarf-lock";

pub struct RunDir {
    pub root: PathBuf,
    files: Vec<String>,
    /// Held for the life of the run: the OS releases it however the process ends.
    _lock: File,
}

/// Whether a file name is one that a swarf run writes (under any of its states).
pub fn is_run_output(name: &str) -> bool {
    let name = name
        .strip_suffix(".partial")
        .or_else(|| name.strip_suffix(".tmp-write"))
        .unwrap_or(name);
    let name = name.replace("-incomplete.", ".");
    let name = name.strip_suffix("-incomplete").unwrap_or(&name);
    const NAMES: &[&str] = &[
        "steps.csv",
        "particles.pvd",
        "frames.swarfsnap",
        "summary.toml",
        "scenario-used.toml",
        "status.toml",
        "groove.csv",
    ];
    if NAMES.contains(&name) {
        return true;
    }
    let vtu = name
        .strip_prefix("particles_")
        .and_then(|n| n.strip_suffix(".vtu"));
    vtu.is_some_and(|d| !d.is_empty() && d.bytes().all(|b| b.is_ascii_digit()))
}

/// An I/O error in words a user can act on.
pub fn io_message(e: &std::io::Error) -> String {
    use std::io::ErrorKind::*;
    match e.kind() {
        StorageFull => {
            "no space left on the device: free some space or choose another --out, then run again"
                .into()
        }
        PermissionDenied => format!("permission denied ({e}): choose a directory you can write to"),
        ReadOnlyFilesystem => "the file system is read-only: choose another --out".into(),
        _ => e.to_string(),
    }
}

impl RunDir {
    /// Take `root` for a run: create it, lock it, and refuse it if another run holds it or
    /// if it holds files already (unless `force`: then remove the files swarf wrote there).
    pub fn create(root: &Path, force: bool) -> Result<Self, RunDirError> {
        let dir = root.display().to_string();
        let io = |e: std::io::Error| RunDirError::Io {
            dir: dir.clone(),
            message: io_message(&e),
        };
        if root.exists() && !root.is_dir() {
            return Err(RunDirError::NotADirectory { dir });
        }
        std::fs::create_dir_all(root).map_err(io)?;
        let lock_path = root.join(LOCK_FILE);
        let lock = std::fs::OpenOptions::new()
            .read(true)
            .write(true)
            .create(true)
            .truncate(false)
            .open(&lock_path)
            .map_err(io)?;
        match lock.try_lock() {
            Ok(()) => {}
            Err(std::fs::TryLockError::WouldBlock) => {
                let pid = std::fs::read_to_string(&lock_path).unwrap_or_default();
                let holder = match pid.trim() {
                    "" => "its process".to_string(),
                    p => format!("process {p}"),
                };
                return Err(RunDirError::Locked { dir, holder });
            }
            Err(std::fs::TryLockError::Error(e)) => return Err(io(e)),
        }
        let present = Self::files_in(root).map_err(io)?;
        if !present.is_empty() {
            if !force {
                let shown = present
                    .iter()
                    .take(4)
                    .cloned()
                    .collect::<Vec<_>>()
                    .join(", ");
                let more = if present.len() > 4 { ", ..." } else { "" };
                return Err(RunDirError::NotEmpty {
                    dir,
                    count: present.len(),
                    shown: format!("{shown}{more}"),
                });
            }
            for name in present.iter().filter(|n| is_run_output(n)) {
                let p = root.join(name);
                if p.is_file() {
                    std::fs::remove_file(&p).map_err(io)?;
                }
            }
        }
        // The holder's pid, for the message a second run gets.
        let _ = std::fs::write(&lock_path, std::process::id().to_string());
        let d = RunDir {
            root: root.to_path_buf(),
            files: Vec::new(),
            _lock: lock,
        };
        d.write_status(
            "running",
            "the run is going; its files end in .partial",
            &[],
        )
        .map_err(io)?;
        Ok(d)
    }

    /// The files in `root` besides the lock, sorted; none for a directory that does not exist.
    pub fn files_in(root: &Path) -> std::io::Result<Vec<String>> {
        if !root.exists() {
            return Ok(Vec::new());
        }
        let mut present: Vec<String> = std::fs::read_dir(root)?
            .filter_map(|e| e.ok())
            .map(|e| e.file_name().to_string_lossy().into_owned())
            .filter(|n| n != LOCK_FILE)
            .collect();
        present.sort();
        Ok(present)
    }

    /// Give the directory up before anything ran (the set-up failed): its status file goes,
    /// so that the next run may take it without `--force`.
    pub fn abandon(self) {
        let _ = std::fs::remove_file(self.root.join("status.toml"));
        for name in &self.files {
            let _ = std::fs::remove_file(self.root.join(format!("{name}.partial")));
        }
    }

    /// Path to write `name` to while the run is going (`name.partial`).
    pub fn partial(&mut self, name: &str) -> PathBuf {
        if !self.files.iter().any(|f| f == name) {
            self.files.push(name.to_string());
        }
        self.root.join(format!("{name}.partial"))
    }

    /// Final name of a file for a given outcome.
    pub fn final_name(name: &str, status: RunStatus) -> String {
        match status {
            RunStatus::Complete => name.to_string(),
            _ => match name.rsplit_once('.') {
                Some((stem, ext)) => format!("{stem}-incomplete.{ext}"),
                None => format!("{name}-incomplete"),
            },
        }
    }

    /// Write a small file atomically (temporary name, then rename); a failed write leaves no
    /// temporary file behind.
    pub fn write_atomic(path: &Path, contents: &[u8]) -> std::io::Result<()> {
        let mut tmp = path.as_os_str().to_owned();
        tmp.push(".tmp-write");
        let tmp = PathBuf::from(tmp);
        let result = std::fs::write(&tmp, contents).and_then(|()| std::fs::rename(&tmp, path));
        if result.is_err() {
            let _ = std::fs::remove_file(&tmp);
        }
        result
    }

    fn write_status(
        &self,
        state: &str,
        detail: &str,
        extra: &[(&str, String)],
    ) -> std::io::Result<()> {
        let mut text = format!(
            "state = \"{state}\"\ndetail = {}\npid = {}\n",
            toml::Value::String(detail.to_string()),
            std::process::id()
        );
        for (k, v) in extra {
            text.push_str(&format!("{k} = {v}\n"));
        }
        Self::write_atomic(&self.root.join("status.toml"), text.as_bytes())
    }

    /// Rename every partial file for the outcome and write `status.toml` with the step and
    /// time reached.
    pub fn finish(
        &self,
        status: RunStatus,
        detail: &str,
        step: u64,
        time: f64,
    ) -> std::io::Result<Vec<PathBuf>> {
        let mut out = Vec::new();
        for name in &self.files {
            let from = self.root.join(format!("{name}.partial"));
            if from.exists() {
                let to = self.root.join(Self::final_name(name, status));
                std::fs::rename(&from, &to)?;
                out.push(to);
            }
        }
        let files = out
            .iter()
            .map(|p| {
                toml::Value::String(p.file_name().unwrap().to_string_lossy().into_owned())
                    .to_string()
            })
            .collect::<Vec<_>>()
            .join(", ");
        self.write_status(
            status.state(),
            detail,
            &[
                ("step", step.to_string()),
                ("time_s", format!("{time:e}")),
                ("files", format!("[{files}]")),
            ],
        )?;
        Ok(out)
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    /// A test folder (removed when the guard drops) and a run directory in it, not yet made.
    fn scratch(name: &str) -> (crate::io::scratch_dir::ScratchDir, PathBuf) {
        let s = crate::io::scratch_dir::ScratchDir::new(&format!("rundir-{name}"));
        let d = s.join("run");
        (s, d)
    }

    #[test]
    fn swarf_outputs_are_recognised_and_nothing_else() {
        for n in [
            "steps.csv",
            "steps.csv.partial",
            "steps-incomplete.csv",
            "particles_0007.vtu",
            "particles_0007.vtu.partial",
            "particles_0007-incomplete.vtu",
            "particles_0007.vtu.tmp-write",
            "status.toml",
            "status.toml.tmp-write",
            "summary-incomplete.toml",
            "groove.csv",
        ] {
            assert!(is_run_output(n), "{n}");
        }
        for n in [
            "notes.txt",
            "particles_.vtu",
            "particles_12a.vtu",
            "steps.csv.bak",
            "my.toml",
        ] {
            assert!(!is_run_output(n), "{n}");
        }
    }

    #[test]
    fn a_held_directory_is_refused_and_a_used_one_needs_force() {
        let (_scratch, d) = scratch("lock");
        let a = RunDir::create(&d, false).unwrap();
        // A second taker while the first holds it, even with force.
        let e = RunDir::create(&d, true).err().unwrap().to_string();
        assert!(
            e.contains("another swarf run") && e.contains(&std::process::id().to_string()),
            "{e}"
        );
        drop(a);
        // Released: the directory now holds status.toml, so it needs --force.
        let e = RunDir::create(&d, false).err().unwrap().to_string();
        assert!(e.contains("--force") && e.contains("status.toml"), "{e}");
        std::fs::write(d.join("steps.csv"), "old").unwrap();
        std::fs::write(d.join("particles_0003.vtu"), "old").unwrap();
        std::fs::write(d.join("mine.txt"), "keep").unwrap();
        let _b = RunDir::create(&d, true).unwrap();
        assert!(!d.join("steps.csv").exists() && !d.join("particles_0003.vtu").exists());
        assert!(
            d.join("mine.txt").exists(),
            "a file swarf did not write is kept"
        );
        let status = std::fs::read_to_string(d.join("status.toml")).unwrap();
        assert!(status.contains("state = \"running\""), "{status}");
    }

    #[test]
    fn a_file_named_as_the_directory_and_a_failed_write_are_explained() {
        let (_scratch, d) = scratch("file");
        std::fs::create_dir_all(&d).unwrap();
        let f = d.join("afile");
        std::fs::write(&f, "x").unwrap();
        let e = RunDir::create(&f, false).err().unwrap().to_string();
        assert!(e.contains("afile") && e.contains("not a directory"), "{e}");
        // Renaming onto a directory fails: no temporary file stays behind.
        let target = d.join("sub");
        std::fs::create_dir_all(target.join("x")).unwrap();
        assert!(RunDir::write_atomic(&target, b"data").is_err());
        assert!(!d.join("sub.tmp-write").exists());
        let full = std::io::Error::from_raw_os_error(28);
        assert!(
            io_message(&full).contains("no space left"),
            "{}",
            io_message(&full)
        );
    }

    #[test]
    fn unfinished_outcomes_mark_every_file() {
        for s in [
            RunStatus::Stopped,
            RunStatus::Interrupted,
            RunStatus::Failed,
        ] {
            assert_eq!(
                RunDir::final_name("particles_0002.vtu", s),
                "particles_0002-incomplete.vtu"
            );
            assert_eq!(
                RunDir::final_name("scenario-used.toml", s),
                "scenario-used-incomplete.toml"
            );
        }
        assert_eq!(
            RunDir::final_name("steps.csv", RunStatus::Complete),
            "steps.csv"
        );
    }
}
