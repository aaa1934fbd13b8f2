//! Brittle fracture against linear elastic fracture mechanics: a centre-cracked plate in
//! plane strain pulled apart until the crack runs, at two spacings.

use super::{scenario_from, solver_for, Check, Mode, Size};
use crate::sim::{flags, Solver};
use std::time::Instant;

/// Toughness and strength of the case: K_IC of silicon (0.8 MPa m^0.5) and the strength that
/// makes the cohesive length l_ch = K_IC^2 (1 - nu^2) / sigma_t^2 one micrometre.
const K_IC: f64 = 0.8e6;
const NU: f64 = 0.28;
const YOUNGS: f64 = 130e9;
const L_CH: f64 = 1e-6;

/// Half crack length, plate width and height (m): a = 8 l_ch, 2a / W = 0.5, H = 1.5 W.
const HALF_CRACK: f64 = 8e-6;
const WIDTH: f64 = 32e-6;
const HEIGHT: f64 = 48e-6;

fn tensile_strength() -> f64 {
    K_IC * (1.0 - NU * NU).sqrt() / L_CH.sqrt()
}

/// The far-field stress at which LEFM says the centre crack runs (Feddersen's secant
/// correction for the finite width, Tada, Paris & Irwin 2000, p. 2.2).
pub fn lefm_fracture_stress() -> f64 {
    let a = HALF_CRACK;
    let f = (1.0 / (std::f64::consts::PI * a / WIDTH).cos()).sqrt();
    K_IC / ((std::f64::consts::PI * a).sqrt() * f)
}

/// The spacings `swarf validate fracture --spacings` asked for (m), instead of the size's.
static SPACINGS: std::sync::OnceLock<Vec<f64>> = std::sync::OnceLock::new();

/// The range `--spacings` accepts (m): at least 0.1 µm (about 150 000 particles) and at most
/// 2 µm (the 8 µm ligament beside each crack tip then holds four particles).
pub const SPACING_RANGE: (f64, f64) = (0.1e-6, 2e-6);

/// Run the fracture case at these spacings (m) instead of the size's own; a value outside
/// [`SPACING_RANGE`] is refused with the flag and the range named.
pub fn set_spacings(v: Vec<f64>) -> Result<(), String> {
    let (lo, hi) = SPACING_RANGE;
    if v.is_empty() {
        return Err("--spacings: give at least one spacing (m), e.g. 0.7e-6,0.5e-6".into());
    }
    if let Some(bad) = v
        .iter()
        .find(|d| !(d.is_finite() && **d >= lo && **d <= hi))
    {
        let shown = if bad.is_finite() {
            crate::units::length(*bad)
        } else {
            format!("{bad}")
        };
        return Err(format!(
            "--spacings: {shown} is outside the allowed {} to {}",
            crate::units::round_length(lo),
            crate::units::round_length(hi)
        ));
    }
    let _ = SPACINGS.set(v);
    Ok(())
}

/// What one run measured.
struct Outcome {
    /// Peak far-field stress (Pa).
    peak: f64,
    /// Far-field stress when the first particle outside the pre-crack began to soften (Pa).
    onset: f64,
    /// Whether the load fell to half its peak (the crack ran) before the run's end.
    ran: bool,
    /// Length the crack grew in all, both tips (m), counting fully damaged particles only.
    grown: f64,
    /// The crack's damaged band width (m): particles damaged over half, less the pre-crack,
    /// over the length grown.
    band: f64,
}

