//! The headless run driver behind `swarf run`: steps a solver, writes the outputs and
//! the closing summary.

use crate::io::{write_pvd, write_vtu, RunDir, RunDirError, RunStatus, SnapshotWriter, StepCsv};
use crate::scenario::LoadedScenario;
use crate::sim::analysis::{summarise, Summary};
use crate::sim::cpu::CpuSolver;
use crate::sim::gpu::GpuSolver;
use crate::sim::memory::{self, Estimate};
use crate::sim::{build, Model, Particles, SimError, Solver, StepStats};
use std::path::{Path, PathBuf};
use std::sync::atomic::{AtomicBool, Ordering};
use std::time::Instant;

#[derive(Debug, thiserror::Error)]
pub enum RunError {
    #[error("{0}")]
    Setup(String),
    #[error("{0}")]
    Dir(#[from] RunDirError),
    #[error("{path}: {message}")]
    Io { path: String, message: String },
    #[error("the run stopped: {error}{hint}\nresults up to the fault are kept in {dir} (files marked -incomplete)")]
    Unstable {
        error: SimError,
        /// A word on why a run that fails at once fails (its set-up, not its time step).
        hint: String,
        dir: String,
    },
}

/// How a run ended.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Outcome {
    /// Reached the end time.
    Complete,
    /// Reached `solver.max_steps` first.
    Stopped,
    /// SIGINT or SIGTERM.
    Interrupted,
}

pub struct RunReport {
    pub summary: Summary,
    pub history: Vec<StepStats>,
    /// Particles thrown out of the domain and frozen at its edge.
    pub ejected: u64,
    pub steps: u64,
    pub particles: usize,
    pub wall_seconds: f64,
    pub files: Vec<PathBuf>,
    pub backend: String,
    pub outcome: Outcome,
    /// What the outcome means in words (the end time reached, or where it stopped).
    pub detail: String,
}

fn io_err(path: &Path) -> impl Fn(std::io::Error) -> RunError + '_ {
    move |e| RunError::Io {
        path: path.display().to_string(),
        message: crate::io::io_message(&e),
    }
}

/// Which back end runs the step.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Backend {
    Cpu,
    Gpu,
}

/// How `run` treats its output directory and the terminal.
#[derive(Debug, Clone, Copy)]
pub struct RunOptions {
    pub progress: bool,
    pub backend: Backend,
    /// Take a directory that holds files, clearing what swarf wrote there first.
    pub force: bool,
}

static INTERRUPTED: AtomicBool = AtomicBool::new(false);

/// Catch SIGINT and SIGTERM: the run finishes the step in progress, closes its files and
/// records `state = "interrupted"`. A second signal ends the process at once (its files keep
/// their `.partial` names).
pub fn install_interrupt_handler() -> Result<(), String> {
    ctrlc::set_handler(|| {
        if INTERRUPTED.swap(true, Ordering::SeqCst) {
            std::process::exit(130);
        }
    })
    .map_err(|e| format!("cannot install the SIGINT/SIGTERM handler: {e}"))
}

/// Whether SIGINT or SIGTERM has asked the run to stop.
pub fn interrupted() -> bool {
    INTERRUPTED.load(Ordering::SeqCst)
}

/// Refuse a run that this machine's memory cannot hold, before anything is allocated.
pub fn check_memory(loaded: &LoadedScenario, backend: Backend) -> Result<Estimate, RunError> {
    memory::check_fits(
        &loaded.scenario,
        backend == Backend::Gpu,
        &loaded.source,
        memory::machine_memory(),
    )
    .map_err(RunError::Setup)
}

/// Build the solver of a back end (after checking that the run fits in memory).
pub fn make_solver(loaded: &LoadedScenario, backend: Backend) -> Result<Box<dyn Solver>, RunError> {
    check_memory(loaded, backend)?;
    build_solver(loaded, backend)
}

/// [`make_solver`] once the memory check is done.
fn build_solver(loaded: &LoadedScenario, backend: Backend) -> Result<Box<dyn Solver>, RunError> {
    let (particles, model) = build(&loaded.scenario, &loaded.base_dir)
        .map_err(|e| RunError::Setup(format!("{}: {e}", loaded.source)))?;
    solver_from(model, particles, backend)
        .map_err(|e| RunError::Setup(format!("{}: {e}", loaded.source)))
}

/// The solver of a back end over a model and particles already built.
pub fn solver_from(
    model: Model,
    particles: Particles,
    backend: Backend,
) -> Result<Box<dyn Solver>, String> {
    Ok(match backend {
        Backend::Cpu => Box::new(CpuSolver::new(model, particles)),
        Backend::Gpu => {
            Box::new(GpuSolver::with_default_adapter(model, particles).map_err(|e| e.to_string())?)
        }
    })
}

