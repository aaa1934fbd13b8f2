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

#[derive(Subcommand)]
enum Command {
    /// Run a scenario headless (a file, or a built-in name: silk-orthogonal, silicon-scratch).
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
    },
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
    },
    /// Render a scenario after N steps to a PNG, headless (needs `--features workbench`).
    Screenshot {
        scenario: String,
        #[arg(long, default_value_t = 0)]
        steps: u64,
        #[arg(long)]
        out: PathBuf,
        /// Image size, WIDTHxHEIGHT in pixels.
        #[arg(long, default_value = "1024x576")]
        size: String,
        /// Field to colour by: von-mises, plastic-strain, plastic-strain-rate, temperature, pressure, damage, speed.
        #[arg(long, default_value = "von-mises")]
        field: String,
        #[arg(long = "set", value_name = "KEY=VALUE")]
        set: Vec<String>,
    },
    /// Run a validation case and print measured against expected (see docs/validation.md).
    Validate {
        /// Case name, or "all": plate, momentum, rings, compression, taylor, heat, silk-cut.
        name: String,
        /// Resolution: fast (the test-suite size) or full.
        #[arg(long, default_value = "full")]
        size: String,
        /// Override a field of every case scenario (sensitivity studies; repeatable).
        #[arg(long = "set", value_name = "KEY=VALUE")]
        set: Vec<String>,
    },
}

fn main() -> ExitCode {
    let cli = Cli::parse();
    match cli.command {
        None => {
            eprintln!(
                "The interactive workbench is not built yet (see issue 4).\n\
                 Run the default scenario headless with: swarf run {}",
                scenario::DEFAULT_SCENARIO
            );
            ExitCode::from(2)
        }
        Some(Command::Run {
            scenario: spec,
            out,
            set,
            quiet,
            gpu,
        }) => {
            let loaded = match scenario::load(&spec, &set) {
                Ok(l) => l,
                Err(e) => {
                    eprintln!("error: {e}");
                    return ExitCode::from(2);
                }
            };
            let out = out
                .or_else(|| loaded.scenario.output.dir.as_ref().map(PathBuf::from))
                .unwrap_or_else(|| PathBuf::from("out").join(&loaded.scenario.name));
            eprintln!(
                "swarf: running {} ({}) into {}",
                loaded.scenario.name,
                loaded.source,
                out.display()
            );
            let backend = if gpu {
                swarf::run::Backend::Gpu
            } else {
                swarf::run::Backend::Cpu
            };
            match swarf::run::run(&loaded, &out, !quiet, backend) {
                Ok(report) => {
                    println!("{}", swarf::run::format_summary(&report));
                    println!("outputs: {}", out.display());
                    ExitCode::SUCCESS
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
            Ok(l) => {
                println!("{}", l.scenario.to_toml());
                ExitCode::SUCCESS
            }
            Err(e) => {
                eprintln!("error: {e}");
                ExitCode::from(2)
            }
        },
        Some(Command::Bench {
            sizes,
            steps,
            threads,
            gpu,
        }) => match if gpu {
            swarf::bench::run_gpu(&sizes, steps)
        } else {
            swarf::bench::run(&sizes, steps, threads)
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
            out,
            size,
            field,
            set,
        }) => match screenshot(&spec, steps, &out, &size, &field, &set) {
            Ok(()) => {
                println!("wrote {}", out.display());
                ExitCode::SUCCESS
            }
            Err(e) => {
                eprintln!("error: {e}");
                ExitCode::from(2)
            }
        },
        Some(Command::Validate { name, size, set }) => {
            swarf::validation::set_extra_overrides(set);
            match swarf::validation::run_named(&name, &size) {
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

/// `swarf screenshot`: run the CPU solver N steps, then render headless.
fn screenshot(
    spec: &str,
    steps: u64,
    out: &std::path::Path,
    size: &str,
    field: &str,
    set: &[String],
) -> Result<(), String> {
    let field =
        swarf::workbench::fields::Field::parse(field).map_err(|e| format!("--field: {e}"))?;
    let (w, h) = size
        .split_once('x')
        .and_then(|(a, b)| Some((a.parse::<u32>().ok()?, b.parse::<u32>().ok()?)))
        .filter(|(a, b)| (16..=8192).contains(a) && (16..=8192).contains(b))
        .ok_or_else(|| {
            format!("--size {size}: expected WIDTHxHEIGHT with 16..8192 pixels each, e.g. 1024x576")
        })?;
    let loaded = scenario::load(spec, set).map_err(|e| e.to_string())?;
    let mut solver =
        swarf::run::make_solver(&loaded, swarf::run::Backend::Cpu).map_err(|e| e.to_string())?;
    for _ in 0..steps {
        solver.step().map_err(|e| e.to_string())?;
    }
    let spacing = solver.model().spacing;
    let tool: Vec<[[f64; 2]; 3]> = solver
        .model()
        .tool
        .as_ref()
        .map(|t| {
            t.mesh
                .triangles
                .iter()
                .map(|tri| {
                    tri.map(|k| {
                        let v = t.mesh.vertices[k as usize] + t.position;
                        [v.x, v.y]
                    })
                })
                .collect()
        })
        .unwrap_or_default();
    let time = solver.time();
    render(solver.particles(), tool, spacing, field, time, (w, h), out)
}

#[cfg(feature = "workbench")]
fn render(
    p: &swarf::sim::Particles,
    tool: Vec<[[f64; 2]; 3]>,
    spacing: f64,
    field: swarf::workbench::fields::Field,
    time: f64,
    (w, h): (u32, u32),
    out: &std::path::Path,
) -> Result<(), String> {
    let scene = swarf::app::screenshot::Scene::from_state(p, tool, spacing, field, time);
    swarf::app::screenshot::render_png(&scene, w, h, out)
}

#[cfg(not(feature = "workbench"))]
fn render(
    _p: &swarf::sim::Particles,
    _tool: Vec<[[f64; 2]; 3]>,
    _spacing: f64,
    _field: swarf::workbench::fields::Field,
    _time: f64,
    _size: (u32, u32),
    _out: &std::path::Path,
) -> Result<(), String> {
    Err("this swarf was built without the workbench; build it with: cargo build --release --features workbench".into())
}
