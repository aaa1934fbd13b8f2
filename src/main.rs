//! The swarf command line.

use clap::{Parser, Subcommand};
use std::path::PathBuf;
use std::process::ExitCode;
use swarf::scenario;

#[derive(Parser)]
#[command(
    name = "swarf",
    version,
    about = "SPH chip-formation workbench: ultra-precision cutting and single-grain scratching"
)]
struct Cli {
    #[command(subcommand)]
    command: Option<Command>,
}

// Parsed once per process: the size of the largest variant (the diagnosis's flags) costs nothing.
#[allow(clippy::large_enum_variant)]
#[derive(Subcommand)]
enum Command {
    /// Run a scenario headless (a file, or a built-in name: silk-orthogonal, silicon-scratch, grain-scratch, ...-as-printed).
    Run {
        #[arg(default_value = scenario::DEFAULT_SCENARIO)]
        scenario: String,
        /// Output directory (default: out/NAME).
        #[arg(long)]
        out: Option<PathBuf>,
        /// Override a scenario field, e.g. --set material.cs.p=7 (repeatable).
        #[arg(long = "set", value_name = "KEY=VALUE")]
        set: Vec<String>,
        /// No progress bar.
        #[arg(long)]
        quiet: bool,
        /// Run the step on the GPU back end (see docs/perf.md for what it covers).
        #[arg(long)]
        gpu: bool,
        /// Take an output directory that already holds files: clear what swarf wrote there
        /// first (other files are left alone).
        #[arg(long)]
        force: bool,
    },
    /// Run a scenario at every point of a design (grid, list, Latin hypercube), locally or on a
    /// Slurm cluster, into one directory per run; collect results.csv and plots. The same
    /// command resumes a sweep that was stopped (docs/batch.md).
    Sweep(swarf::batch::cli::SweepRequest),
    /// Check a scenario file and print it with every default filled in.
    Check {
        scenario: String,
        #[arg(long = "set", value_name = "KEY=VALUE")]
        set: Vec<String>,
    },
    /// Measure particle-steps per second (plane strain and 3-D, three sizes).
    Bench {
        /// Sizes to run: small, medium, large, or all.
        #[arg(long, default_value = "all")]
        sizes: String,
        /// Steps per case.
        #[arg(long, default_value_t = 100)]
        steps: u64,
        /// Worker threads (0: all cores).
        #[arg(long, default_value_t = 0)]
        threads: usize,
        /// Benchmark the GPU back end instead (about 10k, 100k and 1M particles).
        #[arg(long)]
        gpu: bool,
        /// Print each CPU case's wall time split by pass (neighbours, forces, update, ...).
        #[arg(long)]
        profile: bool,
        /// Scenario overrides for the CPU cases (e.g. solver.artificial_stress=0).
        #[arg(long = "set", value_name = "KEY=VALUE")]
        set: Vec<String>,
        /// Benchmark the workbench UI instead: frames per second and the longest frame of the
        /// whole window, headless, while a scenario plays (the solver's back end as the
        /// workbench picks it: the CPU on a software adapter; --gpu for the GPU solver).
        #[arg(long)]
        ui: bool,
        /// Frames for --ui.
        #[arg(long, default_value_t = 300)]
        frames: u32,
        /// Image size for --ui.
        #[arg(long, default_value = "1600x960")]
        size: String,
        /// The scenario (a built-in name or a file): with --ui the one to play (default: the
        /// built-in default); without, time the CPU step on it instead of the bench's own cases
        /// (--steps steps after a warm-up, --set applied; --profile for the split by pass).
        #[arg(long)]
        scenario: Option<String>,
        /// --ui: play to the end of the cut and time it from launch (instead of --frames).
        #[arg(long)]
        to_end: bool,
        /// --ui: the workbench's one-click preview (twice the particle spacing).
        #[arg(long)]
        preview: bool,
    },
    /// Render the workbench at a moment of the cut to a PNG, headless: no window or X server
    /// needed. Default: halfway through the cut.
    Screenshot {
        scenario: String,
        /// After exactly this many solver steps.
        #[arg(long, conflicts_with = "at")]
        steps: Option<u64>,
        /// At this fraction of the cut's time, 0 to 1 (default 0.5 when --steps is not given).
        #[arg(long)]
        at: Option<f64>,
        #[arg(long)]
        out: PathBuf,
        /// Image size, WIDTHxHEIGHT in pixels (default 1024x576, with --panel 1600x960).
        #[arg(long)]
        size: Option<String>,
        /// Field to colour by: von-mises, plastic-strain, plastic-strain-rate, temperature, pressure, damage, speed.
        #[arg(long, default_value = "von-mises")]
        field: String,
        #[arg(long = "set", value_name = "KEY=VALUE")]
        set: Vec<String>,
        /// Include the side panel and plots (the whole workbench window).
        #[arg(long)]
        panel: bool,
        /// After the steps, scrub the timeline back to the last frame kept at or before this
        /// time (s).
        #[arg(long, value_name = "SECONDS")]
        scrub: Option<f64>,
        /// Place a probe on this particle id (repeatable).
        #[arg(long = "probe", value_name = "ID")]
        probes: Vec<u32>,
        /// Import this tool mesh or grain measurement as from the panel (a measurement shows
        /// its preview).
        #[arg(long, value_name = "FILE")]
        import_tool: Option<PathBuf>,
        /// Load this recording set (manifest) into the diagnosis window.
        #[arg(long, value_name = "MANIFEST")]
        recording_set: Option<PathBuf>,
        /// Show this earlier diagnosis (its verdict.json) in the diagnosis window and on the
        /// force plot.
        #[arg(long, value_name = "VERDICT_JSON")]
        diagnosis: Option<PathBuf>,
        /// With --recording-set: show the compare window with this cut chosen and taken
        /// through the set's chain against the run at the moment shown.
        #[arg(long, value_name = "CUT_ID", requires = "recording_set")]
        compare_cut: Option<String>,
        /// With --recording-set: compare the whole set with the scenario from the compare
        /// window (its batch of runs in out/compare-SETNAME) and show the answer.
        #[arg(long, requires = "recording_set")]
        compare_all: bool,
        /// The solver's back end: auto (the CPU on a software adapter), cpu or gpu.
        #[arg(long, default_value = "auto")]
        backend: String,
        /// Show this plot in a window of its own (repeatable; with --panel): forces,
        /// probe-von-mises, probe-plastic-strain, histogram.
        #[arg(long = "plot-window", value_name = "PLOT")]
        plot_windows: Vec<String>,
    },
    /// Open the interactive workbench (the default when no subcommand is given).
    Workbench {
        #[arg(default_value = scenario::DEFAULT_SCENARIO)]
        scenario: String,
        #[arg(long = "set", value_name = "KEY=VALUE")]
        set: Vec<String>,
        /// Field to colour by at start.
        #[arg(long, default_value = "von-mises")]
        field: String,
        /// Save the window to this PNG after --frames frames, print the frame rate, and quit.
        #[arg(long)]
        capture: Option<PathBuf>,
        #[arg(long, default_value_t = 300)]
        frames: u32,
        /// Open paused (press Play to start the cut).
        #[arg(long)]
        paused: bool,
        /// The solver's back end: auto (the CPU on a software adapter such as Mesa's lavapipe,
        /// the GPU otherwise), cpu or gpu.
        #[arg(long, default_value = "auto")]
        backend: String,
    },
    /// Real grains: import a measured grain (Alicona .al3d, point cloud) as a tool mesh.
    Grain {
        #[command(subcommand)]
        action: GrainCommand,
    },
    /// Recording sets (experiments as data): check a manifest and print it with units.
    Recording {
        #[command(subcommand)]
        action: RecordingCommand,
    },
    /// Compare a simulated recording set with a measured one and locate the mismatch
    /// (standardised residuals, noise from the data, Benjamini-Hochberg; docs/recordings.md).
    Compare {
        /// The measured set's manifest.
        #[arg(long)]
        recording: PathBuf,
        /// A set of simulated values in the same format (cuts by id, or --along).
        #[arg(
            long,
            conflicts_with = "scenario",
            required_unless_present = "scenario"
        )]
        simulated: Option<PathBuf>,
        /// Or a scenario, run at every cut's conditions (a batch, through the set's chain).
        #[arg(long)]
        scenario: Option<String>,
        /// Write the report here (report.md, report.html with plots, compare.json); with
        /// --scenario also the batch of runs (DIR/runs, resumable); default out/compare-SETNAME.
        #[arg(long)]
        report: Option<PathBuf>,
        /// With --scenario: overrides for every run.
        #[arg(long = "set", value_name = "KEY=VALUE")]
        set: Vec<String>,
        /// With --scenario: where the runs go.
        #[command(flatten)]
        runs: swarf::batch::cli::BackendArgs,
        /// With --scenario: run over these values of a condition the set does not know
        /// (KEY=V1,V2,..., repeatable; an array in brackets is one value) and compare --along a
        /// measured observable.
        #[arg(long = "vary", value_name = "KEY=VALUES")]
        vary: Vec<String>,
        /// The --vary keys' values taken together (the n-th run takes the n-th value of each,
        /// e.g. a depth of cut with the block deep enough for it) instead of every combination.
        #[arg(long)]
        together: bool,
        /// Compare along a condition or a measured observable (e.g. residual_depth) by
        /// interpolating the simulated values; default: match cuts by id.
        #[arg(long)]
        along: Option<String>,
        /// False discovery rate over all the tests.
        #[arg(long, default_value_t = 0.05)]
        fdr: f64,
        /// Write the tests and the located mismatch as JSON here.
        #[arg(long)]
        json: Option<PathBuf>,
    },
    /// Diagnose a recording set: locate the mismatch, rank the candidate mechanisms from
    /// simulation batches, refit the winner and check it on held-out conditions
    /// (docs/diagnosis.md). Writes report.md, report.html and verdict.json. `swarf diagnose
    /// bench` runs the blinded benchmark instead.
    #[command(args_conflicts_with_subcommands = true)]
    Diagnose {
        #[command(subcommand)]
        action: Option<DiagnoseCommand>,
        /// The base scenario (built-in name or file).
        #[arg(long)]
        scenario: Option<String>,
        /// The measured set's manifest.
        #[arg(long)]
        recording: Option<PathBuf>,
        /// Overrides for every run (e.g. a coarser spacing).
        #[arg(long = "set", value_name = "KEY=VALUE")]
        set: Vec<String>,
        /// Most simulation runs to make, per replica.
        #[arg(long, default_value_t = 200)]
        budget: usize,
        /// Chaotic replicas averaged in every batch (the tool's start 10⁻⁶ of a spacing
        /// apart): the runs' own scatter falls as 1/√N, the cost rises N-fold.
        #[arg(long, default_value_t = 1, value_parser = clap::value_parser!(u64).range(1..=16))]
        replicates: u64,
        /// Report folder; default out/diagnose-SETNAME.
        #[arg(long)]
        report: Option<PathBuf>,
        /// Folder of the batches (shared between diagnoses, reused); default REPORT/runs.
        #[arg(long)]
        cache: Option<PathBuf>,
        /// Calibrated parameters a recalibration may move (scenario keys, repeatable);
        /// default: the flow law's yield stress.
        #[arg(long = "calibrated", value_name = "KEY")]
        calibrated: Vec<String>,
        #[command(flatten)]
        runs: swarf::batch::cli::BackendArgs,
        /// Conditions the set does not know: run over these values (KEY=V1,V2,...) and
        /// compare --along a measured observable (as swarf compare).
        #[arg(long = "vary", value_name = "KEY=VALUES")]
        vary: Vec<String>,
        /// The --vary keys' values taken together (the n-th run takes the n-th value of each)
        /// instead of every combination (as swarf compare).
        #[arg(long)]
        together: bool,
        #[arg(long)]
        along: Option<String>,
        /// Leave out the run at 0.8 of the spacing whose difference from the base counts as
        /// noise (only for data made with the diagnosis's own numerics, e.g. a synthetic set).
        #[arg(long)]
        no_resolution_check: bool,
    },
    /// Run a validation case and print measured against expected (see docs/validation.md).
    Validate {
        /// Case name, or "all" (every verification case): wave, plate, momentum, rings,
        /// compression, heating, expansion, friction, damage, fracture, taylor, heat, silk-cut, ploughing; the seed
        /// reproductions seed000 and seed001 run by name only.
        name: String,
        /// Resolution: fast (the test-suite size) or full.
        #[arg(long, default_value = "full")]
        size: String,
        /// Override a field of every case scenario (sensitivity studies; repeatable).
        #[arg(long = "set", value_name = "KEY=VALUE")]
        set: Vec<String>,
        /// Folder for the seed reports (tables and figures): OUT/seed000, OUT/seed001.
        /// Default: docs/validation/seed000-full (or -fast), docs/validation/seed001-full.
        #[arg(long)]
        out: Option<PathBuf>,
        /// Back end of the seed reproductions: cpu or gpu (the other cases run on the CPU).
        #[arg(long, default_value = "cpu")]
        backend: String,
        /// seed000: the four published cases only (no p, D and artificial-stress study).
        #[arg(long)]
        published_only: bool,
        /// fracture: the particle spacings to run (m, comma-separated; 0.1 to 2 um) instead
        /// of the size's own (fast 0.7, 0.5 um; full 0.5, 0.35, 0.25 um).
        #[arg(long, value_delimiter = ',', value_name = "M,M,...")]
        spacings: Vec<f64>,
    },
}

