//! Side-by-side reproductions of the two seed papers (issue 6): seed 000, orthogonal cutting
//! of silk film in plane strain, and seed 001, silicon scratched by a measured grain in 3-D.
//! Each runs its set of simulations, writes a report (markdown tables, PNG plots and chip
//! pictures) into an output folder and returns checks against the published numbers.

use super::{Check, Mode, Size};
use crate::io::plot::{write_particles, write_plot, ParticlePicture, Plot, Series, Style};
use crate::run::{solver_from, Backend};
use crate::sim::analysis::{chip_bands, dominant_period, resample, summarise, ChipBands, Summary};
use crate::sim::{build_with_grain, Model, Particles, Solver, StepStats};
use rayon::prelude::*;
use std::fmt::Write as _;
use std::path::{Path, PathBuf};
use std::time::Instant;

static BACKEND: std::sync::OnceLock<Backend> = std::sync::OnceLock::new();

/// The back end the seed reproductions run on (`swarf validate --backend`); CPU by default.
pub fn set_backend(b: Backend) {
    let _ = BACKEND.set(b);
}

fn backend() -> Backend {
    BACKEND.get().copied().unwrap_or(Backend::Cpu)
}

/// One simulation of a reproduction.
#[derive(Debug, Clone)]
pub struct RunSpec {
    pub label: String,
    pub scenario: &'static str,
    pub sets: Vec<String>,
    /// Times (s) at which to keep a copy of the particles.
    pub snapshot_times: Vec<f64>,
    /// A run the report checks against a goal: its stopping early fails the report. Study
    /// runs may stop (an unstable corner of the parameter space); their tables say so.
    pub must_complete: bool,
}

impl RunSpec {
    fn new(label: &str, scenario: &'static str, sets: Vec<String>) -> Self {
        Self {
            label: label.into(),
            scenario,
            sets,
            snapshot_times: Vec::new(),
            must_complete: false,
        }
    }

    /// The command that repeats this run by hand.
    pub fn command(&self) -> String {
        format!(
            "swarf run {}{}",
            self.scenario,
            set_flags(self.sets.iter().chain(&super::extra_overrides()))
        )
    }
}

/// What a run gave.
pub struct RunResult {
    pub spec: RunSpec,
    pub model: Model,
    pub initial: Particles,
    pub particles: Particles,
    pub history: Vec<StepStats>,
    pub summary: Summary,
    pub snapshots: Vec<(f64, Particles)>,
    pub wall: f64,
    pub backend: String,
    /// Particles thrown out of the domain and frozen at its edge.
    pub ejected: u64,
    /// The fault that stopped the run early, if any.
    pub error: Option<String>,
    /// The grain the tool was made from, when it is a grain measurement.
    pub grain: Option<crate::tool::grain::Grain>,
}

impl RunResult {
    pub fn steps(&self) -> u64 {
        self.history.last().map_or(0, |h| h.step)
    }
}

fn run_one(spec: &RunSpec) -> Result<RunResult, String> {
    let mut sets = spec.sets.clone();
    sets.extend(super::extra_overrides());
    let loaded = crate::scenario::load(spec.scenario, &sets).map_err(|e| e.to_string())?;
    let (initial, model, grain) = build_with_grain(&loaded.scenario, &loaded.base_dir)
        .map_err(|e| format!("{}: {e}", loaded.source))?;
    let mut solver = solver_from(model, initial.clone(), backend())
        .map_err(|e| format!("{}: {e}", loaded.source))?;
    let started = Instant::now();
    let end = solver.model().end_time;
    let mut history = Vec::new();
    let mut snapshots = Vec::new();
    let mut pending: Vec<f64> = spec.snapshot_times.clone();
    pending.sort_by(f64::total_cmp);
    let mut error = None;
    solver.stepping(&mut |solver: &mut dyn Solver| {
        while solver.time() < end {
            match solver.step() {
                Ok(st) => {
                    let t = st.time;
                    history.push(st);
                    while pending.first().is_some_and(|&s| t >= s) {
                        pending.remove(0);
                        snapshots.push((t, solver.particles().clone()));
                    }
                }
                Err(e) => {
                    error = Some(e.to_string());
                    break;
                }
            }
        }
    });
    let particles = solver.particles().clone();
    let model = solver.model().clone();
    let summary = summarise(&model, &history, &particles);
    Ok(RunResult {
        spec: spec.clone(),
        initial,
        particles,
        summary,
        snapshots,
        wall: started.elapsed().as_secs_f64(),
        backend: solver.backend_name(),
        ejected: solver.ejected(),
        model,
        history,
        error,
        grain,
    })
}

/// Run all specs: side by side on the CPU (each run's loops share the thread pool), one
/// after the other on a GPU.
fn run_all(specs: &[RunSpec]) -> Vec<Result<RunResult, String>> {
    let go = |s: &RunSpec| {
        let r = run_one(s);
        match &r {
            Ok(r) => eprintln!(
                "  {}: {} steps, {:.0} s{}",
                s.label,
                r.steps(),
                r.wall,
                r.error
                    .as_ref()
                    .map_or(String::new(), |e| format!(", stopped: {e}"))
            ),
            Err(e) => eprintln!("  {}: could not start: {e}", s.label),
        }
        r
    };
    if backend() == Backend::Gpu {
        specs.iter().map(go).collect()
    } else {
        specs.par_iter().map(go).collect()
    }
}

fn machine() -> String {
    crate::bench::machine()
}

fn today() -> String {
    std::process::Command::new("date")
        .arg("+%Y-%m-%d")
        .output()
        .ok()
        .and_then(|o| String::from_utf8(o.stdout).ok())
        .map(|s| s.trim().to_string())
        .unwrap_or_default()
}

fn relative(measured: f64, expected: f64) -> String {
    if expected != 0.0 && measured.is_finite() {
        format!("{:+.0} %", 100.0 * (measured - expected) / expected.abs())
    } else {
        "–".into()
    }
}

fn mpa(v: f64) -> String {
    if v.is_finite() {
        format!("{:.1}", v * 1e-6)
    } else {
        "–".into()
    }
}

fn um(v: Option<f64>) -> String {
    v.map_or("–".into(), |v| format!("{:.2}", v * 1e6))
}

/// The `swarf validate` flags beyond --size that produced a report.
fn validate_flags(study: bool) -> String {
    let only = if study { "" } else { " --published-only" };
    format!("{only}{}", set_flags(super::extra_overrides().iter()))
}

/// ` --set 'KEY=VALUE'` for each override, as a shell would take them.
fn set_flags<'a>(sets: impl Iterator<Item = &'a String>) -> String {
    sets.map(|s| format!(" --set '{s}'")).collect()
}

/// The table of runs: size, steps, wall time, back end, outcome and the command to repeat it.
fn runs_table(md: &mut String, specs: &[RunSpec], results: &[Result<RunResult, String>]) {
    let _ = writeln!(
        md,
        "| run | particles | steps | wall (s) | back end | outcome | command |\n|---|---|---|---|---|---|---|"
    );
    for (s, r) in specs.iter().zip(results) {
        let _ = match r {
            Ok(r) => writeln!(
                md,
                "| {} | {} | {} | {:.0} | {} | {} | `{}` |",
                s.label,
                r.particles.len(),
                r.steps(),
                r.wall,
                r.backend,
                r.error.clone().unwrap_or_else(|| match r.ejected {
                    0 => "completed".into(),
                    n => format!("completed; {n} particles ejected (frozen as debris)"),
                }),
                s.command()
            ),
            Err(e) => writeln!(
                md,
                "| {} | – | – | – | – | {e} | `{}` |",
                s.label,
                s.command()
            ),
        };
    }
}

