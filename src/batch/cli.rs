//! `swarf sweep`: from the command line's words to a sweep run on a back end.

use super::{Backend, DesignKind, SlurmOptions, Sweep, SweepError, Vary};
use std::path::PathBuf;

/// The Slurm flags; each one given overrides the config file's value.
#[derive(Debug, Clone, Default, clap::Args)]
pub struct SlurmFlags {
    #[arg(long)]
    pub partition: Option<String>,
    /// Slurm time limit per task, e.g. 02:00:00.
    #[arg(long)]
    pub time: Option<String>,
    #[arg(long)]
    pub cpus_per_task: Option<u32>,
    #[arg(long)]
    pub gpus_per_task: Option<u32>,
    #[arg(long)]
    pub account: Option<String>,
    /// A further #SBATCH option, e.g. --sbatch=--mem=8G (repeatable).
    #[arg(long = "sbatch", value_name = "OPTION", allow_hyphen_values = true)]
    pub sbatch: Vec<String>,
    /// Slurm: resubmissions of a failed or cancelled point.
    #[arg(long)]
    pub retries: Option<u32>,
}

/// `swarf sweep`'s command line.
#[derive(Debug, Clone, clap::Args)]
pub struct SweepRequest {
    pub scenario: String,
    /// A key and its values, KEY=V1,V2,... (grid) or KEY=LO:HI (lhs); repeatable.
    #[arg(long = "vary", value_name = "KEY=VALUES")]
    pub vary: Vec<String>,
    /// grid (default), zip (the n-th value of every --vary together), list FILE (a CSV: header
    /// of keys, one row per point), or lhs N.
    #[arg(long, num_args = 1..=2, value_names = ["KIND", "ARG"])]
    pub design: Vec<String>,
    /// Seed of the Latin hypercube.
    #[arg(long, default_value_t = 1)]
    pub seed: u64,
    /// The sweep's directory (its state: rerun the command to resume).
    #[arg(long)]
    pub out: PathBuf,
    /// Overrides common to every point.
    #[arg(long = "set", value_name = "KEY=VALUE")]
    pub set: Vec<String>,
    /// Run every point again, also those already complete.
    #[arg(long)]
    pub rerun: bool,
    /// Each run on the GPU back end.
    #[arg(long)]
    pub gpu: bool,
    /// No progress bar.
    #[arg(long)]
    pub quiet: bool,
    #[command(flatten)]
    pub runs: BackendArgs,
}

/// Where a batch's runs go, as every command that makes batches takes it (`swarf sweep`,
/// `compare --scenario`, `diagnose`, `diagnose bench`): `--backend local|slurm`, `--jobs`, the
/// Slurm config file and the Slurm flags.
#[derive(Debug, Clone, clap::Args)]
pub struct BackendArgs {
    /// local (a pool of runs on this machine) or slurm (job arrays; docs/batch.md).
    #[arg(long, default_value = "local")]
    pub backend: String,
    /// Local back end: runs at a time (default: 2 on 2 or more cores, else 1).
    #[arg(long)]
    pub jobs: Option<usize>,
    /// Slurm: a TOML file with a [slurm] table (partition, time, cpus_per_task, ...).
    #[arg(long)]
    pub slurm_config: Option<PathBuf>,
    #[command(flatten)]
    pub slurm: SlurmFlags,
}

impl Default for BackendArgs {
    fn default() -> Self {
        Self {
            backend: "local".into(),
            jobs: None,
            slurm_config: None,
            slurm: SlurmFlags::default(),
        }
    }
}

impl BackendArgs {
    /// The back end these flags name, checked (a bad value names its flag and range).
    pub fn backend(&self) -> Result<Backend, SweepError> {
        backend(
            &self.backend,
            self.jobs,
            self.slurm_config.as_deref(),
            &self.slurm,
        )
    }
}

/// The back end named on a command line (`--backend local|slurm`, `--jobs`, the Slurm config
/// file and flags).
pub fn backend(
    name: &str,
    jobs: Option<usize>,
    slurm_config: Option<&std::path::Path>,
    f: &SlurmFlags,
) -> Result<Backend, SweepError> {
    match name {
        "local" => {
            let cores = std::thread::available_parallelism().map_or(1, |n| n.get());
            let jobs = jobs.unwrap_or(if cores >= 2 { 2 } else { 1 });
            if !(1..=256).contains(&jobs) {
                return Err(SweepError::Setup(format!(
                    "--jobs {jobs}: allowed 1 to 256"
                )));
            }
            Ok(Backend::Local { jobs })
        }
        "slurm" => {
            let mut o = match slurm_config {
                Some(file) => SlurmOptions::from_file(file)?,
                None => SlurmOptions::default(),
            };
            if f.partition.is_some() {
                o.partition = f.partition.clone();
            }
            if f.time.is_some() {
                o.time = f.time.clone();
            }
            if let Some(c) = f.cpus_per_task {
                o.cpus_per_task = c;
            }
            if let Some(g) = f.gpus_per_task {
                o.gpus_per_task = g;
            }
            if f.account.is_some() {
                o.account = f.account.clone();
            }
            o.extra.extend(f.sbatch.iter().cloned());
            if let Some(r) = f.retries {
                o.retries = r;
            }
            o.check("command line")?;
            Ok(Backend::Slurm(o))
        }
        other => Err(SweepError::Setup(format!(
            "--backend {other}: allowed are local and slurm"
        ))),
    }
}

/// Run the sweep; the exit code is 0 when every point is done, 3 when some failed or are invalid.
pub fn sweep(req: SweepRequest) -> Result<u8, SweepError> {
    let varies = req
        .vary
        .iter()
        .map(|v| Vary::parse(v))
        .collect::<Result<Vec<_>, _>>()
        .map_err(SweepError::Setup)?;
    let kind = DesignKind::parse(&req.design, req.seed).map_err(SweepError::Setup)?;
    let keys = super::design::keys(&kind, &varies).map_err(SweepError::Setup)?;
    let points = super::design::points(&kind, &varies).map_err(SweepError::Setup)?;
    let backend = req.runs.backend()?;
    let flags: Vec<String> = if req.gpu {
        vec!["--gpu".into()]
    } else {
        Vec::new()
    };
    let sweep = Sweep::open(
        &req.out,
        &req.scenario,
        &req.set,
        &kind.describe(),
        &keys,
        points,
        &flags,
    )?;
    let exe = std::env::current_exe()
        .map_err(|e| SweepError::Setup(format!("cannot find the swarf binary itself: {e}")))?;
    eprintln!(
        "swarf sweep: {} point(s) of {} ({}) into {}",
        sweep.len(),
        sweep.scenario,
        sweep.design,
        sweep.dir.display()
    );
    let (table, counts) = super::run(&sweep, &backend, &exe, req.rerun, req.quiet)?;
    println!("{}", counts.line());
    for i in 0..sweep.len() {
        if let super::PointState::Failed(why) | super::PointState::Invalid(why) = sweep.state(i) {
            println!(
                "point {i} ({}): {why}",
                sweep.points[i].overrides().join(" ")
            );
        }
    }
    println!("results: {}", table.display());
    println!("plots: {}", sweep.dir.join("plots").display());
    Ok(
        if counts.failed + counts.invalid + counts.pending + counts.running > 0 {
            3
        } else {
            0
        },
    )
}
