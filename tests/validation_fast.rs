//! The verification cases of issue 2 at their fast sizes. `swarf validate NAME --size full`
//! runs the same code at full resolution (docs/validation.md).

use swarf::validation::{self, Check, Size};

fn assert_all(checks: Vec<Check>) {
    if let Some(e) = validation::take_run_error() {
        panic!("the case's run stopped: {e}");
    }
    assert!(!checks.is_empty(), "a case produced no checks");
    let mut failed = Vec::new();
    for c in &checks {
        println!("{}", c.line());
        if !c.passed() {
            failed.push(c.line());
        }
    }
    assert!(failed.is_empty(), "failed checks:\n{}", failed.join("\n"));
}

#[test]
fn elastic_wave_speed() {
    assert_all(validation::wave_speed(Size::Fast));
}

#[test]
fn momentum_is_conserved_for_a_free_body() {
    assert_all(validation::momentum_free_body(Size::Fast));
}

#[test]
fn rubber_ring_collision_conserves_energy() {
    assert_all(validation::rubber_rings(Size::Fast));
}

#[test]
fn homogeneous_compression_follows_every_flow_law() {
    assert_all(validation::compression_all(Size::Fast));
}

#[test]
fn taylor_bar_final_length() {
    assert_all(validation::taylor_bar(Size::Fast));
}

#[test]
fn transient_heat_conduction() {
    assert_all(validation::heat_conduction(Size::Fast));
}

#[test]
fn silk_cut_forms_a_chip_with_steady_force() {
    assert_all(validation::silk_cut(Size::Fast));
}

#[test]
fn plastic_heating_matches_the_work_of_the_flow_law() {
    assert_all(validation::adiabatic_heating(Size::Fast));
}

#[test]
fn a_heated_free_block_expands_by_its_thermal_strain_without_stress() {
    assert_all(validation::thermal_expansion(Size::Fast));
}

/// The ploughing regime at the coarse size: edge radii from 0.06 um to the depth of cut run to
/// the end, and the forces follow the measured edge-radius trend.
#[test]
fn ploughing_regime_runs_and_follows_the_edge_radius_trend() {
    assert_all(validation::ploughing(Size::Fast));
}

/// Regularised brittle fracture: a centre-cracked plate breaks within 15 % of the load linear
/// elastic fracture mechanics predicts, at two spacings (0.7 and 0.5 um), the two loads within
/// 5 % of each other (the Wendland kernel; docs/validation.md).
#[test]
fn a_centre_crack_runs_at_the_lefm_load_at_two_spacings() {
    assert_all(validation::fracture(Size::Fast));
}

#[test]
fn failed_particles_carry_no_shear_or_tension() {
    assert_all(validation::damage_failure(Size::Fast));
}

#[test]
fn friction_heat_is_the_set_fraction_of_friction_work() {
    assert_all(validation::friction_heating(Size::Fast));
}

/// The strain limit that closes seed 000's force gap (docs/validation.md): with the failure
/// strain the three published cases run to the end, fail particles and land within the fast
/// size's own bands (its mean deviation from the published F_s within four of its spreads over
/// runs perturbed in the eighth digit: `validation::SEED000_FAST_FAILURE`). The no-rate 2 um
/// case is checked (+24 % within 6 %; the built-in is +59 %, outside), so is the Cowper-Symonds
/// 2 um case (+15 % within 5 %; the built-in +27 %); the 1.5 um one swings too much at this
/// size and is reported; the built-in fails no particle.
#[test]
fn seed000_with_the_failure_strain_smoke() {
    assert_all(validation::seed000_failure_checks(Size::Fast, 0.2));
}

/// Smoke test of the seed 000 comparison at a coarse size: the four base cases, each published
/// case's F_s within the fast size's own band (`validation::SEED000_FAST_BUILTIN`); the full
/// comparison is `swarf validate seed000 --size full` (docs/validation.md).
#[test]
fn seed000_specific_cutting_forces_smoke() {
    let out = std::env::temp_dir().join(format!("swarf-seed000-{}", std::process::id()));
    assert_all(validation::seed000_report(Size::Fast, &out, false));
    let report = std::fs::read_to_string(out.join("report.md")).expect("report written");
    assert!(
        report.contains("| Cowper-Symonds p = 7, D = 1140 1/s, 2 um |"),
        "{report}"
    );
    for f in [
        "force-history.png",
        "chip-01.png",
        "snapshot-von-mises-0.png",
    ] {
        assert!(out.join(f).exists(), "{f} not written in {}", out.display());
    }
    let _ = std::fs::remove_dir_all(&out);
}

/// Smoke test of the seed 001 comparison: one depth of cut (200 nm, the deepest that 1 um spacing
/// leaves a groove shallower than the cut at: 500 nm scrapes a whole 1 um layer off) with the
/// imported grain (forces positive, a groove no deeper than the cut, the normal force a pressure
/// near silicon's hardness on the grain's footprint); the full comparison
/// is `swarf validate seed001 --size full --backend gpu` (docs/validation.md).
#[test]
fn seed001_scratch_smoke() {
    let out = std::env::temp_dir().join(format!("swarf-seed001-{}", std::process::id()));
    assert_all(validation::seed001_report(Size::Fast, &out, &[200e-9]));
    let report = std::fs::read_to_string(out.join("report.md")).expect("report written");
    assert!(report.contains("| 200 |"), "{report}");
    // The normal force read as a pressure on the grain's footprint (51.3 um^2 at 200 nm for
    // the built-in grain): a row with seed 001's engaged width r h = 5.4 um.
    let row = report
        .lines()
        .find(|l| l.starts_with("| 200 |") && l.contains("| 5.4 |"))
        .unwrap_or_else(|| panic!("no contact-pressure row at 200 nm: {report}"));
    let cells: Vec<&str> = row.split('|').map(str::trim).collect();
    let footprint: f64 = cells[4].parse().unwrap();
    let pressure: f64 = cells[5].parse().unwrap();
    assert!((footprint - 51.3).abs() < 1.0, "{row}");
    // The flat bears at about silicon's hardness (10-12 GPa; 8.5 GPa at this size): a factor
    // of three either way is a real regression in the normal force, not resolution.
    assert!(pressure > 3.5 && pressure < 30.0, "{row}");
    assert!(out.join("fig13.png").exists());
    let _ = std::fs::remove_dir_all(&out);
}