/// List the checks at the end of the report, add failed figures as failed checks, and write
/// the report next to its figures.
fn finish_report(
    case: &'static str,
    out: &Path,
    mut md: String,
    mut checks: Vec<Check>,
    figures_failed: Vec<String>,
) -> Vec<Check> {
    let _ = writeln!(md, "\n## Checks\n");
    for c in &checks {
        let _ = writeln!(md, "- {}", c.line());
    }
    for e in &figures_failed {
        checks.push(failed(case, "figure", e));
    }
    if let Err(e) = write_report(out, &md) {
        checks.push(failed(case, "report", &e));
    }
    checks
}

/// Write the report file; figures already written sit next to it.
fn write_report(dir: &Path, text: &str) -> Result<(), String> {
    std::fs::create_dir_all(dir).map_err(|e| format!("{}: {e}", dir.display()))?;
    let path = dir.join("report.md");
    let partial = dir.join("report.md.partial");
    std::fs::write(&partial, text).map_err(|e| format!("{}: {e}", partial.display()))?;
    std::fs::rename(&partial, &path).map_err(|e| format!("{}: {e}", path.display()))
}

fn check(
    case: &'static str,
    quantity: String,
    measured: f64,
    expected: f64,
    unit: &'static str,
    tol: f64,
    r: &RunResult,
) -> Check {
    Check {
        case,
        quantity,
        measured,
        expected,
        unit,
        tolerance: tol,
        mode: Mode::Relative,
        particles: r.particles.len(),
        steps: r.steps(),
        wall_seconds: r.wall,
    }
}

fn failed(case: &'static str, what: &str, e: &str) -> Check {
    Check {
        case,
        quantity: format!("{what}: {e}"),
        measured: f64::NAN,
        expected: 0.0,
        unit: "",
        tolerance: 0.0,
        mode: Mode::Relative,
        particles: 0,
        steps: 0,
        wall_seconds: 0.0,
    }
}

// ---------------------------------------------------------------------------------------------
// Seed 000: silk film
// ---------------------------------------------------------------------------------------------

/// Resolution and cut length of the seed 000 runs.
fn seed000_size(size: Size) -> (&'static str, &'static str) {
    match size {
        Size::Fast => ("0.5e-6", "8e-6"),
        Size::Full => ("0.25e-6", "14.85e-6"),
    }
}

fn silk(label: &str, size: Size, extra: &[String]) -> RunSpec {
    let (dx, travel) = seed000_size(size);
    let mut sets = vec![
        format!("workpiece.spacing={dx}"),
        format!("kinematics.travel={travel}"),
    ];
    sets.extend(extra.iter().cloned());
    RunSpec::new(label, super::SILK_SCENARIO, sets)
}

/// Edge radii of the ploughing series as fractions of the depth of cut, sharp to as large as
/// the depth of cut.
pub const PLOUGHING_EDGE_RATIOS: [f64; 4] = [0.06, 0.25, 0.6, 1.0];

/// The ploughing regime: the silk cut with edge radii from 0.06 to 1 times the depth of cut
/// (1 um at the full size's 0.25 um spacing; 2 um at the fast size's 0.5 um, the same four
/// spacings in the uncut chip). Every run must reach its end; both forces must rise with the
/// edge radius and the normal force faster than the cutting force (F_n / F_c rising), the
/// trend measured in orthogonal cutting (Albrecht 1960; Wyen & Wegener 2010, CIRP Annals 59,
/// 93). The forces themselves are reported, not checked.
pub fn ploughing(size: Size) -> Vec<Check> {
    let depth = if size == Size::Fast { 2e-6 } else { 1e-6 };
    let specs: Vec<RunSpec> = PLOUGHING_EDGE_RATIOS
        .iter()
        .map(|k| {
            let r = k * depth;
            let mut spec = silk(
                &format!("edge radius {:.2} um, {:.0} um depth", r * 1e6, depth * 1e6),
                size,
                &[
                    format!("tool.edge_radius={r}"),
                    format!("kinematics.depth_of_cut={depth}"),
                ],
            );
            spec.must_complete = true;
            spec
        })
        .collect();
    let results = run_all(&specs);
    let mut checks = Vec::new();
    let mut done = Vec::new();
    for (spec, r) in specs.iter().zip(&results) {
        match r {
            Ok(r) if r.error.is_none() => done.push(r),
            Ok(r) => checks.push(failed(
                "ploughing",
                &spec.label,
                &format!("the run stopped: {}", r.error.as_deref().unwrap_or("")),
            )),
            Err(e) => checks.push(failed("ploughing", &spec.label, e)),
        }
    }
    for r in &done {
        let s = &r.summary;
        let mut c = check(
            "ploughing",
            format!("specific cutting force, {}", r.spec.label),
            s.specific_cutting_force,
            s.specific_cutting_force,
            "Pa",
            0.0,
            r,
        );
        c.mode = Mode::Reported;
        checks.push(c);
        let mut c = check(
            "ploughing",
            format!("F_n / F_c, {}", r.spec.label),
            s.normal_force / s.cutting_force,
            s.normal_force / s.cutting_force,
            "",
            0.0,
            r,
        );
        c.mode = Mode::Reported;
        checks.push(c);
    }
    if done.len() == specs.len() {
        let (sharp, round) = (&done[0].summary, &done[done.len() - 1].summary);
        for (what, v) in [
            (
                "F_c(roundest edge) / F_c(sharpest edge)",
                round.cutting_force / sharp.cutting_force,
            ),
            (
                "F_n(roundest edge) / F_n(sharpest edge)",
                round.normal_force / sharp.normal_force,
            ),
            (
                "(F_n/F_c)(roundest edge) / (F_n/F_c)(sharpest edge)",
                (round.normal_force / round.cutting_force)
                    / (sharp.normal_force / sharp.cutting_force),
            ),
        ] {
            let mut c = check("ploughing", what.to_string(), v, 1.0, "", 0.0, done[0]);
            c.mode = Mode::AtLeast;
            checks.push(c);
        }
    }
    checks
}

/// Specific cutting force history F_c / (doc x width) over time (s, Pa).
fn specific_force_history(r: &RunResult) -> Vec<(f64, f64)> {
    let area = r.model.depth_of_cut * r.model.cut_width;
    r.history
        .iter()
        .map(|h| (h.time, h.tool_force.x / area))
        .collect()
}

/// Period (s) of the cutting force over the steady window, resampled (linearly) every 1 ns.
fn force_period(r: &RunResult) -> Option<f64> {
    let t0 = r.summary.window_start;
    let h: Vec<(f64, f64)> = r
        .history
        .iter()
        .filter(|h| h.time >= t0)
        .map(|h| (h.time, h.tool_force.x))
        .collect();
    let (first, last) = (h.first()?.0, h.last()?.0);
    let bin = 1e-9;
    dominant_period(
        &resample(&h, first, bin, ((last - first) / bin) as usize),
        bin,
    )
}