#[derive(Subcommand)]
enum RecordingCommand {
    /// Read a recording set's manifest and everything it names; print it with units, or say
    /// what is wrong (file, line, field) and exit non-zero.
    Check { manifest: PathBuf },
}

#[derive(Subcommand)]
enum GrainCommand {
    /// Mesh a measurement (.al3d height map, .xyz/.txt/.csv or .ply point cloud) into a closed
    /// tool: crop to the top part, fill holes, decimate, close; write STL and/or report.
    Import {
        file: PathBuf,
        /// Depth below the tip kept as the tool, with a unit: 3um, 500nm, 3e-6 (m).
        #[arg(long, default_value = "3um")]
        crop_depth: String,
        /// Most triangles of the closed mesh.
        #[arg(long, default_value_t = 20_000)]
        triangles: usize,
        /// Write the mesh as binary STL (metres).
        #[arg(long)]
        out: Option<PathBuf>,
        /// Print the descriptors of seed 001 (protrusion, width, r at 0.2/0.5/1/1.5 um, flank
        /// and cutting-edge radii).
        #[arg(long)]
        report: bool,
        /// 3x3 smoothing passes over the height map.
        #[arg(long, default_value_t = 0)]
        smooth: usize,
        /// Leave holes open instead of filling them.
        #[arg(long)]
        keep_holes: bool,
        /// The measurement axis the tool moves along: x, -x, y, -y.
        #[arg(long, default_value = "y")]
        cut_direction: String,
        /// Point clouds: metres per file unit (1e-6 for micrometres).
        #[arg(long, default_value_t = 1.0)]
        unit: f64,
        /// Mount the grain inclined about the across-cut axis (deg, -30 to 30): positive
        /// raises its trailing part. The descriptors are those of the mounted grain.
        #[arg(long, default_value_t = 0.0, allow_negative_numbers = true)]
        tilt_deg: f64,
    },
}

