//! `swarf sweep`: from the command line's words to a sweep run on a back end.

use super::{Backend, DesignKind, SlurmOptions, Sweep, SweepError, Vary};
use std::path::PathBuf;

/// The Slurm flags; each one given overrides the config file's value.
#[derive(Debug, Clone, Default)]
pub struct SlurmFlags {
    pub partition: Option<String>,
    pub time: Option<String>,
    pub cpus_per_task: Option<u32>,
    pub gpus_per_task: Option<u32>,
    pub account: Option<String>,
    pub sbatch: Vec<String>,
    pub retries: Option<u32>,
}

#[derive(Debug, Clone)]
pub struct SweepRequest {
    pub scenario: String,
    pub vary: Vec<String>,
    pub design: Vec<String>,
    pub seed: u64,
    pub backend: String,
    pub out: PathBuf,
    pub set: Vec<String>,
    pub jobs: Option<usize>,
    pub rerun: bool,
    pub gpu: bool,
    pub quiet: bool,
    pub slurm_config: Option<PathBuf>,
    pub slurm: SlurmFlags,
}

fn backend(req: &SweepRequest) -> Result<Backend, SweepError> {
    match req.backend.as_str() {
        "local" => {
            let cores = std::thread::available_parallelism().map_or(1, |n| n.get());
            let jobs = req.jobs.unwrap_or(if cores >= 2 { 2 } else { 1 });
            if !(1..=256).contains(&jobs) {
                return Err(SweepError::Setup(format!(
                    "--jobs {jobs}: allowed 1 to 256"
                )));
            }
            Ok(Backend::Local { jobs })
        }
        "slurm" => {
            let mut o = match &req.slurm_config {
                Some(f) => SlurmOptions::from_file(f)?,
                None => SlurmOptions::default(),
            };
            let f = &req.slurm;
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
    let backend = backend(&req)?;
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