fn picture(
    r: &RunResult,
    p: &Particles,
    time: f64,
    title: String,
    field: &str,
    path: &Path,
) -> Result<(), String> {
    let m = &r.model;
    // The tool's position at the picture's time (it moves at its velocity from the run's end).
    let end = r.history.last().map_or(time, |h| h.time);
    let tool_at = |t: &crate::sim::ToolState| t.position + t.velocity * (time - end);
    let tx = m.tool.as_ref().map_or(0.0, |t| tool_at(t).x) + m.spacing;
    let pos: Vec<(f64, f64)> = p.x.iter().map(|x| (x.x, x.y)).collect();
    let (values, label, scale): (Vec<f64>, &str, f64) = match field {
        "von-mises" => (
            (0..p.len()).map(|i| p.von_mises(i)).collect(),
            "von Mises (MPa)",
            1e-6,
        ),
        _ => (p.eps_p.clone(), "plastic strain (-)", 1.0),
    };
    let hi = match field {
        "von-mises" => values.iter().copied().fold(0.0, f64::max),
        _ => 3.0,
    };
    let tool = m.tool.as_ref().map_or(Vec::new(), |t| {
        let at = tool_at(t);
        t.mesh
            .triangles
            .iter()
            .map(|tri| {
                let v = |k: usize| {
                    let q = at + t.mesh.vertices[tri[k] as usize];
                    (q.x, q.y)
                };
                [v(0), v(1), v(2)]
            })
            .collect()
    });
    let pic = ParticlePicture {
        tool,
        title,
        field_label: label.into(),
        positions: &pos,
        values: &values,
        range: (0.0, hi.max(1e-12)),
        print_scale: scale,
        dx: m.spacing,
        window: (
            (tx - 12e-6, tx + 2e-6),
            (m.surface_y - 4e-6, m.surface_y + 8e-6),
        ),
    };
    write_particles(&pic, path, (760, 620))
}

/// F_s (MPa) of the parameter study against one parameter, with seed 000's point.
fn study_plot(
    title: &str,
    x_label: &str,
    log_x: bool,
    points: Vec<(f64, f64)>,
    published: (&str, (f64, f64)),
    path: &Path,
) -> Result<(), String> {
    write_plot(
        &Plot {
            title: title.into(),
            x_label: x_label.into(),
            y_label: "specific cutting force (MPa)".into(),
            log_x,
            series: vec![
                Series::new("swarf", points, Style::LinePoints),
                Series::new(published.0, vec![published.1], Style::Points),
            ],
        },
        path,
        (700, 480),
    )
}

/// Seed 000's published simulations: label, the case's `--set`s, and F_s (Pa) of Sec. 3.5.
const SEED000_PUBLISHED: [(&str, &[&str], f64); 3] = [
    ("no rate law, 2 um", &["material.law=bilinear"], 107.5e6),
    ("Cowper-Symonds p = 7, D = 1140 1/s, 2 um", &[], 305.1e6),
    (
        "Cowper-Symonds, 1.5 um",
        &["kinematics.depth_of_cut=1.5e-6"],
        326.5e6,
    ),
];

/// Where the fast size (0.5 µm spacing, 8 µm of travel) puts a published case's F_s: its mean
/// deviation from the published value and its spread (one standard deviation, as a share of
/// the published value) over runs with the cutting speed changed in the eighth digit — the
/// rounding-level noise of the coarse cut (docs/validation.md, "The smoke tests' bounds").
#[derive(Debug, Clone, Copy)]
pub struct FastBand {
    pub offset: f64,
    pub spread: f64,
}

impl FastBand {
    /// The smoke test's expected F_s and relative tolerance for published value `published`:
    /// the fast size's own mean within four spreads (at least 5 % of the published value).
    pub fn bound(&self, published: f64) -> (f64, f64) {
        let expected = published * (1.0 + self.offset);
        (
            expected,
            (4.0 * self.spread).max(0.05) / (1.0 + self.offset),
        )
    }
}

/// The fast size's bands of [`SEED000_PUBLISHED`]'s cases with the built-in (no strain limit),
/// measured 2026-12-21 with the depth of cut from the filled surface (four runs each, `swarf
/// validate seed000 --size fast --set kinematics.cutting_speed=6.75(1 + k 1e-8)`, k = 0..3).
pub const SEED000_FAST_BUILTIN: [FastBand; 3] = [
    // 169.4, 176.4, 167.5, 170.7 MPa against 107.5.
    FastBand {
        offset: 0.591,
        spread: 0.035,
    },
    // 403.5, 379.0, 381.0, 388.9 MPa against 305.1.
    FastBand {
        offset: 0.272,
        spread: 0.036,
    },
    // 317.7, 343.7, 327.4, 352.6 MPa against 326.5.
    FastBand {
        offset: 0.027,
        spread: 0.048,
    },
];

/// The same with the failure strain 1.0. The Cowper-Symonds 1.5 um case swings by an eighth of
/// the published value (which particles fail first changes with the rounding): too wide to
/// check at this size ([`FAST_BAND_LIMIT`]), it is reported.
pub const SEED000_FAST_FAILURE: [FastBand; 3] = [
    // 132.6, 131.8, 132.3, 135.4 MPa.
    FastBand {
        offset: 0.237,
        spread: 0.015,
    },
    // Sixteen runs, k = 0..7 with the pair loop of 8e5f38d (each pair visited from both
    // sides) and with each pair evaluated once (2026-12-23): 354.3, 348.3, 351.7, 349.8,
    // 365.5, 347.9, 348.0, 348.1 and 335.7, 341.3, 336.2, 350.1, 365.4, 366.4, 346.5,
    // 353.0 MPa (the first four alone had given a spread of 0.9 %).
    FastBand {
        offset: 0.149,
        spread: 0.030,
    },
    // 304.1, 217.7, 244.1, 217.0 MPa.
    FastBand {
        offset: -0.247,
        spread: 0.125,
    },
];

/// One change from a published seed 000 case, for the report's sensitivity table.
struct Variant {
    /// Index into [`SEED000_PUBLISHED`].
    base: usize,
    change: &'static str,
    sets: &'static [&'static str],
    /// Checked against the published F_s (the failure strain, the strain limit seed 000's
    /// model has); the others are reported only.
    goal: bool,
}

impl Variant {
    fn spec(&self, size: Size) -> RunSpec {
        let (label, base_sets, _) = SEED000_PUBLISHED[self.base];
        let sets: Vec<String> = base_sets
            .iter()
            .chain(self.sets)
            .map(|s| s.to_string())
            .collect();
        let mut spec = silk(&format!("{label}, {}", self.change), size, &sets);
        spec.must_complete = self.goal;
        spec
    }
}

/// Particles that failed in the material (those frozen as debris after leaving the domain
/// are flagged failed too and not counted).
fn failed_particles(r: &RunResult) -> u64 {
    let flagged = r
        .particles
        .flags
        .iter()
        .filter(|&&f| f & crate::sim::flags::FAILED != 0)
        .count() as u64;
    flagged.saturating_sub(r.ejected)
}

/// The published-force check of each variant with a goal that ran (`ok[j]` is variant j's run).
/// The F_s check of published case `k`: at the full size against the published value within
/// `tol`; at the fast size against the fast size's own band (`bands`), which says so.
fn fs_check(
    size: Size,
    k: usize,
    what: &str,
    bands: &[FastBand; 3],
    tol: f64,
    r: &RunResult,
) -> Check {
    let (label, _, published) = SEED000_PUBLISHED[k];
    let (expected, tolerance, whose) = if size == Size::Fast {
        let b = bands[k];
        let (e, t) = b.bound(published);
        (
            e,
            t,
            format!(
                "the fast size's own {:+.0} % within four spreads of {:.1} %",
                100.0 * b.offset,
                100.0 * b.spread
            ),
        )
    } else {
        (published, tol, "the published value".to_string())
    };
    let mut c = check(
        "seed000",
        format!(
            "specific cutting force{what}, {label} (FE-SPH {:.1} MPa; expected: {whose})",
            published / 1e6
        ),
        r.summary.specific_cutting_force,
        expected,
        "Pa",
        tolerance,
        r,
    );
    // A case whose F_s swings by more than 30 % of the published value with a rounding-level
    // change cannot be checked at this size: it is reported.
    if size == Size::Fast && 4.0 * bands[k].spread > FAST_BAND_LIMIT {
        c.mode = Mode::Reported;
        c.quantity += ": too chaotic at this size to check, reported";
    }
    c
}

