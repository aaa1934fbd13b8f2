//! The local back end: a pool of `swarf run` child processes, as many at a time as asked
//! (by default the cores over the threads each run uses). Each child owns its run directory
//! and writes its terminal output to `logs/run-N.log`; a child that fails is a failed point,
//! the others go on. SIGINT / SIGTERM stops handing out runs, passes the signal on and waits:
//! the interrupted runs are resumed by the same command.

use super::progress::Progress;
use super::sweep::{io_error, Sweep, SweepError};
use std::path::Path;
use std::process::{Child, Command, Stdio};
use std::time::Duration;

/// Run points `todo` of `sweep` with `exe` (the swarf binary), `jobs` at a time.
pub fn run(
    sweep: &Sweep,
    todo: &[usize],
    exe: &Path,
    jobs: usize,
    progress: &Progress,
) -> Result<(), SweepError> {
    let jobs = jobs.max(1);
    // The cores shared out between the runs at a time (unless the sweep sets the threads).
    let cores = std::thread::available_parallelism().map_or(1, |n| n.get());
    let threads = (!sweep.sets_threads()).then(|| (cores / jobs).max(1));
    let mut queue: std::collections::VecDeque<usize> = todo.iter().copied().collect();
    let mut running: Vec<(usize, Child)> = Vec::new();
    let mut stopping = false;
    loop {
        if crate::run::interrupted() && !stopping {
            stopping = true;
            queue.clear();
            for (_, c) in &running {
                // The children share the terminal's process group and see a Ctrl-C
                // themselves; a SIGTERM to the sweep alone is passed on.
                unsafe {
                    libc::kill(c.id() as libc::pid_t, libc::SIGTERM);
                }
            }
        }
        while running.len() < jobs {
            let Some(i) = queue.pop_front() else { break };
            running.push((i, spawn(sweep, i, exe, threads)?));
        }
        if running.is_empty() {
            break;
        }
        std::thread::sleep(Duration::from_millis(200));
        let mut k = 0;
        while k < running.len() {
            match running[k].1.try_wait() {
                Ok(Some(status)) => {
                    let (i, _) = running.swap_remove(k);
                    sweep.mark_if_unfinished(i, &format!("swarf run exited with {status}"))?;
                }
                Err(e) => {
                    let (i, _) = running.swap_remove(k);
                    sweep.mark_if_unfinished(i, &format!("lost the child process: {e}"))?;
                }
                Ok(None) => k += 1,
            }
        }
        progress.update(sweep, "");
    }
    if stopping {
        return Err(SweepError::Setup(format!(
            "interrupted; run the same command again to resume {}",
            sweep.dir.display()
        )));
    }
    Ok(())
}

fn spawn(sweep: &Sweep, i: usize, exe: &Path, threads: Option<usize>) -> Result<Child, SweepError> {
    sweep.clear_marker(i);
    let log_path = sweep.log_path(i);
    let log = std::fs::File::create(&log_path).map_err(io_error(&log_path))?;
    let err = log.try_clone().map_err(io_error(&log_path))?;
    let mut args = sweep.run_args(i);
    if let Some(t) = threads {
        args.push("--set".into());
        args.push(format!("solver.threads={t}"));
    }
    Command::new(exe)
        .args(args)
        .stdin(Stdio::null())
        .stdout(log)
        .stderr(err)
        .spawn()
        .map_err(|e| SweepError::Setup(format!("{}: cannot start: {e}", exe.display())))
}