/// Run a scenario, writing outputs under `out`, which the run owns (see [`RunDir`]).
pub fn run(loaded: &LoadedScenario, out: &Path, opts: RunOptions) -> Result<RunReport, RunError> {
    let s = &loaded.scenario;
    check_memory(loaded, opts.backend)?;
    let mut dir = RunDir::create(out, opts.force)?;
    let mut solver = match build_solver(loaded, opts.backend) {
        Ok(solver) => solver,
        Err(e) => {
            // Nothing was run: leave the directory as a new run may take it.
            dir.abandon();
            return Err(e);
        }
    };
    let scenario_path = dir.partial("scenario-used.toml");
    RunDir::write_atomic(&scenario_path, s.to_toml().as_bytes()).map_err(io_err(&scenario_path))?;
    let csv_path = dir.partial("steps.csv");
    let mut csv = StepCsv::create(&csv_path).map_err(io_err(&csv_path))?;
    let n = solver.particles().len();
    let store_path = dir.partial("frames.swarfsnap");
    let mut store = if s.output.store {
        Some(SnapshotWriter::create(&store_path, n).map_err(io_err(&store_path))?)
    } else {
        None
    };
    let pvd_path = dir.partial("particles.pvd");
    // (time, file name without the .partial suffix)
    let mut pvd_entries: Vec<(f64, String)> = Vec::new();
    let end = solver.model().end_time;
    let max_steps = solver.model().max_steps;
    let snap_every = end / s.output.snapshots.max(1) as f64;
    let mut next_snap = 0.0;
    let bar = if opts.progress {
        let b = indicatif::ProgressBar::new(1000);
        b.set_style(
            indicatif::ProgressStyle::with_template(
                "{spinner} [{elapsed_precise}] {bar:40} {percent:>3}% {msg}",
            )
            .unwrap(),
        );
        Some(b)
    } else {
        None
    };
    let started = Instant::now();
    let mut history = Vec::new();
    let snapshot = |solver: &mut dyn Solver,
                    dir: &mut RunDir,
                    pvd_entries: &mut Vec<(f64, String)>,
                    store: &mut Option<SnapshotWriter>|
     -> Result<(), RunError> {
        let k = pvd_entries.len();
        let t = solver.time();
        let step = solver.steps_done();
        if s.output.vtk {
            let name = format!("particles_{k:04}.vtu");
            let path = dir.partial(&name);
            write_vtu(&path, solver.particles(), t).map_err(|m| RunError::Io {
                path: path.display().to_string(),
                message: m,
            })?;
            pvd_entries.push((t, name));
            let listed: Vec<(f64, String)> = pvd_entries
                .iter()
                .map(|(t, f)| (*t, format!("{f}.partial")))
                .collect();
            write_pvd(&pvd_path, &listed).map_err(io_err(&pvd_path))?;
        } else {
            pvd_entries.push((t, String::new()));
        }
        if let Some(st) = store.as_mut() {
            st.frame(solver.particles(), t, step)
                .map_err(io_err(&store_path))?;
        }
        Ok(())
    };
    let mut failure = None;
    let mut outcome = Outcome::Complete;
    // The loop runs where the back end's steps start cheapest (the CPU's: on a worker of its
    // pool); an output error stops it and is returned once it is out.
    let mut written: Result<(), RunError> = Ok(());
    solver.stepping(&mut |solver: &mut dyn Solver| {
        while solver.time() < end * (1.0 - 1e-12) {
            if solver.steps_done() >= max_steps {
                outcome = Outcome::Stopped;
                break;
            }
            if interrupted() {
                outcome = Outcome::Interrupted;
                break;
            }
            if solver.time() >= next_snap {
                if let Err(e) = snapshot(solver, &mut dir, &mut pvd_entries, &mut store) {
                    written = Err(e);
                    return;
                }
                next_snap += snap_every;
            }
            match solver.step() {
                Ok(st) => {
                    if st.step % s.output.csv_every == 0 {
                        if let Err(e) = csv.row(&st).map_err(io_err(&csv_path)) {
                            written = Err(e);
                            return;
                        }
                    }
                    history.push(st);
                    if let Some(b) = &bar {
                        if st.step % 50 == 0 {
                            b.set_position((1000.0 * st.time / end) as u64);
                            b.set_message(format!(
                                "step {} t = {:.3e} s  Fc = {:.3e} N  Fn = {:.3e} N",
                                st.step, st.time, st.tool_force.x, st.tool_force.y
                            ));
                        }
                    }
                }
                Err(e) => {
                    failure = Some(e);
                    break;
                }
            }
        }
    });
    written?;
    snapshot(solver.as_mut(), &mut dir, &mut pvd_entries, &mut store)?;
    csv.flush().map_err(io_err(&csv_path))?;
    drop(csv);
    if let Some(st) = store.take() {
        st.finish().map_err(io_err(&store_path))?;
    }
    if let Some(b) = &bar {
        b.finish_and_clear();
    }
    let final_particles = solver.particles().clone();
    let summary = summarise(solver.model(), &history, &final_particles);
    if let Some(g) = crate::sim::analysis::groove(solver.model(), &final_particles) {
        let path = dir.partial("groove.csv");
        let csv_err = |e: csv::Error| RunError::Io {
            path: path.display().to_string(),
            message: e.to_string(),
        };
        let mut w = csv::Writer::from_path(&path).map_err(csv_err)?;
        let row = |w: &mut csv::Writer<std::fs::File>, r: [String; 2]| {
            w.write_record(&r).map_err(csv_err)
        };
        row(&mut w, ["lateral_m".into(), "residual_depth_m".into()])?;
        for (z, d) in g.lateral.iter().zip(&g.residual) {
            row(&mut w, [format!("{z:e}"), format!("{d:e}")])?;
        }
        w.flush().map_err(io_err(&path))?;
    }
    let (status, detail) = match (&failure, outcome) {
        (Some(e), _) => (RunStatus::Failed, e.to_string()),
        (None, Outcome::Complete) => (RunStatus::Complete, "reached the end time".to_string()),
        (None, Outcome::Stopped) => (
            RunStatus::Stopped,
            format!(
                "stopped at solver.max_steps = {max_steps}, t = {:e} s of the end time {end:e} s ({:.1} %)",
                solver.time(),
                100.0 * solver.time() / end
            ),
        ),
        (None, Outcome::Interrupted) => (
            RunStatus::Interrupted,
            format!(
                "interrupted by a signal after step {}, t = {:e} s of the end time {end:e} s",
                solver.steps_done(),
                solver.time()
            ),
        ),
    };
    let summary_path = dir.partial("summary.toml");
    let text = format!(
        "# state: {}: {detail}\nstate = \"{}\"\n{}",
        status.state(),
        status.state(),
        toml::to_string_pretty(&summary).unwrap_or_default()
    );
    RunDir::write_atomic(&summary_path, text.as_bytes()).map_err(io_err(&summary_path))?;
    if s.output.vtk {
        // The collection names the files as they will be called once the run is closed.
        let listed: Vec<(f64, String)> = pvd_entries
            .iter()
            .map(|(t, f)| (*t, RunDir::final_name(f, status)))
            .collect();
        write_pvd(&pvd_path, &listed).map_err(io_err(&pvd_path))?;
    }
    let backend = solver.backend_name();
    let files = dir
        .finish(status, &detail, solver.steps_done(), solver.time())
        .map_err(io_err(out))?;
    if let Some(error) = failure {
        let hint = if solver.steps_done() == 0 {
            "\nit failed at the first step, so the cause is the set-up rather than the time step: check the starting velocities, the tool's placement against the workpiece and the material constants (swarf check prints them)".to_string()
        } else {
            String::new()
        };
        return Err(RunError::Unstable {
            error,
            hint,
            dir: out.display().to_string(),
        });
    }
    Ok(RunReport {
        summary,
        steps: solver.steps_done(),
        ejected: solver.ejected(),
        particles: n,
        wall_seconds: started.elapsed().as_secs_f64(),
        history,
        files,
        backend,
        outcome,
        detail,
    })
}