/// The widest band (four spreads, as a share of the published value) a fast-size F_s is
/// checked against.
pub const FAST_BAND_LIMIT: f64 = 0.3;

fn variant_goal_checks(
    size: Size,
    variants: &[Variant],
    ok: &[Option<&RunResult>],
    tol: f64,
) -> Vec<Check> {
    variants
        .iter()
        .zip(ok)
        .filter_map(|(v, r)| {
            let r = (*r).filter(|_| v.goal)?;
            Some(fs_check(
                size,
                v.base,
                &format!(" with {}", v.change),
                &SEED000_FAST_FAILURE,
                tol,
                r,
            ))
        })
        .collect()
}

fn seed000_variants() -> Vec<Variant> {
    const FAIL: &[&str] = &[
        "material.damage.kind=failure-strain",
        "material.damage.failure_strain=1.0",
    ];
    let one = |base, change, sets| Variant {
        base,
        change,
        sets,
        goal: false,
    };
    let goal = |base| Variant {
        base,
        change: "failure strain 1.0",
        sets: FAIL,
        goal: true,
    };
    vec![
        one(
            0,
            "artificial stress 0.1",
            &["solver.artificial_stress=0.1"],
        ),
        one(
            1,
            "artificial stress 0.1",
            &["solver.artificial_stress=0.1"],
        ),
        one(
            2,
            "artificial stress 0.1",
            &["solver.artificial_stress=0.1"],
        ),
        one(1, "artificial stress 0", &["solver.artificial_stress=0"]),
        one(
            1,
            "artificial stress 0.05",
            &["solver.artificial_stress=0.05"],
        ),
        goal(0),
        goal(1),
        goal(2),
        one(
            0,
            "no hardening (E_tan = 0)",
            &["material.bilinear.tangent_modulus=0"],
        ),
    ]
}

/// The three published seed 000 cases with the failure strain of [`seed000_variants`]: each
/// runs to the end, some particles fail, and F_s is within `tol` of the published simulation
/// (the full report checks the 20 % goal; the test suite runs this at the fast size).
/// The three published cases with the failure strain 1.0: each must run to the end, fail some
/// particles and land within `tol` of the published F_s at the full size, or within the fast
/// size's own band ([`SEED000_FAST_FAILURE`]) at the fast size.
pub fn seed000_failure_checks(size: Size, tol: f64) -> Vec<Check> {
    let variants: Vec<Variant> = seed000_variants().into_iter().filter(|v| v.goal).collect();
    let specs: Vec<RunSpec> = variants.iter().map(|v| v.spec(size)).collect();
    let results = run_all(&specs);
    let mut checks = Vec::new();
    let mut ok = Vec::new();
    for (spec, r) in specs.iter().zip(&results) {
        ok.push(match r {
            Ok(r) if r.error.is_none() => Some(r),
            Ok(r) => {
                let e = r.error.as_deref().unwrap_or("");
                checks.push(failed(
                    "seed000",
                    &spec.label,
                    &format!("the run stopped: {e}"),
                ));
                None
            }
            Err(e) => {
                checks.push(failed("seed000", &spec.label, e));
                None
            }
        });
    }
    checks.extend(variant_goal_checks(size, &variants, &ok, tol));
    for (spec, r) in specs.iter().zip(&ok) {
        if let Some(r) = r {
            let mut c = check(
                "seed000",
                format!("particles failed, {}", spec.label),
                failed_particles(r) as f64,
                1.0,
                "",
                0.0,
                r,
            );
            c.mode = Mode::AtLeast;
            checks.push(c);
        }
    }
    checks
}

