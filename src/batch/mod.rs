//! Batches of runs (`swarf sweep`, and the diagnosis's batches): a design of points over
//! scenario keys, one run directory per point, two back ends behind one call — a local pool
//! of `swarf run` processes, and Slurm job arrays — and a table and plots of the results.
//! The sweep directory is the state: the same command resumes it.

pub mod cli;
pub mod design;
pub mod local;
pub mod progress;
pub mod slurm;
pub mod sweep;
pub mod table;

pub use design::{DesignKind, Point, Vary, VaryDesign};
pub use slurm::SlurmOptions;
pub use sweep::{PointState, Sweep, SweepError};

use std::path::Path;

/// Where the runs go.
#[derive(Debug, Clone)]
pub enum Backend {
    /// `jobs` runs at a time on this machine.
    Local {
        jobs: usize,
    },
    Slurm(SlurmOptions),
}

/// Run what is still to run of `sweep` with `exe` (the swarf binary), then write the table.
/// Returns the table's path and the final counts.
pub fn run(
    sweep: &Sweep,
    backend: &Backend,
    exe: &Path,
    rerun: bool,
    quiet: bool,
) -> Result<(std::path::PathBuf, progress::Counts), SweepError> {
    let local = matches!(backend, Backend::Local { .. });
    let todo = sweep.todo(rerun, local)?;
    let bar = progress::Progress::new(sweep.len(), quiet);
    bar.update(sweep, "");
    let result = match backend {
        Backend::Local { jobs } => local::run(sweep, &todo, exe, *jobs, &bar),
        Backend::Slurm(opts) => slurm::run(sweep, &todo, exe, opts, &bar),
    };
    bar.finish();
    // The table is written whatever happened, so what did finish is never lost.
    let table = table::write(sweep)?;
    result?;
    Ok((table, progress::Counts::of(sweep)))
}
