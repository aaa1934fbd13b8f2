//! Verification cases with analytic or published answers, shared by the test suite
//! (fast sizes) and `swarf validate` (full sizes). Each returns measured against expected.

mod cases;
mod fracture;
mod seeds;
pub use cases::*;
pub use fracture::{fracture, lefm_fracture_stress, set_spacings as set_fracture_spacings};
pub use seeds::*;

use crate::scenario::{self, Scenario};
use crate::sim::cpu::CpuSolver;
use crate::sim::{build, Solver, StepStats};

/// One measured quantity against its expected value.
#[derive(Debug, Clone)]
pub struct Check {
    pub case: &'static str,
    pub quantity: String,
    pub measured: f64,
    pub expected: f64,
    pub unit: &'static str,
    /// Allowed deviation, read according to `mode`.
    pub tolerance: f64,
    pub mode: Mode,
    pub particles: usize,
    pub steps: u64,
    pub wall_seconds: f64,
}

/// How a check compares measured with expected.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Mode {
    /// |measured - expected| / |expected| <= tolerance
    Relative,
    /// |measured - expected| <= tolerance
    Absolute,
    /// measured >= expected (tolerance unused)
    AtLeast,
    /// Reported beside the expected value, not checked (a sensitivity row).
    Reported,
}

impl Check {
    pub fn deviation(&self) -> f64 {
        match self.mode {
            Mode::Absolute | Mode::AtLeast | Mode::Reported => {
                (self.measured - self.expected).abs()
            }
            Mode::Relative => ((self.measured - self.expected) / self.expected).abs(),
        }
    }

    pub fn passed(&self) -> bool {
        self.measured.is_finite()
            && match self.mode {
                Mode::AtLeast => self.measured >= self.expected,
                Mode::Reported => true,
                _ => self.deviation() <= self.tolerance,
            }
    }

    pub fn line(&self) -> String {
        let dev = match self.mode {
            Mode::Absolute => {
                format!(
                    "|diff| {:.3e} (allowed {:.1e})",
                    self.deviation(),
                    self.tolerance
                )
            }
            Mode::AtLeast => "(must be at least the expected value)".to_string(),
            Mode::Reported => format!(
                "{:+.2} % (reported, not checked)",
                100.0 * (self.measured - self.expected) / self.expected
            ),
            Mode::Relative => format!(
                "{:+.2} % (allowed ±{:.1} %)",
                100.0 * (self.measured - self.expected) / self.expected,
                100.0 * self.tolerance
            ),
        };
        format!(
            "{} {}: {}: measured {:.5e} {}, expected {:.5e} {}, {} [{} particles, {} steps, {:.1} s]",
            if self.mode == Mode::Reported {
                "INFO"
            } else if self.passed() {
                "PASS"
            } else {
                "FAIL"
            },
            self.case,
            self.quantity,
            self.measured,
            self.unit,
            self.expected,
            self.unit,
            dev,
            self.particles,
            self.steps,
            self.wall_seconds
        )
    }
}

/// Resolution of a case.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Size {
    Fast,
    Full,
}

static EXTRA_OVERRIDES: std::sync::OnceLock<Vec<String>> = std::sync::OnceLock::new();

/// Overrides applied to every case scenario (`swarf validate --set`), for sensitivity studies.
pub fn set_extra_overrides(sets: Vec<String>) {
    let _ = EXTRA_OVERRIDES.set(sets);
}

/// The overrides given to `swarf validate --set`.
pub fn extra_overrides() -> Vec<String> {
    EXTRA_OVERRIDES.get().cloned().unwrap_or_default()
}

/// Parse a scenario from TOML text (the cases are written as scenarios too).
pub fn scenario_from(text: &str, overrides: &[String]) -> Scenario {
    let mut all = overrides.to_vec();
    all.extend(EXTRA_OVERRIDES.get().cloned().unwrap_or_default());
    scenario::parse(text, "validation case", &all).unwrap_or_else(|e| panic!("{e}"))
}

/// The built-in silk cut that the seed 000 runs and the cutting-settings rows start from.
pub const SILK_SCENARIO: &str = "silk-orthogonal";

/// The built-in silk scenario as shipped (no overrides).
fn silk_scenario() -> Scenario {
    scenario::load(SILK_SCENARIO, &[])
        .unwrap_or_else(|e| panic!("the built-in {SILK_SCENARIO} cannot be read: {e}"))
        .scenario
}

/// The built-in silk law's bilinear tangent modulus E_tan (Pa), as the seed 000 report states
/// it.
pub fn silk_tangent_modulus() -> f64 {
    silk_scenario()
        .material
        .bilinear
        .as_ref()
        .map_or(0.0, |b| b.tangent_modulus)
}

/// The stabilisation the built-in cuts run with (artificial viscosity, artificial stress,
/// XSPH), read from the built-in silk scenario: the overrides that give a case the same, and
/// their description for a report.
pub fn cutting_stabilisation() -> (Vec<String>, String) {
    let sv = &silk_scenario().solver;
    (
        vec![
            format!("solver.av_alpha={:?}", sv.av_alpha),
            format!("solver.av_beta={:?}", sv.av_beta),
            format!("solver.artificial_stress={:?}", sv.artificial_stress),
            format!("solver.xsph={:?}", sv.xsph),
        ],
        format!(
            "AV alpha = {}, beta = {}, artificial stress {}, XSPH {}",
            sv.av_alpha, sv.av_beta, sv.artificial_stress, sv.xsph
        ),
    )
}