/// Seed 000 side by side: the three published forces, the p and D study (Figs. 9-11), the
/// shear band spacings, and the force oscillation and snapshot sequence of Figs. 14-17.
/// `study` adds the parameter study (seven more runs) and the one-change-at-a-time runs
/// of [`seed000_variants`] (nine more).
pub fn seed000_report(size: Size, out: &Path, study: bool) -> Vec<Check> {
    let started = Instant::now();
    // The 20 % goal at the full size; the fast size checks against its own bands.
    let tol = 0.2;
    let (dx, travel) = seed000_size(size);
    let end = travel.parse::<f64>().unwrap_or(14.85e-6) / 6.75;
    let mut specs: Vec<RunSpec> = SEED000_PUBLISHED
        .iter()
        .map(|(label, sets, _)| {
            let sets: Vec<String> = sets.iter().map(|s| s.to_string()).collect();
            let mut spec = silk(label, size, &sets);
            spec.must_complete = true;
            spec
        })
        .collect();
    // Snapshots over the last 0.4 us (about one chip segment at 2 um): Figs. 14-15.
    specs[1].snapshot_times = (0..6).map(|k| end - 0.4e-6 + k as f64 * 0.08e-6).collect();
    specs.push(silk(
        "no rate law, 1.5 um",
        size,
        &[
            "material.law=bilinear".into(),
            "kinematics.depth_of_cut=1.5e-6".into(),
        ],
    ));
    let ps = [5.0, 10.0];
    let ds = [0.1, 10.0, 500.0, 2000.0, 6500.0];
    if study {
        for p in ps {
            specs.push(silk(
                &format!("p = {p}, D = 1140 1/s"),
                size,
                &[format!("material.cs.p={p}")],
            ));
        }
        for d in ds {
            specs.push(silk(
                &format!("p = 7, D = {d} 1/s"),
                size,
                &[format!("material.cs.d={d}")],
            ));
        }
    }
    // What numerical and modelling choices are worth (docs/validation.md): one change at a time
    // from a published case (index into the first three runs).
    let variant_start = specs.len();
    let variants: Vec<Variant> = if study {
        seed000_variants()
    } else {
        Vec::new()
    };
    specs.extend(variants.iter().map(|v| v.spec(size)));
    eprintln!(
        "seed000: {} runs at {} m spacing, {} m of travel{}",
        specs.len(),
        dx,
        travel,
        match set_flags(super::extra_overrides().iter()) {
            o if o.is_empty() => o,
            o => format!(", then{o}"),
        }
    );
    let results = run_all(&specs);
    let mut checks = Vec::new();
    for (s, r) in specs.iter().zip(&results) {
        match r {
            Err(e) => checks.push(failed("seed000", &s.label, e)),
            Ok(r) if r.error.is_some() && s.must_complete => checks.push(failed(
                "seed000",
                &s.label,
                &format!("the run stopped: {}", r.error.as_deref().unwrap_or("")),
            )),
            _ => {}
        }
    }
    let ok: Vec<Option<&RunResult>> = results.iter().map(|r| r.as_ref().ok()).collect();
    let fs = |k: usize| ok[k].map_or(f64::NAN, |r| r.summary.specific_cutting_force);
    let bands: Vec<Option<ChipBands>> = ok
        .iter()
        .map(|r| r.and_then(|r| chip_bands(&r.model, &r.initial, &r.particles)))
        .collect();
    let spacing = |k: usize| bands[k].as_ref().and_then(|b| b.spacing);

    // Checks against the published simulation (at the fast size, against the fast size's
    // own band).
    for (k, r) in ok.iter().take(SEED000_PUBLISHED.len()).enumerate() {
        if let Some(r) = r {
            checks.push(fs_check(size, k, "", &SEED000_FAST_BUILTIN, tol, r));
        }
    }
    // The same goal with the strain limit seed 000's model has (a failure strain; its value
    // is not published, docs/validation.md).
    checks.extend(variant_goal_checks(
        size,
        &variants,
        &ok[variant_start..],
        tol,
    ));
    if let (Some(r), true) = (ok[1], fs(0).is_finite()) {
        checks.push(check(
            "seed000",
            "rate-law factor F_s(CS) / F_s(no rate) at 2 um (FE-SPH 2.84)".into(),
            fs(1) / fs(0),
            SEED000_PUBLISHED[1].2 / SEED000_PUBLISHED[0].2,
            "",
            if size == Size::Fast { 0.5 } else { 0.2 },
            r,
        ));
    }

    // Figures.
    let mut figures_failed = Vec::new();
    let mut fig = |res: Result<(), String>| {
        if let Err(e) = res {
            figures_failed.push(e);
        }
    };
    let hist_series: Vec<Series> = (0..4)
        .filter_map(|k| {
            ok[k].map(|r| {
                Series::new(
                    &r.spec.label,
                    specific_force_history(r)
                        .into_iter()
                        .step_by(20)
                        .map(|(t, f)| (t * 1e6, f * 1e-6))
                        .collect(),
                    Style::Line,
                )
            })
        })
        .collect();
    fig(write_plot(
        &Plot {
            title: "Specific cutting force against time (seed 000 Fig. 17)".into(),
            x_label: "time (µs)".into(),
            y_label: "F_c / (doc × 1.6 µm) (MPa)".into(),
            log_x: false,
            series: hist_series,
        },
        &out.join("force-history.png"),
        (900, 520),
    ));
    if let Some(r) = ok[1] {
        for (k, (t, p)) in r.snapshots.iter().enumerate() {
            for field in ["plastic-strain", "von-mises"] {
                fig(picture(
                    r,
                    p,
                    *t,
                    format!("CS 2 µm, t = {:.3} µs", t * 1e6),
                    field,
                    &out.join(format!("snapshot-{field}-{k}.png")),
                ));
            }
        }
    }
    for (k, r) in ok.iter().enumerate() {
        if let Some(r) = r {
            fig(picture(
                r,
                &r.particles,
                r.history.last().map_or(0.0, |h| h.time),
                format!("{} (end)", r.spec.label),
                "plastic-strain",
                &out.join(format!("chip-{k:02}.png")),
            ));
        }
    }
    let study_start = 4;
    if study {
        let p_series: Vec<(f64, f64)> = [(5.0, study_start), (7.0, 1), (10.0, study_start + 1)]
            .iter()
            .map(|&(p, k)| (p, fs(k) * 1e-6))
            .collect();
        fig(study_plot(
            "F_s against p, D = 1140 1/s (seed 000 Fig. 9)",
            "Cowper-Symonds p (-)",
            false,
            p_series,
            ("FE-SPH, p = 7", (7.0, SEED000_PUBLISHED[1].2 / 1e6)),
            &out.join("study-p.png"),
        ));
        let mut d_pts: Vec<(f64, f64)> = ds
            .iter()
            .enumerate()
            .map(|(j, &d)| (d, fs(study_start + ps.len() + j) * 1e-6))
            .collect();
        d_pts.push((1140.0, fs(1) * 1e-6));
        d_pts.sort_by(|a, b| a.0.total_cmp(&b.0));
        fig(study_plot(
            "F_s against D, p = 7 (seed 000 Fig. 9)",
            "Cowper-Symonds D (1/s)",
            true,
            d_pts,
            (
                "FE-SPH, D = 1140 1/s",
                (1140.0, SEED000_PUBLISHED[1].2 / 1e6),
            ),
            &out.join("study-d.png"),
        ));
    }
    for (k, b) in bands.iter().enumerate() {
        if let (Some(b), Some(r)) = (b, ok[k]) {
            fig(write_plot(
                &Plot {
                    title: format!("Plastic strain along the chip: {}", r.spec.label),
                    x_label: "distance along the chip's mid-thickness line (µm)".into(),
                    y_label: "equivalent plastic strain (-)".into(),
                    log_x: false,
                    series: vec![Series::new(
                        "mid-thickness line",
                        b.line.iter().map(|&(s, e)| (s * 1e6, e)).collect(),
                        Style::Line,
                    )],
                },
                &out.join(format!("bands-{k:02}.png")),
                (760, 420),
            ));
        }
    }

    // Report.
    let mut md = String::new();
    let _ =
        writeln!(
        md,
        "# Seed 000 side by side ({} size)\n\nWritten by `swarf validate seed000 --size {}{}` on {} \
         ({}, {} back end), {:.0} s in all. Plane strain, {} m spacing, {} m of tool travel at \
         6.75 m/s, 1.6 µm width (seed 000's slab with symmetry planes on both faces is plane \
         strain too). Each run by hand: the command in the last table.\n",
        if size == Size::Fast { "fast" } else { "full" },
        if size == Size::Fast { "fast" } else { "full" },
        validate_flags(study),
        today(),
        machine(),
        ok.iter().flatten().next().map_or("cpu".into(), |r| r.backend.clone()),
        started.elapsed().as_secs_f64(),
        dx,
        travel
    );
    let _ = writeln!(md, "## Specific cutting force\n\n| case | swarf F_s (MPa) | FE-SPH (MPa) | difference | measured (1.35 m/s, MPa) |\n|---|---|---|---|---|");
    // Measured at 1.35 m/s (Sec. 2.3.3): 2 um, 2 um, 1.5 um.
    let measured = [529.6, 529.6, 640.2];
    for (k, &(label, _, published)) in SEED000_PUBLISHED.iter().enumerate() {
        let published = published / 1e6;
        let _ = writeln!(
            md,
            "| {label} | {} | {published} | {} | {} |",
            mpa(fs(k)),
            relative(fs(k) * 1e-6, published),
            measured[k]
        );
    }
    let _ = writeln!(
        md,
        "| no rate law, 1.5 um | {} | – | – | 640.2 |\n\nRate-law factor at 2 µm: swarf {:.2}, FE-SPH 2.84.\n\n![force history](force-history.png)\n",
        mpa(fs(3)),
        fs(1) / fs(0)
    );
    let _ = writeln!(md, "## Shear bands and chip morphology\n\nSpacing: the plastic strain along the material line that started at the uncut layer's mid-depth, against distance along that line in the chip (root to free end); the first autocorrelation peak is the spacing (`sim::analysis::chip_bands`; checked on hand-made chips of known spacing, 1.3 and 2.1 µm, within 5 %). Contrast (P90 − P10)/P50 of that strain; pieces: connected parts of the chip. Force period: the first autocorrelation peak of F_c over the second half of the cut; v × period is the uncut length per segment.\n\n| run | F_s (MPa) | spacing (µm) | seed 000 (µm) | contrast | pieces | morphology | force period (ns) | v × period (µm) |\n|---|---|---|---|---|---|---|---|---|");
    let published_spacing = ["< 1.8", "> 2.1", "> 1.7", "< 1.3"];
    for (k, r) in ok.iter().enumerate() {
        let Some(r) = r else { continue };
        let b = bands[k].clone().unwrap_or_default();
        let per = force_period(r);
        let _ = writeln!(
            md,
            "| {} | {} | {} | {} | {:.2} | {} | {} | {} | {} |",
            r.spec.label,
            mpa(fs(k)),
            um(spacing(k)),
            published_spacing.get(k).copied().unwrap_or("–"),
            b.contrast,
            b.pieces,
            if bands[k].is_some() {
                b.morphology()
            } else {
                "no chip"
            },
            per.map_or("–".into(), |p| format!("{:.0}", p * 1e9)),
            per.map_or("–".into(), |p| format!("{:.2}", p * 6.75 * 1e6)),
        );
    }
    let _ = writeln!(
        md,
        "\nMeasured in the experiments: 2.4 µm (2 µm) and 2.1 µm (1.5 µm).\n"
    );
    if study {
        let (_, base) = super::cutting_stabilisation();
        let e_tan = super::silk_tangent_modulus();
        let _ = writeln!(md, "## One change at a time\n\nFrom the built-in ({base}, bilinear hardening with E_tan = {:.1} MPa, no failure), one change per run. The failure strain is the effective plastic strain at which a particle loses its deviatoric stress and tension (seed 000 says its chip cracks when the material exceeds a strain limit, without giving it).\n\n| run | change | F_s (MPa) | FE-SPH (MPa) | difference | spread of F_c | failed particles | morphology |\n|---|---|---|---|---|---|---|---|", e_tan * 1e-6);
        let rows = (0..3).map(|k| (k, k, "none (built-in)")).chain(
            variants
                .iter()
                .enumerate()
                .map(|(j, v)| (variant_start + j, v.base, v.change)),
        );
        for (k, base, change) in rows {
            let Some(r) = ok[k] else { continue };
            let published = SEED000_PUBLISHED[base].2 / 1e6;
            let failed = failed_particles(r);
            let _ = writeln!(
                md,
                "| {} | {change} | {} | {published} | {} | {:.0} % | {failed} | {} |",
                specs[base].label,
                mpa(fs(k)),
                relative(fs(k) * 1e-6, published),
                100.0 * r.summary.cutting_force_spread,
                bands[k].as_ref().map_or("no chip", |b| b.morphology()),
            );
        }
        let _ = writeln!(md);
    }
    if study {
        let _ = writeln!(md, "## Parameter study (Figs. 9-11)\n\n![F_s against p](study-p.png) ![F_s against D](study-d.png)\n\nChips at the end of each run, coloured by plastic strain (0 to 3):\n");
    } else {
        let _ = writeln!(md, "## Chips at the end of each run\n");
    }
    for (k, r) in ok.iter().enumerate() {
        if let Some(r) = r {
            let _ = writeln!(
                md,
                "- {}: ![chip {k}](chip-{k:02}.png) ![strain along the chip](bands-{k:02}.png)",
                r.spec.label
            );
        }
    }
    if let Some(r) = ok[1] {
        let _ = writeln!(md, "\n## Snapshot sequence, Cowper-Symonds 2 µm (Figs. 14-15)\n\nPlastic strain, then von Mises stress, every 0.08 µs over the last 0.4 µs:\n");
        for k in 0..r.snapshots.len() {
            let _ = write!(md, "![](snapshot-plastic-strain-{k}.png) ");
        }
        let _ = writeln!(md, "\n");
        for k in 0..r.snapshots.len() {
            let _ = write!(md, "![](snapshot-von-mises-{k}.png) ");
        }
        let _ = writeln!(md, "\n");
    }
    let _ = writeln!(md, "## Runs\n");
    runs_table(&mut md, &specs, &results);
    finish_report("seed000", out, md, checks, figures_failed)
}