/// A length with an optional unit suffix (m, mm, um, µm, nm).
fn parse_length(s: &str, what: &str) -> Result<f64, String> {
    let units = [
        ("nm", 1e-9),
        ("um", 1e-6),
        ("µm", 1e-6),
        ("mm", 1e-3),
        ("m", 1.0),
    ];
    swarf::units::number_with_unit(s, &units)
        .ok_or_else(|| format!("{what} `{s}`: expected a length such as 3um, 500nm or 3e-6"))
}

fn grain(cmd: GrainCommand) -> Result<(), String> {
    let GrainCommand::Import {
        file,
        crop_depth,
        triangles,
        out,
        report,
        smooth,
        keep_holes,
        cut_direction,
        unit,
        tilt_deg,
    } = cmd;
    use swarf::tool::grain;
    let options = grain::ImportOptions {
        crop_depth: parse_length(&crop_depth, "--crop-depth")?,
        triangles,
        smooth,
        fill_holes: !keep_holes,
        cut_direction: grain::CutDirection::parse(&cut_direction)
            .map_err(|e| format!("--cut-direction: {e}"))?,
        tilt: tilt_deg.to_radians(),
        unit,
    };
    let g = grain::import(&file, &options)?;
    let mesh = swarf::tool::TriMesh::new(g.vertices.clone(), g.triangles.clone(), 1e-7)
        .map_err(|e| format!("{}: the closed mesh is not valid: {e}", file.display()))?;
    for n in &g.notes {
        println!("{n}");
    }
    let (lo, hi) = mesh.bounds();
    println!(
        "closed mesh: {} vertices, {} triangles, {:.3} x {:.3} x {:.3} um (along x, height y, across z), volume {:.4e} m^3",
        g.vertices.len(),
        g.triangles.len(),
        (hi.x - lo.x) * 1e6,
        (hi.y - lo.y) * 1e6,
        (hi.z - lo.z) * 1e6,
        mesh.volume()
    );
    if report {
        print!("{}", g.report());
    }
    if let Some(out) = out {
        swarf::tool::write_stl(&out, &g.vertices, &g.triangles)?;
        println!("wrote {}", out.display());
    }
    Ok(())
}