/// Build a CPU solver for a scenario.
pub fn solver_for(s: &Scenario) -> CpuSolver {
    let (p, m) = build(s, std::path::Path::new(".")).unwrap_or_else(|e| panic!("{e}"));
    CpuSolver::new(m, p)
}

thread_local! {
    static RUN_ERROR: std::cell::RefCell<Option<String>> = const { std::cell::RefCell::new(None) };
}

fn set_run_error(message: String) {
    RUN_ERROR.with(|r| *r.borrow_mut() = Some(message));
}

/// The fault that stopped a case's run on this thread, if any (taking it clears it).
pub fn take_run_error() -> Option<String> {
    RUN_ERROR.with(|e| e.borrow_mut().take())
}

/// Step until `end` (s), calling `each` after every step. A numerical fault stops the run and
/// is kept for [`take_run_error`]; the steps done so far are returned.
/// The loop runs on a worker of the solver's pool (`CpuSolver::stepping_in_pool`); the fault
/// is kept on the caller's thread.
pub fn step_until(
    solver: &mut CpuSolver,
    end: f64,
    mut each: impl FnMut(&mut CpuSolver, &StepStats) + Send,
) -> Vec<StepStats> {
    let (out, fault) = solver.stepping_in_pool(|solver| {
        let mut out = Vec::new();
        while solver.time() < end {
            match solver.step() {
                Ok(st) => {
                    each(solver, &st);
                    out.push(st);
                }
                Err(e) => return (out, Some(e.to_string())),
            }
        }
        (out, None)
    });
    if let Some(message) = fault {
        set_run_error(message);
    }
    out
}

pub const CASES: &[&str] = &[
    "wave",
    "plate",
    "momentum",
    "rings",
    "compression",
    "heating",
    "expansion",
    "friction",
    "damage",
    "fracture",
    "taylor",
    "heat",
    "silk-cut",
    "ploughing",
    "seed000",
    "seed001",
];

/// Run one case (or "all") and print the checks; returns whether all passed.
/// `out`: the report folder of the seed cases (default docs/validation/<case>-<size>).
/// `study`: seed 000's parameter study and artificial-stress runs besides the four published
/// cases (`swarf validate seed000 --published-only` leaves them out).
pub fn run_named(
    name: &str,
    size: &str,
    out: Option<&std::path::Path>,
    study: bool,
) -> Result<bool, String> {
    let size = match size {
        "fast" => Size::Fast,
        "full" => Size::Full,
        other => return Err(format!("--size {other}: allowed values are fast, full")),
    };
    // "all" is the verification cases; the seed reproductions (an hour and more at full size,
    // a GPU job for seed 001) run by name.
    let names: Vec<&str> = if name == "all" {
        CASES
            .iter()
            .copied()
            .filter(|n| !n.starts_with("seed"))
            .collect()
    } else if CASES.contains(&name) {
        vec![name]
    } else {
        return Err(format!(
            "unknown validation case `{name}`; allowed: all, {}",
            CASES.join(", ")
        ));
    };
    let mut all = true;
    for n in names {
        // A case whose set-up is refused (a bad --set) panics inside; report it as a failure
        // with its message instead of a backtrace.
        let previous = std::panic::take_hook();
        std::panic::set_hook(Box::new(|_| {}));
        let result = std::panic::catch_unwind(|| match n {
            "wave" => wave_speed(size),
            "plate" => oscillating_plate(size),
            "momentum" => momentum_free_body(size),
            "rings" => rubber_rings(size),
            "compression" => compression_all(size),
            "heating" => adiabatic_heating(size),
            "expansion" => thermal_expansion(size),
            "friction" => friction_heating(size),
            "damage" => damage_failure(size),
            "fracture" => fracture(size),
            "taylor" => taylor_bar(size),
            "heat" => heat_conduction(size),
            "silk-cut" => silk_cut(size),
            "ploughing" => ploughing(size),
            "seed000" => seed000_report(
                size,
                &out.map_or_else(|| default_out("seed000", size), |o| o.join("seed000")),
                study,
            ),
            "seed001" => seed001_report(
                size,
                &out.map_or_else(|| default_out("seed001", size), |o| o.join("seed001")),
                &[200e-9, 500e-9, 1000e-9, 1500e-9],
            ),
            _ => unreachable!(),
        });
        std::panic::set_hook(previous);
        let checks = match result {
            Ok(c) => c,
            Err(payload) => {
                let msg = payload
                    .downcast_ref::<String>()
                    .cloned()
                    .or_else(|| payload.downcast_ref::<&str>().map(|s| s.to_string()))
                    .unwrap_or_else(|| "unknown error".into());
                println!("FAIL {n}: the case could not be set up: {msg}");
                all = false;
                continue;
            }
        };
        if let Some(e) = take_run_error() {
            println!("FAIL {n}: the run stopped: {e}");
            all = false;
            continue;
        }
        for c in &checks {
            println!("{}", c.line());
            all &= c.passed();
        }
    }
    Ok(all)
}