// ---------------------------------------------------------------------------------------------
// Seed 001: silicon scratch
// ---------------------------------------------------------------------------------------------

/// Seed 001's published simulation (Table 3): depth of cut (m), |F_c|, F_n (N), peak
/// temperature (K), residual depth (m).
pub const SEED001_TABLE3: [(f64, f64, f64, f64, f64); 4] = [
    (200e-9, 0.009, 0.030, 310.0, 10e-9),
    (500e-9, 0.071, 0.196, 1100.0, 100e-9),
    (1000e-9, 0.121, 0.295, 1700.0, 800e-9),
    (1500e-9, 0.152, 0.322, 1700.0, 1300e-9),
];

/// Seed 001's grain (Sec. 2.2): width-to-height ratio r at each simulated depth of cut (m).
pub const SEED001_GRAIN_RATIO: [(f64, f64); 4] = [
    (200e-9, 27.0),
    (500e-9, 17.0),
    (1000e-9, 13.0),
    (1500e-9, 11.0),
];

/// Seed 001's experiments (Table 1): residual depth (m), F_n, |F_c| (N), peak values.
pub const SEED001_TABLE1: [(f64, f64, f64); 20] = [
    (0.55e-6, 0.129, 0.071),
    (0.54e-6, 0.153, 0.059),
    (0.62e-6, 0.168, 0.068),
    (0.99e-6, 0.218, 0.079),
    (1.42e-6, 0.337, 0.142),
    (1.48e-6, 0.440, 0.174),
    (1.86e-6, 0.548, 0.197),
    (1.94e-6, 0.575, 0.205),
    (2.09e-6, 0.665, 0.230),
    (2.26e-6, 0.706, 0.248),
    (2.38e-6, 0.771, 0.256),
    (2.50e-6, 0.835, 0.275),
    (2.44e-6, 0.896, 0.277),
    (2.65e-6, 0.984, 0.315),
    (2.49e-6, 1.402, 0.370),
    (2.24e-6, 1.292, 0.392),
    (2.19e-6, 1.523, 0.376),
    (2.02e-6, 1.666, 0.371),
    (1.62e-6, 1.985, 0.400),
    (1.85e-6, 2.350, 0.457),
];

/// The grain-scratch runs of a size. Full is seed 001's own discretisation (0.333 um, 40 x 40
/// x 6 um, 27 um of travel: ~260 000 particles, a GPU job). Fast is a 1 um smoke size on a
/// block shortened and narrowed to what the grain needs: 24.5 um of travel lets the grain
/// (18 um long, its footprint starting one spacing in front of the block) clear a stretch of
/// groove on a 28 um block and stop 4.5 um short of the fixed back face; the block is as wide
/// as the grain's engaged width at that depth plus [`SEED001_FAST_MARGIN`] on either side
/// (20 um at 200 nm, 41 um at 1.5 um) and as deep as the held bottom layers plus at least
/// 0.8 um of free material under the cut (3 um at 200 nm, 5 um at 1.5 um: the 3 um block used
/// for every depth until 2026-12-20 put the 1 and 1.5 um cuts into the held layers).
fn seed001_spec(size: Size, depth: f64) -> RunSpec {
    let sets = match size {
        Size::Full => vec![
            "workpiece.spacing=0.3333e-6".into(),
            "workpiece.size=[40e-6, 6e-6, 40e-6]".into(),
            "kinematics.travel=27e-6".into(),
        ],
        Size::Fast => vec![
            "workpiece.spacing=1e-6".into(),
            {
                let (width, height) = seed001_fast_block(depth);
                format!("workpiece.size=[28e-6, {height}e-6, {width}e-6]")
            },
            "kinematics.travel=24.5e-6".into(),
        ],
    };
    let mut sets: Vec<String> = sets;
    sets.push(format!("kinematics.depth_of_cut={depth:e}"));
    let mut spec = RunSpec::new(
        &format!("depth of cut {:.0} nm", depth * 1e9),
        "grain-scratch",
        sets,
    );
    spec.must_complete = true;
    spec
}

/// Free material (m) beside the grain's engaged width on either side of the fast seed 001
/// block, the two fixed layers included: six spacings, several times the pile-up's width.
pub const SEED001_FAST_MARGIN: f64 = 6e-6;