/// One run at spacing `dx`, and the solver it ran.
fn run(dx: f64) -> (Outcome, crate::sim::cpu::CpuSolver) {
    let text = format!(
        r#"
name = "fracture"
[workpiece]
dimension = "plane-strain"
size = [{WIDTH}, {HEIGHT}, 0.0]
spacing = {dx}
fixed_faces = ["bottom", "top"]
fixed_layers = 2
initial_temperature = 300.0
[material]
density = 2328.0
youngs_modulus = {YOUNGS}
poisson_ratio = {NU}
law = "elastic"
damage = {{ kind = "brittle", tensile_strength = {st}, fracture_toughness = {K_IC} }}
[kinematics]
end_time = 1.0
[solver]
# The silicon scratches' setting: XSPH smears the opening of a crack over its neighbours (with
# 0.5 the damaged band is 3-6 spacings wide, and the load 12-22 % lower at 0.5-0.35 um).
xsph = 0.0
# Wendland C2, not the cubic spline: with the cubic spline the tip of the pre-crack opens by
# the tensile instability below 0.5 um before any damage (an elastic plate without fracture
# carries at most 115 MPa at 0.35 um and then unloads; docs/validation.md).
kernel = "wendland"
"#,
        st = tensile_strength(),
    );
    let s = scenario_from(&text, &[]);
    let mut solver = solver_for(&s);
    let c = solver.model.material.wave_speed(300.0);
    // The top grip pulls at a strain rate that reaches the LEFM load after 25 wave transits of
    // the height (quasi-static: the kinetic energy stays a small part of the elastic).
    let e_plane = YOUNGS / (1.0 - NU * NU);
    let strain_at_lefm = lefm_fracture_stress() / e_plane;
    let t_lefm = 25.0 * HEIGHT / c;
    let v_top = strain_at_lefm * HEIGHT / t_lefm;
    let p = &mut solver.particles;
    let yc = 0.5 * HEIGHT;
    let xc = 0.5 * WIDTH;
    let mut crack0 = 0usize;
    for i in 0..p.len() {
        if p.flags[i] & flags::FIX_Y != 0 && p.x[i].y > yc {
            p.v_fixed[i].y = v_top;
        }
        // The pre-crack: the two rows of particles either side of the mid-plane, fully
        // damaged over |x - xc| < a (a band wider than the kernel's reach cuts the plate).
        if (p.x[i].y - yc).abs() < dx && (p.x[i].x - xc).abs() < HALF_CRACK {
            p.damage[i] = 1.0;
            p.flags[i] |= flags::FAILED;
            crack0 += 1;
        }
    }
    assert!(crack0 > 0, "no particle row on the mid-plane at dx = {dx}");
    let mut peak = 0.0f64;
    let mut onset = f64::NAN;
    let mut ran = false;
    let mut since_peak = 0usize;
    let t_end = 2.5 * t_lefm;
    while solver.time() < t_end {
        let st = solver
            .step()
            .unwrap_or_else(|e| panic!("fracture case at dx = {dx}: {e}"));
        // Far-field stress: the top grip's reaction over the width (plane strain, per metre).
        let sigma = st.reaction_moving.y / (WIDTH * solver.model.force_scale);
        if sigma > peak {
            peak = sigma;
            since_peak = 0;
        } else {
            since_peak += 1;
        }
        if onset.is_nan() && solver.particles.damage.iter().any(|&d| d > 0.0 && d < 1.0) {
            onset = sigma;
        }
        // Once the load has fallen to half its peak (past the start-up wave) the crack has run.
        if st.time > 0.3 * t_lefm && sigma < 0.5 * peak && since_peak > 100 {
            ran = true;
            break;
        }
    }
    let p = &solver.particles;
    let tip_reach = |threshold: f64| {
        (0..p.len())
            .filter(|&i| p.damage[i] >= threshold)
            .map(|i| (p.x[i].x - xc).abs())
            .fold(0.0f64, f64::max)
            .max(HALF_CRACK)
            * 2.0
            - 2.0 * HALF_CRACK
    };
    let damaged_area = (0..p.len())
        .filter(|&i| p.damage[i] > 0.5)
        .map(|i| p.m[i] / p.rho[i])
        .sum::<f64>();
    let row_area = crack0 as f64 * dx * dx;
    let half_damaged = tip_reach(0.5);
    let band = if half_damaged > 2.0 * dx {
        (damaged_area - row_area) / half_damaged
    } else {
        f64::NAN
    };
    let outcome = Outcome {
        peak,
        onset,
        ran,
        grown: tip_reach(1.0),
        band,
    };
    (outcome, solver)
}

/// Peak far-field stress against LEFM within 15 % at each spacing (two at the fast size, three
/// at the full), and the crack must have run (the load fell to half its peak): a plate whose
/// damage spreads without a crack running has a peak too, which is then no fracture load. The
/// finest spacing's fracture stress over the coarsest's within 5 % (one spacing: reported). The
/// load at which the first particle softened, the length the crack grew and the width of the
/// band it damaged are reported.
pub fn fracture(size: Size) -> Vec<Check> {
    let default: &[f64] = if size == Size::Fast {
        &[0.7e-6, 0.5e-6]
    } else {
        &[0.5e-6, 0.35e-6, 0.25e-6]
    };
    let spacings = SPACINGS.get().map_or(default, |v| v.as_slice());
    let expected = lefm_fracture_stress();
    let mut out = Vec::new();
    let mut peaks = Vec::new();
    for &dx in spacings {
        let started = Instant::now();
        let (o, solver) = run(dx);
        let base = |quantity: String, measured: f64, expected: f64, unit, tolerance, mode| Check {
            case: "fracture",
            quantity,
            measured,
            expected,
            unit,
            tolerance,
            mode,
            particles: solver.particles.len(),
            steps: solver.steps_done(),
            wall_seconds: started.elapsed().as_secs_f64(),
        };
        let at = format!("at dx = {} um", dx * 1e6);
        out.push(base(
            format!(
                "centre-cracked plate: far-field stress at fracture, LEFM (a = 8 um, 2a/W = 0.5) {at}"
            ),
            o.peak,
            expected,
            "Pa",
            0.15,
            Mode::Relative,
        ));
        out.push(base(
            format!(
                "the crack ran: the load fell below half its peak within 2.5 t_LEFM (1 = yes) {at}"
            ),
            if o.ran { 1.0 } else { 0.0 },
            1.0,
            "",
            0.0,
            Mode::AtLeast,
        ));
        out.push(base(
            format!("far-field stress when the first particle outside the pre-crack softened {at}"),
            o.onset,
            expected,
            "Pa",
            0.0,
            Mode::Reported,
        ));
        out.push(base(
            format!("crack growth, both tips, fully damaged particles (ligament 16 um) {at}"),
            o.grown,
            2.0 * (0.5 * WIDTH - HALF_CRACK),
            "m",
            0.0,
            Mode::Reported,
        ));
        out.push(base(
            format!("damaged band width of the grown crack over the spacing {at}"),
            o.band / dx,
            0.0,
            "",
            0.0,
            Mode::Reported,
        ));
        peaks.push(o.peak);
    }
    let mut c = out[0].clone();
    let last = spacings.len() - 1;
    c.quantity = format!(
        "fracture stress at dx = {} um over that at dx = {} um",
        spacings[last] * 1e6,
        spacings[0] * 1e6
    );
    c.measured = peaks[last] / peaks[0];
    c.expected = 1.0;
    c.unit = "";
    // Spacing-independent: within 5 % (the cubic spline's 0.5 over 0.7 um was 0.905).
    (c.tolerance, c.mode) = if last > 0 {
        (0.05, Mode::Relative)
    } else {
        (0.0, Mode::Reported)
    };
    out.push(c);
    out
}