/// Human-readable closing summary with units.
pub fn format_summary(r: &RunReport) -> String {
    let s = &r.summary;
    let opt = |v: Option<f64>, scale: f64, unit: &str| {
        v.map_or("not found".to_string(), |v| {
            format!("{:.3} {unit}", v * scale)
        })
    };
    let state = match r.outcome {
        Outcome::Complete => String::new(),
        Outcome::Stopped => format!(
            "STOPPED before the end: {}; the figures below cover only the part run (files marked -incomplete)\n",
            r.detail
        ),
        Outcome::Interrupted => format!(
            "INTERRUPTED: {}; the figures below cover only the part run (files marked -incomplete)\n",
            r.detail
        ),
    };
    format!(
        "{state}particles: {}\nsteps: {} in {:.1} s wall ({:.3e} particle-steps/s, {})\n\
         steady window: t >= {:.4e} s\n\
         mean cutting force: {:.4e} N (spread {:.0} %)\n\
         mean normal force: {:.4e} N\n\
         mean passive force: {:.4e} N\n\
         specific cutting force: {:.1} MPa\n\
         chip thickness ratio: {}\n\
         shear band spacing: {}\n\
         peak temperature: {:.1} K\n\
         peak von Mises stress: {:.1} MPa\n\
         peak pressure: {:.1} MPa\n\
         groove residual depth: {}\n\
         elastic recovery (engaged minus residual depth): {}\n\
         particles ejected from the domain (frozen at its edge as debris): {}",
        r.particles,
        r.steps,
        r.wall_seconds,
        r.particles as f64 * r.steps as f64 / r.wall_seconds.max(1e-9),
        r.backend,
        s.window_start,
        s.cutting_force,
        100.0 * s.cutting_force_spread,
        s.normal_force,
        s.passive_force,
        s.specific_cutting_force / 1e6,
        opt(s.chip_thickness_ratio, 1.0, ""),
        opt(s.shear_band_spacing, 1e6, "um"),
        s.peak_temperature,
        s.peak_von_mises / 1e6,
        s.peak_pressure / 1e6,
        opt(s.residual_depth, 1e6, "um"),
        opt(s.elastic_recovery, 1e6, "um"),
        r.ejected,
    )
}