/// The fast seed 001 block's width and height (whole um) at a depth of cut (m): the built-in
/// grain's engaged width plus [`SEED001_FAST_MARGIN`] on either side, and the two held bottom
/// layers plus at least 0.8 um of free material under the cut (3 um at 200 nm), both rounded
/// up to whole spacings (1 um).
pub fn seed001_fast_block(depth: f64) -> (u32, u32) {
    let l = crate::scenario::load("grain-scratch", &[]).expect("the built-in grain-scratch loads");
    let t = l.scenario.tool.as_ref().expect("grain-scratch has a tool");
    let grain = crate::sim::setup::scenario_grain(t, &l.base_dir)
        .expect("grain-scratch cuts with a measured grain")
        .expect("the built-in grain imports");
    let um = |m: f64| (m / 1e-6 - 1e-6).ceil() as u32;
    let width = um(grain.engagement(depth).width + 2.0 * SEED001_FAST_MARGIN);
    (width, 2 + um(depth + 0.8e-6))
}

/// Seed 001 side by side at the given depths of cut (m): forces, peak temperature, residual
/// depth and recovery, peak pressure and von Mises stress against Table 3, and the forces
/// against residual depth with the experiments of Table 1 (Fig. 13).
pub fn seed001_report(size: Size, out: &Path, depths: &[f64]) -> Vec<Check> {
    let started = Instant::now();
    let specs: Vec<RunSpec> = depths.iter().map(|&d| seed001_spec(size, d)).collect();
    eprintln!("seed001: {} runs", specs.len());
    let results = run_all(&specs);
    let mut checks = Vec::new();
    let published = |d: f64| {
        SEED001_TABLE3
            .iter()
            .find(|r| (r.0 - d).abs() < 1e-9)
            .copied()
    };
    let mut md = String::new();
    let _ = writeln!(
        md,
        "# Seed 001 side by side ({} size)\n\nWritten by `swarf validate seed001 --size {}{}` on {} ({}), {:.0} s in all. \
         The built-in grain-scratch scenario: the Alicona grain (assets/grains/grain-trapezoid.al3d, meshed by swarf), \
         Johnson-Cook silicon of seed 001 Table 2, 10 m/s, mu = 0.3. Forces are means over the second half of the \
         travel (steady), peaks over the whole run; seed 001's cutting force is negative by their sign convention, \
         magnitudes here. {}\n",
        if size == Size::Fast { "fast" } else { "full" },
        if size == Size::Fast { "fast" } else { "full" },
        validate_flags(true),
        today(),
        machine(),
        started.elapsed().as_secs_f64(),
        match size {
            Size::Full => "Seed 001's discretisation: 0.333 µm spacing, a 40 × 6 × 40 µm block, 27 µm of travel.".to_string(),
            Size::Fast => format!(
                "Fast size: 1 µm spacing, a 28 µm long block as wide as the grain's engaged width plus {:.0} µm either side and as deep as the two held bottom layers plus at least 0.8 µm of free material under the cut (each run's block is in its command under Runs), 24.5 µm of travel.",
                SEED001_FAST_MARGIN * 1e6,
            ),
        },
    );
    let _ = writeln!(md, "| depth of cut (nm) | F_c swarf (N) | F_c seed 001 (N) | diff | F_n swarf (N) | F_n seed 001 (N) | diff | peak F_c / F_n (N) | T_max swarf / seed 001 (K) | residual depth swarf / seed 001 (nm) | recovery (nm) | peak pressure (GPa) | peak von Mises (GPa) |\n|---|---|---|---|---|---|---|---|---|---|---|---|---|");
    // The 25 % goal against Table 3 is checked at seed 001's resolution only; at the fast size
    // the table reports the differences and the smoke bounds below are the checks.
    let tol = 0.25;
    let mut fc_pts = Vec::new();
    let mut fn_pts = Vec::new();
    let mut fig13_c = Vec::new();
    let mut fig13_n = Vec::new();
    let mut hist = Vec::new();
    let mut pressure = String::new();
    for (spec, r) in specs.iter().zip(&results) {
        let d = spec
            .sets
            .iter()
            .find_map(|s| s.strip_prefix("kinematics.depth_of_cut="))
            .and_then(|v| v.parse::<f64>().ok())
            .unwrap_or(f64::NAN);
        let r = match r {
            Ok(r) => r,
            Err(e) => {
                checks.push(failed("seed001", &spec.label, e));
                continue;
            }
        };
        if let (Some(e), true) = (&r.error, spec.must_complete) {
            checks.push(failed(
                "seed001",
                &spec.label,
                &format!("the run stopped: {e}"),
            ));
        }
        let s = &r.summary;
        let peak_c = r.history.iter().map(|h| h.tool_force.x).fold(0.0, f64::max);
        let peak_n = r.history.iter().map(|h| h.tool_force.y).fold(0.0, f64::max);
        let pubrow = published(d);
        let nm = |v: Option<f64>| v.map_or("–".into(), |v| format!("{:.0}", v * 1e9));
        let _ = writeln!(
            md,
            "| {:.0} | {:.4} | {} | {} | {:.4} | {} | {} | {:.3} / {:.3} | {:.0} / {} | {} / {} | {} | {:.1} | {:.1} |",
            d * 1e9,
            s.cutting_force,
            pubrow.map_or("–".into(), |p| format!("{:.3}", p.1)),
            pubrow.map_or("–".into(), |p| relative(s.cutting_force, p.1)),
            s.normal_force,
            pubrow.map_or("–".into(), |p| format!("{:.3}", p.2)),
            pubrow.map_or("–".into(), |p| relative(s.normal_force, p.2)),
            peak_c,
            peak_n,
            s.peak_temperature,
            pubrow.map_or("–".into(), |p| format!("{:.0}", p.3)),
            nm(s.residual_depth),
            pubrow.map_or("–".into(), |p| format!("{:.0}", p.4 * 1e9)),
            nm(s.elastic_recovery),
            s.peak_pressure * 1e-9,
            s.peak_von_mises * 1e-9,
        );
        if let Some(e) = r.grain.as_ref().map(|g| g.engagement(d)) {
            // Seed 001's F_n read at swarf's mean contact pressure: the footprint their grain
            // would need, and with their engaged width (r h) its length along the cut.
            let p_mean = s.normal_force / e.footprint_area;
            let width = SEED001_GRAIN_RATIO
                .iter()
                .find(|g| (g.0 - d).abs() < 1e-9)
                .map(|g| g.1 * d);
            let need = pubrow.map(|p| p.2 / p_mean);
            let _ = writeln!(
                pressure,
                "| {:.0} | {:.1} | {:.1} | {:.2} | {:.2} | {} | {} | {} |",
                d * 1e9,
                e.width * 1e6,
                e.contact_length * 1e6,
                e.footprint_area * 1e12,
                p_mean * 1e-9,
                width.map_or("–".into(), |w| format!("{:.1}", w * 1e6)),
                need.map_or("–".into(), |a| format!("{:.1}", a * 1e12)),
                match (need, width) {
                    (Some(a), Some(w)) => format!("{:.2}", a / w * 1e6),
                    _ => "–".into(),
                },
            );
        }
        fc_pts.push((d * 1e9, s.cutting_force));
        fn_pts.push((d * 1e9, s.normal_force));
        if let Some(res) = s.residual_depth {
            fig13_c.push((res * 1e6, s.cutting_force));
            fig13_n.push((res * 1e6, s.normal_force));
        }
        hist.push(Series::new(
            format!("F_n, {:.0} nm", d * 1e9),
            r.history
                .iter()
                .step_by(50)
                .map(|h| (h.time * 1e6, h.tool_force.y))
                .collect(),
            Style::Line,
        ));
        if let (Some(p), Size::Full) = (pubrow, size) {
            checks.push(check(
                "seed001",
                format!("cutting force at {:.0} nm (seed 001: {} N)", d * 1e9, p.1),
                s.cutting_force,
                p.1,
                "N",
                tol,
                r,
            ));
            checks.push(check(
                "seed001",
                format!("normal force at {:.0} nm (seed 001: {} N)", d * 1e9, p.2),
                s.normal_force,
                p.2,
                "N",
                tol,
                r,
            ));
        }
        // Smoke bounds that hold at any resolution: the grain pushes the material down and
        // forward, and a groove is left behind it.
        for (what, v) in [
            ("normal force is positive", s.normal_force),
            ("cutting force is positive", s.cutting_force),
            ("peak pressure is positive", s.peak_pressure),
        ] {
            let mut c = check(
                "seed001",
                format!("{what} at {:.0} nm", d * 1e9),
                v,
                0.0,
                "",
                0.0,
                r,
            );
            c.mode = Mode::AtLeast;
            checks.push(c);
        }
        // The groove behind the grain: measured, and no deeper than the cut (residual depth
        // over depth of cut in [0, 1]; a layer scraped off at a spacing coarser than the cut
        // reads deeper and fails).
        let mut g = check(
            "seed001",
            format!(
                "residual depth over depth of cut behind the grain at {:.0} nm (a groove no deeper than the cut)",
                d * 1e9
            ),
            s.residual_depth.map_or(f64::NAN, |r| r / d),
            0.5,
            "",
            0.5,
            r,
        );
        g.mode = Mode::Absolute;
        checks.push(g);
    }
    let mut figures_failed = Vec::new();
    let mut fig = |res: Result<(), String>| {
        if let Err(e) = res {
            figures_failed.push(e);
        }
    };
    let t3 = |k: usize| -> Vec<(f64, f64)> {
        SEED001_TABLE3
            .iter()
            .map(|r| (r.0 * 1e9, if k == 1 { r.1 } else { r.2 }))
            .collect()
    };
    fig(write_plot(
        &Plot {
            title: "Forces against depth of cut (seed 001 Table 3)".into(),
            x_label: "depth of cut (nm)".into(),
            y_label: "force (N)".into(),
            log_x: false,
            series: vec![
                Series::new("F_c swarf", fc_pts, Style::LinePoints),
                Series::new("F_c seed 001 SPH", t3(1), Style::LinePoints),
                Series::new("F_n swarf", fn_pts, Style::LinePoints),
                Series::new("F_n seed 001 SPH", t3(2), Style::LinePoints),
            ],
        },
        &out.join("forces-depth.png"),
        (800, 520),
    ));
    fig(write_plot(
        &Plot {
            title: "Forces against residual depth (seed 001 Fig. 13)".into(),
            x_label: "residual depth (µm)".into(),
            y_label: "force (N)".into(),
            log_x: false,
            series: vec![
                Series::new("F_c swarf", fig13_c, Style::Points),
                Series::new(
                    "F_c experiments",
                    SEED001_TABLE1.iter().map(|r| (r.0 * 1e6, r.2)).collect(),
                    Style::Points,
                ),
                Series::new("F_n swarf", fig13_n, Style::Points),
                Series::new(
                    "F_n experiments",
                    SEED001_TABLE1.iter().map(|r| (r.0 * 1e6, r.1)).collect(),
                    Style::Points,
                ),
                Series::new(
                    "F_c seed 001 SPH",
                    SEED001_TABLE3.iter().map(|r| (r.4 * 1e6, r.1)).collect(),
                    Style::Points,
                ),
                Series::new(
                    "F_n seed 001 SPH",
                    SEED001_TABLE3.iter().map(|r| (r.4 * 1e6, r.2)).collect(),
                    Style::Points,
                ),
            ],
        },
        &out.join("fig13.png"),
        (800, 520),
    ));
    fig(write_plot(
        &Plot {
            title: "Normal force against time (seed 001 Fig. 14)".into(),
            x_label: "time (µs)".into(),
            y_label: "normal force (N)".into(),
            log_x: false,
            series: hist,
        },
        &out.join("force-history.png"),
        (800, 480),
    ));
    let _ = writeln!(md, "\nSeed 001's simulation: peak hydrostatic pressure about 4 GPa at 200 nm and 13 GPa at 500 nm; peak von Mises stress about 5.5 GPa at 200 nm and 10-11 GPa beyond.\n\n![forces against depth](forces-depth.png) ![Fig. 13](fig13.png) ![history](force-history.png)\n");
    if !pressure.is_empty() {
        let _ = writeln!(md, "## The normal force as a contact pressure\n\nThe grain's footprint is the plan-view area of its surface within the depth of cut (docs/grains.md); F_n / footprint is the mean pressure on it if all of it bears. Seed 001's F_n at that same pressure needs the footprint in the seventh column, and with their grain's engaged width (r h, r of Sec. 2.2) a contact that long along the cut.\n\n| depth of cut (nm) | engaged width (µm) | footprint length along the cut (µm) | footprint (µm²) | F_n / footprint (GPa) | seed 001 engaged width r h (µm) | footprint seed 001's F_n needs (µm²) | its length along the cut (µm) |\n|---|---|---|---|---|---|---|---|\n{pressure}");
    }
    let _ = writeln!(md, "## Runs\n");
    runs_table(&mut md, &specs, &results);
    finish_report("seed001", out, md, checks, figures_failed)
}