fn main() -> ExitCode {
    // Output piped into a program that stops reading (`swarf check s.toml | head`) ends swarf
    // quietly, as it does any Unix tool, instead of a panic on the broken pipe.
    #[cfg(unix)]
    // SAFETY: restoring the default disposition of SIGPIPE before any thread starts.
    unsafe {
        libc::signal(libc::SIGPIPE, libc::SIG_DFL);
    }
    let cli = Cli::parse();
    match cli.command {
        None => finish(workbench(
            scenario::DEFAULT_SCENARIO,
            &[],
            "von-mises",
            None,
            (false, "auto"),
        )),
        Some(Command::Workbench {
            scenario: spec,
            set,
            field,
            capture,
            frames,
            paused,
            backend,
        }) => finish(workbench(
            &spec,
            &set,
            &field,
            capture.map(|c| (c, frames)),
            (paused, &backend),
        )),
        Some(Command::Run {
            scenario: spec,
            out,
            set,
            quiet,
            gpu,
            force,
        }) => {
            let loaded = match scenario::load(&spec, &set) {
                Ok(l) => l,
                Err(e) => {
                    eprintln!("error: {e}");
                    return ExitCode::from(2);
                }
            };
            // An output directory named by the user is theirs to keep or --force; the default
            // one moves on to a fresh sibling (out/NAME-2, ...) when a run is already there.
            let out = match out.or_else(|| loaded.scenario.output.dir.as_ref().map(PathBuf::from)) {
                Some(o) => o,
                None => default_out(&loaded.scenario.name, force),
            };
            eprintln!(
                "swarf: running {} ({}) into {}",
                loaded.scenario.name,
                loaded.describe_source(),
                out.display()
            );
            let backend = if gpu {
                swarf::run::Backend::Gpu
            } else {
                swarf::run::Backend::Cpu
            };
            if let Err(e) = swarf::run::install_interrupt_handler() {
                eprintln!("warning: {e}");
            }
            let opts = swarf::run::RunOptions {
                progress: !quiet,
                backend,
                force,
            };
            match swarf::run::run(&loaded, &out, opts) {
                Ok(report) => {
                    println!("{}", swarf::run::format_summary(&report));
                    println!("outputs: {}", out.display());
                    match report.outcome {
                        swarf::run::Outcome::Complete => ExitCode::SUCCESS,
                        swarf::run::Outcome::Stopped => {
                            eprintln!(
                                "swarf: {} (status.toml: state = \"stopped\")",
                                report.detail
                            );
                            ExitCode::from(4)
                        }
                        swarf::run::Outcome::Interrupted => {
                            eprintln!(
                                "swarf: {} (status.toml: state = \"interrupted\")",
                                report.detail
                            );
                            ExitCode::from(130)
                        }
                    }
                }
                Err(e) => {
                    eprintln!("error: {e}");
                    ExitCode::from(match e {
                        swarf::run::RunError::Unstable { .. } => 3,
                        _ => 2,
                    })
                }
            }
        }
        Some(Command::Check {
            scenario: spec,
            set,
        }) => match scenario::load(&spec, &set) {
            Ok(l) => match swarf::run::check_memory(&l, swarf::run::Backend::Cpu) {
                Ok(e) => {
                    println!("# {}", l.describe_source());
                    println!(
                        "# {:.0} particles, about {:.3} GB on the CPU back end",
                        e.particles,
                        e.bytes / 1e9
                    );
                    println!("{}", l.scenario.to_toml());
                    ExitCode::SUCCESS
                }
                Err(e) => {
                    eprintln!("error: {e}");
                    ExitCode::from(2)
                }
            },
            Err(e) => {
                eprintln!("error: {e}");
                ExitCode::from(2)
            }
        },
        Some(Command::Sweep(req)) => {
            if let Err(e) = swarf::run::install_interrupt_handler() {
                eprintln!("warning: {e}");
            }
            match swarf::batch::cli::sweep(req) {
                Ok(code) => ExitCode::from(code),
                Err(e) => {
                    eprintln!("error: {e}");
                    ExitCode::from(2)
                }
            }
        }
        Some(Command::Bench {
            sizes,
            steps,
            threads,
            gpu,
            profile,
            set,
            ui,
            frames,
            size,
            scenario: bench_scenario,
            to_end,
            preview,
        }) => match if ui {
            bench_ui(
                bench_scenario.as_deref().unwrap_or(scenario::DEFAULT_SCENARIO),
                &set,
                (frames, to_end, preview, gpu),
                &size,
            )
        } else if gpu {
            swarf::bench::run_gpu(&sizes, steps)
        } else if let Some(spec) = bench_scenario.as_deref() {
            swarf::bench::run_scenario(spec, steps, threads, profile, &set)
        } else {
            swarf::bench::run(&sizes, steps, threads, profile, &set)
        } {
            Ok(()) => ExitCode::SUCCESS,
            Err(e) => {
                eprintln!("error: {e}");
                ExitCode::from(2)
            }
        },
        Some(Command::Screenshot {
            scenario: spec,
            steps,
            at,
            out,
            size,
            field,
            set,
            panel,
            scrub,
            probes,
            import_tool,
            recording_set,
            diagnosis,
            compare_cut,
            compare_all,
            backend,
            plot_windows,
        }) => match screenshot(
            &spec,
            (steps, at),
            &out,
            size.as_deref(),
            &field,
            &set,
            (panel, scrub, probes, import_tool),
            (recording_set, diagnosis, (compare_cut, compare_all), &backend, &plot_windows),
        ) {
            Ok(()) => {
                println!("wrote {}", out.display());
                ExitCode::SUCCESS
            }
            Err(e) => {
                eprintln!("error: {e}");
                ExitCode::from(2)
            }
        },
        Some(Command::Grain { action }) => finish(grain(action)),
        Some(Command::Compare {
            recording,
            simulated,
            scenario,
            report,
            set,
            runs,
            vary,
            together,
            along,
            fdr,
            json,
        }) => finish(compare(
            &recording,
            simulated.as_deref(),
            scenario.map(|s| (s, set, runs, (vary, together))),
            report,
            along.as_deref(),
            fdr,
            json.as_deref(),
        )),
        Some(Command::Diagnose {
            action:
                Some(DiagnoseCommand::Bench {
                    cases,
                    out,
                    cache,
                    budget,
                    replicates,
                    realisations,
                    no_real_data,
                    table1,
                    runs,
                }),
            ..
        }) => finish(diagnose_bench(
            cases,
            out,
            cache,
            (budget, replicates as usize, realisations as usize),
            (!no_real_data, table1),
            &runs,
        )),
        Some(Command::Diagnose {
            action: None,
            scenario,
            recording,
            set,
            budget,
            replicates,
            report,
            cache,
            calibrated,
            runs,
            vary,
            together,
            along,
            no_resolution_check,
        }) => finish(match (scenario, recording) {
            (Some(scenario), Some(recording)) => diagnose(
            scenario,
            &recording,
            set,
            (budget, replicates as usize),
            report,
            cache,
            calibrated,
            &runs,
            (vary, together, along),
            !no_resolution_check,
            ),
            _ => Err("swarf diagnose needs --scenario S and --recording MANIFEST (or the subcommand bench)".into()),
        }),
        Some(Command::Recording {
            action: RecordingCommand::Check { manifest },
        }) => finish(
            swarf::recording::set::RecordingSet::read(&manifest).map(|s| {
                print!("{}", s.describe());
            }),
        ),
        Some(Command::Validate {
            name,
            size,
            set,
            out,
            backend,
            published_only,
            spacings,
        }) => {
            swarf::validation::set_extra_overrides(set);
            if !spacings.is_empty() {
                if name != "fracture" {
                    eprintln!("error: --spacings applies to the fracture case only (not {name})");
                    return ExitCode::from(2);
                }
                if let Err(e) = swarf::validation::set_fracture_spacings(spacings) {
                    eprintln!("error: {e}");
                    return ExitCode::from(2);
                }
            }
            match backend.as_str() {
                "cpu" => swarf::validation::set_backend(swarf::run::Backend::Cpu),
                "gpu" => swarf::validation::set_backend(swarf::run::Backend::Gpu),
                other => {
                    eprintln!("error: --backend {other}: allowed values are cpu, gpu");
                    return ExitCode::from(2);
                }
            }
            match swarf::validation::run_named(&name, &size, out.as_deref(), !published_only) {
                Ok(all_pass) => {
                    if all_pass {
                        ExitCode::SUCCESS
                    } else {
                        ExitCode::from(1)
                    }
                }
                Err(e) => {
                    eprintln!("error: {e}");
                    ExitCode::from(2)
                }
            }
        }
    }
}

/// `out/NAME`, or with `--force` always that; else the first of `out/NAME-2`, `-3`, ... that
/// does not hold files yet.
fn default_out(name: &str, force: bool) -> PathBuf {
    let base = PathBuf::from("out").join(name);
    let free =
        |p: &std::path::Path| swarf::io::RunDir::files_in(p).is_ok_and(|files| files.is_empty());
    if force || free(&base) {
        return base;
    }
    (2..10_000)
        .map(|k| PathBuf::from("out").join(format!("{name}-{k}")))
        .find(|p| free(p))
        .unwrap_or(base)
}

/// Parse WIDTHxHEIGHT.
#[cfg_attr(not(feature = "workbench"), allow(dead_code))]
fn parse_size(size: &str) -> Result<(u32, u32), String> {
    size.split_once('x')
        .and_then(|(a, b)| Some((a.parse::<u32>().ok()?, b.parse::<u32>().ok()?)))
        .filter(|(a, b)| (16..=8192).contains(a) && (16..=8192).contains(b))
        .ok_or_else(|| {
            format!("--size {size}: expected WIDTHxHEIGHT with 16..8192 pixels each, e.g. 1024x576")
        })
}

/// `screenshot`'s windows: the recording set, the diagnosis, the compare window's cut and
/// whole-set compare, the back end and the plots in windows of their own.
type ShotWindows<'a> = (
    Option<PathBuf>,
    Option<PathBuf>,
    (Option<String>, bool),
    &'a str,
    &'a [String],
);