/// Default report folder of a seed case: docs/validation/<case>-<size>.
pub fn default_out(case: &str, size: Size) -> PathBuf {
    PathBuf::from("docs/validation").join(format!(
        "{case}-{}",
        if size == Size::Fast { "fast" } else { "full" }
    ))
}

#[cfg(test)]
mod tests {
    /// Each fast seed 001 block leaves the grain's placed footprint at least the margin from
    /// either side face (fixed layers included), and ends the travel short of the back face.
    #[test]
    fn the_fast_seed001_blocks_leave_free_material_beside_the_grain() {
        for depth in [200e-9, 500e-9, 1000e-9, 1500e-9] {
            let spec = super::seed001_spec(super::Size::Fast, depth);
            let l = crate::scenario::load(spec.scenario, &spec.sets).unwrap();
            let (p, m) = crate::sim::build(&l.scenario, &l.base_dir).unwrap();
            let t = m.tool.as_ref().unwrap();
            let width = l.scenario.workpiece.size[2];
            // The grain's vertices under the surface span its engaged width.
            let under: Vec<glam::DVec3> = t
                .mesh
                .vertices
                .iter()
                .map(|v| *v + t.position)
                .filter(|v| v.y < m.surface_y)
                .collect();
            let (a, b) = under
                .iter()
                .fold((f64::INFINITY, f64::NEG_INFINITY), |(a, b), v| {
                    (a.min(v.z), b.max(v.z))
                });
            let margin = super::SEED001_FAST_MARGIN - 0.5e-6;
            assert!(
                a > margin && width - b > margin,
                "{depth:e}: footprint z {a:e}..{b:e} m in a {width:e} m block"
            );
            assert!(width < 45e-6, "{depth:e}: {width:e} m");
            // Free material under the cut, above the two held bottom layers.
            let w = &l.scenario.workpiece;
            assert_eq!(w.fixed_layers, 2);
            let free = w.size[1] - w.fixed_layers as f64 * w.spacing - depth;
            assert!(
                free > 0.79e-6 && free < 1.81e-6,
                "{depth:e}: {free:e} m free under the cut"
            );
            // The footprint's leading point ends the travel about 4.5 um from the back face.
            let lead_x = under.iter().map(|v| v.x).fold(f64::INFINITY, f64::min);
            let end = lead_x - l.scenario.kinematics.travel.unwrap();
            let back = p.x.iter().map(|x| x.x).fold(f64::INFINITY, f64::min) - 0.5e-6;
            assert!(
                end - back > 4e-6,
                "{depth:e}: ends {:e} m from the back face",
                end - back
            );
        }
    }
}