/// `swarf screenshot`: the workbench headless at a moment of the cut, then a PNG.
#[cfg(feature = "workbench")]
#[allow(clippy::too_many_arguments)]
fn screenshot(
    spec: &str,
    (steps, at): (Option<u64>, Option<f64>),
    out: &std::path::Path,
    size: Option<&str>,
    field: &str,
    set: &[String],
    (panel, scrub, probes, import_tool): (bool, Option<f64>, Vec<u32>, Option<PathBuf>),
    (recording_set, diagnosis, (compare_cut, compare_all), backend, plot_windows): ShotWindows,
) -> Result<(), String> {
    use swarf::app::Action;
    let field =
        swarf::workbench::fields::Field::parse(field).map_err(|e| format!("--field: {e}"))?;
    let engine = swarf::workbench::worker::EngineChoice::parse(backend)?;
    use swarf::app::screenshot::Moment;
    let moment = match (steps, at) {
        (Some(n), _) => Moment::Steps(n),
        (None, Some(f)) if (0.0..1.0).contains(&f) => Moment::Fraction(f),
        (None, Some(f)) => {
            return Err(format!(
                "--at {f}: allowed 0 to 1 (a fraction of the cut's time), 1 excluded"
            ))
        }
        (None, None) => Moment::Fraction(0.5),
    };
    let size = size.unwrap_or(if panel { "1600x960" } else { "1024x576" });
    let (w, h) = parse_size(size)?;
    let loaded = scenario::load(spec, set).map_err(|e| e.to_string())?;
    let mut options = swarf::app::options(loaded);
    options.field = field;
    options.panel = panel;
    options.engine = engine;
    let mut actions: Vec<Action> = probes.into_iter().map(Action::PlaceProbe).collect();
    if let Some(t) = scrub {
        if !(t.is_finite() && t >= 0.0) {
            return Err(format!("--scrub {t}: expected a time >= 0 s"));
        }
        actions.push(Action::ScrubTime(t));
    }
    if let Some(p) = import_tool {
        actions.push(Action::ImportTool(p));
    }
    for name in plot_windows {
        let kind =
            swarf::app::plots::PlotKind::parse(name).map_err(|e| format!("--plot-window: {e}"))?;
        actions.push(Action::PlotWindow(kind, true));
    }
    // Read here first, so that a bad file is an error of the command, not a notice in the
    // picture.
    if let Some(p) = recording_set {
        let set = swarf::recording::set::RecordingSet::read(&p)?;
        // The compare window open first: the set then opens there, not in the diagnosis.
        if compare_cut.is_some() || compare_all {
            actions.push(Action::ShowCompare);
        }
        actions.push(Action::OpenRecordingSet(p.clone()));
        if let Some(id) = compare_cut {
            let k = set.cuts.iter().position(|c| c.id == id).ok_or_else(|| {
                format!(
                    "--compare-cut {id}: {} has no such cut (its cuts: {})",
                    p.display(),
                    set.cuts
                        .iter()
                        .map(|c| c.id.as_str())
                        .collect::<Vec<_>>()
                        .join(", ")
                )
            })?;
            actions.extend([Action::ChooseCut(k), Action::ThroughChain]);
        }
        if compare_all {
            actions.push(Action::Compare);
        }
    }
    if let Some(p) = diagnosis {
        swarf::diagnose::diagnosis::Diagnosis::read(&p)?;
        actions.push(Action::OpenDiagnosis(p));
    }
    let (t, step) = swarf::app::screenshot::render_png(options, moment, w, h, out, actions)?;
    println!("shown: t = {t:e} s, step {step}");
    Ok(())
}

#[cfg(feature = "workbench")]
fn workbench(
    spec: &str,
    set: &[String],
    field: &str,
    capture: Option<(PathBuf, u32)>,
    (paused, backend): (bool, &str),
) -> Result<(), String> {
    let field =
        swarf::workbench::fields::Field::parse(field).map_err(|e| format!("--field: {e}"))?;
    let engine = swarf::workbench::worker::EngineChoice::parse(backend)?;
    let loaded = scenario::load(spec, set).map_err(|e| e.to_string())?;
    let mut options = swarf::app::options(loaded);
    options.field = field;
    options.capture = capture;
    options.autoplay = !paused;
    options.engine = engine;
    swarf::app::open(options)
}

#[cfg(feature = "workbench")]
fn bench_ui(
    spec: &str,
    set: &[String],
    (frames, to_end, preview, gpu): (u32, bool, bool, bool),
    size: &str,
) -> Result<(), String> {
    use swarf::units::{duration, sig3};
    let (w, h) = parse_size(size)?;
    let loaded = scenario::load(spec, set).map_err(|e| e.to_string())?;
    let mut options = swarf::app::options(loaded);
    if gpu {
        options.engine = swarf::workbench::worker::EngineChoice::Gpu;
    }
    let mode = if to_end {
        swarf::app::screenshot::UiBenchMode::ToEnd
    } else {
        swarf::app::screenshot::UiBenchMode::Frames(frames)
    };
    let r = swarf::app::screenshot::bench_ui(options, mode, preview, w, h)?;
    println!(
        "workbench UI, headless {w}x{h}, scenario {spec}{}, back end {}: {} frames in {:.2} s = {:.1} frames/s, \
         longest frame {} ms (99th percentile {} ms); simulation {} steps = {:.0} steps/s, {} µs simulated per wall second",
        if preview { " (preview)" } else { "" },
        r.backend,
        r.frames,
        r.wall_s,
        r.frames as f64 / r.wall_s,
        sig3(r.longest_frame_s * 1e3),
        sig3(r.p99_frame_s * 1e3),
        r.steps,
        r.steps as f64 / r.wall_s,
        sig3(r.simulated_s / r.wall_s * 1e6)
    );
    if !r.slow_frames.is_empty() {
        let list: Vec<String> = r
            .slow_frames
            .iter()
            .map(|(i, t)| format!("frame {i}: {} ms", sig3(t * 1e3)))
            .collect();
        println!(
            "frames over {} ms: {}",
            sig3(swarf::app::screenshot::SLOW_FRAME_S * 1e3),
            list.join(", ")
        );
    }
    println!(
        "from launch: solver ready after {}, {}",
        duration(r.ready_s),
        if r.finished {
            format!("the cut complete after {}", duration(r.launch_to_end_s))
        } else {
            "the cut not finished in the frames measured".into()
        }
    );
    Ok(())
}

#[cfg(not(feature = "workbench"))]
const NO_WORKBENCH: &str = "this swarf was built without the workbench; build it with: cargo build --release --features workbench";

#[cfg(not(feature = "workbench"))]
#[allow(clippy::too_many_arguments)]
fn screenshot(
    _: &str,
    _: (Option<u64>, Option<f64>),
    _: &std::path::Path,
    _: Option<&str>,
    _: &str,
    _: &[String],
    _: (bool, Option<f64>, Vec<u32>, Option<PathBuf>),
    _: ShotWindows,
) -> Result<(), String> {
    Err(NO_WORKBENCH.into())
}

#[cfg(not(feature = "workbench"))]
fn workbench(
    _: &str,
    _: &[String],
    _: &str,
    _: Option<(PathBuf, u32)>,
    _: (bool, &str),
) -> Result<(), String> {
    Err(NO_WORKBENCH.into())
}

#[cfg(not(feature = "workbench"))]
fn bench_ui(_: &str, _: &[String], _: (u32, bool, bool, bool), _: &str) -> Result<(), String> {
    Err(NO_WORKBENCH.into())
}

/// `compare --scenario`: the scenario, overrides, back end and jobs, and the design of unknown
/// conditions (`--vary` texts, `--together`).
type ScenarioCompare = (
    String,
    Vec<String>,
    swarf::batch::cli::BackendArgs,
    (Vec<String>, bool),
);

fn compare(
    recording: &std::path::Path,
    simulated: Option<&std::path::Path>,
    scenario: Option<ScenarioCompare>,
    report: Option<PathBuf>,
    along: Option<&str>,
    fdr: f64,
    json: Option<&std::path::Path>,
) -> Result<(), String> {
    use swarf::diagnose::comparison::{self, Against, ScenarioRuns};
    use swarf::recording::set::{with_unit, RecordingSet};
    let m = RecordingSet::read(recording)?;
    let mut report_dir = report.clone();
    let against = match (simulated, scenario) {
        (Some(simulated), _) => Against::Simulated(simulated.to_path_buf()),
        (None, Some((spec, set, runs, (vary, together)))) => {
            let vary = swarf::batch::VaryDesign::parse(&vary, together)?;
            let dir = report.unwrap_or_else(|| {
                PathBuf::from("out").join(format!("compare-{}", m.manifest.name))
            });
            if let Err(e) = swarf::run::install_interrupt_handler() {
                eprintln!("warning: {e}");
            }
            let r = ScenarioRuns {
                scenario: spec,
                sets: set,
                vary,
                backend: runs.backend().map_err(|e| e.to_string())?,
                exe: std::env::current_exe().map_err(|e| e.to_string())?,
                runs_dir: dir.join("runs"),
                quiet: false,
            };
            report_dir = Some(dir);
            Against::Scenario(Box::new(r))
        }
        (None, None) => return Err("give --simulated SET or --scenario S".into()),
    };
    let c = comparison::run(&m, &against, along, fdr)?;
    for n in &c.notes {
        println!("note: {n}");
    }
    println!(
        "{} pairs ({} cuts outside the simulated range left out)",
        c.pairs.len(),
        c.outside
    );
    println!("| observable | noise | from | cuts | mean residual | mean relative | flagged cuts |");
    println!("|---|---|---|---|---|---|---|");
    for o in &c.located.observables {
        println!(
            "| {} | {} | {:?} | {} | {:+.2} sigma | {:+.1} % | {} |",
            o.observable,
            with_unit(&o.observable, o.noise),
            o.noise_source,
            o.cuts,
            o.mean_z,
            100.0 * o.mean_relative,
            o.flagged.join(" ")
        );
    }
    println!("{}", c.located.sentence);
    for (k, s) in c.series.iter().enumerate() {
        println!(
            "time series: {}",
            swarf::diagnose::series::describe(s, c.flags_of(k))
        );
    }
    if let Some(dir) = &report_dir {
        c.write_report(dir, &m.manifest.name)?;
        println!("report: {}", dir.join("report.html").display());
    }
    if let Some(j) = json {
        let text = serde_json::to_string_pretty(&c.located).map_err(|e| e.to_string())?;
        swarf::io::RunDir::write_atomic(j, text.as_bytes())
            .map_err(|e| format!("{}: cannot write: {e}", j.display()))?;
    }
    Ok(())
}

#[derive(Subcommand)]
enum DiagnoseCommand {
    /// The blinded benchmark: synthetic sets with nothing, one, two or an unlisted mechanism
    /// planted (truth at another resolution, a chain other than the stated one, confounders),
    /// each diagnosed without its answer key, then scored (OUT/bench.md, OUT/bench.json).
    Bench {
        /// How many of the cases to run, in their order (the first four hold a null, two
        /// planted mechanisms and the out-of-catalogue case); default all.
        #[arg(long)]
        cases: Option<usize>,
        #[arg(long, default_value = "out/diagnose-bench")]
        out: PathBuf,
        /// Folder of the diagnoses' batches (shared by the cases); default OUT/cache.
        #[arg(long)]
        cache: Option<PathBuf>,
        /// Most simulation runs per case's diagnosis, per replica, for six conditions (a case
        /// with more conditions gets as many per condition).
        #[arg(long, default_value_t = 200)]
        budget: usize,
        /// Chaotic replicas averaged in every batch of every diagnosis.
        #[arg(long, default_value_t = 1, value_parser = clap::value_parser!(u64).range(1..=16))]
        replicates: u64,
        /// Realisations of every case: each further one the same cases from another sample of
        /// each truth (the tool's start moved) and another draw of the chain's noise, in
        /// OUT/realisation-R; OUT/stability.md then says how often each verdict held, and the
        /// scores pooled over all with 95 % intervals (20 realisations of a case at its smallest
        /// detectable change check the stated 80 % power to about ±20 %).
        #[arg(long, default_value_t = 1, value_parser = clap::value_parser!(u64).range(1..=20))]
        realisations: u64,
        /// Leave out the shipped real sets (seed 000's silk cuts diagnosed, seed 001's Table 1
        /// compared), which a full run (no --cases) reports beside the benchmark.
        #[arg(long)]
        no_real_data: bool,
        /// With the real sets, diagnose seed 001's Table 1 in 3-D too (the grain scratches at
        /// 1.5 µm spacing, four depths: 2-3 hours on two cores; its batches cached in CACHE).
        #[arg(long, conflicts_with_all = ["no_real_data", "cases"])]
        table1: bool,
        /// Where the runs go (the truth runs and every diagnosis's batches).
        #[command(flatten)]
        runs: swarf::batch::cli::BackendArgs,
    },
}

fn diagnose_bench(
    cases: Option<usize>,
    out: PathBuf,
    cache: Option<PathBuf>,
    (budget, replicates, realisations): (usize, usize, usize),
    (real_data, table1): (bool, bool),
    runs: &swarf::batch::cli::BackendArgs,
) -> Result<(), String> {
    use swarf::diagnose::bench;
    let backend = runs.backend().map_err(|e| e.to_string())?;
    if let Err(e) = swarf::run::install_interrupt_handler() {
        eprintln!("warning: {e}");
    }
    let o = bench::BenchOptions {
        cases: cases.unwrap_or(bench::cases().len()),
        runs: swarf::diagnose::diagnosis::Runs {
            cache: cache.unwrap_or_else(|| out.join("cache")),
            budget: budget * replicates,
            replicates,
            backend,
            exe: std::env::current_exe().map_err(|e| e.to_string())?,
            quiet: false,
        },
        out: out.clone(),
        // A partial run (--cases) is a quick look: the real sets go with the whole benchmark.
        real_data: real_data && cases.is_none(),
        realisations,
        table1_diagnosis: table1,
    };
    let scored = bench::run(&o)?;
    let s = bench::summary(&scored);
    if realisations > 1 {
        println!(
            "{realisations} realisations; how often each verdict held: {}",
            out.join("stability.md").display()
        );
    }
    println!(
        "{} diagnoses, {:.0} s: detected {}/{} planted, false alarms {}/{} nulls, top-1 {}, right {}/{}; table: {}",
        s.cases,
        s.seconds,
        s.detected,
        s.planted,
        s.false_alarms,
        s.nulls,
        s.top1,
        s.right,
        s.cases,
        out.join("bench.md").display()
    );
    Ok(())
}

#[allow(clippy::too_many_arguments)]
fn diagnose(
    scenario: String,
    recording: &std::path::Path,
    sets: Vec<String>,
    (budget, replicates): (usize, usize),
    report: Option<PathBuf>,
    cache: Option<PathBuf>,
    calibrated: Vec<String>,
    runs: &swarf::batch::cli::BackendArgs,
    (vary, together, along): (Vec<String>, bool, Option<String>),
    resolution_check: bool,
) -> Result<(), String> {
    use swarf::diagnose::diagnosis;
    let m = swarf::recording::set::RecordingSet::read(recording)?;
    let vary = swarf::batch::VaryDesign::parse(&vary, together)?;
    if !vary.is_empty() && along.is_none() {
        return Err("with --vary give --along AXIS (e.g. residual_depth)".into());
    }
    let out = report
        .unwrap_or_else(|| PathBuf::from("out").join(format!("diagnose-{}", m.manifest.name)));
    let backend = runs.backend().map_err(|e| e.to_string())?;
    if let Err(e) = swarf::run::install_interrupt_handler() {
        eprintln!("warning: {e}");
    }
    let o = diagnosis::Options {
        scenario,
        sets,
        vary,
        along: along.clone(),
        calibrated,
        resolution_check,
        runs: diagnosis::Runs {
            cache: cache.unwrap_or_else(|| out.join("runs")),
            budget: budget * replicates,
            replicates,
            backend,
            exe: std::env::current_exe().map_err(|e| e.to_string())?,
            quiet: false,
        },
        out: out.clone(),
        progress: None,
    };
    let d = diagnosis::diagnose(&m, &o)?;
    for n in &d.notes {
        println!("note: {n}");
    }
    println!("located: {}", d.located);
    println!("| rank | candidate | score | p (Bonferroni) | share of misfit |");
    println!("|---|---|---|---|---|");
    for (i, s) in d.ranked.iter().enumerate() {
        println!(
            "| {} | {} | {:.2} | {:.2e} | {:.0} % |",
            i + 1,
            s.candidate.id,
            s.score,
            s.p_adjusted,
            100.0 * s.explained
        );
    }
    println!("verdict: {}", d.sentence);
    let show = |e: Option<swarf::diagnose::diagnosis::Errors>| {
        e.map_or("-".to_string(), |e| {
            format!(
                "{:.2} sigma RMS, {:.1} % mean |rel.|",
                e.rms_sigma,
                100.0 * e.mean_abs_relative
            )
        })
    };
    println!(
        "training error: base {} -> refitted {}",
        show(Some(d.training_before)),
        show(d.training_after)
    );
    println!(
        "held-out error: base {} -> recalibrated alone {} -> refitted {}",
        show(d.held_out_before),
        show(d.held_out_recalibrated),
        show(d.held_out_after)
    );
    swarf::diagnose::verdict_report::write_along(&out, &d, along.as_deref())?;
    println!(
        "{} runs, {:.0} s; report: {}",
        d.runs_made,
        d.seconds,
        out.join("report.html").display()
    );
    Ok(())
}

fn finish(r: Result<(), String>) -> ExitCode {
    match r {
        Ok(()) => ExitCode::SUCCESS,
        Err(e) => {
            eprintln!("error: {e}");
            ExitCode::from(2)
        }
    }
}
